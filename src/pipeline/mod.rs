//! Jobs: what the command line, the Python package and any other program run. A preset is
//! translated ([`crate::scene`]), baked ([`crate::bake`]) into a `density` grid with
//! gasvdb's metadata ([`crate::schema`]) and written ([`crate::vdb`]); parts of a sharded
//! bake are baked and merged ([`bake_shard`], [`merge_parts`]); a preset or a file is
//! rendered ([`RenderJob`]); frames are baked and rendered as sequences ([`bake_sequence`],
//! [`render_sequence`]).
//!
//! This layer enforces every rule of a job, so that its callers are thin: the options'
//! ranges ([`BakeOptions::validate`]), the memory budget, the frames, the outputs (their
//! folders made, devices and pipes refused where a sidecar would go beside them) and what
//! files may be trusted. Its one error type, [`JobError`], says whether the input was bad
//! ([`JobError::is_bad_input`]).
//!
//! Layers: descriptions ([`crate::preset`]) → the translator ([`crate::scene`]) → the
//! mechanisms (bake, shadow tables, grids, files, the marcher) → jobs (here). Nothing below
//! imports this module.

mod facts;
mod glow;
mod info;
mod nanovdb;
mod part;
mod render;
mod save_preset;
mod sequence;
mod table_size;
mod usd;

pub use facts::{EmissionFacts, GasFacts, gas_facts};
pub use glow::GridSet;
pub use info::{
    FileInfo, GridInfo, Number, describe as describe_file, file_info, seal_warnings, vector_range,
};
pub use nanovdb::{NanoReport, export_nanovdb, is_nvdb, read_nanovdb_file, read_nanovdb_grids};
pub use part::{bake_shard, merge_parts};
pub use render::{
    Density, RenderJob, RenderOptions, RenderSummary, check_image_output, export_mitsuba,
    export_obj, is_vdb, mitsuba_left_out, read_image, surfaces_of, write_images, write_mitsuba,
};
pub use save_preset::{SavedPreset, save_preset};
pub use sequence::{
    FrameEvent, FramePattern, FrameRange, SequenceOptions, SequenceReport, bake_sequence,
    render_sequence,
};
pub use usd::{
    USD_PLANE_HALF_SIZE, UsdReport, check_stage_name, existing_frames, export_usd, relative_path,
};

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::atomic_file::{self, WriteOptions};
use crate::bake::{self, BakeError, BakeReport, BakeSettings};
use crate::field::{GridField, ModelField};
use crate::grid::{Grid, UpAxis};
use crate::limits::{DEFAULT_MAX_MEMORY, MAX_DENSITY_SCALE, MAX_SCALE, MIN_SCALE};
use crate::preset::{LoadedPreset, PresetError, Sampling};
use crate::progress::Progress;
use crate::scene::{BudgetError, Estimate, budget, build};
use crate::schema::{self, DENSITY_GRID, SchemaError};
use crate::shadow::{ShadowSource, ShadowTable, TableBuild};
use crate::solid_space::GasObject;
use crate::vdb::{GridRef, Metadata, Storage, VdbError, VdbGrid};

/// Why a job could not run. [`is_bad_input`](Self::is_bad_input) tells a bad preset,
/// option or file (the command line's exit status 2) from other failures (status 1).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The preset (or the preset stored in a file) is invalid.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// An option is outside its range: the option (a field of [`BakeOptions`] or
    /// [`RenderOptions`]) and what was expected.
    #[error("option `{option}`: {message}")]
    Option {
        /// The option's name.
        option: &'static str,
        /// What was expected and found.
        message: String,
    },
    /// The frame asked for cannot be evaluated: the preset key to change, and why.
    #[error("key `{key}`: {message}")]
    Frame {
        /// The preset key.
        key: String,
        /// Why.
        message: String,
    },
    /// The job would need more memory or work than allowed.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// The baker refused the grid.
    #[error(transparent)]
    Bake(#[from] BakeError),
    /// A file could not be read.
    #[error("{}", read_message(path, source))]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: VdbError,
    },
    /// A file is not one of ours in the way asked (no such grid, a bad Z-up grid).
    #[error("{}: {source}", path.display())]
    Schema {
        /// The file.
        path: PathBuf,
        /// Why.
        source: SchemaError,
    },
    /// Parts of a sharded bake that do not belong together, or a file that is not a part.
    #[error("{0}")]
    Mismatch(String),
    /// An output cannot be written where asked (checked before any work).
    #[error("{}: {message}", path.display())]
    Output {
        /// The output.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// An input or a combination of options that cannot work.
    #[error("{0}")]
    Invalid(String),
    /// The preset's `[flow]` cannot be made (a mesh obstacle whose mesh was not loaded).
    #[error("flow: {0}")]
    Flow(#[from] crate::flow::FlowError),
    /// Writing an output failed.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// Why.
        source: VdbError,
    },
    /// The grid's metadata could not be written.
    #[error("{0}")]
    Metadata(String),
    /// The caller's progress asked to stop ([`Progress::cancelled`]).
    #[error("cancelled")]
    Cancelled,
}

impl JobError {
    /// True for errors in what the user gave (a preset, an option, a file, a frame): the
    /// command line's exit status 2; false for failures of the machine (writing, memory
    /// of the writer) and cancellation: status 1.
    pub fn is_bad_input(&self) -> bool {
        !matches!(
            self,
            JobError::Write { .. } | JobError::Metadata(_) | JobError::Cancelled
        )
    }
}

