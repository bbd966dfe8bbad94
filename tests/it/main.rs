//! The integration tests, in one binary (one link of the crate): each module is one topic.
//! `tests/allocation.rs` (a counting global allocator) and `tests/mpi.rs` (under `mpirun`)
//! are binaries of their own.

mod common;

mod bodies;
mod checkpoint;
mod decomposition;
mod determinism;
mod ensemble;
mod errors;
mod figures;
mod forces;
mod integrators;
mod neighbors;
mod observables;
mod physics;
mod rheology;
mod serialization;
mod shear;
mod splitting;
mod trajectory;
mod viscosity;
