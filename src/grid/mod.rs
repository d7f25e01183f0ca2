//! Sparse grids of OpenVDB's shape: a [`Tree`] (5-4-3: root, 32³ and 16³ internal nodes,
//! 8³ leaves, tiles at every level) and an index-to-world [`Transform`].
//!
//! This module knows nothing of gases or of the file format: it is the in-memory data
//! structure that baking fills, the VDB writer and reader serialise, and the renderer samples.

pub mod internal;
pub mod leaf;
pub mod mask;
pub mod node;
pub mod sampler;
pub mod transform;
pub mod tree;

use glam::{DVec3, IVec3};

pub use internal::{Internal, Node4, Node5};
pub use leaf::{LEAF_DIM, LEAF_LOG2_DIM, LEAF_SIZE, Leaf, LeafMask};
pub use mask::BitMask;
pub use node::Node;
pub use sampler::BoxSampler;
pub use transform::{MapKind, Transform};
pub use tree::{Accessor, ROOT_TILE_LOG2_DIM, RootEntry, Tree};

/// A float grid: values in a sparse tree, placed in the world by a transform.
#[derive(Clone, Debug)]
pub struct Grid {
    /// The voxels.
    pub tree: Tree,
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
    /// Smallest and largest active value.
    pub min_max: Option<(f32, f32)>,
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
        GridStats {
            active_voxels: self.tree.active_voxel_count(),
            leaves: self.tree.leaf_count(),
            active_tiles: self.tree.active_tile_count(),
            index_bbox,
            world_bbox: index_bbox.map(|(lo, hi)| self.transform.world_bounds(lo, hi)),
            min_max: self.tree.active_min_max(),
            memory_bytes: self.tree.memory_bytes(),
        }
    }
}
