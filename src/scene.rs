//! Render jobs: a scene assembled from a preset (baked in memory, or the model itself) or
//! from a `.vdb` file (ours, with its shadow grids and the preset in its metadata, or any
//! VDB with a float grid), with command-line overrides applied, ready to render.

use std::path::Path;

use glam::Vec3;

use crate::aabb::Aabb;
use crate::bake::BakeError;
use crate::field::{GridField, ModelField};
use crate::grid::Grid;
use crate::light::Light;
use crate::pipeline::{self, BakeOptions, META_PARAMETERS};
use crate::preset::{
    self, CameraSpec, LightKind, LightSpec, LoadedPreset, PresetError, RenderSpec,
};
use crate::progress::Progress;
use crate::render::Surfaces;
use crate::render::{
    self, Camera, Image, Lobe, Occupancy, Phase, RenderSettings, Scene, ShadowMode,
};
use crate::shadow::{GRID_PREFIX, ShadowSource, ShadowTable};
use crate::solid_space::GasObject;
use crate::vdb::{self, VdbError};

/// Why a render job could not be assembled.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The preset (or the preset stored in a file's metadata) is invalid.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// The `.vdb` file could not be read.
    #[error("{path}: {source}")]
    Vdb {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: VdbError,
    },
    /// The bake failed.
    #[error(transparent)]
    Bake(#[from] BakeError),
    /// The file has no float grid of that name.
    #[error("{path} has no float grid `{name}`; its float grids: {available}")]
    NoGrid {
        /// The file.
        path: String,
        /// The name asked for.
        name: String,
        /// The float grids there are.
        available: String,
    },
    /// An override makes the scene invalid.
    #[error("{0}")]
    Invalid(String),
}

/// Values given on the command line that replace the preset's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Image width.
    pub width: Option<u32>,
    /// Image height.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// March step (world units).
    pub step: Option<f32>,
    /// Traced shadow-ray step (world units).
    pub shadow_step: Option<f32>,
    /// τ.
    pub extinction: Option<f32>,
    /// Albedo.
    pub albedo: Option<f32>,
    /// Vertical field of view (degrees).
    pub fov_deg: Option<f32>,
    /// Camera position.
    pub camera_position: Option<Vec3>,
    /// Camera target.
    pub look_at: Option<Vec3>,
    /// Early-termination threshold.
    pub min_transmittance: Option<f32>,
    /// Background RGB.
    pub background: Option<Vec3>,
    /// Ambient RGB.
    pub ambient: Option<Vec3>,
    /// Atmospheric attenuation of the background.
    pub background_attenuation: Option<f32>,
    /// One isotropic-or-HG lobe replacing the phase function (g).
    pub phase_g: Option<f32>,
}

/// How to assemble a job.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Replacements for the preset's values.
    pub overrides: Overrides,
    /// Evaluate the model at every sample instead of a grid (presets only).
    pub direct: bool,
    /// The float grid to render from a `.vdb` file.
    pub grid_name: String,
    /// Bake settings when the input is a preset.
    pub bake: BakeOptions,
    /// Shadow-table points per axis (default: the preset's).
    pub shadow_resolution: Option<u32>,
    /// Shadow method.
    pub shadows: ShadowMode,
    /// Seed of the jitter.
    pub seed: u64,
    /// Leave the preset's surfaces out (density only).
    pub no_surfaces: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            overrides: Overrides::default(),
            direct: false,
            grid_name: pipeline::DENSITY_GRID.into(),
            bake: BakeOptions::default(),
            shadow_resolution: None,
            shadows: ShadowMode::Table,
            seed: 0,
            no_surfaces: false,
        }
    }
}

impl RenderOptions {
    /// The surfaces of `specs`, or none with `no_surfaces`.
    fn surfaces(&self, specs: &[preset::SurfaceSpec]) -> Surfaces {
        if self.no_surfaces {
            Surfaces::default()
        } else {
            Surfaces::from_specs(specs)
        }
    }
}

/// The density a job renders.
pub enum Density {
    /// A grid (baked, or read from a file).
    Grid(Grid),
    /// The procedural model, sampled directly; `voxel_size` sets the default step and the
    /// resolution of its empty-space cells.
    Model {
        /// The gas.
        gas: Box<GasObject>,
        /// The bake voxel size it stands for.
        voxel_size: f32,
    },
}

