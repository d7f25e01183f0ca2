//! The bake's rate against a SIMD noise library's, side by side in one run on one thread:
//! `simdnoise` 3.1.6's `fbm_3d` (7 octaves, its runtime-dispatched widest path) filling a
//! 256³ block, and gasvdb's bake of the dense 7-octave cube of basic_gas at 256³
//! (`tools/bench/cube.toml`: pixel size 0.01, 4 lattice cells across), written
//! nowhere; then the bake on each instruction set this CPU runs. Best of five each.
//!
//! `cargo bench --bench peer_noise` prints `name  M voxels/s` lines and the ratio
//! (`tools/bench/speed.sh` reads them).

use std::time::Instant;

use gasvdb::noise::{Simd, force_simd};
use gasvdb::pipeline::{self, BakeOptions};
use gasvdb::preset::{self, Override};

/// The block's side (256), and the runs of each rate (5); fewer when quick.
fn sizes() -> (usize, usize) {
    if quick() { (32, 1) } else { (256, 5) }
}

/// `GASVDB_BENCH_QUICK=1`: every step at toy sizes, for the test that runs the benchmarks'
/// commands as docs/benchmarks.md types them (tests/snippets.rs); the figures then mean nothing.
fn quick() -> bool {
    std::env::var("GASVDB_BENCH_QUICK").is_ok_and(|v| v == "1")
}

/// The benchmark cube (`tools/bench/speed.sh` bakes and renders it too).
const CUBE: &str = include_str!("../tools/bench/cube.toml");

/// The best rate of `runs` runs of `f`, which returns the voxels it made and the seconds
/// they took.
fn best(mut f: impl FnMut() -> (u64, f64)) -> f64 {
    (0..sizes().1)
        .map(|_| {
            let (voxels, seconds) = f();
            voxels as f64 / seconds / 1e6
        })
        .fold(0.0, f64::max)
}

fn main() {
    let n = sizes().0;
    let simdnoise = best(|| {
        let start = Instant::now();
        let (values, _, _) = simdnoise::NoiseBuilder::fbm_3d(n, n, n)
            .with_octaves(7)
            .with_freq(0.02)
            .generate();
        let seconds = start.elapsed().as_secs_f64();
        std::hint::black_box(&values);
        (values.len() as u64, seconds)
    });
    println!("simdnoise_fbm_3d_7_octaves  {simdnoise:.1} M voxels/s");
    let dir = std::env::temp_dir().join(format!("gasvdb-peer-noise-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let path = dir.join("cube.toml");
    std::fs::write(&path, CUBE).expect("cube preset");
    let resolution = Override::new("grid.resolution", n.to_string(), "benches/peer_noise.rs");
    let loaded =
        preset::load_with(path.to_str().expect("utf-8 path"), &[resolution]).expect("cube preset");
    let options = BakeOptions {
        shadows: None,
        ..Default::default()
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let rate = |simd: Simd| {
        force_simd(simd).expect("a path this CPU runs");
        one.install(|| {
            best(|| {
                let baked = pipeline::bake_preset(&loaded, &options, &()).expect("bake");
                (baked.report.evaluated_voxels, baked.report.seconds)
            })
        })
    };
    let widest = Simd::detected();
    let ours = rate(widest);
    println!(
        "gasvdb_bake_cube_1_thread  {ours:.1} M voxels/s ({})",
        widest.name()
    );
    for simd in Simd::ALL
        .into_iter()
        .filter(|s| s.available() && *s != widest)
    {
        println!(
            "gasvdb_bake_cube_1_thread_{}  {:.1} M voxels/s",
            simd.name(),
            rate(simd)
        );
    }
    println!("ratio_gasvdb_over_simdnoise  {:.2}", ours / simdnoise);
    std::fs::remove_dir_all(&dir).ok();
}
