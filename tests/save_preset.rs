//! A gas given as arrays (Blender's, the Python package's), saved as a preset file
//! ([`gasvdb::pipeline::save_preset`]): `gasvdb bake` of the file makes the same density,
//! to its `gasvdb:digest`, as the bake of the arrays, on seeded meshes in any vertex order,
//! with loose vertices, inside out, as shapes, vessels and obstacles, for stills and frames.
//! A mesh file changed since is refused by name; a file of arrays' bake renders.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use gasvdb::Drand48;
use gasvdb::geometry::TriangleMesh;
use gasvdb::grid::UpAxis;
use gasvdb::pipeline::{self, BakeOptions, FramePattern, FrameRange, SequenceOptions, save_preset};
use gasvdb::preset::{InlineMeshes, InlineObstacle, Override, load_with_meshes};
use glam::Vec3;

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn temp(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("gasvdb-save-preset-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `gasvdb:digest` of `file`'s density grid, as `gasvdb info --json` reads it.
fn digest(file: &Path) -> String {
    metadata(file, "gasvdb:digest")
}

/// The text metadata `key` of `file`'s density grid, as `gasvdb info --json` reads it.
fn metadata(file: &Path, key: &str) -> String {
    let out = gasvdb()
        .arg("info")
        .arg("--json")
        .arg(file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let grid = v["grids"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["name"] == "density")
        .expect("a density grid");
    grid["metadata"][key]
        .as_str()
        .unwrap_or_else(|| panic!("{}: no {key}", file.display()))
        .to_string()
}

/// A seeded star-shaped closed mesh about `center` of radius about `radius`: a subdivided
/// octahedron pushed in and out, its vertices shuffled, loose vertices added, and wound
/// inside out when `inside_out`.
fn hostile_mesh(rng: &mut Drand48, center: Vec3, radius: f32, inside_out: bool) -> TriangleMesh {
    let mut p = vec![
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::Z,
        Vec3::NEG_Z,
    ];
    let mut t: Vec<[u32; 3]> = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    // Two subdivisions, each edge's midpoint shared by its two faces.
    for _ in 0..2 {
        let mut mid = std::collections::HashMap::new();
        let mut half = |a: u32, b: u32, p: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                p.len() as u32 - 1
            })
        };
        let mut next = Vec::new();
        for [a, b, c] in t {
            let (ab, bc, ca) = (half(a, b, &mut p), half(b, c, &mut p), half(c, a, &mut p));
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        t = next;
    }
    let mut positions: Vec<Vec3> = p
        .iter()
        .map(|v| center + *v * radius * (0.7 + 0.5 * rng.next_f64() as f32))
        .collect();
    // Shuffle the vertices and add loose ones.
    let n = positions.len();
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        order.swap(i, (rng.next_f64() * (i + 1) as f64) as usize % (i + 1));
    }
    let mut place = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        place[old] = new as u32;
    }
    positions = order.iter().map(|&i| positions[i]).collect();
    for _ in 0..(rng.next_f64() * 4.0) as usize {
        positions.push(center + Vec3::splat(rng.next_f64() as f32 * 10.0));
    }
    let triangles = t
        .iter()
        .map(|tri| {
            let [a, b, c] = tri.map(|v| place[v as usize]);
            if inside_out { [a, c, b] } else { [a, b, c] }
        })
        .collect();
    TriangleMesh::new(positions, triangles).unwrap()
}

/// Bakes `loaded` as Blender's Bake Frames does (Z up, no tables), a still or `frame`.
fn bake_like_blender(
    loaded: &gasvdb::preset::LoadedPreset,
    frame: Option<u32>,
    dir: &Path,
) -> PathBuf {
    let options = BakeOptions {
        up: UpAxis::Z,
        shadows: None,
        ..BakeOptions::default()
    };
    std::fs::create_dir_all(dir).unwrap();
    match frame {
        None => {
            let out = dir.join("arrays.vdb");
            pipeline::bake_file(loaded, &options, &out, &Default::default(), &()).unwrap();
            out
        }
        Some(f) => {
            let pattern = dir.join("arrays.####.vdb");
            pipeline::bake_sequence(
                loaded,
                &options,
                &FramePattern::new(&pattern),
                &FrameRange::single(f).unwrap(),
                &SequenceOptions::default(),
                &(),
                &mut |_| {},
            )
            .unwrap();
            dir.join(format!("arrays.{f:04}.vdb"))
        }
    }
}