/// A scene ready to render.
pub struct RenderJob {
    /// What is rendered, for reports.
    pub name: String,
    /// The density.
    pub density: Density,
    /// The lights.
    pub lights: Vec<Light>,
    /// One table per light when the shadow mode is `Table`.
    pub tables: Vec<ShadowTable>,
    /// The camera.
    pub camera: CameraSpec,
    /// Render settings.
    pub render: RenderSpec,
    /// Solid surfaces.
    pub surfaces: Surfaces,
    /// Shadow method.
    pub shadows: ShadowMode,
    /// Seed.
    pub seed: u64,
    /// The default march step: one voxel.
    pub voxel_size: f32,
}

impl RenderJob {
    /// A job from a preset: baked in memory (or the model itself with `direct`).
    pub fn from_preset(
        loaded: &LoadedPreset,
        options: &RenderOptions,
    ) -> Result<RenderJob, SceneError> {
        let p = &loaded.preset;
        let lights: Vec<Light> = p.lights.iter().map(Light::from_spec).collect();
        let surfaces = options.surfaces(&p.surfaces);
        let resolution = options
            .shadow_resolution
            .unwrap_or(p.render.shadow_resolution);
        let want_tables = options.shadows == ShadowMode::Table;
        let (density, tables, voxel_size) = if options.direct {
            let voxel_size = options.bake.voxel_size_for(loaded);
            let pixel = options
                .bake
                .pixel_size
                .unwrap_or_else(|| p.pixel_size(voxel_size));
            let gas = p.gas_object(pixel);
            let tables = if want_tables {
                let field = ModelField::new(&gas, voxel_size);
                ShadowTable::build_all(&field, &lights, resolution, ShadowSource::Model, &surfaces)
            } else {
                Vec::new()
            };
            (
                Density::Model {
                    gas: Box::new(gas),
                    voxel_size,
                },
                tables,
                voxel_size,
            )
        } else {
            let bake = BakeOptions {
                shadows: None,
                ..options.bake.clone()
            };
            let baked = pipeline::bake_preset(loaded, &bake, &())?;
            let grid = baked.density.grid;
            let tables = if want_tables {
                let field = GridField::new(&grid);
                ShadowTable::build_all(&field, &lights, resolution, ShadowSource::Grid, &surfaces)
            } else {
                Vec::new()
            };
            (Density::Grid(grid), tables, baked.voxel_size)
        };
        let mut job = RenderJob {
            name: loaded.name.clone(),
            density,
            lights,
            tables,
            camera: p.camera.clone(),
            render: p.render.clone(),
            surfaces,
            shadows: options.shadows,
            seed: options.seed,
            voxel_size,
        };
        job.apply(&options.overrides)?;
        Ok(job)
    }

