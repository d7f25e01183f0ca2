//! Gas where the artist wants it: envelopes from meshes and primitives (`[shape]`), smoke
//! along a path, steam from a vessel's opening — their geometry against closed forms, their
//! bakes against their definitions, and bad meshes refused before any work.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use gasvdb::geometry::{
    Curve, Material, Placement, Shape, Solid, SolidShape, Surface, TriangleMesh, opening,
    parse_obj, tessellate,
};
use gasvdb::preset::{InlineMeshes, LoadedPreset};
use gasvdb::{BakeSettings, Drand48, bake, voxel_center};
use glam::{IVec3, Vec3};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gasvdb-shapes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A surface primitive tessellated as gasvdb exports it, as a checked mesh.
fn tessellated(shape: Shape) -> TriangleMesh {
    let material = Material {
        color: Vec3::ONE,
        specular: 0.0,
        shininess: 1.0,
    };
    let m = tessellate(&Surface::placed(
        shape,
        Vec3::ZERO,
        Vec3::ZERO,
        1.0,
        material,
    ));
    TriangleMesh::new(m.positions, m.triangles).unwrap()
}

fn solid(shape: SolidShape) -> Solid {
    Solid {
        shape,
        placement: Placement::default(),
    }
}

fn mug() -> TriangleMesh {
    parse_obj(
        &std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/meshes/mug.obj"))
            .unwrap(),
    )
    .unwrap()
}

/// The mug without the faces of its base: an open mesh whose hole is under its floor.
fn open_mug() -> TriangleMesh {
    let m = mug();
    let kept: Vec<[u32; 3]> = m
        .triangles()
        .iter()
        .copied()
        .filter(|t| !t.iter().all(|&i| m.positions()[i as usize].y == 0.0))
        .collect();
    assert!(kept.len() < m.triangles().len());
    let open = TriangleMesh::new(m.positions().to_vec(), kept).unwrap();
    assert!(!open.is_closed());
    open
}

#[test]
fn mesh_distances_equal_the_analytic_ones_within_a_percent_of_the_radius() {
    let mut rng = Drand48::seeded(11);
    let cases = [
        (
            Shape::Sphere { radius: 0.7 },
            SolidShape::Sphere { radius: 0.7 },
            0.7f32,
        ),
        (
            Shape::Torus {
                major: 1.0,
                minor: 0.3,
            },
            SolidShape::Torus {
                major: 1.0,
                minor: 0.3,
            },
            0.3,
        ),
    ];
    for (surface, exact, radius) in cases {
        let mesh = solid(SolidShape::Mesh(Arc::new(tessellated(surface))));
        let exact = solid(exact);
        let mut worst = 0.0f32;
        for _ in 0..4000 {
            let mut r = || (rng.next_f64() as f32 - 0.5) * 3.2;
            let p = Vec3::new(r(), r() * 0.6, r());
            let (a, b) = (mesh.signed_distance(p), exact.signed_distance(p));
            worst = worst.max((a - b).abs());
            assert!(
                (a - b).abs() <= 0.01 * radius,
                "{p}: mesh {a} vs analytic {b} (radius {radius})"
            );
        }
        println!(
            "largest difference {worst:.2e} ({:.3} % of the radius)",
            100.0 * worst / radius
        );
    }
}

