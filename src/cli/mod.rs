//! The command-line tool: a thin layer over the library. Each subcommand parses its
//! options, turns the ones that are preset keys into [`Override`]s (so they are checked
//! exactly as the same key in a file), calls the library, and turns library errors into
//! messages with context and exit statuses (2 for bad input, 1 for other failures).

mod bake;
mod compare;
mod export;
mod frames;
mod info;
mod merge;
mod output;
mod progress;
mod render;
mod sample;

use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use glam::Vec3;

use gasvdb::limits::{
    DEFAULT_MAX_MEMORY, MAX_IMAGE_SIDE, MAX_RESOLUTION, MAX_SHADOW_RESOLUTION, MAX_SPP,
    MAX_THREADS, MIN_RESOLUTION, MIN_SHADOW_RESOLUTION, parse_bytes,
};
use gasvdb::preset::{self, LoadedPreset, Override, PresetError};

/// Exit status for bad input: unknown preset, invalid preset or file, bad option values.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status for any other failure (writing output, internal errors).
pub const EXIT_FAILURE: u8 = 1;

/// gasvdb bakes David Ebert's procedural gases (fog, steam, smoke) into OpenVDB files.
#[derive(Debug, Parser)]
#[command(
    name = "gasvdb",
    version,
    about,
    long_about = None,
    propagate_version = true,
    infer_long_args = true,
    after_help = "Environment:\n  GASVDB_SIMD  the noise kernels' instruction set: scalar, avx2 or avx512 (default: the widest this CPU runs; every one gives the same files, bit for bit)"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Bake a preset's gas into a sparse grid and write it as a .vdb file.
    Bake(bake::BakeArgs),
    /// Compare two EXR images: RMSE, PSNR and mean-luminance ratio, plain and 4×4-binned, and
    /// the relative difference of 8×8-pixel bins (RMS and 99th percentile).
    Compare(compare::CompareArgs),
    /// Export a preset or .vdb file to another renderer's scene format.
    #[command(subcommand)]
    Export(export::ExportTarget),
    /// Describe the grids of a .vdb file (ours or any other float VDB).
    Info(info::InfoArgs),
    /// Join the parts of a sharded bake (`bake --shard K/N`) into the file one bake writes.
    Merge(merge::MergeArgs),
    /// List the embedded presets, one line each.
    Presets(sample::PresetsArgs),
    /// Render a preset or a .vdb file with the built-in volume marcher, to EXR and PNG.
    Render(render::RenderArgs),
    /// Print the density of a preset's gas at world points (for debugging presets).
    Sample(sample::SampleArgs),
    /// List every preset key: its section, type, default, range, unit and meaning (the
    /// tables every preset is checked against; Python's `gasvdb.schema()`).
    Schema(sample::SchemaArgs),
}

/// Options of every command that writes files and prints a summary.
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Replace read-only output files (their mode is kept).
    #[arg(long)]
    pub force: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

impl OutputArgs {
    /// How outputs treat existing files (the library checks each output before work).
    pub fn write_options(&self) -> gasvdb::atomic_file::WriteOptions {
        gasvdb::atomic_file::WriteOptions { force: self.force }
    }

    /// A progress bar labelled `what`, silent with `--quiet` or `--json`.
    pub fn bar(&self, what: &str) -> progress::Bar {
        progress::Bar::new(what, self.quiet || self.json)
    }
}

/// Options every command that loads a scene shares.
#[derive(Debug, Args)]
pub struct SceneArgs {
    /// Set any preset key, as in a preset file: KEY=VALUE with a dotted key and a TOML
    /// value (`render.albedo=0.8`, `light[0].intensity=[2,2,2]`, `model.steam.exponent=4`).
    /// Repeat for more keys; checked like the same key in a file.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse_set, allow_hyphen_values = true)]
    pub set: Vec<Override>,
    /// Refuse a job whose estimated memory (grid, shadow tables, image) exceeds this
    /// (bytes, or with K, M, G, T: 512M, 8GiB) [default: 4GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
    /// Worker threads, 1 to 256 [default: all cores]. Results are the same for any number.
    #[arg(long, value_name = "N", value_parser = parse_threads)]
    pub threads: Option<usize>,
}

impl SceneArgs {
    /// The memory limit in bytes.
    pub fn max_memory(&self) -> u64 {
        self.max_memory.unwrap_or(DEFAULT_MAX_MEMORY)
    }
}

/// An error for the user: the message already carries its context.
#[derive(Debug)]
pub struct CliError {
    /// Exit status.
    pub code: u8,
    /// What went wrong, with file, line, key and what was expected where known.
    pub message: String,
}

impl CliError {
    /// A bad-input error (status 2).
    pub fn bad_input(message: impl Into<String>) -> Self {
        Self {
            code: EXIT_BAD_INPUT,
            message: message.into(),
        }
    }

    /// Any other failure (status 1).
    pub fn failure(message: impl Into<String>) -> Self {
        Self {
            code: EXIT_FAILURE,
            message: message.into(),
        }
    }
}

impl From<PresetError> for CliError {
    fn from(e: PresetError) -> Self {
        CliError::bad_input(e.to_string())
    }
}

impl From<gasvdb::JobError> for CliError {
    /// The library's message as it is; its kind decides the exit status.
    fn from(e: gasvdb::JobError) -> Self {
        if e.is_bad_input() {
            CliError::bad_input(e.to_string())
        } else {
            CliError::failure(e.to_string())
        }
    }
}

/// Runs the tool with the process's arguments; returns the exit status.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(problem) = gasvdb::noise::simd_env_problem() {
        eprintln!("gasvdb: warning: {problem}");
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.code == 0 => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gasvdb: error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}

