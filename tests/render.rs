//! The marcher against closed forms, against itself (grid vs model, tables vs traced
//! shadows, 1 vs 2 threads), and on files OpenVDB wrote.

mod common;

use std::process::Command;

use gasvdb::Aabb;
use gasvdb::geometry::Surfaces;
use gasvdb::grid::{Grid, Transform};
use gasvdb::pipeline::{RenderJob, RenderOptions};
use gasvdb::preset::Override;
use gasvdb::render::{self, Camera, Image, Phase, RenderSettings, Scene, ShadowMode};
use gasvdb::shadow::{ShadowSource, ShadowTable, TableBuild};
use gasvdb::{GasObject, NoiseSpace};
use gasvdb::{GridField, ModelField};
use gasvdb::{Light, LightShape};
use gasvdb::{binned, compare};
use glam::{IVec3, Vec3};

use common::*;

const RHO: f32 = 0.5;
const TAU: f32 = 3.0;

fn settings(shadows: ShadowMode, step: f32, spp: u32) -> RenderSettings {
    RenderSettings {
        extinction: TAU,
        albedo: 1.0,
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        background_attenuation: 0.0,
        spp,
        step,
        shadow_step: step,
        min_transmittance: 0.0,
        shadows,
        seed: 1,
        bounces: 0,
        equiangular: true,
    }
}

/// A grid of constant RHO over 64³ voxels of size 1/64 (index 0..=63), stored as tiles.
fn uniform_box_grid() -> Grid {
    let mut g = Grid::new(Transform::uniform(1.0 / 64.0));
    for x in 0..8 {
        for y in 0..8 {
            for z in 0..8 {
                g.tree.set_tile(IVec3::new(x, y, z) * 8, 3, RHO, true);
            }
        }
    }
    g
}

/// A camera straight down the z axis at the box's centre, a small image.
fn head_on(size: u32) -> Camera {
    Camera::new(
        Vec3::new(0.5, 0.5, -4.0),
        Vec3::new(0.5, 0.5, 0.5),
        Vec3::Y,
        2.0,
        size,
        size,
    )
}

#[test]
fn uniform_box_with_no_light_has_transmittance_exp_minus_tau_rho_l() {
    let grid = uniform_box_grid();
    let field = GridField::new(&grid);
    let scene = Scene {
        field: &field,
        lights: vec![],
        tables: vec![],
        phase: Phase::isotropic(),
        camera: head_on(8),
        surfaces: Surfaces::default(),
        glow: None,
        occupancy: None,
    };
    let img = render::render(&scene, &settings(ShadowMode::Off, 1.0 / 256.0, 4), &());
    // 64 voxels of value RHO integrate to RHO · 64 voxels = RHO · 1 under trilinear filtering.
    let want = 1.0 - (-TAU * RHO * 1.0f32).exp();
    for p in &img.rgba {
        assert!((p[3] - want).abs() < 1e-3, "alpha {} vs {want}", p[3]);
        assert_eq!(&p[..3], &[0.0, 0.0, 0.0]);
    }
}

#[test]
fn uniform_box_lit_from_behind_the_camera_matches_single_scattering() {
    // A sun travelling along +z (from behind the camera): a point at depth s into the box
    // sees the light through depth s too, so L = a·E/(4π) · (1 − e^{−2τρ}) / 2.
    let gas = GasObject::new(
        Box::new(UnitBox(RHO)),
        NoiseSpace::default(),
        Aabb::EVERYWHERE,
    );
    let field = ModelField::new(&gas, 1.0 / 64.0);
    let sun = Light {
        name: "sun".into(),
        shape: LightShape::Sun { direction: Vec3::Z },
        intensity: Vec3::splat(2.0),
    };
    let want = 2.0 / (4.0 * std::f32::consts::PI) * (1.0 - (-2.0 * TAU * RHO).exp()) / 2.0;
    for mode in [ShadowMode::Table, ShadowMode::Traced] {
        let tables = vec![ShadowTable::build(
            &field,
            &sun,
            &TableBuild::fixed(64, ShadowSource::Model),
        )];
        let scene = Scene {
            field: &field,
            lights: vec![sun.clone()],
            tables,
            phase: Phase::isotropic(),
            camera: head_on(8),
            surfaces: Surfaces::default(),
            glow: None,
            occupancy: None,
        };
        let img = render::render(&scene, &settings(mode, 1.0 / 128.0, 16), &());
        for p in &img.rgba {
            assert!(
                (p[0] - want).abs() < 0.01 * want,
                "{mode:?}: {} vs {want}",
                p[0]
            );
            assert!((p[3] - (1.0 - (-TAU * RHO).exp())).abs() < 2e-3);
        }
    }
}

