//! Internal nodes: 16³ slots over leaves (N4) and 32³ slots over N4 nodes (N5). Each slot
//! holds a child, or a constant tile that is active (value mask on) or not.

use glam::IVec3;

use super::leaf::Leaf;
use super::mask::BitMask;
use super::node::Node;

/// An internal node with `64 · W` slots over children of type `C`.
#[derive(Clone, Debug)]
pub struct Internal<C: Node, const W: usize> {
    origin: IVec3,
    /// Slots that hold a child.
    pub child_mask: BitMask<W>,
    /// Slots that hold an active tile.
    pub value_mask: BitMask<W>,
    /// Tile values (a child's slot holds 0, as OpenVDB writes).
    pub values: Box<[C::Value]>,
    children: Box<[Option<Box<C>>]>,
}

impl<C: Node, const W: usize> Internal<C, W> {
    /// Slots of the node.
    pub const SLOTS: usize = W * 64;
    /// log2 of the slots per axis (4 for N4, 5 for N5).
    pub const LOG2_DIM: u32 = (W * 64).trailing_zeros() / 3;

    /// The slot of `ijk`, x slowest and z fastest.
    #[inline]
    pub fn offset(ijk: IVec3) -> usize {
        let total_mask = (1i32 << Self::LOG2_TOTAL) - 1;
        let c = (ijk & total_mask) >> C::LOG2_TOTAL as i32;
        ((c.x << (2 * Self::LOG2_DIM)) | (c.y << Self::LOG2_DIM) | c.z) as usize
    }

    /// The child holding `ijk`, if that slot holds one (not a tile).
    #[inline]
    pub fn child_at(&self, ijk: IVec3) -> Option<&C> {
        self.children[Self::offset(ijk)].as_deref()
    }

    /// The index origin of slot `slot`.
    #[inline]
    pub fn slot_origin(&self, slot: usize) -> IVec3 {
        let s = slot as i32;
        let m = (1i32 << Self::LOG2_DIM) - 1;
        let c = IVec3::new(s >> (2 * Self::LOG2_DIM), (s >> Self::LOG2_DIM) & m, s & m);
        self.origin + (c << C::LOG2_TOTAL as i32)
    }

    /// The child in `slot`, if any.
    pub fn child(&self, slot: usize) -> Option<&C> {
        self.children[slot].as_deref()
    }

    /// Puts `child` in `slot` (its tile value becomes 0 and inactive).
    pub fn set_child(&mut self, slot: usize, child: Box<C>) {
        self.children[slot] = Some(child);
        self.child_mask.set(slot, true);
        self.value_mask.set(slot, false);
        self.values[slot] = C::Value::default();
    }

    /// The child in `slot`, made from its tile if the slot holds one.
    fn child_or_densify(&mut self, slot: usize) -> &mut C {
        if self.children[slot].is_none() {
            let origin = self.slot_origin(slot);
            let child = C::filled(origin, self.values[slot], self.value_mask.get(slot));
            self.set_child(slot, Box::new(child));
        }
        match self.children[slot].as_deref_mut() {
            Some(child) => child,
            None => unreachable!("the child was just created"),
        }
    }
}

impl<C: Node, const W: usize> Node for Internal<C, W> {
    type Value = C::Value;

    const LOG2_TOTAL: u32 = C::LOG2_TOTAL + (W * 64).trailing_zeros() / 3;

    fn origin(&self) -> IVec3 {
        self.origin
    }

    fn filled(origin: IVec3, value: C::Value, active: bool) -> Self {
        let origin = origin & !((1i32 << Self::LOG2_TOTAL) - 1);
        Self {
            origin,
            child_mask: BitMask::new(),
            value_mask: if active {
                BitMask::all_on()
            } else {
                BitMask::new()
            },
            values: vec![value; Self::SLOTS].into_boxed_slice(),
            children: (0..Self::SLOTS).map(|_| None).collect(),
        }
    }

    #[inline]
    fn probe(&self, ijk: IVec3) -> (C::Value, bool) {
        let slot = Self::offset(ijk);
        match &self.children[slot] {
            Some(child) => child.probe(ijk),
            None => (self.values[slot], self.value_mask.get(slot)),
        }
    }

    fn set(&mut self, ijk: IVec3, value: C::Value, active: bool) {
        let slot = Self::offset(ijk);
        self.child_or_densify(slot).set(ijk, value, active);
    }

    #[inline]
    fn probe_leaf(&self, ijk: IVec3) -> Option<&Leaf<C::Value>> {
        self.children[Self::offset(ijk)].as_ref()?.probe_leaf(ijk)
    }

    #[inline]
    fn probe_block(&self, ijk: IVec3) -> Result<&Leaf<C::Value>, (C::Value, bool)> {
        let slot = Self::offset(ijk);
        match &self.children[slot] {
            Some(child) => child.probe_block(ijk),
            None => Err((self.values[slot], self.value_mask.get(slot))),
        }
    }

