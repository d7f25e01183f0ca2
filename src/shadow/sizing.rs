//! Shadow tables sized by their measured accuracy, everywhere in the gas and not only on
//! the whole.
//!
//! A table is a lattice of optical paths looked up trilinearly; where the gas has structure
//! finer than the lattice the interpolated path is too small inside the gas and too large
//! beside it. Averaged over the gas these errors partly cancel, so a rule that looks only
//! at the mean accepts tables that leave dark bands along self-shadow edges (fog-knot at
//! 64³: mean error 0.25 %, but 2.7 % in the 99th percentile of 8×8-pixel bins). This rule
//! looks at both.
//!
//! ## The rule
//!
//! The reference is a shadow ray marched at one density voxel a step (what
//! `--shadows traced` uses) from each of [`PROBES`] fixed pseudo-random points spread over
//! the cells that may hold density (the field's [`crate::occupancy::Occupancy`]), computed
//! once per light. Points where ρ = 0, or that a surface hides from the light (or whose
//! lookup interpolates a hidden table point), are left out: the table's surface shadows
//! are exact to one cell by design and shadow rays ignore surfaces.
//!
//! Cells are cubes of `c` density voxels. Where the light's paths are smooth, coarse
//! cells are first: [`COARSE_CANDIDATES`] (8, 4√2, 4), the coarsest accepted that passes
//! the rule below with at most [`TRACED_SHARE`] of the probes' lookups left to a shadow
//! ray by the trust marks, the search ending early where far more are ([`HOPELESS`]).
//! steam-teacup at 512: 8-voxel cells, 0.3 M points where 2-voxel cells took 9.0 M; its
//! 320×240 render 0.222 % 8×8 RMS from traced shadows where those gave 0.186 %, and 1.01 s
//! where they took 1.44 s. If every coarse candidate fails, the fine
//! search: `c` from [`CANDIDATES`] (2 down to 1/√2), the coarsest first. A table is
//! accepted when both
//! - the **mean** error, `|Σ w_i (T_table,i − T_ray,i)| / Σ w_i T_ray,i`, the relative
//!   error of the light the gas scatters in a single-scattering render seen from
//!   everywhere at once, is at most the tolerance (`render.shadow_tolerance`, 0.1 % by
//!   default), where `w_i` is the density, over the squared distance to a point light
//!   (the light the probe receives: a lamp inside dense gas lights its core most), and
//! - the **local** error, the same ratio within bins of 8³ density voxels, its RMS over the
//!   bins weighted by each bin's light `Σ ρ_i T_ray,i`, is at most [`LOCAL_FACTOR`] times
//!   the tolerance;
//!
//! else the next, finer candidate is built from the same dense copy of the density — unless
//! it gained less than a fifth on both errors ([`STALLED`]): then the coarser one is kept,
//! its error being the method's floor rather than the cells'. Below
//! a voxel, a table still gains: a trilinear lookup's zero-mean error in the path is a
//! bias in the light through the convex exponential (Jensen), about +0.2 % on the smoke
//! column's render at one cell a voxel and +0.05 % at half.
//! The probes and sums are in a fixed order, so the chosen size is the same for any number
//! of threads.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::{ShadowTable, TableBuild, march_optical_path};
use crate::field::DenseDensity;
use crate::field::{DensityField, Sample};
use crate::geometry::Occluder;
use crate::light::{Light, LightShape};

/// Points at which a table's error is measured.
pub const PROBES: u32 = 8192;

/// Cell sizes tried, in density voxels, coarsest first (a point light's finest is √2).
pub const CANDIDATES: [f32; 4] = [
    2.0,
    std::f32::consts::SQRT_2,
    1.0,
    std::f32::consts::FRAC_1_SQRT_2,
];

/// Cell sizes beyond the fine ones, in density voxels, coarsest first: tried before
/// [`CANDIDATES`], and accepted only where the render would trace at most
/// [`TRACED_SHARE`] of the probes' lookups.
pub const COARSE_CANDIDATES: [f32; 3] = [8.0, 4.0 * std::f32::consts::SQRT_2, 4.0];

