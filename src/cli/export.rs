//! `gasvdb export mitsuba`: a preset or `.vdb` file as a Mitsuba 3 scene; `gasvdb export
//! obj`: its surfaces as meshes; `gasvdb export usd`: a baked file or sequence as a USD
//! stage.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::{
    CliError, SceneArgs, output, parse_height, parse_resolution, parse_width, push, whole,
};
use gasvdb::limits::MAX_SPP;
use gasvdb::pipeline::{RenderJob, RenderOptions};
use gasvdb::preset::Override;
use gasvdb::render::ShadowMode;

/// The export targets.
#[derive(Debug, Subcommand)]
pub enum ExportTarget {
    /// Mitsuba 3: DIR/density.vol and DIR/scene.xml (render with tools/mitsuba/render.py).
    Mitsuba(MitsubaArgs),
    /// The preset's surfaces (the teacup…) as Wavefront OBJ meshes, Y up, with an MTL of
    /// their diffuse colours: FILE.obj and FILE.mtl.
    Obj(ObjArgs),
    /// A USD stage (.usda text) for a baked .vdb file or sequence: a Volume whose density
    /// and vel fields point at the files (filePath time-sampled over a sequence's frames,
    /// relative to the stage), and the stored preset's surfaces, lights and camera.
    Usd(UsdArgs),
    /// A .vdb file as NanoVDB (.nvdb, NanoVDB 32.4's layout, uncompressed): every float and
    /// vector grid with its name and class, written natively (no OpenVDB needed).
    Nanovdb(NanoArgs),
}

/// Options of `gasvdb export nanovdb`.
#[derive(Debug, Args)]
pub struct NanoArgs {
    /// A .vdb file (ours or any float/vec3s VDB gasvdb reads).
    pub input: PathBuf,
    /// The .nvdb file to write.
    #[arg(short, long, value_name = "FILE.nvdb")]
    pub output: PathBuf,
    /// Float grids quantized to 16 bits per leaf (NanoVDB's Fp16: `min + code · (max −
    /// min) / 65535` within each 8³ leaf), about half the size.
    #[arg(long)]
    pub half: bool,
}

/// Runs `gasvdb export nanovdb`.
fn run_nanovdb(args: &NanoArgs) -> Result<(), CliError> {
    let r = gasvdb::pipeline::export_nanovdb(&args.input, &args.output, args.half)?;
    output::warnings(&r.warnings);
    output::line(format!(
        "wrote {}: {} grid{} ({}), {} bytes",
        r.output,
        r.grids.len(),
        if r.grids.len() == 1 { "" } else { "s" },
        r.grids.join(", "),
        r.bytes
    ))
}

