//! Gas in motion: frames of a preset's `[animation]` as the library and the command line
//! make them — frame 1 is the still, frames differ and move continuously, the features
//! move with the solid space's velocity, and a frame made alone is the sequence's frame.

mod common;

use gasvdb::Drand48;
use gasvdb::grid::Grid;
use gasvdb::pipeline::{self, BakeOptions};
use gasvdb::preset::{self, Override};
use glam::Vec3;

fn scratch(name: &str) -> common::Scratch {
    common::Scratch::new("anim", name)
}

use common::{gasvdb_in as gasvdb, ok};

/// Every active voxel of a grid with its value's bits, in order.
fn voxels(g: &Grid) -> Vec<(glam::IVec3, u32)> {
    let mut out = Vec::new();
    g.tree
        .visit_leaves(&mut |l| l.for_each_active(|ijk, v| out.push((ijk, v.to_bits()))));
    out
}

fn bake(name: &str, resolution: u32, frame: Option<u32>) -> Grid {
    let loaded = preset::load_with(
        name,
        &[Override::new(
            "grid.resolution",
            resolution.to_string(),
            "test",
        )],
    )
    .unwrap();
    let options = BakeOptions {
        shadows: None,
        frame,
        ..BakeOptions::default()
    };
    pipeline::bake_preset(&loaded, &options, &())
        .unwrap()
        .density
        .grid
}

#[test]
fn frame_one_is_the_still_and_later_frames_differ() {
    for name in [
        "smoke-column",
        "steam-teacup",
        "patchy-fog",
        "basic-gas-pow2",
    ] {
        let still = voxels(&bake(name, 48, None));
        let first = voxels(&bake(name, 48, Some(1)));
        assert_eq!(still, first, "{name}: frame 1 is not the still");
        let later = voxels(&bake(name, 48, Some(6)));
        assert_ne!(still, later, "{name}: frame 6 equals frame 1");
    }
}

/// The preset's gas `t` seconds after frame 1.
fn gas_at(p: &gasvdb::preset::Preset, t: f32) -> gasvdb::GasObject {
    gasvdb::scene::gas_object(p, &p.sampling_at(t).unwrap()).expect("the gas")
}

/// Mean |ρ(x, t + dt) − ρ(x, t)| over `points`.
fn mean_change(name: &str, points: &[Vec3], t: f32, dt: f32) -> f64 {
    let p = preset::load(name).unwrap().preset;
    let (a, b) = (gas_at(&p, t), gas_at(&p, t + dt));
    points
        .iter()
        .map(|&x| (b.density(x) - a.density(x)).abs() as f64)
        .sum::<f64>()
        / points.len() as f64
}

fn points_in(name: &str, n: usize, seed: i64) -> Vec<Vec3> {
    let p = preset::load(name).unwrap().preset;
    let b = p.bounds();
    let mut rng = Drand48::seeded(seed);
    (0..n)
        .map(|_| {
            b.min
                + b.size()
                    * Vec3::new(
                        rng.next_f64() as f32,
                        rng.next_f64() as f32,
                        rng.next_f64() as f32,
                    )
        })
        .collect()
}

#[test]
fn motion_is_continuous_in_the_frame_step() {
    for name in ["basic-gas-pow1", "steam-teacup"] {
        let pts = points_in(name, 20_000, 3);
        let changes: Vec<f64> = [0.04, 0.02, 0.01]
            .iter()
            .map(|&dt| mean_change(name, &pts, 0.3, dt))
            .collect();
        eprintln!("{name}: mean |Δρ| for dt = 0.04, 0.02, 0.01 s: {changes:?}");
        for w in changes.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (1.6..2.5).contains(&ratio),
                "{name}: halving the step changed the difference by {ratio} ({changes:?})"
            );
        }
    }
}

