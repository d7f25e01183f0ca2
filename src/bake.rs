//! Baking: a gas object's density sampled at voxel centres into a sparse grid.
//!
//! Work is split into 8³ leaves evaluated in parallel (rayon). Only leaves that overlap the
//! object's bounds are evaluated at all; a leaf with no value above the cutoff is not
//! stored, and a leaf whose 512 voxels are all active and equal becomes a tile. The result
//! does not depend on the number of threads: leaves are evaluated independently and
//! inserted in a fixed order.

use std::time::Instant;

use glam::IVec3;
use rayon::prelude::*;

use crate::aabb::Aabb;
use crate::grid::{Grid, LEAF_DIM, LEAF_LOG2_DIM, LEAF_SIZE, Leaf, LeafMask, Node, Transform};
use crate::shard::Shard;
use crate::solid_space::GasObject;

use crate::limits::MAX_LEAVES;
/// Side of the blocks a leaf is tested in again before its voxels are evaluated.
const SUB_BLOCK: i32 = 4;

/// Leaves evaluated per progress report.
const PROGRESS_CHUNK: usize = 64;

/// How to bake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeSettings {
    /// World size of a (cubic) voxel.
    pub voxel_size: f32,
    /// Values at or below this are inactive (0 drops exact zeros only).
    pub cutoff: f32,
}

/// What a bake did.
#[derive(Clone, Debug, PartialEq)]
pub struct BakeReport {
    /// Leaves that overlapped the bounds (those the model rules out cost one test each).
    pub evaluated_leaves: u64,
    /// Voxels evaluated: inside the bounds, in 4³ blocks the model does not rule out.
    pub evaluated_voxels: u64,
    /// Leaves stored.
    pub leaves: usize,
    /// Leaves stored as tiles.
    pub tiles: usize,
    /// Active voxels, tiles included.
    pub active_voxels: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Why a bake could not run.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// The voxel size is not a positive finite number.
    #[error("voxel size must be a finite number > 0, found {0}")]
    VoxelSize(f32),
    /// The grid would be too large.
    #[error(
        "{leaves} leaves of 8³ voxels at voxel size {voxel_size} is more than the {MAX_LEAVES} a bake may cover; use a larger voxel size"
    )]
    TooLarge {
        /// Leaves the bounds would need.
        leaves: u64,
        /// The voxel size asked for.
        voxel_size: f32,
    },
}

/// The inclusive index range of the voxel centres inside `gas`'s bounds, or `None` when
/// no voxel centre lies inside.
pub fn index_range(gas: &GasObject, voxel_size: f32) -> Option<(IVec3, IVec3)> {
    let b = gas.bounds();
    if b.is_empty() || !b.is_finite() {
        return None;
    }
    let vs = voxel_size as f64;
    let lo = (b.min.as_dvec3() / vs).ceil();
    let hi = (b.max.as_dvec3() / vs).floor();
    let limit = i32::MAX as f64 / 2.0;
    if lo.cmpgt(hi).any() || lo.abs().max_element() > limit || hi.abs().max_element() > limit {
        return None;
    }
    Some((lo.as_ivec3(), hi.as_ivec3()))
}

use crate::grid::voxel_center;

use crate::progress::Progress;

/// Bakes `gas` on the current rayon pool, reporting leaves done to `progress`.
pub fn bake(
    gas: &GasObject,
    settings: &BakeSettings,
    progress: &dyn Progress,
) -> Result<(Grid, BakeReport), BakeError> {
    bake_part(gas, settings, None, progress)
}