/// The largest share of the probes' lookups a coarse table may leave untrusted (traced at
/// render): a traced lookup costs a shadow ray, so coarse cells are a saving only while
/// the trust marks accept nearly all of them.
pub const TRACED_SHARE: f32 = 0.02;

/// A coarse candidate leaving more than this many times [`TRACED_SHARE`] of the lookups
/// traced ends the coarse search: a √2 finer cell cuts the share by 8.6× at best on the
/// presets (steam-plain at 512: 15 % at 8 voxels, 1.75 % at 4√2, 0.25 % at 4), so the
/// next coarse one would fail too, and its build is saved.
pub const HOPELESS: f32 = 8.0;

/// The local (binned) error's bound as a multiple of the mean's: bins of 8³ voxels hold a
/// few probes each, so their ratio is far noisier than an image's 8×8-pixel bins, each
/// of which averages the light of many voxels along its rays.
pub const LOCAL_FACTOR: f32 = 10.0;

/// A finer candidate whose mean and local errors are both above this fraction of the last
/// one's ends the search with the last one.
pub const STALLED: f32 = 0.8;

/// Density voxels per bin edge of the local error.
const BIN_VOXELS: f32 = 8.0;

/// How the size of a light's table is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TableSize {
    /// This many points along the longest axis of the table's box (cubic cells).
    Fixed(u32),
    /// Cubic cells of this many density voxels (the field's step).
    Cell(f32),
    /// The coarsest of [`CANDIDATES`] whose error is under `tolerance` for extinction
    /// scale `extinction` (see the module's rule).
    Accurate {
        /// Largest relative error of the density-weighted transmittance.
        tolerance: f32,
        /// τ of the render the table is for.
        extinction: f32,
    },
}

/// A probe of the reference: where, its weight (density, and a lamp's falloff), its traced
/// transmittance, its bin.
struct Probe {
    p: Vec3,
    rho: f32,
    ray: f32,
    bin: IVec3,
    /// The view's weight of the probe's light ([`super::View`]; 1 without a view).
    seen: f32,
}

/// A table's error against the probes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TableError {
    /// The relative error of the density-weighted transmittance (the rule's mean error).
    pub mean: f32,
    /// The relative error with its sign (positive where the table lets more light through
    /// than the traced rays: a render with it is brighter), each probe weighed also as
    /// the build's [`super::View`] sees it: the estimate of that render's error in the
    /// mean (the same weights as `mean` without a view).
    pub bias: f32,
    /// The light-weighted RMS of the same ratio in bins of 8³ density voxels.
    pub local: f32,
    /// The share of the probes whose lookups a render traces: no value in the table, or a
    /// cell the trust marks do not trust.
    pub traced: f32,
    /// The probes' light as the view sees it, `Σ w_i v_i T_ray,i` (the denominator of
    /// `bias`): a light's weight when the biases of several are summed
    /// ([`ShadowTable::combined_bias`]).
    pub light: f32,
}

