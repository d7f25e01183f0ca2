//! Presets: a gas model with its parameters, the object's placement in world and noise
//! space, and the scene around it (grid, lights, camera, render settings), as TOML.
//!
//! The chapter's figures are embedded in the binary (`presets/*.toml`, see [`EMBEDDED`]),
//! so they work from any directory; any other file is loaded by path. A bad preset gives a
//! [`PresetError`] that names the file, the line and column, and the key.
//!
//! ```toml
//! description = "Figure 7.3: steam rising from a teacup"
//!
//! [model.steam]          # one of basic_gas, patchy_fog, steam, smoke_column
//! exponent = 6.0         # the model's parameters; omitted ones take the chapter's values
//!
//! [object]
//! bounds_min = [-1.0, 0.0, -1.0]   # world box of the gas (density 0 outside)
//! bounds_max = [1.0, 2.0, 1.0]
//! noise_scale = [2.0, 2.0, 2.0]    # pnt = pnt_world * noise_scale + noise_translation
//! noise_translation = [3.0, 3.0, 3.0]
//!
//! [grid]
//! resolution = 128       # voxels along the longest axis of the bounds (or voxel_size)
//!
//! [[light]]
//! name = "key"
//! type = "sun"           # or "point" with position
//! direction = [-1.0, -1.0, -0.5]   # direction the light travels
//! intensity = [1.0, 1.0, 1.0]
//!
//! [camera]               # pinhole; the chapter's images are 640×480
//! position = [0.0, 1.0, 5.0]
//! look_at = [0.0, 0.8, 0.0]
//!
//! [[surface]]            # plane, disk, sphere, box, cylinder, torus, or the teacup group
//! type = "teacup"
//! position = [0.0, -0.63, 0.0]
//! radius = 0.6
//! height = 0.68
//!
//! [render]
//! extinction = 10.0      # τ, per world unit
//! albedo = 1.0
//! phase = [{ weight = 0.7, g = 0.6 }, { weight = 0.3, g = -0.2 }]   # HG lobes
//! ambient = [0.05, 0.05, 0.05]
//! shadow_tolerance = 0.001   # tables sized until 0.1 % accurate (or shadow_resolution = 64)
//! ```
//!
//! Every key of every section is documented on its struct below ([`Preset`], [`ObjectSpec`],
//! [`GridSpec`], [`LightSpec`], [`CameraSpec`], [`RenderSpec`], [`SurfaceSpec`]); each model's
//! parameters are the table in its file under `src/vdf/`.

mod assets;
mod document;
mod keys;
mod shape;
mod validate;

use std::fmt;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::{Deserialize, Serialize};

pub use assets::{Base, EMBEDDED_MESHES, InlineMeshes, InlineObstacle, Need};
pub use document::Override;
pub use keys::schema;
pub use shape::{DEFAULT_SPREAD, ShapeKind, ShapeMode, ShapeSpec, VesselKind, VesselSpec};
pub use validate::{Invalid, validate_view};

use crate::aabb::Aabb;
use crate::limits::{DEFAULT_RESOLUTION, DEFAULT_SHADOW_TOLERANCE, MAX_PRESET_BYTES};
use crate::vdf::ModelSpec;

/// The embedded presets: name and TOML text. Each file in `presets/` is one of these.
pub const EMBEDDED: &[(&str, &str)] = &[
    (
        "basic-gas-pow1",
        include_str!("../../presets/basic-gas-pow1.toml"),
    ),
    (
        "basic-gas-pow2",
        include_str!("../../presets/basic-gas-pow2.toml"),
    ),
    (
        "basic-gas-pow3",
        include_str!("../../presets/basic-gas-pow3.toml"),
    ),
    (
        "basic-gas-sine",
        include_str!("../../presets/basic-gas-sine.toml"),
    ),
    ("patchy-fog", include_str!("../../presets/patchy-fog.toml")),
    (
        "steam-plain",
        include_str!("../../presets/steam-plain.toml"),
    ),
    (
        "steam-spherical",
        include_str!("../../presets/steam-spherical.toml"),
    ),
    (
        "steam-teacup",
        include_str!("../../presets/steam-teacup.toml"),
    ),
    (
        "smoke-column",
        include_str!("../../presets/smoke-column.toml"),
    ),
    ("fog-knot", include_str!("../../presets/fog-knot.toml")),
    ("smoke-path", include_str!("../../presets/smoke-path.toml")),
    ("steam-mug", include_str!("../../presets/steam-mug.toml")),
    (
        "fire-column",
        include_str!("../../presets/fire-column.toml"),
    ),
    ("candle", include_str!("../../presets/candle.toml")),
    (
        "coloured-fog",
        include_str!("../../presets/coloured-fog.toml"),
    ),
    (
        "smoke-around-sphere",
        include_str!("../../presets/smoke-around-sphere.toml"),
    ),
    (
        "steam-under-shelf",
        include_str!("../../presets/steam-under-shelf.toml"),
    ),
];

/// The preset that commands use when none is named.
pub const DEFAULT_PRESET: &str = "steam-teacup";

