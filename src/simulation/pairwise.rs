//! The step's pairwise stage ([`Integrator::splits_thermostat`]): the thermostat's impulses
//! applied to one pair after another, at the start of the step.
//!
//! The pairs are those of the neighbor structure, each cell's (its particles with their listed
//! partners) in list order, and the cells colour after colour ([`CellColouring`]): the cells
//! of a colour share no particle, so threads update different cells of one colour at once and
//! every pair sees the same velocities whatever the thread count. The threads share the
//! velocities through relaxed atomics, which compile to plain loads and stores: the colours keep
//! the threads on different particles, and the join at the end of each colour orders one
//! colour's updates before the next one's.
//!
//! [`Integrator::splits_thermostat`]: crate::integrate::Integrator::splits_thermostat
//! [`CellColouring`]: crate::neighbor::CellColouring

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use super::Simulation;
use crate::pair_loop::FixedTensor;
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// The dissipative and random virials, summed exactly over the cells.
type FixedVirial = [FixedTensor; 2];

/// The velocities while the stage runs, shared by its threads.
#[derive(Debug, Default)]
pub(super) struct PairwiseWork {
    velocities: Vec<[AtomicU64; 3]>,
    /// Buffers of the partners within the cutoff, one per task running at once: taken and put
    /// back, so that they are made once and only grow.
    partners: Mutex<Vec<Vec<u32>>>,
}

/// Scratch: a clone starts empty.
impl Clone for PairwiseWork {
    fn clone(&self) -> Self {
        Self::default()
    }
}

#[inline(always)]
fn load<S: Space>(v: &[AtomicU64; 3]) -> S::Vector {
    let mut out = S::zero();
    for (d, a) in v.iter().enumerate().take(S::DIM) {
        out[d] = f64::from_bits(a.load(Relaxed));
    }
    out
}

#[inline(always)]
fn store<S: Space>(v: &[AtomicU64; 3], value: S::Vector) {
    for (d, a) in v.iter().enumerate().take(S::DIM) {
        a.store(value[d].to_bits(), Relaxed);
    }
}

