//! Curl-noise flow: a procedural velocity field that is divergence-free and goes around
//! what is in its way, with no solver (Bridson, Hourihan and Nordenstam, "Curl-noise for
//! procedural fluid flow", SIGGRAPH 2007). The chapter moves a gas by moving its solid
//! space at one velocity; a flow gives every point its own.
//!
//! The velocity is the curl of a vector potential, `v = ∇ × ψ`, so `∇ · v = 0` whatever `ψ`
//! is: no gas is made or lost. `ψ` is the sum of
//! - a **rise** at speed `V` along `up`: `ψ = (V/2) · up × (p − c)`, whose curl is `V · up`
//!   everywhere; `c`, a point on the rise's axis, fixes the gauge the obstacles see (below),
//!   so put it under the obstacle the plume should part around;
//! - **octaves** of curl noise: octave `k` is `strength_k · size_k · N(p / size_k + drift)`,
//!   three components of Ebert's 64³ drand48 lattice read at offset points, centred and
//!   scaled to `[−1, 1]`, interpolated with C² weights
//!   ([`NoiseLattice::smooth_noise`](crate::noise::NoiseLattice::smooth_noise): a curl of
//!   trilinear noise would shear at every lattice face); its eddies are `size_k` across,
//!   their speed about `strength_k`, and they change as the lattice point drifts at
//!   `speed_k` lattice units a second along the octave's own fixed direction.
//!
//! Near an **obstacle** (a [`Solid`]) at signed distance `d` with unit normal `n̂` (the
//! distance's gradient), the potential is blended toward its normal component (the paper's
//! §2.4): `ψ' = α ψ + (1 − α) n̂ (n̂ · ψ)`, `α = ramp(d / d₀)`,
//! `ramp(r) = 15/8 r − 10/8 r³ + 3/8 r⁵` for `r` clamped to `[−1, 1]`; `d₀` is the
//! obstacle's influence distance. At the surface `α = 0`, so `ψ'` is normal there and the
//! velocity `∇ × ψ'` tangent: the flow slides around the obstacle, and is unchanged past
//! `d₀`. That holds at the surface alone: the normal component grows as `α`, about
//! `2d / R` of the speed at distance `d` from a sphere of radius `R` in a rise. So, as
//! Houdini's Curl Noise node does, an obstacle may have a **surface band** `s` through which
//! the ramp sees distance 0, easing in over the next `s` (C¹, so the velocity stays
//! continuous), and inside the solid too: `ψ'` is `n̂ (n̂ · ψ)` throughout the band, whose curl `∇(n̂ · ψ) × n̂` is
//! tangent (`n̂` is a distance's gradient, so `∇ × n̂ = 0`). Several obstacles are applied in their order, each to the potential the ones
//! before it left. Inside an obstacle the field is whatever the formula gives; a gas keeps
//! no density there.
//!
//! The curl is taken by central differences of step `h` ([`Flow::step`], a voxel): then the
//! divergence of the velocity sampled on a lattice of that step, by the same central
//! differences, vanishes to rounding (the difference operators commute).
//!
//! | parameter | meaning | range |
//! |---|---|---|
//! | `rise` | `V`, world units per second along `up` | finite |
//! | `up` | the rise's direction | a nonzero vector |
//! | `axis` | `c`, a point on the rise's axis | finite |
//! | octave `size` | world size of its eddies | > 0 |
//! | octave `strength` | their speed, world units per second | finite |
//! | octave `speed` | lattice units per second its noise drifts | finite |
//! | obstacle `type` | sphere, box, cylinder, torus, a `[[surface]]`'s `teacup` (its keys), or a closed `mesh` (its distance sampled, [`SampledDistance`]) | |
//! | obstacle `influence` | `d₀`, world units | > 0 |
//! | obstacle `surface` | `s`, the tangent band, world units | ≥ 0 |
//! | `step` | `h`, world units (a voxel) | > 0 |

use std::sync::Arc;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::aabb::Aabb;
use crate::geometry::{Placement, SampledDistance, Solid, SolidShape, Teacup, TriangleMesh};
use crate::noise::NoiseLattice;
use crate::params::{Key, Range, Type, key};
use crate::vdf::{ParamError, PointBlock, check_keys};

mod flowing;

pub use flowing::{Advection, Flowing, LATTICE_VOXELS};

/// Offsets into the lattice of a potential's three components, in whole cells: their
/// values are uncorrelated, and the three share one cell's weights
/// ([`NoiseLattice::smooth_noise3`]).
const COMPONENT_OFFSETS: [[i32; 3]; 3] = [[0, 0, 0], [31, 17, 5], [11, 43, 27]];

/// Potentials a block's shared curl takes: its 8³ points and those beside its faces (held
/// in a 10³ array).
const SHARED_POTENTIALS: usize = 1000;

/// Of those, the potentials a block's shared curl computes: 8³ + 6 · 8².
const SHARED_COST: usize = 896;

/// The least tangent band of a preset's obstacle, in voxels ([`FlowParams::build`]).
pub const MIN_BAND_VOXELS: f32 = 3.0;

