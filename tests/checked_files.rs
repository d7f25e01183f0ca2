//! Every file gasvdb reads is checked before it is used: a damaged or foreign shadow-table
//! sidecar is reported once and rebuilt (the render is then exactly the render without any
//! sidecar), a table's declared size is checked against the grid stored and the budget
//! before anything is allocated, a pipe at the sidecar's path is not opened, a part file
//! that does not match its digest is never merged, a device gets no sidecar, values that
//! are not finite never reach the pixels, and a grid far from the origin still renders.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::temp_dir;
use gasvdb::grid::{Grid, Transform};
use gasvdb::vdb::{self, MetaValue, Metadata, VdbGrid};
use glam::{DVec3, IVec3};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn ok(c: &mut Command) -> Output {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{c:?}: {}", text(&o.stderr));
    o
}

/// Renders `input` at 32×24 to `out.png` with JSON; returns the summary and the PNG's bytes.
fn render(input: &Path, out: &Path) -> (serde_json::Value, Vec<u8>, String) {
    let o = ok(gasvdb()
        .arg("render")
        .arg(input)
        .args(["--width", "32", "--height", "24", "--json", "-o"])
        .arg(out));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    (v, std::fs::read(out).unwrap(), text(&o.stderr))
}

/// The float grids of a file.
fn grids_of(path: &Path) -> Vec<VdbGrid> {
    vdb::read_file(path)
        .unwrap()
        .grids
        .into_iter()
        .filter_map(|g| g.grid)
        .collect()
}

/// A steam bake with its sidecar: (the density file, the sidecar, the render without any
/// sidecar, with tables rebuilt from the density).
fn steam_bake(dir: &Path) -> (PathBuf, PathBuf, Vec<u8>) {
    let vdb = dir.join("steam.vdb");
    ok(gasvdb()
        .args(["bake", "steam-teacup", "--resolution", "32", "-q", "-o"])
        .arg(&vdb));
    let side = dir.join("steam.shadows.vdb");
    assert!(side.exists());
    let (with, png, _) = render(&vdb, &dir.join("with.png"));
    assert_eq!(with["shadow_tables_read"], with["shadow_tables"], "{with}");
    let kept = dir.join("kept.shadows.vdb");
    std::fs::rename(&side, &kept).unwrap();
    let (without, rebuilt, _) = render(&vdb, &dir.join("without.png"));
    assert_eq!(without["shadow_tables_read"], 0);
    // Tables read back and rebuilt differ only by the rounding of τ·ρ / τ.
    let pixels = |bytes: &[u8]| {
        let mut r = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()))
            .read_info()
            .unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        r.next_frame(&mut buf).unwrap();
        buf
    };
    let (a, b) = (pixels(&png), pixels(&rebuilt));
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= 2),
        "tables read from the sidecar render as tables rebuilt"
    );
    std::fs::rename(&kept, &side).unwrap();
    (vdb, side, rebuilt)
}

