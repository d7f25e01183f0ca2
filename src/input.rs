//! Files gasvdb reads: regular files only, their size checked before they are read, read
//! through a bounded reader; and the rule that no output of a command is one of its inputs.
//!
//! Every reader of the library (presets, OBJ meshes, `.vdb` and `.nvdb` files, sidecars,
//! shard parts, images to compare) opens its file through [`read_limited`], so no input
//! can block (a FIFO waiting for a writer) or grow memory past its limit (`/dev/zero`, a
//! file growing while it is read):
//!
//! - the path is `stat`ed first and refused unless it is a regular file (a symlink's
//!   target counts); the open itself is non-blocking and the open file is `fstat`ed again,
//!   so a FIFO swapped in between cannot block either;
//! - the size is checked against the caller's limit before a byte is read, and the read is
//!   `take(limit + 1)`, so a file that grows past its size while read is refused too.
//!
//! Outputs are compared with inputs by [`check_none_is_input`]: the same cleaned path, or
//! the same `(device, inode)` (a hard link or another spelling of one file), is refused.

use std::fs::File;
use std::io::{self, Read};
use std::path::{Path, PathBuf};

/// Refuses anything but a regular file (following symlinks), with a message saying what
/// it is instead.
fn require_regular(meta: &std::fs::Metadata) -> io::Result<()> {
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    let what = if t.is_dir() {
        "a directory"
    } else {
        special_kind(&t)
    };
    Err(io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{what}, not a regular file: gasvdb reads only regular files"),
    ))
}

/// What a file that is neither regular nor a directory is.
#[cfg(unix)]
fn special_kind(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_fifo() {
        "a pipe (FIFO)"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// What a file that is neither regular nor a directory is.
#[cfg(not(unix))]
fn special_kind(_: &std::fs::FileType) -> &'static str {
    "a device, pipe or link"
}

/// Opens `path` for reading; on Unix without blocking (a FIFO is refused, not waited on).
#[cfg(unix)]
fn open_nonblocking(path: &Path) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

/// Opens `path` for reading.
#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> io::Result<File> {
    File::open(path)
}

/// Opens the regular file at `path` without blocking (a FIFO put there after the check
/// is refused, not waited on) and returns it with its size.
pub(crate) fn open_regular(path: &Path) -> io::Result<(File, u64)> {
    require_regular(&std::fs::metadata(path)?)?;
    let file = open_nonblocking(path)?;
    let meta = file.metadata()?;
    require_regular(&meta)?;
    Ok((file, meta.len()))
}

/// The error of a file over its limit: `InvalidData` naming both sizes.
fn too_large(size: u64, limit: u64, what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!(
            "{} is more than the {} {what} may have",
            crate::limits::human_bytes(size),
            crate::limits::human_bytes(limit)
        ),
    )
}

/// Reads the regular file at `path`, refusing it before reading when it is larger than
/// `limit` bytes (`what` names the limit in the message: "a preset", "a .vdb file within
/// the memory limit"), and refusing it when it grows past `limit` while read.
pub(crate) fn read_limited(path: &Path, limit: u64, what: &str) -> io::Result<Vec<u8>> {
    read_limited_headed(path, limit, what, None)
}

/// What a binary file must start with for [`read_limited_headed`] to read it whole: one
/// of `magics`, which `kind` names in the refusal ("a .vdb file").
#[derive(Clone, Copy)]
pub(crate) struct Head<'a> {
    /// The file's kind, for the message.
    pub(crate) kind: &'a str,
    /// The byte strings a file of the kind may start with.
    pub(crate) magics: &'a [&'a [u8]],
}

