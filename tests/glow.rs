//! Gas that glows and has colour (`[emission]`, `[color]`, the flame model): the grids a
//! bake writes and `--grids` chooses, the flame's motion, the emission's integral in the
//! marcher, and seeded flames of every shape within their bounds.

mod common;

use std::path::Path;

use gasvdb::grid::{Grid, Transform};
use gasvdb::pipeline::{self, BakeOptions, GridSet};
use gasvdb::preset::{self, Override};
use gasvdb::render::{self, Camera, Glow, Phase, RenderSettings, Scene, ShadowMode};
use gasvdb::{Drand48, Occupancy};
use glam::{IVec3, Vec3};

use common::{gasvdb_in as gasvdb, ok};

/// The float grid `name` of a file.
fn grid(path: &Path, name: &str) -> Grid {
    let f = gasvdb::read_vdb(path).unwrap();
    f.grid(name)
        .unwrap_or_else(|| panic!("{}: no {name}", path.display()))
        .grid
        .clone()
}

/// The flame-weighted centroid of a grid, in index units.
fn centroid(g: &Grid) -> Vec3 {
    let (mut sum, mut w) = (glam::DVec3::ZERO, 0.0f64);
    g.tree.visit_leaves(&mut |l| {
        l.for_each_active(|p, v| {
            sum += p.as_dvec3() * v as f64;
            w += v as f64;
        })
    });
    (sum / w).as_vec3()
}

/// Σ|a(p + lag·ŷ) − b(p)| over b's active voxels, relative to Σ b.
fn mismatch(a: &Grid, b: &Grid, lag: i32) -> f64 {
    let mut acc = a.tree.accessor();
    let (mut d, mut s) = (0.0f64, 0.0f64);
    b.tree.visit_leaves(&mut |l| {
        l.for_each_active(|p, v| {
            d += (acc.get(p + IVec3::new(0, lag, 0)) - v).abs() as f64;
            s += v as f64;
        })
    });
    d / s
}

/// `bake fire-column --frames 1-12` writes density, vel, flame and temperature per frame,
/// each with its units; the flame visibly flickers and rises: its centroid moves, its shape
/// changes from frame to frame, and each frame matches the one before best when moved up.
#[test]
fn a_fire_sequence_flickers_and_rises() {
    let dir = common::Scratch::new("glow", "fire");
    ok(&gasvdb(
        &dir,
        &[
            "bake",
            "fire-column",
            "--frames",
            "1-12",
            "--resolution",
            "96",
            "-q",
            "-o",
            "f.####.vdb",
        ],
    ));
    let mut flames = Vec::new();
    for f in 1..=12 {
        let path = dir.join(format!("f.{f:04}.vdb"));
        let file = gasvdb::read_vdb(&path).unwrap();
        let names: Vec<&str> = file.grids.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(
            names,
            ["density", "vel", "flame", "temperature"],
            "frame {f}"
        );
        let t = file.grid("temperature").unwrap();
        let meta = |k: &str| t.metadata.get(k).cloned();
        assert_eq!(
            meta("gasvdb:temperature_units").and_then(|v| v.as_str().map(str::to_string)),
            Some("kelvin / 1000".into())
        );
        assert_eq!(meta("gasvdb:frame"), Some(gasvdb::vdb::MetaValue::Int32(f)));
        flames.push(grid(&path, "flame"));
    }
    let centroids: Vec<Vec3> = flames.iter().map(centroid).collect();
    let spread = centroids
        .iter()
        .flat_map(|a| centroids.iter().map(move |b| a.distance(*b)))
        .fold(0.0f32, f32::max);
    assert!(
        spread > 0.5,
        "the flame's centroid stays put: {centroids:?}"
    );
    let mut lags = Vec::new();
    for (k, pair) in flames.windows(2).enumerate() {
        let (a, b) = (&pair[0], &pair[1]);
        let same = mismatch(b, a, 0);
        eprintln!("frames {} and {}: shape mismatch {same:.3}", k + 1, k + 2);
        assert!(
            same > 0.03,
            "frames {} and {}: the same shape ({same})",
            k + 1,
            k + 2
        );
        let best = (-4..=4)
            .min_by(|&x, &y| mismatch(b, a, x).total_cmp(&mismatch(b, a, y)))
            .unwrap();
        lags.push(best);
    }
    // Each frame matches the one before best moved up (the tongues rise), but for a frame
    // or two where the flicker's change outweighs the rise.
    let up = lags.iter().filter(|&&l| l > 0).count();
    eprintln!("flame centroids spread {spread:.2} voxels; best vertical lags {lags:?}");
    assert!(
        up >= 8 && lags.iter().all(|&l| l >= 0),
        "best vertical lags {lags:?}"
    );
}