#[test]
fn a_damaged_sidecar_is_reported_and_rebuilt_never_used() {
    let dir = temp_dir("damaged-sidecar");
    let (vdb, side, rebuilt) = steam_bake(&dir);
    let original = grids_of(&side);
    let key = || {
        original
            .iter()
            .find(|g| g.name == "shadow.key")
            .unwrap()
            .clone()
    };
    let mirrored = |g: &VdbGrid| {
        let mut out = g.clone();
        let (lo, hi) = g.grid.tree.active_bbox().unwrap();
        let mut acc = g.grid.tree.accessor();
        for i in lo.x..=hi.x {
            for j in lo.y..=hi.y {
                for k in lo.z..=hi.z {
                    let v = acc.get(IVec3::new(hi.x - i, j, k));
                    out.grid.tree.set(IVec3::new(i, j, k), v);
                }
            }
        }
        out
    };
    type Damage<'a> = Box<dyn Fn() -> Vec<VdbGrid> + 'a>;
    let others = || -> Vec<VdbGrid> {
        original
            .iter()
            .filter(|g| g.name != "shadow.key")
            .cloned()
            .collect()
    };
    let with_key = move |f: &dyn Fn(&mut VdbGrid)| {
        let mut k = key();
        f(&mut k);
        let mut all = vec![k];
        all.extend(others());
        all
    };
    let cases: Vec<(&str, Damage<'_>)> = vec![
        (
            "values doubled",
            Box::new(move || with_key(&|g| g.grid.tree.map_values_in_place(|v| v * 2.0))),
        ),
        (
            "values zeroed",
            Box::new(move || with_key(&|g| g.grid.tree.map_values_in_place(|_| 0.0))),
        ),
        (
            "values set to 1e6",
            Box::new(move || with_key(&|g| g.grid.tree.map_values_in_place(|_| 1e6))),
        ),
        (
            "mirrored",
            Box::new(move || with_key(&|g| *g = mirrored(g))),
        ),
        (
            "moved",
            Box::new(move || {
                with_key(&|g| {
                    let t = g.grid.transform;
                    g.grid.transform =
                        Transform::affine(t.linear(), t.translation() + DVec3::new(0.1, 0.0, 0.0));
                })
            }),
        ),
        (
            "declared one point wider than stored",
            Box::new(move || {
                with_key(&|g| {
                    let Some(MetaValue::Vec3i(d)) = g.metadata.get("gasvdb:shadow_dims").cloned()
                    else {
                        panic!("no dims");
                    };
                    g.metadata
                        .insert("gasvdb:shadow_dims", MetaValue::Vec3i(d + IVec3::X));
                })
            }),
        ),
    ];
    let lights = original.len();
    for (what, damage) in &cases {
        vdb::write_file(&side, &damage(), &Metadata::new()).unwrap();
        let (v, png, stderr) = render(&vdb, &dir.join("damaged.png"));
        assert!(
            stderr.contains("shadow.key") && stderr.contains("rebuilt"),
            "{what}: no warning: {stderr}"
        );
        assert_eq!(
            v["shadow_tables_read"],
            (lights - 1) as u64,
            "{what}: only the undamaged table is read: {v}"
        );
        assert_eq!(
            png, rebuilt,
            "{what}: the render is the render with the table rebuilt"
        );
    }
    // A damaged copy of `shadow.key` before the good one: gasvdb writes unique names, so
    // the good copy is written as `shadow.kez` and renamed in the bytes.
    let mut bad = key();
    bad.grid.tree.map_values_in_place(|v| v * 3.0);
    let mut good = key();
    good.name = "shadow.kez".into();
    let mut all = vec![bad, good];
    all.extend(others());
    let bytes = vdb::to_bytes(&all, &Metadata::new()).unwrap();
    let (from, to) = (b"shadow.kez", b"shadow.key");
    let mut patched = bytes.clone();
    let mut n = 0;
    for i in 0..patched.len() - from.len() {
        if &patched[i..i + from.len()] == from {
            patched[i..i + to.len()].copy_from_slice(to);
            n += 1;
        }
    }
    assert!(n >= 1);
    std::fs::write(&side, &patched).unwrap();
    let names: Vec<String> = vdb::read_file(&side)
        .unwrap()
        .grids
        .iter()
        .map(|g| g.name.clone())
        .collect();
    assert_eq!(
        names.iter().filter(|n| *n == "shadow.key").count(),
        2,
        "{names:?}"
    );
    let (v, png, stderr) = render(&vdb, &dir.join("duplicate.png"));
    assert!(stderr.contains("more than once"), "{stderr}");
    assert_eq!(v["shadow_tables_read"], (lights - 1) as u64, "{v}");
    assert_eq!(png, rebuilt, "a duplicate table is rebuilt");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_table_declaring_huge_dims_is_refused_before_any_allocation() {
    let dir = temp_dir("huge-dims");
    let (vdb, side, rebuilt) = steam_bake(&dir);
    for dims in [
        IVec3::splat(1024),
        IVec3::new(1024, 1024, 256),
        IVec3::splat(4096),
    ] {
        let mut grids = grids_of(&side);
        for g in &mut grids {
            g.metadata
                .insert("gasvdb:shadow_dims", MetaValue::Vec3i(dims));
        }
        vdb::write_file(&side, &grids, &Metadata::new()).unwrap();
        let start = Instant::now();
        let (v, png, stderr) = render(&vdb, &dir.join("huge.png"));
        assert!(stderr.contains("rebuilt"), "{dims}: {stderr}");
        assert_eq!(v["shadow_tables_read"], 0, "{dims}");
        assert_eq!(png, rebuilt, "{dims}");
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{dims}: it took {:?}",
            start.elapsed()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_pipe_at_the_sidecar_path_does_not_hang_the_render() {
    let dir = temp_dir("fifo-sidecar");
    let (vdb, side, rebuilt) = steam_bake(&dir);
    std::fs::remove_file(&side).unwrap();
    assert!(
        Command::new("mkfifo")
            .arg(&side)
            .status()
            .unwrap()
            .success()
    );
    let out = dir.join("fifo.png");
    let mut child = gasvdb()
        .arg("render")
        .arg(&vdb)
        .args(["--width", "32", "--height", "24", "-q", "-o"])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().ok();
            panic!("render hangs on a pipe at the sidecar's path");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
    assert!(stderr.contains("not a regular file"), "{stderr}");
    assert_eq!(std::fs::read(&out).unwrap(), rebuilt);
    std::fs::remove_dir_all(&dir).ok();
}

/// Bakes the steam in two shards into `dir`; the part paths.
fn parts(dir: &Path, extra: &[&str]) -> Vec<PathBuf> {
    (1..=2)
        .map(|k| {
            let p = dir.join(format!("part{k}{}.vdb", extra.join("")));
            ok(gasvdb()
                .args(["bake", "steam-teacup", "--resolution", "32", "-q"])
                .args(extra)
                .args(["--shard", &format!("{k}/2"), "-o"])
                .arg(&p));
            p
        })
        .collect()
}

#[test]
fn merge_refuses_a_part_with_one_flipped_bit() {
    let dir = temp_dir("flipped-part");
    let p = parts(&dir, &[]);
    let mut grids = grids_of(&p[0]);
    let mut flipped = false;
    grids[0].grid.tree.visit_leaves_mut(&mut |leaf| {
        if !flipped {
            let i = (0..leaf.values.len())
                .find(|&i| leaf.values[i] > 0.0)
                .unwrap_or(0);
            leaf.values[i] = f32::from_bits(leaf.values[i].to_bits() ^ 1);
            flipped = true;
        }
    });
    assert!(flipped);
    vdb::write_file(&p[0], &grids, &Metadata::new()).unwrap();
    let o = gasvdb()
        .args(["merge", "-q", "-o"])
        .arg(dir.join("m.vdb"))
        .args(&p)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("digest"), "{}", text(&o.stderr));
    assert!(!dir.join("m.vdb").exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn merge_refuses_parts_baked_with_and_without_tables_in_the_file() {
    let dir = temp_dir("mixed-parts");
    let plain = parts(&dir, &[]);
    let in_file = parts(&dir, &["--shadows-in-file"]);
    for pair in [[&plain[0], &in_file[1]], [&in_file[0], &plain[1]]] {
        let o = gasvdb()
            .args(["merge", "-q", "-o"])
            .arg(dir.join("m.vdb"))
            .args(pair)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("--shadows-in-file"),
            "{}",
            text(&o.stderr)
        );
    }
    // The same split baked the same way merges.
    ok(gasvdb()
        .args(["merge", "-q", "-o"])
        .arg(dir.join("m.vdb"))
        .args(&in_file));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_device_gets_no_sidecar_and_its_stream_holds_the_tables() {
    let bake = |extra: &str| {
        gasvdb()
            .args("bake steam-teacup --resolution 16 -q -o /dev/null".split(' '))
            .args(extra.split_whitespace())
            .output()
            .unwrap()
    };
    let o = bake("");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    for extra in ["--shadows-in-file", "--no-shadows"] {
        let o = bake(extra);
        assert!(o.status.success(), "{extra}: {}", text(&o.stderr));
    }
    assert!(!Path::new("/dev/null.shadows.vdb").exists());
}

/// A 24³ grid of density 0.5 at `transform`, with `poison` values in some voxels.
fn cube(transform: Transform, poison: &[f32]) -> VdbGrid {
    let mut grid = Grid::new(transform);
    for i in 0..24 {
        for j in 0..24 {
            for k in 0..24 {
                grid.tree.set(IVec3::new(i, j, k), 0.5);
            }
        }
    }
    for (n, &v) in poison.iter().enumerate() {
        grid.tree.set(IVec3::new(3 + n as i32 * 5, 12, 12), v);
    }
    VdbGrid {
        name: "density".into(),
        metadata: Metadata::new(),
        grid,
        storage: Default::default(),
    }
}

/// Renders `grid` from a file to EXR; the summary, the image and stderr.
fn render_grid(
    dir: &Path,
    name: &str,
    grid: VdbGrid,
) -> (serde_json::Value, gasvdb::Image, String) {
    let path = dir.join(format!("{name}.vdb"));
    vdb::write_file(&path, &[grid], &Metadata::new()).unwrap();
    let exr = dir.join(format!("{name}.exr"));
    let (v, _, stderr) = render(&path, &exr);
    let image = gasvdb::Image::from_exr(&std::fs::read(&exr).unwrap()).unwrap();
    (v, image, stderr)
}

#[test]
fn values_that_are_not_finite_render_as_zero_with_one_warning() {
    let dir = temp_dir("nan-file");
    let (_, image, stderr) = render_grid(
        &dir,
        "nan",
        cube(
            Transform::uniform(0.05),
            &[f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN],
        ),
    );
    assert!(
        image.rgba.iter().all(|p| p.iter().all(|c| c.is_finite())),
        "NaN pixels"
    );
    assert!(
        image.rgba.iter().any(|p| p[3] > 0.1),
        "the rest of the grid renders"
    );
    assert_eq!(stderr.matches("NaN").count(), 1, "one warning: {stderr}");
    assert!(stderr.contains("2 NaN and 2 infinite"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn grids_far_from_the_origin_or_of_extreme_voxels_render_in_their_own_frame() {
    let dir = temp_dir("far-file");
    let (_, near, _) = render_grid(&dir, "near", cube(Transform::uniform(0.05), &[]));
    for (name, t) in [
        (
            "far",
            Transform::scale_translate(DVec3::splat(0.05), DVec3::new(1.07e9, -3e8, 5e8)),
        ),
        ("huge_voxel", Transform::uniform(1e28)),
        ("tiny_voxel", Transform::uniform(1e-28)),
    ] {
        let (v, image, stderr) = render_grid(&dir, name, cube(t, &[]));
        assert!(stderr.contains("own frame"), "{name}: {stderr}");
        assert!(
            v["warnings"].as_array().is_some_and(|w| !w.is_empty()),
            "{name}: {v}"
        );
        let covered = image.rgba.iter().filter(|p| p[3] > 0.1).count();
        let want = near.rgba.iter().filter(|p| p[3] > 0.1).count();
        assert!(
            covered > 0 && covered.abs_diff(want) * 10 <= want,
            "{name}: {covered} pixels covered, {want} near the origin"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_stale_temporary_beside_a_skipped_frame_is_removed() {
    let dir = temp_dir("stale-skip");
    let bake = || {
        ok(gasvdb().current_dir(&dir).args([
            "bake",
            "smoke-column",
            "--resolution",
            "24",
            "--frames",
            "1-2",
            "-q",
            "--skip-existing",
            "-o",
            "s.####.vdb",
        ]));
    };
    bake();
    // A run killed while writing frame 1 again (its process long gone).
    let stale = dir.join(".s.0001.vdb.4194999.abc.gasvdb-tmp");
    std::fs::write(&stale, b"partial").unwrap();
    bake();
    assert!(
        !stale.exists(),
        "the skipped frame's stale temporary is removed"
    );
    std::fs::remove_dir_all(&dir).ok();
}
