//! Frame sequences: file names whose runs of `#` are the zero-padded frame number
//! (`smoke.####.vdb` → `smoke.0007.vdb`, Houdini's and Blender's convention), frame
//! ranges, and the loops that bake or render frames one file each, for the command line,
//! the Python package and any other caller alike.
//!
//! Everything that can be checked is checked before the first frame: the options, every
//! frame's time (its moving solid space must stay in the lattice's range), every output's
//! name and folder, and for a rendered `.vdb` sequence that every input frame is there. A
//! frame made in a sequence is byte for byte the frame made alone.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::{BakeOptions, BakeSummary, JobError, RenderJob, RenderOptions, RenderSummary};
use super::{bake_preset, check_output, render};
use crate::atomic_file::{self, StagedWriter, WriteOptions};
use crate::limits::MAX_FRAME;
use crate::preset::LoadedPreset;
use crate::progress::Progress;
use crate::render::ApngWriter;

/// A file name for frames: each run of `#` is the frame number, zero-padded to the run's
/// length. A name without `#` names one file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePattern(PathBuf);

impl FramePattern {
    /// The pattern `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        FramePattern(path.into())
    }

    /// The pattern as written.
    pub fn as_path(&self) -> &Path {
        &self.0
    }

    /// True when the name holds a run of `#`.
    pub fn has_frame_number(&self) -> bool {
        self.0.as_os_str().as_encoded_bytes().contains(&b'#')
    }

    /// The file of `frame`: the pattern's bytes as they are (a name that is not UTF-8
    /// keeps every byte, so two patterns never name one file), each run of `#` the frame.
    pub fn path(&self, frame: u32) -> PathBuf {
        let bytes = self.0.as_os_str().as_encoded_bytes();
        let mut out = Vec::with_capacity(bytes.len() + 4);
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i] == b'#' {
                let start = i;
                while i < bytes.len() && bytes[i] == b'#' {
                    i += 1;
                }
                let width = i - start;
                out.extend_from_slice(format!("{frame:0width$}").as_bytes());
            } else {
                out.push(bytes[i]);
                i += 1;
            }
        }
        // SAFETY: the pattern's encoded bytes, split only at the ASCII `#` and joined with
        // ASCII digits: still the encoded bytes of an OsStr, as the function requires.
        PathBuf::from(unsafe { std::ffi::OsString::from_encoded_bytes_unchecked(out) })
    }

    /// Refuses a name without `#` for several frames, saying how to write one.
    pub fn check(&self, frames: usize) -> Result<(), JobError> {
        if frames > 1 && !self.has_frame_number() {
            let stem = self
                .0
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "frame".into());
            let ext = self
                .0
                .extension()
                .map(|e| format!(".{}", e.to_string_lossy()))
                .unwrap_or_default();
            return Err(JobError::Invalid(format!(
                "`{}` names one file for {frames} frames: put a run of # where the frame number goes, e.g. {stem}.####{ext}",
                self.0.display()
            )));
        }
        Ok(())
    }
}

/// Frames `first..=last`, every `step`th.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    /// The first frame (frame 1 is the still).
    pub first: u32,
    /// The last frame (made only when the step lands on it).
    pub last: u32,
    /// Every how many frames.
    pub step: u32,
}

impl FrameRange {
    /// The range, checked: 1 ≤ first ≤ last ≤ [`MAX_FRAME`], step ≥ 1.
    pub fn new(first: u32, last: u32, step: u32) -> Result<FrameRange, JobError> {
        if !(first >= 1 && first <= last && last <= MAX_FRAME) {
            return Err(JobError::Option {
                option: "frames",
                message: format!(
                    "expected frames A-B with 1 <= A <= B <= {MAX_FRAME}, found {first}-{last}"
                ),
            });
        }
        if step < 1 {
            return Err(JobError::Option {
                option: "frame_step",
                message: "expected a frame step >= 1, found 0".into(),
            });
        }
        Ok(FrameRange { first, last, step })
    }

    /// One frame.
    pub fn single(frame: u32) -> Result<FrameRange, JobError> {
        FrameRange::new(frame, frame, 1)
    }

