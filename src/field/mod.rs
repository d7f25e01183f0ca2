//! Density fields in world space: what shadow tables and the renderer integrate. A field
//! is either a baked grid, sampled trilinearly, or the procedural model itself (the
//! chapter's original way, and a check on the bake).

use glam::Vec3;

use crate::aabb::Aabb;
use glam::IVec3;

use crate::grid::{BoxSampler, DenseVoxels, Grid, LEAF_DIM, Node};
mod dense;

use crate::occupancy::Occupancy;
use crate::solid_space::GasObject;
pub use dense::{DenseDensity, DenseSampler, MAX_CELLS as MAX_DENSE_CELLS};

/// Something that gives densities at world points, with state (a leaf cache) of its own.
pub trait Sample {
    /// The density at `p`.
    fn density(&mut self, p: Vec3) -> f32;

    /// The sampler's own coordinates of world point `p`: an affine image of world space
    /// (index space for a grid), so that a ray's points can be stepped there with one
    /// transform per ray rather than one per sample.
    #[inline]
    fn local(&self, p: Vec3) -> Vec3 {
        p
    }

    /// The density at local point `x` ([`local`](Self::local)).
    #[inline]
    fn density_local(&mut self, x: Vec3) -> f32 {
        self.density(x)
    }

    /// `∫ρ ds` along the world segment `a → b` by the midpoint rule, in steps of at most
    /// `step` (world units): the samples are taken in local coordinates, the endpoints
    /// transformed once.
    #[inline]
    fn integrate(&mut self, a: Vec3, b: Vec3, step: f32) -> f32 {
        let length = a.distance(b);
        if length <= 0.0 || !length.is_finite() {
            return 0.0;
        }
        let n = (length / step).ceil().clamp(1.0, 1e6) as u32;
        let (la, lb) = (self.local(a), self.local(b));
        let d = (lb - la) / n as f32;
        let start = la + d * 0.5;
        let mut sum = 0.0;
        for i in 0..n {
            sum += self.density_local(start + d * i as f32);
        }
        sum * (length / n as f32)
    }
}

/// A density over world space, zero outside [`bounds`](Self::bounds).
pub trait DensityField: Sync {
    /// A sampler: one per thread.
    type Sampler<'a>: Sample
    where
        Self: 'a;

    /// A new sampler.
    fn sampler(&self) -> Self::Sampler<'_>;

    /// A box outside which the density is 0 (empty when there is none).
    fn bounds(&self) -> Aabb;

    /// The field's natural sampling step in world units (one voxel).
    fn step(&self) -> f32;

    /// Where density may be: segments and rays through empty cells are skipped without
    /// sampling.
    fn occupancy(&self) -> &Occupancy;

    /// A copy of the field on its own lattice, when it has one that is cheap to copy (a
    /// grid's voxels, up to [`MAX_DENSE_CELLS`]); `None`: sample the field itself.
    fn dense_copy(&self) -> Option<DenseDensity> {
        None
    }

    /// Calls `f` with world boxes that together hold every point where the density (as
    /// sampled, its filter's reach included) may be non-zero: a grid's leaves and tiles,
    /// a model's occupied cells.
    fn support(&self, f: &mut dyn FnMut(Aabb)) {
        self.occupancy().each_box(f);
    }
}

/// A baked grid as a field.
pub struct GridField<'a> {
    grid: &'a Grid,
    bounds: Aabb,
    step: f32,
    occupancy: std::borrow::Cow<'a, Occupancy>,
    /// A dense copy of the grid's voxels its samplers read ([`GridField::with_dense`]).
    dense: Option<&'a DenseVoxels>,
}

impl<'a> GridField<'a> {
    /// The field of `grid`: its active voxels' box, widened by one voxel for the
    /// interpolation's reach.
    pub fn new(grid: &'a Grid) -> Self {
        Self::with(grid, std::borrow::Cow::Owned(Occupancy::from_grid(grid)))
    }

