//! `gasvdb merge`: the parts of a sharded bake into the file one bake writes.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::{CliError, OutputArgs, output, with_threads};
use gasvdb::limits::human_bytes;
use gasvdb::pipeline::{self, MergeError};

/// Options of `gasvdb merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The part files (`gasvdb bake PRESET --shard K/N`), every K of one N once, in any order.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// Where to write the merged .vdb file (its shadow tables go into NAME.shadows.vdb, or
    /// into the file when the parts were baked with `--shadows-in-file`).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    #[command(flatten)]
    pub out: OutputArgs,
    /// Worker threads for the shadow tables and the writing, 1 to 256 [default: all
    /// cores]. The file is the same for any number.
    #[arg(long, value_name = "N", value_parser = super::parse_threads)]
    pub threads: Option<usize>,
}

/// Runs `gasvdb merge`.
pub fn run(args: &MergeArgs) -> Result<(), CliError> {
    let start = std::time::Instant::now();
    let write = args.out.writer(&args.output)?;
    let bar = args.out.bar("merging");
    let (baked, in_file) = with_threads(args.threads, || pipeline::merge_parts(&args.parts, &bar))?
        .map_err(|e| match e {
            MergeError::Bake(_) => CliError::failure(e.to_string()),
            _ => CliError::bad_input(e.to_string()),
        })?;
    super::frames::make_parent(&args.output)?;
    let size = with_threads(args.threads, || {
        super::bake::write_baked(&baked, &args.output, &write, in_file, &bar)
    })?
    .map_err(|e| CliError::failure(format!("writing {}: {e}", args.output.display())))?;
    bar.finish();
    let seconds = start.elapsed().as_secs_f64();
    if args.out.json {
        return output::json(&json!({
            "parts": args.parts.len(),
            "output": args.output.display().to_string(),
            "active_voxels": baked.density.grid.tree.active_voxel_count(),
            "leaves": baked.density.grid.tree.leaf_count(),
            "shadow_tables": baked.shadows.len(),
            "shadow_seconds": baked.shadow_seconds,
            "file_bytes": size,
            "seconds": seconds,
        }));
    }
    if !args.out.quiet {
        output::line(format!(
            "merged {} parts into {}: {} active voxels, {} shadow table{} in {:.2} s, {} in {:.2} s",
            args.parts.len(),
            args.output.display(),
            baked.density.grid.tree.active_voxel_count(),
            baked.shadows.len(),
            if baked.shadows.len() == 1 { "" } else { "s" },
            baked.shadow_seconds,
            human_bytes(size),
            seconds,
        ))?;
    }
    Ok(())
}
