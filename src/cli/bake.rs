//! `gasvdb bake`: a preset's gas into a `.vdb` file (or a sequence of them, or one shard).

use std::path::PathBuf;

use clap::Args;

use super::frames::{FrameArgs, frames_phrase, skipped_phrase};
use super::{
    CliError, OutputArgs, SceneArgs, float, grid_overrides, load_preset, output, parse_number,
    parse_resolution, parse_shadow_resolution, push, whole, with_threads,
};
use gasvdb::grid::UpAxis;
use gasvdb::limits::human_bytes;
use gasvdb::pipeline::{self, BakeOptions, BakeSummary, DensityValues, FramePattern};
use gasvdb::preset::Override;
use gasvdb::shadow::ShadowSource;
use gasvdb::vdb::{Codec, Storage};

/// Options of `gasvdb bake`.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// An embedded preset's name (see `gasvdb presets`) or the path of a preset file.
    pub preset: String,
    /// Where to write the .vdb file [default: PRESET_NAME.vdb in the current directory;
    /// PRESET_NAME.####.vdb for frames]. Its folder is made if missing.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// World size of a voxel (the preset key `grid.voxel_size`).
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Voxels along the longest axis of the gas's bounds, 1 to 16384 (`grid.resolution`).
    #[arg(long, value_name = "N", value_parser = parse_resolution, allow_hyphen_values = true)]
    pub resolution: Option<u32>,
    /// Turbulence pixel size in noise space (`object.pixel_size`) [default: one voxel in
    /// noise space].
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true)]
    pub pixel_size: Option<f32>,
    /// Densities at or below this value are inactive, >= 0 (0 drops exact zeros only).
    #[arg(long, value_name = "VALUE", default_value = "0", value_parser = parse_number, allow_hyphen_values = true)]
    pub cutoff: f32,
    /// How to compress the values: blosc (LZ4, OpenVDB's own default), zip (zlib: ~5 %
    /// smaller, ~5× slower to write) or none.
    #[arg(long, value_enum, ignore_case = true, default_value = "blosc")]
    pub compression: Codec,
    /// Store values as half floats (16 bits).
    #[arg(long)]
    pub half: bool,
    /// Shadow-table points per axis, 2 to 1024 (`render.shadow_resolution`) [default: the
    /// preset's, else sized by accuracy: 64 to 256 until within `render.shadow_tolerance`].
    #[arg(long, value_name = "N", value_parser = parse_shadow_resolution, allow_hyphen_values = true, conflicts_with = "no_shadows")]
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
    /// should load: `density`, and `vel` for frames). An output that is not a regular file
    /// (a device, a pipe) needs this or --no-shadows: no sidecar can go beside it.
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
    /// Write K·ρ instead of τ·ρ (for artists who want their own scale), 0 < K <= 1e6.
    #[arg(long, value_name = "K", value_parser = parse_number, allow_hyphen_values = true)]
    pub density_scale: Option<f32>,
    /// World units → file units, 1e-6 to 1e6: `--scale 0.1` makes a preset's unit 10 cm in
    /// the file (a cup of tea 12 cm across rather than 1.2 m); recorded as `gasvdb:scale`
    /// and undone by gasvdb's readers.
    #[arg(long, value_name = "S", default_value = "1", value_parser = parse_number, allow_hyphen_values = true)]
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
    pub shard: Option<gasvdb::Shard>,
    /// Also write a USD stage of the bake (`.usda`): a Volume whose fields point at the file
    /// (time-sampled over the frames of a sequence), with the preset's surfaces, lights and
    /// camera (as `gasvdb export usd` writes it).
    #[arg(long, value_name = "FILE.usda")]
    pub usd: Option<PathBuf>,
    /// The file format: vdb (OpenVDB, the tables in a sidecar) or nanovdb (one .nvdb with
    /// the density, a frame's vel and the tables; NanoVDB keeps no metadata, so bake a .vdb
    /// too to render it with its preset) [default: the output's extension, .vdb or .nvdb,
    /// else vdb; a format the output's name contradicts is refused; default output:
    /// PRESET.vdb or PRESET.nvdb].
    #[arg(long, value_enum, ignore_case = true)]
    pub format: Option<pipeline::FileFormat>,
    /// The grids to write, comma-separated, `density` among them: density, vel (frames),
    /// flame and temperature (a preset's `[emission]`), color (its `[color]`) [default:
    /// every grid the preset makes].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub grids: Option<Vec<String>>,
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

    /// The bake's options; the library checks their ranges.
    fn options(&self) -> Result<BakeOptions, CliError> {
        Ok(BakeOptions {
            cutoff: self.cutoff,
            storage: Storage {
                codec: self.compression,
                half: self.half,
            },
            shadows: (!self.no_shadows).then_some(self.shadow_source),
            shadows_in_file: self.shadows_in_file,
            up: self.up,
            frame: None,
            values: match (self.raw_density, self.density_scale) {
                (true, _) => DensityValues::Raw,
                (false, Some(k)) => DensityValues::Scaled(k),
                (false, None) => DensityValues::Extinction,
            },
            scale: self.scale,
            max_memory: self.scene.max_memory(),
            grids: match &self.grids {
                Some(names) => pipeline::GridSet::parse(names)?,
                None => pipeline::GridSet::ALL,
            },
        })
    }
}

