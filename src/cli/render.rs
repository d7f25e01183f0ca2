//! `gasvdb render`: a preset or a `.vdb` file to EXR and PNG images.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use glam::Vec3;

use super::progress::Bar;
use super::{
    CliError, load_preset, parse_count, parse_non_negative, parse_point, parse_positive,
    with_threads,
};
use crate::pipeline::BakeOptions;
use crate::render::ShadowMode;
use crate::scene::{Overrides, RenderJob, RenderOptions, SceneError};

/// How the marcher finds the light reaching each sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadowsArg {
    /// Trilinear lookups in precomputed shadow tables (the chapter's method).
    Table,
    /// A shadow ray marched toward each light from every sample.
    Traced,
    /// No self-shadowing.
    Off,
}

/// Options of `gasvdb render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A preset (embedded name or file; baked in memory) or a .vdb file.
    pub input: String,
    /// Output image, .exr (linear RGBA float) or .png (sRGB 8-bit); repeat for both.
    #[arg(short, long = "output", value_name = "FILE", required = true)]
    pub outputs: Vec<PathBuf>,
    /// The float grid to render from a .vdb file.
    #[arg(long, value_name = "NAME", default_value = "density")]
    pub grid: String,
    /// Evaluate the procedural model at every sample instead of a baked grid (presets only).
    #[arg(long)]
    pub direct: bool,
    /// Bake resolution for a preset: voxels along the longest axis of its bounds.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub resolution: Option<u32>,
    /// Bake voxel size for a preset.
    #[arg(long, value_name = "SIZE", value_parser = parse_positive, conflicts_with = "resolution")]
    pub voxel_size: Option<f32>,
    /// Self-shadowing method.
    #[arg(long, value_enum, default_value = "table")]
    pub shadows: ShadowsArg,
    /// Shadow-table points per axis [default: the preset's, else 64].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=1024))]
    pub shadow_resolution: Option<u32>,
    /// Image width in pixels [default: the preset's camera, else 640].
    #[arg(long, value_name = "PIXELS", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub width: Option<u32>,
    /// Image height in pixels [default: the preset's camera, else 480].
    #[arg(long, value_name = "PIXELS", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub height: Option<u32>,
    /// Samples per pixel, stratified.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub spp: Option<u32>,
    /// March step in world units [default: the preset's, else one voxel].
    #[arg(long, value_name = "LENGTH", value_parser = parse_positive)]
    pub step: Option<f32>,
    /// Step of traced shadow rays in world units [default: the march step].
    #[arg(long, value_name = "LENGTH", value_parser = parse_positive)]
    pub shadow_step: Option<f32>,
    /// τ, the extinction per world unit per unit density.
    #[arg(long, value_name = "TAU", value_parser = parse_non_negative)]
    pub extinction: Option<f32>,
    /// Scattering albedo, 0 to 1.
    #[arg(long, value_name = "A", value_parser = parse_non_negative)]
    pub albedo: Option<f32>,
    /// Replace the phase function by one Henyey-Greenstein lobe of asymmetry G (−1 < G < 1).
    #[arg(long = "g", value_name = "G", allow_hyphen_values = true)]
    pub phase_g: Option<f32>,
    /// Vertical field of view in degrees.
    #[arg(long, value_name = "DEGREES", value_parser = parse_positive)]
    pub fov: Option<f32>,
    /// Camera position X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub camera: Option<Vec3>,
    /// Point the camera looks at, X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub look_at: Option<Vec3>,
    /// Stop a ray once its transmittance falls below this (the chapter's 0.01).
    #[arg(long, value_name = "T", value_parser = parse_non_negative)]
    pub min_transmittance: Option<f32>,
    /// Background colour R,G,B (linear).
    #[arg(long, value_name = "R,G,B", value_parser = parse_point)]
    pub background: Option<Vec3>,
    /// Ambient light R,G,B for higher-order scattering.
    #[arg(long, value_name = "R,G,B", value_parser = parse_point)]
    pub ambient: Option<Vec3>,
    /// Atmospheric attenuation of the background per world unit.
    #[arg(long, value_name = "K", value_parser = parse_non_negative)]
    pub background_attenuation: Option<f32>,
    /// PNG exposure in stops (the EXR is written unscaled).
    #[arg(
        long,
        value_name = "STOPS",
        default_value = "0",
        allow_hyphen_values = true
    )]
    pub exposure: f32,
    /// Leave out the preset's surfaces (render the gas alone).
    #[arg(long)]
    pub no_surfaces: bool,
    /// Seed of the sample jitter.
    #[arg(long, value_name = "N", default_value = "0")]
    pub seed: u64,
    /// Worker threads [default: all cores]. The image is the same for any number.
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub threads: Option<usize>,
    /// No progress bar and no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

