//! What a live preview's edit costs: every embedded preset baked at 64³ without tables (the
//! Blender extension's preview), first cold (its meshes' distances and sides not yet kept:
//! `gasvdb::geometry::SideMemo`) and then after an edit of its density (the kept sides
//! recalled), three rounds each, the median printed in milliseconds and as a ratio. The
//! meshes themselves are cached in both (the extension's process keeps them).
//!
//! ```sh
//! cargo bench --bench preview
//! ```

mod common;

use std::time::Instant;

use gasvdb::geometry::ENVELOPE_SIDES;
use gasvdb::pipeline::{self, BakeOptions};
use gasvdb::{Override, load_preset_with};

use common::{median, quick};

fn main() {
    let (rounds, resolution) = if quick() { (1, "16") } else { (3, "64") };
    for (name, _) in gasvdb::preset::EMBEDDED {
        let at = |density: &str| {
            let mut set = vec![Override::new("grid.resolution", resolution, "bench")];
            if !density.is_empty() {
                set.push(Override::new(density, "0.5", "bench"));
            }
            load_preset_with(name, &set).expect("embedded preset")
        };
        let first = at("");
        // The key the extension's latency check edits (tools/blender/try_gas_object.py).
        let model = first.preset.model.name();
        let density_key = match model {
            "smoke_column" => "model.smoke_column.density_scale".to_string(),
            _ => format!("model.{model}.max_density"),
        };
        let edited = at(&density_key);
        let options = BakeOptions {
            shadows: None,
            ..BakeOptions::default()
        };
        let (mut cold, mut warm) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            ENVELOPE_SIDES.forget();
            let start = Instant::now();
            pipeline::bake_preset(&first, &options, &()).expect("bake");
            cold.push(start.elapsed().as_secs_f64() * 1e3);
            let start = Instant::now();
            pipeline::bake_preset(&edited, &options, &()).expect("bake");
            warm.push(start.elapsed().as_secs_f64() * 1e3);
        }
        let (cold, warm) = (median(cold), median(warm));
        println!(
            "{name}: first preview {cold:.1} ms, an edit {warm:.1} ms, ratio {:.2}",
            warm / cold
        );
    }
}
