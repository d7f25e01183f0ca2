//! `gasvdb render`: a preset or a `.vdb` file to EXR and PNG images.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use glam::Vec3;

use super::frames::{FrameArgs, frames_phrase, skipped_phrase};
use super::progress::Bar;
use super::{
    CliError, OutputArgs, SceneArgs, array, float, grid_overrides, output, parse_bounces,
    parse_height, parse_number, parse_point, parse_resolution, parse_shadow_resolution, parse_spp,
    parse_width, push, whole, with_threads,
};
use gasvdb::pipeline::{self, FramePattern, RenderJob, RenderOptions};
use gasvdb::preset::Override;
use gasvdb::render::ShadowMode;

/// Options of `gasvdb render`. Options named after a preset key set that key (checked as
/// in a file, e.g. `--fov` is `camera.fov_deg`, 0 < fov < 180); `--set` sets any other.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A preset (embedded name or file; baked in memory) or a .vdb file.
    pub input: String,
    /// Output image, .exr (linear RGBA float) or .png (sRGB 8-bit); repeat for both.
    #[arg(short, long = "output", value_name = "FILE", required = true)]
    pub outputs: Vec<PathBuf>,
    /// The float grid to render from a .vdb file [default: `density`, else the file's only
    /// float grid].
    #[arg(long, value_name = "NAME", default_value = "density")]
    pub grid: String,
    /// Evaluate the procedural model at every sample instead of a baked grid (presets only).
    #[arg(long)]
    pub direct: bool,
    /// Bake resolution for a preset, 1 to 16384 (`grid.resolution`).
    #[arg(long, value_name = "N", value_parser = parse_resolution, allow_hyphen_values = true)]
    pub resolution: Option<u32>,
    /// Bake voxel size for a preset (`grid.voxel_size`).
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Self-shadowing method.
    #[arg(long, value_enum, ignore_case = true, default_value = "table")]
    pub shadows: ShadowMode,
    /// Shadow-table points per axis, 2 to 1024 (`render.shadow_resolution`) [default: the
    /// preset's, else sized by accuracy: 64 to 256 until within `render.shadow_tolerance`].
    #[arg(long, value_name = "N", value_parser = parse_shadow_resolution, allow_hyphen_values = true)]
    pub shadow_resolution: Option<u32>,
    /// Image width in pixels, 1 to 16384 (`camera.width`).
    #[arg(long, value_name = "PIXELS", value_parser = parse_width, allow_hyphen_values = true)]
    pub width: Option<u32>,
    /// Image height in pixels, 1 to 16384 (`camera.height`).
    #[arg(long, value_name = "PIXELS", value_parser = parse_height, allow_hyphen_values = true)]
    pub height: Option<u32>,
    /// Samples per pixel, stratified, 1 to 65536 (`render.spp`).
    #[arg(long, value_name = "N", value_parser = parse_spp, allow_hyphen_values = true)]
    pub spp: Option<u32>,
    /// Volume bounces after the first scattering, 0 to 1024 (`render.bounces`): light
    /// that scatters more than once, by random walks (Cycles' volume bounces; Mitsuba's
    /// max_depth N + 2). 0 is the chapter's single scattering [default: the preset's, 0].
    /// Needs a grid (not --direct); give it samples (--spp 16 and more) for its noise.
    #[arg(long, value_name = "N", value_parser = parse_bounces, allow_hyphen_values = true)]
    pub bounces: Option<u32>,
    /// March step in world units, > 0 (`render.step`) [default: one voxel].
    #[arg(long, value_name = "LENGTH", value_parser = parse_number, allow_hyphen_values = true)]
    pub step: Option<f32>,
    /// Step of traced shadow rays in world units, > 0 (`render.shadow_step`).
    #[arg(long, value_name = "LENGTH", value_parser = parse_number, allow_hyphen_values = true)]
    pub shadow_step: Option<f32>,
    /// τ, the extinction per world unit per unit density, 0 to 1e6 (`render.extinction`).
    #[arg(long, value_name = "TAU", value_parser = parse_number, allow_hyphen_values = true)]
    pub extinction: Option<f32>,
    /// Scattering albedo, 0 to 1 (`render.albedo`).
    #[arg(long, value_name = "A", value_parser = parse_number, allow_hyphen_values = true)]
    pub albedo: Option<f32>,
    /// Replace the phase function by one Henyey-Greenstein lobe, −1 < G < 1 (`render.phase`).
    #[arg(long = "g", value_name = "G", value_parser = parse_number, allow_hyphen_values = true)]
    pub phase_g: Option<f32>,
    /// Vertical field of view in degrees, 0 < FOV < 180 (`camera.fov_deg`).
    #[arg(long, value_name = "DEGREES", value_parser = parse_number, allow_hyphen_values = true)]
    pub fov: Option<f32>,
    /// Camera position X,Y,Z (`camera.position`).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub camera: Option<Vec3>,
    /// Point the camera looks at, X,Y,Z (`camera.look_at`).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub look_at: Option<Vec3>,
    /// Stop a ray once its transmittance falls below this, 0 to 1 (`render.min_transmittance`).
    #[arg(long, value_name = "T", value_parser = parse_number, allow_hyphen_values = true)]
    pub min_transmittance: Option<f32>,
    /// Background colour R,G,B, linear, >= 0 (`render.background`).
    #[arg(long, value_name = "R,G,B", value_parser = parse_point, allow_hyphen_values = true)]
    pub background: Option<Vec3>,
    /// Ambient light R,G,B for higher-order scattering, >= 0 (`render.ambient`).
    #[arg(long, value_name = "R,G,B", value_parser = parse_point, allow_hyphen_values = true)]
    pub ambient: Option<Vec3>,
    /// Atmospheric attenuation of the background per world unit, >= 0
    /// (`render.background_attenuation`).
    #[arg(long, value_name = "K", value_parser = parse_number, allow_hyphen_values = true)]
    pub background_attenuation: Option<f32>,
    /// PNG exposure in stops, −64 to 64 (`render.exposure`; the EXR is written unscaled).
    #[arg(long, value_name = "STOPS", value_parser = parse_number, allow_hyphen_values = true)]
    pub exposure: Option<f32>,
    /// Leave out the preset's surfaces (render the gas alone).
    #[arg(long)]
    pub no_surfaces: bool,
    /// Leave out the emission of a glowing gas (its `temperature` grid or `[emission]`):
    /// scattered light only; the colour stays.
    #[arg(long)]
    pub no_emission: bool,
    /// Seed of the sample jitter.
    #[arg(long, value_name = "N", default_value = "0")]
    pub seed: u64,
    /// Sample point lights by the march's steps alone. By default each camera ray also
    /// takes one equiangular sample of every lamp (Kulla & Fajardo 2012), weighed against
    /// the steps', so that a lamp inside dense gas converges.
    #[arg(long)]
    pub no_equiangular: bool,
    /// Render a file's grid as this class whatever its own: `fog` renders a level set or a
    /// grid with negative values as a fog volume (negative values read as 0), which is
    /// otherwise refused.
    #[arg(long, value_name = "CLASS", value_parser = ["fog"])]
    pub grid_class: Option<String>,
    /// With --frames: also write the frames as one looping animated PNG (APNG) at the
    /// preset's fps, frame by frame as they are rendered (not with --skip-existing: the
    /// movie needs every frame).
    #[arg(long, value_name = "FILE.png", requires = "frames")]
    pub apng: Option<PathBuf>,
    #[command(flatten)]
    pub out: OutputArgs,
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub frames: FrameArgs,
}

