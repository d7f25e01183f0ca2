//! Shadow tables against closed forms and against brute-force marches.

mod common;

use common::UnitBox;

use gasvdb::Aabb;
use gasvdb::Drand48;
use gasvdb::shadow::{ShadowSource, ShadowTable, TableBuild, march_optical_path};
use gasvdb::vdb::{self, Metadata, Storage};
use gasvdb::vdf::Vdf;
use gasvdb::{DensityField, GridField, ModelField};
use gasvdb::{GasObject, NoiseSpace};
use gasvdb::{Light, LightShape};
use glam::{UVec3, Vec3};

const RHO: f32 = 0.8;

/// Density 1 inside the sphere of radius 0.5 about the origin.
struct Ball;
impl Vdf for Ball {
    fn density(&self, _pnt: Vec3, w: Vec3) -> f32 {
        if w.length() <= 0.5 { 1.0 } else { 0.0 }
    }
    fn support(&self) -> Aabb {
        Aabb::centered(Vec3::ZERO, Vec3::splat(0.5))
    }
}

fn sun(direction: Vec3) -> Light {
    Light {
        name: "sun".into(),
        shape: LightShape::Sun {
            direction: direction.normalize(),
        },
        intensity: Vec3::ONE,
    }
}

fn point(position: Vec3) -> Light {
    Light {
        name: "bulb".into(),
        shape: LightShape::Point { position },
        intensity: Vec3::ONE,
    }
}

/// The table's path at `p`, which must be one it holds.
fn path(t: &ShadowTable, p: Vec3) -> f32 {
    t.optical_path(p)
        .unwrap_or_else(|| panic!("the table of {} holds no value at {p}", t.light().name))
}

fn random_points(seed: i64, n: usize, b: Aabb) -> Vec<Vec3> {
    let mut r = Drand48::seeded(seed);
    (0..n)
        .map(|_| {
            b.min
                + b.size()
                    * Vec3::new(
                        r.next_f64() as f32,
                        r.next_f64() as f32,
                        r.next_f64() as f32,
                    )
        })
        .collect()
}

#[test]
fn uniform_box_lit_along_an_axis_and_a_diagonal() {
    let gas = GasObject::new(
        Box::new(UnitBox(RHO)),
        NoiseSpace::default(),
        Aabb::EVERYWHERE,
    );
    let field = ModelField::new(&gas, 0.005);
    let inner = Aabb::new(Vec3::splat(0.05), Vec3::splat(0.95));
    // Light from above: the path runs up to the face y = 1.
    let t = ShadowTable::build(
        &field,
        &sun(Vec3::NEG_Y),
        &TableBuild::fixed(64, ShadowSource::Model),
    );
    for p in random_points(1, 500, inner) {
        let want = RHO * (1.0 - p.y);
        assert!(
            (path(&t, p) - want).abs() < 0.01,
            "{p}: {} vs {want}",
            path(&t, p)
        );
    }
    // Light from the (+x, +y, +z) diagonal: the path runs to the nearest of three faces.
    let t = ShadowTable::build(
        &field,
        &sun(-Vec3::ONE),
        &TableBuild::fixed(64, ShadowSource::Model),
    );
    let mut worst = 0.0f32;
    for p in random_points(2, 500, inner) {
        let want = RHO * (Vec3::ONE - p).min_element() * 3f32.sqrt();
        worst = worst.max((path(&t, p) - want).abs());
    }
    assert!(worst < 0.03, "diagonal: worst error {worst}");
    // Outside the table.
    let t = ShadowTable::build(
        &field,
        &sun(Vec3::NEG_Y),
        &TableBuild::fixed(32, ShadowSource::Model),
    );
    // Below the box the table holds no value (the renderer traces that ray); beside it
    // and above it, no density lies toward the light.
    assert_eq!(t.optical_path(Vec3::new(0.5, -3.0, 0.5)), None);
    assert_eq!(t.optical_path(Vec3::new(5.0, -3.0, 0.5)), Some(0.0));
    assert_eq!(t.optical_path(Vec3::new(0.5, 5.0, 0.5)), Some(0.0));
}