/// `[flow]`: a preset's flow (the module's construction), its `[[flow.octave]]`s and
/// `[[flow.obstacle]]`s. The gas is carried by it ([`Flowing`]).
///
/// ```toml
/// [flow]
/// rise = 0.6                 # world units per second up
/// axis = [0.0, 0.0, 0.0]     # a point on the rise's axis (put it under the obstacle)
/// period = 2.0               # seconds of a phase of the advection
///
/// [[flow.octave]]
/// size = 0.4                 # world size of the eddies
/// strength = 0.15            # their speed, world units per second
/// speed = 0.3                # how fast they change
///
/// [[flow.obstacle]]
/// type = "sphere"            # or box (half_extents), cylinder (radius, height), torus,
///                            # teacup (a [[surface]] teacup's keys), mesh (`mesh`, an
///                            # OBJ file; `scale`)
/// center = [0.0, 1.0, 0.0]
/// radius = 0.3
/// influence = 0.25           # d₀: how far from it the flow bends
/// surface = 0.06             # the band where the flow is exactly tangent
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlowParams {
    /// `V`: world units per second along `up`.
    #[serde(default = "default_rise")]
    pub rise: f32,
    /// The rise's direction.
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// A point on the rise's axis.
    #[serde(default)]
    pub axis: [f32; 3],
    /// Seconds of a phase of the advection ([`Flowing`]).
    #[serde(default = "default_period")]
    pub period: f32,
    /// Midpoint steps of a backtrace (rounded up to a power of two: the map of one step
    /// composed with itself).
    #[serde(default = "default_steps")]
    pub steps: u32,
    /// The curl-noise octaves.
    #[serde(default, rename = "octave", skip_serializing_if = "Vec::is_empty")]
    pub octaves: Vec<OctaveSpec>,
    /// The obstacles.
    #[serde(default, rename = "obstacle", skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
}

fn default_rise() -> f32 {
    0.5
}
fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_period() -> f32 {
    2.0
}
fn default_steps() -> u32 {
    8
}

impl Default for FlowParams {
    fn default() -> Self {
        Self {
            rise: default_rise(),
            up: default_up(),
            axis: [0.0; 3],
            period: default_period(),
            steps: default_steps(),
            octaves: Vec::new(),
            obstacles: Vec::new(),
        }
    }
}

/// `[[flow.octave]]`: one octave of curl noise ([`FlowOctave`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OctaveSpec {
    /// World size of its eddies.
    pub size: f32,
    /// Their speed, world units per second.
    pub strength: f32,
    /// Lattice units per second its noise drifts.
    #[serde(default)]
    pub speed: f32,
}

/// The kind of an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleKind {
    /// A ball of `radius`.
    Sphere,
    /// A box of `half_extents`.
    Box,
    /// A closed cylinder along its y of `radius` and `height`, from its base.
    Cylinder,
    /// A torus ringing its y axis: `major_radius`, `minor_radius`.
    Torus,
    /// A closed triangle mesh (`mesh`, a Wavefront OBJ file, or arrays from the Python
    /// package and Blender): inside is where its winding number is at least ½.
    Mesh,
    /// The teacup of a `[[surface]]` teacup (`radius`, `height`, `wall`, `tea_level`,
    /// `saucer_radius`, the same keys and defaults; `center` its base's centre): its walls
    /// and the tea in them, its handle and saucer ([`Teacup`]).
    Teacup,
}

/// `[[flow.obstacle]]`: something the flow goes around ([`Obstacle`]). Keys its type does
/// not use are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// The kind.
    #[serde(rename = "type")]
    pub kind: ObstacleKind,
    /// Mesh: the OBJ file (relative to the preset's file, or an embedded mesh's name).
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
    /// World position of its centre (a cylinder's: its base's; a mesh's local origin).
    #[serde(default)]
    pub center: [f32; 3],
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotation_deg: [f32; 3],
    /// Uniform scale of its local frame.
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
    /// Teacup: wall thickness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<f32>,
    /// Teacup: height of the tea above the cup's base.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tea_level: Option<f32>,
    /// Teacup: radius of the saucer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saucer_radius: Option<f32>,
    /// `d₀`: world units within which the flow bends around it.
    pub influence: f32,
    /// The band (world units) outside its surface where the flow is exactly tangent.
    #[serde(default)]
    pub surface: f32,
    /// The mesh, once loaded (from `mesh`, or given as arrays).
    #[serde(skip)]
    pub loaded: Option<Arc<TriangleMesh>>,
}

fn one() -> f32 {
    1.0
}

/// A kind's keys: those it needs, those it may have, and those a spec has.
pub type KindKeys = (
    &'static [&'static str],
    &'static [&'static str],
    Vec<&'static str>,
);

impl FlowParams {
    /// The keys of `[flow]`.
    pub const KEYS: &'static [Key] = &[
        key(
            "rise",
            Type::Float,
            Range::Within(1e4),
            "world units/s",
            "speed of the rise along `up`",
        ),
        key(
            "up",
            Type::Vec3,
            Range::Within(1e4),
            "",
            "direction of the rise (not zero)",
        ),
        key(
            "axis",
            Type::Vec3,
            Range::Within(crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "a point on the rise's axis: the gauge obstacles see (put it under the one the plume parts around)",
        ),
        key(
            "period",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "s",
            "length of a phase of the advection (two blended, half a period apart)",
        ),
        key(
            "steps",
            Type::Int,
            Range::Between(1.0, 64.0),
            "",
            "midpoint steps of a backtrace (rounded up to a power of two)",
        ),
    ];

