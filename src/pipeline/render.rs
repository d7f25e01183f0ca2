//! Render jobs: a scene assembled from a preset (baked in memory, or the model itself) or
//! from a `.vdb` file (ours, with its shadow grids or sidecar and the preset in its
//! metadata, or any VDB with a float grid), with command-line values applied, ready to
//! render; and the images it writes.

use std::path::{Path, PathBuf};

use glam::{DMat3, Vec3};
use serde::Serialize;

use super::{BakeOptions, DensityValues, JobError, bake_preset};
use crate::aabb::Aabb;
use crate::atomic_file::{self, WriteOptions};
use crate::field::{GridField, ModelField};
use crate::geometry::Surfaces;
use crate::grid::{DenseVoxels, Grid, Transform};
use crate::light::{Light, LightShape};
use crate::limits::{DEFAULT_MAX_MEMORY, MAX_EXTINCTION};
use crate::occupancy::Occupancy;
use crate::preset::{
    self, CameraSpec, LightKind, LightSpec, LoadedPreset, Override, RenderSpec, View,
};
use crate::progress::Progress;
use crate::render::{self, Camera, Glow, Image, Lobe, Phase, RenderSettings, Scene, ShadowMode};
use crate::scene::{Estimate, budget, build};
use crate::schema::{self, DENSITY_GRID};
use crate::shadow::{ShadowSource, ShadowTable, TableBuild};
use crate::solid_space::GasObject;
use crate::vdb::{self, VdbError};

/// How to assemble a render job: only what a render needs.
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
    /// Render a file's grid as a fog volume whatever its class (a level set, a grid with
    /// negative values: `--grid-class fog`), its negative values read as 0; without it
    /// such a grid is refused.
    pub force_fog: bool,
    /// Leave the emission of a glowing gas (`temperature`, `[emission]`) out: scattering
    /// only. The colour stays.
    pub no_emission: bool,
    /// Sample point lights by the march alone, not equiangularly too (the renders before
    /// issue 44's equiangular sampling).
    pub no_equiangular: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            overrides: Vec::new(),
            direct: false,
            grid_name: DENSITY_GRID.into(),
            shadows: ShadowMode::Table,
            seed: 0,
            no_surfaces: false,
            max_memory: DEFAULT_MAX_MEMORY,
            frame: None,
            force_fog: false,
            no_emission: false,
            no_equiangular: false,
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

    /// Table points a job may read or build per table: its memory limit at 4 bytes a point.
    fn max_table_points(&self) -> u64 {
        self.max_memory / 4
    }
}

/// The density a job renders, with the cells that may hold it (made once, used by the
/// tables and the marcher alike).
pub enum Density {
    /// A grid (baked, or read from a file).
    Grid {
        /// The values.
        grid: Grid,
        /// Where they may be non-zero.
        occupancy: Occupancy,
        /// A dense copy of the voxels the render samples (the same values, bit for bit, at
        /// a few array reads a sample), where the memory limit leaves room for it.
        dense: Option<Box<DenseVoxels>>,
    },
    /// The procedural model, sampled directly; `voxel_size` sets the default step and the
    /// resolution of its empty-space cells.
    Model {
        /// The gas.
        gas: Box<GasObject>,
        /// The bake voxel size it stands for.
        voxel_size: f32,
        /// Where the model may be non-zero.
        occupancy: Occupancy,
    },
}

impl Density {
    /// The density of `grid`, with a dense copy of its voxels when that takes at most
    /// `spare` bytes (what the job's memory limit leaves beside its estimate).
    fn grid(grid: Grid, spare: u64) -> Density {
        let occupancy = Occupancy::from_grid(&grid);
        // Four bytes a voxel: the copy is refused past the spare bytes.
        let dense = DenseVoxels::of_tree(&grid.tree, spare / 4).map(Box::new);
        Density::Grid {
            grid,
            occupancy,
            dense,
        }
    }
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
    /// Point lights sampled equiangularly too (`RenderSettings::equiangular`).
    pub equiangular: bool,
    /// The default march step: one voxel.
    pub voxel_size: f32,
    /// What the user should know (tables that could not be read, a grid picked for them).
    pub warnings: Vec<String>,
    /// Frames per second of the preset's `[animation]` (for movies of its frames).
    pub fps: f32,
    /// Tables read from the file or its sidecar rather than built.
    pub tables_read: usize,
    /// The files the job reads (the preset or the `.vdb` and its sidecar, the meshes),
    /// each named: no output of the job may be one of them ([`super::check_outputs`]).
    pub inputs: Vec<(PathBuf, String)>,
    /// The gas's emission and colour, when it has either.
    pub glow: Option<Glow>,
    /// Where density or emission may be, when the glow reaches beyond the density.
    pub glow_occupancy: Option<Occupancy>,
}

