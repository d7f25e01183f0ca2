//! Render jobs: a scene assembled from a preset (baked in memory, or the model itself) or
//! from a `.vdb` file (ours, with its shadow grids and the preset in its metadata, or any
//! VDB with a float grid), with command-line overrides applied, ready to render.

use std::path::Path;

use glam::Vec3;

use super::budget::{self, BudgetError, Estimate};
use super::build;
use crate::aabb::Aabb;
use crate::bake::BakeError;
use crate::field::{DensityField, GridField, ModelField};
use crate::geometry::Surfaces;
use crate::grid::Grid;
use crate::light::{Light, LightShape};
use crate::limits::DEFAULT_MAX_MEMORY;
use crate::pipeline::{self, BakeOptions};
use crate::preset::{
    self, CameraSpec, LightKind, LightSpec, LoadedPreset, Override, PresetError, RenderSpec, View,
};
use crate::progress::Progress;
use crate::render::{
    self, Camera, Image, Lobe, Occupancy, Phase, RenderSettings, Scene, ShadowMode,
};
use crate::schema::{self, DENSITY_GRID, SchemaError};
use crate::shadow::{ShadowSource, ShadowTable};
use crate::solid_space::GasObject;
use crate::vdb::{self, VdbError};

/// Why a render job could not be assembled.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The preset (or the preset stored in a file's metadata) is invalid.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// The `.vdb` file could not be read.
    #[error("{}", vdb_message(path, source))]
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
    /// The file is not one of ours in the way asked (no such grid, a bad Z-up grid).
    #[error("{path}: {source}")]
    Schema {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: SchemaError,
    },
    /// The job would need more memory or work than allowed.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// An override makes the scene invalid.
    #[error("{0}")]
    Invalid(String),
}

/// `PATH: why`, without a second path when the error already names the file.
fn vdb_message(path: &str, source: &VdbError) -> String {
    match source {
        VdbError::Io { .. } => source.to_string(),
        _ => format!("{path}: {source}"),
    }
}

/// How to assemble a job.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Values for preset keys (`camera.fov_deg`, `render.step`, …) merged into the preset,
    /// the preset stored in a `.vdb` file, or the scene made for a file without one, before
    /// validation.
    pub overrides: Vec<Override>,
    /// Evaluate the model at every sample instead of a grid (presets only).
    pub direct: bool,
    /// The float grid to render from a `.vdb` file.
    pub grid_name: String,
    /// Bake settings when the input is a preset.
    pub bake: BakeOptions,
    /// Shadow method.
    pub shadows: ShadowMode,
    /// Seed of the jitter.
    pub seed: u64,
    /// Leave the preset's surfaces out (density only).
    pub no_surfaces: bool,
    /// Limit of the job's estimated memory, in bytes.
    pub max_memory: u64,
    /// The frame of a preset's `[animation]` to render (`None`: the still).
    pub frame: Option<u32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            overrides: Vec::new(),
            direct: false,
            grid_name: DENSITY_GRID.into(),
            bake: BakeOptions::default(),
            shadows: ShadowMode::Table,
            seed: 0,
            no_surfaces: false,
            max_memory: DEFAULT_MAX_MEMORY,
            frame: None,
        }
    }
}

