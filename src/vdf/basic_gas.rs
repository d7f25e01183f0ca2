//! `basic_gas`: turbulence shaped by a power function, or by sine veins then the power
//! function (Figure 7.1).
//!
//! | key | chapter | default | meaning |
//! |---|---|---|---|
//! | `max_density` | `parms[1]` | 0.57 | maximum density of the gas (Figure 7.1 uses 0.57) |
//! | `exponent` | `parms[2]` | 1.0 | exponent of the power function; higher gives more contrast |
//! | `shaping` | – | `"power"` | `"power"`, or `"sine"` for `(1 + sin(turb·5π)) / 2` first |
//! | `power_eval` | – | `"table"` | `"table"` (the chapter's `pow_table`) or `"exact"` (`powf`) |
//!
//! In motion (`[animation]`, [`crate::solid_space::Motion`]): the gas rises at 0.5 noise
//! units a second and its turbulence evolves at 0.05 by default; the model itself has no
//! state in time.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{BLOCK_VOXELS, VoxelBlock, densities_by_point, turbulence_block};
use super::{POWER_EVAL_KEY, ParamError, Vdf, check_keys, exponent_key, max_density_key};
use crate::noise::Turbulence;
use crate::params::{Key, Range, Type, key};
use crate::shaping::{PowerEval, PowerFunction, sine_veins};

/// How the turbulence is shaped before the power function.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shaping {
    /// The turbulence as it is.
    #[default]
    Power,
    /// Sine "veins": `turb = (1 + sin(turbulence · π · 5)) · 0.5`.
    Sine,
}

/// Parameters of `basic_gas`; see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BasicGasParams {
    /// Maximum density of the gas (`parms[1]`, range 0–1 in the chapter).
    pub max_density: f32,
    /// Exponent of the power function (`parms[2]`), > 0.
    pub exponent: f32,
    /// Shaping applied to the turbulence before the power function.
    pub shaping: Shaping,
    /// Table lookup or exact `powf`.
    pub power_eval: PowerEval,
}

impl Default for BasicGasParams {
    fn default() -> Self {
        Self {
            max_density: 0.57,
            exponent: 1.0,
            shaping: Shaping::Power,
            power_eval: PowerEval::Table,
        }
    }
}

impl BasicGasParams {
    /// The parameter table (the module's table, for the validation and the schema).
    pub const KEYS: &'static [Key] = &[
        max_density_key("maximum density of the gas (parms[1]; Figure 7.1 uses 0.57)"),
        exponent_key("exponent of the power function (parms[2]): higher gives more contrast"),
        key(
            "shaping",
            Type::Choice(&["power", "sine"]),
            Range::Finite,
            "",
            "power, or sine veins (1 + sin(turb·5π)) / 2 first",
        ),
        POWER_EVAL_KEY,
    ];

    /// Checks the ranges: `max_density >= 0`, `exponent > 0`, both finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)
    }
}

/// The `basic_gas` model.
#[derive(Clone, Debug)]
pub struct BasicGas {
    power: PowerFunction,
    shaping: Shaping,
    turbulence: Turbulence,
}

impl BasicGas {
    /// The model for validated `params` over `turbulence`.
    pub fn new(params: &BasicGasParams, turbulence: Turbulence) -> Self {
        Self {
            power: PowerFunction::new(params.max_density, params.exponent, params.power_eval),
            shaping: params.shaping,
            turbulence,
        }
    }
}

impl BasicGas {
    /// The density for turbulence `turb`: the shaping, then the power function.
    #[inline]
    fn shaped(&self, turb: f32) -> f32 {
        let turb = match self.shaping {
            Shaping::Power => turb,
            Shaping::Sine => sine_veins(turb),
        };
        self.power.eval(turb)
    }
}

impl Vdf for BasicGas {
    fn density(&self, pnt: Vec3, _pnt_world: Vec3) -> f32 {
        self.shaped(self.turbulence.fast(pnt))
    }

    fn turbulence(&self) -> Option<&Turbulence> {
        Some(&self.turbulence)
    }

    fn density_of_turbulence(&self, t: f32) -> Option<f32> {
        Some(self.shaped(t))
    }

    /// The block's turbulence as one tensor product ([`Turbulence::fast_block`]), then the
    /// shaping voxel by voxel: the per-point values, bit for bit.
    fn densities(&self, block: &VoxelBlock, out: &mut [f32]) {
        let Some(axes) = block.axes() else {
            return densities_by_point(self, block, out);
        };
        let mut turb = [0.0f32; BLOCK_VOXELS];
        turbulence_block(&self.turbulence, &axes, &mut turb);
        if axes.all_inside() {
            let turb = &mut turb[..axes.len()];
            if self.shaping == Shaping::Sine {
                turb.iter_mut().for_each(|t| *t = sine_veins(*t));
            }
            self.power.eval_into(turb, out);
            return;
        }
        axes.for_each(|i, _, _, inside| {
            out[i] = if inside { self.shaped(turb[i]) } else { 0.0 };
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::{NoiseLattice, turbulence};

    #[test]
    fn density_is_the_powered_turbulence() {
        let lattice = NoiseLattice::ebert();
        let pixel = 1.0 / 64.0;
        for (exponent, shaping) in [
            (1.0, Shaping::Power),
            (2.0, Shaping::Power),
            (3.0, Shaping::Power),
            (1.0, Shaping::Sine),
        ] {
            let params = BasicGasParams {
                max_density: 0.57,
                exponent,
                shaping,
                power_eval: PowerEval::Exact,
            };
            let gas = BasicGas::new(&params, Turbulence::new(lattice.clone(), pixel));
            for p in [
                Vec3::new(0.3, 1.7, 2.2),
                Vec3::new(-5.1, 0.0, 9.9),
                Vec3::new(40.0, -3.3, 0.01),
            ] {
                let mut t = turbulence(&lattice, p, pixel) as f64;
                if shaping == Shaping::Sine {
                    t = (1.0 + (t * std::f64::consts::PI * 5.0).sin()) * 0.5;
                }
                let want = (t * 0.57).powf(exponent as f64);
                let got = gas.density(p, p) as f64;
                assert!((got - want).abs() < 1e-5, "{p}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn validation_rejects_bad_values() {
        let mut p = BasicGasParams::default();
        assert!(p.validate().is_ok());
        p.exponent = 0.0;
        assert_eq!(p.validate().unwrap_err().key, "exponent");
        p.exponent = 2.0;
        p.max_density = -0.1;
        assert_eq!(p.validate().unwrap_err().key, "max_density");
        p.max_density = f32::NAN;
        assert_eq!(p.validate().unwrap_err().key, "max_density");
    }
}
