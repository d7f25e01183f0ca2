//! The tree: a sparse root map of 4096³ regions over [`Node5`] children and root tiles.

use std::collections::BTreeMap;

use glam::IVec3;
use rayon::prelude::*;

use super::internal::{Node4, Node5};
use super::leaf::{LEAF_DIM, LEAF_LOG2_DIM, Leaf};
use super::node::Node;
use super::value::Value;

/// log2 of the voxels per axis of one root entry (a root tile or an N5 child).
pub const ROOT_TILE_LOG2_DIM: u32 = <Node5 as Node>::LOG2_TOTAL;

/// What the root holds for one 4096³ region.
#[derive(Clone, Debug)]
pub enum RootEntry<V: Value = f32> {
    /// A constant value over the whole region.
    Tile {
        /// The value.
        value: V,
        /// Whether the region's voxels are active.
        active: bool,
    },
    /// An internal node.
    Child(Box<Node5<V>>),
}

/// A float tree of OpenVDB's standard shape, 5-4-3.
///
/// Root entries are kept sorted by origin (x, then y, then z), the order OpenVDB's file
/// format requires for root children.
#[derive(Clone, Debug)]
pub struct Tree<V: Value = f32> {
    background: V,
    root: BTreeMap<(i32, i32, i32), RootEntry<V>>,
}

/// The root key of the region holding `ijk`.
#[inline]
fn root_key(ijk: IVec3) -> (i32, i32, i32) {
    let m = !((1i32 << ROOT_TILE_LOG2_DIM) - 1);
    (ijk.x & m, ijk.y & m, ijk.z & m)
}

impl<V: Value> Tree<V> {
    /// An empty tree: every voxel is the inactive `background`.
    pub fn new(background: V) -> Self {
        Self {
            background,
            root: BTreeMap::new(),
        }
    }

    /// The value of voxels nothing is stored for.
    pub fn background(&self) -> V {
        self.background
    }

    /// The root entries, sorted by origin.
    pub fn root_entries(&self) -> impl Iterator<Item = (IVec3, &RootEntry<V>)> {
        self.root
            .iter()
            .map(|(&(x, y, z), e)| (IVec3::new(x, y, z), e))
    }

    /// Sets the root entry at `origin` (a multiple of 4096 on each axis).
    pub fn set_root_entry(&mut self, origin: IVec3, entry: RootEntry<V>) {
        self.root.insert(root_key(origin), entry);
    }

    /// The value and active state of voxel `ijk`.
    #[inline]
    pub fn probe(&self, ijk: IVec3) -> (V, bool) {
        match self.root.get(&root_key(ijk)) {
            None => (self.background, false),
            Some(RootEntry::Tile { value, active }) => (*value, *active),
            Some(RootEntry::Child(n5)) => n5.probe(ijk),
        }
    }

    /// The value of voxel `ijk`.
    #[inline]
    pub fn get(&self, ijk: IVec3) -> V {
        self.probe(ijk).0
    }

    /// Whether voxel `ijk` is active.
    pub fn is_active(&self, ijk: IVec3) -> bool {
        self.probe(ijk).1
    }

    /// The stored leaf holding `ijk`, or else the value and active state of the tile (or the
    /// background) covering it: one walk for both.
    #[inline]
    pub fn probe_block(&self, ijk: IVec3) -> Result<&Leaf<V>, (V, bool)> {
        match self.root.get(&root_key(ijk)) {
            None => Err((self.background, false)),
            Some(RootEntry::Tile { value, active }) => Err((*value, *active)),
            Some(RootEntry::Child(n5)) => n5.probe_block(ijk),
        }
    }

    /// The stored level-1 internal node (16³ leaves, 128³ voxels) holding `ijk`, if any.
    #[inline]
    pub fn probe_node4(&self, ijk: IVec3) -> Option<&Node4<V>> {
        match self.root.get(&root_key(ijk))? {
            RootEntry::Child(n5) => n5.child_at(ijk),
            RootEntry::Tile { .. } => None,
        }
    }