/// Length of the part of the segment p → l inside the ball of radius 0.5 about the origin.
fn chord(p: Vec3, l: Vec3) -> f32 {
    let d = l - p;
    let len = d.length();
    let u = d / len;
    let b = p.dot(u);
    let c = p.length_squared() - 0.25;
    let disc = b * b - c;
    if disc <= 0.0 {
        return 0.0;
    }
    let (t0, t1) = (-b - disc.sqrt(), -b + disc.sqrt());
    (t1.min(len) - t0.max(0.0)).max(0.0)
}

#[test]
fn uniform_sphere_with_a_point_light_inside_and_outside() {
    let gas = GasObject::new(Box::new(Ball), NoiseSpace::default(), Aabb::EVERYWHERE);
    let field = ModelField::new(&gas, 0.005);
    let around = Aabb::centered(Vec3::ZERO, Vec3::splat(0.5));
    // At the centre: the path is the distance to the centre, and 0 at the light.
    let t = ShadowTable::build(
        &field,
        &point(Vec3::ZERO),
        &TableBuild::fixed(64, ShadowSource::Model),
    );
    assert!(path(&t, Vec3::ZERO).abs() < 1e-6);
    let mut worst = 0.0f32;
    for p in random_points(3, 1000, around) {
        let want = p.length().min(0.5);
        worst = worst.max((path(&t, p) - want).abs());
    }
    assert!(worst < 0.03, "light at the centre: worst error {worst}");
    // Outside: the chord length inside the sphere.
    let l = Vec3::new(2.0, 0.3, 0.1);
    let t = ShadowTable::build(
        &field,
        &point(l),
        &TableBuild::fixed(64, ShadowSource::Model),
    );
    let mut worst = 0.0f32;
    let mut sum = 0.0f32;
    let pts = random_points(4, 1000, around);
    for p in &pts {
        let e = (path(&t, *p) - chord(*p, l)).abs();
        worst = worst.max(e);
        sum += e;
    }
    assert!(
        sum / pts.len() as f32 <= 0.01,
        "light outside: mean error {}",
        sum / pts.len() as f32
    );
    // Near the silhouette the chord changes from 0 to ~0.26 within one table cell.
    assert!(worst < 0.15, "light outside: worst error {worst}");
}

#[test]
fn lights_inside_and_on_table_points_give_finite_values() {
    let gas = GasObject::new(Box::new(Ball), NoiseSpace::default(), Aabb::EVERYWHERE);
    let field = ModelField::new(&gas, 0.01);
    let first = ShadowTable::build(
        &field,
        &point(Vec3::new(0.1, 0.0, -0.05)),
        &TableBuild::fixed(16, ShadowSource::Model),
    );
    // A light on a table point of that layout, one at the ball's edge, one inside.
    for l in [
        first.lattices()[0].point(UVec3::new(5, 7, 9)),
        Vec3::new(0.0, 0.0, 0.5),
        Vec3::new(0.1, 0.0, -0.05),
    ] {
        let t = ShadowTable::build(
            &field,
            &point(l),
            &TableBuild::fixed(16, ShadowSource::Model),
        );
        for lattice in t.lattices() {
            let d = lattice.dims();
            for i in 0..d.x {
                for j in 0..d.y {
                    for k in 0..d.z {
                        if let Some(v) = lattice.value(UVec3::new(i, j, k)) {
                            assert!(v.is_finite() && v >= 0.0, "{v} at {i} {j} {k}");
                        }
                    }
                }
            }
        }
        // At the light the path is 0, and beside it about 0.
        for q in [l, l + Vec3::splat(1e-4), l - Vec3::new(1e-4, 0.0, 0.0)] {
            assert!(
                path(&t, q).abs() < 1e-3,
                "value at {q} beside {l}: {}",
                path(&t, q)
            );
        }
    }
}

/// Mean and worst absolute error of a table against fine marches from `n` random points.
fn error_against_march<F: DensityField>(
    field: &F,
    table: &ShadowTable,
    n: usize,
    seed: i64,
) -> (f32, f32, f32) {
    let b = field.bounds();
    let mut s = field.sampler();
    let (mut sum, mut worst, mut scale) = (0.0f32, 0.0f32, 0.0f32);
    for p in random_points(seed, n, b) {
        let want = march_optical_path(
            &mut s,
            field.occupancy(),
            &b,
            p,
            table.light(),
            field.step() / 8.0,
        );
        // Where the table holds no value the renderer traces the ray: exact.
        let e = (table.optical_path(p).unwrap_or(want) - want).abs();
        sum += e;
        worst = worst.max(e);
        scale = scale.max(want);
    }
    (sum / n as f32, worst, scale)
}