impl BakeArgs {
    /// The format written: `--format`, or the output's extension (a contradiction refused).
    fn file_format(&self) -> Result<pipeline::FileFormat, gasvdb::JobError> {
        match &self.output {
            Some(out) => pipeline::FileFormat::of_output(self.format, out),
            None => Ok(self.format.unwrap_or_default()),
        }
    }
}

/// Runs `gasvdb bake`, then `--usd`'s stage of what it wrote.
pub fn run(args: &BakeArgs) -> Result<(), CliError> {
    let loaded = load_preset(&args.preset, &args.overrides())?;
    let options = args.options()?;
    options.validate()?;
    if args.file_format()? == pipeline::FileFormat::Nanovdb
        && (args.usd.is_some() || args.shard.is_some())
    {
        return Err(CliError::bad_input(
            "--format nanovdb writes no .vdb for --usd to point at nor parts for merge: bake a .vdb for those".to_string(),
        ));
    }
    if let Some(shard) = args.shard {
        if args.usd.is_some() {
            return Err(CliError::bad_input(
                "--usd writes a stage of the whole bake: give it to the merge's bake, not to --shard".to_string(),
            ));
        }
        return run_shard(args, &loaded, options, shard);
    }
    if let Some(usd) = &args.usd {
        pipeline::check_stage_name(usd)?;
        // The stage must not replace the preset, a mesh, or what the bake writes.
        let mut inputs = loaded.input_files();
        let range = args.frames.range()?;
        let main = args.output.clone().unwrap_or_else(|| {
            let frames = if range.is_some() { ".####" } else { "" };
            PathBuf::from(format!(
                "{}{frames}.{}",
                loaded.name,
                args.format.unwrap_or_default().extension()
            ))
        });
        let frames = match range {
            Some(range) => range
                .frames()
                .into_iter()
                .map(|f| pipeline::FramePattern::new(&main).path(f))
                .collect(),
            None => vec![main],
        };
        for f in &frames {
            for (p, what) in pipeline::bake_outputs(f, true) {
                inputs.push((p, format!("{what} of the bake")));
            }
        }
        pipeline::check_outputs(&[(usd.as_path(), "the --usd stage")], &inputs)?;
        gasvdb::atomic_file::prepare(usd, &args.out.write_options())
            .map_err(|e| CliError::bad_input(format!("--usd {}: {e}", usd.display())))?;
    }
    let written = if let Some(frames) = args.frames.range()? {
        let pattern = args.output.clone().unwrap_or_else(|| {
            PathBuf::from(format!(
                "{}.####.{}",
                loaded.name,
                args.format.unwrap_or_default().extension()
            ))
        });
        run_sequence(args, &loaded, &options, &frames)?;
        pattern
    } else {
        run_still(args, &loaded, &options)?
    };
    if let Some(usd) = &args.usd {
        let r = gasvdb::pipeline::export_usd(&written.to_string_lossy(), &[], usd)?;
        if !args.out.quiet && !args.out.json {
            output::line(super::export::usd_line(&r))?;
        }
    }
    Ok(())
}

