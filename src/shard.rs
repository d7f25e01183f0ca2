//! Sharded bakes: which leaves of one frame each of `N` balanced parts bakes, so that the
//! parts can be baked apart (by `N` tasks of a cluster, say).
//!
//! The leaves of the frame's index range that the model does not rule out, in index order
//! (x, then y, then z), each weighted by the voxels it evaluates. Shard `K` of `N` is the
//! run of them whose work starts in the `K`-th `N`-th of the total: the runs are
//! contiguous, cover every leaf once and have equal work to within one leaf, however the
//! gas is spread over its box. Leaves the model rules out cost nothing and are in no shard.
//!
//! The part files and the merge that joins them into exactly the file one bake writes are
//! the pipeline's ([`crate::pipeline::bake_shard`], [`crate::pipeline::merge_parts`]).

use std::ops::Range;
use std::str::FromStr;

use crate::limits::MAX_SHARDS;

/// Shard `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shard {
    /// Which part, 1 to `count`.
    pub index: u32,
    /// How many parts.
    pub count: u32,
}

impl Shard {
    /// The range of `weights` (each > 0, in order) that is this shard's: item `i` belongs
    /// to shard `⌊N · (work before i) / total⌋ + 1`.
    pub fn select(&self, weights: &[u64]) -> Range<usize> {
        let total: u128 = weights.iter().map(|&w| u128::from(w)).sum();
        if total == 0 {
            return 0..0;
        }
        let n = u128::from(self.count);
        let k = u128::from(self.index);
        let mut before = 0u128;
        let (mut start, mut end) = (weights.len(), weights.len());
        for (i, &w) in weights.iter().enumerate() {
            let owner = before * n / total + 1;
            if owner == k && start == weights.len() {
                start = i;
            }
            if owner > k {
                end = i;
                break;
            }
            before += u128::from(w);
        }
        start.min(end)..end
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `K/N` with 1 ≤ K ≤ N ≤ [`MAX_SHARDS`].
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("expected K/N with 1 <= K <= N <= {MAX_SHARDS}, found `{s}`");
        let (k, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let index: u32 = k.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if index < 1 || index > count || count > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_item_once_and_balance_the_work() {
        let weights: Vec<u64> = (0..1000u64).map(|i| 1 + (i * 7919) % 512).collect();
        let total: u64 = weights.iter().sum();
        for n in [1u32, 2, 3, 4, 7, 16, 999, 1000, 1500] {
            let mut next = 0;
            for k in 1..=n {
                let r = Shard { index: k, count: n }.select(&weights);
                assert_eq!(r.start, next, "{k}/{n}");
                next = r.end;
                let work: u64 = weights[r].iter().sum();
                // Equal shares to within one item's weight (≤ 512).
                assert!(
                    (work as f64 - total as f64 / n as f64).abs() <= 512.0,
                    "{k}/{n}: {work}"
                );
            }
            assert_eq!(next, weights.len(), "{n} shards");
        }
        assert_eq!(Shard { index: 1, count: 3 }.select(&[]), 0..0);
    }

    #[test]
    fn shard_names_parse_and_are_checked() {
        assert_eq!("2/4".parse(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "4", "a/b", "1/0", "-1/2", "1/999999"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