    /// A job from a `.vdb` file: its float grid `options.grid_name`; camera, lights and
    /// settings from the preset stored in the grid's metadata, else framing the active
    /// bounds with one sun; shadow tables from the file's `shadow.<light>` grids, else built.
    pub fn from_vdb(path: &Path, options: &RenderOptions) -> Result<RenderJob, SceneError> {
        let shown = path.display().to_string();
        let file = vdb::read_file(path).map_err(|source| SceneError::Vdb {
            path: shown.clone(),
            source,
        })?;
        let Some(g) = file.grid(&options.grid_name) else {
            let available: Vec<&str> = file
                .grids
                .iter()
                .filter_map(|g| g.grid.as_ref())
                .map(|g| g.name.as_str())
                .collect();
            return Err(SceneError::NoGrid {
                path: shown,
                name: options.grid_name.clone(),
                available: if available.is_empty() {
                    "none".into()
                } else {
                    available.join(", ")
                },
            });
        };
        let grid = match g.metadata.get(pipeline::META_UP).and_then(|v| v.as_str()) {
            Some("z") => g.grid.to_y_up().ok_or_else(|| {
                SceneError::Invalid(format!(
                    "{shown}: a Z-up grid needs a uniform scale to be turned back to Y-up"
                ))
            })?,
            _ => g.grid.clone(),
        };
        let voxel_size = grid.transform.voxel_size().min_element() as f32;
        let stored = g.metadata.get(META_PARAMETERS).and_then(|v| v.as_str());
        let stored_tables: Vec<ShadowTable> = file
            .grids
            .iter()
            .filter_map(|fg| fg.grid.as_ref())
            .filter(|vg| vg.name.starts_with(GRID_PREFIX))
            .filter_map(|vg| ShadowTable::from_vdb_grid(vg).ok())
            .collect();
        let mut stale_tables = false;
        let (camera, lights, render, surfaces) = match stored {
            Some(text) => {
                let name = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let loaded = preset::parse(
                    &name,
                    &format!("{shown} (gasvdb:parameters of grid {})", g.name),
                    text,
                )?;
                let p = loaded.preset;
                // Stored tables hold the preset's surfaces' shadows: not valid without them.
                stale_tables = options.no_surfaces && !p.surfaces.is_empty();
                (
                    p.camera,
                    p.lights.iter().map(Light::from_spec).collect(),
                    p.render,
                    options.surfaces(&p.surfaces),
                )
            }
            None => {
                let (c, l, r) = default_scene(&grid, &stored_tables);
                (c, l, r, Surfaces::default())
            }
        };
        let resolution = options
            .shadow_resolution
            .unwrap_or(render.shadow_resolution);
        let tables = if options.shadows == ShadowMode::Table {
            let field = GridField::new(&grid);
            lights
                .iter()
                .map(|l| {
                    stored_tables
                        .iter()
                        .filter(|_| !stale_tables)
                        .find(|t| {
                            t.light() == l
                                && (options.shadow_resolution.is_none() || t.dims().x == resolution)
                        })
                        .cloned()
                        .unwrap_or_else(|| {
                            ShadowTable::build_occluded(
                                &field,
                                l,
                                resolution,
                                ShadowSource::Grid,
                                &surfaces,
                            )
                        })
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut job = RenderJob {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            density: Density::Grid(grid),
            lights,
            tables,
            camera,
            render,
            surfaces,
            shadows: options.shadows,
            seed: options.seed,
            voxel_size,
        };
        job.apply(&options.overrides)?;
        Ok(job)
    }

    /// Applies the overrides and checks the result.
    fn apply(&mut self, o: &Overrides) -> Result<(), SceneError> {
        let c = &mut self.camera;
        c.width = o.width.unwrap_or(c.width);
        c.height = o.height.unwrap_or(c.height);
        c.fov_deg = o.fov_deg.unwrap_or(c.fov_deg);
        if let Some(p) = o.camera_position {
            c.position = p.to_array();
        }
        if let Some(p) = o.look_at {
            c.look_at = p.to_array();
        }
        let r = &mut self.render;
        r.spp = o.spp.unwrap_or(r.spp);
        r.step = o.step.or(r.step);
        r.shadow_step = o.shadow_step.or(r.shadow_step);
        r.extinction = o.extinction.unwrap_or(r.extinction);
        r.albedo = o.albedo.unwrap_or(r.albedo);
        r.min_transmittance = o.min_transmittance.unwrap_or(r.min_transmittance);
        if let Some(b) = o.background {
            r.background = b.to_array();
        }
        if let Some(a) = o.ambient {
            r.ambient = a.to_array();
        }
        if let Some(g) = o.phase_g {
            r.phase = vec![preset::PhaseLobe { weight: 1.0, g }];
        }
        let forward = Vec3::from(c.look_at) - Vec3::from(c.position);
        if forward.length() == 0.0 || forward.cross(Vec3::from(c.up)).length() == 0.0 {
            return Err(SceneError::Invalid(
                "the camera's look-at point must differ from its position and not lie straight up"
                    .into(),
            ));
        }
        if !(0.0..=1.0).contains(&r.albedo) {
            return Err(SceneError::Invalid(format!(
                "albedo must lie in 0..1, found {}",
                r.albedo
            )));
        }
        if !(0.0..1.0).contains(&r.min_transmittance) {
            return Err(SceneError::Invalid(
                "min-transmittance must lie in 0..1".into(),
            ));
        }
        r.background_attenuation = o.background_attenuation.unwrap_or(r.background_attenuation);
        Ok(())
    }

    /// The render settings this job uses.
    pub fn settings(&self) -> RenderSettings {
        let r = &self.render;
        RenderSettings {
            extinction: r.extinction,
            albedo: r.albedo,
            ambient: Vec3::from(r.ambient),
            background: Vec3::from(r.background),
            background_attenuation: r.background_attenuation,
            spp: r.spp,
            step: r.step.unwrap_or(self.voxel_size),
            shadow_step: r.shadow_step.or(r.step).unwrap_or(self.voxel_size),
            min_transmittance: r.min_transmittance,
            shadows: self.shadows,
            seed: self.seed,
        }
    }

    /// The camera.
    pub fn camera(&self) -> Camera {
        let c = &self.camera;
        Camera::new(
            Vec3::from(c.position),
            Vec3::from(c.look_at),
            Vec3::from(c.up),
            c.fov_deg,
            c.width,
            c.height,
        )
    }

    /// The phase function.
    pub fn phase(&self) -> Phase {
        Phase::new(
            self.render
                .phase
                .iter()
                .map(|l| Lobe {
                    weight: l.weight,
                    g: l.g,
                })
                .collect(),
        )
    }

    /// Renders on the current rayon pool.
    pub fn render(&self, progress: &dyn Progress) -> Image {
        match &self.density {
            Density::Grid(grid) => {
                self.render_field(&GridField::new(grid), Occupancy::from_grid(grid), progress)
            }
            Density::Model { gas, voxel_size } => self.render_field(
                &ModelField::new(gas, *voxel_size),
                Occupancy::from_model(gas, *voxel_size),
                progress,
            ),
        }
    }

    fn render_field<F: crate::field::DensityField>(
        &self,
        field: &F,
        occupancy: Occupancy,
        progress: &dyn Progress,
    ) -> Image {
        let scene = Scene {
            field,
            occupancy,
            lights: self.lights.clone(),
            tables: self.tables.clone(),
            phase: self.phase(),
            camera: self.camera(),
            surfaces: self.surfaces.clone(),
        };
        render::render(&scene, &self.settings(), progress)
    }
}

/// Camera, lights and settings for a VDB without a gasvdb preset: a camera framing the
/// active bounds from the front, the lights of any shadow grids (else one sun from the upper
/// front left), and τ chosen so that the mean optical depth across the bounds is about 2.
fn default_scene(grid: &Grid, tables: &[ShadowTable]) -> (CameraSpec, Vec<Light>, RenderSpec) {
    let stats = grid.stats();
    let bounds = stats
        .world_bbox
        .map(|(a, b)| Aabb::new(a.as_vec3(), b.as_vec3()))
        .unwrap_or(Aabb::centered(Vec3::ZERO, Vec3::ONE));
    let center = bounds.center();
    let radius = (bounds.size().length() * 0.5).max(1e-6);
    let fov = 40.0f32;
    let distance = radius / (fov.to_radians() * 0.5).sin() * 1.05;
    let camera = CameraSpec {
        position: (center + Vec3::new(0.0, 0.15, 1.0).normalize() * distance).to_array(),
        look_at: center.to_array(),
        up: [0.0, 1.0, 0.0],
        fov_deg: fov,
        width: 640,
        height: 480,
    };
    let lights = if tables.is_empty() {
        vec![Light::from_spec(&LightSpec {
            name: "key".into(),
            kind: LightKind::Sun,
            direction: Some([0.5, -0.7, -0.5]),
            position: None,
            intensity: [1.0; 3],
        })]
    } else {
        tables.iter().map(|t| t.light().clone()).collect()
    };
    let (sum, count) = {
        let (mut s, mut n) = (0.0f64, 0u64);
        grid.tree.visit_leaves(&mut |l| {
            l.for_each_active(|_, v| {
                s += v as f64;
                n += 1;
            })
        });
        (s, n)
    };
    let mean = if count > 0 {
        (sum / count as f64) as f32
    } else {
        1.0
    };
    let extent = bounds.size().element_sum() / 3.0;
    let render = RenderSpec {
        extinction: if mean > 0.0 && extent > 0.0 {
            2.0 / (mean * extent)
        } else {
            1.0
        },
        ambient: [0.05; 3],
        ..RenderSpec::default()
    };
    (camera, lights, render)
}
