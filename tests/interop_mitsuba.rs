//! gasvdb's single-scattering render against Mitsuba 3's volumetric path tracer (max_depth
//! 2) on the exported scene: binned PSNR ≥ 35 dB and mean ratio within 2 %. A transposed
//! grid must fail the same comparison, which pins the axis order of the export.

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use gasvdb::render::Image;
use gasvdb::{binned, compare};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn exr(path: &Path) -> Image {
    Image::from_exr(&std::fs::read(path).unwrap()).unwrap()
}

/// Every setting the two renderers must share for single scattering: no ambient term, no
/// background, no surfaces.
const SHARED: [&str; 9] = [
    "--width",
    "160",
    "--height",
    "120",
    "--ambient",
    "0,0,0",
    "--background",
    "0,0,0",
    "--no-surfaces",
];

fn gasvdb_agrees_with_mitsuba_on_smoke_and_steam() {
    let py = Tool::Mitsuba.path();
    let dir = temp_dir("mitsuba");
    // coloured-fog: its `color` grid as Mitsuba's albedo volume (albedo.vol).
    for (preset, spp) in [
        ("smoke-column", "256"),
        ("steam-teacup", "256"),
        ("coloured-fog", "256"),
    ] {
        let scene_dir = dir.join(preset);
        run(gasvdb()
            .args([
                "export", "mitsuba", preset, "--width", "160", "--height", "120", "-o",
            ])
            .arg(&scene_dir));
        let theirs = dir.join(format!("{preset}-mitsuba.exr"));
        run(Command::new(&py)
            .arg(root().join("tools/mitsuba/render.py"))
            .arg(scene_dir.join("scene.xml"))
            .arg("-o")
            .arg(&theirs)
            .args(["--spp", spp]));
        let ours = dir.join(format!("{preset}-gasvdb.exr"));
        run(gasvdb()
            .args(["render", preset, "--spp", "16", "-q"])
            .args(SHARED)
            .arg("-o")
            .arg(&ours));
        assert_eq!(
            scene_dir.join("albedo.vol").exists(),
            preset == "coloured-fog",
            "{preset}"
        );
        let (a, b) = (exr(&ours), exr(&theirs));
        let d = compare(&binned(&a, 4), &binned(&b, 4)).unwrap();
        eprintln!(
            "{preset}: gasvdb vs Mitsuba binned PSNR {:.2} dB, mean ratio {:.4}",
            d.psnr, d.mean_ratio
        );
        assert!(
            d.psnr >= 35.0 && (d.mean_ratio - 1.0).abs() <= 0.02,
            "{preset}: {d:?}"
        );

        if preset == "smoke-column" {
            // Transpose the grid (x ↔ z) in the VOL file: the comparison must fail.
            let vol = std::fs::read(scene_dir.join("density.vol")).unwrap();
            let i = |k: usize| {
                i32::from_le_bytes(vol[8 + 4 * k..12 + 4 * k].try_into().unwrap()) as usize
            };
            let (nx, ny, nz) = (i(0), i(1), i(2));
            let mut t = vol[..48].to_vec();
            t[8..12].copy_from_slice(&(nz as i32).to_le_bytes());
            t[16..20].copy_from_slice(&(nx as i32).to_le_bytes());
            for x in 0..nx {
                for y in 0..ny {
                    for z in 0..nz {
                        let at = 48 + 4 * ((z * ny + y) * nx + x);
                        t.extend_from_slice(&vol[at..at + 4]);
                    }
                }
            }
            let tdir = dir.join("transposed");
            std::fs::create_dir_all(&tdir).unwrap();
            std::fs::write(tdir.join("density.vol"), t).unwrap();
            std::fs::copy(scene_dir.join("scene.xml"), tdir.join("scene.xml")).unwrap();
            let wrong = dir.join("transposed.exr");
            run(Command::new(&py)
                .arg(root().join("tools/mitsuba/render.py"))
                .arg(tdir.join("scene.xml"))
                .arg("-o")
                .arg(&wrong)
                .args(["--spp", "64"]));
            let d = compare(&binned(&a, 4), &binned(&exr(&wrong), 4)).unwrap();
            eprintln!(
                "transposed grid: binned PSNR {:.2} dB, mean ratio {:.4}",
                d.psnr, d.mean_ratio
            );
            assert!(d.psnr < 30.0, "a transposed grid passed: {d:?}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The teacup exported as meshes stands where gasvdb's analytic surfaces do: Mitsuba's
/// silhouette of the cup and saucer (gas made transparent, no table) matches gasvdb's to
/// within a pixel along the edges.
/// What Mitsuba cannot render is said: a glowing gas's export warns that its emission is
/// left out.
fn the_export_of_a_glowing_gas_says_its_emission_is_left_out() {
    let dir = temp_dir("mitsuba-glow");
    let o = gasvdb()
        .args([
            "export",
            "mitsuba",
            "fire-column",
            "--resolution",
            "48",
            "-o",
        ])
        .arg(dir.join("fire"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("emits nothing"), "{err}");
    assert!(dir.join("fire/scene.xml").exists());
    std::fs::remove_dir_all(&dir).ok();
}

fn the_teacup_meshes_render_where_the_surfaces_are() {
    let py = Tool::Mitsuba.path();
    let dir = temp_dir("mitsuba-cup");
    let scene = [
        "--set",
        "render.extinction=0",
        "--set",
        "surface[0].table=false",
        "--width",
        "160",
        "--height",
        "120",
    ];
    run(gasvdb()
        .args([
            "export",
            "mitsuba",
            "steam-teacup",
            "--surfaces",
            "--spp",
            "16",
            "-o",
        ])
        .arg(dir.join("scene"))
        .args(scene));
    assert!(dir.join("scene/surface_0.obj").exists());
    let theirs = dir.join("mitsuba.exr");
    run(Command::new(&py)
        .arg(root().join("tools/mitsuba/render.py"))
        .arg(dir.join("scene/scene.xml"))
        .arg("-o")
        .arg(&theirs));
    let ours = dir.join("gasvdb.exr");
    run(gasvdb()
        .args(["render", "steam-teacup", "-q", "-o"])
        .arg(&ours)
        .args(scene));
    let (covered, differ, off) = silhouettes(&exr(&ours), &exr(&theirs));
    assert!(covered > 1000, "the cup covers {covered} pixels");
    eprintln!(
        "teacup silhouettes: {covered} pixels covered, {differ} differ, {off} of them off the edges"
    );
    assert_eq!(off, 0);
    std::fs::remove_dir_all(&dir).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[
        (
            "gasvdb_agrees_with_mitsuba_on_smoke_and_steam",
            &[Tool::Mitsuba],
            gasvdb_agrees_with_mitsuba_on_smoke_and_steam,
        ),
        (
            "the_export_of_a_glowing_gas_says_its_emission_is_left_out",
            &[],
            the_export_of_a_glowing_gas_says_its_emission_is_left_out,
        ),
        (
            "the_teacup_meshes_render_where_the_surfaces_are",
            &[Tool::Mitsuba],
            the_teacup_meshes_render_where_the_surfaces_are,
        ),
    ])
}
