//! `.nvdb` files written natively, against NanoVDB's own tools (Debian's libnanovdb-tools,
//! NanoVDB 32.4): `nanovdb_validate` passes them (full checksum), `nanovdb_print` reports
//! the active voxels and index boxes of the `.vdb`, `nanovdb_convert` of our `.vdb` writes
//! the same float and Fp16 grids byte for byte but for the checksum and the last bit of
//! the inverse map,
//! our reader reads what it writes value for value, and its conversion of our `.nvdb` back
//! to `.vdb` holds our values.

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use gasvdb::nanovdb::{NanoGrid, read_bytes};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

/// Every active voxel of a grid read from an `.nvdb`, with its value's bits.
fn voxels(g: &NanoGrid) -> Vec<(glam::IVec3, [u32; 3])> {
    let mut out = Vec::new();
    if let Some(grid) = &g.grid {
        grid.tree.visit_leaves(&mut |l| {
            l.for_each_active(|ijk, v: f32| out.push((ijk, [v.to_bits(), 0, 0])))
        });
    }
    if let Some((tree, _)) = &g.vector {
        tree.visit_leaves(&mut |l| {
            l.for_each_active(|ijk, v: glam::Vec3| out.push((ijk, v.to_array().map(f32::to_bits))))
        });
    }
    out.sort_by_key(|(p, _)| (p.x, p.y, p.z));
    out
}

/// Each grid's buffer of an `.nvdb` file (one segment or several), by name: the framing
/// read here by hand, so that the comparison does not rest on our reader.
fn grid_buffers(path: &Path) -> Vec<(String, Vec<u8>)> {
    let d = std::fs::read(path).unwrap();
    let u = |at: usize, n: usize| {
        d[at..at + n]
            .iter()
            .rev()
            .fold(0u64, |a, &b| a << 8 | u64::from(b))
    };
    let (mut at, mut out) = (0usize, Vec::new());
    while at < d.len() {
        let count = u(at + 12, 2) as usize;
        at += 16;
        let mut metas = Vec::new();
        for _ in 0..count {
            let (size, name_size) = (u(at + 8, 8) as usize, u(at + 136, 4) as usize);
            let name = String::from_utf8_lossy(&d[at + 176..at + 176 + name_size - 1]).into_owned();
            metas.push((name, size));
            at += 176 + name_size;
        }
        for (name, size) in metas {
            out.push((name, d[at..at + size].to_vec()));
            at += size;
        }
    }
    out
}

