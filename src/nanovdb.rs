//! NanoVDB files (`.nvdb`), written and read natively in NanoVDB's 32.4 layout (the one
//! Debian's `libnanovdb-tools`, OpenVDB 10, read and validate): no NanoVDB or OpenVDB
//! install needed. The format code knows nothing of gases; `docs/nanovdb.md` records every
//! size and offset below with what it was checked against.
//!
//! A file is a segment: a 16-byte header (magic `NanoVDB0`, version, grid count, codec),
//! per grid a 176-byte metadata record and its name, then each grid's buffer: the grid
//! (672 B), the tree (64 B), the root with its tiles, then every upper (32³) internal node,
//! every lower (16³) node and every 8³ leaf, each level contiguous and in the order the
//! tree visits them (the breadth-first flag is set), every part 32-byte aligned, children
//! as byte offsets. Each node holds its masks, bounding box and the minimum, maximum,
//! average and standard deviation of its active values; the grid holds both CRC32s of
//! NanoVDB's full checksum. Float and `Vec3f` grids, uncompressed.

use glam::{DMat3, DVec3, IVec3, Vec3};

use crate::grid::{Grid, Leaf, LeafMask, Node, Node4, Node5, RootEntry, Transform, Tree, Value};

/// "NanoVDB0", little endian.
pub const MAGIC: u64 = 0x3042_4456_6f6e_614e;
/// What a `.nvdb` file starts with, for readers that check it before reading the rest
/// ([`crate::input::read_limited_headed`]).
pub(crate) const FILE_HEAD: crate::input::Head<'static> = crate::input::Head {
    kind: "a NanoVDB file",
    magics: &[b"NanoVDB0"],
};
/// The version written: 32.4.2, packed `major << 21 | minor << 10 | patch`.
pub const VERSION: u32 = 32 << 21 | 4 << 10 | 2;
/// Bytes of the segment header.
pub const HEADER_SIZE: usize = 16;
/// Bytes of a grid's metadata record in the segment (its name follows).
pub const META_SIZE: usize = 176;
/// Bytes of GridData.
pub const GRID_SIZE: usize = 672;
/// Bytes of TreeData.
pub const TREE_SIZE: usize = 64;
/// Bytes of a root tile.
pub const ROOT_TILE_SIZE: usize = 32;
/// Most bytes of a grid name stored in GridData (with its terminating zero).
pub const MAX_NAME: usize = 256;
/// Alignment of every part of a grid buffer.
pub const ALIGNMENT: usize = 32;
/// `GridType::Float`.
pub const TYPE_FLOAT: u32 = 1;
/// `GridType::Vec3f`.
pub const TYPE_VEC3F: u32 = 6;
/// `GridType::Fp16`: floats quantized to 16 bits per leaf (`min + code · (max − min) / 65535`).
pub const TYPE_FP16: u32 = 15;
/// Bytes of an Fp16 leaf: the header, statistics as quantized codes, 512 codes.
pub const FP16_LEAF_SIZE: usize = 1120;
/// `GridClass::Unknown`, `FogVolume`, `Staggered`.
pub const CLASS_UNKNOWN: u32 = 0;
/// `GridClass::LevelSet`.
pub const CLASS_LEVEL_SET: u32 = 1;
/// `GridClass::FogVolume`.
pub const CLASS_FOG_VOLUME: u32 = 2;
/// `GridClass::Staggered`.
pub const CLASS_STAGGERED: u32 = 3;
/// `GridFlags`: HasBBox | HasMinMax | HasAverage | HasStdDeviation | IsBreadthFirst (an
/// empty grid goes without HasBBox).
pub const GRID_FLAGS: u32 = 2 | 4 | 8 | 16 | 32;
/// A node's flag: it has a bounding box of active values.
const NODE_HAS_BBOX: u8 = 2;

/// What can go wrong with an `.nvdb` file.
#[derive(Debug, thiserror::Error)]
pub enum NanoError {
    /// Not a NanoVDB file, or a damaged one.
    #[error("invalid NanoVDB data: {0}")]
    Invalid(String),
    /// A NanoVDB file this reader does not read (another version, a codec, a value type).
    #[error("unsupported NanoVDB data: {0}")]
    Unsupported(String),
}

/// A value type a NanoVDB grid of ours holds.
pub trait NanoValue: Value {
    /// `GridType`.
    const GRID_TYPE: u32;
    /// Bytes of a value.
    const SIZE: usize;
    /// Appends the value's bytes.
    fn put(self, out: &mut [u8]);
    /// The value at `bytes`.
    fn get(bytes: &[u8]) -> Self;
    /// The scalar its statistics are of (the value, or a vector's length).
    fn magnitude(self) -> f64;
    /// A float as this type (a float, or a vector of three).
    fn from_f32(x: f32) -> Self;
}

impl NanoValue for f32 {
    const GRID_TYPE: u32 = TYPE_FLOAT;
    const SIZE: usize = 4;
    fn put(self, out: &mut [u8]) {
        out[..4].copy_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    fn magnitude(self) -> f64 {
        f64::from(self)
    }
    fn from_f32(x: f32) -> Self {
        x
    }
}

impl NanoValue for Vec3 {
    const GRID_TYPE: u32 = TYPE_VEC3F;
    const SIZE: usize = 12;
    fn put(self, out: &mut [u8]) {
        for (i, c) in self.to_array().into_iter().enumerate() {
            c.put(&mut out[4 * i..]);
        }
    }
    fn get(b: &[u8]) -> Self {
        Vec3::new(f32::get(b), f32::get(&b[4..]), f32::get(&b[8..]))
    }
    fn magnitude(self) -> f64 {
        f64::from(self.length())
    }
    fn from_f32(x: f32) -> Self {
        Vec3::splat(x)
    }
}

/// Sizes and offsets of the nodes of one value type (NanoVDB 32.4's, measured).
struct Layout {
    root: usize,
    root_stats: usize,
    upper: usize,
    lower: usize,
    leaf: usize,
    leaf_stats: usize,
    leaf_values: usize,
    tile: usize,
}

const fn align(n: usize) -> usize {
    n.div_ceil(ALIGNMENT) * ALIGNMENT
}

fn layout<V: NanoValue>() -> Layout {
    let s = V::SIZE;
    // Root: bbox 24, table size 4, background, minimum, maximum (values), average and σ
    // (floats).
    let root = align(28 + 3 * s + 8);
    // Internal: bbox 24, flags 8, two masks, then min, max, avg, σ, then the table of
    // value-or-offset unions (8 bytes, or 16 for a Vec3f).
    let tile = if s <= 8 { 8 } else { 16 };
    let internal = |log2: u32| internal_offsets::<V>(log2).2 + (1 << (3 * log2)) * tile;
    // Leaf: bbox min 12, bbox dif 3, flags 1, mask 64, then min, max, avg, σ, then values.
    let leaf_values = align(80 + 2 * s + 8);
    Layout {
        root,
        root_stats: 28,
        upper: internal(5),
        lower: internal(4),
        leaf: leaf_values + 512 * s,
        leaf_stats: 80,
        leaf_values,
        tile,
    }
}

/// Offsets within an internal node of `log2` slots per axis.
fn internal_offsets<V: NanoValue>(log2: u32) -> (usize, usize, usize) {
    let mask = (1usize << (3 * log2)) / 8;
    let stats = 32 + 2 * mask;
    let table = align(stats + 2 * V::SIZE + 8);
    (32, stats, table)
}

/// Running statistics of active values, accumulated as NanoVDB's `GridStats` does
/// (Welford's mean and sum of squared deviations, merged pairwise), so that the values
/// written are NanoVDB's own.
#[derive(Clone, Copy)]
struct Stats<V> {
    min: Option<(f64, V)>,
    max: Option<(f64, V)>,
    count: u64,
    mean: f64,
    aux: f64,
    lo: IVec3,
    hi: IVec3,
}

impl<V: NanoValue> Stats<V> {
    fn new() -> Self {
        Stats {
            min: None,
            max: None,
            count: 0,
            mean: 0.0,
            aux: 0.0,
            lo: IVec3::MAX,
            hi: IVec3::MIN,
        }
    }

