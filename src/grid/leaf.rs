//! Leaf nodes: 8³ voxels with a value mask (the active voxels).

use glam::IVec3;

use super::mask::BitMask;
use super::node::Node;
use super::value::Value;

/// log2 of a leaf's voxels per axis.
pub const LEAF_LOG2_DIM: u32 = 3;
/// Voxels per axis of a leaf.
pub const LEAF_DIM: i32 = 1 << LEAF_LOG2_DIM;
/// Voxels in a leaf.
pub const LEAF_SIZE: usize = 1 << (3 * LEAF_LOG2_DIM);

/// The slot of `ijk` inside its leaf: `((x & 7) << 6) | ((y & 7) << 3) | (z & 7)`.
#[inline]
pub fn offset(ijk: IVec3) -> usize {
    let m = LEAF_DIM - 1;
    (((ijk.x & m) << (2 * LEAF_LOG2_DIM)) | ((ijk.y & m) << LEAF_LOG2_DIM) | (ijk.z & m)) as usize
}

/// The value mask of a leaf.
pub type LeafMask = BitMask<{ LEAF_SIZE / 64 }>;

/// A leaf: the values of 8³ voxels and which of them are active.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf<V: Value = f32> {
    origin: IVec3,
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

impl<V: Value> Node for Leaf<V> {
    type Value = V;

    const LOG2_TOTAL: u32 = LEAF_LOG2_DIM;

    fn origin(&self) -> IVec3 {
        self.origin
    }

    fn filled(origin: IVec3, value: V, active: bool) -> Self {
        let mut leaf = Leaf::new(origin, value);
        if active {
            leaf.mask = LeafMask::all_on();
        }
        leaf
    }

    #[inline]
    fn probe(&self, ijk: IVec3) -> (V, bool) {
        let i = Self::offset(ijk);
        (self.values[i], self.mask.get(i))
    }

    fn set(&mut self, ijk: IVec3, value: V, active: bool) {
        let i = Self::offset(ijk);
        self.values[i] = value;
        self.mask.set(i, active);
    }

    fn probe_leaf(&self, _ijk: IVec3) -> Option<&Leaf<V>> {
        Some(self)
    }

    #[inline]
    fn probe_block(&self, _ijk: IVec3) -> Result<&Leaf<V>, (V, bool)> {
        Ok(self)
    }

    fn from_leaf(leaf: Box<Leaf<V>>) -> Result<Box<Self>, Box<Leaf<V>>> {
        Ok(leaf)
    }

    fn insert_leaf(&mut self, leaf: Box<Leaf<V>>) {
        *self = *leaf;
    }

    fn set_tile(&mut self, _origin: IVec3, _log2_dim: u32, value: V, active: bool) {
        *self = Leaf::filled(self.origin, value, active);
    }

    fn visit_leaves<'a>(&'a self, f: &mut dyn FnMut(&'a Leaf<V>)) {
        f(self)
    }

    fn visit_leaves_mut(&mut self, f: &mut dyn FnMut(&mut Leaf<V>)) {
        f(self)
    }

    fn for_each_value_mut(&mut self, f: &mut dyn FnMut(&mut V)) {
        self.values.iter_mut().for_each(f);
    }

    fn visit_active_tiles(&self, _f: &mut dyn FnMut(IVec3, u32, V)) {}

    fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
    }

    fn prune_inactive(&mut self, background: V) -> bool {
        self.mask.is_off() && self.values.iter().all(|v| *v == background)
    }
}
