//! The library enforces what the command line does: options out of range are refused with
//! the command line's own message, before any work. Prints one line per refusal:
//!
//!     cargo run --release --example library_rules

use gasvdb::DensityValues;
use gasvdb::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steam = load_preset_with(
        "steam-teacup",
        &[Override::new("grid.resolution", "16", "example")],
    )?;
    let cases = [
        (
            "scale 0",
            BakeOptions {
                scale: 0.0,
                ..BakeOptions::default()
            },
        ),
        (
            "density scale -1",
            BakeOptions {
                values: DensityValues::Scaled(-1.0),
                ..BakeOptions::default()
            },
        ),
        (
            "cutoff -1",
            BakeOptions {
                cutoff: -1.0,
                ..BakeOptions::default()
            },
        ),
    ];
    for (what, options) in cases {
        match bake_preset(&steam, &options, &()) {
            Ok(_) => println!("{what}: baked (not refused)"),
            Err(e) => println!("{what}: {e}"),
        }
    }
    Ok(())
}
