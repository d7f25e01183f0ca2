//! The USD stage of a bake, read by OpenUSD itself (`usd-core`'s pxr: `tools/usd/read_stage.py`)
//! and imported by Blender 5.0.1 (`bpy.ops.wm.usd_import`): the Volume and its two fields
//! time-sampled over a 3-frame sequence, the teacup's meshes with their colour, the lights
//! where the preset puts them and the camera's field of view; a Z-up, scaled still.

mod common;

use std::path::Path;
use std::process::Command;

use common::*;

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn read_stage(stage: &Path) -> serde_json::Value {
    let out = run(Command::new(Tool::Usd.path())
        .arg(root().join("tools/usd/read_stage.py"))
        .arg(stage));
    serde_json::from_str(&out).unwrap()
}

fn close(a: &serde_json::Value, b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i].as_f64().unwrap() - b[i]).abs() <= tol)
}

/// Bakes three frames of steam-teacup with `--usd` into `dir`.
fn bake_sequence(dir: &Path) {
    run(gasvdb().current_dir(dir).args([
        "bake",
        "steam-teacup",
        "--resolution",
        "40",
        "--shadow-resolution",
        "16",
        "--frames",
        "1-3",
        "-o",
        "tea.####.vdb",
        "--usd",
        "scene.usda",
        "-q",
    ]));
}

