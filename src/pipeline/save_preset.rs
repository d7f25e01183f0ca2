//! A gas saved as a preset an artist keeps: the preset as loaded (every override merged,
//! Blender's keyed values at the frame saved) written as TOML, and each mesh given as
//! arrays written beside it as a Wavefront OBJ file the TOML names.
//!
//! `gasvdb bake` of the saved file bakes the gas the arrays baked, byte for byte in its
//! density's `gasvdb:digest`: a mesh is stored in a `.vdb` by its digest, not by where it
//! came from ([`crate::preset::ShapeSpec::mesh_digest`]), and [`TriangleMesh::to_obj`]
//! reads back as the same mesh. The saved TOML keeps each mesh's digest, so a mesh file
//! changed since is refused by name rather than baked unnoticed. A mesh read from a file
//! stays where it is, named by its absolute path; an embedded mesh by its name.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{JobError, check_output, check_outputs};
use crate::atomic_file::{self, WriteOptions};
use crate::geometry::TriangleMesh;
use crate::preset::LoadedPreset;

/// The files [`save_preset`] wrote.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SavedPreset {
    /// The preset file.
    pub preset: PathBuf,
    /// The mesh files beside it, one per mesh given as arrays.
    pub meshes: Vec<PathBuf>,
}

/// Writes `loaded` to `path` as a preset file, and each mesh it was given as arrays to
/// `STEM.shape.obj`, `STEM.vessel.obj` or `STEM.obstacle-K.obj` beside it (K counting the
/// `[flow]`'s obstacles from 1). Every file is staged, then all are committed, so a
/// failure leaves every target as it was; none may be an input of the preset.
pub fn save_preset(
    loaded: &LoadedPreset,
    path: &Path,
    write: &WriteOptions,
) -> Result<SavedPreset, JobError> {
    let mut preset = loaded.preset.clone();
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "gas".into());
    let dir = path.parent().unwrap_or(Path::new(""));
    // (file name, mesh) of each mesh given as arrays: loaded, from no file, not embedded.
    let mut meshes: Vec<(String, Arc<TriangleMesh>)> = Vec::new();
    let mut name = |what: String,
                    reference: &mut Option<String>,
                    file: &Option<PathBuf>,
                    loaded: &Option<Arc<TriangleMesh>>| {
        if let Some(m) = loaded {
            match (file, reference.is_some()) {
                (Some(f), _) => *reference = Some(f.to_string_lossy().into_owned()),
                (None, true) => {}
                (None, false) => {
                    let file = format!("{stem}.{what}.obj");
                    *reference = Some(file.clone());
                    meshes.push((file, m.clone()));
                }
            }
        }
    };
    if let Some(s) = &mut preset.shape {
        name("shape".into(), &mut s.mesh, &s.mesh_file, &s.loaded);
    }
    if let Some(v) = &mut preset.vessel {
        name("vessel".into(), &mut v.mesh, &v.mesh_file, &v.loaded);
    }
    for (i, o) in preset
        .flow
        .iter_mut()
        .flat_map(|f| &mut f.obstacles)
        .enumerate()
    {
        name(
            format!("obstacle-{}", i + 1),
            &mut o.mesh,
            &o.mesh_file,
            &o.loaded,
        );
    }
    let toml = preset
        .to_toml()
        .map_err(|e| JobError::Invalid(format!("the preset cannot be written: {e}")))?;
    let text = format!(
        "# A gas saved by gasvdb {} from `{}`. `gasvdb bake {}` bakes it; add Blender's\n# `--up z --no-shadows` and `--frames F` for the file Bake Frames writes at frame F.\n{toml}",
        env!("CARGO_PKG_VERSION"),
        loaded.name.replace('\n', " "),
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    );
    // (target, what it is, its bytes): the preset first, then each mesh.
    let mut outputs: Vec<(PathBuf, String, Vec<u8>)> =
        vec![(path.to_path_buf(), "the preset".into(), text.into_bytes())];
    for (file, mesh) in &meshes {
        outputs.push((
            dir.join(file),
            format!("the mesh file {file}"),
            mesh.to_obj().into_bytes(),
        ));
    }
    let named: Vec<(&Path, &str)> = outputs
        .iter()
        .map(|(p, w, _)| (p.as_path(), w.as_str()))
        .collect();
    check_outputs(&named, &loaded.input_files())?;
    for (p, _, _) in &outputs {
        check_output(p, write, false)?;
    }
    let failed = |p: &Path, e: std::io::Error| JobError::Output {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let mut staged = Vec::with_capacity(outputs.len());
    for (p, _, bytes) in &outputs {
        staged
            .push(atomic_file::stage(p, write, |w| w.write_all(bytes)).map_err(|e| failed(p, e))?);
    }
    for s in staged {
        let target = s.target().to_path_buf();
        s.commit().map_err(|e| failed(&target, e))?;
    }
    Ok(SavedPreset {
        preset: path.to_path_buf(),
        meshes: outputs[1..].iter().map(|(p, _, _)| p.clone()).collect(),
    })
}
