//! The command-line tool: a thin layer over the library. Each subcommand parses its
//! options, calls the library, and turns library errors into messages with context and
//! exit statuses (2 for bad input, 1 for other failures).

mod bake;
mod compare;
mod export;
mod info;
mod progress;
mod render;
mod sample;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use glam::Vec3;

use crate::preset::{self, LoadedPreset, PresetError};

pub use bake::BakeArgs;
pub use compare::CompareArgs;
pub use info::InfoArgs;
pub use render::RenderArgs;
pub use sample::SampleArgs;

/// Exit status for bad input: unknown preset, invalid preset or file, bad option values.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status for any other failure (writing output, internal errors).
pub const EXIT_FAILURE: u8 = 1;

/// gasvdb bakes David Ebert's procedural gases (fog, steam, smoke) into OpenVDB files.
#[derive(Debug, Parser)]
#[command(name = "gasvdb", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Bake a preset's gas into a sparse grid and write it as a .vdb file.
    Bake(BakeArgs),
    /// Compare two EXR images: RMSE, PSNR and mean-luminance ratio, plain and 4×4-binned.
    Compare(CompareArgs),
    /// Export a preset or .vdb file to another renderer's scene format.
    #[command(subcommand)]
    Export(export::ExportTarget),
    /// Describe the grids of a .vdb file (ours or any other float VDB).
    Info(InfoArgs),
    /// List the embedded presets, one line each.
    Presets,
    /// Render a preset or a .vdb file with the built-in volume marcher, to EXR and PNG.
    Render(RenderArgs),
    /// Print the density of a preset's gas at world points (for debugging presets).
    Sample(SampleArgs),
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

/// Runs the tool with the process's arguments; returns the exit status.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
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
        Command::Export(target) => export::run(&target),
        Command::Info(args) => info::run(&args),
        Command::Presets => sample::presets(),
        Command::Render(args) => render::run(&args),
        Command::Sample(args) => sample::sample(&args),
    }
}

/// Loads a preset by name or path.
pub fn load_preset(name_or_path: &str) -> Result<LoadedPreset, CliError> {
    Ok(preset::load(name_or_path)?)
}

fn stdout_error(e: std::io::Error) -> CliError {
    CliError::failure(format!("writing to standard output: {e}"))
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

/// Parses `X,Y,Z` into a point.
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

/// Parses a whole number ≥ 1.
pub(crate) fn parse_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("expected a whole number >= 1, found `{s}`")),
    }
}

/// Parses a finite number ≥ 0.
pub(crate) fn parse_non_negative(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a number >= 0, found `{s}`")),
    }
}

/// Parses a finite number > 0.
pub(crate) fn parse_positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a number > 0, found `{s}`")),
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
    }
}
