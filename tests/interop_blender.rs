//! Blender 5.0.1 (the `bpy` module) imports what gasvdb writes: the grids are listed and
//! load, and the object's bounds are the baked leaves' bounds, padded by half a voxel
//! (how Blender measures a volume, reference §16).

mod common;

use std::process::Command;

use common::*;
use gasvdb::grid::{Leaf, Node};
use gasvdb::vdb::{self, Codec, Metadata, Storage, VdbGrid};
use glam::{DVec3, IVec3};

/// The numbers of the JSON array `key` in a line `inspect_vdb.py` printed.
fn json_vec3(line: &str, key: &str) -> DVec3 {
    let s = &line[line
        .find(&format!("\"{key}\": ["))
        .expect("key in Blender's answer")
        + key.len()
        + 5..];
    let v: Vec<f64> = s[..s.find(']').expect("closing bracket")]
        .split(',')
        .map(|x| x.trim().parse().expect("a number"))
        .collect();
    DVec3::new(v[0], v[1], v[2])
}

/// The world box Blender reports: leaves' and tiles' index box, ±0.5 voxel, in world.
fn blender_bounds(g: &VdbGrid) -> (DVec3, DVec3) {
    let (mut lo, mut hi) = (IVec3::MAX, IVec3::MIN);
    g.grid.tree.visit_leaves(&mut |l: &Leaf| {
        lo = lo.min(l.origin());
        hi = hi.max(l.origin() + IVec3::splat(7));
    });
    g.grid.tree.visit_active_tiles(&mut |o, log2, _| {
        lo = lo.min(o);
        hi = hi.max(o + IVec3::splat((1 << log2) - 1));
    });
    g.grid.transform.world_bounds(lo, hi)
}

