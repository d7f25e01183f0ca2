//! Ebert's noise and turbulence ("My Noise and Turbulence Functions").
//!
//! The noise is a 64×64×64 lattice of `drand48()` values, trilinearly interpolated and
//! replicated through all of space (WRITE_NOISE.C and `calc_noise`). Turbulence is Perlin's
//! sum of noise octaves from scale 1 down to the pixel size (the listing `turbulence`).
//! Both come in the chapter's plain form and in the fast form the text suggests
//! (bit-shift lattice indexing, reciprocal multiplication, precomputed scale tables); the
//! two return the same values.

use std::sync::{Arc, OnceLock};

use glam::Vec3;

use crate::drand48::Drand48;

/// Lattice points along each axis (the listing's `SIZE`).
pub const LATTICE_SIZE: usize = 64;
/// `log2(LATTICE_SIZE)`: the shift of the fast lattice indexing.
const LATTICE_SHIFT: u32 = 6;
/// Mask that wraps a lattice coordinate into `0..LATTICE_SIZE`.
const LATTICE_MASK: i32 = LATTICE_SIZE as i32 - 1;
const LATTICE_LEN: usize = LATTICE_SIZE * LATTICE_SIZE * LATTICE_SIZE;

/// The noise lattice: `LATTICE_SIZE³` random values in `[0, 1)`.
///
/// Values are stored with `x` slowest and `z` fastest, in the order WRITE_NOISE.C's loops
/// fill them (`i` outer, `k` inner), so `value(x, y, z)` is the book's `noise[x][y][z]`.
/// The listing's 65th row/column/plane (a copy of the first) is not stored: indices wrap.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseLattice {
    values: Box<[f32]>,
    /// The same values as rows along y, `[x][z][y]`, each row extended by its first
    /// [`ROW_OVERHANG`] values again so that any run of lattice points a block spans along
    /// y is contiguous: the block kernels read rows, never gather a point at a time.
    rows: Box<[f32]>,
    min: f32,
    max: f32,
}

/// Values a row of [`NoiseLattice::rows`] repeats past the lattice's end.
const ROW_OVERHANG: usize = BLOCK_CELLS;
/// Length of a row of [`NoiseLattice::rows`].
const ROW_LEN: usize = LATTICE_SIZE + ROW_OVERHANG;

/// Lattice cells per axis above which [`NoiseLattice::range_over`] gives the global range.
const RANGE_SCAN_LIMIT: i64 = 16;

impl NoiseLattice {
    /// The book's lattice: filled by `drand48()` from the unseeded state.
    pub fn ebert() -> Arc<NoiseLattice> {
        static EBERT: OnceLock<Arc<NoiseLattice>> = OnceLock::new();
        EBERT
            .get_or_init(|| Arc::new(Self::from_generator(&mut Drand48::default())))
            .clone()
    }

    /// A lattice filled after `srand48(seed)`: the same construction with another seed.
    pub fn seeded(seed: i64) -> Self {
        Self::from_generator(&mut Drand48::seeded(seed))
    }

    /// A lattice filled by `rng` in WRITE_NOISE.C's loop order, each value `(float)drand48()`.
    pub fn from_generator(rng: &mut Drand48) -> Self {
        let values: Vec<f32> = (0..LATTICE_LEN).map(|_| rng.next_f64() as f32).collect();
        let max = values.iter().copied().fold(0.0, f32::max);
        let min = values.iter().copied().fold(1.0, f32::min);
        let n = LATTICE_SIZE;
        let mut rows = vec![0.0f32; n * n * ROW_LEN];
        for x in 0..n {
            for z in 0..n {
                for (y, r) in rows[(x * n + z) * ROW_LEN..][..ROW_LEN]
                    .iter_mut()
                    .enumerate()
                {
                    *r = values[(x * n + y % n) * n + z];
                }
            }
        }
        Self {
            values: values.into_boxed_slice(),
            rows: rows.into_boxed_slice(),
            min,
            max,
        }
    }

    /// The lattice value at integer coordinates, wrapped modulo `LATTICE_SIZE` on each axis
    /// (so negative coordinates are fine).
    pub fn value(&self, x: i64, y: i64, z: i64) -> f32 {
        let n = LATTICE_SIZE as i64;
        let (x, y, z) = (x.rem_euclid(n), y.rem_euclid(n), z.rem_euclid(n));
        self.values[((x * n + y) * n + z) as usize]
    }

    /// The largest lattice value; noise never exceeds it.
    pub fn max_value(&self) -> f32 {
        self.max
    }

    /// The smallest and largest noise over the box `lo..=hi`: trilinear interpolation is a
    /// convex combination of a cell's corners, so the extremes of the lattice points around
    /// the box bound it. Boxes wider than 16 cells get the whole lattice's range.
    ///
    /// A box within two cells along every axis gets its exact range instead (widened by
    /// [`RANGE_MARGIN`] for rounding): inside one cell the noise is multilinear, so over a
    /// box it is extreme at the box's corners, and the box splits at the cell boundaries
    /// into at most eight such boxes, whose corners are the 3 × 3 × 3 points of `lo`, the
    /// boundary and `hi` along each axis. Much narrower than the lattice points' range for
    /// boxes smaller than a cell (a bake's 4³ blocks at the low octaves).
    pub fn range_over(&self, lo: Vec3, hi: Vec3) -> (f32, f32) {
        let (l, h) = (lo.floor().as_i64vec3(), hi.floor().as_i64vec3() + 1);
        if !(lo.is_finite() && hi.is_finite()) || (h - l).max_element() > RANGE_SCAN_LIMIT {
            return (self.min, self.max);
        }
        if (h - l).max_element() <= 2 {
            let stops = |a: f32, b: f32| {
                let m = a.floor() + 1.0;
                if m < b { [a, m, b] } else { [a, b, b] }
            };
            let (xs, ys, zs) = (stops(lo.x, hi.x), stops(lo.y, hi.y), stops(lo.z, hi.z));
            let (mut a, mut b) = (f32::INFINITY, f32::NEG_INFINITY);
            for x in xs {
                for y in ys {
                    for z in zs {
                        let v = self.fast_noise(Vec3::new(x, y, z));
                        a = a.min(v);
                        b = b.max(v);
                    }
                }
            }
            return (a - RANGE_MARGIN, b + RANGE_MARGIN);
        }
        let (mut a, mut b) = (f32::INFINITY, f32::NEG_INFINITY);
        for x in l.x..=h.x {
            for y in l.y..=h.y {
                for z in l.z..=h.z {
                    let v = self.value(x, y, z);
                    a = a.min(v);
                    b = b.max(v);
                }
            }
        }
        (a, b)
    }

