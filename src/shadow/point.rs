//! A point light's table: an axis-aligned lattice swept shell by shell outward from the
//! light (see the module [`super`]): the value at a point is the value where its ray to
//! the light crosses the shell [`SWEEP_STRIDE`] shells in (bilinear on a plane of points
//! of that shell, computed already) plus the integral over that segment, sampled at one
//! density step from the dense copy. The lattice is shifted so that the light sits on a
//! lattice point (the value there is 0). Every point of the lattice's box is swept (a
//! point's value depends on points toward the light, wherever the gas is); only the
//! blocks the support reaches are kept.

use glam::{DMat3, DVec3, I64Vec3, UVec3, Vec3};
use rayon::prelude::*;

use super::{Layout, SWEEP_STRIDE, ShadowTable, exit_integral, other_axes};
use crate::aabb::Aabb;
use crate::field::DenseDensity;
use crate::field::{DensityField, Sample};
use crate::grid::{LEAF_DIM, LEAF_SIZE, Transform};
use crate::light::Light;
use crate::progress::Progress;

/// The box a point light's lattice covers: the field's bounds (a point where there are
/// none).
fn base_box<F: DensityField>(field: &F) -> Aabb {
    let b = field.bounds();
    if b.is_empty() || !b.is_finite() {
        Aabb::centered(Vec3::ZERO, Vec3::splat(field.step().max(1e-3)))
    } else {
        b
    }
}

/// The size of the lattice's box.
pub(super) fn extent<F: DensityField>(field: &F) -> Vec3 {
    base_box(field).size()
}

/// The working lattice of a sweep: every point's value, x slowest.
struct Lattice {
    origin: Vec3,
    cell: f32,
    dims: UVec3,
    values: Vec<f32>,
}

impl Lattice {
    #[inline]
    fn index(&self, ijk: UVec3) -> usize {
        ((ijk.x as usize * self.dims.y as usize) + ijk.y as usize) * self.dims.z as usize
            + ijk.z as usize
    }

    #[inline]
    fn point(&self, ijk: UVec3) -> Vec3 {
        self.origin + ijk.as_vec3() * self.cell
    }

    /// Bilinear value on the plane `axis = plane` at the other two coordinates `(b, c)`.
    #[inline]
    fn bilinear_on_plane(&self, axis: usize, plane: u32, b: f32, c: f32) -> f32 {
        let (ab, ac) = other_axes(axis);
        let (nb, nc) = (self.dims[ab], self.dims[ac]);
        let b = b.clamp(0.0, (nb - 1) as f32);
        let c = c.clamp(0.0, (nc - 1) as f32);
        let b0 = (b as u32).min(nb.saturating_sub(2));
        let c0 = (c as u32).min(nc.saturating_sub(2));
        let (tb, tc) = (b - b0 as f32, c - c0 as f32);
        let at = |db: u32, dc: u32| {
            let mut ijk = UVec3::ZERO;
            ijk[axis] = plane;
            ijk[ab] = (b0 + db).min(nb - 1);
            ijk[ac] = (c0 + dc).min(nc - 1);
            self.values[self.index(ijk)]
        };
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        lerp(
            lerp(at(0, 0), at(0, 1), tc),
            lerp(at(1, 0), at(1, 1), tc),
            tb,
        )
    }

    /// The value at `ijk` on shell `s` around the light at lattice point `l`.
    fn value_at(
        &self,
        sampler: &mut impl Sample,
        ijk: UVec3,
        (l, s): (I64Vec3, i64),
        light: Vec3,
        step: f32,
    ) -> f32 {
        if s == 0 {
            return 0.0;
        }
        let p = self.point(ijk);
        let rel = ijk.as_i64vec3() - l;
        let axis = rel.abs().max_position();
        let (ab, ac) = other_axes(axis);
        // Where the segment to the light crosses shell s − k (k = SWEEP_STRIDE, or s near
        // the light): on the plane axis = l ± (s − k), whose corners lie on that shell.
        let k = s.min(SWEEP_STRIDE as i64);
        // In f64: the light may lie far outside the table, where f32 index coordinates
        // would no longer tell neighbouring planes apart.
        let f = (s - k) as f64 / s as f64;
        let q_idx = l.as_dvec3() + rel.as_dvec3() * f;
        let top = (self.dims - UVec3::ONE).as_dvec3();
        let plane = l[axis] + rel[axis].signum() * (s - k);
        let inside = q_idx.cmpge(DVec3::ZERO).all()
            && q_idx.cmple(top).all()
            && (0..=self.dims[axis] as i64 - 1).contains(&plane);
        if inside {
            let q_idx = q_idx.as_vec3();
            let q = self.origin + q_idx * self.cell;
            self.bilinear_on_plane(axis, plane as u32, q_idx[ab], q_idx[ac])
                + sampler.integrate(p, q, step)
        } else {
            // The segment leaves the (convex) lattice before the next shell: nothing is
            // beyond.
            let d = light - p;
            let dist = d.length();
            let b = Aabb::new(self.origin, self.point(self.dims - UVec3::ONE));
            exit_integral(sampler, p, d / dist, dist, &b, step)
        }
    }
}

