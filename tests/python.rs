//! The Python package: the wheel built as users get it (`tools/python/build_wheel.sh`:
//! maturin, abi3 for CPython >= 3.11, manylinux_2_28), installed into a venv, and its pytest
//! suite (`python/tests`) run against this build's `gasvdb` binary: the same presets,
//! schema, files, summaries, refusals and descriptions as the command line.

mod common;

use std::process::Command;

use common::{Tool, interop_main, root};

/// Builds the wheel into `target/test-wheels`, installs it and runs pytest.
fn the_python_package_passes_its_tests() {
    let py = Tool::Wheel.path();
    let out = root().join("target/test-wheels");
    let o = Command::new("bash")
        .arg(root().join("tools/python/build_wheel.sh"))
        .arg(&out)
        .env("GASVDB_WHEEL_PYTHON", &py)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "build_wheel.sh: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let wheel = String::from_utf8_lossy(&o.stdout).trim().to_string();
    assert!(
        wheel.ends_with("-cp311-abi3-manylinux_2_28_x86_64.whl"),
        "an abi3 wheel for CPython >= 3.11: {wheel}"
    );
    let o = Command::new(&py)
        .args([
            "-m",
            "pip",
            "install",
            "-q",
            "--disable-pip-version-check",
            "--force-reinstall",
            "--no-deps",
        ])
        .arg(&wheel)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "pip: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // pytest's temporary folders in one of this test's own, removed when it passes.
    let base = std::env::temp_dir().join(format!("gasvdb-pytest-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let o = Command::new(&py)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "--basetemp"])
        .arg(&base)
        .arg(root().join("python/tests"))
        .env("GASVDB", env!("CARGO_BIN_EXE_gasvdb"))
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stdout);
    eprintln!("{report}");
    assert!(
        o.status.success(),
        "pytest failed:\n{report}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(report.contains(" passed"), "{report}");
    std::fs::remove_dir_all(&base).expect("pytest's folder");
    // The README's snippet, as typed, with the wheel just installed.
    let dir = common::temp_dir("readme-python");
    let snippet = common::readme_block("import gasvdb");
    std::fs::write(dir.join("snippet.py"), &snippet).unwrap();
    let o = Command::new(&py)
        .arg("snippet.py")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the README's Python snippet failed:\n{snippet}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in ["smoke.vdb", "fog.vdb", "bent.vdb"] {
        assert!(dir.join(f).is_file(), "the snippet wrote {f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[(
        "the_python_package_passes_its_tests",
        &[Tool::Wheel],
        the_python_package_passes_its_tests,
    )])
}