    /// Parses `A-B` or `N` (the command line's `--frames`).
    pub fn parse_span(s: &str) -> Result<(u32, u32), String> {
        let bad =
            || format!("expected frames A-B or N with 1 <= A <= B <= {MAX_FRAME}, found `{s}`");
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

    /// The frames, in order.
    pub fn frames(&self) -> Vec<u32> {
        (self.first..=self.last)
            .step_by(self.step as usize)
            .collect()
    }
}

/// How a sequence treats files that are there already.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SequenceOptions {
    /// Leave frames whose output files exist (to resume an interrupted sequence); a
    /// temporary file an interrupted run left beside one is removed.
    pub skip_existing: bool,
    /// How to treat an existing output.
    pub write: WriteOptions,
    /// The format asked for (none: the pattern's extension says, [`super::FileFormat::of_output`]).
    pub format: Option<super::FileFormat>,
}

/// What a sequence made: one summary per frame made, the frames skipped, and the time.
#[derive(Clone, Debug, Serialize)]
pub struct SequenceReport<T> {
    /// The preset or the input pattern.
    pub input: String,
    /// The output pattern (the first, for renders).
    pub pattern: String,
    /// One summary per frame made, in order.
    pub frames: Vec<T>,
    /// How many frames were left because their outputs existed.
    pub skipped: usize,
    /// Which.
    pub skipped_frames: Vec<u32>,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Frames made per second.
    pub frames_per_second: f64,
    /// Bytes written (bakes: files and sidecars; renders: 0).
    pub bytes: u64,
}

/// What happened to a frame, for a caller that reports frames as they end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameEvent {
    /// The frame was made.
    Made(u32),
    /// The frame was skipped: its outputs exist.
    Skipped(u32),
}

/// The folder `path` is in (`.` for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Removes what an interrupted run left beside `path`.
fn remove_stale_beside(path: &Path) {
    if let Some(name) = path.file_name() {
        atomic_file::remove_stale(&folder_of(path), name);
    }
}