/// A scene file: model, object, grid, lights, camera and render settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// One line saying what the preset shows.
    #[serde(default)]
    pub description: String,
    /// The gas model and its parameters (`[model.NAME]`).
    pub model: ModelSpec,
    /// Where the gas is, in world and noise space.
    pub object: ObjectSpec,
    /// The grid the gas is baked into.
    #[serde(default)]
    pub grid: GridSpec,
    /// The lights (`[[light]]`).
    #[serde(default, rename = "light")]
    pub lights: Vec<LightSpec>,
    /// The camera.
    #[serde(default)]
    pub camera: CameraSpec,
    /// Render settings of the volume marcher.
    #[serde(default)]
    pub render: RenderSpec,
    /// Solid surfaces composited with the gas (`[[surface]]`).
    #[serde(default, rename = "surface")]
    pub surfaces: Vec<SurfaceSpec>,
    /// How the gas moves in time (`[animation]`); a still needs none.
    #[serde(default, skip_serializing_if = "AnimationSpec::is_default")]
    pub animation: AnimationSpec,
    /// The envelope the model's density is multiplied by (`[shape]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<ShapeSpec>,
    /// What the steam rises from or a flame burns over (`[vessel]`: steam, the flame model,
    /// an `[emission]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vessel: Option<VesselSpec>,
    /// The flame and its temperature (`[emission]`, [`crate::emission::EmissionParams`]): the gas
    /// glows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emission: Option<crate::emission::EmissionParams>,
    /// The colour solid space (`[color]`, [`crate::color_space::ColorParams`]): the gas's scattering
    /// colour per voxel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<crate::color_space::ColorParams>,
    /// The flow that carries the gas (`[flow]`, [`crate::flow::FlowParams`]): a rise, curl
    /// noise and obstacles it goes around.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow: Option<crate::flow::FlowParams>,
}

/// Gas in motion (`[animation]`): frame `f` is at time `(f − 1) / fps`, so frame 1 is the
/// still. The motion itself is [`Motion`](crate::solid_space::Motion): the solid space
/// moves with `velocity` and its turbulence evolves at `evolution`; each model has its own
/// defaults ([`ModelSpec::default_motion`]).
///
/// | key | default | meaning |
/// |---|---|---|
/// | `fps` | 24 | frames per second |
/// | `frames` | `[1, 48]` | the first and last frame a sequence bakes by default |
/// | `velocity` | the model's | noise-space units per second the gas's features move (the smoke's `parms[7]` = 2 up) |
/// | `evolution` | the model's | noise-space units per second of the coarsest octave's drift relative to the flow |
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationSpec {
    /// Frames per second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fps: Option<f32>,
    /// First and last frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<[u32; 2]>,
    /// Noise-space velocity of the solid space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f32; 3]>,
    /// Evolution speed of the turbulence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evolution: Option<f32>,
}

/// Frames per second when `[animation]` gives none.
pub const DEFAULT_FPS: f32 = 24.0;
/// The frames a sequence bakes when neither `[animation]` nor the command line says.
pub const DEFAULT_FRAMES: [u32; 2] = [1, 48];

impl AnimationSpec {
    /// True when nothing is set (a still's preset).
    pub fn is_default(&self) -> bool {
        *self == AnimationSpec::default()
    }

    /// Frames per second.
    pub fn fps(&self) -> f32 {
        self.fps.unwrap_or(DEFAULT_FPS)
    }

    /// The default frame range.
    pub fn frames(&self) -> [u32; 2] {
        self.frames.unwrap_or(DEFAULT_FRAMES)
    }

    /// Seconds from frame 1 to frame `frame`.
    pub fn time_of(&self, frame: u32) -> f32 {
        (frame.max(1) - 1) as f32 / self.fps()
    }
}

/// What surrounds a gas, without the gas: lights, camera, render settings and surfaces.
/// A `.vdb` file without a gasvdb preset is rendered with one of these.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct View {
    /// The lights (`[[light]]`).
    #[serde(default, rename = "light")]
    pub lights: Vec<LightSpec>,
    /// The camera.
    #[serde(default)]
    pub camera: CameraSpec,
    /// Render settings.
    #[serde(default)]
    pub render: RenderSpec,
    /// Surfaces (`[[surface]]`).
    #[serde(default, rename = "surface")]
    pub surfaces: Vec<SurfaceSpec>,
}

/// The kind of a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// The plane y = 0 (local), infinite or `size` = [x, z] extents.
    Plane,
    /// A disk in y = 0 of `radius`, with an optional hole of `inner_radius`.
    Disk,
    /// A sphere of `radius`.
    Sphere,
    /// A box of `half_extents`.
    Box,
    /// A cylinder along y of `radius` and `height`, `capped` or open.
    Cylinder,
    /// A torus ringing the y axis: `major_radius`, `minor_radius`.
    Torus,
    /// A teacup on a saucer (and by default a table): cup `radius`, `height`, `wall`.
    Teacup,
    /// A triangle mesh from a Wavefront OBJ file (`mesh`).
    Mesh,
}

/// A surface (`[[surface]]`): a primitive or the teacup group, placed and shaded. Keys a
/// kind does not use are reported as errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// The kind.
    #[serde(rename = "type")]
    pub kind: SurfaceKind,
    /// World position of the local origin (for a teacup: the centre of the cup's base).
    #[serde(default)]
    pub position: [f32; 3],
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotation_deg: [f32; 3],
    /// Uniform scale.
    #[serde(default = "one")]
    pub scale: f32,
    /// Diffuse colour, linear RGB.
    #[serde(default = "grey")]
    pub color: [f32; 3],
    /// Strength of a Blinn-Phong highlight.
    #[serde(default)]
    pub specular: f32,
    /// Blinn-Phong exponent.
    #[serde(default = "shininess")]
    pub shininess: f32,
    /// Plane: half extents [x, z] (omit for an infinite plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f32; 2]>,
    /// Disk, sphere, cylinder, teacup: radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
    /// Disk: radius of the hole.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_radius: Option<f32>,
    /// Box: half extents.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[f32; 3]>,
    /// Cylinder, teacup: height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f32>,
    /// Cylinder: closed ends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capped: Option<bool>,
    /// Torus: ring radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub major_radius: Option<f32>,
    /// Torus: tube radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub minor_radius: Option<f32>,
    /// Teacup: wall thickness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<f32>,
    /// Teacup: height of the tea's surface above the cup's base.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tea_level: Option<f32>,
    /// Teacup: colour of the tea.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tea_color: Option<[f32; 3]>,
    /// Teacup: radius of the saucer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saucer_radius: Option<f32>,
    /// Teacup: colour of the table plane; omit the table with `table = false`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_color: Option<[f32; 3]>,
    /// Teacup: whether a table plane carries the saucer (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<bool>,
    /// Mesh: the OBJ file (relative to the preset's file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Mesh: the mesh, once loaded.
    #[serde(skip)]
    pub loaded: Option<std::sync::Arc<crate::geometry::TriangleMesh>>,
}