    fn extrema(&mut self, v: V, lo: IVec3, hi: IVec3) {
        let m = v.magnitude();
        if self.min.is_none_or(|(a, _)| m < a) {
            self.min = Some((m, v));
        }
        if self.max.is_none_or(|(a, _)| m > a) {
            self.max = Some((m, v));
        }
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }

    /// One value (a voxel).
    fn add_one(&mut self, v: V, ijk: IVec3) {
        self.extrema(v, ijk, ijk);
        self.count += 1;
        let x = v.magnitude();
        let delta = x - self.mean;
        self.mean += delta / self.count as f64;
        self.aux += delta * (x - self.mean);
    }

    /// `n` voxels of one value (a tile over `lo..=hi`).
    fn add(&mut self, v: V, n: u64, lo: IVec3, hi: IVec3) {
        let x = v.magnitude();
        let denom = 1.0 / (self.count + n) as f64;
        let delta = x - self.mean;
        self.mean += denom * delta * n as f64;
        self.aux += denom * delta * delta * self.count as f64 * n as f64;
        self.extrema(v, lo, hi);
        self.count += n;
    }

    fn join(&mut self, o: &Stats<V>) {
        if o.count == 0 {
            return;
        }
        let denom = 1.0 / (self.count + o.count) as f64;
        let delta = o.mean - self.mean;
        self.mean += denom * delta * o.count as f64;
        self.aux += o.aux + denom * delta * delta * self.count as f64 * o.count as f64;
        for (_, v) in [o.min, o.max].into_iter().flatten() {
            self.extrema(v, o.lo, o.hi);
        }
        self.count += o.count;
    }

    fn average(&self) -> f32 {
        self.mean as f32
    }

    fn deviation(&self) -> f32 {
        if self.count < 2 {
            0.0
        } else {
            (self.aux / self.count as f64).sqrt() as f32
        }
    }

    /// Writes min, max (values), average, σ (floats) at `at`.
    fn put(&self, out: &mut [u8], at: usize, background: V) {
        self.min.map_or(background, |m| m.1).put(&mut out[at..]);
        self.max
            .map_or(background, |m| m.1)
            .put(&mut out[at + V::SIZE..]);
        self.average().put(&mut out[at + 2 * V::SIZE..]);
        self.deviation().put(&mut out[at + 2 * V::SIZE + 4..]);
    }

    /// Writes the bounding box (two `Coord`s) at `at`; an empty box as NanoVDB's (max, min).
    fn put_bbox(&self, out: &mut [u8], at: usize) {
        for (i, c) in self
            .lo
            .to_array()
            .into_iter()
            .chain(self.hi.to_array())
            .enumerate()
        {
            put_i32(out, at + 4 * i, c);
        }
    }
}

fn put_u32(out: &mut [u8], at: usize, v: u32) {
    out[at..at + 4].copy_from_slice(&v.to_le_bytes());
}
fn put_i32(out: &mut [u8], at: usize, v: i32) {
    out[at..at + 4].copy_from_slice(&v.to_le_bytes());
}
fn put_u64(out: &mut [u8], at: usize, v: u64) {
    out[at..at + 8].copy_from_slice(&v.to_le_bytes());
}
fn put_f64(out: &mut [u8], at: usize, v: f64) {
    out[at..at + 8].copy_from_slice(&v.to_le_bytes());
}

/// NanoVDB's CRC32 (reflected, polynomial 0xEDB88320, all bits on at the start, inverted
/// at the end).
pub fn crc32(data: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut t = [0u32; 256];
        for (n, slot) in t.iter_mut().enumerate() {
            let mut c = n as u32;
            for _ in 0..8 {
                c = (c >> 1) ^ if c & 1 != 0 { 0xEDB8_8320 } else { 0 };
            }
            *slot = c;
        }
        t
    });
    !data.iter().fold(!0u32, |c, &b| {
        table[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8)
    })
}

/// The full checksum of a grid buffer: the CRC32 of the grid, tree and root (after the
/// magic and the checksum) and the CRC32 of every node's CRC32, each stored as 8 bytes
/// (`std::uint_fast32_t` on x86-64 Linux), upper nodes first, then lower, then leaves.
///
/// A tree without leaves gets no tail (`0xFFFFFFFF`, as NanoVDB's own `updateChecksum`
/// leaves it: its validator reaches the nodes through the first leaf, and a full checksum
/// of a leafless grid aborts `nanovdb_validate`).
fn checksum(buffer: &[u8], head_end: usize, nodes: &[(usize, usize)]) -> u64 {
    let head = crc32(&buffer[16..head_end]);
    let leaves = buffer
        .get(GRID_SIZE + 32..GRID_SIZE + 36)
        .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    if nodes.is_empty() || leaves == 0 {
        return u64::from(head) | 0xFFFF_FFFF << 32;
    }
    let mut per_node = Vec::with_capacity(nodes.len() * 8);
    for &(at, size) in nodes {
        per_node.extend_from_slice(&u64::from(crc32(&buffer[at..at + size])).to_le_bytes());
    }
    u64::from(head) | u64::from(crc32(&per_node)) << 32
}

