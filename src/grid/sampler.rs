//! Trilinear sampling of a grid, with voxel values at integer index coordinates (OpenVDB's
//! `BoxSampler` convention): index point `x` interpolates the eight voxels around it, and
//! inactive voxels contribute their stored value (the background, 0, for fog volumes).

use glam::{IVec3, Vec3};

use super::dense::DenseVoxels;
use super::leaf::offset;
use super::transform::Transform;
use super::tree::{Accessor, Block, Tree};

/// Samples a tree trilinearly, caching the last leaf it touched, or reading a dense copy of
/// its voxels where it has one.
pub struct BoxSampler<'a> {
    accessor: Accessor<'a>,
    transform: &'a Transform,
    dense: Option<&'a DenseVoxels>,
}

impl<'a> BoxSampler<'a> {
    /// A sampler of `tree` placed by `transform`.
    pub fn new(tree: &'a Tree, transform: &'a Transform) -> Self {
        Self {
            accessor: tree.accessor(),
            transform,
            dense: None,
        }
    }

    /// A sampler of `tree` that reads the cells lying in `dense` (a copy of `tree`'s
    /// voxels, [`DenseVoxels::of_tree`]) from it: the same values, bit for bit, with no
    /// walk of the tree and no leaf boundaries. Cells outside the copy go through the
    /// tree.
    pub fn with_dense(tree: &'a Tree, transform: &'a Transform, dense: &'a DenseVoxels) -> Self {
        Self {
            accessor: tree.accessor(),
            transform,
            dense: Some(dense),
        }
    }

    /// The trilinear value at index-space point `x`.
    ///
    /// When the eight voxels lie in one 8³ block (343 of every 512 cells; OpenVDB's
    /// BoxSampler has the same fast path) they are read from the block directly: from the
    /// leaf's buffer, or all at once as the tile's value where there is no leaf (empty
    /// space costs no interpolation). Otherwise each corner goes through the accessor.
    #[inline]
    pub fn sample_index(&mut self, x: Vec3) -> f32 {
        let i = floor(x);
        let t = x - i.as_vec3();
        if let Some(v) = self.dense.and_then(|d| d.cell(i)) {
            return trilinear(&v, t);
        }
        let local = i & 7;
        let v = if local.cmplt(IVec3::splat(7)).all() {
            match self.accessor.block(i & !7) {
                Block::Leaf(leaf) => {
                    let o = offset(i);
                    let b = &leaf.values;
                    // Offsets: x·64 + y·8 + z.
                    [
                        b[o],
                        b[o + 1],
                        b[o + 8],
                        b[o + 9],
                        b[o + 64],
                        b[o + 65],
                        b[o + 72],
                        b[o + 73],
                    ]
                }
                Block::Constant(value, _) => return value,
            }
        } else {
            self.corners(i)
        };
        trilinear(&v, t)
    }

    /// The eight voxels of the cell at `i`, in the order `(x, y, z)` bits `(4, 2, 1)`, for a
    /// cell that straddles blocks: each of the two, four or eight blocks it touches is
    /// fetched once (the accessor caches them), then every corner is read from its own.
    #[inline]
    fn corners(&mut self, i: IVec3) -> [f32; 8] {
        let base = i & !7;
        let local = i & 7;
        // Bit 4, 2, 1: the cell crosses into the next block along x, y, z.
        let straddle =
            ((local.x == 7) as usize * 4) | ((local.y == 7) as usize * 2) | (local.z == 7) as usize;
        let mut blocks = [Block::Constant(0.0, false); 8];
        for n in 0..8 {
            blocks[n] = if n & straddle != n {
                blocks[n & straddle]
            } else {
                let d = IVec3::new((n >> 2) as i32, (n >> 1) as i32 & 1, n as i32 & 1);
                self.accessor.block(base + d * 8)
            };
        }
        let mut v = [0.0f32; 8];
        for (n, slot) in v.iter_mut().enumerate() {
            let d = IVec3::new((n >> 2) as i32, (n >> 1) as i32 & 1, n as i32 & 1);
            let j = local + d;
            let block = blocks[n & straddle];
            *slot = match block {
                Block::Leaf(leaf) => leaf.values[offset(j & 7)],
                Block::Constant(value, _) => value,
            };
        }
        v
    }

