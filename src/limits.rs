//! Every limit gasvdb enforces, named once (as OpenVDB's `version.h` names its format
//! constants): preset validation, command-line ranges, the up-front budgets and the
//! algorithms read them from here and nowhere else.
//!
//! The limits keep every finite input to a result or an error in bounded time and memory:
//!
//! | limit | value | why |
//! |---|---|---|
//! | [`MIN_RESOLUTION`]..[`MAX_RESOLUTION`] | 1 to 16384 | voxels along the longest axis of the bounds (`grid.resolution`, or `grid.voxel_size` through it) |
//! | [`MAX_LEAVES`] | 2²⁶ | 8³ leaves a bake may visit (2³⁵ voxels) |
//! | [`MAX_WORLD_COORDINATE`] | 10⁶ | world coordinates (bounds, lights, camera, surfaces): squared distances stay far inside `f32` |
//! | [`MAX_VOXELS_FROM_ORIGIN`] | 2²⁰ | distance of the bounds from the origin in voxels: 32-bit positions still resolve ⅛ voxel |
//! | [`MAX_NOISE_COORDINATE`] | 10⁵ | noise-space coordinates of the bounds: the lattice's fractions keep 3 digits |
//! | [`MIN_PIXEL_SIZE`] | 2⁻²⁰ | turbulence pixel size in noise space (at most 21 octaves) |
//! | [`MAX_DENSITY`] | 10⁶ | the largest density a model's parameters can give |
//! | [`MAX_EXTINCTION`] | 10⁶ | τ per world unit per unit density |
//! | [`MAX_RADIANCE`] | 10⁹ | light intensities, ambient, background and colours |
//! | [`MIN_SHADOW_RESOLUTION`]..[`MAX_SHADOW_RESOLUTION`] | 2 to 1024 | shadow-table points per axis |
//! | [`AUTO_SHADOW_RESOLUTION_MAX`] | 256 | points per axis a table sized by accuracy (`render.shadow_tolerance`, 0 < tolerance < 1) is budgeted at |
//! | [`MAX_IMAGE_SIDE`], [`MAX_PIXELS`] | 16384, 2²⁶ | image width or height, and pixels |
//! | [`MAX_SPP`] | 65536 | samples per pixel |
//! | [`MAX_BOUNCES`] | 1024 | volume bounces of a render (`render.bounces`; Mitsuba's `max_depth` is 2 more) |
//! | [`MAX_SHARDS`] | 4096 | parts of one frame's sharded bake (`bake --shard K/N`) |
//! | [`MAX_EXPOSURE_STOPS`] | 64 | PNG exposure either way (`render.exposure`): 2⁶⁴ stays far inside `f32` |
//! | [`MAX_SAMPLES_PER_RAY`] | 2²⁰ | march steps along the longest ray through the gas (`render.step`, `render.shadow_step`) |
//! | [`MAX_THREADS`] | 256 | worker threads |
//! | [`DEFAULT_MAX_MEMORY`] | 4 GiB | estimated memory of a job (grid, tables, image); `--max-memory` raises it |
//! | [`MAX_FOV_DEG`] | 180 (exclusive) | vertical field of view |
//! | [`MIN_SCALE`]..[`MAX_SCALE`] | 10⁻⁶ to 10⁶ | world units → file units of a bake (`bake --scale`) |
//! | [`MAX_DENSITY_SCALE`] | 10⁶ | the factor `K` of `K·ρ` values (`bake --density-scale`) |
//! | [`MAX_FPS`], [`MAX_FRAME`] | 1000, 99999 | frames per second, last frame of a sequence |
//! | [`MAX_MESH_TRIANGLES`], [`MAX_MESH_VERTICES`] | 2²¹, 2²¹ | a mesh's triangles and vertices (`[shape]`, vessels, mesh surfaces); [`MESH_BYTES_PER_TRIANGLE`] of memory each, counted in the job's estimate |
//! | [`MAX_MESH_FILE_BYTES`] | 2 GiB | an OBJ file's size, refused before it is read |
//! | [`MAX_PRESET_BYTES`] | 16 MiB | a preset file, refused before it is read |
//! | [`MAX_PATH_POINTS`] | 4096 | control points of a smoke's path |
//! | [`MAX_NOISE_SPEED`] | 100 | noise units a second of a solid space's flow and evolution (each frame's noise coordinates must still lie within ±10⁵) |