/// `gasvdb bake` of the saved file, as the saved file's first line says.
fn bake_saved(saved: &Path, frame: Option<u32>, dir: &Path) -> Result<PathBuf, String> {
    let mut c = gasvdb();
    c.arg("bake")
        .arg(saved)
        .args(["--up", "z", "--no-shadows", "--quiet"]);
    let out = match frame {
        None => dir.join("saved.vdb"),
        Some(f) => {
            c.args(["--frames", &f.to_string()]);
            dir.join(format!("saved.{f:04}.vdb"))
        }
    };
    let o = c.arg("-o").arg(&out).output().unwrap();
    if o.status.success() {
        Ok(out)
    } else {
        assert_eq!(o.status.code(), Some(2), "bad input exits 2");
        Err(String::from_utf8_lossy(&o.stderr).into_owned())
    }
}

const SHAPED: &str = "[model.basic_gas]\nmax_density = 0.8\nexponent = 1.5\n[shape]\nkind = \"mesh\"\nfalloff = 0.05\nturbulence = 0.03\n[object]\nbounds_min = [-1.2, -1.2, -1.2]\nbounds_max = [1.2, 1.2, 1.2]\nnoise_scale = [3.0, 3.0, 3.0]\n[animation]\nfps = 24\nvelocity = [0.0, 0.3, 0.0]\nframes = [1, 24]\n[grid]\nresolution = 40\n";

