//! One lattice of a shadow table: optical paths on the points of a lattice, stored in 8³
//! blocks where the gas is and looked up trilinearly.
//!
//! A lattice's index space is placed in the world by an affine [`Transform`], either
//! directly (a sun's lattice in light space, [`Projection::Affine`]) or through a point
//! light's perspective ([`Projection::Perspective`]): the transform then places the index
//! in the light's *face space* `(u, v, w)`, where a world point `p` lies at depth
//! `w = (p − light)·n` along the face's axis `n` and at `u = (p − light)·e₁ / w`,
//! `v = (p − light)·e₂ / w` across it. A lattice column (`u`, `v` fixed) is then a ray from
//! the light, as a sun's column is a ray toward the sun, and both are built the same way:
//! by the running sum of the density down each column ([`super::sweep`]), no value
//! interpolated from another column (a frustum lattice, OpenVDB's `NonlinearFrustumMap`
//! with its apex on the light; stored here as the affine face-space map and the
//! projection's metadata, [`crate::schema::shadow_grids`]).

use glam::{DVec3, IVec3, Mat3, UVec3, Vec3};
use rayon::prelude::*;

use super::{LAMP_CELLS, LIT, OPAQUE_PATH, TRUSTED_ERROR, TRUSTED_RELATIVE_ERROR};
use crate::aabb::Aabb;
use crate::field::DenseDensity;
use crate::field::DensityField;
use crate::geometry::Occluder;
use crate::grid::trilinear;
use crate::grid::{Grid, LEAF_DIM, LEAF_LOG2_DIM, LEAF_SIZE, Leaf, Transform};
use crate::light::Light;

/// Marks a block of the lattice that is not stored.
const ABSENT: u32 = u32::MAX;

/// The nearest a perspective lattice's points or marks come to the plane through the
/// light (face space is singular there), in world units relative to the face's depth.
const MIN_DEPTH: f32 = 1.0e-6;

/// How a lattice's transform sits in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// The transform maps table index to world.
    Affine,
    /// The transform maps table index to face space `(u, v, w)` of a point light at
    /// `apex` with the orthonormal `axes` `[e₁, e₂, n]` (see the module).
    Perspective {
        /// The light's position.
        apex: Vec3,
        /// `e₁`, `e₂` across the face, `n` along it (right-handed).
        axes: [Vec3; 3],
        /// For one of the six faces of a cube around the light, its number
        /// `2·axis + (n points down the axis)`; `None` for a single frustum holding the
        /// whole gas.
        face: Option<u8>,
    },
}

impl Projection {
    /// The axes of cube face `face` (`2·axis + negative`): `n` along ±axis, `e₁`, `e₂`
    /// the next two axes in cyclic order (negated with `n` for a right-handed frame).
    pub fn cube_axes(face: u8) -> [Vec3; 3] {
        let axis = usize::from(face / 2) % 3;
        let s = if face % 2 == 1 { -1.0 } else { 1.0 };
        let unit = |a: usize| Vec3::AXES[a % 3];
        [unit(axis + 1) * s, unit(axis + 2), unit(axis) * s]
    }

    /// The face space point of world `p` (world for an affine lattice); `None` at or
    /// behind the plane through a perspective lattice's light.
    #[inline]
    pub fn to_face(&self, p: Vec3) -> Option<Vec3> {
        match *self {
            Projection::Affine => Some(p),
            Projection::Perspective { apex, axes, .. } => {
                let q = p - apex;
                let w = q.dot(axes[2]);
                (w > 0.0).then(|| Vec3::new(q.dot(axes[0]) / w, q.dot(axes[1]) / w, w))
            }
        }
    }

    /// The world point of face space point `s`.
    #[inline]
    pub fn to_world(&self, s: Vec3) -> Vec3 {
        match *self {
            Projection::Affine => s,
            Projection::Perspective { apex, axes, .. } => {
                apex + (axes[0] * s.x + axes[1] * s.y + axes[2]) * s.z
            }
        }
    }
}

