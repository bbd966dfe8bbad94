//! How rigid colloids move in and load a simple shear flow: their stresslet (the particle
//! stress of Batchelor), their spin against half the vorticity, and their centres against the
//! imposed flow.
//!
//! # The stresslet
//!
//! G. K. Batchelor, J. Fluid Mech. 41, 545 (1970): the mean stress of a suspension of rigid
//! particles in a Newtonian solvent of viscosity `eta` is `2 eta <E> + (1/V) sum_p S_p`, where
//! `S_p = integral_(A_p) sym(x (x) sigma . n) dA` is the symmetric first moment of the
//! tractions that the solvent exerts on particle `p` about its centre, the stresslet. The
//! solvent term is exact because a rigid particle does not deform (`E = 0` inside it), so the
//! strain rate integrated over the solvent alone is the imposed one. In simple shear
//! `u = gamma_dot y e_x` (`E_xy = gamma_dot / 2`) the stress is `eta gamma_dot + S_xy / V`, so
//!
//! `eta_r - 1 = <sum_p S_p,xy> / (V eta gamma_dot)`.
//!
//! For a colloid of tethered DPD particles the tractions are the pair forces `F_i` that its
//! constituents feel from every particle outside the colloid (solvent, other colloids), at the
//! constituents' positions `r_i`:
//!
//! `S_p = sum_(i in p) sym((r_i - R_p) (x) F_i)`,
//!
//! in the stress convention `sigma = -P` of [`PressureTensor::stress`] (a colloid that resists
//! the shear has `S_xy > 0` for `gamma_dot > 0`). The forces that stay inside the colloid are
//! left out, as in Batchelor's integral over its surface: the tethers and the rigid links
//! between the constituents and the body are internal, and so are the pair forces between
//! constituents of one body. Why this is the colloid's share of the box's pressure tensor
//! (eq 17), exactly up to inertial terms whose mean vanishes, and what it costs and saves, is
//! in docs/physics.md (section 11).
//!
//! [`ColloidFlow`] takes `F_i` as the force on the constituent less its tether force, so that
//! pair forces between constituents of one body, when they interact
//! ([`SimulationBuilder::interactions_within_bodies`]), enter too: their moment is the body's
//! internal pair virial, whose `xy` mean vanishes for a body that keeps its shape and turns
//! (and exactly, at any orientation, for sites whose second moment is isotropic, as on a
//! hexagonal or cubic lattice); it adds noise only.
//!
//! # Spin and translation
//!
//! A torque-free rigid body in simple shear turns with half the vorticity, at
//! `omega_z = -gamma_dot / 2` (`u = gamma_dot y e_x` has the vorticity `-gamma_dot e_z`), for
//! any slip length: the rotational part of the flow is a rigid rotation, which the body follows
//! without disturbing it. A neutrally buoyant one moves with the flow at its centre, so its
//! centre's velocity less the imposed flow, `V_x - gamma_dot (Y - L_y / 2)`, is zero on average.
//! [`ColloidFlow`] records the mean of both over the bodies at each sample, for the colloid as
//! a whole: its angular momentum about z over its moment of inertia about z, and its centre of
//! mass velocity, each of the body and its constituents together (with the reaction coupling,
//! where the body carries momentum of its own; of the constituents alone with the paper's).
//! The body's own spin is not used: it rings against its tethered constituents at
//! `sqrt(H (1/m + p/M))` (77 per time unit at `H = 3000`), a mode that the sum cancels.
//!
//! [`PressureTensor::stress`]: crate::observe::PressureTensor::stress
//! [`SimulationBuilder::interactions_within_bodies`]: crate::SimulationBuilder::interactions_within_bodies

use crate::body::Coupling;
use crate::error::Error;
use crate::observe::Measured;
use crate::observe::TimeSeries;
use crate::simulation::View;
use crate::space::Space;

/// Time series of the colloids' stresslet, spin and slip in a run with rigid bodies; an
/// [`Observer`](crate::simulation::Observer) that samples after every step it sees (wrap it in
/// [`every`](crate::simulation::every) to sample less often). The estimator and which forces
/// enter: docs/physics.md, section 11.
///
/// ```
/// use dpd::body::{BodyShape, Suspension};
/// use dpd::observe::ColloidFlow;
/// use dpd::prelude::*;
/// use dpd::simulation::every;
/// use glam::DVec2;
/// let b = PeriodicBox::<D2>::cubic(8.0)?;
/// // A small disc of 7 sites on a hexagonal patch.
/// let mut sites = vec![DVec2::ZERO];
/// sites.extend((0..6).map(|k| 0.35 * DVec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_3)));
/// let s = Suspension::builder(b, BodyShape::<D2>::from_sites(sites)?, 4.0)
///     .colloids(1)
///     .cutoff(1.0)
///     .seed(2)
///     .build()?;
/// let mut sim = Simulation::builder(b)
///     .particles(s.particles)
///     .bodies(s.bodies)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.005)
///     .shear_rate(0.2)
///     .build()?;
/// let mut flow = ColloidFlow::new();
/// sim.run_observed(2000, &mut every(2, &mut flow)?)?;
/// assert_eq!(flow.samples(), 1000);
/// let stress = flow.particle_stress()?; // sum S_xy / V, DPD pressure units
/// assert!(stress.value.is_finite() && stress.standard_error > 0.0);
/// // The spin (about -0.1) and slip need runs long against the colloid's rotational and
/// // translational relaxation for an error bar (tens of thousands of steps).
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct ColloidFlow {
    stress: TimeSeries,
    spin: TimeSeries,
    slip: TimeSeries,
}

