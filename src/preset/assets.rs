//! The meshes a preset refers to — `[shape]`'s, `[vessel]`'s, mesh obstacles' and mesh
//! surfaces' `mesh` —
//! resolved and loaded once, when the preset is.
//!
//! A reference is a path: an absolute one as it is; a relative one relative to the folder
//! of the preset's file, else one of the embedded meshes ([`EMBEDDED_MESHES`], which the
//! embedded presets use, so their text works as a file in `presets/` too). A file's path is
//! written back absolute, so the preset stored in a `.vdb` finds it again from anywhere.
//! Each mesh is checked before anything is baked ([`crate::geometry::read_obj`]); its digest
//! enters the bake's id ([`super::Preset::mesh_digests`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{Preset, SurfaceKind, View};
use crate::geometry::{Placement, SLICE_DEPTH, TriangleMesh, opening, parse_obj, read_obj_shared};

/// The embedded meshes: the name embedded presets use, and the OBJ text. Each is a file
/// under `presets/`; `tools/meshes/make_meshes.py` writes them.
pub const EMBEDDED_MESHES: &[(&str, &[u8])] = &[
    (
        "meshes/torus-knot.obj",
        include_bytes!("../../presets/meshes/torus-knot.obj"),
    ),
    (
        "meshes/mug.obj",
        include_bytes!("../../presets/meshes/mug.obj"),
    ),
];

/// Where relative mesh paths are looked up.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    /// The folder of the preset's file.
    Folder(PathBuf),
    /// No folder: an embedded preset, or preset text (a stored preset, Python's).
    None,
}

/// Which meshes a parse must load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Need {
    /// All: the preset will be baked.
    All,
    /// Only the surfaces': a stored preset read for its view (its density is baked
    /// already); a missing `[shape]` or `[vessel]` mesh is left unloaded.
    Surfaces,
}

/// Meshes given as arrays instead of files (the Python package, Blender's gas object).
#[derive(Clone, Debug, Default)]
pub struct InlineMeshes {
    /// The `[shape]`'s mesh.
    pub shape: Option<Arc<TriangleMesh>>,
    /// The `[vessel]`'s mesh.
    pub vessel: Option<Arc<TriangleMesh>>,
    /// The meshes of the `[flow]`'s mesh obstacles, in their order (the first to the first
    /// `type = "mesh"` obstacle, …), then any more as obstacles of their own
    /// ([`InlineObstacle`]).
    pub obstacles: Vec<InlineObstacle>,
}

/// A mesh obstacle given as arrays: its mesh (in the preset's world frame), and its
/// influence and band when it is not one of the preset's own.
#[derive(Clone, Debug)]
pub struct InlineObstacle {
    /// The mesh.
    pub mesh: Arc<TriangleMesh>,
    /// `d₀` and the tangent band (world units) of an obstacle the preset does not have.
    pub reach: Option<(f32, f32)>,
}

/// A failed load: the dotted key and why.
type Failure = (String, String);

/// The mesh `reference` names, loaded, and the reference to store (absolute for a file).
fn load(reference: &str, base: &Base) -> Result<(Arc<TriangleMesh>, String), String> {
    let path = Path::new(reference);
    let file = if path.is_absolute() {
        Some(path.to_path_buf())
    } else {
        match base {
            Base::Folder(dir) if dir.join(path).exists() => Some(dir.join(path)),
            _ if EMBEDDED_MESHES.iter().any(|(n, _)| *n == reference) => None,
            Base::Folder(dir) => Some(dir.join(path)),
            Base::None => Some(path.to_path_buf()),
        }
    };
    match file {
        None => {
            let bytes = EMBEDDED_MESHES
                .iter()
                .find(|(n, _)| *n == reference)
                .map(|(_, b)| *b)
                .unwrap_or_default();
            let key = crate::geometry::mesh_key(&[b"embedded", bytes]);
            let mesh = crate::geometry::shared_mesh(key, || parse_obj(bytes))
                .map_err(|e| format!("embedded mesh {reference}: {e}"))?;
            Ok((mesh, reference.to_string()))
        }
        Some(file) => {
            let file = std::path::absolute(&file).unwrap_or(file);
            let mesh = read_obj_shared(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            Ok((mesh, file.to_string_lossy().into_owned()))
        }
    }
}

/// How a model mesh (the `[shape]`'s, the `[vessel]`'s, a mesh obstacle's) is stored once
/// loaded: by its digest, the file it was read from kept aside as an input.
struct ByDigest<'a> {
    /// The `mesh_digest` key.
    digest: &'a mut Option<String>,
    /// The file read.
    file: &'a mut Option<PathBuf>,
}

