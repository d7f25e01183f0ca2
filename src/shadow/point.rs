//! A point light's table in the light's own perspective: lattices whose columns are rays
//! out of the light ([`Projection::Perspective`]), so that a point's optical path is the
//! running sum of the density down its own column, as a sun's is ([`super::sweep`]). No
//! value is interpolated from another column while the table is built: the shell sweep
//! this replaces continued every ray from a bilinear lookup a few shells in, and those
//! lookups, repeated along the ray, drew dark streaks from a lamp across a dense core.
//!
//! A light well outside the gas sees it within one frustum around the direction to the
//! gas's centre (its slope across at most [`MAX_FRUSTUM_SLOPE`]); a light inside it, or
//! close beside it, gets the six faces of a cube around it, each a frustum of slope 1 (a
//! cell more for the lookups at its edges), the faces the gas does not reach left out.
//! Across a face the angular spacing gives cells of the asked size at the far end of the
//! gas and finer ones nearer the light; along it the cells are of the asked size. The
//! lattice begins where the gas begins along the face (at the light when the gas is
//! around it): nothing lies before it.

use glam::{DVec3, Mat3, UVec3, Vec3};

use super::lattice::{Layout, Projection, ShadowLattice};
use super::sweep::{self, Column};
use crate::aabb::Aabb;
use crate::field::DenseDensity;
use crate::field::{DensityField, Sample};
use crate::grid::Transform;
use crate::light::Light;
use crate::progress::Progress;

/// The largest slope (`|u|`, `|v|`: tan of the angle off the axis) of a single frustum
/// holding the gas; a light that sees the gas wider than that gets a cube of faces.
pub const MAX_FRUSTUM_SLOPE: f32 = 1.5;

/// The box a point light's table must cover: the field's bounds (a point where there are
/// none).
fn base_box<F: DensityField>(field: &F) -> Aabb {
    let b = field.bounds();
    if b.is_empty() || !b.is_finite() {
        Aabb::centered(Vec3::ZERO, Vec3::splat(field.step().max(1e-3)))
    } else {
        b
    }
}

/// The size of the box the table covers.
pub(super) fn extent<F: DensityField>(field: &F) -> Vec3 {
    base_box(field).size()
}

/// One lattice of a point light's table before its blocks are chosen.
pub(super) struct FacePlan {
    projection: Projection,
    /// The projection's axes.
    axes: [Vec3; 3],
    transform: Transform,
    dims: UVec3,
}

/// The lattices of the table of a light at `position` over `field`, with cells of world
/// size `cell`.
pub(super) fn plan<F: DensityField>(field: &F, position: Vec3, cell: f32) -> Vec<FacePlan> {
    let b = base_box(field);
    let (lo, hi) = (b.min - Vec3::splat(cell), b.max + Vec3::splat(cell));
    let corners: Vec<Vec3> = (0..8)
        .map(|c| {
            Vec3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            ) - position
        })
        .collect();
    let to = b.center() - position;
    if to.length() > 0.0 {
        let axes = super::sun::frame(to.normalize());
        let mut range = [(f32::INFINITY, f32::NEG_INFINITY); 3];
        let mut ok = true;
        for q in &corners {
            let w = q.dot(axes[2]);
            if w <= 0.0 {
                ok = false;
                break;
            }
            let s = [q.dot(axes[0]) / w, q.dot(axes[1]) / w, w];
            for (r, v) in range.iter_mut().zip(s) {
                *r = (r.0.min(v), r.1.max(v));
            }
        }
        let slope = range[0]
            .0
            .abs()
            .max(range[0].1.abs())
            .max(range[1].0.abs().max(range[1].1.abs()));
        if ok && slope <= MAX_FRUSTUM_SLOPE {
            let projection = Projection::Perspective {
                apex: position,
                axes,
                face: None,
            };
            return vec![frustum(projection, axes, range, cell)];
        }
    }
    (0..6u8)
        .filter_map(|face| {
            let axes = Projection::cube_axes(face);
            let depths = corners.iter().map(|q| q.dot(axes[2]));
            let (near, far) = depths.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), d| {
                (a.min(d), b.max(d))
            });
            // A box is convex: wholly behind the face's plane, none of it is in the face.
            (far > 0.0).then(|| {
                let projection = Projection::Perspective {
                    apex: position,
                    axes,
                    face: Some(face),
                };
                let range = [(-1.0, 1.0), (-1.0, 1.0), (near.max(0.0), far)];
                frustum(projection, axes, range, cell)
            })
        })
        .collect()
}