fn one() -> f32 {
    1.0
}

fn grey() -> [f32; 3] {
    [0.8; 3]
}

fn shininess() -> f32 {
    32.0
}

/// The gas object: world bounds and the noise-space transform (the chapter's solid space).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Lowest world corner of the gas's box.
    pub bounds_min: [f32; 3],
    /// Highest world corner of the gas's box.
    pub bounds_max: [f32; 3],
    /// Noise-space units per world unit, per axis.
    #[serde(default = "ones")]
    pub noise_scale: [f32; 3],
    /// Added to the scaled point.
    #[serde(default)]
    pub noise_translation: [f32; 3],
    /// Turbulence pixel size in noise space; by default one voxel of the grid in noise space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel_size: Option<f32>,
    /// `srand48` seed of the noise lattice; by default the book's unseeded lattice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_seed: Option<i64>,
}

fn ones() -> [f32; 3] {
    [1.0; 3]
}

/// Grid resolution: at most one of the two keys.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Voxels along the longest axis of the object's bounds (default 128).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<u32>,
    /// World size of a voxel (cubic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voxel_size: Option<f32>,
}

/// The kind of a light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    /// A light at infinity: parallel rays along `direction`, irradiance `intensity`.
    Sun,
    /// A light at `position`, intensity falling off as 1/r².
    Point,
}

/// A light (`[[light]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    /// Unique name (shadow grids are named after it).
    pub name: String,
    /// `"sun"` or `"point"`.
    #[serde(rename = "type")]
    pub kind: LightKind,
    /// For suns: the direction the light travels (from the light into the scene).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f32; 3]>,
    /// For point lights: the world position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f32; 3]>,
    /// RGB intensity (irradiance for a sun).
    #[serde(default = "ones")]
    pub intensity: [f32; 3],
}

/// A pinhole camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Eye position.
    pub position: [f32; 3],
    /// The point looked at.
    pub look_at: [f32; 3],
    /// Up direction.
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
    /// Image width in pixels (the chapter's images are 640 wide).
    pub width: u32,
    /// Image height in pixels (480).
    pub height: u32,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            position: [0.0, 0.0, 5.0],
            look_at: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            fov_deg: 40.0,
            width: 640,
            height: 480,
        }
    }
}

/// One Henyey-Greenstein lobe of the phase function: `weight · HG(g)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseLobe {
    /// Weight of the lobe; the weights of all lobes sum to 1.
    pub weight: f32,
    /// Asymmetry in (−1, 1): > 0 scatters forward.
    pub g: f32,
}

/// Settings of the volume marcher (the chapter's low-albedo illumination model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSpec {
    /// τ, the extinction per world unit per unit density.
    pub extinction: f32,
    /// Scattering albedo `a` in [0, 1]; the chapter's formula is the case `a·τ = 1`.
    pub albedo: f32,
    /// Phase function: a weighted sum of Henyey-Greenstein lobes (Blinn 1982).
    pub phase: Vec<PhaseLobe>,
    /// Ambient RGB for higher-order scattering.
    pub ambient: [f32; 3],
    /// Background RGB.
    pub background: [f32; 3],
    /// Atmospheric attenuation of the background per world unit of the distance to where
    /// the ray leaves the gas (0: none).
    pub background_attenuation: f32,
    /// Samples per pixel.
    pub spp: u32,
    /// Ray-march step in world units; by default one voxel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f32>,
    /// Step of traced shadow rays in world units; by default the march step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_step: Option<f32>,
    /// Tracing stops below this transmittance (the chapter's 0.01).
    pub min_transmittance: f32,
    /// Shadow-table points per axis (the chapter uses 32³ or 64³). Unset (the default):
    /// each light's table is sized by accuracy, from 64 to 256 points per axis, until its
    /// error is under `shadow_tolerance` ([`crate::shadow::sizing`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_resolution: Option<u32>,
    /// Largest relative error of a table sized by accuracy: of the density-weighted
    /// transmittance toward its light, against shadow rays (0.001 = 0.1 %).
    pub shadow_tolerance: f32,
    /// Exposure of the PNG in stops (the image's scale by `2^exposure` before the sRGB
    /// encoding; the EXR is written unscaled).
    pub exposure: f32,
    /// Volume bounces after the first scattering (Cycles' volume bounces; Mitsuba's
    /// `max_depth` is this + 2): 0, the default, is the chapter's single scattering.
    #[serde(skip_serializing_if = "is_zero")]
    pub bounces: u32,
}

/// True for 0 (a default left out of a written preset, so that presets without it keep
/// their text).
fn is_zero(n: &u32) -> bool {
    *n == 0
}

