//! The built-in volume marcher: the chapter's renderer, a per-pixel volume ray marcher with
//! the low-albedo illumination model, Henyey-Greenstein phase sums and shadow-table
//! self-shadowing.
//!
//! ## The model
//!
//! - **Camera**: a pinhole ([`Camera`]); `spp` samples per pixel, stratified over the pixel.
//! - **March**: each ray is clipped to the cells that may hold density ([`Occupancy`]: missing
//!   leaves and inactive tiles cost nothing) and marched at step Δt (default one voxel), the
//!   sample point jittered inside each step (the chapter's Monte Carlo anti-aliasing), the
//!   last step of a run shorter and weighted by its length.
//! - **Extinction**: σt = τ·ρ, τ the extinction per world unit per unit density, ρ the grid's
//!   density interpolated trilinearly with voxel values at integer index coordinates
//!   (OpenVDB's BoxSampler), 0 outside the active data; transmittance T = e^{−τ Σρ Δt}.
//! - **Scattering** per step: `T · a · (1 − e^{−σt Δt}) · (Σ_i L_i · phase(θ_i) · T_i + ambient)`,
//!   which for small steps is `T · a·τ·ρ·Δt · (…)`, a the albedo, L_i a sun's irradiance
//!   or a point light's intensity / r², θ_i the angle between the light's direction of travel
//!   and the direction to the eye (cos θ = 1 looking into the light), T_i the transmittance
//!   toward the light. The chapter's formula is the case a·τ = 1 (and ambient is its term
//!   for higher-order scattering).
//! - **Phase**: a weighted sum of Henyey-Greenstein lobes, each normalised over the sphere
//!   (isotropic = 1/4π), g > 0 forward ([`phase`]).
//! - **Shadows**: T_i from the light's shadow table (trilinear, the default), by tracing a
//!   shadow ray through the density (`Traced`), or none (`Off`).
//! - **Termination**: below T = `min_transmittance` (the chapter's 0.01) a ray plays
//!   Russian roulette: it goes on with probability T / `min_transmittance` carrying
//!   `min_transmittance`, else stops with T = 0 (unbiased, unlike the chapter's plain stop).
//! - **Background**: its colour times T, times `e^{−k·d}` for an optional atmospheric
//!   attenuation k over the distance d to where the ray leaves the density's box.
//! - **Surfaces** ([`crate::geometry`]): the march along a ray stops at the first surface
//!   hit; the surface's shaded colour, attenuated by the gas's transmittance in front of it,
//!   is added to the gas's light, so gas hidden behind a surface is not seen. Surfaces are
//!   lit by the same lights, shadowed by other surfaces (a shadow ray) and by the gas (the
//!   density integrated toward the light). The gas is shadowed by surfaces through its
//!   shadow tables (a surface on the way to the light makes a table point opaque).
//! - **Bounces** ([`walk`]): with `bounces` > 0, light scattered more than once is added
//!   by random walks from each camera sample (delta tracking, next-event estimation
//!   through the tables, phase sampling, Russian roulette); 0 is the model above alone.
//! - **Output**: linear RGB (scattered light plus the attenuated surfaces or background),
//!   alpha = 1 − T (1 where a surface is hit), and, when there are surfaces, a depth: the
//!   distance to the nearest surface hit among the pixel's samples (∞ where none).
//!
//! Rows are rendered in parallel; every sample's random numbers come from its pixel and
//! index, so an image is the same for any number of threads.

mod camera;
mod equiangular;
mod glow;
mod image;
mod march;
mod phase;
mod rng;
mod walk;

use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::geometry::Surfaces;
pub use camera::Camera;
pub use glow::{Glow, GlowSampler};
pub use image::{ApngWriter, Image, ImageError, ShadowLookups, to_apng};
pub use march::{FirstVertex, MAX_HALVINGS, MAX_STEP_DEPTH, Marcher, RaySample, WALKS, halvings};
pub use phase::{Lobe, Phase};

use crate::aabb::Aabb;
use crate::field::DensityField;
use crate::light::Light;
use crate::progress::Progress;
use crate::shadow::ShadowTable;
use rng::Rng;

/// Seeds (xored into the image's) of a sample's streams for its first vertex and its walk
/// of bounces, beside the march's.
const FIRST_SEED: u64 = 0x5EED_F125_7000_0001;
const WALK_SEED: u64 = 0x5EED_0A1C_0000_0002;

/// How the transmittance toward the lights is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ShadowMode {
    /// Trilinear lookups in the shadow tables (the chapter's method).
    Table,
    /// A shadow ray marched through the density from every sample.
    Traced,
    /// No self-shadowing.
    Off,
}

/// Settings of one render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// τ: extinction per world unit per unit density.
    pub extinction: f32,
    /// Scattering albedo a.
    pub albedo: f32,
    /// Ambient RGB (higher-order scattering).
    pub ambient: Vec3,
    /// Background RGB.
    pub background: Vec3,
    /// Atmospheric attenuation of the background, per world unit.
    pub background_attenuation: f32,
    /// Samples per pixel.
    pub spp: u32,
    /// March step in world units.
    pub step: f32,
    /// Step of traced shadow rays in world units.
    pub shadow_step: f32,
    /// Stop below this transmittance.
    pub min_transmittance: f32,
    /// Shadow method.
    pub shadows: ShadowMode,
    /// Seed of the jitter.
    pub seed: u64,
    /// Volume bounces after the first scattering ([`walk`]): 0 is the chapter's single
    /// scattering.
    pub bounces: u32,
    /// Point lights' single scattering also sampled equiangularly along each camera ray,
    /// combined with the march's samples (`src/render/equiangular.rs`): a lamp inside dense gas
    /// converges; `false` is the march alone.
    pub equiangular: bool,
}

