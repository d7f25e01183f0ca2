//! Sparse grids of OpenVDB's shape: a [`Tree`] (5-4-3: root, 32³ and 16³ internal nodes,
//! 8³ leaves, tiles at every level) and an index-to-world [`Transform`].
//!
//! This module knows nothing of gases or of the file format: it is the in-memory data
//! structure that baking fills, the VDB writer and reader serialise, and the renderer samples.

mod dense;
mod internal;
pub(crate) mod leaf;
mod mask;
mod node;
mod sampler;
mod transform;
mod tree;
mod value;

use glam::{DVec3, IVec3};

pub use dense::DenseVoxels;
pub use internal::{Internal, Node4, Node5};
pub use leaf::{LEAF_DIM, LEAF_LOG2_DIM, LEAF_SIZE, Leaf, LeafMask};
pub use mask::BitMask;
pub use node::Node;
pub(crate) use sampler::trilinear;
pub use sampler::{BoxSampler, trilinear_weights};
pub use transform::{MapKind, Transform, voxel_center};
pub use tree::{Accessor, ROOT_TILE_LOG2_DIM, RootEntry, Tree};
pub use value::Value;

/// The 8³ leaves that cover the inclusive index range `lo..=hi`: the one count of a
/// bake's leaves (validation refuses a preset whose range needs more than
/// [`MAX_LEAVES`](crate::limits::MAX_LEAVES), the baker refuses such a gas object, the
/// budget estimates memory from it).
pub fn leaves_covering(lo: IVec3, hi: IVec3) -> u64 {
    let l = lo >> LEAF_LOG2_DIM as i32;
    let h = hi >> LEAF_LOG2_DIM as i32;
    let n = (h.as_i64vec3() - l.as_i64vec3() + glam::I64Vec3::ONE).max(glam::I64Vec3::ZERO);
    (n.x as u64)
        .saturating_mul(n.y as u64)
        .saturating_mul(n.z as u64)
}

/// A grid: values in a sparse tree (floats by default, or vectors), placed in the world
/// by a transform.
#[derive(Clone, Debug)]
pub struct Grid<V: Value = f32> {
    /// The voxels.
    pub tree: Tree<V>,
    /// Index to world.
    pub transform: Transform,
}

/// What `gasvdb info` and the bake summary report about a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct GridStats {
    /// Active voxels, counting tiles' whole volumes.
    pub active_voxels: u64,
    /// Stored leaves.
    pub leaves: usize,
    /// Active tiles at every level.
    pub active_tiles: usize,
    /// Inclusive index bounds of active voxels and tiles.
    pub index_bbox: Option<(IVec3, IVec3)>,
    /// World bounds of those voxels (centres ± half a voxel).
    pub world_bbox: Option<(DVec3, DVec3)>,
    /// Smallest and largest finite active value.
    pub min_max: Option<(f32, f32)>,
    /// Active voxels holding NaN.
    pub nan_voxels: u64,
    /// Active voxels holding ±∞.
    pub infinite_voxels: u64,
    /// Bytes of memory the tree uses.
    pub memory_bytes: usize,
}

impl Grid {
    /// An empty grid of background 0.
    pub fn new(transform: Transform) -> Self {
        Self {
            tree: Tree::new(0.0),
            transform,
        }
    }

    /// Counts, bounds, range and memory of the grid.
    pub fn stats(&self) -> GridStats {
        let index_bbox = self.tree.active_bbox();
        let (min_max, nan_voxels, infinite_voxels) = self.tree.active_min_max();
        GridStats {
            active_voxels: self.tree.active_voxel_count(),
            leaves: self.tree.leaf_count(),
            active_tiles: self.tree.active_tile_count(),
            index_bbox,
            world_bbox: index_bbox.map(|(lo, hi)| self.transform.world_bounds(lo, hi)),
            min_max,
            nan_voxels,
            infinite_voxels,
            memory_bytes: self.tree.memory_bytes(),
        }
    }
}