/// `--grids` writes the grids named, in the file's order, and refuses what the preset
/// cannot make, an unknown name, and a list without `density` (exit 2, nothing written).
#[test]
fn grids_chooses_what_a_bake_writes() {
    let dir = common::Scratch::new("glow", "grids");
    let bake = |args: &[&str]| {
        let mut all = vec!["bake", "-q", "--resolution", "40", "--no-shadows"];
        all.extend_from_slice(args);
        gasvdb(&dir, &all)
    };
    ok(&bake(&[
        "fire-column",
        "--grids",
        "density,temperature",
        "-o",
        "a.vdb",
    ]));
    let names = |p: &str| -> Vec<String> {
        gasvdb::read_vdb(&dir.join(p))
            .unwrap()
            .grids
            .iter()
            .map(|g| g.name.clone())
            .collect()
    };
    assert_eq!(names("a.vdb"), ["density", "temperature"]);
    ok(&bake(&[
        "coloured-fog",
        "--grids",
        "density",
        "-o",
        "b.vdb",
    ]));
    assert_eq!(names("b.vdb"), ["density"]);
    ok(&bake(&["coloured-fog", "-o", "c.vdb"]));
    assert_eq!(names("c.vdb"), ["density", "color"]);
    for (args, says) in [
        (
            &["smoke-column", "--grids", "density,flame", "-o", "x.vdb"][..],
            "no [emission]",
        ),
        (
            &["steam-plain", "--grids", "density,color", "-o", "x.vdb"][..],
            "no [color]",
        ),
        (
            &["fire-column", "--grids", "density,vel", "-o", "x.vdb"][..],
            "a still has no velocity",
        ),
        (
            &["fire-column", "--grids", "temperature", "-o", "x.vdb"][..],
            "`density` must be among",
        ),
        (
            &["fire-column", "--grids", "density,heat", "-o", "x.vdb"][..],
            "unknown grid `heat`",
        ),
    ] {
        let o = bake(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!dir.join("x.vdb").exists(), "{args:?} wrote a file");
    }
    // The library's own check, for the Python package.
    assert!(GridSet::parse(&["density", "flame", "color"]).is_ok());
    // A sharded bake writes the density only: a glowing preset is refused, not cut.
    let o = bake(&["fire-column", "--shard", "1/2", "-o", "x.vdb"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bake it whole"), "{err}");
    // A direct render says it leaves the glow out.
    let o = gasvdb(
        &dir,
        &[
            "render",
            "fire-column",
            "--direct",
            "--resolution",
            "24",
            "--width",
            "16",
            "--height",
            "16",
            "-o",
            "d.png",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("leaves out the [emission]"),
        "{err}"
    );
}

/// `render --no-emission` leaves the flame out: the fire's image is far darker (a third at most), and the
/// coloured fog's colour stays (a flag of emission only).
#[test]
fn no_emission_leaves_the_flame_out() {
    let dir = common::Scratch::new("glow", "no-emission");
    let mean = |name: &str| {
        let image =
            gasvdb::render::Image::from_exr(&std::fs::read(dir.join(name)).unwrap()).unwrap();
        let s: f64 = image
            .rgba
            .iter()
            .map(|p| f64::from(p[0] + p[1] + p[2]))
            .sum();
        s / image.rgba.len() as f64
    };
    // One small render of `preset` at `size` (width, height) with `extra` flags, to `out`.
    let render = |preset: &str, size: [&str; 2], extra: &[&str], out: &str| {
        let mut all = vec![
            "render",
            preset,
            "--resolution",
            "48",
            "--width",
            size[0],
            "--height",
            size[1],
            "--spp",
            "2",
            "-q",
        ];
        all.extend_from_slice(extra);
        all.extend_from_slice(&["-o", out]);
        ok(&gasvdb(&dir, &all));
    };
    render("fire-column", ["48", "64"], &[], "on.exr");
    render("fire-column", ["48", "64"], &["--no-emission"], "off.exr");
    let (on, off) = (mean("on.exr"), mean("off.exr"));
    assert!(
        off > 0.0 && on > 3.0 * off,
        "with emission {on}, without {off}"
    );
    render("coloured-fog", ["32", "24"], &[], "a.exr");
    render("coloured-fog", ["32", "24"], &["--no-emission"], "b.exr");
    let (a, b) = (
        std::fs::read(dir.join("a.exr")).unwrap(),
        std::fs::read(dir.join("b.exr")).unwrap(),
    );
    assert!(a == b, "--no-emission changed a gas that does not glow");
}

/// The glowing presets bake the same bytes on one thread and on two.
#[test]
fn glowing_bakes_are_the_same_on_any_thread_count() {
    let dir = common::Scratch::new("glow", "threads");
    for preset in ["fire-column", "candle", "coloured-fog"] {
        for threads in ["1", "2"] {
            ok(&gasvdb(
                &dir,
                &[
                    "bake",
                    preset,
                    "--resolution",
                    "48",
                    "--frames",
                    "3",
                    "--threads",
                    threads,
                    "-q",
                    "-o",
                    &format!("{preset}-{threads}.####.vdb"),
                ],
            ));
        }
        for suffix in [".0003.vdb", ".0003.shadows.vdb"] {
            let a = std::fs::read(dir.join(format!("{preset}-1{suffix}"))).unwrap();
            let b = std::fs::read(dir.join(format!("{preset}-2{suffix}"))).unwrap();
            assert!(a == b, "{preset}{suffix}: 1 and 2 threads differ");
        }
    }
}

/// A cube of `n`³ voxels of side 1 at the origin, every voxel `value`.
fn cube(n: i32, value: f32) -> Grid {
    let mut g = Grid::new(Transform::uniform(1.0 / n as f64));
    for x in (0..n).step_by(8) {
        for y in (0..n).step_by(8) {
            for z in (0..n).step_by(8) {
                g.tree.set_tile(IVec3::new(x, y, z), 3, value, true);
            }
        }
    }
    g
}

/// The mean of the 3×3 pixels (all through the cube's middle) of the cube seen face on, with a density `rho` (τ = 1) and a
/// temperature `kelvin` at Blackbody Intensity 1.
fn face_on(rho: f32, kelvin: f32, step: f32) -> Vec3 {
    let density = cube(32, rho);
    let temperature = cube(32, kelvin);
    let field = gasvdb::GridField::new(&density);
    let scene = Scene {
        field: &field,
        lights: Vec::new(),
        tables: Vec::new(),
        phase: Phase::isotropic(),
        camera: Camera::new(
            Vec3::new(0.5, 0.5, -3.0),
            Vec3::new(0.5, 0.5, 0.5),
            Vec3::Y,
            2.0,
            3,
            3,
        ),
        surfaces: Default::default(),
        occupancy: Some(Occupancy::from_grids(&[&density, &temperature])),
        glow: Some(Glow {
            temperature: Some(temperature),
            intensity: 1.0,
            color: None,
        }),
    };
    let settings = RenderSettings {
        extinction: 1.0,
        albedo: 0.0,
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        background_attenuation: 0.0,
        spp: 64,
        step,
        shadow_step: step,
        min_transmittance: 1e-6,
        shadows: ShadowMode::Off,
        seed: 3,
        bounces: 0,
        equiangular: true,
    };
    let image = render::render(&scene, &settings, &());
    let sum: Vec3 = image.rgba.iter().map(|p| Vec3::new(p[0], p[1], p[2])).sum();
    sum / image.rgba.len() as f32
}

/// The march's emission is the exact integral through a uniform slab: `E·L` without
/// density, `E·(1 − e^{−σL})/σ` with it, E Cycles' blackbody; whatever the step (within
/// 1 % of the brightest channel, each channel).
#[test]
fn emission_integrates_exactly_through_a_slab() {
    for step in [0.01, 0.05, 0.2] {
        for (rho, kelvin) in [
            (0.0f32, 1500.0),
            (0.0, 3000.0),
            (2.0, 2000.0),
            (0.5, 6500.0),
        ] {
            let e = gasvdb::blackbody_radiance(kelvin, 1.0);
            let length = if rho > 0.0 {
                (1.0 - (-rho).exp()) / rho
            } else {
                1.0
            };
            // (A pixel holds no negative light: the fit's negative blue below 1902 K is 0.)
            let want = (e * length).max(Vec3::ZERO);
            let got = face_on(rho, kelvin, step);
            let off = ((got - want).abs() / want.max_element()).max_element();
            assert!(
                off < 0.01,
                "ρ {rho}, {kelvin} K, step {step}: {got} vs {want}"
            );
        }
    }
}

/// Seeded flames of every shape (any radius, height, wander, flicker, sharpness and
/// temperatures in range, over any lattice): the bake's flame lies in 0–1 and within the
/// object's bounds, its temperature between the tip's and the core's, active exactly
/// where the flame is, and the bake does not fail.
#[test]
fn seeded_flames_stay_in_range() {
    let mut rng = Drand48::seeded(37);
    let mut glowing = 0;
    for case in 0..24 {
        let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
        let radius = r(0.02, 0.4);
        let height = r(0.05, 1.5);
        // A flame cools from its core to its tips (a hotter tip is refused).
        let core = r(500.0, 6000.0);
        let tip = r(500.0, core.min(3000.0));
        let toml = format!(
            r#"[model.flame]
radius = {radius}
flame_height = {height}
[emission]
center = [{cx}, 0.0, {cz}]
radius = {radius}
height = {height}
wander = {wander}
flicker = {flicker}
sharpness = {sharpness}
core_temperature = {core}
tip_temperature = {tip}
intensity = {intensity}
[object]
bounds_min = [-1.0, 0.0, -1.0]
bounds_max = [1.0, 2.0, 1.0]
noise_scale = [{ns}, {ns}, {ns}]
noise_seed = {case}
[grid]
resolution = 48
"#,
            cx = r(-0.5, 0.5),
            cz = r(-0.5, 0.5),
            wander = r(0.0, 0.5),
            flicker = r(0.0, 0.45),
            sharpness = r(0.1, 10.0),
            intensity = r(0.0, 100.0),
            ns = r(0.5, 30.0),
        );
        let dir = common::Scratch::new("glow", &format!("seeded-{case}"));
        let path = dir.join("p.toml");
        std::fs::write(&path, toml).unwrap();
        let loaded = preset::load_with(path.to_str().unwrap(), &[]).unwrap();
        for frame in [None, Some(5)] {
            let baked = pipeline::bake_preset(
                &loaded,
                &BakeOptions {
                    shadows: None,
                    frame,
                    ..BakeOptions::default()
                },
                &(),
            )
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
            let flame = &baked.glow[0];
            let temperature = &baked.glow[1];
            assert_eq!(
                (flame.name.as_str(), temperature.name.as_str()),
                ("flame", "temperature")
            );
            let (lo, hi) = (tip.min(core) / 1000.0, tip.max(core) / 1000.0);
            let mut at = Vec::new();
            flame.grid.tree.visit_leaves(&mut |l| {
                l.for_each_active(|p, v| {
                    assert!(v > 0.0 && v <= 1.0, "case {case}: flame {v} at {p}");
                    let w = flame.grid.transform.index_to_world(p.as_dvec3());
                    assert!(w.y >= -0.01 && w.y <= 2.01, "case {case}: {w}");
                    at.push(p);
                })
            });
            let mut t_at = Vec::new();
            temperature.grid.tree.visit_leaves(&mut |l| {
                l.for_each_active(|p, v| {
                    let v = v as f64;
                    assert!(
                        v >= lo - 1e-4 && v <= hi + 1e-4,
                        "case {case}: {v} outside {lo}..{hi}"
                    );
                    t_at.push(p);
                })
            });
            assert_eq!(at, t_at, "case {case}");
            glowing += usize::from(!at.is_empty());
        }
    }
    assert!(glowing > 30, "only {glowing} of 48 bakes hold flame");
}

/// A preset's `[emission]` and `[color]` keys are checked against their tables: a value
/// out of range names its key, an unknown key is refused.
#[test]
fn emission_and_color_keys_are_checked() {
    for (set, key) in [
        ("emission.flicker=0.9", "emission.flicker"),
        ("emission.core_temperature=-5", "emission.core_temperature"),
        ("emission.radius=0", "emission.radius"),
        ("emission.intensity=1e9", "emission.intensity"),
    ] {
        let (k, v) = set.split_once('=').unwrap();
        let e = preset::load_with("fire-column", &[Override::new(k, v, "test")]).unwrap_err();
        assert!(e.to_string().contains(key), "{set}: {e}");
    }
    for (set, key) in [
        ("color.low=[2.0, 0.0, 0.0]", "color.low"),
        ("color.to=0.7", "color.to"),
        ("color.index=\"age\"", "color.index"),
    ] {
        let (k, v) = set.split_once('=').unwrap();
        let e = preset::load_with("coloured-fog", &[Override::new(k, v, "test")]).unwrap_err();
        assert!(e.to_string().contains(key), "{set}: {e}");
    }
}

/// The preset text of a gas with a flame (the `flame` model's soot, or `basic_gas` under an
/// `[emission]` alone) whose source is `source`: either a `[vessel]` or the centre and
/// radius written out (`center`, `radius` in both the model and the emission).
fn flame_preset(soot: bool, source: &str, center_radius: Option<(Vec3, f32)>) -> String {
    let placed = |section: &str| match center_radius {
        Some((c, r)) => format!(
            "[{section}]\ncenter = [{:?}, {:?}, {:?}]\nradius = {r:?}\n",
            c.x, c.y, c.z
        ),
        None => format!("[{section}]\n"),
    };
    let model = if soot {
        format!(
            "{}flame_height = 0.5\nsoot_height = 0.6\n",
            placed("model.flame")
        )
    } else {
        "[model.basic_gas]\nmax_density = 0.2\n".to_string()
    };
    format!(
        "{model}{}height = 0.5\nflicker = 0.3\ncore_temperature = 2400.0\n{source}\n\
         [object]\nbounds_min = [-0.8, 0.0, -0.8]\nbounds_max = [0.8, 2.0, 0.8]\nnoise_scale = [6.0, 6.0, 6.0]\n\
         [grid]\nresolution = 48\n",
        placed("emission")
    )
}

/// A flame burns over a vessel's opening as it does over that opening's disk written out:
/// seeded mug placements (moved, turned, scaled, any `spread`), with the flame model's soot
/// or under another model's gas, bake the same `density`, `flame` and `temperature` values
/// as the explicit centre and radius of the opening ([`gasvdb::geometry::opening`], times
/// `spread`); and the flame stands on the opening: its lowest voxels are at the cut, about
/// its centre.
#[test]
fn a_flame_burns_over_a_vessels_opening() {
    use gasvdb::geometry::{Placement, opening, parse_obj};
    let dir = common::Scratch::new("glow", "vessel");
    let mug =
        parse_obj(&std::fs::read(common::root().join("presets/meshes/mug.obj")).unwrap()).unwrap();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::copy(
        common::root().join("presets/meshes/mug.obj"),
        dir.join("meshes/mug.obj"),
    )
    .unwrap();
    let mut rng = Drand48::seeded(37);
    for case in 0..4 {
        let mut r = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f64() as f32;
        let position = Vec3::new(r(-0.2, 0.2), r(0.0, 0.3), r(-0.2, 0.2));
        let (turn, scale, spread) = (r(-90.0, 90.0), r(0.3, 0.6), r(0.6, 1.2));
        let vessel = format!(
            "[vessel]\nkind = \"mesh\"\nmesh = \"meshes/mug.obj\"\nposition = [{:?}, {:?}, {:?}]\nrotation_deg = [0.0, {turn:?}, 0.0]\nscale = {scale:?}\nspread = {spread:?}\n",
            position.x, position.y, position.z
        );
        let o = opening(
            &mug,
            &Placement::new(position, Vec3::new(0.0, turn, 0.0), scale),
        )
        .unwrap();
        let source = (o.center, o.radius * spread);
        let soot = case % 2 == 0;
        let files = [
            ("vessel", flame_preset(soot, &vessel, None)),
            ("disk", flame_preset(soot, "", Some(source))),
        ];
        for (name, text) in &files {
            std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
            ok(&gasvdb(
                &dir,
                &[
                    "bake",
                    &format!("{name}.toml"),
                    "--frames",
                    "5",
                    "--no-shadows",
                    "-q",
                    "-o",
                    &format!("{name}.vdb"),
                ],
            ));
        }
        let loaded = preset::load(dir.join("vessel.toml").to_str().unwrap()).unwrap();
        let e = gasvdb::scene::emission(&loaded.preset).unwrap();
        assert_eq!(e.source(), source, "case {case}");
        for g in ["density", "flame", "temperature"] {
            let (a, b) = (
                common::records(&grid(&dir.join("vessel.vdb"), g)),
                common::records(&grid(&dir.join("disk.vdb"), g)),
            );
            assert!(!a.is_empty(), "case {case}: no {g}");
            assert!(a == b, "case {case}: the vessel's {g} is not the disk's");
        }
        // The flame's lowest layer: at the opening's height, centred on it.
        let flame = grid(&dir.join("vessel.vdb"), "flame");
        let voxels: Vec<(Vec3, f32)> = common::records(&flame)
            .into_iter()
            .map(|(p, _, v)| (flame.transform.index_to_world(p.as_dvec3()).as_vec3(), v))
            .collect();
        let bottom = voxels
            .iter()
            .map(|(w, _)| w.y)
            .fold(f32::INFINITY, f32::min);
        let vs = flame.transform.voxel_size().y as f32;
        let (mut sum, mut weight) = (Vec3::ZERO, 0.0);
        for (w, v) in voxels.iter().filter(|(w, _)| w.y < bottom + 2.5 * vs) {
            sum += *w * *v;
            weight += *v;
        }
        let base = sum / weight;
        eprintln!(
            "case {case}: opening {} r {:.3}, flame base {base} from y {bottom:.3}",
            o.center, source.1
        );
        assert!(
            (bottom - o.center.y).abs() <= 1.5 * vs,
            "case {case}: the flame starts at {bottom}, the opening is at {}",
            o.center.y
        );
        let off = Vec3::new(base.x - o.center.x, 0.0, base.z - o.center.z).length();
        assert!(
            off <= 0.5 * source.1 + vs,
            "case {case}: the flame's base is {off} from the opening's centre"
        );
    }
}

/// A fire has one source: under the flame model, an `[emission]` that leaves its `center`,
/// `radius` or `height` out burns over the soot's disk to its `flame_height`. Seeded disks:
/// the flame, temperature and density baked with the emission's centre, radius and height
/// left out are the ones baked with them written out as the soot's; a radius given alone
/// keeps the soot's centre.
#[test]
fn a_flame_without_its_own_disk_burns_over_the_soots() {
    let mut rng = Drand48::seeded(53);
    let dir = common::Scratch::new("glow", "one-source");
    for case in 0..4 {
        let c = Vec3::new(
            (rng.next_f64() as f32) * 0.4 - 0.2,
            (rng.next_f64() as f32) * 0.3,
            (rng.next_f64() as f32) * 0.4 - 0.2,
        );
        let r = 0.05 + (rng.next_f64() as f32) * 0.15;
        let full = flame_preset(true, "", Some((c, r)));
        let (model, emission) = full.split_once("[emission]").unwrap();
        let placed = format!(
            "center = [{:?}, {:?}, {:?}]\nradius = {r:?}\n",
            c.x, c.y, c.z
        );
        assert!(emission.contains(&placed), "{emission}");
        let wider = r * 1.3;
        let own_radius = format!("radius = {wider:?}\n");
        let files = [
            ("full", full.clone()),
            (
                "left-out",
                format!(
                    "{model}[emission]{}",
                    emission.replace(&placed, "").replace("height = 0.5\n", "")
                ),
            ),
            (
                "radius-only",
                format!(
                    "{model}[emission]{}",
                    emission.replace(&placed, &own_radius)
                ),
            ),
            (
                "radius-written",
                format!(
                    "{model}[emission]{}",
                    emission.replace(
                        &placed,
                        &format!("center = [{:?}, {:?}, {:?}]\n{own_radius}", c.x, c.y, c.z)
                    )
                ),
            ),
        ];
        for (name, text) in &files {
            std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
            ok(&gasvdb(
                &dir,
                &[
                    "bake",
                    &format!("{name}.toml"),
                    "--no-shadows",
                    "-q",
                    "-o",
                    &format!("{name}.vdb"),
                ],
            ));
        }
        for (a, b) in [("full", "left-out"), ("radius-only", "radius-written")] {
            for g in ["density", "flame", "temperature"] {
                let (x, y) = (
                    common::records(&grid(&dir.join(format!("{a}.vdb")), g)),
                    common::records(&grid(&dir.join(format!("{b}.vdb")), g)),
                );
                assert!(!x.is_empty(), "case {case}: no {g} in {a}");
                assert!(x == y, "case {case}: {a}'s {g} is not {b}'s");
            }
        }
        // A wider disk is a different flame.
        let (x, y) = (
            common::records(&grid(&dir.join("full.vdb"), "flame")),
            common::records(&grid(&dir.join("radius-only.vdb"), "flame")),
        );
        assert!(
            x != y,
            "case {case}: the radius given alone changed nothing"
        );
    }
}

/// A `[vessel]` places what rises from it, so the preset may not place it too, and only a
/// gas that rises from a source takes one (exit 2, the key named).
#[test]
fn a_vessel_refuses_what_it_would_place() {
    let dir = common::Scratch::new("glow", "vessel-refused");
    let disk = "[vessel]\nkind = \"disk\"\nposition = [0.0, 0.2, 0.0]\nradius = 0.1\n";
    let cases = [
        (
            flame_preset(true, disk, Some((Vec3::new(0.0, 0.2, 0.0), 0.1))),
            "model.flame.center",
        ),
        (
            flame_preset(false, disk, Some((Vec3::ZERO, 0.3))),
            "emission.center",
        ),
        (
            flame_preset(false, disk, Some((Vec3::ZERO, 0.3)))
                .replace("center = [0.0, 0.0, 0.0]\n", ""),
            "emission.radius",
        ),
        (
            format!(
                "[model.patchy_fog]\n{disk}[object]\nbounds_min = [-1.0, 0.0, -1.0]\nbounds_max = [1.0, 1.0, 1.0]\n"
            ),
            "vessel",
        ),
    ];
    for (k, (text, key)) in cases.iter().enumerate() {
        std::fs::write(dir.join("p.toml"), text).unwrap();
        let o = gasvdb(&dir, &["bake", "p.toml", "-q", "-o", "p.vdb"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(key), "case {k}: names no {key}: {err}");
        assert!(!dir.join("p.vdb").exists(), "case {k} wrote a file");
    }
}

/// docs/emission.md's fire in a mug runs as typed: its preset saved as the page says, its
/// two commands run, and the flame stands on the mug's opening (the rim at y ≈ 0.93).
#[test]
fn the_docs_fire_in_a_mug_runs_as_typed() {
    let dir = common::Scratch::new("glow", "fire-in-a-mug");
    let preset = common::readme_block("description = \"A fire burning in a mug");
    std::fs::write(dir.join("fire-in-a-mug.toml"), preset).unwrap();
    let commands = common::readme_block("gasvdb bake fire-in-a-mug.toml");
    for line in commands.lines().filter(|l| !l.trim().is_empty()) {
        let args: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(args[0], "gasvdb", "{line}");
        ok(&gasvdb(&dir, &args[1..]));
    }
    assert!(dir.join("fire-in-a-mug.png").exists());
    let flame = grid(&dir.join("fire-in-a-mug.vdb"), "flame");
    let bottom = common::records(&flame)
        .iter()
        .map(|(p, _, _)| flame.transform.index_to_world(p.as_dvec3()).y)
        .fold(f64::INFINITY, f64::min);
    let vs = flame.transform.voxel_size().y;
    assert!(
        (bottom - 0.931).abs() <= 1.5 * vs,
        "the flame starts at {bottom}, not on the mug's rim"
    );
}
