//! The chapter's shaping functions and precomputed tables ("Basic Gas Shaping").
//!
//! Turbulence is the raw material of every gas; these functions shape it: the power
//! function (with its table, `pow_table`), the sine "veins", the cosine `ramp` table and
//! the `offset` table of random numbers built by `make_tables`, and the `ease` curve that
//! `smoke_stream` uses.

use std::f64::consts::PI;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::drand48::Drand48;

/// Entries of the power table (the listing's `POW_TABLE_SIZE`; "a table size of 10,000
/// should be sufficient for producing accurate images").
pub const POW_TABLE_SIZE: usize = 10_000;
/// Entries of the cosine ramp table. The chapter never gives `RAMP_SIZE`; 200 steps keep
/// the ramp's quantisation (0.5 %) below what 8-bit images show.
pub const RAMP_SIZE: usize = 200;
/// Entries of the offset table. The chapter never gives `OFFSET_SIZE`; the listing indexes
/// it with `& (OFFSET_SIZE - 1)`, so it must be a power of two: 1024.
pub const OFFSET_SIZE: usize = 1024;
/// The seed `make_tables` gives `srand48` before filling the offset table.
pub const OFFSET_TABLE_SEED: i64 = 42;

/// How the power function `(turb · max_density)^exponent` is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PowerEval {
    /// The chapter's table of [`POW_TABLE_SIZE`] entries, indexed by truncation.
    #[default]
    Table,
    /// `powf` at every evaluation.
    Exact,
}

/// The power function of `basic_gas`: `density = (turb · max_density)^exponent`, for
/// turbulence in `[0, 2)`.
///
/// The table is built as in the listing: entry `i` is
/// `pow(i / (POW_TABLE_SIZE - 1) · max_density · 2, exponent)`, looked up at index
/// `(int)(turb · 0.5 · (POW_TABLE_SIZE - 1))`. Departure: the listing keeps one `static`
/// table filled at the first call, so a second gas with another `parms[1]` or `parms[2]`
/// silently reuses the first gas's table; here every model owns its table.
#[derive(Clone, Debug)]
pub struct PowerFunction {
    max_density: f32,
    exponent: f32,
    table: Option<Box<[f32]>>,
}

impl PowerFunction {
    /// The power function for `max_density` (`parms[1]`) and `exponent` (`parms[2]`).
    pub fn new(max_density: f32, exponent: f32, eval: PowerEval) -> Self {
        let table = match eval {
            PowerEval::Exact => None,
            PowerEval::Table => Some(
                (0..POW_TABLE_SIZE)
                    .map(|i| {
                        let x = i as f64 / (POW_TABLE_SIZE - 1) as f64 * max_density as f64 * 2.0;
                        x.powf(exponent as f64) as f32
                    })
                    .collect(),
            ),
        };
        Self {
            max_density,
            exponent,
            table,
        }
    }

    /// `(turb · max_density)^exponent`, from the table or exactly, as built.
    /// Turbulence outside `[0, 2)` is clamped to the table's ends.
    #[inline]
    pub fn eval(&self, turb: f32) -> f32 {
        match &self.table {
            Some(table) => {
                let index = (turb * (0.5 * (POW_TABLE_SIZE - 1) as f32)) as usize;
                table[index.min(POW_TABLE_SIZE - 1)]
            }
            None => self.exact(turb),
        }
    }

    /// [`eval`](Self::eval) of every `turb`, into `out`: the mode chosen once for the
    /// whole run (the per-value form's values, a loop the compiler can vectorise).
    #[inline]
    pub fn eval_into(&self, turb: &[f32], out: &mut [f32]) {
        match &self.table {
            Some(table) => {
                let table = &table[..POW_TABLE_SIZE];
                for (o, &t) in out.iter_mut().zip(turb) {
                    let index = (t * (0.5 * (POW_TABLE_SIZE - 1) as f32)) as usize;
                    *o = table[index.min(POW_TABLE_SIZE - 1)];
                }
            }
            None => {
                for (o, &t) in out.iter_mut().zip(turb) {
                    *o = self.exact(t);
                }
            }
        }
    }

    /// `(turb · max_density)^exponent` by `powf`, whatever the evaluation mode.
    #[inline]
    pub fn exact(&self, turb: f32) -> f32 {
        (turb.max(0.0) * self.max_density).powf(self.exponent)
    }

    /// The largest value for turbulence below `turb_max`: `(turb_max · max_density)^exponent`.
    pub fn upper_bound(&self, turb_max: f32) -> f32 {
        self.exact(turb_max.min(2.0))
    }
}