/// The key of a root tile at `origin` (NanoVDB's 64-bit key: 21 bits per axis of the
/// origin shifted by the upper node's 12).
fn root_key(origin: IVec3) -> u64 {
    let k = |c: i32| u64::from((c as u32) >> 12);
    k(origin.z) | k(origin.y) << 21 | k(origin.x) << 42
}

/// The linear part and translation of a transform that NanoVDB's map can hold (any
/// finite, invertible affine map), or why it cannot.
fn affine_parts(t: &Transform) -> Result<(DMat3, DVec3), NanoError> {
    let (l, o) = (t.linear(), t.translation());
    if !(l.is_finite() && o.is_finite()) || l.determinant() == 0.0 {
        return Err(NanoError::Unsupported(
            "a transform that is not finite and invertible".into(),
        ));
    }
    Ok((l, o))
}

/// One grid as a NanoVDB grid buffer: its own value type, or with `fp16` a float grid's
/// leaves quantized to 16 bits (`GridType::Fp16`).
pub fn grid_buffer<V: NanoValue>(
    name: &str,
    class: u32,
    tree: &Tree<V>,
    transform: &Transform,
    fp16: bool,
) -> Result<Vec<u8>, NanoError> {
    let fp16 = fp16 && V::GRID_TYPE == TYPE_FLOAT;
    let mut l = layout::<V>();
    if fp16 {
        l.leaf = FP16_LEAF_SIZE;
    }
    let (linear, translation) = affine_parts(transform)?;
    let inverse = linear.inverse();
    let background = tree.background();
    // The nodes, each level in the order the tree visits them.
    let entries: Vec<(IVec3, &RootEntry<V>)> = tree.root_entries().collect();
    let mut uppers: Vec<&Node5<V>> = Vec::new();
    for (_, e) in &entries {
        if let RootEntry::Child(n5) = e {
            uppers.push(n5);
        }
    }
    let mut lowers: Vec<&Node4<V>> = Vec::new();
    for n5 in &uppers {
        for slot in 0..Node5::<V>::SLOTS {
            if let Some(n4) = n5.child(slot) {
                lowers.push(n4);
            }
        }
    }
    let mut leaves: Vec<&Leaf<V>> = Vec::new();
    for n4 in &lowers {
        for slot in 0..Node4::<V>::SLOTS {
            if let Some(leaf) = n4.child(slot) {
                leaves.push(leaf);
            }
        }
    }
    let root_at = GRID_SIZE + TREE_SIZE;
    let upper_at = root_at + l.root + ROOT_TILE_SIZE * entries.len();
    let lower_at = upper_at + l.upper * uppers.len();
    let leaf_at = lower_at + l.lower * lowers.len();
    let size = leaf_at + l.leaf * leaves.len();
    let mut b = vec![0u8; size];
    let mut nodes = Vec::with_capacity(uppers.len() + lowers.len() + leaves.len());

    // Leaves.
    let mut leaf_stats = Vec::with_capacity(leaves.len());
    for (i, leaf) in leaves.iter().enumerate() {
        let at = leaf_at + i * l.leaf;
        let mut st = Stats::<V>::new();
        for slot in leaf.mask.iter_ones() {
            st.add_one(leaf.values[slot], leaf.coord(slot));
        }
        let origin = leaf.origin();
        let (lo, dif, flags) = if st.count > 0 {
            (st.lo, (st.hi - st.lo).as_uvec3(), NODE_HAS_BBOX)
        } else {
            (origin, glam::UVec3::ZERO, 0)
        };
        for (k, c) in lo.to_array().into_iter().enumerate() {
            put_i32(&mut b, at + 4 * k, c);
        }
        b[at + 12] = dif.x as u8;
        b[at + 13] = dif.y as u8;
        b[at + 14] = dif.z as u8;
        b[at + 15] = flags;
        for (k, w) in leaf.mask.words().iter().enumerate() {
            put_u64(&mut b, at + 16 + 8 * k, *w);
        }
        if fp16 {
            st = put_fp16_leaf(&mut b, at, leaf);
        } else {
            st.put(&mut b, at + l.leaf_stats, background);
            for (k, v) in leaf.values.iter().enumerate() {
                v.put(&mut b[at + l.leaf_values + k * V::SIZE..]);
            }
        }
        leaf_stats.push(st);
    }
    // Lower and upper nodes: tiles, child offsets, masks, boxes, statistics.
    let internal = |b: &mut [u8],
                    at: usize,
                    log2: u32,
                    origin: IVec3,
                    child_mask: &[u64],
                    value_mask: &[u64],
                    values: &[V],
                    child_dim: i32,
                    children: &mut dyn Iterator<Item = (usize, usize, Stats<V>)>|
     -> Stats<V> {
        let (_, stats_at, table_at) = internal_offsets::<V>(log2);
        let mask_bytes = (1usize << (3 * log2)) / 8;
        let mut st = Stats::<V>::new();
        for (k, w) in value_mask.iter().enumerate() {
            put_u64(b, at + 32 + 8 * k, *w);
        }
        for (k, w) in child_mask.iter().enumerate() {
            put_u64(b, at + 32 + mask_bytes + 8 * k, *w);
        }
        let dim = 1i32 << log2;
        let mut children = children.peekable();
        for (slot, v) in values.iter().enumerate() {
            let bit = |m: &[u64]| m[slot >> 6] >> (slot & 63) & 1 == 1;
            if bit(child_mask) {
                if let Some((_, child_at, child_stats)) = children.next_if(|c| c.0 == slot) {
                    let offset = child_at as i64 - at as i64;
                    b[at + table_at + slot * l.tile..][..8].copy_from_slice(&offset.to_le_bytes());
                    st.join(&child_stats);
                }
                continue;
            }
            v.put(&mut b[at + table_at + slot * l.tile..]);
            if bit(value_mask) {
                let s = slot as i32;
                let c = IVec3::new(s >> (2 * log2), (s >> log2) & (dim - 1), s & (dim - 1));
                let lo = origin + c * child_dim;
                st.add(
                    *v,
                    (child_dim as u64).pow(3),
                    lo,
                    lo + IVec3::splat(child_dim - 1),
                );
            }
        }
        if st.count > 0 {
            st.put_bbox(b, at);
            put_u64(b, at + 24, u64::from(NODE_HAS_BBOX));
        } else {
            for (k, c) in origin
                .to_array()
                .into_iter()
                .chain(origin.to_array())
                .enumerate()
            {
                put_i32(b, at + 4 * k, c);
            }
        }
        st.put(b, at + stats_at, background);
        st
    };
    let mut lower_stats = Vec::with_capacity(lowers.len());
    let mut next_leaf = 0usize;
    for (i, n4) in lowers.iter().enumerate() {
        let at = lower_at + i * l.lower;
        let mut kids = Vec::new();
        for slot in 0..Node4::<V>::SLOTS {
            if n4.child(slot).is_some() {
                kids.push((slot, leaf_at + next_leaf * l.leaf, leaf_stats[next_leaf]));
                next_leaf += 1;
            }
        }
        let st = internal(
            &mut b,
            at,
            4,
            n4.origin(),
            n4.child_mask.words(),
            n4.value_mask.words(),
            &n4.values,
            8,
            &mut kids.into_iter(),
        );
        lower_stats.push(st);
    }
    let mut upper_stats = Vec::with_capacity(uppers.len());
    let mut next_lower = 0usize;
    for (i, n5) in uppers.iter().enumerate() {
        let at = upper_at + i * l.upper;
        let mut kids = Vec::new();
        for slot in 0..Node5::<V>::SLOTS {
            if n5.child(slot).is_some() {
                kids.push((
                    slot,
                    lower_at + next_lower * l.lower,
                    lower_stats[next_lower],
                ));
                next_lower += 1;
            }
        }
        let st = internal(
            &mut b,
            at,
            5,
            n5.origin(),
            n5.child_mask.words(),
            n5.value_mask.words(),
            &n5.values,
            128,
            &mut kids.into_iter(),
        );
        upper_stats.push(st);
    }
    for i in 0..uppers.len() {
        nodes.push((upper_at + i * l.upper, l.upper));
    }
    for i in 0..lowers.len() {
        nodes.push((lower_at + i * l.lower, l.lower));
    }
    for i in 0..leaves.len() {
        nodes.push((leaf_at + i * l.leaf, l.leaf));
    }
    // Root and its tiles.
    let mut root_st = Stats::<V>::new();
    let mut root_tiles = 0u32;
    let mut next_upper = 0usize;
    for (k, (origin, e)) in entries.iter().enumerate() {
        let at = root_at + l.root + k * ROOT_TILE_SIZE;
        put_u64(&mut b, at, root_key(*origin));
        match e {
            RootEntry::Child(_) => {
                let child = upper_at + next_upper * l.upper;
                put_u64(&mut b, at + 8, (child - root_at) as u64);
                root_st.join(&upper_stats[next_upper]);
                next_upper += 1;
                background.put(&mut b[at + 20..]);
            }
            RootEntry::Tile { value, active } => {
                put_u32(&mut b, at + 16, u32::from(*active));
                value.put(&mut b[at + 20..]);
                if *active {
                    root_tiles += 1;
                    root_st.add(
                        *value,
                        4096u64.pow(3),
                        *origin,
                        *origin + IVec3::splat(4095),
                    );
                }
            }
        }
    }
    if root_st.count > 0 {
        root_st.put_bbox(&mut b, root_at);
    } else {
        Stats::<V>::new().put_bbox(&mut b, root_at);
    }
    put_u32(&mut b, root_at + 24, entries.len() as u32);
    background.put(&mut b[root_at + l.root_stats..]);
    root_st.put(&mut b, root_at + l.root_stats + V::SIZE, background);
    // Tree.
    let tree_at = GRID_SIZE;
    let rel = |at: usize, n: usize| if n == 0 { 0 } else { (at - tree_at) as u64 };
    put_u64(&mut b, tree_at, rel(leaf_at, leaves.len()));
    put_u64(&mut b, tree_at + 8, rel(lower_at, lowers.len()));
    put_u64(&mut b, tree_at + 16, rel(upper_at, uppers.len()));
    put_u64(&mut b, tree_at + 24, (root_at - tree_at) as u64);
    put_u32(&mut b, tree_at + 32, leaves.len() as u32);
    put_u32(&mut b, tree_at + 36, lowers.len() as u32);
    put_u32(&mut b, tree_at + 40, uppers.len() as u32);
    let tiles_in = |masks: &mut dyn Iterator<Item = &[u64]>| -> u32 {
        masks
            .map(|m| m.iter().map(|w| w.count_ones()).sum::<u32>())
            .sum()
    };
    let lower_tiles = tiles_in(&mut lowers.iter().map(|n| &n.value_mask.words()[..]));
    let upper_tiles = tiles_in(&mut uppers.iter().map(|n| &n.value_mask.words()[..]));
    put_u32(&mut b, tree_at + 44, lower_tiles);
    put_u32(&mut b, tree_at + 48, upper_tiles);
    put_u32(&mut b, tree_at + 52, root_tiles);
    put_u64(&mut b, tree_at + 56, tree.active_voxel_count());
    // Grid.
    put_u64(&mut b, 0, MAGIC);
    put_u32(&mut b, 16, VERSION);
    // An empty grid has no box: NanoVDB's converter leaves HasBBox off.
    let flags = if tree.active_voxel_count() > 0 {
        GRID_FLAGS
    } else {
        GRID_FLAGS & !2
    };
    put_u32(&mut b, 20, flags);
    // Grid index 0 of 1: each buffer stands alone (see `file_bytes`).
    put_u32(&mut b, 24, 0);
    put_u32(&mut b, 28, 1);
    put_u64(&mut b, 32, size as u64);
    let name_bytes = name.as_bytes();
    if name_bytes.len() >= MAX_NAME || name_bytes.contains(&0) {
        return Err(NanoError::Unsupported(format!(
            "grid name `{name}`: at most {} bytes, no NUL",
            MAX_NAME - 1
        )));
    }
    b[40..40 + name_bytes.len()].copy_from_slice(name_bytes);
    // Map: float and double forms of the matrix (row-major: world = M · index + t), its
    // inverse and the translation.
    let map_at = 296;
    for r in 0..3 {
        for c in 0..3 {
            let (m, inv) = (linear.col(c)[r], inverse.col(c)[r]);
            let k = 3 * r + c;
            (m as f32).put(&mut b[map_at + 4 * k..]);
            (inv as f32).put(&mut b[map_at + 36 + 4 * k..]);
            put_f64(&mut b, map_at + 88 + 8 * k, m);
            put_f64(&mut b, map_at + 160 + 8 * k, inv);
        }
    }
    for k in 0..3 {
        (translation[k] as f32).put(&mut b[map_at + 72 + 4 * k..]);
        put_f64(&mut b, map_at + 232 + 8 * k, translation[k]);
    }
    1.0f32.put(&mut b[map_at + 84..]);
    put_f64(&mut b, map_at + 256, 1.0);
    // World box: the index box's corners (max + 1) through the map.
    if root_st.count > 0 {
        // The index box's eight corners (max + 1) through the map.
        let (lo, hi) = (root_st.lo.as_dvec3(), (root_st.hi + IVec3::ONE).as_dvec3());
        let (mut a, mut z) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for c in 0..8 {
            let corner = DVec3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            );
            let w = linear * corner + translation;
            a = a.min(w);
            z = z.max(w);
        }
        for k in 0..3 {
            put_f64(&mut b, 560 + 8 * k, a[k]);
            put_f64(&mut b, 584 + 8 * k, z[k]);
        }
    } else {
        for k in 0..3 {
            put_f64(&mut b, 560 + 8 * k, f64::MAX);
            put_f64(&mut b, 584 + 8 * k, -f64::MAX);
        }
    }
    for k in 0..3 {
        put_f64(&mut b, 608 + 8 * k, linear.col(k).length());
    }
    put_u32(&mut b, 632, class);
    put_u32(&mut b, 636, if fp16 { TYPE_FP16 } else { V::GRID_TYPE });
    let sum = checksum(&b, upper_at, &nodes);
    put_u64(&mut b, 8, sum);
    Ok(b)
}

