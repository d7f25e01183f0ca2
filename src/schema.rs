//! gasvdb's own files, in one place: the names of its grids, the metadata keys it writes,
//! how a shadow table is encoded as a grid, and reading all of it back. The `.vdb` format
//! code ([`crate::vdb`]) knows nothing of this; the rest of gasvdb and the tools in `tools/`
//! (through `gasvdb info --json`) read our files only through here.
//!
//! | grid | metadata key | meaning |
//! |---|---|---|
//! | `density` | `gasvdb:preset` | the preset's name |
//! | | `gasvdb:model` | the model's name |
//! | | `gasvdb:parameters` | the whole preset as TOML (command-line values included) |
//! | | `gasvdb:pixel_size` | the turbulence pixel size used, in noise space |
//! | | `gasvdb:up` | `y` (the chapter's frame) or `z` (Blender's) |
//! | | `gasvdb:version` | the version of gasvdb that baked it |
//! | | `gasvdb:density_units`, `gasvdb:density_scale`, `gasvdb:extinction` | what the values are: σt = τ·ρ (the command line's default), ρ (`--raw-density`) or K·ρ; K; τ |
//! | | `gasvdb:scale` | world units → file units (`bake --scale`; the extinction is per file unit) |
//! | | `gasvdb:frame`, `gasvdb:time`, `gasvdb:fps` | a frame of a sequence: its number, `(frame − 1) / fps` seconds, the rate |
//! | | `gasvdb:shard`, `gasvdb:shard_options` | a part of a sharded bake: `K/N`, and the whole bake's options; its `gasvdb:bake_id` is the whole bake's |
//! | `vel` (frames only) | `vector_type` | `contravariant relative` (OpenVDB's and Houdini's velocity type) |
//! | | `gasvdb:velocity_unit` | `world units per second` |
//! | | `gasvdb:up`, `gasvdb:frame`, `gasvdb:time` | as the density's |
//! | `flame` (`[emission]`) | `gasvdb:flame_units` | `flame intensity 0-1` (Mantaflow's `flame`) |
//! | `temperature` (`[emission]`) | `gasvdb:temperature_units`, `gasvdb:temperature_scale` | `kelvin / 1000`, 1000: Blender's Principled Volume multiplies the grid by its Temperature socket (1000 K by default) |
//! | | `gasvdb:blackbody_intensity` | the `[emission]`'s `intensity` (Cycles' Blackbody Intensity) |
//! | `color` (`[color]`, Vec3s) | `gasvdb:color_meaning` | `scattering colour (albedo multiplier), linear RGB` (Blender's Color Attribute) |
//! | `flame`, `temperature`, `color` | `gasvdb:up`, `gasvdb:frame`, `gasvdb:time`, `gasvdb:bake_id` | as the density's |
//! | `shadow.<light>`, a cube face's `shadow.<light>.<face>` | `gasvdb:light_type` | `sun` or `point` |
//! | | `gasvdb:light_direction` / `gasvdb:light_position` | the sun's direction of travel / the point light's position |
//! | | `gasvdb:light_intensity` | RGB |
//! | | `gasvdb:shadow_source` | `grid` or `model` |
//! | | `gasvdb:shadow_resolution`, `gasvdb:shadow_dims` | points per axis |
//! | | `gasvdb:value` | what the values mean ([`VALUE_MEANING`]) |
//! | | `gasvdb:bake_id` | the bake of the density the table was built from |
//! | | `gasvdb:projection` | `affine` (the transform maps index to world) or `perspective` (index to a point light's face space `(u, v, w)`: world = light + w·(u·axis_u + v·axis_v + axis_w)) |
//! | | `gasvdb:axis_u`, `gasvdb:axis_v`, `gasvdb:axis_w` | a perspective lattice's axes |
//! | | `gasvdb:cube_face`, `gasvdb:cube_faces` | a cube face's number (`2·axis + negative`, named `+x` … `-z`) and the faces the gas reaches (bits) |
//! | | `gasvdb:table_digest` | a digest of the lattice as stored (light, projection, placement, dims, values), checked on reading |
//! | every grid (density, `vel`, `flame`, `temperature`, `color`) | `gasvdb:digest` | a digest of the grid as stored (values, transform, every other `gasvdb:` key), checked on reading: a mismatch is a warning (a part's: refused by the merge) |
//! | `density` of a part | `gasvdb:part_digest` | a digest of the part's leaves and tiles, checked by the merge |
//!
//! Reading checks what it reads: a shadow grid is used only when its light, dims,
//! placement and values are what its digest says, its dims match the grid stored, and it
//! fits the job's memory; any other is reported once and rebuilt. Density values that
//! are not finite are read as 0, with one warning.

use glam::{IVec3, UVec3, Vec3};

use crate::grid::{Grid, Node, UpAxis, Value};
use crate::light::{Light, LightShape};
use crate::shadow::{Projection, ShadowLattice, ShadowSource, ShadowTable};
use crate::vdb::{CLASS_FOG_VOLUME, META_CLASS, MetaValue, Metadata, Storage, VdbFile, VdbGrid};

/// The name of the density grid in the files gasvdb writes.
pub const DENSITY_GRID: &str = "density";
/// Prefix of shadow grid names: `shadow.<light name>`.
pub const SHADOW_PREFIX: &str = "shadow.";

/// Density grid metadata: the preset's name.
pub const META_PRESET: &str = "gasvdb:preset";
/// Density grid metadata: the model's name.
pub const META_MODEL: &str = "gasvdb:model";
/// Density grid metadata: the whole preset as TOML.
pub const META_PARAMETERS: &str = "gasvdb:parameters";
/// Density grid metadata: the version of gasvdb that baked the grid.
pub const META_VERSION: &str = "gasvdb:version";
/// Density grid metadata: the up axis of the stored grid, `y` or `z`.
pub const META_UP: &str = "gasvdb:up";
/// Density grid metadata: the turbulence pixel size used, in noise space.
pub const META_PIXEL_SIZE: &str = "gasvdb:pixel_size";

/// Density grid metadata: what the values are ([`UNITS_EXTINCTION`], [`UNITS_DENSITY`],
/// [`UNITS_SCALED`]).
pub const META_DENSITY_UNITS: &str = "gasvdb:density_units";
/// Density grid metadata: the factor `K` the model's ρ was multiplied by.
pub const META_DENSITY_SCALE: &str = "gasvdb:density_scale";
/// Density grid metadata: the preset's extinction τ.
pub const META_EXTINCTION: &str = "gasvdb:extinction";
/// Density grid metadata: world units → file units factor of `bake --scale` (absent: 1).
pub const META_SCALE: &str = "gasvdb:scale";
/// The values are σt = τ·ρ per world unit.
pub const UNITS_EXTINCTION: &str = "extinction per world unit";
/// The values are the model's ρ.
pub const UNITS_DENSITY: &str = "model density";
/// The values are `K·ρ` (`gasvdb:density_scale`).
pub const UNITS_SCALED: &str = "scaled model density";

