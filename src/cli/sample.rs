//! `gasvdb presets` and `gasvdb sample`: the embedded presets, and densities at points.

use std::io::Write;

use clap::Args;
use glam::Vec3;

use super::{CliError, load_preset, parse_point, parse_positive, stdout_error};
use crate::preset::{self, EMBEDDED};

/// Options of `gasvdb sample`.
#[derive(Debug, Args)]
pub struct SampleArgs {
    /// An embedded preset's name (see `gasvdb presets`) or the path of a preset file.
    pub preset: String,
    /// A world point `X,Y,Z` to sample; repeat for more points.
    #[arg(long = "at", value_name = "X,Y,Z", value_parser = parse_point, required = true, allow_hyphen_values = true)]
    pub at: Vec<Vec3>,
    /// Turbulence pixel size in noise space [default: the preset's, else one voxel of the
    /// grid in noise space].
    #[arg(long, value_name = "SIZE", value_parser = parse_positive)]
    pub pixel_size: Option<f32>,
}

/// Lists the embedded presets.
pub fn presets() -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    let width = EMBEDDED.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    for (name, _) in EMBEDDED {
        let loaded = preset::load(name)?;
        writeln!(out, "{name:width$}  {}", loaded.preset.description).map_err(stdout_error)?;
    }
    Ok(())
}

/// Prints the density at each `--at` point.
pub fn sample(args: &SampleArgs) -> Result<(), CliError> {
    let loaded = load_preset(&args.preset)?;
    let p = &loaded.preset;
    let pixel_size = args
        .pixel_size
        .unwrap_or_else(|| p.pixel_size(p.voxel_size()));
    let gas = p.gas_object(pixel_size);
    let mut out = std::io::stdout().lock();
    for point in &args.at {
        writeln!(
            out,
            "{} {} {} {}",
            point.x,
            point.y,
            point.z,
            gas.density(*point)
        )
        .map_err(stdout_error)?;
    }
    Ok(())
}
