//! The pipeline from a preset to a `.vdb` file: preset → gas object → bake → named grid
//! with gasvdb's metadata ([`crate::schema`]) → file. This is where the gas side and the
//! format side meet; the command line calls these functions, and so can any other program.

use std::path::Path;
use std::time::Instant;

use crate::atomic_file::WriteOptions;
use crate::bake::{self, BakeError, BakeReport, BakeSettings, Progress};
use crate::field::{GridField, ModelField};
use crate::grid::UpAxis;
use crate::preset::LoadedPreset;
use crate::scene::build;
use crate::schema::{self, DENSITY_GRID};
use crate::shadow::{ShadowSource, ShadowTable};
use crate::shard::{self, Shard};
use crate::vdb::{GridRef, Metadata, Storage, VdbError, VdbGrid};

/// Options of a bake beyond what the preset says (resolution, voxel size, pixel size and
/// shadow resolution are preset keys: set them on the preset, or through
/// [`preset::Override`](crate::preset::Override)s).
#[derive(Clone, Debug, PartialEq)]
pub struct BakeOptions {
    /// Values at or below are inactive.
    pub cutoff: f32,
    /// How the density grid is stored.
    pub storage: Storage,
    /// Where the shadow tables take their densities from; `None` for no tables.
    pub shadows: Option<ShadowSource>,
    /// The up axis of the written grid. With `Z` (for Blender) no shadow tables are built:
    /// they describe the Y-up scene, Blender does not use them, and gasvdb rebuilds them
    /// when it renders such a file.
    pub up: UpAxis,
    /// The frame of the preset's `[animation]` to bake (at time `(frame − 1) / fps`);
    /// `None` for the still, which frame 1 equals value for value.
    pub frame: Option<u32>,
    /// What the density grid's values are: the model's ρ (the library's default), or ρ
    /// scaled for renderers (the command line's default: the extinction σt = τ·ρ).
    pub values: DensityValues,
    /// World units → file units (metres, say): the written grids' transforms are scaled by
    /// it, an extinction per unit divided by it and velocities multiplied by it; 1 keeps the
    /// preset's units. Readers of gasvdb's files undo it (`gasvdb:scale`).
    pub scale: f32,
}

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            cutoff: 0.0,
            storage: Storage::default(),
            shadows: None,
            up: UpAxis::Y,
            frame: None,
            values: DensityValues::Raw,
            scale: 1.0,
        }
    }
}

/// What a written density grid holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum DensityValues {
    /// The model's density ρ.
    #[default]
    Raw,
    /// The extinction coefficient σt = τ·ρ per world unit, τ the preset's
    /// `render.extinction`: Blender's Principled Volume at Density 1, Houdini's volume
    /// shader and Mitsuba's `gridvolume` at scale 1 show the preset's look.
    Extinction,
    /// `K·ρ` for a factor of the user's.
    Scaled(f32),
}

impl DensityValues {
    /// The factor `K` the model's ρ is multiplied by, for a preset of extinction `tau`.
    pub fn factor(self, tau: f32) -> f32 {
        match self {
            DensityValues::Raw => 1.0,
            DensityValues::Extinction => tau,
            DensityValues::Scaled(k) => k,
        }
    }

    /// The name written to `gasvdb:density_units`.
    pub fn name(self) -> &'static str {
        match self {
            DensityValues::Raw => schema::UNITS_DENSITY,
            DensityValues::Extinction => schema::UNITS_EXTINCTION,
            DensityValues::Scaled(_) => schema::UNITS_SCALED,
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
    /// A frame's `vel` grid (none for a still).
    pub velocity: Option<VdbGrid<glam::Vec3>>,
}

impl Baked {
    /// Writes one file: the density, the velocity of a frame, then the shadow tables,
    /// reporting the leaves written to `progress` (a phase `writing FILE`).
    pub fn write(
        &self,
        path: &Path,
        options: &WriteOptions,
        progress: &dyn Progress,
    ) -> Result<u64, VdbError> {
        let tables = self.shadow_grids();
        let mut grids = vec![GridRef::Float(&self.density)];
        grids.extend(self.velocity.iter().map(GridRef::Vector));
        grids.extend(tables.iter().map(GridRef::Float));
        write_reporting(path, &grids, options, progress)
    }