/// `PATH: why`, without the path twice where the error names it already.
fn read_message(path: &Path, source: &VdbError) -> String {
    match source {
        VdbError::Io { .. } => source.to_string(),
        _ => format!("{}: {source}", path.display()),
    }
}

/// Options of a bake beyond what the preset says (resolution, voxel size, pixel size and
/// shadow resolution are preset keys: set them on the preset, or through
/// [`Override`](crate::preset::Override)s). The defaults are the command line's: a
/// library bake and `gasvdb bake PRESET` write the same file.
#[derive(Clone, Debug, PartialEq)]
pub struct BakeOptions {
    /// Values at or below are inactive (0 drops exact zeros only); finite, ≥ 0.
    pub cutoff: f32,
    /// How the density grid is stored.
    pub storage: Storage,
    /// Where the shadow tables take their densities from; `None` for no tables.
    pub shadows: Option<ShadowSource>,
    /// The tables go into the density's file rather than its sidecar `NAME.shadows.vdb`.
    pub shadows_in_file: bool,
    /// The up axis of the written grid. With `Z` (for Blender) no shadow tables are built:
    /// they describe the Y-up scene, Blender does not use them, and gasvdb rebuilds them
    /// when it renders such a file.
    pub up: UpAxis,
    /// The frame of the preset's `[animation]` to bake (at time `(frame − 1) / fps`);
    /// `None` for the still, which frame 1 equals value for value.
    pub frame: Option<u32>,
    /// What the density grid's values are: render-ready σt = τ·ρ (the default), the
    /// model's ρ, or K·ρ.
    pub values: DensityValues,
    /// World units → file units (metres, say), [`MIN_SCALE`] to [`MAX_SCALE`]: the written
    /// grids' transforms are scaled by it, an extinction per unit divided by it and
    /// velocities multiplied by it; 1 keeps the preset's units. Readers of gasvdb's files
    /// undo it (`gasvdb:scale`).
    pub scale: f32,
    /// Limit of the job's estimated memory (grid, tables), in bytes. Not part of what the
    /// bake is: the same bake under another limit is the same file.
    pub max_memory: u64,
    /// The grids written beside the density (default: all the preset makes). Not part of
    /// the bake id: the density and its tables are the same whichever are written.
    pub grids: GridSet,
}

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            cutoff: 0.0,
            storage: Storage::default(),
            shadows: Some(ShadowSource::Grid),
            shadows_in_file: false,
            up: UpAxis::Y,
            frame: None,
            values: DensityValues::Extinction,
            scale: 1.0,
            max_memory: DEFAULT_MAX_MEMORY,
            grids: GridSet::ALL,
        }
    }
}

impl BakeOptions {
    /// Checks every option's range (the frame is checked against its preset by the bake).
    pub fn validate(&self) -> Result<(), JobError> {
        let bad = |option, message: String| Err(JobError::Option { option, message });
        if !(self.cutoff.is_finite() && self.cutoff >= 0.0) {
            return bad(
                "cutoff",
                format!("expected a finite number >= 0, found {}", self.cutoff),
            );
        }
        if !(MIN_SCALE..=MAX_SCALE).contains(&self.scale) {
            return bad(
                "scale",
                format!(
                    "expected a scale from {MIN_SCALE:e} to {MAX_SCALE:e}, found {}",
                    self.scale
                ),
            );
        }
        if let DensityValues::Scaled(k) = self.values
            && !(k > 0.0 && k <= MAX_DENSITY_SCALE)
        {
            return bad(
                "density_scale",
                format!("expected 0 < K <= {MAX_DENSITY_SCALE:e}, found {k}"),
            );
        }
        if self.max_memory == 0 {
            return bad("max_memory", "expected a limit > 0 bytes, found 0".into());
        }
        Ok(())
    }

    /// The shadow tables this bake builds: none for a Z-up grid.
    fn table_source(&self) -> Option<ShadowSource> {
        match self.up {
            UpAxis::Y => self.shadows,
            UpAxis::Z => None,
        }
    }
}

/// What a written density grid holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum DensityValues {
    /// The extinction coefficient σt = τ·ρ per file unit, τ the preset's
    /// `render.extinction`: Blender's Principled Volume at Density 1, Houdini's volume
    /// shader and Mitsuba's `gridvolume` at scale 1 show the preset's look.
    #[default]
    Extinction,
    /// The model's density ρ.
    Raw,
    /// `K·ρ` for a factor of the user's.
    Scaled(f32),
}

impl DensityValues {
    /// The factor `K` the model's ρ is multiplied by in a file of `scale` file units per
    /// world unit, for a preset of extinction `tau` per world unit: an extinction per file
    /// unit is `tau / scale`.
    pub fn factor(self, tau: f32, scale: f32) -> f32 {
        match self {
            DensityValues::Extinction => tau / scale,
            DensityValues::Raw => 1.0,
            DensityValues::Scaled(k) => k,
        }
    }

    /// The name written to `gasvdb:density_units`.
    pub fn name(self) -> &'static str {
        match self {
            DensityValues::Raw => schema::UNITS_DENSITY,
            DensityValues::Extinction => schema::UNITS_EXTINCTION,
            DensityValues::Scaled(_) => schema::UNITS_SCALED,
        }
    }
}

