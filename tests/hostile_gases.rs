//! Shadow tables on gases no preset resembles ([`hostile_gas`]): 40 seeded cases, each
//! baked at its default and rendered with its tables and with traced shadows (same
//! samples and seed): the mean within 0.25 % and the 8×8-bin relative difference within
//! 0.5 % RMS, or within the traced renders' own floor (two seeds) where that is higher.

mod common;
#[path = "common/hostile_gas.rs"]
mod hostile_gas;

use common::temp_dir;
use gasvdb::prelude::*;

/// How many cases `.ci/run` checks (`cargo bench --bench hostile_gases` sweeps more seeds).
const CASES: u32 = 40;

fn render(path: &std::path::Path, shadows: ShadowMode, seed: u64) -> Image {
    let options = RenderOptions {
        shadows,
        seed,
        ..RenderOptions::default()
    };
    match RenderJob::from_input(path.to_str().expect("utf-8"), &options) {
        Ok(job) => {
            assert!(
                job.warnings.is_empty(),
                "{}: {:?}",
                path.display(),
                job.warnings
            );
            job.render(&())
        }
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

fn mean(i: &Image) -> f64 {
    let s: f64 = i.rgba.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum();
    s / (3 * i.rgba.len()) as f64
}

#[test]
fn tables_agree_with_traced_shadows_on_hostile_gases() {
    let dir = temp_dir("hostile-gases");
    let mut failures = Vec::new();
    for n in 0..CASES {
        let case = hostile_gas::case(34, n);
        let path = dir.join(format!("{}.toml", case.name));
        std::fs::write(&path, &case.toml).expect("write");
        let table_image = render(&path, ShadowMode::Table, 0);
        let traced_image = render(&path, ShadowMode::Traced, 0);
        let (table, traced) = (mean(&table_image), mean(&traced_image));
        assert!(traced > 0.0, "{}: black render\n{}", case.name, case.toml);
        let off = table / traced - 1.0;
        let local = gasvdb::local_difference(&table_image, &traced_image).expect("same size");
        let mut line = format!(
            "{}: mean {:+.3} %, 8×8 bins RMS {:.3} %",
            case.name,
            off * 100.0,
            local.rms * 100.0,
        );
        let mut floor = 0.0;
        if local.rms > 0.005 {
            let other = render(&path, ShadowMode::Traced, 1);
            floor = gasvdb::local_difference(&other, &traced_image)
                .expect("same size")
                .rms;
            line += &format!(", traced floor {:.3} %", floor * 100.0);
        }
        println!("{line}");
        if off.abs() > 0.0025 || local.rms > 0.005_f64.max(floor) {
            failures.push(line);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} of {CASES} hostile gases: tables off traced shadows:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