/// Bakes only shard `shard` of the leaves ([`crate::shard`]): the leaves the model does not
/// rule out, in index order, split into `count` runs of equal work (voxels to evaluate);
/// `None` bakes them all. The shards' grids together hold exactly the leaves and tiles of
/// the whole bake.
pub fn bake_part(
    gas: &GasObject,
    settings: &BakeSettings,
    shard: Option<Shard>,
    progress: &dyn Progress,
) -> Result<(Grid, BakeReport), BakeError> {
    let start = Instant::now();
    let vs = settings.voxel_size;
    if !(vs.is_finite() && vs > 0.0) {
        return Err(BakeError::VoxelSize(vs));
    }
    let transform = Transform::uniform(vs as f64);
    let mut grid = Grid::new(transform);
    let Some((lo, hi)) = index_range(gas, vs) else {
        let r = report(0, 0, &grid, start);
        return Ok((grid, r));
    };
    let leaves = crate::grid::leaves_covering(lo, hi);
    if leaves > MAX_LEAVES {
        return Err(BakeError::TooLarge {
            leaves,
            voxel_size: vs,
        });
    }
    progress.begin(leaves);
    let leaf_lo = lo >> LEAF_LOG2_DIM as i32;
    let leaf_hi = hi >> LEAF_LOG2_DIM as i32;
    let dims = (leaf_hi - leaf_lo + IVec3::ONE).as_uvec3();
    let origins: Vec<IVec3> = (0..dims.x)
        .flat_map(|x| {
            (0..dims.y).flat_map(move |y| {
                (0..dims.z).map(move |z| IVec3::new(x as i32, y as i32, z as i32))
            })
        })
        .map(|c| (leaf_lo + c) << LEAF_LOG2_DIM as i32)
        .collect();
    let vs64 = vs as f64;
    let origins = match shard {
        None => origins,
        Some(shard) => {
            // The work of each leaf: its voxels inside the range, 0 where the model rules
            // it out; the shard is its share of the leaves that have work.
            let work: Vec<(IVec3, u64)> = origins
                .par_iter()
                .map(|&o| (o, leaf_work(gas, o, lo, hi, vs64)))
                .filter(|(_, w)| *w > 0)
                .collect();
            let weights: Vec<u64> = work.iter().map(|(_, w)| *w).collect();
            let range = shard.select(&weights);
            progress.begin(range.len() as u64);
            work[range].iter().map(|(o, _)| *o).collect()
        }
    };
    let results: Vec<(Option<Box<Leaf>>, u64)> = origins
        .par_chunks(PROGRESS_CHUNK)
        .flat_map_iter(|chunk| {
            if progress.cancelled() {
                return Vec::new();
            }
            let out: Vec<_> = chunk
                .iter()
                .map(|&o| bake_leaf(gas, o, lo, hi, vs64, settings.cutoff))
                .collect();
            progress.advance(chunk.len() as u64);
            out
        })
        .collect();
    let evaluated_voxels = results.iter().map(|r| r.1).sum();
    let mut tiles = 0;
    for leaf in results.into_iter().filter_map(|r| r.0) {
        match leaf.constant_value() {
            Some(v) => {
                grid.tree.set_tile(leaf.origin(), LEAF_LOG2_DIM, v, true);
                tiles += 1;
            }
            None => grid.tree.insert_leaf(leaf),
        }
    }
    let mut r = report(leaves, evaluated_voxels, &grid, start);
    r.tiles = tiles;
    Ok((grid, r))
}

/// The voxel indices of `block`, in its order.
fn block_indices<'a>(block: &'a crate::vdf::VoxelBlock) -> impl Iterator<Item = IVec3> + 'a {
    (block.lo.x..=block.hi.x).flat_map(move |x| {
        (block.lo.y..=block.hi.y)
            .flat_map(move |y| (block.lo.z..=block.hi.z).map(move |z| IVec3::new(x, y, z)))
    })
}