/// Default grid resolution: voxels along the longest axis of the object's bounds.
pub const DEFAULT_RESOLUTION: u32 = 128;
/// Smallest grid resolution.
pub const MIN_RESOLUTION: u32 = 1;
/// Largest grid resolution along one axis.
pub const MAX_RESOLUTION: u32 = 16_384;
/// The most 8³ leaves a bake may cover (2²⁶ leaves, 2³⁵ voxels).
pub const MAX_LEAVES: u64 = 1 << 26;
/// Largest magnitude of a world coordinate.
pub const MAX_WORLD_COORDINATE: f32 = 1.0e6;
/// Largest distance of the object's bounds from the origin, in voxels.
pub const MAX_VOXELS_FROM_ORIGIN: f64 = (1u64 << 20) as f64;
/// Largest magnitude of a noise-space coordinate over the object's bounds.
pub const MAX_NOISE_COORDINATE: f32 = 1.0e5;
/// Smallest turbulence pixel size in noise space.
pub const MIN_PIXEL_SIZE: f32 = 1.0 / (1u32 << 20) as f32;
/// Largest density a model's parameters may give.
pub const MAX_DENSITY: f32 = 1.0e6;
/// Largest extinction τ.
pub const MAX_EXTINCTION: f32 = 1.0e6;
/// Largest light intensity, ambient, background or colour component.
pub const MAX_RADIANCE: f32 = 1.0e9;
/// Points per axis a table sized by accuracy is budgeted at (its stored blocks are fewer).
pub const AUTO_SHADOW_RESOLUTION_MAX: u32 = 256;
/// Default tolerance of a table sized by accuracy: the relative error of the
/// density-weighted transmittance toward its light.
pub const DEFAULT_SHADOW_TOLERANCE: f32 = 0.001;
/// Most points a shadow table's lattice spans (128 MiB were all stored): a coarser cell
/// is used beyond.
pub const MAX_SHADOW_LATTICE: u64 = 1 << 25;
/// Smallest shadow-table points per axis.
pub const MIN_SHADOW_RESOLUTION: u32 = 2;
/// Largest shadow-table points per axis.
pub const MAX_SHADOW_RESOLUTION: u32 = 1024;
/// Largest image width or height.
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// Most pixels of an image.
pub const MAX_PIXELS: u64 = 1 << 26;
/// Most samples per pixel.
pub const MAX_SPP: u32 = 65_536;
/// Most volume bounces of a render (a walk's weight is spent long before: albedo ≤ 1).
pub const MAX_BOUNCES: u32 = 1024;
/// Most shards a frame's bake may be split into.
pub const MAX_SHARDS: u32 = 4096;
/// Largest PNG exposure either way, in stops.
pub const MAX_EXPOSURE_STOPS: f32 = 64.0;
/// Most march steps along one ray through the gas's box.
pub const MAX_SAMPLES_PER_RAY: f64 = (1u64 << 20) as f64;
/// Most worker threads.
pub const MAX_THREADS: usize = 256;

/// Checks a thread count against 1 to [`MAX_THREADS`] (every front end's rule).
pub fn check_threads(n: u64) -> Result<usize, String> {
    usize::try_from(n)
        .ok()
        .filter(|v| (1..=MAX_THREADS).contains(v))
        .ok_or_else(|| format!("expected 1 to {MAX_THREADS} threads, found {n}"))
}
/// Default limit of a job's estimated memory, in bytes.
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;
/// Most frames per second.
pub const MAX_FPS: f32 = 1000.0;
/// The last frame number a sequence may have.
pub const MAX_FRAME: u32 = 99_999;
/// Largest speed of a solid space (and of its turbulence's evolution), noise units a second.
pub const MAX_NOISE_SPEED: f32 = 100.0;
/// Smallest world-to-file scale of a bake (`bake --scale`): a world unit of a micrometre.
pub const MIN_SCALE: f32 = 1.0e-6;
/// Largest world-to-file scale of a bake.
pub const MAX_SCALE: f32 = 1.0e6;
/// Largest factor `K` of a bake's `K·ρ` values (`bake --density-scale`): with the largest
/// density a model may give it stays far inside `f32`.
pub const MAX_DENSITY_SCALE: f32 = 1.0e6;
/// Most triangles of a mesh: 2²¹. Reading, checking and indexing a mesh costs about 3 s
/// and 340 bytes per million triangles here (2 cores), so this bounds a mesh's load to
/// about 6 s and 0.7 GB; a finer mesh gains nothing in a grid an envelope is baked into
/// (a 2048³ grid's surface has fewer voxels) and is refused before it is parsed.
pub const MAX_MESH_TRIANGLES: u64 = 1 << 21;
/// Most vertices of a mesh.
pub const MAX_MESH_VERTICES: u64 = 1 << 21;
/// Largest OBJ file read.
pub const MAX_MESH_FILE_BYTES: u64 = 2 << 30;
/// Memory a mesh takes per triangle with its acceleration structures (vertices and indices,
/// parry3d's hierarchy, the winding-number hierarchy, the file's text while it is parsed),
/// an upper estimate: 337 MB were measured for a million triangles.
pub const MESH_BYTES_PER_TRIANGLE: u64 = 352;
/// Largest preset file read (TOML text; the largest embedded preset is a few KiB).
pub const MAX_PRESET_BYTES: u64 = 16 << 20;
/// Most control points of a smoke's path.
pub const MAX_PATH_POINTS: usize = 4096;
/// The field of view must stay below this many degrees.
pub const MAX_FOV_DEG: f32 = 180.0;

/// `1234567` bytes → `1.2 MiB`.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Parses a memory size: bytes, or a number with `K`, `M`, `G`, `T` (powers of 1024,
/// optionally followed by `iB` or `B`), e.g. `4GiB`, `512M`, `1.5G`.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let scale: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kb" | "kib" => 1 << 10,
        "m" | "mb" | "mib" => 1 << 20,
        "g" | "gb" | "gib" => 1 << 30,
        "t" | "tb" | "tib" => 1 << 40,
        _ => return Err(format!("expected a size such as 4GiB or 512M, found `{s}`")),
    };
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v * (scale as f64) < u64::MAX as f64 => {
            Ok((v * scale as f64) as u64)
        }
        _ => Err(format!(
            "expected a size > 0 such as 4GiB or 512M, found `{s}`"
        )),
    }
}

/// Most nodes per axis of the velocity lattice a flowing gas is backtraced through
/// (`src/flow/flowing.rs`): 128³ nodes, 25 MB a field (velocity, potential and two
/// phases' maps: about 100 MB at most).
pub const MAX_FLOW_LATTICE: u32 = 128;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_print() {
        assert_eq!(parse_bytes("4GiB"), Ok(4 << 30));
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("1.5g"), Ok(3 << 29));
        assert_eq!(parse_bytes("1000"), Ok(1000));
        assert!(parse_bytes("-1G").is_err());
        assert!(parse_bytes("4 apples").is_err());
        assert!(parse_bytes("0").is_err());
        assert_eq!(human_bytes(4 << 30), "4.0 GiB");
        assert_eq!(human_bytes(12), "12 B");
    }
}
