//! Observables: temperature and energies (methods of [`View`], which every simulation is), the
//! pressure tensor, the radial distribution function, the mean squared displacement, time
//! averages with error bars, the conservative force field around a colloid, the solvent's
//! density around colloids, and the shear viscosity.
//!
//! | observable | type |
//! |---|---|
//! | pressure tensor (eq 17) | [`PressureTensor`] |
//! | radial distribution function `g(q)` (eq 39), also around colloids; its exclusion radius and first peak | [`RadialDistribution`], [`ColloidPair`], [`exclusion_radius`], [`first_peak`] |
//! | mean squared displacement, self-diffusion | [`MeanSquaredDisplacement`] |
//! | mean and block-averaged (or batch-means) standard error of a time series, a value with its error | [`TimeSeries`], [`BlockAverage`], [`Measured`] |
//! | conservative force field of one colloid (figure 12) | [`conservative_force_field`], [`radial_force_profile`] |
//! | shear viscosity of a sheared run, `-<P_xy> / gamma_dot`, and its combination over seeds | [`shear_viscosity`], [`combine_seeds`] |
//! | the shear stress of a sheared run, whole, by part and without the random virial | [`ShearStress`], [`StressPart`] |
//! | zero-shear viscosity by Green-Kubo, without the random stress's lag-zero spike | [`GreenKubo`], [`DissipativeViscosity`] |
//! | flow profile across the gap of a sheared box | [`VelocityProfile`] |
//! | colloids in shear: stresslet (particle stress), spin, slip against the flow | [`ColloidFlow`] |
//! | the rigid bodies' mean rotation rate about z | [`BodyRotationRate`] |
//! | solvent density around colloid centres, a colloid's effective radius (half density, Gibbs dividing surface) | [`SolventDensityProfile`], [`EffectiveRadius`] |
//!
//! The samplers of the state (RDF, MSD, profiles, [`ColloidFlow`], [`GreenKubo`],
//! [`ShearStress`]) are
//! [`Observer`]s: put them in a tuple with others, restrict them with
//! [`every`](crate::simulation::every), and give them to
//! [`run_observed`](crate::Simulation::run_observed); or call their `sample` with any
//! `&dyn View`.
//!
//! The RDF, the velocity profile and the solvent density profile are also
//! [`SummedObservable`](crate::simulation::SummedObservable)s: their samples are integer sums over particles and pairs, which a
//! decomposed run adds up over its ranks exactly
//! ([`Decomposed::sample_summed`](crate::simulation::Decomposed::sample_summed)), with the
//! bits of one process.
//!
//! The items of [`viscosity`] are also re-exported here; the estimators' derivations (the
//! dissipative viscosity, the Green-Kubo formula for DPD and its lag-zero pitfall) are in
//! docs/physics.md, section 9.

mod colloid_flow;
mod density;
mod force_field;
mod msd;
mod profile;
mod rdf;
mod rotation;
mod shear_stress;
pub mod stats;
pub mod viscosity;

pub use crate::simulation::PressureTensor;
pub use colloid_flow::ColloidFlow;
pub use density::{EffectiveRadius, SolventDensityProfile};
pub use force_field::{RadialForce, conservative_force_field, radial_force_profile};
pub use msd::MeanSquaredDisplacement;
pub use profile::VelocityProfile;
pub use rdf::{ColloidPair, RadialDistribution, exclusion_radius, first_peak};
pub use rotation::BodyRotationRate;
pub use shear_stress::{ShearStress, StressPart};
pub use stats::{BlockAverage, BlockLevel, MIN_BLOCKS, Measured, TimeSeries};

use crate::error::Error;
use crate::simulation::{Observer, View};
use crate::space::Space;

pub use viscosity::{
    DissipativeViscosity, GreenKubo, GreenKuboBlock, GreenKuboViscosity, MIN_GREEN_KUBO_BLOCKS,
    MIN_SHEAR_SAMPLES, RunningViscosity, SeedCombination, StressCorrelation, combine_seeds,
    shear_viscosity,
};

/// The samplers whose `sample(&dyn View<S>)` takes one sample of the state are observers of
/// every step they are given (wrap them in [`every`](crate::simulation::every) for fewer).
macro_rules! sampling_observers {
    ($($sampler:ty),+) => {
        $(
            impl<S: Space> Observer<S> for $sampler {
                fn observe(
                    &mut self,
                    sim: &dyn View<S>,
                    _pressure: Option<&PressureTensor<S>>,
                ) -> Result<(), Error> {
                    self.sample(sim)
                }
            }
        )+
    };
}

sampling_observers!(
    RadialDistribution<S>,
    MeanSquaredDisplacement<S>,
    SolventDensityProfile<S>,
    VelocityProfile,
    ColloidFlow
);

/// Checks that `simulation_box` is the box an observable was made for (`own`); `message`
/// names the observable in the error.
pub(crate) fn check_box<S: crate::space::Space>(
    simulation_box: &crate::boundary::PeriodicBox<S>,
    own: &crate::boundary::PeriodicBox<S>,
    message: &'static str,
) -> Result<(), crate::Error> {
    if simulation_box.edges() == own.edges() {
        Ok(())
    } else {
        Err(crate::Error::Observable(message))
    }
}

/// `ratio` rounded down to a whole number, unless it is within `1e-9` of the one above (so
/// that `3 / 0.01` bins are 300 despite rounding).
pub(crate) fn whole_bins(ratio: f64) -> f64 {
    if (ratio - ratio.round()).abs() <= 1e-9 * ratio {
        ratio.round()
    } else {
        ratio.floor()
    }
}