impl Default for RenderSpec {
    fn default() -> Self {
        Self {
            extinction: 10.0,
            albedo: 1.0,
            phase: vec![PhaseLobe {
                weight: 1.0,
                g: 0.0,
            }],
            ambient: [0.0; 3],
            background: [0.0; 3],
            background_attenuation: 0.0,
            spp: 1,
            step: None,
            shadow_step: None,
            min_transmittance: 0.01,
            shadow_resolution: None,
            shadow_tolerance: DEFAULT_SHADOW_TOLERANCE,
            exposure: 0.0,
            bounces: 0,
        }
    }
}

/// Why a preset could not be used.
#[derive(Debug, thiserror::Error)]
pub enum PresetError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Neither an embedded name nor a file.
    #[error("unknown preset `{name}` (no such file either); {suggestion}embedded presets: {known}")]
    Unknown {
        /// What was asked for.
        name: String,
        /// `did you mean `NAME`? ` for a near miss, else empty.
        suggestion: String,
        /// The embedded names, comma separated.
        known: String,
    },
    /// A description could not be written as TOML.
    #[error("cannot write the preset as TOML: {0}")]
    Serialize(String),
    /// The TOML is malformed, or a key is unknown, of the wrong type, missing or out of range.
    #[error("{0}")]
    Invalid(Box<InvalidPreset>),
}

/// Where and why a preset is invalid.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidPreset {
    /// The file's path, or `preset NAME` for an embedded one.
    pub origin: String,
    /// 1-based line and column, where known.
    pub position: Option<(usize, usize)>,
    /// The key, as a dotted path (`model.steam.exponent`), where known.
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for InvalidPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some((line, column)) = self.position {
            write!(f, ":{line}:{column}")?;
        }
        if let Some(key) = &self.key {
            write!(f, ": key `{key}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// A preset together with where it came from.
#[derive(Clone, Debug)]
pub struct LoadedPreset {
    /// The preset's name: the embedded name, or the file's stem.
    pub name: String,
    /// The file's path, or `preset NAME` for an embedded one.
    pub origin: String,
    /// The TOML text.
    pub source: String,
    /// The parsed and validated preset.
    pub preset: Preset,
    /// The preset's file, when it was read from one.
    pub file: Option<PathBuf>,
}

impl LoadedPreset {
    /// The files a job of this preset reads, each with what it is: the preset's file and
    /// the meshes of `[shape]`, `[vessel]`, mesh obstacles and mesh surfaces (what no output
    /// may be).
    pub fn input_files(&self) -> Vec<(PathBuf, String)> {
        let mut out: Vec<(PathBuf, String)> = self
            .file
            .iter()
            .map(|f| (f.clone(), "the preset".to_string()))
            .collect();
        let p = &self.preset;
        let mut mesh = |what: String, file: Option<&PathBuf>| {
            if let Some(f) = file {
                out.push((f.clone(), what));
            }
        };
        if let Some(s) = &p.shape {
            mesh("the [shape] mesh".into(), s.mesh_file.as_ref());
        }
        if let Some(v) = &p.vessel {
            mesh("the [vessel] mesh".into(), v.mesh_file.as_ref());
        }
        for (i, o) in p.flow.iter().flat_map(|f| &f.obstacles).enumerate() {
            mesh(format!("flow.obstacle[{i}]'s mesh"), o.mesh_file.as_ref());
        }
        out.extend(surface_mesh_files(&p.surfaces));
        out
    }
}

/// The mesh files `surfaces` read (their references are absolute once loaded; embedded
/// meshes are no files), each named for the command's output checks.
pub fn surface_mesh_files(surfaces: &[SurfaceSpec]) -> Vec<(PathBuf, String)> {
    surfaces
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let r = s.mesh.as_ref()?;
            Path::new(r)
                .is_absolute()
                .then(|| (PathBuf::from(r), format!("surface[{i}]'s mesh")))
        })
        .collect()
}

/// The embedded preset called `name`, if there is one.
pub fn embedded(name: &str) -> Option<&'static str> {
    EMBEDDED.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The embedded preset whose name is nearest `name` (by edit distance), if one is near.
pub fn nearest_embedded(name: &str) -> Option<&'static str> {
    EMBEDDED
        .iter()
        .map(|(n, _)| (edit_distance(name, n), *n))
        .filter(|(d, n)| *d <= (n.len() / 3).max(2))
        .min()
        .map(|(_, n)| n)
}

/// Levenshtein distance between two strings, by characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Loads a preset by embedded name, or else by path.
pub fn load(name_or_path: &str) -> Result<LoadedPreset, PresetError> {
    load_with(name_or_path, &[])
}

/// Loads a preset by embedded name, or else by path, with command-line values merged in
/// before validation.
pub fn load_with(name_or_path: &str, overrides: &[Override]) -> Result<LoadedPreset, PresetError> {
    load_with_meshes(name_or_path, overrides, &InlineMeshes::default())
}

