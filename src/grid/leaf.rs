//! Leaf nodes: 8³ voxels with a value mask (the active voxels).

use glam::IVec3;

use super::mask::BitMask;
use super::value::Value;

/// log2 of a leaf's voxels per axis.
pub const LEAF_LOG2_DIM: u32 = 3;
/// Voxels per axis of a leaf.
pub const LEAF_DIM: i32 = 1 << LEAF_LOG2_DIM;
/// Voxels in a leaf.
pub const LEAF_SIZE: usize = 1 << (3 * LEAF_LOG2_DIM);

/// The slot of `ijk` inside its leaf: `((x & 7) << 6) | ((y & 7) << 3) | (z & 7)`.
#[inline]
pub(crate) fn offset(ijk: IVec3) -> usize {
    let m = LEAF_DIM - 1;
    (((ijk.x & m) << (2 * LEAF_LOG2_DIM)) | ((ijk.y & m) << LEAF_LOG2_DIM) | (ijk.z & m)) as usize
}

/// The value mask of a leaf.
pub type LeafMask = BitMask<{ LEAF_SIZE / 64 }>;

/// A leaf: the values of 8³ voxels and which of them are active.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf<V: Value = f32> {
    pub(super) origin: IVec3,
    /// Active voxels.
    pub mask: LeafMask,
    /// Values, `x` slowest, `z` fastest.
    pub values: [V; LEAF_SIZE],
}

impl<V: Value> Leaf<V> {
    /// A leaf at `origin` (rounded down to a multiple of 8) with every voxel `value`,
    /// inactive.
    pub fn new(origin: IVec3, value: V) -> Self {
        Self {
            origin: origin & !(LEAF_DIM - 1),
            mask: LeafMask::new(),
            values: [value; LEAF_SIZE],
        }
    }

    /// The slot of `ijk` inside its leaf: `((x & 7) << 6) | ((y & 7) << 3) | (z & 7)`.
    #[inline]
    pub fn offset(ijk: IVec3) -> usize {
        offset(ijk)
    }

    /// The index coordinate of slot `offset`.
    #[inline]
    pub fn coord(&self, offset: usize) -> IVec3 {
        let o = offset as i32;
        let m = LEAF_DIM - 1;
        self.origin + IVec3::new(o >> (2 * LEAF_LOG2_DIM), (o >> LEAF_LOG2_DIM) & m, o & m)
    }

    /// Number of active voxels.
    pub fn active_count(&self) -> usize {
        self.mask.count_ones()
    }

    /// The value when every voxel is active and equal: the leaf can be a tile.
    pub fn constant_value(&self) -> Option<V> {
        let first = self.values[0];
        (self.mask.is_on() && self.values.iter().all(|v| *v == first)).then_some(first)
    }

    /// Calls `f(value)` for every active voxel, in slot order (a full leaf without bit
    /// tests).
    pub fn for_each_active_value(&self, mut f: impl FnMut(V)) {
        if self.mask.is_on() {
            self.values.iter().for_each(|v| f(*v));
        } else {
            for i in self.mask.iter_ones() {
                f(self.values[i]);
            }
        }
    }

    /// Calls `f(ijk, value)` for every active voxel, in slot order.
    pub fn for_each_active(&self, mut f: impl FnMut(IVec3, V)) {
        for i in self.mask.iter_ones() {
            f(self.coord(i), self.values[i]);
        }
    }
}