#[test]
fn tables_match_brute_force_on_real_presets() {
    for (preset, res) in [("steam-teacup", 96), ("smoke-column", 192)] {
        let density = common::baked(preset, res, Storage::default());
        let field = GridField::new(&density.grid);
        let b = field.bounds();
        let loaded = gasvdb::preset::load(preset).unwrap();
        let key = gasvdb::scene::light(&loaded.preset.lights[0]);
        let inside = point(b.center() + Vec3::new(0.0, b.size().y * 0.1, 0.0));
        // Bounds relative to the largest path: at 128 points along the longest side of the
        // table's box (its cells are cubes: the smoke column's 14:1 box gets about 10
        // across) the mean error within 1 %, the worst (grazing the thin, turbulent smoke
        // column's edges) within 50 %;
        // both fall as the resolution rises (which is why the smoke's default tables,
        // sized by accuracy, are 216³).
        for light in [key, inside] {
            let mut last_mean = f32::INFINITY;
            for res in [32, 64, 128] {
                let t =
                    ShadowTable::build(&field, &light, &TableBuild::fixed(res, ShadowSource::Grid));
                let (mean, worst, scale) = error_against_march(&field, &t, 2000, 7);
                eprintln!(
                    "{preset} {} {res}³: mean error {mean:.6}, max {worst:.6} (largest path {scale:.4})",
                    light.kind_name()
                );
                assert!(scale > 0.0);
                assert!(
                    mean < last_mean,
                    "{preset} {}: mean error did not fall at {res}³",
                    light.kind_name()
                );
                last_mean = mean;
                if res == 128 {
                    assert!(
                        mean <= 0.01 * scale && worst <= 0.5 * scale,
                        "{preset} {}: mean {mean}, max {worst}, scale {scale}",
                        light.kind_name()
                    );
                }
            }
        }
    }
}

#[test]
fn tables_round_trip_through_vdb_files() {
    let density = common::baked("steam-teacup", 48, Storage::default());
    let field = GridField::new(&density.grid);
    let sun_t = ShadowTable::build(
        &field,
        &sun(Vec3::new(0.3, -1.0, 0.2)),
        &TableBuild::fixed(24, ShadowSource::Grid),
    );
    let pt = ShadowTable::build(
        &field,
        &point(Vec3::new(0.0, 0.4, 0.0)),
        &TableBuild::fixed(20, ShadowSource::Grid),
    );
    let mut grids = vec![density.clone()];
    grids.extend(gasvdb::schema::shadow_grids(
        &sun_t,
        Storage::default(),
        None,
    ));
    grids.extend(gasvdb::schema::shadow_grids(&pt, Storage::default(), None));
    // The lamp inside the gas gets a cube of faces, one grid each.
    assert!(pt.lattices().len() > 1, "{} lattices", pt.lattices().len());
    let bytes = vdb::to_bytes(&grids, &Metadata::new()).unwrap();
    let file = vdb::from_bytes(&bytes).unwrap();
    let shadow: Vec<&gasvdb::vdb::VdbGrid> = file
        .grids
        .iter()
        .filter_map(|g| g.grid.as_ref())
        .filter(|g| g.name.starts_with("shadow."))
        .collect();
    let (read, errors) = gasvdb::schema::read_shadow_grids(&shadow, u64::MAX);
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(read.len(), 2);
    for (t, back) in [&sun_t, &pt].into_iter().zip(&read) {
        assert_eq!(back.light(), t.light());
        assert_eq!(back.lattices().len(), t.lattices().len());
        for (a, b) in t.lattices().iter().zip(back.lattices()) {
            assert_eq!(b.dims(), a.dims());
            assert_eq!(b.projection(), a.projection());
            assert_eq!(b.transform(), a.transform());
            let d = a.dims();
            for i in 0..d.x {
                for j in 0..d.y {
                    for k in 0..d.z {
                        let ijk = UVec3::new(i, j, k);
                        assert_eq!(b.value(ijk), a.value(ijk));
                    }
                }
            }
        }
        for p in random_points(9, 200, field.bounds()) {
            assert_eq!(back.optical_path(p), t.optical_path(p));
        }
    }
    // A cube face missing from the file is traced, not lit.
    let face = shadow
        .iter()
        .position(|g| g.name.starts_with("shadow.bulb."))
        .unwrap();
    let fewer: Vec<&gasvdb::vdb::VdbGrid> = (0..shadow.len())
        .filter(|&i| i != face)
        .map(|i| shadow[i])
        .collect();
    let (partial, _) = gasvdb::schema::read_shadow_grids(&fewer, u64::MAX);
    let dropped = gasvdb::schema::read_shadow_grid(shadow[face], u64::MAX).unwrap();
    let inside: Vec<Vec3> = random_points(11, 4000, field.bounds())
        .into_iter()
        .filter(|&p| dropped.optical_path(p).is_some_and(|v| v > 0.0))
        .collect();
    assert!(!inside.is_empty());
    let table = partial
        .iter()
        .find(|t| t.light() == pt.light())
        .expect("the other faces read");
    for p in inside {
        assert_eq!(table.optical_path(p), None, "{p}: a missing face lit");
    }
    assert!(gasvdb::schema::read_shadow_grid(&density, u64::MAX).is_err());
}

