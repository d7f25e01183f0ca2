//! Patchy fog: `basic_gas` with the chapter's values for "nice fog".
//!
//! | key | chapter | default | meaning |
//! |---|---|---|---|
//! | `max_density` | `parms[1]` | 0.5 | denseness of the fog |
//! | `exponent` | `parms[2]` | 3.0 | patchiness: lower values give more continuous fog |
//! | `power_eval` | – | `"table"` | `"table"` or `"exact"` |
//!
//! In motion (`[animation]`, [`crate::solid_space::Motion`]): the fog drifts on a wind of
//! (0.4, 0, 0.15) noise units a second and changes slowly (evolution 0.04) by default.

use serde::{Deserialize, Serialize};

use super::{
    BasicGasParams, POWER_EVAL_KEY, ParamError, Shaping, check_keys, exponent_key, max_density_key,
};
use crate::params::Key;
use crate::shaping::PowerEval;

/// Parameters of patchy fog; see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PatchyFogParams {
    /// Denseness of the fog (`parms[1]`).
    pub max_density: f32,
    /// Patchiness (`parms[2]`), > 0.
    pub exponent: f32,
    /// Table lookup or exact `powf`.
    pub power_eval: PowerEval,
}

impl Default for PatchyFogParams {
    fn default() -> Self {
        Self {
            max_density: 0.5,
            exponent: 3.0,
            power_eval: PowerEval::Table,
        }
    }
}

impl PatchyFogParams {
    /// The `basic_gas` parameters this fog is.
    pub fn as_basic_gas(&self) -> BasicGasParams {
        BasicGasParams {
            max_density: self.max_density,
            exponent: self.exponent,
            shaping: Shaping::Power,
            power_eval: self.power_eval,
        }
    }

    /// The parameter table.
    pub const KEYS: &'static [Key] = &[
        max_density_key("denseness of the fog (parms[1])"),
        exponent_key("patchiness (parms[2]): lower values give more continuous fog"),
        POWER_EVAL_KEY,
    ];

    /// Checks the ranges, as for `basic_gas`.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chapter_values() {
        let p = PatchyFogParams::default().as_basic_gas();
        assert_eq!(
            (p.max_density, p.exponent, p.shaping),
            (0.5, 3.0, Shaping::Power)
        );
    }
}
