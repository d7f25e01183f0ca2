//! The library owns its rules: a program that calls it gets the command line's refusals
//! and the command line's files.

use std::path::Path;
use std::process::Command;

use gasvdb::prelude::*;
use gasvdb::{DensityValues, JobError};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("gasvdb-library-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn steam() -> LoadedPreset {
    load_preset_with(
        "steam-teacup",
        &[Override::new("grid.resolution", "16", "test")],
    )
    .unwrap()
}

/// The message `gasvdb bake steam-teacup --resolution 16 ARGS` prints, without its prefix.
fn cli_refusal(args: &[&str]) -> String {
    let dir = temp("refusal");
    let o = gasvdb()
        .current_dir(&dir)
        .args(["bake", "steam-teacup", "--resolution", "16", "-q"])
        .args(args)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let e = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "{args:?}: nothing written"
    );
    std::fs::remove_dir_all(&dir).ok();
    e.strip_prefix("gasvdb: error: ").unwrap_or(&e).to_string()
}

#[test]
fn the_library_refuses_what_the_command_line_refuses_with_its_words() {
    let loaded = steam();
    let cases = [
        (
            BakeOptions {
                scale: 0.0,
                ..BakeOptions::default()
            },
            &["--scale", "0"][..],
        ),
        (
            BakeOptions {
                values: DensityValues::Scaled(-1.0),
                ..BakeOptions::default()
            },
            &["--density-scale", "-1"],
        ),
        (
            BakeOptions {
                cutoff: -1.0,
                ..BakeOptions::default()
            },
            &["--cutoff", "-1"],
        ),
    ];
    for (options, args) in cases {
        let library = match bake_preset(&loaded, &options, &()) {
            Err(e @ JobError::Option { .. }) => e.to_string(),
            Err(e) => panic!("{args:?}: not an option error: {e}"),
            Ok(_) => panic!("{args:?}: the library baked it"),
        };
        assert_eq!(library, cli_refusal(args), "{args:?}");
    }
    // NaN and ∞ are refused too (the command line cannot even spell them as numbers).
    for scale in [f32::NAN, f32::INFINITY, 1e7] {
        let options = BakeOptions {
            scale,
            ..BakeOptions::default()
        };
        assert!(
            matches!(
                bake_preset(&loaded, &options, &()),
                Err(JobError::Option {
                    option: "scale",
                    ..
                })
            ),
            "scale {scale}"
        );
    }
    // The bake's memory budget is the library's: a tiny limit refuses before any work.
    let options = BakeOptions {
        max_memory: 1000,
        ..BakeOptions::default()
    };
    match bake_preset(&loaded, &options, &()) {
        Err(JobError::Budget(e)) => {
            assert!(e.to_string().contains("memory limit of 1000 B"), "{e}")
        }
        other => panic!("{:?}", other.err()),
    }
}

/// The example program in `examples/library_rules.rs` prints the same three refusals.
#[test]
fn the_example_program_gets_the_refusals() {
    let profile = if cfg!(debug_assertions) {
        vec![]
    } else {
        vec!["--release"]
    };
    let o = Command::new(env!("CARGO"))
        .args(["run", "-q", "--example", "library_rules"])
        .args(&profile)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for (what, args) in [
        ("scale 0", &["--scale", "0"][..]),
        ("density scale -1", &["--density-scale", "-1"]),
        ("cutoff -1", &["--cutoff", "-1"]),
    ] {
        let want = format!("{what}: {}", cli_refusal(args));
        assert!(out.lines().any(|l| l == want), "no `{want}` in:\n{out}");
    }
}

#[test]
fn a_library_bake_with_the_defaults_is_the_command_lines_file() {
    let dir = temp("same-file");
    let lib = dir.join("lib.vdb");
    let (baked, written) = gasvdb::pipeline::bake_file(
        &steam(),
        &BakeOptions::default(),
        &lib,
        &Default::default(),
        &(),
    )
    .unwrap();
    assert!(written.sidecar_bytes.is_some() && !baked.shadows.is_empty());
    let cli = dir.join("cli.vdb");
    let o = gasvdb()
        .args(["bake", "steam-teacup", "--resolution", "16", "-q", "-o"])
        .arg(&cli)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let same = |a: &Path, b: &Path| std::fs::read(a).unwrap() == std::fs::read(b).unwrap();
    assert!(same(&lib, &cli), "the density files differ");
    assert!(
        same(&dir.join("lib.shadows.vdb"), &dir.join("cli.shadows.vdb")),
        "the sidecars differ"
    );
    std::fs::remove_dir_all(&dir).ok();
}
