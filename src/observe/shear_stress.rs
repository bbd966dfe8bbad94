//! The shear stress of a run in simple shear (flow along x, gradient along y), sampled for its
//! viscosity `eta = -<P_xy> / gamma_dot` ([`shear_viscosity`]): the whole `P_xy`, each of the
//! pressure tensor's parts, and `P_xy` without the random virial, whose mean is zero (the noise
//! of a step is independent of the positions it acts at) and which carries most of the noise of
//! `P_xy`, so that leaving it out estimates the same viscosity with a smaller error.

use crate::error::Error;
use crate::observe::{Measured, PressureTensor, TimeSeries, shear_viscosity};
use crate::simulation::{Needs, Observer, View};
use crate::space::Space;

/// A part of the pressure tensor ([`PressureTensor`]'s fields).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StressPart {
    /// The momentum transport by the particles' (and bodies') motion.
    Kinetic,
    /// The conservative force's virial.
    Conservative,
    /// The dissipative force's virial.
    Dissipative,
    /// The random force's virial.
    Random,
    /// The tethers' virial.
    Springs,
    /// The rigid bodies' links.
    Links,
}

impl StressPart {
    /// Every part, in [`PressureTensor`]'s order.
    pub const ALL: [StressPart; 6] = [
        Self::Kinetic,
        Self::Conservative,
        Self::Dissipative,
        Self::Random,
        Self::Springs,
        Self::Links,
    ];

    /// Its name in lower case (`"kinetic"`, ...), as results files and tables name it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Kinetic => "kinetic",
            Self::Conservative => "conservative",
            Self::Dissipative => "dissipative",
            Self::Random => "random",
            Self::Springs => "springs",
            Self::Links => "links",
        }
    }

    /// This part of `pressure`.
    pub fn of<S: Space>(self, pressure: &PressureTensor<S>) -> S::Tensor {
        match self {
            Self::Kinetic => pressure.kinetic,
            Self::Conservative => pressure.conservative,
            Self::Dissipative => pressure.dissipative,
            Self::Random => pressure.random,
            Self::Springs => pressure.springs,
            Self::Links => pressure.links,
        }
    }
}

/// The time series of `P_xy`, of `P_xy` without the random virial and of each part's `P_xy`
/// (DPD pressure units), one sample per step it observes, for which it asks for the pressure
/// tensor. Wrap it in [`every`](crate::simulation::every) to sample every few steps.
///
/// ```
/// use dpd::observe::{ShearStress, StressPart};
/// use dpd::prelude::*;
/// use dpd::simulation::every;
/// let b = PeriodicBox::<D2>::cubic(8.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 4.0, 1.0, 3)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.02)
///     .shear_rate(0.5)
///     .build()?;
/// sim.run(200)?;
/// let mut stress = every(5, ShearStress::new())?;
/// sim.run_observed(2000, &mut stress)?;
/// let stress = stress.inner();
/// assert_eq!(stress.pressure_xy().len(), 400);
/// // The parts add up to the whole, sample by sample.
/// let sum: f64 = StressPart::ALL.iter().map(|&p| stress.part(p).samples()[7]).sum();
/// assert!((sum - stress.pressure_xy().samples()[7]).abs() < 1e-9);
/// // A sheared fluid resists: a positive viscosity, with and without the random virial.
/// assert!(stress.viscosity(0.5)?.value > 0.0);
/// assert!(stress.viscosity_without_random(0.5)?.value > 0.0);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct ShearStress {
    pressure_xy: TimeSeries,
    without_random: TimeSeries,
    parts: [TimeSeries; 6],
}

impl ShearStress {
    /// Empty series.
    pub fn new() -> Self {
        Self::default()
    }

    /// The samples of `P_xy`.
    pub fn pressure_xy(&self) -> &TimeSeries {
        &self.pressure_xy
    }

    /// The samples of `P_xy` less its random part.
    pub fn without_random(&self) -> &TimeSeries {
        &self.without_random
    }

    /// The samples of one part's `P_xy`.
    pub fn part(&self, part: StressPart) -> &TimeSeries {
        &self.parts[part as usize]
    }

    /// `-<P_xy> / shear_rate` with its block-averaged error ([`shear_viscosity`]).
    ///
    /// # Errors
    /// As [`shear_viscosity`].
    pub fn viscosity(&self, shear_rate: f64) -> Result<Measured, Error> {
        shear_viscosity(&self.pressure_xy, shear_rate)
    }

    /// [`viscosity`](Self::viscosity) without the random virial: the same viscosity, with a
    /// smaller error (see the module docs).
    ///
    /// # Errors
    /// As [`shear_viscosity`].
    pub fn viscosity_without_random(&self, shear_rate: f64) -> Result<Measured, Error> {
        shear_viscosity(&self.without_random, shear_rate)
    }

    /// Takes the sample of one step's pressure tensor.
    pub fn sample<S: Space>(&mut self, pressure: &PressureTensor<S>) {
        let xy = pressure.element(0, 1);
        self.pressure_xy.push(xy);
        self.without_random
            .push(xy - S::tensor_element(pressure.random, 0, 1));
        for (series, part) in self.parts.iter_mut().zip(StressPart::ALL) {
            series.push(S::tensor_element(part.of(pressure), 0, 1));
        }
    }
}

impl<S: Space> Observer<S> for ShearStress {
    fn needs(&self, _: u64) -> Needs {
        Needs::Pressure
    }

    fn observe(
        &mut self,
        _: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let pressure = pressure.ok_or(Error::Observable(
            "ShearStress was called without the pressure tensor it asked for",
        ))?;
        self.sample(pressure);
        Ok(())
    }
}
