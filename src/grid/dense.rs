//! A tree's voxels over its active box in one dense array: what a sampler reads by index
//! where a ray crosses many cells of a grid (traced shadows, the view march), so that a
//! trilinear cell costs eight array reads and never a walk of the tree, whether or not it
//! straddles leaves.

use glam::{IVec3, UVec3};

use super::leaf::LEAF_DIM;
use super::node::Node;
use super::tree::Tree;

/// Voxel values over an index box, x slowest then y then z (a leaf's own order), with the
/// tree's value at every voxel of the box: a leaf's voxels, an active or inactive tile's
/// value, the background elsewhere.
#[derive(Clone, Debug)]
pub struct DenseVoxels {
    /// The index of the first voxel.
    first: IVec3,
    /// Voxels per axis.
    dims: UVec3,
    /// Strides of x and y (z's is 1).
    sx: usize,
    sy: usize,
    values: Vec<f32>,
}

impl DenseVoxels {
    /// The box of `tree`'s active voxels widened by one voxel on every side (the trilinear
    /// filter's reach: its outer layer reads as the background), or `None` when the tree is
    /// empty.
    pub fn margin_box(tree: &Tree) -> Option<(IVec3, UVec3)> {
        let (lo, hi) = tree.active_bbox()?;
        let dims = hi.as_i64vec3() - lo.as_i64vec3() + 3;
        // A box wider than 2³⁰ voxels is no copy anyone could hold (and keeps the index
        // arithmetic inside i32).
        let limit = glam::I64Vec3::splat(1 << 30);
        (dims.cmplt(limit).all() && lo.cmpgt(IVec3::splat(i32::MIN + 1)).all())
            .then(|| (lo - IVec3::ONE, dims.as_uvec3()))
    }

    /// The voxels of `tree` over [`margin_box`](Self::margin_box), unless it holds more than
    /// `max_cells` voxels.
    pub fn of_tree(tree: &Tree, max_cells: u64) -> Option<DenseVoxels> {
        let (first, dims) = Self::margin_box(tree)?;
        if dims.as_u64vec3().element_product() > max_cells {
            return None;
        }
        let (sy, sx) = (dims.z as usize, dims.y as usize * dims.z as usize);
        let mut values = vec![tree.background(); dims.x as usize * sx];
        let last = first + dims.as_ivec3() - IVec3::ONE;
        let index = |ijk: IVec3| {
            let r = (ijk - first).as_uvec3();
            r.x as usize * sx + r.y as usize * sy + r.z as usize
        };
        let background = tree.background();
        tree.visit_tiles(&mut |origin, log2, value| {
            if value.to_bits() == background.to_bits() {
                return;
            }
            let (a, b) = (
                origin.max(first),
                (origin + IVec3::splat((1i32 << log2) - 1)).min(last),
            );
            for x in a.x..=b.x {
                for y in a.y..=b.y {
                    if a.z <= b.z {
                        let i0 = index(IVec3::new(x, y, a.z));
                        values[i0..=i0 + (b.z - a.z) as usize].fill(value);
                    }
                }
            }
        });
        tree.visit_leaves(&mut |leaf| {
            let o = leaf.origin();
            // A leaf lies wholly inside the box or holds no active voxel and only the
            // background: clip it either way.
            let (a, b) = (o.max(first), (o + IVec3::splat(LEAF_DIM - 1)).min(last));
            for x in a.x..=b.x {
                for y in a.y..=b.y {
                    if a.z > b.z {
                        continue;
                    }
                    let row = (((x - o.x) * LEAF_DIM + (y - o.y)) * LEAF_DIM) as usize;
                    let src = &leaf.values[row + (a.z - o.z) as usize..=row + (b.z - o.z) as usize];
                    let i0 = index(IVec3::new(x, y, a.z));
                    values[i0..i0 + src.len()].copy_from_slice(src);
                }
            }
        });
        Some(DenseVoxels {
            first,
            dims,
            sx,
            sy,
            values,
        })
    }

    /// The index of the first voxel.
    pub fn first(&self) -> IVec3 {
        self.first
    }

    /// Voxels per axis.
    pub fn dims(&self) -> UVec3 {
        self.dims
    }

    /// The values, x slowest.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The values, taken out.
    pub fn into_values(self) -> Vec<f32> {
        self.values
    }

    /// The eight voxels of the cell whose lowest corner is `i`, in the order of
    /// [`crate::grid::BoxSampler`]'s cells (bits (4, 2, 1) the (x, y, z) step), when the
    /// whole cell lies in the box.
    #[inline]
    pub fn cell(&self, i: IVec3) -> Option<[f32; 8]> {
        // Wrapping: a point below the box becomes a huge unsigned offset.
        let r = (i - self.first).as_uvec3();
        if r.cmpge(self.dims - UVec3::ONE).any() {
            return None;
        }
        let o = r.x as usize * self.sx + r.y as usize * self.sy + r.z as usize;
        let (sx, sy) = (self.sx, self.sy);
        let v = self.values.get(o..=o + sx + sy + 1)?;
        Some([
            v[0],
            v[1],
            v[sy],
            v[sy + 1],
            v[sx],
            v[sx + 1],
            v[sx + sy],
            v[sx + sy + 1],
        ])
    }
}
