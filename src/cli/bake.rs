//! `gasvdb bake`: a preset's gas into a `.vdb` file.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::frames::{
    FrameArgs, check_pattern, frame_path, frames_phrase, make_parent, skipped_phrase,
};
use super::progress::Bar;
use super::{
    CliError, OutputArgs, SceneArgs, float, grid_overrides, load_preset, output,
    parse_non_negative, parse_number, parse_whole, push, whole, with_threads,
};
use gasvdb::atomic_file::WriteOptions;
use gasvdb::grid::UpAxis;
use gasvdb::limits::human_bytes;
use gasvdb::pipeline::{self, BakeOptions, DensityValues};
use gasvdb::preset::Override;
use gasvdb::scene::{Estimate, budget};
use gasvdb::shadow::ShadowSource;
use gasvdb::vdb::{Codec, Storage};

/// Options of `gasvdb bake`.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// An embedded preset's name (see `gasvdb presets`) or the path of a preset file.
    pub preset: String,
    /// Where to write the .vdb file [default: PRESET_NAME.vdb in the current directory].
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// World size of a voxel (the preset key `grid.voxel_size`).
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Voxels along the longest axis of the gas's bounds, 1 to 16384 (`grid.resolution`).
    #[arg(long, value_name = "N", value_parser = parse_whole)]
    pub resolution: Option<u32>,
    /// Turbulence pixel size in noise space (`object.pixel_size`) [default: one voxel in
    /// noise space].
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true)]
    pub pixel_size: Option<f32>,
    /// Densities at or below this value are inactive (0 drops exact zeros only).
    #[arg(long, value_name = "VALUE", default_value = "0", value_parser = parse_non_negative)]
    pub cutoff: f32,
    /// How to compress the values.
    #[arg(long, value_enum, ignore_case = true, default_value = "zip")]
    pub compression: Codec,
    /// Store values as half floats (16 bits).
    #[arg(long)]
    pub half: bool,
    /// Shadow-table points per axis, 2 to 1024 (`render.shadow_resolution`) [default: the
    /// preset's, else sized by accuracy: 64 to 256 until within `render.shadow_tolerance`].
    #[arg(long, value_name = "N", value_parser = parse_whole, conflicts_with = "no_shadows")]
    pub shadow_resolution: Option<u32>,
    /// Compute shadow tables from the baked grid or straight from the model.
    #[arg(
        long,
        value_enum,
        ignore_case = true,
        default_value = "grid",
        conflicts_with = "no_shadows"
    )]
    pub shadow_source: ShadowSource,
    /// Write no shadow tables (by default one `shadow.<light>` grid per light of the preset).
    #[arg(long)]
    pub no_shadows: bool,
    /// Keep the shadow tables in the .vdb file itself instead of the sidecar
    /// NAME.shadows.vdb beside it (by default NAME.vdb holds only what a renderer or DCC
    /// should load: `density`, and `vel` for frames).
    #[arg(long, conflicts_with = "no_shadows")]
    pub shadows_in_file: bool,
    /// Which axis is up in the file: y (the chapter, OpenVDB) or z (Blender; no shadow
    /// tables are built, gasvdb rebuilds them when it renders such a file).
    #[arg(long, value_enum, ignore_case = true, default_value = "y")]
    pub up: UpAxis,
    /// Write the model's density ρ instead of the render-ready extinction σt = τ·ρ (τ the
    /// preset's `render.extinction`) that Blender's Principled Volume at Density 1,
    /// Houdini and Mitsuba at scale 1 render as the preset looks.
    #[arg(long, conflicts_with = "density_scale")]
    pub raw_density: bool,
    /// Write K·ρ instead of τ·ρ (for artists who want their own scale).
    #[arg(long, value_name = "K", value_parser = super::parse_positive)]
    pub density_scale: Option<f32>,
    /// World units → file units: `--scale 0.1` makes a preset's unit 10 cm in the file (a cup
    /// of tea 12 cm across rather than 1.2 m); recorded as `gasvdb:scale` and undone by
    /// gasvdb's readers.
    #[arg(long, value_name = "S", default_value = "1", value_parser = parse_scale)]
    pub scale: f32,
    #[command(flatten)]
    pub out: OutputArgs,
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub frames: FrameArgs,
    /// Bake only part K of N of the frame's leaves (balanced by their work), without shadow
    /// tables, into a part file for `gasvdb merge` [default output: PRESET.shardKofN.vdb].
    /// The merged parts are byte for byte this bake without `--shard`. With `--frames`, one
    /// frame only.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<gasvdb::shard::Shard>,
}

impl BakeArgs {
    /// The options that are preset keys, then `--set`.
    fn overrides(&self) -> Vec<Override> {
        let mut o = grid_overrides(self.voxel_size, self.resolution);
        push(
            &mut o,
            "object.pixel_size",
            "--pixel-size",
            self.pixel_size,
            float,
        );
        push(
            &mut o,
            "render.shadow_resolution",
            "--shadow-resolution",
            self.shadow_resolution,
            whole,
        );
        o.extend(self.scene.set.iter().cloned());
        o
    }
}

