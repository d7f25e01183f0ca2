//! A mesh envelope's distances and sides kept between bakes (`gasvdb::geometry::SideMemo`,
//! what makes a live preview's edits cheap) change no value: seeded gases in the embedded
//! meshes (placed, turned, scaled; inside and shell; any falloff and turbulence) bake, after
//! an edit of their density and noise, or of a narrower edge, the same grid with the memo
//! warm as with it cold,
//! and the same as a bake that keeps nothing (larger than the memo). Its own test binary:
//! no other bake shares the process's memo while it runs.

mod common;

use gasvdb::Drand48;
use gasvdb::geometry::{ENVELOPE_SIDES, MEMO_VOXELS};
use gasvdb::preset::LoadedPreset;

/// The active values of a bake of `loaded` (every voxel and tile) and its evaluated voxels.
fn records(loaded: &LoadedPreset) -> (Vec<common::Record>, u64) {
    let (grid, report) = common::bake_in_process(loaded);
    (common::records(&grid), report.evaluated_voxels)
}

fn preset(text: &str) -> LoadedPreset {
    gasvdb::preset::parse("memo", "the memo's test", text).unwrap()
}

#[test]
fn a_warm_memo_bakes_what_a_cold_one_does() {
    let mut rng = Drand48::seeded(61);
    let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
    let mut recalled = 0;
    for case in 0..12 {
        let mesh = ["meshes/torus-knot.obj", "meshes/mug.obj"][case % 2];
        let mode = if case % 3 == 2 {
            format!("mode = \"shell\"\nthickness = {:?}\n", r(0.02, 0.1))
        } else {
            "mode = \"inside\"\n".to_string()
        };
        let placed = format!(
            "[shape]\nkind = \"mesh\"\nmesh = \"{mesh}\"\nposition = [{:?}, {:?}, {:?}]\nrotation_deg = [{:?}, {:?}, 0.0]\nscale = {:?}\n{mode}",
            r(-0.2, 0.2),
            r(0.5, 0.9),
            r(-0.2, 0.2),
            r(-40.0, 40.0),
            r(-180.0, 180.0),
            r(0.6, 1.1),
        );
        let (falloff, turbulence) = (r(0.0, 0.08), r(0.0, 0.15));
        let edge = |f: f64, t: f64| format!("{placed}falloff = {f:?}\nturbulence = {t:?}\n");
        let shape = edge(falloff, turbulence);
        let resolution = 24 + (r(0.0, 40.0) as u32);
        let gas = |density: f64, shift: f64| {
            format!(
                "[model.patchy_fog]\nmax_density = {density:?}\nexponent = 2.0\n{shape}[object]\nbounds_min = [-1.8, -0.2, -1.8]\nbounds_max = [1.8, 1.8, 1.8]\nnoise_scale = [4.0, 4.0, 4.0]\nnoise_translation = [{shift:?}, 3.0, 5.0]\n[grid]\nresolution = {resolution}\n"
            )
        };
        let first = preset(&gas(r(0.3, 0.9), r(0.0, 9.0)));
        let edited = preset(&gas(r(0.3, 0.9), r(0.0, 9.0)));
        ENVELOPE_SIDES.forget();
        records(&first);
        let kept = ENVELOPE_SIDES.voxels();
        assert!(kept > 0, "case {case}: the first bake kept nothing");
        let warm = records(&edited);
        ENVELOPE_SIDES.forget();
        let cold = records(&edited);
        assert!(!cold.0.is_empty(), "case {case}: no gas");
        assert!(
            warm == cold,
            "case {case} ({mesh}, {resolution}): the warm memo's bake differs"
        );
        // A warm bake of the same preset, every voxel recalled.
        assert!(
            records(&edited) == cold,
            "case {case}: the second warm bake"
        );
        // A narrower envelope (less falloff and turbulence) reads the farther-searched
        // sides and keeps nothing of its own over them.
        let narrower =
            preset(&gas(0.5, 1.0).replace(&shape, &edge(falloff * 0.5, turbulence * 0.3)));
        ENVELOPE_SIDES.forget();
        records(&first);
        let warm = records(&narrower);
        assert_eq!(
            ENVELOPE_SIDES.voxels(),
            kept,
            "case {case}: the narrower bake kept its own"
        );
        ENVELOPE_SIDES.forget();
        assert!(
            warm == records(&narrower),
            "case {case} ({mesh}, {resolution}): the narrower envelope's warm bake differs"
        );
        // A wider one searches farther than was kept: it finds its sides afresh.
        let wider = preset(&gas(0.5, 1.0).replace(&shape, &edge(falloff + 0.2, turbulence + 0.4)));
        ENVELOPE_SIDES.forget();
        records(&first);
        let warm = records(&wider);
        ENVELOPE_SIDES.forget();
        assert!(
            warm == records(&wider),
            "case {case} ({mesh}, {resolution}): the wider envelope's warm bake differs"
        );
        recalled += kept;
        eprintln!(
            "case {case}: {mesh} at {resolution}, {} active voxels, {kept} sides kept",
            cold.0.len()
        );
    }
    assert!(recalled > 10_000, "{recalled}");
    // A bake larger than the memo keeps what fits and bakes what a cold one does.
    let big = preset(
        "[model.patchy_fog]\nmax_density = 0.5\nexponent = 3.0\n[shape]\nkind = \"mesh\"\nmesh = \"meshes/torus-knot.obj\"\nposition = [0.0, 0.8, 0.0]\nfalloff = 0.04\nturbulence = 0.11\n[object]\nbounds_min = [-1.75, 0.05, -1.75]\nbounds_max = [1.75, 1.55, 1.75]\nnoise_scale = [4.0, 4.0, 4.0]\n[grid]\nresolution = 320\n",
    );
    ENVELOPE_SIDES.forget();
    let (cold, evaluated) = records(&big);
    assert!(evaluated as usize > MEMO_VOXELS, "{evaluated} evaluated");
    assert!(ENVELOPE_SIDES.voxels() <= MEMO_VOXELS);
    assert!(records(&big).0 == cold, "the large bake, warm");
}
