//! Parameter design: the formulas that turn physical targets into DPD parameters.
//!
//! Every function here is a plain closed-form expression from the paper (sections 2, 4 and 5)
//! or its generalisation to any dimension `d` and any dissipative exponent `s`; the
//! derivations are in `docs/physics.md`. All quantities are in DPD reduced units: the user
//! picks the units of length `[L]`, mass `[M]` and energy `[E]` (commonly `rc = m = kT = 1`),
//! so that forces are in `[F] = [E / L]` and times in `[T] = [L] sqrt([M] / [E])`. A number
//! density `n` is particles per unit volume in 3D and per unit area in 2D. Functions whose form depends on the dimension are generic over a
//! [`Space`](crate::space::Space) ([`D2`](crate::space::D2) or [`D3`](crate::space::D3)).
//!
//! What is here:
//!
//! - the fluctuation-dissipation relation `kT = sigma^2 / (2 gamma)` (eq 8):
//!   [`gamma_from_sigma`], [`sigma_from_gamma`];
//! - the mean-field (`g(r) = 1`) equation of state of the linear soft repulsion (eqs 24-29):
//!   [`repulsion_from_compressibility`] (eqs 30, 31 for `kappa^-1 =`
//!   [`WATER_COMPRESSIBILITY`]), its inverse [`compressibility_from_repulsion`], and
//!   [`mean_field_pressure`];
//! - Marsh's kinetic theory for `w_D = (1 - r/rc)^s` with any `s` (eqs 33-37): the weight
//!   moments [`weight_integral`] `[w_D]_R` and [`weight_second_moment`] `[R^2 w_D]_R`, the
//!   self-diffusion coefficient [`kinetic_diffusivity`] and the shear viscosity
//!   [`kinetic_viscosity`];
//! - the Stokes-Einstein size [`stokes_einstein_radius`] (eq 32) and the solvent particle size
//!   [`solvent_particle_size`] (eq 38, any `s`);
//! - the mean interparticle spacing [`mean_spacing`] (section 5), the volume fraction
//!   [`volume_fraction`] (eq 23) and that of balls of a colloid's effective radius,
//!   [`effective_volume_fraction`].
//!
//! Invalid input (a non-positive or non-finite density, cutoff, `kT`, `gamma`, `sigma`, `s` or
//! mass, or a compressibility that would need `a <= 0`) gives an [`Error`](crate::Error), never a NaN.
//!
//! ```
//! use dpd::params::{
//!     WATER_COMPRESSIBILITY, gamma_from_sigma, repulsion_from_compressibility,
//!     solvent_particle_size,
//! };
//! use dpd::space::D2;
//! // The paper's 2D solvent at n = 3: sigma = 3, kT = 1, rc = 1, s = 1/2.
//! let gamma = gamma_from_sigma(3.0, 1.0)?;
//! let a = repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?;
//! assert_eq!(gamma, 4.5);
//! assert!((a - 19.0731).abs() < 1e-4); // eq 30: 57.22 / n
//! // The size the dissipative and random forces give a particle (eq 38, 3D forms).
//! let size = solvent_particle_size(3.0, 1.0, 1.0, 3.0, 0.5, 1.0)?;
//! assert!((size - 0.3203).abs() < 1e-4);
//! # Ok::<(), dpd::Error>(())
//! ```
//!
//! Besides the input checks each function names, every result is checked too: valid inputs
//! that are too extreme together (a result that overflows, or a positive quantity that
//! underflows to zero) give [`Error::NotRepresentable`](crate::Error::NotRepresentable), never an infinite or zero answer.

mod compressibility;
mod fluctuation;
mod geometry;
mod kinetic;
#[cfg(test)]
mod tests;

pub use compressibility::{
    WATER_COMPRESSIBILITY, compressibility_from_repulsion, mean_field_pressure,
    repulsion_from_compressibility,
};
pub use fluctuation::{gamma_from_sigma, sigma_from_gamma};
pub use geometry::{effective_volume_fraction, mean_spacing, volume_fraction};
pub use kinetic::{
    kinetic_diffusivity, kinetic_viscosity, solvent_particle_size, stokes_einstein_radius,
    weight_integral, weight_second_moment,
};