    /// The keys of `[[flow.octave]]`.
    pub const OCTAVE_KEYS: &'static [Key] = &[
        key(
            "size",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "size of the octave's eddies",
        ),
        key(
            "strength",
            Type::Float,
            Range::Within(1e4),
            "world units/s",
            "speed of its eddies",
        ),
        key(
            "speed",
            Type::Float,
            Range::Within(1e4),
            "lattice units/s",
            "how fast its noise drifts (the eddies change)",
        ),
    ];

    /// The keys of `[[flow.obstacle]]`.
    pub const OBSTACLE_KEYS: &'static [Key] = &[
        key(
            "type",
            Type::Choice(&["sphere", "box", "cylinder", "torus", "mesh", "teacup"]),
            Range::Finite,
            "",
            "the obstacle's shape",
        ),
        key(
            "mesh",
            Type::Text,
            Range::Finite,
            "",
            "mesh: a Wavefront OBJ file (relative to the preset) or an embedded mesh (meshes/mug.obj)",
        ),
        crate::params::MESH_DIGEST,
        key(
            "center",
            Type::Vec3,
            Range::Within(crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "its centre (a cylinder's base, a mesh's origin)",
        ),
        key(
            "rotation_deg",
            Type::Vec3,
            Range::Within(3600.0),
            "degrees",
            "rotation about x, then y, then z",
        ),
        key(
            "scale",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "",
            "uniform scale of its local frame",
        ),
        key(
            "radius",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "sphere, cylinder, teacup: radius",
        ),
        key(
            "half_extents",
            Type::Vec3,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "box: half extents",
        ),
        key(
            "height",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "cylinder, teacup: height",
        ),
        key(
            "major_radius",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "torus: ring radius",
        ),
        key(
            "minor_radius",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "torus: tube radius",
        ),
        key(
            "wall",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "teacup: wall thickness (below half the radius and the height; 0.06 · radius)",
        ),
        key(
            "tea_level",
            Type::Float,
            Range::Between(0.0, 1e4),
            "world units",
            "teacup: height of the tea above the cup's base (0.9 · height)",
        ),
        key(
            "saucer_radius",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "teacup: radius of the saucer (1.7 · radius)",
        ),
        key(
            "influence",
            Type::Float,
            Range::AboveTo(0.0, 1e4),
            "world units",
            "d₀: how far from the surface the flow bends",
        ),
        key(
            "surface",
            Type::Float,
            Range::Between(0.0, 1e4),
            "world units",
            "the band outside the surface where the flow is exactly tangent (at least 3 voxels)",
        ),
    ];

    /// Checks every key's range and that `up` is not zero; keys are relative to `[flow]`.
    /// That an obstacle has its type's sizes and no other's is the preset's rule of a
    /// kind's keys ([`ObstacleSpec::kind_keys`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)?;
        if Vec3::from(self.up).length() == 0.0 {
            return Err(ParamError::new(
                "up",
                "expected a direction, found [0, 0, 0]",
            ));
        }
        for (i, o) in self.octaves.iter().enumerate() {
            check_keys(o, Self::OCTAVE_KEYS)
                .map_err(|e| ParamError::new(&format!("octave[{i}].{}", e.key), e.message))?;
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            check_keys(o, Self::OBSTACLE_KEYS)
                .map_err(|e| ParamError::new(&format!("obstacle[{i}].{}", e.key), e.message))?;
        }
        Ok(())
    }

    /// The flow, its curl taken at step `voxel`, each obstacle's band at least
    /// [`MIN_BAND_VOXELS`] voxels.
    pub fn build(&self, voxel: f32) -> Result<Flow, FlowError> {
        let octaves = self
            .octaves
            .iter()
            .map(|o| FlowOctave {
                size: o.size,
                strength: o.strength,
                speed: o.speed,
            })
            .collect();
        // The curl's differences read a voxel either side: a band of 3 voxels keeps the
        // flow tangent over the 2 voxels nearest the surface at any resolution.
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                o.obstacle(i).map(|ob| Obstacle {
                    surface: o.surface.max(MIN_BAND_VOXELS * voxel),
                    ..ob
                })
            })
            .collect::<Result<_, _>>()?;
        Flow::new(
            self.rise,
            Vec3::from(self.up),
            Vec3::from(self.axis),
            octaves,
            obstacles,
            voxel,
        )
    }
}

impl ObstacleSpec {
    /// A mesh obstacle of `mesh` (in the world frame) with influence `influence` and band
    /// `surface`: what the Python package and Blender add for an object marked as one.
    pub fn mesh(mesh: Arc<TriangleMesh>, influence: f32, surface: f32) -> Self {
        Self {
            kind: ObstacleKind::Mesh,
            mesh: None,
            mesh_digest: None,
            mesh_file: None,
            center: [0.0; 3],
            rotation_deg: [0.0; 3],
            scale: 1.0,
            radius: None,
            half_extents: None,
            height: None,
            major_radius: None,
            minor_radius: None,
            wall: None,
            tea_level: None,
            saucer_radius: None,
            influence,
            surface,
            loaded: Some(mesh),
        }
    }

