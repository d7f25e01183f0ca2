//! Value arrays of nodes (§12): a selection code, the inactive values and selection mask it
//! needs, then the framed payload (active values only, or all of them).

use glam::Vec3;

use super::bytes::{ByteReader, ByteWriter};
use super::codec::{
    Codec, decode_values, encode_values, read_payload, round_to_half, value_size, write_payload,
};
use super::error::VdbError;
use super::format::*;
use crate::grid::Value;

/// A voxel value as the format stores it: floats (`FloatGrid`) or three floats
/// (`Vec3SGrid`, §20), each component a little-endian f32, or f16 in a half grid.
///
/// Format points for vectors, checked in OpenVDB's sources (`io/Compression.h`
/// `writeCompressedValues` and `MaskCompress`, `tree/RootNode.h`, `tree/InternalNode.h`,
/// `math/Vec3.h`): values are interleaved per voxel (x, y, z: 12 bytes, 6 as halves in a
/// half grid's value arrays); the selection codes are chosen as for floats, equality being
/// exact per component (`isExactlyEqual`) and "minus the background" the component-wise
/// negation (`math::negative`); the background (rounded to half in a half grid), root
/// tile values (unrounded) and the stored inactive values (rounded to half in a half grid)
/// are full 12-byte vectors; blosc shuffles by 4 bytes for every type.
pub(super) trait VdbValue: Value {
    /// The tree type of a grid of these values.
    const TREE_TYPE: &'static str;
    /// f32 components of a value.
    const COMPONENTS: usize;
    /// Appends the components.
    fn push_components(self, out: &mut Vec<f32>);
    /// The value of `COMPONENTS` components.
    fn from_components(c: &[f32]) -> Self;
    /// Component-wise negation (the format's "minus background").
    fn negated(self) -> Self;
    /// Equal bit for bit.
    fn same_bits(self, other: Self) -> bool;
    /// The value rounded through half precision, component by component.
    fn rounded_to_half(self) -> Self;
}

impl VdbValue for f32 {
    const TREE_TYPE: &'static str = FLOAT_TREE_TYPE;
    const COMPONENTS: usize = 1;
    fn push_components(self, out: &mut Vec<f32>) {
        out.push(self);
    }
    fn from_components(c: &[f32]) -> Self {
        c[0]
    }
    fn negated(self) -> Self {
        -self
    }
    fn same_bits(self, other: Self) -> bool {
        self.to_bits() == other.to_bits()
    }
    fn rounded_to_half(self) -> Self {
        round_to_half(self)
    }
}

impl VdbValue for Vec3 {
    const TREE_TYPE: &'static str = VEC3S_TREE_TYPE;
    const COMPONENTS: usize = 3;
    fn push_components(self, out: &mut Vec<f32>) {
        out.extend_from_slice(&self.to_array());
    }
    fn from_components(c: &[f32]) -> Self {
        Vec3::new(c[0], c[1], c[2])
    }
    fn negated(self) -> Self {
        -self
    }
    fn same_bits(self, other: Self) -> bool {
        self.to_array()
            .iter()
            .zip(other.to_array())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    }
    fn rounded_to_half(self) -> Self {
        Vec3::new(
            round_to_half(self.x),
            round_to_half(self.y),
            round_to_half(self.z),
        )
    }
}

/// Appends the components of `values`, encoded.
fn encode<V: VdbValue>(values: impl Iterator<Item = V>, half: bool, out: &mut Vec<u8>) {
    let mut flat = Vec::new();
    values.for_each(|v| v.push_components(&mut flat));
    encode_values(flat.into_iter(), half, out);
}

/// Reads one stored value (its components as f32, or as halves in a half grid's arrays).
pub(super) fn read_value<V: VdbValue>(r: &mut ByteReader<'_>, what: &str) -> Result<V, VdbError> {
    let mut c = [0.0f32; 3];
    for slot in c.iter_mut().take(V::COMPONENTS) {
        *slot = r.f32(what)?;
    }
    Ok(V::from_components(&c))
}

#[inline]
fn bit(words: &[u64], i: usize) -> bool {
    words[i >> 6] >> (i & 63) & 1 == 1
}

/// How a node's value array is stored.
#[derive(Clone, Copy, Debug)]
pub(super) struct ArrayFormat<V = f32> {
    /// The grid's codec.
    pub codec: Codec,
    /// Values stored as halves.
    pub half: bool,
    /// The grid's ACTIVE_MASK flag: selection codes 0–5 allowed.
    pub mask_compressed: bool,
    /// The tree's background.
    pub background: V,
}

