//! Gas that flows around what is in its way (`[flow]`, `src/flow/`): the files a user bakes
//! hold no gas inside an obstacle, a `vel` grid that is the flow (tangent at the obstacle,
//! divergence-free), gas past the obstacle on both sides, and frames that change smoothly;
//! on the preset and on seeded flows around spheres, boxes, cylinders and tori.

mod common;

use common::{gasvdb_in, ok, temp_dir};
use gasvdb::Drand48;
use gasvdb::vdb::{VdbFile, read_file};
use glam::{IVec3, Vec3};

/// A density voxel's world centre and value, and the grid's voxel size.
fn voxels(f: &VdbFile) -> (Vec<(IVec3, f32)>, f32) {
    let g = f.grid("density").expect("a density grid");
    let mut out = Vec::new();
    g.grid
        .tree
        .visit_leaves(&mut |l| l.for_each_active(|ijk, v| out.push((ijk, v))));
    (out, g.grid.transform.voxel_size().x as f32)
}

/// The `vel` grid's value at every active voxel.
fn velocities(f: &VdbFile) -> std::collections::HashMap<IVec3, Vec3> {
    let g = f
        .grids
        .iter()
        .find_map(|g| g.vector.as_ref())
        .expect("a vel grid");
    let mut out = std::collections::HashMap::new();
    g.grid.tree.visit_leaves(&mut |l| {
        l.for_each_active(|ijk, v| {
            out.insert(ijk, v);
        })
    });
    out
}

/// A voxel's centre (cell-centred index space at the origin, as gasvdb writes).
fn center(ijk: IVec3, vs: f32) -> Vec3 {
    ijk.as_vec3() * vs
}

/// The RMS of the velocity's normal component over its RMS speed in the shell of 2
/// voxels outside the surface given by `distance` (signed, with its gradient), and the
/// voxels counted: over the whole shell, and over its voxels on a face (where the normal
/// turns by less than 10° a voxel either side: off a mesh's edges and corners, where the
/// curl's differences see the normal turn within their stencil).
fn normal_share(
    vel: &std::collections::HashMap<IVec3, Vec3>,
    vs: f32,
    distance: &dyn Fn(Vec3) -> (f32, Vec3),
) -> [(f64, usize); 2] {
    let mut sums = [(0.0f64, 0.0f64, 0usize); 2];
    for (ijk, v) in vel {
        let p = center(*ijk, vs);
        let (d, n) = distance(p);
        if !(0.0..=2.0 * vs).contains(&d) {
            continue;
        }
        let on_face = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z]
            .iter()
            .all(|&a| distance(p + a * vs).1.dot(n) > 0.985);
        for (k, s) in sums.iter_mut().enumerate() {
            if k == 0 || on_face {
                s.0 += f64::from(v.dot(n).powi(2));
                s.1 += f64::from(v.length_squared());
                s.2 += 1;
            }
        }
    }
    sums.map(|(n2, s2, count)| ((n2 / s2.max(1e-30)).sqrt(), count))
}

/// The mean |divergence| of `vel` over interior voxels (all six neighbours active), by
/// central differences, over the mean magnitude of its gradient there.
fn divergence_share(vel: &std::collections::HashMap<IVec3, Vec3>, vs: f32) -> (f64, usize) {
    let (mut div, mut grad, mut count) = (0.0f64, 0.0f64, 0);
    for ijk in vel.keys() {
        let at = |d: IVec3| vel.get(&(*ijk + d)).copied();
        let axes = [IVec3::X, IVec3::Y, IVec3::Z];
        let diffs: Option<Vec<Vec3>> = axes
            .iter()
            .map(|&a| Some((at(a)? - at(-a)?) / (2.0 * vs)))
            .collect();
        let Some(d) = diffs else { continue };
        div += f64::from((d[0].x + d[1].y + d[2].z).abs());
        grad += f64::from(d[0].length() + d[1].length() + d[2].length()) / 3.0;
        count += 1;
    }
    (div / grad.max(1e-30), count)
}