    /// Writes what a renderer or DCC should load — the density and a frame's velocity — to
    /// `path`, and the shadow tables to its sidecar `NAME.shadows.vdb` (each atomically, the
    /// sidecar first); without tables an old sidecar of `path` is removed. Returns the two
    /// sizes.
    pub fn write_with_sidecar(
        &self,
        path: &Path,
        options: &WriteOptions,
        progress: &dyn Progress,
    ) -> Result<(u64, Option<u64>), VdbError> {
        let tables = self.shadow_grids();
        let side = schema::sidecar_path(path);
        let side_size = if !tables.is_empty() {
            let grids = crate::vdb::floats(&tables);
            Some(write_reporting(&side, &grids, options, progress)?)
        } else {
            if side.exists() {
                std::fs::remove_file(&side).map_err(|source| VdbError::Io {
                    path: side.clone(),
                    source,
                })?;
            }
            None
        };
        let mut grids = vec![GridRef::Float(&self.density)];
        grids.extend(self.velocity.iter().map(GridRef::Vector));
        let size = write_reporting(path, &grids, options, progress)?;
        Ok((size, side_size))
    }

    /// The float grids: the density, then one `shadow.<light>` per table (a frame's `vel`
    /// is a vector grid: [`write`](Self::write) writes all of them).
    pub fn vdb_grids(&self) -> Vec<VdbGrid> {
        let mut grids = vec![self.density.clone()];
        grids.extend(self.shadow_grids());
        grids
    }

    /// One `shadow.<light>` grid per table, carrying the density's bake id (the writers
    /// use these beside the density itself: no copy of the density is made).
    pub fn shadow_grids(&self) -> Vec<VdbGrid> {
        let id = schema::bake_id_of(&self.density).map(str::to_string);
        self.shadows
            .iter()
            .map(|t| {
                let mut g = schema::shadow_grid(t, self.density.storage);
                if let Some(id) = &id {
                    g.metadata.insert(
                        schema::META_BAKE_ID,
                        crate::vdb::MetaValue::String(id.clone()),
                    );
                }
                g
            })
            .collect()
    }
}

/// Bakes a preset's gas into its `density` grid on the current rayon pool, with the shadow
/// tables of its lights unless `options.shadows` is `None` or the grid is written Z-up.
pub fn bake_preset(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    progress: &dyn Progress,
) -> Result<Baked, BakeError> {
    let stage = Stage::of(loaded, options)?;
    let (grid, report) = bake::bake(&stage.gas, &stage.settings(options), progress)?;
    finish(loaded, options, stage, grid, report, progress)
}

/// The gas of a bake's frame and its sampling.
struct Stage {
    gas: crate::solid_space::GasObject,
    voxel_size: f32,
    pixel_size: f32,
    time: f32,
}

impl Stage {
    fn of(loaded: &LoadedPreset, options: &BakeOptions) -> Result<Stage, BakeError> {
        let p = &loaded.preset;
        let voxel_size = p.voxel_size();
        let pixel_size = p.pixel_size(voxel_size);
        let time = match options.frame {
            Some(frame) => {
                p.validate_frame(frame)
                    .map_err(|(key, message)| BakeError::Frame { key, message })?;
                p.animation.time_of(frame)
            }
            None => 0.0,
        };
        Ok(Stage {
            gas: p.gas_object_at(pixel_size, time),
            voxel_size,
            pixel_size,
            time,
        })
    }