/// Density and shadow grid metadata: a digest of the preset and bake options, so that a
/// sidecar's tables are used only with the density they were built from.
pub const META_BAKE_ID: &str = "gasvdb:bake_id";
/// What the sidecar of `NAME.vdb` is called: `NAME.shadows.vdb` beside it.
pub const SIDECAR_SUFFIX: &str = ".shadows.vdb";

/// The shadow-table sidecar of a `.vdb` file: `NAME.shadows.vdb` beside `NAME.vdb`.
pub fn sidecar_path(path: &std::path::Path) -> std::path::PathBuf {
    // On the path's bytes, not a UTF-8 rendering of them: two names that differ only in
    // bytes that are not UTF-8 keep sidecars of their own.
    let bytes = path.as_os_str().as_encoded_bytes();
    let n = bytes.len();
    let stem = if n > 4 && bytes[n - 4..].eq_ignore_ascii_case(b".vdb") {
        &bytes[..n - 4]
    } else {
        bytes
    };
    let mut out = stem.to_vec();
    out.extend_from_slice(SIDECAR_SUFFIX.as_bytes());
    // SAFETY: `stem` is a prefix of an OsStr's encoded bytes ending before the ASCII
    // ".vdb" (or the whole of them), and an ASCII suffix is appended: still valid
    // encoded bytes of an OsStr, as `from_encoded_bytes_unchecked` requires.
    std::path::PathBuf::from(unsafe { std::ffi::OsString::from_encoded_bytes_unchecked(out) })
}

