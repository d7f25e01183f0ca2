//! The writer: grids to the bytes of a `.vdb` file (format 224).

use glam::IVec3;

use super::bytes::ByteWriter;
use super::codec::round_to_half;
use super::error::VdbError;
use super::format::*;
use super::map::write_transform;
use super::metadata::{MetaValue, Metadata};
use super::values::{ArrayFormat, write_value_array};
use super::{Storage, VdbGrid};
use crate::grid::{Internal, Leaf, Node, RootEntry, Tree};

/// The whole file for `grids`, with `file_metadata` at file level.
///
/// The UUID is derived from the grids' bytes, so the same grids give the same file.
pub fn encode(grids: &[VdbGrid], file_metadata: &Metadata) -> Result<Vec<u8>, VdbError> {
    let mut names = std::collections::HashSet::new();
    for g in grids {
        if g.name.is_empty() {
            return Err(VdbError::Write("a grid has an empty name".into()));
        }
        if !names.insert(g.name.as_str()) {
            return Err(VdbError::Write(format!(
                "two grids are named `{}`; names must be unique",
                g.name
            )));
        }
    }
    let bodies: Vec<Vec<u8>> = grids.iter().map(encode_body).collect();

    let mut head = Vec::new();
    file_metadata.write_to(&mut head);
    head.put_i32(grids.len() as i32);

    let mut out = Vec::with_capacity(
        HEADER_LEN + head.len() + bodies.iter().map(|b| b.len() + 256).sum::<usize>(),
    );
    out.put_i64(MAGIC);
    out.put_u32(FILE_VERSION);
    out.put_u32(LIBRARY_VERSION.0);
    out.put_u32(LIBRARY_VERSION.1);
    out.push(1); // has grid offsets
    out.extend_from_slice(uuid_of(&bodies).as_bytes());
    out.extend_from_slice(&head);
    for (g, (body, block_offset)) in grids
        .iter()
        .zip(bodies.iter().map(|b| (b, block_offset(b))))
    {
        let type_name = grid_type(g.storage);
        let descriptor_len = 4 + g.name.len() + 4 + type_name.len() + 4 + 24;
        let grid_pos = (out.len() + descriptor_len) as i64;
        out.put_str(&g.name);
        out.put_str(&type_name);
        out.put_str("");
        out.put_i64(grid_pos);
        out.put_i64(grid_pos + block_offset as i64);
        out.put_i64(grid_pos + (body.len() - 8) as i64);
        out.extend_from_slice(&body[8..]);
    }
    Ok(out)
}

/// The grid type name for the storage.
pub fn grid_type(storage: Storage) -> String {
    if storage.half {
        format!("{FLOAT_TREE_TYPE}{HALF_FLOAT_SUFFIX}")
    } else {
        FLOAT_TREE_TYPE.to_string()
    }
}

/// The offset of the leaf buffers within a body, kept in the body's first 8 bytes.
fn block_offset(body: &[u8]) -> usize {
    let mut b = [0u8; 8];
    b.copy_from_slice(&body[..8]);
    u64::from_le_bytes(b) as usize
}

/// A deterministic UUID (version 8, RFC 9562) from FNV-1a hashes of the grid bodies.
fn uuid_of(bodies: &[Vec<u8>]) -> String {
    let mut h = [0xcbf2_9ce4_8422_2325u64, 0x8422_2325_cbf2_9ce4u64];
    for body in bodies {
        for &byte in body {
            for (k, hk) in h.iter_mut().enumerate() {
                *hk = (*hk ^ byte as u64 ^ k as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    let mut b = [0u8; 16];
    b[..8].copy_from_slice(&h[0].to_be_bytes());
    b[8..].copy_from_slice(&h[1].to_be_bytes());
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

/// The grid's metadata as written: the caller's entries plus the standard ones, sorted.
pub fn grid_metadata(g: &VdbGrid) -> Metadata {
    let stats = g.grid.stats();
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
    let (lo, hi) = stats.index_bbox.unwrap_or((IVec3::MAX, IVec3::MIN));
    m.insert(META_BBOX_MIN, MetaValue::Vec3i(lo));
    m.insert(META_BBOX_MAX, MetaValue::Vec3i(hi));
    m.insert(
        META_VOXEL_COUNT,
        MetaValue::Int64(stats.active_voxels.min(i64::MAX as u64) as i64),
    );
    m.insert(META_MEM_BYTES, MetaValue::Int64(stats.memory_bytes as i64));
    m.insert(
        META_COMPRESSION,
        MetaValue::String(g.storage.codec.description(true).into()),
    );
    m.sort();
    m
}

/// A grid body (flags, metadata, transform, topology, buffers), preceded by 8 bytes that
/// hold the buffers' offset within the body (taken off by [`encode`]).
fn encode_body(g: &VdbGrid) -> Vec<u8> {
    let tree = &g.grid.tree;
    let storage = g.storage;
    let background = if storage.half {
        round_to_half(tree.background())
    } else {
        tree.background()
    };
    let f = ArrayFormat {
        codec: storage.codec,
        half: storage.half,
        mask_compressed: true,
        background,
    };
    let mut out = vec![0u8; 8];
    out.put_u32(COMPRESS_ACTIVE_MASK | storage.codec.flag());
    grid_metadata(g).write_to(&mut out);
    write_transform(&mut out, &g.grid.transform);
    write_topology(&mut out, tree, background, f);
    let block = (out.len() - 8) as u64;
    out[..8].copy_from_slice(&block.to_le_bytes());
    tree.visit_leaves(&mut |leaf: &Leaf| {
        leaf.mask.write_to(&mut out);
        write_value_array(&mut out, &leaf.values, leaf.mask.words(), None, f);
    });
    out
}

fn write_topology(out: &mut Vec<u8>, tree: &Tree, background: f32, f: ArrayFormat) {
    out.put_i32(1);
    out.put_f32(background);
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
        out.put_f32(value);
        out.push(active as u8);
    }
    for (o, e) in &entries {
        if let RootEntry::Child(n5) = e {
            o.to_array().iter().for_each(|c| out.put_i32(*c));
            write_internal(out, n5, f, &|out, n4| {
                write_internal(out, n4, f, &|out, leaf: &Leaf| leaf.mask.write_to(out))
            });
        }
    }
}

/// Masks, tile values, then each child's topology in slot order.
fn write_internal<C: Node, const W: usize>(
    out: &mut Vec<u8>,
    node: &Internal<C, W>,
    f: ArrayFormat,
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
