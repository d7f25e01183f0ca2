//! Shadow tables ("Volumetric Shadowing"): for each light, the summed density between
//! points of a lattice and the light, computed once and looked up trilinearly, so that the
//! marcher needs no shadow ray per sample.
//!
//! The chapter extends Kajiya's table (light at infinity) to lights anywhere, even inside
//! the volume. Each table value is the optical path `∫ρ ds` in world units along the
//! straight segment from the table point to the light (for a sun, to where the ray leaves
//! the density); transmittance is then `exp(−τ · value)` for any extinction scale τ, so
//! one table serves every τ. (The chapter's `light_atten = 1 − e^{−τ·sum·step}` is one
//! minus this transmittance, with the sum taken in steps.)
//!
//! ## Where the values are, and what they cost
//!
//! A table holds values only where the marcher looks them up: over the gas's support (a
//! grid's leaves and tiles, each grown by the trilinear filter's reach, [`DensityField::support`])
//! and the table cells around it, in 8³ blocks, the other blocks not stored at all. A
//! lookup that needs a block not stored (a point outside the gas) is `None`, and the
//! renderer traces that shadow ray instead. Its cells are cubes of a size chosen for the
//! density (the [`sizing`] rule), not a fixed number per axis of the gas's box, so that a
//! tall thin column gets as many cells along its height as across.
//!
//! Every table of a bake reads its densities from one dense copy of the field
//! ([`crate::field::DenseDensity`]): a sample is eight array reads rather than a walk of the tree.
//!
//! - **A sun** ([`sun`]): the lattice is in light space, its third axis along the light's
//!   direction of travel, stored with an affine transform. A table point's path is then the
//!   running sum of the density along its own lattice column: a prefix sum per column,
//!   exact to the density samples (one per density voxel), with no interpolation between
//!   columns, so no blur of the path field; columns of blocks are summed in parallel.
//! - **A point light** ([`point`]): an axis-aligned lattice swept shell by shell outward
//!   from the light, a shell being the points at one Chebyshev distance (in table cells)
//!   from it, each point's path the path where its ray to the light crosses the shell
//!   [`SWEEP_STRIDE`] shells in (interpolated bilinearly there, on a plane of table points
//!   already computed) plus the integral over that short segment. The lattice is shifted so
//!   that the light sits on a lattice point.
//!
//! A surface between a table point and the light makes that point [`OPAQUE_PATH`]. The
//! values and layout are the same for any number of threads.
//!
//! Before a render a table marks, for the render's extinction, the cells whose
//! interpolation it does not trust ([`ShadowTable::trust_for`]): where the path bends
//! within a cell (the lit skin of dense gas, a thin sheet's shadow edge) or lies beside a
//! lamp; lookups there are traced instead (`None` from [`ShadowTable::transmittance`]).

mod point;
mod sizing;
mod sun;

pub use sizing::{CANDIDATES, LOCAL_FACTOR, PROBES, STALLED, TableError, TableSize};

use glam::{IVec3, Mat3, UVec3, Vec3};
use rayon::prelude::*;

use crate::aabb::Aabb;
use crate::field::DenseDensity;
use crate::field::{DensityField, Sample, ray_box};
use crate::geometry::{NoOccluders, Occluder};
use crate::grid::trilinear;
use crate::grid::{Grid, LEAF_DIM, LEAF_LOG2_DIM, LEAF_SIZE, Leaf, Transform};
use crate::light::{Light, LightShape};
use crate::limits::MAX_SHADOW_RESOLUTION as MAX_RESOLUTION;
use crate::occupancy::Occupancy;
use crate::progress::Progress;

/// Shells between a point and the upstream shell a point light's sweep continues its ray
/// from. Each continuation interpolates, which blurs the path field a little and, through
/// the convex exponential, darkens dense gas; skipping shells cuts the number of
/// interpolations along a ray by this factor for this factor more density samples.
pub const SWEEP_STRIDE: u32 = 4;

/// Optical path stored for table points that a surface hides from the light: far beyond
/// any gas's, so that `exp(−τ·value)` is 0 for every τ a render uses.
pub const OPAQUE_PATH: f32 = 1.0e3;

/// The largest error in transmittance a lookup may make in a cell, as the path's curvature
/// around the cell bounds it ([`ShadowTable::trust_for`]); in a cell past it the ray is
/// traced.
pub const TRUSTED_ERROR: f32 = 0.02;