/// Which world axis is up in a grid gasvdb wrote: the chapter and OpenVDB use +Y, Blender +Z.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum UpAxis {
    /// +Y up (the chapter's frame, gasvdb's own).
    #[default]
    Y,
    /// +Z up (Blender's): world (x, y, z) of the Y-up scene is stored at (x, −z, y).
    Z,
}

impl UpAxis {
    /// `"y"` or `"z"`, as in the `gasvdb:up` metadata.
    pub fn name(self) -> &'static str {
        match self {
            UpAxis::Y => "y",
            UpAxis::Z => "z",
        }
    }
}

impl Grid {
    /// The grid turned from Y-up to Z-up by permuting index axes (not by rotating the
    /// transform, which vdb-rs cannot read): voxel (i, j, k) moves to (i, −k − 1, j) and the
    /// transform gains a translation of one voxel along y, so world (x, y, z) lands at
    /// (x, −z, y) — a rotation by +90° about x. Needs a uniform scale without translation.
    pub fn to_z_up(&self) -> Option<Grid> {
        self.permuted(
            |c| IVec3::new(c.x, -c.z - 1, c.y),
            |o, d| IVec3::new(o.x, -o.z - d, o.y),
            true,
        )
    }

    /// The inverse of [`to_z_up`](Self::to_z_up).
    pub fn to_y_up(&self) -> Option<Grid> {
        self.permuted(
            |c| IVec3::new(c.x, c.z, -c.y - 1),
            |o, d| IVec3::new(o.x, o.z, -o.y - d),
            false,
        )
    }

    fn permuted(
        &self,
        voxel: impl Fn(IVec3) -> IVec3,
        tile: impl Fn(IVec3, i32) -> IVec3,
        to_z: bool,
    ) -> Option<Grid> {
        let s = self.transform.axis_scale()?;
        let t = self.transform.translation();
        if !(s.x == s.y && s.y == s.z && s.x > 0.0) {
            return None;
        }
        let expected = if to_z {
            DVec3::ZERO
        } else {
            DVec3::new(0.0, s.y, 0.0)
        };
        if (t - expected).abs().max_element() > 1e-9 * s.x {
            return None;
        }
        let translation = if to_z {
            DVec3::new(0.0, s.y, 0.0)
        } else {
            DVec3::ZERO
        };
        let mut out = Grid::new(Transform::scale_translate(s, translation));
        out.tree = Tree::new(self.tree.background());
        self.tree
            .visit_leaves(&mut |l| l.for_each_active(|ijk, v| out.tree.set(voxel(ijk), v)));
        self.tree.visit_active_tiles(&mut |o, log2, v| {
            out.tree.set_tile(tile(o, 1 << log2), log2, v, true)
        });
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_up_is_a_rotation_about_x_and_round_trips() {
        let mut g = Grid::new(Transform::uniform(0.5));
        g.tree.set(IVec3::new(1, 2, 3), 1.0);
        g.tree.set_tile(IVec3::new(8, 16, -24), 3, 0.5, true);
        let z = g.to_z_up().unwrap();
        // World (0.5, 1.0, 1.5) of the Y-up voxel is found at (0.5, −1.5, 1.0).
        let w = z.transform.index_to_world(DVec3::new(1.0, -4.0, 2.0));
        assert!((w - DVec3::new(0.5, -1.5, 1.0)).length() < 1e-12);
        assert_eq!(z.tree.get(IVec3::new(1, -4, 2)), 1.0);
        assert_eq!(z.tree.active_voxel_count(), g.tree.active_voxel_count());
        assert_eq!(z.tree.active_tile_count(), 1);
        let back = z.to_y_up().unwrap();
        assert_eq!(back.tree.get(IVec3::new(1, 2, 3)), 1.0);
        assert_eq!(back.tree.probe(IVec3::new(15, 23, -17)), (0.5, true));
        assert_eq!(back.transform, g.transform);
        assert!(
            Grid::new(Transform::scale_translate(
                DVec3::new(1.0, 2.0, 1.0),
                DVec3::ZERO
            ))
            .to_z_up()
            .is_none()
        );
    }
}