/// [`load_with`], with meshes given as arrays for the `[shape]` or the `[vessel]` (the
/// Python package's and Blender's way of passing an object's mesh).
pub fn load_with_meshes(
    name_or_path: &str,
    overrides: &[Override],
    inline: &InlineMeshes,
) -> Result<LoadedPreset, PresetError> {
    if let Some(source) = embedded(name_or_path) {
        let origin = format!("preset {name_or_path}");
        let how = Loading {
            base: Base::None,
            need: Need::All,
            inline,
        };
        return parse_full(name_or_path, &origin, source, overrides, &how);
    }
    let path = Path::new(name_or_path);
    if !path.exists() && !name_or_path.contains(['/', '\\']) && !name_or_path.ends_with(".toml") {
        return Err(PresetError::Unknown {
            name: name_or_path.to_string(),
            suggestion: nearest_embedded(name_or_path)
                .map(|n| format!("did you mean `{n}`? "))
                .unwrap_or_default(),
            known: EMBEDDED
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    load_file_inline(path, overrides, inline)
}

/// Loads a preset file with command-line values merged in before validation; its meshes'
/// relative paths are relative to its folder.
pub fn load_file_with(path: &Path, overrides: &[Override]) -> Result<LoadedPreset, PresetError> {
    load_file_inline(path, overrides, &InlineMeshes::default())
}

fn load_file_inline(
    path: &Path,
    overrides: &[Override],
    inline: &InlineMeshes,
) -> Result<LoadedPreset, PresetError> {
    let origin = path.display().to_string();
    let bytes =
        crate::input::read_limited(path, MAX_PRESET_BYTES, "a preset").map_err(|source| {
            PresetError::Io {
                path: path.to_path_buf(),
                source,
            }
        })?;
    let source = String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(e.as_bytes());
        let byte = e.as_bytes()[offset];
        PresetError::Invalid(Box::new(InvalidPreset {
            origin: origin.clone(),
            position: Some(document::line_column(&text, offset)),
            key: None,
            message: format!("expected UTF-8 text, found byte {byte:#04x} at byte offset {offset}"),
        }))
    })?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "preset".to_string());
    let folder = path
        .parent()
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .unwrap_or(Path::new("."));
    let how = Loading {
        base: Base::Folder(std::path::absolute(folder).unwrap_or(folder.to_path_buf())),
        need: Need::All,
        inline,
    };
    let mut loaded = parse_full(&name, &origin, &source, overrides, &how)?;
    loaded.file = Some(std::path::absolute(path).unwrap_or(path.to_path_buf()));
    Ok(loaded)
}

/// How a parse loads the preset's meshes.
struct Loading<'a> {
    base: Base,
    need: Need,
    inline: &'a InlineMeshes,
}

/// Parses and validates preset text; `origin` names it in errors.
pub fn parse(name: &str, origin: &str, source: &str) -> Result<LoadedPreset, PresetError> {
    parse_with(name, origin, source, &[])
}

/// Parses preset text, merges `overrides` in and validates the result: an error in a key
/// of the text names the file, line and column; an error in a key the command line set
/// names the option.
pub fn parse_with(
    name: &str,
    origin: &str,
    source: &str,
    overrides: &[Override],
) -> Result<LoadedPreset, PresetError> {
    parse_text(name, origin, source, overrides, Need::All)
}

/// [`parse_with`] for a preset stored in a `.vdb` file, read for what surrounds its baked
/// density: the surfaces' meshes must load, the `[shape]`'s and `[vessel]`'s may be gone.
pub fn parse_stored(
    name: &str,
    origin: &str,
    source: &str,
    overrides: &[Override],
) -> Result<LoadedPreset, PresetError> {
    parse_text(name, origin, source, overrides, Need::Surfaces)
}

/// Preset text (no folder of its own) loading the meshes `need` says.
fn parse_text(
    name: &str,
    origin: &str,
    source: &str,
    overrides: &[Override],
    need: Need,
) -> Result<LoadedPreset, PresetError> {
    let how = Loading {
        base: Base::None,
        need,
        inline: &InlineMeshes::default(),
    };
    parse_full(name, origin, source, overrides, &how)
}

fn parse_full(
    name: &str,
    origin: &str,
    source: &str,
    overrides: &[Override],
    how: &Loading,
) -> Result<LoadedPreset, PresetError> {
    let check = |p: &mut Preset| {
        p.validate()?;
        p.load_meshes(&how.base, how.need, how.inline)
    };
    let (preset, source) = parse_merged(origin, source, overrides, &check)?;
    Ok(LoadedPreset {
        name: name.to_string(),
        origin: origin.to_string(),
        source,
        preset,
        file: None,
    })
}

impl View {
    /// The view serialised, `overrides` merged in, and validated again: how a scene made
    /// for a file without a preset takes command-line values.
    pub fn with_overrides(
        &self,
        origin: &str,
        overrides: &[Override],
    ) -> Result<View, PresetError> {
        let text = toml::to_string(self).map_err(|e| PresetError::Serialize(e.to_string()))?;
        let check = |v: &mut View| {
            v.validate()?;
            v.load_meshes(&Base::None)
        };
        Ok(parse_merged(origin, &text, overrides, &check)?.0)
    }
}