    fn settings(&self, options: &BakeOptions) -> BakeSettings {
        BakeSettings {
            voxel_size: self.voxel_size,
            cutoff: options.cutoff,
        }
    }
}

/// The id of a bake: of the preset as baked and the options.
fn bake_id_of(loaded: &LoadedPreset, options: &BakeOptions) -> Result<(String, String), BakeError> {
    let toml = loaded
        .preset
        .to_toml()
        .map_err(|e| BakeError::Metadata(e.to_string()))?;
    let id = schema::bake_id(&[&toml, &format!("{options:?}")]);
    Ok((toml, id))
}

/// Bakes shard `shard` of a preset's frame ([`crate::shard`]): a part file's `density`
/// grid, the model's values in full floats, no tables, with the whole bake's id, its
/// options (and `in_file`, where its tables go) and `K/N` in its metadata.
pub fn bake_shard(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    shard: Shard,
    in_file: bool,
    progress: &dyn Progress,
) -> Result<(VdbGrid, BakeReport), BakeError> {
    let stage = Stage::of(loaded, options)?;
    let (grid, report) =
        bake::bake_part(&stage.gas, &stage.settings(options), Some(shard), progress)?;
    let (toml, id) = bake_id_of(loaded, options)?;
    let p = &loaded.preset;
    let mut metadata = schema::density_metadata(
        &loaded.name,
        p.model.name(),
        toml,
        stage.pixel_size,
        UpAxis::Y,
    );
    metadata.insert(schema::META_BAKE_ID, crate::vdb::MetaValue::String(id));
    metadata.insert(
        schema::META_SHARD,
        crate::vdb::MetaValue::String(shard.to_string()),
    );
    metadata.insert(
        schema::META_SHARD_OPTIONS,
        crate::vdb::MetaValue::String(shard::encode_options(options, in_file)),
    );
    let part = VdbGrid {
        name: DENSITY_GRID.into(),
        metadata,
        grid,
        storage: shard::part_storage(options.storage),
    };
    Ok((part, report))
}

/// Why parts could not be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A part could not be read.
    #[error("{}", read_message(path, source))]
    Read {
        /// The part.
        path: String,
        /// Why.
        source: VdbError,
    },
    /// A part is not one, or does not belong with the others.
    #[error("{0}")]
    Mismatch(String),
    /// The preset stored in the parts is not valid.
    #[error("{path}: the stored preset: {source}")]
    Preset {
        /// The part.
        path: String,
        /// Why.
        source: crate::preset::PresetError,
    },
    /// Finishing the bake failed.
    #[error(transparent)]
    Bake(#[from] BakeError),
}

/// `PATH: why`, without the path twice where the error names it already.
fn read_message(path: &str, source: &VdbError) -> String {
    match source {
        VdbError::Io { .. } => source.to_string(),
        _ => format!("{path}: {source}"),
    }
}

/// Joins the parts at `paths` (in any order) of one sharded bake and finishes it as
/// [`bake_preset`] does: the same [`Baked`] (and so, written the same way, the same bytes).
/// Returns it and whether its tables go into the density's file (`in_file`).
///
/// The parts are read one at a time and their leaves moved into the result, so memory is
/// the result plus one part.
pub fn merge_parts(
    paths: &[std::path::PathBuf],
    progress: &dyn Progress,
) -> Result<(Baked, bool), MergeError> {
    let text = |g: &VdbGrid, key: &str| {
        g.metadata
            .get(key)
            .and_then(|v| v.as_str())
            .map(str::to_string)
    };
    let mut grid: Option<crate::grid::Grid> = None;
    let mut first: Option<(String, String, String, String, u32)> = None;
    let mut seen: std::collections::BTreeMap<u32, String> = Default::default();
    progress.phase("merging", paths.len() as u64);
    for path in paths {
        let shown = path.display().to_string();
        let file = crate::vdb::read_file(path).map_err(|source| MergeError::Read {
            path: shown.clone(),
            source,
        })?;
        let part = file
            .grids
            .into_iter()
            .filter_map(|g| g.grid)
            .find(|g| g.name == DENSITY_GRID)
            .ok_or_else(|| {
                MergeError::Mismatch(format!(
                    "{shown}: no `density` grid: not a part of a sharded bake"
                ))
            })?;
        let (Some(tag), Some(id), Some(opts), Some(toml)) = (
            text(&part, schema::META_SHARD),
            text(&part, schema::META_BAKE_ID),
            text(&part, schema::META_SHARD_OPTIONS),
            text(&part, schema::META_PARAMETERS),
        ) else {
            return Err(MergeError::Mismatch(format!(
                "{shown}: not a part of a sharded bake (no `{}`): bake it with `gasvdb bake PRESET --shard K/N`",
                schema::META_SHARD
            )));
        };
        let shard: Shard = tag
            .parse()
            .map_err(|e| MergeError::Mismatch(format!("{shown}: `{}`: {e}", schema::META_SHARD)))?;
        let name = text(&part, schema::META_PRESET).unwrap_or_default();
        match &first {
            None => first = Some((id.clone(), opts, toml, name, shard.count)),
            Some((id0, _, _, name0, n0)) => {
                if shard.count != *n0 {
                    return Err(MergeError::Mismatch(format!(
                        "{shown} is shard {shard}, but {} is one of {n0}: the parts come from different splits",
                        seen.values().next().cloned().unwrap_or_default()
                    )));
                }
                if &id != id0 {
                    return Err(MergeError::Mismatch(format!(
                        "{shown} (preset `{name}`) belongs to a different bake than {} (preset `{name0}`): the preset or the options differ",
                        seen.values().next().cloned().unwrap_or_default()
                    )));
                }
            }
        }
        if let Some(other) = seen.insert(shard.index, shown.clone()) {
            return Err(MergeError::Mismatch(format!(
                "shard {shard} is given twice: {other} and {shown}"
            )));
        }
        match &mut grid {
            None => grid = Some(part.grid),
            Some(g) => join_into(g, part.grid),
        }
        progress.advance(1);
    }
    let Some((id, opts, toml, name, count)) = first else {
        return Err(MergeError::Mismatch("no parts to merge".into()));
    };
    let missing: Vec<String> = (1..=count)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Mismatch(format!(
            "missing shard{} {} of bake {id}",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        )));
    }
    let origin = format!("the parts of {}", paths[0].display());
    let loaded =
        crate::preset::parse(&name, &origin, &toml).map_err(|source| MergeError::Preset {
            path: paths[0].display().to_string(),
            source,
        })?;
    let (options, in_file) = shard::decode_options(&opts).map_err(|e| {
        MergeError::Mismatch(format!(
            "{}: `{}`: {e}",
            paths[0].display(),
            schema::META_SHARD_OPTIONS
        ))
    })?;
    let (_, check) = bake_id_of(&loaded, &options)?;
    if check != id {
        return Err(MergeError::Mismatch(format!(
            "{}: the stored preset and options do not give the parts' bake id {id} (written by another version of gasvdb?)",
            paths[0].display()
        )));
    }
    let stage = Stage::of(&loaded, &options)?;
    let grid = grid.unwrap_or_else(|| {
        crate::grid::Grid::new(crate::grid::Transform::uniform(f64::from(stage.voxel_size)))
    });
    let report = BakeReport {
        evaluated_leaves: 0,
        evaluated_voxels: 0,
        leaves: grid.tree.leaf_count(),
        tiles: 0,
        active_voxels: grid.tree.active_voxel_count(),
        seconds: 0.0,
    };
    Ok((
        finish(&loaded, &options, stage, grid, report, progress)?,
        in_file,
    ))
}

