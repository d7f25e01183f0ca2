//! Payload framing and compression of value arrays (§13): none, zlib or blosc, with the
//! size prefix and the stored (uncompressed) fallback; full or half floats.

use std::io::Read;

use half::f16;

use super::bytes::{ByteReader, ByteWriter};
use super::error::VdbError;
use super::format::*;

/// How a grid's value arrays are compressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Codec {
    /// Stored as is.
    None,
    /// zlib (RFC 1950), OpenVDB's `COMPRESS_ZIP`: files ~5 % smaller than blosc's, written
    /// ~5× slower.
    Zip,
    /// c-blosc 1.x frames with LZ4, OpenVDB's default `COMPRESS_BLOSC`, and ours: Blender,
    /// Houdini and OpenVDB read it, and it writes at the speed of the bake.
    #[default]
    Blosc,
}

impl Codec {
    /// The codec named by a grid's compression flags (blosc wins if both are set, as in OpenVDB).
    pub fn from_flags(flags: u32) -> Codec {
        if flags & COMPRESS_BLOSC != 0 {
            Codec::Blosc
        } else if flags & COMPRESS_ZIP != 0 {
            Codec::Zip
        } else {
            Codec::None
        }
    }

    /// The flag bit of this codec.
    pub fn flag(self) -> u32 {
        match self {
            Codec::None => 0,
            Codec::Zip => COMPRESS_ZIP,
            Codec::Blosc => COMPRESS_BLOSC,
        }
    }

    /// OpenVDB's name for the compression, as in the `file_compression` metadata.
    pub fn description(self, active_mask: bool) -> &'static str {
        match (self, active_mask) {
            (Codec::None, false) => "none",
            (Codec::None, true) => "active values",
            (Codec::Zip, false) => "zip",
            (Codec::Zip, true) => "zip + active values",
            (Codec::Blosc, false) => "blosc",
            (Codec::Blosc, true) => "blosc + active values",
        }
    }
}

/// Bytes per stored value.
pub(super) fn value_size(half: bool) -> usize {
    if half { 2 } else { 4 }
}

/// Appends `values` as little-endian f32, or f16 rounded to nearest even.
pub(super) fn encode_values(values: impl Iterator<Item = f32>, half: bool, out: &mut Vec<u8>) {
    if half {
        values.for_each(|v| out.extend_from_slice(&f16::from_f32(v).to_le_bytes()));
    } else {
        values.for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    }
}

/// Decodes stored values into `out` (whose length says how many).
pub(super) fn decode_values(bytes: &[u8], half: bool, out: &mut [f32]) {
    if half {
        for (o, c) in out.iter_mut().zip(bytes.chunks_exact(2)) {
            *o = f16::from_le_bytes([c[0], c[1]]).to_f32();
        }
    } else {
        for (o, c) in out.iter_mut().zip(bytes.chunks_exact(4)) {
            *o = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
        }
    }
}

/// `v` rounded through half precision, for values a half grid stores as f32 (§13).
pub fn round_to_half(v: f32) -> f32 {
    f16::from_f32(v).to_f32()
}

/// Appends a framed payload. `raw` is the encoded values; with a codec the frame is an i64
/// size prefix and compressed bytes, or the negated length and `raw` when compression does
/// not help. A half grid with nothing to store writes nothing, as OpenVDB reads it.
pub(super) fn write_payload(out: &mut Vec<u8>, raw: &[u8], codec: Codec, half: bool) {
    if codec == Codec::None || (half && raw.is_empty()) {
        out.extend_from_slice(raw);
        return;
    }
    if raw.is_empty() {
        out.put_i64(0);
        return;
    }
    let compressed = match codec {
        Codec::Zip => zlib_compress(raw),
        Codec::Blosc => blosc_compress(raw),
        Codec::None => None,
    };
    match compressed {
        Some(c) if c.len() < raw.len() => {
            out.put_i64(c.len() as i64);
            out.extend_from_slice(&c);
        }
        _ => {
            out.put_i64(-(raw.len() as i64));
            out.extend_from_slice(raw);
        }
    }
}

/// Reads a framed payload of exactly `n` decoded bytes.
pub(super) fn read_payload(
    r: &mut ByteReader<'_>,
    n: usize,
    codec: Codec,
    half: bool,
) -> Result<Vec<u8>, VdbError> {
    if codec == Codec::None || (half && n == 0) {
        return Ok(r.take(n, "values")?.to_vec());
    }
    let at = r.pos();
    let size = r.i64("compressed size")?;
    if size <= 0 {
        let stored = size.unsigned_abs();
        if stored != n as u64 {
            return Err(VdbError::Invalid {
                offset: at,
                what: format!("stored value array of {stored} bytes where {n} were expected"),
            });
        }
        return Ok(r.take(n, "stored values")?.to_vec());
    }
    if size as u64 > r.remaining() as u64 {
        return Err(VdbError::Invalid {
            offset: at,
            what: format!(
                "compressed size {size} exceeds the {} bytes left",
                r.remaining()
            ),
        });
    }
    let data = r.take(size as usize, "compressed values")?;
    if n == 0 {
        // OpenVDB writes an empty blosc frame for empty arrays; nothing to decode.
        return Ok(Vec::new());
    }
    let decoded = match codec {
        Codec::Zip => zlib_decompress(data, n),
        Codec::Blosc => blosc_decompress(data, n),
        Codec::None => None,
    };
    decoded.ok_or_else(|| VdbError::Invalid {
        offset: at,
        what: format!("{codec:?} data of {size} bytes does not decode to the {n} bytes expected"),
    })
}