impl ColloidFlow {
    /// An observer with no samples.
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of samples taken.
    pub fn samples(&self) -> usize {
        self.stress.len()
    }

    /// Takes one sample of `sim`, whose forces must be those of its current positions (as
    /// after any step).
    ///
    /// # Errors
    /// [`Error::Observable`] for a simulation without bodies.
    pub fn sample<S: Space>(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        let bodies = sim.bodies();
        if bodies.is_empty() {
            return Err(Error::Observable(
                "the colloids' flow needs a simulation with bodies",
            ));
        }
        let (b, p, tether) = (sim.periodic_box(), sim.particles(), sim.tether());
        let masses = sim.species_masses();
        let z = S::cross(unit::<S>(0), unit::<S>(1));
        // With the paper's coupling the body's momentum duplicates its constituents'.
        let own = f64::from(u8::from(bodies.coupling() == Coupling::Reaction));
        // The whole system's drift relative to the imposed flow is no slip: the Lees-Edwards
        // boundaries leave the mean velocity along x free (crossings add or take
        // `m gamma_dot L_y`), and it is the mean of `v - u(r)`, not of `v`, because the bodies'
        // own mass sits at their centres, off the box's mid-height where `u = 0`.
        let peculiar = |v: S::Vector, r: S::Vector| v - b.streaming_velocity(r);
        let particle_drift = (0..p.len()).fold(S::zero(), |sum, i| {
            let m = masses[p.species()[i] as usize];
            sum + peculiar(p.velocities()[i], p.positions()[i]) * m
        });
        let own_drift = (0..bodies.len()).fold(S::zero(), |sum, k| {
            sum + peculiar(bodies.velocities()[k], bodies.positions()[k])
                * (own * bodies.masses()[k])
        });
        let own_mass: f64 = own * bodies.masses().iter().sum::<f64>();
        let drift = (particle_drift + own_drift) * (1.0 / (sim.particle_mass() + own_mass));
        let (mut moment, mut spin, mut slip) = (S::zero_tensor(), 0.0, 0.0);
        for k in 0..bodies.len() {
            let (centre, q) = (bodies.positions()[k], bodies.orientations()[k]);
            let body_mass = own * bodies.masses()[k];
            let mut momentum = bodies.velocities()[k] * body_mass;
            let mut angular =
                own * S::angular_dot(S::to_box_frame(q, bodies.angular_momenta()[k]), z);
            let (mut mass, mut inertia) = (body_mass, 0.0);
            let sites = bodies.shape(k).sites();
            for (&site, &id) in sites.iter().zip(bodies.constituents(k)) {
                let slot = p.slot_of_id()[id as usize] as usize;
                let (r, m) = (p.positions()[slot], masses[p.species()[slot] as usize]);
                let arm = S::rotate(q, site);
                let extension = b.minimum_image(r - (centre + arm));
                let spring = extension * -tether.stiffness(S::dot(extension, extension));
                // The constituent as seen from the centre: across a sheared boundary its
                // image moves `k gamma_dot L_y` faster than the stored velocity says.
                let (lever, image) = b.separation_and_image(r, centre);
                moment += S::outer(lever, p.forces()[slot] - spring);
                let mut v = p.velocities()[slot];
                v[0] -= image * b.velocity_jump();
                momentum += v * m;
                mass += m;
                angular += m * S::angular_dot(S::cross(lever, v), z);
                // The moment about z of the constituent and of its share of the body.
                let planar = |a: S::Vector| a[0] * a[0] + a[1] * a[1];
                inertia += m * (planar(lever) + own * bodies.mass_scale() * planar(arm));
            }
            spin += angular / inertia;
            slip += (momentum * (1.0 / mass) - b.streaming_velocity(centre) - drift)[0];
        }
        let n = bodies.len() as f64;
        let symmetric = 0.5 * (S::tensor_element(moment, 0, 1) + S::tensor_element(moment, 1, 0));
        self.stress.push(symmetric / b.volume());
        self.spin.push(spin / n);
        self.slip.push(slip / n);
        Ok(())
    }