/// Runs `gasvdb bake`.
pub fn run(args: &BakeArgs) -> Result<(), CliError> {
    let loaded = load_preset(&args.preset, &args.overrides())?;
    let shadows = (!args.no_shadows && args.up == UpAxis::Y).then_some(args.shadow_source);
    let options = BakeOptions {
        cutoff: args.cutoff,
        storage: Storage {
            codec: args.compression,
            half: args.half,
        },
        shadows,
        up: args.up,
        frame: None,
        values: match (args.raw_density, args.density_scale) {
            (true, _) => DensityValues::Raw,
            (false, Some(k)) => DensityValues::Scaled(k),
            (false, None) => DensityValues::Extinction,
        },
        scale: args.scale,
    };
    let p = &loaded.preset;
    let mut estimate = Estimate::default();
    budget::add_grid(&mut estimate, p);
    if shadows.is_some() {
        budget::add_tables(&mut estimate, &p.render, p.lights.len(), 2);
    }
    estimate
        .check(args.scene.max_memory())
        .map_err(|e| CliError::bad_input(format!("{}: {e}", loaded.origin)))?;
    if let Some(shard) = args.shard {
        return run_shard(args, &loaded, options, shard);
    }
    if let Some(frames) = args.frames.list() {
        return run_sequence(args, &loaded, options, &frames);
    }
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.vdb", loaded.name)));
    let write = args.out.writer(&output)?;
    let bar = args.out.bar(&format!("baking {}", loaded.name));
    let baked = with_threads(args.scene.threads, || {
        pipeline::bake_preset(&loaded, &options, &bar)
    })?
    .map_err(|e| CliError::bad_input(format!("{}: {e}", loaded.origin)))?;
    let write_start = std::time::Instant::now();
    let size = write_baked(&baked, &output, &write, args.shadows_in_file, &bar)
        .map_err(|e| CliError::failure(format!("writing {}: {e}", output.display())))?;
    bar.finish();
    let write_seconds = write_start.elapsed().as_secs_f64();
    let r = &baked.report;
    let memory = baked.density.grid.tree.memory_bytes() as u64;
    let rate = r.evaluated_voxels as f64 / r.seconds.max(1e-9);
    let tables = baked.shadows.len();
    let table_dims = baked.shadows.first().map(|t| t.dims().x);
    if args.out.json {
        return output::json(&json!({
            "preset": loaded.name,
            "output": output.display().to_string(),
            "active_voxels": r.active_voxels,
            "leaves": r.leaves,
            "tiles": r.tiles,
            "evaluated_leaves": r.evaluated_leaves,
            "evaluated_voxels": r.evaluated_voxels,
            "seconds": r.seconds,
            "voxels_per_second": rate,
            "shadow_tables": tables,
            "shadow_resolution": table_dims,
            "shadow_seconds": baked.shadow_seconds,
            "file_bytes": size,
            "write_seconds": write_seconds,
            "grid_memory_bytes": memory,
            "estimated_memory_bytes": estimate.total(),
            "voxel_size": baked.voxel_size,
            "pixel_size": baked.pixel_size,
        }));
    }
    if !args.out.quiet {
        output::line(format!(
            "baked {} into {}: {} active voxels, {} leaves, {} tiles, {:.2} s, {:.1} M voxels/s, {} shadow table{}{} in {:.2} s, file {} written in {:.2} s, grid memory {} (voxel {}, pixel size {})",
            loaded.name,
            output.display(),
            r.active_voxels,
            r.leaves,
            r.tiles,
            r.seconds,
            rate / 1e6,
            tables,
            if tables == 1 { "" } else { "s" },
            table_dims.map_or(String::new(), |n| format!(" ({n}³)")),
            baked.shadow_seconds,
            human_bytes(size),
            write_seconds,
            human_bytes(memory),
            baked.voxel_size,
            baked.pixel_size,
        ))?;
    }
    Ok(())
}

