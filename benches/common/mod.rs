//! Shared helpers of the benchmarks.
#![allow(dead_code)]

/// `GASVDB_BENCH_QUICK=1`: every step at toy sizes, for the test that runs the benchmarks'
/// commands as docs/benchmarks.md types them (tests/snippets.rs); the figures then mean nothing.
pub fn quick() -> bool {
    std::env::var("GASVDB_BENCH_QUICK").is_ok_and(|v| v == "1")
}

/// The median of timings.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