/// What a render did: the summary `gasvdb render --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct RenderSummary {
    /// What was rendered.
    pub name: String,
    /// The frame, for a frame of a sequence.
    pub frame: Option<u32>,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// March step.
    pub step: f32,
    /// τ.
    pub extinction: f32,
    /// `table`, `table (model)`, `traced` or `off`.
    pub shadows: String,
    /// Tables used.
    pub shadow_tables: usize,
    /// Of them, read from the file or its sidecar.
    pub shadow_tables_read: usize,
    /// Points of the march that asked a table for their light.
    pub shadow_lookups: u64,
    /// Of them, traced instead: where the table held no value or did not trust its
    /// interpolation.
    pub shadow_lookups_traced: u64,
    /// Seconds.
    pub seconds: f64,
    /// The images written.
    pub outputs: Vec<String>,
    /// The job's warnings.
    pub warnings: Vec<String>,
}

impl RenderJob {
    /// A job from `input`: a `.vdb` file (by extension or magic number) or a preset (an
    /// embedded name or a file), with `options.overrides` merged in either way.
    pub fn from_input(input: &str, options: &RenderOptions) -> Result<RenderJob, JobError> {
        if is_vdb(Path::new(input)) {
            if options.direct {
                return Err(JobError::Invalid(
                    "direct rendering needs a preset: a .vdb file holds no model".into(),
                ));
            }
            Self::from_vdb(Path::new(input), options)
        } else {
            let loaded = preset::load_with(input, &options.overrides)?;
            Self::from_preset(&loaded, options)
        }
    }

