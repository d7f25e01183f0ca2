//! `gasvdb info`: what is in a `.vdb` file, grid by grid, as text or JSON.

use std::path::PathBuf;

use clap::Args;

use super::{CliError, output};
use gasvdb::schema::META_PARAMETERS;
use gasvdb::vdb::{self, FileGrid, VdbError};

/// Options of `gasvdb info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The .vdb file to describe.
    pub file: PathBuf,
    /// Also print every metadata entry of each grid.
    #[arg(long)]
    pub metadata: bool,
    /// Print the description as JSON (every metadata entry included).
    #[arg(long)]
    pub json: bool,
}

/// Runs `gasvdb info`.
pub fn run(args: &InfoArgs) -> Result<(), CliError> {
    if args
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("nvdb"))
    {
        return run_nanovdb(args);
    }
    let file = vdb::read_file(&args.file).map_err(|e| match e {
        VdbError::Io { .. } => CliError::bad_input(e.to_string()),
        other => CliError::bad_input(format!("{}: {other}", args.file.display())),
    })?;
    let shown = args.file.display().to_string();
    let warnings: Vec<String> = gasvdb::pipeline::seal_warnings(&file)
        .into_iter()
        .map(|w| format!("{shown}: {w}"))
        .collect();
    output::warnings(&warnings);
    if args.json {
        let info = gasvdb::pipeline::describe_file(&args.file.display().to_string(), &file);
        return output::json(
            &serde_json::to_value(&info)
                .map_err(|e| CliError::failure(format!("writing JSON: {e}")))?,
        );
    }
    output::line(format!(
        "{}: format {}, library {}.{}, {} grid{}, uuid {}",
        args.file.display(),
        file.version,
        file.library.0,
        file.library.1,
        file.grids.len(),
        if file.grids.len() == 1 { "" } else { "s" },
        file.uuid
    ))?;
    for g in &file.grids {
        describe(args, g)?;
    }
    Ok(())
}

/// `grid NAME: TYPE, class CLASS, CODEC[, half floats]`.
fn header<V: gasvdb::grid::Value>(g: &FileGrid, grid: &gasvdb::vdb::VdbGrid<V>) -> String {
    format!(
        "grid {}: {}, class {}, {}{}",
        grid.name,
        g.type_name,
        grid.class().unwrap_or("unknown"),
        grid.storage.codec.description(true),
        if grid.storage.half {
            ", half floats"
        } else {
            ""
        }
    )
}

fn describe_vector(
    args: &InfoArgs,
    g: &FileGrid,
    grid: &gasvdb::vdb::VdbGrid<glam::Vec3>,
) -> Result<(), CliError> {
    let t = &grid.grid.tree;
    output::line(header(g, grid))?;
    let vs = grid.grid.transform.voxel_size();
    output::line(format!(
        "  transform: {}, voxel size ({}, {}, {})",
        g.map_name.as_deref().unwrap_or("?"),
        vs.x,
        vs.y,
        vs.z
    ))?;
    output::line(format!(
        "  active voxels: {}, leaves: {}, active tiles: {}",
        t.active_voxel_count(),
        t.leaf_count(),
        t.active_tile_count()
    ))?;
    if let Some((lo, hi)) = gasvdb::pipeline::vector_range(t) {
        output::line(format!("  vectors: min {lo}, max {hi} (component-wise)"))?;
    }
    for (key, value) in grid.metadata.iter() {
        if args.metadata || key.starts_with("gasvdb:") || key == "vector_type" {
            output::line(format!("  {key}: {value}"))?;
        }
    }
    Ok(())
}