/// Parses `source` as a `T`, merges `overrides`, validates; returns the value and the
/// merged text.
fn parse_merged<T: serde::de::DeserializeOwned + Serialize>(
    origin: &str,
    source: &str,
    overrides: &[Override],
    validate: &dyn Fn(&mut T) -> Result<(), validate::Invalid>,
) -> Result<(T, String), PresetError> {
    // The text alone first: its errors carry its own lines and columns, except in keys
    // that the command line replaces.
    match parse_document(origin, source, validate) {
        Ok(t) if overrides.is_empty() => return Ok((t, source.to_string())),
        Err(e) if overrides.is_empty() => return Err(e),
        Err(PresetError::Invalid(e))
            if !e
                .key
                .as_deref()
                .is_some_and(|k| overrides.iter().any(|o| o.covers(k))) =>
        {
            return Err(PresetError::Invalid(e));
        }
        _ => {}
    }
    let from_command_line = |o: &Override, key: Option<String>, message: String| {
        PresetError::Invalid(Box::new(InvalidPreset {
            origin: format!("{} `{}`", o.source, o.flag),
            position: None,
            key: key.or_else(|| Some(o.key.clone())),
            message,
        }))
    };
    let merged = document::merge(source, overrides)
        .map_err(|(o, message)| from_command_line(&o, None, message))?;
    let merged_origin = format!("{origin} with the values given");
    match parse_document(&merged_origin, &merged, validate) {
        Ok(t) => Ok((t, merged)),
        Err(PresetError::Invalid(e)) => {
            let culprit = e
                .key
                .as_deref()
                .and_then(|k| overrides.iter().rev().find(|o| o.covers(k)));
            Err(match culprit {
                Some(o) => from_command_line(o, e.key.clone(), e.message.clone()),
                None => PresetError::Invalid(Box::new(InvalidPreset {
                    position: None,
                    ..*e
                })),
            })
        }
        Err(e) => Err(e),
    }
}

/// Parses and validates one document.
/// The sections a preset has at most one table of.
const SINGLE_SECTIONS: [&str; 10] = [
    "model",
    "object",
    "grid",
    "animation",
    "render",
    "camera",
    "shape",
    "vessel",
    "emission",
    "color",
];
/// The sections a preset holds a list of (`[[light]]`, `[[surface]]`).
const LIST_SECTIONS: [&str; 2] = ["light", "surface"];

fn parse_document<T: serde::de::DeserializeOwned + Serialize>(
    origin: &str,
    source: &str,
    validate: &dyn Fn(&mut T) -> Result<(), validate::Invalid>,
) -> Result<T, PresetError> {
    use document::{entries, key_at, line_column, plain};
    let invalid = |position, key, message: String| {
        PresetError::Invalid(Box::new(InvalidPreset {
            origin: origin.to_string(),
            position,
            key,
            message,
        }))
    };
    // Syntax first: the span index below needs a well-formed document.
    let document = toml_edit::Document::parse(source).map_err(|e| {
        let position = e.span().map(|s| line_column(source, s.start));
        let message = e.message().trim().to_string();
        // A key given twice: the parser's span covers it, so the message names it.
        let twice = e
            .span()
            .filter(|_| message == "duplicate key")
            .and_then(|s| source.get(s))
            .map(|k| k.trim().trim_matches('"').to_string())
            .filter(|k| !k.is_empty() && !k.contains('\n'));
        match twice {
            Some(k) => invalid(
                position,
                Some(k.clone()),
                "given twice in its table: keep one".to_string(),
            ),
            None => invalid(position, None, message),
        }
    })?;
    let entries = entries(&document);
    // A section written in the other form (`[[emission]]` for the one `[emission]`, a
    // `[light]` table for the list `[[light]]`) is said as such, before serde reads it as
    // some field of the wrong type.
    for (name, item) in document.as_table().iter() {
        let is_array = item.is_array_of_tables() || item.as_array().is_some();
        let position = document
            .as_table()
            .key(name)
            .and_then(|k| k.span())
            .map(|s| line_column(source, s.start));
        if SINGLE_SECTIONS.contains(&name) && is_array {
            return Err(invalid(
                position,
                Some(name.to_string()),
                format!(
                    "`[[{name}]]` is a list of tables, and a preset has one `[{name}]` table: write `[{name}]`"
                ),
            ));
        }
        if LIST_SECTIONS.contains(&name) && item.is_table() {
            return Err(invalid(
                position,
                Some(name.to_string()),
                format!(
                    "`[{name}]` is one table, and a preset's {name}s are a list: write `[[{name}]]` for each"
                ),
            ));
        }
    }
    let mut value: T = toml::from_str(source).map_err(|e| {
        let span = e.span();
        let position = span.as_ref().map(|s| line_column(source, s.start));
        let key = span.and_then(|s| key_at(&entries, s.start));
        let message = plain(e.message(), key.as_deref());
        invalid(position, key, message)
    })?;
    // serde reads a fixed-length array's first elements and ignores the rest: an array of
    // the document that the value read holds at another length is refused.
    if let Some((path, expected, found)) = toml::from_str::<toml::Value>(source)
        .ok()
        .zip(toml::Value::try_from(&value).ok())
        .and_then(|(doc, read)| array_length_mismatch(&doc, &read, ""))
    {
        let position = entries
            .iter()
            .find(|e| e.path == path)
            .and_then(|e| e.value_span.as_ref())
            .map(|s| line_column(source, s.start));
        return Err(invalid(
            position,
            Some(path),
            format!("expected an array of {expected} elements, found {found}"),
        ));
    }
    // Every number must be a finite 32-bit float: TOML's are 64-bit.
    if let Some(e) = entries.iter().find(|e| {
        e.float
            .is_some_and(|f| !(f.is_finite() && f.abs() <= f32::MAX as f64))
    }) {
        let position = e.value_span.as_ref().map(|s| line_column(source, s.start));
        return Err(invalid(
            position,
            Some(e.path.clone()),
            format!(
                "expected a finite number within ±{:e} (32 bits), found {:e}",
                f32::MAX,
                e.float.unwrap_or_default()
            ),
        ));
    }
    validate(&mut value).map_err(|(key, message)| {
        let position = entries
            .iter()
            .find(|e| e.path == key)
            .or_else(|| {
                entries
                    .iter()
                    .filter(|e| key.starts_with(&e.path))
                    .max_by_key(|e| e.path.len())
            })
            .and_then(|e| e.value_span.as_ref().or(e.key_span.as_ref()))
            .map(|s| line_column(source, s.start));
        invalid(position, Some(key), message)
    })?;
    Ok(value)
}

