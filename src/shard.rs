//! Sharded bakes: one frame's leaves split into `N` balanced parts that are baked apart
//! (by `N` tasks of a cluster, say), and the merge that joins the parts into exactly the
//! file one bake writes.
//!
//! - **Which leaves**: the leaves of the frame's index range that the model does not rule
//!   out, in index order (x, then y, then z), each weighted by the voxels it evaluates.
//!   Shard `K` of `N` is the run of them whose work starts in the `K`-th `N`-th of the
//!   total: the runs are contiguous, cover every leaf once and have equal work to within
//!   one leaf, however the gas is spread over its box. Leaves the model rules out cost
//!   nothing and are in no shard.
//! - **A part file** holds the shard's `density` grid as the model's values (before the
//!   bake's value scaling, axis turn and transform scaling, which the merge applies), in
//!   full 32-bit floats, no shadow tables, and in its metadata the preset, the bake's
//!   options ([`encode_options`]), `K/N` and the id of the whole bake.
//! - **The merge** ([`crate::pipeline::merge_parts`]) checks that the parts belong
//!   together (the same bake id, the same `N`, each `K` once), joins their leaves and tiles
//!   one part at a time, and finishes the bake as `bake` does: shadow tables from the
//!   joined density, value scaling, metadata. The result and its sidecar are byte for byte
//!   what one `gasvdb bake` with the same options writes.

use std::ops::Range;
use std::str::FromStr;

use crate::grid::UpAxis;
use crate::limits::MAX_SHARDS;
use crate::pipeline::{BakeOptions, DensityValues};
use crate::shadow::ShadowSource;
use crate::vdb::{Codec, Storage};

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

/// The bake options of a part, as text: `key=value` pairs separated by `;`, floats as the
/// hex of their bits (so they come back exactly), with `in_file` (tables written into the
/// density's file rather than a sidecar).
pub fn encode_options(o: &BakeOptions, in_file: bool) -> String {
    let bits = |x: f32| format!("{:08x}", x.to_bits());
    let codec = match o.storage.codec {
        Codec::None => "none",
        Codec::Zip => "zip",
        Codec::Blosc => "blosc",
    };
    let values = match o.values {
        DensityValues::Raw => "raw".to_string(),
        DensityValues::Extinction => "extinction".to_string(),
        DensityValues::Scaled(k) => format!("scaled:{}", bits(k)),
    };
    format!(
        "cutoff={};codec={codec};half={};shadows={};up={};frame={};values={values};scale={};in_file={in_file}",
        bits(o.cutoff),
        o.storage.half,
        o.shadows.map_or("none", ShadowSource::name),
        o.up.name(),
        o.frame.map_or("none".to_string(), |f| f.to_string()),
        bits(o.scale),
    )
}

/// The options [`encode_options`] wrote, or what is wrong with the text.
pub fn decode_options(s: &str) -> Result<(BakeOptions, bool), String> {
    let mut o = BakeOptions::default();
    let mut in_file = false;
    let float = |v: &str| {
        u32::from_str_radix(v, 16)
            .map(f32::from_bits)
            .map_err(|_| format!("`{v}` is not a float's bits"))
    };
    let mut seen = 0;
    for pair in s.split(';') {
        let (key, v) = pair
            .split_once('=')
            .ok_or_else(|| format!("`{pair}` is not key=value"))?;
        let wrong = || format!("`{key}` = `{v}` is not understood");
        match key {
            "cutoff" => o.cutoff = float(v)?,
            "codec" => {
                o.storage.codec = match v {
                    "none" => Codec::None,
                    "zip" => Codec::Zip,
                    "blosc" => Codec::Blosc,
                    _ => return Err(wrong()),
                }
            }
            "half" => o.storage.half = v.parse().map_err(|_| wrong())?,
            "shadows" => {
                o.shadows = match v {
                    "none" => None,
                    "grid" => Some(ShadowSource::Grid),
                    "model" => Some(ShadowSource::Model),
                    _ => return Err(wrong()),
                }
            }
            "up" => {
                o.up = match v {
                    "y" => UpAxis::Y,
                    "z" => UpAxis::Z,
                    _ => return Err(wrong()),
                }
            }
            "frame" => {
                o.frame = match v {
                    "none" => None,
                    f => Some(f.parse().map_err(|_| wrong())?),
                }
            }
            "values" => {
                o.values = match v.split_once(':') {
                    None if v == "raw" => DensityValues::Raw,
                    None if v == "extinction" => DensityValues::Extinction,
                    Some(("scaled", k)) => DensityValues::Scaled(float(k)?),
                    _ => return Err(wrong()),
                }
            }
            "scale" => o.scale = float(v)?,
            "in_file" => in_file = v.parse().map_err(|_| wrong())?,
            _ => return Err(format!("unknown option `{key}`")),
        }
        seen += 1;
    }
    if seen != 9 {
        return Err(format!("expected 9 options, found {seen}"));
    }
    Ok((o, in_file))
}

/// How a part stores its density: the bake's codec, always full floats (the merge must see
/// the exact values; half floats are applied when the merged grid is written).
pub fn part_storage(storage: Storage) -> Storage {
    Storage {
        codec: storage.codec,
        half: false,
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

    #[test]
    fn options_round_trip() {
        let o = BakeOptions {
            cutoff: 0.125,
            storage: Storage {
                codec: Codec::Blosc,
                half: true,
            },
            shadows: Some(ShadowSource::Model),
            up: UpAxis::Z,
            frame: Some(17),
            values: DensityValues::Scaled(3.3),
            scale: 0.01,
        };
        let s = encode_options(&o, true);
        assert_eq!(decode_options(&s), Ok((o, true)));
        let d = BakeOptions::default();
        assert_eq!(decode_options(&encode_options(&d, false)), Ok((d, false)));
        assert!(decode_options("cutoff=00000000").is_err());
        assert!(decode_options(&s.replace("codec=blosc", "codec=lz4")).is_err());
    }
}
