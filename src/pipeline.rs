//! The pipeline from a preset to a `.vdb` file: preset → gas object → bake → named grid
//! with gasvdb's metadata → file. This is where the gas side and the format side meet; the
//! command line calls these functions, and so can any other program.

use std::path::Path;

use std::time::Instant;

use crate::bake::{self, BakeError, BakeReport, BakeSettings, Progress};
use crate::field::{GridField, ModelField};
use crate::light::Light;
use crate::preset::LoadedPreset;
use crate::shadow::{ShadowSource, ShadowTable};
use crate::vdb::format::{CLASS_FOG_VOLUME, META_CLASS};
use crate::vdb::{MetaValue, Metadata, Storage, VdbError, VdbGrid};

/// The name of the density grid in the files gasvdb writes.
pub const DENSITY_GRID: &str = "density";
/// Grid metadata key: the preset's name.
pub const META_PRESET: &str = "gasvdb:preset";
/// Grid metadata key: the model's name.
pub const META_MODEL: &str = "gasvdb:model";
/// Grid metadata key: the whole preset as TOML (model parameters included).
pub const META_PARAMETERS: &str = "gasvdb:parameters";
/// Grid metadata key: the version of gasvdb that baked the grid.
pub const META_VERSION: &str = "gasvdb:version";
/// Grid metadata key: the up axis of the stored grid, `y` (the chapter's) or `z` (Blender's).
pub const META_UP: &str = "gasvdb:up";
/// Grid metadata key: the turbulence pixel size used, in noise space.
pub const META_PIXEL_SIZE: &str = "gasvdb:pixel_size";

/// Options of a bake beyond what the preset says.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BakeOptions {
    /// Voxel size, overriding the preset's grid section.
    pub voxel_size: Option<f32>,
    /// Voxels along the longest axis of the bounds, overriding the preset.
    pub resolution: Option<u32>,
    /// Turbulence pixel size in noise space, overriding the preset and the default.
    pub pixel_size: Option<f32>,
    /// Values at or below are inactive.
    pub cutoff: f32,
    /// How the density grid is stored.
    pub storage: Storage,
    /// Shadow tables to build, one per light of the preset; `None` for none.
    pub shadows: Option<ShadowOptions>,
    /// The up axis of the written grid. With `Z` (for Blender) no shadow tables are written:
    /// they describe the Y-up scene, Blender does not use them, and gasvdb rebuilds them
    /// when it renders such a file.
    pub up: crate::grid::UpAxis,
}

/// How to build the shadow tables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowOptions {
    /// Points per axis; `None` for the preset's `render.shadow_resolution`.
    pub resolution: Option<u32>,
    /// The baked grid (default) or the model.
    pub source: ShadowSource,
}

impl Default for ShadowOptions {
    fn default() -> Self {
        Self {
            resolution: None,
            source: ShadowSource::Grid,
        }
    }
}

/// A baked preset: the density grid ready to write, and what the bake did.
pub struct Baked {
    /// The `density` grid with its metadata.
    pub density: VdbGrid,
    /// Counts and timing.
    pub report: BakeReport,
    /// The voxel size used.
    pub voxel_size: f32,
    /// The turbulence pixel size used.
    pub pixel_size: f32,
    /// One shadow table per light, when asked for.
    pub shadows: Vec<ShadowTable>,
    /// Seconds spent building the shadow tables.
    pub shadow_seconds: f64,
}

impl Baked {
    /// The grids to write: the density, then one `shadow.<light>` per table.
    pub fn vdb_grids(&self) -> Vec<VdbGrid> {
        let mut grids = vec![self.density.clone()];
        grids.extend(
            self.shadows
                .iter()
                .map(|t| t.to_vdb_grid(self.density.storage)),
        );
        grids
    }
}

impl BakeOptions {
    /// The voxel size for `loaded`: the override, else the resolution override, else the preset's.
    pub fn voxel_size_for(&self, loaded: &LoadedPreset) -> f32 {
        let p = &loaded.preset;
        match (self.voxel_size, self.resolution) {
            (Some(v), _) => v,
            (None, Some(n)) => p.bounds().size().max_element() / n.max(1) as f32,
            (None, None) => p.voxel_size(),
        }
    }
}

/// Bakes a preset's gas into its `density` grid on the current rayon pool.
pub fn bake_preset(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    progress: &dyn Progress,
) -> Result<Baked, BakeError> {
    let p = &loaded.preset;
    let voxel_size = options.voxel_size_for(loaded);
    let pixel_size = options
        .pixel_size
        .unwrap_or_else(|| p.pixel_size(voxel_size));
    let gas = p.gas_object(pixel_size);
    let settings = BakeSettings {
        voxel_size,
        cutoff: options.cutoff,
    };
    let (mut grid, report) = bake::bake(&gas, &settings, progress)?;
    grid.tree.prune_inactive();
    let start = Instant::now();
    let shadows = match options.shadows {
        None => Vec::new(),
        Some(s) => {
            let resolution = s.resolution.unwrap_or(p.render.shadow_resolution);
            let surfaces = crate::render::Surfaces::from_specs(&p.surfaces);
            let lights: Vec<Light> = p.lights.iter().map(Light::from_spec).collect();
            match s.source {
                ShadowSource::Grid => ShadowTable::build_all(
                    &GridField::new(&grid),
                    &lights,
                    resolution,
                    s.source,
                    &surfaces,
                ),
                ShadowSource::Model => ShadowTable::build_all(
                    &ModelField::new(&gas, voxel_size),
                    &lights,
                    resolution,
                    s.source,
                    &surfaces,
                ),
            }
        }
    };
    let shadow_seconds = start.elapsed().as_secs_f64();
    let (grid, shadows) = match options.up {
        crate::grid::UpAxis::Y => (grid, shadows),
        crate::grid::UpAxis::Z => match grid.to_z_up() {
            Some(z) => (z, Vec::new()),
            None => return Err(BakeError::NotUniform),
        },
    };
    let mut metadata = Metadata::new();
    metadata.insert(META_CLASS, MetaValue::String(CLASS_FOG_VOLUME.into()));
    metadata.insert(META_PRESET, MetaValue::String(loaded.name.clone()));
    metadata.insert(META_MODEL, MetaValue::String(p.model.name().into()));
    metadata.insert(META_PARAMETERS, MetaValue::String(p.to_toml()));
    metadata.insert(
        META_VERSION,
        MetaValue::String(env!("CARGO_PKG_VERSION").into()),
    );
    metadata.insert(META_PIXEL_SIZE, MetaValue::Float(pixel_size));
    metadata.insert(META_UP, MetaValue::String(options.up.name().into()));
    Ok(Baked {
        density: VdbGrid {
            name: DENSITY_GRID.into(),
            metadata,
            grid,
            storage: options.storage,
        },
        report,
        voxel_size,
        pixel_size,
        shadows,
        shadow_seconds,
    })
}

/// Writes grids to `path` atomically; returns the file's size.
pub fn write_vdb(path: &Path, grids: &[VdbGrid]) -> Result<u64, VdbError> {
    crate::vdb::write_file(path, grids, &Metadata::new())
}