    /// The field of `grid` with its occupancy made once already (a render job builds its
    /// tables and renders through the same one).
    pub fn with_occupancy(grid: &'a Grid, occupancy: &'a Occupancy) -> Self {
        Self::with(grid, std::borrow::Cow::Borrowed(occupancy))
    }

    fn with(grid: &'a Grid, occupancy: std::borrow::Cow<'a, Occupancy>) -> Self {
        let step = grid.transform.voxel_size().min_element() as f32;
        let bounds = match grid.tree.active_bbox() {
            Some((lo, hi)) => {
                let (a, b) = grid
                    .transform
                    .world_bounds(lo - glam::IVec3::ONE, hi + glam::IVec3::ONE);
                Aabb::new(a.as_vec3(), b.as_vec3())
            }
            None => Aabb::new(Vec3::ONE, Vec3::ZERO),
        };
        Self {
            grid,
            bounds,
            step,
            occupancy,
            dense: None,
        }
    }

    /// The field sampled through `dense`, a copy of the grid's voxels
    /// ([`DenseVoxels::of_tree`]): the same densities, bit for bit, at a few array reads a
    /// sample (a render's traced shadows and view march).
    pub fn with_dense(self, dense: Option<&'a DenseVoxels>) -> Self {
        Self { dense, ..self }
    }
}

impl Sample for BoxSampler<'_> {
    #[inline]
    fn density(&mut self, p: Vec3) -> f32 {
        self.sample_world(p)
    }

    #[inline]
    fn local(&self, p: Vec3) -> Vec3 {
        self.to_index(p)
    }

    #[inline]
    fn density_local(&mut self, x: Vec3) -> f32 {
        self.sample_index(x)
    }
}

impl DensityField for GridField<'_> {
    type Sampler<'b>
        = BoxSampler<'b>
    where
        Self: 'b;

    fn sampler(&self) -> BoxSampler<'_> {
        match self.dense {
            Some(d) => BoxSampler::with_dense(&self.grid.tree, &self.grid.transform, d),
            None => BoxSampler::new(&self.grid.tree, &self.grid.transform),
        }
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn step(&self) -> f32 {
        self.step
    }

    fn occupancy(&self) -> &Occupancy {
        &self.occupancy
    }

    /// The grid's voxels over its active box and one voxel of margin, unless that is more
    /// than [`dense::MAX_CELLS`].
    fn dense_copy(&self) -> Option<DenseDensity> {
        let voxels = DenseVoxels::of_tree(&self.grid.tree, dense::MAX_CELLS)?;
        let (first, dims) = (voxels.first(), voxels.dims());
        let t = &self.grid.transform;
        let inverse = t.linear().inverse();
        let linear = inverse.as_mat3();
        let translation = (-(inverse * t.translation()) - first.as_dvec3()).as_vec3();
        let step = t.voxel_size().min_element() as f32;
        DenseDensity::from_parts(linear, translation, step, dims, voxels.into_values())
    }

    fn support(&self, f: &mut dyn FnMut(Aabb)) {
        let t = &self.grid.transform;
        let mut emit = |lo: IVec3, hi: IVec3| {
            // One voxel more on each side: the trilinear filter's reach.
            let (a, b) = t.world_bounds(lo - IVec3::ONE, hi + IVec3::ONE);
            f(Aabb::new(a.as_vec3(), b.as_vec3()));
        };
        self.grid.tree.visit_leaves(&mut |leaf| {
            emit(leaf.origin(), leaf.origin() + IVec3::splat(LEAF_DIM - 1))
        });
        self.grid
            .tree
            .visit_active_tiles(&mut |o, log2, _| emit(o, o + IVec3::splat((1i32 << log2) - 1)));
    }
}

/// The procedural model as a field, sampled at a given step.
pub struct ModelField<'a> {
    gas: &'a GasObject,
    step: f32,
    occupancy: std::borrow::Cow<'a, Occupancy>,
}