/// One lattice of a shadow table: optical paths on lattice points placed by a transform
/// and a [`Projection`], stored in 8³ blocks where the gas is.
#[derive(Clone, Debug)]
pub struct ShadowLattice {
    projection: Projection,
    /// True for a sun's lattice: beside it or before it no density lies toward the light.
    sun: bool,
    /// Table index → world, or → face space.
    transform: Transform,
    /// World (or face space) → table index, in f32 for lookups.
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
    pub(super) projection: Projection,
    pub(super) transform: Transform,
    pub(super) dims: UVec3,
    /// Per block (x slowest): stored or not.
    stored: Vec<bool>,
}

impl Layout {
    /// A lattice of `dims` points placed by `transform` and `projection`, with the blocks
    /// that `field`'s support needs marked: every block holding a corner of a cell the
    /// support reaches. With the field's dense copy the support is its non-zero voxels,
    /// each with the trilinear filter's reach of one voxel (tight, even for a thin smoke
    /// in a rotated lattice); else the field's support boxes. Through a perspective a
    /// straight run of voxels stays straight (a projective map keeps lines) while it stays
    /// in front of the light; one that comes near the light's plane marks its whole face
    /// from the light out to its far end.
    pub(crate) fn over<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        projection: Projection,
        transform: Transform,
        dims: UVec3,
    ) -> Layout {
        let bdims = block_dims(dims);
        let mut stored = vec![false; bdims.x as usize * bdims.y as usize * bdims.z as usize];
        let top = dims.as_ivec3() - IVec3::ONE;
        let mut mark = |lo: Vec3, hi: Vec3| {
            if lo.is_nan() || hi.is_nan() {
                return;
            }
            let lo = lo.clamp(Vec3::splat(-1.0), top.as_vec3() + 1.0);
            let hi = hi.clamp(Vec3::splat(-1.0), top.as_vec3() + 1.0);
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
        let table_of = |s: Vec3| (to_table * (s.as_dvec3() - transform.translation())).as_vec3();
        // Index-space half extents of a face-space box of half extents `h`.
        let m_abs = {
            let m = to_table.as_mat3();
            Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs())
        };
        // A world segment a → b with a reach of `r` world units around it.
        let mut mark_segment = |a: Vec3, b: Vec3, r: f32| match projection {
            Projection::Affine => {
                let (x0, x1) = (table_of(a), table_of(b));
                let h = m_abs * Vec3::splat(r);
                mark(x0.min(x1) - h, x0.max(x1) + h);
            }
            Projection::Perspective { apex, axes, .. } => {
                let depth = |p: Vec3| (p - apex).dot(axes[2]);
                let far = depth(a).max(depth(b)) + r;
                let near = depth(a).min(depth(b)) - r;
                if far <= 0.0 {
                    return;
                }
                if near <= MIN_DEPTH * far {
                    // Near the light's plane: every direction of the face, out to `far`
                    // (a perspective lattice's transform is a scale and a translation, so
                    // depth maps to the third index alone).
                    let (lo, hi) = (table_of(Vec3::ZERO).z, table_of(Vec3::Z * far).z);
                    mark(
                        Vec3::new(-1.0, -1.0, lo.min(hi)),
                        Vec3::new(top.x as f32 + 1.0, top.y as f32 + 1.0, lo.max(hi)),
                    );
                    return;
                }
                let (Some(sa), Some(sb)) = (projection.to_face(a), projection.to_face(b)) else {
                    return;
                };
                // |∂u/∂p| ≤ (1 + |u|)/w: the reach across the face at the nearer end.
                let slope = 1.0 + sa.x.abs().max(sb.x.abs()).max(sa.y.abs().max(sb.y.abs()));
                let across = slope * r / near;
                let h = m_abs * Vec3::new(across, across, r);
                let (x0, x1) = (table_of(sa), table_of(sb));
                mark(x0.min(x1) - h, x0.max(x1) + h);
            }
        };
        match dense {
            Some(d) => {
                // Dense index → world, and the world length of a voxel's ±1 reach.
                let from_dense = d.linear().inverse();
                let t = d.translation();
                let r =
                    (from_dense.x_axis.abs() + from_dense.y_axis.abs() + from_dense.z_axis.abs())
                        .length();
                // In pieces of a block's length: a long run's box in a rotated lattice
                // would hold far more than the run.
                d.for_each_nonzero_run(|first, last| {
                    let mut k = first.z;
                    while k <= last.z {
                        let end = (k + LEAF_DIM as u32 - 1).min(last.z);
                        let a = from_dense * (UVec3::new(first.x, first.y, k).as_vec3() - t);
                        let b = from_dense * (UVec3::new(first.x, first.y, end).as_vec3() - t);
                        mark_segment(a, b, r);
                        k = end + 1;
                    }
                });
            }
            None => field.support(&mut |b: Aabb| {
                // A box as the segment of its diagonal with its half diagonal's reach.
                let r = b.size().length() * 0.5;
                let c = b.center();
                mark_segment(c, c, r);
            }),
        }
        Layout {
            projection,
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
    pub(super) fn stored_blocks(&self) -> Vec<UVec3> {
        let b = self.bdims();
        (0..self.stored.len())
            .filter(|&i| self.stored[i])
            .map(|i| block_coord(b, i))
            .collect()
    }

    /// The lattice with the values of the stored blocks, in [`Self::stored_blocks`]'
    /// order, for a sun's (`sun`) or a point light's table.
    pub(super) fn into_lattice(self, sun: bool, values: Vec<[f32; LEAF_SIZE]>) -> ShadowLattice {
        let mut blocks = vec![ABSENT; self.stored.len()];
        let mut slot = 0u32;
        for (b, s) in blocks.iter_mut().zip(&self.stored) {
            if *s {
                *b = slot;
                slot += 1;
            }
        }
        debug_assert_eq!(slot as usize, values.len());
        ShadowLattice::assemble(
            self.projection,
            sun,
            self.transform,
            self.dims,
            blocks,
            values,
        )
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

impl ShadowLattice {
    fn assemble(
        projection: Projection,
        sun: bool,
        transform: Transform,
        dims: UVec3,
        blocks: Vec<u32>,
        leaves: Vec<[f32; LEAF_SIZE]>,
    ) -> ShadowLattice {
        let inverse = transform.linear().inverse();
        let to_index = (
            inverse.as_mat3(),
            (-(inverse * transform.translation())).as_vec3(),
        );
        ShadowLattice {
            projection,
            sun,
            transform,
            to_index,
            dims,
            bdims: block_dims(dims),
            blocks,
            leaves,
            untrusted: None,
        }
    }

    /// Marks the points that surfaces hide from `light`, tested in groups of 2³ table
    /// points: the segment from the group's centre to the light decides for all eight
    /// (a table's cells are a voxel or two, so surface shadows stay sharp to a few voxels,
    /// at an eighth of the segment tests). Within a group's reach of the surface a point
    /// counts as lit, so that gas lying on a surface is not darkened by the table points
    /// just under it (the cost: a leak of light a group deep behind a wall).
    pub(super) fn occlude(&mut self, light: &Light, occluders: &dyn Occluder) {
        if occluders.is_empty() {
            return;
        }
        let cell = self.cell_size();
        let slack = 2.0 * cell;
        let reach = {
            let d = self.dims.as_vec3() * cell;
            d.length() * 4.0 + 1.0
        };
        let origins = self.stored_origins();
        let dims = self.dims;
        let this = &*self;
        let hidden: Vec<[bool; 64]> = origins
            .par_iter()
            .map(|origin| {
                let mut out = [false; 64];
                for (g, hide) in out.iter_mut().enumerate() {
                    let g = g as u32;
                    let corner = UVec3::new(g >> 4, (g >> 2) & 3, g & 3) * 2;
                    let p = this.world_of((*origin + corner).as_dvec3() + 0.5);
                    let (dir, dist) = light.toward(p);
                    let end = p + dir * dist.min(reach);
                    *hide = occluders.blocks(p, end).is_some_and(|t| t > slack);
                }
                out
            })
            .collect();
        self.leaves
            .par_iter_mut()
            .zip(origins.par_iter().zip(hidden.par_iter()))
            .for_each(|(values, (origin, hidden))| {
                for (g, _) in hidden.iter().enumerate().filter(|(_, h)| **h) {
                    let g = g as u32;
                    let corner = UVec3::new(g >> 4, (g >> 2) & 3, g & 3) * 2;
                    for n in 0..8u32 {
                        let d = UVec3::new(n >> 2, (n >> 1) & 1, n & 1);
                        // Only the lattice's points: a block's slots past its edge are not
                        // stored, and stay 0 as they read back.
                        if (*origin + corner + d).cmplt(dims).all() {
                            values[local_offset(corner + d)] = OPAQUE_PATH;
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

    /// How the transform's space sits in the world.
    pub fn projection(&self) -> &Projection {
        &self.projection
    }

    /// Lattice points per axis.
    pub fn dims(&self) -> UVec3 {
        self.dims
    }

    /// Table index → world ([`Projection::Affine`]) or face space.
    pub fn transform(&self) -> &Transform {
        &self.transform
    }

    /// The world size of a cell: its longest edge (for a perspective lattice, its depth,
    /// which is also its width at the far end).
    pub fn cell_size(&self) -> f32 {
        let v = self.transform.voxel_size();
        match self.projection {
            Projection::Affine => v.max_element() as f32,
            Projection::Perspective { .. } => v.z as f32,
        }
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
        self.world_of(ijk.as_dvec3())
    }

    /// The world position of table index point `x`.
    #[inline]
    fn world_of(&self, x: DVec3) -> Vec3 {
        self.projection
            .to_world(self.transform.index_to_world(x).as_vec3())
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

    /// The table index of world point `p` (NaN behind a perspective lattice's light).
    #[inline]
    fn index_of(&self, p: Vec3) -> Vec3 {
        match self.projection.to_face(p) {
            Some(s) => self.to_index.0 * s + self.to_index.1,
            None => Vec3::NAN,
        }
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
    /// interpolation of the eight table points around `p`; 0 where the lattice knows that
    /// no density lies toward the light (before it, or beside a sun's); `None`
    /// where the table holds no value (no block stored there, or past a point light's
    /// lattice): the caller traces that ray.
    #[inline]
    pub fn optical_path(&self, p: Vec3) -> Option<f32> {
        let x = self.index_of(p);
        let top = (self.dims - UVec3::ONE).as_vec3();
        if !(x.cmpge(Vec3::ZERO).all() && x.cmplt(top).all()) {
            // Before the lattice, toward the light, lies no density (a sun's lattice holds
            // the whole support; a point light's begins where the gas begins along its
            // face, or at the light).
            if x.z < 0.0 {
                return Some(0.0);
            }
            // Beside a sun's lattice, the ray toward the sun meets no density either.
            let beside = x.x < 0.0 || x.y < 0.0 || x.x > top.x || x.y > top.y;
            return (self.sun && beside).then_some(0.0);
        }
        let i = x.as_uvec3();
        let t = x - i.as_vec3();
        self.corners(i).map(|v| trilinear(&v, t))
    }

    /// The cell holding `p` and `p`'s lattice coordinates, or, on the lattice's last layer
    /// or outside it, the path there as [`optical_path`](Self::optical_path) gives it.
    #[inline]
    fn cell_of(&self, p: Vec3) -> Result<(UVec3, Vec3), Option<f32>> {
        let x = self.index_of(p);
        let top = (self.dims - UVec3::ONE).as_vec3();
        if x.cmpge(Vec3::ZERO).all() && x.cmplt(top).all() {
            Ok((x.as_uvec3(), x))
        } else {
            Err(self.optical_path(p))
        }
    }

    /// The transmittance from `p` to the light for extinction scale `tau`, `None` where
    /// the table holds no value ([`optical_path`](Self::optical_path)) or, once the table
    /// was checked for this `tau` ([`trust_for`](Self::trust_for)), where its
    /// interpolation is not trusted: the caller traces those rays.
    #[inline]
    pub fn transmittance(&self, p: Vec3, tau: f32) -> Option<f32> {
        let (i, x) = match self.cell_of(p) {
            Ok(cell) => cell,
            Err(edge) => return edge.map(|v| (-tau * v).exp()),
        };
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
    /// skin of dense gas, a thin sheet's shadow edge, the path is convex, so its
    /// interpolation is too long and the gas too dark. The bend is measured by the largest
    /// second difference `d` of the path at the cell's corners along the lattice's axes; a
    /// kink inside the cell errs by up to `d/4`, which costs at most
    /// `τ·e^{−τ·path_min}·d/4` of transmittance, and `τ·d/4` of the cell's own light: a
    /// cell is marked where the first passes [`TRUSTED_ERROR`], or the second
    /// [`super::TRUSTED_RELATIVE_ERROR`] while at least [`super::LIT`] of the light reaches
    /// it. Deep in dense gas, where every corner's transmittance is near 0, nothing is
    /// traced. A perspective lattice's first [`LAMP_CELLS`] layers from its lamp are marked
    /// whatever their bend. In parallel, the same for any number of threads.
    pub fn trust_for(&mut self, tau: f32) {
        let dims = self.dims;
        // Pass 1: per stored point, its bend ([`bend`](Self::bend)).
        let origins = self.stored_origins();
        let this = &*self;
        let bend: Vec<[f32; LEAF_SIZE]> = origins
            .par_iter()
            .map(|&o| {
                let mut out = [0.0f32; LEAF_SIZE];
                for (n, slot) in out.iter_mut().enumerate() {
                    let p = o + local_coord(n);
                    if p.cmplt(dims).all() {
                        *slot = this.bend(p);
                    }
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
        let lamp_layers = this.lamp_layers();
        let bits: Vec<[u64; LEAF_SIZE / 64]> = origins
            .par_iter()
            .map(|&o| {
                let mut out = [0u64; LEAF_SIZE / 64];
                for n in 0..LEAF_SIZE {
                    let p = o + local_coord(n);
                    if (p + UVec3::ONE).cmplt(dims).all()
                        && this.untrusted_cell(p, tau, lamp_layers, &bend_at)
                    {
                        out[n >> 6] |= 1 << (n & 63);
                    }
                }
                out
            })
            .collect();
        self.untrusted = Some(Untrusted { tau, bits });
    }

    /// The transmittance at `p` for `tau` as a render that ran [`trust_for`](Self::trust_for)
    /// for `tau` looks it up (`None` where the lookup would be traced), the cell's mark
    /// judged on the spot: for a few lookups (the sizing's probes) without marking every
    /// cell.
    pub fn judged_transmittance(&self, p: Vec3, tau: f32) -> Option<f32> {
        let (i, x) = match self.cell_of(p) {
            Ok(cell) => cell,
            Err(edge) => return edge.map(|v| (-tau * v).exp()),
        };
        let bend_at = |q: UVec3| {
            if q.cmplt(self.dims).all() && self.value(q).is_some() {
                self.bend(q)
            } else {
                0.0
            }
        };
        if self.value(i).is_none() || self.untrusted_cell(i, tau, self.lamp_layers(), &bend_at) {
            return None;
        }
        let t = x - i.as_vec3();
        self.corners(i).map(|v| (-tau * trilinear(&v, t)).exp())
    }

    /// The largest |second difference| of the path at stored point `p` along the three
    /// axes (0 where a neighbour is missing or past the lattice, or `p` is hidden by a
    /// surface).
    #[inline]
    fn bend(&self, p: UVec3) -> f32 {
        // A surface's shadow (OPAQUE_PATH) is exact to a cell by design, and traced rays
        // would not see the surface: its edge is no bend of the gas.
        let Some(v) = self.value(p).filter(|&v| v < OPAQUE_PATH) else {
            return 0.0;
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
            if let (Some(a), Some(b)) = (self.value(lo), self.value(hi))
                && a < OPAQUE_PATH
                && b < OPAQUE_PATH
            {
                d = d.max((a - 2.0 * v + b).abs());
            }
        }
        d
    }

    /// A lamp's own neighbourhood: the depths (cell layers from the light) within
    /// [`LAMP_CELLS`] of it, traced whatever their bend: its light is brightest there, and
    /// a dense core around it bends the path along every ray at once (0 for a sun).
    fn lamp_layers(&self) -> u32 {
        match self.projection {
            Projection::Perspective { .. } => {
                let (w0, dw) = (
                    self.transform.translation().z,
                    self.transform.voxel_size().z,
                );
                (f64::from(LAMP_CELLS) - w0 / dw).ceil().max(0.0) as u32
            }
            Projection::Affine => 0,
        }
    }

    /// True when the lookups of cell `i` (its far corner inside the lattice) are traced:
    /// within `lamp_layers` of a lamp, or its corners' largest bend (`bend_at`) against its
    /// least path passes the bounds of [`trust_for`](Self::trust_for).
    #[inline]
    fn untrusted_cell(
        &self,
        i: UVec3,
        tau: f32,
        lamp_layers: u32,
        bend_at: &dyn Fn(UVec3) -> f32,
    ) -> bool {
        if i.z < lamp_layers {
            return true;
        }
        let Some(v) = self.corners(i) else {
            return false;
        };
        if v.iter().any(|&x| x >= OPAQUE_PATH) {
            return false;
        }
        let least = v.iter().fold(f32::INFINITY, |a, &b| a.min(b));
        let mut d = 0.0f32;
        for c in 0..8u32 {
            d = d.max(bend_at(i + UVec3::new(c >> 2, (c >> 1) & 1, c & 1)));
        }
        // The error in transmittance, and relative to the cell's light where some of it is
        // left (one-signed errors under the absolute bound add up over a thin sheet's
        // shadowed side).
        let light = (-tau * least).exp();
        let relative = tau * d * 0.25;
        light * relative > TRUSTED_ERROR || (relative > TRUSTED_RELATIVE_ERROR && light > LIT)
    }

    /// The marked cells and the stored cells ([`trust_for`](Self::trust_for)).
    pub(super) fn untrusted_count(&self) -> (u64, u64) {
        let Some(u) = &self.untrusted else {
            return (0, 0);
        };
        let marked: u64 = u
            .bits
            .iter()
            .flat_map(|b| b.iter())
            .map(|w| u64::from(w.count_ones()))
            .sum();
        (marked, (u.bits.len() * LEAF_SIZE) as u64)
    }

    /// The lattice as a grid: one voxel per table point of each stored block, active,
    /// placed by the lattice's transform (voxel centres on the table points, in face space
    /// for a perspective lattice); a block of one value is an active tile.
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

    /// A lattice from its parts, as [`to_grid`](Self::to_grid) and the accessors give
    /// them (how [`crate::schema`] reads one back): the projection, whether it is a sun's,
    /// the lattice's `dims` and `transform`, and the stored blocks by origin (multiples of
    /// 8 inside the lattice, each once), values outside the lattice ignored. `None` when
    /// the parts do not make a lattice.
    pub fn from_parts(
        projection: Projection,
        sun: bool,
        transform: Transform,
        dims: UVec3,
        stored: Vec<(UVec3, [f32; LEAF_SIZE])>,
    ) -> Option<ShadowLattice> {
        let frame_ok = match projection {
            Projection::Affine => true,
            Projection::Perspective { apex, axes, face } => {
                apex.is_finite()
                    && axes.iter().all(|a| (a.length() - 1.0).abs() < 1e-4)
                    && axes[0].dot(axes[1]).abs() < 1e-4
                    && (axes[0].cross(axes[1]) - axes[2]).length() < 1e-4
                    && face.is_none_or(|f| f < 6 && Projection::cube_axes(f) == axes)
                    && !sun
            }
        };
        let ok = frame_ok
            && dims.cmpge(UVec3::splat(2)).all()
            && dims.cmple(UVec3::splat(super::MAX_RESOLUTION * 4)).all()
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
            projection, sun, transform, dims, blocks, leaves,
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
pub(super) fn local_coord(n: usize) -> UVec3 {
    let n = n as u32;
    UVec3::new(n >> 6, (n >> 3) & 7, n & 7)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_faces_are_right_handed_and_cover_every_direction() {
        for face in 0..6u8 {
            let [a, b, n] = Projection::cube_axes(face);
            assert!((a.cross(b) - n).length() < 1e-6, "face {face}");
        }
        let normals: std::collections::HashSet<[i32; 3]> = (0..6u8)
            .map(|f| Projection::cube_axes(f)[2].as_ivec3().to_array())
            .collect();
        assert_eq!(normals.len(), 6);
    }

    #[test]
    fn face_space_round_trips() {
        let p = Projection::Perspective {
            apex: Vec3::new(0.3, -2.0, 1.0),
            axes: Projection::cube_axes(3),
            face: Some(3),
        };
        for q in [
            Vec3::new(0.1, -3.0, 0.7),
            Vec3::new(1.3, -2.5, 1.2),
            Vec3::new(-0.6, -4.0, 1.9),
        ] {
            let s = p.to_face(q).unwrap();
            assert!((p.to_world(s) - q).length() < 1e-5, "{q} → {s}");
        }
        assert!(p.to_face(Vec3::new(0.0, -1.0, 0.0)).is_none());
    }
}