    /// The stored leaf holding `ijk`, if any.
    #[inline]
    pub fn probe_leaf(&self, ijk: IVec3) -> Option<&Leaf<V>> {
        match self.root.get(&root_key(ijk))? {
            RootEntry::Child(n5) => n5.probe_leaf(ijk),
            RootEntry::Tile { .. } => None,
        }
    }

    fn n5_mut(&mut self, ijk: IVec3) -> &mut Node5<V> {
        let key = root_key(ijk);
        let background = self.background;
        let entry = self.root.entry(key).or_insert(RootEntry::Tile {
            value: background,
            active: false,
        });
        if let RootEntry::Tile { value, active } = *entry {
            *entry = RootEntry::Child(Box::new(Node5::filled(ijk, value, active)));
        }
        match entry {
            RootEntry::Child(n5) => n5,
            RootEntry::Tile { .. } => unreachable!("the tile was just made a child"),
        }
    }

    /// Sets voxel `ijk` to `value`, active.
    pub fn set(&mut self, ijk: IVec3, value: V) {
        self.set_with_state(ijk, value, true);
    }

    /// Sets voxel `ijk` to `value` with the given active state.
    pub fn set_with_state(&mut self, ijk: IVec3, value: V, active: bool) {
        self.n5_mut(ijk).set(ijk, value, active);
    }

    /// Puts `leaf` in the tree, replacing what was there.
    pub fn insert_leaf(&mut self, leaf: Box<Leaf<V>>) {
        let origin = leaf.origin();
        self.n5_mut(origin).insert_leaf(leaf);
    }

    /// Makes the region of `2^log2_dim` voxels at `origin` a constant tile:
    /// `log2_dim` 3 (an 8³ tile in an N4 node), 7 (a 128³ tile in an N5 node) or 12 (a root tile).
    pub fn set_tile(&mut self, origin: IVec3, log2_dim: u32, value: V, active: bool) {
        if log2_dim >= ROOT_TILE_LOG2_DIM {
            self.root
                .insert(root_key(origin), RootEntry::Tile { value, active });
        } else {
            self.n5_mut(origin)
                .set_tile(origin, log2_dim.max(LEAF_LOG2_DIM), value, active);
        }
    }

    /// Calls `f` on every leaf, in file order (root children sorted, then slot order).
    pub fn visit_leaves<'a>(&'a self, f: &mut dyn FnMut(&'a Leaf<V>)) {
        for entry in self.root.values() {
            if let RootEntry::Child(n5) = entry {
                n5.visit_leaves(f);
            }
        }
    }

    /// Calls `f` on every leaf mutably, in file order.
    pub fn visit_leaves_mut(&mut self, f: &mut dyn FnMut(&mut Leaf<V>)) {
        for entry in self.root.values_mut() {
            if let RootEntry::Child(n5) = entry {
                n5.visit_leaves_mut(f);
            }
        }
    }

    /// The leaves, in file order.
    pub fn leaves(&self) -> Vec<&Leaf<V>> {
        let mut out = Vec::new();
        self.visit_leaves(&mut |l| out.push(l));
        out
    }

    /// Calls `f(origin, log2_dim, value)` for every active tile at every level.
    pub fn visit_active_tiles(&self, f: &mut dyn FnMut(IVec3, u32, V)) {
        for (&(x, y, z), entry) in &self.root {
            match entry {
                RootEntry::Tile {
                    value,
                    active: true,
                } => f(IVec3::new(x, y, z), ROOT_TILE_LOG2_DIM, *value),
                RootEntry::Tile { .. } => {}
                RootEntry::Child(n5) => n5.visit_active_tiles(f),
            }
        }
    }