fn read(path: &Path) -> Vec<NanoGrid> {
    read_bytes(&std::fs::read(path).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn nanovdb_tools_accept_and_agree_with_our_nvdb_files() {
    let dir = temp_dir("nanovdb");
    let cases: &[(&str, &[&str])] = &[
        ("steam-teacup", &["--frames", "2-2", "-o", "tea.####.vdb"]),
        ("smoke-column", &["-o", "smoke.vdb"]),
        ("fog-knot", &["--resolution", "48", "-o", "knot.vdb"]),
        ("basic-gas-pow2", &["-o", "cube.vdb"]),
    ];
    for (preset, args) in cases {
        run(gasvdb()
            .current_dir(&dir)
            .args(["bake", preset, "--no-shadows", "-q"])
            .args(*args));
        let vdb = match *preset {
            "steam-teacup" => "tea.0002.vdb",
            "smoke-column" => "smoke.vdb",
            "fog-knot" => "knot.vdb",
            _ => "cube.vdb",
        };
        let ours = dir.join(format!("{preset}.nvdb"));
        run(gasvdb()
            .current_dir(&dir)
            .args(["export", "nanovdb", vdb, "-o"])
            .arg(&ours));
        let v = run(Command::new("nanovdb_validate").arg("-v").arg(&ours));
        let passed = v.matches(": passed").count();
        let expected = if *preset == "steam-teacup" { 2 } else { 1 };
        assert_eq!(passed, expected, "{preset}: {v}");
        // nanovdb_print's active voxels and index boxes are gasvdb info's.
        let printed = run(Command::new("nanovdb_print").arg("-l").arg(&ours));
        let info: serde_json::Value = serde_json::from_str(&run(gasvdb()
            .current_dir(&dir)
            .args(["info", vdb, "--json"])))
        .unwrap();
        // (`info` gives a vector grid no box; `vel` has the density's topology.)
        let density_box = info["grids"][0]["index_bbox"].clone();
        for g in info["grids"].as_array().unwrap() {
            let name = g["name"].as_str().unwrap();
            let line = printed
                .lines()
                .find(|l| l.split_whitespace().nth(1) == Some(name))
                .unwrap_or_else(|| panic!("{preset}: no {name} in\n{printed}"));
            let active = g["active_voxels"].as_u64().unwrap();
            assert!(
                line.split_whitespace().any(|w| w == active.to_string()),
                "{preset} {name}: {active} in {line}"
            );
            let bbox = if g["index_bbox"].is_null() {
                &density_box
            } else {
                &g["index_bbox"]
            };
            let (lo, hi) = (&bbox[0], &bbox[1]);
            let bbox = format!(
                "({},{},{}) -> ({},{},{})",
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            );
            assert!(line.contains(&bbox), "{preset} {name}: {bbox} in {line}");
        }
        // NanoVDB's conversion of our .vdb: our reader reads it, value for value ours.
        let theirs = dir.join(format!("{preset}-theirs.nvdb"));
        run(Command::new("nanovdb_convert")
            .arg("-f")
            .arg(dir.join(vdb))
            .arg(&theirs));
        let (a, b) = (read(&ours), read(&theirs));
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.name, y.name);
            assert_eq!(x.active_voxels, y.active_voxels, "{preset} {}", x.name);
            let (vx, vy) = (voxels(x), voxels(y));
            assert!(!vx.is_empty());
            assert!(vx == vy, "{preset} {}: values differ", x.name);
        }
        // Fp16: our quantization is NanoVDB's, byte for byte but for the checksum (ours is
        // the full one, nanovdb_convert's the partial one).
        let ours_h = dir.join(format!("{preset}-fp16.nvdb"));
        let theirs_h = dir.join(format!("{preset}-fp16-theirs.nvdb"));
        run(gasvdb()
            .current_dir(&dir)
            .args(["export", "nanovdb", vdb, "--half", "-o"])
            .arg(&ours_h));
        let v = run(Command::new("nanovdb_validate").arg("-v").arg(&ours_h));
        assert_eq!(
            v.matches(": passed").count(),
            expected,
            "{preset} fp16: {v}"
        );
        run(Command::new("nanovdb_convert")
            .args(["-f", "--fp16"])
            .arg(dir.join(vdb))
            .arg(&theirs_h));
        let (a, b) = (grid_buffers(&ours_h), grid_buffers(&theirs_h));
        assert_eq!(a.len(), b.len());
        // (Vec3f grids may differ in the last bits of a σ: the float grids may not.)
        for ((name, x), (_, y)) in a.iter().zip(&b).filter(|((n, _), _)| n != "vel") {
            assert_eq!(x.len(), y.len(), "{preset} {name}");
            let differ: Vec<usize> = (0..x.len()).filter(|&i| x[i] != y[i]).collect();
            // The checksum, and the last bit of the inverse map's doubles (OpenVDB inverts
            // the 4×4 matrix; we divide).
            assert!(
                differ
                    .iter()
                    .all(|i| (8..16).contains(i) || (456..528).contains(i)),
                "{preset} fp16 {name}: bytes {:?} differ",
                &differ[..differ.len().min(40)]
            );
        }
        let (a, b) = (read(&ours_h), read(&theirs_h));
        for (x, y) in a.iter().zip(&b) {
            assert!(
                voxels(x) == voxels(y),
                "{preset} fp16 {}: values differ",
                x.name
            );
        }
        // And back: NanoVDB's conversion of our .nvdb to .vdb holds our values.
        let back = dir.join(format!("{preset}-back.vdb"));
        run(Command::new("nanovdb_convert")
            .arg("-f")
            .arg(&ours)
            .arg(&back));
        let file = gasvdb::vdb::read_file(&back).unwrap();
        let original = gasvdb::vdb::read_file(&dir.join(vdb)).unwrap();
        for g in &original.grids {
            if let Some(ours) = &g.grid {
                let again = file
                    .grid(&g.name)
                    .unwrap_or_else(|| panic!("{preset}: {} not converted back", g.name));
                assert_eq!(
                    records(&again.grid),
                    records(&ours.grid),
                    "{preset} {}",
                    g.name
                );
            }
        }
    }
    // A bake written as NanoVDB straight away: every grid passes.
    let direct = "bake steam-teacup --frames 3-3 --format nanovdb -o direct.####.nvdb -q --resolution 40 --shadow-resolution 16";
    run(gasvdb().current_dir(&dir).args(direct.split(' ')));
    let v = run(Command::new("nanovdb_validate")
        .arg("-v")
        .arg(dir.join("direct.0003.nvdb")));
    assert_eq!(v.matches(": passed").count(), 4, "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Grids without leaves (patchy-fog at 8 voxels holds no gas: an empty density and a
/// shadow table of tiles only) are written as NanoVDB's own converter writes them — no
/// checksum tail, byte for byte `nanovdb_convert`'s — and pass `nanovdb_validate` (which
/// aborted on a full checksum of a leafless tree).
fn grids_without_leaves_pass_nanovdb_validate() {
    let dir = temp_dir("nanovdb-empty");
    let bake = "bake patchy-fog --resolution 8 --format nanovdb -o pf.nvdb -q";
    run(gasvdb().current_dir(&dir).args(bake.split(' ')));
    let v = run(Command::new("nanovdb_validate")
        .arg("-v")
        .arg(dir.join("pf.nvdb")));
    assert_eq!(v.matches(": passed").count(), 2, "{v}");
    let g = read(&dir.join("pf.nvdb"));
    assert_eq!(g[0].active_voxels, 0, "the density is empty");
    run(gasvdb()
        .current_dir(&dir)
        .args("bake patchy-fog --resolution 8 -o pf.vdb -q".split(' ')));
    for input in ["pf.vdb", "pf.shadows.vdb"] {
        let ours = dir.join(format!("ours-{input}.nvdb"));
        let theirs = dir.join(format!("theirs-{input}.nvdb"));
        run(gasvdb()
            .arg("export")
            .arg("nanovdb")
            .arg(dir.join(input))
            .arg("-o")
            .arg(&ours));
        run(Command::new("nanovdb_convert")
            .arg("-f")
            .arg(dir.join(input))
            .arg(&theirs));
        run(Command::new("nanovdb_validate").arg("-v").arg(&ours));
        assert_eq!(
            grid_buffers(&ours),
            grid_buffers(&theirs),
            "{input}: ours and nanovdb_convert's grids"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A glowing bake written as NanoVDB (`bake --format nanovdb`): fire-column's frame holds
/// `density`, `vel`, `flame`, `temperature` and its shadow table, coloured-fog's a Vec3s
/// `color`; `nanovdb_validate` passes every grid and `nanovdb_print` lists each, with the
/// active voxels our reader finds.
fn glowing_bakes_as_nanovdb_pass_nanovdb_validate() {
    let dir = temp_dir("nanovdb-glow");
    for (preset, args, grids) in [
        (
            "fire-column",
            &["--resolution", "64", "--frames", "2", "-o", "f.####.nvdb"][..],
            &["density", "vel", "flame", "temperature", "shadow.moon"][..],
        ),
        (
            "coloured-fog",
            &["--resolution", "48", "-o", "c.nvdb"][..],
            &["density", "color", "shadow.key"][..],
        ),
    ] {
        run(gasvdb()
            .current_dir(&dir)
            .args(["bake", preset, "--format", "nanovdb", "-q"])
            .args(args));
        let file = dir.join(if preset == "fire-column" {
            "f.0002.nvdb"
        } else {
            "c.nvdb"
        });
        let v = run(Command::new("nanovdb_validate").arg("-v").arg(&file));
        assert_eq!(v.matches(": passed").count(), grids.len(), "{preset}: {v}");
        let printed = run(Command::new("nanovdb_print").arg("-l").arg(&file));
        let ours = read(&file);
        let names: Vec<&str> = ours.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, grids, "{preset}");
        for g in &ours {
            let line = printed
                .lines()
                .find(|l| l.split_whitespace().any(|w| w == g.name))
                .unwrap_or_else(|| {
                    panic!("{preset}: nanovdb_print lists no {}: {printed}", g.name)
                });
            let count = voxels(g).len();
            assert!(count > 0, "{preset}: {} is empty", g.name);
            if !g.name.starts_with("shadow.") {
                // (A table may hold tiles too, which nanovdb_print counts.)
                assert!(
                    line.contains(&count.to_string()),
                    "{preset} {}: {count} in {line}",
                    g.name
                );
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[
        (
            "nanovdb_tools_accept_and_agree_with_our_nvdb_files",
            &[Tool::NanoVdb],
            nanovdb_tools_accept_and_agree_with_our_nvdb_files,
        ),
        (
            "glowing_bakes_as_nanovdb_pass_nanovdb_validate",
            &[Tool::NanoVdb],
            glowing_bakes_as_nanovdb_pass_nanovdb_validate,
        ),
        (
            "grids_without_leaves_pass_nanovdb_validate",
            &[Tool::NanoVdb],
            grids_without_leaves_pass_nanovdb_validate,
        ),
    ])
}