/// A digest (FNV-1a, 64 bits, hex) of the texts that decide a bake.
pub fn bake_id(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for b in part.bytes().chain([0u8]) {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// A 64-bit digest over words: FNV-1a's multiply on whole 64-bit words (fast enough for
/// tables of 16 M values), as hex.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        self.0 = (self.0 ^ w).wrapping_mul(0x0000_0100_0000_01b3);
        self.0 ^= self.0 >> 29;
    }
    fn f32s(&mut self, v: &[f32]) {
        for pair in v.chunks(2) {
            let lo = pair[0].to_bits() as u64;
            let hi = pair.get(1).map_or(0, |x| x.to_bits() as u64);
            self.word(lo | hi << 32);
        }
        self.word(v.len() as u64);
    }
    fn text(&mut self, t: &str) {
        for chunk in t.as_bytes().chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.word(u64::from_le_bytes(b));
        }
        self.word(t.len() as u64);
    }
    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The digest of lattice `i` of a table as it is stored (its values rounded to half
/// floats when stored so): its light, source, projection (and the cube's faces the gas
/// reaches), placement, dims and values. Written with the lattice's grid and checked when
/// it is read back, so that a table changed in the file is never used.
pub fn table_digest(t: &ShadowTable, i: usize, half: bool) -> String {
    let mut d = Digest::new();
    let l = t.light();
    d.text(&l.name);
    d.text(l.kind_name());
    match l.shape {
        LightShape::Sun { direction: v } | LightShape::Point { position: v } => {
            d.f32s(&v.to_array())
        }
    }
    d.f32s(&l.intensity.to_array());
    d.text(t.source().name());
    let Some(lattice) = t.lattices().get(i) else {
        return d.hex();
    };
    // An affine lattice adds nothing: its digest is the one gasvdb wrote before point
    // lights had perspective lattices, so older sidecars of suns still read.
    if let Projection::Perspective { apex, axes, face } = *lattice.projection() {
        {
            d.text(PROJECTION_PERSPECTIVE);
            d.f32s(&apex.to_array());
            for a in axes {
                d.f32s(&a.to_array());
            }
            d.word(face.map_or(u64::MAX, u64::from));
            d.word(u64::from(t.faces_reached().unwrap_or(0)));
        }
    }
    let tr = lattice.transform();
    let m = tr.linear();
    for v in [m.x_axis, m.y_axis, m.z_axis, tr.translation()] {
        d.f32s(&v.as_vec3().to_array());
    }
    let dims = lattice.dims();
    d.word(u64::from(dims.x) << 42 | u64::from(dims.y) << 21 | u64::from(dims.z));
    lattice.for_each_block(|origin, values| {
        d.word(u64::from(origin.x) << 42 | u64::from(origin.y) << 21 | u64::from(origin.z));
        if half {
            let rounded: Vec<f32> = values
                .iter()
                .map(|&v| crate::vdb::round_to_half(v))
                .collect();
            d.f32s(&rounded);
        } else {
            d.f32s(values);
        }
    });
    d.hex()
}

/// The digest of a grid's active content: each leaf (origin, mask, values) and each
/// active tile (origin, size, value) in the tree's order. A part file carries its own,
/// which the merge checks.
pub fn tree_digest(g: &Grid) -> String {
    let mut d = Digest::new();
    digest_leaves(&mut d, g, false);
    g.tree.visit_active_tiles(&mut |o, log2, v| {
        d.f32s(&[
            f32::from_bits(o.x as u32),
            f32::from_bits(o.y as u32),
            f32::from_bits(o.z as u32),
            f32::from_bits(log2),
            v,
        ]);
    });
    d.hex()
}

/// A voxel value as the digests read it: its floats, rounded to half floats when stored so.
pub trait DigestValue: Value {
    /// Appends the value's floats to `out` (rounded to half floats with `half`).
    fn floats(&self, half: bool, out: &mut Vec<f32>);
}

fn stored(v: f32, half: bool) -> f32 {
    if half {
        crate::vdb::round_to_half(v)
    } else {
        v
    }
}

impl DigestValue for f32 {
    fn floats(&self, half: bool, out: &mut Vec<f32>) {
        out.push(stored(*self, half));
    }
}

impl DigestValue for Vec3 {
    fn floats(&self, half: bool, out: &mut Vec<f32>) {
        out.extend(self.to_array().map(|c| stored(c, half)));
    }
}

/// Feeds each leaf of `g` (origin, mask, values — rounded to half floats with `half`) to
/// `d`, in the tree's order.
fn digest_leaves<V: DigestValue>(d: &mut Digest, g: &Grid<V>, half: bool) {
    let mut floats = Vec::new();
    g.tree.visit_leaves(&mut |leaf| {
        let o = leaf.origin();
        d.f32s(&[o.x, o.y, o.z].map(|c| f32::from_bits(c as u32)));
        for w in leaf.mask.words() {
            d.word(*w);
        }
        floats.clear();
        for v in leaf.values.iter() {
            v.floats(half, &mut floats);
        }
        d.f32s(&floats);
    });
}

/// The digest of a grid as gasvdb writes it ([`META_DIGEST`]) — the density, the glow grids
/// and the `color` vectors alike: its leaves and active tiles ([`tree_digest`]'s order,
/// values rounded to half floats when stored so), its transform, and every `gasvdb:`
/// metadata key and value but the digests themselves and the preset's name
/// ([`META_PRESET`]), sorted by key. OpenVDB's format has no checksum: this one makes a
/// flipped bit in the values, the placement or gasvdb's own keys a warning when the file is
/// read. The name is a label, not content: a gas saved under a name of its own
/// ([`crate::pipeline::save_preset`]) bakes the grid of the same digest.
pub fn grid_digest<V: DigestValue>(grid: &Grid<V>, metadata: &Metadata, half: bool) -> String {
    digest_of(grid, metadata, half, false)
}

/// [`grid_digest`] as gasvdb wrote it before names were left out (the name digested too):
/// a file of then still reads without a warning.
fn legacy_grid_digest<V: DigestValue>(grid: &Grid<V>, metadata: &Metadata, half: bool) -> String {
    digest_of(grid, metadata, half, true)
}

fn digest_of<V: DigestValue>(
    grid: &Grid<V>,
    metadata: &Metadata,
    half: bool,
    name: bool,
) -> String {
    let mut d = Digest::new();
    digest_leaves(&mut d, grid, half);
    let mut floats = Vec::new();
    grid.tree.visit_active_tiles(&mut |o, log2, v| {
        d.f32s(&[o.x, o.y, o.z].map(|c| f32::from_bits(c as u32)));
        d.word(u64::from(log2));
        floats.clear();
        v.floats(half, &mut floats);
        d.f32s(&floats);
    });
    let linear = grid.transform.linear().to_cols_array();
    let t = grid.transform.translation().to_array();
    for x in linear.iter().chain(&t) {
        d.word(x.to_bits());
    }
    let mut keys: Vec<(&str, &MetaValue)> = metadata
        .iter()
        .filter(|(k, _)| {
            k.starts_with("gasvdb:")
                && *k != META_DIGEST
                && *k != META_PART_DIGEST
                && (name || *k != META_PRESET)
        })
        .collect();
    keys.sort_by(|a, b| a.0.cmp(b.0));
    for (k, v) in keys {
        d.text(k);
        d.text(&format!("{v:?}"));
    }
    d.hex()
}

/// Adds [`META_DIGEST`] to a grid about to be written: [`grid_digest`] of its values,
/// transform and gasvdb keys as they will be stored.
pub fn seal<V: DigestValue>(g: &mut VdbGrid<V>) {
    let digest = grid_digest(&g.grid, &g.metadata, g.storage.half);
    g.metadata.insert(META_DIGEST, MetaValue::String(digest));
}

/// Checks a grid read against its [`META_DIGEST`]: `None` when it matches or the grid has
/// none (a file of another tool, or of an older gasvdb), else the warning naming the grid.
pub fn check_seal<V: DigestValue>(g: &VdbGrid<V>) -> Option<String> {
    let stored = g.metadata.get(META_DIGEST)?.as_str()?;
    let matches = |digest: fn(&Grid<V>, &Metadata, bool) -> String| {
        stored == digest(&g.grid, &g.metadata, g.storage.half)
    };
    (!matches(grid_digest) && !matches(legacy_grid_digest)).then(|| {
        format!(
            "grid `{}` does not match the digest gasvdb wrote with it (`{META_DIGEST}`): its values, placement or gasvdb metadata were changed or damaged since",
            g.name
        )
    })
}

/// The warnings of every grid of `file` (floats and vectors) that does not match the digest
/// gasvdb wrote with it, shadow tables aside (they carry digests of their own).
pub fn seal_warnings(file: &VdbFile) -> Vec<String> {
    file.grids
        .iter()
        .filter_map(|g| match (&g.grid, &g.vector) {
            (Some(f), _) if !f.name.starts_with(SHADOW_PREFIX) => check_seal(f),
            (_, Some(v)) => check_seal(v),
            _ => None,
        })
        .collect()
}

/// The bake id a grid records, if any.
pub fn bake_id_of(g: &VdbGrid) -> Option<&str> {
    g.metadata.get(META_BAKE_ID).and_then(MetaValue::as_str)
}

/// The shadow tables of `NAME.vdb`'s sidecar that belong to the bake `id`, each checked
/// ([`read_shadow_grids`]); one message for each that is not used. No sidecar: nothing. A
/// sidecar that is not a regular file (a pipe would block the read) is not opened.
pub fn read_sidecar(
    path: &std::path::Path,
    id: Option<&str>,
    max_points: u64,
) -> (Vec<ShadowTable>, Vec<String>) {
    let side = sidecar_path(path);
    let shown = side.display().to_string();
    match std::fs::metadata(&side) {
        Err(_) => return (Vec::new(), Vec::new()),
        Ok(m) if !m.is_file() => {
            return (
                Vec::new(),
                vec![format!("{shown}: not a regular file: not read")],
            );
        }
        Ok(_) => {}
    }
    let file = match crate::vdb::read_file(&side) {
        Ok(f) => f,
        Err(e) => return (Vec::new(), vec![format!("{shown}: {e}")]),
    };
    let (mut tables, mut errors) = (Vec::new(), Vec::new());
    let ours: Vec<&VdbGrid> = file
        .grids
        .iter()
        .filter_map(|g| g.grid.as_ref())
        .filter(|g| g.name.starts_with(SHADOW_PREFIX))
        .filter(|g| {
            let same = id.is_some() && bake_id_of(g) == id;
            if !same {
                errors.push(format!(
                    "{shown}: grid `{}` belongs to another bake of this name",
                    g.name
                ));
            }
            same
        })
        .collect();
    let (read, bad) = read_shadow_grids(&ours, max_points);
    tables.extend(read);
    errors.extend(bad.into_iter().map(|e| format!("{shown}: {e}")));
    (tables, errors)
}

/// Reads shadow grids, each checked ([`read_shadow_grid`]), the faces of one light's cube
/// joined into one table; a name that comes twice is refused for both copies (which one
/// is right cannot be told), and faces that do not join are refused. The tables read, and
/// one message per grid not used.
pub fn read_shadow_grids(grids: &[&VdbGrid], max_points: u64) -> (Vec<ShadowTable>, Vec<String>) {
    let (mut tables, mut errors): (Vec<ShadowTable>, Vec<String>) = (Vec::new(), Vec::new());
    for g in grids {
        if grids.iter().filter(|o| o.name == g.name).count() > 1 {
            if !errors
                .iter()
                .any(|e: &String| e.contains(&format!("`{}` comes", g.name)))
            {
                errors.push(format!(
                    "grid `{}` comes more than once: none of its copies is used",
                    g.name
                ));
            }
            continue;
        }
        match read_shadow_grid(g, max_points) {
            Ok(t) => match tables.iter().position(|o| o.light().name == t.light().name) {
                None => tables.push(t),
                Some(i) => {
                    let first = tables.remove(i);
                    match first.clone().join(t) {
                        Some(joined) => tables.insert(i, joined),
                        None => {
                            tables.insert(i, first);
                            errors.push(format!(
                                "grid `{}`: a second table for light `{}` that is not another face of its cube: not used",
                                g.name,
                                tables[i].light().name
                            ));
                        }
                    }
                }
            },
            Err(e) => errors.push(e.to_string()),
        }
    }
    (tables, errors)
}

/// Density grid metadata of a frame of a sequence: its frame number.
pub const META_FRAME: &str = "gasvdb:frame";
/// Density grid metadata of a frame: its time in seconds, `(frame − 1) / fps`.
pub const META_TIME: &str = "gasvdb:time";
/// Density grid metadata of a frame: frames per second.
pub const META_FPS: &str = "gasvdb:fps";

/// The name of a frame's velocity grid (Blender looks for `velocity`, `vel`, `v`; Houdini
/// writes `vel`).
pub const VELOCITY_GRID: &str = "vel";
/// Velocity grid metadata: the unit of its values.
pub const META_VELOCITY_UNIT: &str = "gasvdb:velocity_unit";
/// OpenVDB's metadata key of a vector grid's transformation type.
pub const META_VECTOR_TYPE: &str = "vector_type";
/// What a velocity is to OpenVDB (`VEC_CONTRAVARIANT_RELATIVE`, as Houdini's SOPs mark
/// velocity grids; Blender picks the velocity grid by name and ignores this).
pub const VECTOR_TYPE_VELOCITY: &str = "contravariant relative";

/// The name of the flame grid (`[emission]`): the flame in 0–1, Mantaflow's and Blender's
/// `flame`.
pub const FLAME_GRID: &str = "flame";
/// The name of the temperature grid (`[emission]`): kelvin / [`crate::emission::TEMPERATURE_SCALE`],
/// Blender's `temperature`.
pub const TEMPERATURE_GRID: &str = "temperature";
/// The name of the colour grid (`[color]`, Vec3s): Blender's `color`.
pub const COLOR_GRID: &str = "color";
/// Flame grid metadata: what the values are.
pub const META_FLAME_UNITS: &str = "gasvdb:flame_units";
/// Temperature grid metadata: what the values are.
pub const META_TEMPERATURE_UNITS: &str = "gasvdb:temperature_units";
/// Temperature grid metadata: kelvin per unit of the values.
pub const META_TEMPERATURE_SCALE: &str = "gasvdb:temperature_scale";
/// Temperature grid metadata: the `[emission]`'s Blackbody Intensity.
pub const META_BLACKBODY_INTENSITY: &str = "gasvdb:blackbody_intensity";
/// Colour grid metadata: what the values are.
pub const META_COLOR_MEANING: &str = "gasvdb:color_meaning";
/// What a flame grid's values are.
pub const FLAME_UNITS: &str = "flame intensity 0-1";
/// What a temperature grid's values are.
pub const TEMPERATURE_UNITS: &str = "kelvin / 1000";
/// What a colour grid's values are.
pub const COLOR_MEANING: &str = "scattering colour (albedo multiplier), linear RGB";

/// The metadata of a glow grid (`flame`, `temperature`, `color`) of a bake whose density
/// grid carries `density`: its class, up axis, frame, time and bake id as the density's,
/// and `extra`.
pub fn glow_metadata(density: &Metadata, extra: &[(&str, MetaValue)]) -> Metadata {
    let mut m = Metadata::new();
    m.insert(META_CLASS, MetaValue::String(CLASS_UNKNOWN.into()));
    for k in [META_UP, META_FRAME, META_TIME, META_BAKE_ID] {
        if let Some(v) = density.get(k) {
            m.insert(k, v.clone());
        }
    }
    for (k, v) in extra {
        m.insert(*k, v.clone());
    }
    m
}

/// Shadow grid metadata: `sun` or `point`.
pub const META_LIGHT_TYPE: &str = "gasvdb:light_type";
/// Shadow grid metadata: a sun's direction of travel.
pub const META_LIGHT_DIRECTION: &str = "gasvdb:light_direction";
/// Shadow grid metadata: a point light's position.
pub const META_LIGHT_POSITION: &str = "gasvdb:light_position";
/// Shadow grid metadata: the light's RGB intensity.
pub const META_LIGHT_INTENSITY: &str = "gasvdb:light_intensity";
/// Shadow grid metadata: `grid` or `model`.
pub const META_SOURCE: &str = "gasvdb:shadow_source";
/// Shadow grid metadata: points per axis (the largest).
pub const META_RESOLUTION: &str = "gasvdb:shadow_resolution";
/// A part of a sharded bake: `K/N` ([`crate::shard`]).
pub const META_SHARD: &str = "gasvdb:shard";
/// A part's bake options (the pipeline's part-file codec).
pub const META_SHARD_OPTIONS: &str = "gasvdb:shard_options";
/// A density grid's digest of its values, transform and gasvdb keys ([`grid_digest`]),
/// checked on reading.
pub const META_DIGEST: &str = "gasvdb:digest";
/// A part's digest of its leaves and tiles ([`tree_digest`]).
pub const META_PART_DIGEST: &str = "gasvdb:part_digest";
/// A shadow grid's digest of the table it stores ([`table_digest`]).
pub const META_TABLE_DIGEST: &str = "gasvdb:table_digest";
/// Shadow grid metadata: points along each axis.
pub const META_DIMS: &str = "gasvdb:shadow_dims";
/// Shadow grid metadata: what the values mean.
pub const META_VALUE: &str = "gasvdb:value";
/// Shadow grid metadata: how the grid's index space sits in the world,
/// [`PROJECTION_AFFINE`] or [`PROJECTION_PERSPECTIVE`] (absent: affine).
pub const META_PROJECTION: &str = "gasvdb:projection";
/// The grid's transform maps its index to world.
pub const PROJECTION_AFFINE: &str = "affine";
/// The grid's transform maps its index to the face space `(u, v, w)` of the point light
/// at `gasvdb:light_position`, with axes `gasvdb:axis_u`, `gasvdb:axis_v`, `gasvdb:axis_w`:
/// world = light + w·(u·axis_u + v·axis_v + axis_w).
pub const PROJECTION_PERSPECTIVE: &str = "perspective";
/// Shadow grid metadata of a perspective lattice: its axes `e₁`, `e₂`, `n` (Vec3d each).
pub const META_AXES: [&str; 3] = ["gasvdb:axis_u", "gasvdb:axis_v", "gasvdb:axis_w"];
/// Shadow grid metadata of a cube face around a point light: its number (`2·axis +
/// negative`); the grid is `shadow.<light>.<face>` ([`CUBE_FACE_NAMES`]).
pub const META_CUBE_FACE: &str = "gasvdb:cube_face";
/// Shadow grid metadata of a cube face: the faces the gas reaches, bit `f` for face `f`
/// (a face the file lacks is traced, not lit).
pub const META_CUBE_FACES: &str = "gasvdb:cube_faces";
/// The cube faces' names in grid names, by number.
pub const CUBE_FACE_NAMES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];
/// What a shadow grid's values mean, as written in its metadata.
pub const VALUE_MEANING: &str = "optical path: integral of density ds from the point to the light, world units; transmittance = exp(-tau * value)";
/// OpenVDB's class of grids that are neither fog volumes nor level sets.
pub const CLASS_UNKNOWN: &str = "unknown";

