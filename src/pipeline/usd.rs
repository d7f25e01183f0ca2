//! A USD stage for a bake ([`crate::export::usd`]): the volume's fields pointing at the
//! `.vdb` files (time-sampled over the frames of a sequence), and the surfaces, lights and
//! camera of the preset stored in the first file, in the file's frame (`--up`, `--scale`).

use std::path::{Component, Path, PathBuf};

use glam::Vec3;
use serde::Serialize;

use super::sequence::FramePattern;
use super::{JobError, is_vdb};
use crate::atomic_file;
use crate::export::{UsdCamera, UsdField, UsdLight, UsdMesh, UsdStage, UsdVolume};
use crate::export::{prim_name, to_usda, unique_name};
use crate::geometry::FAR_PLANE;
use crate::nanovdb::{CLASS_FOG_VOLUME, CLASS_LEVEL_SET, CLASS_STAGGERED};
use crate::preset::{self, LightKind, Override};
use crate::scene::build;
use crate::schema::{self, DENSITY_GRID, META_SCALE, META_UP, SHADOW_PREFIX};
use crate::vdb::{self, MetaValue, VdbError};

/// Half the side of the square an infinite plane (the teacup's table) becomes.
pub const USD_PLANE_HALF_SIZE: f32 = 50.0;

/// What an export wrote.
#[derive(Clone, Debug, Serialize)]
pub struct UsdReport {
    /// The stage written.
    pub output: String,
    /// The `.vdb` files it points at, in time order.
    pub files: Vec<String>,
    /// Its fields (grid names).
    pub fields: Vec<String>,
    /// Meshes, lights and whether there is a camera.
    pub meshes: usize,
    /// Lights written.
    pub lights: usize,
    /// Whether the stage has a camera.
    pub camera: bool,
    /// What the user should know about the files read (a grid that fails its digest).
    pub warnings: Vec<String>,
}

/// The frames of `pattern` that are files on disk, in order: the names its run of `#`
/// gives, with any number of digits at least the run's length.
pub fn existing_frames(pattern: &FramePattern) -> Vec<u32> {
    let path = pattern.as_path();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (Some(start), Some(end)) = (name.find('#'), name.rfind('#')) else {
        return Vec::new();
    };
    let (prefix, suffix) = (&name[..start], &name[end + 1..]);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut frames: Vec<u32> = entries
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            let digits = n.strip_prefix(prefix)?.strip_suffix(suffix)?;
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            let frame: u32 = digits.parse().ok()?;
            (pattern.path(frame).file_name()? == e.file_name()).then_some(frame)
        })
        .collect();
    frames.sort_unstable();
    frames.dedup();
    frames
}