/// The sine "veins" shaping: `(1 + sin(turb · π · 5)) · 0.5`, in `[0, 1]`.
#[inline]
pub fn sine_veins(turb: f32) -> f32 {
    (1.0 + (turb * std::f32::consts::PI * 5.0).sin()) * 0.5
}

/// The cosine falloff table `ramp` of `make_tables`: entry `i` is
/// `(cos(i / (RAMP_SIZE - 1) · π) + 1) / 2`, from 1 down to exactly 0.
#[derive(Clone, Debug)]
pub struct RampTable {
    values: [f32; RAMP_SIZE],
}

impl Default for RampTable {
    fn default() -> Self {
        let mut values = [0.0; RAMP_SIZE];
        for (i, v) in values.iter_mut().enumerate() {
            let dist = i as f64 / (RAMP_SIZE as f64 - 1.0);
            *v = (((dist * PI).cos() + 1.0) / 2.0) as f32;
        }
        Self { values }
    }
}

impl RampTable {
    /// The entry at `index`, clamped to the last one (0).
    #[inline]
    pub fn get(&self, index: usize) -> f32 {
        self.values[index.min(RAMP_SIZE - 1)]
    }
}

/// The table of random numbers `offset` of `make_tables`: `OFFSET_SIZE` values of
/// `drand48()` after `srand48(42)`.
///
/// `make_tables` is defined with two arguments (ramp, offset) but called with one, and
/// `smoke_stream` declares `offset` as a global: the reading here is one table, filled
/// once, shared by the steam and smoke models (each builds its own copy of the same values).
#[derive(Clone, Debug)]
pub struct OffsetTable {
    values: [f32; OFFSET_SIZE],
}

impl Default for OffsetTable {
    fn default() -> Self {
        let mut rng = Drand48::seeded(OFFSET_TABLE_SEED);
        let mut values = [0.0; OFFSET_SIZE];
        for v in values.iter_mut() {
            *v = rng.next_f64() as f32;
        }
        Self { values }
    }
}

impl OffsetTable {
    /// The listing's index for a noise-space point:
    /// `(int)((pnt.x + pnt.y + pnt.z) · 100) & (OFFSET_SIZE - 1)`. The cast truncates
    /// toward zero as C does; the mask then works on the two's complement value.
    #[inline]
    pub fn index(pnt: Vec3) -> usize {
        (((pnt.x + pnt.y + pnt.z) * 100.0) as i32 & (OFFSET_SIZE as i32 - 1)) as usize
    }

    /// The random value at `index` (wrapped into the table).
    #[inline]
    pub fn get(&self, index: usize) -> f32 {
        self.values[index & (OFFSET_SIZE - 1)]
    }
}