    /// Calls `f(origin, log2_dim, value)` for every tile at every level, active or not.
    pub fn visit_tiles(&self, f: &mut dyn FnMut(IVec3, u32, V)) {
        for (&(x, y, z), entry) in &self.root {
            match entry {
                RootEntry::Tile { value, .. } => f(IVec3::new(x, y, z), ROOT_TILE_LOG2_DIM, *value),
                RootEntry::Child(n5) => n5.visit_tiles(f),
            }
        }
    }

    /// Number of stored leaves.
    pub fn leaf_count(&self) -> usize {
        let mut n = 0;
        self.visit_leaves(&mut |_| n += 1);
        n
    }

    /// Number of active tiles at all levels.
    pub fn active_tile_count(&self) -> usize {
        let mut n = 0;
        self.visit_active_tiles(&mut |_, _, _| n += 1);
        n
    }

    /// Active voxels, counting each active tile's whole volume.
    pub fn active_voxel_count(&self) -> u64 {
        let mut n = 0u64;
        self.visit_leaves(&mut |l| n += l.active_count() as u64);
        self.visit_active_tiles(&mut |_, log2, _| n += 1u64 << (3 * log2));
        n
    }

    /// Inclusive index bounds of the active voxels and tiles; `None` when nothing is active.
    pub fn active_bbox(&self) -> Option<(IVec3, IVec3)> {
        // Leaves in parallel (a full leaf is its own box); min and max are exact in any order.
        let (mut lo, mut hi) = self
            .leaves()
            .par_iter()
            .map(|l| {
                if l.mask.is_on() {
                    return (l.origin(), l.origin() + IVec3::splat(LEAF_DIM - 1));
                }
                let (mut lo, mut hi) = (IVec3::MAX, IVec3::MIN);
                l.for_each_active(|ijk, _| {
                    lo = lo.min(ijk);
                    hi = hi.max(ijk);
                });
                (lo, hi)
            })
            .reduce(
                || (IVec3::MAX, IVec3::MIN),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        self.visit_active_tiles(&mut |o, log2, _| {
            lo = lo.min(o);
            hi = hi.max(o + IVec3::splat((1i32 << log2) - 1));
        });
        (lo.cmple(hi).all()).then_some((lo, hi))
    }
}

impl Tree<f32> {
    /// Smallest and largest finite active value (voxels and tiles), `None` when there is
    /// none, and the active voxels holding NaN and ±∞ (a tile counts all its voxels).
    pub fn active_min_max(&self) -> (Option<(f32, f32)>, u64, u64) {
        // Leaves in parallel, each to a `Range`, joined in any order: ordering by
        // `total_cmp` (−0 below +0) keeps the result the same for any split.
        let leaves = self
            .leaves()
            .par_iter()
            .map(|l| {
                let mut r = Range::EMPTY;
                l.for_each_active_value(|v| r.see(v, 1));
                r
            })
            .reduce(|| Range::EMPTY, Range::join);
        let mut r = leaves;
        self.visit_active_tiles(&mut |_, log2, v| r.see(v, 1u64 << (3 * log2)));
        (r.any.then_some((r.lo, r.hi)), r.nan, r.inf)
    }
}

/// Finite extremes and non-finite counts of some active values.
#[derive(Clone, Copy)]
struct Range {
    lo: f32,
    hi: f32,
    any: bool,
    nan: u64,
    inf: u64,
}

impl Range {
    const EMPTY: Range = Range {
        lo: f32::INFINITY,
        hi: f32::NEG_INFINITY,
        any: false,
        nan: 0,
        inf: 0,
    };

    fn see(&mut self, v: f32, count: u64) {
        if v.is_nan() {
            self.nan += count;
        } else if v.is_infinite() {
            self.inf += count;
        } else {
            if v.total_cmp(&self.lo).is_lt() {
                self.lo = v;
            }
            if v.total_cmp(&self.hi).is_gt() {
                self.hi = v;
            }
            self.any = true;
        }
    }