impl RenderArgs {
    /// The options that are preset keys, then `--set`.
    fn overrides(&self) -> Vec<Override> {
        let mut o = grid_overrides(self.voxel_size, self.resolution);
        let s = self;
        push(
            &mut o,
            "render.shadow_resolution",
            "--shadow-resolution",
            s.shadow_resolution,
            whole,
        );
        push(&mut o, "camera.width", "--width", s.width, whole);
        push(&mut o, "camera.height", "--height", s.height, whole);
        push(&mut o, "render.spp", "--spp", s.spp, whole);
        push(&mut o, "render.bounces", "--bounces", s.bounces, whole);
        push(&mut o, "render.step", "--step", s.step, float);
        push(
            &mut o,
            "render.shadow_step",
            "--shadow-step",
            s.shadow_step,
            float,
        );
        push(
            &mut o,
            "render.extinction",
            "--extinction",
            s.extinction,
            float,
        );
        push(&mut o, "render.albedo", "--albedo", s.albedo, float);
        push(&mut o, "camera.fov_deg", "--fov", s.fov, float);
        push(
            &mut o,
            "render.min_transmittance",
            "--min-transmittance",
            s.min_transmittance,
            float,
        );
        push(&mut o, "render.exposure", "--exposure", s.exposure, float);
        push(
            &mut o,
            "render.background_attenuation",
            "--background-attenuation",
            s.background_attenuation,
            float,
        );
        for (key, flag, v) in [
            ("camera.position", "--camera", s.camera),
            ("camera.look_at", "--look-at", s.look_at),
            ("render.background", "--background", s.background),
            ("render.ambient", "--ambient", s.ambient),
        ] {
            if let Some(v) = v {
                o.push(Override::new(
                    key,
                    array(&v),
                    format!("{flag} {},{},{}", v.x, v.y, v.z),
                ));
            }
        }
        if let Some(g) = s.phase_g {
            o.push(Override::new(
                "render.phase",
                format!("[{{ weight = 1.0, g = {} }}]", float(&g)),
                format!("--g {g}"),
            ));
        }
        o.extend(s.scene.set.iter().cloned());
        o
    }
}