/// The ease curve: sine ease-in until `k1`, constant speed until `k2`, sine ease-out until
/// 1, normalised so that `ease(0) = 0` and `ease(1) = 1` (Parent's ease function, which
/// `smoke_stream` calls but the chapter does not list).
///
/// `t` is clamped to `[0, 1]`; `k1` and `k2` must satisfy `0 ≤ k1 ≤ k2 ≤ 1` (they are
/// clamped into that order otherwise).
pub fn ease(t: f32, k1: f32, k2: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    let k1 = k1.clamp(0.0, 1.0);
    let k2 = k2.clamp(k1, 1.0);
    if t >= 1.0 {
        return 1.0;
    }
    let two_over_pi = std::f32::consts::FRAC_2_PI;
    let half_pi = std::f32::consts::FRAC_PI_2;
    // Total distance travelled: two quarter sine arcs and the straight part.
    let total = k1 * two_over_pi + (k2 - k1) + (1.0 - k2) * two_over_pi;
    let s = if t < k1 {
        k1 * two_over_pi * ((t / k1 * half_pi - half_pi).sin() + 1.0)
    } else if t < k2 {
        k1 * two_over_pi + (t - k1)
    } else {
        k1 * two_over_pi
            + (k2 - k1)
            + (1.0 - k2) * two_over_pi * ((t - k2) / (1.0 - k2) * half_pi).sin()
    };
    s / total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_table_error_is_bounded() {
        // Truncating turb to the table's step h = 2 / (N - 1) moves (turb·m)^e by at most
        // e·m·(2m)^(e-1)·h for e ≥ 1, and by at most (m·h)^e for e < 1 (Hölder).
        let h = 2.0 / (POW_TABLE_SIZE - 1) as f64;
        for (m, e) in [
            (0.57f32, 1.0f32),
            (0.57, 2.0),
            (0.57, 3.0),
            (0.5, 3.0),
            (0.57, 6.0),
            (0.9, 0.5),
        ] {
            let table = PowerFunction::new(m, e, PowerEval::Table);
            let exact = PowerFunction::new(m, e, PowerEval::Exact);
            let (m64, e64) = (m as f64, e as f64);
            let bound = if e >= 1.0 {
                e64 * m64 * (2.0 * m64).powf(e64 - 1.0) * h
            } else {
                (m64 * h).powf(e64)
            } + 1e-6;
            let mut worst = 0.0f64;
            for i in 0..200_000 {
                let turb = i as f32 / 200_000.0 * 1.999;
                let d = (table.eval(turb) as f64 - exact.eval(turb) as f64).abs();
                worst = worst.max(d);
            }
            assert!(worst <= bound, "m={m} e={e}: error {worst} > bound {bound}");
            // Exact evaluation is the closed form.
            let want = (1.3f64 * m64).powf(e64);
            assert!((exact.eval(1.3) as f64 - want).abs() < 1e-5 * want.max(1.0));
        }
    }

    #[test]
    fn power_table_clamps_out_of_range_turbulence() {
        let f = PowerFunction::new(0.57, 2.0, PowerEval::Table);
        assert_eq!(f.eval(-1.0), 0.0);
        let top = (2.0f64 * 0.57).powf(2.0) as f32;
        assert!((f.eval(5.0) - top).abs() < 1e-6);
    }

    #[test]
    fn sine_veins_range_and_values() {
        assert!((sine_veins(0.0) - 0.5).abs() < 1e-6);
        assert!((sine_veins(0.1) - 1.0).abs() < 1e-6); // sin(π/2)
        assert!(sine_veins(0.3).abs() < 1e-6); // sin(3π/2)
    }

    #[test]
    fn ramp_runs_from_one_to_zero_monotonically() {
        let r = RampTable::default();
        assert_eq!(r.get(0), 1.0);
        assert_eq!(r.get(RAMP_SIZE - 1), 0.0);
        assert_eq!(r.get(10 * RAMP_SIZE), 0.0);
        for i in 1..RAMP_SIZE {
            assert!(r.get(i) <= r.get(i - 1));
        }
        let mid = (RAMP_SIZE - 1) as f64 / 2.0;
        let i = mid.floor() as usize;
        let want = ((i as f64 / (RAMP_SIZE - 1) as f64 * PI).cos() + 1.0) / 2.0;
        assert!((r.get(i) as f64 - want).abs() < 1e-7);
    }

    #[test]
    fn offset_table_is_srand48_42() {
        let o = OffsetTable::default();
        // glibc: srand48(42); drand48() → 0.744525000061007, 0.342701478718908.
        assert!((o.get(0) as f64 - 0.744525000061007).abs() < 1e-7);
        assert!((o.get(1) as f64 - 0.342701478718908).abs() < 1e-7);
        assert_eq!(o.get(OFFSET_SIZE), o.get(0));
        assert_eq!(OffsetTable::index(Vec3::new(0.01, 0.02, 0.0)), 3);
        // Negative sums wrap like C's two's complement mask: (int)(-0.05 * 100) = -5 → 1019.
        assert_eq!(
            OffsetTable::index(Vec3::new(-0.05, 0.0, 0.0)),
            OFFSET_SIZE - 5
        );
    }

    #[test]
    fn ease_ends_and_shape() {
        for (k1, k2) in [
            (0.5, 0.5),
            (0.001, 0.999),
            (0.5, 0.999),
            (0.2, 0.6),
            (0.0, 1.0),
        ] {
            assert_eq!(ease(0.0, k1, k2), 0.0);
            assert_eq!(ease(1.0, k1, k2), 1.0);
            let mut last = 0.0;
            for i in 1..=1000 {
                let v = ease(i as f32 / 1000.0, k1, k2);
                assert!(v >= last - 1e-6, "ease not monotone for k1={k1} k2={k2}");
                last = v;
            }
        }
        // k1 = k2 = 0.5: a pure sine ease, (1 - cos(πt)) / 2.
        for t in [0.1f32, 0.25, 0.4, 0.6, 0.9] {
            let want = (1.0 - (std::f32::consts::PI * t).cos()) / 2.0;
            assert!((ease(t, 0.5, 0.5) - want).abs() < 1e-5, "t={t}");
        }
        // Constant speed in the middle: equal steps between k1 and k2.
        let a = ease(0.3, 0.2, 0.6) - ease(0.25, 0.2, 0.6);
        let b = ease(0.5, 0.2, 0.6) - ease(0.45, 0.2, 0.6);
        assert!((a - b).abs() < 1e-6);
        assert_eq!(ease(-3.0, 0.5, 0.5), 0.0);
        assert_eq!(ease(7.0, 0.5, 0.5), 1.0);
    }
}