#[test]
fn the_largest_and_smallest_resolutions_work() {
    let gas = GasObject::new(
        Box::new(UnitBox(RHO)),
        NoiseSpace::default(),
        Aabb::EVERYWHERE,
    );
    let field = ModelField::new(&gas, 0.02);
    for res in [8, 512] {
        let t = ShadowTable::build(
            &field,
            &sun(Vec3::NEG_Y),
            &TableBuild::fixed(res, ShadowSource::Model),
        );
        // Points along the longest side of the light-space box (the unit cube's), the
        // other two sides as long.
        assert_eq!(t.resolution(), res + 2, "{res}: {}", t.lattices()[0].dims());
        let p = Vec3::new(0.5, 0.25, 0.5);
        assert!(
            (path(&t, p) - RHO * 0.75).abs() < 0.03,
            "{res}³: {}",
            path(&t, p)
        );
    }
}

/// Records what a bake reports: each phase's label and total, and the units done in it.
#[derive(Default)]
struct Recorder(std::sync::Mutex<Vec<(String, u64, u64)>>);

impl gasvdb::Progress for Recorder {
    fn begin(&self, total: u64) {
        let mut v = self.0.lock().unwrap();
        match v.last_mut() {
            Some(last) => last.1 = total,
            None => v.push(("bake".into(), total, 0)),
        }
    }
    fn advance(&self, n: u64) {
        if let Some(last) = self.0.lock().unwrap().last_mut() {
            last.2 += n;
        }
    }
    fn phase(&self, label: &str, total: u64) {
        self.0.lock().unwrap().push((label.into(), total, 0));
    }
}