/// `target` relative to the folder `from` (both made absolute first), `./`-prefixed, with
/// `/` separators: what a stage in `from` writes for it.
pub fn relative_path(from: &Path, target: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (from, target) = (abs(from), abs(target));
    let a: Vec<Component> = from.components().collect();
    let b: Vec<Component> = target.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec![".".into()];
    parts.extend(std::iter::repeat_n("..".to_string(), a.len() - common));
    parts.extend(
        b[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

/// Refuses a stage name other than `NAME.usda`: gasvdb writes USD's text form only (a
/// `.usd` or `.usdc` of text would be read as the binary crate format and fail).
pub fn check_stage_name(output: &Path) -> Result<(), JobError> {
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("usda") {
        return Err(JobError::Output {
            path: output.to_path_buf(),
            message: "a stage must end in .usda: gasvdb writes USD's text form (usdcat converts it to .usdc)".into(),
        });
    }
    Ok(())
}

/// Writes the USD stage `output` for `input`: one of our `.vdb` files, or a sequence's
/// pattern (`smoke.####.vdb`: every frame on disk, `filePath` sampled at each frame
/// number). The preset stored in the first file gives the surfaces, lights, camera and
/// frames per second; the file's `gasvdb:up` and `gasvdb:scale` give the stage's up axis
/// and metres per unit (a unit is a metre before `--scale`). `overrides` apply to the
/// stored preset. The output is checked first and written atomically.
pub fn export_usd(
    input: &str,
    overrides: &[Override],
    output: &Path,
) -> Result<UsdReport, JobError> {
    let write = atomic_file::WriteOptions::default();
    check_stage_name(output)?;
    let pattern = FramePattern::new(input);
    let files: Vec<(Option<u32>, PathBuf)> = if pattern.has_frame_number() {
        let frames = existing_frames(&pattern);
        if frames.is_empty() {
            return Err(JobError::Invalid(format!(
                "no frame of `{input}` is on disk: bake the sequence first (`gasvdb bake PRESET --frames A-B -o {input}`)"
            )));
        }
        frames
            .into_iter()
            .map(|f| (Some(f), pattern.path(f)))
            .collect()
    } else if is_vdb(Path::new(input)) {
        vec![(None, PathBuf::from(input))]
    } else {
        return Err(JobError::Invalid(format!(
            "`{input}` is neither a .vdb file nor a sequence's name with a run of # (`smoke.####.vdb`): bake the preset first"
        )));
    };
    let inputs: Vec<(PathBuf, String)> = files
        .iter()
        .flat_map(|(_, f)| {
            [
                (f.clone(), "an input".to_string()),
                (
                    crate::schema::sidecar_path(f),
                    "an input's sidecar".to_string(),
                ),
            ]
        })
        .collect();
    super::check_outputs(&[(output, "the stage")], &inputs)?;
    atomic_file::prepare(output, &write).map_err(|e| JobError::Output {
        path: output.to_path_buf(),
        message: e.to_string(),
    })?;
    let first = &files[0].1;
    let read_error = |source: VdbError| JobError::Read {
        path: first.clone(),
        source,
    };
    let file = vdb::read_file(first).map_err(read_error)?;
    let gas = schema::read_gas_file(&file, DENSITY_GRID, 0).map_err(|source| JobError::Schema {
        path: first.clone(),
        source,
    })?;
    let density_meta = file.grid(&gas.grid_name).map(|g| g.metadata.clone());
    let meta_str = |key: &str| {
        density_meta
            .as_ref()
            .and_then(|m| m.get(key))
            .and_then(MetaValue::as_str)
            .map(str::to_string)
    };
    let z_up = meta_str(META_UP).as_deref() == Some("z");
    let scale = match density_meta.as_ref().and_then(|m| m.get(META_SCALE)) {
        Some(MetaValue::Float(s)) if s.is_finite() && *s > 0.0 => *s,
        _ => 1.0,
    };
    // A scene point in the file's frame: turned Z-up as the grid was, then scaled.
    let place = |p: Vec3| {
        let p = if z_up { Vec3::new(p.x, -p.z, p.y) } else { p };
        p * scale
    };
    let turn = |d: Vec3| if z_up { Vec3::new(d.x, -d.z, d.y) } else { d };
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut taken = vec!["Looks".to_string(), "camera".to_string()];
    let volume_name = unique_name("gas", &mut taken);
    let fields: Vec<UsdField> = file
        .grids
        .iter()
        .filter(|g| !g.name.starts_with(SHADOW_PREFIX))
        .filter_map(|g| {
            let (data_type, meta) = match (&g.grid, &g.vector) {
                (Some(grid), _) => ("float", &grid.metadata),
                (None, Some(v)) => ("float3", &v.metadata),
                _ => return None,
            };
            let class = match super::nanovdb::class_of(meta) {
                CLASS_FOG_VOLUME => "fogVolume",
                CLASS_LEVEL_SET => "levelSet",
                CLASS_STAGGERED => "staggered",
                _ => "unknown",
            };
            Some(UsdField {
                name: prim_name(&g.name),
                data_type,
                class,
                files: files
                    .iter()
                    .map(|(f, p)| (*f, relative_path(&dir, p)))
                    .collect(),
            })
        })
        .collect();
    let stored = match &gas.preset_toml {
        Some(text) => Some(preset::parse_stored("file", input, text, overrides)?.preset),
        None => None,
    };
    // The stored preset's surface meshes are read too: the stage must not replace one.
    if let Some(p) = &stored {
        super::check_outputs(
            &[(output, "the stage")],
            &preset::surface_mesh_files(&p.surfaces),
        )?;
    }
    let mut meshes = Vec::new();
    let mut lights = Vec::new();
    let mut camera = None;
    let mut fps = preset::DEFAULT_FPS;
    if let Some(p) = &stored {
        fps = p.animation.fps();
        for (i, s) in build::surfaces(&p.surfaces).list().iter().enumerate() {
            let m = crate::geometry::tessellate_with(s, USD_PLANE_HALF_SIZE.min(FAR_PLANE));
            meshes.push(UsdMesh {
                name: unique_name(&format!("surface_{i}"), &mut taken),
                points: m.positions.iter().map(|&q| place(q)).collect(),
                normals: m.normals.iter().map(|&n| turn(n)).collect(),
                triangles: m.triangles.clone(),
                color: s.material.color,
            });
        }
        for l in &p.lights {
            let rgb = Vec3::from(l.intensity);
            let peak = rgb.max_element();
            let color = if peak > 0.0 { rgb / peak } else { Vec3::ONE };
            let name = unique_name(&l.name, &mut taken);
            lights.push(match l.kind {
                LightKind::Sun => UsdLight::Distant {
                    name,
                    direction: turn(Vec3::from(l.direction.unwrap_or([0.0, -1.0, 0.0]))),
                    intensity: peak,
                    color,
                },
                LightKind::Point => UsdLight::Sphere {
                    name,
                    position: place(Vec3::from(l.position.unwrap_or([0.0; 3]))),
                    // A point light's intensity falls with the square of distance, which
                    // `--scale` stretches.
                    intensity: peak * scale * scale,
                    color,
                },
            });
        }
        let c = &p.camera;
        camera = Some(UsdCamera {
            position: place(Vec3::from(c.position)),
            look_at: place(Vec3::from(c.look_at)),
            up: turn(Vec3::from(c.up)),
            vertical_fov_deg: c.fov_deg,
            aspect: c.width as f32 / c.height.max(1) as f32,
        });
    }
    let frames = match (files.first(), files.last()) {
        (Some((Some(a), _)), Some((Some(b), _))) => Some((*a, *b, fps)),
        _ => None,
    };
    let stage = UsdStage {
        up_axis: if z_up { "Z" } else { "Y" },
        meters_per_unit: 1.0 / f64::from(scale),
        frames,
        volume: UsdVolume {
            name: volume_name,
            fields,
        },
        meshes,
        lights,
        camera,
    };
    let text = to_usda(&stage);
    atomic_file::write_atomic(output, text.as_bytes()).map_err(|source| JobError::Write {
        path: output.to_path_buf(),
        source: VdbError::Io {
            path: output.to_path_buf(),
            source,
        },
    })?;
    Ok(UsdReport {
        output: output.display().to_string(),
        files: files.iter().map(|(_, p)| p.display().to_string()).collect(),
        fields: stage.volume.fields.iter().map(|f| f.name.clone()).collect(),
        meshes: stage.meshes.len(),
        lights: stage.lights.len(),
        camera: stage.camera.is_some(),
        warnings: gas
            .warnings
            .iter()
            .map(|w| format!("{}: {w}", first.display()))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_walk_up_and_down() {
        assert_eq!(
            relative_path(Path::new("/a/b"), Path::new("/a/b/c.vdb")),
            "./c.vdb"
        );
        assert_eq!(
            relative_path(Path::new("/a/b"), Path::new("/a/d/c.vdb")),
            "./../d/c.vdb"
        );
    }

    #[test]
    fn existing_frames_are_found_by_their_number() {
        let d = std::env::temp_dir().join(format!("gasvdb-usd-frames-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        for n in [
            "s.0003.vdb",
            "s.0001.vdb",
            "s.12345.vdb",
            "s.01.vdb",
            "s.x.vdb",
            "t.0002.vdb",
        ] {
            std::fs::write(d.join(n), b"").unwrap();
        }
        let frames = existing_frames(&FramePattern::new(d.join("s.####.vdb")));
        assert_eq!(frames, vec![1, 3, 12345]);
        std::fs::remove_dir_all(&d).ok();
    }
}
