//! NanoVDB files of our `.vdb` files ([`crate::nanovdb`]): every float and vector grid of
//! the file, with its name and class, in one `.nvdb`.

use std::path::Path;

use serde::Serialize;

use super::JobError;
use crate::atomic_file;
use crate::nanovdb::NanoGridBuffer;
use crate::nanovdb::{CLASS_FOG_VOLUME, CLASS_LEVEL_SET, CLASS_STAGGERED, CLASS_UNKNOWN};
use crate::vdb::{self, MetaValue, Metadata, VdbError};

/// What an export wrote.
#[derive(Clone, Debug, Serialize)]
pub struct NanoReport {
    /// The file written.
    pub output: String,
    /// Its grids, in order.
    pub grids: Vec<String>,
    /// Its bytes.
    pub bytes: u64,
    /// What the user should know about the file read (a grid that fails its digest).
    pub warnings: Vec<String>,
}

/// NanoVDB's `GridClass` of a grid's OpenVDB `class` metadata.
pub(super) fn class_of(meta: &Metadata) -> u32 {
    match meta.get(vdb::META_CLASS).and_then(MetaValue::as_str) {
        Some("fog volume") => CLASS_FOG_VOLUME,
        Some("level set") => CLASS_LEVEL_SET,
        Some("staggered") => CLASS_STAGGERED,
        _ => CLASS_UNKNOWN,
    }
}

/// Writes `output` (`.nvdb`) with every float and vector grid of the `.vdb` file `input`,
/// atomically, the output checked first; with `fp16` the float grids quantized to 16 bits
/// per leaf (NanoVDB's `Fp16`).
pub fn export_nanovdb(input: &Path, output: &Path, fp16: bool) -> Result<NanoReport, JobError> {
    super::check_outputs(
        &[(output, "the output")],
        &[
            (input.to_path_buf(), "the input".into()),
            (
                crate::schema::sidecar_path(input),
                "the input's sidecar".into(),
            ),
        ],
    )?;
    atomic_file::prepare(output, &atomic_file::WriteOptions::default()).map_err(|e| {
        JobError::Output {
            path: output.to_path_buf(),
            message: e.to_string(),
        }
    })?;
    let file = vdb::read_file(input).map_err(|source| JobError::Read {
        path: input.to_path_buf(),
        source,
    })?;
    let unsupported =
        |e: crate::nanovdb::NanoError| JobError::Invalid(format!("{}: {e}", input.display()));
    let mut grids = Vec::new();
    for g in &file.grids {
        if let Some(grid) = &g.grid {
            let make = if fp16 {
                NanoGridBuffer::fp16
            } else {
                NanoGridBuffer::float
            };
            grids.push(make(&g.name, class_of(&grid.metadata), &grid.grid).map_err(unsupported)?);
        } else if let Some(v) = &g.vector {
            grids.push(
                NanoGridBuffer::vec3(
                    &g.name,
                    class_of(&v.metadata),
                    &v.grid.tree,
                    &v.grid.transform,
                )
                .map_err(unsupported)?,
            );
        }
    }
    if grids.is_empty() {
        return Err(JobError::Invalid(format!(
            "{} holds no float or vector grid to write as NanoVDB",
            input.display()
        )));
    }
    let names: Vec<String> = grids.iter().map(|g| g.name().to_string()).collect();
    let bytes = crate::nanovdb::file_bytes(&grids);
    atomic_file::write_atomic(output, &bytes).map_err(|source| JobError::Write {
        path: output.to_path_buf(),
        source: VdbError::Io {
            path: output.to_path_buf(),
            source,
        },
    })?;
    Ok(NanoReport {
        output: output.display().to_string(),
        grids: names,
        bytes: bytes.len() as u64,
        warnings: super::seal_warnings(&file)
            .into_iter()
            .map(|w| format!("{}: {w}", input.display()))
            .collect(),
    })
}

/// True when `path` names a NanoVDB file (by its `.nvdb` extension).
pub fn is_nvdb(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("nvdb"))
}

/// The grids of the `.nvdb` file `path` as gasvdb's NanoVDB reader reads them (checksums
/// checked; the file's magic checked before the rest is read), with a warning for each grid
/// that had no checksum to check it by.
pub fn read_nanovdb_grids(
    path: &Path,
) -> Result<(Vec<crate::nanovdb::NanoGrid>, Vec<String>), JobError> {
    let bytes = super::read_input(
        path,
        "a .nvdb file read within the memory limit",
        Some(crate::nanovdb::FILE_HEAD),
    )?;
    let grids = crate::nanovdb::read_bytes(&bytes)
        .map_err(|e| JobError::Invalid(format!("{}: {e}", path.display())))?;
    let warnings: Vec<String> = grids
        .iter()
        .filter_map(|g| g.unverified_warning())
        .map(|w| format!("{}: {w}", path.display()))
        .collect();
    Ok((grids, warnings))
}

/// The float and vector grids of the `.nvdb` file `path` as a read `.vdb` file would hold
/// them (read by [`crate::nanovdb::read_bytes`], checksum checked), so that a render takes
/// either. NanoVDB keeps no metadata, so the grids carry only their class; shadow tables
/// (`shadow.*`) are left out: without their lights they cannot be reused, and a render
/// builds its own. With the file, a warning for each grid that had no checksum to check.
pub fn read_nanovdb_file(path: &Path) -> Result<(vdb::VdbFile, Vec<String>), JobError> {
    let (grids, warnings) = read_nanovdb_grids(path)?;
    let class = |c: u32| {
        let mut m = Metadata::new();
        let name = match c {
            CLASS_FOG_VOLUME => "fog volume",
            CLASS_LEVEL_SET => "level set",
            CLASS_STAGGERED => "staggered",
            _ => "unknown",
        };
        m.insert(vdb::META_CLASS, MetaValue::String(name.into()));
        m
    };
    let grids = grids
        .into_iter()
        .filter(|g| !g.name.starts_with(crate::schema::SHADOW_PREFIX))
        .map(|g| vdb::FileGrid {
            type_name: if g.grid.is_some() {
                "Tree_float_5_4_3"
            } else {
                "Tree_vec3s_5_4_3"
            }
            .into(),
            map_name: Some("ScaleTranslateMap".into()),
            grid: g.grid.map(|grid| vdb::VdbGrid {
                name: g.name.clone(),
                metadata: class(g.class),
                grid,
                storage: vdb::Storage::default(),
            }),
            vector: g.vector.map(|(tree, transform)| vdb::VdbGrid {
                name: g.name.clone(),
                metadata: class(g.class),
                grid: crate::grid::Grid { tree, transform },
                storage: vdb::Storage::default(),
            }),
            skipped: None,
            name: g.name,
        })
        .collect();
    let file = vdb::VdbFile {
        version: 0,
        library: (0, 0),
        uuid: String::new(),
        metadata: Metadata::new(),
        grids,
    };
    Ok((file, warnings))
}