#[test]
fn an_open_cup_gets_inside_and_outside_right() {
    let open = solid(SolidShape::Mesh(Arc::new(open_mug())));
    // In its wall (between radii 0.40 and 0.45, away from the handle) and in its rim.
    for p in [
        Vec3::new(-0.425, 0.5, 0.0),
        Vec3::new(0.0, 0.5, 0.425),
        Vec3::new(-0.3, 0.94, -0.3),
    ] {
        assert!(open.contains(p), "{p} is in the wall");
        assert!(open.signed_distance(p) < 0.0);
    }
    // The air above the cup, in its cavity, and beside it.
    for p in [
        Vec3::new(0.0, 1.3, 0.0),
        Vec3::new(0.1, 1.0, 0.0),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::new(-0.8, 0.5, 0.0),
    ] {
        assert!(!open.contains(p), "{p} is in the air");
        assert!(open.signed_distance(p) > 0.0);
    }
    // A single sheet: an open cylinder on a disk, no thickness. Its inside is the cup's
    // cavity (the winding number reads the hole as spanned), the air above is outside.
    // Revolved: a pole at the base's centre, a ring at the base's edge, a ring at the top.
    let n = 64;
    let ring = |r: f32, y: f32| {
        (0..n).map(move |j| {
            let a = std::f32::consts::TAU * j as f32 / n as f32;
            Vec3::new(r * a.cos(), y, -r * a.sin())
        })
    };
    let mut positions = vec![Vec3::ZERO];
    positions.extend(ring(0.5, 0.0));
    positions.extend(ring(0.5, 1.0));
    let mut triangles = Vec::new();
    for j in 0..n {
        let k = (j + 1) % n;
        // Counter-clockwise seen from outside: the base from below, the wall from beside.
        triangles.push([0, 1 + k, 1 + j]);
        triangles.push([1 + j, 1 + k, 1 + n + k]);
        triangles.push([1 + j, 1 + n + k, 1 + n + j]);
    }
    let sheet = solid(SolidShape::Mesh(Arc::new(
        TriangleMesh::new(positions, triangles).unwrap(),
    )));
    assert!(sheet.contains(Vec3::new(0.0, 0.3, 0.0)));
    assert!(sheet.contains(Vec3::new(0.3, 0.5, 0.1)));
    assert!(!sheet.contains(Vec3::new(0.0, 1.4, 0.0)));
    assert!(!sheet.contains(Vec3::new(0.9, 0.5, 0.0)));
}

/// A preset of `model` text with `shape` text, over `bounds`.
fn preset_with(
    model: &str,
    shape: &str,
    bounds: ([f32; 3], [f32; 3]),
    resolution: u32,
) -> LoadedPreset {
    let text = format!(
        "{model}\n{shape}\n[object]\nbounds_min = {:?}\nbounds_max = {:?}\nnoise_scale = [3.0, 3.0, 3.0]\nnoise_translation = [7.0, 7.0, 7.0]\n[grid]\nresolution = {resolution}\n",
        bounds.0, bounds.1
    );
    gasvdb::preset::parse("test", "test preset", &text).unwrap()
}

/// The active voxels of a bake of `loaded`, with their world points, and the bake's
/// evaluated and active voxel counts.
fn bake_of(loaded: &LoadedPreset) -> (Vec<(Vec3, f32)>, u64, u64) {
    let sampling = loaded.preset.sampling(None).unwrap();
    let (grid, report) = common::bake_in_process(loaded);
    assert_eq!(
        report.tiles, 0,
        "constant leaves would hide voxels from this check"
    );
    let mut active = Vec::new();
    for leaf in grid.tree.leaves() {
        leaf.for_each_active(|ijk, v| {
            active.push((voxel_center(ijk, sampling.voxel_size as f64), v));
        });
    }
    (active, report.evaluated_voxels, report.active_voxels)
}

#[test]
fn an_inside_bake_stays_within_its_turbulence_of_the_mesh_and_costs_at_most_three_times_its_gas() {
    let mut loaded = gasvdb::load_preset("fog-knot").unwrap();
    loaded.preset.grid.resolution = Some(96);
    let shape = loaded.preset.shape.clone().unwrap();
    let envelope = gasvdb::scene::envelope(&shape).unwrap();
    let (active, evaluated, count) = bake_of(&loaded);
    assert!(count > 10_000, "{count} active voxels");
    let mut deepest_outside = f32::NEG_INFINITY;
    for (p, _) in &active {
        let d = envelope.solid.signed_distance(*p);
        deepest_outside = deepest_outside.max(d);
        assert!(d <= shape.turbulence, "{p} is {d} outside the knot");
    }
    println!(
        "{count} active voxels, the farthest {deepest_outside:.4} outside (turbulence {}); evaluated/active {:.2}",
        shape.turbulence,
        evaluated as f64 / count as f64
    );
    // The envelope's edge is perturbed: gas reaches past the surface somewhere, and the
    // turbulence keeps it from being a smooth tube.
    assert!(
        deepest_outside > 0.3 * shape.turbulence,
        "{deepest_outside}"
    );
    for name in ["fog-knot", "steam-mug"] {
        let loaded = gasvdb::load_preset(name).unwrap();
        let (_, evaluated, active) = bake_of(&loaded);
        let ratio = evaluated as f64 / active as f64;
        println!("{name} at its default resolution: evaluated/active {ratio:.2}");
        assert!(
            ratio <= 3.0,
            "{name}: {evaluated} evaluated for {active} active"
        );
    }
}

