//! The writer: grids to the bytes of a `.vdb` file (format 224).

use std::io::{self, Cursor, Seek, SeekFrom, Write};

use glam::IVec3;
use rayon::prelude::*;

use super::bytes::ByteWriter;
use super::error::VdbError;
use super::format::*;
use super::map::write_transform;
use super::metadata::{MetaValue, Metadata};
use super::values::{ArrayFormat, VdbValue, write_value_array};
use super::{GridRef, Storage, VdbGrid};
use crate::grid::{Internal, Leaf, Node, RootEntry, Tree};
use crate::progress::Progress;

/// Leaves encoded in parallel per batch before they are written in order.
const LEAF_BATCH: usize = 2048;

/// Checks that the grids can go into one file: non-empty, unique names.
pub(super) fn check(grids: &[GridRef<'_>]) -> Result<(), VdbError> {
    let mut names = std::collections::HashSet::new();
    for g in grids {
        let name = g.name();
        if name.is_empty() {
            return Err(VdbError::Write("a grid has an empty name".into()));
        }
        if !names.insert(name) {
            return Err(VdbError::Write(format!(
                "two grids are named `{name}`; names must be unique"
            )));
        }
    }
    Ok(())
}

/// The whole file for `grids`, with `file_metadata` at file level, in memory.
pub(super) fn encode(grids: &[GridRef<'_>], file_metadata: &Metadata) -> Result<Vec<u8>, VdbError> {
    check(grids)?;
    let mut out = Cursor::new(Vec::new());
    write_to(&mut out, grids, file_metadata, &()).map_err(|e| VdbError::Write(e.to_string()))?;
    Ok(out.into_inner())
}

/// Streams the file for `grids` (already [`check`]ed) to `w`; returns its size.
///
/// Leaf buffers are encoded in parallel batches and written in order, so memory stays at
/// the grids plus one batch; the descriptors' offsets and the UUID are patched in at the
/// end. The UUID is derived from the bytes written, so the same grids give the same file.
pub(super) fn write_to<W: Write + Seek>(
    w: &mut W,
    grids: &[GridRef<'_>],
    file_metadata: &Metadata,
    progress: &dyn Progress,
) -> io::Result<u64> {
    let start = w.stream_position()?;
    let mut head = Vec::with_capacity(HEADER_LEN);
    head.put_i64(MAGIC);
    head.put_u32(FILE_VERSION);
    head.put_u32(LIBRARY_VERSION.0);
    head.put_u32(LIBRARY_VERSION.1);
    head.push(1); // has grid offsets
    let uuid_at = start + head.len() as u64;
    head.extend_from_slice(&[b'0'; UUID_LEN]);
    w.write_all(&head)?;
    let mut out = Hashed::new(w);
    let mut meta = Vec::new();
    file_metadata.write_to(&mut meta);
    meta.put_i32(grids.len() as i32);
    out.write_all(&meta)?;
    let leaves: usize = grids
        .iter()
        .map(|g| match g {
            GridRef::Float(g) => g.grid.tree.leaf_count(),
            GridRef::Vector(g) => g.grid.tree.leaf_count(),
        })
        .sum();
    progress.begin(leaves as u64);
    for g in grids {
        match g {
            GridRef::Float(g) => write_grid(&mut out, g, progress)?,
            GridRef::Vector(g) => write_grid(&mut out, g, progress)?,
        }
    }
    let end = out.position()?;
    let uuid = out.uuid();
    w.seek(SeekFrom::Start(uuid_at))?;
    w.write_all(uuid.as_bytes())?;
    w.seek(SeekFrom::Start(end))?;
    w.flush()?;
    Ok(end - start)
}

/// Writes one grid: descriptor, body prefix, then the leaf buffers in parallel batches.
fn write_grid<V: VdbValue, W: Write + Seek>(
    out: &mut Hashed<'_, W>,
    g: &VdbGrid<V>,
    progress: &dyn Progress,
) -> io::Result<()> {
    let type_name = grid_type::<V>(g.storage);
    let mut descriptor = Vec::new();
    descriptor.put_str(&g.name);
    descriptor.put_str(&type_name);
    descriptor.put_str("");
    let offsets_at = out.position()? + descriptor.len() as u64;
    descriptor.extend_from_slice(&[0u8; 24]);
    out.write_all(&descriptor)?;
    let grid_pos = out.position()?;
    let (prefix, f) = body_prefix(g);
    out.write_all(&prefix)?;
    let block_pos = out.position()?;
    let leaves = g.grid.tree.leaves();
    for batch in leaves.chunks(LEAF_BATCH) {
        // Encoded and digested in parallel; written and folded into the file's hash in order.
        let encoded: Vec<(Vec<u8>, Digest)> = batch
            .par_iter()
            .map(|leaf| {
                let mut b = Vec::with_capacity(64 + 2048 + 16);
                leaf.mask.write_to(&mut b);
                write_value_array(&mut b, &leaf.values, leaf.mask.words(), None, f);
                let d = digest(&b);
                (b, d)
            })
            .collect();
        for (b, d) in &encoded {
            out.write_digested(b, *d)?;
        }
        progress.advance(batch.len() as u64);
    }
    let end_pos = out.position()?;
    let mut offsets = Vec::with_capacity(24);
    for v in [grid_pos, block_pos, end_pos] {
        offsets.put_i64(v as i64);
    }
    out.patch(offsets_at, &offsets, end_pos)?;
    Ok(())
}

/// A 128-bit digest of a byte run: two lanes of a multiply-xorshift over its 8-byte words
/// (the tail zero-padded), then its length.
type Digest = [u64; 2];

/// The [`Digest`] of `bytes`.
fn digest(bytes: &[u8]) -> Digest {
    const SEEDS: [u64; 2] = [0x9E37_79B9_7F4A_7C15, 0xC2B2_AE3D_27D4_EB4F];
    const M: u64 = 0xFF51_AFD7_ED55_8CCD;
    let mut h = SEEDS;
    let mut mix = |w: u64| {
        for (k, hk) in h.iter_mut().enumerate() {
            let x = (*hk ^ w ^ (k as u64).wrapping_mul(SEEDS[1])).wrapping_mul(M);
            *hk = x ^ (x >> 29);
        }
    };
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        let mut a = [0u8; 8];
        a.copy_from_slice(w);
        mix(u64::from_le_bytes(a));
    }
    let tail = words.remainder();
    if !tail.is_empty() {
        let mut a = [0u8; 8];
        a[..tail.len()].copy_from_slice(tail);
        mix(u64::from_le_bytes(a));
    }
    mix(bytes.len() as u64);
    h
}

/// A writer that hashes what goes through it for the UUID: each run of bytes is
/// [`digest`]ed and the digests are folded in order (leaf buffers are digested in parallel
/// as they are encoded).
struct Hashed<'a, W: Write + Seek> {
    w: &'a mut W,
    h: [u64; 2],
}

impl<'a, W: Write + Seek> Hashed<'a, W> {
    fn new(w: &'a mut W) -> Self {
        Self {
            w,
            h: [0xcbf2_9ce4_8422_2325, 0x8422_2325_cbf2_9ce4],
        }
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.write_digested(bytes, digest(bytes))
    }

    /// Writes `bytes`, whose digest `d` is, folding `d` into the hash.
    fn write_digested(&mut self, bytes: &[u8], d: Digest) -> io::Result<()> {
        for (hk, dk) in self.h.iter_mut().zip(d) {
            let x = (*hk ^ dk).wrapping_mul(0x0000_0100_0000_01b3);
            *hk = x ^ (x >> 31);
        }
        self.w.write_all(bytes)
    }

    fn position(&mut self) -> io::Result<u64> {
        self.w.stream_position()
    }

    /// Overwrites the bytes at `at` (not hashed: they follow from what was), then returns to `end`.
    fn patch(&mut self, at: u64, bytes: &[u8], end: u64) -> io::Result<()> {
        self.w.seek(SeekFrom::Start(at))?;
        self.w.write_all(bytes)?;
        self.w.seek(SeekFrom::Start(end))?;
        Ok(())
    }

    /// A version-8 UUID (RFC 9562) from the hash.
    fn uuid(&self) -> String {
        let mut b = [0u8; 16];
        b[..8].copy_from_slice(&self.h[0].to_be_bytes());
        b[8..].copy_from_slice(&self.h[1].to_be_bytes());
        b[6] = (b[6] & 0x0f) | 0x80;
        b[8] = (b[8] & 0x3f) | 0x80;
        let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
        format!(
            "{}-{}-{}-{}-{}",
            &hex[..8],
            &hex[8..12],
            &hex[12..16],
            &hex[16..20],
            &hex[20..]
        )
    }
}

/// The grid type name for the storage.
pub(super) fn grid_type<V: VdbValue>(storage: Storage) -> String {
    if storage.half {
        format!("{}{HALF_FLOAT_SUFFIX}", V::TREE_TYPE)
    } else {
        V::TREE_TYPE.to_string()
    }
}

/// The grid's metadata as written: the caller's entries plus the standard ones, sorted.
pub(super) fn grid_metadata<V: VdbValue>(g: &VdbGrid<V>) -> Metadata {
    let tree = &g.grid.tree;
    let mut m = g.metadata.clone();
    for key in [
        META_NAME,
        META_IS_HALF,
        META_BBOX_MIN,
        META_BBOX_MAX,
        META_VOXEL_COUNT,
        META_MEM_BYTES,
        META_COMPRESSION,
    ] {
        m.remove(key);
    }
    m.insert(META_NAME, MetaValue::String(g.name.clone()));
    if g.storage.half {
        m.insert(META_IS_HALF, MetaValue::Bool(true));
    }
    let (lo, hi) = tree.active_bbox().unwrap_or((IVec3::MAX, IVec3::MIN));
    m.insert(META_BBOX_MIN, MetaValue::Vec3i(lo));
    m.insert(META_BBOX_MAX, MetaValue::Vec3i(hi));
    m.insert(
        META_VOXEL_COUNT,
        MetaValue::Int64(tree.active_voxel_count().min(i64::MAX as u64) as i64),
    );
    m.insert(META_MEM_BYTES, MetaValue::Int64(tree.memory_bytes() as i64));
    m.insert(
        META_COMPRESSION,
        MetaValue::String(g.storage.codec.description(true).into()),
    );
    m.sort();
    m
}

/// The start of a grid body — flags, metadata, transform, topology — and the format of
/// its value arrays (the leaf buffers follow).
fn body_prefix<V: VdbValue>(g: &VdbGrid<V>) -> (Vec<u8>, ArrayFormat<V>) {
    let tree = &g.grid.tree;
    let storage = g.storage;
    let background = if storage.half {
        tree.background().rounded_to_half()
    } else {
        tree.background()
    };
    let f = ArrayFormat {
        codec: storage.codec,
        half: storage.half,
        mask_compressed: true,
        background,
    };
    let mut out = Vec::new();
    out.put_u32(COMPRESS_ACTIVE_MASK | storage.codec.flag());
    grid_metadata(g).write_to(&mut out);
    write_transform(&mut out, &g.grid.transform);
    write_topology(&mut out, tree, background, f);
    (out, f)
}

/// Appends a value's components as f32.
fn put_value<V: VdbValue>(out: &mut Vec<u8>, v: V) {
    let mut c = Vec::with_capacity(3);
    v.push_components(&mut c);
    c.iter().for_each(|x| out.put_f32(*x));
}

fn write_topology<V: VdbValue>(
    out: &mut Vec<u8>,
    tree: &Tree<V>,
    background: V,
    f: ArrayFormat<V>,
) {
    out.put_i32(1);
    put_value(out, background);
    let entries: Vec<_> = tree.root_entries().collect();
    let tiles: Vec<_> = entries
        .iter()
        .filter_map(|(o, e)| match e {
            RootEntry::Tile { value, active } => Some((*o, *value, *active)),
            RootEntry::Child(_) => None,
        })
        .collect();
    out.put_u32(tiles.len() as u32);
    out.put_u32((entries.len() - tiles.len()) as u32);
    for (o, value, active) in tiles {
        o.to_array().iter().for_each(|c| out.put_i32(*c));
        put_value(out, value);
        out.push(active as u8);
    }
    for (o, e) in &entries {
        if let RootEntry::Child(n5) = e {
            o.to_array().iter().for_each(|c| out.put_i32(*c));
            write_internal(out, n5, f, &|out, n4| {
                write_internal(out, n4, f, &|out, leaf: &Leaf<V>| leaf.mask.write_to(out))
            });
        }
    }
}

/// Masks, tile values, then each child's topology in slot order.
fn write_internal<C: Node<Value: VdbValue>, const W: usize>(
    out: &mut Vec<u8>,
    node: &Internal<C, W>,
    f: ArrayFormat<C::Value>,
    child: &dyn Fn(&mut Vec<u8>, &C),
) {
    node.child_mask.write_to(out);
    node.value_mask.write_to(out);
    write_value_array(
        out,
        &node.values,
        node.value_mask.words(),
        Some(node.child_mask.words()),
        f,
    );
    for slot in node.child_mask.iter_ones() {
        if let Some(c) = node.child(slot) {
            child(out, c);
        }
    }
}