    fn from_leaf(leaf: Box<Leaf<C::Value>>) -> Result<Box<Self>, Box<Leaf<C::Value>>> {
        Err(leaf)
    }

    fn insert_leaf(&mut self, leaf: Box<Leaf<C::Value>>) {
        let slot = Self::offset(leaf.origin());
        match C::from_leaf(leaf) {
            Ok(child) => self.set_child(slot, child),
            Err(leaf) => self.child_or_densify(slot).insert_leaf(leaf),
        }
    }

    fn set_tile(&mut self, origin: IVec3, log2_dim: u32, value: C::Value, active: bool) {
        let slot = Self::offset(origin);
        if log2_dim >= C::LOG2_TOTAL {
            self.children[slot] = None;
            self.child_mask.set(slot, false);
            self.value_mask.set(slot, active);
            self.values[slot] = value;
        } else {
            self.child_or_densify(slot)
                .set_tile(origin, log2_dim, value, active);
        }
    }

    fn visit_leaves<'a>(&'a self, f: &mut dyn FnMut(&'a Leaf<C::Value>)) {
        for slot in self.child_mask.iter_ones() {
            if let Some(child) = &self.children[slot] {
                child.visit_leaves(f);
            }
        }
    }

    fn visit_leaves_mut(&mut self, f: &mut dyn FnMut(&mut Leaf<C::Value>)) {
        for child in self.children.iter_mut().flatten() {
            child.visit_leaves_mut(f);
        }
    }

    fn for_each_value_mut(&mut self, f: &mut dyn FnMut(&mut C::Value)) {
        self.values.iter_mut().for_each(&mut *f);
        for child in self.children.iter_mut().flatten() {
            child.for_each_value_mut(f);
        }
    }

    fn visit_active_tiles(&self, f: &mut dyn FnMut(IVec3, u32, C::Value)) {
        for slot in self.value_mask.iter_ones() {
            f(self.slot_origin(slot), C::LOG2_TOTAL, self.values[slot]);
        }
        for child in self.children.iter().flatten() {
            child.visit_active_tiles(f);
        }
    }

    fn visit_tiles(&self, f: &mut dyn FnMut(IVec3, u32, C::Value)) {
        for (slot, child) in self.children.iter().enumerate() {
            match child {
                Some(child) => child.visit_tiles(f),
                None => f(self.slot_origin(slot), C::LOG2_TOTAL, self.values[slot]),
            }
        }
    }

    fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.values.len() * std::mem::size_of::<C::Value>()
            + self.children.len() * std::mem::size_of::<Option<Box<C>>>()
            + self
                .children
                .iter()
                .flatten()
                .map(|c| c.memory_bytes())
                .sum::<usize>()
    }

    fn prune_inactive(&mut self, background: C::Value) -> bool {
        for slot in 0..Self::SLOTS {
            if let Some(child) = &mut self.children[slot]
                && child.prune_inactive(background)
            {
                self.children[slot] = None;
                self.child_mask.set(slot, false);
                self.values[slot] = background;
            }
        }
        self.child_mask.is_off()
            && self.value_mask.is_off()
            && self.values.iter().all(|v| *v == background)
    }
}

/// A node of 16³ slots over leaves, spanning 128³ voxels.
pub type Node4<V = f32> = Internal<Leaf<V>, 64>;
/// A node of 32³ slots over [`Node4`]s, spanning 4096³ voxels.
pub type Node5<V = f32> = Internal<Node4<V>, 512>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_and_offsets_match_openvdb() {
        assert_eq!(<Node4>::LOG2_DIM, 4);
        assert_eq!(<Node5>::LOG2_DIM, 5);
        assert_eq!(<Node4>::LOG2_TOTAL, 7);
        assert_eq!(<Node5>::LOG2_TOTAL, 12);
        let ijk = IVec3::new(1000, -3, 77);
        // N4: (((x & 127) >> 3) << 8) | (((y & 127) >> 3) << 4) | ((z & 127) >> 3)
        let want4 =
            ((((1000 & 127) >> 3) << 8) | (((-3i32 & 127) >> 3) << 4) | ((77 & 127) >> 3)) as usize;
        assert_eq!(<Node4>::offset(ijk), want4);
        // (77 & 4095) >> 7 is 0: z lies in the first slot.
        let want5 = ((((1000 & 4095) >> 7) << 10) | (((-3i32 & 4095) >> 7) << 5)) as usize;
        assert_eq!(<Node5>::offset(ijk), want5);
        let n = <Node4>::filled(IVec3::new(128, -128, 0), 0.0, false);
        assert_eq!(
            n.slot_origin(<Node4>::offset(IVec3::new(200, -1, 9))),
            IVec3::new(200 & !7, -8, 8)
        );
    }
}