    fn join(a: Range, b: Range) -> Range {
        let mut r = a;
        r.nan += b.nan;
        r.inf += b.inf;
        if b.any {
            r.see(b.lo, 0);
            r.see(b.hi, 0);
        }
        r
    }
}

impl<V: Value> Tree<V> {
    /// Bytes of memory the tree uses.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self
                .root
                .values()
                .map(|e| {
                    std::mem::size_of::<((i32, i32, i32), RootEntry<V>)>()
                        + match e {
                            RootEntry::Child(n5) => n5.memory_bytes(),
                            RootEntry::Tile { .. } => 0,
                        }
                })
                .sum::<usize>()
    }

    /// Removes nodes without active voxels whose values are all the background, and
    /// inactive background root tiles (so empty leaves do not inflate readers' bounds).
    pub fn prune_inactive(&mut self) {
        let background = self.background;
        self.root.retain(|_, e| match e {
            RootEntry::Tile { value, active } => *active || *value != background,
            RootEntry::Child(n5) => !n5.prune_inactive(background),
        });
    }

    /// Applies `f` to every stored value — the background, root tiles, internal tiles,
    /// voxels — keeping the topology (how a grid is rescaled).
    pub fn map_values_in_place(&mut self, f: impl Fn(V) -> V) {
        self.background = f(self.background);
        for entry in self.root.values_mut() {
            match entry {
                RootEntry::Tile { value, .. } => *value = f(*value),
                RootEntry::Child(n5) => n5.for_each_value_mut(&mut |v| *v = f(*v)),
            }
        }
    }

    /// A tree of the same topology (leaves, masks, active tiles) whose active voxels and
    /// tiles hold `f(value)` and whose inactive ones hold `background`.
    pub fn map_active<U: Value>(&self, background: U, f: impl Fn(V) -> U) -> Tree<U> {
        let mut out = Tree::new(background);
        self.visit_leaves(&mut |leaf| {
            let mut l = Box::new(Leaf::new(leaf.origin(), background));
            l.mask = leaf.mask.clone();
            for i in leaf.mask.iter_ones() {
                l.values[i] = f(leaf.values[i]);
            }
            out.insert_leaf(l);
        });
        self.visit_active_tiles(&mut |origin, log2, v| out.set_tile(origin, log2, f(v), true));
        out
    }

    /// [`map_active`](Self::map_active) with each voxel's index point: `f(ijk, value)`; an
    /// active tile, one value, gets `f` at the index point of its centre.
    pub fn map_active_at<U: Value>(
        &self,
        background: U,
        f: impl Fn(glam::DVec3, V) -> U,
    ) -> Tree<U> {
        let mut out = Tree::new(background);
        self.visit_leaves(&mut |leaf| {
            let mut l = Box::new(Leaf::new(leaf.origin(), background));
            l.mask = leaf.mask.clone();
            for i in leaf.mask.iter_ones() {
                l.values[i] = f(leaf.coord(i).as_dvec3(), leaf.values[i]);
            }
            out.insert_leaf(l);
        });
        self.visit_active_tiles(&mut |origin, log2, v| {
            out.set_tile(origin, log2, f(tile_centre(origin, log2), v), true)
        });
        out
    }

    /// A tree of the same active voxels and tiles whose values are `block`'s and `tile`'s:
    /// `block(leaf, values)` fills the values of a leaf's voxels (offset order; only those
    /// its mask holds are kept), in parallel over the leaves; a tile is one value, `tile`'s at
    /// its centre. For values whose stencils overlap between neighbouring voxels (a curl),
    /// computed a leaf at a time.
    pub fn map_active_blocks<U: Value>(
        &self,
        background: U,
        block: impl Fn(&Leaf<V>, &mut [U]) + Sync,
        tile: impl Fn(glam::DVec3, V) -> U,
    ) -> Tree<U> {
        let leaves: Vec<Box<Leaf<U>>> = self
            .leaves()
            .par_iter()
            .map(|leaf| {
                let mut l = Box::new(Leaf::new(leaf.origin(), background));
                l.mask = leaf.mask.clone();
                block(leaf, &mut l.values[..]);
                for i in 0..l.values.len() {
                    if !l.mask.get(i) {
                        l.values[i] = background;
                    }
                }
                l
            })
            .collect();
        let mut out = Tree::new(background);
        for l in leaves {
            out.insert_leaf(l);
        }
        self.visit_active_tiles(&mut |origin, log2, v| {
            out.set_tile(origin, log2, tile(tile_centre(origin, log2), v), true)
        });
        out
    }