/// The point-light table of `light` at `position` over `field` with cubic cells of world
/// size `cell` over the blocks `coverage` (the dense copy) or the support needs, its
/// densities from samplers `make` gives (of the dense copy, or of the
/// field) at steps of `step`.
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
) -> ShadowTable {
    let base = base_box(field);
    let extended = Aabb::new(base.min - Vec3::splat(cell), base.max + Vec3::splat(cell));
    // One cell more than the box needs, so the lattice can shift to hold the light.
    let dims = (((extended.size() / cell).ceil()).as_uvec3() + UVec3::splat(2))
        .min(UVec3::splat(super::MAX_RESOLUTION));
    let k = ((position - extended.min) / cell).ceil();
    let origin = position - k * cell;
    let n = dims.x as usize * dims.y as usize * dims.z as usize;
    let mut lattice = Lattice {
        origin,
        cell,
        dims,
        values: vec![0.0; n],
    };
    progress.phase(
        &format!(
            "shadow table {} ({}×{}×{})",
            light.name, dims.x, dims.y, dims.z
        ),
        n as u64,
    );
    let l = ((position - origin) / cell).round().as_i64vec3();
    let hi = (dims - UVec3::ONE).as_i64vec3();
    // Chebyshev distances from the light to the nearest and farthest lattice points.
    let below = (-l).max(I64Vec3::ZERO);
    let above = (l - hi).max(I64Vec3::ZERO);
    let s_min = below.max(above).max_element();
    let s_max = l.abs().max((hi - l).abs()).max_element();
    let mut points: Vec<UVec3> = Vec::new();
    let mut values: Vec<f32> = Vec::new();
    for s in s_min..=s_max {
        shell_points(l, s, hi, &mut points);
        progress.advance(points.len() as u64);
        if points.is_empty() {
            continue;
        }
        let this = &lattice;
        values.clear();
        values.par_extend(points.par_iter().map_init(make, |sampler, &ijk| {
            this.value_at(sampler, ijk, (l, s), position, step)
        }));
        for (ijk, v) in points.iter().zip(&values) {
            let idx = lattice.index(*ijk);
            lattice.values[idx] = *v;
        }
    }
    let linear = DMat3::from_diagonal(DVec3::splat(f64::from(cell)));
    let transform = Transform::affine(linear, origin.as_dvec3());
    let layout = Layout::over(field, coverage, transform, dims);
    let blocks: Vec<[f32; LEAF_SIZE]> = layout
        .stored_blocks()
        .par_iter()
        .map(|b| {
            let o = *b * LEAF_DIM as u32;
            let mut out = [0.0f32; LEAF_SIZE];
            for (n, v) in out.iter_mut().enumerate() {
                let ijk = o + super::local_coord(n);
                if ijk.cmplt(dims).all() {
                    *v = lattice.values[lattice.index(ijk)];
                }
            }
            out
        })
        .collect();
    ShadowTable::from_layout(light, layout, blocks)
}

/// The table points at Chebyshev distance exactly `s` from lattice point `l`, within
/// `0..=hi`, each once (a point on an edge or corner of the shell goes with its first axis).
fn shell_points(l: I64Vec3, s: i64, hi: I64Vec3, out: &mut Vec<UVec3>) {
    out.clear();
    if s == 0 {
        if l.cmpge(glam::I64Vec3::ZERO).all() && l.cmple(hi).all() {
            out.push(l.as_uvec3());
        }
        return;
    }
    for axis in 0..3 {
        let (ab, ac) = other_axes(axis);
        for sign in [-1i64, 1] {
            let a = l[axis] + sign * s;
            if a < 0 || a > hi[axis] {
                continue;
            }
            // Axes before `axis` must be strictly inside the shell, axes after may touch it.
            let range = |b: usize| {
                let r = if b < axis { s - 1 } else { s };
                ((l[b] - r).max(0), (l[b] + r).min(hi[b]))
            };
            let (b0, b1) = range(ab);
            let (c0, c1) = range(ac);
            for b in b0..=b1 {
                for c in c0..=c1 {
                    let mut ijk = [0i64; 3];
                    ijk[axis] = a;
                    ijk[ab] = b;
                    ijk[ac] = c;
                    out.push(UVec3::new(ijk[0] as u32, ijk[1] as u32, ijk[2] as u32));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shells_cover_every_point_once() {
        for l in [
            I64Vec3::new(3, 4, 5),
            I64Vec3::new(-3, 2, 9),
            I64Vec3::new(0, 0, 0),
        ] {
            let hi = I64Vec3::new(7, 6, 8);
            let mut seen = std::collections::HashSet::new();
            let mut pts = Vec::new();
            for s in 0..=20 {
                shell_points(l, s, hi, &mut pts);
                for p in &pts {
                    let d = (p.as_i64vec3() - l).abs().max_element();
                    assert_eq!(d, s);
                    assert!(seen.insert(*p), "{p} twice");
                }
            }
            assert_eq!(seen.len(), 8 * 7 * 9);
        }
    }
}
