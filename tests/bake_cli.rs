//! `gasvdb bake` and `gasvdb info` as a user runs them.

mod common;

use std::process::{Command, Output, Stdio};
use std::time::Duration;

use common::*;

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn output(cmd: &mut Command) -> Output {
    cmd.output().expect("gasvdb runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn same_file_for_one_and_two_threads() {
    let dir = temp_dir("determinism");
    for preset in ["steam-teacup", "smoke-column"] {
        let mut files = Vec::new();
        for threads in ["1", "2"] {
            let path = dir.join(format!("{preset}-{threads}.vdb"));
            let o = output(
                gasvdb()
                    .args([
                        "bake",
                        preset,
                        "--resolution",
                        "80",
                        "--quiet",
                        "--threads",
                        threads,
                        "-o",
                    ])
                    .arg(&path),
            );
            assert!(o.status.success(), "{}", text(&o.stderr));
            files.push(std::fs::read(&path).unwrap());
        }
        assert!(files[0].len() > 1000);
        assert!(
            files[0] == files[1],
            "{preset}: 1 and 2 threads wrote different files"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bake_writes_the_default_file_with_a_summary_and_info_reads_it() {
    let dir = temp_dir("default-out");
    let o = output(gasvdb().current_dir(&dir).args([
        "bake",
        "steam-teacup",
        "--resolution",
        "48",
        "--compression",
        "blosc",
    ]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let summary = text(&o.stdout);
    for word in [
        "active voxels",
        "leaves",
        "tiles",
        " s,",
        "voxels/s",
        "file",
        "grid memory",
    ] {
        assert!(summary.contains(word), "summary lacks `{word}`: {summary}");
    }
    assert!(
        text(&o.stderr).is_empty(),
        "no progress bar when stderr is not a terminal"
    );
    let file = dir.join("steam-teacup.vdb");
    let o = output(gasvdb().arg("info").arg(&file));
    assert!(o.status.success());
    let info = text(&o.stdout);
    for word in [
        "grid density",
        // σt = τ·ρ exceeds 1: not a fog volume any more.
        "class unknown",
        "blosc + active values",
        "UniformScaleMap",
        "active voxels",
        "index bbox",
        "world bbox",
        "min",
        "memory",
        "gasvdb:preset: steam-teacup",
    ] {
        assert!(info.contains(word), "info lacks `{word}`: {info}");
    }
    let o = output(
        gasvdb()
            .args([
                "bake",
                "steam-teacup",
                "--resolution",
                "16",
                "--quiet",
                "-o",
            ])
            .arg(dir.join("q.vdb")),
    );
    assert!(o.status.success() && o.stdout.is_empty() && o.stderr.is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn write_failures_are_clear_and_leave_nothing_behind() {
    let bake = |extra: &[&str]| {
        output(
            gasvdb()
                .args([
                    "bake",
                    "steam-teacup",
                    "--resolution",
                    "16",
                    "--quiet",
                    "-o",
                    "/dev/full",
                ])
                .args(extra),
        )
    };
    // A device gets no sidecar beside it: refused before any work, saying what to do.
    let o = bake(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("not a regular file")
            && text(&o.stderr).contains("--shadows-in-file"),
        "{}",
        text(&o.stderr)
    );
    // With the tables in the stream, the device's own error comes through.
    let o = bake(&["--shadows-in-file"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("/dev/full") && text(&o.stderr).contains("No space left"),
        "{}",
        text(&o.stderr)
    );
    assert!(
        !std::path::Path::new("/dev/full.shadows.vdb").exists(),
        "no sidecar is written into the system's device folder"
    );
}

#[test]
fn every_output_folder_is_made_before_the_work() {
    let dir = temp_dir("nodir");
    for (args, made) in [
        (
            vec![
                "bake",
                "steam-teacup",
                "--resolution",
                "16",
                "-o",
                "a/b/s.vdb",
            ],
            "a/b/s.vdb",
        ),
        (
            vec![
                "render",
                "steam-teacup",
                "--resolution",
                "16",
                "--width",
                "8",
                "--height",
                "6",
                "-o",
                "c/s.png",
            ],
            "c/s.png",
        ),
        (
            vec!["export", "obj", "steam-teacup", "-o", "d/cup.obj"],
            "d/cup.mtl",
        ),
        (
            vec![
                "export",
                "mitsuba",
                "steam-teacup",
                "--resolution",
                "16",
                "-o",
                "e/m",
            ],
            "e/m/scene.xml",
        ),
    ] {
        let o = output(gasvdb().current_dir(&dir).args(&args));
        assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
        assert!(dir.join(made).exists(), "{args:?} made {made}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_interrupted_bake_keeps_the_previous_file() {
    let dir = temp_dir("interrupt");
    let path = dir.join("gas.vdb");
    let o = output(
        gasvdb()
            .args([
                "bake",
                "steam-teacup",
                "--resolution",
                "24",
                "--quiet",
                "-o",
            ])
            .arg(&path),
    );
    assert!(o.status.success());
    let before = std::fs::read(&path).unwrap();
    let mut child = gasvdb()
        .args([
            "bake",
            "patchy-fog",
            "--resolution",
            "2000",
            "--max-memory",
            "64G",
            "--quiet",
            "-o",
        ])
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(400));
    // Still baking when killed (not refused up front by the memory budget).
    assert!(
        child.try_wait().unwrap().is_none(),
        "the bake ended before the kill"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    // The file and its shadow sidecar, no temporary.
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(dir.join("gas.shadows.vdb").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_options_and_inputs_exit_2() {
    for args in [
        &["bake", "steam-teacup", "--resolution", "0"][..],
        &["bake", "steam-teacup", "--voxel-size", "-1"],
        &[
            "bake",
            "steam-teacup",
            "--voxel-size",
            "0.1",
            "--resolution",
            "8",
        ],
        &["bake", "steam-teacup", "--compression", "lzma"],
        &["bake", "steam-teacup", "--threads", "0"],
        &["bake", "steam-teacup", "--shadow-resolution", "1"],
        &["bake", "steam-teacup", "--shadow-resolution", "2000"],
        &[
            "bake",
            "steam-teacup",
            "--voxel-size",
            "0.00001",
            "-o",
            "/dev/null",
        ],
        &["bake", "no-such-preset"],
        &["info", "/no/such/file.vdb"],
    ] {
        let o = output(gasvdb().args(args));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(!text(&o.stderr).is_empty());
    }
    let dir = temp_dir("garbage");
    let junk = dir.join("junk.vdb");
    std::fs::write(&junk, b"this is not a vdb file at all, just some text").unwrap();
    let o = output(gasvdb().arg("info").arg(&junk));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("junk.vdb") && text(&o.stderr).contains("byte 0"),
        "{}",
        text(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_explains_bake_and_info_options() {
    let o = output(gasvdb().args(["bake", "--help"]));
    let h = text(&o.stdout);
    for opt in [
        "--output",
        "--voxel-size",
        "--resolution",
        "--pixel-size",
        "--cutoff",
        "--compression",
        "--half",
        "--threads",
        "--quiet",
    ] {
        assert!(h.contains(opt), "bake --help lacks {opt}");
    }
    let o = output(gasvdb().args(["info", "--help"]));
    assert!(text(&o.stdout).contains("--metadata"));
}

#[test]
fn up_z_permutes_the_grid_and_records_it() {
    let dir = temp_dir("upz");
    let (y, z) = (dir.join("y.vdb"), dir.join("z.vdb"));
    for (path, up) in [(&y, "y"), (&z, "z")] {
        let o = output(
            gasvdb()
                .args([
                    "bake",
                    "smoke-column",
                    "--resolution",
                    "96",
                    "-q",
                    "--up",
                    up,
                    "-o",
                ])
                .arg(path),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let info = text(&output(gasvdb().arg("info").arg(&z)).stdout);
    assert!(
        info.contains("gasvdb:up: z") && info.contains("UniformScaleTranslateMap"),
        "{info}"
    );
    let fy = gasvdb::vdb::read_file(&y).unwrap();
    let fz = gasvdb::vdb::read_file(&z).unwrap();
    assert_eq!(fz.grids.len(), 1, "no shadow tables in a Z-up file");
    let (gy, gz) = (
        &fy.grid("density").unwrap().grid,
        &fz.grid("density").unwrap().grid,
    );
    assert_eq!(gy.tree.active_voxel_count(), gz.tree.active_voxel_count());
    // Every voxel at world (x, y, z) in the Y-up file is at (x, −z, y) in the Z-up one.
    let mut acc = gz.tree.accessor();
    let mut checked = 0;
    gy.tree.visit_leaves(&mut |l| {
        l.for_each_active(|ijk, v| {
            let w = gy.transform.index_to_world(ijk.as_dvec3());
            let q = gz
                .transform
                .world_to_index(glam::DVec3::new(w.x, -w.z, w.y))
                .round()
                .as_ivec3();
            assert_eq!(acc.get(q), v);
            checked += 1;
        })
    });
    assert!(checked > 100);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn compare_and_export_commands() {
    let dir = temp_dir("compare");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    for (p, tau) in [(&a, "30"), (&b, "40")] {
        let o = output(
            gasvdb()
                .args([
                    "render",
                    "smoke-column",
                    "--width",
                    "32",
                    "--height",
                    "24",
                    "-q",
                    "--extinction",
                    tau,
                    "-o",
                ])
                .arg(p),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let o = output(
        gasvdb()
            .arg("compare")
            .arg(&a)
            .arg(&a)
            .arg("--min-psnr")
            .arg("60"),
    );
    assert!(o.status.success() && text(&o.stdout).contains("4x4 bins"));
    assert!(
        text(&o.stdout).contains("8x8 bins, relative luminance difference: RMS 0.000 %"),
        "{}",
        text(&o.stdout)
    );
    let o = output(
        gasvdb()
            .arg("compare")
            .arg(&a)
            .arg(&b)
            .arg("--min-psnr")
            .arg("60")
            .arg("--diff")
            .arg(dir.join("d.png")),
    );
    assert_eq!(o.status.code(), Some(1), "a missed threshold exits 1");
    assert!(dir.join("d.png").exists());
    let o = output(gasvdb().arg("compare").arg(&a).arg(dir.join("missing.exr")));
    assert_eq!(o.status.code(), Some(2));
    let o = output(
        gasvdb()
            .args([
                "export",
                "mitsuba",
                "smoke-column",
                "--resolution",
                "48",
                "-o",
            ])
            .arg(dir.join("mi")),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let xml = std::fs::read_to_string(dir.join("mi/scene.xml")).unwrap();
    for want in [
        "volpath",
        "max_depth\" value=\"2\"",
        "gridvolume",
        "density.vol",
        "directional",
        "heterogeneous",
        "null",
    ] {
        assert!(xml.contains(want), "scene.xml lacks {want}");
    }
    assert_eq!(
        &std::fs::read(dir.join("mi/density.vol")).unwrap()[..4],
        b"VOL\x03"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn default_files_hold_the_extinction_and_render_as_raw_ones() {
    let dir = std::env::temp_dir().join(format!("gasvdb-render-ready-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bake = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        let o = output(
            gasvdb()
                .args(["bake", "steam-teacup", "--resolution", "48", "-q", "-o"])
                .arg(&path)
                .args(extra),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        gasvdb::vdb::read_file(&path).unwrap()
    };
    let ready = bake("ready.vdb", &[]);
    let raw = bake("raw.vdb", &["--raw-density"]);
    let scaled = bake("scaled.vdb", &["--density-scale", "3"]);
    let (r, w, k) = (
        ready.grid("density").unwrap(),
        raw.grid("density").unwrap(),
        scaled.grid("density").unwrap(),
    );
    let max = |g: &gasvdb::vdb::VdbGrid| g.grid.stats().min_max.unwrap().1;
    let tau = gasvdb::preset::load("steam-teacup")
        .unwrap()
        .preset
        .render
        .extinction;
    assert!(
        (max(r) - tau * max(w)).abs() <= 1e-5 * max(r),
        "{} vs {}",
        max(r),
        max(w)
    );
    assert!((max(k) - 3.0 * max(w)).abs() <= 1e-5 * max(k));
    assert_eq!(r.class(), Some("unknown"));
    assert_eq!(w.class(), Some("fog volume"));
    let meta = |g: &gasvdb::vdb::VdbGrid, key: &str| g.metadata.get(key).map(|v| v.to_string());
    assert_eq!(
        meta(r, "gasvdb:density_units").as_deref(),
        Some("extinction per world unit")
    );
    assert_eq!(
        meta(r, "gasvdb:density_scale").as_deref(),
        Some(tau.to_string().as_str())
    );
    assert_eq!(
        meta(w, "gasvdb:density_units").as_deref(),
        Some("model density")
    );
    // The shadow tables are the same: they hold ∫ρ ds whatever the density's units. They
    // live in the sidecar.
    let tables = |name: &str| {
        let f = gasvdb::vdb::read_file(&dir.join(name)).unwrap();
        let mut g = f.grid("shadow.key").unwrap().clone();
        g.metadata = Default::default();
        let mut out = Vec::new();
        g.grid
            .tree
            .visit_leaves(&mut |l| out.extend(l.values.iter().map(|v| v.to_bits())));
        out
    };
    assert_eq!(tables("ready.shadows.vdb"), tables("raw.shadows.vdb"));
    // Old (raw) and new files render the same.
    let render = |name: &str| {
        let out = dir.join(format!("{name}.exr"));
        let o = output(
            gasvdb()
                .arg("render")
                .arg(dir.join(name))
                .args(["--width", "80", "--height", "60", "-q", "-o"])
                .arg(&out),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        gasvdb::render::Image::from_exr(&std::fs::read(out).unwrap()).unwrap()
    };
    let (a, b, c) = (render("ready.vdb"), render("raw.vdb"), render("scaled.vdb"));
    for other in [&b, &c] {
        let d = gasvdb::compare(&a, other).unwrap();
        assert!(d.psnr > 100.0, "{d:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn shadow_tables_live_in_a_sidecar_that_render_uses() {
    let dir = std::env::temp_dir().join(format!("gasvdb-sidecar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bake = |name: &str, extra: &[&str]| {
        let o = output(
            gasvdb()
                .args(["bake", "steam-teacup", "--resolution", "40", "-q", "-o"])
                .arg(dir.join(name))
                .args(extra),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
    };
    let names = |name: &str| -> Vec<String> {
        gasvdb::vdb::read_file(&dir.join(name))
            .unwrap()
            .grids
            .iter()
            .map(|g| g.name.clone())
            .collect()
    };
    bake("s.vdb", &[]);
    assert_eq!(names("s.vdb"), ["density"]);
    assert_eq!(names("s.shadows.vdb"), ["shadow.key", "shadow.fill"]);
    bake("one.vdb", &["--shadows-in-file"]);
    assert_eq!(names("one.vdb"), ["density", "shadow.key", "shadow.fill"]);
    assert!(!dir.join("one.shadows.vdb").exists());
    let render = |name: &str| -> serde_json::Value {
        let o = output(
            gasvdb()
                .arg("render")
                .arg(dir.join(name))
                .args(["--width", "40", "--height", "30", "--json", "-o"])
                .arg(dir.join(format!("{name}.png"))),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    assert_eq!(render("s.vdb")["shadow_tables_read"], 2);
    assert_eq!(render("one.vdb")["shadow_tables_read"], 2);
    assert_eq!(
        std::fs::read(dir.join("s.vdb.png")).unwrap(),
        std::fs::read(dir.join("one.vdb.png")).unwrap()
    );
    // A sidecar of another bake of that name is not used.
    bake("other.vdb", &["--set", "model.steam.exponent=3"]);
    std::fs::copy(dir.join("other.shadows.vdb"), dir.join("s.shadows.vdb")).unwrap();
    let v = render("s.vdb");
    assert_eq!(v["shadow_tables_read"], 0);
    assert!(v["warnings"].to_string().contains("another bake"), "{v}");
    // A bake without tables removes the old sidecar.
    bake("s.vdb", &["--no-shadows"]);
    assert!(!dir.join("s.shadows.vdb").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_scaled_bake_is_in_file_units_and_renders_as_the_unscaled() {
    let dir = std::env::temp_dir().join(format!("gasvdb-scale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bake = |name: &str, extra: &[&str]| {
        let o = output(
            gasvdb()
                .args(["bake", "smoke-column", "--resolution", "64", "-q", "-o"])
                .arg(dir.join(name))
                .args(extra),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        gasvdb::vdb::read_file(&dir.join(name.replace('#', "2"))).unwrap()
    };
    let one = bake("one.#.vdb", &["--frames", "2"]);
    let tenth = bake("tenth.#.vdb", &["--frames", "2", "--scale", "0.1"]);
    let (a, b) = (one.grid("density").unwrap(), tenth.grid("density").unwrap());
    let vs = |g: &gasvdb::vdb::VdbGrid| g.grid.transform.voxel_size().x;
    assert!((vs(b) - 0.1 * vs(a)).abs() < 1e-6 * vs(a));
    let max = |g: &gasvdb::vdb::VdbGrid| g.grid.stats().min_max.unwrap().1;
    // Extinction per file unit: ten times per world unit.
    assert!(
        (max(b) - 10.0 * max(a)).abs() < 1e-4 * max(b),
        "{} vs {}",
        max(b),
        max(a)
    );
    assert_eq!(
        b.metadata
            .get("gasvdb:scale")
            .map(|v| v.to_string())
            .as_deref(),
        Some("0.1")
    );
    let vel = |f: &gasvdb::vdb::VdbFile| {
        let g = f.grids.iter().find_map(|g| g.vector.as_ref()).unwrap();
        let mut v = glam::Vec3::ZERO;
        g.grid
            .tree
            .visit_leaves(&mut |l| l.for_each_active(|_, x| v = x));
        v
    };
    assert!((vel(&tenth) - 0.1 * vel(&one)).length() < 1e-6);
    // gasvdb undoes the scale: both render alike.
    let render = |name: &str| {
        let out = dir.join(format!("{name}.exr"));
        let o = output(
            gasvdb()
                .arg("render")
                .arg(dir.join(name))
                .args(["--width", "60", "--height", "80", "-q", "-o"])
                .arg(&out),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        gasvdb::render::Image::from_exr(&std::fs::read(out).unwrap()).unwrap()
    };
    let d = gasvdb::compare(&render("one.2.vdb"), &render("tenth.2.vdb")).unwrap();
    assert!(d.psnr > 60.0, "{d:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `info --json` gives importers the facts they need in the file's own units and axes, so
/// that no tool repeats gasvdb's defaults: τ per file unit, the factor from values to σt,
/// lights and camera scaled and turned as the grid was.
#[test]
fn info_reports_the_facts_importers_need() {
    let dir = temp_dir("facts");
    let facts = |args: &[&str]| -> serde_json::Value {
        let path = dir.join("f.vdb");
        let o = output(
            gasvdb()
                .args(["bake", "smoke-column", "--resolution", "16", "-q", "-o"])
                .arg(&path)
                .args(args),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        let o = output(gasvdb().args(["info", "--json"]).arg(&path));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["grids"][0]["gasvdb"].clone()
    };
    let plain = facts(&[]);
    let tau = plain["extinction"].as_f64().unwrap();
    assert!(
        tau > 0.0 && plain["value_to_extinction"].as_f64().unwrap() == 1.0,
        "{plain}"
    );
    assert_eq!(plain["up"], "y");
    let raw = facts(&["--raw-density"]);
    assert!(
        (raw["value_to_extinction"].as_f64().unwrap() - tau).abs() < 1e-4 * tau,
        "{raw}"
    );
    let z = facts(&["--up", "z", "--scale", "0.1"]);
    assert_eq!(z["up"], "z");
    assert!(
        (z["extinction"].as_f64().unwrap() - tau * 10.0).abs() < 1e-3 * tau,
        "{z}"
    );
    let p = plain["camera"]["position"].as_array().unwrap();
    let q = z["camera"]["position"].as_array().unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    // (x, y, z) → 0.1 · (x, −z, y)
    assert!((f(&q[0]) - 0.1 * f(&p[0])).abs() < 1e-6);
    assert!((f(&q[1]) + 0.1 * f(&p[2])).abs() < 1e-6);
    assert!((f(&q[2]) - 0.1 * f(&p[1])).abs() < 1e-6);
    assert_eq!(plain["lights"].as_array().map(Vec::len), Some(1), "{plain}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `export usd` refuses what it cannot point a stage at, with exit status 2 and a way out,
/// and leaves no stage behind; `bake --usd` checks its stage's path before baking.
#[test]
fn export_usd_refuses_missing_frames_and_presets() {
    let dir = std::env::temp_dir().join(format!("gasvdb-usd-refusals-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (input, says) in [
        ("none.####.vdb", "no frame of"),
        ("steam-teacup", "bake the preset first"),
    ] {
        let o = output(
            gasvdb()
                .current_dir(&dir)
                .args(["export", "usd", input, "-o", "s.usda"]),
        );
        assert_eq!(o.status.code(), Some(2), "{input}");
        assert!(
            text(&o.stderr).contains(says),
            "{input}: {}",
            text(&o.stderr)
        );
        assert!(!dir.join("s.usda").exists());
    }
    std::fs::create_dir_all(dir.join("taken.usda")).unwrap();
    let o = output(gasvdb().current_dir(&dir).args([
        "bake",
        "steam-teacup",
        "--resolution",
        "16",
        "--no-shadows",
        "-o",
        "t.vdb",
        "--usd",
        "taken.usda",
    ]));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        !dir.join("t.vdb").exists(),
        "baked before the stage's path was checked"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `bake --format nanovdb` writes one `.nvdb` (density, a frame's `vel`, the tables) whose
/// grids hold, value for value, what the `.vdb` bake of the same frame holds.
#[test]
fn a_nanovdb_bake_holds_the_vdb_bakes_values() {
    let dir = std::env::temp_dir().join(format!("gasvdb-nvdb-bake-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let common = [
        "bake",
        "smoke-column",
        "--resolution",
        "40",
        "--shadow-resolution",
        "12",
        "--frames",
        "5-5",
        "-q",
    ];
    for (format, out) in [("vdb", "s.####.vdb"), ("nanovdb", "s.####.nvdb")] {
        let o = output(
            gasvdb()
                .current_dir(&dir)
                .args(common)
                .args(["--format", format, "-o", out]),
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let nano =
        gasvdb::nanovdb::read_bytes(&std::fs::read(dir.join("s.0005.nvdb")).unwrap()).unwrap();
    let names: Vec<&str> = nano.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(names, ["density", "vel", "shadow.key"]);
    let vdb = gasvdb::vdb::read_file(&dir.join("s.0005.vdb")).unwrap();
    let ours = &vdb.grid("density").unwrap().grid;
    let theirs = nano[0].grid.as_ref().unwrap();
    let mut a = Vec::new();
    ours.tree
        .visit_leaves(&mut |l| l.for_each_active(|ijk, v| a.push((ijk.to_array(), v.to_bits()))));
    let mut b = Vec::new();
    theirs
        .tree
        .visit_leaves(&mut |l| l.for_each_active(|ijk, v| b.push((ijk.to_array(), v.to_bits()))));
    assert!(!a.is_empty());
    assert_eq!(a, b);
    assert_eq!(nano[1].active_voxels, ours.tree.active_voxel_count());
    assert_eq!(theirs.transform.voxel_size(), ours.transform.voxel_size());
    // It renders (a default view: NanoVDB keeps no preset), the gas covering part of the
    // picture.
    let o = output(gasvdb().current_dir(&dir).args([
        "render",
        "s.0005.nvdb",
        "--width",
        "48",
        "--height",
        "36",
        "-q",
        "-o",
        "n.exr",
    ]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let image = gasvdb::Image::from_exr(&std::fs::read(dir.join("n.exr")).unwrap()).unwrap();
    let lit = (0..image.height)
        .flat_map(|y| (0..image.width).map(move |x| (x, y)))
        .filter(|&(x, y)| image.pixel(x, y)[3] > 0.01)
        .count();
    assert!(lit > 20, "{lit} lit pixels");
    // NanoVDB's own validator passes every grid of it (CI has the tool: required there).
    match Command::new("nanovdb_validate")
        .arg("-v")
        .arg(dir.join("s.0005.nvdb"))
        .output()
    {
        Ok(v) => {
            let report = text(&v.stdout);
            assert!(
                v.status.success() && report.matches(": passed").count() == nano.len(),
                "{report}"
            );
        }
        Err(e) => assert!(
            std::env::var_os("GASVDB_REQUIRE_INTEROP").is_none(),
            "nanovdb_validate: {e}"
        ),
    }
    std::fs::remove_dir_all(&dir).ok();
}