/// Writes the codes and quantized statistics of an Fp16 leaf at `at` (its header, box and
/// mask are written already) and returns the statistics of its decoded active values, as
/// NanoVDB's converter (no dithering: each code rounds to nearest) and `GridStats` make
/// them: the leaf's range over all 512 values, `code = ⌊(v − min) · 65535 / (max − min) +
/// ½⌋` in double precision, a value decoded as `code · quantum + min` in single.
fn put_fp16_leaf<V: NanoValue>(b: &mut [u8], at: usize, leaf: &Leaf<V>) -> Stats<V> {
    let values: Vec<f32> = leaf.values.iter().map(|v| v.magnitude() as f32).collect();
    let (mut min, mut max) = (f32::MAX, -f32::MAX);
    for &v in &values {
        min = min.min(v);
        max = max.max(v);
    }
    let quantum = (max - min) / 65535.0;
    let encode = 65535.0f64 / f64::from(max - min);
    min.put(&mut b[at + 80..]);
    quantum.put(&mut b[at + 84..]);
    let mut codes = [0u16; 512];
    for (k, &v) in values.iter().enumerate() {
        codes[k] = (encode * f64::from(v - min) + 0.5) as u16;
        b[at + 96 + 2 * k..at + 98 + 2 * k].copy_from_slice(&codes[k].to_le_bytes());
    }
    let decoded = |k: usize| f32::from(codes[k]) * quantum + min;
    let mut st = Stats::<V>::new();
    for slot in leaf.mask.iter_ones() {
        st.add_one(V::from_f32(decoded(slot)), leaf.coord(slot));
    }
    let q = |x: f32| (((x - min) / quantum) + 0.5) as u16;
    let stat_min = st.min.map_or(0.0, |m| m.0 as f32);
    let stat_max = st.max.map_or(0.0, |m| m.0 as f32);
    let stats = [
        q(stat_min),
        q(stat_max),
        q(st.average()),
        ((st.deviation() / quantum) + 0.5) as u16,
    ];
    for (k, code) in stats.into_iter().enumerate() {
        b[at + 88 + 2 * k..at + 90 + 2 * k].copy_from_slice(&code.to_le_bytes());
    }
    st
}