/// The first array of `doc` (the document as written) whose counterpart in `read` (the
/// value serde read, serialised again) has another length: its dotted path, the length
/// read and the length written. Keys `read` lacks are skipped.
fn array_length_mismatch(
    doc: &toml::Value,
    read: &toml::Value,
    path: &str,
) -> Option<(String, usize, usize)> {
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match (doc, read) {
        (toml::Value::Table(d), toml::Value::Table(r)) => d.iter().find_map(|(k, v)| {
            r.get(k)
                .and_then(|rv| array_length_mismatch(v, rv, &join(k)))
        }),
        (toml::Value::Array(d), toml::Value::Array(r)) => {
            if d.len() != r.len() {
                return Some((path.to_string(), r.len(), d.len()));
            }
            d.iter()
                .zip(r)
                .enumerate()
                .find_map(|(i, (dv, rv))| array_length_mismatch(dv, rv, &format!("{path}[{i}]")))
        }
        _ => None,
    }
}

/// How one frame of a preset is sampled: the grid's voxel, the turbulence's pixel and the
/// time on `[animation]`'s time line. Every bake, render and preview of a frame derives its
/// numbers here ([`Preset::sampling`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// The frame (`None`: the still, which frame 1 equals value for value).
    pub frame: Option<u32>,
    /// World size of a (cubic) voxel.
    pub voxel_size: f32,
    /// The turbulence pixel size in noise space.
    pub pixel_size: f32,
    /// Seconds since frame 1: `(frame − 1) / fps`.
    pub time: f32,
}