/// Bakes a still (or one frame) into its file: the file written.
fn run_still(
    args: &BakeArgs,
    loaded: &gasvdb::preset::LoadedPreset,
    options: &BakeOptions,
) -> Result<PathBuf, CliError> {
    let output = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{}.{}",
            loaded.name,
            args.format.unwrap_or_default().extension()
        ))
    });
    let write = args.out.write_options();
    let bar = args.out.bar(&format!("baking {}", loaded.name));
    let (baked, written) = with_threads(args.scene.threads, || {
        pipeline::bake_file_as(loaded, options, &output, args.file_format()?, &write, &bar)
    })??;
    bar.finish();
    let summary = baked.summary(&loaded.name, &output, &written);
    output::warnings(&summary.warnings);
    if args.out.json {
        output::json(&serde_json::to_value(&summary).map_err(json_error)?)?;
    } else if !args.out.quiet {
        output::line(summary_line(&summary))?;
    }
    Ok(output)
}

fn json_error(e: serde_json::Error) -> CliError {
    CliError::failure(format!("writing JSON: {e}"))
}

/// The one line a bake prints.
fn summary_line(s: &BakeSummary) -> String {
    let tables = s.shadow_tables;
    let file = match s.sidecar_bytes {
        Some(side) => format!(
            "file {} (+ sidecar {})",
            human_bytes(s.file_bytes),
            human_bytes(side)
        ),
        None => format!("file {}", human_bytes(s.file_bytes)),
    };
    format!(
        "baked {} into {}: {} active voxels, {} leaves, {} tiles, {:.2} s, {:.1} M voxels/s ({}), {} shadow table{}{} in {:.2} s, {file} written in {:.2} s, grid memory {} (voxel {}, pixel size {})",
        s.preset,
        s.output,
        s.active_voxels,
        s.leaves,
        s.tiles,
        s.seconds,
        s.voxels_per_second / 1e6,
        s.simd,
        tables,
        if tables == 1 { "" } else { "s" },
        match (s.shadow_resolution, s.shadow_cell_voxels) {
            (Some(n), Some(c)) => format!(
                " ({n} points along the longest side, cells of {c:.2} voxels, {} points stored)",
                s.shadow_points
            ),
            _ => String::new(),
        },
        s.shadow_seconds,
        s.write_seconds,
        human_bytes(s.grid_memory_bytes),
        s.voxel_size,
        s.pixel_size,
    )
}

/// Bakes one shard of a frame (or of the still) into a part file.
fn run_shard(
    args: &BakeArgs,
    loaded: &gasvdb::LoadedPreset,
    mut options: BakeOptions,
    shard: gasvdb::Shard,
) -> Result<(), CliError> {
    if let Some(frames) = args.frames.range()? {
        match frames.frames().as_slice() {
            [frame] => options.frame = Some(*frame),
            _ => {
                return Err(CliError::bad_input(
                    "--shard bakes part of one frame: give --frames N with one frame, and a job per frame",
                ));
            }
        }
    }
    let output = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{}.shard{}of{}.vdb",
            loaded.name, shard.index, shard.count
        ))
    });
    let write = args.out.write_options();
    pipeline::check_output(&output, &write, false)?;
    let bar = args
        .out
        .bar(&format!("baking {} shard {shard}", loaded.name));
    let (part, report) = with_threads(args.scene.threads, || {
        pipeline::bake_shard(loaded, &options, shard, &bar)
    })??;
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
        return output::json(&serde_json::json!({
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
    options: &BakeOptions,
    frames: &pipeline::FrameRange,
) -> Result<(), CliError> {
    let pattern = FramePattern::new(args.output.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{}.####.{}",
            loaded.name,
            args.format.unwrap_or_default().extension()
        ))
    }));
    let bar = args.out.bar(&format!("baking {}", loaded.name));
    let report = with_threads(args.scene.threads, || {
        pipeline::bake_sequence(
            loaded,
            options,
            &pattern,
            frames,
            &pipeline::SequenceOptions {
                format: Some(args.file_format()?),
                ..args.frames.sequence(&args.out)
            },
            &bar,
            &mut |_| {},
        )
    })??;
    bar.finish();
    let mut seen: Vec<String> = Vec::new();
    for w in report.frames.iter().flat_map(|f| &f.warnings) {
        if !seen.contains(w) {
            seen.push(w.clone());
        }
    }
    output::warnings(&seen);
    if args.out.json {
        return output::json(&serde_json::to_value(&report).map_err(json_error)?);
    }
    if !args.out.quiet {
        output::line(format!(
            "baked {} of {} into {}{}: {:.2} s, {:.2} frames/s, {}",
            frames_phrase(report.frames.len()),
            loaded.name,
            pattern.as_path().display(),
            skipped_phrase(report.skipped),
            report.seconds,
            report.frames_per_second,
            human_bytes(report.bytes)
        ))?;
    }
    Ok(())
}