fn openusd_reads_the_stage_of_a_sequence_and_a_still() {
    let dir = temp_dir("usd");
    bake_sequence(&dir);
    let s = read_stage(&dir.join("scene.usda"));
    assert_eq!(s["default_prim"], "/World");
    assert_eq!(s["up_axis"], "Y");
    assert_eq!(s["meters_per_unit"], 1.0);
    assert_eq!(
        (s["start"].as_f64(), s["end"].as_f64()),
        (Some(1.0), Some(3.0))
    );
    assert_eq!(s["fps"], 24.0);
    let volumes = s["volumes"].as_array().unwrap();
    assert_eq!(volumes.len(), 1);
    for (field, data_type) in [("density", "float"), ("vel", "float3")] {
        let f = &volumes[0]["fields"][field];
        assert_eq!(f["field_name"], field, "{s}");
        assert_eq!(f["data_type"], data_type);
        let samples = f["samples"].as_object().unwrap();
        assert_eq!(samples.len(), 3, "{field}: {samples:?}");
        for frame in 1..=3 {
            let sample = &samples[&frame.to_string()];
            assert_eq!(sample["path"], format!("./tea.{frame:04}.vdb"));
            assert_eq!(sample["exists"], true);
        }
    }
    // The teacup's parts, each with its colour.
    let meshes = s["meshes"].as_array().unwrap();
    assert!(meshes.len() >= 2, "{meshes:?}");
    assert!(meshes.iter().all(|m| m["faces"].as_u64().unwrap() > 0));
    assert!(
        meshes
            .iter()
            .any(|m| close(&m["color"], [0.85, 0.83, 0.78], 1e-6))
    );
    // The preset's sun, travelling along its direction, and its point light.
    let lights = s["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 2, "{lights:?}");
    let sun = lights.iter().find(|l| l["type"] == "DistantLight").unwrap();
    let d = glam::DVec3::new(0.45, -0.55, 0.7).normalize();
    assert!(close(&sun["direction"], d.to_array(), 1e-5), "{sun}");
    assert_eq!(sun["intensity"], 3.0);
    let bulb = lights.iter().find(|l| l["type"] == "SphereLight").unwrap();
    assert!(close(&bulb["position"], [2.5, 2.5, 3.5], 1e-5), "{bulb}");
    assert_eq!(bulb["radius"], 0.0);
    let cams = s["cameras"].as_array().unwrap();
    assert_eq!(cams.len(), 1);
    assert!(
        (cams[0]["vertical_fov"].as_f64().unwrap() - 42.0).abs() < 1e-3,
        "{cams:?}"
    );
    assert!((cams[0]["aspect"].as_f64().unwrap() - 4.0 / 3.0).abs() < 1e-5);
    assert!(close(&cams[0]["position"], [0.0, 0.8, 3.0], 1e-5));

    // A still baked Z up in centimetres: the stage says so, and the lights and meshes moved
    // with the grid.
    run(gasvdb().current_dir(&dir).args([
        "bake",
        "steam-teacup",
        "--resolution",
        "32",
        "--no-shadows",
        "--up",
        "z",
        "--scale",
        "100",
        "-o",
        "still.vdb",
        "-q",
    ]));
    run(gasvdb()
        .current_dir(&dir)
        .args(["export", "usd", "still.vdb", "-o", "sub/still.usda"]));
    let s = read_stage(&dir.join("sub/still.usda"));
    assert_eq!(s["up_axis"], "Z");
    assert!((s["meters_per_unit"].as_f64().unwrap() - 0.01).abs() < 1e-12);
    assert!(s["start"].is_null());
    let f = &s["volumes"][0]["fields"]["density"];
    assert_eq!(f["samples"]["default"]["path"], "./../still.vdb");
    assert_eq!(f["samples"]["default"]["exists"], true);
    assert!(s["volumes"][0]["fields"]["vel"].is_null());
    let bulb = s["lights"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["type"] == "SphereLight")
        .unwrap()
        .clone();
    assert!(
        close(&bulb["position"], [250.0, -350.0, 250.0], 1e-3),
        "{bulb}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn blender_imports_the_stage_as_a_volume_sequence() {
    let dir = temp_dir("usd-blender");
    bake_sequence(&dir);
    let script = r#"
import bpy, json, sys
stage = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.usd_import(filepath=stage)
out = {"volumes": [], "meshes": 0, "lights": [], "cameras": 0}
for o in bpy.data.objects:
    if o.type == "VOLUME":
        v = o.data
        v.grids.load()
        out["volumes"].append({
            "sequence": v.is_sequence,
            "duration": v.frame_duration,
            "start": v.frame_start,
            "grids": sorted(g.name for g in v.grids),
            "file": bpy.path.abspath(v.filepath),
        })
    elif o.type == "MESH":
        out["meshes"] += 1
    elif o.type == "LIGHT":
        out["lights"].append(o.data.type)
    elif o.type == "CAMERA":
        out["cameras"] += 1
print("RESULT " + json.dumps(out))
"#;
    let script_path = dir.join("import.py");
    std::fs::write(&script_path, script).unwrap();
    let out = run(Command::new(Tool::Bpy.path())
        .arg(&script_path)
        .arg("--")
        .arg(dir.join("scene.usda")));
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .unwrap_or_else(|| panic!("no result in\n{out}"));
    let r: serde_json::Value = serde_json::from_str(line).unwrap();
    let volumes = r["volumes"].as_array().unwrap();
    assert_eq!(volumes.len(), 1, "{r}");
    let v = &volumes[0];
    assert_eq!(v["sequence"], true, "{r}");
    assert_eq!(v["duration"], 3, "{r}");
    assert_eq!(v["grids"], serde_json::json!(["density", "vel"]), "{r}");
    assert!(r["meshes"].as_u64().unwrap() >= 2, "{r}");
    let mut lights: Vec<String> = r["lights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    lights.sort();
    assert_eq!(lights, ["POINT", "SUN"], "{r}");
    assert_eq!(r["cameras"], 1, "{r}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A glowing gas's stage (`bake --usd`): fire-column's Volume has `flame` and
/// `temperature` fields (float, time-sampled over the frames, each file there) beside
/// `density` and `vel`; coloured-fog's a `color` field of float3.
fn openusd_reads_the_glow_fields_of_a_stage() {
    let dir = temp_dir("usd-glow");
    run(gasvdb().current_dir(&dir).args([
        "bake",
        "fire-column",
        "--resolution",
        "40",
        "--frames",
        "1-2",
        "-o",
        "f.####.vdb",
        "--usd",
        "fire.usda",
        "-q",
    ]));
    run(gasvdb().current_dir(&dir).args([
        "bake",
        "coloured-fog",
        "--resolution",
        "32",
        "-o",
        "c.vdb",
        "--usd",
        "fog.usda",
        "-q",
    ]));
    let s = read_stage(&dir.join("fire.usda"));
    let fields = &s["volumes"][0]["fields"];
    for (field, data_type) in [
        ("density", "float"),
        ("vel", "float3"),
        ("flame", "float"),
        ("temperature", "float"),
    ] {
        let f = &fields[field];
        assert_eq!(
            (&f["field_name"], &f["data_type"]),
            (&field.into(), &data_type.into()),
            "{s}"
        );
        let samples = f["samples"].as_object().unwrap();
        assert_eq!(samples.len(), 2, "{field}: {samples:?}");
        assert!(samples.values().all(|v| v["exists"] == true), "{samples:?}");
    }
    let s = read_stage(&dir.join("fog.usda"));
    let f = &s["volumes"][0]["fields"]["color"];
    assert_eq!(
        (&f["field_name"], &f["data_type"]),
        (&"color".into(), &"float3".into()),
        "{s}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[
        (
            "openusd_reads_the_stage_of_a_sequence_and_a_still",
            &[Tool::Usd],
            openusd_reads_the_stage_of_a_sequence_and_a_still,
        ),
        (
            "openusd_reads_the_glow_fields_of_a_stage",
            &[Tool::Usd],
            openusd_reads_the_glow_fields_of_a_stage,
        ),
        (
            "blender_imports_the_stage_as_a_volume_sequence",
            &[Tool::Bpy],
            blender_imports_the_stage_as_a_volume_sequence,
        ),
    ])
}