/// Bakes one shard of a frame (or of the still) into a part file.
fn run_shard(
    args: &BakeArgs,
    loaded: &gasvdb::LoadedPreset,
    mut options: BakeOptions,
    shard: gasvdb::shard::Shard,
) -> Result<(), CliError> {
    match args.frames.list().as_deref() {
        None => {}
        Some([frame]) => options.frame = Some(*frame),
        Some(_) => {
            return Err(CliError::bad_input(
                "--shard bakes part of one frame: give --frames N with one frame, and a job per frame",
            ));
        }
    }
    let output = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{}.shard{}of{}.vdb",
            loaded.name, shard.index, shard.count
        ))
    });
    let write = args.out.writer(&output)?;
    let bar = args
        .out
        .bar(&format!("baking {} shard {shard}", loaded.name));
    let (part, report) = with_threads(args.scene.threads, || {
        pipeline::bake_shard(loaded, &options, shard, args.shadows_in_file, &bar)
    })?
    .map_err(|e| CliError::bad_input(format!("{}: {e}", loaded.origin)))?;
    make_parent(&output)?;
    let size = gasvdb::vdb::write_file_reporting(
        &output,
        &[gasvdb::vdb::GridRef::Float(&part)],
        &gasvdb::vdb::Metadata::new(),
        &write,
        &bar,
    )
    .map_err(|e| CliError::failure(format!("writing {}: {e}", output.display())))?;
    bar.finish();
    if args.out.json {
        return output::json(&json!({
            "preset": loaded.name,
            "output": output.display().to_string(),
            "shard": shard.to_string(),
            "frame": options.frame,
            "leaves": part.grid.tree.leaf_count(),
            "active_voxels": part.grid.tree.active_voxel_count(),
            "evaluated_voxels": report.evaluated_voxels,
            "seconds": report.seconds,
            "file_bytes": size,
        }));
    }
    if !args.out.quiet {
        output::line(format!(
            "baked shard {shard} of {} into {}: {} active voxels, {} leaves, {:.2} s, file {} (merge the parts with `gasvdb merge`)",
            loaded.name,
            output.display(),
            part.grid.tree.active_voxel_count(),
            part.grid.tree.leaf_count(),
            report.seconds,
            human_bytes(size),
        ))?;
    }
    Ok(())
}

/// Bakes frames of the preset's `[animation]`, one file each.
fn run_sequence(
    args: &BakeArgs,
    loaded: &gasvdb::LoadedPreset,
    options: BakeOptions,
    frames: &[u32],
) -> Result<(), CliError> {
    let pattern = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.####.vdb", loaded.name)));
    check_pattern(&pattern, frames.len())?;
    let p = &loaded.preset;
    for f in [frames.first(), frames.last()].into_iter().flatten() {
        p.validate_frame(*f).map_err(|(key, message)| {
            CliError::bad_input(format!("{}: key `{key}`: {message}", loaded.origin))
        })?;
    }
    let write = WriteOptions {
        force: args.out.force,
    };
    let bar = Bar::new(
        &format!("baking {}", loaded.name),
        args.out.quiet || args.out.json,
    );
    gasvdb::progress::Progress::begin(&bar, frames.len() as u64);
    let start = std::time::Instant::now();
    let (mut done, mut skipped, mut bytes) = (Vec::new(), 0usize, 0u64);
    for &frame in frames {
        let path = frame_path(&pattern, frame);
        if args.frames.skip_existing && path.exists() {
            skipped += 1;
            gasvdb::progress::Progress::advance(&bar, 1);
            continue;
        }
        write
            .check(&path)
            .map_err(|e| CliError::bad_input(format!("{}: {e}", path.display())))?;
        let options = BakeOptions {
            frame: Some(frame),
            ..options.clone()
        };
        let baked = with_threads(args.scene.threads, || {
            pipeline::bake_preset(loaded, &options, &())
        })?
        .map_err(|e| CliError::bad_input(format!("{}: frame {frame}: {e}", loaded.origin)))?;
        make_parent(&path)?;
        let size = write_baked(&baked, &path, &write, args.shadows_in_file, &())
            .map_err(|e| CliError::failure(format!("writing {}: {e}", path.display())))?;
        bytes += size;
        done.push(json!({
            "frame": frame,
            "file": path.display().to_string(),
            "active_voxels": baked.report.active_voxels,
            "file_bytes": size,
        }));
        gasvdb::progress::Progress::advance(&bar, 1);
    }
    bar.finish();
    let seconds = start.elapsed().as_secs_f64();
    let rate = done.len() as f64 / seconds.max(1e-9);
    if args.out.json {
        return output::json(&json!({
            "preset": loaded.name,
            "pattern": pattern.display().to_string(),
            "frames": done,
            "skipped": skipped,
            "seconds": seconds,
            "frames_per_second": rate,
            "bytes": bytes,
        }));
    }
    if !args.out.quiet {
        output::line(format!(
            "baked {} of {} into {}{}: {seconds:.2} s, {rate:.2} frames/s, {}",
            frames_phrase(done.len()),
            loaded.name,
            pattern.display(),
            skipped_phrase(skipped),
            human_bytes(bytes)
        ))?;
    }
    Ok(())
}

/// Parses a scale from 1e-6 to 1e6.
fn parse_scale(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if (1e-6..=1e6).contains(&v) => Ok(v),
        _ => Err(format!("expected a scale from 1e-6 to 1e6, found `{s}`")),
    }
}

/// Writes a bake: tables in the sidecar unless `in_file`; returns the bytes written.
pub(super) fn write_baked(
    baked: &pipeline::Baked,
    path: &std::path::Path,
    write: &WriteOptions,
    in_file: bool,
    progress: &dyn gasvdb::progress::Progress,
) -> Result<u64, gasvdb::vdb::VdbError> {
    if in_file {
        baked.write(path, write, progress)
    } else {
        baked
            .write_with_sidecar(path, write, progress)
            .map(|(a, b)| a + b.unwrap_or(0))
    }
}