fn job(preset: &str, direct: bool, resolution: Option<u32>, shadows: ShadowMode) -> RenderJob {
    let mut overrides = vec![
        Override::new("camera.width", "160", "test"),
        Override::new("camera.height", "120", "test"),
    ];
    if let Some(r) = resolution {
        // Grid against model at several resolutions: the same fixed tables for both (sized
        // by accuracy, the model's tables would grow with evaluations of the model).
        overrides.push(Override::new("grid.resolution", r.to_string(), "test"));
        overrides.push(Override::new("render.shadow_resolution", "64", "test"));
    }
    let options = RenderOptions {
        overrides,
        direct,
        shadows,
        ..RenderOptions::default()
    };
    RenderJob::from_input(preset, &options).unwrap()
}

#[test]
fn grid_and_direct_renders_agree_and_converge() {
    for preset in ["steam-teacup", "smoke-column"] {
        let default_res = gasvdb::preset::load(preset)
            .unwrap()
            .preset
            .grid
            .resolution
            .unwrap();
        let mut last = 0.0;
        for res in [default_res / 2, default_res, default_res * 2] {
            let direct = job(preset, true, Some(res), ShadowMode::Table).render(&());
            let grid = job(preset, false, Some(res), ShadowMode::Table).render(&());
            let d = compare(&grid, &direct).unwrap();
            eprintln!(
                "{preset} at {res}: grid vs direct PSNR {:.2} dB, mean ratio {:.4}",
                d.psnr, d.mean_ratio
            );
            if res == default_res {
                assert!(
                    d.psnr >= 30.0,
                    "{preset}: {:.2} dB at the default resolution",
                    d.psnr
                );
            }
            assert!(d.psnr > last, "{preset}: PSNR did not rise at {res}");
            last = d.psnr;
        }
    }
}

#[test]
fn table_and_traced_shadows_agree() {
    // steam-plain is the densest gas (a wide slab with no falloff): where interpolating the
    // optical path darkens the most.
    for preset in ["steam-teacup", "smoke-column", "steam-plain"] {
        let table = job(preset, false, None, ShadowMode::Table).render(&());
        let traced = job(preset, false, None, ShadowMode::Traced).render(&());
        let off = job(preset, false, None, ShadowMode::Off).render(&());
        let d = compare(&table, &traced).unwrap();
        let shadowing = compare(&off, &traced).unwrap();
        eprintln!(
            "{preset}: table vs traced PSNR {:.2} dB (no shadows vs traced {:.2} dB)",
            d.psnr, shadowing.psnr
        );
        assert!(d.psnr >= 35.0, "{preset}: {:.2} dB", d.psnr);
        assert!(shadowing.psnr < d.psnr, "shadows must matter");
        let b = compare(&binned(&table, 4), &binned(&traced, 4)).unwrap();
        assert!((b.mean_ratio - 1.0).abs() < 0.02);
    }
}

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