/// Copies the leaves and active tiles of `part` into `into` (then `part` is dropped).
fn join_into(into: &mut crate::grid::Grid, part: crate::grid::Grid) {
    let mut tiles = Vec::new();
    part.tree
        .visit_active_tiles(&mut |o, log2, v| tiles.push((o, log2, v)));
    part.tree
        .visit_leaves(&mut |leaf| into.tree.insert_leaf(Box::new(leaf.clone())));
    for (o, log2, v) in tiles {
        into.tree.set_tile(o, log2, v, true);
    }
}

/// The rest of a bake once its density is sampled: shadow tables, the axis turn, value
/// scaling and metadata.
fn finish(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    stage: Stage,
    mut grid: crate::grid::Grid,
    report: BakeReport,
    progress: &dyn Progress,
) -> Result<Baked, BakeError> {
    let p = &loaded.preset;
    let Stage {
        gas,
        voxel_size,
        pixel_size,
        time,
    } = stage;
    grid.tree.prune_inactive();
    let start = Instant::now();
    let source = match options.up {
        UpAxis::Y => options.shadows,
        UpAxis::Z => None,
    };
    let shadows = match source {
        None => Vec::new(),
        Some(source) => {
            let size = build::table_size(&p.render);
            let surfaces = build::surfaces(&p.surfaces);
            let lights = build::lights(&p.lights);
            match source {
                ShadowSource::Grid => ShadowTable::build_all_sized(
                    &GridField::new(&grid),
                    &lights,
                    size,
                    source,
                    &surfaces,
                    progress,
                ),
                ShadowSource::Model => ShadowTable::build_all_sized(
                    &ModelField::new(&gas, voxel_size),
                    &lights,
                    size,
                    source,
                    &surfaces,
                    progress,
                ),
            }
        }
    };
    let shadow_seconds = start.elapsed().as_secs_f64();
    let mut grid = match options.up {
        UpAxis::Y => grid,
        UpAxis::Z => grid.to_z_up().ok_or(BakeError::NotUniform)?,
    };
    // The tables above hold ∫ρ ds in world units; only the written density is scaled, and
    // an extinction per world unit becomes one per file unit.
    let scale = options.scale;
    let factor = match options.values {
        DensityValues::Extinction => p.render.extinction / scale,
        other => other.factor(p.render.extinction),
    };
    if factor != 1.0 {
        grid.tree.map_values_in_place(|v| v * factor);
    }
    if scale != 1.0 {
        grid.transform = grid.transform.scaled(scale as f64);
    }
    let (toml, id) = bake_id_of(loaded, options)?;
    let mut metadata =
        schema::density_metadata(&loaded.name, p.model.name(), toml, pixel_size, options.up);
    if let Some(frame) = options.frame {
        schema::add_frame_metadata(&mut metadata, frame, time, p.animation.fps());
    }
    metadata.insert(schema::META_BAKE_ID, crate::vdb::MetaValue::String(id));
    schema::add_density_units(
        &mut metadata,
        options.values.name(),
        factor,
        p.render.extinction / scale,
        grid.tree.active_min_max().0.map_or(0.0, |m| m.1),
    );
    if scale != 1.0 {
        metadata.insert(schema::META_SCALE, crate::vdb::MetaValue::Float(scale));
    }
    let density = VdbGrid {
        name: DENSITY_GRID.into(),
        metadata,
        grid,
        storage: options.storage,
    };
    let velocity = options
        .frame
        .map(|f| schema::velocity_grid(&density, p.world_velocity() * scale, options.up, f, time));
    Ok(Baked {
        density,
        velocity,
        report,
        voxel_size,
        pixel_size,
        shadows,
        shadow_seconds,
    })
}

/// Writes grids to `path` atomically; returns the file's size.
pub fn write_vdb(path: &Path, grids: &[VdbGrid]) -> Result<u64, VdbError> {
    write_vdb_with(path, grids, &WriteOptions::default())
}

/// Writes `grids` to `path` as a phase `writing FILE` of `progress`.
fn write_reporting(
    path: &Path,
    grids: &[GridRef<'_>],
    options: &WriteOptions,
    progress: &dyn Progress,
) -> Result<u64, VdbError> {
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    progress.phase(&format!("writing {name}"), 0);
    crate::vdb::write_file_reporting(path, grids, &Metadata::new(), options, progress)
}

/// [`write_vdb`] with a choice about an existing target.
pub fn write_vdb_with(
    path: &Path,
    grids: &[VdbGrid],
    options: &WriteOptions,
) -> Result<u64, VdbError> {
    crate::vdb::write_file_with(path, &crate::vdb::floats(grids), &Metadata::new(), options)
}