/// Loads one reference into `slot`. A surface's (`by_digest` None) is rewritten as
/// [`load`] stores it, since a stored preset draws it again. A model mesh's is stored as
/// its digest ([`ByDigest`]) unless it is an embedded mesh, whose name says what it is:
/// the same triangles from a file or from arrays then store the same preset, and a stored
/// preset, read for its view, needs none of them. A `mesh_digest` given with a mesh must
/// be the mesh's.
fn load_into(
    key: &str,
    reference: &mut Option<String>,
    slot: &mut Option<Arc<TriangleMesh>>,
    inline: Option<&Arc<TriangleMesh>>,
    by_digest: Option<ByDigest<'_>>,
    base: &Base,
    required: bool,
) -> Result<(), Failure> {
    // A `mesh_digest` given must be the mesh's.
    let check = |mesh: &TriangleMesh, pinned: Option<&str>| match pinned {
        Some(p) if !p.eq_ignore_ascii_case(&mesh.digest()) => Err((
            key.replace(".mesh", ".mesh_digest"),
            format!(
                "the mesh given has the digest {}, not {p}: it changed since the preset was saved (remove `mesh_digest` to take it as it is)",
                mesh.digest()
            ),
        )),
        _ => Ok(()),
    };
    let keep = |mesh: &TriangleMesh, by: ByDigest<'_>, file: Option<PathBuf>| {
        check(mesh, by.digest.as_deref())?;
        *by.digest = Some(mesh.digest());
        *by.file = file;
        Ok::<(), Failure>(())
    };
    if let Some(mesh) = inline {
        // The arrays take the place of the file the preset names (fog-knot's knot, the
        // mug): the caller's mesh is the one meant.
        *reference = None;
        *slot = Some(mesh.clone());
        if let Some(by) = by_digest {
            keep(mesh, by, None)?;
        }
        return Ok(());
    }
    if let Some(mesh) = slot {
        // Arrays made into an obstacle of their own ([`InlineObstacle::reach`]).
        if let Some(by) = by_digest
            && reference.is_none()
        {
            keep(mesh, by, None)?;
        }
        return Ok(());
    }
    let Some(r) = reference.as_deref() else {
        return match by_digest.and_then(|b| b.digest.clone()) {
            // A stored preset's mesh, read for its view: the density is baked already (an
            // older file stored arrays as nothing at all).
            _ if !required => Ok(()),
            Some(d) => Err((
                key.to_string(),
                format!(
                    "the preset names its mesh by digest only ({d}: it was given as arrays or stored in a .vdb); give the mesh as `mesh`, the path of a Wavefront OBJ file, or as arrays"
                ),
            )),
            None => Err((
                key.to_string(),
                "a mesh needs `mesh`, the path of a Wavefront OBJ file".into(),
            )),
        };
    };
    match load(r, base) {
        Ok((mesh, stored)) => {
            let embedded = EMBEDDED_MESHES.iter().any(|(n, _)| *n == stored);
            match by_digest {
                Some(by) if !embedded => {
                    keep(&mesh, by, Some(PathBuf::from(&stored)))?;
                    *reference = None;
                }
                // An embedded mesh keeps its name (and a digest given, checked).
                Some(by) => {
                    check(&mesh, by.digest.as_deref())?;
                    *reference = Some(stored);
                }
                None => *reference = Some(stored),
            }
            *slot = Some(mesh);
            Ok(())
        }
        Err(message) if required => Err((key.to_string(), message)),
        Err(_) => Ok(()),
    }
}

impl Preset {
    /// Loads the meshes the preset refers to ([`Need`] says which must load).
    pub fn load_meshes(
        &mut self,
        base: &Base,
        need: Need,
        inline: &InlineMeshes,
    ) -> Result<(), Failure> {
        let model = need == Need::All;
        if let Some(s) = &mut self.shape {
            if s.kind == super::ShapeKind::Mesh {
                load_into(
                    "shape.mesh",
                    &mut s.mesh,
                    &mut s.loaded,
                    inline.shape.as_ref(),
                    Some(ByDigest {
                        digest: &mut s.mesh_digest,
                        file: &mut s.mesh_file,
                    }),
                    base,
                    model,
                )?;
            } else if inline.shape.is_some() {
                return Err((
                    "shape.kind".into(),
                    "a mesh is given as arrays, so the shape's kind must be \"mesh\"".into(),
                ));
            }
        } else if inline.shape.is_some() {
            return Err((
                "shape".into(),
                "a mesh is given as arrays but there is no [shape]".into(),
            ));
        }
        if let Some(v) = &mut self.vessel {
            if v.kind == super::VesselKind::Mesh {
                load_into(
                    "vessel.mesh",
                    &mut v.mesh,
                    &mut v.loaded,
                    inline.vessel.as_ref(),
                    Some(ByDigest {
                        digest: &mut v.mesh_digest,
                        file: &mut v.mesh_file,
                    }),
                    base,
                    model,
                )?;
                // The steam leaves through the opening: a mesh without one would leave
                // the steam where the model's own keys put it, unseen.
                if let Some(mesh) = &v.loaded {
                    let placement = Placement::new(
                        glam::Vec3::from(v.position),
                        glam::Vec3::from(v.rotation_deg),
                        v.scale,
                    );
                    if opening(mesh, &placement).is_none() {
                        return Err((
                            "vessel.mesh".into(),
                            format!(
                                "no opening found: the horizontal cut {:.0} % of its height below its top crosses no closed loop of faces (a vessel is a cup-like mesh open at its top, placed upright)",
                                SLICE_DEPTH * 100.0
                            ),
                        ));
                    }
                }
            }
        }
        self.load_obstacles(base, model, &inline.obstacles)?;
        load_surfaces(&mut self.surfaces, base)
    }