/// Why one of our grids could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum SchemaError {
    /// A shadow grid lacks what a shadow table records.
    #[error("grid `{grid}` is not a readable gasvdb shadow table: {what}")]
    NotATable {
        /// The grid's name.
        grid: String,
        /// What is missing or wrong.
        what: String,
    },
    /// The file has no float grid to use.
    #[error("no float grid `{name}`; the file's float grids: {available}")]
    NoGrid {
        /// The name asked for.
        name: String,
        /// The float grids there are.
        available: String,
    },
    /// A Z-up grid whose transform cannot be turned back.
    #[error("grid `{0}` is marked Z-up but its transform is not a uniform scale")]
    NotUniform(String),
}

/// The metadata of a baked density grid.
pub fn density_metadata(
    preset_name: &str,
    model: &str,
    preset_toml: String,
    pixel_size: f32,
    up: UpAxis,
) -> Metadata {
    let mut m = Metadata::new();
    m.insert(META_CLASS, MetaValue::String(CLASS_FOG_VOLUME.into()));
    m.insert(META_PRESET, MetaValue::String(preset_name.into()));
    m.insert(META_MODEL, MetaValue::String(model.into()));
    m.insert(META_PARAMETERS, MetaValue::String(preset_toml));
    m.insert(
        META_VERSION,
        MetaValue::String(env!("CARGO_PKG_VERSION").into()),
    );
    m.insert(META_PIXEL_SIZE, MetaValue::Float(pixel_size));
    m.insert(META_UP, MetaValue::String(up.name().into()));
    m
}