/// A baked preset: the density grid ready to write, and what the bake did.
pub struct Baked {
    /// The `density` grid with its metadata.
    pub density: VdbGrid,
    /// Counts and timing.
    pub report: BakeReport,
    /// How the frame was sampled.
    pub sampling: Sampling,
    /// One shadow table per light, when asked for.
    pub shadows: Vec<ShadowTable>,
    /// Seconds spent building the shadow tables.
    pub shadow_seconds: f64,
    /// A frame's `vel` grid (none for a still).
    pub velocity: Option<VdbGrid<glam::Vec3>>,
    /// The `[emission]`'s `flame` and `temperature` grids, those asked for
    /// ([`BakeOptions::grids`]).
    pub glow: Vec<VdbGrid>,
    /// The `[color]`'s `color` grid, when asked for.
    pub color: Option<VdbGrid<glam::Vec3>>,
    /// The tables go into the density's file, not a sidecar.
    pub shadows_in_file: bool,
    /// The job's estimated memory (grid bound and tables), as budgeted.
    pub estimated_memory: u64,
    /// What the user should know about the bake: doubtful meshes (turned outward, open),
    /// an empty grid. Every front end shows them.
    pub warnings: Vec<String>,
}

/// What a bake did: the summary `gasvdb bake --json` prints (one per frame for a
/// sequence), and what the Python package's `bake` returns.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BakeSummary {
    /// The preset's name.
    pub preset: String,
    /// The file written.
    pub output: String,
    /// The frame, for a frame of a sequence.
    pub frame: Option<u32>,
    /// Active voxels, tiles included.
    pub active_voxels: u64,
    /// Leaves stored.
    pub leaves: usize,
    /// Leaves stored as tiles.
    pub tiles: usize,
    /// Leaves of the bounds (those the model rules out cost one test each).
    pub evaluated_leaves: u64,
    /// Voxels the model was evaluated at.
    pub evaluated_voxels: u64,
    /// Seconds of the density's bake.
    pub seconds: f64,
    /// Evaluated voxels per second.
    pub voxels_per_second: f64,
    /// The instruction set the noise kernels ran on ([`crate::noise::simd`]: `scalar`,
    /// `avx2`, `avx512`; `GASVDB_SIMD` chooses one).
    pub simd: &'static str,
    /// Shadow tables built.
    pub shadow_tables: usize,
    /// Points along the longest axis of the first table's lattice (its cells are cubes).
    pub shadow_resolution: Option<u32>,
    /// The first table's cell edge in density voxels (the same for every frame of a
    /// sequence).
    pub shadow_cell_voxels: Option<f32>,
    /// Each table's cell edge in density voxels, in the lights' order (the sizing may
    /// give each light its own).
    pub shadow_cell_voxels_per_light: Vec<f32>,
    /// Each table's error as its sizing measured it against traced shadow rays, in the
    /// lights' order (`null` for a table of a fixed size): `mean` and `bias` (signed) the
    /// relative error of the density-weighted light, `local` its RMS over bins of 8³
    /// voxels, `traced` the share of lookups a render traces instead. The estimate of a
    /// render's error with the tables against `--shadows traced` (docs/shadow-tables.md).
    pub shadow_error_per_light: Vec<Option<crate::shadow::TableError>>,
    /// The relative error of the render's scattered light with the tables against
    /// `--shadows traced`, as the sizing estimates it: the lights' signed biases summed by
    /// their light ([`ShadowTable::combined_bias`]); `null` without sized tables.
    pub shadow_error_estimate: Option<f32>,
    /// Points stored by all the tables (their stored blocks').
    pub shadow_points: u64,
    /// Seconds spent on tables.
    pub shadow_seconds: f64,
    /// Bytes of the density's file.
    pub file_bytes: u64,
    /// Bytes of its sidecar, when one was written.
    pub sidecar_bytes: Option<u64>,
    /// Seconds spent writing.
    pub write_seconds: f64,
    /// Memory of the grid.
    pub grid_memory_bytes: u64,
    /// The memory the job was budgeted.
    pub estimated_memory_bytes: u64,
    /// The process's peak resident memory when the summary was made (Linux's `VmHWM`;
    /// none elsewhere): what the estimate is held against. In a process that did more
    /// than this bake (Python, Blender) it is the whole process's.
    pub peak_memory_bytes: Option<u64>,
    /// World size of a voxel.
    pub voxel_size: f32,
    /// Turbulence pixel size, noise space.
    pub pixel_size: f32,
    /// The bake's warnings ([`Baked::warnings`]).
    pub warnings: Vec<String>,
}

/// What writing a bake wrote.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Written {
    /// Bytes of the density's file.
    pub bytes: u64,
    /// Bytes of its sidecar, when one was written.
    pub sidecar_bytes: Option<u64>,
    /// Seconds spent writing.
    pub seconds: f64,
}

/// The file a bake is written as.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum FileFormat {
    /// OpenVDB (`.vdb`), with the shadow tables in a sidecar.
    #[default]
    Vdb,
    /// NanoVDB (`.nvdb`, [`crate::nanovdb`]): the density, a frame's `vel` and the shadow
    /// tables, all in the one file (NanoVDB keeps no metadata, so a render of it has no
    /// preset: use the `.vdb` for that).
    Nanovdb,
}

impl FileFormat {
    /// The format of an output named `path`: its extension's (`.vdb` OpenVDB, `.nvdb`
    /// NanoVDB), else `asked` (OpenVDB when nothing was asked). A format asked for that its
    /// name contradicts is refused: gasvdb's readers, OpenVDB's and Blender's go by the
    /// name, and would refuse the file.
    pub fn of_output(asked: Option<FileFormat>, path: &Path) -> Result<FileFormat, JobError> {
        let named = path.extension().and_then(|e| e.to_str()).and_then(|e| {
            match e.to_ascii_lowercase().as_str() {
                "vdb" => Some(FileFormat::Vdb),
                "nvdb" => Some(FileFormat::Nanovdb),
                _ => None,
            }
        });
        match (named, asked) {
            (Some(n), Some(a)) if n != a => Err(JobError::Option {
                option: "format",
                message: format!(
                    "{} is named .{} but {} was asked for: name it .{} or leave the format out (it is taken from the name)",
                    path.display(),
                    n.extension(),
                    a.name(),
                    a.extension()
                ),
            }),
            (Some(n), _) => Ok(n),
            (None, a) => Ok(a.unwrap_or_default()),
        }
    }

