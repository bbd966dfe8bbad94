//! What the parameter types share as data (serde).

use serde::{Deserialize, Serialize};

/// The serialised form of a part without parameters: an empty table (`{}` in JSON and TOML),
/// which every format has, whereas TOML has no unit value for a unit struct.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NoParameters {}

/// Makes each of the parameterless parts convertible from and to [`NoParameters`].
macro_rules! without_parameters {
    ($($part:path),*) => {$(
        impl From<NoParameters> for $part {
            fn from(_: NoParameters) -> Self {
                Self
            }
        }
        impl From<$part> for NoParameters {
            fn from(_: $part) -> Self {
                Self {}
            }
        }
    )*};
}

without_parameters!(
    crate::weight::Linear,
    crate::force::NoForce,
    crate::thermostat::NoThermostat,
    crate::integrate::Shardlow,
    crate::integrate::ExplicitEuler
);
