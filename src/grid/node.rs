//! What every level of the tree does: the [`Node`] trait shared by leaves and internal nodes.

use glam::IVec3;

use super::leaf::{LEAF_LOG2_DIM, Leaf, LeafMask};
use super::value::Value;

/// A node of the 5-4-3 tree: a leaf (8³ voxels) or an internal node (16³ or 32³ slots,
/// each a child or a constant tile).
pub trait Node: Sized {
    /// What the voxels hold.
    type Value: Value;

    /// log2 of the voxels the node spans along one axis (leaf 3, N4 7, N5 12).
    const LOG2_TOTAL: u32;

    /// The index coordinate of the node's lowest voxel.
    fn origin(&self) -> IVec3;

    /// A node at `origin` whose every voxel is `value`, active or not.
    fn filled(origin: IVec3, value: Self::Value, active: bool) -> Self;

    /// The value and active state at `ijk`, which must lie inside the node.
    fn probe(&self, ijk: IVec3) -> (Self::Value, bool);

    /// Sets the value and active state at `ijk`, which must lie inside the node.
    fn set(&mut self, ijk: IVec3, value: Self::Value, active: bool);

    /// The leaf holding `ijk`, if it is stored (not a tile).
    fn probe_leaf(&self, ijk: IVec3) -> Option<&Leaf<Self::Value>>;

    /// The leaf holding `ijk`, or else the value and active state of the tile holding it:
    /// one walk for both.
    fn probe_block(&self, ijk: IVec3) -> Result<&Leaf<Self::Value>, (Self::Value, bool)>;

    /// `Ok(node)` when a leaf is this node type (the leaf level), else `Err(leaf)` back.
    fn from_leaf(leaf: Box<Leaf<Self::Value>>) -> Result<Box<Self>, Box<Leaf<Self::Value>>>;

    /// Puts `leaf` at its origin, replacing whatever was there.
    fn insert_leaf(&mut self, leaf: Box<Leaf<Self::Value>>);

    /// Makes the region of `2^log2_dim` voxels at `origin` a constant tile (replacing any
    /// child there); `log2_dim` is that of a child level below this node.
    fn set_tile(&mut self, origin: IVec3, log2_dim: u32, value: Self::Value, active: bool);

    /// Calls `f` on every leaf, in slot order.
    fn visit_leaves<'a>(&'a self, f: &mut dyn FnMut(&'a Leaf<Self::Value>));

    /// Calls `f` on every leaf, in slot order, mutably.
    fn visit_leaves_mut(&mut self, f: &mut dyn FnMut(&mut Leaf<Self::Value>));

    /// Calls `f` on every stored value below this node (tile values, child slots' zeros,
    /// leaf voxels), mutably.
    fn for_each_value_mut(&mut self, f: &mut dyn FnMut(&mut Self::Value));

    /// Calls `f(origin, log2_dim, value)` on every active tile below this node.
    fn visit_active_tiles(&self, f: &mut dyn FnMut(IVec3, u32, Self::Value));

    /// Calls `f(origin, log2_dim, value)` on every tile below this node, active or not.
    fn visit_tiles(&self, f: &mut dyn FnMut(IVec3, u32, Self::Value));

    /// Bytes of memory the node and everything below it use.
    fn memory_bytes(&self) -> usize;

    /// Drops children with no active voxel and inactive values all equal to `background`,
    /// turning them into inactive background tiles; returns true when the node itself is
    /// such a node.
    fn prune_inactive(&mut self, background: Self::Value) -> bool;
}

/// A leaf is the tree's bottom node (here, beside the trait, so the leaf's file needs
/// nothing of it).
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

    fn visit_tiles(&self, _f: &mut dyn FnMut(IVec3, u32, V)) {}

    fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
    }

    fn prune_inactive(&mut self, background: V) -> bool {
        self.mask.is_off() && self.values.iter().all(|v| *v == background)
    }
}