    /// The eight voxels around index point `x` (bits (4, 2, 1) of their index the (x, y,
    /// z) step) and `x`'s place in their cell: what a filter other than the trilinear one
    /// weighs ([`trilinear_weights`]).
    #[inline]
    pub fn cell_index(&mut self, x: Vec3) -> ([f32; 8], Vec3) {
        let i = floor(x);
        (self.corners(i), x - i.as_vec3())
    }

    /// The trilinear value at a world point.
    #[inline]
    pub fn sample_world(&mut self, p: Vec3) -> f32 {
        self.sample_index(self.to_index(p))
    }

    /// The index-space point of world point `p`.
    #[inline]
    pub fn to_index(&self, p: Vec3) -> Vec3 {
        self.transform.world_to_index(p.as_dvec3()).as_vec3()
    }
}

/// `x.floor()` as integers without libm's `floorf` (not inlined without SSE4.1): truncate,
/// then step down where that rounded up. Exact for |x| < 2³¹; beyond, the cast saturates
/// and the point is far outside any grid either way.
#[inline]
fn floor(x: Vec3) -> IVec3 {
    let i = x.as_ivec3();
    let f = i.as_vec3();
    i - IVec3::new((x.x < f.x) as i32, (x.y < f.y) as i32, (x.z < f.z) as i32)
}

/// The trilinear interpolation of a cell's eight values `v` (bits x, y, z = 4, 2, 1) at the
/// fractions `t`, in the order every sampler of the crate uses (x, then z, then y), so
/// that a grid and a table sampled at one point round alike.
#[inline]
pub(crate) fn trilinear(v: &[f32; 8], t: glam::Vec3) -> f32 {
    trilinear_lerp(v, t)
}

/// The trilinear weights of the eight corners of a cell at `t` (0–1 per axis), in
/// [`BoxSampler::cell_index`]'s order: the probabilities with which a stochastic lookup
/// (Cycles 5.0's) picks each corner.
#[inline]
pub fn trilinear_weights(t: glam::Vec3) -> [f32; 8] {
    let mut w = [0.0; 8];
    for (n, slot) in w.iter_mut().enumerate() {
        let fx = if n & 4 != 0 { t.x } else { 1.0 - t.x };
        let fy = if n & 2 != 0 { t.y } else { 1.0 - t.y };
        let fz = if n & 1 != 0 { t.z } else { 1.0 - t.z };
        *slot = fx * fy * fz;
    }
    w
}

