//! Shadow tables sized by accuracy rather than by a fixed 64³.
//!
//! A table is a lattice of optical paths looked up trilinearly; where the gas has structure
//! finer than the lattice (the smoke column is 2½ cells of a 64³ table across) the
//! interpolated path is too small inside the gas and too large beside it, and the render's
//! light is off by a few per cent (+2.1 % on the smoke column at 64³). The error falls
//! with the table's spacing (+0.8 % at 96³, +0.4 % at 128³, +0.25 % at 192³), so the size
//! can be chosen by measuring it.
//!
//! ## The rule
//!
//! Start at [`START_RESOLUTION`] points per axis. Measure the table's error at
//! [`PROBES`] fixed pseudo-random points spread over the cells that may hold density (the
//! field's [`crate::occupancy::Occupancy`]: the gas's own support, not its whole box, so
//! the estimate is not a few hundred points of smoke among thousands of empty ones): at
//! each point with density ρ > 0
//! that no surface hides from the light, the table's transmittance `e^{−τ·table(p)}`
//! against the transmittance of a shadow ray marched from `p` at one voxel a step (what
//! `--shadows traced` uses). The error is the density-weighted mean difference relative to
//! the density-weighted mean transmittance,
//!
//! `|Σ ρ_i (T_table,i − T_ray,i)| / Σ ρ_i T_ray,i`,
//!
//! Points in a surface's shadow, or next to one (a table point the lookup interpolates is
//! hidden), are left out: the table's surface shadows are exact to one cell by design
//! ([`ShadowTable::build`]) and shadow rays ignore surfaces, so there the two
//! differ by what they model, not by the table's resolution.
//!
//! which is the relative error of the light the gas scatters from that light in a
//! single-scattering render seen from everywhere at once. While it exceeds the tolerance
//! (`render.shadow_tolerance`, 0.1 % by default, so that renders land within 0.5 % of
//! traced shadows), the resolution grows by half, up to [`MAX_AUTO_RESOLUTION`] and to
//! no finer than one point a density voxel along the longest axis. The
//! probes and the sums are in a fixed order, so the chosen size is the same for any number
//! of threads.

use glam::Vec3;
use rayon::prelude::*;

use super::{ShadowTable, TableBuild, march_optical_path};
use crate::field::{DensityField, Sample};
use crate::geometry::Occluder;
use crate::light::Light;
pub use crate::limits::{
    AUTO_SHADOW_RESOLUTION_MAX as MAX_AUTO_RESOLUTION,
    AUTO_SHADOW_RESOLUTION_START as START_RESOLUTION,
};

/// Points at which a table's error is measured.
pub const PROBES: u32 = 8192;

/// How the points per axis of a light's table are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TableSize {
    /// This many points per axis.
    Fixed(u32),
    /// As few as keep the error under `tolerance` for extinction scale `extinction`
    /// (see the module's rule).
    Accurate {
        /// Largest relative error of the density-weighted transmittance.
        tolerance: f32,
        /// τ of the render the table is for.
        extinction: f32,
    },
}

impl ShadowTable {
    /// The smallest table of the module's rule: from [`START_RESOLUTION`] growing by half
    /// until its error is under `tolerance` at extinction `extinction`.
    pub(super) fn build_accurate<F: DensityField>(
        field: &F,
        light: &Light,
        tolerance: f32,
        extinction: f32,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        let cap = finest_useful(field);
        let mut n = START_RESOLUTION.min(cap);
        loop {
            let table = Self::build_at(field, light, n, how);
            let error = table.error(field, extinction, how.occluders);
            if error <= tolerance || n >= cap {
                return table;
            }
            n = (n + n.div_ceil(2)).min(cap);
        }
    }

    /// The relative error of the density-weighted transmittance of this table against
    /// shadow rays marched at one voxel a step (the module's rule), for extinction `tau`.
    pub fn error<F: DensityField>(&self, field: &F, tau: f32, occluders: &dyn Occluder) -> f32 {
        let bounds = field.bounds();
        if bounds.is_empty() || !bounds.is_finite() {
            return 0.0;
        }
        let step = field.step();
        let light = self.light();
        let points = probe_points(field);
        let terms: Vec<(f64, f64)> = points
            .par_iter()
            .map_init(
                || field.sampler(),
                |s, &p| {
                    let rho = s.density(p);
                    if rho.is_nan() || rho <= 0.0 {
                        return (0.0, 0.0);
                    }
                    let (dir, dist) = light.toward(p);
                    let reach = dist.min(bounds.size().length() * 4.0 + 1.0);
                    if !occluders.is_empty()
                        && (occluders.blocks(p, p + dir * reach).is_some()
                            || self.in_surface_shadow(p))
                    {
                        return (0.0, 0.0);
                    }
                    let ray = (-tau * march_optical_path(s, p, light, &bounds, step)).exp();
                    let table = self.transmittance(p, tau);
                    let w = f64::from(rho);
                    (w * f64::from(table - ray), w * f64::from(ray))
                },
            )
            .collect();
        let (diff, total) = terms
            .iter()
            .fold((0.0f64, 0.0f64), |(d, t), (a, b)| (d + a, t + b));
        if total <= 0.0 {
            0.0
        } else {
            (diff / total).abs() as f32
        }
    }
}

/// The most points per axis worth having over `field`: one a voxel along the longest axis
/// of its bounds (and the cell or two the table adds around them), within
/// [`START_RESOLUTION`]..=[`MAX_AUTO_RESOLUTION`]. Finer cells than the density's own
/// resolve nothing more.
fn finest_useful<F: DensityField>(field: &F) -> u32 {
    let voxels = field.bounds().size().max_element() / field.step().max(f32::MIN_POSITIVE);
    let n = if voxels.is_finite() {
        voxels.ceil() as u32 + 3
    } else {
        MAX_AUTO_RESOLUTION
    };
    n.clamp(START_RESOLUTION, MAX_AUTO_RESOLUTION)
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
