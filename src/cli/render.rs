//! `gasvdb render`: a preset or a `.vdb` file to EXR and PNG images.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use glam::Vec3;
use serde_json::json;

use super::frames::{
    FrameArgs, check_pattern, frame_path, frames_phrase, has_frame_number, make_parent,
    skipped_phrase,
};
use super::progress::Bar;
use super::{
    CliError, OutputArgs, SceneArgs, array, float, grid_overrides, output, parse_number,
    parse_point, parse_whole, push, whole, with_threads,
};
use gasvdb::atomic_file::{self, WriteOptions};
use gasvdb::pipeline::BakeOptions;
use gasvdb::preset::Override;
use gasvdb::render::ShadowMode;
use gasvdb::scene::{RenderJob, RenderOptions};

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
    #[arg(long, value_name = "N", value_parser = parse_whole)]
    pub resolution: Option<u32>,
    /// Bake voxel size for a preset (`grid.voxel_size`).
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Self-shadowing method.
    #[arg(long, value_enum, ignore_case = true, default_value = "table")]
    pub shadows: ShadowMode,
    /// Shadow-table points per axis, 2 to 1024 (`render.shadow_resolution`) [default: the
    /// preset's, else sized by accuracy: 64 to 256 until within `render.shadow_tolerance`].
    #[arg(long, value_name = "N", value_parser = parse_whole)]
    pub shadow_resolution: Option<u32>,
    /// Image width in pixels, 1 to 16384 (`camera.width`).
    #[arg(long, value_name = "PIXELS", value_parser = parse_whole)]
    pub width: Option<u32>,
    /// Image height in pixels, 1 to 16384 (`camera.height`).
    #[arg(long, value_name = "PIXELS", value_parser = parse_whole)]
    pub height: Option<u32>,
    /// Samples per pixel, stratified, 1 to 65536 (`render.spp`).
    #[arg(long, value_name = "N", value_parser = parse_whole)]
    pub spp: Option<u32>,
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
    /// Seed of the sample jitter.
    #[arg(long, value_name = "N", default_value = "0")]
    pub seed: u64,
    /// With --frames: also write the frames as one looping animated PNG (APNG) at the
    /// preset's fps.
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
    let write = WriteOptions {
        force: args.out.force,
    };
    for out in &args.outputs {
        match out
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("exr") | Some("png") => {}
            _ => {
                return Err(CliError::bad_input(format!(
                    "{}: the output must end in .exr or .png",
                    out.display()
                )));
            }
        }
        if !has_frame_number(out) {
            write
                .check(out)
                .map_err(|e| CliError::bad_input(format!("{}: {e}", out.display())))?;
        }
    }
    let options = RenderOptions {
        overrides: args.overrides(),
        direct: args.direct,
        grid_name: args.grid.clone(),
        bake: BakeOptions::default(),
        shadows: args.shadows,
        seed: args.seed,
        no_surfaces: args.no_surfaces,
        max_memory: args.scene.max_memory(),
        frame: None,
    };
    if let Some(frames) = args.frames.list() {
        return run_sequence(args, options, &frames, &write);
    }
    let start = Instant::now();
    let (job, image) = with_threads(args.scene.threads, || -> Result<_, CliError> {
        let job = RenderJob::from_input(&args.input, &options)
            .map_err(|e| CliError::bad_input(e.to_string()))?;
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
    write_images(&image, &args.outputs, job.render.exposure, &write)?;
    let s = job.settings();
    let shadows = match s.shadows {
        ShadowMode::Table => "table",
        ShadowMode::Traced => "traced",
        ShadowMode::Off => "off",
    };
    let outputs: Vec<String> = args
        .outputs
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    if args.out.json {
        return output::json(&json!({
            "name": job.name,
            "width": image.width,
            "height": image.height,
            "spp": s.spp,
            "step": s.step,
            "extinction": s.extinction,
            "shadows": shadows,
            "shadow_tables": job.tables.len(),
            "shadow_tables_read": job.tables_read,
            "seconds": seconds,
            "outputs": outputs,
            "warnings": job.warnings,
        }));
    }
    if !args.out.quiet {
        output::line(format!(
            "rendered {} at {}×{}, {} spp, step {}, τ {}, shadows: {shadows}, in {:.2} s → {}",
            job.name,
            image.width,
            image.height,
            s.spp,
            s.step,
            s.extinction,
            seconds,
            outputs.join(", ")
        ))?;
    }
    Ok(())
}

/// Encodes `image` into each output (EXR or PNG by extension), atomically.
fn write_images(
    image: &gasvdb::Image,
    outputs: &[PathBuf],
    exposure: f32,
    write: &WriteOptions,
) -> Result<(), CliError> {
    for out in outputs {
        let bytes = if out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            image.to_exr()
        } else {
            image.to_png(exposure)
        }
        .map_err(|e| CliError::failure(format!("encoding {}: {e}", out.display())))?;
        atomic_file::write_atomic_with(out, write, |w| w.write_all(&bytes))
            .map_err(|e| CliError::failure(format!("writing {}: {e}", out.display())))?;
    }
    Ok(())
}