/// Cells (in Chebyshev distance) around a point light whose lookups are traced
/// ([`ShadowTable::trust_for`]).
pub const LAMP_CELLS: f32 = 2.0 * SWEEP_STRIDE as f32;

/// Marks a block of the lattice that is not stored.
const ABSENT: u32 = u32::MAX;

/// How to build a table ([`ShadowTable::build`]): its size, where its densities come from,
/// what surfaces shadow it and who hears of its progress.
#[derive(Clone, Copy)]
pub struct TableBuild<'a> {
    /// Points per axis, a cell size, or the accuracy to size by.
    pub size: TableSize,
    /// The grid or the model.
    pub source: ShadowSource,
    /// Surfaces between the table's points and the light.
    pub occluders: &'a dyn Occluder,
    /// Progress of the sweeps.
    pub progress: &'a dyn Progress,
}

impl TableBuild<'static> {
    /// `n` points along the longest axis from `source`, no surfaces, no progress.
    pub fn fixed(n: u32, source: ShadowSource) -> Self {
        TableBuild {
            size: TableSize::Fixed(n),
            source,
            occluders: &NoOccluders,
            progress: &(),
        }
    }
}

/// Where a table's densities come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ShadowSource {
    /// The baked sparse grid, sampled trilinearly (the default).
    Grid,
    /// The procedural model, evaluated directly.
    Model,
}

impl ShadowSource {
    /// `"grid"` or `"model"`.
    pub fn name(self) -> &'static str {
        match self {
            ShadowSource::Grid => "grid",
            ShadowSource::Model => "model",
        }
    }
}

/// One light's shadow table: values on a lattice placed by an affine transform, stored in
/// 8³ blocks where the gas is.
#[derive(Clone, Debug)]
pub struct ShadowTable {
    light: Light,
    source: ShadowSource,
    /// Table index → world.
    transform: Transform,
    /// World → table index, in f32 for lookups.
    to_index: (Mat3, Vec3),
    /// Lattice points per axis.
    dims: UVec3,
    /// Blocks per axis.
    bdims: UVec3,
    /// Per block (x slowest): its slot in `leaves`, or [`ABSENT`].
    blocks: Vec<u32>,
    /// The stored blocks' values, x·64 + y·8 + z, in block order.
    leaves: Vec<[f32; LEAF_SIZE]>,
    /// The cells whose lookups are not trusted for one extinction ([`Self::trust_for`]).
    untrusted: Option<Untrusted>,
}

/// Per stored block, a bit per cell (by its lowest corner, in the block's slot order): the
/// lookups in it are traced instead, for extinction `tau`.
#[derive(Clone, Debug)]
struct Untrusted {
    tau: f32,
    bits: Vec<[u64; LEAF_SIZE / 64]>,
}

/// A lattice before its values: transform, dims and which blocks are stored.
pub(crate) struct Layout {
    transform: Transform,
    dims: UVec3,
    /// Per block (x slowest): stored or not.
    stored: Vec<bool>,
}

