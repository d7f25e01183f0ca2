//! Writes that lose nothing: the bytes go to a temporary file beside the target, are
//! fsynced, and the file is renamed over the target. An interrupted or failed write leaves
//! the previous file intact.
//!
//! - Temporary files have unique names (`.NAME.PID.RANDOM.gasvdb-tmp`, made by the
//!   `tempfile` crate), so two writes to one target never collide; a failed write removes
//!   its own. One killed mid-write (SIGKILL leaves no chance to clean up) is recognised by
//!   the next write to the same target, its process being gone, and removed.
//! - Writes respect the target: a symlink's file is updated (the link stays a link); the
//!   target's mode (and, for root, its owner) carry over; a read-only target is refused
//!   unless [`WriteOptions::force`] is set.
//! - A target that exists and is not a regular file (a device such as `/dev/null` or
//!   `/dev/full`, a pipe) is written directly: renaming over it would replace the device.
//! - Outputs that belong together are [`stage`]d one by one and then committed, so a
//!   failure in any leaves all of them as they were.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Suffix of gasvdb's temporary files.
pub const TEMP_SUFFIX: &str = ".gasvdb-tmp";

/// A writer that can also seek (to patch offsets after the fact).
pub trait WriteSeek: Write + io::Seek {}

impl<T: Write + io::Seek> WriteSeek for T {}

/// How to treat an existing target.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Replace a read-only target (its mode is kept).
    pub force: bool,
}

impl WriteOptions {
    /// Checks before any work that `path` may be written: not a directory, and not
    /// read-only unless forced.
    pub fn check(&self, path: &Path) -> io::Result<()> {
        let target = resolve(path);
        match fs::metadata(&target) {
            Ok(m) if m.is_dir() => Err(io::Error::new(
                io::ErrorKind::IsADirectory,
                "the target is a directory",
            )),
            Ok(m) if m.is_file() && m.permissions().readonly() && !self.force => {
                Err(io::Error::new(
                    io::ErrorKind::PermissionDenied,
                    "the target is read-only (--force replaces it)",
                ))
            }
            _ => Ok(()),
        }
    }
}

/// Readies `path` for a write before any work: [`WriteOptions::check`]s it and makes its
/// folder (and the folders above) if missing, as every command does for every output, so
/// that a missing folder is not found only once the work is done.
pub fn prepare(path: &Path, options: &WriteOptions) -> io::Result<()> {
    check_name(path)?;
    options.check(path)?;
    match resolve(path).parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => fs::create_dir_all(dir)
            .map_err(|e| io::Error::new(e.kind(), format!("creating {}: {e}", dir.display()))),
        _ => Ok(()),
    }
}

/// Refuses an output name with a control character (a newline, a tab, an escape): such a
/// name breaks the files that refer to it (a USD stage's asset paths, a shell's loops)
/// and is almost always a mistake.
pub fn check_name(path: &Path) -> io::Result<()> {
    let text = path.to_string_lossy();
    if let Some(c) = text.chars().find(|c| c.is_control()) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "the name holds the control character {:?}: choose a name without newlines, tabs or escapes",
                c
            ),
        ));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically. On error nothing is left at the temporary path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, &WriteOptions::default(), |w| w.write_all(bytes))
}

/// The file a write to `path` updates: the file a symlink points to (followed to the end,
/// even when it does not exist yet), else `path`.
fn resolve(path: &Path) -> PathBuf {
    crate::input::write_target(path)
}

/// Removes temporary files of earlier writes to `name` in `dir` whose process is gone.
/// Returns how many were removed. Names are compared as bytes: a name that is not UTF-8
/// never matches another's temporary files.
pub fn remove_stale(dir: &Path, name: &std::ffi::OsStr) -> usize {
    let mut prefix = b".".to_vec();
    prefix.extend_from_slice(name.as_encoded_bytes());
    prefix.push(b'.');
    remove_stale_matching(dir, &prefix)
}

/// Removes every temporary file gasvdb's writes left in `dir` whose process is gone,
/// whatever its target (a killed `render --apng` leaves its movie's, which a resume that
/// names no movie would never sweep). Returns how many were removed.
pub fn remove_stale_in(dir: &Path) -> usize {
    remove_stale_matching(dir, b".")
}