#[test]
fn features_move_with_the_solid_space() {
    // ρ(x, t + dt) ≈ ρ(x − v·dt, t), far better than ρ(x, t): v the world velocity.
    for (name, need) in [("basic-gas-pow1", 0.2), ("smoke-column", 0.7)] {
        let p = preset::load(name).unwrap().preset;
        let v = p.world_velocity();
        assert!(v.y > 0.0, "{name} rises: {v}");
        let (t, dt) = (0.5, 1.0 / 24.0);
        let (a, b) = (gas_at(&p, t), gas_at(&p, t + dt));
        let (mut moved, mut still, mut n) = (0.0f64, 0.0f64, 0);
        for x in points_in(name, 200_000, 5) {
            // Inside the gas now and where it came from (the box and the envelope do not move).
            let (now, before) = (b.density(x), a.density(x - v * dt));
            if now <= 0.0 || before <= 0.0 {
                continue;
            }
            moved += (now - before).abs() as f64;
            still += (now - a.density(x)).abs() as f64;
            n += 1;
        }
        assert!(n > 100, "{name}: {n} points in the gas");
        eprintln!(
            "{name}: advected / unmoved error = {:.3} over {n} points",
            moved / still
        );
        assert!(
            moved < need * still,
            "{name}: advected error {moved} is not below {need} × the unmoved {still}"
        );
    }
    // The smoke rises at Table 7.2's parms[7], 2 noise units a second, through its noise
    // scale: 2 / scale world units a second.
    let smoke = preset::load("smoke-column").unwrap().preset;
    let up = 2.0 / smoke.object.noise_scale[1];
    assert!((smoke.world_velocity() - Vec3::new(0.0, up, 0.0)).length() < 1e-6);
}

#[test]
fn sequences_are_frame_by_frame_the_frames_alone() {
    let d = scratch("seq");
    ok(&gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "64",
            "--frames",
            "1-3",
            "-o",
            "a.####.vdb",
            "-q",
            "--threads",
            "1",
        ],
    ));
    ok(&gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "64",
            "--frames",
            "1-3",
            "-o",
            "b.####.vdb",
            "-q",
            "--threads",
            "2",
        ],
    ));
    ok(&gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "64",
            "--frames",
            "2-2",
            "-o",
            "c.####.vdb",
            "-q",
        ],
    ));
    for f in 1..=3 {
        let a = std::fs::read(d.join(format!("a.{f:04}.vdb"))).unwrap();
        assert_eq!(
            a,
            std::fs::read(d.join(format!("b.{f:04}.vdb"))).unwrap(),
            "frame {f}: threads"
        );
    }
    assert_eq!(
        std::fs::read(d.join("a.0002.vdb")).unwrap(),
        std::fs::read(d.join("c.0002.vdb")).unwrap(),
        "frame 2 alone"
    );
    assert_ne!(
        std::fs::read(d.join("a.0001.vdb")).unwrap(),
        std::fs::read(d.join("a.0002.vdb")).unwrap()
    );
    // Resuming skips what exists.
    let out = ok(&gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "64",
            "--frames",
            "1-4",
            "-o",
            "a.####.vdb",
            "--skip-existing",
            "--json",
        ],
    ));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["skipped"], 3);
    assert_eq!(v["frames"].as_array().unwrap().len(), 1);
    assert!(d.join("a.0004.vdb").exists());
    // Several frames need a # in the name.
    let o = gasvdb(
        &d,
        &["bake", "smoke-column", "--frames", "1-3", "-o", "plain.vdb"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("plain.####.vdb"));
    // A frame of a sequence renders as its file alone; from the preset as its frame.
    ok(&gasvdb(
        &d,
        &[
            "render",
            "a.####.vdb",
            "--frames",
            "1-3",
            "-o",
            "r.##.png",
            "--width",
            "40",
            "--height",
            "30",
            "-q",
        ],
    ));
    ok(&gasvdb(
        &d,
        &[
            "render",
            "a.0002.vdb",
            "-o",
            "alone.png",
            "--width",
            "40",
            "--height",
            "30",
            "-q",
        ],
    ));
    assert_eq!(
        std::fs::read(d.join("r.02.png")).unwrap(),
        std::fs::read(d.join("alone.png")).unwrap()
    );
    ok(&gasvdb(
        &d,
        &[
            "render",
            "smoke-column",
            "--resolution",
            "64",
            "--frames",
            "2",
            "-o",
            "p.#.png",
            "--width",
            "40",
            "--height",
            "30",
            "-q",
        ],
    ));
    assert_eq!(
        std::fs::read(d.join("p.2.png")).unwrap(),
        std::fs::read(d.join("alone.png")).unwrap()
    );
    // Mitsuba export of a frame: its density, not the still's.
    ok(&gasvdb(
        &d,
        &[
            "export",
            "mitsuba",
            "smoke-column",
            "--resolution",
            "48",
            "--frame",
            "1",
            "-o",
            "m1",
        ],
    ));
    ok(&gasvdb(
        &d,
        &[
            "export",
            "mitsuba",
            "smoke-column",
            "--resolution",
            "48",
            "--frame",
            "9",
            "-o",
            "m9",
        ],
    ));
    ok(&gasvdb(
        &d,
        &[
            "export",
            "mitsuba",
            "smoke-column",
            "--resolution",
            "48",
            "-o",
            "m0",
        ],
    ));
    let vol = |dir: &str| std::fs::read(d.join(dir).join("density.vol")).unwrap();
    assert_eq!(vol("m1"), vol("m0"), "frame 1 exports the still");
    assert_ne!(vol("m9"), vol("m0"), "frame 9 exports its own density");
    // Frame metadata.
    let info = ok(&gasvdb(&d, &["info", "a.0003.vdb", "--json"]));
    let v: serde_json::Value = serde_json::from_str(&info).unwrap();
    let m = &v["grids"][0]["metadata"];
    assert_eq!(m["gasvdb:frame"], "3");
    assert_eq!(
        m["gasvdb:time"]
            .as_str()
            .and_then(|t| t.parse::<f32>().ok()),
        Some(2.0 / 24.0)
    );
}

