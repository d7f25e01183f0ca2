//! What is in a `.vdb` file, grid by grid: what `gasvdb info --json` prints and the Python
//! package's `info` returns (one description for both), with the importer facts of each
//! density grid gasvdb baked ([`super::gas_facts`]).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::{GasFacts, JobError, gas_facts};
use crate::grid::{Grid, Tree};
use crate::vdb::{self, FileGrid, VdbFile, VdbGrid};

/// One grid of a file.
#[derive(Clone, Debug, Serialize)]
pub struct GridInfo {
    /// The importer facts, for a density grid gasvdb baked.
    pub gasvdb: Option<GasFacts>,
    /// The grid's name.
    pub name: String,
    /// Its type (`Tree_float_5_4_3`, …).
    #[serde(rename = "type")]
    pub type_name: String,
    /// Whether gasvdb read it (float and vec3s grids).
    pub read: bool,
    /// Why not, when it was not read.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
    /// OpenVDB's `class`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub class: Option<String>,
    /// `zip`, `blosc` or `none`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub codec: Option<String>,
    /// Stored as half floats.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half: Option<bool>,
    /// The transform's map as stored.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    /// Voxel size per axis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub voxel_size: Option<[f64; 3]>,
    /// The transform's translation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub translation: Option<[f64; 3]>,
    /// Active voxels, tiles counted by their volume.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub active_voxels: Option<u64>,
    /// Stored leaves.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leaves: Option<usize>,
    /// Active tiles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub active_tiles: Option<usize>,
    /// Inclusive index bounds of the active values.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub index_bbox: Option<[[i32; 3]; 2]>,
    /// Their world bounds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub world_bbox: Option<[[f64; 3]; 2]>,
    /// Smallest active value (component-wise for vectors).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<Number>,
    /// Largest active value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<Number>,
    /// Active voxels holding NaN.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nan_voxels: Option<u64>,
    /// Active voxels holding ±∞.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub infinite_voxels: Option<u64>,
    /// The background value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub background: Option<f32>,
    /// Bytes of memory the tree uses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub memory_bytes: Option<usize>,
    /// Every metadata entry, as text.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metadata: Option<BTreeMap<String, String>>,
}

/// A value: a number, or a vector grid's three (component-wise).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum Number {
    /// A float grid's value.
    Scalar(f32),
    /// A vector grid's component-wise value.
    Vector([f32; 3]),
}

/// A file.
#[derive(Clone, Debug, Serialize)]
pub struct FileInfo {
    /// The path as given.
    pub file: String,
    /// The file format version.
    pub format: u32,
    /// The library version that wrote it.
    pub library: [u32; 2],
    /// The file's UUID.
    pub uuid: String,
    /// The grids, in file order.
    pub grids: Vec<GridInfo>,
    /// What the reader should know: grids that do not match the digest gasvdb wrote with
    /// them ([`crate::schema::check_seal`]).
    pub warnings: Vec<String>,
}

/// Describes the file at `path`.
pub fn file_info(path: &Path) -> Result<FileInfo, JobError> {
    let file = vdb::read_file(path).map_err(|source| JobError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(describe(&path.display().to_string(), &file))
}

/// The warnings of the grids of `file` that do not match their digest
/// ([`crate::schema::seal_warnings`]).
pub fn seal_warnings(file: &VdbFile) -> Vec<String> {
    crate::schema::seal_warnings(file)
}

/// Describes a file that was read.
pub fn describe(shown: &str, file: &VdbFile) -> FileInfo {
    FileInfo {
        file: shown.to_string(),
        format: file.version,
        library: [file.library.0, file.library.1],
        uuid: file.uuid.clone(),
        grids: file.grids.iter().map(grid_info).collect(),
        warnings: seal_warnings(file),
    }
}

/// Component-wise smallest and largest active vector.
pub fn vector_range(t: &Tree<glam::Vec3>) -> Option<(glam::Vec3, glam::Vec3)> {
    let (mut lo, mut hi) = (glam::Vec3::INFINITY, glam::Vec3::NEG_INFINITY);
    let mut any = false;
    let mut see = |v: glam::Vec3| {
        lo = lo.min(v);
        hi = hi.max(v);
        any = true;
    };
    t.visit_leaves(&mut |l| l.for_each_active(|_, v| see(v)));
    t.visit_active_tiles(&mut |_, _, v| see(v));
    any.then_some((lo, hi))
}

fn metadata_of<V: crate::grid::Value>(g: &VdbGrid<V>) -> BTreeMap<String, String> {
    g.metadata
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn empty(g: &FileGrid) -> GridInfo {
    GridInfo {
        gasvdb: None,
        name: g.name.clone(),
        type_name: g.type_name.clone(),
        read: false,
        skipped: None,
        class: None,
        codec: None,
        half: None,
        map: None,
        voxel_size: None,
        translation: None,
        active_voxels: None,
        leaves: None,
        active_tiles: None,
        index_bbox: None,
        world_bbox: None,
        min: None,
        max: None,
        nan_voxels: None,
        infinite_voxels: None,
        background: None,
        memory_bytes: None,
        metadata: None,
    }
}

fn grid_info(g: &FileGrid) -> GridInfo {
    if let Some(v) = &g.vector {
        let t = &v.grid.tree;
        let range = vector_range(t);
        return GridInfo {
            name: v.name.clone(),
            read: true,
            class: Some(v.class().unwrap_or("unknown").into()),
            codec: Some(v.storage.codec.description(false).into()),
            half: Some(v.storage.half),
            active_voxels: Some(t.active_voxel_count()),
            leaves: Some(t.leaf_count()),
            active_tiles: Some(t.active_tile_count()),
            min: range.map(|r| Number::Vector(r.0.to_array())),
            max: range.map(|r| Number::Vector(r.1.to_array())),
            metadata: Some(metadata_of(v)),
            ..empty(g)
        };
    }
    let Some(grid) = &g.grid else {
        return GridInfo {
            skipped: g.skipped.clone(),
            ..empty(g)
        };
    };
    let s = Grid::stats(&grid.grid);
    let t = &grid.grid.transform;
    GridInfo {
        gasvdb: gas_facts(grid),
        name: grid.name.clone(),
        read: true,
        class: Some(grid.class().unwrap_or("unknown").into()),
        codec: Some(grid.storage.codec.description(false).into()),
        half: Some(grid.storage.half),
        map: g.map_name.clone(),
        voxel_size: Some(t.voxel_size().to_array()),
        translation: Some(t.translation().to_array()),
        active_voxels: Some(s.active_voxels),
        leaves: Some(s.leaves),
        active_tiles: Some(s.active_tiles),
        index_bbox: s.index_bbox.map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
        world_bbox: s.world_bbox.map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
        min: s.min_max.map(|m| Number::Scalar(m.0)),
        max: s.min_max.map(|m| Number::Scalar(m.1)),
        nan_voxels: Some(s.nan_voxels),
        infinite_voxels: Some(s.infinite_voxels),
        background: Some(grid.grid.tree.background()),
        memory_bytes: Some(s.memory_bytes),
        metadata: Some(metadata_of(grid)),
        ..empty(g)
    }
}