/// Records what a density grid's values are; a grid whose values exceed 1 is no longer
/// of OpenVDB's `fog volume` class (which promises [0, 1]) but `unknown`, as Houdini and
/// Blender write such grids.
pub fn add_density_units(m: &mut Metadata, units: &str, factor: f32, tau: f32, max: f32) {
    m.insert(META_DENSITY_UNITS, MetaValue::String(units.into()));
    m.insert(META_DENSITY_SCALE, MetaValue::Float(factor));
    m.insert(META_EXTINCTION, MetaValue::Float(tau));
    if max > 1.0 {
        m.insert(META_CLASS, MetaValue::String(CLASS_UNKNOWN.into()));
    }
}

/// Adds a frame's number, time and rate to a density grid's metadata.
pub fn add_frame_metadata(m: &mut Metadata, frame: u32, time: f32, fps: f32) {
    m.insert(META_FRAME, MetaValue::Int32(frame as i32));
    m.insert(META_TIME, MetaValue::Float(time));
    m.insert(META_FPS, MetaValue::Float(fps));
}

/// The velocities of a leaf's voxels: `(origin, axes, wanted, out)` fills `out[n]` for
/// each `wanted(n)` with the velocity, in file units per second, at the stored grid's point
/// `origin + i·axes[0] + j·axes[1] + k·axes[2]` (`n = 64i + 8j + k`).
pub type VelocityBlock<'a> =
    dyn Fn(glam::Vec3, [glam::Vec3; 3], &dyn Fn(usize) -> bool, &mut [glam::Vec3]) + Sync + 'a;

/// The `vel` grid of a frame: on the density's active voxels and tiles (same transform),
/// the velocity in file units per second at which the gas's features move at each point of
/// the stored grid's frame (`up` is recorded: a Z-up grid's frame has (x, −z, y) for the
/// scene's (x, y, z)), computed a leaf at a time by `velocity` in parallel; sealed with its
/// digest as every grid gasvdb writes.
pub fn velocity_grid(
    density: &VdbGrid,
    velocity: &VelocityBlock<'_>,
    up: UpAxis,
    frame: u32,
    time: f32,
) -> VdbGrid<glam::Vec3> {
    let transform = density.grid.transform;
    let at = |ijk: glam::DVec3| transform.index_to_world(ijk).as_vec3();
    let tree = density.grid.tree.map_active_blocks(
        glam::Vec3::ZERO,
        |leaf, out| {
            let o = leaf.origin().as_dvec3();
            let p = at(o);
            let axes = [glam::DVec3::X, glam::DVec3::Y, glam::DVec3::Z].map(|e| at(o + e) - p);
            velocity(p, axes, &|n| leaf.mask.get(n), out);
        },
        |centre, _| {
            let mut v = [glam::Vec3::ZERO];
            velocity(at(centre), [glam::Vec3::ZERO; 3], &|n| n == 0, &mut v);
            v[0]
        },
    );
    let mut m = Metadata::new();
    m.insert(META_CLASS, MetaValue::String(CLASS_UNKNOWN.into()));
    m.insert(
        META_VECTOR_TYPE,
        MetaValue::String(VECTOR_TYPE_VELOCITY.into()),
    );
    m.insert(
        META_VELOCITY_UNIT,
        MetaValue::String("world units per second".into()),
    );
    m.insert(META_UP, MetaValue::String(up.name().into()));
    m.insert(META_FRAME, MetaValue::Int32(frame as i32));
    m.insert(META_TIME, MetaValue::Float(time));
    let mut g = VdbGrid {
        name: VELOCITY_GRID.into(),
        metadata: m,
        grid: Grid {
            tree,
            transform: density.grid.transform,
        },
        storage: density.storage,
    };
    seal(&mut g);
    g
}

/// A shadow table as named grids, one per lattice: `shadow.<light>` (a sun's, or a point
/// light's frustum) or `shadow.<light>.<face>` (a cube's faces), each with the metadata
/// that records the light, the source, the projection, the resolution, what the values
/// mean, the bake `bake_id` of the density it belongs to, and the digest of the lattice as
/// stored ([`table_digest`]).
pub fn shadow_grids(table: &ShadowTable, storage: Storage, bake_id: Option<&str>) -> Vec<VdbGrid> {
    let light = table.light();
    let mut common = Metadata::new();
    common.insert(META_CLASS, MetaValue::String(CLASS_UNKNOWN.into()));
    common.insert(META_LIGHT_TYPE, MetaValue::String(light.kind_name().into()));
    match light.shape {
        LightShape::Sun { direction } => {
            common.insert(META_LIGHT_DIRECTION, MetaValue::Vec3d(direction.as_dvec3()))
        }
        LightShape::Point { position } => {
            common.insert(META_LIGHT_POSITION, MetaValue::Vec3d(position.as_dvec3()))
        }
    }
    common.insert(
        META_LIGHT_INTENSITY,
        MetaValue::Vec3d(light.intensity.as_dvec3()),
    );
    common.insert(META_SOURCE, MetaValue::String(table.source().name().into()));
    common.insert(META_VALUE, MetaValue::String(VALUE_MEANING.into()));
    if let Some(id) = bake_id {
        common.insert(META_BAKE_ID, MetaValue::String(id.into()));
    }
    table
        .lattices()
        .iter()
        .enumerate()
        .map(|(i, lattice)| {
            let mut m = common.clone();
            m.insert(
                META_RESOLUTION,
                MetaValue::Int32(lattice.dims().max_element() as i32),
            );
            m.insert(META_DIMS, MetaValue::Vec3i(lattice.dims().as_ivec3()));
            let mut name = format!("{SHADOW_PREFIX}{}", light.name);
            match *lattice.projection() {
                Projection::Affine => {
                    m.insert(META_PROJECTION, MetaValue::String(PROJECTION_AFFINE.into()))
                }
                Projection::Perspective { axes, face, .. } => {
                    m.insert(
                        META_PROJECTION,
                        MetaValue::String(PROJECTION_PERSPECTIVE.into()),
                    );
                    for (key, a) in META_AXES.iter().zip(axes) {
                        m.insert(*key, MetaValue::Vec3d(a.as_dvec3()));
                    }
                    if let Some(f) = face {
                        m.insert(META_CUBE_FACE, MetaValue::Int32(i32::from(f)));
                        m.insert(
                            META_CUBE_FACES,
                            MetaValue::Int32(i32::from(table.faces_reached().unwrap_or(0))),
                        );
                        name.push('.');
                        name.push_str(CUBE_FACE_NAMES[usize::from(f) % 6]);
                    }
                }
            }
            m.insert(
                META_TABLE_DIGEST,
                MetaValue::String(table_digest(table, i, storage.half)),
            );
            VdbGrid {
                name,
                metadata: m,
                grid: lattice.to_grid(),
                storage,
            }
        })
        .collect()
}

