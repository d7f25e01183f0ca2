//! Shadow tables on gases no preset resembles ([`hostile_gas`]): 40 seeded cases, each
//! baked at its default and rendered with its tables and with traced shadows (same
//! samples and seed): the mean within 0.25 % and the 8×8-bin relative difference within
//! 0.5 % RMS, or within the traced renders' own floor (two seeds) where that is higher.
//! The same on seeded broad gases ([`hostile_gas::broad`]), whose smooth paths earn
//! coarse cells (`gasvdb::shadow::COARSE_CANDIDATES`): coarse tables, held to the same
//! bounds. In both, the sizing's estimate of the error (`bake --json`'s
//! `shadow_error_estimate`) is held to the measured one.

mod common;
#[path = "common/hostile_gas.rs"]
mod hostile_gas;

use common::{gasvdb_in, image_mean as mean, ok, temp_dir};
use gasvdb::prelude::*;

/// How many cases `.ci/run` checks (`cargo bench --bench hostile_gases` sweeps more seeds).
const CASES: u32 = 40;

fn render(path: &std::path::Path, shadows: ShadowMode, seed: u64) -> Image {
    render_job(path, shadows, seed).0
}

/// The render, and the sizing's estimate of its tables' error (`bake --json`'s
/// `shadow_error_estimate`), printed beside the measured one.
fn render_job(path: &std::path::Path, shadows: ShadowMode, seed: u64) -> (Image, Option<f32>) {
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
            let estimate = gasvdb::shadow::ShadowTable::combined_bias(&job.tables);
            (job.render(&()), estimate)
        }
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

#[test]
fn tables_agree_with_traced_shadows_on_hostile_gases() {
    let dir = temp_dir("hostile-gases");
    let mut failures = Vec::new();
    for n in 0..CASES {
        let case = hostile_gas::case(34, n);
        let path = dir.join(format!("{}.toml", case.name));
        std::fs::write(&path, &case.toml).expect("write");
        let (line, bad) = judge(&case.name, &path, None);
        println!("{line}");
        failures.extend(bad.then_some(line));
    }
    let _ = std::fs::remove_dir_all(&dir);
    all_agree(&failures, CASES, "hostile gases");
}

/// Fails with every case's line whose tables were off traced shadows.
fn all_agree(failures: &[String], cases: u32, what: &str) {
    assert!(
        failures.is_empty(),
        "{} of {cases} {what}: tables off traced shadows:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The agreement of one case's renders, its line, and whether it is outside the bounds;
/// among them the sizing's estimate of the error (the render's own, or `baked`, the bake's
/// `shadow_error_estimate`, for a file whose tables were read): of the render's sign and
/// within 2× of it where that is 0.05 % or more, and under the sizing's tolerance (0.1 %)
/// where it is less.
fn judge(name: &str, path: &std::path::Path, baked: Option<f64>) -> (String, bool) {
    let (table_image, estimate) = render_job(path, ShadowMode::Table, 0);
    let estimate = baked.or(estimate.map(f64::from));
    let traced_image = render(path, ShadowMode::Traced, 0);
    let (table, traced) = (mean(&table_image), mean(&traced_image));
    assert!(traced > 0.0, "{name}: black render");
    let off = table / traced - 1.0;
    let local = gasvdb::local_difference(&table_image, &traced_image).expect("same size");
    let mut line = format!(
        "{name}: mean {:+.3} %, 8×8 bins RMS {:.3} %",
        off * 100.0,
        local.rms * 100.0
    );
    let Some(estimate) = estimate else {
        panic!("{name}: the sizing gave no estimate");
    };
    line += &format!(", estimated {:+.3} %", estimate * 100.0);
    let estimated = if off.abs() >= 0.0005 {
        estimate * off > 0.0 && (0.5..=2.0).contains(&(estimate / off))
    } else {
        estimate.abs() <= 0.001
    };
    let mut floor = 0.0;
    if local.rms > 0.005 {
        let other = render(path, ShadowMode::Traced, 1);
        floor = gasvdb::local_difference(&other, &traced_image)
            .expect("same size")
            .rms;
        line += &format!(", traced floor {:.3} %", floor * 100.0);
    }
    (
        line,
        off.abs() > 0.0025 || local.rms > 0.005_f64.max(floor) || !estimated,
    )
}

#[test]
fn coarse_tables_agree_with_traced_shadows_on_broad_gases() {
    let dir = temp_dir("hostile-gases-coarse");
    let (mut failures, mut coarse) = (Vec::new(), 0);
    const BROAD_CASES: u32 = 10;
    for n in 0..BROAD_CASES {
        let case = hostile_gas::broad(36, n);
        let toml = &case.toml;
        let preset = dir.join(format!("{}.toml", case.name));
        std::fs::write(&preset, toml).expect("write");
        let vdb = format!("{}.vdb", case.name);
        let preset_arg = preset.to_str().expect("utf-8");
        let json = ok(&gasvdb_in(
            &dir,
            &["bake", preset_arg, "-o", &vdb, "-q", "--json"],
        ));
        let v: serde_json::Value = serde_json::from_str(&json).expect("json");
        let cells: Vec<f64> = v["shadow_cell_voxels_per_light"]
            .as_array()
            .expect("the tables' cells")
            .iter()
            .map(|c| c.as_f64().expect("a number"))
            .collect();
        // Coarse: a cell of 4 voxels or more (the fine search's coarsest is 2).
        coarse += cells.iter().filter(|&&c| c > 3.0).count();
        // The render reads the baked file and its sidecar: the tables as sized.
        let baked = v["shadow_error_estimate"].as_f64();
        let (line, bad) = judge(&case.name, &dir.join(&vdb), baked);
        let line = format!("{line}, cells {cells:.2?} voxels");
        println!("{line}");
        failures.extend(bad.then_some(line));
    }
    let _ = std::fs::remove_dir_all(&dir);
    all_agree(&failures, BROAD_CASES, "broad gases");
    // The test is of the coarse cells: some case must have them.
    assert!(
        coarse >= 3,
        "only {coarse} lights' tables had cells of 4 voxels or more"
    );
}