impl ShadowTable {
    /// The coarsest table of the module's rule.
    pub(super) fn build_accurate<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        light: &Light,
        tolerance: f32,
        extinction: f32,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        let probes = probes(field, dense, light, extinction, how);
        let step = field.step().max(1e-6);
        let passes = |e: &TableError| e.mean <= tolerance && e.local <= LOCAL_FACTOR * tolerance;
        // Coarse cells first, the coarsest that passes with few lookups traced; a candidate
        // that leaves far more traced ends the coarse search (the share falls by an order
        // of magnitude per step at best), and the fine search follows.
        for c in COARSE_CANDIDATES {
            let table = Self::build_at(field, dense, light, c * step, true, how);
            let e = table.error_at(&probes, extinction, how.occluders);
            if passes(&e) && e.traced <= TRACED_SHARE {
                return table.with_estimate(e);
            }
            if e.traced > HOPELESS * TRACED_SHARE {
                break;
            }
        }
        let mut last: Option<(ShadowTable, TableError)> = None;
        for c in CANDIDATES {
            let table = Self::build_at(field, dense, light, c * step, true, how);
            let e = table.error_at(&probes, extinction, how.occluders);
            if passes(&e) {
                return table.with_estimate(e);
            }
            // Finer cells that gain little (an error floor of the method, not of the
            // resolution, as a point light's sweep reaches) are not worth their cost.
            if let Some((previous, p)) = last.take() {
                if e.mean > STALLED * p.mean && e.local > STALLED * p.local {
                    return previous.with_estimate(p);
                }
            }
            last = Some((table, e));
        }
        match last {
            Some((table, e)) => table.with_estimate(e),
            None => Self::build_at(field, dense, light, step, true, how),
        }
    }

    fn with_estimate(self, estimate: TableError) -> ShadowTable {
        ShadowTable {
            estimate: Some(estimate),
            ..self
        }
    }

    /// This table's errors (the module's rule) against shadow rays marched at one voxel a
    /// step, for extinction `tau`.
    pub fn error<F: DensityField>(
        &self,
        field: &F,
        tau: f32,
        occluders: &dyn Occluder,
    ) -> TableError {
        let how = TableBuild {
            occluders,
            ..TableBuild::fixed(2, self.source)
        };
        let probes = probes(field, field.dense_copy().as_ref(), self.light(), tau, &how);
        self.error_at(&probes, tau, occluders)
    }

    fn error_at(&self, probes: &[Probe], tau: f32, occluders: &dyn Occluder) -> TableError {
        // Per probe: (bin, ρ·(T_table − T_ray), ρ·T_ray, its view's weight), in probe order.
        let traced = std::sync::atomic::AtomicU32::new(0);
        let mut terms: Vec<(IVec3, f64, f64, f64)> = probes
            .par_iter()
            .filter_map(|q| {
                if !occluders.is_empty() && self.in_surface_shadow(q.p) {
                    return None;
                }
                // Measured as the render looks it up: where the table has no value, or
                // does not trust its interpolation, the renderer traces the ray: no error.
                let t = self.judged_transmittance(q.p, tau).unwrap_or_else(|| {
                    traced.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    q.ray
                });
                let w = f64::from(q.rho);
                Some((
                    q.bin,
                    w * f64::from(t - q.ray),
                    w * f64::from(q.ray),
                    f64::from(q.seen),
                ))
            })
            .collect();
        let (diff, total) = terms
            .iter()
            .fold((0.0f64, 0.0f64), |(d, t), (_, a, b, _)| (d + a, t + b));
        let (seen_diff, seen_total) =
            terms.iter().fold((0.0f64, 0.0f64), |(d, t), (_, a, b, v)| {
                (d + a * v, t + b * v)
            });
        if total <= 0.0 {
            return TableError {
                mean: 0.0,
                bias: 0.0,
                local: 0.0,
                traced: 0.0,
                light: 0.0,
            };
        }
        // Bins in a fixed order (stable sort of the probe-ordered terms).
        terms.sort_by_key(|(b, _, _, _)| (b.x, b.y, b.z));
        let (mut sq, mut i) = (0.0f64, 0);
        while i < terms.len() {
            let bin = terms[i].0;
            let (mut d, mut w) = (0.0f64, 0.0f64);
            while i < terms.len() && terms[i].0 == bin {
                d += terms[i].1;
                w += terms[i].2;
                i += 1;
            }
            if w > 0.0 {
                sq += d * d / w;
            }
        }
        TableError {
            mean: (diff / total).abs() as f32,
            bias: if seen_total > 0.0 {
                (seen_diff / seen_total) as f32
            } else {
                0.0
            },
            local: (sq / total).sqrt() as f32,
            traced: traced.into_inner() as f32 / terms.len().max(1) as f32,
            light: seen_total as f32,
        }
    }
}

/// The reference at the [`PROBES`] points: each one with density and no surface between it
/// and the light, with its traced transmittance for extinction `tau`, sampled from the
/// dense copy when there is one (the same values as the field's, read faster).
fn probes<F: DensityField>(
    field: &F,
    dense: Option<&DenseDensity>,
    light: &Light,
    tau: f32,
    how: &TableBuild<'_>,
) -> Vec<Probe> {
    match dense {
        Some(d) => probes_with(field, &|| d.sampler(), light, tau, how),
        None => probes_with(field, &|| field.sampler(), light, tau, how),
    }
}

