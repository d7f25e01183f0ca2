//! The chapter's sweep through a table: every lattice column is a ray of the light (toward
//! a sun along its light-space axis, or out of a point light through its perspective), so
//! a point's optical path is the running sum of the density down its own column from the
//! light's side, and no value is interpolated from another column while the table is
//! built (an axis-aligned sweep re-interpolates at every few planes, and through the
//! convex exponential that blur darkens dense gas and draws streaks from a lamp).
//!
//! Along a column the density is integrated by the midpoint rule at no more than one
//! density step a sample; between stored blocks of a column the density is 0 (no support
//! is there: [`Layout::over`] stores every block a cell of the support touches), so the
//! sum carries over the gap unchanged. Columns of blocks are summed in parallel, each in
//! its own order, so the values are the same for any number of threads.

use glam::Vec3;
use rayon::prelude::*;

use super::lattice::Layout;
use crate::field::Sample;
use crate::grid::{LEAF_DIM, LEAF_SIZE};
use crate::progress::Progress;

/// Samples a column segment takes at most (a cell of 64 density steps).
const MAX_SAMPLES: f32 = 64.0;

/// One lattice column in the sampler's own coordinates ([`Sample::local`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Column {
    /// Where the column's point 0 is (the light's side).
    pub start: Vec3,
    /// From one point of the column to the next.
    pub along: Vec3,
    /// The world length from one point to the next.
    pub length: f32,
}

/// The values of `layout`'s stored blocks, in its block order: the running sums down the
/// columns `column(i, j)` gives, sampled by samplers `make` gives at steps of at most
/// `step` (world units); each column of blocks advances `progress` by its blocks.
pub(super) fn columns<S: Sample>(
    layout: &Layout,
    make: &(dyn Fn() -> S + Sync),
    step: f32,
    column: &(dyn Fn(u32, u32) -> Column + Sync),
    progress: &dyn Progress,
) -> Vec<[f32; LEAF_SIZE]> {
    let dims = layout.dims;
    let blocks = layout.stored_blocks();
    // Columns of blocks: runs of `blocks` (x slowest, z fastest) with the same (x, y).
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    for i in 1..=blocks.len() {
        if i == blocks.len() || blocks[i].truncate() != blocks[start].truncate() {
            runs.push((start, i));
            start = i;
        }
    }
    let n = LEAF_DIM as u32;
    let values: Vec<Vec<[f32; LEAF_SIZE]>> = runs
        .par_iter()
        .map_init(make, |sampler, &(a, b)| {
            let mut out = vec![[0.0f32; LEAF_SIZE]; b - a];
            let origin = blocks[a] * n;
            for li in 0..n {
                for lj in 0..n {
                    let (i, j) = (origin.x + li, origin.y + lj);
                    if i >= dims.x || j >= dims.y {
                        continue;
                    }
                    let c = column(i, j);
                    let samples = (c.length / step.max(1e-9)).ceil().clamp(1.0, MAX_SAMPLES) as u32;
                    let dt = c.length / samples as f32;
                    let mut sum = 0.0f32;
                    for (block, values) in blocks[a..b].iter().zip(out.iter_mut()) {
                        for lk in 0..n {
                            let k = block.z * n + lk;
                            if k >= dims.z {
                                break;
                            }
                            if k > 0 {
                                // The segment from point k − 1 to point k.
                                let first = c.start + c.along * ((k - 1) as f32);
                                let mut seg = 0.0f32;
                                for m in 0..samples {
                                    let x = first + c.along * ((m as f32 + 0.5) / samples as f32);
                                    seg += sampler.density_local(x);
                                }
                                sum += seg * dt;
                            }
                            values[((li << 6) | (lj << 3) | lk) as usize] = sum;
                        }
                    }
                }
            }
            progress.advance((b - a) as u64);
            out
        })
        .collect();
    values.into_iter().flatten().collect()
}