/// Runs one parsed command.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Bake(args) => bake::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Export(target) => export::run(&target),
        Command::Info(args) => info::run(&args),
        Command::Presets(args) => sample::presets(&args),
        Command::Render(args) => render::run(&args),
        Command::Sample(args) => sample::sample(&args),
        Command::Schema(args) => sample::schema(&args),
    }
}

/// Loads a preset by name or path with command-line values merged in.
pub fn load_preset(name_or_path: &str, overrides: &[Override]) -> Result<LoadedPreset, CliError> {
    Ok(preset::load_with(name_or_path, overrides)?)
}

/// Pushes `key = value` for an option the user gave.
pub(crate) fn push<T: std::fmt::Display>(
    out: &mut Vec<Override>,
    key: &str,
    flag: &str,
    value: Option<T>,
    toml: impl Fn(&T) -> String,
) {
    if let Some(v) = value {
        out.push(Override::new(key, toml(&v), format!("{flag} {v}")));
    }
}

/// `--voxel-size` and `--resolution` as the grid keys they set (each removes the other).
pub(crate) fn grid_overrides(voxel_size: Option<f32>, resolution: Option<u32>) -> Vec<Override> {
    let mut o = Vec::new();
    if let Some(v) = voxel_size {
        o.push(
            Override::new("grid.voxel_size", float(&v), format!("--voxel-size {v}"))
                .removing("grid.resolution"),
        );
    }
    if let Some(r) = resolution {
        o.push(
            Override::new("grid.resolution", whole(&r), format!("--resolution {r}"))
                .removing("grid.voxel_size"),
        );
    }
    o
}

/// A number as a TOML float.
pub(crate) fn float(v: &f32) -> String {
    format!("{v:?}")
}

/// A whole number as TOML.
pub(crate) fn whole(v: &u32) -> String {
    v.to_string()
}

/// A point as a TOML array.
pub(crate) fn array(v: &Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// Runs `f` on a rayon pool of `threads` threads (all cores when `None`).
fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, CliError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| {
        CliError::failure(format!("starting {} threads: {e}", threads.unwrap_or(0)))
    })?;
    Ok(pool.install(f))
}

/// Parses `X,Y,Z` into a point (any finite numbers, negative ones too).
pub(crate) fn parse_point(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected three numbers X,Y,Z, found `{s}`"));
    }
    let mut v = [0.0f32; 3];
    for (slot, part) in v.iter_mut().zip(&parts) {
        *slot = part
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("expected a finite number, found `{part}` in `{s}`"))?;
    }
    Ok(Vec3::from(v))
}

/// Parses a finite number; its range is the preset key's, checked with the preset.
pub(crate) fn parse_number(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected a finite number, found `{s}`")),
    }
}

/// Parses a whole number in `lo..=hi`, the range of the preset key `key` it sets (checked
/// again with the preset).
fn whole_in(s: &str, key: &str, lo: u32, hi: u32) -> Result<u32, String> {
    match s.trim().parse::<i64>() {
        Ok(v) if (i64::from(lo)..=i64::from(hi)).contains(&v) => Ok(v as u32),
        _ => Err(format!(
            "key `{key}`: expected a whole number from {lo} to {hi}, found `{s}`"
        )),
    }
}

/// `grid.resolution`: 1 to 16384.
pub(crate) fn parse_resolution(s: &str) -> Result<u32, String> {
    whole_in(s, "grid.resolution", MIN_RESOLUTION, MAX_RESOLUTION)
}

/// `render.shadow_resolution`: 2 to 1024.
pub(crate) fn parse_shadow_resolution(s: &str) -> Result<u32, String> {
    whole_in(
        s,
        "render.shadow_resolution",
        MIN_SHADOW_RESOLUTION,
        MAX_SHADOW_RESOLUTION,
    )
}

/// `camera.width`: 1 to 16384.
pub(crate) fn parse_width(s: &str) -> Result<u32, String> {
    whole_in(s, "camera.width", 1, MAX_IMAGE_SIDE)
}

/// `camera.height`: 1 to 16384.
pub(crate) fn parse_height(s: &str) -> Result<u32, String> {
    whole_in(s, "camera.height", 1, MAX_IMAGE_SIDE)
}

/// `render.spp`: 1 to 65536.
pub(crate) fn parse_spp(s: &str) -> Result<u32, String> {
    whole_in(s, "render.spp", 1, MAX_SPP)
}

/// `render.bounces`: 0 to 1024.
pub(crate) fn parse_bounces(s: &str) -> Result<u32, String> {
    whole_in(s, "render.bounces", 0, gasvdb::limits::MAX_BOUNCES)
}

/// Parses a thread count, 1 to [`MAX_THREADS`].
pub(crate) fn parse_threads(s: &str) -> Result<usize, String> {
    s.trim()
        .parse::<u64>()
        .ok()
        .and_then(|v| gasvdb::limits::check_threads(v).ok())
        .ok_or_else(|| format!("expected 1 to {MAX_THREADS} threads, found `{s}`"))
}

/// Parses a finite number ≥ 0.
pub(crate) fn parse_non_negative(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a number >= 0, found `{s}`")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn points_parse() {
        assert_eq!(parse_point("1, 2.5,-3").unwrap(), Vec3::new(1.0, 2.5, -3.0));
        assert!(parse_point("1,2").is_err());
        assert!(parse_point("1,x,3").is_err());
        assert!(parse_point("1,nan,3").is_err());
        assert!(parse_threads("100000").is_err());
        assert_eq!(parse_threads("2"), Ok(2));
    }
}
