//! Writes that lose nothing: the bytes go to a temporary file beside the target, are
//! fsynced, and the file is renamed over the target. An interrupted or failed write leaves
//! the previous file intact and no partial file behind.
//!
//! A target that exists and is not a regular file (a device such as `/dev/null` or
//! `/dev/full`, a pipe) is written directly: renaming over it would replace the device.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A writer that can also seek (to patch offsets after the fact).
pub trait WriteSeek: Write + io::Seek {}

impl<T: Write + io::Seek> WriteSeek for T {}

/// Writes `bytes` to `path` atomically. On error nothing is left at the temporary path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams a file to `path` atomically: `write` fills a buffered, seekable temporary file
/// beside the target, which is then fsynced and renamed. A device target is filled in
/// memory first and written in one go (it cannot seek).
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn WriteSeek) -> io::Result<()>,
) -> io::Result<()> {
    if let Ok(meta) = fs::metadata(path)
        && !meta.is_file()
    {
        if meta.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::IsADirectory,
                "the target is a directory",
            ));
        }
        let mut buffer = io::Cursor::new(Vec::new());
        write(&mut buffer)?;
        let mut f = fs::OpenOptions::new().write(true).open(path)?;
        f.write_all(buffer.get_ref())?;
        return f.flush();
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the path has no file name"))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = io::BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        write(&mut f)?;
        let f = f.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)?;
        // Make the rename itself durable.
        if let Ok(d) = File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_target_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("gasvdb-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.bin");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        assert!(write_atomic(&dir.join("no/such/dir/x"), b"x").is_err());
        assert!(write_atomic(&dir, b"x").is_err());
        // A device is written in place and its errors come through.
        write_atomic(Path::new("/dev/null"), b"x").unwrap();
        if Path::new("/dev/full").exists() {
            let e = write_atomic(Path::new("/dev/full"), &[0u8; 1 << 16]).unwrap_err();
            assert_eq!(e.raw_os_error(), Some(28), "{e}");
        }
        fs::remove_dir_all(&dir).ok();
    }
}
