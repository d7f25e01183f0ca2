//! The OpenVDB `.vdb` file format (format 224) for float grids: a writer and its mirror, a
//! reader. It knows nothing of gases: it turns [`Grid`]s with names and metadata into bytes
//! and back. The format is described in `docs/reference/openvdb-format.md`; section
//! numbers in comments (§n) refer to it.
//!
//! | layer | module |
//! |---|---|
//! | constants, named once | `format.rs` |
//! | little-endian bytes with offsets | `bytes.rs` |
//! | metadata blocks | `metadata.rs` |
//! | transforms (maps) | `map.rs` |
//! | payload framing, zlib, blosc, half floats | `codec.rs` |
//! | node value arrays and selection codes | `values.rs` |
//! | whole files | `write.rs`, `read.rs` |
//!
//! The layers are private; what callers need is re-exported here.

mod bytes;
mod codec;
mod error;
mod format;
mod map;
mod metadata;
mod read;
mod values;
mod write;

use std::path::Path;

use crate::atomic_file::WriteOptions;

pub use codec::{Codec, round_to_half};
pub use error::VdbError;
pub use format::{CLASS_FOG_VOLUME, CLASS_LEVEL_SET, FILE_VERSION, MAGIC, META_CLASS};
pub use metadata::{MetaValue, Metadata};

use crate::grid::Grid;

/// How a grid's values are stored on disk.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Storage {
    /// zlib, blosc or none.
    pub codec: Codec,
    /// Leaf values and tile tables as half floats (`_HalfFloat`).
    pub half: bool,
}

/// A named grid (floats, or vectors for `VdbGrid<Vec3>`) with its metadata, as written to
/// or read from a file.
#[derive(Clone, Debug)]
pub struct VdbGrid<V: crate::grid::Value = f32> {
    /// The grid's name (unique in a file).
    pub name: String,
    /// Metadata; on writing, `name`, the `file_*` statistics and `is_saved_as_half_float`
    /// are set by the writer.
    pub metadata: Metadata,
    /// The values and the transform.
    pub grid: Grid<V>,
    /// How the values are stored.
    pub storage: Storage,
}

impl<V: crate::grid::Value> VdbGrid<V> {
    /// The grid's `class` metadata (`fog volume`, …), if any.
    pub fn class(&self) -> Option<&str> {
        self.metadata
            .get(format::META_CLASS)
            .and_then(MetaValue::as_str)
    }
}

/// A grid to write: floats or vectors.
#[derive(Clone, Copy, Debug)]
pub enum GridRef<'a> {
    /// A float grid.
    Float(&'a VdbGrid),
    /// A vec3s grid.
    Vector(&'a VdbGrid<glam::Vec3>),
}

impl GridRef<'_> {
    /// The grid's name.
    pub fn name(&self) -> &str {
        match self {
            GridRef::Float(g) => &g.name,
            GridRef::Vector(g) => &g.name,
        }
    }
}

/// Float grids as grids to write.
pub fn floats(grids: &[VdbGrid]) -> Vec<GridRef<'_>> {
    grids.iter().map(GridRef::Float).collect()
}

/// One grid descriptor of a file that was read.
#[derive(Clone, Debug)]
pub struct FileGrid {
    /// The descriptor's unique name.
    pub name: String,
    /// The grid type, e.g. `Tree_float_5_4_3`.
    pub type_name: String,
    /// The transform's map type as stored, for float grids.
    pub map_name: Option<String>,
    /// The grid, when it is a float grid.
    pub grid: Option<VdbGrid>,
    /// The grid, when it is a vec3s grid (a velocity).
    pub vector: Option<VdbGrid<glam::Vec3>>,
    /// Why the grid was not read (another value type, instancing).
    pub skipped: Option<String>,
}

/// A file that was read.
#[derive(Clone, Debug)]
pub struct VdbFile {
    /// File format version.
    pub version: u32,
    /// Library version that wrote the file.
    pub library: (u32, u32),
    /// The file's UUID.
    pub uuid: String,
    /// File-level metadata.
    pub metadata: Metadata,
    /// The grids, in file order.
    pub grids: Vec<FileGrid>,
}

impl VdbFile {
    /// The float grid called `name`.
    pub fn grid(&self, name: &str) -> Option<&VdbGrid> {
        self.grids
            .iter()
            .filter_map(|g| g.grid.as_ref())
            .find(|g| g.name == name)
    }
}