/// Reads back one grid written by [`shadow_grids`] as a table of that one lattice (with a
/// cube's other faces not at hand: [`read_shadow_grids`] joins them), checked before it is
/// used: its declared
/// dims must be those of the grid stored (every point from (0, 0, 0) to dims − 1 active),
/// hold at most `max_points` points (the job's memory, checked before anything is
/// allocated), and the table read must have the digest written with it.
pub fn read_shadow_grid(g: &VdbGrid, max_points: u64) -> Result<ShadowTable, SchemaError> {
    let bad = |what: &str| SchemaError::NotATable {
        grid: g.name.clone(),
        what: what.to_string(),
    };
    let name = g
        .name
        .strip_prefix(SHADOW_PREFIX)
        .ok_or_else(|| bad("its name does not start with `shadow.`"))?;
    let vec3 = |key: &str| {
        match g.metadata.get(key) {
            Some(MetaValue::Vec3d(v)) => Some(v.as_vec3()),
            Some(MetaValue::Vec3s(v)) => Some(*v),
            _ => None,
        }
        .filter(|v| v.is_finite())
    };
    let intensity = vec3(META_LIGHT_INTENSITY).ok_or_else(|| bad("no light intensity"))?;
    let shape = match g.metadata.get(META_LIGHT_TYPE).and_then(MetaValue::as_str) {
        // The direction as the bake stored it, already of unit length: normalising it
        // again can move its last bits, and the digest would no longer match.
        Some("sun") => LightShape::Sun {
            direction: vec3(META_LIGHT_DIRECTION)
                .filter(|d| (d.length() - 1.0).abs() < 1e-4)
                .ok_or_else(|| bad("no light direction of unit length"))?,
        },
        Some("point") => LightShape::Point {
            position: vec3(META_LIGHT_POSITION).ok_or_else(|| bad("no light position"))?,
        },
        _ => return Err(bad("no light type (sun or point)")),
    };
    let dims = match g.metadata.get(META_DIMS) {
        Some(MetaValue::Vec3i(d)) if d.cmpge(IVec3::ONE).all() => d.as_uvec3(),
        _ => return Err(bad("no valid table dimensions")),
    };
    let source = match g.metadata.get(META_SOURCE).and_then(MetaValue::as_str) {
        Some("model") => ShadowSource::Model,
        _ => ShadowSource::Grid,
    };
    let int = |key: &str| match g.metadata.get(key) {
        Some(MetaValue::Int32(v)) => Some(i64::from(*v)),
        Some(MetaValue::Int64(v)) => Some(*v),
        _ => None,
    };
    // The projection, and for a cube face its number and the faces the gas reaches.
    let (projection, faces) = match g.metadata.get(META_PROJECTION).and_then(MetaValue::as_str) {
        None | Some(PROJECTION_AFFINE) => (Projection::Affine, None),
        Some(PROJECTION_PERSPECTIVE) => {
            let LightShape::Point { position } = shape else {
                return Err(bad("a perspective lattice for a light that is not a point"));
            };
            let mut axes = [Vec3::ZERO; 3];
            for (a, key) in axes.iter_mut().zip(META_AXES) {
                *a = vec3(key).ok_or_else(|| bad(&format!("no `{key}`")))?;
            }
            let face = match int(META_CUBE_FACE) {
                None if g.metadata.get(META_CUBE_FACE).is_none() => None,
                Some(f) if (0..6).contains(&f) => Some(f as u8),
                _ => return Err(bad(&format!("a `{META_CUBE_FACE}` that is not 0 to 5"))),
            };
            let faces = match (face, int(META_CUBE_FACES)) {
                (None, _) => None,
                (Some(f), Some(m)) if (1..64).contains(&m) && m >> f & 1 == 1 => Some(m as u8),
                (Some(_), _) => {
                    return Err(bad(&format!(
                        "no `{META_CUBE_FACES}` (1 to 63) holding its own face"
                    )));
                }
            };
            let projection = Projection::Perspective {
                apex: position,
                axes,
                face,
            };
            (projection, faces)
        }
        Some(other) => return Err(bad(&format!("an unknown projection `{other}`"))),
    };
    // A cube face's grid is `shadow.<light>.<face>`.
    let name = match projection {
        Projection::Perspective { face: Some(f), .. } => name
            .strip_suffix(CUBE_FACE_NAMES[usize::from(f)])
            .and_then(|n| n.strip_suffix('.'))
            .ok_or_else(|| {
                bad(&format!(
                    "its name does not end with its face, `.{}`",
                    CUBE_FACE_NAMES[usize::from(f)]
                ))
            })?,
        _ => name,
    };
    let light = Light {
        name: name.to_string(),
        shape,
        intensity,
    };
    let tree = &g.grid.tree;
    // Stored points: 512 a block, leaf or tile, checked before anything is allocated.
    let count =
        (tree.leaf_count() + tree.active_tile_count()) as u64 * crate::grid::LEAF_SIZE as u64;
    if dims.max_element() > 4 * crate::limits::MAX_SHADOW_RESOLUTION {
        return Err(bad(&format!(
            "dims {dims} exceed the largest table ({} per axis)",
            4 * crate::limits::MAX_SHADOW_RESOLUTION
        )));
    }
    if count > max_points {
        return Err(bad(&format!(
            "{count} points ({}) are more than the job's memory allows",
            crate::limits::human_bytes(count * 4)
        )));
    }
    if let Some((lo, hi)) = tree.active_bbox()
        && (lo.cmplt(IVec3::ZERO).any() || hi.cmpge(dims.as_ivec3()).any())
    {
        return Err(bad(&format!(
            "its active points {lo} .. {hi} lie outside its declared dims {dims}"
        )));
    }
    let Some(digest) = g
        .metadata
        .get(META_TABLE_DIGEST)
        .and_then(MetaValue::as_str)
    else {
        return Err(bad(&format!(
            "no `{META_TABLE_DIGEST}` to check it by (written by an older gasvdb?)"
        )));
    };
    let mut stored: Vec<(UVec3, [f32; crate::grid::LEAF_SIZE])> = Vec::new();
    let mut big_tile = false;
    tree.visit_leaves(&mut |leaf| {
        stored.push((crate::grid::Node::origin(leaf).as_uvec3(), leaf.values));
    });
    tree.visit_active_tiles(&mut |origin, log2, value| {
        if log2 == crate::grid::LEAF_LOG2_DIM {
            stored.push((origin.as_uvec3(), [value; crate::grid::LEAF_SIZE]));
        } else {
            big_tile = true;
        }
    });
    if big_tile {
        return Err(bad("tiles larger than a block, which gasvdb never writes"));
    }
    let inside = |o: UVec3, n: usize| {
        let n = n as u32;
        (o + UVec3::new(n >> 6, (n >> 3) & 7, n & 7))
            .cmplt(dims)
            .all()
    };
    if stored.iter().any(|(o, v)| {
        v.iter()
            .enumerate()
            .any(|(n, v)| inside(*o, n) && !(v.is_finite() && *v >= 0.0))
    }) {
        return Err(bad("values that are not finite optical paths >= 0"));
    }
    let sun = matches!(shape, LightShape::Sun { .. });
    let lattice = ShadowLattice::from_parts(projection, sun, g.grid.transform, dims, stored)
        .ok_or_else(|| bad("dimensions, placement, axes or blocks out of range"))?;
    let mut table = ShadowTable::from_lattices(light, source, vec![lattice])
        .ok_or_else(|| bad("a lattice its light cannot have"))?;
    if let Some(m) = faces {
        table = table.with_faces_reached(m);
    }
    if table_digest(&table, 0, g.storage.half) != digest {
        return Err(bad(&format!(
            "its light, placement or values are not those its `{META_TABLE_DIGEST}` records (the file was changed or damaged)"
        )));
    }
    Ok(table)
}