impl Layout {
    /// A lattice of `dims` points placed by `transform`, with the blocks that `field`'s
    /// support needs marked: every block holding a corner of a cell the support reaches.
    /// With the field's dense copy the support is its non-zero voxels, each with the
    /// trilinear filter's reach of one voxel (tight, even for a thin smoke in a rotated
    /// lattice); else the field's support boxes.
    pub(crate) fn over<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        transform: Transform,
        dims: UVec3,
    ) -> Layout {
        let bdims = block_dims(dims);
        let mut stored = vec![false; bdims.x as usize * bdims.y as usize * bdims.z as usize];
        let top = dims.as_ivec3() - IVec3::ONE;
        let mut mark = |lo: Vec3, hi: Vec3| {
            if !(lo.is_finite() && hi.is_finite()) {
                return;
            }
            let a = lo.floor().as_ivec3().clamp(IVec3::ZERO, top) >> LEAF_LOG2_DIM as i32;
            let z = (hi.floor().as_ivec3() + IVec3::ONE).clamp(IVec3::ZERO, top)
                >> LEAF_LOG2_DIM as i32;
            for x in a.x..=z.x {
                for y in a.y..=z.y {
                    let row = ((x as u32 * bdims.y + y as u32) * bdims.z) as usize;
                    stored[row + a.z as usize..=row + z.z as usize].fill(true);
                }
            }
        };
        let to_table = transform.linear().inverse();
        match dense {
            Some(d) => {
                // Dense index → table index, and the half extent of a voxel's ±1 reach.
                let from_dense = d.linear().as_dmat3().inverse();
                let m = (to_table * from_dense).as_mat3();
                let b = (to_table
                    * (from_dense * (-d.translation().as_dvec3()) - transform.translation()))
                .as_vec3();
                let h = m.x_axis.abs() + m.y_axis.abs() + m.z_axis.abs();
                // A run of voxels along z: the box of its two ends' reaches.
                d.for_each_nonzero_run(|first, last| {
                    let (x0, x1) = (m * first.as_vec3() + b, m * last.as_vec3() + b);
                    mark(x0.min(x1) - h, x0.max(x1) + h);
                });
            }
            None => field.support(&mut |b: Aabb| {
                let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
                for c in 0..8 {
                    let p = Vec3::new(
                        if c & 1 == 0 { b.min.x } else { b.max.x },
                        if c & 2 == 0 { b.min.y } else { b.max.y },
                        if c & 4 == 0 { b.min.z } else { b.max.z },
                    );
                    let x = transform.world_to_index(p.as_dvec3()).as_vec3();
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
                mark(lo, hi)
            }),
        }
        Layout {
            transform,
            dims,
            stored,
        }
    }

    /// Blocks per axis.
    fn bdims(&self) -> UVec3 {
        block_dims(self.dims)
    }

    /// The stored blocks' coordinates, x slowest.
    fn stored_blocks(&self) -> Vec<UVec3> {
        let b = self.bdims();
        (0..self.stored.len())
            .filter(|&i| self.stored[i])
            .map(|i| block_coord(b, i))
            .collect()
    }
}

/// Blocks per axis of a lattice of `dims` points.
fn block_dims(dims: UVec3) -> UVec3 {
    (dims + UVec3::splat(LEAF_DIM as u32 - 1)) / LEAF_DIM as u32
}

/// The coordinate of flat block index `i` (x slowest).
fn block_coord(b: UVec3, i: usize) -> UVec3 {
    let i = i as u32;
    UVec3::new(i / (b.y * b.z), i / b.z % b.y, i % b.z)
}

impl ShadowTable {
    /// The table of `light` over `field` for `how`: its size fixed or chosen by accuracy
    /// ([`sizing`]), its densities from `how.source`, shadowed by `how.occluders`, each try
    /// a phase `shadow table NAME (…)` of `how.progress`. In parallel on the current rayon
    /// pool.
    pub fn build<F: DensityField>(field: &F, light: &Light, how: &TableBuild<'_>) -> ShadowTable {
        let dense = field.dense_copy();
        Self::build_from(field, dense.as_ref(), light, how)
    }

    /// One table per light, in order, from one dense copy of the field.
    pub fn build_each<F: DensityField>(
        field: &F,
        lights: &[Light],
        how: &TableBuild<'_>,
    ) -> Vec<ShadowTable> {
        if lights.is_empty() {
            return Vec::new();
        }
        let dense = field.dense_copy();
        lights
            .iter()
            .map(|l| Self::build_from(field, dense.as_ref(), l, how))
            .collect()
    }