/// The bytes of a `.vdb` file holding `grids`.
pub fn to_bytes(grids: &[VdbGrid], file_metadata: &Metadata) -> Result<Vec<u8>, VdbError> {
    write::encode(&floats(grids), file_metadata)
}

/// Writes `grids` to `path` atomically (temporary file, fsync, rename), streaming the
/// leaf buffers as they are encoded; returns the size.
pub fn write_file(
    path: &Path,
    grids: &[VdbGrid],
    file_metadata: &Metadata,
) -> Result<u64, VdbError> {
    write_file_with(
        path,
        &floats(grids),
        file_metadata,
        &WriteOptions::default(),
    )
}

/// [`write_file`] with a choice about an existing target (replace a read-only one).
pub fn write_file_with(
    path: &Path,
    grids: &[GridRef<'_>],
    file_metadata: &Metadata,
    options: &WriteOptions,
) -> Result<u64, VdbError> {
    write_file_reporting(path, grids, file_metadata, options, &())
}

/// [`write_file_with`], reporting the leaves written to `progress` (its total is the
/// grids' leaf count).
pub fn write_file_reporting(
    path: &Path,
    grids: &[GridRef<'_>],
    file_metadata: &Metadata,
    options: &WriteOptions,
    progress: &dyn crate::progress::Progress,
) -> Result<u64, VdbError> {
    write::check(grids)?;
    let mut size = 0;
    crate::atomic_file::write_atomic_with(
        path,
        options,
        encoder(grids, file_metadata, progress, &mut size),
    )
    .map_err(io_error(path))?;
    Ok(size)
}

/// The file's bytes streamed into a writer, its size left in `size`.
fn encoder<'a>(
    grids: &'a [GridRef<'_>],
    file_metadata: &'a Metadata,
    progress: &'a dyn crate::progress::Progress,
    size: &'a mut u64,
) -> impl FnOnce(&mut dyn crate::atomic_file::WriteSeek) -> std::io::Result<()> + 'a {
    move |mut w| {
        *size = write::write_to(&mut w, grids, file_metadata, progress)?;
        Ok(())
    }
}

/// An I/O error of writing `path`.
fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> VdbError + '_ {
    move |source| VdbError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `grids` for `path` into a staged temporary file ([`crate::atomic_file::stage`]),
/// renamed over `path` only by [`Staged::commit`](crate::atomic_file::Staged::commit):
/// for outputs that must appear together or not at all. Returns the stage and the size.
pub fn stage_file(
    path: &Path,
    grids: &[GridRef<'_>],
    file_metadata: &Metadata,
    options: &WriteOptions,
    progress: &dyn crate::progress::Progress,
) -> Result<(crate::atomic_file::Staged, u64), VdbError> {
    write::check(grids)?;
    let mut size = 0;
    let staged = crate::atomic_file::stage(
        path,
        options,
        encoder(grids, file_metadata, progress, &mut size),
    )
    .map_err(io_error(path))?;
    Ok((staged, size))
}

/// Parses the bytes of a `.vdb` file.
pub fn from_bytes(bytes: &[u8]) -> Result<VdbFile, VdbError> {
    read::decode(bytes)
}

/// Reads a `.vdb` file of at most [`crate::limits::DEFAULT_MAX_MEMORY`] bytes
/// ([`read_file_within`]).
pub fn read_file(path: &Path) -> Result<VdbFile, VdbError> {
    read_file_within(path, crate::limits::DEFAULT_MAX_MEMORY)
}

/// Reads a `.vdb` file of at most `limit` bytes. Only regular files are read (a pipe would
/// block the open, a device such as `/dev/zero` never ends), through
/// [`crate::input::read_limited`]: a larger file is refused before it is read, and
/// anything that does not start with the VDB magic number is refused once read.
pub fn read_file_within(path: &Path, limit: u64) -> Result<VdbFile, VdbError> {
    let magic = format::MAGIC.to_le_bytes();
    let head = crate::input::Head {
        kind: "a .vdb file",
        magics: &[&magic],
    };
    let bytes = crate::input::read_limited_headed(
        path,
        limit,
        "a .vdb file read within the memory limit",
        Some(head),
    )
    .map_err(|source| VdbError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    from_bytes(&bytes)
}