/// What gasvdb reads back from a `.vdb` file: the density grid (turned Y-up), the stored
/// preset if there is one, and the shadow tables, with the reasons any could not be read.
pub struct GasFile {
    /// The grid's name.
    pub grid_name: String,
    /// The density, Y-up.
    pub grid: Grid,
    /// The whole preset as TOML, when the grid was baked by gasvdb.
    pub preset_toml: Option<String>,
    /// The factor the model's ρ was multiplied by in the file (1 for files of other tools
    /// and raw ones); `grid` has been divided by it.
    pub density_scale: f32,
    /// The readable shadow tables.
    pub tables: Vec<ShadowTable>,
    /// One message per `shadow.*` grid that could not be read.
    pub table_errors: Vec<String>,
    /// What else the user should know (values read as 0).
    pub warnings: Vec<String>,
    /// The density grid's bake id, for its sidecar.
    pub bake_id: Option<String>,
    /// The grid's class as stored (`fog volume`, `level set`, `unknown`…), if any.
    pub class: Option<String>,
    /// The file's glow ([`read_glow`]): temperature in kelvin, colour, as the density is
    /// placed.
    pub glow: FileGlow,
}

/// The glow grids of a file, placed as its density is (Y-up, file units undone).
#[derive(Clone, Debug, Default)]
pub struct FileGlow {
    /// The `temperature` grid in kelvin (its values times `gasvdb:temperature_scale`, 1000
    /// for a file without it: Blender's default Temperature socket).
    pub temperature: Option<Grid>,
    /// The `gasvdb:blackbody_intensity` the temperature was baked for, if recorded.
    pub intensity: Option<f32>,
    /// The `color` grid, one float grid per channel.
    pub color: Option<[Grid; 3]>,
}

/// A grid of `file` placed as gasvdb's readers place the density: turned back to Y-up
/// when marked Z-up, its transform's `gasvdb:scale` undone, its values not finite read as
/// 0 (counted into `bad`).
fn placed_glow(
    grid: &Grid,
    metadata: &Metadata,
    name: &str,
    bad: &mut u64,
) -> Result<Grid, SchemaError> {
    let mut g = match metadata.get(META_UP).and_then(MetaValue::as_str) {
        Some("z") => grid
            .to_y_up()
            .ok_or_else(|| SchemaError::NotUniform(name.to_string()))?,
        _ => grid.clone(),
    };
    let count = std::cell::Cell::new(0u64);
    g.tree.map_values_in_place(|v| {
        if v.is_finite() {
            v
        } else {
            count.set(count.get() + 1);
            0.0
        }
    });
    *bad += count.get();
    if let Some(MetaValue::Float(s)) = metadata.get(META_SCALE)
        && s.is_finite()
        && *s > 0.0
        && *s != 1.0
    {
        g.transform = g.transform.scaled(1.0 / *s as f64);
    }
    Ok(g)
}

/// The `temperature` (float) and `color` (Vec3s) grids of `file`, placed as its density
/// ([`placed_glow`]): the temperature in kelvin, clamped to 0 … [`crate::emission::MAX_TEMPERATURE`];
/// values not finite are read as 0, with a warning into `warnings`, and so is a grid that
/// does not match its digest ([`check_seal`]).
pub fn read_glow(file: &VdbFile, warnings: &mut Vec<String>) -> Result<FileGlow, SchemaError> {
    let mut glow = FileGlow::default();
    let density_scale = file
        .grid(DENSITY_GRID)
        .and_then(|d| d.metadata.get(META_SCALE).cloned());
    let with_scale = |m: &Metadata| {
        let mut m = m.clone();
        if m.get(META_SCALE).is_none()
            && let Some(s) = &density_scale
        {
            m.insert(META_SCALE, s.clone());
        }
        m
    };
    if let Some(t) = file.grid(TEMPERATURE_GRID) {
        warnings.extend(check_seal(t));
        let mut bad = 0;
        let m = with_scale(&t.metadata);
        let mut g = placed_glow(&t.grid, &m, &t.name, &mut bad)?;
        let k = match t.metadata.get(META_TEMPERATURE_SCALE) {
            Some(MetaValue::Float(k)) if k.is_finite() && *k > 0.0 => *k,
            _ => crate::emission::TEMPERATURE_SCALE,
        };
        g.tree
            .map_values_in_place(|v| (v * k).clamp(0.0, crate::emission::MAX_TEMPERATURE));
        if bad > 0 {
            warnings.push(format!(
                "grid `{}` holds {bad} values that are not finite: read as 0",
                t.name
            ));
        }
        glow.temperature = Some(g);
        glow.intensity = match t.metadata.get(META_BLACKBODY_INTENSITY) {
            Some(MetaValue::Float(i)) if i.is_finite() && *i >= 0.0 => Some(*i),
            _ => None,
        };
    }
    let color = file
        .grids
        .iter()
        .filter_map(|g| g.vector.as_ref())
        .find(|g| g.name == COLOR_GRID);
    if let Some(c) = color {
        warnings.extend(check_seal(c));
        let m = with_scale(&c.metadata);
        let mut bad = 0;
        let channel = |k: usize, bad: &mut u64| {
            let tree = c.grid.tree.map_active(0.0, |v| v[k].max(0.0));
            let g = Grid {
                tree,
                transform: c.grid.transform,
            };
            placed_glow(&g, &m, &c.name, bad)
        };
        glow.color = Some([
            channel(0, &mut bad)?,
            channel(1, &mut bad)?,
            channel(2, &mut bad)?,
        ]);
        if bad > 0 {
            warnings.push(format!(
                "grid `{}` holds {bad} values that are not finite: read as 0",
                c.name
            ));
        }
    }
    Ok(glow)
}