fn bake(dir: &std::path::Path, args: &[&str]) {
    ok(&gasvdb_in(dir, args));
}

#[test]
fn smoke_parts_around_the_sphere_and_its_vel_is_the_flow() {
    let dir = temp_dir("flow-preset");
    bake(
        &dir,
        &[
            "bake",
            "smoke-around-sphere",
            "--frames",
            "12-48",
            "--frame-step",
            "12",
            "--resolution",
            "64",
            "--no-shadows",
            "-q",
            "-o",
            "s.####.vdb",
        ],
    );
    let (c, r) = (Vec3::new(0.0, 1.0, 0.0), 0.3f32);
    let sphere = |p: Vec3| ((p - c).length() - r, (p - c).normalize_or(Vec3::Y));
    let mut masses = Vec::new();
    for frame in [12, 24, 36, 48] {
        let f = read_file(&dir.join(format!("s.{frame:04}.vdb"))).expect("read");
        let (vox, vs) = voxels(&f);
        // No gas inside the ball.
        let inside = vox
            .iter()
            .filter(|(ijk, _)| sphere(center(*ijk, vs)).0 < 0.0)
            .count();
        assert_eq!(
            inside, 0,
            "frame {frame}: {inside} active voxels inside the sphere"
        );
        // Gas beside the ball on both sides at its height, and above it.
        let beside = |side: f32| {
            vox.iter()
                .filter(|(ijk, v)| {
                    let p = center(*ijk, vs);
                    *v > 0.05 && (p.y - c.y).abs() < 0.5 * r && p.x * side > r
                })
                .count()
        };
        let above = vox
            .iter()
            .filter(|(ijk, v)| *v > 0.05 && center(*ijk, vs).y > c.y + 1.5 * r)
            .count();
        assert!(
            beside(-1.0) > 50 && beside(1.0) > 50 && above > 50,
            "frame {frame}: {} left, {} right, {above} above",
            beside(-1.0),
            beside(1.0)
        );
        masses.push(vox.iter().map(|(_, v)| f64::from(*v)).sum::<f64>());
        // The vel grid is the flow: tangent at the ball, divergence-free.
        let vel = velocities(&f);
        let [(normal, shell), _] = normal_share(&vel, vs, &sphere);
        let (div, interior) = divergence_share(&vel, vs);
        println!(
            "frame {frame}: normal / speed {:.2} % over {shell} shell voxels, |div| / |grad| {:.3} % over {interior}",
            normal * 100.0,
            div * 100.0
        );
        assert!(
            shell > 100 && normal <= 0.05,
            "frame {frame}: normal / speed {normal}"
        );
        assert!(
            interior > 1000 && div <= 0.05,
            "frame {frame}: |div| / |grad| {div}"
        );
    }
    // Frames change smoothly: no frame's mass jumps from the last one's by more than 15 %.
    for w in masses.windows(2) {
        assert!(
            (w[1] / w[0] - 1.0).abs() < 0.15,
            "mass {} then {}: {masses:?}",
            w[0],
            w[1]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_the_obstacle_the_gas_fills_the_sphere() {
    // The test above fails if the obstacle is ignored: here it is removed, and the same
    // bake has gas where the ball was.
    let dir = temp_dir("flow-no-obstacle");
    let preset = gasvdb::preset::embedded("smoke-around-sphere").expect("the preset");
    let cut = preset
        .split("[[flow.obstacle]]")
        .next()
        .expect("a text before the obstacle")
        .to_string()
        + &preset[preset.find("[[surface]]").expect("a surface")..];
    std::fs::write(dir.join("p.toml"), cut).expect("write");
    bake(
        &dir,
        &[
            "bake",
            "p.toml",
            "--resolution",
            "64",
            "--no-shadows",
            "-q",
            "-o",
            "p.vdb",
        ],
    );
    let f = read_file(&dir.join("p.vdb")).expect("read");
    let (vox, vs) = voxels(&f);
    let inside = vox
        .iter()
        .filter(|(ijk, _)| (center(*ijk, vs) - Vec3::new(0.0, 1.0, 0.0)).length() < 0.3)
        .count();
    assert!(
        inside > 1000,
        "only {inside} voxels inside the sphere without it"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A seeded obstacle's preset table and its signed distance with gradient (for the shapes
/// whose distance the test can write: spheres and boxes, axis-aligned; cylinders and tori
/// are checked for emptiness through `inside`).
struct Case {
    toml: String,
    inside: Box<dyn Fn(Vec3) -> bool>,
    /// The distance to the obstacle's surface and its normal, where the test knows them
    /// (the sphere's; the octahedron's faces').
    surface: Surface,
    /// A mesh obstacle's OBJ file, written beside the preset.
    obj: Option<(String, String)>,
}

/// A surface's distance and normal at a point, where the test knows them.
type Surface = Option<Box<dyn Fn(Vec3) -> (f32, Vec3)>>;

fn case(seed: i64) -> Case {
    let mut r = Drand48::seeded(seed);
    // Each value as the TOML holds it (4 decimals), so that the test's solid is the bake's.
    let mut u = |lo: f32, hi: f32| {
        let x = lo + (hi - lo) * r.next_f64() as f32;
        (x * 1e4).round() / 1e4
    };
    let c = Vec3::new(u(-0.2, 0.2), u(0.8, 1.3), u(-0.2, 0.2));
    let kind = ["sphere", "box", "cylinder", "torus", "mesh", "teacup"][seed as usize % 6];
    let mut obj = None;
    let (size, inside, surface): (String, Box<dyn Fn(Vec3) -> bool>, Surface) = match kind {
        "sphere" => {
            let rad = u(0.2, 0.4);
            (
                format!("radius = {rad:.4}"),
                Box::new(move |p: Vec3| (p - c).length() < rad),
                Some(Box::new(move |p: Vec3| {
                    ((p - c).length() - rad, (p - c).normalize_or(Vec3::Y))
                })),
            )
        }
        "box" => {
            let h = Vec3::new(u(0.15, 0.4), u(0.08, 0.25), u(0.15, 0.4));
            (
                format!("half_extents = [{:.4}, {:.4}, {:.4}]", h.x, h.y, h.z),
                Box::new(move |p: Vec3| ((p - c).abs() - h).max_element() < 0.0),
                None,
            )
        }
        "cylinder" => {
            let (rad, hgt) = (u(0.15, 0.3), u(0.2, 0.5));
            (
                format!("radius = {rad:.4}\nheight = {hgt:.4}"),
                Box::new(move |p: Vec3| {
                    let q = p - c;
                    q.y > 0.0 && q.y < hgt && (q.x * q.x + q.z * q.z).sqrt() < rad
                }),
                None,
            )
        }
        "mesh" => {
            // An octahedron of half-diagonals a, b, c in an OBJ file, placed by `center`
            // and `scale`: inside where |x|/a + |y|/b + |z|/c < 1 in its frame.
            let (a, b, cc, scale) = (u(0.5, 1.0), u(0.4, 0.8), u(0.5, 1.0), u(0.3, 0.45));
            let name = format!("m{seed}.obj");
            let text = format!(
                "v {a} 0 0\nv -{a} 0 0\nv 0 {b} 0\nv 0 -{b} 0\nv 0 0 {cc}\nv 0 0 -{cc}\n\
                 f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n"
            );
            // The mesh's own distance and its gradient (central differences).
            let mesh = gasvdb::geometry::parse_obj(text.as_bytes()).expect("the octahedron");
            obj = Some((name.clone(), text));
            (
                format!("mesh = \"{name}\"\nscale = {scale:.4}"),
                Box::new(move |p: Vec3| {
                    let q = (p - c) / scale;
                    q.x.abs() / a + q.y.abs() / b + q.z.abs() / cc < 1.0
                }),
                Some(Box::new(move |p: Vec3| {
                    let q = (p - c) / scale;
                    let d = |e: Vec3| mesh.signed_distance(q + e);
                    let e = 1e-3;
                    let g = Vec3::new(
                        d(Vec3::X * e) - d(-Vec3::X * e),
                        d(Vec3::Y * e) - d(-Vec3::Y * e),
                        d(Vec3::Z * e) - d(-Vec3::Z * e),
                    );
                    (d(Vec3::ZERO) * scale, g.normalize_or(Vec3::Y))
                })),
            )
        }
        "teacup" => {
            // The cup as the teacup's table documents it: walls of `wall` and the tea up to
            // `tea_level` inside a cylinder of `radius` and `height` from its base, a ring
            // handle in the xy plane (ring radius 0.28 · height, tube 0.05 · height, centred
            // 0.55 · height up and its inner edge half the wall into it), and a saucer of
            // thickness 0.05 · radius under the base.
            let (rad, hgt) = (u(0.2, 0.35), u(0.25, 0.45));
            let (wall, tea, saucer) = (u(0.02, 0.05), u(0.5, 0.9) * hgt, u(1.3, 1.9) * rad);
            let (tea, saucer) = ((tea * 1e4).round() / 1e4, (saucer * 1e4).round() / 1e4);
            (
                format!(
                    "radius = {rad:.4}\nheight = {hgt:.4}\nwall = {wall:.4}\n\
                     tea_level = {tea:.4}\nsaucer_radius = {saucer:.4}"
                ),
                Box::new(move |p: Vec3| {
                    let q = p - c;
                    let r = (q.x * q.x + q.z * q.z).sqrt();
                    let cup = q.y > 0.0 && q.y < hgt && r < rad;
                    let cavity = q.y > tea && r < rad - wall;
                    let (maj, min) = (0.28 * hgt, 0.05 * hgt);
                    let h = q - Vec3::new(rad + maj + min - 0.5 * wall, 0.55 * hgt, 0.0);
                    let ring = (h.x * h.x + h.y * h.y).sqrt() - maj;
                    let handle = (ring * ring + h.z * h.z).sqrt() < min;
                    let plate = q.y < 0.0 && q.y > -0.05 * rad && r < saucer;
                    (cup && !cavity) || handle || plate
                }),
                None,
            )
        }
        _ => {
            let (maj, min) = (u(0.25, 0.4), u(0.07, 0.14));
            (
                format!("major_radius = {maj:.4}\nminor_radius = {min:.4}"),
                Box::new(move |p: Vec3| {
                    let q = p - c;
                    let ring = (q.x * q.x + q.z * q.z).sqrt() - maj;
                    (ring * ring + q.y * q.y).sqrt() < min
                }),
                None,
            )
        }
    };
    let toml = format!(
        "[model.basic_gas]\nmax_density = 0.8\nexponent = 1.0\n\n\
         [shape]\nkind = \"cylinder\"\nposition = [0.0, -1.5, 0.0]\nradius = {:.3}\nheight = 4.0\nfalloff = 0.1\n\n\
         [object]\nbounds_min = [-1.0, 0.0, -1.0]\nbounds_max = [1.0, 2.4, 1.0]\nnoise_scale = [3.0, 3.0, 3.0]\n\n\
         [grid]\nresolution = 64\n\n\
         [flow]\nrise = {:.3}\naxis = [{:.3}, 0.0, {:.3}]\nperiod = {:.3}\n\n\
         [[flow.octave]]\nsize = {:.3}\nstrength = {:.3}\nspeed = 0.4\n\n\
         [[flow.obstacle]]\ntype = \"{kind}\"\ncenter = [{:.4}, {:.4}, {:.4}]\n{size}\ninfluence = {:.3}\nsurface = 0.08\n\n\
         [[light]]\nname = \"key\"\ntype = \"sun\"\ndirection = [0.3, -1.0, 0.2]\nintensity = [3.0, 3.0, 3.0]\n",
        u(0.35, 0.6),
        u(0.3, 1.0),
        c.x + u(-0.1, 0.1),
        c.z + u(-0.1, 0.1),
        u(1.0, 3.0),
        u(0.2, 0.6),
        u(0.05, 0.3),
        c.x,
        c.y,
        c.z,
        u(0.15, 0.4),
    );
    Case {
        toml,
        inside,
        surface,
        obj,
    }
}

#[test]
fn seeded_flows_keep_gas_out_of_every_obstacle_and_stay_divergence_free() {
    let dir = temp_dir("flow-seeded");
    for seed in 0..12 {
        let case = case(seed);
        let name = format!("c{seed}.toml");
        std::fs::write(dir.join(&name), &case.toml).expect("write");
        if let Some((obj, text)) = &case.obj {
            std::fs::write(dir.join(obj), text).expect("write");
        }
        bake(
            &dir,
            &[
                "bake",
                &name,
                "--frames",
                "20-20",
                "--no-shadows",
                "-q",
                "-o",
                "c.####.vdb",
            ],
        );
        let f = read_file(&dir.join("c.0020.vdb")).expect("read");
        let (vox, vs) = voxels(&f);
        assert!(
            vox.len() > 1000,
            "seed {seed}: {} voxels\n{}",
            vox.len(),
            case.toml
        );
        let inside = vox
            .iter()
            .filter(|(ijk, _)| (case.inside)(center(*ijk, vs)))
            .count();
        assert_eq!(
            inside, 0,
            "seed {seed}: gas inside the obstacle\n{}",
            case.toml
        );
        let vel = velocities(&f);
        let (div, interior) = divergence_share(&vel, vs);
        assert!(
            interior > 500 && div <= 0.05,
            "seed {seed}: |div| / |grad| {div} over {interior}\n{}",
            case.toml
        );
        if let Some(surface) = &case.surface {
            let [(normal, shell), (on_faces, faces)] = normal_share(&vel, vs, surface.as_ref());
            println!(
                "seed {seed}: normal / speed {:.2} % over {shell}, {:.2} % over the {faces} on faces",
                normal * 100.0,
                on_faces * 100.0
            );
            // A sphere's level sets curve at its radius (8 voxels and more): its whole shell
            // is face. An octahedron's round its edges and corners at the distance itself,
            // one or two voxels in the shell, where the curl's differences (a voxel either
            // side) see the normal turn: the 5 % holds on its faces.
            assert!(
                faces < 50 || on_faces <= 0.05,
                "seed {seed}: normal / speed {on_faces} on faces\n{}",
                case.toml
            );
            if case.obj.is_none() {
                assert!(shell == faces, "seed {seed}: a sphere's shell is all face");
            }
        }
        println!(
            "seed {seed}: {} voxels, |div| / |grad| {:.4} %",
            vox.len(),
            div * 100.0
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_flow_names_what_is_wrong() {
    let dir = temp_dir("flow-errors");
    let base = gasvdb::preset::embedded("smoke-around-sphere").expect("the preset");
    for (from, to, word) in [
        (
            "radius = 0.3\ninfluence",
            "half_extents = [0.3, 0.3, 0.3]\ninfluence",
            "flow.obstacle[0].radius",
        ),
        (
            "influence = 0.3",
            "influence = -1.0",
            "flow.obstacle[0].influence",
        ),
        ("size = 0.5", "size = 0.0", "flow.octave[0].size"),
        ("period = 2.0", "period = 0.0", "flow.period"),
        ("type = \"sphere\"", "type = \"cone\"", "cone"),
        // A teacup needs its height; a sphere has no wall.
        (
            "type = \"sphere\"",
            "type = \"teacup\"",
            "flow.obstacle[0].height",
        ),
        (
            "radius = 0.3\ninfluence",
            "radius = 0.3\nwall = 0.02\ninfluence",
            "flow.obstacle[0].wall",
        ),
    ] {
        assert!(base.contains(from), "{from}");
        std::fs::write(dir.join("bad.toml"), base.replacen(from, to, 1)).expect("write");
        let o = gasvdb_in(&dir, &["bake", "bad.toml", "-q", "-o", "bad.vdb"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(word), "{to}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A library caller's mesh obstacle with no mesh loaded is an error that says so, not a
/// gas baked without its flow.
#[test]
fn a_mesh_obstacle_without_its_mesh_is_refused() {
    let mut loaded = gasvdb::preset::load("smoke-around-sphere").expect("the preset");
    let flow = loaded.preset.flow.as_mut().expect("a flow");
    flow.obstacles[0].kind = gasvdb::ObstacleKind::Mesh;
    flow.obstacles[0].radius = None;
    let options = gasvdb::BakeOptions {
        frame: Some(12),
        shadows: None,
        ..Default::default()
    };
    let err = match gasvdb::bake_preset(&loaded, &options, &()) {
        Ok(_) => panic!("baked without the obstacle's mesh"),
        Err(e) => e,
    };
    assert!(err.is_bad_input(), "{err}");
    assert!(err.to_string().contains("mesh is not loaded"), "{err}");
}

#[test]
fn steam_spreads_under_the_shelf() {
    // Steam rising from the cup (radius 0.6) meets a shelf at y 0.76–0.84 that spans
    // |x| ≤ 0.9: none inside it, and under it the steam has spread past the cup's rim.
    let dir = temp_dir("flow-shelf");
    bake(
        &dir,
        &[
            "bake",
            "steam-under-shelf",
            "--frames",
            "24-24",
            "--resolution",
            "96",
            "--no-shadows",
            "-q",
            "-o",
            "s.####.vdb",
        ],
    );
    let f = read_file(&dir.join("s.0024.vdb")).expect("read");
    let (vox, vs) = voxels(&f);
    let shelf = |p: Vec3| p.x.abs() < 0.9 && p.z.abs() < 0.9 && (p.y - 0.8).abs() < 0.04;
    let inside = vox
        .iter()
        .filter(|(ijk, _)| shelf(center(*ijk, vs)))
        .count();
    assert_eq!(inside, 0, "{inside} voxels of steam inside the shelf");
    // Under the shelf (a 0.15 layer), the light beyond the rim against that within it.
    let (mut out, mut within) = (0.0f64, 0.0f64);
    for (ijk, v) in &vox {
        let p = center(*ijk, vs);
        if (0.6..0.76).contains(&p.y) {
            if p.x.hypot(p.z) > 0.6 {
                out += f64::from(*v);
            } else {
                within += f64::from(*v);
            }
        }
    }
    println!("under the shelf: {out:.1} beyond the rim, {within:.1} within");
    // Measured: 0.58 with the shelf, 0.24 with the flow and no shelf, 0.001 with neither.
    assert!(out > 0.4 * within, "beyond the rim {out}, within {within}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_flowing_frame_is_the_same_file_for_one_and_two_threads() {
    let dir = temp_dir("flow-threads");
    for threads in ["1", "2"] {
        let out = format!("t{threads}.####.vdb");
        bake(
            &dir,
            &[
                "bake",
                "smoke-around-sphere",
                "--frames",
                "30",
                "--resolution",
                "48",
                "--threads",
                threads,
                "-q",
                "-o",
                &out,
            ],
        );
    }
    for name in ["t{}.0030.vdb", "t{}.0030.shadows.vdb"] {
        let read = |t: &str| std::fs::read(dir.join(name.replace("{}", t))).expect("baked");
        assert!(read("1") == read("2"), "{name}: 1 and 2 threads differ");
    }
}