/// What is rendered: a density field, where it may be, lights with their tables, a camera.
pub struct Scene<'a, F: DensityField> {
    /// The density (and the cells that may hold it).
    pub field: &'a F,
    /// The lights.
    pub lights: Vec<Light>,
    /// One table per light, in the same order (may be empty when shadows are not tables).
    pub tables: Vec<ShadowTable>,
    /// The phase function.
    pub phase: Phase,
    /// The camera.
    pub camera: Camera,
    /// Solid surfaces composited with the gas.
    pub surfaces: Surfaces,
    /// The gas's emission and colour (`None`: neither).
    pub glow: Option<Glow>,
    /// Where density or emission may be, when the glow's grids reach beyond the density's
    /// cells (`None`: the field's own occupancy).
    pub occupancy: Option<crate::occupancy::Occupancy>,
}

/// Renders `scene` on the current rayon pool, reporting rows done to `progress`.
pub fn render<F: DensityField>(
    scene: &Scene<'_, F>,
    settings: &RenderSettings,
    progress: &dyn Progress,
) -> Image {
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let bounds: Aabb = scene.field.bounds();
    let marcher = Marcher {
        settings,
        phase: &scene.phase,
        lights: &scene.lights,
        tables: &scene.tables,
        occupancy: scene
            .occupancy
            .as_ref()
            .unwrap_or_else(|| scene.field.occupancy()),
        bounds,
        surfaces: &scene.surfaces,
        glow: scene.glow.as_ref().filter(|g| !g.is_empty()),
    };
    let spp = settings.spp.max(1);
    let kx = (spp as f32).sqrt().ceil() as u32;
    let ky = spp.div_ceil(kx);
    let mut image = Image::new(w, h);
    let mut depth = vec![f32::INFINITY; (w * h) as usize];
    progress.begin(h as u64);
    let rows = image
        .rgba
        .par_chunks_mut(w as usize)
        .zip(depth.par_chunks_mut(w as usize));
    let (asked, traced) = (AtomicU64::new(0), AtomicU64::new(0));
    rows.enumerate().for_each_init(
        || (scene.field.sampler(), marcher.glow.map(Glow::sampler)),
        |(sampler, glow), (y, (row, depth_row))| {
            let mut lookups = ShadowLookups::default();
            for (x, (out, z)) in row.iter_mut().zip(depth_row.iter_mut()).enumerate() {
                let mut rgb = Vec3::ZERO;
                let mut alpha = 0.0;
                for s in 0..spp {
                    let mut rng = Rng::for_sample(settings.seed, x as u32, y as u32, s);
                    let (sx, sy) = (s % kx, s / kx);
                    let px = x as f32 + (sx as f32 + rng.next_f32()) / kx as f32;
                    let py = y as f32 + (sy as f32 + rng.next_f32()) / ky as f32;
                    let d = cam.ray(px, py);
                    let hit = scene.surfaces.intersect(cam.position, d, f32::INFINITY);
                    let t_max = hit.map_or(f32::INFINITY, |h| h.t);
                    // The walk of bounces, from its own stream: the march's samples are
                    // those of a render without them.
                    let mut walk = (settings.bounces > 0).then(|| {
                        let rng = Rng::for_sample(settings.seed ^ WALK_SEED, x as u32, y as u32, s);
                        (
                            FirstVertex::new(Rng::for_sample(
                                settings.seed ^ FIRST_SEED,
                                x as u32,
                                y as u32,
                                s,
                            )),
                            rng,
                        )
                    });
                    let mut r = marcher.march(
                        sampler,
                        glow,
                        cam.position,
                        d,
                        t_max,
                        &mut rng,
                        &mut lookups,
                        walk.as_mut().map(|(first, _)| first),
                    );
                    if let Some((first, walk_rng)) = &mut walk {
                        r.radiance += marcher.bounced(
                            sampler,
                            glow,
                            cam.position,
                            d,
                            first,
                            settings.bounces,
                            walk_rng,
                            &mut lookups,
                        );
                    }
                    match hit {
                        Some(h) => {
                            let p = cam.position + d * h.t;
                            rgb += r.radiance + marcher.shade(sampler, &h, p, d) * r.transmittance;
                            alpha += 1.0;
                            *z = z.min(h.t);
                        }
                        None => {
                            let atmosphere = if settings.background_attenuation > 0.0 {
                                (-settings.background_attenuation
                                    * marcher.exit_distance(cam.position, d))
                                .exp()
                            } else {
                                1.0
                            };
                            rgb +=
                                r.radiance + settings.background * (r.transmittance * atmosphere);
                            alpha += 1.0 - r.transmittance;
                        }
                    }
                }
                let n = spp as f32;
                // The inputs are finite and bounded (files are cleaned when read): this is
                // the last guard that no NaN or infinite pixel is ever written. Light is
                // never negative either: Cycles' blackbody fit is, in green below 965 K and
                // blue below 1902 K, and a pixel of dim cold flame alone would be (Cycles
                // writes it so; gasvdb clamps the pixel, not the curve).
                let finite = |v: f32| if v.is_finite() { v.max(0.0) } else { 0.0 };
                *out = [rgb.x / n, rgb.y / n, rgb.z / n, alpha / n].map(finite);
            }
            asked.fetch_add(lookups.asked, Ordering::Relaxed);
            traced.fetch_add(lookups.traced, Ordering::Relaxed);
            progress.advance(1);
        },
    );
    if !scene.surfaces.is_empty() {
        image.depth = Some(depth);
    }
    image.shadow_lookups = ShadowLookups {
        asked: asked.into_inner(),
        traced: traced.into_inner(),
    };
    image
}
