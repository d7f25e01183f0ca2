//! Descriptions become runtime objects: a preset's model, object and `[animation]` become
//! a [`GasObject`] for a frame's [`Sampling`] (its noise lattice, noise space, motion and
//! turbulence), its `[[light]]` entries [`Light`]s, its `[[surface]]` entries [`Surfaces`]
//! (the teacup group expanded into its parts), its render settings a [`TableSize`]. The
//! descriptions have been validated; nothing here fails.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::flow::{Advection, FlowError, Flowing};
use crate::geometry::{
    Material, Opening, Placement, Shape, Solid, SolidShape, Surface, Surfaces, opening, teacup,
};
use crate::light::{Light, LightShape};
use crate::noise::{NoiseLattice, Turbulence};
use crate::preset::{
    LightKind, LightSpec, ObjectSpec, Preset, RenderSpec, Sampling, ShapeKind, ShapeMode,
    ShapeSpec, SurfaceKind, SurfaceSpec, VesselKind, VesselSpec,
};
use crate::shadow::TableSize;
use crate::solid_space::{GasObject, Motion, NoiseSpace};
use crate::vdf::{Envelope, EnvelopeMode, Enveloped, ModelSpec, Vdf};

/// Colour of the teacup's table when the preset gives none.
const TABLE_COLOR: [f32; 3] = [0.55, 0.40, 0.28];

/// The object's noise space (the chapter's per-object scale and translation).
pub fn noise_space(object: &ObjectSpec) -> NoiseSpace {
    NoiseSpace {
        scale: Vec3::from(object.noise_scale),
        translation: Vec3::from(object.noise_translation),
    }
}

/// The noise lattice: the book's, or one from `object.noise_seed`.
pub fn lattice(object: &ObjectSpec) -> Arc<NoiseLattice> {
    match object.noise_seed {
        None => NoiseLattice::ebert(),
        Some(seed) => Arc::new(NoiseLattice::seeded(seed)),
    }
}

/// The gas's motion: `[animation]`'s velocity and evolution, else the model's.
pub fn motion(p: &Preset) -> Motion {
    Motion {
        velocity: p.velocity(),
        evolution: p.evolution(),
    }
}

/// The gas object of a frame: turbulence down to the sampling's pixel size over the
/// preset's lattice, the solid space moved and the turbulence evolved to its time by the
/// motion ([`Motion`]); time 0 is the still, value for value. The steam's centre and radius
/// come from its `[vessel]`'s opening ([`model`]); the model is wrapped in the `[shape]`'s
/// envelope ([`envelope`]), and the whole carried by the `[flow]` ([`Flowing`]): an error
/// only for a `[flow]` with a mesh obstacle whose mesh was not loaded.
pub fn gas_object(p: &Preset, sampling: &Sampling) -> Result<GasObject, FlowError> {
    let (turbulence, space, motion, t) = frame_space(p, sampling);
    let rise = space.world_velocity(motion.velocity).y * t;
    let mut vdf = model(p).build_at(turbulence.clone(), space.scale, motion.velocity * t, rise);
    if let Some(shape) = &p.shape {
        vdf = match envelope(shape) {
            Some(e) => Box::new(Enveloped::new(vdf, e, turbulence)),
            None => Box::new(Nothing),
        };
    }
    let space = space.at(motion.velocity, t);
    if let Some(f) = &p.flow {
        // A validated flow fails only for a mesh obstacle whose mesh was not loaded.
        let flow = f.build(sampling.voxel_size)?;
        let how = Advection {
            time: t,
            period: f.period,
            steps: f.steps,
            voxel: sampling.voxel_size,
        };
        vdf = Box::new(Flowing::new(vdf, space, flow, &p.bounds(), how));
    }
    Ok(GasObject::new(vdf, space, p.bounds()))
}

/// The turbulence of a frame (down to the sampling's pixel size, evolved to its time), the
/// object's still noise space, the motion and the time: what the gas, its flame and its
/// colour are evaluated through.
fn frame_space(p: &Preset, sampling: &Sampling) -> (Turbulence, NoiseSpace, Motion, f32) {
    let motion = motion(p);
    let t = sampling.time;
    let mut turbulence = Turbulence::new(lattice(&p.object), sampling.pixel_size);
    if t != 0.0 {
        turbulence = turbulence.with_offsets(|k, f| motion.octave_offset(k, f, t));
    }
    (turbulence, noise_space(&p.object), motion, t)
}

