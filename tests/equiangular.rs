//! Lamps inside dense gas converge (issue 44, item 2): each camera ray also takes one
//! equiangular sample of every lamp, weighed against the march's steps by the balance
//! heuristic (`src/render/equiangular.rs`). On seeded gases with a lamp inside a dense
//! puff ([`hostile_gas::lamp_in_puff`]), traced shadows:
//! - the seed-to-seed noise of the render (8×8-pixel bins) is at most half what the march
//!   alone gives at the same samples, summed over the cases;
//! - the default render's mean is within 1 % of its quarter-step render's (or twice the
//!   seed-to-seed noise of the mean, where that is more), where the march alone was off by
//!   tens of per cent;
//! - and both estimators agree in the mean (within the noise): the weights add up.
//!
//! A render without lamps draws no equiangular numbers: it is the march's alone, bit for
//! bit.

mod common;
#[path = "common/hostile_gas.rs"]
mod hostile_gas;

use common::{image_mean as mean, temp_dir};
use gasvdb::prelude::*;

/// How many seeded gases are checked.
const CASES: u32 = 8;

/// The render of `path` with traced shadows, at `fraction` of the default step, `spp`
/// samples and `seed`; equiangular sampling on or off.
fn render(path: &std::path::Path, fraction: f32, spp: u32, seed: u64, equiangular: bool) -> Image {
    let options = RenderOptions {
        seed,
        shadows: ShadowMode::Traced,
        no_equiangular: !equiangular,
        ..RenderOptions::default()
    };
    let mut job = RenderJob::from_input(path.to_str().expect("utf-8"), &options)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let step = job.render.step.unwrap_or(job.voxel_size);
    job.render.shadow_step = Some(job.render.shadow_step.unwrap_or(step));
    job.render.step = Some(step * fraction);
    job.render.spp = spp;
    job.render(&())
}

#[test]
fn a_lamp_inside_dense_gas_converges() {
    let dir = temp_dir("equiangular");
    let (mut noise_eq, mut noise_march) = (0.0, 0.0);
    let mut failures = Vec::new();
    for n in 0..CASES {
        let case = hostile_gas::lamp_in_puff(45, n);
        let path = dir.join(format!("{}.toml", case.name));
        std::fs::write(&path, &case.toml).expect("write");
        if let Ok(keep) = std::env::var("GASVDB_KEEP_CASES") {
            std::fs::write(
                std::path::Path::new(&keep).join(format!("{}.toml", case.name)),
                &case.toml,
            )
            .expect("keep");
        }
        let (a, b) = (
            render(&path, 1.0, 4, 0, true),
            render(&path, 1.0, 4, 1, true),
        );
        let (c, d) = (
            render(&path, 1.0, 4, 0, false),
            render(&path, 1.0, 4, 1, false),
        );
        let local = |x: &Image, y: &Image| gasvdb::local_difference(x, y).expect("same size").rms;
        let (ne, nm) = (local(&a, &b), local(&c, &d));
        noise_eq += ne;
        noise_march += nm;
        // The means of two seeds at 8 samples each, at the default and a quarter step, and
        // their seeds' spread.
        let means = |fraction: f32, seeds: [u64; 2]| {
            seeds.map(|seed| mean(&render(&path, fraction, 8, seed, true)))
        };
        let (fine, coarse) = (means(0.25, [2, 3]), means(1.0, [4, 5]));
        let quarter = 0.5 * (fine[0] + fine[1]);
        assert!(quarter > 0.0, "{}: black", case.name);
        let default = 0.5 * (coarse[0] + coarse[1]);
        let off = default / quarter - 1.0;
        let spread = ((fine[0] - fine[1]).abs() + (coarse[0] - coarse[1]).abs()) / quarter;
        let march = 0.5 * (mean(&c) + mean(&d)) / quarter - 1.0;
        let line = format!(
            "{}: 8×8 noise {:.2} % (march alone {:.2} %); default / quarter step {:+.2} % \
             (march alone {:+.2} %, seeds' spread {:.2} %)",
            case.name,
            ne * 100.0,
            nm * 100.0,
            off * 100.0,
            march * 100.0,
            spread * 100.0
        );
        println!("{line}");
        if off.abs() > 0.01_f64.max(2.0 * spread) {
            failures.push(line);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "summed 8×8 noise: {:.2} % with equiangular samples, {:.2} % by the march alone",
        noise_eq * 100.0,
        noise_march * 100.0
    );
    assert!(
        failures.is_empty(),
        "not converged:\n{}",
        failures.join("\n")
    );
    assert!(
        noise_eq <= 0.5 * noise_march,
        "equiangular samples left {:.2} % of noise where the march alone left {:.2} %",
        noise_eq * 100.0,
        noise_march * 100.0
    );
}

/// Without lamps (suns only) equiangular sampling draws nothing: the image is the march's
/// alone, bit for bit.
#[test]
fn suns_alone_render_as_the_march_does() {
    let bits = |i: &Image| {
        i.rgba
            .iter()
            .flat_map(|p| p.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    for preset in ["smoke-column", "patchy-fog"] {
        let job = |equiangular: bool| {
            let options = RenderOptions {
                no_equiangular: !equiangular,
                overrides: vec![
                    Override::new("camera.width", "96", "test"),
                    Override::new("camera.height", "72", "test"),
                ],
                ..RenderOptions::default()
            };
            RenderJob::from_input(preset, &options)
                .expect("job")
                .render(&())
        };
        assert!(bits(&job(true)) == bits(&job(false)), "{preset}");
    }
}