/// [`read_limited`], and with `head` the file's first bytes checked against its magic
/// numbers before the rest is read or its memory allocated: a large file of another kind
/// (an archive named `.vdb`, a disk image) is refused at once, never read. The buffer is
/// reserved fallibly, so a size the machine cannot hold is an error too, not an abort.
pub(crate) fn read_limited_headed(
    path: &Path,
    limit: u64,
    what: &str,
    head: Option<Head<'_>>,
) -> io::Result<Vec<u8>> {
    let (file, size) = open_regular(path)?;
    if size > limit {
        return Err(too_large(size, limit, what));
    }
    let mut file = file.take(limit.saturating_add(1));
    let mut bytes = Vec::new();
    if let Some(h) = head {
        let n = h.magics.iter().map(|m| m.len()).max().unwrap_or(0);
        (&mut file).take(n as u64).read_to_end(&mut bytes)?;
        if !h.magics.iter().any(|m| bytes.starts_with(m)) {
            let hex = |b: &[u8]| b.iter().map(|x| format!("{x:02x}")).collect::<String>();
            let shortest = h.magics.iter().map(|m| m.len()).min().unwrap_or(0);
            let what = if bytes.len() < shortest {
                format!(
                    "{size} bytes: too short for {} (its magic number alone is {shortest})",
                    h.kind
                )
            } else {
                format!(
                    "not {}: at byte 0 it holds {}, where the format's magic number {} starts it (nothing more was read)",
                    h.kind,
                    hex(&bytes),
                    hex(h.magics[0])
                )
            };
            return Err(io::Error::new(io::ErrorKind::InvalidData, what));
        }
    }
    let rest = (size as usize).saturating_sub(bytes.len());
    bytes.try_reserve_exact(rest).map_err(|_| {
        io::Error::new(
            io::ErrorKind::OutOfMemory,
            format!("{size} bytes cannot be allocated on this machine to read {what}"),
        )
    })?;
    file.read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64, limit, what));
    }
    Ok(bytes)
}

/// The identity of an existing file: its canonical path and `(device, inode)`.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(PathBuf, (u64, u64))> {
    use std::os::unix::fs::MetadataExt;
    let meta = std::fs::metadata(path).ok()?;
    let canonical = std::fs::canonicalize(path).ok()?;
    Some((canonical, (meta.dev(), meta.ino())))
}

/// The identity of an existing file: its canonical path (hashed where Unix has an inode).
#[cfg(not(unix))]
fn identity(path: &Path) -> Option<(PathBuf, (u64, u64))> {
    let canonical = std::fs::canonicalize(path).ok()?;
    let h = canonical
        .as_os_str()
        .as_encoded_bytes()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
    Some((canonical, (0, h)))
}

/// A path made absolute and lexically cleaned, for comparing outputs that do not exist yet.
fn lexical(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    // A folder that exists is resolved (symlinks and all), so `dir/../x` and `x` agree.
    match (out.parent(), out.file_name()) {
        (Some(dir), Some(name)) => std::fs::canonicalize(dir)
            .map(|d| d.join(name))
            .unwrap_or(out),
        _ => out,
    }
}

/// Where a write to `path` lands: the target of its symlink chain (a dangling one's too,
/// as the atomic writer follows it), else `path` itself.
pub(crate) fn write_target(path: &Path) -> PathBuf {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::read_link(&p) {
            Ok(target) => {
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                }
            }
            Err(_) => break,
        }
    }
    p
}

/// What the output checks compare, computed once per path (so that a command's outputs are
/// checked in one pass however many frames it writes): the cleaned absolute path a write
/// would replace, and an existing file's `(device, inode)`. Two keys are one file when
/// their paths agree or both files exist with one identity (a hard link, a symlink).
#[derive(Clone, Debug)]
struct FileKey {
    path: PathBuf,
    id: Option<(u64, u64)>,
}

impl FileKey {
    fn of(path: &Path) -> FileKey {
        FileKey {
            path: lexical(&write_target(path)),
            id: identity(path).map(|(_, id)| id),
        }
    }
}

/// Keys by path and by identity, for finding a key among many at once.
#[derive(Default)]
struct FileKeys<'a> {
    by_path: std::collections::HashMap<PathBuf, &'a str>,
    by_id: std::collections::HashMap<(u64, u64), &'a str>,
}