/// A grid for a file: its name, class and buffer, and the metadata record's facts.
pub struct NanoGridBuffer {
    name: String,
    buffer: Vec<u8>,
}

impl NanoGridBuffer {
    /// The grid's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A float grid.
    pub fn float(name: &str, class: u32, grid: &Grid) -> Result<Self, NanoError> {
        Ok(Self {
            name: name.into(),
            buffer: grid_buffer(name, class, &grid.tree, &grid.transform, false)?,
        })
    }

    /// A float grid quantized to 16 bits per leaf (`GridType::Fp16`).
    pub fn fp16(name: &str, class: u32, grid: &Grid) -> Result<Self, NanoError> {
        Ok(Self {
            name: name.into(),
            buffer: grid_buffer(name, class, &grid.tree, &grid.transform, true)?,
        })
    }

    /// A `Vec3f` grid.
    pub fn vec3(
        name: &str,
        class: u32,
        tree: &Tree<Vec3>,
        transform: &Transform,
    ) -> Result<Self, NanoError> {
        Ok(Self {
            name: name.into(),
            buffer: grid_buffer(name, class, tree, transform, false)?,
        })
    }
}

/// NanoVDB's hash of a grid name (the metadata record's `nameKey`).
pub fn name_key(name: &str) -> u64 {
    name.bytes().fold(0u64, |h, c| {
        let overflow = h >> 56;
        h.wrapping_mul(67).wrapping_add(u64::from(c) + overflow)
    })
}

/// A file of `grids` (one segment, uncompressed): the header, every grid's metadata record
/// and name, then every grid's buffer.
pub fn file_bytes(grids: &[NanoGridBuffer]) -> Vec<u8> {
    // Each grid's buffer stands alone (grid index 0 of 1, as NanoVDB's own writer leaves
    // them): a reader takes each into a handle of its own.
    let mut out = Vec::new();
    out.extend_from_slice(&MAGIC.to_le_bytes());
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(grids.len() as u16).to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    for g in grids.iter() {
        let b = &g.buffer;
        let mut m = [0u8; META_SIZE];
        put_u64(&mut m, 0, b.len() as u64);
        put_u64(&mut m, 8, b.len() as u64);
        put_u64(&mut m, 16, name_key(&g.name));
        m[24..32].copy_from_slice(&b[GRID_SIZE + 56..GRID_SIZE + 64]);
        m[32..36].copy_from_slice(&b[636..640]);
        m[36..40].copy_from_slice(&b[632..636]);
        m[40..88].copy_from_slice(&b[560..608]);
        let root_at = GRID_SIZE + TREE_SIZE;
        m[88..112].copy_from_slice(&b[root_at..root_at + 24]);
        m[112..136].copy_from_slice(&b[608..632]);
        put_u32(&mut m, 136, g.name.len() as u32 + 1);
        m[140..152].copy_from_slice(&b[GRID_SIZE + 32..GRID_SIZE + 44]);
        put_u32(&mut m, 152, 1);
        m[156..168].copy_from_slice(&b[GRID_SIZE + 44..GRID_SIZE + 56]);
        put_u32(&mut m, 172, VERSION);
        out.extend_from_slice(&m);
        out.extend_from_slice(g.name.as_bytes());
        out.push(0);
    }
    for g in grids.iter() {
        out.extend_from_slice(&g.buffer);
    }
    out
}