fn describe(args: &InfoArgs, g: &FileGrid) -> Result<(), CliError> {
    if let Some(v) = &g.vector {
        return describe_vector(args, g, v);
    }
    let Some(grid) = &g.grid else {
        return output::line(format!(
            "grid {}: {} (not read: {})",
            g.name,
            g.type_name,
            g.skipped.as_deref().unwrap_or("")
        ));
    };
    let s = grid.grid.stats();
    let t = &grid.grid.transform;
    output::line(header(g, grid))?;
    let vs = t.voxel_size();
    let tr = t.translation();
    output::line(format!(
        "  transform: {}, voxel size ({}, {}, {}), translation ({}, {}, {})",
        g.map_name.as_deref().unwrap_or("?"),
        vs.x,
        vs.y,
        vs.z,
        tr.x,
        tr.y,
        tr.z
    ))?;
    output::line(format!(
        "  active voxels: {}, leaves: {}, active tiles: {}",
        s.active_voxels, s.leaves, s.active_tiles
    ))?;
    match (s.index_bbox, s.world_bbox) {
        (Some((lo, hi)), Some((wlo, whi))) => {
            output::line(format!(
                "  index bbox: ({}, {}, {}) .. ({}, {}, {})",
                lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
            ))?;
            output::line(format!(
                "  world bbox: ({:.6}, {:.6}, {:.6}) .. ({:.6}, {:.6}, {:.6})",
                wlo.x, wlo.y, wlo.z, whi.x, whi.y, whi.z
            ))?;
        }
        _ => output::line("  empty: no active voxels")?,
    }
    let background = grid.grid.tree.background();
    match s.min_max {
        Some((lo, hi)) => output::line(format!(
            "  values: min {lo}, max {hi}, background {background}"
        ))?,
        None if s.active_voxels > 0 => output::line(format!(
            "  values: no finite values, background {background}"
        ))?,
        None => {}
    }
    if s.nan_voxels > 0 || s.infinite_voxels > 0 {
        output::line(format!(
            "  non-finite values: {} NaN, {} infinite voxels",
            s.nan_voxels, s.infinite_voxels
        ))?;
    }
    output::line(format!("  memory: {} bytes", s.memory_bytes))?;
    for (key, value) in grid.metadata.iter() {
        let show = args.metadata || key.starts_with("gasvdb:") && key != META_PARAMETERS;
        if show {
            let text = value.to_string();
            let text = if args.metadata {
                text
            } else {
                text.lines().next().unwrap_or("").to_string()
            };
            output::line(format!("  {key}: {text}"))?;
        }
    }
    Ok(())
}

/// `gasvdb info FILE.nvdb`: each grid's type, class, active voxels, index box and voxel
/// size, read by gasvdb's own NanoVDB reader (checksum checked).
fn run_nanovdb(args: &InfoArgs) -> Result<(), CliError> {
    let (grids, unverified) = gasvdb::pipeline::read_nanovdb_grids(&args.file)?;
    output::warnings(&unverified);
    let rows: Vec<serde_json::Value> = grids
        .iter()
        .map(|g| {
            let (kind, bbox, voxel) = match (&g.grid, &g.vector) {
                (Some(grid), _) => (
                    "float",
                    grid.tree.active_bbox(),
                    grid.transform.voxel_size().to_array(),
                ),
                (None, Some((tree, transform))) => (
                    "vec3f",
                    tree.active_bbox(),
                    transform.voxel_size().to_array(),
                ),
                _ => ("?", None, [0.0; 3]),
            };
            serde_json::json!({
                "name": g.name,
                "type": kind,
                "class": g.class,
                "active_voxels": g.active_voxels,
                "index_bbox": bbox.map(|(a, b)| [a.to_array(), b.to_array()]),
                "voxel_size": voxel,
            })
        })
        .collect();
    if args.json {
        return output::json(&serde_json::json!({
            "file": args.file.display().to_string(),
            "format": "nanovdb",
            "grids": rows,
        }));
    }
    output::line(format!(
        "{}: NanoVDB, {} grid{}",
        args.file.display(),
        rows.len(),
        if rows.len() == 1 { "" } else { "s" }
    ))?;
    for r in &rows {
        output::line(format!(
            "grid {}: {}, class {}, active voxels {}, index bbox {}, voxel size {}",
            r["name"].as_str().unwrap_or_default(),
            r["type"].as_str().unwrap_or_default(),
            r["class"],
            r["active_voxels"],
            r["index_bbox"],
            r["voxel_size"]
        ))?;
    }
    Ok(())
}
