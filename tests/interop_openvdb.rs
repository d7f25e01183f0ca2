//! OpenVDB 10 itself (Debian's `vdb_print`, `vdb_tool` and `pyopenvdb`) against gasvdb's
//! writer and reader, value by value. Skips when the tools are missing, unless
//! GASVDB_REQUIRE_INTEROP=1 (CI), when it fails.

mod common;

use std::process::Command;

use common::*;
use gasvdb::vdb::{self, Codec, Metadata, Storage};

const CODECS: [Codec; 3] = [Codec::Zip, Codec::Blosc, Codec::None];

fn openvdb_reads_every_variant_gasvdb_writes() {
    let (py, vdb_print) = (pyopenvdb(), Tool::VdbPrint.path());
    let dir = temp_dir("ov-write");
    for codec in CODECS {
        for half in [false, true] {
            let storage = Storage { codec, half };
            let density = baked("steam-teacup", 40, storage);
            let shadow = shadow_of("steam-teacup", &density, 24);
            let grids = [density, feature_grid(storage), shadow];
            let path = dir.join(format!("variant-{codec:?}-{half}.vdb"));
            vdb::write_file(&path, &grids, &Metadata::new()).unwrap();
            let what = path.display().to_string();

            let listing = run(Command::new(&vdb_print).arg("-l").arg(&path));
            assert!(
                listing.contains("density") && listing.contains("features"),
                "{what}: {listing}"
            );

            let dump = dir.join("dump.bin");
            run(Command::new(&py)
                .arg(root().join("tools/openvdb/pyvdb.py"))
                .arg("dump")
                .arg(&path)
                .arg(&dump));
            let theirs = read_dump(&dump);
            let ours = vdb::read_file(&path).unwrap();
            assert_eq!(theirs.len(), 3, "{what}");
            for (name, recs) in &theirs {
                let g = ours
                    .grid(name)
                    .unwrap_or_else(|| panic!("{what}: no grid {name}"));
                assert_same(
                    &format!("{what} grid {name}: gasvdb vs OpenVDB"),
                    &records(&g.grid),
                    recs,
                );
            }
            // Our reader returns what was written: exactly for floats, rounded for halves.
            for g in &grids {
                let back = ours.grid(&g.name).unwrap();
                let mut want = records(&g.grid);
                if half {
                    for r in want.iter_mut().filter(|r| r.0 == r.1) {
                        r.2 = gasvdb::vdb::round_to_half(r.2);
                    }
                    for r in want.iter_mut().filter(|r| r.0 != r.1) {
                        // Tile values of internal nodes are halves too; root tiles stay f32.
                        if (r.1 - r.0).x < 4095 {
                            r.2 = gasvdb::vdb::round_to_half(r.2);
                        }
                    }
                }
                assert_same(
                    &format!("{what} grid {}: written vs read", g.name),
                    &records(&back.grid),
                    &want,
                );
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn gasvdb_reads_what_openvdb_writes() {
    let (py, vdb_tool) = (pyopenvdb(), Tool::VdbToolCommand.path());
    let dir = temp_dir("ov-read");
    run(Command::new(&py)
        .arg(root().join("tools/openvdb/pyvdb.py"))
        .arg("make")
        .arg(&dir));
    let mut files: Vec<_> = [
        "leaves_blosc.vdb",
        "leaves_half_blosc.vdb",
        "tiles_and_affine.vdb",
    ]
    .iter()
    .map(|f| dir.join(f))
    .collect();
    // The same data through vdb_tool's other codecs and 16-bit output.
    for (codec, bits) in [
        ("zip", 32),
        ("none", 32),
        ("active", 32),
        ("zip", 16),
        ("blosc", 16),
    ] {
        let out = dir.join(format!("tool_{codec}_{bits}.vdb"));
        run(Command::new(&vdb_tool)
            .arg("-read")
            .arg(dir.join("leaves_blosc.vdb"))
            .arg("-write")
            .arg(format!("codec={codec}"))
            .arg(format!("bits={bits}"))
            .arg(&out));
        files.push(out);
    }
    let mut grids_seen = 0;
    for path in &files {
        let what = path.display().to_string();
        let dump = dir.join("dump.bin");
        run(Command::new(&py)
            .arg(root().join("tools/openvdb/pyvdb.py"))
            .arg("dump")
            .arg(path)
            .arg(&dump));
        let ours = vdb::read_file(path).unwrap_or_else(|e| panic!("{what}: {e}"));
        for (name, recs) in read_dump(&dump) {
            let g = ours
                .grid(&name)
                .unwrap_or_else(|| panic!("{what}: no grid {name}"));
            assert_same(&format!("{what} grid {name}"), &records(&g.grid), &recs);
            grids_seen += 1;
        }
    }
    assert_eq!(grids_seen, files.len() + 1);
    // The transforms OpenVDB wrote place voxels where OpenVDB says.
    let f = vdb::read_file(&dir.join("tiles_and_affine.vdb")).unwrap();
    let t = &f.grid("tiles").unwrap().grid.transform;
    let w = t.index_to_world(glam::DVec3::new(10.0, 10.0, 10.0));
    assert!((w - glam::DVec3::new(2.0, 0.0, 3.5)).length() < 1e-9, "{w}");
    let r = &f.grid("rotated").unwrap().grid.transform;
    let w = r.index_to_world(glam::DVec3::new(1.0, 0.0, 0.0));
    assert!(
        (w - glam::DVec3::new(0.5 + 0.08, 0.25 + 0.06, 0.0)).length() < 1e-9,
        "{w}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A vector grid with what the format has: varied vectors, inactive values of several kinds
/// (selection codes), tiles at three levels, negative coordinates.
fn vector_grid(storage: Storage) -> gasvdb::vdb::VdbGrid<glam::Vec3> {
    use gasvdb::grid::{Grid, Transform, Tree};
    use glam::{IVec3, Vec3};
    let mut tree = Tree::new(Vec3::ZERO);
    for i in -12..12 {
        for j in 0..20 {
            for k in -4..9 {
                let p = IVec3::new(i, j, k);
                if (i + j + k).rem_euclid(3) == 0 {
                    tree.set(
                        p,
                        Vec3::new(0.1 * i as f32, 0.05 * j as f32, -0.2 * k as f32),
                    );
                } else if (i * j).rem_euclid(7) == 1 {
                    tree.set_with_state(p, Vec3::new(-0.5, 0.25, 1.0), false);
                }
            }
        }
    }
    tree.set_tile(IVec3::new(256, 0, 0), 3, Vec3::new(1.0, 2.0, 3.0), true);
    tree.set_tile(IVec3::new(512, 0, 0), 7, Vec3::new(0.0, -1.0, 0.5), true);
    tree.set_tile(IVec3::new(-4096, 0, 0), 12, Vec3::new(4.0, 0.0, -4.0), true);
    gasvdb::vdb::VdbGrid {
        name: "vel".into(),
        metadata: Metadata::new(),
        grid: Grid {
            tree,
            transform: Transform::uniform(0.05),
        },
        storage,
    }
}

/// An active vector: voxel or tile extent and value.
type VecRecord = (glam::IVec3, glam::IVec3, [u32; 3]);

fn vec_records(t: &gasvdb::grid::Tree<glam::Vec3>, half_leaves: bool) -> Vec<VecRecord> {
    let bits = |v: glam::Vec3, half: bool| {
        v.to_array().map(|c| {
            if half {
                gasvdb::vdb::round_to_half(c).to_bits()
            } else {
                c.to_bits()
            }
        })
    };
    let mut out = Vec::new();
    t.visit_leaves(&mut |l| l.for_each_active(|p, v| out.push((p, p, bits(v, half_leaves)))));
    // Internal tiles are halves in a half grid; root tiles stay full floats.
    t.visit_active_tiles(&mut |o, log2, v| {
        out.push((
            o,
            o + glam::IVec3::splat((1 << log2) - 1),
            bits(v, half_leaves && log2 < 12),
        ))
    });
    out.sort_by_key(|(a, b, _)| (a.x, a.y, a.z, b.x, b.y, b.z));
    out
}

fn read_vec_dump(path: &std::path::Path) -> Vec<(String, Vec<VecRecord>)> {
    let bytes = std::fs::read(path).unwrap();
    let (mut at, mut out) = (0usize, Vec::new());
    while at < bytes.len() {
        let mut take = |n: usize| {
            let s = &bytes[at..at + n];
            at += n;
            s
        };
        let len = u32::from_le_bytes(take(4).try_into().unwrap()) as usize;
        let name = String::from_utf8(take(len).to_vec()).unwrap();
        let count = u64::from_le_bytes(take(8).try_into().unwrap()) as usize;
        let mut recs = Vec::with_capacity(count);
        for _ in 0..count {
            let r = take(36);
            let w = |k: usize| u32::from_le_bytes(r[4 * k..4 * k + 4].try_into().unwrap());
            let i = |k: usize| w(k) as i32;
            recs.push((
                glam::IVec3::new(i(0), i(1), i(2)),
                glam::IVec3::new(i(3), i(4), i(5)),
                [w(6), w(7), w(8)],
            ));
        }
        recs.sort_by_key(|(a, b, _)| (a.x, a.y, a.z, b.x, b.y, b.z));
        out.push((name, recs));
    }
    out
}

fn openvdb_reads_gasvdb_vector_grids_and_gasvdb_reads_openvdbs() {
    let (py, vdb_print) = (pyopenvdb(), Tool::VdbPrint.path());
    let dir = temp_dir("ov-vec");
    let pyvdb = root().join("tools/openvdb/pyvdb.py");
    for codec in CODECS {
        for half in [false, true] {
            let storage = Storage { codec, half };
            let g = vector_grid(storage);
            let path = dir.join(format!("vec-{codec:?}-{half}.vdb"));
            vdb::write_file_with(
                &path,
                &[vdb::GridRef::Vector(&g)],
                &Metadata::new(),
                &Default::default(),
            )
            .unwrap();
            let what = path.display().to_string();
            let listing = run(Command::new(&vdb_print).arg("-l").arg(&path));
            assert!(listing.contains("Tree_vec3s_5_4_3"), "{what}: {listing}");
            let dump = dir.join("vdump.bin");
            run(Command::new(&py)
                .arg(&pyvdb)
                .arg("dumpvec")
                .arg(&path)
                .arg(&dump));
            let theirs = read_vec_dump(&dump);
            assert_eq!(theirs.len(), 1, "{what}");
            let want = vec_records(&g.grid.tree, half);
            assert_eq!(
                theirs[0].1, want,
                "{what}: OpenVDB reads other vectors than were written"
            );
            let ours = vdb::read_file(&path).unwrap();
            let back = ours.grids[0].vector.as_ref().expect("a vector grid");
            assert_eq!(
                vec_records(&back.grid.tree, false),
                want,
                "{what}: gasvdb's reader"
            );
        }
    }
    // What OpenVDB writes (blosc, half), gasvdb reads value for value.
    run(Command::new(&py).arg(&pyvdb).arg("makevec").arg(&dir));
    for f in ["vel_blosc.vdb", "vel_half_blosc.vdb"] {
        let path = dir.join(f);
        let dump = dir.join("vdump.bin");
        run(Command::new(&py)
            .arg(&pyvdb)
            .arg("dumpvec")
            .arg(&path)
            .arg(&dump));
        let theirs = read_vec_dump(&dump);
        let ours = vdb::read_file(&path).unwrap();
        let g = ours.grids[0].vector.as_ref().expect("a vector grid");
        assert_eq!(vec_records(&g.grid.tree, false), theirs[0].1, "{f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn a_baked_frame_carries_a_velocity_grid_openvdb_reads() {
    let py = pyopenvdb();
    let dir = temp_dir("ov-frame");
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    run(Command::new(bin)
        .args([
            "bake",
            "smoke-column",
            "--resolution",
            "64",
            "--frames",
            "4",
            "--set",
            "object.noise_scale=[5.0, 5.0, 5.0]",
            "-q",
            "-o",
        ])
        .arg(dir.join("s.####.vdb")));
    let path = dir.join("s.0004.vdb");
    let dump = dir.join("vdump.bin");
    run(Command::new(&py)
        .arg(root().join("tools/openvdb/pyvdb.py"))
        .arg("dumpvec")
        .arg(&path)
        .arg(&dump));
    let theirs = read_vec_dump(&dump);
    let ours = vdb::read_file(&path).unwrap();
    let density = ours.grid("density").unwrap();
    assert_eq!(theirs.len(), 1);
    assert_eq!(theirs[0].0, "vel");
    // On the density's active voxels, the smoke's rise: 2 noise units/s over a scale of 5.
    assert_eq!(
        theirs[0].1.len() as u64,
        density.grid.tree.active_voxel_count()
    );
    let want = [0.0f32, 0.4, 0.0].map(f32::to_bits);
    assert!(theirs[0].1.iter().all(|r| r.2 == want));
    let mut positions: Vec<_> = theirs[0].1.iter().map(|r| r.0).collect();
    let mut active = Vec::new();
    density
        .grid
        .tree
        .visit_leaves(&mut |l| l.for_each_active(|p, _| active.push(p)));
    positions.sort_by_key(|p| (p.x, p.y, p.z));
    active.sort_by_key(|p| (p.x, p.y, p.z));
    assert_eq!(positions, active);
    std::fs::remove_dir_all(&dir).ok();
}

/// A glowing bake's grids (fire-column's `flame`, `temperature`, its frame's `vel`;
/// coloured-fog's Vec3s `color`) are listed by `vdb_print` and read by pyopenvdb value for
/// value as gasvdb wrote them, each on its own active voxels: the temperature where the
/// flame is, the colour on the density's.
fn a_glowing_bake_carries_flame_temperature_and_color_openvdb_reads() {
    let py = pyopenvdb();
    let vdb_print = Tool::VdbPrint.path();
    let dir = temp_dir("ov-glow");
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    run(Command::new(bin)
        .args([
            "bake",
            "fire-column",
            "--resolution",
            "64",
            "--frames",
            "3",
            "-q",
            "-o",
        ])
        .arg(dir.join("f.####.vdb")));
    run(Command::new(bin)
        .args(["bake", "coloured-fog", "--resolution", "48", "-q", "-o"])
        .arg(dir.join("c.vdb")));
    for (file, floats, vectors) in [
        (
            "f.0003.vdb",
            &["density", "flame", "temperature"][..],
            &["vel"][..],
        ),
        ("c.vdb", &["density"][..], &["color"][..]),
    ] {
        let path = dir.join(file);
        let listing = run(Command::new(&vdb_print).arg("-l").arg(&path));
        for name in floats.iter().chain(vectors) {
            assert!(
                listing.contains(name),
                "{file}: vdb_print lists no {name}: {listing}"
            );
        }
        let ours = vdb::read_file(&path).unwrap();
        let dump = dir.join("dump.bin");
        // pyopenvdb's dump of the file's float (`dump`) or vector (`dumpvec`) grids, to `dump`.
        let pyvdb = |verb: &str| {
            run(Command::new(&py)
                .arg(root().join("tools/openvdb/pyvdb.py"))
                .arg(verb)
                .arg(&path)
                .arg(&dump))
        };
        pyvdb("dump");
        let theirs = read_dump(&dump);
        let names: Vec<&str> = theirs.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, floats, "{file}");
        for (name, recs) in &theirs {
            let g = ours.grid(name).unwrap();
            assert!(!recs.is_empty(), "{file}: {name} is empty");
            assert_same(&format!("{file} grid {name}"), &records(&g.grid), recs);
        }
        pyvdb("dumpvec");
        let theirs = read_vec_dump(&dump);
        let names: Vec<&str> = theirs.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, vectors, "{file}");
        let density = ours.grid("density").unwrap();
        for (name, recs) in &theirs {
            assert_eq!(
                recs.len() as u64,
                density.grid.tree.active_voxel_count(),
                "{file}: {name}"
            );
            if *name == "color" {
                // Every colour lies on the preset's ramp between its two ends.
                for r in recs {
                    let c = r.2.map(f32::from_bits);
                    assert!(c.iter().all(|v| (0.3..=1.0).contains(v)), "{file}: {c:?}");
                }
            }
        }
    }
    // The temperature is active exactly where the flame is, in kelvin / 1000 between the
    // preset's tip and core temperatures.
    let e = gasvdb::load_preset("fire-column")
        .unwrap()
        .preset
        .emission
        .unwrap();
    let (lo, hi) = (e.tip_temperature / 1000.0, e.core_temperature / 1000.0);
    let f = vdb::read_file(&dir.join("f.0003.vdb")).unwrap();
    let (flame, t) = (f.grid("flame").unwrap(), f.grid("temperature").unwrap());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    flame
        .grid
        .tree
        .visit_leaves(&mut |l| l.for_each_active(|p, _| a.push(p)));
    t.grid.tree.visit_leaves(&mut |l| {
        l.for_each_active(|p, v| {
            assert!(
                (lo - 1e-4..=hi + 1e-4).contains(&v),
                "{p}: {v} outside {lo}..{hi}"
            );
            b.push(p)
        })
    });
    assert_eq!(a, b);
    std::fs::remove_dir_all(&dir).ok();
}

/// `gasvdb render` of files OpenVDB wrote.
fn vdb_files_written_by_openvdb_render() {
    let gasvdb = || Command::new(env!("CARGO_BIN_EXE_gasvdb"));
    let py = pyopenvdb();
    let dir = temp_dir("render-openvdb");
    run(Command::new(&py)
        .arg(root().join("tools/openvdb/pyvdb.py"))
        .arg("make")
        .arg(&dir));
    let out = dir.join("ov.exr");
    let o = gasvdb()
        .arg("render")
        .arg(dir.join("leaves_blosc.vdb"))
        .args(["--width", "80", "--height", "60", "-q", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = gasvdb::Image::from_exr(&std::fs::read(&out).unwrap()).unwrap();
    let covered = img.rgba.iter().filter(|p| p[3] > 0.05).count();
    assert!(covered > 100, "only {covered} pixels show the OpenVDB grid");
    assert!(
        img.rgba.iter().any(|p| p[0] > 0.0),
        "the OpenVDB grid is unlit"
    );
    // The grid with an affine transform renders too.
    let o = gasvdb()
        .arg("render")
        .arg(dir.join("tiles_and_affine.vdb"))
        .args([
            "--grid", "rotated", "--width", "32", "--height", "24", "-q", "-o",
        ])
        .arg(dir.join("r.png"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[
        (
            "openvdb_reads_every_variant_gasvdb_writes",
            &[Tool::PyOpenVdb, Tool::VdbPrint],
            openvdb_reads_every_variant_gasvdb_writes,
        ),
        (
            "gasvdb_reads_what_openvdb_writes",
            &[Tool::PyOpenVdb, Tool::VdbToolCommand],
            gasvdb_reads_what_openvdb_writes,
        ),
        (
            "openvdb_reads_gasvdb_vector_grids_and_gasvdb_reads_openvdbs",
            &[Tool::PyOpenVdb, Tool::VdbPrint],
            openvdb_reads_gasvdb_vector_grids_and_gasvdb_reads_openvdbs,
        ),
        (
            "a_baked_frame_carries_a_velocity_grid_openvdb_reads",
            &[Tool::PyOpenVdb],
            a_baked_frame_carries_a_velocity_grid_openvdb_reads,
        ),
        (
            "a_glowing_bake_carries_flame_temperature_and_color_openvdb_reads",
            &[Tool::PyOpenVdb, Tool::VdbPrint],
            a_glowing_bake_carries_flame_temperature_and_color_openvdb_reads,
        ),
        (
            "vdb_files_written_by_openvdb_render",
            &[Tool::PyOpenVdb],
            vdb_files_written_by_openvdb_render,
        ),
    ])
}
