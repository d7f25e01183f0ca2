//! The view march converges (issue 44, item 1): on gases no preset resembles
//! ([`hostile_gas`]: thin dense sheets, dense puffs and cores, slabs under grazing suns),
//! the default render is within 0.25 % in the mean of its own render at a quarter of the
//! step (the same shadows: the tables, their traced lookups at the default shadow step),
//! or of the seed-to-seed noise of that render where the noise is larger. The step is
//! halved where a deep step would darken the gas (`gasvdb::render::MAX_STEP_DEPTH`).

mod common;
#[path = "common/hostile_gas.rs"]
mod hostile_gas;

use common::{image_mean as mean, temp_dir};
use gasvdb::prelude::*;

/// How many seeded gases are checked.
const CASES: u32 = 20;

/// The render of the preset `path` at `fraction` of its default step (shadows as at the
/// default), with jitter seed `seed`.
fn render(path: &std::path::Path, fraction: f32, seed: u64) -> Image {
    let options = RenderOptions {
        seed,
        ..RenderOptions::default()
    };
    let mut job = RenderJob::from_input(path.to_str().expect("utf-8"), &options)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let step = job.render.step.unwrap_or(job.voxel_size);
    job.render.shadow_step = Some(job.render.shadow_step.unwrap_or(step));
    job.render.step = Some(step * fraction);
    job.render(&())
}

#[test]
fn the_default_march_is_its_quarter_step_march_on_hostile_gases() {
    let dir = temp_dir("view-march");
    let mut failures = Vec::new();
    for n in 0..CASES {
        let case = hostile_gas::case(44, n);
        let path = dir.join(format!("{}.toml", case.name));
        std::fs::write(&path, &case.toml).expect("write");
        let default = mean(&render(&path, 1.0, 0));
        let fine = render(&path, 0.25, 0);
        let (fine_mean, other) = (mean(&fine), mean(&render(&path, 0.25, 1)));
        assert!(fine_mean > 0.0, "{}: black", case.name);
        let off = default / fine_mean - 1.0;
        let noise = (other / fine_mean - 1.0).abs();
        let line = format!(
            "{}: default / quarter step {:+.3} % (quarter-step seed noise {:.3} %)",
            case.name,
            off * 100.0,
            noise * 100.0
        );
        println!("{line}");
        if off.abs() > 0.0025_f64.max(2.0 * noise) {
            failures.push(line);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} of {CASES} gases: the default march is off its quarter-step march:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn halvings_bound_a_steps_depth() {
    use gasvdb::render::{MAX_HALVINGS, MAX_STEP_DEPTH, halvings};
    assert_eq!(halvings(0.0), 0);
    assert_eq!(halvings(MAX_STEP_DEPTH), 0);
    assert_eq!(
        halvings(f32::INFINITY),
        0,
        "an unknown bound keeps the step"
    );
    for depth in [0.3f32, 1.0, 2.5, 7.9, 16.0] {
        let k = halvings(depth);
        assert!(
            depth / 2f32.powi(k as i32) <= MAX_STEP_DEPTH * 1.0001,
            "{depth}: {k}"
        );
        assert!(
            depth / 2f32.powi(k as i32 - 1) > MAX_STEP_DEPTH,
            "{depth}: {k} is more than needed"
        );
    }
    assert_eq!(halvings(1e9), MAX_HALVINGS);
}