fn probes_with<F: DensityField, S: Sample>(
    field: &F,
    make: &(dyn Fn() -> S + Sync),
    light: &Light,
    tau: f32,
    how: &TableBuild<'_>,
) -> Vec<Probe> {
    let occluders = how.occluders;
    // The eye as a point "light": the gas between a probe and it dims what the view sees.
    let eye = how.view.map(|v| Light {
        name: String::new(),
        shape: LightShape::Point { position: v.eye },
        intensity: Vec3::ONE,
    });
    let bounds = field.bounds();
    if bounds.is_empty() || !bounds.is_finite() {
        return Vec::new();
    }
    let step = field.step();
    let bin = BIN_VOXELS * step.max(1e-6);
    probe_points(field)
        .par_iter()
        .map_init(make, |s, &p| {
            let rho = s.density(p);
            if rho.is_nan() || rho <= 0.0 {
                return None;
            }
            let (dir, dist) = light.toward(p);
            let reach = dist.min(bounds.size().length() * 4.0 + 1.0);
            if !occluders.is_empty() && occluders.blocks(p, p + dir * reach).is_some() {
                return None;
            }
            let path = march_optical_path(s, field.occupancy(), &bounds, p, light, step);
            // A lamp's light falls off as the inverse square of the distance: its probes
            // weigh as the light they scatter (no nearer than a voxel).
            let falloff = match light.shape {
                LightShape::Point { .. } => 1.0 / dist.max(step).powi(2),
                LightShape::Sun { .. } => 1.0,
            };
            let seen = match (&how.view, &eye) {
                (Some(v), Some(eye)) => {
                    let w = (v.weight)(p, dir);
                    if w > 0.0 {
                        let to_eye =
                            march_optical_path(s, field.occupancy(), &bounds, p, eye, step);
                        w * (-tau * to_eye).exp()
                    } else {
                        0.0
                    }
                }
                _ => 1.0,
            };
            Some(Probe {
                p,
                rho: rho * falloff,
                ray: (-tau * path).exp(),
                bin: (p / bin).floor().as_ivec3(),
                seen,
            })
        })
        .collect::<Vec<_>>()
        .into_iter()
        .flatten()
        .collect()
}

/// The sizing's [`PROBES`] points: spread over the cells where the density may be (the
/// field's occupancy), so that they land in the gas however little of its box it fills;
/// over the box when no cell is known. The same points for any number of threads.
fn probe_points<F: DensityField>(field: &F) -> Vec<Vec3> {
    let points = field.occupancy().points(PROBES, |i| (unit(i, 3), probe(i)));
    if !points.is_empty() {
        return points;
    }
    let bounds = field.bounds();
    (0..PROBES)
        .map(|i| bounds.min + bounds.size() * probe(i))
        .collect()
}

/// A fixed hash of `i` and `axis` in `[0, 1)` (SplitMix64).
fn unit(i: u32, axis: u64) -> f32 {
    let mut z = (u64::from(i) << 2 | axis).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 40) as f32 / (1u64 << 24) as f32
}

/// The `i`-th probe point in the unit cube.
fn probe(i: u32) -> Vec3 {
    Vec3::new(unit(i, 0), unit(i, 1), unit(i, 2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probes_fill_the_cube() {
        let mut octants = [0u32; 8];
        for i in 0..PROBES {
            let p = probe(i);
            assert!(p.cmpge(Vec3::ZERO).all() && p.cmplt(Vec3::ONE).all());
            let o =
                (p.x >= 0.5) as usize | ((p.y >= 0.5) as usize) << 1 | ((p.z >= 0.5) as usize) << 2;
            octants[o] += 1;
        }
        for n in octants {
            assert!(
                (n as f32 - PROBES as f32 / 8.0).abs() < PROBES as f32 / 8.0 * 0.1,
                "{octants:?}"
            );
        }
    }
}