fn report(evaluated_leaves: u64, evaluated_voxels: u64, grid: &Grid, start: Instant) -> BakeReport {
    BakeReport {
        evaluated_leaves,
        evaluated_voxels,
        leaves: grid.tree.leaf_count(),
        tiles: 0,
        active_voxels: grid.tree.active_voxel_count(),
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// One leaf: the density at each voxel centre inside `lo..=hi`, and how many voxels were
/// evaluated; no leaf when no value is above the cutoff. The values are gathered on the
/// stack; only a stored leaf is allocated.
/// The blocks of the leaf at `origin` that a bake evaluates: its voxels inside `lo..=hi`,
/// in 4³ blocks ([`SUB_BLOCK`]) that the model does not rule out (tested on the leaf first,
/// then on each block: a smaller region gives the bound narrower noise ranges, and the
/// smoke column's swirl rules out most of a leaf it grazes). Each block is an inclusive
/// range of leaf-local coordinates; the count of them comes second.
fn live_blocks<'g>(
    gas: &'g GasObject,
    origin: IVec3,
    lo: IVec3,
    hi: IVec3,
    vs: f64,
) -> ([Option<LiveBlock<'g>>; 8], usize) {
    let mut blocks: [Option<LiveBlock<'g>>; 8] = [None; 8];
    let from = (lo - origin).max(IVec3::ZERO);
    let to = (hi - origin).min(IVec3::splat(LEAF_DIM - 1));
    let region =
        |a: IVec3, b: IVec3| Aabb::new(voxel_center(origin + a, vs), voxel_center(origin + b, vs));
    if gas.restrict(&region(from, to)).is_none() {
        return (blocks, 0);
    }
    let mut n = 0;
    for block in 0..8 {
        let corner = IVec3::new(block >> 2 & 1, block >> 1 & 1, block & 1) * SUB_BLOCK;
        let (a, b) = (from.max(corner), to.min(corner + (SUB_BLOCK - 1)));
        if a.cmple(b).all()
            && let Some(model) = gas.restrict(&region(a, b))
        {
            blocks[n] = Some((a, b, model));
            n += 1;
        }
    }
    (blocks, n)
}

/// The whole leaf as one block, when `blocks` are all of its sub-blocks that meet the
/// voxels `lo..=hi` (leaf-local) and share one model.
fn whole_leaf<'g>(blocks: &[Option<LiveBlock<'g>>], lo: IVec3, hi: IVec3) -> Option<LiveBlock<'g>> {
    let from = lo.max(IVec3::ZERO);
    let to = hi.min(IVec3::splat(LEAF_DIM - 1));
    let meeting = (0..8)
        .filter(|&block| {
            let corner = IVec3::new(block >> 2 & 1, block >> 1 & 1, block & 1) * SUB_BLOCK;
            from.max(corner)
                .cmple(to.min(corner + (SUB_BLOCK - 1)))
                .all()
        })
        .count();
    let (_, _, first) = blocks.first()?.as_ref()?;
    let same = blocks.iter().all(|b| {
        b.as_ref().is_some_and(|(_, _, m)| {
            std::ptr::addr_eq(
                *m as *const dyn crate::vdf::Vdf,
                *first as *const dyn crate::vdf::Vdf,
            )
        })
    });
    (blocks.len() == meeting && same).then_some((from, to, *first))
}

/// The mask of the values above `cutoff`; the others (NaN too) set to 0.
fn threshold(values: &mut [f32; LEAF_SIZE], cutoff: f32) -> LeafMask {
    let mut words = [0u64; LEAF_SIZE / 64];
    for (w, chunk) in words.iter_mut().zip(values.chunks_exact_mut(64)) {
        let mut bits = 0u64;
        for (k, d) in chunk.iter_mut().enumerate() {
            let on = *d > cutoff;
            bits |= (on as u64) << k;
            *d = if on { *d } else { 0.0 };
        }
        *w = bits;
    }
    LeafMask::from_words(words)
}

/// A block of a leaf to evaluate: its first and last leaf-local voxel, and the model to
/// evaluate there ([`GasObject::restrict`]).
type LiveBlock<'g> = (IVec3, IVec3, &'g dyn crate::vdf::Vdf);

/// The voxels of the leaf at `origin` that a bake evaluates ([`live_blocks`]).
fn leaf_work(gas: &GasObject, origin: IVec3, lo: IVec3, hi: IVec3, vs: f64) -> u64 {
    let (blocks, n) = live_blocks(gas, origin, lo, hi, vs);
    blocks[..n]
        .iter()
        .flatten()
        .map(|(a, b, _)| (*b - *a + IVec3::ONE).as_u64vec3().element_product())
        .sum()
}

/// The leaf at `origin`: the model at the voxel centres of its live blocks, values above
/// `cutoff` active; `None` when none is. Skipped voxels are 0 by the model's bound, so the
/// leaf is what evaluating all of them gives. Returns the voxels evaluated too.
fn bake_leaf(
    gas: &GasObject,
    origin: IVec3,
    lo: IVec3,
    hi: IVec3,
    vs: f64,
    cutoff: f32,
) -> (Option<Box<Leaf>>, u64) {
    let (blocks, n) = live_blocks(gas, origin, lo, hi, vs);
    if n == 0 {
        return (None, 0);
    }
    let mut evaluated = 0;
    let mut values = [0.0f32; LEAF_SIZE];
    let mut mask = LeafMask::new();
    // Every block of the leaf live, with one model: the leaf is evaluated as one block (a
    // model's batched form shares more across 8³ voxels than across 4³); a whole leaf goes
    // straight into the leaf's values, whose order is the block's.
    let whole = whole_leaf(&blocks[..n], lo - origin, hi - origin);
    if let Some((a, b, model)) = whole
        && a == IVec3::ZERO
        && b == IVec3::splat(LEAF_DIM - 1)
    {
        let block = gas.block(origin + a, origin + b, vs);
        model.densities(&block, &mut values);
        let mask = threshold(&mut values, cutoff);
        return (stored_leaf(origin, values, mask), LEAF_SIZE as u64);
    }
    let one = [whole];
    let blocks = if whole.is_some() {
        &one[..]
    } else {
        &blocks[..n]
    };
    let mut block_values = [0.0f32; LEAF_SIZE];
    for (a, b, model) in blocks.iter().flatten() {
        evaluated += (*b - *a + IVec3::ONE).as_u64vec3().element_product();
        let block = gas.block(origin + *a, origin + *b, vs);
        let out = &mut block_values[..block.len()];
        model.densities(&block, out);
        for (ijk, &d) in block_indices(&block).zip(out.iter()) {
            if d > cutoff {
                let i = crate::grid::leaf::offset(ijk);
                values[i] = d;
                mask.set(i, true);
            }
        }
    }
    (stored_leaf(origin, values, mask), evaluated)
}