/// The flame of the preset's `[emission]` at a frame (over its `[vessel]`'s opening when it
/// has one, [`emission`]), as a gas object whose "density" is the flame (0–1): the same
/// turbulence and moving noise space as the gas, so it rises and flickers with it, within
/// the object's bounds. None without `[emission]`.
pub(crate) fn flame_object(p: &Preset, sampling: &Sampling) -> Option<GasObject> {
    let e = emission(p)?;
    let (turbulence, space, motion, t) = frame_space(p, sampling);
    Some(GasObject::new(
        Box::new(crate::emission::Flame::new(&e, turbulence)),
        space.at(motion.velocity, t),
        p.bounds(),
    ))
}

/// The colour solid space of the preset's `[color]` at a frame (the gas's turbulence and
/// moving noise space). None without `[color]`.
pub(crate) fn color_space(
    p: &Preset,
    sampling: &Sampling,
) -> Option<crate::color_space::ColorSpace> {
    let c = p.color.as_ref()?;
    let (turbulence, space, motion, t) = frame_space(p, sampling);
    Some(crate::color_space::ColorSpace::new(
        c,
        turbulence,
        space.at(motion.velocity, t),
    ))
}

/// A model with no gas: what a `[shape]` whose mesh did not load holds (never after a
/// successful parse of a preset for baking, which loads every mesh).
struct Nothing;

impl Vdf for Nothing {
    fn density(&self, _: Vec3, _: Vec3) -> f32 {
        0.0
    }

    fn support(&self) -> crate::aabb::Aabb {
        crate::aabb::Aabb::new(Vec3::ONE, Vec3::ZERO)
    }
}

/// The preset's model with the steam's or the flame's soot's `center` and `radius` taken
/// from its `[vessel]`: a disk's centre and radius, or the opening of a mesh ([`opening`]),
/// the radius times `spread`.
pub fn model(p: &Preset) -> ModelSpec {
    let mut model = p.model.clone();
    if let Some((center, radius)) = vessel_source(p) {
        match &mut model {
            ModelSpec::Steam(steam) => (steam.center, steam.radius) = (center, radius),
            ModelSpec::Flame(flame) => (flame.center, flame.radius) = (center, radius),
            _ => {}
        }
    }
    model
}

/// The preset's `[emission]` with its source disk's `center` and `radius` filled in: from
/// its `[vessel]` as the model's are ([`model`]), so the flame burns over the vessel's
/// opening; else, each one the preset leaves out, the flame model's (a fire's flame and
/// soot rise from one disk, set once). A `height` left out is the flame model's
/// `flame_height`. None without `[emission]`.
pub fn emission(p: &Preset) -> Option<crate::emission::EmissionParams> {
    let mut e = p.emission.clone()?;
    if let ModelSpec::Flame(flame) = &p.model {
        e.center.get_or_insert(flame.center);
        e.radius.get_or_insert(flame.radius);
        e.height.get_or_insert(flame.flame_height);
    }
    if let Some((center, radius)) = vessel_source(p) {
        (e.center, e.radius) = (Some(center), Some(radius));
    }
    Some(e)
}

/// The source disk a `[vessel]` gives the gas: its opening's centre and its radius times
/// `spread`. None without a vessel, or when its opening is not found.
fn vessel_source(p: &Preset) -> Option<([f32; 3], f32)> {
    let v = p.vessel.as_ref()?;
    let o = vessel_opening(v)?;
    Some((o.center.to_array(), o.radius * v.spread))
}

/// The opening of a `[vessel]`: the disk itself, or the cut of its mesh (none when the mesh
/// is not loaded or the cut finds no loop).
pub fn vessel_opening(v: &VesselSpec) -> Option<Opening> {
    match v.kind {
        VesselKind::Disk => Some(Opening {
            center: Vec3::from(v.position),
            radius: v.radius.unwrap_or(1.0),
        }),
        VesselKind::Mesh => {
            let placement =
                Placement::new(Vec3::from(v.position), Vec3::from(v.rotation_deg), v.scale);
            opening(v.loaded.as_deref()?, &placement)
        }
    }
}

