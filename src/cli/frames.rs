//! Frame options on the command line: `--frames A-B`, `--frame-step N`, `--skip-existing`.
//! The patterns (`smoke.####.vdb`), ranges and loops are the library's
//! ([`gasvdb::pipeline::FramePattern`], [`gasvdb::pipeline::bake_sequence`]).

use clap::Args;

use super::{CliError, OutputArgs};
use gasvdb::pipeline::{FrameRange, SequenceOptions};

/// Options that pick frames of a preset's `[animation]` or of a `.vdb` sequence.
#[derive(Debug, Args)]
pub struct FrameArgs {
    /// Frames to make, `A-B` or `N`, 1 to 99999 (frame 1 is the still; frame f is at
    /// (f − 1) / fps seconds). Output names need a run of `#` for the frame number when
    /// there are several: `-o smoke.####.vdb`.
    #[arg(long, value_name = "A-B", value_parser = FrameRange::parse_span)]
    pub frames: Option<(u32, u32)>,
    /// Make every Nth frame of the range.
    #[arg(long, value_name = "N", default_value = "1", value_parser = parse_step, requires = "frames")]
    pub frame_step: u32,
    /// Leave frames whose output files exist (to resume an interrupted sequence).
    #[arg(long, requires = "frames")]
    pub skip_existing: bool,
}

impl FrameArgs {
    /// The frames asked for; `None` for a still.
    pub fn range(&self) -> Result<Option<FrameRange>, CliError> {
        match self.frames {
            None => Ok(None),
            Some((a, b)) => Ok(Some(FrameRange::new(a, b, self.frame_step)?)),
        }
    }

    /// How the sequence treats existing files.
    pub fn sequence(&self, out: &OutputArgs) -> SequenceOptions {
        SequenceOptions {
            skip_existing: self.skip_existing,
            write: out.write_options(),
            ..Default::default()
        }
    }
}

fn parse_step(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("expected a frame step >= 1, found `{s}`")),
    }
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