/// Appends the value array of a node with `values.len()` slots.
///
/// `active` is the node's value mask, `children` its child mask (internal nodes) — child
/// slots are neither stored as active nor counted among the inactive values. The code is
/// chosen as OpenVDB's writer does, from the distinct inactive values. For half grids with a
/// codec, a node with nothing to store is written whole (code 6), since vdb-rs misreads
/// the prefix-less empty payload OpenVDB writes there (reference §13).
pub(super) fn write_value_array<V: VdbValue>(
    out: &mut Vec<u8>,
    values: &[V],
    active: &[u64],
    children: Option<&[u64]>,
    f: ArrayFormat<V>,
) {
    let n = values.len();
    let is_child = |i: usize| children.is_some_and(|c| bit(c, i));
    let bg = f.background;
    let mut code = NO_MASK_AND_ALL_VALS;
    let (mut a, mut b) = (bg, bg);
    let mut selection: Option<Vec<u64>> = None;
    if f.mask_compressed {
        // The distinct inactive values, up to three (three means "store everything").
        let mut distinct: Vec<V> = Vec::with_capacity(3);
        // A full mask has no inactive values to look at (most leaves of a dense gas).
        let full = children.is_none() && n % 64 == 0 && active.iter().all(|w| *w == u64::MAX);
        for (i, &v) in values.iter().enumerate().take(if full { 0 } else { n }) {
            if bit(active, i) || is_child(i) {
                continue;
            }
            if !distinct.iter().any(|d| d.same_bits(v)) {
                distinct.push(v);
                if distinct.len() > 2 {
                    break;
                }
            }
        }
        let is_bg = |v: V| v == bg;
        let is_minus_bg = |v: V| v == bg.negated();
        code = match distinct.as_slice() {
            [] => NO_MASK_OR_INACTIVE_VALS,
            [v] if is_bg(*v) => NO_MASK_OR_INACTIVE_VALS,
            [v] if is_minus_bg(*v) => NO_MASK_AND_MINUS_BG,
            [v] => {
                a = *v;
                NO_MASK_AND_ONE_INACTIVE_VAL
            }
            [v, w] if (is_bg(*v) && is_minus_bg(*w)) || (is_minus_bg(*v) && is_bg(*w)) => {
                MASK_AND_NO_INACTIVE_VALS
            }
            [v, w] if is_bg(*v) || is_bg(*w) => {
                a = if is_bg(*v) { *w } else { *v };
                MASK_AND_ONE_INACTIVE_VAL
            }
            [v, w] => {
                a = *v;
                b = *w;
                MASK_AND_TWO_INACTIVE_VALS
            }
            _ => NO_MASK_AND_ALL_VALS,
        };
        if matches!(
            code,
            MASK_AND_NO_INACTIVE_VALS | MASK_AND_ONE_INACTIVE_VAL | MASK_AND_TWO_INACTIVE_VALS
        ) {
            let mut sel = vec![0u64; n.div_ceil(64)];
            for i in 0..n {
                if bit(active, i) || is_child(i) {
                    continue;
                }
                let on = match code {
                    MASK_AND_TWO_INACTIVE_VALS => values[i].same_bits(b),
                    _ => is_bg(values[i]),
                };
                if on {
                    sel[i >> 6] |= 1 << (i & 63);
                }
            }
            selection = Some(sel);
        }
        let active_count: usize = active.iter().map(|w| w.count_ones() as usize).sum();
        if f.half && f.codec != Codec::None && active_count == 0 && code != NO_MASK_AND_ALL_VALS {
            code = NO_MASK_AND_ALL_VALS;
            selection = None;
        }
    }
    out.push(code);
    let stored = |v: V| if f.half { v.rounded_to_half() } else { v };
    let put = |out: &mut Vec<u8>, v: V| {
        let mut c = Vec::with_capacity(3);
        v.push_components(&mut c);
        c.iter().for_each(|x| out.put_f32(*x));
    };
    if matches!(
        code,
        NO_MASK_AND_ONE_INACTIVE_VAL | MASK_AND_ONE_INACTIVE_VAL | MASK_AND_TWO_INACTIVE_VALS
    ) {
        put(out, stored(a));
        if code == MASK_AND_TWO_INACTIVE_VALS {
            put(out, stored(b));
        }
    }
    if let Some(sel) = &selection {
        for w in sel {
            out.extend_from_slice(&w.to_le_bytes());
        }
    }
    let mut raw = Vec::with_capacity(n * V::COMPONENTS * value_size(f.half));
    if code == NO_MASK_AND_ALL_VALS {
        encode(values.iter().copied(), f.half, &mut raw);
    } else {
        encode(
            (0..n).filter(|&i| bit(active, i)).map(|i| values[i]),
            f.half,
            &mut raw,
        );
    }
    write_payload(out, &raw, f.codec, f.half);
}