/// Where the nodes of a grid buffer are (from its tree), and where its head ends; an
/// error when the tree points outside the buffer.
fn node_spans(buffer: &[u8]) -> Result<(usize, Vec<(usize, usize)>), NanoError> {
    let b = Bytes(buffer);
    let gtype = b.u32(636)?;
    let mut l = if gtype == TYPE_VEC3F {
        layout::<Vec3>()
    } else {
        layout::<f32>()
    };
    if gtype == TYPE_FP16 {
        l.leaf = FP16_LEAF_SIZE;
    }
    let t = GRID_SIZE;
    let outside = || NanoError::Invalid("the tree's nodes lie outside the grid".into());
    let (leaves, lowers, uppers) = (
        b.u32(t + 32)? as usize,
        b.u32(t + 36)? as usize,
        b.u32(t + 40)? as usize,
    );
    let root_at = t.checked_add(b.u64(t + 24)? as usize).ok_or_else(outside)?;
    let tiles = b.u32(root_at.checked_add(24).ok_or_else(outside)?)? as usize;
    let head_end = tiles
        .checked_mul(ROOT_TILE_SIZE)
        .and_then(|n| n.checked_add(root_at + l.root))
        .filter(|&e| e <= buffer.len())
        .ok_or_else(outside)?;
    let mut nodes = Vec::new();
    for (count, offset, size) in [
        (uppers, b.u64(t + 16)? as usize, l.upper),
        (lowers, b.u64(t + 8)? as usize, l.lower),
        (leaves, b.u64(t)? as usize, l.leaf),
    ] {
        count
            .checked_mul(size)
            .and_then(|n| n.checked_add(offset))
            .and_then(|n| n.checked_add(t))
            .filter(|&e| e <= buffer.len())
            .ok_or_else(outside)?;
        for i in 0..count {
            nodes.push((t + offset + i * size, size));
        }
    }
    Ok((head_end, nodes))
}

/// A grid read from an `.nvdb` file.
pub struct NanoGrid {
    /// Its name.
    pub name: String,
    /// `GridClass`.
    pub class: u32,
    /// The float grid (a float file grid), or none.
    pub grid: Option<Grid>,
    /// The vector grid (a `Vec3f` file grid), or none.
    pub vector: Option<(Tree<Vec3>, Transform)>,
    /// Active voxels, as the tree records them.
    pub active_voxels: u64,
    /// False when the grid carries no checksum (NanoVDB's "none", all bits set): its
    /// bytes could not be verified, which readers say.
    pub verified: bool,
}

impl NanoGrid {
    /// The warning for a grid read without a checksum to check it by, if it had none.
    pub fn unverified_warning(&self) -> Option<String> {
        (!self.verified).then(|| {
            format!(
                "grid `{}` has no checksum (NanoVDB's \"none\"), so it cannot be verified: a changed value or map would go unseen",
                self.name
            )
        })
    }
}

/// Bounds-checked little-endian reads of a byte slice.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn slice(&self, at: usize, n: usize) -> Result<&[u8], NanoError> {
        at.checked_add(n)
            .and_then(|end| self.0.get(at..end))
            .ok_or_else(|| {
                NanoError::Invalid(format!(
                    "{n} bytes at {at} lie past the end ({} bytes)",
                    self.0.len()
                ))
            })
    }
    fn u16(&self, at: usize) -> Result<u16, NanoError> {
        let s = self.slice(at, 2)?;
        Ok(u16::from_le_bytes([s[0], s[1]]))
    }
    fn u32(&self, at: usize) -> Result<u32, NanoError> {
        let s = self.slice(at, 4)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn u64(&self, at: usize) -> Result<u64, NanoError> {
        let mut w = [0u8; 8];
        w.copy_from_slice(self.slice(at, 8)?);
        Ok(u64::from_le_bytes(w))
    }
    fn f64(&self, at: usize) -> Result<f64, NanoError> {
        Ok(f64::from_bits(self.u64(at)?))
    }
}

/// Every grid of an `.nvdb` file (uncompressed segments; float and `Vec3f` grids), its
/// checksum checked.
pub fn read_bytes(data: &[u8]) -> Result<Vec<NanoGrid>, NanoError> {
    let d = Bytes(data);
    if data.len() < HEADER_SIZE {
        return Err(NanoError::Invalid(format!(
            "{} bytes: too short for a NanoVDB file (its header alone is {HEADER_SIZE})",
            data.len()
        )));
    }
    let mut grids = Vec::new();
    let mut at = 0usize;
    while at < data.len() {
        if d.u64(at)? != MAGIC {
            return Err(NanoError::Invalid(format!(
                "no NanoVDB segment at byte {at}"
            )));
        }
        let version = d.u32(at + 8)?;
        if version >> 21 != 32 {
            return Err(NanoError::Unsupported(format!(
                "version {}.{}.{} (this reader reads 32.x)",
                version >> 21,
                version >> 10 & 0x7FF,
                version & 0x3FF
            )));
        }
        let count = usize::from(d.u16(at + 12)?);
        let codec = d.u16(at + 14)?;
        if codec != 0 {
            return Err(NanoError::Unsupported(format!(
                "codec {codec} (only uncompressed files)"
            )));
        }
        let mut p = at + HEADER_SIZE;
        let mut metas = Vec::with_capacity(count.min(1024));
        for _ in 0..count {
            let file_size = d.u64(p + 8)? as usize;
            let name_size = d.u32(p + 136)? as usize;
            let name = d.slice(p + META_SIZE, name_size)?;
            let name =
                String::from_utf8_lossy(name.split(|&c| c == 0).next().unwrap_or(&[])).into_owned();
            metas.push((file_size, name));
            p += META_SIZE + name_size;
        }
        for (size, name) in metas {
            let buffer = d.slice(p, size)?;
            grids.push(read_grid(buffer, name)?);
            p += size;
        }
        at = p;
    }
    if grids.is_empty() {
        return Err(NanoError::Invalid(
            "the file holds no grid (a NanoVDB file holds at least one)".into(),
        ));
    }
    Ok(grids)
}

fn read_grid(buffer: &[u8], name: String) -> Result<NanoGrid, NanoError> {
    let b = Bytes(buffer);
    if b.u64(0)? != MAGIC {
        return Err(NanoError::Invalid(format!(
            "grid `{name}` has no magic number"
        )));
    }
    let size = b.u64(32)? as usize;
    if size != buffer.len() || size < GRID_SIZE + TREE_SIZE {
        return Err(NanoError::Invalid(format!(
            "grid `{name}` says it is {size} bytes, the file holds {}",
            buffer.len()
        )));
    }
    let class = b.u32(632)?;
    let gtype = b.u32(636)?;
    let stored = b.u64(8)?;
    let result = match gtype {
        TYPE_FLOAT => read_tree::<f32>(&b, &name, false),
        TYPE_FP16 => read_tree::<f32>(&b, &name, true),
        TYPE_VEC3F => read_tree::<Vec3>(&b, &name, false),
        t => {
            return Err(NanoError::Unsupported(format!(
                "grid `{name}`: GridType {t} (float and Vec3f are read)"
            )));
        }
    };
    let (float, vector, active_voxels) = result?;
    // The checksum, over the spans the tree gives.
    let (head_end, nodes) = node_spans(buffer)?;
    if stored != u64::MAX {
        let sum = checksum(buffer, head_end, &nodes);
        let partial = stored >> 32 == 0xFFFF_FFFF;
        if (partial && sum as u32 != stored as u32) || (!partial && sum != stored) {
            return Err(NanoError::Invalid(format!(
                "grid `{name}`: checksum mismatch"
            )));
        }
    }
    Ok(NanoGrid {
        name,
        class,
        grid: float,
        vector,
        active_voxels,
        verified: stored != u64::MAX,
    })
}

