//! Metadata blocks (file level and grid level share the encoding, §4): a count, then
//! name, type name, payload size and payload per entry.

use std::fmt;

use glam::{DVec3, IVec3, Vec3};

use super::bytes::{ByteReader, ByteWriter};
use super::error::VdbError;
use super::format::*;

/// One metadata value. Types this crate does not know are kept as raw bytes.
#[derive(Clone, Debug, PartialEq)]
pub enum MetaValue {
    /// `string`.
    String(String),
    /// `bool`.
    Bool(bool),
    /// `int32`.
    Int32(i32),
    /// `int64`.
    Int64(i64),
    /// `float`.
    Float(f32),
    /// `double`.
    Double(f64),
    /// `vec3i`.
    Vec3i(IVec3),
    /// `vec3s`.
    Vec3s(Vec3),
    /// `vec3d`.
    Vec3d(DVec3),
    /// Any other type, kept verbatim.
    Other {
        /// The type name.
        type_name: String,
        /// The payload.
        bytes: Vec<u8>,
    },
}

impl MetaValue {
    /// The type name written in the file.
    pub fn type_name(&self) -> &str {
        match self {
            MetaValue::String(_) => TYPE_STRING,
            MetaValue::Bool(_) => TYPE_BOOL,
            MetaValue::Int32(_) => TYPE_INT32,
            MetaValue::Int64(_) => TYPE_INT64,
            MetaValue::Float(_) => TYPE_FLOAT,
            MetaValue::Double(_) => TYPE_DOUBLE,
            MetaValue::Vec3i(_) => TYPE_VEC3I,
            MetaValue::Vec3s(_) => TYPE_VEC3S,
            MetaValue::Vec3d(_) => TYPE_VEC3D,
            MetaValue::Other { type_name, .. } => type_name,
        }
    }

    /// The string, for `String` values.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            MetaValue::String(s) => Some(s),
            _ => None,
        }
    }

    fn payload(&self) -> Vec<u8> {
        let mut p = Vec::new();
        match self {
            MetaValue::String(s) => p.extend_from_slice(s.as_bytes()),
            MetaValue::Bool(b) => p.push(*b as u8),
            MetaValue::Int32(v) => p.put_i32(*v),
            MetaValue::Int64(v) => p.put_i64(*v),
            MetaValue::Float(v) => p.put_f32(*v),
            MetaValue::Double(v) => p.put_f64(*v),
            MetaValue::Vec3i(v) => v.to_array().iter().for_each(|c| p.put_i32(*c)),
            MetaValue::Vec3s(v) => v.to_array().iter().for_each(|c| p.put_f32(*c)),
            MetaValue::Vec3d(v) => v.to_array().iter().for_each(|c| p.put_f64(*c)),
            MetaValue::Other { bytes, .. } => p.extend_from_slice(bytes),
        }
        p
    }

    fn decode(type_name: &str, payload: &[u8], offset: u64) -> Result<MetaValue, VdbError> {
        let mut r = ByteReader::new(payload);
        let bad = |what: &str| VdbError::Invalid {
            offset,
            what: format!(
                "metadata of type {type_name} has a {} byte payload ({what})",
                payload.len()
            ),
        };
        let fixed = |n: usize| {
            if payload.len() == n {
                Ok(())
            } else {
                Err(bad(&format!("expected {n}")))
            }
        };
        Ok(match type_name {
            TYPE_STRING => MetaValue::String(String::from_utf8_lossy(payload).into_owned()),
            TYPE_BOOL => {
                fixed(1)?;
                MetaValue::Bool(payload[0] != 0)
            }
            TYPE_INT32 => {
                fixed(4)?;
                MetaValue::Int32(r.i32("int32")?)
            }
            TYPE_INT64 => {
                fixed(8)?;
                MetaValue::Int64(r.i64("int64")?)
            }
            TYPE_FLOAT => {
                fixed(4)?;
                MetaValue::Float(r.f32("float")?)
            }
            TYPE_DOUBLE => {
                fixed(8)?;
                MetaValue::Double(r.f64("double")?)
            }
            TYPE_VEC3I => {
                fixed(12)?;
                MetaValue::Vec3i(r.ivec3("vec3i")?)
            }
            TYPE_VEC3S => {
                fixed(12)?;
                MetaValue::Vec3s(Vec3::new(r.f32("vec3s")?, r.f32("vec3s")?, r.f32("vec3s")?))
            }
            TYPE_VEC3D => {
                fixed(24)?;
                MetaValue::Vec3d(r.dvec3("vec3d")?)
            }
            _ => MetaValue::Other {
                type_name: type_name.to_string(),
                bytes: payload.to_vec(),
            },
        })
    }
}

