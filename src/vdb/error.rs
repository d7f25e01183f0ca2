//! Errors of the VDB reader and writer: malformed input, valid but unsupported input, I/O.

/// Why a VDB file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum VdbError {
    /// The bytes are not a valid VDB file: what is wrong and at which byte offset.
    #[error("invalid VDB at byte {offset}: {what}")]
    Invalid {
        /// Byte offset in the file where the problem was found.
        offset: u64,
        /// What is wrong.
        what: String,
    },
    /// The file is valid but uses something this reader does not support.
    #[error("unsupported VDB feature at byte {offset}: {what}")]
    Unsupported {
        /// Byte offset in the file.
        offset: u64,
        /// What is not supported.
        what: String,
    },
    /// The grids cannot be written as asked (e.g. two grids with one name).
    #[error("cannot write VDB: {0}")]
    Write(String),
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}