impl<'a> FileKeys<'a> {
    /// Adds `key` named `what`; the name of a key already there that is the same file.
    fn insert(&mut self, key: FileKey, what: &'a str) -> Option<&'a str> {
        let before = self.get(&key);
        self.by_path.entry(key.path).or_insert(what);
        if let Some(id) = key.id {
            self.by_id.entry(id).or_insert(what);
        }
        before
    }

    fn get(&self, key: &FileKey) -> Option<&'a str> {
        self.by_path
            .get(&key.path)
            .or_else(|| key.id.and_then(|id| self.by_id.get(&id)))
            .copied()
    }
}

/// Refuses two outputs of one command that are the same file (the second would replace
/// the first): `Err` names both roles.
pub(crate) fn check_distinct(outputs: &[(&Path, &str)]) -> Result<(), String> {
    let mut seen = FileKeys::default();
    for (a, what_a) in outputs {
        if let Some(what_b) = seen.insert(FileKey::of(a), what_a) {
            return Err(format!(
                "`{}` is both {what_b} and {what_a}: one would replace the other; give them different names",
                a.display()
            ));
        }
    }
    Ok(())
}

/// Refuses an output that is one of `inputs` (each named by what it is: "the input",
/// "the input's sidecar", "the preset", "a mesh"), every key computed once: the first
/// output that is an input (its index), with the message for the caller to wrap.
pub(crate) fn check_none_is_input(
    outputs: &[(&Path, &str)],
    inputs: &[(&Path, &str)],
) -> Result<(), (usize, String)> {
    let shown: Vec<String> = inputs
        .iter()
        .map(|(p, w)| format!("{w} `{}`", p.display()))
        .collect();
    let mut keys = FileKeys::default();
    for ((p, _), s) in inputs.iter().zip(&shown) {
        keys.insert(FileKey::of(p), s);
    }
    for (i, (output, _)) in outputs.iter().enumerate() {
        if let Some(input) = keys.get(&FileKey::of(output)) {
            return Err((
                i,
                format!(
                    "is {input} of this command: writing it would destroy what is being read; choose another output"
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn regular_files_only_and_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        std::fs::write(&p, b"hello").unwrap();
        assert_eq!(read_limited(&p, 5, "a test file").unwrap(), b"hello");
        let e = read_limited(&p, 4, "a test file").unwrap_err();
        assert!(e.to_string().contains("a test file"), "{e}");
        let e = read_limited(dir.path(), 100, "x").unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let e = read_limited(Path::new("/dev/zero"), 100, "x").unwrap_err();
        assert!(e.to_string().contains("a device"), "{e}");
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = read_limited(&fifo, 100, "x").unwrap_err();
        assert!(e.to_string().contains("pipe"), "{e}");
    }

    #[test]
    fn outputs_against_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.vdb");
        std::fs::write(&a, b"x").unwrap();
        let link = dir.path().join("b.vdb");
        std::fs::hard_link(&a, &link).unwrap();
        let spelled = dir.path().join("sub/../a.vdb");
        let input = [(a.as_path(), "the input")];
        for alias in [&link, &spelled] {
            assert!(check_none_is_input(&[(alias, "out")], &input).is_err());
        }
        assert!(check_none_is_input(&[(&dir.path().join("c.vdb"), "out")], &input).is_ok());
        // A dangling symlink lands where it points.
        let dangling = dir.path().join("d.vdb");
        std::os::unix::fs::symlink(dir.path().join("e.vdb"), &dangling).unwrap();
        let e = dir.path().join("e.vdb");
        assert!(check_distinct(&[(&e, "one"), (&dangling, "two")]).is_err());
        let missing = dir.path().join("n.usda");
        assert!(check_distinct(&[(&missing, "the stage"), (&missing, "the file")]).is_err());
        assert!(check_distinct(&[(&a, "one"), (&missing, "two")]).is_ok());
    }
}
