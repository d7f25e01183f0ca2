//! What glowing costs: for each glowing preset (its frame 6, at its own resolution), the
//! bake with every grid against the density alone (`--grids density`: the flame,
//! temperature and colour grids' share), and the render with emission against
//! `--no-emission` (the eight blackbody lookups per sample in the flame). Timed side by
//! side in one run, three rounds each, the median printed as seconds and as a ratio.
//!
//! ```sh
//! cargo bench --bench glow
//! ```

mod common;

use std::time::Instant;

use gasvdb::pipeline::{self, BakeOptions, GridSet};
use gasvdb::{Override, RenderJob, RenderOptions, load_preset_with};

use common::{median, quick};

fn main() {
    let rounds = if quick() { 1 } else { 3 };
    for preset in ["fire-column", "candle", "coloured-fog"] {
        let small: Vec<Override> = if quick() {
            [
                ("grid.resolution", "32"),
                ("camera.width", "24"),
                ("camera.height", "32"),
            ]
            .map(|(k, v)| Override::new(k, v, "quick"))
            .to_vec()
        } else {
            Vec::new()
        };
        let loaded = load_preset_with(preset, &small).expect("embedded preset");
        let frame = loaded.preset.emission.as_ref().map(|_| 6);
        let density_only = GridSet::parse(&["density"]).expect("names");
        let (mut all, mut alone) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            for (grids, times) in [(GridSet::ALL, &mut all), (density_only, &mut alone)] {
                let options = BakeOptions {
                    shadows: None,
                    frame,
                    grids,
                    ..BakeOptions::default()
                };
                let start = Instant::now();
                pipeline::bake_preset(&loaded, &options, &()).expect("bake");
                times.push(start.elapsed().as_secs_f64());
            }
        }
        let (all, alone) = (median(all), median(alone));
        println!(
            "{preset}: bake with its glow grids {all:.3} s, density alone {alone:.3} s, ratio {:.2}",
            all / alone
        );
        let (mut on, mut off) = (Vec::new(), Vec::new());
        for no_emission in [false, true] {
            let options = RenderOptions {
                frame,
                no_emission,
                overrides: small.clone(),
                ..RenderOptions::default()
            };
            let job = RenderJob::from_input(preset, &options).expect("job");
            for _ in 0..rounds {
                let start = Instant::now();
                job.render(&());
                let t = start.elapsed().as_secs_f64();
                if no_emission { off.push(t) } else { on.push(t) }
            }
        }
        let (on, off) = (median(on), median(off));
        println!(
            "{preset}: render with emission {on:.3} s, --no-emission {off:.3} s, ratio {:.2}",
            on / off
        );
    }
}
