//! The pressure tensor and the stress tensor of eq 17.

use crate::space::Space;

/// The instantaneous pressure tensor `P = -T` of eq 17, split into its contributions:
///
/// `P = (1/V) [ sum_i m_i V_i (x) V_i + sum_(pairs) r_ij (x) (F_C + F_D + F_R)_ij ]`,
///
/// plus, with rigid bodies, the virial of their tethers and links (below),
/// with `V_i` the peculiar velocity ([`Simulation::peculiar_velocity`](crate::simulation::View::peculiar_velocity) less its mean: relative to the
/// centre-of-mass velocity, and to the imposed flow under shear). Each part is
/// already divided by the volume (area in 2D), in DPD pressure units. Average many of them
/// for the thermodynamic pressure.
///
/// ```
/// # use dpd::prelude::*;
/// let b = PeriodicBox::<D3>::cubic(4.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0)?)?)
///     .time_step(0.01)
///     .build()?;
/// let p = sim.step_with_pressure()?;
/// assert!(p.pressure() > 0.0);
/// assert_eq!(p.stress(), -p.total());
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// More contributions may join (the virial of bonds), so the struct cannot be built outside
/// the crate; read its fields or use [`total`](Self::total).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PressureTensor<S: Space> {
    /// The kinetic (momentum transport) part, `sum m V V / V`, of the particles and, with the
    /// reaction coupling (where they carry momentum of their own), of the bodies.
    pub kinetic: S::Tensor,
    /// The conservative-force virial.
    pub conservative: S::Tensor,
    /// The dissipative-force virial.
    pub dissipative: S::Tensor,
    /// The random-force virial.
    pub random: S::Tensor,
    /// The virial of the tethers between constituents and their sites, `sum (r_i - r_site)
    /// (x) F_S` (zero without bodies).
    pub springs: S::Tensor,
    /// The virial of the rigid bodies' links from their sites to their centres `R`,
    /// `sum (r_site - R) (x) F_S`: the body's share of the stress, which carries the springs'
    /// forces, and with them momentum, across a colloid. Zero without bodies and with the
    /// paper's coupling (eqs 20-21), where a body carries no momentum of its own.
    pub links: S::Tensor,
}

impl<S: Space> PressureTensor<S> {
    /// The tensor with these parts, each already divided by the volume.
    pub(crate) fn new(
        kinetic: S::Tensor,
        conservative: S::Tensor,
        dissipative: S::Tensor,
        random: S::Tensor,
        springs: S::Tensor,
        links: S::Tensor,
    ) -> Self {
        Self {
            kinetic,
            conservative,
            dissipative,
            random,
            springs,
            links,
        }
    }

    /// The whole pressure tensor.
    pub fn total(&self) -> S::Tensor {
        self.kinetic
            + self.conservative
            + self.dissipative
            + self.random
            + self.springs
            + self.links
    }

    /// The stress tensor `T = -P` of eq 17.
    pub fn stress(&self) -> S::Tensor {
        -self.total()
    }

    /// The scalar pressure `tr(P) / d`.
    pub fn pressure(&self) -> f64 {
        let total = self.total();
        (0..S::DIM)
            .map(|k| S::tensor_element(total, k, k))
            .sum::<f64>()
            / S::DIM as f64
    }

    /// Element `(row, column)` of the whole pressure tensor, e.g. `(0, 1)` for `P_xy`.
    pub fn element(&self, row: usize, column: usize) -> f64 {
        S::tensor_element(self.total(), row, column)
    }
}
