//! Evaluations per second on one core: noise, turbulence (pixel size 0.01, 7 octaves) and
//! each gas model. Run with `cargo bench --bench noise_and_models`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gasvdb::Drand48;
use gasvdb::noise::{NoiseLattice, Turbulence, turbulence};
use gasvdb::preset;
use glam::Vec3;

/// Points to evaluate per iteration.
const BATCH: usize = 4096;

fn points(bounds_min: Vec3, bounds_max: Vec3) -> Vec<Vec3> {
    let mut r = Drand48::seeded(7);
    (0..BATCH)
        .map(|_| {
            let t = Vec3::new(
                r.next_f64() as f32,
                r.next_f64() as f32,
                r.next_f64() as f32,
            );
            bounds_min + (bounds_max - bounds_min) * t
        })
        .collect()
}

fn noise_benches(c: &mut Criterion) {
    let lattice = NoiseLattice::ebert();
    let pts = points(Vec3::splat(-20.0), Vec3::splat(20.0));
    let turb = Turbulence::new(lattice.clone(), 0.01);
    let mut g = c.benchmark_group("noise");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("calc_noise", |b| {
        b.iter(|| {
            pts.iter()
                .map(|p| lattice.noise(black_box(*p)))
                .sum::<f32>()
        })
    });
    g.bench_function("fast_noise", |b| {
        b.iter(|| {
            pts.iter()
                .map(|p| lattice.fast_noise(black_box(*p)))
                .sum::<f32>()
        })
    });
    g.bench_function("turbulence_0.01", |b| {
        b.iter(|| {
            pts.iter()
                .map(|p| turbulence(&lattice, black_box(*p), 0.01))
                .sum::<f32>()
        })
    });
    g.bench_function("fast_turbulence_0.01", |b| {
        b.iter(|| pts.iter().map(|p| turb.fast(black_box(*p))).sum::<f32>())
    });
    g.finish();
}

fn model_benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("model");
    g.throughput(Throughput::Elements(BATCH as u64));
    for name in [
        "basic-gas-pow2",
        "basic-gas-sine",
        "patchy-fog",
        "steam-teacup",
        "smoke-column",
    ] {
        let Ok(loaded) = preset::load(name) else {
            continue;
        };
        let p = &loaded.preset;
        // Pixel size 0.01 in noise space, the turbulence of the noise benchmark.
        let Ok(sampling) = p.sampling(None) else {
            continue;
        };
        let sampling = gasvdb::preset::Sampling {
            pixel_size: 0.01,
            ..sampling
        };
        let Ok(gas) = gasvdb::scene::gas_object(p, &sampling) else {
            continue;
        };
        let b = gas.bounds();
        let pts = points(b.min, b.max);
        g.bench_function(name, |bench| {
            bench.iter(|| pts.iter().map(|p| gas.density(black_box(*p))).sum::<f32>())
        });
    }
    g.finish();
}

/// `GASVDB_BENCH_QUICK=1`: every step at toy sizes, for the test that runs the benchmarks'
/// commands as docs/benchmarks.md types them (tests/snippets.rs); the figures then mean nothing.
fn quick() -> bool {
    std::env::var("GASVDB_BENCH_QUICK").is_ok_and(|v| v == "1")
}

/// Criterion's defaults, or a glance when quick.
fn config() -> Criterion {
    if quick() {
        Criterion::default()
            .sample_size(10)
            .warm_up_time(std::time::Duration::from_millis(1))
            .measurement_time(std::time::Duration::from_millis(10))
    } else {
        Criterion::default()
    }
}

criterion_group! {
    name = benches;
    config = config();
    targets = noise_benches, model_benches
}
criterion_main!(benches);