fn blender_imports_gasvdb_files() {
    let py = bpy();
    let dir = temp_dir("blender");
    let cases = [
        (
            "zip",
            Storage {
                codec: Codec::Zip,
                half: false,
            },
            false,
        ),
        (
            "blosc-half",
            Storage {
                codec: Codec::Blosc,
                half: true,
            },
            false,
        ),
        (
            "two-grids",
            Storage {
                codec: Codec::None,
                half: false,
            },
            true,
        ),
    ];
    for (label, storage, second) in cases {
        let density = baked("steam-teacup", 48, storage);
        let mut grids = vec![density.clone()];
        if second {
            grids.push(shadow_of("steam-teacup", &density, 32));
        }
        let path = dir.join(format!("{label}.vdb"));
        vdb::write_file(&path, &grids, &Metadata::new()).unwrap();
        let out = run(Command::new(&py)
            .arg(root().join("tools/blender/inspect_vdb.py"))
            .arg(&path));
        let line = out
            .lines()
            .find_map(|l| l.strip_prefix("GASVDB_JSON "))
            .unwrap_or_else(|| panic!("{label}: no result from Blender: {out}"));
        let names: Vec<&str> = grids.iter().map(|g| g.name.as_str()).collect();
        let want_grids = format!(
            "\"grids\": [{}]",
            names
                .iter()
                .map(|n| format!("\"{n}\""))
                .collect::<Vec<_>>()
                .join(", ")
        );
        assert!(line.contains(&want_grids), "{label}: {line}");
        assert!(
            line.contains("\"loaded\": true") && line.contains("\"error\": \"\""),
            "{label}: {line}"
        );
        // Blender bounds the union of all grids.
        let (mut lo, mut hi) = blender_bounds(&grids[0]);
        for g in &grids[1..] {
            let (a, b) = blender_bounds(g);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        let (blo, bhi) = (json_vec3(line, "min"), json_vec3(line, "max"));
        assert!(
            (blo - lo).abs().max_element() < 1e-5 && (bhi - hi).abs().max_element() < 1e-5,
            "{label}: Blender {blo}..{bhi}, baked {lo}..{hi}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Cycles (single scattering) against gasvdb on the smoke column and the steam: the file
/// baked Z-up for Blender, the scene built by tools/blender/import_gas.py.
fn cycles_agrees_with_gasvdb() {
    let py = bpy();
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let dir = temp_dir("cycles");
    // The chapter's column and steam, and the envelope, path and vessel presets.
    for preset in [
        "smoke-column",
        "steam-teacup",
        "fog-knot",
        "smoke-path",
        "steam-mug",
    ] {
        let zup = dir.join(format!("{preset}-z.vdb"));
        run(Command::new(bin)
            .args(["bake", preset, "--up", "z", "-q", "-o"])
            .arg(&zup));
        // The gas rises along Blender's +Z: its bounds are taller in z than deep in y.
        let out = run(Command::new(&py)
            .arg(root().join("tools/blender/inspect_vdb.py"))
            .arg(&zup));
        let line = out
            .lines()
            .find_map(|l| l.strip_prefix("GASVDB_JSON "))
            .unwrap()
            .to_string();
        let (lo, hi) = (json_vec3(&line, "min"), json_vec3(&line, "max"));
        if preset == "smoke-column" {
            assert!(
                hi.z - lo.z > 3.0 * (hi.y - lo.y),
                "{preset} does not rise along +Z: {lo} {hi}"
            );
        }
        let cycles = dir.join(format!("{preset}-cycles.exr"));
        let out = run(Command::new(&py)
            .env("GASVDB", bin)
            .arg(root().join("tools/blender/import_gas.py"))
            .arg(&zup)
            .args([
                "--width",
                "160",
                "--height",
                "120",
                "--samples",
                "64",
                "--render",
            ])
            .arg(&cycles));
        assert!(
            out.contains("GASVDB saved") && dir.join(format!("{preset}-z.blend")).exists(),
            "{out}"
        );
        let ours = dir.join(format!("{preset}-gasvdb.exr"));
        let d = against_cycles(preset, &zup, ["160", "120"], &[], &ours, &cycles);
        assert!(
            d.psnr >= 35.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
            "{preset}: {d:?}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// gasvdb's render of `file` at `size` (width, height; 16 spp, black ambient and background,
/// no surfaces, then the flags `extra`) to `ours`, against Cycles' image `cycles`, 4×4-binned: printed, returned.
fn against_cycles(
    label: &str,
    file: &std::path::Path,
    size: [&str; 2],
    extra: &[&str],
    ours: &std::path::Path,
    cycles: &std::path::Path,
) -> gasvdb::Difference {
    use gasvdb::render::Image;
    use gasvdb::{binned, compare};
    run(Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .arg("render")
        .arg(file)
        .args([
            "--width",
            size[0],
            "--height",
            size[1],
            "--spp",
            "16",
            "--ambient",
            "0,0,0",
            "--background",
            "0,0,0",
            "--no-surfaces",
            "-q",
        ])
        .args(extra)
        .arg("-o")
        .arg(ours));
    let read = |p: &std::path::Path| Image::from_exr(&std::fs::read(p).unwrap()).unwrap();
    let d = compare(&binned(&read(ours), 4), &binned(&read(cycles), 4)).unwrap();
    eprintln!(
        "{label}: gasvdb vs Cycles binned PSNR {:.2} dB, mean ratio {:.4}",
        d.psnr, d.mean_ratio
    );
    d
}

/// gasvdb's render of a Z-up file and Cycles' of the scene `import_gas.py` builds from it
/// (`python` a bpy 4.2 or 5.0 venv; `import` more of its options), at 120×160: (binned
/// PSNR, mean ratio), printed.
fn ours_and_cycles(
    python: &std::path::Path,
    dir: &std::path::Path,
    label: &str,
    bake: &[&str],
    import: &[&str],
) -> gasvdb::Difference {
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let frames = bake.contains(&"--frames");
    let pattern = dir.join(if frames {
        format!("{label}.####.vdb")
    } else {
        format!("{label}.vdb")
    });
    run(Command::new(bin)
        .args(bake)
        .args(["--up", "z", "-q", "-o"])
        .arg(&pattern));
    let file = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            n.starts_with(&format!("{label}.")) && n.ends_with(".vdb") && !n.contains("shadows")
        })
        .unwrap();
    let cycles = dir.join(format!("{label}-cycles.exr"));
    let imported = run(Command::new(python)
        .env("GASVDB", bin)
        .arg(root().join("tools/blender/import_gas.py"))
        .arg(&file)
        .args([
            "--width",
            "120",
            "--height",
            "160",
            "--samples",
            "64",
            "--no-motion-blur",
        ])
        .args(import)
        .arg("--blend")
        .arg(dir.join(format!("{label}.blend")))
        .arg("--render")
        .arg(&cycles));
    // Blender's importer shows every grid of the file by name.
    let line = imported
        .lines()
        .find_map(|l| l.strip_prefix("GASVDB_JSON "))
        .unwrap_or_else(|| panic!("{label}: {imported}"));
    let seen: serde_json::Value = serde_json::from_str(line).unwrap();
    let ours_grids: Vec<String> = gasvdb::read_vdb(&file)
        .unwrap()
        .grids
        .iter()
        .map(|g| g.name.clone())
        .collect();
    let mut theirs: Vec<String> = seen["grids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_str().unwrap().to_string())
        .collect();
    let mut want = ours_grids.clone();
    want.sort();
    theirs.sort();
    assert_eq!(theirs, want, "{label}: Blender's grids");
    let ours = dir.join(format!("{label}-gasvdb.exr"));
    against_cycles(label, &file, ["120", "160"], &[], &ours, &cycles)
}

/// Gas that glows and has colour, in Cycles 5.0 as in gasvdb: fire-column's frame 6
/// (emission and scattering: the extension's material, a Principled Volume's blackbody
/// added to the lobes) and coloured-fog (the `color` attribute scaling the scattering)
/// within 40 dB binned PSNR; fire-column with scattering off (albedo 0: its absorption and
/// its emission alone) within 0.5 % in the mean, which holds the blackbody curve and its
/// intensity to Cycles'. Blender 4.2 looks up the temperature trilinearly, not
/// stochastically as 5.0 does: its fire is within 40 dB and 6 % in the mean, its fog
/// within 33 dB and 2 %.
fn cycles_renders_glowing_gas_as_gasvdb_does() {
    let dir = temp_dir("cycles-glow");
    let fire = ["bake", "fire-column", "--frames", "6-6"];
    let d = ours_and_cycles(&bpy(), &dir, "fire", &fire, &[]);
    assert!(
        d.psnr >= 40.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
        "fire: {d:?}"
    );
    let fog = ["bake", "coloured-fog", "--resolution", "128"];
    let d = ours_and_cycles(&bpy(), &dir, "fog", &fog, &[]);
    assert!(
        d.psnr >= 40.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
        "coloured fog: {d:?}"
    );
    let emission = [
        "bake",
        "fire-column",
        "--frames",
        "6-6",
        "--set",
        "render.albedo=0",
    ];
    let d = ours_and_cycles(&bpy(), &dir, "emission", &emission, &[]);
    assert!(
        d.psnr >= 40.0 && (d.mean_ratio - 1.0).abs() <= 0.005,
        "pure emission: {d:?}"
    );
    let old = Tool::Bpy42.path();
    let d = ours_and_cycles(&old, &dir, "fire42", &fire, &[]);
    assert!(
        d.psnr >= 40.0 && (d.mean_ratio - 1.0).abs() <= 0.06,
        "fire on 4.2: {d:?}"
    );
    let d = ours_and_cycles(&old, &dir, "fog42", &fog, &[]);
    // (4.2's render is noisier and placed about a voxel off 5.0's: 35 dB where 5.0 gives 48.)
    assert!(
        d.psnr >= 33.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
        "coloured fog on 4.2: {d:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Seeded flames of any shape and temperature (over a random lattice, some over another
/// model's gas than the flame's soot), scattering off: Cycles 5.0's pure emission is within
/// 0.5 % of gasvdb's in the mean and 40 dB binned, as on fire-column: the blackbody holds
/// beyond the presets.
fn seeded_flames_emit_as_cycles_does() {
    let dir = temp_dir("cycles-seeded-flames");
    let mut rng = gasvdb::Drand48::seeded(371);
    for case in 0..4 {
        let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
        let (radius, height) = (r(0.08, 0.25), r(0.3, 0.9));
        let (tip, core) = (r(1000.0, 2000.0), r(1800.0, 5000.0));
        let model = if case % 2 == 0 {
            format!(
                "[model.flame]\nradius = {radius}\nflame_height = {height}\nmax_density = {}\n",
                r(0.2, 2.0)
            )
        } else {
            format!(
                "[model.basic_gas]\nmax_density = {}\nexponent = 2.0\n",
                r(0.1, 0.5)
            )
        };
        let toml = format!(
            "{model}[emission]\nradius = {radius}\nheight = {height}\nwander = {}\nflicker = {}\nsharpness = {}\ncore_temperature = {core}\ntip_temperature = {tip}\nintensity = {}\n\
             [object]\nbounds_min = [-0.6, 0.0, -0.6]\nbounds_max = [0.6, 1.6, 0.6]\nnoise_scale = [{ns}, {ns}, {ns}]\nnoise_seed = {case}\n\
             [grid]\nresolution = 96\n\
             [[light]]\nname = \"key\"\ntype = \"sun\"\ndirection = [0.0, -1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n\
             [camera]\nposition = [0.0, 0.8, 3.0]\nlook_at = [0.0, 0.8, 0.0]\nfov_deg = 35.0\n\
             [render]\nextinction = {}\nalbedo = 0.0\n",
            r(0.0, 0.2),
            r(0.0, 0.45),
            r(0.5, 4.0),
            r(5.0, 80.0),
            r(1.0, 6.0),
            ns = r(3.0, 12.0),
        );
        let path = dir.join(format!("flame-{case}.toml"));
        std::fs::write(&path, &toml).unwrap();
        let label = format!("seeded-{case}");
        let preset = path.to_str().unwrap();
        let d = ours_and_cycles(
            &bpy(),
            &dir,
            &label,
            &["bake", preset, "--frames", "4-4"],
            &[],
        );
        assert!(
            d.psnr >= 40.0 && (d.mean_ratio - 1.0).abs() <= 0.005,
            "case {case}: {d:?}\n{toml}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A frame sequence baked Z-up imports into Blender as one volume sequence (Blender's
/// sequence detection), and Cycles renders the frame asked for: frame 2 of three frames
/// half a second apart agrees with gasvdb's frame 2 far better than with its frame 3.
fn blender_imports_a_frame_sequence_and_renders_its_frames() {
    let py = bpy();
    use gasvdb::render::Image;
    use gasvdb::{binned, compare};
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let dir = temp_dir("sequence");
    let bake = |up: &str, pattern: &str| {
        run(Command::new(bin)
            .args([
                "bake",
                "smoke-column",
                "--frames",
                "1-3",
                "--resolution",
                "96",
            ])
            .args(["--set", "animation.fps=2", "--up", up, "-q", "-o"])
            .arg(dir.join(pattern)));
    };
    bake("z", "z.####.vdb");
    bake("y", "y.####.vdb");
    let cycles = dir.join("cycles-2.exr");
    let out = run(Command::new(&py)
        .env("GASVDB", bin)
        .arg(root().join("tools/blender/import_gas.py"))
        .arg(dir.join("z.####.vdb"))
        .args([
            "--frame",
            "2",
            "--width",
            "120",
            "--height",
            "160",
            "--samples",
            "32",
            "--render",
        ])
        .arg(&cycles));
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("GASVDB_JSON "))
        .unwrap_or_else(|| panic!("no JSON line: {out}"));
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(v["is_sequence"], true, "{line}");
    assert_eq!(v["frame_duration"], 3, "{line}");
    assert_eq!(v["scene_frames"], serde_json::json!([1, 3, 2]), "{line}");
    assert!(
        v["grids"]
            .as_array()
            .unwrap()
            .iter()
            .any(|g| g == "density"),
        "{line}"
    );
    let read = |p: &std::path::Path| Image::from_exr(&std::fs::read(p).unwrap()).unwrap();
    let ours = |frame: u32| {
        let path = dir.join(format!("gasvdb-{frame}.exr"));
        run(Command::new(bin)
            .arg("render")
            .arg(dir.join(format!("y.{frame:04}.vdb")))
            .args([
                "--width",
                "120",
                "--height",
                "160",
                "--spp",
                "8",
                "--ambient",
                "0,0,0",
            ])
            .args(["--background", "0,0,0", "--no-surfaces", "-q", "-o"])
            .arg(&path));
        read(&path)
    };
    let c = binned(&read(&cycles), 4);
    let same = compare(&binned(&ours(2), 4), &c).unwrap();
    let other = compare(&binned(&ours(3), 4), &c).unwrap();
    eprintln!(
        "Cycles frame 2 vs gasvdb frame 2: {:.2} dB, vs frame 3: {:.2} dB",
        same.psnr, other.psnr
    );
    assert!(same.psnr > other.psnr + 3.0, "{same:?} vs {other:?}");
    assert!((same.mean_ratio - 1.0).abs() < 0.05, "{same:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A plain `volume_import` of a default bake sees exactly one grid, `density` (the shadow
/// tables are in the sidecar), and the density is render-ready: τ times the raw one.
fn a_plain_import_of_a_default_bake_loads_only_the_density() {
    let py = bpy();
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let dir = temp_dir("plain-import");
    let file = dir.join("steam.vdb");
    run(Command::new(bin)
        .args([
            "bake",
            "steam-teacup",
            "--resolution",
            "48",
            "--up",
            "Z",
            "-q",
            "-o",
        ])
        .arg(&file));
    let out = run(Command::new(&py)
        .arg(root().join("tools/blender/inspect_vdb.py"))
        .arg(&file));
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("GASVDB_JSON "))
        .unwrap_or_else(|| panic!("no JSON line: {out}"));
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(v["grids"], serde_json::json!(["density"]), "{line}");
    assert_eq!(v["loaded"], true, "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The Blender extension as an artist gets it: the zip `tools/blender/build_extension.sh`
/// builds installs offline into a fresh user folder, and its operator bakes a two-frame
/// smoke column with gasvdb and imports it as one volume sequence (density and vel, the
/// velocity wired) with a Principled Volume, in a collection of its own with the preset's
/// lights and camera; a misspelt preset reports gasvdb's own message.
fn the_blender_extension_installs_and_bakes_a_preset() {
    let py = bpy();
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let dir = temp_dir("extension");
    let _ = bin;
    let zip = extension_zip(&dir);
    let home = dir.join("home");
    std::fs::create_dir_all(&home).unwrap();
    let files = dir.join("files");
    let out = run(Command::new(&py)
        .env("HOME", &home)
        .env("PATH", "/usr/bin:/bin")
        .arg(root().join("tools/blender/try_extension.py"))
        .arg(&zip)
        .arg(&files)
        .args(["smoke-column", "64", "1", "2"]));
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("GASVDB_JSON "))
        .unwrap_or_else(|| panic!("no JSON line: {out}"));
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    assert_eq!(v["install"], serde_json::json!(["FINISHED"]), "{line}");
    assert_eq!(v["operator"], serde_json::json!(["FINISHED"]), "{line}");
    let vol = &v["volumes"][0];
    assert_eq!(vol["name"], "smoke-column", "{line}");
    assert_eq!(
        vol["collection"],
        serde_json::json!(["gasvdb smoke-column"]),
        "{line}"
    );
    assert_eq!(vol["is_sequence"], true, "{line}");
    assert_eq!(vol["frame_duration"], 2, "{line}");
    assert_eq!(
        vol["grids"],
        serde_json::json!(["density", "vel"]),
        "{line}"
    );
    assert_eq!(vol["velocity_grid"], "vel", "{line}");
    assert!(
        vol["nodes"]
            .to_string()
            .contains("ShaderNodeVolumePrincipled"),
        "{line}"
    );
    assert_eq!(v["lights"], serde_json::json!(["key"]), "{line}");
    assert_eq!(v["camera"], "smoke-column camera", "{line}");
    assert_eq!(
        v["scene"],
        serde_json::json!({"frames": [1, 2], "fps": 24, "motion_blur": true, "world": true}),
        "a sequence sets the scene to play it: {line}"
    );
    assert!(
        v["error"]
            .to_string()
            .contains("did you mean `smoke-column`?"),
        "{line}"
    );
    assert!(
        files.join("smoke-column.0001.vdb").exists()
            && files.join("smoke-column.0002.vdb").exists()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A render-ready file renders right with Blender's untouched Principled Volume (Density
/// 1, Color 0.5, anisotropy 0): Cycles agrees with gasvdb rendering the same scene with
/// albedo 0.5 and an isotropic phase, at the README's tolerance.
fn a_plain_principled_volume_renders_a_default_bake_as_gasvdb_does() {
    let py = bpy();
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let dir = temp_dir("principled");
    let (zup, yup) = (dir.join("smoke-z.vdb"), dir.join("smoke.vdb"));
    run(Command::new(bin)
        .args(["bake", "smoke-column", "--up", "z", "-q", "-o"])
        .arg(&zup));
    run(Command::new(bin)
        .args(["bake", "smoke-column", "-q", "-o"])
        .arg(&yup));
    let cycles = dir.join("cycles.exr");
    run(Command::new(&py)
        .env("GASVDB", bin)
        .arg(root().join("tools/blender/import_gas.py"))
        .arg(&zup)
        .args([
            "--principled",
            "--width",
            "160",
            "--height",
            "120",
            "--samples",
            "64",
            "--render",
        ])
        .arg(&cycles));
    let ours = dir.join("gasvdb.exr");
    let plain = ["--albedo", "0.5", "--g", "0"];
    let d = against_cycles(
        "plain Principled Volume",
        &yup,
        ["160", "120"],
        &plain,
        &ours,
        &cycles,
    );
    assert!(
        d.psnr >= 35.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
        "{d:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The teacup imported by `import_gas.py --surfaces` (gasvdb's OBJ meshes) stands where
/// gasvdb's analytic surfaces do: Cycles' silhouette of cup and saucer (no gas, no table)
/// matches gasvdb's to within a pixel along the edges.
fn the_teacup_meshes_render_in_cycles_where_the_surfaces_are() {
    let py = bpy();
    use gasvdb::render::Image;
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let dir = temp_dir("cycles-cup");
    let scene = [
        "--set",
        "model.steam.max_density=0",
        "--set",
        "surface[0].table=false",
    ];
    let zup = dir.join("cup.vdb");
    run(Command::new(bin)
        .args(["bake", "steam-teacup", "--up", "z", "-q", "-o"])
        .arg(&zup)
        .args(scene));
    let cycles = dir.join("cycles.exr");
    run(Command::new(&py)
        .env("GASVDB", bin)
        .arg(root().join("tools/blender/import_gas.py"))
        .arg(&zup)
        .args([
            "--surfaces",
            "--width",
            "160",
            "--height",
            "120",
            "--samples",
            "16",
            "--render",
        ])
        .arg(&cycles));
    let ours = dir.join("gasvdb.exr");
    run(Command::new(bin)
        .args([
            "render",
            "steam-teacup",
            "--width",
            "160",
            "--height",
            "120",
            "-q",
            "-o",
        ])
        .arg(&ours)
        .args(scene));
    let read = |p: &std::path::Path| Image::from_exr(&std::fs::read(p).unwrap()).unwrap();
    let (covered, differ, off) = silhouettes(&read(&ours), &read(&cycles));
    eprintln!(
        "Cycles teacup silhouette: {covered} pixels covered, {differ} differ, {off} off the edges"
    );
    assert!(covered > 1000);
    assert_eq!(off, 0);
    std::fs::remove_dir_all(&dir).ok();
}

/// The extension zip with the Python package bundled (`tools/blender/build_extension.sh`),
/// built once for all the tests of this run; its staged folder beside it.
/// The gas object shaped by other objects (`tools/blender/try_gas_shapes.py`): a torus mesh
/// object as a fog's envelope gives the preview gasvdb's analytic torus gives (within 2 % of
/// its active voxels) and follows the torus when it moves and grows; a curve object bends
/// the smoke, and bending the curve the other way moves it; the embedded mug imported from
/// its OBJ is the teacup steam's vessel, its steam sitting on the mug's rim.
fn the_gas_object_takes_its_shape_path_and_vessel_from_objects() {
    let py = bpy();
    let dir = temp_dir("gas-shapes");
    let zip = extension_zip(&dir);
    let mug = root().join("presets/meshes/mug.obj");
    let (v, line) = in_fresh_blender(
        &py,
        &dir,
        "try_gas_shapes.py",
        &[
            zip.as_os_str(),
            dir.join("files").as_os_str(),
            mug.as_os_str(),
        ],
    );
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    let corner = |key: &str, end: &str, i: usize| f(&v[key][end][i]);
    for status in ["shape_status", "path_status", "vessel_status"] {
        assert!(
            v[status].as_str().unwrap().starts_with("preview"),
            "{status}: {line}"
        );
    }
    // The torus object's envelope is the analytic torus's, to the tessellation.
    let (mesh, analytic) = (
        f(&v["shape_preview"]["active"]),
        f(&v["shape_analytic_active"]),
    );
    assert!(
        mesh > 500.0 && (mesh / analytic - 1.0).abs() < 0.02,
        "{mesh} vs {analytic}"
    );
    // In the fog's frame (Z up in the file): ring 1.0 + tube 0.3 + turbulence, 0.5 up.
    assert!(corner("shape_preview", "max", 0) < 1.4 && corner("shape_preview", "min", 0) > -1.4);
    assert!(corner("shape_preview", "min", 2) > 0.1 && corner("shape_preview", "max", 2) < 0.9);
    // Moved half a unit along x, the gas followed; grown by a fifth, it grew.
    let shift = corner("shape_moved", "min", 0) - corner("shape_preview", "min", 0);
    assert!((shift - 0.5).abs() < 0.05, "moved by {shift}: {line}");
    // Grown by a fifth, the gas grew (the grid's box is the envelope's: the domain follows
    // it, so the voxel count stays, the extent grows).
    let width = |k: &str| corner(k, "max", 0) - corner(k, "min", 0);
    assert!(
        width("shape_grown") > 1.15 * width("shape_preview"),
        "{line}"
    );
    // Off again, the whole fog: far wider than the torus.
    assert!(width("shape_off") > 2.0 * width("shape_preview"), "{line}");
    // The path bends the smoke toward +x, its mirror toward −x.
    let straight_max = corner("path_straight", "max", 0);
    let straight_min = corner("path_straight", "min", 0);
    assert!(
        corner("path_bent", "max", 0) > straight_max + 0.15,
        "{line}"
    );
    assert!(
        corner("path_mirrored", "min", 0) < straight_min - 0.2,
        "{line}"
    );
    // The steam stands on the mug's opening (rim at 0.95, opening radius 0.40 × spread 1.5).
    let (lo, hi) = (
        corner("vessel_preview", "min", 0),
        corner("vessel_preview", "max", 0),
    );
    assert!(lo > -0.65 && hi < 0.65 && hi > 0.5, "{line}");
    assert!(corner("vessel_preview", "min", 2) > 0.3, "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

/// docs/blender.md's install, as typed by a newcomer: an empty HOME and a plain PATH, no
/// venv made beforehand (`common::in_fresh_home`): the shell block builds the extension zip
/// (the wheel's tools in target/venv-build, made if missing), and the Python block, run in
/// Blender from the repository's folder, installs and enables it and saves the preferences.
/// A second Blender started with that HOME has the extension enabled and adds a gas with it.
fn the_install_runs_as_typed_in_a_fresh_home() {
    let py = bpy();
    let dir = temp_dir("blender-install");
    let home = dir.join("home");
    std::fs::create_dir_all(&home).unwrap();
    let before = common::root_entries();
    let build = common::readme_block("tools/blender/build_extension.sh");
    let o = common::in_fresh_home(&home, &build).output().unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{build}\n{out}\n{err}");
    assert!(
        out.trim().ends_with("target/gasvdb-extension.zip"),
        "{out}\n{err}"
    );
    let install = common::readme_block("import bpy, os\nbpy.ops.extensions.package_install_files");
    let snippet = dir.join("install.py");
    std::fs::write(&snippet, &install).unwrap();
    let o = Command::new(&py)
        .arg(&snippet)
        .current_dir(root())
        .env("HOME", &home)
        .env("PATH", "/usr/bin:/bin")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{install}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let check = r#"
import bpy
bpy.ops.wm.read_userpref()   # what Blender does when it starts (the bpy module does not)
enabled = [a.module for a in bpy.context.preferences.addons]
assert "bl_ext.user_default.gasvdb" in enabled, enabled
assert bpy.ops.gasvdb.add_gas(preset="steam-teacup") == {"FINISHED"}
gas = bpy.context.active_object
print("GASVDB_JSON", '{"gas": "%s", "preset": "%s"}' % (gas.name, gas.gasvdb.preset))
"#;
    let o = Command::new(&py)
        .args(["-c", check])
        .current_dir(&dir)
        .env("HOME", &home)
        .env("PATH", "/usr/bin:/bin")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("steam-teacup"),
        "a second Blender of that HOME:\n{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        before,
        common::root_entries(),
        "the install wrote beside the README"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The README's Blender snippet, as typed, in a fresh Blender with the extension installed
/// offline: it runs without an error, saves its .blend and bakes its 12 frames beside it.
fn the_readme_blender_snippet_runs_as_typed() {
    let py = bpy();
    let dir = temp_dir("readme-blender");
    let zip = extension_zip(&dir);
    let snippet = common::readme_block("import bpy, os\nbpy.ops.gasvdb.add_gas");
    let file = dir.join("snippet.py");
    std::fs::write(&file, &snippet).unwrap();
    let work = dir.join("work");
    let (v, line) = in_fresh_blender(
        &py,
        &dir,
        "run_snippet.py",
        &[zip.as_os_str(), file.as_os_str(), work.as_os_str()],
    );
    assert_eq!(v["ran"], true, "{snippet}\n{}", v["error"]);
    let files: Vec<&str> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f.as_str())
        .collect();
    assert!(files.contains(&"smoke.blend"), "{line}");
    let frames = files
        .iter()
        .filter(|f| f.starts_with("gasvdb/") && f.ends_with(".vdb") && !f.ends_with(".shadows.vdb"))
        .count();
    assert_eq!(frames, 12, "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

/// What an artist must trust, on one Blender (`tools/blender/try_bake_state.py`): Bake
/// Frames bakes what is keyed (density_scale 0.1 → 2.0 over frames 1–3: frame 3's maximum
/// 15–25× frame 1's); after it a frame change and an edit leave the volume on the baked
/// files under `//gasvdb/`, the bake marked outdated; Free Bake returns to the preview; a
/// saved unbaked gas reopens with a grid that has active voxels; Shift+D makes a twin with
/// its own id and volume whose edits leave the original's file as it was; an envelope moved
/// to z = 4 m (outside the preset's box) still bakes; frames 0 and −5 preview. Blender's
/// own validator accepts the manifest.
fn bake_state_on(py: &std::path::Path, version: &str) {
    let dir = temp_dir(&format!("bake-state-{version}"));
    let zip = extension_zip(&dir);
    let site = run(Command::new(py).args([
        "-c",
        "import sysconfig; print(sysconfig.get_paths()['purelib'])",
    ]));
    let validator = std::path::Path::new(site.trim()).join(format!(
        "bpy/{version}/scripts/addons_core/bl_pkg/cli/blender_ext.py"
    ));
    let checked = run(Command::new(py).arg(&validator).arg("validate").arg(&zip));
    assert!(checked.contains("Success"), "{version}: {checked}");
    let work = dir.join("work");
    let (v, line) = in_fresh_blender(
        py,
        &dir,
        "try_bake_state.py",
        &[zip.as_os_str(), work.as_os_str()],
    );
    assert!(
        v["blender"].as_str().unwrap().starts_with(version),
        "{line}"
    );
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    // Units: every length a Blender length, every angle a Blender angle in radians whose
    // preset value is the degrees given back.
    let units = v["units"].as_object().expect("units");
    let mut lengths = 0;
    let mut softened = 0;
    for (key, u) in units {
        // Tooltips in words: the chapter's parms[n], where cited, last.
        let tip = u["tooltip"].as_str().unwrap();
        if let Some(at) = tip.find("parms[") {
            let tail = &tip[at..];
            assert!(
                at > 10 && tail.find(']').is_some_and(|e| e + 1 == tail.len()),
                "{version}: {key}: {tip}"
            );
        }
        // Soft ranges: the schema's useful range is the slider's (an angle's in radians),
        // inside the hard one.
        let (soft, hard, want) = (&u["soft"], &u["hard"], &u["schema_soft"]);
        if let (Some(lo), Some(hi)) = (want[0].as_f64(), want[1].as_f64()) {
            let k = if u["schema"] == "degrees" {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            };
            assert!(
                f(&soft[0]) <= lo * k + 1e-4 && f(&soft[1]) >= hi * k - 1e-4,
                "{version}: {key}: soft {soft} for {want}"
            );
            assert!(f(&soft[1]) < 1e30, "{version}: {key}: no soft range {soft}");
            assert!(
                f(&hard[0]) <= f(&soft[0]) && f(&soft[1]) <= f(&hard[1]),
                "{version}: {key}"
            );
            softened += 1;
        }
        let expected = match u["schema"].as_str().unwrap() {
            "world units" => "LENGTH",
            "world units/s" => "VELOCITY",
            "degrees" => "ROTATION",
            _ => continue,
        };
        lengths += usize::from(expected == "LENGTH");
        assert_eq!(u["unit"], expected, "{version}: {key} {u}");
    }
    assert!(lengths >= 25, "{version}: {lengths} lengths: {units:?}");
    assert!(
        softened >= 25,
        "{version}: {softened} soft ranges: {units:?}"
    );
    // The panel, every section on, for every preset: no field twice, every switch named.
    let panel = v["panel"].as_object().expect("the panel");
    assert!(
        panel.len() >= 17,
        "{version}: {} presets drawn",
        panel.len()
    );
    for (preset, fields) in panel {
        let fields = fields.as_array().unwrap();
        assert!(
            fields.len() > 20,
            "{version} {preset}: {} fields",
            fields.len()
        );
        // A gas's model and its flame (a fire's soot and glow) say whose source, height
        // and wander each field is: no label twice between them.
        let mut labels = std::collections::HashSet::new();
        for f in fields {
            let group = f["group"].as_str().unwrap();
            let label = f["label"].as_str().unwrap().trim();
            if (group.starts_with("GASVDB_PG_model_") || group == "GASVDB_PG_emission")
                && !label.is_empty()
            {
                assert!(
                    labels.insert(label.to_string()),
                    "{version} {preset}: two fields of the model and the flame are labelled {label:?}"
                );
            }
        }
        let mut seen = std::collections::HashSet::new();
        for f in fields {
            let key = (
                f["owner"].as_u64().unwrap(),
                f["name"].as_str().unwrap().to_string(),
            );
            assert!(seen.insert(key), "{version} {preset}: {f} drawn twice");
            if f["type"] == "BOOLEAN" {
                assert!(
                    !f["label"].as_str().unwrap().trim().is_empty(),
                    "{version} {preset}: a switch without a label: {f}"
                );
            }
        }
    }
    // The panel's words in its messages.
    let words = &v["words"];
    assert!(
        words["envelope"]
            .as_str()
            .unwrap()
            .contains("Envelope › Shape object"),
        "{version}: {words}"
    );
    let scale = words["noise_scale"].as_str().unwrap();
    assert!(
        scale.contains("Object and noise space › Noise scale")
            && scale.contains("a non-zero number (noise units per world unit)"),
        "{version}: {words}"
    );
    let flame = words["flame"].as_str().unwrap();
    assert!(
        flame.contains("Flame and temperature › Tip temperature") && flame.contains("no hotter"),
        "{version}: {words}"
    );
    // The scene's light: single scattering (the chapter) by default, Cycles' volume
    // bounces 0; multiple scattering sets them (and the total at least as high).
    let l = &v["light"];
    let pair = |k: &str| (l[k][0].as_u64().unwrap(), l[k][1].as_u64().unwrap());
    assert_eq!(l["default"], "SINGLE", "{version}: {l}");
    assert_eq!(l["start"], 0, "{version}: {l}");
    let (vb, total) = pair("multiple");
    assert!(vb == 64 && total >= 64, "{version}: {l}");
    let (vb, total) = pair("hundred");
    assert!(vb == 100 && total >= 100, "{version}: {l}");
    assert_eq!(pair("single").0, 0, "{version}: {l}");
    let names: Vec<&str> = l["names"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert_eq!(
        names,
        ["Single scattering (the chapter)", "Multiple scattering"],
        "{version}"
    );
    let a = &v["angle"];
    assert!(
        (f(&a["property"]) - f(&a["preset"]).to_radians()).abs() < 1e-5
            && (f(&a["back"]) - f(&a["preset"])).abs() < 1e-3,
        "{version}: {a}"
    );
    // The one mapping of axes: Blender's (x, −z, y) of the preset's point, the box's height
    // along Z, and the preset's own values handed back to the bake.
    let a = &v["axes"];
    let c: Vec<f64> = (0..3).map(|i| f(&a["center_preset"][i])).collect();
    let shown: Vec<f64> = (0..3).map(|i| f(&a["center_blender"][i])).collect();
    let near = |x: f64, y: f64| (x - y).abs() < 1e-5;
    assert!(
        near(shown[0], c[0]) && near(shown[1], -c[2]) && near(shown[2], c[1]),
        "{line}"
    );
    for i in 0..3 {
        assert!(near(f(&a["center_back"][i]), c[i]), "{line}");
        for j in 0..2 {
            assert!(
                near(f(&a["bounds_back"][j][i]), f(&a["bounds_preset"][j][i])),
                "{line}"
            );
        }
    }
    for j in 0..2 {
        assert!(
            near(f(&a["bounds_blender"][j][2]), f(&a["bounds_preset"][j][1])),
            "{line}"
        );
    }
    let set: Vec<f64> = (0..3).map(|i| f(&a["set_back"][i])).collect();
    assert!(
        near(set[0], 0.1) && near(set[1], 0.3) && near(set[2], -0.2),
        "{line}"
    );
    let maxes: Vec<f64> = v["baked_max"].as_array().unwrap().iter().map(f).collect();
    let ratio = maxes[2] / maxes[0];
    assert!(
        (15.0..=25.0).contains(&ratio),
        "frame 3 / frame 1 = {ratio}: {line}"
    );
    assert!(maxes[0] < maxes[1] && maxes[1] < maxes[2], "{line}");
    let baked = work.join("gasvdb").display().to_string();
    for key in ["after_frame_set", "after_edit"] {
        assert!(
            v[key].as_str().unwrap().starts_with(&baked),
            "{key}: {line}"
        );
    }
    assert_eq!(v["outdated"], true, "{line}");
    assert!(
        !v["after_free"].as_str().unwrap().starts_with(&baked),
        "{line}"
    );
    assert_eq!(v["reopened"]["exists"], true, "{line}");
    assert!(f(&v["reopened"]["active"]) > 0.0, "{line}");
    let uids = v["twin"]["uids"].as_array().unwrap();
    let volumes = v["twin"]["volumes"].as_array().unwrap();
    assert_ne!(uids[0], uids[1], "{line}");
    assert_ne!(volumes[0], volumes[1], "{line}");
    assert_eq!(v["twin"]["original_unchanged"], true, "{line}");
    assert!(f(&v["moved_envelope"]["active"]) > 1000.0, "{line}");
    for key in ["frame_0_status", "frame_minus_5_status"] {
        assert!(
            v[key].as_str().unwrap().starts_with("preview"),
            "{key}: {line}"
        );
    }
    // The deleted envelope shapes nothing: the whole fog again, voxel for voxel.
    assert_eq!(
        f(&v["deleted_envelope_active"]),
        f(&v["fog_plain_active"]),
        "{line}"
    );
    let curve = v["empty_curve_status"].as_str().unwrap();
    assert!(
        curve.contains("no splines") && !curve.contains("Traceback"),
        "{line}"
    );
    let memory = v["memory_refusal"].as_str().unwrap_or_default();
    assert!(
        memory.contains("memory limit") && !memory.contains("Traceback"),
        "{line}"
    );
    // Names holding `..`, `/`, `\`, control characters and 300 characters bake and free
    // only inside their cache folder.
    let n = &v["hostile_names"];
    let root = n["cache_root"].as_str().unwrap();
    assert_eq!(n["errors"].as_array().unwrap().len(), 0, "{line}");
    assert_eq!(n["baked"].as_array().unwrap().len(), 8, "{line}");
    assert_eq!(
        n["outside"].as_array().unwrap().len(),
        0,
        "files outside {root}: {line}"
    );
    assert_eq!(n["freed_left"].as_array().unwrap().len(), 0, "{line}");
    assert_eq!(n["bystander_kept"], true, "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The extension's glowing gas (`tools/blender/try_glow.py`, on `version`'s bpy): fire-column's
/// material has a Principled Volume blackbody on the `temperature` attribute at the preset's
/// intensity, whose edits reach it live; switching the glow off makes the same material
/// glow no more and the preview drops `flame` and `temperature`; Bake Frames writes them per
/// frame; coloured-fog's material reads the `color` attribute, and not once it is off.
fn glow_in_the_extension_on(py: &std::path::Path, version: &str) {
    let dir = temp_dir(&format!("glow-ext-{version}"));
    let zip = extension_zip(&dir);
    let (v, line) = in_fresh_blender(py, &dir, "try_glow.py", &[zip.as_os_str(), dir.as_os_str()]);
    let fire = &v["fire"];
    assert_eq!(fire["use_emission"], true, "{line}");
    let glowing = |nodes: &serde_json::Value| {
        nodes
            .as_array()
            .unwrap()
            .iter()
            .filter(|n| n[1].as_f64().unwrap() > 0.0 && n[3] == "temperature")
            .map(|n| (n[1].as_f64().unwrap(), n[2].as_f64().unwrap()))
            .collect::<Vec<_>>()
    };
    let preset = gasvdb::load_preset("fire-column").unwrap().preset;
    let intensity = f64::from(preset.emission.as_ref().unwrap().intensity);
    assert_eq!(glowing(&fire["nodes"]), [(intensity, 1000.0)], "{line}");
    assert_eq!(glowing(&fire["after_intensity"]), [(7.5, 1000.0)], "{line}");
    assert!(glowing(&fire["off"]["nodes"]).is_empty(), "{line}");
    assert_eq!(fire["off"]["material"], fire["material"], "{line}");
    assert_eq!(glowing(&fire["on_again"]["nodes"]).len(), 1, "{line}");
    // A cylinder as the fire's vessel: the flame stands on its top, about its axis (within
    // the flame's wander and two preview voxels), and leaves it with the vessel switched off.
    let vec3 = |v: &serde_json::Value| {
        let c: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        glam::DVec3::new(c[0], c[1], c[2])
    };
    let boxed = |v: &serde_json::Value| (vec3(&v[0]), vec3(&v[1]));
    let top = vec3(&fire["vessel"]["top"]);
    let (lo, hi) = boxed(&fire["vessel"]["flame"]);
    let middle = (lo + hi) / 2.0;
    assert!(
        (lo.z - top.z).abs() < 0.08
            && (middle.x - top.x).abs() < 0.1
            && (middle.y - top.y).abs() < 0.1,
        "the flame {lo}..{hi} does not stand on the vessel's top {top}: {line}"
    );
    let (lo, hi) = boxed(&fire["no_vessel"]["flame"]);
    assert!(
        lo.z.abs() < 0.08 && ((lo + hi) / 2.0).truncate().length() < 0.1,
        "without its vessel the flame {lo}..{hi} is not back on the origin: {line}"
    );
    let names = |g: &serde_json::Value| -> Vec<String> {
        g.as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect()
    };
    for g in ["flame", "temperature"] {
        assert!(names(&fire["grids"]).contains(&g.to_string()), "{line}");
        assert!(
            !names(&fire["off"]["grids"]).contains(&g.to_string()),
            "{line}"
        );
        for frame in v["baked_grids"].as_array().unwrap() {
            assert!(names(frame).contains(&g.to_string()), "{line}");
        }
    }
    let fog = &v["fog"];
    assert_eq!(fog["use_color"], true, "{line}");
    let colored =
        |nodes: &serde_json::Value| nodes.as_array().unwrap().iter().any(|n| n[4] == "color");
    assert!(
        colored(&fog["nodes"]) && names(&fog["grids"]).contains(&"color".to_string()),
        "{line}"
    );
    assert!(
        !colored(&fog["off"]["nodes"])
            && !names(&fog["off"]["grids"]).contains(&"color".to_string()),
        "{line}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The active density voxels of the file `path` whose centres lie inside the box `bx`
/// (`[[min], [max]]` in the file's world frame) by more than a quarter voxel (a centre on a
/// face is on the surface, neither in nor out), and all of its active voxels.
fn voxels_in_box(path: &serde_json::Value, bx: &serde_json::Value) -> (usize, usize) {
    let path = path.as_str().expect("a file");
    let file = vdb::read_file(std::path::Path::new(path)).expect("a .vdb file");
    let g = file.grid("density").expect("a density grid");
    let corner = |end: usize| DVec3::from_array([0, 1, 2].map(|k| bx[end][k].as_f64().unwrap()));
    let margin = DVec3::splat(0.25 * g.grid.transform.voxel_size().x);
    let (lo, hi) = (corner(0) + margin, corner(1) - margin);
    let (mut inside, mut all) = (0, 0);
    g.grid.tree.visit_leaves(&mut |l: &Leaf| {
        l.for_each_active(|ijk, _| {
            all += 1;
            let p = g.grid.transform.index_to_world(ijk.as_dvec3());
            if p.cmpge(lo).all() && p.cmple(hi).all() {
                inside += 1;
            }
        })
    });
    (inside, all)
}

/// Objects marked as obstacles (`tools/blender/try_obstacles.py`, Blender `version`): a
/// cube in smoke-around-sphere's plume holds gas until it is marked; marked, its box holds
/// none, in the preview and after it moves (the preview follows it, and the gas comes back
/// where it was); keyed at two places, each baked frame keeps the gas out of where the
/// cube was at that frame.
fn obstacles_on(py: &std::path::Path, version: &str) {
    let dir = temp_dir(&format!("obstacles-{version}"));
    let zip = extension_zip(&dir);
    let work = dir.join("work");
    let (v, line) = in_fresh_blender(
        py,
        &dir,
        "try_obstacles.py",
        &[zip.as_os_str(), work.as_os_str()],
    );
    assert!(v["flow_on"].as_bool().unwrap(), "{line}");
    assert!(
        v["status"].as_str().unwrap().starts_with("preview"),
        "{line}"
    );
    assert_eq!(v["bake_final"][0], "FINISHED", "{line}");
    let count =
        |state: &serde_json::Value, bx: &serde_json::Value| voxels_in_box(&state["file"], bx);
    let (before, _) = count(&v["before"], &v["before"]["box"]);
    assert!(
        before > 50,
        "{version}: the cube held {before} voxels of gas unmarked: {line}"
    );
    let (marked, all) = count(&v["marked"], &v["marked"]["box"]);
    assert!(
        marked == 0 && all > 1000,
        "{version}: marked, {marked} of {all} voxels in the cube"
    );
    let (moved, _) = count(&v["moved"], &v["moved"]["box"]);
    let (back, _) = count(&v["moved"], &v["marked"]["box"]);
    assert!(
        moved == 0 && back > 50,
        "{version}: moved, {moved} voxels in the cube and {back} where it was"
    );
    let baked = &v["baked"];
    for f in 0..2 {
        let (inside, all) = count(&baked[f], &baked[f]["box"]);
        assert!(
            inside == 0 && all > 1000,
            "{version}: baked frame {f}: {inside} of {all} in the cube"
        );
    }
    let (was, _) = count(&baked[1], &baked[0]["box"]);
    assert!(
        was > 50,
        "{version}: frame 13 has {was} voxels where the cube was at frame 12"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Presets an artist keeps (`tools/blender/try_save_preset.py`): four gases shaped by
/// Blender objects (a torus envelope with a keyed falloff, a curve path, the mug as a
/// vessel with loose vertices, a marked obstacle), each baked at frame 5 by Bake Frames and
/// saved there by Save as Preset; `gasvdb bake` of each saved file at that frame
/// (`--up z --no-shadows --frames 5`, as the saved file's first line says) writes the
/// density of the same `gasvdb:digest`.
fn saved_presets_on(py: &std::path::Path, version: &str) {
    let dir = temp_dir(&format!("saved-presets-{version}"));
    let zip = extension_zip(&dir);
    let work = dir.join("work");
    let mug = root().join("presets/meshes/mug.obj");
    let (v, line) = in_fresh_blender(
        py,
        &dir,
        "try_save_preset.py",
        &[zip.as_os_str(), work.as_os_str(), mug.as_os_str()],
    );
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4, "{line}");
    for c in cases {
        let name = c["name"].as_str().unwrap();
        assert_eq!(c["bake_final"][0], "FINISHED", "{version} {name}: {line}");
        assert_eq!(c["save"][0], "FINISHED", "{version} {name}: {line}");
        let saved = std::path::PathBuf::from(c["saved"].as_str().unwrap());
        let text = std::fs::read_to_string(&saved).unwrap();
        assert!(text.contains("--up z --no-shadows"), "{text}");
        // Each gas here has one mesh given as arrays but the curve's smoke (a path is keys).
        let meshes = c["meshes"].as_array().unwrap().len();
        assert_eq!(
            meshes,
            usize::from(name != "bent-smoke"),
            "{version} {name}: {line}"
        );
        let out = dir.join(format!("{name}.####.vdb"));
        let frame = c["frame"].as_u64().unwrap().to_string();
        run(Command::new(env!("CARGO_BIN_EXE_gasvdb"))
            .arg("bake")
            .arg(&saved)
            .args([
                "--up",
                "z",
                "--no-shadows",
                "--quiet",
                "--frames",
                &frame,
                "-o",
            ])
            .arg(&out));
        let file = dir.join(format!("{name}.{:04}.vdb", c["frame"].as_u64().unwrap()));
        let info = run(Command::new(env!("CARGO_BIN_EXE_gasvdb"))
            .args(["info", "--json"])
            .arg(&file));
        let j: serde_json::Value = serde_json::from_str(&info).unwrap();
        let density = j["grids"]
            .as_array()
            .unwrap()
            .iter()
            .find(|g| g["name"] == "density")
            .unwrap();
        assert_eq!(
            density["metadata"]["gasvdb:digest"],
            c["digest"],
            "{version} {name}: `gasvdb bake {}` differs from Bake Frames' {}",
            saved.display(),
            c["file"]
        );
        eprintln!(
            "{version} {name}: Bake Frames and `gasvdb bake` of the saved preset: digest {}",
            c["digest"]
        );
    }
    // The keyed falloff was saved as it is at frame 5 (between its keys).
    let f = cases[0]["falloff_now"].as_f64().unwrap();
    assert!(f > 0.03 && f < 0.11, "{line}");
    // Switched to its saved file, the fog takes the file's values back; switched to the
    // teacup's steam, it is steam, without the fog's envelope, and its bake is outdated.
    assert_eq!(v["switch_file"][0], "FINISHED", "{line}");
    let back = &v["switched_file"];
    assert_eq!(back["preset"], cases[0]["saved"], "{line}");
    assert_eq!(back["model"], "patchy_fog", "{line}");
    assert!(
        (back["falloff"].as_f64().unwrap() - f).abs() < 1e-5,
        "{line}"
    );
    assert!(back["use_shape"].as_bool().unwrap(), "{line}");
    assert_eq!(v["switch_steam"][0], "FINISHED", "{line}");
    let steam = &v["switched_steam"];
    assert_eq!(steam["model"], "steam", "{line}");
    assert!(!steam["use_shape"].as_bool().unwrap(), "{line}");
    // The fog had a bake: the switch leaves it outdated, and says so.
    assert!(
        steam["status"].as_str().unwrap().contains("outdated"),
        "{line}"
    );
    // Every embedded preset's item in the lists carries its thumbnail.
    let thumbs = v["thumbnails"].as_object().unwrap();
    assert_eq!(thumbs.len(), gasvdb::preset::EMBEDDED.len(), "{line}");
    for (name, t) in thumbs {
        assert!(
            t["icon"].as_bool().unwrap(),
            "{version} {name}: no thumbnail: {line}"
        );
        assert_eq!(
            t["size"],
            serde_json::json!([128, 96]),
            "{version} {name}: {line}"
        );
    }
    // Peak density = max density^exponent; set, it sets max density to its root.
    let peak = &v["peak"];
    let n = |x: &serde_json::Value| x.as_f64().unwrap();
    let (max, exponent, start) = (
        n(&peak["start"][0]),
        n(&peak["start"][1]),
        n(&peak["start"][2]),
    );
    assert!((start - max.powf(exponent)).abs() < 1e-5, "{line}");
    assert!((n(&peak["set"][0]) - 0.5).abs() < 1e-5, "{line}");
    assert!((n(&peak["set"][1]) - 0.125).abs() < 1e-5, "{line}");
    assert!((n(&peak["set"][2]) - 0.5).abs() < 1e-5, "{line}");
    assert!(peak["flame_has_none"].as_bool().unwrap(), "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

fn saved_presets_bake_what_bake_frames_bakes() {
    saved_presets_on(&bpy(), "5.0");
}

fn saved_presets_bake_what_bake_frames_bakes_on_4_2() {
    saved_presets_on(&Tool::Bpy42.path(), "4.2");
}

fn the_flow_goes_around_marked_obstacles() {
    obstacles_on(&bpy(), "5.0");
}

fn the_flow_goes_around_marked_obstacles_on_4_2() {
    obstacles_on(&Tool::Bpy42.path(), "4.2");
}

fn the_extension_glows_and_colours_live() {
    glow_in_the_extension_on(&bpy(), "5.0");
}

fn the_extension_glows_and_colours_live_on_4_2() {
    glow_in_the_extension_on(&Tool::Bpy42.path(), "4.2");
}

fn the_gas_object_bakes_what_is_keyed_and_keeps_its_state() {
    bake_state_on(&bpy(), "5.0");
}

fn the_extension_works_on_blender_4_2_lts() {
    bake_state_on(&Tool::Bpy42.path(), "4.2");
}

/// A USD stage of steam-teacup (`bake --usd`) imported with the extension's *Import gasvdb
/// stage* over Blender's own importer: the volume gets the bake's material, the lights
/// gasvdb's radiometric values (a sun of strength E, a point of 4π·I W), the stage's
/// camera is the scene's; and the steam's own light in Cycles' frame 2 (the render minus the
/// same render with the gas hidden) is within 2 % of gasvdb's (minus its render without
/// the gas: extinction 0).
fn the_usd_stage_imports_at_gasvdbs_brightness() {
    use gasvdb::render::Image;
    let py = bpy();
    let dir = temp_dir("usd-stage");
    let zip = extension_zip(&dir);
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    run(Command::new(bin).current_dir(&dir).args([
        "bake",
        "steam-teacup",
        "--resolution",
        "64",
        "--frames",
        "1-3",
        "-o",
        "tea.####.vdb",
        "--usd",
        "scene.usda",
        "-q",
    ]));
    let out = dir.join("cycles");
    let (v, line) = in_fresh_blender(
        &py,
        &dir,
        "try_usd_stage.py",
        &[
            zip.as_os_str(),
            dir.join("scene.usda").as_os_str(),
            "2".as_ref(),
            out.as_os_str(),
            "160".as_ref(),
            "120".as_ref(),
            "64".as_ref(),
        ],
    );
    assert_eq!(v["camera"], "camera", "{line}");
    assert!(!v["materials"].as_array().unwrap().is_empty(), "{line}");
    let point = v["lights"]["POINT"].as_f64().unwrap();
    assert!(
        (point - 4.0 * std::f64::consts::PI * 10.0).abs() < 1e-3,
        "{line}"
    );
    assert!(
        (v["lights"]["SUN"].as_f64().unwrap() - 3.0).abs() < 1e-6,
        "{line}"
    );
    let ours = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        run(Command::new(bin)
            .current_dir(&dir)
            .args([
                "render",
                "tea.0002.vdb",
                "--width",
                "160",
                "--height",
                "120",
                "--spp",
                "16",
            ])
            .args(["--ambient", "0,0,0", "--background", "0,0,0", "-q"])
            .args(extra)
            .arg("-o")
            .arg(&path));
        path
    };
    let read = |p: &std::path::Path| Image::from_exr(&std::fs::read(p).unwrap()).unwrap();
    let (g_with, g_without) = (
        read(&ours("with.exr", &[])),
        read(&ours("without.exr", &["--set", "render.extinction=0"])),
    );
    let (c_with, c_without) = (read(&out.join("with.exr")), read(&out.join("without.exr")));
    // Where the steam is seen against the background in both (no surface behind it: the
    // two renderers shade the cup and the table each its own way, and the steam dims them).
    let open: Vec<bool> = g_without
        .rgba
        .iter()
        .zip(&c_without.rgba)
        .map(|(g, c)| g[3] < 1e-3 && c[3] < 1e-3)
        .collect();
    let light = |a: &Image, b: &Image| -> f64 {
        a.rgba
            .iter()
            .zip(&b.rgba)
            .zip(&open)
            .filter(|(_, o)| **o)
            .map(|((p, q), _)| (0..3).map(|k| f64::from(p[k] - q[k])).sum::<f64>())
            .sum::<f64>()
    };
    let all = |a: &Image, b: &Image| -> f64 {
        a.rgba
            .iter()
            .zip(&b.rgba)
            .map(|(p, q)| (0..3).map(|k| f64::from(p[k] - q[k])).sum::<f64>())
            .sum::<f64>()
    };
    eprintln!(
        "over the whole image (the cup and table included): {:.4}",
        all(&c_with, &c_without) / all(&g_with, &g_without)
    );
    let gasvdb_light = light(&g_with, &g_without);
    let cycles_light = light(&c_with, &c_without);
    let ratio = cycles_light / gasvdb_light;
    eprintln!("the steam's own light, Cycles (imported stage) / gasvdb: {ratio:.4}");
    assert!(
        gasvdb_light > 0.0 && (ratio - 1.0).abs() <= 0.02,
        "{ratio}: {line}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A production pipeline that cannot fail silently (`tools/blender/try_pipeline.py`, issue
/// 41), on `version`'s bpy: a saved, unbaked gas keyed over frames 1–3, rendered by a fresh
/// process as a farm does (`-a`, and `-f 2` alone), renders each frame's own grid at the final
/// resolution; Add and Bake Frames leave a 30 fps (and 29.97 fps) scene's rate, its range
/// 1001–1100, its current frame and motion blur alone, and the bake covers 1001–1100; a 0–10
/// range bakes frame 0; v001 and v002 side by side keep their own files; a Save As into
/// another folder, and a .blend moved alone, reopen on their bake; undoing Free Bake and Bake
/// Frames leaves files and state in agreement; a steam vessel moved 50 cm keeps the voxel
/// size; a driver's source moved and a keyframe edited re-bake the preview.
fn pipeline_on(py: &std::path::Path, version: &str) {
    let dir = temp_dir(&format!("pipeline-{version}"));
    let zip = extension_zip(&dir);
    let work = dir.join("work");
    let (v, line) = in_fresh_blender(
        py,
        &dir,
        "try_pipeline.py",
        &[zip.as_os_str(), work.as_os_str()],
    );
    assert!(
        v["blender"].as_str().unwrap().starts_with(version),
        "{line}"
    );
    let f = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
    // 1. The farm: three frames, three grids, each that frame's (density_scale 0.1, 1, 2).
    let anim = v["farm_anim"]["frames"]
        .as_array()
        .unwrap_or_else(|| panic!("{line}"));
    assert_eq!(anim.len(), 3, "{line}");
    let maxes: Vec<f64> = anim.iter().map(|x| f(&x["max"])).collect();
    assert!(
        (maxes[1] / maxes[0] - 10.0).abs() < 0.5 && (maxes[2] / maxes[0] - 20.0).abs() < 1.0,
        "each frame renders its own grid: maxima {maxes:?}: {line}"
    );
    let files: std::collections::BTreeSet<&str> =
        anim.iter().map(|x| x["file"].as_str().unwrap()).collect();
    assert_eq!(files.len(), 3, "{line}");
    let means: Vec<f64> = v["farm_anim"]["means"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert!(means[0] < means[1], "{line}");
    let single = &v["farm_2"]["frames"][0];
    assert_eq!(single["frame"], 2, "{line}");
    assert!(
        (f(&single["max"]) - maxes[1]).abs() < 1e-6 * maxes[1],
        "-f 2 renders frame 2's grid: {line}"
    );
    assert!(
        v["farm_anim_said"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l.as_str().unwrap().contains("is not baked")),
        "the render-init names the unbaked gas: {line}"
    );
    // 2. The artist's scene.
    let s = &v["scene"];
    assert_eq!(s["before"], s["after_add"], "{line}");
    assert_eq!(s["before"], s["after_bake"], "{line}");
    assert_eq!(s["baked_frames"], serde_json::json!([1001, 1100]), "{line}");
    assert_eq!(s["files"], 100, "{line}");
    assert_eq!(s["frame_1050_file"], "smoke-column.1050.vdb", "{line}");
    assert!((f(&v["gas_fps"]) - 30.0).abs() < 1e-4, "{line}");
    assert_eq!(v["ntsc"]["after_add"]["fps"], 30, "{line}");
    assert!(
        (f(&v["ntsc"]["after_add"]["fps_base"]) - 1.001).abs() < 1e-6,
        "{line}"
    );
    assert!(
        (f(&v["ntsc"]["gas_fps"]) - 30.0 / 1.001).abs() < 1e-3,
        "{line}"
    );
    let z = &v["zero"];
    assert_eq!(z["baked_frames"], serde_json::json!([0, 10]), "{line}");
    assert_eq!(z["files"].as_array().unwrap().len(), 11, "{line}");
    assert!(f(&z["frame_0"]["voxels"]) > 0.0, "{line}");
    assert_ne!(z["frame_0"]["file"], z["frame_10"]["file"], "{line}");
    assert_eq!(z["range_after"], serde_json::json!([0, 10]), "{line}");
    // 3. Bakes follow their file.
    let vs = &v["versions"];
    assert_eq!(vs["v001_unchanged"], true, "{line}");
    assert!(
        vs["v001_pattern"]
            .as_str()
            .unwrap()
            .starts_with("//gasvdb/v001/"),
        "{line}"
    );
    assert!(
        vs["v002_pattern"]
            .as_str()
            .unwrap()
            .starts_with("//gasvdb/v002/"),
        "{line}"
    );
    assert!(
        f(&vs["v001_max"]) > 2.0 * f(&vs["v002_max"]),
        "v001 reopens on its own bake, not v002's: {line}"
    );
    let e = &v["save_as_elsewhere"];
    assert!(
        e["baked"] == true && e["exists"] == true && e["inside_new_folder"] == true,
        "{line}"
    );
    let m = &v["moved_alone"];
    assert!(m["baked"] == true && m["exists"] == true, "{line}");
    assert!(m["status"].as_str().unwrap().contains("moved"), "{line}");
    // 4. Undo: files and state agree at every step.
    let u = &v["undo"];
    for step in [
        "freed",
        "undone_free",
        "rebaked",
        "undone_bake",
        "undone_after_save",
    ] {
        assert_eq!(u[step]["claims"], u[step]["files"], "{step}: {line}");
    }
    assert_eq!(u["undone_free"]["claims"], true, "{line}");
    assert_eq!(u["undone_bake"]["same_as_first"], true, "{line}");
    assert!(
        (f(&u["undone_bake"]["max"]) - f(&u["v001_max"])).abs() < 1e-6,
        "undoing Bake Frames returns the earlier files: {line}"
    );
    assert!(
        (f(&u["undone_bake"]["rebaked_max"]) - f(&u["v001_max"])).abs() > 0.1,
        "{line}"
    );
    assert_eq!(u["undone_after_save"]["claims"], false, "{line}");
    // 5. The vessel moved 50 cm: the same voxels, preview and final, and its gas moved along.
    let vessel = &v["vessel"];
    for kind in ["preview_voxel", "final_voxel"] {
        let (a, b) = (f(&vessel["here"][kind][0]), f(&vessel["moved"][kind][0]));
        assert!((b / a - 1.0).abs() < 0.02, "{kind}: {a} → {b}: {line}");
    }
    // The file's box is in the gas object's space: metres are its units times its scale.
    let shift = (f(&vessel["moved"]["bbox"][0][0]) - f(&vessel["here"]["bbox"][0][0]))
        * f(&vessel["scale"]);
    assert!(
        (shift - 0.5).abs() < 0.1,
        "the gas's box moved with the vessel by {shift}: {line}"
    );
    assert!(
        f(&vessel["moved"]["voxels"]) > 0.5 * f(&vessel["here"]["voxels"]),
        "{line}"
    );
    // 6. Previews follow drivers and edited keyframes.
    let fo = &v["follow"];
    for key in ["driver", "keyframe"] {
        let (a, b) = (f(&fo[key][0]), f(&fo[key][1]));
        assert!(
            (b / a - 3.0).abs() < 0.05,
            "{key}: preview max {a} → {b}: {line}"
        );
    }
    // 7. A baked fire imported through the extension glows as the live gas does.
    let fi = &v["fire_import"];
    let ratio = f(&fi["imported"]) / f(&fi["live"]);
    eprintln!(
        "{version}: baked fire imported / live gas = {ratio:.4}; Blender's plain import / live = {:.4}",
        f(&fi["plain"]) / f(&fi["live"])
    );
    assert!((ratio - 1.0).abs() <= 0.05, "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

fn the_pipeline_cannot_fail_silently() {
    pipeline_on(&bpy(), "5.0");
}

fn the_pipeline_cannot_fail_silently_on_4_2() {
    pipeline_on(&Tool::Bpy42.path(), "4.2");
}

/// The same look on every Blender: the steam (its sun and lamp, the sun alone, the lamp
/// alone) through the extension's default material (a Principled Volume per lobe, picked by
/// the lobes' weights) within 2 % of gasvdb's render in the mean, and through the exact
/// lobes within 5 % between Blender 4.2 and 5.0.1 (4.2's Cycles sums lobes unweighted: the
/// lobes are picked there too).
fn the_steam_looks_the_same_on_every_blender() {
    let dir = temp_dir("looks");
    let lights: [(&str, &[&str]); 3] = [
        ("both", &[]),
        ("sun", &["--set", "light[1].intensity=[0,0,0]"]),
        ("lamp", &["--set", "light[0].intensity=[0,0,0]"]),
    ];
    for (light, set) in lights {
        let mut exact = Vec::new();
        for (py, version) in [(bpy(), "50"), (Tool::Bpy42.path(), "42")] {
            let bake: Vec<&str> = ["bake", "steam-teacup", "--resolution", "64"]
                .iter()
                .copied()
                .chain(set.iter().copied())
                .collect();
            let label = format!("steam-{light}-{version}");
            let d = ours_and_cycles(
                &py,
                &dir,
                &format!("{label}-principled"),
                &bake,
                &["--material", "principled"],
            );
            assert!(
                (d.mean_ratio - 1.0).abs() <= 0.02,
                "{label}: the default material {d:?}"
            );
            let d = ours_and_cycles(
                &py,
                &dir,
                &format!("{label}-lobes"),
                &bake,
                &["--material", "lobes"],
            );
            exact.push(d.mean_ratio);
        }
        let ratio = exact[1] / exact[0];
        eprintln!("steam, {light}: exact phase, Blender 4.2 / 5.0.1 = {ratio:.4}");
        assert!(
            (ratio - 1.0).abs() <= 0.05,
            "{light}: exact phase 4.2 / 5.0.1 = {ratio}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `tools/blender/SCRIPT ARGS` in `py` with a fresh user folder (`DIR/home`) and no
/// gasvdb on PATH; the JSON line it prints, parsed, and as text.
fn in_fresh_blender(
    py: &std::path::Path,
    dir: &std::path::Path,
    script: &str,
    args: &[&std::ffi::OsStr],
) -> (serde_json::Value, String) {
    let home = dir.join("home");
    std::fs::create_dir_all(&home).unwrap();
    let out = run(Command::new(py)
        .env("HOME", &home)
        .env("PATH", "/usr/bin:/bin")
        .arg(root().join("tools/blender").join(script))
        .args(args));
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("GASVDB_JSON "))
        .unwrap_or_else(|| panic!("no JSON line: {out}"))
        .to_string();
    eprintln!("{line}");
    (serde_json::from_str(&line).unwrap(), line)
}

fn extension_zip(dir: &std::path::Path) -> std::path::PathBuf {
    static BUILT: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    let built = BUILT.get_or_init(|| {
        // Built as docs/blender.md builds it, in the environment of a fresh home (as every
        // wheel build of the tests is: one build, shared, `common::in_fresh_home`).
        let zip = root().join("target/test-extension/gasvdb-extension.zip");
        let home = common::temp_dir("extension-home");
        let out = run(&mut common::in_fresh_home(
            &home,
            "tools/blender/build_extension.sh target/test-extension/gasvdb-extension.zip",
        ));
        std::fs::remove_dir_all(&home).ok();
        assert!(out.trim().ends_with("gasvdb-extension.zip"), "{out}");
        zip
    });
    let copy = dir.join("gasvdb-extension.zip");
    std::fs::copy(built, &copy).unwrap();
    copy
}

/// The gas object as an artist uses it: installed offline with no gasvdb program anywhere,
/// Blender's validator accepting its manifest; a property change re-bakes the preview into
/// the same object, material and collection; the transform moves and sizes the gas; the
/// final bake writes its frames beside the saved .blend and sets the scene to play them
/// with motion blur; Cycles renders frame 2 as gasvdb renders it.
fn the_gas_object_previews_live_and_bakes_its_frames() {
    let py = bpy();
    let dir = temp_dir("gas-object");
    let zip = extension_zip(&dir);
    // Blender's own check of the manifest (bl_pkg's blender_ext.py, strict).
    let site = run(Command::new(&py).args([
        "-c",
        "import sysconfig; print(sysconfig.get_paths()['purelib'])",
    ]));
    let validator = std::path::Path::new(site.trim())
        .join("bpy/5.0/scripts/addons_core/bl_pkg/cli/blender_ext.py");
    let checked = run(Command::new(&py).arg(&validator).arg("validate").arg(&zip));
    assert!(checked.contains("Success"), "{checked}");
    let cycles = dir.join("cycles.exr");
    let files = dir.join("files");
    let (v, line) = in_fresh_blender(
        &py,
        &dir,
        "try_gas_object.py",
        &[
            zip.as_os_str(),
            files.as_os_str(),
            "--render".as_ref(),
            "2".as_ref(),
            cycles.as_os_str(),
            "160".as_ref(),
            "120".as_ref(),
            "64".as_ref(),
        ],
    );
    assert_eq!(v["online"], false, "{line}");
    assert_eq!(v["enabled"], true, "{line}");
    assert!(
        v["package"].as_str().unwrap().contains("extensions/.local"),
        "the bundled wheel's package is the one imported: {line}"
    );
    assert_eq!(v["objects"], serde_json::json!(["smoke-column"]), "{line}");
    assert_eq!(v["volumes"], 1, "{line}");
    assert_eq!(
        v["materials"],
        serde_json::json!(["gasvdb smoke-column"]),
        "{line}"
    );
    assert_eq!(
        v["collections"],
        serde_json::json!(["gasvdb smoke-column"]),
        "{line}"
    );
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    let ratio = f(&v["max_after"]) / f(&v["max_before"]);
    let want = 0.3 / f(&v["default_density_scale"]);
    assert!(
        (ratio - want).abs() < 1e-4,
        "the reloaded grid's maximum scales with density_scale: {ratio} vs {want}"
    );
    // Moving by (1, 2, 3) moves the world bounds by it; doubling the scale doubles them.
    let b = |key: &str, i: usize, k: usize| f(&v[key][i][k]);
    for k in 0..3 {
        let shift = [1.0, 2.0, 3.0][k];
        for i in 0..2 {
            assert!(
                (b("bounds_moved", i, k) - b("bounds", i, k) - shift).abs() < 1e-4,
                "{line}"
            );
            assert!(
                (b("bounds_scaled", i, k) - 2.0 * b("bounds", i, k)).abs() < 1e-4,
                "{line}"
            );
        }
    }
    assert!(
        v["unsaved"]
            .as_str()
            .unwrap_or("")
            .contains("save the .blend first"),
        "{line}"
    );
    assert_eq!(v["bake_final"], serde_json::json!(["FINISHED"]), "{line}");
    assert_eq!(
        v["files"],
        serde_json::json!([
            "smoke-column.0001.vdb",
            "smoke-column.0002.vdb",
            "smoke-column.0003.vdb"
        ]),
        "{line}"
    );
    assert_eq!(v["scene_frames"], serde_json::json!([1, 3]), "{line}");
    assert_eq!(v["motion_blur"], true, "{line}");
    assert_eq!(v["frame_2_file"], "smoke-column.0002.vdb", "{line}");
    assert_eq!(v["velocity_grid"], "vel", "{line}");
    // Cycles' frame 2 against gasvdb's frame 2 of the same gas (the object's parameters).
    let ours = dir.join("ours.exr");
    let frame = [
        "--resolution",
        "96",
        "--frames",
        "2",
        "--set",
        "model.smoke_column.density_scale=0.3",
    ];
    let d = against_cycles(
        "gas object frame 2",
        std::path::Path::new("smoke-column"),
        ["160", "120"],
        &frame,
        &ours,
        &cycles,
    );
    assert!(
        d.psnr >= 35.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
        "{d:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[
        (
            "blender_imports_gasvdb_files",
            &[Tool::Bpy],
            blender_imports_gasvdb_files,
        ),
        (
            "cycles_agrees_with_gasvdb",
            &[Tool::Bpy],
            cycles_agrees_with_gasvdb,
        ),
        (
            "cycles_renders_glowing_gas_as_gasvdb_does",
            &[Tool::Bpy, Tool::Bpy42],
            cycles_renders_glowing_gas_as_gasvdb_does,
        ),
        (
            "seeded_flames_emit_as_cycles_does",
            &[Tool::Bpy],
            seeded_flames_emit_as_cycles_does,
        ),
        (
            "blender_imports_a_frame_sequence_and_renders_its_frames",
            &[Tool::Bpy],
            blender_imports_a_frame_sequence_and_renders_its_frames,
        ),
        (
            "a_plain_import_of_a_default_bake_loads_only_the_density",
            &[Tool::Bpy],
            a_plain_import_of_a_default_bake_loads_only_the_density,
        ),
        (
            "the_blender_extension_installs_and_bakes_a_preset",
            &[Tool::Bpy, Tool::Wheel],
            the_blender_extension_installs_and_bakes_a_preset,
        ),
        (
            "the_gas_object_previews_live_and_bakes_its_frames",
            &[Tool::Bpy, Tool::Wheel],
            the_gas_object_previews_live_and_bakes_its_frames,
        ),
        (
            "the_gas_object_takes_its_shape_path_and_vessel_from_objects",
            &[Tool::Bpy, Tool::Wheel],
            the_gas_object_takes_its_shape_path_and_vessel_from_objects,
        ),
        (
            "the_gas_object_bakes_what_is_keyed_and_keeps_its_state",
            &[Tool::Bpy, Tool::Wheel],
            the_gas_object_bakes_what_is_keyed_and_keeps_its_state,
        ),
        (
            "the_extension_glows_and_colours_live",
            &[Tool::Bpy, Tool::Wheel],
            the_extension_glows_and_colours_live,
        ),
        (
            "saved_presets_bake_what_bake_frames_bakes",
            &[Tool::Bpy, Tool::Wheel],
            saved_presets_bake_what_bake_frames_bakes,
        ),
        (
            "saved_presets_bake_what_bake_frames_bakes_on_4_2",
            &[Tool::Bpy42, Tool::Wheel],
            saved_presets_bake_what_bake_frames_bakes_on_4_2,
        ),
        (
            "the_flow_goes_around_marked_obstacles",
            &[Tool::Bpy, Tool::Wheel],
            the_flow_goes_around_marked_obstacles,
        ),
        (
            "the_flow_goes_around_marked_obstacles_on_4_2",
            &[Tool::Bpy42, Tool::Wheel],
            the_flow_goes_around_marked_obstacles_on_4_2,
        ),
        (
            "the_extension_glows_and_colours_live_on_4_2",
            &[Tool::Bpy42, Tool::Wheel],
            the_extension_glows_and_colours_live_on_4_2,
        ),
        (
            "the_extension_works_on_blender_4_2_lts",
            &[Tool::Bpy42, Tool::Wheel],
            the_extension_works_on_blender_4_2_lts,
        ),
        (
            "the_pipeline_cannot_fail_silently",
            &[Tool::Bpy, Tool::Wheel],
            the_pipeline_cannot_fail_silently,
        ),
        (
            "the_pipeline_cannot_fail_silently_on_4_2",
            &[Tool::Bpy42, Tool::Wheel],
            the_pipeline_cannot_fail_silently_on_4_2,
        ),
        (
            "the_steam_looks_the_same_on_every_blender",
            &[Tool::Bpy, Tool::Bpy42],
            the_steam_looks_the_same_on_every_blender,
        ),
        (
            "the_usd_stage_imports_at_gasvdbs_brightness",
            &[Tool::Bpy, Tool::Wheel],
            the_usd_stage_imports_at_gasvdbs_brightness,
        ),
        (
            "the_install_runs_as_typed_in_a_fresh_home",
            &[Tool::Bpy],
            the_install_runs_as_typed_in_a_fresh_home,
        ),
        (
            "the_readme_blender_snippet_runs_as_typed",
            &[Tool::Bpy, Tool::Wheel],
            the_readme_blender_snippet_runs_as_typed,
        ),
        (
            "a_plain_principled_volume_renders_a_default_bake_as_gasvdb_does",
            &[Tool::Bpy],
            a_plain_principled_volume_renders_a_default_bake_as_gasvdb_does,
        ),
        (
            "the_teacup_meshes_render_in_cycles_where_the_surfaces_are",
            &[Tool::Bpy],
            the_teacup_meshes_render_in_cycles_where_the_surfaces_are,
        ),
    ])
}