/// Bakes `frames` of the preset's `[animation]` into `pattern`, one file (and sidecar)
/// each, as [`bake_preset`] bakes a frame alone. Checked before the first frame: the
/// options, every frame's time, the pattern and every output (its folder made). Reports
/// one unit per frame to `progress`, and each frame to `on_frame`; a cancel ends the
/// sequence after the frame being made.
pub fn bake_sequence(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    pattern: &FramePattern,
    frames: &FrameRange,
    sequence: &SequenceOptions,
    progress: &dyn Progress,
    on_frame: &mut dyn FnMut(FrameEvent),
) -> Result<SequenceReport<BakeSummary>, JobError> {
    options.validate()?;
    let list = frames.frames();
    pattern.check(list.len())?;
    let format = super::FileFormat::of_output(sequence.format, pattern.as_path())?;
    let p = &loaded.preset;
    for &f in &list {
        p.sampling(Some(f))
            .map_err(|(key, message)| JobError::Frame {
                key,
                message: format!("{}: {message}", loaded.origin),
            })?;
    }
    let sidecar = format == super::FileFormat::Vdb
        && !options.shadows_in_file
        && options.table_source().is_some()
        && !p.lights.is_empty();
    let inputs = loaded.input_files();
    for &f in &list {
        let outputs = super::bake_outputs(&pattern.path(f), sidecar);
        let named: Vec<(&Path, &str)> = outputs.iter().map(|(p, w)| (p.as_path(), *w)).collect();
        super::check_outputs(&named, &inputs)?;
        check_output(&pattern.path(f), &sequence.write, sidecar)?;
    }
    progress.begin(list.len() as u64);
    let start = Instant::now();
    let (mut made, mut skipped, mut bytes) = (Vec::new(), Vec::new(), 0u64);
    for &frame in &list {
        if progress.cancelled() {
            return Err(JobError::Cancelled);
        }
        let path = pattern.path(frame);
        if sequence.skip_existing && path.exists() {
            remove_stale_beside(&path);
            remove_stale_beside(&crate::schema::sidecar_path(&path));
            skipped.push(frame);
            on_frame(FrameEvent::Skipped(frame));
            progress.advance(1);
            continue;
        }
        let options = BakeOptions {
            frame: Some(frame),
            ..options.clone()
        };
        let baked = bake_preset(loaded, &options, &())?;
        let written = baked.write_as(&path, format, &sequence.write, &())?;
        bytes += written.bytes + written.sidecar_bytes.unwrap_or(0);
        made.push(baked.summary(&loaded.name, &path, &written));
        on_frame(FrameEvent::Made(frame));
        progress.advance(1);
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(SequenceReport {
        input: loaded.name.clone(),
        pattern: pattern.as_path().display().to_string(),
        frames_per_second: made.len() as f64 / seconds.max(1e-9),
        frames: made,
        skipped: skipped.len(),
        skipped_frames: skipped,
        seconds,
        bytes,
    })
}

/// Renders `frames` to `outputs` (each an `.exr` or `.png` pattern), from a `.vdb`
/// sequence when `input` holds `#` (`smoke.####.vdb`) and from a preset's `[animation]`
/// otherwise, each frame exactly as its file (or frame) alone; with `apng`, also one
/// looping animated PNG at the preset's fps written as the frames come.
///
/// Checked before the first frame: the outputs, that a `.vdb` input named without `#` is
/// not given several frames (it would render one file again and again), and that every
/// input frame of a `.vdb` sequence is a file there.
#[allow(clippy::too_many_arguments)]
pub fn render_sequence(
    input: &str,
    options: &RenderOptions,
    outputs: &[FramePattern],
    frames: &FrameRange,
    sequence: &SequenceOptions,
    apng: Option<&Path>,
    progress: &dyn Progress,
    on_frame: &mut dyn FnMut(FrameEvent),
) -> Result<SequenceReport<RenderSummary>, JobError> {
    let list = frames.frames();
    let from_files = FramePattern::new(input).has_frame_number();
    if !from_files && super::is_vdb(Path::new(input)) {
        return Err(JobError::Invalid(format!(
            "`{input}` is one .vdb file, so frames {}-{} would render it again and again: give a sequence's name with a run of # for the frame number (`smoke.####.vdb`), or a preset",
            frames.first, frames.last
        )));
    }
    for out in outputs {
        out.check(list.len())?;
        for &f in &list {
            render::check_image_output(&out.path(f), &sequence.write)?;
        }
    }
    if from_files {
        let pattern = FramePattern::new(input);
        let missing: Vec<String> = list
            .iter()
            .map(|&f| pattern.path(f))
            .filter(|p| !p.is_file())
            .map(|p| p.display().to_string())
            .collect();
        if let Some(first) = missing.first() {
            return Err(JobError::Invalid(format!(
                "{} of the {} input frames {} missing, the first {first}: nothing was rendered",
                missing.len(),
                list.len(),
                if missing.len() == 1 { "is" } else { "are" },
            )));
        }
    }
    // Every frame's image (and the movie) against every input frame and its sidecar, before
    // the first frame renders: frame 1's image must not wait for frame 2 to be refused.
    let mut inputs: Vec<(PathBuf, String)> = Vec::new();
    if from_files {
        let pattern = FramePattern::new(input);
        for &f in &list {
            let p = pattern.path(f);
            let side = crate::schema::sidecar_path(&p);
            inputs.push((p, format!("input frame {f}")));
            inputs.push((side, format!("input frame {f}'s sidecar")));
        }
    } else if !super::is_vdb(Path::new(input)) && Path::new(input).is_file() {
        inputs.push((PathBuf::from(input), "the preset".to_string()));
    }
    let images: Vec<(PathBuf, String)> = outputs
        .iter()
        .flat_map(|out| {
            list.iter()
                .map(move |&f| (out.path(f), format!("frame {f}'s image")))
        })
        .chain(apng.map(|p| (p.to_path_buf(), "the animated PNG".to_string())))
        .collect();
    let named: Vec<(&Path, &str)> = images
        .iter()
        .map(|(p, w)| (p.as_path(), w.as_str()))
        .collect();
    super::check_outputs(&named, &inputs)?;
    // What a killed run left in the output folders (a movie's temporary file too, which a
    // resume without --apng never names) goes before anything is written.
    let mut folders: Vec<PathBuf> = images.iter().map(|(p, _)| folder_of(p)).collect();
    folders.sort();
    folders.dedup();
    for f in &folders {
        atomic_file::remove_stale_in(f);
    }
    let mut movie = match apng {
        Some(path) => {
            if sequence.skip_existing {
                return Err(JobError::Invalid(
                    "an animated PNG needs every frame, so it cannot skip existing ones: leave out --skip-existing or --apng".into(),
                ));
            }
            atomic_file::prepare(path, &sequence.write).map_err(|e| JobError::Output {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
            let w = StagedWriter::create(path, &sequence.write).map_err(|e| JobError::Output {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
            Some((w, path))
        }
        None => None,
    };
    let mut apng_writer: Option<ApngWriter<&mut StagedWriter>> = None;
    progress.begin(list.len() as u64);
    let start = Instant::now();
    let (mut made, mut skipped) = (Vec::new(), Vec::new());
    let movie_error = |path: &Path, e: crate::render::ImageError| JobError::Write {
        path: path.to_path_buf(),
        source: crate::vdb::VdbError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        },
    };
    let movie_path = movie.as_ref().map(|(_, p)| p.to_path_buf());
    if let Some((w, _)) = movie.as_mut() {
        apng_writer = Some(ApngWriter::new(w, list.len() as u32, 0.0, 0.0));
    }
    for &frame in &list {
        if progress.cancelled() {
            return Err(JobError::Cancelled);
        }
        let paths: Vec<PathBuf> = outputs.iter().map(|o| o.path(frame)).collect();
        if sequence.skip_existing && paths.iter().all(|o| o.exists()) {
            paths.iter().for_each(|p| remove_stale_beside(p));
            skipped.push(frame);
            on_frame(FrameEvent::Skipped(frame));
            progress.advance(1);
            continue;
        }
        let (input, options) = if from_files {
            let path = FramePattern::new(input).path(frame);
            (path.display().to_string(), options.clone())
        } else {
            let options = RenderOptions {
                frame: Some(frame),
                ..options.clone()
            };
            (input.to_string(), options)
        };
        let frame_start = Instant::now();
        let job = RenderJob::from_input(&input, &options).map_err(|e| match e {
            JobError::Invalid(m) => JobError::Invalid(format!("frame {frame}: {m}")),
            other => other,
        })?;
        let image = job.render(&());
        render::write_images(
            &image,
            &paths,
            job.render.exposure,
            &sequence.write,
            &job.inputs,
        )?;
        if let (Some(w), Some(path)) = (apng_writer.as_mut(), movie_path.as_deref()) {
            if w.frames_written() == 0 {
                w.set_rate(job.fps / frames.step as f32, job.render.exposure);
            }
            w.push(&image).map_err(|e| movie_error(path, e))?;
        }
        made.push(job.summary(&image, frame_start.elapsed().as_secs_f64(), &paths));
        on_frame(FrameEvent::Made(frame));
        progress.advance(1);
    }
    if let (Some(w), Some(path)) = (apng_writer, movie_path.as_deref()) {
        w.finish().map_err(|e| movie_error(path, e))?;
    }
    if let Some((w, path)) = movie {
        let io = |e: std::io::Error| JobError::Write {
            path: path.to_path_buf(),
            source: crate::vdb::VdbError::Io {
                path: path.to_path_buf(),
                source: e,
            },
        };
        w.finish().map_err(io)?.commit().map_err(io)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(SequenceReport {
        input: input.to_string(),
        pattern: outputs
            .first()
            .map(|o| o.as_path().display().to_string())
            .unwrap_or_default(),
        frames_per_second: made.len() as f64 / seconds.max(1e-9),
        frames: made,
        skipped: skipped.len(),
        skipped_frames: skipped,
        seconds,
        bytes: 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_ranges() {
        let p = |s: &str| FramePattern::new(s);
        assert_eq!(
            p("out/smoke.####.vdb").path(7),
            PathBuf::from("out/smoke.0007.vdb")
        );
        assert_eq!(p("a#.b##.vdb").path(12), PathBuf::from("a12.b12.vdb"));
        assert_eq!(p("plain.vdb").path(3), PathBuf::from("plain.vdb"));
        assert_eq!(FrameRange::parse_span("1-120"), Ok((1, 120)));
        assert_eq!(FrameRange::parse_span("57"), Ok((57, 57)));
        assert!(FrameRange::parse_span("0-3").is_err());
        assert!(FrameRange::parse_span("5-3").is_err());
        assert!(p("s.vdb").check(3).is_err());
        assert!(p("s.vdb").check(1).is_ok());
        assert_eq!(FrameRange::new(1, 9, 4).unwrap().frames(), vec![1, 5, 9]);
        assert!(FrameRange::new(3, 2, 1).is_err());
        assert!(FrameRange::new(1, 2, 0).is_err());
    }
}
