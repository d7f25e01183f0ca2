//! A sun's table in light space: a lattice whose third axis runs along the light's
//! direction of travel, so that a point's optical path is the running sum of the density
//! down its own column (Kajiya's table for a light at infinity, laid along the light
//! rather than along a grid axis). No value is interpolated from another column while the
//! table is built, so the path field is not blurred (an axis-aligned sweep re-interpolates
//! at every few planes, and through the convex exponential that blur darkens dense gas).
//!
//! The lattice spans the support's box in light space plus one cell; only the blocks
//! the support reaches are computed and stored, by the sweep of [`super::sweep`].

use glam::{DMat3, DVec3, UVec3, Vec3};

use super::lattice::{Layout, Projection, ShadowLattice};
use super::sweep::{self, Column};
use crate::aabb::Aabb;
use crate::field::DenseDensity;
use crate::field::{DensityField, Sample};
use crate::grid::Transform;
use crate::light::Light;
use crate::progress::Progress;

/// The light-space frame of a sun travelling along unit `w`: two unit axes across the
/// light and `w`, a right-handed orthonormal basis, the same for the same `w`.
pub(super) fn frame(w: Vec3) -> [Vec3; 3] {
    let w = w.normalize_or(Vec3::NEG_Y);
    let a = w.abs();
    let helper = if a.x <= a.y && a.x <= a.z {
        Vec3::X
    } else if a.y <= a.z {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let e1 = w.cross(helper).normalize();
    let e2 = w.cross(e1);
    [e1, e2, w]
}

/// The support's box in light space (min, max).
fn light_box<F: DensityField>(field: &F, w: Vec3) -> Option<(Vec3, Vec3)> {
    let [e1, e2, w] = frame(w);
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    field.support(&mut |b: Aabb| {
        for c in 0..8 {
            let p = Vec3::new(
                if c & 1 == 0 { b.min.x } else { b.max.x },
                if c & 2 == 0 { b.min.y } else { b.max.y },
                if c & 4 == 0 { b.min.z } else { b.max.z },
            );
            let q = Vec3::new(p.dot(e1), p.dot(e2), p.dot(w));
            lo = lo.min(q);
            hi = hi.max(q);
        }
    });
    (lo.is_finite() && hi.is_finite() && lo.cmple(hi).all()).then_some((lo, hi))
}

/// The size of the support's box in light space (a point where there is no support).
pub(super) fn extent<F: DensityField>(field: &F, w: Vec3) -> Vec3 {
    light_box(field, w).map_or(Vec3::splat(field.step().max(1e-3)), |(lo, hi)| hi - lo)
}

/// The sun lattice of `light` (travelling along `w`) over `field` with cubic cells of
/// world size `cell` over the blocks `coverage` (the dense copy) or the support needs, its
/// densities from samplers `make` gives (of the dense copy, or of the field) at steps of
/// at most `step`.
#[allow(clippy::too_many_arguments)]
pub(super) fn build<F: DensityField, S: Sample>(
    field: &F,
    coverage: Option<&DenseDensity>,
    make: &(dyn Fn() -> S + Sync),
    step: f32,
    light: &Light,
    w: Vec3,
    cell: f32,
    progress: &dyn Progress,
) -> ShadowLattice {
    let [e1, e2, w] = frame(w);
    let (lo, hi) = light_box(field, w).unwrap_or((Vec3::ZERO, Vec3::ZERO));
    // One cell of margin on each side; the lattice is at least 2 points per axis.
    let origin_l = lo - Vec3::splat(cell);
    let dims = (((hi - lo) / cell).ceil().as_uvec3() + UVec3::splat(3))
        .min(UVec3::splat(super::MAX_RESOLUTION * 4));
    let linear = DMat3::from_cols(
        e1.as_dvec3() * f64::from(cell),
        e2.as_dvec3() * f64::from(cell),
        w.as_dvec3() * f64::from(cell),
    );
    let translation: DVec3 = (e1 * origin_l.x + e2 * origin_l.y + w * origin_l.z).as_dvec3();
    let transform = Transform::affine(linear, translation);
    let layout = Layout::over(field, coverage, Projection::Affine, transform, dims);
    let blocks = layout.stored_blocks().len();
    progress.phase(
        &format!(
            "shadow table {} ({}×{}×{}, {} blocks)",
            light.name, dims.x, dims.y, dims.z, blocks
        ),
        blocks as u64,
    );
    // Table index → the sampler's coordinates: one affine map, in f32.
    let (base, to_local) = {
        let s = make();
        let at = |ijk: Vec3| s.local(transform.index_to_world(ijk.as_dvec3()).as_vec3());
        let base = at(Vec3::ZERO);
        (
            base,
            glam::Mat3::from_cols(at(Vec3::X) - base, at(Vec3::Y) - base, at(Vec3::Z) - base),
        )
    };
    let column = |i: u32, j: u32| Column {
        start: base + to_local * Vec3::new(i as f32, j as f32, 0.0),
        along: to_local.z_axis,
        length: cell,
    };
    let values = sweep::columns(&layout, make, step, &column, progress);
    layout.into_lattice(true, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_is_orthonormal_and_right_handed() {
        for w in [
            Vec3::NEG_Y,
            Vec3::new(0.6, -0.5, 0.4).normalize(),
            Vec3::X,
            Vec3::new(-0.2, 0.1, -0.97).normalize(),
        ] {
            let [a, b, c] = frame(w);
            assert!((c - w).length() < 1e-6);
            for (u, v) in [(a, b), (b, c), (a, c)] {
                assert!(u.dot(v).abs() < 1e-6);
            }
            assert!((a.cross(b) - c).length() < 1e-5);
        }
    }
}