/// The leaf at `origin` of `values` and `mask`; none when no voxel is active.
fn stored_leaf(origin: IVec3, values: [f32; LEAF_SIZE], mask: LeafMask) -> Option<Box<Leaf>> {
    if mask.is_off() {
        return None;
    }
    let mut leaf = Box::new(Leaf::new(origin, 0.0));
    leaf.values = values;
    leaf.mask = mask;
    Some(leaf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid_space::NoiseSpace;
    use crate::vdf::Vdf;
    use glam::Vec3;

    /// The blocks a bake skips hold no density: every embedded preset's bake at a coarse
    /// resolution, the still and a frame, and the smoke finer, against the model at every
    /// voxel of the range.
    #[test]
    fn skipped_blocks_hold_no_density() {
        let cases = crate::preset::EMBEDDED
            .iter()
            .flat_map(|(name, _)| [(*name, 40, None), (*name, 40, Some(13))])
            .chain([("smoke-column", 96, None), ("smoke-column", 160, Some(13))]);
        for (name, res, frame) in cases {
            let mut p = crate::preset::load(name).unwrap().preset;
            p.grid.resolution = Some(res);
            let sampling = p.sampling(frame).unwrap();
            let vs = sampling.voxel_size;
            let gas = crate::scene::build::gas_object(&p, &sampling).unwrap();
            let settings = BakeSettings {
                voxel_size: vs,
                cutoff: 0.0,
            };
            let (grid, report) = bake(&gas, &settings, &()).unwrap();
            let (lo, hi) = index_range(&gas, vs).unwrap();
            let mut acc = grid.tree.accessor();
            let mut nonzero = 0u64;
            for x in lo.x..=hi.x {
                for y in lo.y..=hi.y {
                    for z in lo.z..=hi.z {
                        let ijk = IVec3::new(x, y, z);
                        let d = gas.density(voxel_center(ijk, vs as f64));
                        if d > 0.0 {
                            nonzero += 1;
                            assert_eq!(acc.probe(ijk), (d, true), "{name} {ijk}");
                        }
                    }
                }
            }
            assert_eq!(nonzero, grid.tree.active_voxel_count(), "{name}");
            assert!(report.evaluated_voxels >= nonzero);
        }
    }

    /// Density 1 inside a sphere of radius 1, 0 outside, support the unit box.
    struct Ball;
    impl Vdf for Ball {
        fn density(&self, _pnt: Vec3, w: Vec3) -> f32 {
            if w.length() <= 1.0 {
                1.0 - 0.5 * w.length()
            } else {
                0.0
            }
        }
        fn support(&self) -> Aabb {
            Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
        }
    }

    /// Constant density over its support: leaves inside become tiles.
    struct Block;
    impl Vdf for Block {
        fn density(&self, _pnt: Vec3, _w: Vec3) -> f32 {
            0.5
        }
    }

    #[test]
    fn bakes_voxel_centres_inside_the_bounds() {
        let gas = GasObject::new(Box::new(Ball), NoiseSpace::default(), Aabb::EVERYWHERE);
        let s = BakeSettings {
            voxel_size: 0.125,
            cutoff: 0.0,
        };
        let (grid, report) = bake(&gas, &s, &()).unwrap();
        let stats = grid.stats();
        // Voxel centres i/8 with |(i,j,k)|/8 ≤ 1: count them directly.
        let mut want = 0;
        for i in -8..=8i32 {
            for j in -8..=8i32 {
                for k in -8..=8i32 {
                    if i * i + j * j + k * k <= 64 {
                        want += 1;
                    }
                }
            }
        }
        assert_eq!(stats.active_voxels, want);
        assert_eq!(report.active_voxels, stats.active_voxels);
        assert_eq!(stats.index_bbox, Some((IVec3::splat(-8), IVec3::splat(8))));
        let v = grid.tree.get(IVec3::new(3, 0, 4));
        assert!((v - (1.0 - 0.5 * 0.625)).abs() < 1e-6);
        assert_eq!(grid.tree.get(IVec3::new(8, 8, 8)), 0.0);
        assert!(!grid.tree.is_active(IVec3::new(8, 8, 8)));
    }

    #[test]
    fn cutoff_constant_leaves_and_empty_bounds() {
        let gas = GasObject::new(Box::new(Ball), NoiseSpace::default(), Aabb::EVERYWHERE);
        let s = BakeSettings {
            voxel_size: 0.1,
            cutoff: 0.9,
        };
        let (grid, _) = bake(&gas, &s, &()).unwrap();
        let mut above = 0;
        grid.tree.visit_leaves(&mut |l| {
            l.for_each_active(|_, v| {
                assert!(v > 0.9);
                above += 1;
            })
        });
        // The ball's density 1 − |w|/2 exceeds 0.9 only near the centre: count those voxels.
        let want = (-3..=3i32)
            .flat_map(|i| (-3..=3i32).flat_map(move |j| (-3..=3i32).map(move |k| (i, j, k))))
            .filter(|&(i, j, k)| {
                Ball.density(Vec3::ZERO, voxel_center(IVec3::new(i, j, k), 0.1)) > 0.9
            })
            .count();
        assert!(want > 0);
        assert_eq!(
            above, want,
            "the voxels above the cutoff, and only they, are active"
        );

        let block = GasObject::new(
            Box::new(Block),
            NoiseSpace::default(),
            Aabb::new(Vec3::ZERO, Vec3::splat(1.59)),
        );
        let (grid, report) = bake(
            &block,
            &BakeSettings {
                voxel_size: 0.1,
                cutoff: 0.0,
            },
            &(),
        )
        .unwrap();
        // Index 0..=15 on each axis: 2³ leaves, all full and constant: tiles.
        assert_eq!((report.tiles, grid.tree.leaf_count()), (8, 0));
        assert_eq!(grid.tree.active_voxel_count(), 16 * 16 * 16);
        assert_eq!(grid.tree.probe(IVec3::new(15, 15, 15)), (0.5, true));

        let nowhere = GasObject::new(
            Box::new(Ball),
            NoiseSpace::default(),
            Aabb::new(Vec3::splat(5.0), Vec3::splat(6.0)),
        );
        let (grid, report) = bake(
            &nowhere,
            &BakeSettings {
                voxel_size: 0.1,
                cutoff: 0.0,
            },
            &(),
        )
        .unwrap();
        assert_eq!((grid.tree.leaf_count(), report.evaluated_leaves), (0, 0));
    }

    #[test]
    fn leaves_outside_the_bounds_are_never_evaluated() {
        use std::sync::atomic::{AtomicU64, Ordering};
        static CALLS: AtomicU64 = AtomicU64::new(0);
        struct Counting;
        impl Vdf for Counting {
            fn density(&self, _pnt: Vec3, _w: Vec3) -> f32 {
                CALLS.fetch_add(1, Ordering::Relaxed);
                0.0
            }
        }
        let gas = GasObject::new(
            Box::new(Counting),
            NoiseSpace::default(),
            Aabb::new(Vec3::splat(-0.05), Vec3::splat(0.75)),
        );
        let (_, report) = bake(
            &gas,
            &BakeSettings {
                voxel_size: 0.1,
                cutoff: 0.0,
            },
            &(),
        )
        .unwrap();
        // Voxel centres 0..=7 per axis: exactly 8³ evaluations, in one leaf.
        assert_eq!(CALLS.load(Ordering::Relaxed), 512);
        assert_eq!(report.evaluated_leaves, 1);
    }

    #[test]
    fn bad_voxel_sizes_are_errors() {
        let gas = GasObject::new(Box::new(Ball), NoiseSpace::default(), Aabb::EVERYWHERE);
        assert!(matches!(
            bake(
                &gas,
                &BakeSettings {
                    voxel_size: 0.0,
                    cutoff: 0.0
                },
                &()
            ),
            Err(BakeError::VoxelSize(_))
        ));
        assert!(matches!(
            bake(
                &gas,
                &BakeSettings {
                    voxel_size: 1e-5,
                    cutoff: 0.0
                },
                &()
            ),
            Err(BakeError::TooLarge { .. })
        ));
    }
}
