//! OpenVDB 10 itself (Debian's `vdb_print`, `vdb_tool` and `pyopenvdb`) against gasvdb's
//! writer and reader, value by value. Skips when the tools are missing, unless
//! GASVDB_REQUIRE_INTEROP=1 (CI), when it fails.

mod common;

use std::process::Command;

use common::*;
use gasvdb::vdb::{self, Codec, Metadata, Storage};

const CODECS: [Codec; 3] = [Codec::Zip, Codec::Blosc, Codec::None];

#[test]
fn openvdb_reads_every_variant_gasvdb_writes() {
    let (Some(py), Some(vdb_print)) = (
        pyopenvdb(),
        on_path("vdb_print").or_else(|| missing("vdb_print")),
    ) else {
        return;
    };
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
                        r.2 = gasvdb::vdb::codec::round_to_half(r.2);
                    }
                    for r in want.iter_mut().filter(|r| r.0 != r.1) {
                        // Tile values of internal nodes are halves too; root tiles stay f32.
                        if (r.1 - r.0).x < 4095 {
                            r.2 = gasvdb::vdb::codec::round_to_half(r.2);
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

#[test]
fn gasvdb_reads_what_openvdb_writes() {
    let (Some(py), Some(vdb_tool)) = (
        pyopenvdb(),
        on_path("vdb_tool").or_else(|| missing("vdb_tool")),
    ) else {
        return;
    };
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