    /// The sizes its type needs, those it may have, and those it has (as
    /// [`crate::preset::ShapeSpec`]'s, for the preset's one rule of a kind's keys).
    pub fn kind_keys(&self) -> KindKeys {
        let (required, optional): (&'static [&'static str], &'static [&'static str]) =
            match self.kind {
                ObstacleKind::Sphere => (&["radius"], &[]),
                ObstacleKind::Box => (&["half_extents"], &[]),
                ObstacleKind::Cylinder => (&["radius", "height"], &[]),
                ObstacleKind::Torus => (&["major_radius", "minor_radius"], &[]),
                // Its file, or arrays: the loader says which is missing.
                ObstacleKind::Mesh => (&[], &[]),
                ObstacleKind::Teacup => (
                    &["radius", "height"],
                    &["wall", "tea_level", "saucer_radius"],
                ),
            };
        let set = [
            (self.radius.is_some(), "radius"),
            (self.half_extents.is_some(), "half_extents"),
            (self.height.is_some(), "height"),
            (self.major_radius.is_some(), "major_radius"),
            (self.minor_radius.is_some(), "minor_radius"),
            (self.wall.is_some(), "wall"),
            (self.tea_level.is_some(), "tea_level"),
            (self.saucer_radius.is_some(), "saucer_radius"),
        ]
        .into_iter()
        .filter_map(|(s, n)| s.then_some(n))
        .collect();
        (required, optional, set)
    }

    /// The placed solid and its influence (a validated spec; a mesh loaded).
    fn obstacle(&self, index: usize) -> Result<Obstacle, FlowError> {
        let r = self.radius.unwrap_or(1.0);
        let shape = match self.kind {
            ObstacleKind::Sphere => SolidShape::Sphere { radius: r },
            ObstacleKind::Box => SolidShape::Box {
                half: Vec3::from(self.half_extents.unwrap_or([1.0; 3])),
            },
            ObstacleKind::Cylinder => SolidShape::Cylinder {
                radius: r,
                height: self.height.unwrap_or(1.0),
            },
            ObstacleKind::Torus => SolidShape::Torus {
                major: self.major_radius.unwrap_or(1.0),
                minor: self.minor_radius.unwrap_or(0.25),
            },
            ObstacleKind::Teacup => SolidShape::Teacup(Teacup::new(
                r,
                self.height.unwrap_or(1.0),
                self.wall,
                self.tea_level,
                self.saucer_radius,
            )),
            ObstacleKind::Mesh => SolidShape::Mesh(
                self.loaded
                    .clone()
                    .ok_or(FlowError::MeshNotLoaded { index })?,
            ),
        };
        Ok(Obstacle {
            solid: Solid {
                shape,
                placement: Placement::new(
                    Vec3::from(self.center),
                    Vec3::from(self.rotation_deg),
                    self.scale,
                ),
            },
            influence: self.influence,
            surface: self.surface,
        })
    }
}

/// One octave of curl noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowOctave {
    /// World size of its eddies (the lattice's spacing, in world units).
    pub size: f32,
    /// Their speed, world units per second.
    pub strength: f32,
    /// Lattice units per second its noise drifts (how fast the eddies change).
    pub speed: f32,
}

/// Something the flow goes around.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// The solid, placed in the world.
    pub solid: Solid,
    /// `d₀`: the distance (world units) within which the flow bends around it.
    pub influence: f32,
    /// The band (world units) outside the surface where the flow is exactly tangent, as
    /// Houdini's Curl Noise "surface radius"; 0 is the paper's.
    pub surface: f32,
}

/// Why a flow could not be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FlowError {
    /// A parameter outside its range (see the module's table).
    #[error("flow `{key}` = {value}: expected {expected}")]
    OutOfRange {
        /// The parameter.
        key: &'static str,
        /// Its value.
        value: f32,
        /// What it must be.
        expected: &'static str,
    },
    /// A mesh obstacle whose mesh was not loaded (a spec built by hand, not by a preset).
    #[error("flow obstacle {index}: its mesh is not loaded")]
    MeshNotLoaded {
        /// The obstacle's index.
        index: usize,
    },
}

/// A curl-noise flow (the module's construction).
#[derive(Clone, Debug)]
pub struct Flow {
    rise: f32,
    up: Vec3,
    axis: Vec3,
    octaves: Vec<FlowOctave>,
    /// Per octave, its drift direction ([`drift`]).
    drifts: Vec<Vec3>,
    obstacles: Vec<Obstacle>,
    /// Per obstacle, a mesh's signed distance on a lattice (a primitive's is its own).
    sampled: Vec<Option<SampledDistance>>,
    lattice: Arc<NoiseLattice>,
    step: f32,
}