/// The float grids of `file` that are not shadow tables.
fn density_grids(file: &VdbFile) -> impl Iterator<Item = &VdbGrid> {
    file.grids
        .iter()
        .filter_map(|g| g.grid.as_ref())
        .filter(|g| !g.name.starts_with(SHADOW_PREFIX))
}

/// Reads our view of `file`: the float grid `name`, or else, when `name` is
/// [`DENSITY_GRID`] and the file has no such grid, its only float grid; its shadow grids
/// checked ([`read_shadow_grids`], at most `max_points` points each). Values that are not
/// finite (NaN, ±∞) are read as 0 with one warning: a renderer cannot integrate them.
pub fn read_gas_file(file: &VdbFile, name: &str, max_points: u64) -> Result<GasFile, SchemaError> {
    let chosen = file.grid(name).or_else(|| {
        let mut candidates = density_grids(file);
        match (name == DENSITY_GRID, candidates.next(), candidates.next()) {
            (true, Some(only), None) => Some(only),
            _ => None,
        }
    });
    let Some(g) = chosen else {
        let available: Vec<&str> = file
            .grids
            .iter()
            .filter_map(|g| g.grid.as_ref())
            .map(|g| g.name.as_str())
            .collect();
        return Err(SchemaError::NoGrid {
            name: name.to_string(),
            available: if available.is_empty() {
                "none".into()
            } else {
                available.join(", ")
            },
        });
    };
    let mut grid = match g.metadata.get(META_UP).and_then(MetaValue::as_str) {
        Some("z") => g
            .grid
            .to_y_up()
            .ok_or_else(|| SchemaError::NotUniform(g.name.clone()))?,
        _ => g.grid.clone(),
    };
    let density_scale = match g.metadata.get(META_DENSITY_SCALE) {
        Some(MetaValue::Float(k)) if k.is_finite() && *k > 0.0 => *k,
        _ => 1.0,
    };
    let mut warnings: Vec<String> = check_seal(g).into_iter().collect();
    // Every stored value — the background, tiles, active and inactive voxels (a sample
    // between voxels reads inactive ones too) — finite and within the densities a model
    // may give, else a renderer's sums overflow into NaN pixels.
    let limit = crate::limits::MAX_DENSITY * density_scale;
    let background = grid.tree.background();
    let (nan, infinite, huge) = (
        std::cell::Cell::new(0u64),
        std::cell::Cell::new(0u64),
        std::cell::Cell::new(0u64),
    );
    grid.tree.map_values_in_place(|v| {
        if v.is_nan() {
            nan.set(nan.get() + 1);
            0.0
        } else if v.is_infinite() {
            infinite.set(infinite.get() + 1);
            0.0
        } else if v.abs() > limit {
            huge.set(huge.get() + 1);
            limit.copysign(v)
        } else {
            v
        }
    });
    if !background.is_finite() {
        warnings.push(format!(
            "grid `{}` has a background of {background}: read as 0",
            g.name
        ));
    }
    let (nan, infinite, huge) = (
        nan.get() - u64::from(background.is_nan()),
        infinite.get() - u64::from(background.is_infinite()),
        huge.get(),
    );
    if nan + infinite > 0 {
        warnings.push(format!(
            "grid `{}` holds {nan} NaN and {infinite} infinite values: read as 0",
            g.name
        ));
    }
    if huge > 0 {
        warnings.push(format!(
            "grid `{}` holds {huge} values beyond ±{:e}, the largest density a model may give: read as ±{:e}",
            g.name,
            crate::limits::MAX_DENSITY,
            crate::limits::MAX_DENSITY
        ));
    }
    if density_scale != 1.0 {
        grid.tree.map_values_in_place(|v| v / density_scale);
    }
    if let Some(MetaValue::Float(s)) = g.metadata.get(META_SCALE)
        && s.is_finite()
        && *s > 0.0
        && *s != 1.0
    {
        grid.transform = grid.transform.scaled(1.0 / *s as f64);
    }
    let glow = read_glow(file, &mut warnings)?;
    let shadow_grids: Vec<&VdbGrid> = file
        .grids
        .iter()
        .filter_map(|fg| fg.grid.as_ref())
        .filter(|vg| vg.name.starts_with(SHADOW_PREFIX))
        .collect();
    let (tables, mut table_errors) = read_shadow_grids(&shadow_grids, max_points);
    for fg in &file.grids {
        if fg.grid.is_none() && fg.name.starts_with(SHADOW_PREFIX) {
            table_errors.push(format!(
                "grid `{}` was not read: {}",
                fg.name,
                fg.skipped.as_deref().unwrap_or("unsupported")
            ));
        }
    }
    Ok(GasFile {
        grid_name: g.name.clone(),
        grid,
        preset_toml: g
            .metadata
            .get(META_PARAMETERS)
            .and_then(MetaValue::as_str)
            .map(str::to_string),
        density_scale,
        bake_id: bake_id_of(g).map(str::to_string),
        class: g
            .metadata
            .get(META_CLASS)
            .and_then(MetaValue::as_str)
            .map(str::to_string),
        glow,
        tables,
        table_errors,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    fn sealed(name: &str) -> VdbGrid {
        let mut grid = Grid::new(Transform::uniform(0.25));
        grid.tree.set(glam::IVec3::new(3, -2, 9), 0.5);
        let mut metadata = Metadata::default();
        metadata.insert(META_PRESET, MetaValue::String(name.into()));
        metadata.insert(META_MODEL, MetaValue::String("steam".into()));
        let mut g = VdbGrid {
            name: DENSITY_GRID.into(),
            metadata,
            grid,
            storage: Default::default(),
        };
        seal(&mut g);
        g
    }

    /// The digest leaves the preset's name out: the same gas under two names has one
    /// digest; any other key or a value changed is still a warning; a grid sealed as
    /// gasvdb sealed before (the name digested) still reads clean.
    #[test]
    fn the_digest_is_of_the_content_not_the_name() {
        let a = sealed("fog-knot");
        let b = sealed("my knot");
        assert_eq!(a.metadata.get(META_DIGEST), b.metadata.get(META_DIGEST));
        assert_eq!(check_seal(&a), None);
        let mut renamed = a.clone();
        renamed
            .metadata
            .insert(META_PRESET, MetaValue::String("renamed".into()));
        assert_eq!(check_seal(&renamed), None);
        let mut other = a.clone();
        other
            .metadata
            .insert(META_MODEL, MetaValue::String("smoke".into()));
        assert!(check_seal(&other).is_some());
        let mut value = a.clone();
        value.grid.tree.set(glam::IVec3::new(3, -2, 9), 0.25);
        assert!(check_seal(&value).is_some());
        let mut legacy = a.clone();
        let old = legacy_grid_digest(&legacy.grid, &legacy.metadata, false);
        assert_ne!(
            Some(&MetaValue::String(old.clone())),
            a.metadata.get(META_DIGEST)
        );
        legacy.metadata.insert(META_DIGEST, MetaValue::String(old));
        assert_eq!(check_seal(&legacy), None);
        legacy
            .metadata
            .insert(META_PRESET, MetaValue::String("renamed".into()));
        assert!(
            check_seal(&legacy).is_some(),
            "the legacy digest covers the name"
        );
    }
}