    /// Trilinearly interpolated noise at `p` (the listing `calc_noise`).
    ///
    /// Follows the listing's order of interpolation (down `y` on four edges, across `x`
    /// on two faces, then through `z`). Departure from the listing: it wraps the lattice
    /// with `(int)p & SIZE`, i.e. `& 64`, which maps every coordinate to 0 or 64 instead of
    /// `0..63`, and truncation toward zero breaks negative coordinates. Here the cell is
    /// `floor(p)` wrapped modulo 64, so the lattice really repeats through all of space.
    pub fn noise(&self, p: Vec3) -> f32 {
        let (fx, fy, fz) = (p.x.floor(), p.y.floor(), p.z.floor());
        let (x, y, z) = (fx as i64, fy as i64, fz as i64);
        let n = |dx: i64, dy: i64, dz: i64| self.value(x + dx, y + dy, z + dz);

        let t1 = p.y - fy;
        let p_l = n(0, 0, 1) + t1 * (n(0, 1, 1) - n(0, 0, 1));
        let p_r = n(1, 0, 1) + t1 * (n(1, 1, 1) - n(1, 0, 1));
        let p_l2 = n(0, 0, 0) + t1 * (n(0, 1, 0) - n(0, 0, 0));
        let p_r2 = n(1, 0, 0) + t1 * (n(1, 1, 0) - n(1, 0, 0));
        let t1 = p.x - fx;
        let p_face1 = p_l + t1 * (p_r - p_l);
        let p_face2 = p_l2 + t1 * (p_r2 - p_l2);
        let t1 = p.z - fz;
        p_face2 + t1 * (p_face1 - p_face2)
    }

    /// The lattice interpolated with C² weights (`6t⁵ − 15t⁴ + 10t³`, Perlin's 2002 fade)
    /// instead of linear ones: the same values at lattice points, between them a field
    /// whose derivatives are continuous. Departure from the chapter, for what takes
    /// derivatives of noise (the curl of a flow, `src/flow/`): trilinear noise's gradient
    /// jumps at every lattice face, so a velocity made from it would shear there.
    pub fn smooth_noise(&self, p: Vec3) -> f32 {
        let (cell, w) = smooth_cell(p);
        self.smooth_at(cell, w)
    }

    /// [`smooth_noise`](Self::smooth_noise) of three lattices at once: component `c` reads
    /// the lattice shifted by the whole cells `offsets[c]` (values as uncorrelated as the
    /// lattice's own), all three through `p`'s cell and weights, found once. Component `c`
    /// is `smooth_noise(p + offsets[c])` but for the rounding of that sum.
    #[inline]
    pub fn smooth_noise3(&self, p: Vec3, offsets: [[i32; 3]; 3]) -> Vec3 {
        let ([x, y, z], w) = smooth_cell(p);
        let at = |[ox, oy, oz]: [i32; 3]| {
            let cell = [x.wrapping_add(ox), y.wrapping_add(oy), z.wrapping_add(oz)];
            self.smooth_at(cell, w)
        };
        Vec3::new(at(offsets[0]), at(offsets[1]), at(offsets[2]))
    }

    /// The lattice about `cell` (wrapped by masks, as [`fast_noise`](Self::fast_noise))
    /// blended with the C² weights `w`.
    #[inline]
    fn smooth_at(&self, [x, y, z]: [i32; 3], w: Vec3) -> f32 {
        let v = &self.values[..LATTICE_LEN];
        let xs =
            [x, x.wrapping_add(1)].map(|x| ((x & LATTICE_MASK) as usize) << (2 * LATTICE_SHIFT));
        let ys = [y, y.wrapping_add(1)].map(|y| ((y & LATTICE_MASK) as usize) << LATTICE_SHIFT);
        let zs = [z, z.wrapping_add(1)].map(|z| (z & LATTICE_MASK) as usize);
        let n = |dx: usize, dy: usize, dz: usize| v[xs[dx] | ys[dy] | zs[dz]];
        let lerp = |a: f32, b: f32, t: f32| a + t * (b - a);
        let edge = |dx: usize, dz: usize| lerp(n(dx, 0, dz), n(dx, 1, dz), w.y);
        let face = |dz: usize| lerp(edge(0, dz), edge(1, dz), w.x);
        lerp(face(0), face(1), w.z)
    }

    /// The same value as [`noise`](Self::noise), computed the way the chapter suggests
    /// optimising it: lattice cells found by masking the integer coordinate with
    /// `LATTICE_SIZE - 1` (two's complement makes this a floor-modulo for negatives too) and
    /// flat indices built with shifts.
    #[inline]
    pub fn fast_noise(&self, p: Vec3) -> f32 {
        let (fx, fy, fz) = (floor(p.x), floor(p.y), floor(p.z));
        let (ix, iy, iz) = (fx as i32, fy as i32, fz as i32);
        let x0 = ((ix & LATTICE_MASK) as usize) << (2 * LATTICE_SHIFT);
        let x1 = ((ix.wrapping_add(1) & LATTICE_MASK) as usize) << (2 * LATTICE_SHIFT);
        let y0 = ((iy & LATTICE_MASK) as usize) << LATTICE_SHIFT;
        let y1 = ((iy.wrapping_add(1) & LATTICE_MASK) as usize) << LATTICE_SHIFT;
        let z0 = (iz & LATTICE_MASK) as usize;
        let z1 = (iz.wrapping_add(1) & LATTICE_MASK) as usize;
        let v = &self.values[..LATTICE_LEN];
        let n = |x: usize, y: usize, z: usize| v[x | y | z];

        let t1 = p.y - fy;
        let p_l = n(x0, y0, z1) + t1 * (n(x0, y1, z1) - n(x0, y0, z1));
        let p_r = n(x1, y0, z1) + t1 * (n(x1, y1, z1) - n(x1, y0, z1));
        let p_l2 = n(x0, y0, z0) + t1 * (n(x0, y1, z0) - n(x0, y0, z0));
        let p_r2 = n(x1, y0, z0) + t1 * (n(x1, y1, z0) - n(x1, y0, z0));
        let t1 = p.x - fx;
        let p_face1 = p_l + t1 * (p_r - p_l);
        let p_face2 = p_l2 + t1 * (p_r2 - p_l2);
        let t1 = p.z - fz;
        p_face2 + t1 * (p_face1 - p_face2)
    }
}