#[test]
fn a_saved_gas_bakes_the_arrays_density_to_its_digest() {
    let mut rng = Drand48::seeded(46);
    let mut cases = 0;
    for case in 0..8 {
        let dir = temp(&format!("case{case}"));
        let frame = (case % 2 == 1).then_some(1 + case as u32);
        let mut inline = InlineMeshes::default();
        let (preset, overrides): (String, Vec<Override>) = match case % 4 {
            // A shape from arrays, the preset's keys changed as Blender's panel does.
            0 | 1 => {
                let file = dir.join("shaped.toml");
                std::fs::write(&file, SHAPED).unwrap();
                let c = Vec3::new(0.1, -0.05, 0.2) * rng.next_f64() as f32;
                inline.shape = Some(Arc::new(hostile_mesh(&mut rng, c, 0.8, case == 1)));
                let k = format!("{:.4}", 0.5 + rng.next_f64());
                (
                    file.to_string_lossy().into_owned(),
                    vec![Override::from_caller(
                        "model.basic_gas.max_density",
                        k,
                        "test",
                    )],
                )
            }
            // The mug's vessel from arrays: its own triangles, shuffled.
            2 => {
                let mug = gasvdb::preset::load("steam-mug").unwrap();
                let m = mug.preset.vessel.as_ref().unwrap().loaded.clone().unwrap();
                let n = m.positions().len() as u32;
                let rev: Vec<Vec3> = m.positions().iter().rev().copied().collect();
                let tris = m.triangles().iter().map(|t| t.map(|v| n - 1 - v)).collect();
                inline.vessel = Some(Arc::new(TriangleMesh::new(rev, tris).unwrap()));
                (
                    "steam-mug".into(),
                    vec![Override::from_caller("grid.resolution", "48", "test")],
                )
            }
            // An obstacle of its own in the flow, from arrays.
            _ => {
                let ball = hostile_mesh(&mut rng, Vec3::new(0.0, 1.2, 0.0), 0.25, case == 7);
                inline.obstacles.push(InlineObstacle {
                    mesh: Arc::new(ball),
                    reach: Some((0.2, 0.05)),
                });
                (
                    "smoke-around-sphere".into(),
                    vec![Override::from_caller("grid.resolution", "40", "test")],
                )
            }
        };
        let loaded = load_with_meshes(&preset, &overrides, &inline).unwrap();
        let before = bake_like_blender(&loaded, frame, &dir);
        let saved_path = dir.join("kept").join("my gas.toml");
        let saved = save_preset(&loaded, &saved_path, &Default::default()).unwrap();
        assert_eq!(saved.preset, saved_path);
        assert_eq!(
            saved.meshes.len(),
            1,
            "case {case}: one mesh given as arrays"
        );
        assert!(saved.meshes[0].is_file());
        let text = std::fs::read_to_string(&saved_path).unwrap();
        assert!(text.contains("mesh_digest"), "case {case}:\n{text}");
        let from_file = bake_saved(&saved_path, frame, &dir).unwrap();
        assert_eq!(
            digest(&from_file),
            digest(&before),
            "case {case} ({preset}, frame {frame:?}): the saved preset's bake differs\n{text}"
        );
        assert_eq!(
            metadata(&from_file, "gasvdb:parameters"),
            metadata(&before, "gasvdb:parameters"),
            "case {case}"
        );
        assert_eq!(metadata(&from_file, "gasvdb:preset"), "my gas");
        // The file of arrays renders with its stored preset (no mesh file to find).
        let png = dir.join("look.png");
        let o = gasvdb()
            .args(["render", "--width", "24", "--height", "18", "--quiet", "-o"])
            .arg(&png)
            .arg(&before)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "case {case}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        cases += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(cases, 8);
}

#[test]
fn a_changed_mesh_file_is_refused_by_its_digest() {
    let dir = temp("changed");
    let file = dir.join("shaped.toml");
    std::fs::write(&file, SHAPED).unwrap();
    let mut rng = Drand48::seeded(7);
    let inline = InlineMeshes {
        shape: Some(Arc::new(hostile_mesh(&mut rng, Vec3::ZERO, 0.8, false))),
        ..InlineMeshes::default()
    };
    let loaded = load_with_meshes(file.to_str().unwrap(), &[], &inline).unwrap();
    let saved = dir.join("gas.toml");
    let s = save_preset(&loaded, &saved, &Default::default()).unwrap();
    assert_eq!(s.meshes, vec![dir.join("gas.shape.obj")]);
    bake_saved(&saved, None, &dir).expect("the saved preset bakes");
    // One vertex moved.
    let obj = std::fs::read_to_string(&s.meshes[0]).unwrap();
    let line = obj
        .lines()
        .find(|l| l.starts_with("v "))
        .unwrap()
        .to_string();
    let mut parts: Vec<String> = line.split(' ').map(String::from).collect();
    parts[1] = format!("{}", parts[1].parse::<f32>().unwrap() + 0.01);
    std::fs::write(&s.meshes[0], obj.replacen(&line, &parts.join(" "), 1)).unwrap();
    let e = bake_saved(&saved, None, &dir).unwrap_err();
    assert!(
        e.contains("shape.mesh_digest") && e.contains("changed since"),
        "{e}"
    );
    // Without the digest the mesh is taken as it is.
    let text = std::fs::read_to_string(&saved).unwrap();
    let unpinned: String = text
        .lines()
        .filter(|l| !l.starts_with("mesh_digest"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&saved, unpinned).unwrap();
    bake_saved(&saved, None, &dir).expect("unpinned, the changed mesh bakes");
    // A preset naming its mesh by digest only is refused with what to give.
    std::fs::write(
        &saved,
        SHAPED.replace(
            "kind = \"mesh\"",
            "kind = \"mesh\"\nmesh_digest = \"0123456789abcdef\"",
        ),
    )
    .unwrap();
    let e = bake_saved(&saved, None, &dir).unwrap_err();
    assert!(
        e.contains("shape.mesh") && e.contains("by digest only"),
        "{e}"
    );
    std::fs::write(
        &saved,
        SHAPED.replace(
            "kind = \"mesh\"",
            "kind = \"mesh\"\nmesh = \"gas.shape.obj\"\nmesh_digest = \"xyz\"",
        ),
    )
    .unwrap();
    let e = bake_saved(&saved, None, &dir).unwrap_err();
    assert!(e.contains("16 hex digits"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_save_never_overwrites_its_inputs() {
    let dir = temp("inputs");
    let file = dir.join("shaped.toml");
    std::fs::write(&file, SHAPED).unwrap();
    let mut rng = Drand48::seeded(3);
    let inline = InlineMeshes {
        shape: Some(Arc::new(hostile_mesh(&mut rng, Vec3::ZERO, 0.8, false))),
        ..InlineMeshes::default()
    };
    let loaded = load_with_meshes(file.to_str().unwrap(), &[], &inline).unwrap();
    let e = save_preset(&loaded, &file, &Default::default()).unwrap_err();
    assert!(e.to_string().contains("the preset"), "{e}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), SHAPED);
    // A saved file's mesh is an input of the preset loaded from it: saving it again under
    // the same name keeps that mesh where it is, named by its path.
    let saved = dir.join("gas.toml");
    save_preset(&loaded, &saved, &Default::default()).unwrap();
    let again = load_with_meshes(saved.to_str().unwrap(), &[], &InlineMeshes::default()).unwrap();
    let other = dir.join("gas2.toml");
    let s = save_preset(&again, &other, &Default::default()).unwrap();
    assert!(s.meshes.is_empty(), "{s:?}");
    let text = std::fs::read_to_string(&other).unwrap();
    assert!(
        text.contains(&dir.join("gas.shape.obj").to_string_lossy().into_owned()),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
