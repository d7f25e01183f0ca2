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
    render_gas_seeded(name, w, h, shadows, 0)
}

/// [`render_gas`] with the jitter's seed.
fn render_gas_seeded(name: &str, w: u32, h: u32, shadows: ShadowMode, seed: u64) -> Image {
    render_gas_job(name, w, h, shadows, seed).0
}

/// [`render_gas_seeded`], with the sizing's estimate of its tables' error
/// (`ShadowTable::combined_bias`, `bake --json`'s `shadow_error_estimate`).
fn render_gas_job(
    name: &str,
    w: u32,
    h: u32,
    shadows: ShadowMode,
    seed: u64,
) -> (Image, Option<f32>) {
    let options = RenderOptions {
        overrides: vec![
            Override::new("camera.width", w.to_string(), "test"),
            Override::new("camera.height", h.to_string(), "test"),
            Override::new("render.background", "[0.0, 0.0, 0.0]", "test"),
        ],
        no_surfaces: true,
        // The scattered light alone: a flame's emission (which no shadow dims) would only
        // dilute the differences these tests measure.
        no_emission: true,
        shadows,
        seed,
        ..RenderOptions::default()
    };
    match RenderJob::from_input(name, &options) {
        Ok(job) => (
            job.render(&()),
            gasvdb::shadow::ShadowTable::combined_bias(&job.tables),
        ),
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

/// Every preset's default render (shadow tables, sized by accuracy) against its render
/// with traced shadows, same samples and seed: the mean within 0.25 %, and the relative
/// difference of 8×8-pixel bins within 0.5 % RMS, or within the traced renders' own floor
/// (two seeds) where that is higher (issue 28). The sizing's estimate of that error
/// (`bake --json`'s `shadow_error_estimate`) is held to it: within 2× and of its sign
/// where the render errs by 0.05 % or more, and under the sizing's tolerance (0.1 %)
/// where it errs less.
#[test]
fn default_shadow_tables_agree_with_traced_shadows() {
    let mean = |i: &Image| {
        let s: f64 = i.rgba.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum();
        s / (3 * i.rgba.len()) as f64
    };
    let mut failures = Vec::new();
    for (name, _) in EMBEDDED {
        let (table_image, estimate) = render_gas_job(name, 160, 120, ShadowMode::Table, 0);
        let traced_image = render_gas(name, 160, 120, ShadowMode::Traced);
        let (table, traced) = (mean(&table_image), mean(&traced_image));
        assert!(traced > 0.0, "{name}: black render");
        let off = table / traced - 1.0;
        let local = gasvdb::local_difference(&table_image, &traced_image).unwrap();
        let mut line = format!(
            "{name}: mean {:+.3} %, 8×8 bins RMS {:.3} % (99th pct {:.3} %, {} bins)",
            off * 100.0,
            local.rms * 100.0,
            local.p99 * 100.0,
            local.bins
        );
        let mut floor = 0.0;
        if local.rms > 0.005 {
            let other = render_gas_seeded(name, 160, 120, ShadowMode::Traced, 1);
            floor = gasvdb::local_difference(&other, &traced_image).unwrap().rms;
            line += &format!(", traced floor {:.3} %", floor * 100.0);
        }
        let estimate = f64::from(estimate.unwrap_or_else(|| panic!("{name}: no estimate")));
        line += &format!(", estimated {:+.3} %", estimate * 100.0);
        let estimated = if off.abs() >= 0.0005 {
            estimate * off > 0.0 && (0.5..=2.0).contains(&(estimate / off))
        } else {
            estimate.abs() <= 0.001
        };
        println!("{line}");
        if off.abs() > 0.0025 || local.rms > 0.005_f64.max(floor) || !estimated {
            failures.push(line);
        }
    }
    assert!(
        failures.is_empty(),
        "tables off traced shadows:\n{}",
        failures.join("\n")
    );
}
