//! The noise kernels' instruction sets give the same files: every path this CPU runs
//! (forced with `GASVDB_SIMD`), on one thread and on two, bakes every model — stills and a
//! frame, with shadow tables — to the same bytes. (The kernels' values against the
//! per-point form are the noise module's own tests; the bake's against the model at every
//! voxel, `bake::tests::skipped_blocks_hold_no_density`.)

use std::path::Path;
use std::process::Command;

/// One preset of each model and shape, and a frame of each motion.
const CASES: &[(&str, Option<&str>)] = &[
    ("basic-gas-pow2", None),
    ("basic-gas-sine", None),
    ("patchy-fog", None),
    ("steam-teacup", Some("4-4")),
    ("smoke-column", None),
    ("smoke-column", Some("7-7")),
    ("fog-knot", None),
    ("smoke-path", Some("3-3")),
];

const PATHS: &[&str] = &["scalar", "avx2", "avx512"];

/// Bakes `name` into `dir` on `path` with `threads`; the files written, by name, and the
/// path the bake reported running on.
fn bake(
    dir: &Path,
    name: &str,
    frames: Option<&str>,
    path: &str,
    threads: &str,
) -> (Vec<(String, Vec<u8>)>, String) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let out = if frames.is_some() {
        format!("{name}.####.vdb")
    } else {
        format!("{name}.vdb")
    };
    let mut c = Command::new(env!("CARGO_BIN_EXE_gasvdb"));
    c.current_dir(dir)
        .env("GASVDB_SIMD", path)
        .args([
            "bake",
            name,
            "-o",
            &out,
            "--resolution",
            "48",
            "--shadow-resolution",
            "24",
        ])
        .args(["--threads", threads, "--json", "-q"]);
    if let Some(f) = frames {
        c.args(["--frames", f]);
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{name} {path}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let ran = stdout
        .split("\"simd\": \"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .unwrap_or_default()
        .to_string();
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    (files, ran)
}

/// Whether this CPU runs `path` (a bake asked for a path it cannot run falls back).
fn runs(path: &str) -> bool {
    gasvdb::noise::Simd::from_name(path).is_some_and(|s| s.available())
}

#[test]
fn every_simd_path_and_thread_count_bakes_the_same_bytes() {
    let root = std::env::temp_dir().join(format!("gasvdb-simd-{}", std::process::id()));
    let paths: Vec<&str> = PATHS.iter().copied().filter(|p| runs(p)).collect();
    for &(name, frames) in CASES {
        let (reference, ran) = bake(&root.join("ref"), name, frames, "scalar", "1");
        assert_eq!(ran, "scalar", "{name}: GASVDB_SIMD=scalar ran {ran}");
        assert!(!reference.is_empty());
        for &path in &paths {
            for threads in ["1", "2"] {
                let (files, ran) = bake(&root.join(path), name, frames, path, threads);
                assert_eq!(ran, path, "{name}: GASVDB_SIMD={path} ran {ran}");
                let names =
                    |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
                assert_eq!(names(&files), names(&reference), "{name} {path}");
                for ((n, a), (_, b)) in files.iter().zip(&reference) {
                    assert!(
                        a == b,
                        "{name} {frames:?}: {n} differs on {path} with {threads} threads"
                    );
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&root);
}