impl Flow {
    /// The flow rising at `rise` along `up` about the axis through `axis`, with curl-noise
    /// `octaves`, around `obstacles`, its curl taken at step `step`; the noise is Ebert's
    /// lattice.
    pub fn new(
        rise: f32,
        up: Vec3,
        axis: Vec3,
        octaves: Vec<FlowOctave>,
        obstacles: Vec<Obstacle>,
        step: f32,
    ) -> Result<Self, FlowError> {
        let check = |key, value: f32, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(FlowError::OutOfRange {
                    key,
                    value,
                    expected,
                })
            }
        };
        check("rise", rise, true, "a finite speed")?;
        check("up", up.length(), up.length() > 0.0, "a nonzero vector")?;
        check("axis", axis.length(), true, "a finite point")?;
        check("step", step, step > 0.0, "a length > 0")?;
        for o in &octaves {
            check("size", o.size, o.size > 0.0, "a length > 0")?;
            check("strength", o.strength, true, "a finite speed")?;
            check("speed", o.speed, true, "a finite speed")?;
        }
        for o in &obstacles {
            check("influence", o.influence, o.influence > 0.0, "a length > 0")?;
            check("surface", o.surface, o.surface >= 0.0, "a length >= 0")?;
        }
        // A mesh's distance is a search of its triangles and its sign a winding number:
        // sampled once a voxel apart, out to the obstacle's reach; its own through the band,
        // where the flow is made tangent to it.
        let sampled = obstacles
            .iter()
            .map(|o| {
                o.solid.is_mesh().then(|| {
                    SampledDistance::new(o.solid.clone(), o.surface + o.influence, step, o.surface)
                })
            })
            .collect();
        Ok(Self {
            rise,
            up: up.normalize(),
            axis,
            drifts: (0..octaves.len()).map(drift).collect(),
            octaves,
            obstacles,
            sampled,
            lattice: NoiseLattice::ebert(),
            step,
        })
    }

    /// The curl's finite-difference step, world units.
    pub fn step(&self) -> f32 {
        self.step
    }

    /// The obstacles, in the order they are applied.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// True when `p` is inside an obstacle.
    pub fn in_obstacle(&self, p: Vec3) -> bool {
        self.obstacles
            .iter()
            .zip(&self.sampled)
            .any(|(o, s)| match s {
                Some(s) => s.contains(p),
                None => o.solid.contains(p),
            })
    }

    /// False when no obstacle reaches into the world box `b` (a box wholly outside every
    /// obstacle's bounds).
    pub fn may_meet_obstacle(&self, b: &Aabb) -> bool {
        self.obstacles
            .iter()
            .any(|o| !o.solid.bounds().intersect(b).is_empty())
    }

    /// The potential `ψ'` at world point `p`, time `t` (seconds), obstacles applied.
    pub fn potential(&self, p: Vec3, t: f32) -> Vec3 {
        let mut psi = 0.5 * self.rise * self.up.cross(p - self.axis);
        for (o, drift) in self.octaves.iter().zip(&self.drifts) {
            let q = p / o.size + *drift * (o.speed * t);
            let n = 2.0 * self.lattice.smooth_noise3(q, COMPONENT_OFFSETS) - Vec3::ONE;
            psi += n * (o.strength * o.size);
        }
        for (o, sampled) in self.obstacles.iter().zip(&self.sampled) {
            let reach = o.surface + o.influence;
            // A primitive's distance and normal in closed form; a mesh's sampled distance
            // and its differences.
            let (d, n) = match sampled {
                Some(s) => {
                    let d = s.signed_distance(p);
                    if d >= reach {
                        continue;
                    }
                    (d, normal(|q| s.signed_distance(q), p, reach))
                }
                None => match o.solid.distance_and_normal(p) {
                    Some(dn) => dn,
                    None => {
                        let distance = |q: Vec3| o.solid.signed_distance_within(q, 2.0 * reach);
                        let d = distance(p);
                        if d >= reach {
                            continue;
                        }
                        (d, normal(distance, p, reach))
                    }
                },
            };
            if d >= reach {
                continue;
            }
            let a = ramp(distance_in_band(d, o.surface) / o.influence);
            psi = a * psi + (1.0 - a) * n * n.dot(psi);
        }
        psi
    }

    /// The velocity `∇ × ψ'` at `p`, time `t`: world units per second.
    pub fn velocity(&self, p: Vec3, t: f32) -> Vec3 {
        let h = self.step;
        let d = |axis: Vec3| {
            (self.potential(p + axis * h, t) - self.potential(p - axis * h, t)) / (2.0 * h)
        };
        let (dx, dy, dz) = (d(Vec3::X), d(Vec3::Y), d(Vec3::Z));
        Vec3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x)
    }

    /// [`velocity`](Self::velocity) at a block's wanted points (`out[n]`,
    /// [`crate::vdf::Vdf::velocity_block`]): the curl by central differences along the
    /// block's own axes (orthogonal, of one length `h`: the same differences as the flow's
    /// own where `h` is its step), over the potential at the block's 8³ points and the 6 · 8²
    /// beside its faces: 896 potentials where asking each point takes 3072. A sparse block
    /// asks each point.
    pub fn velocity_block(&self, block: &PointBlock<'_>, t: f32, out: &mut [Vec3]) {
        let points = out.len().min(crate::vdf::BLOCK_POINTS);
        let wanted = block.wanted;
        let count = (0..points).filter(|&n| wanted(n)).count();
        if count * 6 < SHARED_COST {
            for (n, v) in out.iter_mut().enumerate().take(points) {
                if wanted(n) {
                    *v = self.velocity(block.point(n), t);
                }
            }
            return;
        }
        // ψ at (i, j, k) in −1..=8, stored at ((i+1)·10 + j+1)·10 + k+1.
        let axes = block.axes;
        let mut psi = [Vec3::ZERO; SHARED_POTENTIALS];
        for (m, v) in psi.iter_mut().enumerate() {
            let (i, j, k) = (m / 100, (m / 10) % 10, m % 10);
            // The differences read along one axis at a time: no point off two faces.
            let off = |c: usize| usize::from(c == 0 || c == 9);
            if off(i) + off(j) + off(k) > 1 {
                continue;
            }
            let p = block.origin
                + axes[0] * (i as f32 - 1.0)
                + axes[1] * (j as f32 - 1.0)
                + axes[2] * (k as f32 - 1.0);
            *v = self.potential(p, t);
        }
        let h2 = 2.0 * axes[0].length_squared();
        for (n, v) in out.iter_mut().enumerate().take(points) {
            if !wanted(n) {
                continue;
            }
            let m = ((n >> 6) + 1) * 100 + (((n >> 3) & 7) + 1) * 10 + (n & 7) + 1;
            // Differences along the block's axes, then the world gradient of each component:
            // ∇ψ_c = Σ_k a_k (ψ_c(+a_k) − ψ_c(−a_k)) / (2h²).
            let diff = [
                psi[m + 100] - psi[m - 100],
                psi[m + 10] - psi[m - 10],
                psi[m + 1] - psi[m - 1],
            ];
            let grad = |c: usize| {
                (axes[0] * diff[0][c] + axes[1] * diff[1][c] + axes[2] * diff[2][c]) / h2
            };
            let (gx, gy, gz) = (grad(0), grad(1), grad(2));
            *v = Vec3::new(gz.y - gy.z, gx.z - gz.x, gy.x - gx.y);
        }
    }

    /// Where a particle at `p` at time `t0` is at time `t1` (earlier or later), carried
    /// by the flow in `steps` midpoint (RK2) steps.
    pub fn trace(&self, p: Vec3, t0: f32, t1: f32, steps: u32) -> Vec3 {
        let steps = steps.max(1);
        let dt = (t1 - t0) / steps as f32;
        let mut p = p;
        for i in 0..steps {
            let t = t0 + dt * i as f32;
            let mid = p + 0.5 * dt * self.velocity(p, t);
            p += dt * self.velocity(mid, t + 0.5 * dt);
        }
        p
    }
}