/// Options of `gasvdb export usd`.
#[derive(Debug, Args)]
pub struct UsdArgs {
    /// A .vdb file baked by gasvdb, or a sequence's name with a run of # for the frame
    /// number (`smoke.####.vdb`: every frame of it on disk). Bake a preset first.
    pub input: String,
    /// The stage to write (`.usda`).
    #[arg(short, long, value_name = "FILE.usda")]
    pub output: PathBuf,
    /// Set any key of the stored preset, as in a preset file: KEY=VALUE (`camera.fov_deg=30`).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Override::parse_set, allow_hyphen_values = true)]
    pub set: Vec<Override>,
    /// Print what was written as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gasvdb export usd`.
fn run_usd(args: &UsdArgs) -> Result<(), CliError> {
    let r = gasvdb::pipeline::export_usd(&args.input, &args.set, &args.output)?;
    output::warnings(&r.warnings);
    if args.json {
        let value = serde_json::to_value(&r)
            .map_err(|e| CliError::failure(format!("writing JSON: {e}")))?;
        return output::json(&value);
    }
    output::line(usd_line(&r))
}

/// The one line `export usd` (and `bake --usd`) prints.
pub fn usd_line(r: &gasvdb::pipeline::UsdReport) -> String {
    format!(
        "wrote {}: a volume of {} field{} over {} file{}, {} mesh{}, {} light{}{}",
        r.output,
        r.fields.len(),
        if r.fields.len() == 1 { "" } else { "s" },
        r.files.len(),
        if r.files.len() == 1 { "" } else { "s" },
        r.meshes,
        if r.meshes == 1 { "" } else { "es" },
        r.lights,
        if r.lights == 1 { "" } else { "s" },
        if r.camera { ", a camera" } else { "" },
    )
}

/// Options of `gasvdb export obj`.
#[derive(Debug, Args)]
pub struct ObjArgs {
    /// A preset or a .vdb file baked by gasvdb (its stored preset).
    pub input: String,
    /// The OBJ file to write (its .mtl is written beside it).
    #[arg(short, long, value_name = "FILE.obj")]
    pub output: PathBuf,
    /// Half the side of the square an infinite plane (the teacup's table) becomes, in world
    /// units, > 0 [default: 10000, the horizon].
    #[arg(long, value_name = "HALF", value_parser = super::parse_number, allow_hyphen_values = true)]
    pub plane_size: Option<f32>,
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// Runs `gasvdb export obj`.
fn run_obj(args: &ObjArgs) -> Result<(), CliError> {
    let n =
        gasvdb::pipeline::export_obj(&args.input, &args.scene.set, &args.output, args.plane_size)?;
    output::line(format!(
        "exported {n} surface{} to {}",
        if n == 1 { "" } else { "s" },
        args.output.display()
    ))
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
    /// Bake resolution for a preset, 1 to 16384 (`grid.resolution`).
    #[arg(long, value_name = "N", value_parser = parse_resolution, allow_hyphen_values = true)]
    pub resolution: Option<u32>,
    /// Image width, 1 to 16384 (`camera.width`) [default: the preset's].
    #[arg(long, value_name = "PIXELS", value_parser = parse_width, allow_hyphen_values = true)]
    pub width: Option<u32>,
    /// Image height, 1 to 16384 (`camera.height`) [default: the preset's].
    #[arg(long, value_name = "PIXELS", value_parser = parse_height, allow_hyphen_values = true)]
    pub height: Option<u32>,
    /// Samples per pixel written into the scene, 1 to 65536.
    #[arg(long, value_name = "N", default_value = "64", value_parser = clap::value_parser!(u32).range(1..=MAX_SPP as i64))]
    pub spp: u32,
    /// Mitsuba's max_depth: 2 is exactly single scattering, more adds multiple scattering
    /// [default: the preset's `render.bounces` + 2, gasvdb's own render's depth].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1026), conflicts_with = "bounces")]
    pub max_depth: Option<u32>,
    /// Volume bounces after the first scattering, 0 to 1024 (`render.bounces`): the scene's
    /// max_depth is N + 2, what `gasvdb render --bounces N` renders.
    #[arg(long, value_name = "N", value_parser = super::parse_bounces, allow_hyphen_values = true)]
    pub bounces: Option<u32>,
    /// Also export the preset's surfaces (the teacup…) as OBJ meshes with diffuse BSDFs.
    #[arg(long)]
    pub surfaces: bool,
    /// The frame of the preset's `[animation]` to export (frame 1 is the still).
    #[arg(long, value_name = "N", value_parser = gasvdb::pipeline::FrameRange::parse_span)]
    pub frame: Option<(u32, u32)>,
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// Runs `gasvdb export`.
pub fn run(target: &ExportTarget) -> Result<(), CliError> {
    let args = match target {
        ExportTarget::Mitsuba(args) => args,
        ExportTarget::Obj(args) => return run_obj(args),
        ExportTarget::Usd(args) => return run_usd(args),
        ExportTarget::Nanovdb(args) => return run_nanovdb(args),
    };
    let mut overrides: Vec<Override> = super::grid_overrides(None, args.resolution);
    push(&mut overrides, "camera.width", "--width", args.width, whole);
    push(
        &mut overrides,
        "camera.height",
        "--height",
        args.height,
        whole,
    );
    push(
        &mut overrides,
        "render.bounces",
        "--bounces",
        args.bounces,
        whole,
    );
    overrides.extend(args.scene.set.iter().cloned());
    let options = RenderOptions {
        overrides,
        grid_name: args.grid.clone(),
        shadows: ShadowMode::Off,
        no_surfaces: !args.surfaces,
        max_memory: args.scene.max_memory(),
        frame: args.frame.map(|(first, _)| first),
        ..RenderOptions::default()
    };
    let job = super::with_threads(args.scene.threads, || {
        RenderJob::from_input(&args.input, &options)
    })??;
    output::warnings(&job.warnings);
    output::warnings(&gasvdb::pipeline::mitsuba_left_out(&job));
    let max_depth = args.max_depth.unwrap_or(job.render.bounces + 2);
    gasvdb::pipeline::write_mitsuba(&job, &args.output, args.spp, max_depth)?;
    output::line(format!(
        "exported {} to {} and {}",
        job.name,
        args.output.join("scene.xml").display(),
        args.output.join("density.vol").display()
    ))
}