#[test]
fn tables_and_writing_report_their_progress() {
    let loaded = gasvdb::preset::load_with(
        "steam-teacup",
        &[gasvdb::Override::new("grid.resolution", "32", "test")],
    )
    .unwrap();
    let rec = Recorder::default();
    let options = gasvdb::BakeOptions {
        shadows: Some(ShadowSource::Grid),
        ..Default::default()
    };
    let baked = gasvdb::bake_preset(&loaded, &options, &rec).unwrap();
    let dir = std::env::temp_dir().join(format!("gasvdb-progress-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("p.vdb");
    baked.write(&path, &Default::default(), &rec).unwrap();
    let phases = rec.0.into_inner().unwrap();
    let labels: Vec<&str> = phases.iter().map(|p| p.0.as_str()).collect();
    eprintln!("{phases:?}");
    for want in [
        "shadow table key (",
        "shadow table fill (",
        "writing p.shadows.vdb",
        "writing p.vdb",
    ] {
        assert!(
            labels.iter().any(|l| l.starts_with(want)),
            "no phase `{want}…` in {labels:?}"
        );
    }
    // Every phase after the voxels ends complete: tables at N³ points, files at their leaves.
    for (label, total, done) in &phases[1..] {
        assert!(*total > 0 && done == total, "{label}: {done} of {total}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A table baked for a sun whose normalised direction is not a fixed point of normalising
/// (normalize([0.45, −0.75, −0.45]) normalised again moves its last bits) is read back as
/// it was written: a render of the bake uses it, with no warning that it was rebuilt.
#[test]
fn a_sidecar_table_is_read_back_for_any_sun_direction() {
    let dir = std::env::temp_dir().join(format!("gasvdb-sun-direction-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let d = Vec3::new(0.45, -0.75, -0.45).normalize();
    assert_ne!(
        d.normalize(),
        d,
        "the direction must exercise the bug it guards against"
    );
    let gasvdb = env!("CARGO_BIN_EXE_gasvdb");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(gasvdb)
            .current_dir(&dir)
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    run(&[
        "bake",
        "steam-teacup",
        "--resolution",
        "24",
        "--shadow-resolution",
        "16",
        "--set",
        "light[0].direction=[0.45, -0.75, -0.45]",
        "-q",
        "-o",
        "s.vdb",
    ]);
    let warnings = run(&[
        "render", "s.vdb", "--width", "16", "--height", "12", "-q", "-o", "s.png",
    ]);
    assert!(warnings.trim().is_empty(), "{warnings}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A table for a light with cells of a given world size, and its gas's bounds.
type MakeTable<'a> = dyn Fn(&Light, f32) -> (ShadowTable, Aabb) + 'a;

/// The sizing judges a lookup's trust on the spot (`judged_transmittance`), a render from
/// the marks `trust_for` sets: the same answer at every point, for suns and lamps inside,
/// beside and far from the gas, at several extinctions, on presets and the dense ball.
#[test]
fn a_lookup_judged_on_the_spot_is_the_marked_one() {
    let teacup = common::baked("steam-teacup", 64, Storage::default());
    let ball_gas = GasObject::new(Box::new(Ball), NoiseSpace::default(), Aabb::EVERYWHERE);
    let ball = ModelField::new(&ball_gas, 0.02);
    let fields: [(&str, &MakeTable); 2] = [
        ("steam-teacup", &|l: &Light, cell: f32| {
            let f = GridField::new(&teacup.grid);
            let how = TableBuild {
                size: gasvdb::shadow::TableSize::Cell(cell),
                ..TableBuild::fixed(2, ShadowSource::Grid)
            };
            (ShadowTable::build(&f, l, &how), f.bounds())
        }),
        ("ball", &|l: &Light, cell: f32| {
            let how = TableBuild {
                size: gasvdb::shadow::TableSize::Cell(cell),
                ..TableBuild::fixed(2, ShadowSource::Model)
            };
            (ShadowTable::build(&ball, l, &how), ball.bounds())
        }),
    ];
    let mut seed = 11;
    let (mut marked, mut all) = (0usize, 0usize);
    for (name, make) in fields {
        for light in [
            sun(Vec3::new(0.3, -1.0, 0.2)),
            sun(Vec3::new(-1.0, -0.05, 0.4)),
            point(Vec3::ZERO),
            point(Vec3::new(0.45, 0.1, -0.2)),
            point(Vec3::new(3.0, 1.0, 2.0)),
        ] {
            for cell in [0.7, 2.0, 4.0] {
                let (mut table, b) = make(&light, cell);
                let grown = Aabb::centered(b.center(), b.size() * 0.6);
                for tau in [0.5f32, 8.0, 60.0] {
                    table.trust_for(tau);
                    seed += 1;
                    for p in random_points(seed, 3000, grown) {
                        let want = table.transmittance(p, tau);
                        let got = table.judged_transmittance(p, tau);
                        assert_eq!(
                            got.map(f32::to_bits),
                            want.map(f32::to_bits),
                            "{name} {} cell {cell} τ {tau} at {p}",
                            light.kind_name()
                        );
                        all += 1;
                        marked += usize::from(want.is_none());
                    }
                }
            }
        }
    }
    // Both answers occur: a test of the marks, not of a table that trusts everything.
    assert!(
        marked > all / 50 && marked < all,
        "{marked} of {all} traced"
    );
}
