//! Light that bounces (`render --bounces N`, `src/render/walk.rs`): 0 is the single
//! scattering render byte for byte, a walk with albedo 0 adds nothing, bounces only add
//! light and converge as N grows, the image is the same for any number of threads, and a
//! direct render refuses them. The comparison with Mitsuba's `volpath` at `max_depth` N + 2
//! is in `tests/interop_mitsuba.rs`.

mod common;

use std::path::Path;

use common::*;
use gasvdb::render::Image;

fn exr(path: &Path) -> Image {
    Image::from_exr(&std::fs::read(path).expect("read")).expect("an EXR")
}

/// Renders `preset` small with `extra` options into `dir/name.exr`; the EXR's bytes.
fn render(dir: &Path, preset: &str, name: &str, extra: &[&str]) -> Vec<u8> {
    let out = format!("{name}.exr");
    let mut args = vec![
        "render", preset, "--width", "64", "--height", "48", "--spp", "4", "-q", "-o",
    ];
    args.push(&out);
    args.extend_from_slice(extra);
    ok(&gasvdb_in(dir, &args));
    std::fs::read(dir.join(&out)).expect("the image")
}

#[test]
fn no_bounces_is_single_scattering_byte_for_byte_and_albedo_0_adds_nothing() {
    let dir = temp_dir("bounces-zero");
    for preset in ["steam-teacup", "patchy-fog", "coloured-fog"] {
        let plain = render(&dir, preset, "plain", &[]);
        let zero = render(&dir, preset, "zero", &["--bounces", "0"]);
        assert!(
            plain == zero,
            "{preset}: --bounces 0 is not the single-scattering render"
        );
        let dark = render(&dir, preset, "dark", &["--albedo", "0"]);
        let dark_walked = render(
            &dir,
            preset,
            "dark-walked",
            &["--albedo", "0", "--bounces", "3"],
        );
        assert!(
            dark == dark_walked,
            "{preset}: a walk with albedo 0 added light"
        );
        let walked = render(&dir, preset, "walked", &["--bounces", "2"]);
        assert!(walked != plain, "{preset}: bounces changed nothing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bounces_add_light_that_converges_and_is_the_same_on_any_threads() {
    let dir = temp_dir("bounces-more");
    let mean = |name: &str| image_mean(&exr(&dir.join(format!("{name}.exr"))));
    for preset in ["steam-teacup", "smoke-column"] {
        let args = |n: &'static str| vec!["--bounces", n, "--ambient", "0,0,0", "--no-surfaces"];
        render(&dir, preset, "b0", &args("0"));
        let one = render(&dir, preset, "b1", &args("1"));
        render(&dir, preset, "b4", &args("4"));
        render(&dir, preset, "b16", &args("16"));
        let (m0, m1, m4, m16) = (mean("b0"), mean("b1"), mean("b4"), mean("b16"));
        println!("{preset}: mean 0 bounces {m0:.5}, 1 {m1:.5}, 4 {m4:.5}, 16 {m16:.5}");
        // Albedo 1: each order adds light, and the orders' light falls off (a geometric
        // series in the albedo and the chance to stay in the gas).
        assert!(m1 > m0 * 1.01 && m4 > m1 && m16 >= m4 * 0.99, "{preset}");
        assert!(m16 - m4 < m1 - m0, "{preset}: the series does not converge");
        let threads = render(
            &dir,
            preset,
            "b1-t1",
            &[&args("1")[..], &["--threads", "1"]].concat(),
        );
        assert!(one == threads, "{preset}: one thread renders another image");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_direct_render_refuses_bounces() {
    let dir = temp_dir("bounces-direct");
    let o = gasvdb_in(
        &dir,
        &[
            "render",
            "patchy-fog",
            "--direct",
            "--bounces",
            "2",
            "--width",
            "8",
            "--height",
            "8",
            "-q",
            "-o",
            "d.exr",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("render.bounces") && err.contains("--direct"),
        "{err}"
    );
    let o = gasvdb_in(
        &dir,
        &[
            "render",
            "patchy-fog",
            "--bounces",
            "-1",
            "-q",
            "-o",
            "d.exr",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("render.bounces"));
    let _ = std::fs::remove_dir_all(&dir);
}