    /// Loads the mesh obstacles' meshes: the arrays given take the preset's own mesh
    /// obstacles' places in order; arrays with a reach of their own are added as obstacles
    /// (the `[flow]` must be there to carry the gas around them).
    fn load_obstacles(
        &mut self,
        base: &Base,
        required: bool,
        inline: &[InlineObstacle],
    ) -> Result<(), Failure> {
        let (own, added): (Vec<_>, Vec<_>) = inline.iter().partition(|o| o.reach.is_none());
        let Some(flow) = &mut self.flow else {
            return match inline.first() {
                Some(_) => Err((
                    "flow".into(),
                    "obstacles are given but there is no [flow] to carry the gas around them"
                        .into(),
                )),
                None => Ok(()),
            };
        };
        for o in &added {
            let (influence, surface) = o.reach.unwrap_or_default();
            flow.obstacles.push(crate::flow::ObstacleSpec::mesh(
                o.mesh.clone(),
                influence,
                surface,
            ));
        }
        if !added.is_empty() {
            // The preset was checked before these were added: their reach is checked here.
            flow.validate()
                .map_err(|e| (format!("flow.{}", e.key), e.message))?;
        }
        let mut given = own.iter();
        let mut meshes = 0;
        for (i, o) in flow.obstacles.iter_mut().enumerate() {
            if o.kind != crate::flow::ObstacleKind::Mesh {
                continue;
            }
            meshes += 1;
            let arrays = if o.loaded.is_none() {
                given.next().map(|g| &g.mesh)
            } else {
                None
            };
            load_into(
                &format!("flow.obstacle[{i}].mesh"),
                &mut o.mesh,
                &mut o.loaded,
                arrays,
                Some(ByDigest {
                    digest: &mut o.mesh_digest,
                    file: &mut o.mesh_file,
                }),
                base,
                required,
            )?;
        }
        if given.next().is_some() {
            return Err((
                "flow.obstacle".into(),
                format!(
                    "{} obstacle meshes are given as arrays but the [flow] has {meshes} mesh obstacles to take them",
                    own.len()
                ),
            ));
        }
        Ok(())
    }

    /// What is doubtful about the meshes that shape the gas (`[shape]`'s and `[vessel]`'s,
    /// [`TriangleMesh::doubts`]), one warning each, naming the key: a bake reports them.
    /// A vessel is open at its top by design, so only an inside-out one is reported.
    pub fn mesh_warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(m) = self.shape.as_ref().and_then(|s| s.loaded.as_ref()) {
            out.extend(m.doubts().into_iter().map(|d| format!("shape.mesh: {d}")));
        }
        for (i, o) in self.flow.iter().flat_map(|f| &f.obstacles).enumerate() {
            if let Some(m) = &o.loaded {
                out.extend(
                    m.doubts()
                        .into_iter()
                        .map(|d| format!("flow.obstacle[{i}].mesh: {d}")),
                );
            }
        }
        if let Some(m) = self.vessel.as_ref().and_then(|v| v.loaded.as_ref())
            && m.was_inside_out()
        {
            out.push(
                "vessel.mesh: its faces are wound inside out (seen from inside); it was turned outward".into(),
            );
        }
        out
    }

    /// The digests of the loaded meshes, one line each: what a bake's id adds to the
    /// preset's text, so that a changed mesh makes a different bake.
    pub fn mesh_digests(&self) -> String {
        let mut out = String::new();
        let mut add = |what: &str, m: &Option<Arc<TriangleMesh>>| {
            if let Some(m) = m {
                out.push_str(&format!("{what} {}\n", m.digest()));
            }
        };
        if let Some(s) = &self.shape {
            add("shape", &s.loaded);
        }
        if let Some(v) = &self.vessel {
            add("vessel", &v.loaded);
        }
        for (i, o) in self.flow.iter().flat_map(|f| &f.obstacles).enumerate() {
            add(&format!("flow.obstacle[{i}]"), &o.loaded);
        }
        for (i, s) in self.surfaces.iter().enumerate() {
            add(&format!("surface[{i}]"), &s.loaded);
        }
        out
    }
}

impl View {
    /// Loads the mesh surfaces' meshes.
    pub fn load_meshes(&mut self, base: &Base) -> Result<(), Failure> {
        load_surfaces(&mut self.surfaces, base)
    }
}

/// Loads every mesh surface's mesh (always required: they are drawn).
fn load_surfaces(surfaces: &mut [super::SurfaceSpec], base: &Base) -> Result<(), Failure> {
    for (i, s) in surfaces.iter_mut().enumerate() {
        if s.kind == SurfaceKind::Mesh {
            load_into(
                &format!("surface[{i}].mesh"),
                &mut s.mesh,
                &mut s.loaded,
                None,
                None,
                base,
                true,
            )?;
        }
    }
    Ok(())
}