type ReadTrees = (Option<Grid>, Option<(Tree<Vec3>, Transform)>, u64);

fn read_tree<V: NanoValue + ReadInto>(
    b: &Bytes,
    name: &str,
    fp16: bool,
) -> Result<ReadTrees, NanoError> {
    let mut l = layout::<V>();
    if fp16 {
        l.leaf = FP16_LEAF_SIZE;
    }
    let t = GRID_SIZE;
    let mut m = [0.0f64; 9];
    for (k, v) in m.iter_mut().enumerate() {
        *v = b.f64(296 + 88 + 8 * k)?;
    }
    // Row-major in the file; columns here.
    let linear = DMat3::from_cols_array(&m).transpose();
    let translation = DVec3::new(b.f64(296 + 232)?, b.f64(296 + 240)?, b.f64(296 + 248)?);
    if !(linear.is_finite() && translation.is_finite()) || linear.determinant() == 0.0 {
        return Err(NanoError::Invalid(format!(
            "grid `{name}`: its map is not finite and invertible"
        )));
    }
    // The map is used as 32-bit floats: a voxel size or a translation they cannot hold
    // (1e300, 1e-300) would turn into ∞ or 0 downstream, where nothing could name it.
    for (axis, column) in ["x", "y", "z"]
        .iter()
        .zip([linear.x_axis, linear.y_axis, linear.z_axis])
    {
        let size = column.length();
        if !(size as f32).is_normal() || !(size as f32).recip().is_normal() {
            return Err(NanoError::Invalid(format!(
                "grid `{name}`: its map's voxel size along {axis} is {size:e}, which 32-bit floats cannot hold"
            )));
        }
    }
    if !translation.as_vec3().is_finite() {
        return Err(NanoError::Invalid(format!(
            "grid `{name}`: its map's translation {translation} is beyond 32-bit floats"
        )));
    }
    let transform = Transform::affine(linear, translation);
    let root_at = t
        .checked_add(b.u64(t + 24)? as usize)
        .filter(|&r| r.checked_add(l.root).is_some_and(|e| e <= b.0.len()))
        .ok_or_else(|| NanoError::Invalid(format!("grid `{name}`: its root lies outside it")))?;
    let table = b.u32(root_at + 24)? as usize;
    let background = V::get(b.slice(root_at + l.root_stats, V::SIZE)?);
    let active = b.u64(t + 56)?;
    let (n_leaves, n_lowers, n_uppers) = (
        b.u32(t + 32)? as usize,
        b.u32(t + 36)? as usize,
        b.u32(t + 40)? as usize,
    );
    let limit = b.0.len();
    for (n, size) in [(n_leaves, l.leaf), (n_lowers, l.lower), (n_uppers, l.upper)] {
        if n.saturating_mul(size) > limit {
            return Err(NanoError::Invalid(format!(
                "grid `{name}`: {n} nodes cannot fit in {limit} bytes"
            )));
        }
    }
    let mut tree = Tree::new(background);
    let in_bounds = |at: usize, size: usize| -> Result<(), NanoError> {
        if at % ALIGNMENT != 0 || at < root_at || at.checked_add(size).is_none_or(|e| e > limit) {
            return Err(NanoError::Invalid(format!(
                "grid `{name}`: a node at byte {at} is outside the grid or unaligned"
            )));
        }
        Ok(())
    };
    in_bounds(root_at, l.root)?;
    if table > (limit - root_at) / ROOT_TILE_SIZE {
        return Err(NanoError::Invalid(format!(
            "grid `{name}`: {table} root tiles cannot fit"
        )));
    }
    let (_, _, table4) = internal_offsets::<V>(4);
    let (_, _, table5) = internal_offsets::<V>(5);
    let mut seen = std::collections::HashSet::new();
    for k in 0..table {
        let at = root_at + l.root + k * ROOT_TILE_SIZE;
        let key = b.u64(at)?;
        let mask = (1u64 << 21) - 1;
        let coord = |s: u32| (((key >> s) & mask) << 12) as u32 as i32;
        let origin = IVec3::new(coord(42), coord(21), coord(0));
        let child = b.u64(at + 8)? as i64;
        let state = b.u32(at + 16)?;
        let value = V::get(b.slice(at + 20, V::SIZE)?);
        if child == 0 {
            tree.set_tile(origin, 12, value, state != 0);
            continue;
        }
        let n5_at = usize::try_from(root_at as i64 + child).map_err(|_| {
            NanoError::Invalid(format!("grid `{name}`: a root child before the buffer"))
        })?;
        in_bounds(n5_at, l.upper)?;
        if !seen.insert(n5_at) {
            return Err(NanoError::Invalid(format!(
                "grid `{name}`: two parents share a node"
            )));
        }
        read_internal::<V>(
            b,
            &mut tree,
            n5_at,
            5,
            origin,
            table5,
            l.tile,
            &mut |tree, slot_origin, child_at| {
                in_bounds(child_at, l.lower)?;
                if !seen.insert(child_at) {
                    return Err(NanoError::Invalid(format!(
                        "grid `{name}`: two parents share a node"
                    )));
                }
                read_internal::<V>(
                    b,
                    tree,
                    child_at,
                    4,
                    slot_origin,
                    table4,
                    l.tile,
                    &mut |tree, leaf_origin, leaf_at| {
                        in_bounds(leaf_at, l.leaf)?;
                        let mut words = [0u64; 8];
                        for (k, w) in words.iter_mut().enumerate() {
                            *w = b.u64(leaf_at + 16 + 8 * k)?;
                        }
                        let mut leaf = Box::new(Leaf::new(leaf_origin, background));
                        if fp16 {
                            let min = f32::get(b.slice(leaf_at + 80, 4)?);
                            let quantum = f32::get(b.slice(leaf_at + 84, 4)?);
                            for (k, v) in leaf.values.iter_mut().enumerate() {
                                let c = b.u16(leaf_at + 96 + 2 * k)?;
                                *v = V::from_f32(f32::from(c) * quantum + min);
                            }
                        } else {
                            for (k, v) in leaf.values.iter_mut().enumerate() {
                                *v = V::get(
                                    b.slice(leaf_at + l.leaf_values + k * V::SIZE, V::SIZE)?,
                                );
                            }
                        }
                        leaf.mask = LeafMask::from_words(words);
                        tree.insert_leaf(leaf);
                        Ok(())
                    },
                )
            },
        )?;
    }
    Ok(V::into_result(tree, transform, active))
}