/// Octave `k`'s fixed drift direction (spread by the golden angle, as
/// [`crate::solid_space::Motion::octave_offset`]'s).
fn drift(k: usize) -> Vec3 {
    let a = k as f32 * 2.399_963 + 1.1;
    Vec3::new(a.cos(), 0.5 * (1.3 * a).sin(), a.sin()).normalize()
}

/// The distance the ramp sees at signed distance `d` with a tangent band of `surface`:
/// 0 inside the solid and through the band, then easing in (C¹: zero slope at the band's
/// edge, slope 1 from `2 · surface` on); `d` itself where there is no band.
fn distance_in_band(d: f32, surface: f32) -> f32 {
    if surface <= 0.0 {
        d
    } else if d <= surface {
        0.0
    } else if d <= 2.0 * surface {
        let u = d - surface;
        u * u / (2.0 * surface)
    } else {
        d - 1.5 * surface
    }
}

/// The paper's ramp: `15/8 r − 10/8 r³ + 3/8 r⁵`, `r` clamped to `[−1, 1]`: 0 at 0, ±1 with
/// zero slope at ±1.
fn ramp(r: f32) -> f32 {
    let r = r.clamp(-1.0, 1.0);
    let r2 = r * r;
    r * (15.0 / 8.0 - r2 * (10.0 / 8.0 - r2 * (3.0 / 8.0)))
}

