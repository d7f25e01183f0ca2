//! `gasvdb bake`: a preset's gas into a `.vdb` file.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::progress::Bar;
use super::{CliError, load_preset, parse_count, parse_non_negative, parse_positive, with_threads};
use crate::pipeline::{self, BakeOptions, ShadowOptions};
use crate::shadow::ShadowSource;
use crate::vdb::{Codec, Storage};

/// How the grid's values are compressed in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Compression {
    /// zlib, readable everywhere.
    Zip,
    /// blosc (LZ4), OpenVDB's default.
    Blosc,
    /// Uncompressed.
    None,
}

impl From<Compression> for Codec {
    fn from(c: Compression) -> Codec {
        match c {
            Compression::Zip => Codec::Zip,
            Compression::Blosc => Codec::Blosc,
            Compression::None => Codec::None,
        }
    }
}

/// Where shadow tables take their densities from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadowSourceArg {
    /// The baked sparse grid, sampled trilinearly.
    Grid,
    /// The procedural model, evaluated directly.
    Model,
}

/// The up axis of the written grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UpArg {
    /// +Y up: the chapter's and OpenVDB's frame.
    Y,
    /// +Z up: Blender's frame (index axes permuted so the gas rises along +Z; no shadow tables).
    Z,
}

/// Options of `gasvdb bake`.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// An embedded preset's name (see `gasvdb presets`) or the path of a preset file.
    pub preset: String,
    /// Where to write the .vdb file [default: PRESET_NAME.vdb in the current directory].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// World size of a voxel, overriding the preset's grid section.
    #[arg(long, value_name = "SIZE", value_parser = parse_positive, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Voxels along the longest axis of the gas's bounds, overriding the preset's grid section.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub resolution: Option<u32>,
    /// Turbulence pixel size in noise space [default: the preset's, else one voxel in noise space].
    #[arg(long, value_name = "SIZE", value_parser = parse_positive)]
    pub pixel_size: Option<f32>,
    /// Densities at or below this value are inactive (0 drops exact zeros only).
    #[arg(long, value_name = "VALUE", default_value = "0", value_parser = parse_non_negative)]
    pub cutoff: f32,
    /// How to compress the values.
    #[arg(long, value_enum, default_value = "zip")]
    pub compression: Compression,
    /// Store values as half floats (16 bits).
    #[arg(long)]
    pub half: bool,
    /// Shadow-table points per axis, 2 to 1024 [default: the preset's render.shadow_resolution, 64].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=1024), conflicts_with = "no_shadows")]
    pub shadow_resolution: Option<u32>,
    /// Compute shadow tables from the baked grid or straight from the model.
    #[arg(
        long,
        value_enum,
        default_value = "grid",
        conflicts_with = "no_shadows"
    )]
    pub shadow_source: ShadowSourceArg,
    /// Write no shadow tables (by default one `shadow.<light>` grid per light of the preset).
    #[arg(long)]
    pub no_shadows: bool,
    /// Which axis is up in the file: y (the chapter, OpenVDB) or z (Blender).
    #[arg(long, value_enum, default_value = "y")]
    pub up: UpArg,
    /// Worker threads [default: all cores]. The file is the same for any number.
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub threads: Option<usize>,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `gasvdb bake`.
pub fn run(args: &BakeArgs) -> Result<(), CliError> {
    let loaded = load_preset(&args.preset)?;
    let options = BakeOptions {
        voxel_size: args.voxel_size,
        resolution: args.resolution,
        pixel_size: args.pixel_size,
        cutoff: args.cutoff,
        storage: Storage {
            codec: args.compression.into(),
            half: args.half,
        },
        shadows: (!args.no_shadows).then_some(ShadowOptions {
            resolution: args.shadow_resolution,
            source: match args.shadow_source {
                ShadowSourceArg::Grid => ShadowSource::Grid,
                ShadowSourceArg::Model => ShadowSource::Model,
            },
        }),
        up: match args.up {
            UpArg::Y => crate::grid::UpAxis::Y,
            UpArg::Z => crate::grid::UpAxis::Z,
        },
    };
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.vdb", loaded.name)));
    let bar = Bar::new(&format!("baking {}", loaded.name), args.quiet);
    let baked = with_threads(args.threads, || {
        pipeline::bake_preset(&loaded, &options, &bar)
    })?
    .map_err(|e| CliError::bad_input(format!("{}: {e}", loaded.origin)))?;
    bar.finish();
    let write_start = std::time::Instant::now();
    let size = pipeline::write_vdb(&output, &baked.vdb_grids())
        .map_err(|e| CliError::failure(format!("writing {}: {e}", output.display())))?;
    let write_seconds = write_start.elapsed().as_secs_f64();
    if !args.quiet {
        let r = &baked.report;
        let memory = baked.density.grid.tree.memory_bytes();
        println!(
            "baked {} into {}: {} active voxels, {} leaves, {} tiles, {:.2} s, {:.1} M voxels/s, {} shadow tables {} in {:.2} s, file {} written in {:.2} s, grid memory {} (voxel {}, pixel size {})",
            loaded.name,
            output.display(),
            r.active_voxels,
            r.leaves,
            r.tiles,
            r.seconds,
            r.evaluated_voxels as f64 / r.seconds.max(1e-9) / 1e6,
            baked.shadows.len(),
            baked
                .shadows
                .first()
                .map_or(String::new(), |t| format!("({}³)", t.dims().x)),
            baked.shadow_seconds,
            human_bytes(size),
            write_seconds,
            human_bytes(memory as u64),
            baked.voxel_size,
            baked.pixel_size,
        );
    }
    Ok(())
}

/// `1234567` → `1.23 MB`.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["B", "kB", "MB", "GB", "TB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} B")
    } else {
        format!("{v:.2} {}", UNITS[u])
    }
}