/// Renders frames: of a `.vdb` sequence when the input holds `#`, else of a preset's
/// `[animation]`; each frame exactly as its file (or frame) alone.
fn run_sequence(
    args: &RenderArgs,
    options: RenderOptions,
    frames: &[u32],
    write: &WriteOptions,
) -> Result<(), CliError> {
    for out in &args.outputs {
        check_pattern(out, frames.len())?;
    }
    let from_files = has_frame_number(std::path::Path::new(&args.input));
    let bar = Bar::new(
        &format!("rendering {}", args.input),
        args.out.quiet || args.out.json,
    );
    gasvdb::progress::Progress::begin(&bar, frames.len() as u64);
    let start = Instant::now();
    let (mut done, mut skipped) = (Vec::new(), 0usize);
    let (mut movie, mut fps, mut exposure) = (Vec::new(), gasvdb::preset::DEFAULT_FPS, 0.0);
    for &frame in frames {
        let outputs: Vec<PathBuf> = args.outputs.iter().map(|o| frame_path(o, frame)).collect();
        if args.frames.skip_existing && outputs.iter().all(|o| o.exists()) {
            skipped += 1;
            gasvdb::progress::Progress::advance(&bar, 1);
            continue;
        }
        let (input, options) = if from_files {
            let path = frame_path(std::path::Path::new(&args.input), frame);
            (path.display().to_string(), options.clone())
        } else {
            let options = RenderOptions {
                frame: Some(frame),
                ..options.clone()
            };
            (args.input.clone(), options)
        };
        let (image, job_fps, job_exposure) =
            with_threads(args.scene.threads, || -> Result<_, CliError> {
                let job = RenderJob::from_input(&input, &options)
                    .map_err(|e| CliError::bad_input(format!("frame {frame}: {e}")))?;
                output::warnings(&job.warnings);
                Ok((job.render(&()), job.fps, job.render.exposure))
            })??;
        for o in &outputs {
            make_parent(o)?;
        }
        write_images(&image, &outputs, job_exposure, write)?;
        exposure = job_exposure;
        if args.apng.is_some() {
            fps = job_fps;
            movie.push(image);
        }
        done.push(json!({
            "frame": frame,
            "outputs": outputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        }));
        gasvdb::progress::Progress::advance(&bar, 1);
    }
    bar.finish();
    if let Some(path) = &args.apng {
        let rate = fps / args.frames.frame_step as f32;
        let bytes = gasvdb::render::to_apng(&movie, rate, exposure)
            .map_err(|e| CliError::failure(format!("encoding {}: {e}", path.display())))?;
        atomic_file::write_atomic_with(path, write, |w| w.write_all(&bytes))
            .map_err(|e| CliError::failure(format!("writing {}: {e}", path.display())))?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let rate = done.len() as f64 / seconds.max(1e-9);
    if args.out.json {
        return output::json(&json!({
            "input": args.input,
            "frames": done,
            "skipped": skipped,
            "seconds": seconds,
            "frames_per_second": rate,
        }));
    }
    if !args.out.quiet {
        output::line(format!(
            "rendered {} of {}{}: {seconds:.2} s, {rate:.2} frames/s",
            frames_phrase(done.len()),
            args.input,
            skipped_phrase(skipped),
        ))?;
    }
    Ok(())
}