/// The unit normal of a solid at `p`: the gradient of its signed distance `distance` by
/// central differences (any solid, meshes too), or any unit vector where that vanishes.
fn normal(distance: impl Fn(Vec3) -> f32, p: Vec3, reach: f32) -> Vec3 {
    let e = 1e-3 * reach;
    let d = |axis: Vec3| distance(p + axis * e) - distance(p - axis * e);
    Vec3::new(d(Vec3::X), d(Vec3::Y), d(Vec3::Z))
        .try_normalize()
        .unwrap_or(Vec3::Y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;
    use crate::geometry::{Placement, SolidShape};

    fn sphere(center: Vec3, radius: f32) -> Solid {
        Solid {
            shape: SolidShape::Sphere { radius },
            placement: Placement::new(center, Vec3::ZERO, 1.0),
        }
    }

    /// A direction from `r`.
    fn random_direction(r: &mut Drand48) -> Vec3 {
        let mut u = || r.next_f64() as f32 - 0.5;
        Vec3::new(u(), u(), u()).normalize_or(Vec3::X)
    }

    /// A seeded flow: a rise, two or three octaves, a sphere and sometimes a box.
    fn seeded(seed: i64) -> (Flow, Vec3, f32) {
        let mut r = Drand48::seeded(seed);
        let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
        let center = Vec3::new(u(-0.2, 0.2), u(0.3, 0.6), u(-0.2, 0.2));
        let radius = u(0.15, 0.35);
        let mut obstacles = vec![Obstacle {
            solid: sphere(center, radius),
            influence: u(0.1, 0.3),
            surface: if seed < 3 { 0.0 } else { 0.02 },
        }];
        if seed % 2 == 0 {
            obstacles.push(Obstacle {
                solid: Solid {
                    shape: SolidShape::Box {
                        half: Vec3::new(u(0.1, 0.3), u(0.05, 0.1), u(0.1, 0.3)),
                    },
                    placement: Placement::new(
                        Vec3::new(u(-0.5, 0.5), u(0.9, 1.2), u(-0.5, 0.5)),
                        Vec3::new(u(-30.0, 30.0), u(0.0, 90.0), 0.0),
                        1.0,
                    ),
                },
                influence: u(0.1, 0.2),
                surface: 0.0,
            });
        }
        let octaves = (0..2 + seed as usize % 2)
            .map(|k| FlowOctave {
                size: u(0.2, 0.5) / (1 << k) as f32,
                strength: u(0.1, 0.5),
                speed: u(0.0, 0.5),
            })
            .collect();
        let rise = u(0.5, 2.0);
        let flow = Flow::new(
            rise,
            Vec3::Y,
            Vec3::new(center.x, 0.0, center.z),
            octaves,
            obstacles,
            0.01,
        )
        .expect("a valid flow");
        (flow, center, radius)
    }

    #[test]
    fn the_ramp_is_the_papers() {
        assert_eq!(ramp(0.0), 0.0);
        assert!((ramp(1.0) - 1.0).abs() < 1e-6 && (ramp(-1.0) + 1.0).abs() < 1e-6);
        assert_eq!(ramp(3.0), ramp(1.0));
        // Zero slope at 1, odd.
        assert!((ramp(0.999) - ramp(1.0)).abs() < 1e-5);
        assert_eq!(ramp(-0.3), -ramp(0.3));
    }

    #[test]
    fn a_rise_alone_is_uniform() {
        for up in [Vec3::Y, Vec3::new(0.3, 1.0, -0.2)] {
            let f =
                Flow::new(1.5, up, Vec3::new(0.3, 0.0, 0.1), vec![], vec![], 0.01).expect("valid");
            for p in [Vec3::ZERO, Vec3::new(2.0, -1.0, 3.0), Vec3::splat(-4.0)] {
                let v = f.velocity(p, 0.0);
                assert!((v - 1.5 * up.normalize()).length() < 1e-3, "{v} at {p}");
            }
        }
    }

    #[test]
    fn a_blocks_shared_curl_is_each_points_own() {
        // Dense and sparse blocks, about the sphere, along the world's axes and along the
        // turned axes of a Z-up file (x, −z, y).
        let turned = [Vec3::X, Vec3::NEG_Z, Vec3::Y];
        for seed in 0..6 {
            let (f, center, radius) = seeded(seed);
            let h = f.step();
            let mut r = Drand48::seeded(300 + seed);
            for (b, axes) in [[Vec3::X, Vec3::Y, Vec3::Z], turned].iter().enumerate() {
                let axes = axes.map(|a| a * h);
                let origin = center + random_direction(&mut r) * radius - Vec3::splat(4.0 * h);
                let every = seed % 2 == 0;
                let wanted = |n: usize| every || (n + b) % 7 == 0;
                let block = PointBlock {
                    origin,
                    axes,
                    wanted: &wanted,
                };
                let mut out = [Vec3::splat(f32::NAN); crate::vdf::BLOCK_POINTS];
                f.velocity_block(&block, 0.4, &mut out);
                for (n, v) in out.iter().enumerate() {
                    if !wanted(n) {
                        assert!(v.is_nan(), "point {n} was not asked for");
                        continue;
                    }
                    let own = f.velocity(block.point(n), 0.4);
                    // The same differences of potentials at points that differ by rounding
                    // alone; near an obstacle the normal's own differences (at a thousandth
                    // of its reach) turn that rounding into about 1e-3 of the speed.
                    let err = (*v - own).length() / own.length().max(1e-3);
                    assert!(err < 1e-2, "seed {seed} block {b} point {n}: {v} vs {own}");
                }
            }
        }
    }

    #[test]
    fn the_flow_is_divergence_free_on_its_lattice() {
        for seed in 0..6 {
            let (f, center, radius) = seeded(seed);
            let h = f.step();
            let mut r = Drand48::seeded(100 + seed);
            let (mut div, mut grad) = (0.0f64, 0.0f64);
            for i in 0..400 {
                // Half the points near the sphere, where the potential is blended.
                let dir = random_direction(&mut r);
                let p = if i % 2 == 0 {
                    center + dir * radius * (1.0 + 0.5 * r.next_f64() as f32)
                } else {
                    dir * 1.5 * r.next_f64() as f32
                };
                let v = |q: Vec3| f.velocity(q, 0.7);
                let dv = |a: Vec3| (v(p + a * h) - v(p - a * h)) / (2.0 * h);
                let (dx, dy, dz) = (dv(Vec3::X), dv(Vec3::Y), dv(Vec3::Z));
                div += f64::from((dx.x + dy.y + dz.z).abs());
                grad += f64::from(dx.length() + dy.length() + dz.length()) / 3.0;
            }
            let ratio = div / grad;
            assert!(ratio < 0.01, "seed {seed}: |div| / |grad| = {ratio}");
        }
    }

    /// The RMS of the velocity's normal component over its RMS speed, at points on the
    /// first obstacle (a sphere) at distances up to `shell` outside it, away from the
    /// others' influence.
    fn normal_share(f: &Flow, center: Vec3, radius: f32, shell: f32, seed: i64) -> f64 {
        let mut r = Drand48::seeded(seed);
        let (mut normal_sq, mut speed_sq) = (0.0f64, 0.0f64);
        for _ in 0..500 {
            let dir = random_direction(&mut r);
            let p = center + dir * (radius + shell * r.next_f64() as f32);
            if f.obstacles()[1..]
                .iter()
                .any(|o| o.solid.signed_distance(p) < o.influence)
            {
                continue;
            }
            let v = f.velocity(p, 0.3);
            normal_sq += f64::from(v.dot(dir).powi(2));
            speed_sq += f64::from(v.length_squared());
        }
        (normal_sq / speed_sq).sqrt()
    }

    #[test]
    fn the_flow_is_tangent_at_an_obstacle() {
        for seed in 0..6 {
            let (f, center, radius) = seeded(seed);
            let h = f.step();
            // On the surface the normal component is the differences' error alone.
            let on = normal_share(&f, center, radius, 0.05 * h, 200 + seed);
            assert!(
                on < 0.01,
                "seed {seed}: on the surface, normal / speed = {on}"
            );
            // Away from it the paper's grows as α; a band of 2 steps keeps it near the
            // differences' error through the band (whose last step reads the easing-in).
            let shell = normal_share(&f, center, radius, 2.0 * h, 300 + seed);
            let band = f.obstacles()[0].surface;
            println!(
                "seed {seed}: normal / speed {on:.4} on the surface, {shell:.4} within 2 steps (band {band})"
            );
            if band >= 2.0 * h {
                assert!(
                    shell < 0.02,
                    "seed {seed}: in the band, normal / speed = {shell}"
                );
            } else {
                assert!(
                    shell > on,
                    "seed {seed}: no band, yet tangent off the surface"
                );
            }
        }
    }

    #[test]
    fn a_plume_parts_around_a_sphere_and_rises_past_it() {
        let ball = sphere(Vec3::new(0.0, 0.5, 0.0), 0.25);
        let f = Flow::new(
            1.0,
            Vec3::Y,
            Vec3::ZERO,
            vec![FlowOctave {
                size: 0.3,
                strength: 0.15,
                speed: 0.2,
            }],
            vec![Obstacle {
                solid: ball.clone(),
                influence: 0.2,
                surface: 0.01,
            }],
            0.005,
        )
        .expect("valid");
        let mut r = Drand48::seeded(7);
        let (mut left, mut right) = (0, 0);
        for _ in 0..40 {
            // Particles starting under the ball, within its shadow.
            let start = Vec3::new(
                0.4 * (r.next_f64() as f32 - 0.5),
                0.0,
                0.4 * (r.next_f64() as f32 - 0.5),
            );
            let mut p = start;
            let mut closest = f32::INFINITY;
            for s in 0..60 {
                p = f.trace(p, s as f32 * 0.025, (s + 1) as f32 * 0.025, 5);
                closest = closest.min(ball.signed_distance(p));
            }
            assert!(closest > -0.01, "from {start}: {closest} inside the ball");
            if p.y > 0.75 {
                if p.x < 0.0 { left += 1 } else { right += 1 }
            }
        }
        assert!(
            left >= 10 && right >= 10,
            "past the ball: {left} left, {right} right"
        );
    }

    #[test]
    fn out_of_range_parameters_are_named() {
        let e = Flow::new(1.0, Vec3::ZERO, Vec3::ZERO, vec![], vec![], 0.01).unwrap_err();
        assert!(e.to_string().contains("`up`"), "{e}");
        let e = Flow::new(1.0, Vec3::Y, Vec3::ZERO, vec![], vec![], 0.0).unwrap_err();
        assert!(e.to_string().contains("`step`"), "{e}");
        let bad = Obstacle {
            solid: sphere(Vec3::ZERO, 1.0),
            influence: -1.0,
            surface: 0.0,
        };
        let e = Flow::new(1.0, Vec3::Y, Vec3::ZERO, vec![], vec![bad], 0.01).unwrap_err();
        assert!(e.to_string().contains("`influence`"), "{e}");
        let octave = FlowOctave {
            size: 0.5,
            strength: f32::NAN,
            speed: 0.0,
        };
        let e = Flow::new(1.0, Vec3::Y, Vec3::ZERO, vec![octave], vec![], 0.01).unwrap_err();
        assert!(e.to_string().contains("`strength`"), "{e}");
    }
}