impl fmt::Display for MetaValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MetaValue::String(s) => write!(f, "{s}"),
            MetaValue::Bool(b) => write!(f, "{b}"),
            MetaValue::Int32(v) => write!(f, "{v}"),
            MetaValue::Int64(v) => write!(f, "{v}"),
            MetaValue::Float(v) => write!(f, "{v}"),
            MetaValue::Double(v) => write!(f, "{v}"),
            MetaValue::Vec3i(v) => write!(f, "({}, {}, {})", v.x, v.y, v.z),
            MetaValue::Vec3s(v) => write!(f, "({}, {}, {})", v.x, v.y, v.z),
            MetaValue::Vec3d(v) => write!(f, "({}, {}, {})", v.x, v.y, v.z),
            MetaValue::Other { type_name, bytes } => {
                write!(f, "<{type_name}, {} bytes>", bytes.len())
            }
        }
    }
}

/// An ordered list of named metadata values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metadata {
    entries: Vec<(String, MetaValue)>,
}

impl Metadata {
    /// No entries.
    pub fn new() -> Self {
        Self::default()
    }

    /// The value called `name`.
    pub fn get(&self, name: &str) -> Option<&MetaValue> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// Sets `name` to `value`, replacing an entry of that name.
    pub fn insert(&mut self, name: impl Into<String>, value: MetaValue) {
        let name = name.into();
        match self.entries.iter_mut().find(|(n, _)| *n == name) {
            Some(entry) => entry.1 = value,
            None => self.entries.push((name, value)),
        }
    }

    /// Removes and returns `name`.
    pub fn remove(&mut self, name: &str) -> Option<MetaValue> {
        let i = self.entries.iter().position(|(n, _)| n == name)?;
        Some(self.entries.remove(i).1)
    }

    /// The entries in order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &MetaValue)> {
        self.entries.iter().map(|(n, v)| (n.as_str(), v))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when there are no entries.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Sorts entries by name, as OpenVDB writes them.
    pub fn sort(&mut self) {
        self.entries.sort_by(|a, b| a.0.cmp(&b.0));
    }

    /// Appends the block's bytes.
    pub fn write_to(&self, out: &mut Vec<u8>) {
        out.put_u32(self.entries.len() as u32);
        for (name, value) in &self.entries {
            out.put_str(name);
            out.put_str(value.type_name());
            let payload = value.payload();
            out.put_u32(payload.len() as u32);
            out.extend_from_slice(&payload);
        }
    }

    /// Reads a block.
    pub fn read(r: &mut ByteReader<'_>) -> Result<Metadata, VdbError> {
        let count = r.u32("metadata count")? as usize;
        // Each entry takes at least 12 bytes: a count larger than that is corrupt.
        if count > r.remaining() / 12 {
            return Err(r.invalid(format!(
                "metadata count {count} exceeds what the file can hold"
            )));
        }
        let mut entries = Vec::with_capacity(count);
        for _ in 0..count {
            let name = r.string("metadata name")?;
            let type_name = r.string("metadata type name")?;
            let size = r.u32("metadata size")? as usize;
            let offset = r.pos();
            let payload = r.take(size, "metadata payload")?;
            entries.push((name, MetaValue::decode(&type_name, payload, offset)?));
        }
        Ok(Metadata { entries })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_every_type() {
        let mut m = Metadata::new();
        m.insert("s", MetaValue::String("fog volume".into()));
        m.insert("b", MetaValue::Bool(true));
        m.insert("i", MetaValue::Int32(-3));
        m.insert("l", MetaValue::Int64(1 << 40));
        m.insert("f", MetaValue::Float(0.5));
        m.insert("d", MetaValue::Double(0.25));
        m.insert("v", MetaValue::Vec3i(IVec3::new(1, -2, 3)));
        m.insert("w", MetaValue::Vec3s(Vec3::new(1.0, 2.0, 3.0)));
        m.insert("x", MetaValue::Vec3d(DVec3::new(1.0, 2.0, 3.0)));
        m.insert(
            "o",
            MetaValue::Other {
                type_name: "__delayedload".into(),
                bytes: vec![1, 2, 3],
            },
        );
        let mut bytes = Vec::new();
        m.write_to(&mut bytes);
        let back = Metadata::read(&mut ByteReader::new(&bytes)).unwrap();
        assert_eq!(back, m);
        assert!(Metadata::read(&mut ByteReader::new(&bytes[..bytes.len() - 1])).is_err());
    }
}