/// The instruction set the block kernels ([`NoiseLattice::noise_block`],
/// [`Turbulence::fast_block`]) run on: one kernel, compiled for each, chosen at run time.
/// Every path performs the same operations in the same order (no fused multiply-add on any
/// of them), so all give the same values, bit for bit: a bake is the same file on any CPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// The target's baseline (SSE2 on x86-64).
    Scalar,
    /// AVX2.
    Avx2,
    /// AVX-512 (F, BW, VL).
    Avx512,
}

impl Simd {
    /// Every path, widest last.
    pub const ALL: [Simd; 3] = [Simd::Scalar, Simd::Avx2, Simd::Avx512];

    /// The name `GASVDB_SIMD` takes: `scalar`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Scalar => "scalar",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the path.
    pub fn available(self) -> bool {
        match self {
            Simd::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    && std::arch::is_x86_feature_detected!("avx2")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest path this CPU runs.
    pub fn detected() -> Simd {
        Self::ALL
            .into_iter()
            .rev()
            .find(|s| s.available())
            .unwrap_or(Simd::Scalar)
    }

    /// The path of a name, as `GASVDB_SIMD` gives it.
    pub fn from_name(name: &str) -> Option<Simd> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// 0: not chosen yet; else 1 + the index in [`Simd::ALL`].
static SIMD: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// The path the kernels run on: the one [`force_simd`] chose, else `GASVDB_SIMD` (`scalar`,
/// `avx2`, `avx512`) when this CPU runs it, else the widest this CPU runs.
pub fn simd() -> Simd {
    use std::sync::atomic::Ordering;
    match SIMD.load(Ordering::Relaxed) {
        0 => {
            let chosen = std::env::var("GASVDB_SIMD")
                .ok()
                .and_then(|n| Simd::from_name(&n))
                .filter(|s| s.available())
                .unwrap_or_else(Simd::detected);
            let index = Simd::ALL.iter().position(|s| *s == chosen).unwrap_or(0);
            SIMD.store(index as u8 + 1, Ordering::Relaxed);
            chosen
        }
        i => Simd::ALL[(i as usize - 1).min(Simd::ALL.len() - 1)],
    }
}

/// Why `GASVDB_SIMD` is not followed, when it is set to a name that is no path or to a
/// path this CPU cannot run (the kernels then run on the widest path it runs).
pub fn simd_env_problem() -> Option<String> {
    let name = std::env::var("GASVDB_SIMD").ok()?;
    let fallback = Simd::detected().name();
    match Simd::from_name(&name) {
        None => Some(format!(
            "GASVDB_SIMD={name} is none of scalar, avx2, avx512: running on {fallback}"
        )),
        Some(s) if !s.available() => Some(format!(
            "GASVDB_SIMD={name}: this CPU cannot run it, running on {fallback}"
        )),
        Some(_) => None,
    }
}

/// Runs the kernels on `path` from now on (tests force each path to compare them); an
/// error when this CPU cannot run it.
pub fn force_simd(path: Simd) -> Result<(), String> {
    if !path.available() {
        return Err(format!("this CPU cannot run the {} path", path.name()));
    }
    let index = Simd::ALL.iter().position(|s| *s == path).unwrap_or(0);
    SIMD.store(index as u8 + 1, std::sync::atomic::Ordering::Relaxed);
    Ok(())
}

/// Defines `$name` on `$owner`: the `$generic` kernel (an `#[inline(always)]` method) run
/// through the path [`simd`] chose — the same code compiled three times, with the AVX2 and
/// the AVX-512 target features and without — and `$on`, the same on a path of the caller's
/// (tests compare the paths with it).
macro_rules! simd_kernel {
    ($owner:ty, $(#[$doc:meta])* fn $name:ident, $on:ident => $generic:ident ($($arg:ident : $ty:ty),*) $(-> $ret:ty)?) => {
        $(#[$doc])*
        #[inline]
        pub fn $name(&self, $($arg: $ty),*) $(-> $ret)? {
            self.$on(simd(), $($arg),*)
        }

        #[doc = concat!("[`", stringify!($name), "`](Self::", stringify!($name), ") on the path `path`, or on the scalar path when this CPU cannot run `path`.")]
        pub fn $on(&self, path: Simd, $($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2(this: &$owner, $($arg: $ty),*) $(-> $ret)? {
                    this.$generic($($arg),*)
                }
                #[target_feature(enable = "avx2,avx512f,avx512bw,avx512vl")]
                unsafe fn avx512(this: &$owner, $($arg: $ty),*) $(-> $ret)? {
                    this.$generic($($arg),*)
                }
                if path.available() {
                    match path {
                        // SAFETY: this CPU runs the path (`Simd::available`, from the CPU's
                        // own feature flags), so every instruction the target features
                        // allow exists.
                        Simd::Avx512 => return unsafe { avx512(self, $($arg),*) },
                        Simd::Avx2 => return unsafe { avx2(self, $($arg),*) },
                        Simd::Scalar => {}
                    }
                }
            }
            let _ = path;
            self.$generic($($arg),*)
        }
    };
}

/// Most voxels along an axis of a block evaluated at once ([`Turbulence::fast_block`]).
pub const BLOCK_MAX: usize = 8;
/// Most lattice points along an axis a block's octave may span; an octave finer than that
/// (a pixel size below the voxel's) is evaluated voxel by voxel.
const BLOCK_CELLS: usize = 2 * BLOCK_MAX + 2;

/// Room for a block's sum and one octave's two partial interpolations: reused across
/// octaves and blocks (on the stack of whoever evaluates them, never allocated per voxel).
pub struct NoiseScratch {
    /// The block's values transposed, `[x][z][y]`.
    acc: [f32; BLOCK_MAX * BLOCK_MAX * BLOCK_MAX],
    passes: Passes,
}

/// One octave's two partial interpolations over a block.
struct Passes {
    along_y: [f32; BLOCK_CELLS * BLOCK_MAX * BLOCK_CELLS],
    along_x: [f32; BLOCK_MAX * BLOCK_MAX * BLOCK_CELLS],
}

impl Default for NoiseScratch {
    fn default() -> Self {
        Self {
            acc: [0.0; BLOCK_MAX * BLOCK_MAX * BLOCK_MAX],
            passes: Passes {
                along_y: [0.0; BLOCK_CELLS * BLOCK_MAX * BLOCK_CELLS],
                along_x: [0.0; BLOCK_MAX * BLOCK_MAX * BLOCK_CELLS],
            },
        }
    }
}

thread_local! {
    /// Each thread's scratch for [`Turbulence::block`] and [`NoiseLattice::block`].
    static SCRATCH: std::cell::RefCell<Box<NoiseScratch>> = std::cell::RefCell::new(Box::default());
}

/// Runs `f` with this thread's scratch (a fresh one if it is in use already, which only a
/// nested call would do).
fn with_scratch<R>(f: impl FnOnce(&mut NoiseScratch) -> R) -> R {
    SCRATCH.with(|s| match s.try_borrow_mut() {
        Ok(mut scratch) => f(&mut scratch),
        Err(_) => f(&mut Box::<NoiseScratch>::default()),
    })
}

impl NoiseScratch {
    /// The accumulator and the passes' arrays, borrowed apart.
    #[inline(always)]
    fn split(&mut self) -> (&mut [f32], &mut Passes) {
        (&mut self.acc, &mut self.passes)
    }
}

/// `out[x][y][z] = acc[x][z][y]` for a block of `dims` (`N` its side when a cube known at
/// compile time, else 0).
#[inline(always)]
fn untranspose<const N: usize>(dims: [usize; 3], acc: &[f32], out: &mut [f32]) {
    let [nx, ny, nz] = if N > 0 { [N; 3] } else { dims };
    let (acc, out) = (&acc[..nx * ny * nz], &mut out[..nx * ny * nz]);
    for vx in 0..nx {
        let a = &acc[vx * nz * ny..][..nz * ny];
        let o = &mut out[vx * ny * nz..][..ny * nz];
        for vy in 0..ny {
            for vz in 0..nz {
                o[vy * nz + vz] = a[vz * ny + vy];
            }
        }
    }
}

/// [`untranspose`] for the block's shape.
#[inline(always)]
fn untranspose_shaped(dims: [usize; 3], acc: &[f32], out: &mut [f32]) {
    match dims {
        [8, 8, 8] => untranspose::<8>(dims, acc, out),
        [4, 4, 4] => untranspose::<4>(dims, acc, out),
        _ => untranspose::<0>(dims, acc, out),
    }
}

/// One axis of a block for one octave: each voxel's lattice cell, relative to the first
/// cell the block touches, and its fraction; the lattice points it spans.
struct AxisCells {
    first: i32,
    count: usize,
    cell: [usize; BLOCK_MAX],
    frac: [f32; BLOCK_MAX],
}

impl AxisCells {
    /// The cells of the coordinates `p` (at most [`BLOCK_MAX`]), or `None` when they span
    /// more lattice points than a block holds.
    #[inline]
    fn of(p: &[f32]) -> Option<AxisCells> {
        let mut cells = [0i32; BLOCK_MAX];
        let mut frac = [0.0f32; BLOCK_MAX];
        let (mut lo, mut hi) = (i32::MAX, i32::MIN);
        for (i, &x) in p.iter().enumerate() {
            let f = floor(x);
            cells[i] = f as i32;
            frac[i] = x - f;
            lo = lo.min(cells[i]);
            hi = hi.max(cells[i]);
        }
        let count = (hi as i64 - lo as i64 + 2) as usize;
        if p.is_empty() || count > BLOCK_CELLS {
            return None;
        }
        let mut cell = [0usize; BLOCK_MAX];
        for i in 0..p.len() {
            cell[i] = (cells[i] - lo) as usize;
        }
        Some(AxisCells {
            first: lo,
            count,
            cell,
            frac,
        })
    }
}

impl NoiseLattice {
    simd_kernel!(NoiseLattice,
        /// The noise at every voxel of a block whose noise-space coordinates along x, y and z
        /// are `xs`, `ys`, `zs` (each at most [`BLOCK_MAX`]; the noise space is axis aligned, so
        /// a voxel's coordinate along an axis depends on its index along that axis alone), into
        /// `out` (x slowest, z fastest) — [`fast_noise`](Self::fast_noise) value for value, as
        /// a tensor product: the lattice rows under the block are read once, then interpolated
        /// along y, along x and along z in three passes (the listing's order, so every value
        /// is the one the per-point form computes, bit for bit), with no gather per voxel. A
        /// block spanning more lattice points than [`BLOCK_CELLS`] is evaluated voxel by voxel.
        fn noise_block, noise_block_on => noise_block_generic(xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32], scratch: &mut NoiseScratch)
    );

    /// [`noise_block`](Self::noise_block)'s one kernel, compiled for each instruction set:
    /// one octave of frequency and weight 1 (`p · 1 + 0` is `p`, and `0 + v · 1` is `v`).
    #[inline(always)]
    fn noise_block_generic(
        &self,
        xs: &[f32],
        ys: &[f32],
        zs: &[f32],
        out: &mut [f32],
        scratch: &mut NoiseScratch,
    ) {
        octaves_block(
            self,
            &[(1.0, 1.0)],
            &[Vec3::ZERO],
            [xs, ys, zs],
            out,
            scratch,
        );
    }

    /// One octave's noise times `weight`, added into `acc`, which holds the block
    /// transposed, `[x][z][y]` (y fastest): each pass then runs along an axis it does not
    /// interpolate, over contiguous rows the compiler turns into vector lanes.
    ///
    /// Along y each lattice row under the block (read whole from [`rows`](Self::rows))
    /// gives the voxels' rows (`[lattice x][lattice z][voxel y]`, the one pass that picks
    /// points by the voxel's cell); along x and along z whole rows of voxels in y are
    /// interpolated at once. Each value is still the listing's y, then x, then z
    /// interpolation of the same operands. `N` is the block's side when it is a cube known
    /// at compile time (its rows are then whole vectors), 0 for any other shape.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn octave_into<const N: usize>(
        &self,
        ax: &AxisCells,
        ay: &AxisCells,
        az: &AxisCells,
        dims: [usize; 3],
        weight: f32,
        acc: &mut [f32],
        scratch: &mut Passes,
    ) {
        let [nx, ny, nz] = if N > 0 { [N; 3] } else { dims };
        let (cx, cz) = (ax.count, az.count);
        let y0 = (ay.first & LATTICE_MASK) as usize;
        let rows = &self.rows[..LATTICE_SIZE * LATTICE_SIZE * ROW_LEN];
        // Along y: [lattice x][lattice z][voxel y].
        let along_y = &mut scratch.along_y[..cx * cz * ny];
        for lx in 0..cx {
            let x = (ax.first.wrapping_add(lx as i32) & LATTICE_MASK) as usize;
            for lz in 0..cz {
                let z = (az.first.wrapping_add(lz as i32) & LATTICE_MASK) as usize;
                let row = &rows[(x * LATTICE_SIZE + z) * ROW_LEN + y0..][..ROW_OVERHANG];
                let o = &mut along_y[(lx * cz + lz) * ny..][..ny];
                for (vy, o) in o.iter_mut().enumerate() {
                    let (ly, t) = (ay.cell[vy], ay.frac[vy]);
                    let (a, b) = (row[ly], row[ly + 1]);
                    *o = a + t * (b - a);
                }
            }
        }
        // Along x: [voxel x][lattice z][voxel y].
        let along_x = &mut scratch.along_x[..nx * cz * ny];
        for vx in 0..nx {
            let (lx, t) = (ax.cell[vx], ax.frac[vx]);
            for lz in 0..cz {
                let a = &along_y[(lx * cz + lz) * ny..][..ny];
                let b = &along_y[((lx + 1) * cz + lz) * ny..][..ny];
                let o = &mut along_x[(vx * cz + lz) * ny..][..ny];
                for vy in 0..ny {
                    o[vy] = a[vy] + t * (b[vy] - a[vy]);
                }
            }
        }
        // Along z, into the voxels: [voxel x][voxel z][voxel y].
        for vx in 0..nx {
            let rows = &along_x[vx * cz * ny..][..cz * ny];
            for vz in 0..nz {
                let (lz, t) = (az.cell[vz], az.frac[vz]);
                let a = &rows[lz * ny..][..ny];
                let b = &rows[(lz + 1) * ny..][..ny];
                let o = &mut acc[(vx * nz + vz) * ny..][..ny];
                for vy in 0..ny {
                    o[vy] += (a[vy] + t * (b[vy] - a[vy])) * weight;
                }
            }
        }
    }

    /// [`octave_into`](Self::octave_into) for the block's shape: the whole-leaf and
    /// sub-block cubes with their sides known at compile time.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn octave_shaped(
        &self,
        ax: &AxisCells,
        ay: &AxisCells,
        az: &AxisCells,
        dims: [usize; 3],
        weight: f32,
        acc: &mut [f32],
        scratch: &mut Passes,
    ) {
        match dims {
            [8, 8, 8] => self.octave_into::<8>(ax, ay, az, dims, weight, acc, scratch),
            [4, 4, 4] => self.octave_into::<4>(ax, ay, az, dims, weight, acc, scratch),
            _ => self.octave_into::<0>(ax, ay, az, dims, weight, acc, scratch),
        }
    }
}

impl NoiseLattice {
    /// [`noise_block`](Self::noise_block) with this thread's scratch.
    pub fn block(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        with_scratch(|s| self.noise_block(xs, ys, zs, out, s))
    }
}

/// `Σ noise(p · frequency + offset) · weight` over `octaves` (`(frequency, weight)`) at
/// every voxel of the block of coordinates `axes`, into `out` (x slowest, z fastest): each
/// octave a tensor product ([`NoiseLattice::octave_into`]), or voxel by voxel where it is
/// finer than a block holds; the octaves summed in order, as the per-point loop does.
#[inline(always)]
fn octaves_block(
    lattice: &NoiseLattice,
    octaves: &[(f32, f32)],
    offsets: &[Vec3],
    axes: [&[f32]; 3],
    out: &mut [f32],
    scratch: &mut NoiseScratch,
) {
    let dims = [axes[0].len(), axes[1].len(), axes[2].len()];
    let n = dims[0] * dims[1] * dims[2];
    let (acc, work) = scratch.split();
    acc[..n].fill(0.0);
    for (&(frequency, weight), &offset) in octaves.iter().zip(offsets) {
        let mut coords = [[0.0f32; BLOCK_MAX]; 3];
        for a in 0..3 {
            for (c, &p) in coords[a].iter_mut().zip(axes[a]) {
                *c = p * frequency + offset[a];
            }
        }
        let (px, py, pz) = (
            &coords[0][..dims[0]],
            &coords[1][..dims[1]],
            &coords[2][..dims[2]],
        );
        match (AxisCells::of(px), AxisCells::of(py), AxisCells::of(pz)) {
            (Some(ax), Some(ay), Some(az)) => {
                lattice.octave_shaped(&ax, &ay, &az, dims, weight, acc, work)
            }
            _ => {
                // Finer than the block holds: voxel by voxel, into the same layout.
                for (vx, &x) in px.iter().enumerate() {
                    for (vy, &y) in py.iter().enumerate() {
                        for (vz, &z) in pz.iter().enumerate() {
                            acc[(vx * dims[2] + vz) * dims[1] + vy] +=
                                lattice.fast_noise(Vec3::new(x, y, z)) * weight;
                        }
                    }
                }
            }
        }
    }
    untranspose_shaped(dims, acc, &mut out[..n]);
}

/// The lattice cell of `p` and its C² weights (`6t⁵ − 15t⁴ + 10t³` of its fraction).
#[inline]
fn smooth_cell(p: Vec3) -> ([i32; 3], Vec3) {
    let f = Vec3::new(floor(p.x), floor(p.y), floor(p.z));
    let t = p - f;
    let w = t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    ([f.x as i32, f.y as i32, f.z as i32], w)
}

/// `x.floor()` without libm's `floorf` (a call, not inlined, without SSE4.1: 8 % of a
/// bake): truncate and step down where that rounded up. Beyond 2²³ every `f32` is a whole
/// number already; NaN stays NaN. Equal to `floor` for every input (a −0 becomes +0, which
/// the interpolation's `t · (b − a)` terms cannot tell apart).
#[inline]
fn floor(x: f32) -> f32 {
    if x.abs() < 8_388_608.0 {
        let t = x as i32 as f32;
        if t > x { t - 1.0 } else { t }
    } else {
        x
    }
}

/// Slack added to an exact noise range for the rounding of the evaluations it came from.
pub const RANGE_MARGIN: f32 = 1.0e-5;

/// Perlin turbulence, plain form: `Σ noise(p / scale) · scale` for `scale = 1, ½, ¼, …`
/// while `scale > pixel_size`.
///
/// Departure from the listing `turbulence`: it overwrites `pnt` with `pnt / scale` inside
/// the loop, so the divisions compound and the frequencies run 1, 2, 8, 64, … instead of
/// 1, 2, 4, 8. The text calls it "the standard Perlin turbulence function", which divides
/// the original point; that is what this does.
pub fn turbulence(lattice: &NoiseLattice, p: Vec3, pixel_size: f32) -> f32 {
    let mut t = 0.0;
    let mut scale = 1.0f32;
    while scale > pixel_size {
        t += lattice.noise(p / scale) * scale;
        scale /= 2.0;
    }
    t
}

/// Turbulence with its octave table precomputed for one pixel size (the chapter's
/// `fast_turbulence`): each octave multiplies by a stored reciprocal instead of dividing.
///
/// The scales are powers of two, so `p * (1 / scale)` equals `p / scale` exactly and
/// [`fast`](Self::fast) returns the same values as [`turbulence`].
#[derive(Clone, Debug)]
pub struct Turbulence {
    lattice: Arc<NoiseLattice>,
    pixel_size: f32,
    /// `(1 / scale, scale)` for each octave, coarsest first.
    octaves: Vec<(f32, f32)>,
    /// Per octave, an offset added to the octave's lattice point (time's drift of each
    /// octave; zero for a still).
    offsets: Vec<Vec3>,
}

impl Turbulence {
    /// The octave table for `pixel_size` (noise-space units), over `lattice`.
    ///
    /// The octaves are those of the plain loop: for a pixel size of 0.01 they are the seven
    /// scales 1 … 1/64. A pixel size ≥ 1 gives no octave (turbulence 0); a pixel size of 0
    /// runs down to the smallest positive `f32`, like the plain loop.
    pub fn new(lattice: Arc<NoiseLattice>, pixel_size: f32) -> Self {
        let mut octaves = Vec::new();
        let mut scale = 1.0f32;
        while scale > pixel_size {
            octaves.push((1.0 / scale, scale));
            scale /= 2.0;
        }
        let offsets = vec![Vec3::ZERO; octaves.len()];
        Self {
            lattice,
            pixel_size,
            octaves,
            offsets,
        }
    }

    /// The same turbulence with octave `k` evaluated at `p · 2^k + offset(k, 2^k)`: each
    /// octave's lattice shifted by its own offset (how animated solid spaces make structure
    /// evolve, see [`crate::solid_space::Motion`]). Zero offsets give the same values, bit
    /// for bit (`x + 0.0 == x`).
    pub fn with_offsets(mut self, offset: impl Fn(usize, f32) -> Vec3) -> Self {
        self.offsets = self
            .octaves
            .iter()
            .enumerate()
            .map(|(k, &(frequency, _))| offset(k, frequency))
            .collect();
        self
    }

    /// True when `other` gives the same value at every point: the same lattice, octaves
    /// and offsets.
    pub fn same_as(&self, other: &Turbulence) -> bool {
        (Arc::ptr_eq(&self.lattice, &other.lattice) || self.lattice == other.lattice)
            && self.octaves == other.octaves
            && self.offsets == other.offsets
    }

    /// The book's lattice at `pixel_size`.
    pub fn ebert(pixel_size: f32) -> Self {
        Self::new(NoiseLattice::ebert(), pixel_size)
    }

    /// The noise lattice this turbulence sums.
    pub fn lattice(&self) -> &NoiseLattice {
        &self.lattice
    }

    /// The pixel size the octave table was built for.
    pub fn pixel_size(&self) -> f32 {
        self.pixel_size
    }

    /// The number of octaves summed.
    pub fn octaves(&self) -> usize {
        self.octaves.len()
    }

    /// The plain (listing-shaped) turbulence at `p`; see [`turbulence`].
    pub fn plain(&self, p: Vec3) -> f32 {
        turbulence(&self.lattice, p, self.pixel_size)
    }

    /// Fast turbulence at `p`: the same value as [`plain`](Self::plain) when the octaves
    /// have no offsets (a still).
    #[inline]
    pub fn fast(&self, p: Vec3) -> f32 {
        let mut t = 0.0;
        for (&(frequency, scale), &offset) in self.octaves.iter().zip(&self.offsets) {
            t += self.lattice.fast_noise(p * frequency + offset) * scale;
        }
        t
    }

    simd_kernel!(Turbulence,
        /// The turbulence at every voxel of a block whose noise-space coordinates along x, y and
        /// z are `xs`, `ys`, `zs` (each at most [`BLOCK_MAX`]), into `out` (x slowest, z fastest):
        /// [`fast`](Self::fast) value for value, each octave a tensor product over the block
        /// ([`NoiseLattice::noise_block`]; an octave finer than the voxels, voxel by voxel).
        fn fast_block, fast_block_on => fast_block_generic(xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32], scratch: &mut NoiseScratch)
    );

    /// [`fast_block`](Self::fast_block)'s one kernel, compiled for each instruction set.
    #[inline(always)]
    fn fast_block_generic(
        &self,
        xs: &[f32],
        ys: &[f32],
        zs: &[f32],
        out: &mut [f32],
        scratch: &mut NoiseScratch,
    ) {
        octaves_block(
            &self.lattice,
            &self.octaves,
            &self.offsets,
            [xs, ys, zs],
            out,
            scratch,
        );
    }

    /// [`fast_block`](Self::fast_block) with this thread's scratch.
    pub fn block(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        with_scratch(|s| self.fast_block(xs, ys, zs, out, s))
    }

    /// An upper bound of the turbulence anywhere: `Σ scale · max lattice value` (< 2).
    pub fn upper_bound(&self) -> f32 {
        let max = self.lattice.max_value();
        self.octaves.iter().map(|&(_, s)| s * max).sum()
    }

    /// Bounds of the turbulence over the box `lo..=hi` (noise space): the sum over octaves
    /// of each octave's [`NoiseLattice::range_over`], weighted.
    pub fn range_over(&self, lo: Vec3, hi: Vec3) -> (f32, f32) {
        let (mut a, mut b) = (0.0, 0.0);
        for (&(frequency, scale), &offset) in self.octaves.iter().zip(&self.offsets) {
            let (l, h) = self
                .lattice
                .range_over(lo * frequency + offset, hi * frequency + offset);
            a += l * scale;
            b += h * scale;
        }
        (a, b)
    }

    /// An upper bound of [`NoiseLattice::fast_noise`] anywhere.
    pub fn noise_upper_bound(&self) -> f32 {
        self.lattice.max_value()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact ranges (boxes within two cells) and lattice ranges both hold every value
    /// inside the box, and the exact one is inside the lattice one.
    #[test]
    fn noise_ranges_hold_the_noise() {
        let lattice = NoiseLattice::ebert();
        let mut rng = crate::drand48::Drand48::seeded(11);
        let mut u = move || rng.next_f64() as f32;
        for i in 0..3000 {
            let size = if i % 2 == 0 { 0.7 * u() } else { 3.0 * u() };
            let lo = Vec3::new(u(), u(), u()) * 200.0 - 100.0;
            let hi = lo + Vec3::new(u(), u(), u()) * size;
            let (a, b) = lattice.range_over(lo, hi);
            for _ in 0..40 {
                let p = lo + (hi - lo) * Vec3::new(u(), u(), u());
                let v = lattice.fast_noise(p);
                assert!(a <= v && v <= b, "{v} outside {a}..{b} over {lo}..{hi}");
            }
            assert!(b - a <= lattice.max_value() - 0.0 + 2.0 * RANGE_MARGIN);
        }
    }

    /// Smooth noise is the lattice's values at lattice points, C² weights between them
    /// (checked against the wrapped `value`, negative coordinates included), and the
    /// three-lattice form is it at the shifted points.
    #[test]
    fn smooth_noise_interpolates_the_lattice() {
        let lattice = NoiseLattice::ebert();
        let mut rng = crate::drand48::Drand48::seeded(23);
        let mut u = move || rng.next_f64() as f32;
        let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
        let offsets = [[0, 0, 0], [31, 17, 5], [11, -43, 27]];
        for _ in 0..5000 {
            let p = Vec3::new(u(), u(), u()) * 400.0 - 200.0;
            let f = p.floor();
            let (x, y, z) = (f.x as i64, f.y as i64, f.z as i64);
            let w = (p - f).to_array().map(fade);
            let mut expected = 0.0;
            for c in 0..8 {
                let (dx, dy, dz) = (c >> 2 & 1, c >> 1 & 1, c & 1);
                let weight = |d: i64, w: f32| if d == 1 { w } else { 1.0 - w };
                expected += weight(dx, w[0])
                    * weight(dy, w[1])
                    * weight(dz, w[2])
                    * lattice.value(x + dx, y + dy, z + dz);
            }
            let v = lattice.smooth_noise(p);
            assert!((v - expected).abs() < 1e-5, "{v} vs {expected} at {p}");
            let three = lattice.smooth_noise3(p, offsets);
            for (c, o) in offsets.iter().enumerate() {
                let q = p + Vec3::new(o[0] as f32, o[1] as f32, o[2] as f32);
                let own = lattice.smooth_noise(q);
                assert!(
                    (three[c] - own).abs() < 1e-4,
                    "component {c}: {} vs {own}",
                    three[c]
                );
            }
        }
        let corner = Vec3::new(3.0, -7.0, 64.0);
        assert_eq!(lattice.smooth_noise(corner), lattice.value(3, -7, 64));
    }

    #[test]
    fn floor_is_libm_floor() {
        let mut rng = crate::drand48::Drand48::seeded(7);
        for i in 0..200_000 {
            let u = rng.next_f64();
            let x = match i % 4 {
                0 => (u as f32 - 0.5) * 200.0,
                1 => (u as f32 - 0.5) * 3.0e7,
                2 => (i as f32 - 100_000.0) * 0.25,
                _ => f32::from_bits((u * u32::MAX as f64) as u32),
            };
            let (a, b) = (floor(x), x.floor());
            assert!(a == b || (a.is_nan() && b.is_nan()), "{x}: {a} vs {b}");
        }
    }

    /// A test-only point generator (drand48 seeded), so tests need no extra crate.
    fn points(seed: i64, n: usize, half_extent: f64) -> Vec<Vec3> {
        let mut r = Drand48::seeded(seed);
        (0..n)
            .map(|_| {
                let mut c = || ((r.next_f64() * 2.0 - 1.0) * half_extent) as f32;
                Vec3::new(c(), c(), c())
            })
            .collect()
    }

    #[test]
    fn lattice_is_filled_in_write_noise_order() {
        let lattice = NoiseLattice::ebert();
        let mut r = Drand48::default();
        // noise[0][0][0], noise[0][0][1], noise[0][0][2]: k is the fastest loop.
        for k in 0..3 {
            assert_eq!(lattice.value(0, 0, k), r.next_f64() as f32);
        }
        // noise[0][1][0] is the 65th value drawn, noise[1][0][0] the 4097th.
        let mut r = Drand48::default();
        let draws: Vec<f32> = (0..4097).map(|_| r.next_f64() as f32).collect();
        assert_eq!(lattice.value(0, 1, 0), draws[64]);
        assert_eq!(lattice.value(1, 0, 0), draws[4096]);
        assert!((lattice.value(0, 0, 0) - 0.396_464_77).abs() < 1e-7);
    }

    #[test]
    fn noise_interpolates_lattice_points_and_wraps() {
        let l = NoiseLattice::ebert();
        for (x, y, z) in [(0, 0, 0), (3, 17, 63), (-1, -64, 5), (64, 65, -129)] {
            let p = Vec3::new(x as f32, y as f32, z as f32);
            assert_eq!(l.noise(p), l.value(x, y, z));
            assert_eq!(l.fast_noise(p), l.value(x, y, z));
        }
        // Periodic with period 64 on every axis, negative space included.
        for p in points(3, 500, 100.0) {
            let q = p + Vec3::new(-64.0, 128.0, 64.0);
            assert!((l.noise(p) - l.noise(q)).abs() < 1e-4);
        }
    }

    #[test]
    fn noise_is_trilinear_between_lattice_points() {
        let l = NoiseLattice::ebert();
        // Halfway along x between two lattice points: the mean of the two.
        let v = l.noise(Vec3::new(10.5, 4.0, 7.0));
        let want = 0.5 * (l.value(10, 4, 7) + l.value(11, 4, 7));
        assert!((v - want).abs() < 1e-6);
        // The centre of a cell: the mean of its eight corners.
        let mut sum = 0.0;
        for dx in 0..2 {
            for dy in 0..2 {
                for dz in 0..2 {
                    sum += l.value(-3 + dx, 20 + dy, 63 + dz);
                }
            }
        }
        let v = l.noise(Vec3::new(-2.5, 20.5, 63.5));
        assert!((v - sum / 8.0).abs() < 1e-6);
    }

    #[test]
    fn fast_noise_equals_plain_noise() {
        let l = NoiseLattice::ebert();
        for p in points(11, 20_000, 300.0) {
            let (a, b) = (l.noise(p), l.fast_noise(p));
            assert!((a - b).abs() <= 1e-6, "{p}: {a} vs {b}");
            assert!((0.0..1.0).contains(&a));
        }
    }

    #[test]
    fn turbulence_octaves_follow_the_pixel_size() {
        assert_eq!(Turbulence::ebert(0.01).octaves(), 7);
        assert_eq!(Turbulence::ebert(0.5).octaves(), 1);
        assert_eq!(Turbulence::ebert(1.0).octaves(), 0);
        assert_eq!(Turbulence::ebert(f32::NAN).octaves(), 0);
        assert!(Turbulence::ebert(0.0).octaves() < 200);
    }

    #[test]
    fn turbulence_is_the_standard_perlin_sum() {
        // Computed independently: frequencies 1, 2, 4 with weights 1, 1/2, 1/4.
        let l = NoiseLattice::ebert();
        let t = Turbulence::new(l.clone(), 0.2);
        for p in points(5, 200, 20.0) {
            let want = l.noise(p) + l.noise(p * 2.0) * 0.5 + l.noise(p * 4.0) * 0.25;
            assert!((t.plain(p) - want).abs() < 1e-6);
        }
    }

    #[test]
    fn fast_turbulence_equals_plain_turbulence() {
        let t = Turbulence::ebert(0.01);
        let bound = t.upper_bound();
        assert!(bound < 2.0);
        for p in points(13, 20_000, 50.0) {
            let (a, b) = (t.plain(p), t.fast(p));
            assert!((a - b).abs() <= 1e-5, "{p}: {a} vs {b}");
            assert!(a >= 0.0 && a <= bound);
        }
    }

    #[test]
    fn ranges_over_boxes_bound_noise_and_turbulence() {
        let t = Turbulence::ebert(0.01);
        let l = t.lattice();
        let mut r = Drand48::seeded(77);
        for _ in 0..300 {
            let mut c = |s: f64| ((r.next_f64() * 2.0 - 1.0) * s) as f32;
            let lo = Vec3::new(c(40.0), c(40.0), c(40.0));
            let hi = lo + Vec3::new(c(0.5).abs(), c(0.5).abs(), c(0.5).abs());
            let (nl, nh) = l.range_over(lo, hi);
            let (tl, th) = t.range_over(lo, hi);
            assert!(th - tl < t.upper_bound());
            for _ in 0..50 {
                let p = lo
                    + (hi - lo)
                        * Vec3::new(
                            r.next_f64() as f32,
                            r.next_f64() as f32,
                            r.next_f64() as f32,
                        );
                let n = l.fast_noise(p);
                assert!(n >= nl - 1e-6 && n <= nh + 1e-6);
                let v = t.fast(p);
                assert!(v >= tl - 1e-5 && v <= th + 1e-5, "{v} outside {tl}..{th}");
            }
        }
    }

    #[test]
    fn seeded_lattice_differs_from_ebert() {
        let a = NoiseLattice::ebert();
        let b = NoiseLattice::seeded(1);
        assert_ne!(a.value(0, 0, 0), b.value(0, 0, 0));
        assert_eq!(b, NoiseLattice::seeded(1));
    }

    /// Blocks of several shapes, steps and places (negative, across the lattice's wrap,
    /// octaves finer than a block holds): each axis's coordinates.
    fn blocks() -> Vec<[Vec<f32>; 3]> {
        let mut r = Drand48::seeded(29);
        let mut out = Vec::new();
        for dims in [[8, 8, 8], [4, 4, 4], [3, 5, 7], [1, 8, 2], [8, 1, 1]] {
            for step in [1.0 / 64.0, 1.0 / 16.0, 0.37, 1.5] {
                for _ in 0..6 {
                    let axis = |n: usize, r: &mut Drand48| {
                        let o = ((r.next_f64() * 2.0 - 1.0) * 70.0) as f32;
                        (0..n).map(|i| o + i as f32 * step).collect::<Vec<f32>>()
                    };
                    out.push([
                        axis(dims[0], &mut r),
                        axis(dims[1], &mut r),
                        axis(dims[2], &mut r),
                    ]);
                }
            }
        }
        out
    }

    /// Every point of a block, in its order.
    fn block_points([xs, ys, zs]: &[Vec<f32>; 3]) -> Vec<Vec3> {
        let mut p = Vec::new();
        for &x in xs {
            for &y in ys {
                for &z in zs {
                    p.push(Vec3::new(x, y, z));
                }
            }
        }
        p
    }

    #[test]
    fn every_simd_path_computes_the_per_point_noise_bit_for_bit() {
        let lattice = NoiseLattice::ebert();
        let paths: Vec<Simd> = Simd::ALL.into_iter().filter(|s| s.available()).collect();
        assert!(paths.contains(&Simd::Scalar));
        let mut scratch = Box::<NoiseScratch>::default();
        let mut out = [0.0f32; BLOCK_MAX * BLOCK_MAX * BLOCK_MAX];
        for axes in blocks() {
            let points = block_points(&axes);
            for &path in &paths {
                lattice.noise_block_on(path, &axes[0], &axes[1], &axes[2], &mut out, &mut scratch);
                for (i, p) in points.iter().enumerate() {
                    assert_eq!(
                        out[i].to_bits(),
                        lattice.fast_noise(*p).to_bits(),
                        "{path:?} {p}"
                    );
                }
            }
        }
    }

    #[test]
    fn every_simd_path_computes_the_per_point_turbulence_bit_for_bit() {
        let paths: Vec<Simd> = Simd::ALL.into_iter().filter(|s| s.available()).collect();
        let still = Turbulence::ebert(0.01);
        let fine = Turbulence::ebert(0.0005);
        let drifting = Turbulence::ebert(0.01)
            .with_offsets(|k, f| Vec3::new(0.3, -1.7, 2.9) * (k as f32 + 1.0) / f);
        let mut scratch = Box::<NoiseScratch>::default();
        let mut out = [0.0f32; BLOCK_MAX * BLOCK_MAX * BLOCK_MAX];
        let mut worst_plain = 0.0f32;
        for axes in blocks() {
            let points = block_points(&axes);
            for t in [&still, &fine, &drifting] {
                for &path in &paths {
                    t.fast_block_on(path, &axes[0], &axes[1], &axes[2], &mut out, &mut scratch);
                    for (i, p) in points.iter().enumerate() {
                        assert_eq!(out[i].to_bits(), t.fast(*p).to_bits(), "{path:?} {p}");
                    }
                }
            }
            // The still against the chapter's plain loop.
            still.fast_block_on(
                Simd::Scalar,
                &axes[0],
                &axes[1],
                &axes[2],
                &mut out,
                &mut scratch,
            );
            for (i, p) in points.iter().enumerate() {
                worst_plain = worst_plain.max((out[i] - still.plain(*p)).abs());
            }
        }
        assert!(worst_plain <= 1e-6, "{worst_plain}");
    }

    #[test]
    fn a_forced_path_is_the_one_the_kernels_run() {
        for path in Simd::ALL {
            assert_eq!(Simd::from_name(path.name()), Some(path));
            if !path.available() {
                assert!(force_simd(path).is_err());
            }
        }
        assert!(Simd::detected().available());
        assert_eq!(Simd::from_name("sse9"), None);
    }
}