/// Runs `gasvdb render`.
pub fn run(args: &RenderArgs) -> Result<(), CliError> {
    let write = args.out.write_options();
    let options = RenderOptions {
        overrides: args.overrides(),
        direct: args.direct,
        grid_name: args.grid.clone(),
        shadows: args.shadows,
        seed: args.seed,
        no_surfaces: args.no_surfaces,
        max_memory: args.scene.max_memory(),
        frame: None,
        force_fog: args.grid_class.is_some(),
        no_emission: args.no_emission,
        no_equiangular: args.no_equiangular,
    };
    if let Some(frames) = args.frames.range()? {
        return run_sequence(args, &options, &frames);
    }
    if FramePattern::new(&args.input).has_frame_number() {
        return Err(CliError::bad_input(format!(
            "`{}` names a sequence (a run of #): give --frames A-B to render its frames",
            args.input
        )));
    }
    let input = std::path::Path::new(&args.input);
    let inputs = [
        (input.to_path_buf(), "the input".to_string()),
        (
            gasvdb::schema::sidecar_path(input),
            "the input's sidecar".to_string(),
        ),
    ];
    let outputs: Vec<(&std::path::Path, &str)> = args
        .outputs
        .iter()
        .map(|o| (o.as_path(), "an image"))
        .collect();
    pipeline::check_outputs(&outputs, &inputs)?;
    for out in &args.outputs {
        pipeline::check_image_output(out, &write)?;
    }
    let start = Instant::now();
    let (job, image) = with_threads(args.scene.threads, || -> Result<_, CliError> {
        let job = RenderJob::from_input(&args.input, &options)?;
        output::warnings(&job.warnings);
        let bar = Bar::new(
            &format!("rendering {}", job.name),
            args.out.quiet || args.out.json,
        );
        let image = job.render(&bar);
        bar.finish();
        Ok((job, image))
    })??;
    let seconds = start.elapsed().as_secs_f64();
    pipeline::write_images(
        &image,
        &args.outputs,
        job.render.exposure,
        &write,
        &job.inputs,
    )?;
    let summary = job.summary(&image, seconds, &args.outputs);
    if args.out.json {
        return output::json(
            &serde_json::to_value(&summary)
                .map_err(|e| CliError::failure(format!("writing JSON: {e}")))?,
        );
    }
    if !args.out.quiet {
        output::line(format!(
            "rendered {} at {}×{}, {} spp, step {}, τ {}, shadows: {}, in {:.2} s → {}",
            summary.name,
            summary.width,
            summary.height,
            summary.spp,
            summary.step,
            summary.extinction,
            summary.shadows,
            seconds,
            summary.outputs.join(", ")
        ))?;
    }
    Ok(())
}

/// Renders frames: of a `.vdb` sequence when the input holds `#`, else of a preset's
/// `[animation]` ([`pipeline::render_sequence`]).
fn run_sequence(
    args: &RenderArgs,
    options: &RenderOptions,
    frames: &pipeline::FrameRange,
) -> Result<(), CliError> {
    let outputs: Vec<FramePattern> = args.outputs.iter().map(FramePattern::new).collect();
    let bar = Bar::new(
        &format!("rendering {}", args.input),
        args.out.quiet || args.out.json,
    );
    let report = with_threads(args.scene.threads, || {
        pipeline::render_sequence(
            &args.input,
            options,
            &outputs,
            frames,
            &args.frames.sequence(&args.out),
            args.apng.as_deref(),
            &bar,
            &mut |_| {},
        )
    })??;
    bar.finish();
    for f in &report.frames {
        output::warnings(&f.warnings);
    }
    if args.out.json {
        return output::json(
            &serde_json::to_value(&report)
                .map_err(|e| CliError::failure(format!("writing JSON: {e}")))?,
        );
    }
    if !args.out.quiet {
        output::line(format!(
            "rendered {} of {}{}: {:.2} s, {:.2} frames/s",
            frames_phrase(report.frames.len()),
            args.input,
            skipped_phrase(report.skipped),
            report.seconds,
            report.frames_per_second,
        ))?;
    }
    Ok(())
}
