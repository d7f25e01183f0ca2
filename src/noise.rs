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
    min: f32,
    max: f32,
}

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
        Self {
            values: values.into_boxed_slice(),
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
}