    /// A read accessor that caches the last leaf it visited.
    pub fn accessor(&self) -> Accessor<'_, V> {
        Accessor::new(self)
    }
}

/// The index point at the centre of the tile at `origin` of `2^log2` voxels a side: a tile
/// is one value, the one at its centre.
fn tile_centre(origin: IVec3, log2: u32) -> glam::DVec3 {
    origin.as_dvec3() + glam::DVec3::splat(((1i64 << log2) as f64 - 1.0) / 2.0)
}

/// Reads voxels, caching the 8³ blocks found, for coherent access patterns.
///
/// A block is a leaf or, where there is no leaf, the tile that covers its 8³ voxels (in a
/// 5-4-3 tree the smallest tile is one leaf's size, so every voxel of a missing leaf has
/// the same value): empty space costs one tree walk a block, not one a voxel. Eight blocks
/// are cached, in the slot given by the parities of the block's coordinates: the (up to)
/// eight blocks a trilinear cell straddles always land in different slots.
pub struct Accessor<'a, V: Value = f32> {
    tree: &'a Tree<V>,
    slots: [Option<(IVec3, Block<'a, V>)>; 8],
    /// The last level-1 node walked to and its origin: blocks under it need no walk from the
    /// root (OpenVDB's ValueAccessor caches every level the same way).
    node4: Option<(IVec3, &'a Node4<V>)>,
}

/// The voxels of one 8³ block: a leaf's, or one value for all of them.
#[derive(Clone, Copy, Debug)]
pub enum Block<'a, V: Value> {
    /// A leaf.
    Leaf(&'a Leaf<V>),
    /// No leaf: every voxel has this value and active state.
    Constant(V, bool),
}

impl<'a, V: Value> Accessor<'a, V> {
    /// An accessor of `tree` with nothing cached.
    pub fn new(tree: &'a Tree<V>) -> Self {
        Self {
            tree,
            slots: [None; 8],
            node4: None,
        }
    }

    /// The block of the 8³ voxels whose origin (each coordinate a multiple of 8) is
    /// `origin`.
    #[inline]
    pub fn block(&mut self, origin: IVec3) -> Block<'a, V> {
        let b: IVec3 = origin >> 3;
        let slot = ((b.x & 1) | (b.y & 1) << 1 | (b.z & 1) << 2) as usize;
        match self.slots[slot] {
            Some((o, block)) if o == origin => block,
            _ => self.fetch(origin, slot),
        }
    }

    /// Walks the tree for the block at `origin` and caches it (out of line, so that the
    /// cached case above inlines).
    #[inline(never)]
    fn fetch(&mut self, origin: IVec3, slot: usize) -> Block<'a, V> {
        let n4_origin = origin & !((1 << Node4::<V>::LOG2_TOTAL) - 1);
        let found = match self.node4 {
            Some((o, n4)) if o == n4_origin => n4.probe_block(origin),
            _ => match self.tree.probe_node4(origin) {
                Some(n4) => {
                    self.node4 = Some((n4_origin, n4));
                    n4.probe_block(origin)
                }
                None => self.tree.probe_block(origin),
            },
        };
        let block = match found {
            Ok(leaf) => Block::Leaf(leaf),
            Err((v, active)) => Block::Constant(v, active),
        };
        self.slots[slot] = Some((origin, block));
        block
    }

    /// The value and active state of voxel `ijk`.
    #[inline]
    pub fn probe(&mut self, ijk: IVec3) -> (V, bool) {
        match self.block(ijk & !7) {
            Block::Leaf(leaf) => leaf.probe(ijk),
            Block::Constant(v, active) => (v, active),
        }
    }

    /// The value of voxel `ijk`.
    #[inline]
    pub fn get(&mut self, ijk: IVec3) -> V {
        self.probe(ijk).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_get_across_levels_and_negative_coordinates() {
        let mut t = Tree::new(0.0);
        let pts = [
            IVec3::new(0, 0, 0),
            IVec3::new(-1, -1, -1),
            IVec3::new(4095, 4096, -4097),
            IVec3::new(9, 130, 7),
        ];
        for (i, p) in pts.iter().enumerate() {
            t.set(*p, i as f32 + 1.0);
        }
        for (i, p) in pts.iter().enumerate() {
            assert_eq!(t.probe(*p), (i as f32 + 1.0, true));
            let mut a = t.accessor();
            assert_eq!(a.get(*p), i as f32 + 1.0);
        }
        assert_eq!(t.probe(IVec3::new(1, 0, 0)), (0.0, false));
        assert_eq!(t.active_voxel_count(), 4);
        assert_eq!(t.leaf_count(), 4);
        assert_eq!(
            t.active_bbox(),
            Some((IVec3::new(-1, -1, -4097), IVec3::new(4095, 4096, 7)))
        );
        assert_eq!(t.active_min_max(), (Some((1.0, 4.0)), 0, 0));
        // Root entries come sorted by (x, y, z).
        let keys: Vec<IVec3> = t.root_entries().map(|(o, _)| o).collect();
        let mut sorted = keys.clone();
        sorted.sort_by_key(|v| (v.x, v.y, v.z));
        assert_eq!(keys, sorted);
    }

    #[test]
    fn tiles_at_every_level_and_densifying() {
        let mut t = Tree::new(0.0);
        t.set_tile(IVec3::new(8, 0, 0), 3, 0.5, true);
        t.set_tile(IVec3::new(128, 0, 0), 7, 0.25, true);
        t.set_tile(IVec3::new(-4096, 0, 0), 12, 2.0, true);
        assert_eq!(t.probe(IVec3::new(15, 7, 7)), (0.5, true));
        assert_eq!(t.probe(IVec3::new(16, 7, 7)), (0.0, false));
        assert_eq!(t.probe(IVec3::new(255, 127, 127)), (0.25, true));
        assert_eq!(t.probe(IVec3::new(-1, 4095, 0)), (2.0, true));
        assert_eq!(t.active_tile_count(), 3);
        assert_eq!(t.active_voxel_count(), 512 + 128u64.pow(3) + 4096u64.pow(3));
        // Writing into a tile turns it into a child that keeps the tile's other values.
        t.set(IVec3::new(9, 1, 1), 7.0);
        assert_eq!(t.probe(IVec3::new(9, 1, 1)), (7.0, true));
        assert_eq!(t.probe(IVec3::new(10, 1, 1)), (0.5, true));
        assert_eq!(t.active_voxel_count(), 512 + 128u64.pow(3) + 4096u64.pow(3));
        assert!(t.memory_bytes() > 0);
    }

    #[test]
    fn prune_drops_empty_leaves() {
        let mut t = Tree::new(0.0);
        t.set(IVec3::new(3, 3, 3), 1.0);
        t.set_with_state(IVec3::new(300, 3, 3), 0.0, false);
        assert_eq!(t.leaf_count(), 2);
        t.prune_inactive();
        assert_eq!(t.leaf_count(), 1);
        assert_eq!(t.get(IVec3::new(3, 3, 3)), 1.0);
    }
}