#[inline]
fn trilinear_lerp(v: &[f32; 8], t: glam::Vec3) -> f32 {
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(v[0], v[4], t.x);
    let x01 = lerp(v[1], v[5], t.x);
    let x10 = lerp(v[2], v[6], t.x);
    let x11 = lerp(v[3], v[7], t.x);
    lerp(lerp(x00, x01, t.z), lerp(x10, x11, t.z), t.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_voxel_centres() {
        let mut tree = Tree::new(0.0);
        tree.set(IVec3::new(0, 0, 0), 1.0);
        tree.set(IVec3::new(1, 0, 0), 3.0);
        tree.set(IVec3::new(7, 7, 7), 2.0);
        tree.set(IVec3::new(8, 8, 8), 4.0);
        let t = Transform::uniform(0.5);
        let mut s = BoxSampler::new(&tree, &t);
        assert_eq!(s.sample_index(Vec3::ZERO), 1.0);
        assert_eq!(s.sample_index(Vec3::new(0.5, 0.0, 0.0)), 2.0);
        assert_eq!(s.sample_index(Vec3::new(0.25, 0.0, 0.0)), 1.5);
        assert_eq!(s.sample_world(Vec3::new(0.25, 0.0, 0.0)), 2.0);
        // Across a leaf boundary: the midpoint of (7,7,7)..(8,8,8) averages the 8 corners.
        assert!((s.sample_index(Vec3::splat(7.5)) - (2.0 + 4.0) / 8.0).abs() < 1e-6);
        assert_eq!(s.sample_index(Vec3::splat(-5.0)), 0.0);
    }

    #[test]
    fn floor_is_libm_floor() {
        for x in [
            -2.5f32,
            -2.0,
            -1.0e-7,
            -0.0,
            0.0,
            0.3,
            1.0,
            7.999,
            8.0,
            -8.0001,
            1.0e6 + 0.5,
        ] {
            let want = Vec3::splat(x).floor().as_ivec3();
            assert_eq!(floor(Vec3::splat(x)), want, "{x}");
        }
    }

    #[test]
    fn fast_and_corner_paths_agree() {
        let mut tree = Tree::new(0.0);
        for (n, ijk) in (0..24)
            .flat_map(|x| (0..24).map(move |y| IVec3::new(x, y, (x * 7 + y * 3) % 17)))
            .enumerate()
        {
            tree.set(ijk, (n % 13) as f32 * 0.25);
        }
        let t = Transform::uniform(1.0);
        let mut s = BoxSampler::new(&tree, &t);
        for k in 0..4000 {
            let x = Vec3::new(
                (k % 23) as f32 * 1.03 - 1.5,
                (k % 19) as f32 * 1.21 - 0.5,
                (k % 17) as f32 * 1.07 - 0.7,
            );
            let i = floor(x);
            let c = s.corners(i);
            let tt = x - i.as_vec3();
            let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
            let want = lerp(
                lerp(lerp(c[0], c[4], tt.x), lerp(c[1], c[5], tt.x), tt.z),
                lerp(lerp(c[2], c[6], tt.x), lerp(c[3], c[7], tt.x), tt.z),
                tt.y,
            );
            assert_eq!(s.sample_index(x).to_bits(), want.to_bits(), "{x}");
        }
    }

    /// A dense copy read through [`BoxSampler::with_dense`] gives the tree's values bit for
    /// bit: seeded trees of leaves, active and inactive tiles (some of another value than
    /// the background), at negative and positive coordinates, sampled inside, across and
    /// outside the copy's box.
    #[test]
    fn a_dense_copy_samples_as_the_tree_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for case in 0..24 {
            let mut tree = Tree::new(if case % 5 == 4 { 0.25 } else { 0.0 });
            let base = IVec3::new(-40, -8, 16) * (case % 3 - 1);
            for _ in 0..(next() % 400) as usize {
                let r = next();
                let ijk =
                    base + IVec3::new((r % 48) as i32, (r >> 8) as i32 % 40, (r >> 16) as i32 % 56);
                tree.set(ijk, (r >> 32) as f32 / u32::MAX as f32 * 2.0);
            }
            for k in 0..(next() % 3) {
                let r = next();
                let origin = (base + IVec3::new((r % 64) as i32, 8, -16)) & !7;
                tree.set_tile(origin, 3, 0.5 + k as f32, r % 2 == 0);
            }
            let t = Transform::uniform(1.0);
            let Some(dense) = DenseVoxels::of_tree(&tree, 1 << 24) else {
                continue;
            };
            let (lo, dims) = (dense.first().as_vec3(), dense.dims().as_vec3());
            let mut a = BoxSampler::new(&tree, &t);
            let mut b = BoxSampler::with_dense(&tree, &t, &dense);
            for _ in 0..4000 {
                let r = next();
                let u = |s: u32| ((r >> s) & 0xffff) as f32 / 65535.0;
                let x = lo - 3.0 + Vec3::new(u(0), u(16), u(32)) * (dims + 6.0);
                let (p, q) = (a.sample_index(x), b.sample_index(x));
                assert_eq!(
                    p.to_bits(),
                    q.to_bits(),
                    "case {case} at {x}: tree {p}, copy {q}"
                );
            }
        }
    }
}
