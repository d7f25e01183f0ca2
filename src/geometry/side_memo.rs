//! The distances and sides of a mesh envelope's voxels, kept for the next bake of the same
//! voxels: a live preview re-bakes a gas at every edit with the same envelope on the same
//! lattice, and there a mesh's distance search and winding number are most of the work
//! (fog-knot at 64³: about nine tenths of the bake). An edit of the density, the noise, the
//! frame or a narrower envelope (less falloff or turbulence) reads them back; one of the
//! mesh, its placement or the grid keys a new memo, and a wider envelope finds them again.
//!
//! What is kept is what the envelope computed (`crate::vdf::Enveloped`): per voxel a lower
//! bound of its distance to the surface, exact below the search's reach, and its side.
//! The envelope's values from them are the ones it computes afresh (its distances beyond
//! the reach are all the reach, its sides carried only where a neighbour vouches for them),
//! so a bake is byte for byte the same with the memo cold or warm. Sides kept under a search
//! reach serve any bake that searches no farther: a distance exact below the longer reach
//! is exact below the shorter, and a lower bound at or past it is past the shorter too.
//!
//! The memo holds one key's blocks and at most [`MEMO_VOXELS`] voxels (a 128³ preview):
//! a larger bake fills it and then keeps no more (nothing of a final bake's size stays in
//! memory).

use std::collections::HashMap;
use std::sync::Mutex;

use glam::IVec3;

use super::Placement;

/// Most voxels the memo holds (8 bytes each: 16 MiB).
pub const MEMO_VOXELS: usize = 1 << 21;

/// A voxel's kept distance (a lower bound, exact below the reach; NaN: not computed) and
/// side (inside the mesh).
pub type Side = (f32, bool);

struct Memo {
    key: u64,
    /// How far the kept distances were searched.
    reach: f32,
    voxels: usize,
    blocks: HashMap<(IVec3, IVec3), Box<[Side]>>,
}

/// A memo of one key's blocks ([`ENVELOPE_SIDES`] is the bakes').
pub struct SideMemo {
    memo: Mutex<Option<Memo>>,
}

/// The memo the mesh envelopes of every bake in this process share.
pub static ENVELOPE_SIDES: SideMemo = SideMemo::new();

/// The key of a mesh envelope's voxels: the mesh (its digest), where it is, the lattice's
/// voxel size and whether sides are asked for (a shell's are not).
pub fn memo_key(mesh_digest: u64, placement: &Placement, voxel_size: f64, sides: bool) -> u64 {
    let mut words = [0u8; 32];
    for (chunk, w) in words.chunks_exact_mut(4).zip(placement.key_words()) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    super::mesh_key(&[
        &mesh_digest.to_le_bytes(),
        &voxel_size.to_bits().to_le_bytes(),
        &words,
        &[u8::from(sides)],
    ])
}

impl SideMemo {
    /// An empty memo.
    pub const fn new() -> Self {
        Self {
            memo: Mutex::new(None),
        }
    }

    /// Copies the kept sides of the block `lo..=hi` under `key` into `out` (one per voxel,
    /// in the block's order), when they were searched at least as far as `reach`: false,
    /// and `out` untouched, when none are kept.
    pub fn recall(&self, key: u64, reach: f32, lo: IVec3, hi: IVec3, out: &mut [Side]) -> bool {
        let Ok(memo) = self.memo.lock() else {
            return false;
        };
        match memo.as_ref() {
            Some(m) if m.key == key && reach <= m.reach => match m.blocks.get(&(lo, hi)) {
                Some(kept) if kept.len() == out.len() => {
                    out.copy_from_slice(kept);
                    true
                }
                _ => false,
            },
            _ => false,
        }
    }