/// The envelope a `[shape]` describes (none when its mesh is not loaded).
pub fn envelope(s: &ShapeSpec) -> Option<Envelope> {
    let shape = match s.kind {
        ShapeKind::Mesh => SolidShape::Mesh(s.loaded.clone()?),
        ShapeKind::Sphere => SolidShape::Sphere {
            radius: s.radius.unwrap_or(1.0),
        },
        ShapeKind::Box => SolidShape::Box {
            half: Vec3::from(s.half_extents.unwrap_or([0.5; 3])),
        },
        ShapeKind::Cylinder => SolidShape::Cylinder {
            radius: s.radius.unwrap_or(1.0),
            height: s.height.unwrap_or(1.0),
        },
        ShapeKind::Torus => SolidShape::Torus {
            major: s.major_radius.unwrap_or(1.0),
            minor: s.minor_radius.unwrap_or(0.25),
        },
    };
    let mode = match s.mode {
        ShapeMode::Inside => EnvelopeMode::Inside,
        ShapeMode::Shell => EnvelopeMode::Shell {
            thickness: s.thickness.unwrap_or(0.0),
        },
    };
    Some(Envelope {
        solid: Solid {
            shape,
            placement: Placement::new(Vec3::from(s.position), Vec3::from(s.rotation_deg), s.scale),
        },
        mode,
        falloff: s.falloff,
        turbulence: s.turbulence,
    })
}

/// The light a `[[light]]` entry describes.
pub fn light(spec: &LightSpec) -> Light {
    let shape = match spec.kind {
        LightKind::Sun => LightShape::Sun {
            direction: Vec3::from(spec.direction.unwrap_or([0.0, -1.0, 0.0]))
                .normalize_or(Vec3::NEG_Y),
        },
        LightKind::Point => LightShape::Point {
            position: Vec3::from(spec.position.unwrap_or([0.0; 3])),
        },
    };
    Light {
        name: spec.name.clone(),
        shape,
        intensity: Vec3::from(spec.intensity),
    }
}

/// How the shadow tables of a render with `render`'s settings are sized: the given
/// resolution, else by accuracy at the render's extinction.
pub fn table_size(render: &RenderSpec) -> TableSize {
    match render.shadow_resolution {
        Some(n) => TableSize::Fixed(n),
        None => TableSize::Accurate {
            tolerance: render.shadow_tolerance,
            extinction: render.extinction,
        },
    }
}

/// The lights of `specs`, in order.
pub fn lights(specs: &[LightSpec]) -> Vec<Light> {
    specs.iter().map(light).collect()
}

/// The surfaces `[[surface]]` entries describe, the teacup group expanded into its parts.
pub fn surfaces(specs: &[SurfaceSpec]) -> Surfaces {
    let mut list = Vec::new();
    for s in specs {
        let material = Material {
            color: Vec3::from(s.color),
            specular: s.specular,
            shininess: s.shininess,
        };
        let shape = match s.kind {
            SurfaceKind::Plane => Shape::Plane {
                half_size: s.size.map(Vec2::from),
            },
            SurfaceKind::Disk => Shape::Disk {
                radius: s.radius.unwrap_or(1.0),
                inner_radius: s.inner_radius.unwrap_or(0.0),
            },
            SurfaceKind::Sphere => Shape::Sphere {
                radius: s.radius.unwrap_or(1.0),
            },
            SurfaceKind::Box => Shape::Box {
                half: Vec3::from(s.half_extents.unwrap_or([0.5; 3])),
            },
            SurfaceKind::Cylinder => Shape::Cylinder {
                radius: s.radius.unwrap_or(1.0),
                height: s.height.unwrap_or(1.0),
                capped: s.capped.unwrap_or(false),
            },
            SurfaceKind::Torus => Shape::Torus {
                major: s.major_radius.unwrap_or(1.0),
                minor: s.minor_radius.unwrap_or(0.25),
            },
            SurfaceKind::Teacup => Shape::Sphere { radius: 0.0 },
            // A mesh that did not load (never after a successful parse) draws nothing.
            SurfaceKind::Mesh => match &s.loaded {
                Some(mesh) => Shape::Mesh(mesh.clone()),
                None => continue,
            },
        };
        let placed = Surface::placed(
            shape,
            Vec3::from(s.position),
            Vec3::from(s.rotation_deg),
            s.scale,
            material,
        );
        if s.kind == SurfaceKind::Teacup {
            let table =
                (s.table != Some(false)).then(|| Vec3::from(s.table_color.unwrap_or(TABLE_COLOR)));
            list.extend(teacup::teacup(
                s.radius.unwrap_or(0.5),
                s.height.unwrap_or(0.6),
                s.wall,
                s.tea_level,
                s.tea_color.map(Vec3::from),
                s.saucer_radius,
                table,
                &placed,
            ));
        } else {
            list.push(placed);
        }
    }
    Surfaces::new(list)
}