/// Removes the files of `dir` named `PREFIX…PID.RANDOM.gasvdb-tmp` whose process PID is gone.
fn remove_stale_matching(dir: &Path, prefix: &[u8]) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(rest) = file
            .as_encoded_bytes()
            .strip_prefix(prefix)
            .and_then(|rest| rest.strip_suffix(TEMP_SUFFIX.as_bytes()))
        else {
            continue;
        };
        // `NAME.PID.RANDOM` after the prefix: the pid is the second field from the end
        // (the name itself may hold dots; tempfile's random part holds none).
        let rest = String::from_utf8_lossy(rest);
        let mut fields = rest.rsplit('.');
        let pid = fields.nth(1).and_then(|p| p.parse::<u32>().ok());
        let gone = pid.is_some_and(|pid| {
            pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists()
        });
        if gone && fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Streams a file to `path` atomically: `write` fills a buffered, seekable temporary file
/// beside the target, which is then fsynced and renamed. A target that is not a regular
/// file (a device, a pipe) is written in place: its bytes are gathered in memory first and
/// written in one go (it cannot seek).
pub fn write_atomic_with(
    path: &Path,
    options: &WriteOptions,
    write: impl FnOnce(&mut dyn WriteSeek) -> io::Result<()>,
) -> io::Result<()> {
    options.check(path)?;
    if is_special(path) {
        let mut buffer = io::Cursor::new(Vec::new());
        write(&mut buffer)?;
        let mut f = fs::OpenOptions::new().write(true).open(resolve(path))?;
        f.write_all(buffer.get_ref())?;
        return f.flush();
    }
    stage(path, options, write)?.commit()
}

/// True when `path` (its symlinks followed) exists and is not a regular file: a device
/// such as `/dev/null` or `/dev/full`, a pipe, a socket. Such a target is written in place
/// and gets no companion file beside it (a sidecar next to `/dev/full` would land in the
/// system's device folder).
pub fn is_special(path: &Path) -> bool {
    fs::metadata(resolve(path)).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// A file written in full beside its target and fsynced, not yet renamed over it: several
/// outputs that belong together (a density file and its sidecar) are staged first and
/// committed together, so that a failure while writing any of them leaves every target as
/// it was. Dropping a `Staged` removes its temporary file.
#[derive(Debug)]
pub struct Staged {
    tmp: tempfile::TempPath,
    target: PathBuf,
    dir: PathBuf,
}

impl Staged {
    /// Renames the temporary file over the target and makes the rename durable.
    pub fn commit(self) -> io::Result<()> {
        self.tmp.persist(&self.target).map_err(|e| e.error)?;
        if let Ok(d) = File::open(&self.dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }

    /// The file the commit will replace.
    pub fn target(&self) -> &Path {
        &self.target
    }
}

/// Writes the file for `path` into a temporary file beside it and fsyncs it, leaving the
/// target untouched until [`Staged::commit`]. Regular files only: a target that is not
/// one ([`is_special`]) is refused (use [`write_atomic_with`], which writes it in place).
pub fn stage(
    path: &Path,
    options: &WriteOptions,
    write: impl FnOnce(&mut dyn WriteSeek) -> io::Result<()>,
) -> io::Result<Staged> {
    let mut w = StagedWriter::create(path, options)?;
    write(&mut w.file)?;
    w.finish()
}

/// A staged file being written a piece at a time (the frames of a movie as they are
/// rendered): [`finish`](Self::finish) fsyncs it into a [`Staged`] file to commit. Dropped
/// unfinished, it removes its temporary file.
#[derive(Debug)]
pub struct StagedWriter {
    file: io::BufWriter<File>,
    tmp: tempfile::TempPath,
    target: PathBuf,
    dir: PathBuf,
    existing: Option<fs::Metadata>,
}

impl StagedWriter {
    /// Starts the temporary file of `path` (a regular file or a new one).
    pub fn create(path: &Path, options: &WriteOptions) -> io::Result<StagedWriter> {
        options.check(path)?;
        let target = resolve(path);
        let existing = fs::metadata(&target).ok();
        if existing.as_ref().is_some_and(|m| !m.is_file()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "the target is not a regular file",
            ));
        }
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target.file_name().ok_or_else(|| {
            io::Error::new(io::ErrorKind::InvalidInput, "the path has no file name")
        })?;
        remove_stale(&dir, name);
        let mut prefix = std::ffi::OsString::from(".");
        prefix.push(name);
        prefix.push(format!(".{}.", std::process::id()));
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(TEMP_SUFFIX);
        // A new file gets the usual 0666 less the umask (tempfile's own default is 0600).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(fs::Permissions::from_mode(0o666));
        }
        let (file, tmp) = builder.tempfile_in(&dir)?.into_parts();
        Ok(StagedWriter {
            file: io::BufWriter::with_capacity(1 << 20, file),
            tmp,
            target,
            dir,
            existing,
        })
    }

    /// Flushes and fsyncs the file (with the old target's mode and owner): ready to commit.
    pub fn finish(self) -> io::Result<Staged> {
        let f = self.file.into_inner().map_err(|e| e.into_error())?;
        if let Some(meta) = &self.existing {
            keep_mode_and_owner(&f, meta)?;
        }
        f.sync_all()?;
        drop(f);
        Ok(Staged {
            tmp: self.tmp,
            target: self.target,
            dir: self.dir,
        })
    }
}

