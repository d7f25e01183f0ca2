//! Bakes the steam of Figure 7.3 into a `.vdb` file and renders that file to a PNG, with
//! the library alone:
//!
//!     cargo run --release --example bake_and_render -- [OUT_DIR]

use std::path::PathBuf;

use gasvdb::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&dir)?;

    // A preset with two of its keys set as a command line would set them.
    let steam = load_preset_with(
        "steam-teacup",
        &[
            Override::new("grid.resolution", "96", "example"),
            Override::new("render.shadow_resolution", "48", "example"),
        ],
    )?;
    // The command line's defaults: render-ready values (σt = τ·ρ) and the shadow tables
    // in a sidecar, so this is the file `gasvdb bake steam-teacup` would write.
    let baked = bake_preset(&steam, &BakeOptions::default(), &())?;
    let vdb = dir.join("steam.vdb");
    let written = baked.write(&vdb, &Default::default(), &())?;
    println!(
        "baked {} active voxels into {} ({} bytes, sidecar {:?} bytes)",
        baked.report.active_voxels,
        vdb.display(),
        written.bytes,
        written.sidecar_bytes
    );

    // Render the file back: its stored preset gives the camera and lights, its tables the
    // shadows.
    let options = RenderOptions {
        overrides: vec![
            Override::new("camera.width", "320", "example"),
            Override::new("camera.height", "240", "example"),
        ],
        ..RenderOptions::default()
    };
    let job = RenderJob::from_input(&vdb.to_string_lossy(), &options)?;
    let image = job.render(&());
    let png = dir.join("steam.png");
    std::fs::write(&png, image.to_png(0.0)?)?;
    println!(
        "rendered {}×{} to {}",
        image.width,
        image.height,
        png.display()
    );
    Ok(())
}