impl<'a> ModelField<'a> {
    /// The model `gas`, whose natural step is `step` (the bake's voxel size).
    pub fn new(gas: &'a GasObject, step: f32) -> Self {
        let occupancy = std::borrow::Cow::Owned(Occupancy::from_model(gas, step));
        Self {
            gas,
            step,
            occupancy,
        }
    }

    /// The field of `gas` with its occupancy made once already.
    pub fn with_occupancy(gas: &'a GasObject, step: f32, occupancy: &'a Occupancy) -> Self {
        Self {
            gas,
            step,
            occupancy: std::borrow::Cow::Borrowed(occupancy),
        }
    }
}

/// Samples a model directly.
pub struct ModelSampler<'a>(&'a GasObject);

impl Sample for ModelSampler<'_> {
    #[inline]
    fn density(&mut self, p: Vec3) -> f32 {
        self.0.density(p)
    }
}

impl DensityField for ModelField<'_> {
    type Sampler<'b>
        = ModelSampler<'b>
    where
        Self: 'b;

    fn sampler(&self) -> ModelSampler<'_> {
        ModelSampler(self.gas)
    }

    fn bounds(&self) -> Aabb {
        self.gas.bounds()
    }

    fn step(&self) -> f32 {
        self.step
    }

    fn occupancy(&self) -> &Occupancy {
        &self.occupancy
    }
}

/// `∫ρ ds` along the segment `a → b`, by the midpoint rule with steps of at most `step`
/// ([`Sample::integrate`]).
#[inline]
pub fn integrate_segment(s: &mut impl Sample, a: Vec3, b: Vec3, step: f32) -> f32 {
    s.integrate(a, b, step)
}

/// The parametric range `[t0, t1]` (t ≥ 0) in which the ray `o + t·d` lies inside `b`.
pub fn ray_box(o: Vec3, d: Vec3, b: &Aabb) -> Option<(f32, f32)> {
    if b.is_empty() {
        return None;
    }
    let inv = d.recip();
    let ta = (b.min - o) * inv;
    let tb = (b.max - o) * inv;
    let lo = ta.min(tb);
    let hi = ta.max(tb);
    // NaN (0·∞ where d has a zero component and o lies on a face) counts as unbounded.
    let pick = |v: f32, fallback: f32| if v.is_nan() { fallback } else { v };
    let t0 = pick(lo.x, f32::NEG_INFINITY)
        .max(pick(lo.y, f32::NEG_INFINITY))
        .max(pick(lo.z, f32::NEG_INFINITY))
        .max(0.0);
    let t1 = pick(hi.x, f32::INFINITY)
        .min(pick(hi.y, f32::INFINITY))
        .min(pick(hi.z, f32::INFINITY));
    (t0 <= t1).then_some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Ramp;
    impl Sample for Ramp {
        fn density(&mut self, p: Vec3) -> f32 {
            p.x
        }
    }

    #[test]
    fn segment_integral_and_ray_box() {
        // ∫_0^2 x dx = 2, exact for a linear density under the midpoint rule.
        let v = integrate_segment(&mut Ramp, Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), 0.3);
        assert!((v - 2.0).abs() < 1e-5);
        assert_eq!(integrate_segment(&mut Ramp, Vec3::ONE, Vec3::ONE, 0.1), 0.0);
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert_eq!(
            ray_box(Vec3::new(-1.0, 0.5, 0.5), Vec3::X, &b),
            Some((1.0, 2.0))
        );
        assert_eq!(ray_box(Vec3::splat(0.5), Vec3::Y, &b), Some((0.0, 0.5)));
        assert_eq!(ray_box(Vec3::new(-1.0, 2.0, 0.5), Vec3::X, &b), None);
        assert_eq!(ray_box(Vec3::new(2.0, 0.5, 0.5), Vec3::X, &b), None);
    }
}