/// Reads the value array of a node into `out` (one entry per slot), given its value mask.
pub(super) fn read_value_array<V: VdbValue>(
    r: &mut ByteReader<'_>,
    out: &mut [V],
    active: &[u64],
    f: ArrayFormat<V>,
) -> Result<(), VdbError> {
    let n = out.len();
    let at = r.pos();
    let code = r.u8("selection code")?;
    if code > NO_MASK_AND_ALL_VALS {
        return Err(VdbError::Invalid {
            offset: at,
            what: format!("selection code {code} (expected 0 to 6)"),
        });
    }
    let bg = f.background;
    let (mut a, mut b) = (bg, bg);
    if matches!(
        code,
        NO_MASK_AND_ONE_INACTIVE_VAL | MASK_AND_ONE_INACTIVE_VAL | MASK_AND_TWO_INACTIVE_VALS
    ) {
        a = read_value(r, "inactive value")?;
        if code == MASK_AND_TWO_INACTIVE_VALS {
            b = read_value(r, "second inactive value")?;
        }
    }
    let selection = if matches!(
        code,
        MASK_AND_NO_INACTIVE_VALS | MASK_AND_ONE_INACTIVE_VAL | MASK_AND_TWO_INACTIVE_VALS
    ) {
        let bytes = r.take(n / 8, "selection mask")?;
        Some(
            bytes
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
                .collect::<Vec<u64>>(),
        )
    } else {
        None
    };
    let partial = f.mask_compressed && code != NO_MASK_AND_ALL_VALS;
    let count = if partial {
        active.iter().map(|w| w.count_ones() as usize).sum()
    } else {
        n
    };
    let c = V::COMPONENTS;
    let raw = read_payload(r, count * c * value_size(f.half), f.codec, f.half)?;
    let mut flat = vec![0.0f32; count * c];
    decode_values(&raw, f.half, &mut flat);
    let packed: Vec<V> = flat.chunks_exact(c).map(V::from_components).collect();
    if !partial {
        out.copy_from_slice(&packed);
        return Ok(());
    }
    let mut next = packed.iter();
    for (i, slot) in out.iter_mut().enumerate() {
        *slot = if bit(active, i) {
            next.next().copied().unwrap_or(bg)
        } else {
            let on = selection.as_ref().is_some_and(|s| bit(s, i));
            match code {
                NO_MASK_OR_INACTIVE_VALS => bg,
                NO_MASK_AND_MINUS_BG => bg.negated(),
                NO_MASK_AND_ONE_INACTIVE_VAL => a,
                MASK_AND_NO_INACTIVE_VALS => {
                    if on {
                        bg
                    } else {
                        bg.negated()
                    }
                }
                MASK_AND_ONE_INACTIVE_VAL => {
                    if on {
                        bg
                    } else {
                        a
                    }
                }
                _ => {
                    if on {
                        b
                    } else {
                        a
                    }
                }
            }
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(values: &[f32], active: &[u64], f: ArrayFormat) -> (u8, Vec<f32>) {
        let mut bytes = Vec::new();
        write_value_array(&mut bytes, values, active, None, f);
        let mut out = vec![0.0; values.len()];
        read_value_array(&mut ByteReader::new(&bytes), &mut out, active, f).unwrap();
        (bytes[0], out)
    }

    #[test]
    fn all_seven_codes_round_trip() {
        let bg = 0.5;
        let mut active = vec![0u64; 8];
        for i in (0..512).step_by(3) {
            active[i >> 6] |= 1 << (i & 63);
        }
        let act = |i: usize| active[i >> 6] >> (i & 63) & 1 == 1;
        type Inactive = fn(usize) -> f32;
        let cases: [(u8, Inactive); 7] = [
            (0, |_| 0.5),
            (1, |_| -0.5),
            (2, |_| 7.0),
            (3, |i| if i % 2 == 0 { 0.5 } else { -0.5 }),
            (4, |i| if i % 2 == 0 { 0.5 } else { 9.0 }),
            (5, |i| if i % 2 == 0 { 1.0 } else { 2.0 }),
            (6, |i| i as f32),
        ];
        for (want_code, inactive) in cases {
            let values: Vec<f32> = (0..512)
                .map(|i| if act(i) { i as f32 * 0.25 } else { inactive(i) })
                .collect();
            for codec in [Codec::None, Codec::Zip, Codec::Blosc] {
                let f = ArrayFormat {
                    codec,
                    half: false,
                    mask_compressed: true,
                    background: bg,
                };
                let (code, out) = round_trip(&values, &active, f);
                assert_eq!(code, want_code);
                assert_eq!(out, values);
            }
        }
    }

    #[test]
    fn half_grids_with_a_codec_store_empty_nodes_whole() {
        let values = vec![0.0f32; 4096];
        let active = vec![0u64; 64];
        let f = ArrayFormat {
            codec: Codec::Zip,
            half: true,
            mask_compressed: true,
            background: 0.0,
        };
        let (code, out) = round_trip(&values, &active, f);
        assert_eq!(code, NO_MASK_AND_ALL_VALS);
        assert_eq!(out, values);
        let f = ArrayFormat {
            codec: Codec::None,
            ..f
        };
        assert_eq!(round_trip(&values, &active, f).0, NO_MASK_OR_INACTIVE_VALS);
    }

    #[test]
    fn without_active_mask_everything_is_stored() {
        let values: Vec<f32> = (0..512).map(|i| i as f32).collect();
        let active = vec![u64::MAX; 8];
        let f = ArrayFormat {
            codec: Codec::None,
            half: false,
            mask_compressed: false,
            background: 0.0,
        };
        let (code, out) = round_trip(&values, &active, f);
        assert_eq!(code, NO_MASK_AND_ALL_VALS);
        assert_eq!(out, values);
    }
}
