//! Every input ends in a result or a clear error (exit 2, the key and the allowed range
//! named), in bounded time and memory: the reproducers of issue 10, each a named test, and
//! seeded mutations of the presets and of command-line values.
//!
//! Commands run under a 1 GiB address-space limit (`prlimit`, where it exists) and a
//! watchdog of 60 s that only guards against hangs: these are not timings.

mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use gasvdb::Drand48;
use gasvdb::preset::{self, EMBEDDED, Override};

const WATCHDOG: Duration = Duration::from_secs(60);
const MEMORY_LIMIT: u64 = 1 << 30;

fn scratch(name: &str) -> common::Scratch {
    common::Scratch::new("robust", name)
}

/// Runs gasvdb with `args` in `dir`, limited in memory, killed by the watchdog.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    common::gasvdb_limited(dir, args, MEMORY_LIMIT, WATCHDOG)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit 2 and a message holding each of `words`.
fn refused(o: &Output, words: &[&str]) {
    let e = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected exit 2, got {:?}: {e}",
        o.status
    );
    assert!(!e.contains("panicked"), "{e}");
    for w in words {
        assert!(e.contains(w), "`{w}` missing from: {e}");
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// The steam-teacup preset with `from` replaced by `to`.
fn steam_with(from: &str, to: &str) -> String {
    let s = preset::embedded("steam-teacup").unwrap();
    assert!(s.contains(from), "{from}");
    s.replacen(from, to, 1)
}

const BASIC: &str = "[model.basic_gas]\n[object]\nbounds_min = [-1.0, -1.0, -1.0]\nbounds_max = [1.0, 1.0, 1.0]\n[grid]\nresolution = 16\n[[light]]\nname = \"s\"\ntype = \"sun\"\ndirection = [0.0, -1.0, 0.0]\n";

#[test]
fn teacup_with_a_radius_whose_wall_exceeds_the_height() {
    let d = scratch("teacup");
    let f = write(
        &d,
        "cup.toml",
        &steam_with("radius = 0.6\n", "radius = 12\n"),
    );
    refused(
        &run_in(&d, &["bake", &f, "-o", "x.vdb", "-q"]),
        &["surface[0].radius", "wall"],
    );
    refused(
        &run_in(
            &d,
            &["render", &f, "-o", "x.png", "--width", "8", "--height", "6"],
        ),
        &["surface[0].radius"],
    );
}

#[test]
fn steam_far_from_the_origin_with_a_point_light() {
    let d = scratch("far");
    let text = "[model.steam]\ncenter = [10000000.5, 10000000.0, 10000000.5]\nradius = 0.5\n[object]\nbounds_min = [1e7, 1e7, 1e7]\nbounds_max = [10000001.0, 10000001.0, 10000001.0]\n[[light]]\nname = \"p\"\ntype = \"point\"\nposition = [2.5, 2.5, 3.5]\n";
    let f = write(&d, "far.toml", text);
    refused(
        &run_in(&d, &["bake", &f, "-q"]),
        &["object.bounds_min", "1e6"],
    );
    // Within the limits but far from the table, a point light sweeps without wrapping.
    let near = text
        .replace("10000000.5, 10000000.0, 10000000.5", "0.5, 0.5, 0.5")
        .replace("[1e7, 1e7, 1e7]", "[0.0, 0.0, 0.0]")
        .replace("[10000001.0, 10000001.0, 10000001.0]", "[1.0, 1.0, 1.0]")
        .replace("[2.5, 2.5, 3.5]", "[900000.0, -700000.0, 800000.0]");
    let f = write(&d, "near.toml", &near);
    let o = run_in(&d, &["bake", &f, "-q", "--resolution", "32"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn shadow_resolutions_are_limited_in_files_and_on_the_command_line() {
    let d = scratch("shadowres");
    for (v, words) in [
        ("4096", &["render.shadow_resolution", "2 to 1024"][..]),
        ("1", &["render.shadow_resolution", "2 to 1024"][..]),
    ] {
        let f = write(
            &d,
            &format!("s{v}.toml"),
            &format!("{BASIC}[render]\nshadow_resolution = {v}\n"),
        );
        refused(&run_in(&d, &["bake", &f, "-q"]), words);
    }
    let o = run_in(
        &d,
        &["bake", "steam-teacup", "--shadow-resolution", "1024", "-q"],
    );
    refused(
        &o,
        &[
            "render.shadow_resolution",
            "1024",
            "GiB per light",
            "--max-memory",
        ],
    );
    let o = run_in(
        &d,
        &[
            "render",
            "steam-teacup",
            "--shadow-resolution",
            "1024",
            "-o",
            "x.png",
        ],
    );
    refused(&o, &["render.shadow_resolution", "4.0 GiB per light"]);
}

#[test]
fn huge_boxes_positions_voxels_and_noise_scales_are_refused() {
    let d = scratch("huge");
    let cases: [(&str, &str, &str, &str); 5] = [
        (
            "bounds_min = [-1.0, -1.0, -1.0]\nbounds_max = [1.0, 1.0, 1.0]",
            "bounds_min = [-1e30, -1e30, -1e30]\nbounds_max = [1e30, 1e30, 1e30]",
            "object.bounds_min",
            "huge.toml",
        ),
        (
            "resolution = 16",
            "voxel_size = 1e-30",
            "grid.voxel_size",
            "tiny.toml",
        ),
        (
            "resolution = 16",
            "voxel_size = 1e30",
            "grid.voxel_size",
            "big.toml",
        ),
        (
            "bounds_max = [1.0, 1.0, 1.0]",
            "bounds_max = [1.0, 1.0, 1.0]\nnoise_scale = [1e-30, 1e-30, 1e-30]",
            "object.noise_scale",
            "ns.toml",
        ),
        (
            "bounds_max = [1.0, 1.0, 1.0]",
            "bounds_max = [1.0, 1.0, 1.0]\nnoise_translation = [1e300, 0.0, 0.0]",
            "object.noise_translation",
            "nt.toml",
        ),
    ];
    for (from, to, key, name) in cases {
        let f = write(&d, name, &BASIC.replace(from, to));
        refused(&run_in(&d, &["bake", &f, "-q"]), &[key]);
        refused(
            &run_in(
                &d,
                &["render", &f, "-o", "x.png", "--width", "8", "--height", "6"],
            ),
            &[key],
        );
    }
    let f = write(
        &d,
        "surf.toml",
        &format!(
            "{BASIC}[[surface]]\ntype = \"sphere\"\nradius = 1.0\nposition = [1e300, 0.0, 0.0]\n"
        ),
    );
    refused(
        &run_in(&d, &["render", &f, "-o", "x.png"]),
        &["surface[0].position[0]", "32 bits"],
    );
    refused(
        &run_in(&d, &["bake", "steam-teacup", "--voxel-size", "1e-9", "-q"]),
        &["grid.voxel_size", "--voxel-size"],
    );
    refused(
        &run_in(&d, &["bake", "steam-teacup", "--voxel-size", "1e-4", "-q"]),
        &["grid.voxel_size"],
    );
}

#[test]
fn a_file_with_one_active_root_tile_renders_by_what_it_holds() {
    use gasvdb::grid::{Grid, ROOT_TILE_LOG2_DIM, Transform};
    use gasvdb::vdb::{Metadata, Storage, VdbGrid};
    use glam::IVec3;
    let d = scratch("tile");
    let mut grid = Grid::new(Transform::uniform(1.0));
    grid.tree
        .set_tile(IVec3::ZERO, ROOT_TILE_LOG2_DIM, 0.25, true);
    let g = VdbGrid {
        name: "density".into(),
        metadata: Metadata::new(),
        grid,
        storage: Storage::default(),
    };
    gasvdb::vdb::write_file(&d.join("tile.vdb"), &[g], &Metadata::new()).unwrap();
    let o = run_in(
        &d,
        &[
            "render", "tile.vdb", "-o", "t.exr", "--width", "32", "--height", "24", "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let image = gasvdb::render::Image::from_exr(&std::fs::read(d.join("t.exr")).unwrap()).unwrap();
    assert!(image.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())));
    assert!(image.rgba.iter().any(|p| p[3] > 0.1), "the tile is seen");
}

#[test]
fn nonsense_values_name_their_key() {
    let d = scratch("nonsense");
    let cases = [
        (
            "[model.basic_gas]",
            "[model.basic_gas]\nmax_density = 1e30",
            "model.basic_gas.max_density",
        ),
        // A power that lifts a modest density past the limit names the exponent.
        (
            "[model.basic_gas]",
            "[model.basic_gas]\nmax_density = 0.9\nexponent = 200.0",
            "model.basic_gas.exponent",
        ),
        (
            "resolution = 16",
            "resolution = 16\n[render]\nambient = [-0.1, 0.0, 0.0]",
            "render.ambient[0]",
        ),
        (
            "resolution = 16",
            "resolution = 16\n[render]\nbackground = [1e300, 0.0, 0.0]",
            "render.background[0]",
        ),
        (
            "resolution = 16",
            "resolution = 16\n[render]\nbackground = [1e30, 0.0, 0.0]",
            "render.background[0]",
        ),
    ];
    for (from, to, key) in cases {
        let f = write(&d, "n.toml", &BASIC.replace(from, to));
        refused(
            &run_in(
                &d,
                &["render", &f, "-o", "x.png", "--width", "8", "--height", "6"],
            ),
            &[key],
        );
    }
    refused(
        &run_in(
            &d,
            &[
                "render",
                "smoke-column",
                "--ambient",
                "-1,0,0",
                "-o",
                "x.png",
            ],
        ),
        &["render.ambient[0]", "--ambient"],
    );
}

#[test]
fn info_reports_nan_and_infinite_voxels() {
    use gasvdb::grid::{Grid, Transform};
    use gasvdb::vdb::{Codec, Metadata, Storage, VdbGrid};
    use glam::IVec3;
    let d = scratch("nan");
    let mut grid = Grid::new(Transform::uniform(1.0));
    grid.tree.set(IVec3::new(0, 0, 0), f32::NAN);
    grid.tree.set(IVec3::new(1, 0, 0), f32::INFINITY);
    grid.tree.set(IVec3::new(2, 0, 0), 0.5);
    let g = VdbGrid {
        name: "density".into(),
        metadata: Metadata::new(),
        grid,
        storage: Storage {
            codec: Codec::None,
            half: false,
        },
    };
    gasvdb::vdb::write_file(&d.join("nan.vdb"), &[g], &Metadata::new()).unwrap();
    let o = run_in(&d, &["info", "nan.vdb"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("min 0.5, max 0.5"), "{out}");
    assert!(out.contains("1 NaN, 1 infinite"), "{out}");
    let o = run_in(&d, &["info", "nan.vdb", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["grids"][0]["nan_voxels"], 1);
    assert_eq!(v["grids"][0]["infinite_voxels"], 1);
}

#[test]
fn messages_name_keys_and_allowed_values_not_rust_types() {
    let d = scratch("messages");
    let two = format!("{BASIC}[model.steam]\n");
    let f = write(&d, "two.toml", &two);
    let o = run_in(&d, &["bake", &f, "-q"]);
    refused(&o, &["exactly one model table", "model.smoke_column"]);
    let f = write(
        &d,
        "map.toml",
        &BASIC.replace(
            "[model.basic_gas]",
            "[model.basic_gas]\nmax_density = { a = 1 }",
        ),
    );
    let o = run_in(&d, &["bake", &f, "-q"]);
    refused(
        &o,
        &[
            "model.basic_gas.max_density",
            "expected a number, found a table",
        ],
    );
    // A value out of range is said in words, its unit in brackets after them.
    let o = run_in(
        &d,
        &[
            "bake",
            "patchy-fog",
            "-q",
            "--set",
            "object.noise_scale=[0.0, 1.0, 1.0]",
        ],
    );
    refused(
        &o,
        &["expected a non-zero number (noise units per world unit), found 0"],
    );
    assert!(!stderr(&o).contains("f32"), "{}", stderr(&o));
    let f = write(&d, "obj.toml", "[model.basic_gas]\nobject = 3\n");
    let o = run_in(&d, &["bake", &f, "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stderr(&o).contains("Spec"), "{}", stderr(&o));
    let f = write(
        &d,
        "model.toml",
        &BASIC.replace("[model.basic_gas]\n", "model = 3\n"),
    );
    refused(
        &run_in(&d, &["bake", &f, "-q"]),
        &[
            "[model.basic_gas], [model.patchy_fog], [model.steam], [model.smoke_column] or [model.flame]",
        ],
    );
    let mut bytes = BASIC.as_bytes().to_vec();
    bytes.extend_from_slice(b"# caf\xff\n");
    std::fs::write(d.join("latin1.toml"), &bytes).unwrap();
    refused(
        &run_in(&d, &["bake", "latin1.toml", "-q"]),
        &["latin1.toml:11:6:", "UTF-8", "byte 0xff"],
    );
    // Negative numbers reach the check of their key.
    refused(
        &run_in(
            &d,
            &["render", "steam-teacup", "--step", "-1", "-o", "x.png"],
        ),
        &["render.step", "> 0", "--step -1"],
    );
    refused(
        &run_in(
            &d,
            &["render", "steam-teacup", "--fov", "-10", "-o", "x.png"],
        ),
        &["camera.fov_deg", "180"],
    );
    refused(
        &run_in(
            &d,
            &["render", "steam-teacup", "--fov", "200", "-o", "x.png"],
        ),
        &["camera.fov_deg", "--fov 200"],
    );
    refused(
        &run_in(
            &d,
            &[
                "render",
                "steam-teacup",
                "--width",
                "65536",
                "--height",
                "65536",
                "-o",
                "x.png",
            ],
        ),
        &["camera.width", "16384"],
    );
    refused(
        &run_in(&d, &["bake", "steam-teacup", "--threads", "100000"]),
        &["1 to 256"],
    );
    refused(
        &run_in(&d, &["render", "steam-teacup", "--g", "1.5", "-o", "x.png"]),
        &["render.phase[0].g"],
    );
    refused(
        &run_in(
            &d,
            &["render", "steam-teacup", "--step", "1e-9", "-o", "x.png"],
        ),
        &["render.step", "steps"],
    );
    refused(
        &run_in(
            &d,
            &[
                "render",
                "steam-teacup",
                "--set",
                "light[5].intensity=[1,1,1]",
                "-o",
                "x.png",
            ],
        ),
        &["light[5]"],
    );
    refused(&run_in(&d, &["info", "/dev/zero"]), &["not a regular file"]);
}

#[test]
fn friction_a_user_hits() {
    let d = scratch("friction");
    refused(
        &run_in(&d, &["bake", "stem-teacup"]),
        &["did you mean `steam-teacup`?"],
    );
    // A closed pipe ends `presets` quietly.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .arg("presets")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{:?}: {}", o.status, stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    // Value options are case-insensitive; `--up z` builds no tables.
    let o = run_in(
        &d,
        &[
            "bake",
            "smoke-column",
            "--up",
            "Z",
            "--compression",
            "BLOSC",
            "--json",
            "--resolution",
            "32",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["shadow_tables"], 0);
    assert!(v["shadow_resolution"].is_null(), "no table was sized: {v}");
    assert!(
        v["shadow_seconds"].as_f64().unwrap() < 1e-3,
        "no table work: {v}"
    );
    // `presets --json` lists them all.
    let o = run_in(&d, &["presets", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().map(|a| a.len()), Some(EMBEDDED.len()));
    // The only float grid of a file without `density` is rendered.
    let o = run_in(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "24",
            "--no-shadows",
            "-o",
            "s.vdb",
            "-q",
        ],
    );
    assert!(o.status.success());
    let file = gasvdb::vdb::read_file(&d.join("s.vdb")).unwrap();
    let mut g = file.grid("density").unwrap().clone();
    g.name = "smoke".into();
    gasvdb::vdb::write_file(&d.join("smoke.vdb"), &[g], &gasvdb::vdb::Metadata::new()).unwrap();
    let o = run_in(
        &d,
        &[
            "render",
            "smoke.vdb",
            "-o",
            "s.png",
            "--width",
            "16",
            "--height",
            "12",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("only float grid, `smoke`"),
        "{}",
        stderr(&o)
    );
    // Summaries in words.
    let o = run_in(
        &d,
        &["bake", "smoke-column", "--resolution", "24", "-o", "t.vdb"],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("1 shadow table ("), "{out}");
    assert!(
        out.contains("points along the longest side, cells of "),
        "{out}"
    );
    let o = run_in(
        &d,
        &[
            "render", "t.vdb", "-o", "t.png", "--width", "16", "--height", "12",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("shadows: table"), "{out}");
}

#[test]
fn writes_respect_read_only_targets_and_symlinks() {
    use std::os::unix::fs::PermissionsExt;
    let d = scratch("targets");
    let o = run_in(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "16",
            "-o",
            "real.vdb",
            "-q",
        ],
    );
    assert!(o.status.success());
    std::fs::set_permissions(d.join("real.vdb"), std::fs::Permissions::from_mode(0o444)).unwrap();
    let before = std::fs::read(d.join("real.vdb")).unwrap();
    refused(
        &run_in(
            &d,
            &[
                "bake",
                "smoke-column",
                "--resolution",
                "20",
                "-o",
                "real.vdb",
                "-q",
            ],
        ),
        &["read-only", "--force"],
    );
    assert_eq!(std::fs::read(d.join("real.vdb")).unwrap(), before);
    let o = run_in(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "20",
            "-o",
            "real.vdb",
            "-q",
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(std::fs::read(d.join("real.vdb")).unwrap(), before);
    assert_eq!(
        std::fs::metadata(d.join("real.vdb"))
            .unwrap()
            .permissions()
            .mode()
            & 0o777,
        0o444
    );
    std::fs::set_permissions(d.join("real.vdb"), std::fs::Permissions::from_mode(0o644)).unwrap();
    std::os::unix::fs::symlink("real.vdb", d.join("link.vdb")).unwrap();
    let o = run_in(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "16",
            "-o",
            "link.vdb",
            "-q",
        ],
    );
    assert!(o.status.success());
    assert!(
        std::fs::symlink_metadata(d.join("link.vdb"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read(d.join("real.vdb")).unwrap(), before);
    // A killed run's temporary file is removed by the next write.
    let stale = d.join(".real.vdb.4194999.zzz.gasvdb-tmp");
    std::fs::File::create(&stale)
        .unwrap()
        .write_all(b"partial")
        .unwrap();
    let o = run_in(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "16",
            "-o",
            "real.vdb",
            "-q",
        ],
    );
    assert!(o.status.success());
    assert!(!stale.exists());
}

/// Values that break things when put in place of a number.
const EVIL: [&str; 12] = [
    "-1.0", "0.0", "1e-30", "1e30", "1e300", "-1e300", "nan", "inf", "3", "65536", "-0.0", "\"x\"",
];

#[test]
fn seeded_mutations_of_every_preset_end_in_a_result_or_an_error() {
    let mut rng = Drand48::seeded(10);
    let mut ran = 0;
    let mut refused_count = 0;
    for (name, source) in EMBEDDED {
        for _ in 0..40 {
            // Replace one number of the preset by an evil value, or drop a line.
            let mut lines: Vec<String> = source.lines().map(str::to_string).collect();
            let i = (rng.next_f64() * lines.len() as f64) as usize;
            if rng.next_f64() < 0.2 {
                lines.remove(i);
            } else if let Some(eq) = lines[i].find('=') {
                let evil = EVIL[(rng.next_f64() * EVIL.len() as f64) as usize];
                let (key, value) = lines[i].split_at(eq + 1);
                let mut v = value.to_string();
                if let Some(start) = v.find(|c: char| c.is_ascii_digit() || c == '-') {
                    let end = v[start..]
                        .find(|c: char| !(c.is_ascii_digit() || "-.e".contains(c)))
                        .map_or(v.len(), |e| start + e);
                    v.replace_range(start..end, evil);
                }
                lines[i] = format!("{key}{v}");
            }
            let text = lines.join("\n");
            // Small renders of whatever validates.
            let small = [
                Override::new("grid.resolution", "12", "fuzz").removing("grid.voxel_size"),
                Override::new("camera.width", "8", "fuzz"),
                Override::new("camera.height", "6", "fuzz"),
                Override::new("render.shadow_resolution", "8", "fuzz"),
                Override::new("render.spp", "1", "fuzz"),
            ];
            let result = std::panic::catch_unwind(|| {
                match preset::parse_with(name, "fuzz", &text, &small) {
                    Err(e) => {
                        assert!(!e.to_string().is_empty());
                        None
                    }
                    Ok(loaded) => {
                        let job = gasvdb::pipeline::RenderJob::from_preset(
                            &loaded,
                            &gasvdb::pipeline::RenderOptions::default(),
                        );
                        Some(job.map(|j| j.render(&())))
                    }
                }
            });
            match result {
                Err(_) => panic!("{name}: panicked on\n{text}"),
                Ok(None) => refused_count += 1,
                Ok(Some(Err(_))) => refused_count += 1,
                Ok(Some(Ok(image))) => {
                    ran += 1;
                    assert!(
                        image
                            .rgba
                            .iter()
                            .all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)),
                        "{name}: non-finite or negative pixels from\n{text}"
                    );
                }
            }
        }
    }
    assert!(
        ran > 50 && refused_count > 50,
        "{ran} rendered, {refused_count} refused"
    );
}

#[test]
fn seeded_command_line_values_end_in_a_result_or_an_error() {
    let d = scratch("cli-fuzz");
    let mut rng = Drand48::seeded(11);
    let options = [
        "--step",
        "--extinction",
        "--albedo",
        "--fov",
        "--g",
        "--min-transmittance",
        "--background-attenuation",
        "--width",
        "--spp",
        "--shadow-resolution",
        "--resolution",
    ];
    for _ in 0..40 {
        let option = options[(rng.next_f64() * options.len() as f64) as usize];
        let value = EVIL[(rng.next_f64() * EVIL.len() as f64) as usize].trim_matches('"');
        let mut args = vec![
            "render",
            "smoke-column",
            "-o",
            "f.png",
            "-q",
            "--width",
            "8",
            "--height",
            "6",
            "--resolution",
            "16",
            "--shadow-resolution",
            "8",
        ];
        args.push(option);
        args.push(value);
        let o = run_in(&d, &args);
        let e = stderr(&o);
        assert!(
            matches!(o.status.code(), Some(0) | Some(2)),
            "{args:?}: {:?} {e}",
            o.status
        );
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
}
