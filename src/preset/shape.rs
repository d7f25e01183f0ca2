//! The descriptions of solids a gas is shaped by: `[shape]`, the envelope any model's
//! density is multiplied by ([`crate::vdf::Envelope`]), and `[vessel]`, the cup the steam
//! rises from or the bowl a flame burns in ([`crate::geometry::opening`]). Both are placed like surfaces (`position`,
//! `rotation_deg`, `scale`); a mesh is a Wavefront OBJ file in the preset's world units, a
//! relative path relative to the preset's file (or one of the embedded meshes,
//! [`super::EMBEDDED_MESHES`]).
//!
//! ```toml
//! [shape]
//! kind = "mesh"              # or sphere, box, cylinder, torus with their sizes
//! mesh = "room.obj"
//! mode = "inside"            # or "shell" with thickness
//! falloff = 0.1              # world units of the ramp from the surface inward
//! turbulence = 0.05          # world units the turbulence moves the edge
//!
//! [vessel]                   # steam, the flame's soot, an [emission]'s flame
//! kind = "mesh"              # or "disk" with position and radius
//! mesh = "mug.obj"
//! spread = 1.5               # the source's radius over the opening's
//! ```

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::geometry::TriangleMesh;

/// The kind of a `[shape]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// A triangle mesh (`mesh`).
    Mesh,
    /// A ball of `radius`.
    Sphere,
    /// A box of `half_extents`.
    Box,
    /// A closed cylinder along y of `radius` and `height`, from its base.
    Cylinder,
    /// A torus ringing the y axis: `major_radius`, `minor_radius`.
    Torus,
}

/// Where the gas is relative to the `[shape]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeMode {
    /// The gas fills the solid.
    #[default]
    Inside,
    /// The gas is a layer within `thickness` of the surface, on either side.
    Shell,
}

/// `[shape]`: the envelope of the gas. Keys a kind does not use are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    /// The kind.
    pub kind: ShapeKind,
    /// Mesh: the OBJ file (relative to the preset's file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Mesh: the digest of the mesh ([`crate::geometry::TriangleMesh::digest`]). A preset
    /// stores it in place of the file's path or the arrays, so that the same triangles make
    /// the same stored preset (a `.vdb`'s digest) however they were given; given with a
    /// mesh, the mesh must have it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_digest: Option<String>,
    /// Mesh: the file it was read from (not stored: a job's inputs, [`crate::preset::LoadedPreset::input_files`]).
    #[serde(skip)]
    pub mesh_file: Option<std::path::PathBuf>,
    /// World position of the local origin.
    #[serde(default)]
    pub position: [f32; 3],
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotation_deg: [f32; 3],
    /// Uniform scale.
    #[serde(default = "one")]
    pub scale: f32,
    /// Sphere, cylinder: radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
    /// Box: half extents.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[f32; 3]>,
    /// Cylinder: height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f32>,
    /// Torus: ring radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub major_radius: Option<f32>,
    /// Torus: tube radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub minor_radius: Option<f32>,
    /// Inside or shell.
    #[serde(default)]
    pub mode: ShapeMode,
    /// World units over which the density ramps up from the edge.
    #[serde(default)]
    pub falloff: f32,
    /// Shell: half width of the layer, world units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f32>,
    /// World units by which the turbulence moves the edge, either way.
    #[serde(default)]
    pub turbulence: f32,
    /// The mesh, once loaded (from `mesh`, or given as arrays by the Python package).
    #[serde(skip)]
    pub loaded: Option<Arc<TriangleMesh>>,
}

impl ShapeSpec {
    /// A mesh shape filling the mesh, with a hard edge: what the Python package starts
    /// from when it is given a mesh and the preset has no `[shape]`.
    pub fn mesh(mesh: Arc<TriangleMesh>) -> Self {
        Self {
            kind: ShapeKind::Mesh,
            mesh: None,
            mesh_digest: None,
            mesh_file: None,
            position: [0.0; 3],
            rotation_deg: [0.0; 3],
            scale: 1.0,
            radius: None,
            half_extents: None,
            height: None,
            major_radius: None,
            minor_radius: None,
            mode: ShapeMode::Inside,
            falloff: 0.0,
            thickness: None,
            turbulence: 0.0,
            loaded: Some(mesh),
        }
    }

    /// The size keys this kind needs and those it may take, and the size keys set.
    pub(super) fn kind_keys(&self) -> (&'static [&'static str], Vec<&'static str>) {
        let required: &'static [&'static str] = match self.kind {
            ShapeKind::Mesh => &[],
            ShapeKind::Sphere => &["radius"],
            ShapeKind::Box => &["half_extents"],
            ShapeKind::Cylinder => &["radius", "height"],
            ShapeKind::Torus => &["major_radius", "minor_radius"],
        };
        let set = [
            (self.radius.is_some(), "radius"),
            (self.half_extents.is_some(), "half_extents"),
            (self.height.is_some(), "height"),
            (self.major_radius.is_some(), "major_radius"),
            (self.minor_radius.is_some(), "minor_radius"),
        ]
        .into_iter()
        .filter_map(|(s, n)| s.then_some(n))
        .collect();
        (required, set)
    }
}

/// The kind of a `[vessel]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VesselKind {
    /// A mesh whose opening is found by cutting it below its top.
    Mesh,
    /// A horizontal disk at `position` of `radius`: the opening itself.
    Disk,
}

/// `[vessel]`: what the steam rises from, or what a flame burns over. Its opening gives the
/// steam's, the flame model's and the `[emission]`'s `center` and, times `spread`, their
/// `radius`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSpec {
    /// The kind.
    pub kind: VesselKind,
    /// Mesh: the OBJ file (relative to the preset's file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Mesh: the digest of the mesh ([`crate::geometry::TriangleMesh::digest`]). A preset
    /// stores it in place of the file's path or the arrays, so that the same triangles make
    /// the same stored preset (a `.vdb`'s digest) however they were given; given with a
    /// mesh, the mesh must have it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_digest: Option<String>,
    /// Mesh: the file it was read from (not stored: a job's inputs, [`crate::preset::LoadedPreset::input_files`]).
    #[serde(skip)]
    pub mesh_file: Option<std::path::PathBuf>,
    /// World position of the local origin (a disk's centre).
    #[serde(default)]
    pub position: [f32; 3],
    /// Mesh: rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotation_deg: [f32; 3],
    /// Mesh: uniform scale.
    #[serde(default = "one")]
    pub scale: f32,
    /// Disk: radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
    /// The source's radius over the opening's (the teacup preset's 0.9 over its cup's 0.6;
    /// a flame that stays within its bowl wants 1 or less).
    #[serde(default = "spread")]
    pub spread: f32,
    /// The mesh, once loaded.
    #[serde(skip)]
    pub loaded: Option<Arc<TriangleMesh>>,
}

fn one() -> f32 {
    1.0
}

/// The steam's radius over the opening's by default.
pub const DEFAULT_SPREAD: f32 = 1.5;

fn spread() -> f32 {
    DEFAULT_SPREAD
}