impl Write for StagedWriter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

/// Gives the new file the old one's permissions and, where allowed, its owner.
fn keep_mode_and_owner(f: &File, old: &fs::Metadata) -> io::Result<()> {
    f.set_permissions(old.permissions())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let new = f.metadata()?;
        if new.uid() != old.uid() || new.gid() != old.gid() {
            // Only root may give a file away; others keep their own ownership.
            let _ = std::os::unix::fs::fchown(f, Some(old.uid()), Some(old.gid()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gasvdb-atomic-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn replaces_the_target_and_leaves_no_temporary() {
        let dir = scratch("replace");
        let p = dir.join("out.bin");
        write_atomic(&p, b"first").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // A new file is readable by others, as files made by `create` are (umask 022).
            let mode = fs::metadata(&p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode & 0o044, 0o044 & !umask_guess(), "mode {mode:o}");
        }
        write_atomic(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        assert!(write_atomic(&dir.join("no/such/dir/x"), b"x").is_err());
        assert!(write_atomic(&dir, b"x").is_err());
        // A failing writer leaves the old file and no temporary.
        let e = write_atomic_with(&p, &WriteOptions::default(), |_| {
            Err(io::Error::other("boom"))
        });
        assert!(e.is_err());
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        // A device is written in place and its errors come through.
        write_atomic(Path::new("/dev/null"), b"x").unwrap();
        if Path::new("/dev/full").exists() {
            let e = write_atomic(Path::new("/dev/full"), &[0u8; 1 << 16]).unwrap_err();
            assert_eq!(e.raw_os_error(), Some(28), "{e}");
        }
        fs::remove_dir_all(&dir).ok();
    }

    /// The process's umask, read back from a file made the usual way.
    #[cfg(unix)]
    fn umask_guess() -> u32 {
        use std::os::unix::fs::PermissionsExt;
        let p = std::env::temp_dir().join(format!("gasvdb-umask-{}", std::process::id()));
        fs::write(&p, b"").unwrap();
        let mode = fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        fs::remove_file(&p).ok();
        0o666 & !mode
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_modes_and_read_only_targets() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("respect");
        let real = dir.join("real.vdb");
        let link = dir.join("link.vdb");
        fs::write(&real, b"old").unwrap();
        fs::set_permissions(&real, fs::Permissions::from_mode(0o640)).unwrap();
        std::os::unix::fs::symlink("real.vdb", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&real).unwrap(), b"new");
        assert_eq!(
            fs::metadata(&real).unwrap().permissions().mode() & 0o777,
            0o640
        );
        // Read-only: refused unless forced, mode kept when forced.
        fs::set_permissions(&real, fs::Permissions::from_mode(0o444)).unwrap();
        let e = write_atomic(&real, b"x").unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::PermissionDenied);
        assert_eq!(fs::read(&real).unwrap(), b"new");
        write_atomic_with(&real, &WriteOptions { force: true }, |w| {
            w.write_all(b"forced")
        })
        .unwrap();
        assert_eq!(fs::read(&real).unwrap(), b"forced");
        assert_eq!(
            fs::metadata(&real).unwrap().permissions().mode() & 0o777,
            0o444
        );
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = scratch("stale");
        let p = dir.join("out.vdb");
        // A pid far above any pid_max: its process is gone.
        let dead = dir.join(format!(".out.vdb.4194999.abc123{TEMP_SUFFIX}"));
        let alive = dir.join(format!(".out.vdb.{}.xyz{TEMP_SUFFIX}", std::process::id()));
        let other = dir.join(format!(".other.vdb.4194999.abc{TEMP_SUFFIX}"));
        for f in [&dead, &alive, &other] {
            fs::write(f, b"partial").unwrap();
        }
        write_atomic(&p, b"done").unwrap();
        assert!(!dead.exists(), "the dead process's temporary is removed");
        assert!(alive.exists(), "a live process's temporary is left alone");
        assert!(other.exists(), "another target's temporary is left alone");
        fs::remove_dir_all(&dir).ok();
    }
}