    /// The colloids' share of the shear stress, `<sum_p S_p,xy> / V` (DPD pressure units, the
    /// stress convention: positive when they resist a shear at `gamma_dot > 0`), with its
    /// block-averaged standard error. Divided by `eta gamma_dot` it is `eta_r - 1`.
    ///
    /// # Errors
    /// Those of [`TimeSeries::block_average`] (too few samples for their correlation time).
    pub fn particle_stress(&self) -> Result<Measured, Error> {
        Ok(Measured::from(&self.stress.block_average()?))
    }

    /// The bodies' mean angular velocity about z (`omega_z`, DPD units `1 / time`; the
    /// out-of-plane one in 2D), with its block-averaged standard error: `-gamma_dot / 2` for
    /// colloids that turn with the flow.
    ///
    /// # Errors
    /// As [`particle_stress`](Self::particle_stress).
    pub fn angular_velocity(&self) -> Result<Measured, Error> {
        Ok(Measured::from(&self.spin.block_average()?))
    }

    /// The colloids' mean velocity along x relative to the imposed flow at their centres and to
    /// the whole system's mean velocity relative to that flow, `U = sum m (v - u(r)) / M` (the
    /// Lees-Edwards boundaries leave it free): `V_x - gamma_dot (Y - L_y / 2) - U_x` (DPD units
    /// `length / time`), with its block-averaged standard error: zero for colloids that move
    /// with the flow.
    ///
    /// # Errors
    /// As [`particle_stress`](Self::particle_stress).
    pub fn slip_velocity(&self) -> Result<Measured, Error> {
        Ok(Measured::from(&self.slip.block_average()?))
    }

    /// The time series of `sum_p S_p,xy / V`, one value per sample.
    pub fn particle_stress_series(&self) -> &TimeSeries {
        &self.stress
    }
}

pub(super) fn unit<S: Space>(axis: usize) -> S::Vector {
    let mut e = S::zero();
    e[axis] = 1.0;
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{BodySet, BodyShape, BodyState};
    use crate::boundary::PeriodicBox;
    use crate::force::SoftRepulsion;
    use crate::particles::ParticleSet;
    use crate::simulation::Simulation;
    use crate::space::D2;
    use glam::DVec2;

    /// One sample of a lone hexagonal patch of 7 sites centred at height `y`, every
    /// constituent and the body moving with the imposed flow at its own (wrapped) position, as
    /// the builder starts them, plus `drift` along x: (slip, spin).
    fn moving_with_the_flow(y: f64, drift: f64) -> (f64, f64) {
        let b = PeriodicBox::<D2>::cubic(10.0).expect("box");
        let mut sites = vec![DVec2::ZERO];
        sites.extend((0..6).map(|k| DVec2::from_angle(f64::from(k) * std::f64::consts::FRAC_PI_3)));
        let set = BodySet {
            shapes: vec![BodyShape::<D2>::from_sites(sites).expect("shape")],
            bodies: vec![BodyState::<D2> {
                shape: 0,
                position: DVec2::new(5.0, y),
                orientation: D2::identity_rotation(),
                velocity: DVec2::new(drift, 0.0),
                angular_momentum: 0.0,
                constituents: (0..7).collect(),
            }],
        };
        let positions: Vec<DVec2> = set.site_positions(&b).map(|(_, r)| r).collect();
        let sim = Simulation::builder(b)
            .particles(ParticleSet {
                velocities: vec![DVec2::new(drift, 0.0); positions.len()],
                species: vec![0; positions.len()],
                positions,
            })
            .pair_force(SoftRepulsion::new(0.0, 1.0).expect("force"))
            .bodies(set)
            .time_step(0.001)
            .shear_rate(0.2)
            .build()
            .expect("simulation");
        let mut flow = ColloidFlow::new();
        flow.sample(&sim).expect("sample");
        (flow.slip.samples()[0], flow.spin.samples()[0])
    }

    #[test]
    fn a_colloid_across_the_sheared_boundary_moves_and_turns_as_one_inside() {
        // Oracle: Lees-Edwards images are equivalent, so a colloid that moves with the flow
        // has the same spin wherever it is, and no slip, whatever the system's drift. At
        // y = 0.4 three sites sit in the image below the box, at the flow speed there.
        let (slip, spin) = moving_with_the_flow(5.0, 0.0);
        assert!(slip.abs() < 1e-12, "slip {slip}");
        assert!(
            spin < 0.0,
            "the flow's vorticity turns it clockwise: {spin}"
        );
        for drift in [0.0, 0.3] {
            let (slip_across, spin_across) = moving_with_the_flow(0.4, drift);
            assert!(
                slip_across.abs() < 1e-12,
                "slip {slip_across} at drift {drift}"
            );
            assert!(
                (spin_across - spin).abs() < 1e-12,
                "{spin_across} against {spin}"
            );
        }
    }
}