#[test]
fn one_and_two_threads_give_the_same_image() {
    let dir = temp_dir("render-threads");
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("t{threads}.exr"));
        let o = gasvdb()
            .args([
                "render",
                "steam-teacup",
                "--width",
                "96",
                "--height",
                "72",
                "--spp",
                "2",
                "--quiet",
                "--threads",
                threads,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(std::fs::read(&out).unwrap());
    }
    assert!(files[0] == files[1]);
    let img = Image::from_exr(&files[0]).unwrap();
    assert!(
        img.rgba.iter().any(|p| p[3] > 0.1),
        "the steam is not visible"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn render_command_writes_exr_and_png_and_reads_vdb_files() {
    let dir = temp_dir("render-cli");
    let vdb = dir.join("steam.vdb");
    let o = gasvdb()
        .args([
            "bake",
            "steam-teacup",
            "--resolution",
            "48",
            "--quiet",
            "-o",
        ])
        .arg(&vdb)
        .output()
        .unwrap();
    assert!(o.status.success());
    let (exr, png) = (dir.join("a.exr"), dir.join("a.png"));
    let o = gasvdb()
        .arg("render")
        .arg(&vdb)
        .args(["--width", "64", "--height", "48", "-o"])
        .arg(&exr)
        .arg("-o")
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("rendered steam"));
    let img = Image::from_exr(&std::fs::read(&exr).unwrap()).unwrap();
    assert_eq!((img.width, img.height), (64, 48));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // The file's stored preset gives the camera: the same image as from the preset at that resolution.
    let from_preset = dir.join("p.exr");
    let o = gasvdb()
        .args([
            "render",
            "steam-teacup",
            "--resolution",
            "48",
            "--width",
            "64",
            "--height",
            "48",
            "-q",
            "-o",
        ])
        .arg(&from_preset)
        .output()
        .unwrap();
    assert!(o.status.success());
    let d = compare(
        &img,
        &Image::from_exr(&std::fs::read(&from_preset).unwrap()).unwrap(),
    )
    .unwrap();
    assert!(
        d.psnr > 60.0,
        "vdb and preset renders differ: {:.1} dB",
        d.psnr
    );
    // Bad input.
    for args in [
        &["render", "steam-teacup", "-o", "x.jpg"][..],
        &["render", "steam-teacup", "--g", "1.5", "-o", "x.png"],
    ] {
        let o = gasvdb().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    let o = gasvdb()
        .arg("render")
        .arg(&vdb)
        .args(["--grid", "nope", "-o"])
        .arg(dir.join("n.png"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("density"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gas_alone_from_a_file_does_not_keep_the_surfaces_shadows() {
    // The stored tables of a teacup preset hold the cup's shadow; without surfaces the file
    // must render like the preset without surfaces.
    let dir = temp_dir("render-no-surfaces");
    let vdb = dir.join("steam.vdb");
    let o = gasvdb()
        .args(["bake", "steam-teacup", "--quiet", "-o"])
        .arg(&vdb)
        .output()
        .unwrap();
    assert!(o.status.success());
    let common = [
        "--width",
        "96",
        "--height",
        "72",
        "--no-surfaces",
        "--background",
        "0,0,0",
        "-q",
        "-o",
    ];
    let (a, b) = (dir.join("file.exr"), dir.join("preset.exr"));
    assert!(
        gasvdb()
            .arg("render")
            .arg(&vdb)
            .args(common)
            .arg(&a)
            .status()
            .unwrap()
            .success()
    );
    assert!(
        gasvdb()
            .args(["render", "steam-teacup"])
            .args(common)
            .arg(&b)
            .status()
            .unwrap()
            .success()
    );
    let d = compare(
        &Image::from_exr(&std::fs::read(&a).unwrap()).unwrap(),
        &Image::from_exr(&std::fs::read(&b).unwrap()).unwrap(),
    )
    .unwrap();
    assert!(d.psnr > 60.0 && (d.mean_ratio - 1.0).abs() < 1e-4, "{d:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `render --json` counts the shadow-table lookups and those traced instead: none without
/// tables, some with them (fog-knot's trust marks trace most of its lookups), never more
/// traced than asked, and the same counts for one and two threads.
#[test]
fn the_summary_counts_table_lookups_and_the_traced_ones() {
    let dir = temp_dir("render-lookups");
    let summary = |shadows: &str, threads: &str| -> serde_json::Value {
        let o = gasvdb()
            .args(["render", "fog-knot", "--width", "48", "--height", "36"])
            .args(["--resolution", "48", "--json", "--shadows", shadows])
            .args(["--threads", threads, "-o"])
            .arg(dir.join("l.png"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let one = summary("table", "1");
    let two = summary("table", "2");
    let (asked, traced) = (
        one["shadow_lookups"].as_u64().unwrap(),
        one["shadow_lookups_traced"].as_u64().unwrap(),
    );
    assert!(asked > 1000 && traced > 0 && traced <= asked, "{one}");
    assert_eq!(one["shadow_lookups"], two["shadow_lookups"]);
    assert_eq!(one["shadow_lookups_traced"], two["shadow_lookups_traced"]);
    for shadows in ["traced", "off"] {
        let v = summary(shadows, "2");
        assert_eq!(v["shadow_lookups"], 0, "{shadows}: {v}");
        assert_eq!(v["shadow_lookups_traced"], 0, "{shadows}: {v}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The render reads a dense copy of the grid's voxels where the memory limit leaves room
/// (`Density::Grid::dense`): the image is the tree's, bit for bit, with traced shadows, with
/// tables and with bounced light.
#[test]
fn the_dense_copy_renders_the_trees_image_bit_for_bit() {
    use gasvdb::pipeline::Density;
    let bits = |i: &gasvdb::render::Image| {
        i.rgba
            .iter()
            .flat_map(|p| p.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    for (preset, shadows, bounces) in [
        ("steam-teacup", ShadowMode::Traced, 0),
        ("smoke-column", ShadowMode::Table, 0),
        ("patchy-fog", ShadowMode::Table, 2),
    ] {
        let mut j = job(preset, false, None, shadows);
        j.render.bounces = bounces;
        j.render.spp = 2;
        let with = j.render(&());
        let Density::Grid { dense, .. } = &mut j.density else {
            panic!("{preset}: a baked job has a grid");
        };
        assert!(dense.is_some(), "{preset}: the render made no dense copy");
        *dense = None;
        let without = j.render(&());
        assert!(
            bits(&with) == bits(&without),
            "{preset}: the dense copy changed the image"
        );
    }
}