    /// [`build`](Self::build) with the field's dense copy made already (`None`: the field
    /// has none, and is sampled itself).
    pub fn build_from<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        light: &Light,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        match how.size {
            TableSize::Fixed(n) => {
                let cell = Self::cell_for_points(field, light, n);
                // As many points as asked for: the job's memory budget has counted them.
                Self::build_at(field, dense, light, cell, false, how)
            }
            TableSize::Cell(c) => {
                Self::build_at(field, dense, light, c * field.step().max(1e-6), true, how)
            }
            TableSize::Accurate {
                tolerance,
                extinction,
            } => Self::build_accurate(field, dense, light, tolerance, extinction, how),
        }
    }

    /// The cell size that gives `n` points along the longest axis of the table's box.
    fn cell_for_points<F: DensityField>(field: &F, light: &Light, n: u32) -> f32 {
        let n = n.clamp(2, MAX_RESOLUTION);
        let extent = match light.shape {
            LightShape::Sun { direction } => sun::extent(field, direction),
            LightShape::Point { .. } => point::extent(field),
        };
        (extent.max_element() / (n - 1) as f32).max(1e-6)
    }

    /// The table with cubic cells of world size `cell`; with `capped`, coarser where that
    /// would span more than [`crate::limits::MAX_SHADOW_LATTICE`] points (a cell size
    /// chosen from the density's voxels, over a tile of 4096³ of them).
    fn build_at<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        light: &Light,
        cell: f32,
        capped: bool,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        let p = how.progress;
        let extent = match light.shape {
            LightShape::Sun { direction } => sun::extent(field, direction),
            LightShape::Point { .. } => point::extent(field),
        };
        let points = |c: f32| ((extent / c).ceil() + 3.0).as_dvec3().element_product();
        let mut cell = cell;
        while capped && points(cell) > crate::limits::MAX_SHADOW_LATTICE as f64 {
            cell *= 1.25;
        }
        let mut table = match dense {
            Some(d) => Self::build_shape(field, Some(d), &|| d.sampler(), d.step(), light, cell, p),
            None => Self::build_shape(
                field,
                None,
                &|| field.sampler(),
                field.step(),
                light,
                cell,
                p,
            ),
        };
        table.source = how.source;
        table.occlude(how.occluders);
        table
    }

    /// The sun's or the point light's table, its densities from samplers `make` gives at
    /// steps of `step`, over the blocks `coverage` (the dense copy) or the support needs.
    #[allow(clippy::too_many_arguments)]
    fn build_shape<F: DensityField, S: Sample>(
        field: &F,
        coverage: Option<&DenseDensity>,
        make: &(dyn Fn() -> S + Sync),
        step: f32,
        light: &Light,
        cell: f32,
        progress: &dyn Progress,
    ) -> ShadowTable {
        match light.shape {
            LightShape::Sun { direction } => sun::build(
                field, coverage, make, step, light, direction, cell, progress,
            ),
            LightShape::Point { position } => {
                point::build(field, coverage, make, step, light, position, cell, progress)
            }
        }
    }

    /// A table of `layout` with the values of the stored blocks, in the layout's block
    /// order.
    fn from_layout(light: &Light, layout: Layout, values: Vec<[f32; LEAF_SIZE]>) -> ShadowTable {
        let mut blocks = vec![ABSENT; layout.stored.len()];
        let mut slot = 0u32;
        for (b, s) in blocks.iter_mut().zip(&layout.stored) {
            if *s {
                *b = slot;
                slot += 1;
            }
        }
        debug_assert_eq!(slot as usize, values.len());
        Self::assemble(
            light.clone(),
            ShadowSource::Grid,
            layout.transform,
            layout.dims,
            blocks,
            values,
        )
    }

    fn assemble(
        light: Light,
        source: ShadowSource,
        transform: Transform,
        dims: UVec3,
        blocks: Vec<u32>,
        leaves: Vec<[f32; LEAF_SIZE]>,
    ) -> ShadowTable {
        let inverse = transform.linear().inverse();
        let to_index = (
            inverse.as_mat3(),
            (-(inverse * transform.translation())).as_vec3(),
        );
        ShadowTable {
            light,
            source,
            transform,
            to_index,
            dims,
            bdims: block_dims(dims),
            blocks,
            leaves,
            untrusted: None,
        }
    }

    /// Marks the points that surfaces hide from the light, tested in groups of 2³ table
    /// points: the segment from the group's centre to the light decides for all eight
    /// (a table's cells are a voxel or two, so surface shadows stay sharp to a few voxels,
    /// at an eighth of the segment tests). Within a group's reach of the surface a point
    /// counts as lit, so that gas lying on a surface is not darkened by the table points
    /// just under it (the cost: a leak of light a group deep behind a wall).
    fn occlude(&mut self, occluders: &dyn Occluder) {
        if occluders.is_empty() {
            return;
        }
        let cell = self.transform.voxel_size().max_element() as f32;
        let slack = 2.0 * cell;
        let reach = {
            let d = self.dims.as_vec3() * cell;
            d.length() * 4.0 + 1.0
        };
        let origins = self.stored_origins();
        let (transform, light, dims) = (&self.transform, &self.light, self.dims);
        self.leaves
            .par_iter_mut()
            .zip(origins.par_iter())
            .for_each(|(values, origin)| {
                for g in 0..64u32 {
                    let corner = UVec3::new(g >> 4, (g >> 2) & 3, g & 3) * 2;
                    let centre = (*origin + corner).as_dvec3() + 0.5;
                    let p = transform.index_to_world(centre).as_vec3();
                    let (dir, dist) = light.toward(p);
                    let end = p + dir * dist.min(reach);
                    if occluders.blocks(p, end).is_some_and(|t| t > slack) {
                        for n in 0..8u32 {
                            let d = UVec3::new(n >> 2, (n >> 1) & 1, n & 1);
                            // Only the lattice's points: a block's slots past its edge
                            // are not stored, and stay 0 as they read back.
                            if (*origin + corner + d).cmplt(dims).all() {
                                values[local_offset(corner + d)] = OPAQUE_PATH;
                            }
                        }
                    }
                }
            });
    }

    /// The origins of the stored blocks, in slot order.
    fn stored_origins(&self) -> Vec<UVec3> {
        (0..self.blocks.len())
            .filter(|&i| self.blocks[i] != ABSENT)
            .map(|i| block_coord(self.bdims, i) * LEAF_DIM as u32)
            .collect()
    }

    /// The light.
    pub fn light(&self) -> &Light {
        &self.light
    }

    /// Where the densities came from.
    pub fn source(&self) -> ShadowSource {
        self.source
    }

    /// Lattice points per axis.
    pub fn dims(&self) -> UVec3 {
        self.dims
    }

    /// Table index → world.
    pub fn transform(&self) -> &Transform {
        &self.transform
    }

    /// The world size of a cell (its longest edge).
    pub fn cell_size(&self) -> f32 {
        self.transform.voxel_size().max_element() as f32
    }

    /// Points stored (the stored blocks' points inside the lattice).
    pub fn stored_points(&self) -> u64 {
        let mut n = 0u64;
        self.for_each_block(|origin, _| {
            let e = (self.dims - origin).min(UVec3::splat(LEAF_DIM as u32));
            n += u64::from(e.x * e.y * e.z);
        });
        n
    }

    /// Calls `f(origin, values)` for each stored block, in block order (x slowest).
    pub fn for_each_block(&self, mut f: impl FnMut(UVec3, &[f32; LEAF_SIZE])) {
        for (i, &slot) in self.blocks.iter().enumerate() {
            if slot != ABSENT {
                f(
                    block_coord(self.bdims, i) * LEAF_DIM as u32,
                    &self.leaves[slot as usize],
                );
            }
        }
    }

    /// The world position of table point `ijk`.
    #[inline]
    pub fn point(&self, ijk: UVec3) -> Vec3 {
        self.transform.index_to_world(ijk.as_dvec3()).as_vec3()
    }

    /// The value at table point `ijk`, `None` where no block is stored.
    #[inline]
    pub fn value(&self, ijk: UVec3) -> Option<f32> {
        if ijk.cmpge(self.dims).any() {
            return None;
        }
        let b = ijk >> LEAF_LOG2_DIM;
        let slot = self.blocks[((b.x * self.bdims.y + b.y) * self.bdims.z + b.z) as usize];
        (slot != ABSENT).then(|| self.leaves[slot as usize][local_offset(ijk)])
    }

    /// The eight values around cell `i` (bits x, y, z = 4, 2, 1), `None` when one of
    /// their blocks is not stored.
    #[inline]
    fn corners(&self, i: UVec3) -> Option<[f32; 8]> {
        let local = i & UVec3::splat(LEAF_DIM as u32 - 1);
        if local.cmplt(UVec3::splat(LEAF_DIM as u32 - 1)).all() {
            let b = i >> LEAF_LOG2_DIM;
            let slot = self.blocks[((b.x * self.bdims.y + b.y) * self.bdims.z + b.z) as usize];
            if slot == ABSENT {
                return None;
            }
            let v = &self.leaves[slot as usize];
            let o = local_offset(i);
            return Some([
                v[o],
                v[o + 1],
                v[o + 8],
                v[o + 9],
                v[o + 64],
                v[o + 65],
                v[o + 72],
                v[o + 73],
            ]);
        }
        let mut out = [0.0f32; 8];
        for (n, slot) in out.iter_mut().enumerate() {
            let d = UVec3::new((n >> 2) as u32, (n >> 1) as u32 & 1, n as u32 & 1);
            *slot = self.value(i + d)?;
        }
        Some(out)
    }

    /// The table index of world point `p`.
    #[inline]
    fn index_of(&self, p: Vec3) -> Vec3 {
        self.to_index.0 * p + self.to_index.1
    }

    /// True when a table point that the lookup at world point `p` interpolates is one a
    /// surface hides from the light ([`OPAQUE_PATH`]): `p` lies in a surface's shadow edge.
    pub fn in_surface_shadow(&self, p: Vec3) -> bool {
        let x = self.index_of(p);
        let top = (self.dims - UVec3::ONE).as_vec3();
        if !(x.cmpge(Vec3::ZERO).all() && x.cmplt(top).all()) {
            return false;
        }
        self.corners(x.as_uvec3())
            .is_some_and(|v| v.iter().any(|&v| v >= OPAQUE_PATH))
    }

    /// The optical path `∫ρ ds` from world point `p` to the light, the trilinear
    /// interpolation of the eight table points around `p`; 0 where the table knows that
    /// no density lies toward the light (beside a sun's lattice, or before it); `None`
    /// where the table holds no value (no block stored there, or past a point light's
    /// lattice): the caller traces that ray.
    #[inline]
    pub fn optical_path(&self, p: Vec3) -> Option<f32> {
        let x = self.index_of(p);
        let top = (self.dims - UVec3::ONE).as_vec3();
        if !(x.cmpge(Vec3::ZERO).all() && x.cmplt(top).all()) {
            return match self.light.shape {
                // The lattice holds the whole support: beside it or before it, the ray
                // toward the sun meets no density.
                LightShape::Sun { .. } => {
                    let beside = x.x < 0.0 || x.y < 0.0 || x.x > top.x || x.y > top.y;
                    (beside || x.z < 0.0).then_some(0.0)
                }
                LightShape::Point { .. } => None,
            };
        }
        let i = x.as_uvec3();
        let t = x - i.as_vec3();
        self.corners(i).map(|v| trilinear(&v, t))
    }

    /// The transmittance from `p` to the light for extinction scale `tau`, `None` where
    /// the table holds no value ([`optical_path`](Self::optical_path)) or, once the table
    /// was checked for this `tau` ([`trust_for`](Self::trust_for)), where its
    /// interpolation is not trusted: the caller traces those rays.
    #[inline]
    pub fn transmittance(&self, p: Vec3, tau: f32) -> Option<f32> {
        let x = self.index_of(p);
        let top = (self.dims - UVec3::ONE).as_vec3();
        if !(x.cmpge(Vec3::ZERO).all() && x.cmplt(top).all()) {
            return self.optical_path(p).map(|v| (-tau * v).exp());
        }
        let i = x.as_uvec3();
        if let Some(u) = &self.untrusted
            && u.tau == tau
        {
            let b = i >> LEAF_LOG2_DIM;
            let slot = self.blocks[((b.x * self.bdims.y + b.y) * self.bdims.z + b.z) as usize];
            if slot == ABSENT {
                return None;
            }
            let n = local_offset(i);
            if u.bits[slot as usize][n >> 6] >> (n & 63) & 1 == 1 {
                return None;
            }
        }
        let t = x - i.as_vec3();
        self.corners(i).map(|v| (-tau * trilinear(&v, t)).exp())
    }

    /// Marks, for extinction `tau`, the cells where a lookup's error in transmittance may
    /// pass [`TRUSTED_ERROR`], so that [`transmittance`](Self::transmittance) traces those
    /// rays. Trilinear interpolation is exact where the path is linear (a smooth gradient
    /// however steep: the depth of a uniform cube), and errs where it bends: across the lit
    /// skin of dense gas, a thin sheet's shadow edge, beside a lamp, the path is convex, so
    /// its interpolation is too long and the gas too dark. The bend is measured by the
    /// largest second difference `d` of the path at the cell's corners along the lattice's
    /// axes; a kink inside the cell errs by up to `d/4`, which costs at most
    /// `τ·e^{−τ·path_min}·d/4` of transmittance. Deep in dense gas, where every corner's
    /// transmittance is near 0, nothing is traced. In parallel, the same for any number of
    /// threads.
    pub fn trust_for(&mut self, tau: f32) {
        let dims = self.dims;
        // Pass 1: per stored point, the largest |second difference| along the three axes
        // (0 where a neighbour is missing or past the lattice).
        let origins = self.stored_origins();
        let this = &*self;
        let bend: Vec<[f32; LEAF_SIZE]> = origins
            .par_iter()
            .map(|&o| {
                let mut out = [0.0f32; LEAF_SIZE];
                for (n, slot) in out.iter_mut().enumerate() {
                    let p = o + local_coord(n);
                    if p.cmpge(dims).any() {
                        continue;
                    }
                    // A surface's shadow (OPAQUE_PATH) is exact to a cell by design, and
                    // traced rays would not see the surface: its edge is no bend of the gas.
                    let Some(v) = this.value(p).filter(|&v| v < OPAQUE_PATH) else {
                        continue;
                    };
                    let mut d = 0.0f32;
                    for axis in 0..3 {
                        if p[axis] == 0 {
                            continue;
                        }
                        let mut lo = p;
                        lo[axis] -= 1;
                        let mut hi = p;
                        hi[axis] += 1;
                        if let (Some(a), Some(b)) = (this.value(lo), this.value(hi))
                            && a < OPAQUE_PATH
                            && b < OPAQUE_PATH
                        {
                            d = d.max((a - 2.0 * v + b).abs());
                        }
                    }
                    *slot = d;
                }
                out
            })
            .collect();
        // Pass 2: per cell, its corners' largest bend against its least path.
        let bend_at = |p: UVec3| -> f32 {
            let b = p >> LEAF_LOG2_DIM;
            if p.cmpge(dims).any() {
                return 0.0;
            }
            let slot = this.blocks[((b.x * this.bdims.y + b.y) * this.bdims.z + b.z) as usize];
            if slot == ABSENT {
                0.0
            } else {
                bend[slot as usize][local_offset(p)]
            }
        };
        // A lamp's own neighbourhood: its sweep's continuations are shortest and its light
        // brightest there, so those cells are traced whatever their bend.
        let lamp = match this.light.shape {
            LightShape::Point { position } => Some(this.index_of(position)),
            LightShape::Sun { .. } => None,
        };
        let bits: Vec<[u64; LEAF_SIZE / 64]> = origins
            .par_iter()
            .map(|&o| {
                let mut out = [0u64; LEAF_SIZE / 64];
                for n in 0..LEAF_SIZE {
                    let p = o + local_coord(n);
                    if (p + UVec3::ONE).cmpge(dims).any() {
                        continue;
                    }
                    if lamp
                        .is_some_and(|l| (p.as_vec3() + 0.5 - l).abs().max_element() < LAMP_CELLS)
                    {
                        out[n >> 6] |= 1 << (n & 63);
                        continue;
                    }
                    let Some(v) = this.corners(p) else { continue };
                    if v.iter().any(|&x| x >= OPAQUE_PATH) {
                        continue;
                    }
                    let least = v.iter().fold(f32::INFINITY, |a, &b| a.min(b));
                    let mut d = 0.0f32;
                    for c in 0..8u32 {
                        d = d.max(bend_at(p + UVec3::new(c >> 2, (c >> 1) & 1, c & 1)));
                    }
                    if tau * (-tau * least).exp() * d * 0.25 > TRUSTED_ERROR {
                        out[n >> 6] |= 1 << (n & 63);
                    }
                }
                out
            })
            .collect();
        self.untrusted = Some(Untrusted { tau, bits });
    }

    /// The share of the stored cells [`trust_for`](Self::trust_for) marked as traced (0
    /// before it ran).
    pub fn untrusted_share(&self) -> f64 {
        let Some(u) = &self.untrusted else { return 0.0 };
        let marked: u64 = u
            .bits
            .iter()
            .flat_map(|b| b.iter())
            .map(|w| u64::from(w.count_ones()))
            .sum();
        marked as f64 / (u.bits.len() * LEAF_SIZE).max(1) as f64
    }

    /// The table as a grid: one voxel per table point of each stored block, active, placed
    /// by the table's transform (voxel centres on the table points); a block of one value
    /// is an active tile.
    pub fn to_grid(&self) -> Grid {
        let mut grid = Grid::new(self.transform);
        let dims = self.dims;
        self.for_each_block(|origin, values| {
            let o = origin.as_ivec3();
            let mut leaf = Box::new(Leaf::new(o, 0.0));
            for (n, v) in values.iter().enumerate() {
                if (origin + local_coord(n)).cmplt(dims).all() {
                    leaf.values[n] = *v;
                    leaf.mask.set(n, true);
                }
            }
            match leaf.constant_value() {
                Some(v) if leaf.mask.is_on() => grid.tree.set_tile(o, LEAF_LOG2_DIM, v, true),
                _ => grid.tree.insert_leaf(leaf),
            }
        });
        grid
    }

    /// A table from its parts, as [`to_grid`](Self::to_grid) and the accessors give them
    /// (how [`crate::schema`] reads one back): the lattice's `dims` and `transform`, and
    /// the stored blocks by origin (multiples of 8 inside the lattice, each once), values
    /// outside the lattice ignored. `None` when the parts do not make a table.
    pub fn from_parts(
        light: Light,
        source: ShadowSource,
        transform: Transform,
        dims: UVec3,
        stored: Vec<(UVec3, [f32; LEAF_SIZE])>,
    ) -> Option<ShadowTable> {
        let ok = dims.cmpge(UVec3::splat(2)).all()
            && dims.cmple(UVec3::splat(MAX_RESOLUTION * 4)).all()
            && transform.linear().determinant().abs() > 0.0
            && transform.linear().is_finite()
            && transform.translation().is_finite();
        if !ok {
            return None;
        }
        let bdims = block_dims(dims);
        let mut blocks = vec![ABSENT; bdims.x as usize * bdims.y as usize * bdims.z as usize];
        let mut stored = stored;
        stored.sort_by_key(|(o, _)| (o.x, o.y, o.z));
        let mut leaves = Vec::with_capacity(stored.len());
        for (origin, mut values) in stored {
            let b = origin >> LEAF_LOG2_DIM;
            if origin & UVec3::splat(LEAF_DIM as u32 - 1) != UVec3::ZERO || b.cmpge(bdims).any() {
                return None;
            }
            let i = ((b.x * bdims.y + b.y) * bdims.z + b.z) as usize;
            if blocks[i] != ABSENT {
                return None;
            }
            for (n, v) in values.iter_mut().enumerate() {
                if (origin + local_coord(n)).cmpge(dims).any() {
                    *v = 0.0;
                }
            }
            blocks[i] = leaves.len() as u32;
            leaves.push(values);
        }
        Some(Self::assemble(
            light, source, transform, dims, blocks, leaves,
        ))
    }
}