/// A frustum lattice over face-space ranges `range` (u, v, w): spacing across `cell / w_far`
/// with one cell of margin each side, `cell` along from the range's near end.
fn frustum(projection: Projection, axes: [Vec3; 3], range: [(f32, f32); 3], cell: f32) -> FacePlan {
    let [(u0, u1), (v0, v1), (w0, w1)] = range;
    let w1 = w1.max(w0 + cell);
    let du = cell / w1;
    let n = |span: f32, d: f32, extra: u32| {
        ((span / d).ceil().max(0.0) as u32)
            .saturating_add(extra)
            .min(super::MAX_RESOLUTION * 4)
    };
    let dims = UVec3::new(n(u1 - u0, du, 3), n(v1 - v0, du, 3), n(w1 - w0, cell, 2));
    let transform = Transform::scale_translate(
        DVec3::new(f64::from(du), f64::from(du), f64::from(cell)),
        DVec3::new(f64::from(u0 - du), f64::from(v0 - du), f64::from(w0)),
    );
    FacePlan {
        projection,
        axes,
        transform,
        dims,
    }
}

/// The lattice points of the table of a light at `position` over `field` with cells of
/// world size `cell`.
pub(super) fn points<F: DensityField>(field: &F, position: Vec3, cell: f32) -> f64 {
    plan(field, position, cell)
        .iter()
        .map(|f| f.dims.as_dvec3().element_product())
        .sum()
}

/// The point-light lattices of `light` at `position` over `field` with cells of world size
/// `cell` over the blocks `coverage` (the dense copy) or the support needs, its densities
/// from samplers `make` gives (of the dense copy, or of the field) at steps of at most
/// `step`.
#[allow(clippy::too_many_arguments)]
pub(super) fn build<F: DensityField, S: Sample>(
    field: &F,
    coverage: Option<&DenseDensity>,
    make: &(dyn Fn() -> S + Sync),
    step: f32,
    light: &Light,
    position: Vec3,
    cell: f32,
    progress: &dyn Progress,
) -> Vec<ShadowLattice> {
    // World → the sampler's coordinates, affine: its linear part measured at the gas
    // (where the sampler's coordinates are small), the light's image through it.
    let (l0, a) = {
        let s = make();
        let c = base_box(field).center();
        let lc = s.local(c);
        let a = Mat3::from_cols(
            s.local(c + Vec3::X) - lc,
            s.local(c + Vec3::Y) - lc,
            s.local(c + Vec3::Z) - lc,
        );
        (lc + a * (position - c), a)
    };
    plan(field, position, cell)
        .into_iter()
        .map(|f| {
            let layout = Layout::over(field, coverage, f.projection, f.transform, f.dims);
            let blocks = layout.stored_blocks().len();
            let face = match f.projection {
                Projection::Perspective { face: Some(k), .. } => format!(" face {k}"),
                _ => String::new(),
            };
            progress.phase(
                &format!(
                    "shadow table {}{face} ({}×{}×{}, {blocks} blocks)",
                    light.name, f.dims.x, f.dims.y, f.dims.z
                ),
                blocks as u64,
            );
            let axes = f.axes;
            let (origin, spacing) = (
                f.transform.translation().as_vec3(),
                f.transform.voxel_size().as_vec3(),
            );
            let column = |i: u32, j: u32| {
                let u = origin.x + spacing.x * i as f32;
                let v = origin.y + spacing.y * j as f32;
                let d = axes[0] * u + axes[1] * v + axes[2];
                let ad = a * d;
                Column {
                    start: l0 + ad * origin.z,
                    along: ad * spacing.z,
                    length: spacing.z * d.length(),
                }
            };
            let values = sweep::columns(&layout, make, step, &column, progress);
            layout.into_lattice(false, values)
        })
        .collect()
}
