//! Shadow tables against brute-force shadow marches, side by side in one run: the time to
//! build a table at 32³, 64³, 128³ and 256³ for a sun and for a point light inside the
//! volume, on the baked smoke-column and steam-teacup presets; the time of as many
//! per-point marches toward the light as the table stores points; and each table's error against fine marches.
//!
//! `cargo bench --bench shadow_tables` (both cores). Marches are timed on a sample of
//! points and scaled to the points the table stores, which
//! the output says.

use std::time::Instant;

use gasvdb::Drand48;
use gasvdb::pipeline::{self, BakeOptions};
use gasvdb::preset;
use gasvdb::shadow::{ShadowSource, ShadowTable, TableBuild, march_optical_path};
use gasvdb::{DensityField, GridField};
use gasvdb::{Light, LightShape};
use glam::Vec3;
use rayon::prelude::*;

const MARCH_SAMPLE: usize = 100_000;
const ACCURACY_POINTS: usize = 2000;

/// `GASVDB_BENCH_QUICK=1`: every step at toy sizes, for the test that runs the benchmarks'
/// commands as docs/benchmarks.md types them (tests/snippets.rs); the figures then mean nothing.
fn quick() -> bool {
    std::env::var("GASVDB_BENCH_QUICK").is_ok_and(|v| v == "1")
}

fn points(seed: i64, n: usize, lo: Vec3, size: Vec3) -> Vec<Vec3> {
    let mut r = Drand48::seeded(seed);
    (0..n)
        .map(|_| {
            lo + size
                * Vec3::new(
                    r.next_f64() as f32,
                    r.next_f64() as f32,
                    r.next_f64() as f32,
                )
        })
        .collect()
}

fn main() {
    let (march_sample, accuracy_points) = if quick() {
        (1000, 100)
    } else {
        (MARCH_SAMPLE, ACCURACY_POINTS)
    };
    let resolutions: &[u32] = if quick() { &[16] } else { &[32, 64, 128, 256] };
    println!(
        "{:<13} {:<5} {:>5} {:>10} {:>14} {:>8} {:>11} {:>11}",
        "preset", "light", "res", "table_s", "marches_s", "ratio", "mean_err", "max_err"
    );
    for name in ["smoke-column", "steam-teacup"] {
        let small = [preset::Override::new("grid.resolution", "32", "quick")];
        let loaded = preset::load_with(name, if quick() { &small[..] } else { &[] })
            .expect("embedded preset");
        let baked = pipeline::bake_preset(&loaded, &BakeOptions::default(), &()).expect("bake");
        let grid = &baked.density.grid;
        let field = GridField::new(grid);
        let b = field.bounds();
        let sun = gasvdb::scene::light(&loaded.preset.lights[0]);
        let bulb = Light {
            name: "bulb".into(),
            shape: LightShape::Point {
                position: b.center(),
            },
            intensity: Vec3::ONE,
        };
        let sample = points(1, march_sample, b.min, b.size());
        let check = points(2, accuracy_points, b.min, b.size());
        for light in [sun, bulb] {
            // Fine marches as the reference for accuracy.
            let reference: Vec<f32> = check
                .par_iter()
                .map_init(
                    || field.sampler(),
                    |s, p| {
                        march_optical_path(s, field.occupancy(), &b, *p, &light, field.step() / 8.0)
                    },
                )
                .collect();
            // Per-point marches at the tables' own sampling step (half a voxel).
            let t0 = Instant::now();
            let sum: f32 = sample
                .par_iter()
                .map_init(
                    || field.sampler(),
                    |s, p| {
                        march_optical_path(s, field.occupancy(), &b, *p, &light, field.step() / 2.0)
                    },
                )
                .sum();
            let per_march = t0.elapsed().as_secs_f64() / march_sample as f64;
            std::hint::black_box(sum);
            for &res in resolutions {
                let t0 = Instant::now();
                let table =
                    ShadowTable::build(&field, &light, &TableBuild::fixed(res, ShadowSource::Grid));
                let table_s = t0.elapsed().as_secs_f64();
                let marches_s = per_march * table.stored_points() as f64;
                let (mut sum, mut worst) = (0.0f32, 0.0f32);
                for (p, want) in check.iter().zip(&reference) {
                    // Where the table holds no value a render traces the ray.
                    let e = (table.optical_path(*p).unwrap_or(*want) - want).abs();
                    sum += e;
                    worst = worst.max(e);
                }
                println!(
                    "{:<13} {:<5} {:>4}³ {:>10.3} {:>13.2}* {:>7.1}× {:>11.6} {:>11.6}",
                    name,
                    light.kind_name(),
                    res,
                    table_s,
                    marches_s,
                    marches_s / table_s,
                    sum / accuracy_points as f32,
                    worst
                );
            }
        }
    }
    println!(
        "* {march_sample} marches timed, scaled to res³ points; errors against marches at 1/8 voxel from {accuracy_points} random points in the density's bounds"
    );
}