impl Preset {
    /// The object's world bounds.
    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            Vec3::from(self.object.bounds_min),
            Vec3::from(self.object.bounds_max),
        )
    }

    /// World size of a voxel: `grid.voxel_size`, or the longest axis of the bounds over
    /// `grid.resolution` (default [`DEFAULT_RESOLUTION`]).
    pub fn voxel_size(&self) -> f32 {
        match (self.grid.voxel_size, self.grid.resolution) {
            (Some(v), _) => v,
            (None, r) => {
                self.bounds().size().max_element() / r.unwrap_or(DEFAULT_RESOLUTION) as f32
            }
        }
    }

    /// The turbulence pixel size for voxels of `voxel_size`: `object.pixel_size`, or one
    /// voxel measured in noise space (its largest scaled extent), so that the noise holds no
    /// detail finer than the grid.
    fn pixel_size_for(&self, voxel_size: f32) -> f32 {
        self.object.pixel_size.unwrap_or_else(|| {
            (Vec3::splat(voxel_size) * Vec3::from(self.object.noise_scale))
                .abs()
                .max_element()
        })
    }

    /// How `frame` (`None`: the still) is sampled, or why it cannot be (a frame outside
    /// 1..=[`MAX_FRAME`](crate::limits::MAX_FRAME), or one whose moving solid space would
    /// leave the noise lattice's range): the dotted key and what was expected.
    pub fn sampling(&self, frame: Option<u32>) -> Result<Sampling, validate::Invalid> {
        let voxel_size = self.voxel_size();
        let time = match frame {
            Some(f) => {
                self.validate_frame(f)?;
                self.animation.time_of(f)
            }
            None => 0.0,
        };
        Ok(Sampling {
            frame,
            voxel_size,
            pixel_size: self.pixel_size_for(voxel_size),
            time,
        })
    }

    /// How the gas is sampled `time` seconds after frame 1 (at no frame: for probing the
    /// model between frames), or why it cannot be.
    pub fn sampling_at(&self, time: f32) -> Result<Sampling, validate::Invalid> {
        self.validate_time(time, "that time")?;
        let voxel_size = self.voxel_size();
        Ok(Sampling {
            frame: None,
            voxel_size,
            pixel_size: self.pixel_size_for(voxel_size),
            time,
        })
    }

    /// Noise-space units per second the gas's features move: `animation.velocity`, else
    /// the model's default ([`ModelSpec::default_motion`]), or none for a gas a `[flow]`
    /// carries.
    pub fn velocity(&self) -> Vec3 {
        // A flow carries the gas ([`crate::flow::Flowing`]): its solid space does not move
        // by itself as well, unless `[animation]` says so.
        let default = match self.flow {
            Some(_) => Vec3::ZERO,
            None => self.model.default_motion().0,
        };
        self.animation.velocity.map_or(default, Vec3::from)
    }

    /// Noise-space units per second of the coarsest octave's drift: `animation.evolution`,
    /// else the model's default.
    pub fn evolution(&self) -> f32 {
        self.animation
            .evolution
            .unwrap_or(self.model.default_motion().1)
    }

    /// World units per second at which the gas's features move (the flow of its solid
    /// space divided by the noise scale; the velocity a `vel` grid records).
    pub fn world_velocity(&self) -> Vec3 {
        self.velocity() / Vec3::from(self.object.noise_scale)
    }

    /// The noise-space point of a world point at `time` seconds (the object's noise space
    /// moved by the flow): `world · noise_scale + noise_translation − velocity · time`.
    pub fn to_noise(&self, world: Vec3, time: f32) -> Vec3 {
        world * Vec3::from(self.object.noise_scale) + Vec3::from(self.object.noise_translation)
            - self.velocity() * time
    }

    /// The preset as TOML text (for metadata and for `--print-preset`).
    pub fn to_toml(&self) -> Result<String, PresetError> {
        toml::to_string(self).map_err(|e| PresetError::Serialize(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::document::line_column;
    use super::*;

    const GOOD: &str = r#"
description = "test"
[model.basic_gas]
max_density = 0.5
exponent = 2
[object]
bounds_min = [-1.0, -1.0, -1.0]
bounds_max = [1.0, 1.0, 1.0]
"#;

    fn error(source: &str) -> InvalidPreset {
        match parse("t", "t.toml", source) {
            Err(PresetError::Invalid(e)) => *e,
            other => panic!("expected an invalid preset, got {other:?}"),
        }
    }

    #[test]
    fn every_embedded_preset_parses_and_is_a_file() {
        for (name, source) in EMBEDDED {
            let loaded = parse(name, name, source).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                !loaded.preset.description.is_empty(),
                "{name} has no description"
            );
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("presets/{name}.toml"));
            assert_eq!(std::fs::read_to_string(path).ok().as_deref(), Some(*source));
        }
        // And every file in presets/ is embedded.
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                // The meshes the presets use: each is embedded too.
                for mesh in std::fs::read_dir(&path).unwrap() {
                    let mesh = mesh.unwrap().path();
                    let name = format!("meshes/{}", mesh.file_name().unwrap().to_string_lossy());
                    let embedded = EMBEDDED_MESHES.iter().find(|(n, _)| *n == name);
                    assert_eq!(
                        embedded.map(|(_, b)| b.to_vec()),
                        Some(std::fs::read(&mesh).unwrap()),
                        "{name}"
                    );
                }
                continue;
            }
            let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
            assert!(
                embedded(&stem).is_some(),
                "{} is not embedded",
                path.display()
            );
        }
        assert!(embedded(DEFAULT_PRESET).is_some());
    }

    #[test]
    fn good_preset_and_defaults() {
        let p = parse("t", "t.toml", GOOD).unwrap().preset;
        assert_eq!(p.camera.width, 640);
        assert_eq!(p.camera.height, 480);
        assert_eq!(p.voxel_size(), 2.0 / 128.0);
        assert_eq!(p.pixel_size_for(0.25), 0.25);
        let s = p.sampling(Some(25)).unwrap();
        assert_eq!(
            (s.voxel_size, s.pixel_size, s.time),
            (2.0 / 128.0, 2.0 / 128.0, 1.0)
        );
        // Round trip through TOML.
        let again = parse("t", "t.toml", &p.to_toml().unwrap()).unwrap().preset;
        assert_eq!(again, p);
    }

    #[test]
    fn unknown_key_names_line_column_and_key() {
        let e = error(&GOOD.replace("exponent = 2", "exponent = 2\nwobble = 3"));
        assert_eq!(e.position, Some((6, 1)));
        assert!(e.message.contains("wobble"), "{e}");
        assert_eq!(e.key.as_deref(), Some("model.basic_gas.wobble"));
        assert!(
            e.to_string()
                .starts_with("t.toml:6:1: key `model.basic_gas.wobble`"),
            "{e}"
        );
    }

    #[test]
    fn unknown_model_is_reported() {
        let e = error(&GOOD.replace("basic_gas", "teapot"));
        assert!(
            e.message.contains("teapot") && e.message.contains("smoke_column"),
            "{e}"
        );
        assert_eq!(e.position.map(|p| p.0), Some(3));
    }

    #[test]
    fn wrong_type_names_the_key() {
        let e = error(&GOOD.replace("max_density = 0.5", "max_density = \"dense\""));
        assert_eq!(e.key.as_deref(), Some("model.basic_gas.max_density"));
        assert_eq!(e.position, Some((4, 15)));
        assert!(e.message.contains("string"), "{e}");
    }

    #[test]
    fn missing_field_is_reported() {
        let e = error(&GOOD.replace("bounds_max = [1.0, 1.0, 1.0]\n", ""));
        assert!(e.message.contains("bounds_max"), "{e}");
        assert!(e.position.is_some());
    }

    #[test]
    fn out_of_range_values_name_the_key() {
        let cases = [
            (
                "max_density = 0.5",
                "max_density = -0.5",
                "model.basic_gas.max_density",
                4,
            ),
            (
                "exponent = 2",
                "exponent = 0",
                "model.basic_gas.exponent",
                5,
            ),
            (
                "exponent = 2",
                "exponent = nan",
                "model.basic_gas.exponent",
                5,
            ),
            (
                "bounds_max = [1.0, 1.0, 1.0]",
                "bounds_max = [1.0, -2.0, 1.0]",
                "object.bounds_max",
                8,
            ),
            (
                "bounds_max = [1.0, 1.0, 1.0]",
                "bounds_max = [1.0, inf, 1.0]",
                "object.bounds_max[1]",
                8,
            ),
        ];
        for (from, to, key, line) in cases {
            let e = error(&GOOD.replace(from, to));
            assert_eq!(e.key.as_deref(), Some(key), "{to}: {e}");
            assert_eq!(e.position.map(|p| p.0), Some(line), "{to}: {e}");
        }
    }

    #[test]
    fn syntax_error_has_position() {
        let e = error("[model.basic_gas\nexponent = 1");
        assert_eq!(e.position.map(|p| p.0), Some(1));
    }

    #[test]
    fn unknown_name_lists_embedded() {
        match load("no-such-preset") {
            Err(PresetError::Unknown { known, .. }) => assert!(known.contains("steam-teacup")),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            load("/no/such/file.toml"),
            Err(PresetError::Io { .. })
        ));
    }

    #[test]
    fn line_columns() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("é\nx", 3), (2, 1));
    }
}
