//! `gasvdb info`: what is in a `.vdb` file, grid by grid.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::{CliError, stdout_error};
use crate::vdb::{self, VdbError};

/// Options of `gasvdb info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The .vdb file to describe.
    pub file: PathBuf,
    /// Also print every metadata entry of each grid.
    #[arg(long)]
    pub metadata: bool,
}

/// Runs `gasvdb info`.
pub fn run(args: &InfoArgs) -> Result<(), CliError> {
    let file = vdb::read_file(&args.file).map_err(|e| match e {
        VdbError::Io { .. } => CliError::bad_input(e.to_string()),
        other => CliError::bad_input(format!("{}: {other}", args.file.display())),
    })?;
    let mut out = std::io::stdout().lock();
    let mut w = |s: String| writeln!(out, "{s}").map_err(stdout_error);
    w(format!(
        "{}: format {}, library {}.{}, {} grid(s), uuid {}",
        args.file.display(),
        file.version,
        file.library.0,
        file.library.1,
        file.grids.len(),
        file.uuid
    ))?;
    for g in &file.grids {
        let Some(grid) = &g.grid else {
            w(format!(
                "grid {}: {} (not read: {})",
                g.name,
                g.type_name,
                g.skipped.as_deref().unwrap_or("")
            ))?;
            continue;
        };
        let s = grid.grid.stats();
        let t = &grid.grid.transform;
        w(format!(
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
        ))?;
        let vs = t.voxel_size();
        let tr = t.translation();
        w(format!(
            "  transform: {}, voxel size ({}, {}, {}), translation ({}, {}, {})",
            g.map_name.as_deref().unwrap_or("?"),
            vs.x,
            vs.y,
            vs.z,
            tr.x,
            tr.y,
            tr.z
        ))?;
        w(format!(
            "  active voxels: {}, leaves: {}, active tiles: {}",
            s.active_voxels, s.leaves, s.active_tiles
        ))?;
        match (s.index_bbox, s.world_bbox) {
            (Some((lo, hi)), Some((wlo, whi))) => {
                w(format!(
                    "  index bbox: ({}, {}, {}) .. ({}, {}, {})",
                    lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
                ))?;
                w(format!(
                    "  world bbox: ({:.6}, {:.6}, {:.6}) .. ({:.6}, {:.6}, {:.6})",
                    wlo.x, wlo.y, wlo.z, whi.x, whi.y, whi.z
                ))?;
            }
            _ => w("  empty: no active voxels".to_string())?,
        }
        if let Some((lo, hi)) = s.min_max {
            w(format!(
                "  values: min {lo}, max {hi}, background {}",
                grid.grid.tree.background()
            ))?;
        }
        w(format!("  memory: {} bytes", s.memory_bytes))?;
        for (key, value) in grid.metadata.iter() {
            let show = args.metadata
                || key.starts_with("gasvdb:") && key != crate::pipeline::META_PARAMETERS;
            if show {
                let text = value.to_string();
                let text = if args.metadata {
                    text
                } else {
                    text.lines().next().unwrap_or("").to_string()
                };
                w(format!("  {key}: {text}"))?;
            }
        }
    }
    Ok(())
}