fn zlib_compress(raw: &[u8]) -> Option<Vec<u8>> {
    use std::io::Write;
    let mut e = flate2::write::ZlibEncoder::new(
        Vec::with_capacity(raw.len() / 2),
        flate2::Compression::default(),
    );
    e.write_all(raw).ok()?;
    e.finish().ok()
}

fn zlib_decompress(data: &[u8], n: usize) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(n);
    // Read one byte more than expected to notice streams that decode to too much.
    flate2::read::ZlibDecoder::new(data)
        .take(n as u64 + 1)
        .read_to_end(&mut out)
        .ok()?;
    (out.len() == n).then_some(out)
}

/// Compresses with OpenVDB's settings: its `bloscCompress` passes a typesize of
/// `sizeof(float)` for every value type ("for optimal float and Vec3f compression", half
/// data included; `io/Compression.cc`).
fn blosc_compress(raw: &[u8]) -> Option<Vec<u8>> {
    let cap = raw.len() + BLOSC_MAX_OVERHEAD;
    let mut out = vec![0u8; cap];
    // SAFETY: `raw` is valid for `raw.len()` bytes, `out` for `cap` bytes, the compressor
    // name is NUL-terminated, and the call uses its own context (thread-safe).
    let written = unsafe {
        blosc_src::blosc_compress_ctx(
            BLOSC_LEVEL,
            BLOSC_SHUFFLE,
            BLOSC_TYPESIZE,
            raw.len(),
            raw.as_ptr().cast(),
            out.as_mut_ptr().cast(),
            cap,
            BLOSC_COMPRESSOR.as_ptr().cast(),
            raw.len(),
            1,
        )
    };
    if written <= 0 {
        return None;
    }
    out.truncate(written as usize);
    Some(out)
}

fn blosc_decompress(data: &[u8], n: usize) -> Option<Vec<u8>> {
    let mut nbytes = 0usize;
    // SAFETY: `data` is valid for `data.len()` bytes; validate reads at most that many.
    let valid =
        unsafe { blosc_src::blosc_cbuffer_validate(data.as_ptr().cast(), data.len(), &mut nbytes) };
    if valid != 0 || nbytes != n {
        return None;
    }
    let mut out = vec![0u8; n];
    // SAFETY: the frame was validated for `data.len()` bytes and decodes to `n` bytes,
    // which `out` holds; the call uses its own context.
    let got = unsafe {
        blosc_src::blosc_decompress_ctx(data.as_ptr().cast(), out.as_mut_ptr().cast(), n, 1)
    };
    (got >= 0 && got as usize == n).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_for_every_codec() {
        let smooth: Vec<f32> = (0..512).map(|i| (i as f32 * 0.01).sin()).collect();
        for codec in [Codec::None, Codec::Zip, Codec::Blosc] {
            for half in [false, true] {
                for values in [&smooth[..], &smooth[..2], &[][..]] {
                    let mut raw = Vec::new();
                    encode_values(values.iter().copied(), half, &mut raw);
                    let mut framed = Vec::new();
                    write_payload(&mut framed, &raw, codec, half);
                    let back = read_payload(&mut ByteReader::new(&framed), raw.len(), codec, half)
                        .unwrap();
                    assert_eq!(back, raw, "{codec:?} half={half} n={}", values.len());
                    let mut decoded = vec![0.0; values.len()];
                    decode_values(&back, half, &mut decoded);
                    for (a, b) in decoded.iter().zip(values) {
                        assert!((a - b).abs() <= if half { 1e-3 } else { 0.0 });
                    }
                }
            }
        }
    }

    #[test]
    fn compression_is_used_when_it_helps_and_tiny_arrays_are_stored() {
        let zeros = vec![0u8; 2048];
        for codec in [Codec::Zip, Codec::Blosc] {
            let mut framed = Vec::new();
            write_payload(&mut framed, &zeros, codec, false);
            assert!(framed.len() < 200, "{codec:?}: {}", framed.len());
            let mut framed = Vec::new();
            write_payload(&mut framed, &[0, 0, 0, 63, 0, 0, 128, 62], codec, false);
            // The reference's worked example: prefix -8, then the raw bytes.
            assert_eq!(&framed[..8], &(-8i64).to_le_bytes());
        }
    }

    #[test]
    fn corrupt_frames_are_errors() {
        let mut framed = Vec::new();
        let raw: Vec<u8> = (0..2048u32).map(|i| (i % 7) as u8).collect();
        write_payload(&mut framed, &raw, Codec::Blosc, false);
        for i in 8..framed.len().min(40) {
            let mut bad = framed.clone();
            bad[i] ^= 0x5a;
            let _ = read_payload(&mut ByteReader::new(&bad), raw.len(), Codec::Blosc, false);
        }
        assert!(
            read_payload(
                &mut ByteReader::new(&framed),
                raw.len() + 4,
                Codec::Blosc,
                false
            )
            .is_err()
        );
        let mut bad = framed.clone();
        bad[..8].copy_from_slice(&(-5i64).to_le_bytes());
        assert!(read_payload(&mut ByteReader::new(&bad), raw.len(), Codec::Zip, false).is_err());
    }
}
