//! The Python package: the wheel built as users get it (`tools/python/build_wheel.sh`:
//! maturin, abi3 for CPython >= 3.11, manylinux_2_28), installed into a venv, and its pytest
//! suite (`python/tests`) run against this build's `gasvdb` binary: the same presets,
//! schema, files, summaries, refusals and descriptions as the command line.

mod common;

use std::process::Command;

use common::{Tool, interop_main, root};

/// Builds the wheel into `target/test-wheels`, installs it into the venv with pytest
/// (`Tool::Wheel`) and runs pytest.
fn the_python_package_passes_its_tests() {
    let py = Tool::Wheel.path();
    // Built as docs/python.md builds it, in the environment of a fresh home (as every wheel
    // build of the tests is: one build, shared, `common::in_fresh_home`).
    let home = common::temp_dir("wheel-home");
    let o = common::in_fresh_home(&home, "tools/python/build_wheel.sh target/test-wheels")
        .output()
        .unwrap();
    std::fs::remove_dir_all(&home).ok();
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

/// docs/python.md's install, as typed by a newcomer on a Debian without python3-venv: an
/// empty HOME, a plain PATH, no venv made beforehand (`common::in_fresh_home`). The wheel is
/// built (its tools in target/venv-build, made if missing), a venv made and the wheel
/// installed in it, and the page's Python snippet then runs in that venv, in a folder of its
/// own. Nothing is written into the repository's folder but `target/`.
fn the_install_runs_as_typed_in_a_fresh_home() {
    let dir = common::temp_dir("python-install");
    let home = dir.join("home");
    std::fs::create_dir_all(&home).unwrap();
    let block = common::readme_block("wheel=\"$(tools/python/build_wheel.sh)\"");
    let before = common::root_entries();
    let o = common::in_fresh_home(&home, &block).output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{block}\n{out}\n{err}");
    assert!(out.contains("steam-teacup"), "gasvdb.presets(): {out}");
    assert!(
        err.contains("no ensurepip"),
        "the venv was not made the way of a Debian without python3-venv: {err}"
    );
    assert_eq!(
        before,
        common::root_entries(),
        "the install wrote beside the README"
    );
    let py = home.join("gasvdb-env/bin/python");
    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    let snippet = common::readme_block("import gasvdb");
    std::fs::write(work.join("snippet.py"), &snippet).unwrap();
    let o = Command::new(&py)
        .arg("snippet.py")
        .current_dir(&work)
        .env("HOME", &home)
        .env_remove("GASVDB")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the page's snippet in the fresh venv:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(work.join("smoke.vdb").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[
        (
            "the_python_package_passes_its_tests",
            &[Tool::Wheel],
            the_python_package_passes_its_tests,
        ),
        (
            "the_install_runs_as_typed_in_a_fresh_home",
            &[Tool::Wheel],
            the_install_runs_as_typed_in_a_fresh_home,
        ),
    ])
}
