//! Rigid bodies and the spring model of colloids (section 3 of the paper, eqs 18-23).
//!
//! A colloid is a few ordinary DPD particles, its *constituents*, each tied by a stiff spring
//! ([`Tether`], the paper's [`HarmonicTether`] with `H = 3000` by default) to a reference site
//! of a rigid body. The sites sit at fixed places in the body's frame ([`BodyShape`]: the
//! paper's discs, octahedra, cubes, or any list of sites) and move with the body, whose centre
//! and orientation follow the Newton-Euler equations (eqs 18-19). Constituents interact with
//! every other particle, the constituents of their own body included (eq 20 sums over all
//! `j != i`; those pairs cancel in the body's sums), with the solvent's parameters.
//!
//! # Couplings
//!
//! [`Coupling::Paper`] drives each body by the DPD forces on its constituents (eqs 20-21, the
//! springs left out), [`Coupling::Reaction`] by the springs' reactions `sum H (r_i - r_site)`.
//! The reaction coupling is the default: it conserves momentum and keeps every temperature at
//! kT, while the paper's, as its equations state it, heats the constituents (to about 2 kT at
//! H = 3000, whatever the time step) and in 2D the discs' rotation (to about 4 kT); the
//! measurements are in docs/physics.md. The paper's coupling is one builder call away, and the
//! figure examples use it.
//!
//! - *Momentum.* With the reaction coupling every force comes in an equal and opposite pair,
//!   so the momentum of particles and bodies together is conserved to round-off. With the
//!   paper's coupling, the body's momentum changes by the DPD forces on its constituents while
//!   the constituents also feel them: the particles' momentum alone changes by the springs'
//!   forces, which average to the constituents' mass times the body's acceleration minus the
//!   DPD forces, about zero when the body's mass is its constituents' (the default). Its drift
//!   is measured in tests/it/bodies/mod.rs and docs/physics.md.
//! - *Mass.* In the stiff limit the paper's coupling moves a colloid as an object of the body's
//!   mass `M`, the constituents following; the reaction coupling as one of `M` plus the
//!   constituents' mass. The default body mass and inertia for both are those of the
//!   constituents at their sites (`M = p m`, `I = m sum |s|^2` about each principal axis), so
//!   a colloid of the paper's coupling weighs what its `p` particles do and one of the reaction
//!   coupling twice that. A body with no mass of its own, which would make the reaction
//!   coupling match, cannot be integrated explicitly: its oscillation against the springs has
//!   `omega^2 = H (1/m + p/M)`. [`SimulationBuilder::body_mass_scale`](crate::SimulationBuilder::body_mass_scale)
//!   scales `M` and `I`.
//!
//! # Suspensions
//!
//! [`Suspension::builder`] makes the particles and bodies of a suspension: a number of
//! colloids of one shape, or a volume fraction (eq 23), among solvent particles at a number
//! density, placed at random or on a lattice, with velocities at a temperature.
//! [`check_overlaps`] checks any bodies for colloids closer than the sum of their radii.
//!
//! # Integration
//!
//! Bodies move by velocity Verlet alongside the particles: half a kick with the force and
//! torque of the last evaluation (the previous step's, as eqs 18-19 ask), a drift of the centre
//! and a free rotation ([`Space::free_rotation`](crate::space::Space::free_rotation): exact in
//! 2D, the NO_SQUISH splitting with unit quaternions in 3D), the particles' forces at the new
//! positions with the springs to the moved sites, and the second half kick with the new force
//! and torque. The body's state is its centre, velocity, orientation and angular momentum in
//! the body frame, where the inertia tensor is diagonal (the principal moments, `S::Inertia`):
//! the kicks add the torque turned into the body frame, and the free rotation solves Euler's
//! equations with their gyroscopic term `w x I w` by exact rotations about the principal axes,
//! so a torque-free body keeps its angular momentum exactly and its energy to `O(dt^2)`
//! (tests/it/bodies/rigid_bodies.rs: the symmetric top's precession, the Euler top's period, the
//! tennis-racket instability). The builder refuses a time step with `omega dt >= 2` for the
//! springs, where velocity Verlet is unstable.
//!
//! ```
//! use dpd::body::{BodyShape, HarmonicTether, Tether};
//! use dpd::space::D3;
//! let cube = BodyShape::<D3>::cube(0.3, false)?;
//! assert_eq!(cube.len(), 8);
//! assert!(cube.sites().iter().all(|s| (s.length() - 0.3).abs() < 1e-15));
//! assert_eq!(HarmonicTether::default().h(), 3000.0);
//! # Ok::<(), dpd::Error>(())
//! ```

mod bodies;
mod checks;
mod shape;
mod suspension;
mod tether;

pub(crate) use bodies::Taken;
pub use bodies::{Bodies, BodySet, BodyState, Coupling};
pub use checks::check_overlaps;
pub(crate) use checks::{check_colloid_size, check_spring_time_step};
pub use shape::{BodyShape, PAPER_SITE_RADIUS_RATIO};
pub use suspension::{ColloidAmount, Placement, Suspension, SuspensionBuilder};
pub use tether::{HarmonicTether, PAPER_SPRING_STIFFNESS, Tether};