    /// Keeps the sides of the block `lo..=hi` under `key`, searched as far as `reach` (a
    /// new key, or a farther reach, forgets the old ones; sides of a shorter reach than
    /// those kept are not kept); nothing once the memo holds [`MEMO_VOXELS`].
    pub fn keep(&self, key: u64, reach: f32, lo: IVec3, hi: IVec3, sides: &[Side]) {
        let Ok(mut memo) = self.memo.lock() else {
            return;
        };
        let m = match memo.as_mut() {
            Some(m) if m.key == key && reach == m.reach => m,
            Some(m) if m.key == key && reach < m.reach => return,
            _ => memo.insert(Memo {
                key,
                reach,
                voxels: 0,
                blocks: HashMap::new(),
            }),
        };
        let before = m.blocks.get(&(lo, hi)).map_or(0, |b| b.len());
        if m.voxels - before + sides.len() > MEMO_VOXELS {
            return;
        }
        m.voxels = m.voxels - before + sides.len();
        m.blocks.insert((lo, hi), sides.into());
    }

    /// The voxels kept, under whichever key.
    pub fn voxels(&self) -> usize {
        self.memo
            .lock()
            .ok()
            .and_then(|m| m.as_ref().map(|m| m.voxels))
            .unwrap_or(0)
    }

    /// Forgets every kept side.
    pub fn forget(&self) {
        if let Ok(mut memo) = self.memo.lock() {
            *memo = None;
        }
    }
}

impl Default for SideMemo {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block comes back as kept under its key, not under another key or block, and a
    /// new key forgets the old one's blocks.
    #[test]
    fn kept_blocks_come_back_under_their_key_alone() {
        let p = Placement::default();
        let k = memo_key(7, &p, 0.05, true);
        let other = memo_key(7, &p, 0.05, false);
        assert_ne!(k, other);
        let (lo, hi) = (IVec3::new(-8, 0, 8), IVec3::new(-1, 7, 15));
        let sides: Vec<Side> = (0..512).map(|i| (i as f32 * 0.01, i % 3 == 0)).collect();
        let memo = SideMemo::new();
        memo.keep(k, 0.3, lo, hi, &sides);
        let mut out = vec![(f32::NAN, false); 512];
        assert!(memo.recall(k, 0.3, lo, hi, &mut out));
        assert!(memo.recall(k, 0.2, lo, hi, &mut out));
        assert_eq!(out, sides);
        let mut fresh = vec![(f32::NAN, false); 512];
        assert!(!memo.recall(k, 0.3, lo + IVec3::X, hi, &mut fresh));
        // Searched not as far as asked: not kept.
        assert!(!memo.recall(k, 0.31, lo, hi, &mut fresh));
        // A shorter search's sides are not kept over the farther ones.
        memo.keep(k, 0.2, lo, hi, &sides[..]);
        assert!(memo.recall(k, 0.3, lo, hi, &mut out));
        assert!(!memo.recall(other, 0.3, lo, hi, &mut fresh));
        memo.keep(other, 0.3, lo, hi, &sides);
        assert!(!memo.recall(k, 0.3, lo, hi, &mut fresh));
        assert!(fresh.iter().all(|s| s.0.is_nan()));
        memo.forget();
        assert!(!memo.recall(other, 0.3, lo, hi, &mut fresh));
    }

    /// The memo keeps no more than its share of voxels.
    #[test]
    fn the_memo_stops_at_its_size() {
        let memo = SideMemo::new();
        let k = memo_key(1, &Placement::default(), 1.0, false);
        let block = vec![(1.0, false); 512];
        let blocks = MEMO_VOXELS / 512;
        for i in 0..blocks as i32 + 3 {
            memo.keep(k, 1.0, IVec3::splat(i), IVec3::splat(i + 7), &block);
        }
        let mut out = vec![(f32::NAN, false); 512];
        let last = blocks as i32 - 1;
        assert!(memo.recall(k, 1.0, IVec3::splat(last), IVec3::splat(last + 7), &mut out));
        assert!(!memo.recall(
            k,
            1.0,
            IVec3::splat(last + 1),
            IVec3::splat(last + 8),
            &mut out
        ));
    }
}