impl RenderOptions {
    /// The surfaces of `specs`, or none with `no_surfaces`.
    fn surfaces(&self, specs: &[preset::SurfaceSpec]) -> Surfaces {
        if self.no_surfaces {
            Surfaces::default()
        } else {
            build::surfaces(specs)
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
    /// What the user should know (tables that could not be read, a grid picked for them).
    pub warnings: Vec<String>,
    /// Frames per second of the preset's `[animation]` (for movies of its frames).
    pub fps: f32,
    /// Tables read from the file or its sidecar rather than built.
    pub tables_read: usize,
}

impl RenderJob {
    /// A job from `input`: a `.vdb` file (by extension or magic number) or a preset (an
    /// embedded name or a file), with `options.overrides` merged in either way.
    pub fn from_input(input: &str, options: &RenderOptions) -> Result<RenderJob, SceneError> {
        if is_vdb(Path::new(input)) {
            if options.direct {
                return Err(SceneError::Invalid(
                    "direct rendering needs a preset: a .vdb file holds no model".into(),
                ));
            }
            Self::from_vdb(Path::new(input), options)
        } else {
            let loaded = preset::load_with(input, &options.overrides)?;
            Self::from_preset(&loaded, options)
        }
    }

    /// A job from a loaded preset (its overrides already merged): baked in memory, or the
    /// model itself with `direct`.
    pub fn from_preset(
        loaded: &LoadedPreset,
        options: &RenderOptions,
    ) -> Result<RenderJob, SceneError> {
        let p = &loaded.preset;
        let want_tables = options.shadows == ShadowMode::Table;
        let mut estimate = Estimate::default();
        if !options.direct {
            budget::add_grid(&mut estimate, p);
        }
        if want_tables {
            budget::add_tables(&mut estimate, &p.render, p.lights.len(), 1);
        }
        budget::add_image(&mut estimate, &p.camera);
        estimate.check(options.max_memory)?;
        let voxel_size = p.voxel_size();
        budget::check_steps(
            &p.render,
            p.bounds().size().length(),
            voxel_size,
            options.shadows == ShadowMode::Traced,
        )?;
        let lights = build::lights(&p.lights);
        let surfaces = options.surfaces(&p.surfaces);
        let size = build::table_size(&p.render);
        let (density, tables) = if options.direct {
            let time = match options.frame {
                Some(f) => {
                    p.validate_frame(f).map_err(|(key, message)| {
                        SceneError::Bake(BakeError::Frame { key, message })
                    })?;
                    p.animation.time_of(f)
                }
                None => 0.0,
            };
            let gas = p.gas_object_at(p.pixel_size(voxel_size), time);
            let tables = if want_tables {
                let field = ModelField::new(&gas, voxel_size);
                ShadowTable::build_all_sized(
                    &field,
                    &lights,
                    size,
                    ShadowSource::Model,
                    &surfaces,
                    &(),
                )
            } else {
                Vec::new()
            };
            let density = Density::Model {
                gas: Box::new(gas),
                voxel_size,
            };
            (density, tables)
        } else {
            let bake = BakeOptions {
                shadows: None,
                frame: options.frame,
                ..options.bake.clone()
            };
            let baked = pipeline::bake_preset(loaded, &bake, &())?;
            let grid = baked.density.grid;
            let tables = if want_tables {
                let field = GridField::new(&grid);
                ShadowTable::build_all_sized(
                    &field,
                    &lights,
                    size,
                    ShadowSource::Grid,
                    &surfaces,
                    &(),
                )
            } else {
                Vec::new()
            };
            (Density::Grid(grid), tables)
        };
        Ok(RenderJob {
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
            warnings: Vec::new(),
            fps: p.animation.fps(),
            tables_read: 0,
        })
    }

    /// A job from a `.vdb` file: its float grid `options.grid_name` (or its only float grid
    /// when it has no `density`); camera, lights and settings from the preset stored in the
    /// grid's metadata, else framing the active bounds with one sun; shadow tables from the
    /// file's `shadow.<light>` grids, else built. `options.overrides` are merged into the
    /// stored preset or the framing scene.
    pub fn from_vdb(path: &Path, options: &RenderOptions) -> Result<RenderJob, SceneError> {
        let shown = path.display().to_string();
        let file = vdb::read_file(path).map_err(|source| SceneError::Vdb {
            path: shown.clone(),
            source,
        })?;
        let mut gas = schema::read_gas_file(&file, &options.grid_name).map_err(|source| {
            SceneError::Schema {
                path: shown.clone(),
                source,
            }
        })?;
        let mut warnings: Vec<String> = gas
            .table_errors
            .iter()
            .map(|e| format!("{shown}: {e}; the table is rebuilt"))
            .collect();
        if gas.tables.is_empty() && gas.table_errors.is_empty() {
            let (tables, errors) = schema::read_sidecar(path, gas.bake_id.as_deref());
            gas.tables = tables;
            warnings.extend(
                errors
                    .into_iter()
                    .map(|e| format!("{e}; the table is rebuilt")),
            );
        }
        let grid = gas.grid;
        let voxel_size = grid.transform.voxel_size().min_element() as f32;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut fps = crate::preset::DEFAULT_FPS;
        let (view, stale_tables) = match &gas.preset_toml {
            Some(text) => {
                let origin = format!("{shown} (gasvdb:parameters of grid {})", gas.grid_name);
                let p = preset::parse_with(&name, &origin, text, &options.overrides)?.preset;
                fps = p.animation.fps();
                // Stored tables hold the preset's surfaces' shadows: not valid without them,
                // nor once the command line changed the lights or the surfaces.
                let changed = options
                    .overrides
                    .iter()
                    .any(|o| o.key.starts_with("light") || o.key.starts_with("surface"));
                let stale = (options.no_surfaces && !p.surfaces.is_empty()) || changed;
                let view = View {
                    lights: p.lights,
                    camera: p.camera,
                    render: p.render,
                    surfaces: p.surfaces,
                };
                (view, stale)
            }
            None => (
                default_view(&grid, &gas.tables).with_overrides(
                    &format!("{shown} (the scene made for a file without a preset)"),
                    &options.overrides,
                )?,
                false,
            ),
        };
        let lights = build::lights(&view.lights);
        let surfaces = options.surfaces(&view.surfaces);
        // A file's table serves when it is for the same light and, if a resolution is
        // asked for, has it (tables sized by accuracy were sized when the file was baked).
        let resolution = view.render.shadow_resolution;
        let size = build::table_size(&view.render);
        let reusable = |l: &Light| {
            gas.tables
                .iter()
                .filter(|_| !stale_tables)
                .find(|t| t.light() == l && resolution.is_none_or(|n| t.dims().max_element() == n))
        };
        let want_tables = options.shadows == ShadowMode::Table;
        let mut estimate = Estimate::default();
        estimate.add(
            "input",
            &shown,
            grid.tree.memory_bytes() as u64,
            "the grid read from the file".into(),
        );
        if want_tables {
            let missing = lights.iter().filter(|l| reusable(l).is_none()).count();
            budget::add_tables(&mut estimate, &view.render, missing, 1);
        }
        budget::add_image(&mut estimate, &view.camera);
        estimate.check(options.max_memory)?;
        let field = GridField::new(&grid);
        budget::check_steps(
            &view.render,
            field.bounds().size().length(),
            voxel_size,
            options.shadows == ShadowMode::Traced,
        )?;
        let tables_read = if want_tables {
            lights.iter().filter(|l| reusable(l).is_some()).count()
        } else {
            0
        };
        let tables = if want_tables {
            lights
                .iter()
                .map(|l| {
                    reusable(l).cloned().unwrap_or_else(|| {
                        ShadowTable::build_sized(
                            &field,
                            l,
                            size,
                            ShadowSource::Grid,
                            &surfaces,
                            &(),
                        )
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        if gas.grid_name != options.grid_name {
            warnings.push(format!(
                "{shown} has no grid `{}`: rendering its only float grid, `{}`",
                options.grid_name, gas.grid_name
            ));
        }
        Ok(RenderJob {
            name,
            density: Density::Grid(grid),
            lights,
            tables,
            camera: view.camera,
            render: view.render,
            surfaces,
            shadows: options.shadows,
            seed: options.seed,
            voxel_size,
            warnings,
            fps,
            tables_read,
        })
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

/// The scene for a VDB without a gasvdb preset: a camera framing the active bounds from the
/// front, the lights of any shadow grids (else one sun from the upper front left), and τ
/// chosen so that the mean optical depth across the bounds is about 2.
fn default_view(grid: &Grid, tables: &[ShadowTable]) -> View {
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
        vec![LightSpec {
            name: "key".into(),
            kind: LightKind::Sun,
            direction: Some([0.5, -0.7, -0.5]),
            position: None,
            intensity: [1.0; 3],
        }]
    } else {
        tables.iter().map(|t| light_spec(t.light())).collect()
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
    View {
        lights,
        camera,
        render,
        surfaces: Vec::new(),
    }
}

/// The `[[light]]` entry of a light (read back from a shadow grid).
fn light_spec(l: &Light) -> LightSpec {
    let (kind, direction, position) = match l.shape {
        LightShape::Sun { direction } => (LightKind::Sun, Some(direction.to_array()), None),
        LightShape::Point { position } => (LightKind::Point, None, Some(position.to_array())),
    };
    LightSpec {
        name: l.name.clone(),
        kind,
        direction,
        position,
        intensity: l.intensity.to_array(),
    }
}

/// The surfaces of `input` — a preset, or a `.vdb` file's stored preset — with
/// `overrides` merged in, without baking anything (for exporting them as meshes).
pub fn surfaces_of(input: &str, overrides: &[Override]) -> Result<Surfaces, SceneError> {
    let path = Path::new(input);
    let preset = if is_vdb(path) {
        let file = vdb::read_file(path).map_err(|source| SceneError::Vdb {
            path: input.to_string(),
            source,
        })?;
        let gas =
            schema::read_gas_file(&file, DENSITY_GRID).map_err(|source| SceneError::Schema {
                path: input.to_string(),
                source,
            })?;
        let Some(text) = gas.preset_toml else {
            return Ok(Surfaces::default());
        };
        preset::parse_with("file", input, &text, overrides)?.preset
    } else {
        preset::load_with(input, overrides)?.preset
    };
    Ok(build::surfaces(&preset.surfaces))
}

/// True when `path` names a VDB file (by extension, or by its magic number).
pub fn is_vdb(path: &Path) -> bool {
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
