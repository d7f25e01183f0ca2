//! The reader, the writer's mirror: the bytes of a `.vdb` file to grids. Every count and
//! offset is checked against the bytes that remain before anything is allocated for it.

use glam::{IVec3, Vec3};

use super::bytes::ByteReader;
use super::codec::Codec;
use super::error::VdbError;
use super::format::*;
use super::map::read_transform;
use super::metadata::{MetaValue, Metadata};
use super::values::{ArrayFormat, VdbValue, read_value, read_value_array};
use super::{FileGrid, Storage, VdbFile, VdbGrid};
use crate::grid::{
    BitMask, Grid, Internal, Leaf, LeafMask, Node, Node5, ROOT_TILE_LOG2_DIM, RootEntry, Tree,
};

/// Bytes of a root tile on disk: origin, value (4 bytes a component), active flag.
const fn root_tile_bytes(components: usize) -> usize {
    12 + 4 * components + 1
}

/// Parses a whole file.
pub(super) fn decode(bytes: &[u8]) -> Result<VdbFile, VdbError> {
    let mut r = ByteReader::new(bytes);
    let magic = r.i64("magic number")?;
    if magic != MAGIC {
        return Err(VdbError::Invalid {
            offset: 0,
            what: format!("not a VDB file (magic number {magic:#x}, expected {MAGIC:#x})"),
        });
    }
    let version = r.u32("file format version")?;
    if !(MIN_READ_VERSION..=MAX_READ_VERSION).contains(&version) {
        return Err(VdbError::Unsupported {
            offset: 8,
            what: format!(
                "file format version {version} (this reader reads {MIN_READ_VERSION} to {MAX_READ_VERSION})"
            ),
        });
    }
    let library = (
        r.u32("library major version")?,
        r.u32("library minor version")?,
    );
    let has_offsets = r.u8("grid offsets flag")?;
    let uuid = String::from_utf8_lossy(r.take(UUID_LEN, "UUID")?).into_owned();
    let metadata = Metadata::read(&mut r)?;
    let count = r.i32("grid count")?;
    // A descriptor takes at least 36 bytes.
    if count < 0 || count as usize > r.remaining() / 36 {
        return Err(r.invalid(format!("grid count {count} does not fit the file")));
    }
    let mut grids = Vec::with_capacity(count as usize);
    for _ in 0..count {
        grids.push(read_grid(&mut r, has_offsets != 0)?);
    }
    Ok(VdbFile {
        version,
        library,
        uuid,
        metadata,
        grids,
    })
}

fn read_grid(r: &mut ByteReader<'_>, has_offsets: bool) -> Result<FileGrid, VdbError> {
    let name = r.string("grid name")?;
    let type_name = r.string("grid type")?;
    let parent = r.string("instance parent")?;
    let (grid_pos, _block_pos, end_pos) = (
        r.i64("grid offset")?,
        r.i64("block offset")?,
        r.i64("end offset")?,
    );
    let end = if has_offsets {
        if grid_pos < 0 || end_pos < grid_pos || end_pos as u64 > r.len() as u64 {
            return Err(r.invalid(format!(
                "grid `{name}` offsets {grid_pos}..{end_pos} do not lie within the file ({} bytes)",
                r.len()
            )));
        }
        r.seek(grid_pos as u64, "grid offset")?;
        Some(end_pos as u64)
    } else {
        None
    };
    let base_type = type_name
        .strip_suffix(HALF_FLOAT_SUFFIX)
        .unwrap_or(&type_name);
    let skip = if !parent.is_empty() {
        Some(format!(
            "instance of grid `{parent}` (instancing is not supported)"
        ))
    } else if base_type != FLOAT_TREE_TYPE && base_type != VEC3S_TREE_TYPE {
        Some(format!(
            "grid type {type_name} is neither a float nor a vec3s tree"
        ))
    } else {
        None
    };
    if let Some(reason) = skip {
        let Some(end) = end else {
            return Err(r.unsupported(format!(
                "{reason}, and without grid offsets it cannot be skipped"
            )));
        };
        r.seek(end, "end offset")?;
        return Ok(FileGrid {
            name,
            type_name,
            map_name: None,
            grid: None,
            vector: None,
            skipped: Some(reason),
        });
    }
    let flags = r.u32("compression flags")?;
    if flags & !(COMPRESS_ZIP | COMPRESS_ACTIVE_MASK | COMPRESS_BLOSC) != 0 {
        return Err(r.unsupported(format!("compression flags {flags:#x}")));
    }
    let metadata = Metadata::read(r)?;
    let half = matches!(metadata.get(META_IS_HALF), Some(MetaValue::Bool(true)));
    let (transform, map_name) = read_transform(r)?;
    let storage = Storage {
        codec: Codec::from_flags(flags),
        half,
    };
    let (tree, vectors) = if base_type == VEC3S_TREE_TYPE {
        (None, Some(read_tree::<Vec3>(r, flags, storage)?))
    } else {
        (Some(read_tree::<f32>(r, flags, storage)?), None)
    };
    if let Some(end) = end {
        if r.pos() != end {
            return Err(r.invalid(format!(
                "grid `{name}` ends at byte {} but its descriptor says {end}",
                r.pos()
            )));
        }
    }
    let grid_name = metadata
        .get(META_NAME)
        .and_then(MetaValue::as_str)
        .unwrap_or(&name)
        .to_string();
    Ok(FileGrid {
        name,
        type_name,
        map_name: Some(map_name),
        grid: tree.map(|tree| VdbGrid {
            name: grid_name.clone(),
            metadata: metadata.clone(),
            grid: Grid { tree, transform },
            storage,
        }),
        vector: vectors.map(|tree| VdbGrid {
            name: grid_name,
            metadata,
            grid: Grid { tree, transform },
            storage,
        }),
        skipped: None,
    })
}

