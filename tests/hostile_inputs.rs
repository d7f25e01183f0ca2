//! Issue 29's hostile inputs that cannot live in `tests/corpus/` (pipes, devices, huge or
//! generated files, outputs named as inputs): each ends within 10 s with a clear error or a
//! correct result, and every input file is byte-identical afterwards.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

const LIMIT: Duration = Duration::from_secs(10);

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gasvdb-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs gasvdb with `args` in `dir`; fails the test if it runs past [`LIMIT`].
fn run(dir: &Path, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if common::wait_limited(&mut child, LIMIT).is_none() {
        panic!("gasvdb {args:?} still running after {LIMIT:?}");
    }
    child.wait_with_output().unwrap()
}

fn refused(o: &Output, words: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "expected exit 2: {e}");
    assert!(!e.contains("panicked"), "{e}");
    for w in words {
        assert!(e.contains(w), "`{w}` missing from: {e}");
    }
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

/// fog-knot with its mesh replaced by `mesh`.
fn knot_with(mesh: &str) -> String {
    gasvdb::preset::embedded("fog-knot")
        .unwrap()
        .replace("meshes/torus-knot.obj", mesh)
        .replace("resolution = 192", "resolution = 24")
}

#[test]
fn pipes_and_devices_are_refused_not_waited_on() {
    let d = scratch("pipes");
    mkfifo(&d.join("fifo.toml"));
    mkfifo(&d.join("fifo.obj"));
    refused(&run(&d, &["bake", "fifo.toml"]), &["pipe", "regular file"]);
    refused(
        &run(&d, &["bake", "/dev/zero"]),
        &["device", "regular file"],
    );
    for mesh in ["fifo.obj", "/dev/zero"] {
        let path = if mesh.starts_with('/') {
            mesh.to_string()
        } else {
            d.join(mesh).display().to_string()
        };
        std::fs::write(d.join("k.toml"), knot_with(&path)).unwrap();
        refused(
            &run(&d, &["bake", "k.toml", "-o", "k.vdb", "-q"]),
            &["shape.mesh", "not a regular file"],
        );
    }
    // As a vessel and as a mesh surface too.
    let fifo = d.join("fifo.obj").display().to_string();
    for (text, key) in [
        (
            format!(
                "[model.steam]\n[vessel]\nkind = \"mesh\"\nmesh = \"{fifo}\"\n[object]\nbounds_min = [-1, 0, -1]\nbounds_max = [1, 2, 1]\n"
            ),
            "vessel.mesh",
        ),
        (
            format!(
                "[model.basic_gas]\n[object]\nbounds_min = [-1, -1, -1]\nbounds_max = [1, 1, 1]\n[[surface]]\ntype = \"mesh\"\nmesh = \"{fifo}\"\ncolor = [1, 1, 1]\n"
            ),
            "surface[0].mesh",
        ),
    ] {
        std::fs::write(d.join("m.toml"), text).unwrap();
        refused(&run(&d, &["bake", "m.toml", "-q"]), &[key, "pipe"]);
    }
    // .vdb and .nvdb inputs.
    mkfifo(&d.join("fifo.vdb"));
    mkfifo(&d.join("fifo.nvdb"));
    refused(&run(&d, &["info", "fifo.vdb"]), &["pipe"]);
    refused(&run(&d, &["info", "fifo.nvdb"]), &["pipe"]);
    refused(
        &run(
            &d,
            &[
                "render",
                "fifo.nvdb",
                "-o",
                "x.png",
                "--width",
                "8",
                "--height",
                "6",
            ],
        ),
        &["pipe"],
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn no_output_replaces_an_input() {
    let d = scratch("outputs");
    let bake = run(
        &d,
        &[
            "bake",
            "steam-teacup",
            "--resolution",
            "16",
            "-o",
            "v.vdb",
            "-q",
        ],
    );
    assert!(
        bake.status.success(),
        "{}",
        String::from_utf8_lossy(&bake.stderr)
    );
    let before = (
        std::fs::read(d.join("v.vdb")).unwrap(),
        std::fs::read(d.join("v.shadows.vdb")).unwrap(),
    );
    std::fs::hard_link(d.join("v.vdb"), d.join("link.usda")).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    let usd = |o: &'static str| vec!["export", "usd", "v.vdb", "-o", o];
    let nano = |o: &'static str| vec!["export", "nanovdb", "v.vdb", "-o", o];
    let bake = |o: &'static str, u: &'static str| {
        vec![
            "bake",
            "steam-teacup",
            "--resolution",
            "16",
            "-o",
            o,
            "--usd",
            u,
        ]
    };
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (usd("v.vdb"), &[".usda"]),
        (usd("v.shadows.vdb"), &[".usda"]),
        (usd("x.usdc"), &[".usda"]),
        (usd("new\nline.usda"), &["control character"]),
        // A hard link and another spelling of the input are the input.
        (usd("link.usda"), &["is an input", "v.vdb"]),
        (nano("sub/../v.vdb"), &["is the input"]),
        (nano("v.shadows.vdb"), &["sidecar"]),
        (bake("b.vdb", "b.vdb"), &[".usda"]),
    ];
    for (args, words) in &cases {
        refused(&run(&d, args), words);
    }
    // A preset file as the output of its own bake.
    std::fs::write(
        d.join("p.vdb"),
        gasvdb::preset::embedded("steam-plain").unwrap(),
    )
    .unwrap();
    refused(
        &run(&d, &["bake", "p.vdb", "-o", "p.vdb"]),
        &["is the preset"],
    );
    assert_eq!(std::fs::read(d.join("v.vdb")).unwrap(), before.0);
    assert_eq!(std::fs::read(d.join("v.shadows.vdb")).unwrap(), before.1);
    assert!(!d.join("b.vdb").exists(), "a refused bake wrote nothing");
    // Merge: a part as the output.
    for k in 1..=2 {
        let o = run(
            &d,
            &[
                "bake",
                "steam-teacup",
                "--resolution",
                "16",
                "--shard",
                &format!("{k}/2"),
                "-q",
                "-o",
                &format!("part{k}.vdb"),
            ],
        );
        assert!(o.status.success());
    }
    let part = std::fs::read(d.join("part1.vdb")).unwrap();
    refused(
        &run(&d, &["merge", "part1.vdb", "part2.vdb", "-o", "part1.vdb"]),
        &["is a part"],
    );
    assert_eq!(std::fs::read(d.join("part1.vdb")).unwrap(), part);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_mesh_past_the_limits_is_refused_before_it_is_parsed() {
    let d = scratch("bigmesh");
    // 10⁷ triangles of 3 vertices: 130 MB of text.
    {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(d.join("big.obj")).unwrap());
        f.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        for _ in 0..10_000_000 {
            f.write_all(b"f 1 2 3\n").unwrap();
        }
    }
    std::fs::write(
        d.join("k.toml"),
        knot_with(&d.join("big.obj").display().to_string()),
    )
    .unwrap();
    let start = Instant::now();
    refused(
        &run(&d, &["bake", "k.toml", "-o", "k.vdb", "-q"]),
        &[
            "at least",
            &format!("{} triangles", gasvdb::limits::MAX_MESH_TRIANGLES),
        ],
    );
    println!(
        "10⁷ triangles refused in {:.2} s",
        start.elapsed().as_secs_f64()
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn python_style_paths_are_bounded_in_the_library() {
    // What the Python package calls: the library's loader, with a device and a pipe.
    let d = scratch("library");
    let e = gasvdb::load_preset("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("device"), "{e}");
    mkfifo(&d.join("p.toml"));
    let start = Instant::now();
    let e = gasvdb::load_preset(d.join("p.toml").to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("pipe") && start.elapsed() < LIMIT, "{e}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn level_sets_and_negative_grids_need_grid_class_fog() {
    use gasvdb::grid::{Grid, Transform};
    use gasvdb::vdb::{self, MetaValue, Metadata, Storage, VdbGrid};
    let d = scratch("levelset");
    let mut g = Grid::new(Transform::uniform(0.1));
    for i in 0..8 {
        for j in 0..8 {
            for k in 0..8 {
                g.tree
                    .set(glam::IVec3::new(i, j, k), if i < 4 { -0.3 } else { 0.5 });
            }
        }
    }
    let mut metadata = Metadata::new();
    metadata.insert(
        vdb::META_CLASS,
        MetaValue::String(vdb::CLASS_LEVEL_SET.into()),
    );
    let grid = VdbGrid {
        name: "surface".into(),
        metadata,
        grid: g,
        storage: Storage::default(),
    };
    vdb::write_file(
        &d.join("ls.vdb"),
        std::slice::from_ref(&grid),
        &Metadata::new(),
    )
    .unwrap();
    let args = [
        "render", "ls.vdb", "--grid", "surface", "-o", "x.exr", "--width", "16", "--height", "12",
    ];
    refused(
        &run(&d, &args),
        &["surface", "class level set", "--grid-class fog"],
    );
    let mut forced = args.to_vec();
    forced.extend(["--grid-class", "fog"]);
    let o = run(&d, &forced);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("negative values as 0"));
    let image = gasvdb::Image::from_exr(&std::fs::read(d.join("x.exr")).unwrap()).unwrap();
    assert!(
        image
            .rgba
            .iter()
            .flatten()
            .all(|c| c.is_finite() && *c >= 0.0)
    );
    // A fog-class grid with negative values is refused as well, naming its class.
    let mut fog = grid;
    fog.name = "density".into();
    fog.metadata = Metadata::new();
    vdb::write_file(&d.join("neg.vdb"), &[fog], &Metadata::new()).unwrap();
    refused(
        &run(
            &d,
            &[
                "render", "neg.vdb", "-o", "y.png", "--width", "16", "--height", "12",
            ],
        ),
        &["negative values", "class"],
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn an_empty_or_clipped_bake_warns() {
    let d = scratch("empty");
    // patchy-fog's sphere envelope moved far outside the bounds: an empty grid, said.
    let text = gasvdb::preset::embedded("patchy-fog").unwrap().to_string()
        + "\n[shape]\nkind = \"sphere\"\nradius = 0.5\nposition = [0.0, 40.0, 0.0]\n";
    std::fs::write(d.join("p.toml"), text).unwrap();
    let o = run(
        &d,
        &[
            "bake",
            "p.toml",
            "--resolution",
            "16",
            "--no-shadows",
            "-o",
            "p.vdb",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("warning: the grid is empty") && e.contains("[shape]"),
        "{e}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["active_voxels"], 0);
    assert!(v["warnings"].to_string().contains("empty"), "{v}");
    // Half out of the box: the cut is said, naming the side.
    let text = gasvdb::preset::embedded("patchy-fog").unwrap().to_string()
        + "\n[shape]\nkind = \"sphere\"\nradius = 0.5\nposition = [0.0, 0.9, 0.0]\n";
    std::fs::write(d.join("c.toml"), text).unwrap();
    let o = run(
        &d,
        &[
            "bake",
            "c.toml",
            "--resolution",
            "16",
            "--no-shadows",
            "-o",
            "c.vdb",
            "-q",
        ],
    );
    assert!(o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("reaches past the object's bounds") && e.contains("y above 1"),
        "{e}"
    );
    // The embedded presets with shapes fit their boxes: no warning.
    for p in ["fog-knot", "steam-mug", "smoke-path"] {
        let o = run(
            &d,
            &[
                "bake",
                p,
                "--resolution",
                "16",
                "--no-shadows",
                "-o",
                "e.vdb",
                "-q",
            ],
        );
        assert!(
            o.status.success() && o.stderr.is_empty(),
            "{p}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A 3 GiB and a 100 GiB file (sparse: no disk is used) given as every kind of file gasvdb
/// reads — a `.vdb`, a sidecar, a merge part, an EXR to compare, a `.nvdb`, an OBJ mesh —
/// is refused at once with a clear error: the magic number is checked before anything is
/// allocated, a size past the limit before anything is read, never an abort.
#[test]
fn huge_files_of_every_kind_are_refused_not_allocated() {
    let d = scratch("huge");
    let small = ["--resolution", "16", "-q"];
    let ok = |o: &Output| assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    ok(&run(
        &d,
        &[&["bake", "steam-teacup", "-o", "v.vdb"][..], &small].concat(),
    ));
    ok(&run(
        &d,
        &[
            &["bake", "steam-teacup", "--shard", "1/2", "-o", "p1.vdb"][..],
            &small,
        ]
        .concat(),
    ));
    ok(&run(
        &d,
        &[
            "render", "v.vdb", "-o", "a.exr", "--width", "8", "--height", "6", "-q",
        ],
    ));
    for size in [3u64 << 30, 100 << 30] {
        let big = |name: &str| {
            let f = std::fs::File::create(d.join(name)).unwrap();
            f.set_len(size).unwrap();
        };
        for name in ["big.vdb", "big.nvdb", "big.exr", "big.obj"] {
            big(name);
        }
        let what = format!("{} GiB", size >> 30);
        let no_abort = |o: &Output, kind: &str| {
            let e = String::from_utf8_lossy(&o.stderr);
            assert_ne!(o.status.code(), Some(134), "{kind}, {what}: aborted: {e}");
            assert!(!e.contains("memory allocation"), "{kind}, {what}: {e}");
            assert!(!e.contains("panicked"), "{kind}, {what}: {e}");
        };
        let o = run(&d, &["info", "big.vdb"]);
        no_abort(&o, "a .vdb");
        refused(&o, &["big.vdb"]);
        let o = run(&d, &["render", "big.vdb", "-o", "x.exr", "-q"]);
        no_abort(&o, "a .vdb to render");
        refused(&o, &["big.vdb"]);
        let o = run(&d, &["info", "big.nvdb"]);
        no_abort(&o, "a .nvdb");
        refused(&o, &["big.nvdb"]);
        let o = run(&d, &["compare", "big.exr", "a.exr"]);
        no_abort(&o, "an EXR");
        refused(&o, &["big.exr"]);
        let o = run(&d, &["merge", "big.vdb", "p1.vdb", "-o", "m.vdb", "-q"]);
        no_abort(&o, "a part");
        refused(&o, &["big.vdb"]);
        std::fs::write(d.join("k.toml"), knot_with("big.obj")).unwrap();
        let o = run(&d, &["bake", "k.toml", "-o", "k.vdb", "-q"]);
        no_abort(&o, "an OBJ");
        refused(&o, &["big.obj"]);
        // A sidecar: the render says it cannot use it, and rebuilds the tables.
        std::fs::rename(d.join("big.vdb"), d.join("v.shadows.vdb")).unwrap();
        let o = run(
            &d,
            &[
                "render", "v.vdb", "-o", "x.exr", "--width", "8", "--height", "6", "-q",
            ],
        );
        no_abort(&o, "a sidecar");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.success() && e.contains("v.shadows.vdb"),
            "a sidecar, {what}: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A `.nvdb` whose grid carries NanoVDB's "no checksum" is read with a warning that it
/// cannot be verified (by `info` and by `render`), never silently.
#[test]
fn a_nanovdb_file_without_a_checksum_is_read_with_a_warning() {
    let d = scratch("nvdb-checksum");
    let o = run(
        &d,
        &[
            "bake",
            "steam-teacup",
            "--resolution",
            "16",
            "--no-shadows",
            "--format",
            "nanovdb",
            "-o",
            "g.nvdb",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let info = |d: &Path| run(d, &["info", "g.nvdb"]);
    let render = |d: &Path| {
        run(
            d,
            &[
                "render", "g.nvdb", "-o", "x.exr", "--width", "8", "--height", "6", "-q",
            ],
        )
    };
    for o in [info(&d), render(&d)] {
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.success() && !e.contains("verified"),
            "a checksummed file: {e}"
        );
    }
    let mut bytes = std::fs::read(d.join("g.nvdb")).unwrap();
    // Every grid's checksum (8 bytes after its magic; the segment's own magic at 0 is not a grid's).
    let at: Vec<usize> = bytes
        .windows(8)
        .enumerate()
        .filter(|(i, w)| *i > 0 && *w == b"NanoVDB0")
        .map(|(i, _)| i)
        .collect();
    assert!(!at.is_empty(), "no grid in the file");
    for i in at {
        bytes[i + 8..i + 16].copy_from_slice(&u64::MAX.to_le_bytes());
    }
    std::fs::write(d.join("g.nvdb"), &bytes).unwrap();
    for o in [info(&d), render(&d)] {
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{e}");
        assert!(
            e.contains("cannot be verified") && e.contains("g.nvdb"),
            "no warning: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