/// The slot of lattice point `ijk` in its block.
#[inline]
fn local_offset(ijk: UVec3) -> usize {
    let m = LEAF_DIM as u32 - 1;
    (((ijk.x & m) << 6) | ((ijk.y & m) << 3) | (ijk.z & m)) as usize
}

/// The point of slot `n` of a block, relative to the block's origin.
#[inline]
fn local_coord(n: usize) -> UVec3 {
    let n = n as u32;
    UVec3::new(n >> 6, (n >> 3) & 7, n & 7)
}

/// The two axes other than `axis`, in increasing order.
#[inline]
fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// `∫ρ ds` from `p` along unit `dir` until the ray leaves `box_` or reaches `max_t`.
fn exit_integral(
    sampler: &mut impl Sample,
    p: Vec3,
    dir: Vec3,
    max_t: f32,
    box_: &Aabb,
    step: f32,
) -> f32 {
    match ray_box(p, dir, box_) {
        Some((t0, t1)) if t0 < max_t => {
            let t1 = t1.min(max_t);
            sampler.integrate(p + dir * t0, p + dir * t1, step)
        }
        _ => 0.0,
    }
}

/// The optical path from `p` to the light by brute force: a march with steps of `step`
/// through `bounds` (a box holding all density), over the runs of cells that `occupancy`
/// says may hold density, the empty ones skipped in one step each (the reference the
/// tables are measured against, and the renderer's traced shadows). Each run is
/// integrated by the midpoint rule on its own.
pub fn march_optical_path(
    sampler: &mut impl Sample,
    occupancy: &Occupancy,
    bounds: &Aabb,
    p: Vec3,
    light: &Light,
    step: f32,
) -> f32 {
    let (dir, dist) = light.toward(p);
    if dist == 0.0 {
        return 0.0;
    }
    let Some((b0, b1)) = ray_box(p, dir, bounds) else {
        return 0.0;
    };
    let b1 = b1.min(dist);
    let mut sum = 0.0;
    // The occupancy's cells reach a cell beyond the density (its filter's reach); the box
    // is tight, so each run is clipped to it.
    occupancy.intervals(p, dir, b1, |t0, t1| {
        let (t0, t1) = (t0.max(b0), t1.min(b1));
        if t0 < t1 {
            sum += sampler.integrate(p + dir * t0, p + dir * t1, step);
        }
        true
    });
    sum
}