impl<S: Space, F, T: PairThermostat, I, B> Simulation<S, F, T, I, B> {
    /// Updates the velocities with the thermostat's impulse on every pair within its cutoff,
    /// with the noise of `step`, and returns the dissipative and random virials of those
    /// impulses (per unit time) when `VIRIAL`.
    pub(super) fn thermostat_pairwise<const VIRIAL: bool>(
        &mut self,
        step: u64,
    ) -> (S::Tensor, S::Tensor) {
        let zero = (S::zero_tensor(), S::zero_tensor());
        let cutoff = self.thermostat.cutoff();
        let Some(colouring) = self.neighbors.colouring() else {
            return zero;
        };
        if cutoff <= 0.0 {
            return zero;
        }
        let shared = &mut self.pairwise.velocities;
        shared.resize_with(self.particles.len(), Default::default);
        self.threads
            .zip_for_each(&self.particles.velocities, shared, |&v, a| {
                for (d, a) in a.iter_mut().enumerate().take(S::DIM) {
                    *a.get_mut() = v[d].to_bits();
                }
            });
        let shared = &self.pairwise.velocities;
        let p = &self.particles;
        let (periodic_box, neighbors, bodies) = (&self.periodic_box, &self.neighbors, &self.bodies);
        let (thermostat, inverse_masses, dt) = (&self.thermostat, &self.inverse_masses, self.dt);
        let noise = self.noise.at_step(step, dt);
        let jump = periodic_box.velocity_jump();
        let exclude_within = !bodies.interact_within();
        let cutoff2 = cutoff * cutoff;
        let inverse_dt = 1.0 / dt;
        let partners = &self.pairwise.partners;
        let update_cells = |cells: &[u32]| -> FixedVirial {
            let mut sum = FixedVirial::default();
            let taken = partners.lock().map(|mut pool| pool.pop()).ok().flatten();
            let mut close = taken.unwrap_or_default();
            for &cell in cells {
                let (mut dissipative, mut random) = zero;
                for i in neighbors.cell_particles(cell as usize) {
                    let ri = p.positions[i];
                    let mi = inverse_masses[p.species[i] as usize];
                    let body_i = if exclude_within {
                        bodies.body_of(p.ids[i])
                    } else {
                        None
                    };
                    // `i`'s velocity stays in a register across its partners: no other
                    // thread reaches `i` while its cell is updated.
                    let mut vi = load::<S>(&shared[i]);
                    // As in the pair loop: only a particle near a sheared boundary takes the
                    // sheared minimum image.
                    let near_boundary = periodic_box.near_sheared_boundary(ri, cutoff);
                    let separation = |j: usize| {
                        if near_boundary {
                            periodic_box.separation_and_image_of::<true>(ri, p.positions[j])
                        } else {
                            periodic_box.separation_and_image_of::<false>(ri, p.positions[j])
                        }
                    };
                    let positions = &p.positions;
                    let r2 = |d: S::Vector| S::dot(d, d);
                    let within = 0.0..cutoff2;
                    // Each kind of minimum image compiled into its own filter.
                    let count = if near_boundary {
                        let r2 = |j: usize| {
                            r2(periodic_box
                                .separation_and_image_of::<true>(ri, positions[j])
                                .0)
                        };
                        neighbors.gather_candidates(i, r2, within, &mut close)
                    } else {
                        let r2 = |j: usize| {
                            r2(periodic_box
                                .separation_and_image_of::<false>(ri, positions[j])
                                .0)
                        };
                        neighbors.gather_candidates(i, r2, within, &mut close)
                    };
                    for &j in &close[..count] {
                        let j = j as usize;
                        if body_i.is_some_and(|k| bodies.body_of(p.ids[j]) == Some(k)) {
                            continue;
                        }
                        let (separation, image) = separation(j);
                        let r = S::dot(separation, separation).sqrt();
                        let e = separation * (1.0 / r);
                        let vj = load::<S>(&shared[j]);
                        let mut v_ij = vi - vj;
                        v_ij[0] -= image * jump;
                        let mj = inverse_masses[p.species[j] as usize];
                        let impulse = thermostat.pair_impulse(
                            (p.species[i], p.species[j]),
                            r,
                            S::dot(e, v_ij),
                            mi + mj,
                            dt,
                            noise.pair(p.ids[i], p.ids[j]),
                        );
                        let dp = e * impulse.total();
                        vi += dp * mi;
                        store::<S>(&shared[j], vj - dp * mj);
                        if VIRIAL {
                            let re = S::outer(separation, e);
                            dissipative += S::scale_tensor(re, impulse.dissipative * inverse_dt);
                            random += S::scale_tensor(re, impulse.random * inverse_dt);
                        }
                    }
                    store::<S>(&shared[i], vi);
                }
                if VIRIAL {
                    sum[0].add::<S>(dissipative);
                    sum[1].add::<S>(random);
                }
            }
            if let Ok(mut pool) = partners.lock() {
                pool.push(close);
            }
            sum
        };
        let add = |mut a: FixedVirial, b: FixedVirial| -> FixedVirial {
            a[0].merge(&b[0]);
            a[1].merge(&b[1]);
            a
        };
        let mut total = FixedVirial::default();
        for (cells, parallel) in colouring.colours() {
            let sum = if parallel {
                self.threads.map_reduce_of(
                    cells.len(),
                    1,
                    |range| update_cells(&cells[range]),
                    add,
                    FixedVirial::default,
                )
            } else {
                update_cells(cells)
            };
            total = add(total, sum);
        }
        let velocities = &mut self.particles.velocities;
        self.threads.zip_for_each(shared, velocities, |a, v| {
            *v = load::<S>(a);
        });
        (total[0].tensor::<S>(), total[1].tensor::<S>())
    }
}