#[test]
fn a_torus_leaves_its_hole_empty() {
    let loaded = preset_with(
        "[model.basic_gas]\nmax_density = 0.9\nexponent = 1.0",
        "[shape]\nkind = \"torus\"\nmajor_radius = 0.8\nminor_radius = 0.25\nfalloff = 0.05\nturbulence = 0.06",
        ([-1.2, -0.4, -1.2], [1.2, 0.4, 1.2]),
        80,
    );
    let (active, evaluated, count) = bake_of(&loaded);
    assert!(count > 5_000);
    let (major, minor, turbulence) = (0.8f32, 0.25f32, 0.06f32);
    let mut in_tube = 0;
    for (p, _) in &active {
        let ring = (p.x * p.x + p.z * p.z).sqrt();
        assert!(ring > major - minor - turbulence, "{p}: gas in the hole");
        in_tube += ((ring - major).abs() < 0.1 && p.y.abs() < 0.1) as u32;
    }
    assert!(in_tube > 100);
    let ratio = evaluated as f64 / count as f64;
    println!("torus: {count} active voxels, evaluated/active {ratio:.2}");
    assert!(ratio <= 3.0);
}

/// The same bake with a shape given as arrays (the Python package's way) equals the bake
/// with it read from a file, and an open mesh's bake holds exactly its per-point densities
/// (its culling around the hole is sound).
#[test]
fn an_open_mesh_shape_bakes_exactly_its_densities() {
    let open = Arc::new(open_mug());
    let text = "[model.basic_gas]\nmax_density = 0.9\nexponent = 1.0\n[shape]\nkind = \"mesh\"\nfalloff = 0.03\nturbulence = 0.02\n[object]\nbounds_min = [-0.6, -0.1, -0.6]\nbounds_max = [0.6, 1.1, 0.6]\nnoise_scale = [4.0, 4.0, 4.0]\n[grid]\nresolution = 48\n";
    let dir = temp("inline");
    let file = dir.join("p.toml");
    std::fs::write(&file, text).unwrap();
    let inline = InlineMeshes {
        shape: Some(open.clone()),
        ..InlineMeshes::default()
    };
    let loaded = gasvdb::preset::load_with_meshes(file.to_str().unwrap(), &[], &inline).unwrap();
    let p = &loaded.preset;
    let sampling = p.sampling(None).unwrap();
    let gas = gasvdb::scene::gas_object(p, &sampling).expect("the gas");
    let vs = sampling.voxel_size;
    let (grid, _) = bake(
        &gas,
        &BakeSettings {
            voxel_size: vs,
            cutoff: 0.0,
        },
        &(),
    )
    .unwrap();
    let (lo, hi) = gasvdb::index_range(&gas, vs).unwrap();
    let mut acc = grid.tree.accessor();
    let mut nonzero = 0;
    for x in lo.x..=hi.x {
        for y in lo.y..=hi.y {
            for z in lo.z..=hi.z {
                let ijk = IVec3::new(x, y, z);
                let d = gas.density(voxel_center(ijk, vs as f64));
                assert_eq!(acc.probe(ijk).0, d, "{ijk}");
                nonzero += (d > 0.0) as u32;
            }
        }
    }
    assert!(nonzero > 1000, "{nonzero}");
    // The same mesh written as OBJ and named by the preset bakes the same values.
    let mut obj = String::new();
    for v in open.positions() {
        obj.push_str(&format!("v {} {} {}\n", v.x, v.y, v.z));
    }
    for t in open.triangles() {
        obj.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(dir.join("open.obj"), obj).unwrap();
    std::fs::write(
        &file,
        text.replace("kind = \"mesh\"", "kind = \"mesh\"\nmesh = \"open.obj\""),
    )
    .unwrap();
    let from_file = gasvdb::load_preset(file.to_str().unwrap()).unwrap();
    let gas2 = gasvdb::scene::gas_object(&from_file.preset, &sampling).expect("the gas");
    for x in (lo.x..=hi.x).step_by(3) {
        for y in (lo.y..=hi.y).step_by(3) {
            for z in (lo.z..=hi.z).step_by(3) {
                let w = voxel_center(IVec3::new(x, y, z), vs as f64);
                assert_eq!(gas.density(w), gas2.density(w), "{w}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The density-weighted centroid of slices of a bake, in coordinates `coords` of each
/// voxel (the first is the slice's key, the other two are averaged), slices `width` thick.
fn centroids(
    voxels: &[(Vec3, f32)],
    coords: impl Fn(Vec3) -> Vec3,
    width: f32,
) -> std::collections::BTreeMap<i32, (f64, f64, f64)> {
    let mut slices = std::collections::BTreeMap::<i32, (f64, f64, f64)>::new();
    for (p, d) in voxels {
        let c = coords(*p);
        let e = slices.entry((c.x / width).floor() as i32).or_default();
        e.0 += *d as f64;
        e.1 += (*d * c.y) as f64;
        e.2 += (*d * c.z) as f64;
    }
    slices
}

#[test]
fn smoke_along_a_path_is_the_straight_column_carried_along_it() {
    // The S of the embedded preset, and the straight column standing on its first point.
    let resolution = 384;
    let mut path = gasvdb::load_preset("smoke-path").unwrap();
    path.preset.grid.resolution = Some(resolution);
    let gasvdb::vdf::ModelSpec::SmokeColumn(params) = &path.preset.model else {
        panic!("smoke-path is a smoke column");
    };
    let points: Vec<Vec3> = params.path.iter().map(|p| Vec3::from(*p)).collect();
    let curve = Curve::new(&points).unwrap();
    let mut straight = gasvdb::load_preset("smoke-column").unwrap();
    straight.preset.object = path.preset.object.clone();
    straight.preset.object.bounds_min = [-0.7, -0.95, -0.45];
    straight.preset.object.bounds_max = [0.6, 1.1, 0.45];
    let voxel = path.preset.voxel_size();
    straight.preset.grid.resolution = None;
    straight.preset.grid.voxel_size = Some(voxel);
    let (bent, _, n_bent) = bake_of(&path);
    let (upright, _, n_upright) = bake_of(&straight);
    println!("{n_bent} active voxels along the path, {n_upright} in the straight column");
    let bottom = points[0];
    // Each voxel stands for the virtual column's volume it maps to (the map from the world
    // to the path's coordinates stretches space on the outside of a bend): its density
    // weighted by the map's Jacobian, by central differences.
    let h = 0.25 * voxel;
    let virtual_of = |p: Vec3| {
        let k = curve.coordinates(p);
        Vec3::new(k.u, k.s, k.v)
    };
    let bent: Vec<(Vec3, f32)> = bent
        .iter()
        .map(|(p, d)| {
            let column = |e: Vec3| (virtual_of(*p + e * h) - virtual_of(*p - e * h)) / (2.0 * h);
            let jacobian = glam::Mat3::from_cols(column(Vec3::X), column(Vec3::Y), column(Vec3::Z));
            (*p, d * jacobian.determinant().abs())
        })
        .collect();
    let along = centroids(
        &bent,
        |p| {
            let k = curve.coordinates(p);
            Vec3::new(k.s, k.u, k.v)
        },
        4.0 * voxel,
    );
    let up = centroids(
        &upright,
        |p| Vec3::new(p.y - bottom.y, p.x - bottom.x, p.z - bottom.z),
        4.0 * voxel,
    );
    let mut compared = 0;
    let mut worst = 0.0f64;
    let mut off_path = 0.0f64;
    let heaviest = along.values().map(|s| s.0).fold(0.0, f64::max);
    for (slice, (m, mu, mv)) in &along {
        let Some((m2, mx, mz)) = up.get(slice) else {
            continue;
        };
        // Slices with enough smoke in both (the turbulent top is wisps).
        if *m < 0.05 * heaviest || *m2 < 0.05 * heaviest {
            continue;
        }
        let (u, v) = (mu / m, mv / m);
        let (x, z) = (mx / m2, mz / m2);
        let miss = ((u - x).powi(2) + (v - z).powi(2)).sqrt();
        worst = worst.max(miss);
        off_path = off_path.max((u * u + v * v).sqrt());
        assert!(
            miss <= 2.0 * voxel as f64,
            "arc length {:.3}: centroid ({u:.4}, {v:.4}) in the path's frame, the straight column's ({x:.4}, {z:.4}) off its axis: {miss:.4} > two voxels ({:.4})",
            *slice as f32 * 4.0 * voxel,
            2.0 * voxel
        );
        compared += 1;
    }
    println!(
        "{compared} slices: the bent column's centroids within {worst:.5} of the straight one's (two voxels: {:.5}); the column's own lean from its axis up to {off_path:.4}",
        2.0 * voxel
    );
    assert!(compared > 30, "{compared} slices compared");
    // The active voxels follow the path: all near it, none left at the straight axis above
    // the first bend.
    for (p, _) in &bent {
        let k = curve.coordinates(*p);
        assert!((k.u * k.u + k.v * k.v).sqrt() < 0.7, "{p}: {k:?}");
    }
}

#[test]
fn a_straight_path_up_y_is_the_chapters_column() {
    let column = gasvdb::load_preset("smoke-column").unwrap();
    let mut text = column.source.clone();
    text = text.replace(
        "bottom_y = -0.88\n",
        "path = [[0.0, -0.88, 0.0], [0.0, 0.5, 0.0], [0.0, 1.2, 0.0]]\n",
    );
    let path = gasvdb::preset::parse("upright", "test", &text).unwrap();
    let sampling = column.preset.sampling(None).unwrap();
    let a = gasvdb::scene::gas_object(&column.preset, &sampling).expect("the gas");
    let b = gasvdb::scene::gas_object(&path.preset, &sampling).expect("the gas");
    let mut rng = Drand48::seeded(5);
    let (mut same, mut smoke, mut worst) = (0, 0, 0.0f32);
    for _ in 0..200_000 {
        let mut r = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f64() as f32;
        let w = Vec3::new(r(-0.3, 0.1), r(-0.9, 0.6), r(-0.2, 0.2));
        let (x, y) = (a.density(w), b.density(w));
        if x > 0.0 || y > 0.0 {
            smoke += 1;
            worst = worst.max((x - y).abs());
            same += ((x - y).abs() <= 1e-4) as u32;
        }
    }
    println!("{smoke} points with smoke, {same} within 1e-4, largest difference {worst:.2e}");
    assert!(smoke > 1000);
    assert!(same as f64 >= 0.999 * smoke as f64, "{same} of {smoke}");
}

#[test]
fn the_steam_rises_from_a_vessels_opening() {
    let m = mug();
    let o = opening(&m, &Placement::default()).unwrap();
    println!(
        "the mug's opening: centre {}, radius {}",
        o.center, o.radius
    );
    assert!((o.radius - 0.40).abs() < 0.004, "{o:?}");
    assert!(
        o.center.x.abs() < 0.004 && o.center.z.abs() < 0.004,
        "{o:?}"
    );
    assert!((o.center.y - 0.931).abs() < 0.002, "{o:?}");
    // Moved and turned, the opening moves with it (up stays up).
    let moved = opening(
        &m,
        &Placement::new(Vec3::new(1.0, 0.5, -2.0), Vec3::new(0.0, 40.0, 0.0), 2.0),
    )
    .unwrap();
    assert!((moved.radius - 0.80).abs() < 0.008, "{moved:?}");
    assert!(
        (moved.center - Vec3::new(1.0, 0.5 + 2.0 * 0.931, -2.0)).length() < 0.01,
        "{moved:?}"
    );
    // A disk vessel is the steam's centre and radius over spread.
    let with_disk = preset_with(
        "[model.steam]",
        "[vessel]\nkind = \"disk\"\nposition = [0.1, 0.2, 0.3]\nradius = 0.5\nspread = 1.6",
        ([-0.8, 0.2, -0.8], [0.9, 1.4, 0.9]),
        24,
    );
    let explicit = preset_with(
        "[model.steam]\ncenter = [0.1, 0.2, 0.3]\nradius = 0.8",
        "",
        ([-0.8, 0.2, -0.8], [0.9, 1.4, 0.9]),
        24,
    );
    let (a, _, na) = bake_of(&with_disk);
    let (b, _, nb) = bake_of(&explicit);
    assert_eq!(na, nb);
    assert!(a == b, "a disk vessel bakes as its centre and radius");
    // The embedded mug preset's steam: its sphere sits on the rim.
    let mug_steam = gasvdb::load_preset("steam-mug").unwrap();
    let gasvdb::vdf::ModelSpec::Steam(steam) = gasvdb::scene::model(&mug_steam.preset) else {
        panic!("steam");
    };
    assert!(
        (steam.radius - 0.6).abs() < 0.01 && (steam.center[1] - 0.931).abs() < 0.002,
        "{steam:?}"
    );
}

/// A preset file naming `mesh` (relative to it) as its shape.
fn preset_naming(dir: &Path, mesh: &str) -> PathBuf {
    let p = dir.join("shaped.toml");
    std::fs::write(
        &p,
        format!(
            "[model.basic_gas]\n[shape]\nkind = \"mesh\"\nmesh = \"{mesh}\"\n[object]\nbounds_min = [-1, -1, -1]\nbounds_max = [1, 1, 1]\n"
        ),
    )
    .unwrap();
    p
}

/// `gasvdb bake FILE` refuses with exit status 2 and writes nothing; its message.
fn refusal(dir: &Path, preset: &Path) -> String {
    let out = dir.join("out");
    let o = gasvdb()
        .args(["bake", preset.to_str().unwrap(), "-q", "-o"])
        .arg(out.join("x.vdb"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!out.exists(), "nothing written");
    e
}

#[test]
fn bad_meshes_are_refused_before_any_work() {
    let dir = temp("bad");
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
    // A missing file: the key, the file and why.
    let e = refusal(&dir, &preset_naming(&dir, "nowhere.obj"));
    assert!(e.contains("shape.mesh") && e.contains("nowhere.obj"), "{e}");
    // No triangles: points and lines only.
    write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n");
    let e = refusal(&dir, &preset_naming(&dir, "points.obj"));
    assert!(
        e.contains("shape.mesh") && e.contains("no triangles") && e.contains("3 vertices"),
        "{e}"
    );
    // A NaN vertex, by its number and line.
    write(
        "nan.obj",
        "# a bad one\nv 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
    );
    let e = refusal(&dir, &preset_naming(&dir, "nan.obj"));
    assert!(
        e.contains("vertex 2 (line 4)") && e.contains("finite"),
        "{e}"
    );
    // 10⁸ triangles: one face of 10⁸ + 2 corners, counted without being read into memory.
    {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("huge.obj")).unwrap());
        f.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf").unwrap();
        let chunk = " 1".repeat(1 << 16);
        let corners = 100_000_002u64;
        let mut written = 0u64;
        while written < corners {
            let n = (corners - written).min(1 << 16);
            f.write_all(&chunk.as_bytes()[..2 * n as usize]).unwrap();
            written += n;
        }
        f.write_all(b"\n").unwrap();
    }
    let start = std::time::Instant::now();
    let e = refusal(&dir, &preset_naming(&dir, "huge.obj"));
    assert!(
        e.contains("at least") && e.contains(&format!("{} triangles", 1u64 << 21)),
        "{e}"
    );
    println!(
        "the 10⁸-triangle file refused in {:.2} s: {}",
        start.elapsed().as_secs_f64(),
        e.trim()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_path_smokes_velocity_runs_along_its_curve() {
    let mut loaded = gasvdb::load_preset("smoke-path").unwrap();
    loaded.preset.grid.resolution = Some(128);
    let options = gasvdb::BakeOptions {
        frame: Some(3),
        shadows: None,
        ..gasvdb::BakeOptions::default()
    };
    let baked = gasvdb::bake_preset(&loaded, &options, &()).unwrap();
    let vel = baked.velocity.expect("a frame has a vel grid");
    let gasvdb::vdf::ModelSpec::SmokeColumn(params) = &loaded.preset.model else {
        panic!("smoke");
    };
    let points: Vec<Vec3> = params.path.iter().map(|p| Vec3::from(*p)).collect();
    let curve = Curve::new(&points).unwrap();
    let speed = loaded.preset.world_velocity().length();
    let (mut n, mut worst) = (0, 1.0f32);
    let (mut right, mut left) = (0, 0);
    for leaf in vel.grid.tree.leaves() {
        leaf.for_each_active(|ijk, v| {
            let p = vel.grid.transform.index_to_world(ijk.as_dvec3()).as_vec3();
            let (_, t, _, _) = curve.frame_at(curve.coordinates(p).s);
            assert!((v.length() - speed).abs() < 1e-3 * speed, "{p}: {v}");
            worst = worst.min(v.normalize().dot(t));
            right += (v.x > 0.3 * speed) as u32;
            left += (v.x < -0.3 * speed) as u32;
            n += 1;
        });
    }
    println!(
        "{n} voxels: vel along the path's tangent (cosine at least {worst:.4}), {right} leaning right and {left} left with the S"
    );
    assert!(n > 500 && worst > 0.999);
    // Not the straight column's upward flow: it turns with the S.
    assert!(right > 50 && left > 50, "{right} {left}");
}
