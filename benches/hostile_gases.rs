//! The longer sweep of `tests/hostile_gases.rs`: more seeds of the hostile-gas generator,
//! each case rendered with its shadow tables and with traced shadows (same samples and
//! seed), printing per seed how many cases are outside 0.25 % in the mean or 0.5 % in the
//! 8×8-bin RMS (or the traced floor), the worst of each, and the time of each mode.
//!
//! ```sh
//! cargo bench --bench hostile_gases              # seeds 1 to 5
//! HOSTILE_SEEDS=20 cargo bench --bench hostile_gases
//! ```

#[path = "../tests/common/hostile_gas.rs"]
mod hostile_gas;

use std::time::Instant;

use gasvdb::prelude::*;

fn mean(i: &Image) -> f64 {
    let s: f64 = i.rgba.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum();
    s / (3 * i.rgba.len()) as f64
}

fn render(path: &str, shadows: ShadowMode, seed: u64) -> (Image, f64) {
    let options = RenderOptions {
        shadows,
        seed,
        ..RenderOptions::default()
    };
    let start = Instant::now();
    let image = match RenderJob::from_input(path, &options) {
        Ok(job) => job.render(&()),
        Err(e) => panic!("{path}: {e}"),
    };
    (image, start.elapsed().as_secs_f64())
}

fn main() {
    let seeds: u64 = std::env::var("HOSTILE_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let dir = std::env::temp_dir().join(format!("gasvdb-bench-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    for seed in 1..=seeds {
        let (mut outside, mut worst_mean, mut worst_rms) = (0, 0.0f64, 0.0f64);
        let (mut t_table, mut t_traced) = (0.0, 0.0);
        for n in 0..40 {
            let case = hostile_gas::case(seed, n);
            let path = dir.join(format!("{}.toml", case.name));
            std::fs::write(&path, &case.toml).expect("write");
            let path = path.to_str().expect("utf-8").to_string();
            let (a, ta) = render(&path, ShadowMode::Table, 0);
            let (b, tb) = render(&path, ShadowMode::Traced, 0);
            t_table += ta;
            t_traced += tb;
            let off = mean(&a) / mean(&b).max(1e-30) - 1.0;
            let rms = gasvdb::local_difference(&a, &b).expect("same size").rms;
            let floor = if rms > 0.005 {
                let (c, _) = render(&path, ShadowMode::Traced, 1);
                gasvdb::local_difference(&c, &b).expect("same size").rms
            } else {
                0.0
            };
            if off.abs() > 0.0025 || rms > 0.005_f64.max(floor) {
                outside += 1;
                println!(
                    "  seed {seed} {}: mean {:+.3} %, RMS {:.3} % (floor {:.3} %)",
                    case.name,
                    off * 100.0,
                    rms * 100.0,
                    floor * 100.0
                );
            }
            worst_mean = worst_mean.max(off.abs());
            worst_rms = worst_rms.max(rms);
        }
        println!(
            "seed {seed}: {outside} of 40 outside; worst |mean| {:.3} %, worst 8x8 RMS {:.3} %; tables {t_table:.1} s, traced {t_traced:.1} s ({:.2}x)",
            worst_mean * 100.0,
            worst_rms * 100.0,
            t_traced / t_table.max(1e-9)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
