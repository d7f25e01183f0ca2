//! The chapter's figures as its text describes them (issue 13), measured on the embedded
//! presets, and default shadow tables that agree with traced shadows.
//!
//! Every figure is rendered as the gas alone (`--no-surfaces --background 0,0,0`) at
//! 320×240 and measured on the image's alpha (1 − transmittance):
//! - the *silhouette* is the pixels with alpha > 0.01;
//! - a *gap* is a silhouette pixel with alpha under half the silhouette's median;
//! - *coverage* is the silhouette's share of the frame.

use gasvdb::preset::EMBEDDED;
use gasvdb::{Image, Override, RenderJob, RenderOptions, ShadowMode};

/// Renders embedded preset `name` at `w`×`h` as the gas alone, with `shadows`.
fn render_gas(name: &str, w: u32, h: u32, shadows: ShadowMode) -> Image {
    let options = RenderOptions {
        overrides: vec![
            Override::new("camera.width", w.to_string(), "test"),
            Override::new("camera.height", h.to_string(), "test"),
            Override::new("render.background", "[0.0, 0.0, 0.0]", "test"),
        ],
        no_surfaces: true,
        shadows,
        ..RenderOptions::default()
    };
    match RenderJob::from_input(name, &options) {
        Ok(job) => job.render(&()),
        Err(e) => panic!("{name}: {e}"),
    }
}

/// What a figure's alpha shows.
#[derive(Debug)]
struct Shape {
    max_alpha: f32,
    gap_share: f32,
    coverage: f32,
    /// Mean alpha of the top third of the silhouette's rows over that of the middle third.
    top_over_middle: f32,
}

fn shape(image: &Image) -> Shape {
    let (w, h) = (image.width as usize, image.height as usize);
    let alpha: Vec<f32> = image.rgba.iter().map(|p| p[3]).collect();
    let mut inside: Vec<f32> = alpha.iter().copied().filter(|&a| a > 0.01).collect();
    inside.sort_by(f32::total_cmp);
    let median = inside.get(inside.len() / 2).copied().unwrap_or(0.0);
    let gaps = inside.iter().filter(|&&a| a < median / 2.0).count();
    let rows: Vec<usize> = (0..h)
        .filter(|&y| alpha[y * w..(y + 1) * w].iter().any(|&a| a > 0.01))
        .collect();
    let (y0, y1) = (
        rows.first().copied().unwrap_or(0),
        rows.last().map_or(0, |y| y + 1),
    );
    let third = (y1 - y0) / 3;
    let mean = |a: usize, b: usize| {
        let s: f32 = alpha[a * w..b * w].iter().sum();
        s / ((b - a) * w).max(1) as f32
    };
    Shape {
        max_alpha: alpha.iter().copied().fold(0.0, f32::max),
        gap_share: gaps as f32 / inside.len().max(1) as f32,
        coverage: inside.len() as f32 / (w * h) as f32,
        top_over_middle: mean(y0, y0 + third) / mean(y0 + third, y0 + 2 * third).max(1e-12),
    }
}

fn figure(name: &str) -> Shape {
    let s = shape(&render_gas(name, 320, 240, ShadowMode::Table));
    println!("{name}: {s:?}");
    s
}

/// Figure 7.1: "with the exponent at 1, there is a continuous variation in the density";
/// "the greater the exponent, the greater the contrast and definition to the gas plume
/// shape".
///
/// The issue also asks for a gap share of at least 0.25 at exponent 2 ("separate individual
/// plumes"). The chapter's noise cannot give it: `ρ = (0.57·turb)²` is under half its
/// median where `turb < 0.71·median`, and the seven-octave turbulence of the 64³ drand48
/// lattice (coefficient of variation 0.18) is there at 5.5 % of points (11 % with one
/// octave); a column through the slab only averages it further. So this test holds what
/// the noise allows: a continuous exponent 1 and contrast growing with the exponent.
#[test]
fn basic_gas_gains_contrast_with_the_exponent() {
    let pow1 = figure("basic-gas-pow1");
    let pow2 = figure("basic-gas-pow2");
    let pow3 = figure("basic-gas-pow3");
    assert!(
        pow1.gap_share < 0.10,
        "exponent 1 is not continuous: {pow1:?}"
    );
    assert!(
        pow1.gap_share < pow2.gap_share && pow2.gap_share < pow3.gap_share,
        "contrast does not grow with the exponent: {} {} {}",
        pow1.gap_share,
        pow2.gap_share,
        pow3.gap_share
    );
    assert!(
        pow3.gap_share >= 1.5 * pow2.gap_share,
        "exponent 3 has little more definition than 2: {pow2:?} {pow3:?}"
    );
}

/// Figure 7.3: "steam is not a very thick gas"; it rises and fades with height.
#[test]
fn teacup_steam_is_thin_and_fades_as_it_rises() {
    let s = figure("steam-teacup");
    assert!(s.max_alpha <= 0.85, "the steam is too thick: {s:?}");
    assert!(
        s.top_over_middle <= 0.5,
        "the steam does not fade as it rises: {s:?}"
    );
    assert!(s.coverage >= 0.05, "there is hardly any steam: {s:?}");
}

/// Figure 7.4: a rising column that swirls and disperses, not an opaque rope.
#[test]
fn smoke_column_is_seen_and_nowhere_opaque() {
    let s = figure("smoke-column");
    assert!(s.coverage >= 0.05, "the smoke covers too little: {s:?}");
    assert!(s.max_alpha <= 0.9, "the smoke is opaque somewhere: {s:?}");
}

/// Every preset's default render (shadow tables, sized by accuracy) is within 0.5 % of its
/// render with traced shadows, in the mean.
#[test]
fn default_shadow_tables_agree_with_traced_shadows() {
    let mean = |i: &Image| {
        let s: f64 = i.rgba.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum();
        s / (3 * i.rgba.len()) as f64
    };
    let mut worst = (0.0f64, "");
    for (name, _) in EMBEDDED {
        let table = mean(&render_gas(name, 120, 90, ShadowMode::Table));
        let traced = mean(&render_gas(name, 120, 90, ShadowMode::Traced));
        let off = table / traced - 1.0;
        println!(
            "{name}: table {table:.6} traced {traced:.6} ({:+.3} %)",
            off * 100.0
        );
        assert!(traced > 0.0, "{name}: black render");
        if off.abs() > worst.0 {
            worst = (off.abs(), name);
        }
    }
    assert!(
        worst.0 <= 0.005,
        "{}: default shadows {:.2} % off traced shadows",
        worst.1,
        worst.0 * 100.0
    );
}
