//! Little-endian encoding: a bounds-checked reader over the file's bytes that knows its
//! offset (for error messages), and the matching writer helpers.

use super::error::VdbError;

/// Reads little-endian values from a byte slice; every read is bounds-checked.
pub struct ByteReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    /// A reader at offset 0.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    /// The current offset.
    pub fn pos(&self) -> u64 {
        self.pos as u64
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// The total length of the input.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// True for an empty input.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// Moves to absolute offset `pos`, which must lie within the input.
    pub fn seek(&mut self, pos: u64, what: &str) -> Result<(), VdbError> {
        if pos > self.bytes.len() as u64 {
            return Err(self.invalid(format!(
                "{what} points to byte {pos}, past the end of the file ({} bytes)",
                self.bytes.len()
            )));
        }
        self.pos = pos as usize;
        Ok(())
    }

    /// An [`VdbError::Invalid`] at the current offset.
    pub fn invalid(&self, what: impl Into<String>) -> VdbError {
        VdbError::Invalid {
            offset: self.pos as u64,
            what: what.into(),
        }
    }

    /// An [`VdbError::Unsupported`] at the current offset.
    pub fn unsupported(&self, what: impl Into<String>) -> VdbError {
        VdbError::Unsupported {
            offset: self.pos as u64,
            what: what.into(),
        }
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], VdbError> {
        if n > self.remaining() {
            return Err(self.invalid(format!(
                "unexpected end of file reading {what}: {n} bytes needed, {} left",
                self.remaining()
            )));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], VdbError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, what)?);
        Ok(a)
    }

    /// A byte.
    pub fn u8(&mut self, what: &str) -> Result<u8, VdbError> {
        Ok(self.array::<1>(what)?[0])
    }

    /// A u32.
    pub fn u32(&mut self, what: &str) -> Result<u32, VdbError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    /// An i32.
    pub fn i32(&mut self, what: &str) -> Result<i32, VdbError> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }

    /// An i64.
    pub fn i64(&mut self, what: &str) -> Result<i64, VdbError> {
        Ok(i64::from_le_bytes(self.array(what)?))
    }

    /// An f32.
    pub fn f32(&mut self, what: &str) -> Result<f32, VdbError> {
        Ok(f32::from_le_bytes(self.array(what)?))
    }

    /// An f64.
    pub fn f64(&mut self, what: &str) -> Result<f64, VdbError> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    /// Three i32.
    pub fn ivec3(&mut self, what: &str) -> Result<glam::IVec3, VdbError> {
        Ok(glam::IVec3::new(
            self.i32(what)?,
            self.i32(what)?,
            self.i32(what)?,
        ))
    }

    /// Three f64.
    pub fn dvec3(&mut self, what: &str) -> Result<glam::DVec3, VdbError> {
        Ok(glam::DVec3::new(
            self.f64(what)?,
            self.f64(what)?,
            self.f64(what)?,
        ))
    }

    /// A length-prefixed string (u32 length, bytes); must be UTF-8.
    pub fn string(&mut self, what: &str) -> Result<String, VdbError> {
        let n = self.u32(what)? as usize;
        let start = self.pos;
        let bytes = self.take(n, what)?;
        String::from_utf8(bytes.to_vec()).map_err(|_| VdbError::Invalid {
            offset: start as u64,
            what: format!("{what} is not UTF-8"),
        })
    }
}

/// Appends little-endian values to a byte vector.
pub(super) trait ByteWriter {
    /// A u32.
    fn put_u32(&mut self, v: u32);
    /// An i32.
    fn put_i32(&mut self, v: i32);
    /// An i64.
    fn put_i64(&mut self, v: i64);
    /// An f32.
    fn put_f32(&mut self, v: f32);
    /// An f64.
    fn put_f64(&mut self, v: f64);
    /// A u32 length and the bytes.
    fn put_str(&mut self, s: &str);
}

impl ByteWriter for Vec<u8> {
    fn put_u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_i32(&mut self, v: i32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_i64(&mut self, v: i64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_f32(&mut self, v: f32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_f64(&mut self, v: f64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn put_str(&mut self, s: &str) {
        self.put_u32(s.len() as u32);
        self.extend_from_slice(s.as_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_truncation() {
        let mut v = Vec::new();
        v.put_u32(7);
        v.put_str("density");
        v.put_f64(0.5);
        let mut r = ByteReader::new(&v);
        assert_eq!(r.u32("a").unwrap(), 7);
        assert_eq!(r.string("b").unwrap(), "density");
        assert_eq!(r.f64("c").unwrap(), 0.5);
        assert!(matches!(
            r.u8("d"),
            Err(VdbError::Invalid { offset: 23, .. })
        ));
        // A huge string length fails without allocating.
        let mut v = Vec::new();
        v.put_u32(u32::MAX);
        assert!(ByteReader::new(&v).string("name").is_err());
    }
}