    /// A job from a loaded preset (its overrides already merged): baked in memory (the
    /// model's ρ, no tables: the job builds its own), or the model itself with `direct`.
    pub fn from_preset(
        loaded: &LoadedPreset,
        options: &RenderOptions,
    ) -> Result<RenderJob, JobError> {
        let p = &loaded.preset;
        let sampling = p
            .sampling(options.frame)
            .map_err(|(key, message)| JobError::Frame { key, message })?;
        let want_tables = options.shadows == ShadowMode::Table;
        let gas = build::gas_object(p, &sampling)?;
        let mut estimate = Estimate::default();
        if !options.direct {
            budget::add_grid(&mut estimate, p, &gas, sampling.voxel_size);
        }
        if want_tables {
            budget::add_tables(&mut estimate, &p.render, p.lights.len(), 1);
        }
        budget::add_image(&mut estimate, &p.camera);
        estimate
            .check(options.max_memory)
            .map_err(|e| e.in_origin(&loaded.origin))?;
        let voxel_size = sampling.voxel_size;
        budget::check_steps(
            &p.render,
            p.bounds().size().length(),
            voxel_size,
            if p.grid.voxel_size.is_some() {
                "grid.voxel_size"
            } else {
                "grid.resolution"
            },
            options.shadows == ShadowMode::Traced,
        )?;
        let lights = build::lights(&p.lights);
        let surfaces = options.surfaces(&p.surfaces);
        // A frame's tables the size of a bake's of it (one size for every frame).
        let size = if want_tables {
            let bake = super::BakeOptions {
                frame: options.frame,
                max_memory: options.max_memory,
                ..Default::default()
            };
            super::table_size::of_bake(loaded, &bake)?
        } else {
            build::table_size(&p.render)
        };
        let (eye, weight) = view_weight(&p.camera, &p.render);
        let how = TableBuild {
            size,
            source: ShadowSource::Grid,
            occluders: &surfaces,
            progress: &(),
            view: Some(crate::shadow::View {
                eye,
                weight: &weight,
            }),
        };
        let mut glow = None;
        let mut warnings = Vec::new();
        let (density, tables) = if options.direct {
            if p.render.bounces > 0 {
                // A walk's free flights need a bound of the density a cell (the grid's).
                return Err(JobError::Invalid(
                    "render.bounces needs a baked grid: a model rendered directly has no density bound for the walks' free flights (render without --direct)".into(),
                ));
            }
            if p.emission.is_some() || p.color.is_some() {
                warnings.push(
                    "direct rendering leaves out the [emission] and [color]: they are rendered from their baked grids (render without --direct)"
                        .to_string(),
                );
            }
            let occupancy = Occupancy::from_model(&gas, voxel_size);
            let tables = if want_tables {
                let field = ModelField::with_occupancy(&gas, voxel_size, &occupancy);
                let how = TableBuild {
                    source: ShadowSource::Model,
                    ..how
                };
                ShadowTable::build_each(&field, &lights, &how)
            } else {
                Vec::new()
            };
            let density = Density::Model {
                gas: Box::new(gas),
                voxel_size,
                occupancy,
            };
            (density, tables)
        } else {
            let bake = BakeOptions {
                shadows: None,
                frame: options.frame,
                values: DensityValues::Raw,
                max_memory: options.max_memory,
                ..BakeOptions::default()
            };
            let baked = bake_preset(loaded, &bake, &())?;
            glow = baked_glow(&baked, p, options.no_emission);
            let spare = options.max_memory.saturating_sub(estimate.total());
            let density = Density::grid(baked.density.grid, spare);
            let tables = match (&density, want_tables) {
                (
                    Density::Grid {
                        grid, occupancy, ..
                    },
                    true,
                ) => ShadowTable::build_each(
                    &GridField::with_occupancy(grid, occupancy),
                    &lights,
                    &how,
                ),
                _ => Vec::new(),
            };
            (density, tables)
        };
        let mut tables = tables;
        for t in &mut tables {
            t.trust_for(p.render.extinction);
        }
        let glow_occupancy = glow_occupancy(&density, glow.as_ref());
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
            equiangular: !options.no_equiangular,
            voxel_size,
            warnings,
            fps: p.animation.fps(),
            tables_read: 0,
            inputs: loaded.input_files(),
            glow,
            glow_occupancy,
        })
    }

    /// A job from a `.vdb` file: its float grid `options.grid_name` (or its only float grid
    /// when it has no `density`); camera, lights and settings from the preset stored in the
    /// grid's metadata, else framing the active bounds with one sun; shadow tables from the
    /// file's `shadow.<light>` grids or its sidecar, each checked before it is used, else
    /// built. `options.overrides` are merged into the stored preset or the framing scene.
    ///
    /// A file without a preset whose grid cannot be framed in its world coordinates (too
    /// far from the origin, too large or too small for the limits) is rendered in its own
    /// frame, centred at the origin and scaled to a span of 2, with a warning saying so.
    pub fn from_vdb(path: &Path, options: &RenderOptions) -> Result<RenderJob, JobError> {
        let shown = path.display().to_string();
        let (file, unverified) = if super::nanovdb::is_nvdb(path) {
            super::nanovdb::read_nanovdb_file(path)?
        } else {
            let file = vdb::read_file(path).map_err(|source| JobError::Read {
                path: path.to_path_buf(),
                source,
            })?;
            (file, Vec::new())
        };
        let max_points = options.max_table_points();
        let mut gas =
            schema::read_gas_file(&file, &options.grid_name, max_points).map_err(|source| {
                JobError::Schema {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
        let mut warnings: Vec<String> = unverified;
        warnings.extend(gas.warnings.iter().map(|w| format!("{shown}: {w}")));
        // A level set's values are distances (negative inside), not densities.
        let negative = gas
            .grid
            .tree
            .active_min_max()
            .0
            .is_some_and(|(lo, _)| lo < 0.0);
        let level_set = gas.class.as_deref() == Some(vdb::CLASS_LEVEL_SET);
        if level_set || negative {
            let class = gas.class.as_deref().unwrap_or("none");
            let why = if level_set {
                "is a level set (signed distances, negative inside), not a density".to_string()
            } else {
                "holds negative values, which no density has".to_string()
            };
            if !options.force_fog {
                return Err(JobError::Invalid(format!(
                    "{shown}: grid `{}` (class {class}) {why}: render a fog volume, or force it with --grid-class fog (negative values then read as 0)",
                    gas.grid_name
                )));
            }
            gas.grid.tree.map_values_in_place(|v| v.max(0.0));
            warnings.push(format!(
                "{shown}: grid `{}` (class {class}) {why}: rendered as a fog volume (--grid-class fog), negative values as 0",
                gas.grid_name
            ));
        }
        warnings.extend(
            gas.table_errors
                .iter()
                .map(|e| format!("{shown}: {e}; the table is rebuilt")),
        );
        if gas.tables.is_empty() && gas.table_errors.is_empty() {
            let (tables, errors) = schema::read_sidecar(path, gas.bake_id.as_deref(), max_points);
            gas.tables = tables;
            warnings.extend(
                errors
                    .into_iter()
                    .map(|e| format!("{e}; the table is rebuilt")),
            );
        }
        let mut grid = gas.grid;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut fps = crate::preset::DEFAULT_FPS;
        let mut preset_intensity = None;
        let (view, stale_tables) = match &gas.preset_toml {
            Some(text) => {
                let origin = format!("{shown} (gasvdb:parameters of grid {})", gas.grid_name);
                let p = preset::parse_stored(&name, &origin, text, &options.overrides)?.preset;
                fps = p.animation.fps();
                preset_intensity = p.emission.as_ref().map(|e| e.intensity);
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
            None => {
                let origin = format!("{shown} (the scene made for a file without a preset)");
                if let Some(before) = active_world_box(&grid)
                    && !framable(&before)
                {
                    own_frame(&mut grid);
                    warnings.push(format!(
                        "{shown}: its grid spans {} in world units, which no camera within the limits frames: rendered in its own frame, centred at the origin and 2 across (give --camera and the like in that frame)",
                        show_box(&before)
                    ));
                    gas.tables.clear();
                }
                let view = default_view(&grid, &gas.tables, &mut warnings)
                    .with_overrides(&origin, &options.overrides)?;
                (view, false)
            }
        };
        let voxel_size = grid.transform.voxel_size().min_element() as f32;
        let lights = build::lights(&view.lights);
        let surfaces = options.surfaces(&view.surfaces);
        let mut inputs = vec![
            (path.to_path_buf(), "the input".to_string()),
            (
                schema::sidecar_path(path),
                "the input's sidecar".to_string(),
            ),
        ];
        inputs.extend(preset::surface_mesh_files(&view.surfaces));
        // A file's table serves when it is for the same light and, if a resolution is
        // asked for, has it (tables sized by accuracy were sized when the file was baked).
        let resolution = view.render.shadow_resolution;
        let reusable = |l: &Light| {
            gas.tables
                .iter()
                .filter(|_| !stale_tables)
                .find(|t| t.light() == l && resolution.is_none_or(|n| t.resolution() == n))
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
        estimate
            .check(options.max_memory)
            .map_err(|e| e.in_origin(&shown))?;
        let density = Density::grid(grid, options.max_memory.saturating_sub(estimate.total()));
        let Density::Grid {
            grid, occupancy, ..
        } = &density
        else {
            return Err(JobError::Invalid("a file's density is a grid".into()));
        };
        let field = GridField::with_occupancy(grid, occupancy);
        budget::check_steps(
            &view.render,
            crate::field::DensityField::bounds(&field).size().length(),
            voxel_size,
            "the voxel size of the file's grid",
            options.shadows == ShadowMode::Traced,
        )?;
        let (eye, weight) = view_weight(&view.camera, &view.render);
        let how = TableBuild {
            size: build::table_size(&view.render),
            source: ShadowSource::Grid,
            occluders: &surfaces,
            progress: &(),
            view: Some(crate::shadow::View {
                eye,
                weight: &weight,
            }),
        };
        let (tables, tables_read) = if want_tables {
            let read = lights.iter().filter(|l| reusable(l).is_some()).count();
            let tables = lights
                .iter()
                .map(|l| {
                    let mut t = reusable(l)
                        .cloned()
                        .unwrap_or_else(|| ShadowTable::build(&field, l, &how));
                    t.trust_for(view.render.extinction);
                    t
                })
                .collect();
            (tables, read)
        } else {
            (Vec::new(), 0)
        };
        let glow = file_glow(
            std::mem::take(&mut gas.glow),
            preset_intensity,
            options.no_emission,
            &shown,
            &mut warnings,
        );
        let glow_occupancy = glow_occupancy(&density, glow.as_ref());
        if gas.grid_name != options.grid_name {
            warnings.push(format!(
                "{shown} has no grid `{}`: rendering its only float grid, `{}`",
                options.grid_name, gas.grid_name
            ));
        }
        Ok(RenderJob {
            name,
            density,
            lights,
            tables,
            camera: view.camera,
            render: view.render,
            surfaces,
            shadows: options.shadows,
            seed: options.seed,
            equiangular: !options.no_equiangular,
            voxel_size,
            warnings,
            fps,
            tables_read,
            inputs,
            glow,
            glow_occupancy,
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
            bounces: r.bounces,
            equiangular: self.equiangular,
        }
    }

    /// The camera.
    pub fn camera(&self) -> Camera {
        camera_of(&self.camera)
    }

    /// The phase function.
    pub fn phase(&self) -> Phase {
        phase_of(&self.render)
    }

    /// Renders on the current rayon pool.
    pub fn render(&self, progress: &dyn Progress) -> Image {
        match &self.density {
            Density::Grid {
                grid,
                occupancy,
                dense,
            } => self.render_field(
                &GridField::with_occupancy(grid, occupancy).with_dense(dense.as_deref()),
                progress,
            ),
            Density::Model {
                gas,
                voxel_size,
                occupancy,
            } => self.render_field(
                &ModelField::with_occupancy(gas, *voxel_size, occupancy),
                progress,
            ),
        }
    }

    fn render_field<F: crate::field::DensityField>(
        &self,
        field: &F,
        progress: &dyn Progress,
    ) -> Image {
        let scene = Scene {
            field,
            lights: self.lights.clone(),
            tables: self.tables.clone(),
            phase: self.phase(),
            camera: self.camera(),
            surfaces: self.surfaces.clone(),
            glow: self.glow.clone(),
            occupancy: self.glow_occupancy.clone(),
        };
        render::render(&scene, &self.settings(), progress)
    }

    /// The summary of this job's render `image`, made in `seconds`, written to `outputs`.
    pub fn summary(&self, image: &Image, seconds: f64, outputs: &[PathBuf]) -> RenderSummary {
        let s = self.settings();
        let shadows = match (s.shadows, &self.density) {
            (ShadowMode::Table, Density::Model { .. }) => "table (model)",
            (ShadowMode::Table, _) => "table",
            (ShadowMode::Traced, _) => "traced",
            (ShadowMode::Off, _) => "off",
        };
        RenderSummary {
            name: self.name.clone(),
            frame: None,
            width: image.width,
            height: image.height,
            spp: s.spp,
            step: s.step,
            extinction: s.extinction,
            shadows: shadows.into(),
            shadow_tables: self.tables.len(),
            shadow_tables_read: self.tables_read,
            shadow_lookups: image.shadow_lookups.asked,
            shadow_lookups_traced: image.shadow_lookups.traced,
            seconds,
            outputs: outputs.iter().map(|p| p.display().to_string()).collect(),
            warnings: self.warnings.clone(),
        }
    }
}

/// The world box of a grid's active values, if it has any.
/// The glow of a bake made for a render: its temperature in kelvin (none with
/// `no_emission`) at the `[emission]`'s intensity, its colour split into channels.
fn baked_glow(baked: &super::Baked, p: &preset::Preset, no_emission: bool) -> Option<Glow> {
    let temperature = baked
        .glow
        .iter()
        .find(|g| g.name == schema::TEMPERATURE_GRID)
        .filter(|_| !no_emission)
        .map(|g| {
            let mut grid = g.grid.clone();
            grid.tree
                .map_values_in_place(|v| v * crate::emission::TEMPERATURE_SCALE);
            grid
        });
    let color = baked.color.as_ref().map(|c| {
        let channel = |k: usize| Grid {
            tree: c.grid.tree.map_active(0.0, |v: Vec3| v[k]),
            transform: c.grid.transform,
        };
        [channel(0), channel(1), channel(2)]
    });
    let glow = Glow {
        temperature,
        intensity: p.emission.as_ref().map_or(0.0, |e| e.intensity),
        color,
    };
    (!glow.is_empty()).then_some(glow)
}

/// The glow of a file: its temperature (none with `no_emission`) at the stored preset's
/// intensity, else the one the file records, else 1 (with a warning), and its colour.
fn file_glow(
    glow: schema::FileGlow,
    preset_intensity: Option<f32>,
    no_emission: bool,
    shown: &str,
    warnings: &mut Vec<String>,
) -> Option<Glow> {
    let temperature = glow.temperature.filter(|_| !no_emission);
    let intensity = match (preset_intensity, glow.intensity) {
        (Some(i), _) | (None, Some(i)) => i,
        (None, None) => {
            if temperature.is_some() {
                warnings.push(format!(
                    "{shown}: its `temperature` grid records no Blackbody Intensity: rendered at 1 (as {} K × the values, Blender's default Temperature)",
                    crate::emission::TEMPERATURE_SCALE
                ));
            }
            1.0
        }
    };
    let glow = Glow {
        temperature,
        intensity,
        color: glow.color,
    };
    (!glow.is_empty()).then_some(glow)
}

/// The cells of the density and of the glow's temperature, when there is a temperature
/// grid (emission where there is no density): `None` when the density's own serve.
fn glow_occupancy(density: &Density, glow: Option<&Glow>) -> Option<Occupancy> {
    let t = glow?.temperature.as_ref()?;
    match density {
        Density::Grid { grid, .. } => Some(Occupancy::from_grids(&[grid, t])),
        Density::Model { .. } => None,
    }
}

fn active_world_box(grid: &Grid) -> Option<Aabb> {
    grid.stats()
        .world_bbox
        .map(|(a, b)| Aabb::new(a.as_vec3(), b.as_vec3()))
}

/// True when a camera within the limits frames `b` and τ for an optical depth of 2 across
/// it stays in range: a span from 10⁻⁴ to 10⁵ world units, and the camera (about 3 spans
/// away) within ±10⁶.
fn framable(b: &Aabb) -> bool {
    let span = b.size().max_element();
    let far = b.min.abs().max(b.max.abs()).max_element();
    span.is_finite()
        && (1e-4..=1e5).contains(&span)
        && far + 3.0 * span <= crate::limits::MAX_WORLD_COORDINATE
}

/// Moves a grid into its own frame (centred at the origin, its longest side 2): where a
/// grid far from the origin, or of voxels too large or too small, is rendered.
fn own_frame(grid: &mut Grid) {
    let Some((a, b)) = grid.stats().world_bbox else {
        return;
    };
    let center = (a + b) * 0.5;
    let span = (b - a).max_element();
    let k = if span > 0.0 && span.is_finite() {
        2.0 / span
    } else {
        1.0
    };
    let t = &grid.transform;
    grid.transform = Transform::affine(
        DMat3::from_diagonal(glam::DVec3::splat(k)) * t.linear(),
        (t.translation() - center) * k,
    );
}

/// A box as `(x, y, z) .. (x, y, z)`.
fn show_box(b: &Aabb) -> String {
    format!(
        "({:e}, {:e}, {:e}) .. ({:e}, {:e}, {:e})",
        b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
    )
}

/// The scene for a VDB without a gasvdb preset: a camera framing the active bounds from the
/// front, the lights of any shadow grids (else one sun from the upper front left), and τ
/// chosen so that the mean optical depth across the bounds is about 2 (within the limits
/// of τ, with a warning where it had to be held to them).
fn default_view(grid: &Grid, tables: &[ShadowTable], warnings: &mut Vec<String>) -> View {
    let bounds = active_world_box(grid).unwrap_or(Aabb::centered(Vec3::ZERO, Vec3::ONE));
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
    let mean = if count > 0 { sum / count as f64 } else { 1.0 };
    let extent = f64::from(bounds.size().element_sum()) / 3.0;
    let wanted = if mean > 0.0 && extent > 0.0 {
        2.0 / (mean * extent)
    } else {
        1.0
    };
    let (lowest, highest) = (1e-6, f64::from(MAX_EXTINCTION));
    let extinction = wanted.clamp(lowest, highest) as f32;
    if !(lowest..=highest).contains(&wanted) {
        warnings.push(format!(
            "the grid's values (mean {mean:.3e}) would want τ = {wanted:.3e} for an optical depth of 2 across it: rendered at τ = {extinction:e}, the nearest the limits allow"
        ));
    }
    let render = RenderSpec {
        extinction,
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
pub fn surfaces_of(input: &str, overrides: &[Override]) -> Result<Surfaces, JobError> {
    surfaces_and_inputs(input, overrides).map(|(s, _)| s)
}

/// [`surfaces_of`], with the files that reading them read (the input, a `.vdb`'s sidecar,
/// the preset's meshes), named for the output checks.
fn surfaces_and_inputs(
    input: &str,
    overrides: &[Override],
) -> Result<(Surfaces, Vec<(PathBuf, String)>), JobError> {
    let path = Path::new(input);
    if is_vdb(path) {
        let file = vdb::read_file(path).map_err(|source| JobError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let gas =
            schema::read_gas_file(&file, DENSITY_GRID, 0).map_err(|source| JobError::Schema {
                path: path.to_path_buf(),
                source,
            })?;
        let mut inputs = vec![
            (path.to_path_buf(), "the input".to_string()),
            (
                schema::sidecar_path(path),
                "the input's sidecar".to_string(),
            ),
        ];
        let Some(text) = gas.preset_toml else {
            return Ok((Surfaces::default(), inputs));
        };
        let p = preset::parse_stored("file", input, &text, overrides)?.preset;
        inputs.extend(preset::surface_mesh_files(&p.surfaces));
        Ok((build::surfaces(&p.surfaces), inputs))
    } else {
        let loaded = preset::load_with(input, overrides)?;
        let inputs = loaded.input_files();
        Ok((build::surfaces(&loaded.preset.surfaces), inputs))
    }
}

/// Writes the surfaces of `input` (a preset or one of our `.vdb` files) as the OBJ `path`
/// and its MTL beside it, each atomically, both checked before any work; an infinite plane
/// is a square of half side `far` ([`crate::geometry::FAR_PLANE`] by default). Returns
/// the surfaces written.
pub fn export_obj(
    input: &str,
    overrides: &[Override],
    path: &Path,
    far: Option<f32>,
) -> Result<usize, JobError> {
    let mtl = path.with_extension("mtl");
    let write = WriteOptions::default();
    for p in [path, mtl.as_path()] {
        atomic_file::prepare(p, &write).map_err(|e| JobError::Output {
            path: p.to_path_buf(),
            message: e.to_string(),
        })?;
    }
    let far = far.unwrap_or(crate::geometry::FAR_PLANE);
    if !(far > 0.0 && far <= crate::geometry::FAR_PLANE) {
        return Err(JobError::Option {
            option: "plane_size",
            message: format!(
                "expected a half size > 0 and <= {:e}, found {far}",
                crate::geometry::FAR_PLANE
            ),
        });
    }
    let (surfaces, inputs) = surfaces_and_inputs(input, overrides)?;
    super::check_outputs(
        &[(path, "the OBJ file"), (mtl.as_path(), "its MTL file")],
        &inputs,
    )?;
    let mtl_name = mtl
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "surfaces.mtl".into());
    let (obj, mtl_text) = crate::geometry::to_obj(surfaces.list(), &mtl_name, far);
    for (p, text) in [(mtl.as_path(), mtl_text), (path, obj)] {
        atomic_file::write_atomic(p, text.as_bytes()).map_err(|source| JobError::Write {
            path: p.to_path_buf(),
            source: VdbError::Io {
                path: p.to_path_buf(),
                source,
            },
        })?;
    }
    Ok(surfaces.list().len())
}

/// True when `path` names a VDB file (or a NanoVDB `.nvdb`): by extension, or a regular
/// file starting with the VDB magic number (a pipe or a device is not opened).
pub fn is_vdb(path: &Path) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("vdb") || e.eq_ignore_ascii_case("nvdb"))
    {
        return true;
    }
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return false;
    }
    std::fs::File::open(path)
        .and_then(|mut f| {
            let mut magic = [0u8; 8];
            std::io::Read::read_exact(&mut f, &mut magic).map(|_| magic)
        })
        .is_ok_and(|m| i64::from_le_bytes(m) == crate::vdb::MAGIC)
}

/// The Mitsuba 3 scene of `job` ([`crate::export::mitsuba`]), whose density must be a
/// grid (a direct job is refused: bake it), rendered with `spp` samples and `max_depth`.
pub fn export_mitsuba(
    job: &RenderJob,
    spp: u32,
    max_depth: u32,
) -> Result<crate::export::MitsubaScene, JobError> {
    let Density::Grid { grid, .. } = &job.density else {
        return Err(JobError::Invalid(
            "a direct (model) job has no grid; bake it".into(),
        ));
    };
    let input = crate::export::MitsubaInput {
        name: &job.name,
        grid,
        render: &job.render,
        camera: &job.camera,
        lights: &job.lights,
        surfaces: &job.surfaces,
        color: job.glow.as_ref().and_then(|g| g.color.as_ref()),
    };
    crate::export::mitsuba(&input, spp, max_depth).map_err(|e| JobError::Invalid(e.to_string()))
}

/// What of `job` a Mitsuba 3 scene cannot carry, one warning each: a glowing gas's
/// emission (Mitsuba 3's `heterogeneous` medium has no emission; its colour is carried).
pub fn mitsuba_left_out(job: &RenderJob) -> Vec<String> {
    match &job.glow {
        Some(g) if g.temperature.is_some() && g.intensity > 0.0 => vec![format!(
            "{}: Mitsuba 3's heterogeneous medium emits nothing: the scene leaves out the gas's glow (its temperature grid); its scattering and colour are exported",
            job.name
        )],
        _ => Vec::new(),
    }
}

/// Writes `job` as a Mitsuba 3 scene into the folder `dir` ([`export_mitsuba`]):
/// `scene.xml`, `density.vol`, `albedo.vol` for a coloured gas, and one OBJ per surface, each atomically, after checking
/// that none of them is another or one of the job's inputs ([`RenderJob::inputs`]; a
/// preset named `scene.xml` in `dir`, a `density.vol` linked to the `.vdb`). The files
/// written, `scene.xml` first.
pub fn write_mitsuba(
    job: &RenderJob,
    dir: &Path,
    spp: u32,
    max_depth: u32,
) -> Result<Vec<PathBuf>, JobError> {
    let scene = export_mitsuba(job, spp, max_depth)?;
    let mut files: Vec<(PathBuf, &[u8])> = vec![
        (dir.join("scene.xml"), scene.xml.as_bytes()),
        (dir.join("density.vol"), &scene.vol),
    ];
    if let Some(albedo) = &scene.albedo_vol {
        files.push((dir.join("albedo.vol"), albedo));
    }
    files.extend(
        scene
            .meshes
            .iter()
            .map(|(n, obj)| (dir.join(n), obj.as_bytes())),
    );
    let named: Vec<(&Path, &str)> = files
        .iter()
        .map(|(p, _)| (p.as_path(), "a file of the Mitsuba scene"))
        .collect();
    super::check_outputs(&named, &job.inputs)?;
    std::fs::create_dir_all(dir).map_err(|e| JobError::Output {
        path: dir.to_path_buf(),
        message: format!("cannot make the folder: {e}"),
    })?;
    for (path, bytes) in &files {
        atomic_file::write_atomic(path, bytes).map_err(|source| JobError::Write {
            path: path.clone(),
            source: VdbError::Io {
                path: path.clone(),
                source,
            },
        })?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}

/// Reads the OpenEXR image `path` (as `gasvdb compare` does): its magic checked before the
/// rest is read, within the default memory limit.
pub fn read_image(path: &Path) -> Result<Image, JobError> {
    let head = crate::input::Head {
        kind: "an OpenEXR image",
        magics: &[&[0x76, 0x2f, 0x31, 0x01]],
    };
    let bytes = super::read_input(path, "an image read within the memory limit", Some(head))?;
    Image::from_exr(&bytes).map_err(|e| JobError::Invalid(format!("{}: {e}", path.display())))
}

/// Checks an image output before any work: `.exr` or `.png`, writable, its folder made.
pub fn check_image_output(path: &Path, write: &WriteOptions) -> Result<(), JobError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("exr" | "png")) {
        return Err(JobError::Output {
            path: path.to_path_buf(),
            message: "the output must end in .exr or .png".into(),
        });
    }
    atomic_file::prepare(path, write).map_err(|e| JobError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Encodes `image` into each output (EXR: linear float; PNG: sRGB at `exposure` stops),
/// each atomically, after checking that no output is another or one of `inputs` (the
/// job's, [`RenderJob::inputs`]).
pub fn write_images(
    image: &Image,
    outputs: &[PathBuf],
    exposure: f32,
    write: &WriteOptions,
    inputs: &[(PathBuf, String)],
) -> Result<(), JobError> {
    let named: Vec<(&Path, &str)> = outputs.iter().map(|o| (o.as_path(), "an image")).collect();
    super::check_outputs(&named, inputs)?;
    for out in outputs {
        let failed = |source: std::io::Error| JobError::Write {
            path: out.clone(),
            source: VdbError::Io {
                path: out.clone(),
                source,
            },
        };
        let bytes = if out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            image.to_exr()
        } else {
            image.to_png(exposure)
        }
        .map_err(|e| failed(std::io::Error::other(e.to_string())))?;
        atomic_file::write_atomic_with(out, write, |w| w.write_all(&bytes)).map_err(failed)?;
    }
    Ok(())
}

/// The camera a preset's `[camera]` describes.
fn camera_of(c: &CameraSpec) -> Camera {
    Camera::new(
        Vec3::from(c.position),
        Vec3::from(c.look_at),
        Vec3::from(c.up),
        c.fov_deg,
        c.width,
        c.height,
    )
}

/// The phase function of a preset's `[render]`.
fn phase_of(render: &RenderSpec) -> Phase {
    Phase::new(
        render
            .phase
            .iter()
            .map(|l| Lobe {
                weight: l.weight,
                g: l.g,
            })
            .collect(),
    )
}

/// The eye and the image weight of `camera` and `render` for the tables' error estimate
/// ([`crate::shadow::View`]): the camera's weight of a volume element and the phase function
/// toward the eye.
pub(super) fn view_weight(
    camera: &CameraSpec,
    render: &RenderSpec,
) -> (Vec3, impl Fn(Vec3, Vec3) -> f32 + Sync + use<>) {
    let (camera, phase) = (camera_of(camera), phase_of(render));
    let weight = move |p: Vec3, toward: Vec3| {
        let w = camera.image_weight(p);
        if w > 0.0 {
            let d = (p - camera.position).normalize_or_zero();
            w * phase.eval(toward.dot(d))
        } else {
            0.0
        }
    };
    (camera.position, weight)
}
