//! `gasvdb export mitsuba`: a preset or `.vdb` file as a Mitsuba 3 scene.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::render::is_vdb;
use super::{CliError, load_preset};
use crate::export::mitsuba;
use crate::pipeline::BakeOptions;
use crate::render::ShadowMode;
use crate::scene::{Overrides, RenderJob, RenderOptions};

/// The export targets.
#[derive(Debug, Subcommand)]
pub enum ExportTarget {
    /// Mitsuba 3: DIR/density.vol and DIR/scene.xml (render with tools/mitsuba/render.py).
    Mitsuba(MitsubaArgs),
}

/// Options of `gasvdb export mitsuba`.
#[derive(Debug, Args)]
pub struct MitsubaArgs {
    /// A preset (baked in memory) or a .vdb file.
    pub input: String,
    /// The directory to write density.vol and scene.xml into (created if missing).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// The float grid to export from a .vdb file.
    #[arg(long, value_name = "NAME", default_value = "density")]
    pub grid: String,
    /// Bake resolution for a preset: voxels along the longest axis of its bounds.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub resolution: Option<u32>,
    /// Image width [default: the preset's].
    #[arg(long, value_name = "PIXELS", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub width: Option<u32>,
    /// Image height [default: the preset's].
    #[arg(long, value_name = "PIXELS", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub height: Option<u32>,
    /// Samples per pixel written into the scene.
    #[arg(long, value_name = "N", default_value = "64", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub spp: u32,
    /// Mitsuba's max_depth: 2 is exactly single scattering, more adds multiple scattering.
    #[arg(long, value_name = "N", default_value = "2", value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub max_depth: u32,
}

/// Runs `gasvdb export`.
pub fn run(target: &ExportTarget) -> Result<(), CliError> {
    let ExportTarget::Mitsuba(args) = target;
    let options = RenderOptions {
        overrides: Overrides {
            width: args.width,
            height: args.height,
            ..Overrides::default()
        },
        grid_name: args.grid.clone(),
        bake: BakeOptions {
            resolution: args.resolution,
            ..BakeOptions::default()
        },
        shadows: ShadowMode::Off,
        no_surfaces: true,
        ..RenderOptions::default()
    };
    let job = if is_vdb(&args.input) {
        RenderJob::from_vdb(Path::new(&args.input), &options)
    } else {
        RenderJob::from_preset(&load_preset(&args.input)?, &options)
    }
    .map_err(|e| CliError::bad_input(e.to_string()))?;
    let scene = mitsuba::export(&job, args.spp, args.max_depth)
        .map_err(|e| CliError::bad_input(e.to_string()))?;
    std::fs::create_dir_all(&args.output)
        .map_err(|e| CliError::failure(format!("creating {}: {e}", args.output.display())))?;
    for (name, bytes) in [
        ("density.vol", scene.vol.as_slice()),
        ("scene.xml", scene.xml.as_bytes()),
    ] {
        let path = args.output.join(name);
        crate::atomic_file::write_atomic(&path, bytes)
            .map_err(|e| CliError::failure(format!("writing {}: {e}", path.display())))?;
    }
    println!(
        "exported {} to {}/scene.xml and density.vol",
        job.name,
        args.output.display()
    );
    Ok(())
}