fn scene_error(e: SceneError) -> CliError {
    CliError::bad_input(e.to_string())
}

/// True when `input` names a VDB file (by extension, or by its magic number).
pub(crate) fn is_vdb(input: &str) -> bool {
    let path = Path::new(input);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("vdb"))
    {
        return true;
    }
    std::fs::File::open(path)
        .and_then(|mut f| {
            let mut magic = [0u8; 8];
            std::io::Read::read_exact(&mut f, &mut magic).map(|_| magic)
        })
        .is_ok_and(|m| i64::from_le_bytes(m) == crate::vdb::format::MAGIC)
}

/// Runs `gasvdb render`.
pub fn run(args: &RenderArgs) -> Result<(), CliError> {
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
    }
    if let Some(g) = args.phase_g
        && !(g > -1.0 && g < 1.0)
    {
        return Err(CliError::bad_input(format!(
            "--g must lie strictly between -1 and 1, found {g}"
        )));
    }
    let options = RenderOptions {
        overrides: Overrides {
            width: args.width,
            height: args.height,
            spp: args.spp,
            step: args.step,
            shadow_step: args.shadow_step,
            extinction: args.extinction,
            albedo: args.albedo,
            fov_deg: args.fov,
            camera_position: args.camera,
            look_at: args.look_at,
            min_transmittance: args.min_transmittance,
            background: args.background,
            ambient: args.ambient,
            background_attenuation: args.background_attenuation,
            phase_g: args.phase_g,
        },
        direct: args.direct,
        grid_name: args.grid.clone(),
        bake: BakeOptions {
            resolution: args.resolution,
            voxel_size: args.voxel_size,
            ..BakeOptions::default()
        },
        shadow_resolution: args.shadow_resolution,
        shadows: match args.shadows {
            ShadowsArg::Table => ShadowMode::Table,
            ShadowsArg::Traced => ShadowMode::Traced,
            ShadowsArg::Off => ShadowMode::Off,
        },
        seed: args.seed,
        no_surfaces: args.no_surfaces,
    };
    let vdb_input = is_vdb(&args.input);
    if vdb_input && args.direct {
        return Err(CliError::bad_input(
            "--direct needs a preset: a .vdb file holds no model",
        ));
    }
    let start = Instant::now();
    let (job, image) = with_threads(args.threads, || -> Result<_, CliError> {
        let job = if vdb_input {
            RenderJob::from_vdb(Path::new(&args.input), &options).map_err(scene_error)?
        } else {
            let loaded = load_preset(&args.input)?;
            RenderJob::from_preset(&loaded, &options).map_err(scene_error)?
        };
        let bar = Bar::new(&format!("rendering {}", job.name), args.quiet);
        let image = job.render(&bar);
        bar.finish();
        Ok((job, image))
    })??;
    let seconds = start.elapsed().as_secs_f64();
    for out in &args.outputs {
        let bytes = if out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            image.to_exr()
        } else {
            image.to_png(args.exposure)
        }
        .map_err(|e| CliError::failure(format!("encoding {}: {e}", out.display())))?;
        crate::atomic_file::write_atomic(out, &bytes)
            .map_err(|e| CliError::failure(format!("writing {}: {e}", out.display())))?;
    }
    if !args.quiet {
        let s = job.settings();
        println!(
            "rendered {} at {}×{}, {} spp, step {}, τ {}, shadows {:?}, in {:.2} s → {}",
            job.name,
            image.width,
            image.height,
            s.spp,
            s.step,
            s.extinction,
            s.shadows,
            seconds,
            args.outputs
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}
