//! Frame sequences on the command line: `--frames A-B`, `--frame-step N`, `--skip-existing`,
//! and file names whose runs of `#` are the zero-padded frame number (`smoke.####.vdb` →
//! `smoke.0007.vdb`, Houdini's and Blender's convention).

use std::path::{Path, PathBuf};

use clap::Args;

use super::CliError;
use gasvdb::limits::MAX_FRAME;

/// Options that pick frames of a preset's `[animation]`.
#[derive(Debug, Args)]
pub struct FrameArgs {
    /// Frames to make, `A-B` or `N` (frame 1 is the still; frame f is at (f − 1) / fps
    /// seconds). Output names need a run of `#` for the frame number when there are
    /// several: `-o smoke.####.vdb`.
    #[arg(long, value_name = "A-B", value_parser = parse_range)]
    pub frames: Option<(u32, u32)>,
    /// Make every Nth frame of the range.
    #[arg(long, value_name = "N", default_value = "1", value_parser = parse_step, requires = "frames")]
    pub frame_step: u32,
    /// Leave frames whose output files exist (to resume an interrupted sequence).
    #[arg(long, requires = "frames")]
    pub skip_existing: bool,
}

impl FrameArgs {
    /// The frames asked for, in order; `None` for a still.
    pub fn list(&self) -> Option<Vec<u32>> {
        self.frames
            .map(|(a, b)| (a..=b).step_by(self.frame_step as usize).collect())
    }
}

/// Parses `A-B` or `N`.
pub fn parse_range(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("expected frames A-B or N with 1 <= A <= B <= {MAX_FRAME}, found `{s}`");
    let (a, b) = match s.split_once('-') {
        Some((a, b)) => (a.trim(), b.trim()),
        None => (s.trim(), s.trim()),
    };
    let (a, b) = (
        a.parse::<u32>().map_err(|_| bad())?,
        b.parse::<u32>().map_err(|_| bad())?,
    );
    if a >= 1 && a <= b && b <= MAX_FRAME {
        Ok((a, b))
    } else {
        Err(bad())
    }
}

fn parse_step(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("expected a frame step >= 1, found `{s}`")),
    }
}

/// True when `path` holds a run of `#`.
pub fn has_frame_number(path: &Path) -> bool {
    path.to_string_lossy().contains('#')
}

/// `path` with each run of `#` replaced by `frame`, zero-padded to the run's length.
pub fn frame_path(path: &Path, frame: u32) -> PathBuf {
    let text = path.to_string_lossy();
    let mut out = String::with_capacity(text.len() + 4);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '#' {
            let mut width = 1;
            while chars.peek() == Some(&'#') {
                chars.next();
                width += 1;
            }
            out.push_str(&format!("{frame:0width$}"));
        } else {
            out.push(c);
        }
    }
    PathBuf::from(out)
}

/// `1 frame` / `N frames`.
pub fn frames_phrase(n: usize) -> String {
    format!("{n} frame{}", if n == 1 { "" } else { "s" })
}

/// ` (K existing skipped)`, or nothing.
pub fn skipped_phrase(skipped: usize) -> String {
    if skipped > 0 {
        format!(" ({skipped} existing skipped)")
    } else {
        String::new()
    }
}

/// Creates the folder a frame's file goes into, as sequence writers do.
pub fn make_parent(path: &Path) -> Result<(), CliError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir)
            .map_err(|e| CliError::failure(format!("creating {}: {e}", dir.display()))),
        _ => Ok(()),
    }
}

/// Refuses a name without `#` for several frames, saying how to write one.
pub fn check_pattern(path: &Path, frames: usize) -> Result<(), CliError> {
    if frames > 1 && !has_frame_number(path) {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "frame".into());
        let ext = path
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        return Err(CliError::bad_input(format!(
            "`{}` names one file for {frames} frames: put a run of # where the frame number goes, e.g. {stem}.####{ext}",
            path.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_ranges() {
        assert_eq!(
            frame_path(Path::new("out/smoke.####.vdb"), 7),
            PathBuf::from("out/smoke.0007.vdb")
        );
        assert_eq!(
            frame_path(Path::new("a#.b##.vdb"), 12),
            PathBuf::from("a12.b12.vdb")
        );
        assert_eq!(
            frame_path(Path::new("plain.vdb"), 3),
            PathBuf::from("plain.vdb")
        );
        assert_eq!(parse_range("1-120"), Ok((1, 120)));
        assert_eq!(parse_range("57"), Ok((57, 57)));
        assert!(parse_range("0-3").is_err());
        assert!(parse_range("5-3").is_err());
        assert!(check_pattern(Path::new("s.vdb"), 3).is_err());
        assert!(check_pattern(Path::new("s.vdb"), 1).is_ok());
    }
}