fn read_tree<V: VdbValue>(
    r: &mut ByteReader<'_>,
    flags: u32,
    storage: Storage,
) -> Result<Tree<V>, VdbError> {
    let buffers = r.i32("buffer count")?;
    if buffers != 1 {
        return Err(r.unsupported(format!("{buffers} buffers per node (only 1 is supported)")));
    }
    let background: V = read_value(r, "background")?;
    let f = ArrayFormat {
        codec: storage.codec,
        half: storage.half,
        mask_compressed: flags & COMPRESS_ACTIVE_MASK != 0,
        background,
    };
    let mut tree = Tree::new(background);
    let tiles = r.u32("root tile count")? as usize;
    let children = r.u32("root child count")? as usize;
    let n5_min_bytes = 12 + 2 * BitMask::<512>::BYTES + 1;
    if tiles > r.remaining() / root_tile_bytes(V::COMPONENTS)
        || children > r.remaining() / n5_min_bytes
    {
        return Err(r.invalid(format!(
            "root has {tiles} tiles and {children} children, more than the file can hold"
        )));
    }
    let root_mask = (1i32 << ROOT_TILE_LOG2_DIM) - 1;
    // Origins must leave room for a whole 4096³ region below i32::MAX (no overflow later).
    let limit = i32::MAX - (2 << ROOT_TILE_LOG2_DIM);
    let check_origin = |r: &ByteReader<'_>, o: IVec3| {
        if o.abs().max_element() > limit || o.min_element() == i32::MIN {
            Err(r.unsupported(format!(
                "root entry origin ({}, {}, {}) lies at the edge of the index range",
                o.x, o.y, o.z
            )))
        } else if (o & root_mask) != IVec3::ZERO {
            Err(r.invalid(format!(
                "root entry origin ({}, {}, {}) is not a multiple of 4096",
                o.x, o.y, o.z
            )))
        } else {
            Ok(())
        }
    };
    for _ in 0..tiles {
        let o = r.ivec3("root tile origin")?;
        check_origin(r, o)?;
        let value: V = read_value(r, "root tile value")?;
        let active = r.u8("root tile state")? != 0;
        tree.set_root_entry(o, RootEntry::Tile { value, active });
    }
    let mut last: Option<(i32, i32, i32)> = None;
    for _ in 0..children {
        let o = r.ivec3("root child origin")?;
        check_origin(r, o)?;
        let key = (o.x, o.y, o.z);
        if last.is_some_and(|l| l >= key) {
            return Err(r.invalid("root children are not sorted by (x, y, z), as OpenVDB requires"));
        }
        last = Some(key);
        let n5: Node5<V> =
            read_internal(r, o, f, &|r, o| read_internal(r, o, f, &read_leaf_topology))?;
        tree.set_root_entry(o, RootEntry::Child(Box::new(n5)));
    }
    let mut result = Ok(());
    tree.visit_leaves_mut(&mut |leaf| {
        if result.is_ok() {
            result = read_leaf_buffer(r, leaf, f);
        }
    });
    result?;
    Ok(tree)
}

/// Reads an internal node's masks and tile values, then its children's topology.
fn read_internal<C: Node<Value: VdbValue>, const W: usize>(
    r: &mut ByteReader<'_>,
    origin: IVec3,
    f: ArrayFormat<C::Value>,
    child: &dyn Fn(&mut ByteReader<'_>, IVec3) -> Result<C, VdbError>,
) -> Result<Internal<C, W>, VdbError> {
    let child_mask = BitMask::<W>::from_bytes(r.take(BitMask::<W>::BYTES, "child mask")?);
    let value_mask = BitMask::<W>::from_bytes(r.take(BitMask::<W>::BYTES, "value mask")?);
    if child_mask
        .words()
        .iter()
        .zip(value_mask.words())
        .any(|(c, v)| c & v != 0)
    {
        return Err(r.invalid("a node slot is marked both as a child and as an active tile"));
    }
    let mut node = Internal::<C, W>::filled(origin, f.background, false);
    read_value_array(r, &mut node.values, value_mask.words(), f)?;
    node.value_mask = value_mask;
    for slot in child_mask.iter_ones() {
        let c = child(r, node.slot_origin(slot))?;
        node.set_child(slot, Box::new(c));
    }
    Ok(node)
}

fn read_leaf_topology<V: VdbValue>(
    r: &mut ByteReader<'_>,
    origin: IVec3,
) -> Result<Leaf<V>, VdbError> {
    let mut leaf = Leaf::new(origin, V::default());
    leaf.mask = LeafMask::from_bytes(r.take(LeafMask::BYTES, "leaf value mask")?);
    Ok(leaf)
}

fn read_leaf_buffer<V: VdbValue>(
    r: &mut ByteReader<'_>,
    leaf: &mut Leaf<V>,
    f: ArrayFormat<V>,
) -> Result<(), VdbError> {
    leaf.mask = LeafMask::from_bytes(r.take(LeafMask::BYTES, "leaf buffer value mask")?);
    read_value_array(r, &mut leaf.values, leaf.mask.words(), f)
}
