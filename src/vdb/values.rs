//! Value arrays of nodes (§12): a selection code, the inactive values and selection mask it
//! needs, then the framed payload (active values only, or all of them).

use super::bytes::{ByteReader, ByteWriter};
use super::codec::{
    Codec, decode_values, encode_values, read_payload, round_to_half, value_size, write_payload,
};
use super::error::VdbError;
use super::format::*;

#[inline]
fn bit(words: &[u64], i: usize) -> bool {
    words[i >> 6] >> (i & 63) & 1 == 1
}

/// How a node's value array is stored.
#[derive(Clone, Copy, Debug)]
pub struct ArrayFormat {
    /// The grid's codec.
    pub codec: Codec,
    /// Values stored as halves.
    pub half: bool,
    /// The grid's ACTIVE_MASK flag: selection codes 0–5 allowed.
    pub mask_compressed: bool,
    /// The tree's background.
    pub background: f32,
}

/// Appends the value array of a node with `values.len()` slots.
///
/// `active` is the node's value mask, `children` its child mask (internal nodes) — child
/// slots are neither stored as active nor counted among the inactive values. The code is
/// chosen as OpenVDB's writer does, from the distinct inactive values. For half grids with a
/// codec, a node with nothing to store is written whole (code 6), since vdb-rs misreads
/// the prefix-less empty payload OpenVDB writes there (reference §13).
pub fn write_value_array(
    out: &mut Vec<u8>,
    values: &[f32],
    active: &[u64],
    children: Option<&[u64]>,
    f: ArrayFormat,
) {
    let n = values.len();
    let is_child = |i: usize| children.is_some_and(|c| bit(c, i));
    let bg = f.background;
    let mut code = NO_MASK_AND_ALL_VALS;
    let (mut a, mut b) = (bg, bg);
    let mut selection: Option<Vec<u64>> = None;
    if f.mask_compressed {
        // The distinct inactive values, up to three (three means "store everything").
        let mut distinct: Vec<f32> = Vec::with_capacity(3);
        for (i, &v) in values.iter().enumerate() {
            if bit(active, i) || is_child(i) {
                continue;
            }
            if !distinct.iter().any(|d| d.to_bits() == v.to_bits()) {
                distinct.push(v);
                if distinct.len() > 2 {
                    break;
                }
            }
        }
        let is_bg = |v: f32| v == bg;
        let is_minus_bg = |v: f32| v == -bg;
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
                    MASK_AND_TWO_INACTIVE_VALS => values[i].to_bits() == b.to_bits(),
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
    let stored = |v: f32| if f.half { round_to_half(v) } else { v };
    if matches!(
        code,
        NO_MASK_AND_ONE_INACTIVE_VAL | MASK_AND_ONE_INACTIVE_VAL | MASK_AND_TWO_INACTIVE_VALS
    ) {
        out.put_f32(stored(a));
        if code == MASK_AND_TWO_INACTIVE_VALS {
            out.put_f32(stored(b));
        }
    }
    if let Some(sel) = &selection {
        for w in sel {
            out.extend_from_slice(&w.to_le_bytes());
        }
    }
    let mut raw = Vec::with_capacity(n * value_size(f.half));
    if code == NO_MASK_AND_ALL_VALS {
        encode_values(values.iter().copied(), f.half, &mut raw);
    } else {
        encode_values(
            (0..n).filter(|&i| bit(active, i)).map(|i| values[i]),
            f.half,
            &mut raw,
        );
    }
    write_payload(out, &raw, f.codec, f.half);
}

/// Reads the value array of a node into `out` (one entry per slot), given its value mask.
pub fn read_value_array(
    r: &mut ByteReader<'_>,
    out: &mut [f32],
    active: &[u64],
    f: ArrayFormat,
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
        a = r.f32("inactive value")?;
        if code == MASK_AND_TWO_INACTIVE_VALS {
            b = r.f32("second inactive value")?;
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
    let raw = read_payload(r, count * value_size(f.half), f.codec, f.half)?;
    if !partial {
        decode_values(&raw, f.half, out);
        return Ok(());
    }
    let mut packed = vec![0.0f32; count];
    decode_values(&raw, f.half, &mut packed);
    let mut next = packed.iter();
    for (i, slot) in out.iter_mut().enumerate() {
        *slot = if bit(active, i) {
            next.next().copied().unwrap_or(bg)
        } else {
            let on = selection.as_ref().is_some_and(|s| bit(s, i));
            match code {
                NO_MASK_OR_INACTIVE_VALS => bg,
                NO_MASK_AND_MINUS_BG => -bg,
                NO_MASK_AND_ONE_INACTIVE_VAL => a,
                MASK_AND_NO_INACTIVE_VALS => {
                    if on {
                        bg
                    } else {
                        -bg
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