/// What [`read_internal`] calls for each child: the tree, the child's origin and byte offset.
type ChildReader<'c, V> = dyn FnMut(&mut Tree<V>, IVec3, usize) -> Result<(), NanoError> + 'c;

/// Reads one internal node of `log2` slots per axis at `at` with origin `origin`: its tiles
/// into `tree`, each child through `child(tree, child origin, child byte offset)`.
#[allow(clippy::too_many_arguments)]
fn read_internal<V: NanoValue>(
    b: &Bytes,
    tree: &mut Tree<V>,
    at: usize,
    log2: u32,
    origin: IVec3,
    table_at: usize,
    tile: usize,
    child: &mut ChildReader<'_, V>,
) -> Result<(), NanoError> {
    let mask_bytes = (1usize << (3 * log2)) / 8;
    let dim = 1i32 << log2;
    let child_log2 = if log2 == 5 { 7 } else { 3 };
    for slot in 0..(1usize << (3 * log2)) {
        let word = |base: usize| {
            b.u64(at + base + 8 * (slot >> 6))
                .map(|w| w >> (slot & 63) & 1 == 1)
        };
        let (value_on, child_on) = (word(32)?, word(32 + mask_bytes)?);
        let s = slot as i32;
        let c = IVec3::new(s >> (2 * log2), (s >> log2) & (dim - 1), s & (dim - 1));
        let slot_origin = origin + (c << child_log2);
        let entry = at + table_at + slot * tile;
        if child_on {
            let offset = b.u64(entry)? as i64;
            let child_at = usize::try_from(at as i64 + offset)
                .map_err(|_| NanoError::Invalid("a child before the buffer".into()))?;
            child(tree, slot_origin, child_at)?;
        } else if value_on {
            let v = V::get(b.slice(entry, V::SIZE)?);
            tree.set_tile(slot_origin, child_log2 as u32, v, true);
        }
    }
    Ok(())
}

/// How a tree of a value type becomes a read grid.
pub trait ReadInto: NanoValue {
    /// The grid of `tree`.
    fn into_result(tree: Tree<Self>, transform: Transform, active: u64) -> ReadTrees;
}

impl ReadInto for f32 {
    fn into_result(tree: Tree<f32>, transform: Transform, active: u64) -> ReadTrees {
        (Some(Grid { tree, transform }), None, active)
    }
}

impl ReadInto for Vec3 {
    fn into_result(tree: Tree<Vec3>, transform: Transform, active: u64) -> ReadTrees {
        (None, Some((tree, transform)), active)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_nanovdb_32_4s() {
        let f = layout::<f32>();
        assert_eq!(
            (f.root, f.upper, f.lower, f.leaf, f.leaf_values),
            (64, 270_400, 33_856, 2_144, 96)
        );
        let v = layout::<Vec3>();
        assert_eq!(
            (v.root, v.upper, v.lower, v.leaf, v.leaf_values),
            (96, 532_544, 66_624, 6_272, 128)
        );
        assert_eq!(internal_offsets::<f32>(5), (32, 8224, 8256));
        assert_eq!(internal_offsets::<f32>(4), (32, 1056, 1088));
        assert_eq!(internal_offsets::<Vec3>(4), (32, 1056, 1088));
    }

    #[test]
    fn crc32_is_the_standard_one() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(name_key("density"), name_key("density"));
        assert_ne!(name_key("density"), name_key("vel"));
    }

    #[test]
    fn grids_round_trip_value_for_value() {
        let mut grid = Grid::new(Transform::uniform(0.25));
        for (i, ijk) in [
            IVec3::new(0, 0, 0),
            IVec3::new(-9, 300, 5),
            IVec3::new(4000, -5000, 7),
        ]
        .into_iter()
        .enumerate()
        {
            grid.tree.set(ijk, 0.5 + i as f32);
        }
        grid.tree.set_tile(IVec3::new(128, 0, 0), 7, 2.0, true);
        let grids = [NanoGridBuffer::float("density", CLASS_FOG_VOLUME, &grid).unwrap()];
        let bytes = file_bytes(&grids);
        let read = read_bytes(&bytes).unwrap();
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].name, "density");
        assert_eq!(read[0].active_voxels, grid.tree.active_voxel_count());
        let g = read[0].grid.as_ref().unwrap();
        for ijk in [
            IVec3::new(0, 0, 0),
            IVec3::new(-9, 300, 5),
            IVec3::new(4000, -5000, 7),
            IVec3::new(200, 100, 3),
            IVec3::new(1, 1, 1),
        ] {
            assert_eq!(g.tree.probe(ijk), grid.tree.probe(ijk), "{ijk}");
        }
        // Damage: every truncation and a flip in each part is an error, never a panic.
        for n in (0..bytes.len()).step_by(997) {
            assert!(read_bytes(&bytes[..n]).is_err() || n == 0);
        }
        for at in (0..bytes.len()).step_by(389) {
            let mut d = bytes.clone();
            d[at] ^= 0x5A;
            let _ = read_bytes(&d);
        }
    }

    #[test]
    fn fp16_grids_read_back_within_a_quantum() {
        let mut grid = Grid::new(Transform::uniform(0.5));
        for i in 0..200 {
            grid.tree.set(
                IVec3::new(i % 13, i / 13, i % 7),
                (i as f32 * 0.37).sin() + 1.5,
            );
        }
        let bytes =
            file_bytes(&[NanoGridBuffer::fp16("density", CLASS_FOG_VOLUME, &grid).unwrap()]);
        let read = read_bytes(&bytes).unwrap();
        let g = read[0].grid.as_ref().unwrap();
        let mut worst = 0.0f32;
        grid.tree.visit_leaves(&mut |l| {
            l.for_each_active(|ijk, v| {
                let (w, active) = g.tree.probe(ijk);
                assert!(active);
                worst = worst.max((w - v).abs());
            })
        });
        // Half a code of a leaf's range (at most 2 here) is 1.5e-5.
        assert!(worst > 0.0 && worst <= 2.0 / 65535.0, "{worst}");
        assert_eq!(read[0].active_voxels, grid.tree.active_voxel_count());
    }
}