    /// The format's name: `vdb` or `nanovdb`.
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::Vdb => "vdb",
            FileFormat::Nanovdb => "nanovdb",
        }
    }

    /// The file extension: `vdb` or `nvdb`.
    pub fn extension(self) -> &'static str {
        match self {
            FileFormat::Vdb => "vdb",
            FileFormat::Nanovdb => "nvdb",
        }
    }
}

impl Baked {
    /// Writes the bake to `path` as `format` ([`write`](Self::write) or
    /// [`write_nanovdb`](Self::write_nanovdb)).
    pub fn write_as(
        &self,
        path: &Path,
        format: FileFormat,
        options: &WriteOptions,
        progress: &dyn Progress,
    ) -> Result<Written, JobError> {
        match format {
            FileFormat::Vdb => self.write(path, options, progress),
            FileFormat::Nanovdb => self.write_nanovdb(path, options),
        }
    }

    /// Writes the bake to `path` as one NanoVDB file: the density (its class as in the
    /// `.vdb`; NanoVDB's `Fp16` when stored as half floats), a frame's `vel`, and each
    /// light's table as `shadow.NAME`; staged and renamed as every output is.
    pub fn write_nanovdb(&self, path: &Path, options: &WriteOptions) -> Result<Written, JobError> {
        use crate::nanovdb::NanoGridBuffer;
        use nanovdb::class_of;
        let start = Instant::now();
        check_output(path, options, false)?;
        let invalid =
            |e: crate::nanovdb::NanoError| JobError::Invalid(format!("{}: {e}", path.display()));
        // `--half` stores the density as NanoVDB's 16-bit quantization.
        let density = if self.density.storage.half {
            NanoGridBuffer::fp16
        } else {
            NanoGridBuffer::float
        };
        let mut grids = vec![
            density(
                &self.density.name,
                class_of(&self.density.metadata),
                &self.density.grid,
            )
            .map_err(invalid)?,
        ];
        for v in self.velocity.iter().chain(&self.color) {
            grids.push(
                NanoGridBuffer::vec3(
                    &v.name,
                    class_of(&v.metadata),
                    &v.grid.tree,
                    &v.grid.transform,
                )
                .map_err(invalid)?,
            );
        }
        for g in &self.glow {
            grids.push(density(&g.name, class_of(&g.metadata), &g.grid).map_err(invalid)?);
        }
        for t in self.shadow_grids() {
            grids.push(
                NanoGridBuffer::float(&t.name, class_of(&t.metadata), &t.grid).map_err(invalid)?,
            );
        }
        let bytes = crate::nanovdb::file_bytes(&grids);
        atomic_file::write_atomic_with(path, options, |w| std::io::Write::write_all(w, &bytes))
            .map_err(|source| JobError::Write {
                path: path.to_path_buf(),
                source: VdbError::Io {
                    path: path.to_path_buf(),
                    source,
                },
            })?;
        Ok(Written {
            bytes: bytes.len() as u64,
            sidecar_bytes: None,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Writes the bake to `path`: the density and a frame's velocity, and the shadow
    /// tables into the sidecar `NAME.shadows.vdb` (or into the file itself with
    /// `shadows_in_file`). The two files are staged and then renamed together, so a
    /// failure leaves both as they were; without tables an old sidecar is removed. A
    /// target that is not a regular file (a device, a pipe) is written in place and gets
    /// no sidecar: with tables to write beside it, it is refused before anything is
    /// written. Reports the leaves written to `progress` (phases `writing FILE`).
    pub fn write(
        &self,
        path: &Path,
        options: &WriteOptions,
        progress: &dyn Progress,
    ) -> Result<Written, JobError> {
        let start = Instant::now();
        check_output(path, options, self.needs_sidecar())?;
        let tables = self.shadow_grids();
        let mut grids = vec![GridRef::Float(&self.density)];
        grids.extend(self.velocity.iter().map(GridRef::Vector));
        grids.extend(self.glow.iter().map(GridRef::Float));
        grids.extend(self.color.iter().map(GridRef::Vector));
        let failed = |path: &Path| {
            let path = path.to_path_buf();
            move |source| JobError::Write { path, source }
        };
        if self.shadows_in_file || tables.is_empty() {
            grids.extend(tables.iter().map(GridRef::Float));
            phase(progress, path);
            let bytes =
                crate::vdb::write_file_reporting(path, &grids, &Metadata::new(), options, progress)
                    .map_err(failed(path))?;
            let side = schema::sidecar_path(path);
            if !atomic_file::is_special(path) && side.exists() {
                std::fs::remove_file(&side).map_err(|source| JobError::Write {
                    path: side.clone(),
                    source: VdbError::Io {
                        path: side.clone(),
                        source,
                    },
                })?;
            }
            return Ok(Written {
                bytes,
                sidecar_bytes: None,
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        let side = schema::sidecar_path(path);
        let (sidecar_bytes, bytes) = stage_both(
            || {
                phase(progress, &side);
                let tables = crate::vdb::floats(&tables);
                crate::vdb::stage_file(&side, &tables, &Metadata::new(), options, progress)
                    .map_err(failed(&side))
            },
            || {
                phase(progress, path);
                crate::vdb::stage_file(path, &grids, &Metadata::new(), options, progress)
                    .map_err(failed(path))
            },
        )?;
        Ok(Written {
            bytes,
            sidecar_bytes: Some(sidecar_bytes),
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The summary of this bake, written to `output` as `written` says.
    pub fn summary(&self, preset: &str, output: &Path, written: &Written) -> BakeSummary {
        let r = &self.report;
        BakeSummary {
            preset: preset.to_string(),
            output: output.display().to_string(),
            frame: self.sampling.frame,
            active_voxels: r.active_voxels,
            leaves: r.leaves,
            tiles: r.tiles,
            evaluated_leaves: r.evaluated_leaves,
            evaluated_voxels: r.evaluated_voxels,
            seconds: r.seconds,
            voxels_per_second: r.evaluated_voxels as f64 / r.seconds.max(1e-9),
            simd: crate::noise::simd().name(),
            shadow_tables: self.shadows.len(),
            shadow_resolution: self.shadows.first().map(|t| t.resolution()),
            shadow_cell_voxels: self
                .shadows
                .first()
                .map(|t| t.cell_size() / self.sampling.voxel_size.max(f32::MIN_POSITIVE)),
            shadow_cell_voxels_per_light: self
                .shadows
                .iter()
                .map(|t| t.cell_size() / self.sampling.voxel_size.max(f32::MIN_POSITIVE))
                .collect(),
            shadow_error_per_light: self.shadows.iter().map(|t| t.estimate()).collect(),
            shadow_error_estimate: ShadowTable::combined_bias(&self.shadows),
            shadow_points: self.shadows.iter().map(|t| t.stored_points()).sum(),
            shadow_seconds: self.shadow_seconds,
            file_bytes: written.bytes,
            sidecar_bytes: written.sidecar_bytes,
            write_seconds: written.seconds,
            grid_memory_bytes: self.density.grid.tree.memory_bytes() as u64,
            estimated_memory_bytes: self.estimated_memory,
            peak_memory_bytes: peak_memory(),
            voxel_size: self.sampling.voxel_size,
            pixel_size: self.sampling.pixel_size,
            warnings: self.warnings.clone(),
        }
    }

    /// True when writing this bake puts tables into a sidecar.
    fn needs_sidecar(&self) -> bool {
        !self.shadows_in_file && !self.shadows.is_empty()
    }

    /// The float grids: the density, then the tables' `shadow.<light>…` grids (a frame's `vel`
    /// is a vector grid: [`write`](Self::write) writes all of them).
    pub fn vdb_grids(&self) -> Vec<VdbGrid> {
        let mut grids = vec![self.density.clone()];
        grids.extend(self.shadow_grids());
        grids
    }

    /// The tables' grids, one per lattice (`shadow.<light>`, or a point light's cube
    /// faces `shadow.<light>.<face>`), each carrying the density's bake id and the digest
    /// of its own values ([`schema::shadow_grids`]).
    pub fn shadow_grids(&self) -> Vec<VdbGrid> {
        let id = schema::bake_id_of(&self.density);
        self.shadows
            .iter()
            .flat_map(|t| schema::shadow_grids(t, self.density.storage, id))
            .collect()
    }
}

/// Stages `first`, then `second`, then commits both: a failure before the commits (the
/// second file cannot be written, say) drops the first's stage too, so neither target
/// changes and no temporary file is left. The sizes of the two.
fn stage_both(
    first: impl FnOnce() -> Result<(atomic_file::Staged, u64), JobError>,
    second: impl FnOnce() -> Result<(atomic_file::Staged, u64), JobError>,
) -> Result<(u64, u64), JobError> {
    let (a, a_bytes) = first()?;
    let (b, b_bytes) = second()?;
    let io = |p: PathBuf| {
        move |source| JobError::Write {
            path: p.clone(),
            source: VdbError::Io { path: p, source },
        }
    };
    let (a_target, b_target) = (a.target().to_path_buf(), b.target().to_path_buf());
    a.commit().map_err(io(a_target))?;
    b.commit().map_err(io(b_target))?;
    Ok((a_bytes, b_bytes))
}

/// A phase `writing FILE` of `progress`.
fn phase(progress: &dyn Progress, path: &Path) {
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    progress.phase(&format!("writing {name}"), 0);
}

/// Checks before any work that `path` can be written: its folder is made if missing, a
/// directory or a read-only file (unless forced) is refused, and with `sidecar` a target
/// that is not a regular file is refused (no sidecar can go beside a device or a pipe).
pub fn check_output(path: &Path, options: &WriteOptions, sidecar: bool) -> Result<(), JobError> {
    let output = |message: String| JobError::Output {
        path: path.to_path_buf(),
        message,
    };
    atomic_file::prepare(path, options).map_err(|e| output(e.to_string()))?;
    if sidecar && atomic_file::is_special(path) {
        return Err(output(format!(
            "not a regular file, so its shadow tables cannot go into a sidecar `{}` beside it: keep them in the file (`shadows_in_file`, --shadows-in-file) or bake none (--no-shadows)",
            schema::sidecar_path(path).display()
        )));
    }
    Ok(())
}

/// The bytes of the input file `path` within the default memory limit (`what` names it in
/// a refusal), its magic checked first when `head` gives one ([`crate::input`]).
fn read_input(
    path: &Path,
    what: &str,
    head: Option<crate::input::Head<'_>>,
) -> Result<Vec<u8>, JobError> {
    crate::input::read_limited_headed(path, crate::limits::DEFAULT_MAX_MEMORY, what, head).map_err(
        |source| JobError::Read {
            path: path.to_path_buf(),
            source: VdbError::Io {
                path: path.to_path_buf(),
                source,
            },
        },
    )
}

/// Checks before any work that no output is another output or an input of the command
/// ([`crate::input::check_distinct`], [`crate::input::check_none_is_input`]): the same path,
/// another spelling of it, or a hard link. Each is given with what it is ("the .vdb file",
/// "the input's sidecar"); the error names the output.
pub fn check_outputs(
    outputs: &[(&Path, &str)],
    inputs: &[(PathBuf, String)],
) -> Result<(), JobError> {
    crate::input::check_distinct(outputs).map_err(JobError::Invalid)?;
    let inputs: Vec<(&Path, &str)> = inputs
        .iter()
        .map(|(p, w)| (p.as_path(), w.as_str()))
        .collect();
    crate::input::check_none_is_input(outputs, &inputs).map_err(|(i, m)| {
        let (output, what) = outputs[i];
        JobError::Invalid(format!("{what} `{}` {m}", output.display()))
    })
}

/// The outputs of a bake to `path`: the file and, when tables go beside it, its sidecar.
pub fn bake_outputs(path: &Path, sidecar: bool) -> Vec<(PathBuf, &'static str)> {
    let mut out = vec![(path.to_path_buf(), "the output")];
    if sidecar {
        out.push((schema::sidecar_path(path), "the output's sidecar"));
    }
    out
}

/// Bakes a preset's gas into its `density` grid on the current rayon pool, with the shadow
/// tables of its lights unless `options.shadows` is `None` or the grid is written Z-up.
/// The options are validated and the job's memory estimated against `options.max_memory`
/// before any work.
pub fn bake_preset(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    progress: &dyn Progress,
) -> Result<Baked, JobError> {
    let stage = Stage::of(loaded, options, options.table_source().is_some())?;
    options.grids.check(&loaded.preset, options.frame)?;
    let (grid, report) = bake::bake(&stage.gas, &stage.settings(options), progress)?;
    if progress.cancelled() {
        return Err(JobError::Cancelled);
    }
    finish(loaded, options, stage, grid, report, progress)
}

/// Bakes a preset to `path` as `gasvdb bake` does: the output checked first (its folder
/// made; a device or pipe refused where a sidecar would go beside it), then baked and
/// written ([`Baked::write`]) in the format its name says ([`FileFormat::of_output`]).
pub fn bake_file(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    path: &Path,
    write: &WriteOptions,
    progress: &dyn Progress,
) -> Result<(Baked, Written), JobError> {
    let format = FileFormat::of_output(None, path)?;
    bake_file_as(loaded, options, path, format, write, progress)
}

/// [`bake_file`] as `format`: a `.nvdb` holds the tables itself, so it has no sidecar. A
/// name that says another format is refused ([`FileFormat::of_output`]).
pub fn bake_file_as(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    path: &Path,
    format: FileFormat,
    write: &WriteOptions,
    progress: &dyn Progress,
) -> Result<(Baked, Written), JobError> {
    options.validate()?;
    let format = FileFormat::of_output(Some(format), path)?;
    let sidecar = format == FileFormat::Vdb
        && !options.shadows_in_file
        && options.table_source().is_some()
        && !loaded.preset.lights.is_empty();
    let outputs = bake_outputs(path, sidecar);
    let named: Vec<(&Path, &str)> = outputs.iter().map(|(p, w)| (p.as_path(), *w)).collect();
    check_outputs(&named, &loaded.input_files())?;
    check_output(path, write, sidecar)?;
    let baked = bake_preset(loaded, options, progress)?;
    let written = baked.write_as(path, format, write, progress)?;
    Ok((baked, written))
}

/// The process's peak resident memory (`VmHWM` of `/proc/self/status`), where there is one.
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The gas of a bake's frame and its sampling.
struct Stage {
    gas: GasObject,
    sampling: Sampling,
    estimated_memory: u64,
}

impl Stage {
    /// Validates the options and the frame and checks the budget of the grid (and of the
    /// tables when `tables`) before the gas is built.
    fn of(loaded: &LoadedPreset, options: &BakeOptions, tables: bool) -> Result<Stage, JobError> {
        options.validate()?;
        let p = &loaded.preset;
        let sampling = p
            .sampling(options.frame)
            .map_err(|(key, message)| JobError::Frame { key, message })?;
        let gas = build::gas_object(p, &sampling)?;
        let mut estimate = Estimate::default();
        budget::add_grid(&mut estimate, p, &gas, sampling.voxel_size);
        let flame = (options.grids.flame || options.grids.temperature)
            .then(|| build::flame_object(p, &sampling))
            .flatten();
        let others = budget::OtherGrids {
            flame: flame.as_ref(),
            color: options.grids.color && p.color.is_some(),
            velocity: options.grids.velocity && options.frame.is_some(),
        };
        budget::add_other_grids(&mut estimate, p, &gas, sampling.voxel_size, others);
        if tables {
            budget::add_tables(&mut estimate, &p.render, p.lights.len(), 2);
            if !p.lights.is_empty() {
                budget::add_dense_copy(&mut estimate, p, &gas, sampling.voxel_size);
            }
        }
        estimate
            .check(options.max_memory)
            .map_err(|e| e.in_origin(&loaded.origin))?;
        Ok(Stage {
            gas,
            sampling,
            estimated_memory: estimate.total(),
        })
    }

    fn settings(&self, options: &BakeOptions) -> BakeSettings {
        BakeSettings {
            voxel_size: self.sampling.voxel_size,
            cutoff: options.cutoff,
        }
    }
}

/// The id of a bake: a digest of the preset as baked, of the options as a part file
/// encodes them ([`part::encode_options`]), so that a new option changes it, and of the
/// meshes it loaded ([`crate::preset::Preset::mesh_digests`]; none: the id of a preset
/// without meshes is what it always was).
fn bake_id_of(loaded: &LoadedPreset, options: &BakeOptions) -> Result<(String, String), JobError> {
    let toml = loaded
        .preset
        .to_toml()
        .map_err(|e| JobError::Metadata(e.to_string()))?;
    let meshes = loaded.preset.mesh_digests();
    let id = if meshes.is_empty() {
        schema::bake_id(&[&toml, &part::encode_options(options)])
    } else {
        schema::bake_id(&[&toml, &part::encode_options(options), &meshes])
    };
    Ok((toml, id))
}

/// The rest of a bake once its density is sampled: shadow tables, the axis turn, value
/// scaling and metadata.
fn finish(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    stage: Stage,
    mut grid: Grid,
    report: BakeReport,
    progress: &dyn Progress,
) -> Result<Baked, JobError> {
    let p = &loaded.preset;
    let Stage {
        gas,
        sampling,
        estimated_memory,
    } = stage;
    grid.tree.prune_inactive();
    let start = Instant::now();
    let shadows = match options.table_source() {
        None => Vec::new(),
        Some(source) => {
            let surfaces = build::surfaces(&p.surfaces);
            // The estimate of the tables' error is for the preset's camera.
            let (eye, weight) = render::view_weight(&p.camera, &p.render);
            let how = TableBuild {
                size: table_size::of_bake(loaded, options)?,
                source,
                occluders: &surfaces,
                progress,
                view: Some(crate::shadow::View {
                    eye,
                    weight: &weight,
                }),
            };
            let lights = build::lights(&p.lights);
            match source {
                ShadowSource::Grid => {
                    ShadowTable::build_each(&GridField::new(&grid), &lights, &how)
                }
                ShadowSource::Model => ShadowTable::build_each(
                    &ModelField::new(&gas, sampling.voxel_size),
                    &lights,
                    &how,
                ),
            }
        }
    };
    if progress.cancelled() {
        return Err(JobError::Cancelled);
    }
    let shadow_seconds = start.elapsed().as_secs_f64();
    let flame = glow::bake_flame(p, &sampling, options, progress)?;
    if progress.cancelled() {
        return Err(JobError::Cancelled);
    }
    // The colour is indexed by the model's ρ: taken before the values are scaled.
    let color = glow::color_channels(p, &sampling, options, &grid);
    let mut grid = match options.up {
        UpAxis::Y => grid,
        UpAxis::Z => grid.to_z_up().ok_or_else(|| {
            JobError::Invalid(
                "the grid's transform is not a uniform scale, so it cannot be turned Z-up".into(),
            )
        })?,
    };
    // The tables above hold ∫ρ ds in world units; only the written density is scaled.
    let scale = options.scale;
    let tau = p.render.extinction;
    let factor = options.values.factor(tau, scale);
    if factor != 1.0 {
        grid.tree.map_values_in_place(|v| v * factor);
    }
    if scale != 1.0 {
        grid.transform = grid.transform.scaled(scale as f64);
    }
    let (toml, id) = bake_id_of(loaded, options)?;
    let mut metadata = schema::density_metadata(
        &loaded.name,
        p.model.name(),
        toml,
        sampling.pixel_size,
        options.up,
    );
    if let Some(frame) = options.frame {
        schema::add_frame_metadata(&mut metadata, frame, sampling.time, p.animation.fps());
    }
    metadata.insert(schema::META_BAKE_ID, crate::vdb::MetaValue::String(id));
    schema::add_density_units(
        &mut metadata,
        options.values.name(),
        factor,
        tau / scale,
        grid.tree.active_min_max().0.map_or(0.0, |m| m.1),
    );
    if scale != 1.0 {
        metadata.insert(schema::META_SCALE, crate::vdb::MetaValue::Float(scale));
    }
    let mut density = VdbGrid {
        name: DENSITY_GRID.into(),
        metadata,
        grid,
        storage: options.storage,
    };
    schema::seal(&mut density);
    let flame = match flame {
        Some((f, t)) => Some((
            glow::placed(f, options.up, scale)?,
            glow::placed(t, options.up, scale)?,
        )),
        None => None,
    };
    let color = match color {
        Some([r, g, b]) => Some(glow::joined([
            glow::placed(r, options.up, scale)?,
            glow::placed(g, options.up, scale)?,
            glow::placed(b, options.up, scale)?,
        ])),
        None => None,
    };
    let (glow, color) = glow::grids(p, options, &density, flame, color);
    let velocity = options.frame.filter(|_| options.grids.velocity).map(|f| {
        // The file's frame is the scene's turned (Z up) and scaled: the scene's point of a
        // file point, and the file's velocity of the scene's.
        let flow = p.world_velocity();
        let up = options.up;
        let to_scene = |q: glam::Vec3| {
            let q = q / scale;
            match up {
                UpAxis::Y => q,
                UpAxis::Z => glam::Vec3::new(q.x, q.z, -q.y),
            }
        };
        let field = |origin: glam::Vec3,
                     axes: [glam::Vec3; 3],
                     wanted: &dyn Fn(usize) -> bool,
                     out: &mut [glam::Vec3]| {
            let block = crate::vdf::PointBlock {
                origin: to_scene(origin),
                axes: axes.map(to_scene),
                wanted,
            };
            gas.velocity_block(&block, flow, out);
            for (n, v) in out.iter_mut().enumerate() {
                if wanted(n) {
                    let s = *v * scale;
                    *v = match up {
                        UpAxis::Y => s,
                        UpAxis::Z => glam::Vec3::new(s.x, -s.z, s.y),
                    };
                }
            }
        };
        schema::velocity_grid(&density, &field, options.up, f, sampling.time)
    });
    let mut warnings = p.mesh_warnings();
    warnings.extend(clipped_shape_warning(p));
    if report.active_voxels == 0 {
        warnings.push(empty_grid_warning(p));
    }
    Ok(Baked {
        density,
        velocity,
        glow,
        color,
        report,
        sampling,
        shadows,
        shadow_seconds,
        shadows_in_file: options.shadows_in_file,
        estimated_memory,
        warnings,
    })
}

/// The warning of a `[shape]` whose envelope (with the reach of its edge) reaches past the
/// object's bounds: the gas is cut there, and the warning says where.
fn clipped_shape_warning(p: &crate::preset::Preset) -> Option<String> {
    // A flowing gas's shape is the gas before the flow carries it (`crate::flow::Flowing`):
    // it reaches upstream, past the bounds, by design.
    if p.flow.is_some() {
        return None;
    }
    let e = crate::scene::build::envelope(p.shape.as_ref()?)?;
    let reach = e.turbulence
        + match e.mode {
            crate::vdf::EnvelopeMode::Shell { thickness } => thickness,
            crate::vdf::EnvelopeMode::Inside => 0.0,
        };
    let s = e.solid.bounds();
    let (lo, hi) = (
        s.min - glam::Vec3::splat(reach),
        s.max + glam::Vec3::splat(reach),
    );
    let b = p.bounds();
    let cut: Vec<String> = (0..3)
        .flat_map(|k| {
            let axis = ["x", "y", "z"][k];
            [
                (lo[k] < b.min[k]).then(|| format!("{axis} below {}", b.min[k])),
                (hi[k] > b.max[k]).then(|| format!("{axis} above {}", b.max[k])),
            ]
        })
        .flatten()
        .collect();
    (!cut.is_empty()).then(|| {
        format!(
            "the [shape] reaches past the object's bounds ({:?} to {:?} with its edge, bounds {:?} to {:?}): the gas is cut at {}; widen object.bounds_min and object.bounds_max",
            lo.to_array(),
            hi.to_array(),
            b.min.to_array(),
            b.max.to_array(),
            cut.join(", ")
        )
    })
}

/// The warning of a bake that holds no gas, naming what placed it when something did.
fn empty_grid_warning(p: &crate::preset::Preset) -> String {
    let b = p.bounds();
    let placed = if p.shape.is_some() {
        "its [shape] "
    } else if p.vessel.is_some() {
        "its [vessel] "
    } else if matches!(&p.model, crate::vdf::ModelSpec::SmokeColumn(s) if !s.path.is_empty()) {
        "its path "
    } else {
        ""
    };
    format!(
        "the grid is empty: no voxel of the bounds ({:?} to {:?}) holds gas; check that {}the gas lies within object.bounds_min and object.bounds_max, and the model's density",
        b.min.to_array(),
        b.max.to_array(),
        if placed.is_empty() {
            String::new()
        } else {
            format!("{placed}and ")
        }
    )
}

/// Writes float grids to `path` atomically (temporary file, fsync, rename); returns the
/// file's size.
pub fn write_vdb(path: &Path, grids: &[VdbGrid]) -> Result<u64, VdbError> {
    crate::vdb::write_file_with(
        path,
        &crate::vdb::floats(grids),
        &Metadata::new(),
        &WriteOptions::default(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bake whose density file cannot be written leaves neither its new sidecar nor a
    /// temporary file, and the old files as they were.
    #[test]
    fn a_failed_second_file_leaves_nothing_behind() {
        let dir = std::env::temp_dir().join(format!("gasvdb-both-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (side, main) = (dir.join("g.shadows.vdb"), dir.join("g.vdb"));
        std::fs::write(&side, b"old side").unwrap();
        std::fs::write(&main, b"old main").unwrap();
        let stage = |p: &Path, bytes: &'static [u8]| {
            let p = p.to_path_buf();
            move || {
                let s = atomic_file::stage(&p, &WriteOptions::default(), |w| w.write_all(bytes))
                    .map_err(|source| JobError::Write {
                        path: p.clone(),
                        source: VdbError::Io { path: p, source },
                    })?;
                Ok((s, bytes.len() as u64))
            }
        };
        let failing = || -> Result<(atomic_file::Staged, u64), JobError> {
            Err(JobError::Write {
                path: PathBuf::from("g.vdb"),
                source: VdbError::Io {
                    path: PathBuf::from("g.vdb"),
                    source: std::io::Error::other("disk full"),
                },
            })
        };
        assert!(stage_both(stage(&side, b"new side"), failing).is_err());
        assert_eq!(std::fs::read(&side).unwrap(), b"old side");
        assert_eq!(std::fs::read(&main).unwrap(), b"old main");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            2,
            "no temporary is left"
        );
        // Both written: both replaced.
        assert_eq!(
            stage_both(stage(&side, b"new side"), stage(&main, b"new main")).unwrap(),
            (8, 8)
        );
        assert_eq!(std::fs::read(&main).unwrap(), b"new main");
        assert_eq!(std::fs::read(&side).unwrap(), b"new side");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).ok();
    }
}