#[test]
fn animation_keys_are_preset_keys() {
    let d = scratch("keys");
    ok(&gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "48",
            "--frames",
            "3",
            "-o",
            "d.#.vdb",
            "-q",
            "--no-shadows",
        ],
    ));
    ok(&gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "48",
            "--frames",
            "3",
            "-o",
            "e.#.vdb",
            "-q",
            "--no-shadows",
            "--set",
            "animation.fps=12",
        ],
    ));
    assert_ne!(
        std::fs::read(d.join("d.3.vdb")).unwrap(),
        std::fs::read(d.join("e.3.vdb")).unwrap()
    );
    let o = gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--frames",
            "3",
            "-o",
            "f.#.vdb",
            "--set",
            "animation.fps=0",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("animation.fps"));
    let o = gasvdb(
        &d,
        &[
            "bake",
            "smoke-column",
            "--frames",
            "99999",
            "-o",
            "g.#.vdb",
            "--set",
            "animation.velocity=[0, 100, 0]",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("animation.velocity"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every frame of an animated preset gets one table size (chosen over the animation's
/// first, middle and last frames, so a frame alone gets it too), and each frame's render
/// with its tables lands within 0.5 % of traced shadows in the mean (the sizing rule's
/// aim; at 128 the table is capped at a point a voxel: 0.08–0.37 % on these frames).
#[test]
fn every_frame_has_the_same_table_size_and_its_light() {
    let d = scratch("table-size");
    // Each frame's table size, for a bake of `frames` into `pattern`.
    let sizes_of = |frames: &str, pattern: &str| -> Vec<f64> {
        let json = ok(&gasvdb(
            &d,
            &[
                "bake",
                "smoke-column",
                "--resolution",
                "128",
                "--frames",
                frames,
                "-o",
                pattern,
                "-q",
                "--json",
            ],
        ));
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["frames"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["shadow_cell_voxels"].as_f64().unwrap())
            .collect()
    };
    let sizes = sizes_of("9-11", "s.####.vdb");
    assert_eq!(sizes.len(), 3);
    assert!(sizes.iter().all(|&n| n == sizes[0]), "{sizes:?}");
    assert_eq!(sizes_of("30-30", "t.####.vdb"), vec![sizes[0]]);
    for frame in ["0009", "0010", "0011"] {
        let file = format!("s.{frame}.vdb");
        let size = ["--width", "96", "--height", "72", "-q", "--force"];
        let table = format!("table-{frame}.exr");
        let traced = format!("traced-{frame}.exr");
        let mut a = vec![
            "render",
            file.as_str(),
            "--shadows",
            "table",
            "-o",
            table.as_str(),
        ];
        a.extend(size);
        let mut b = vec![
            "render",
            file.as_str(),
            "--shadows",
            "traced",
            "-o",
            traced.as_str(),
        ];
        b.extend(size);
        ok(&gasvdb(&d, &a));
        ok(&gasvdb(&d, &b));
        let c = ok(&gasvdb(&d, &["compare", &table, &traced, "--json"]));
        let c: serde_json::Value = serde_json::from_str(&c).unwrap();
        let ratio = c["pixels"]["mean_ratio"].as_f64().unwrap();
        assert!(
            (ratio - 1.0).abs() <= 0.005,
            "frame {frame}: tables / traced {ratio}"
        );
    }
    std::fs::remove_dir_all(&d).ok();
}
