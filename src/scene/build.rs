//! Descriptions become runtime objects: a preset's model, object and `[animation]` become
//! a [`GasObject`] for a frame's [`Sampling`] (its noise lattice, noise space, motion and
//! turbulence), its `[[light]]` entries [`Light`]s, its `[[surface]]` entries [`Surfaces`]
//! (the teacup group expanded into its parts), its render settings a [`TableSize`]. The
//! descriptions have been validated; nothing here fails.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry::{Material, Shape, Surface, Surfaces, teacup};
use crate::light::{Light, LightShape};
use crate::noise::{NoiseLattice, Turbulence};
use crate::preset::{
    LightKind, LightSpec, ObjectSpec, Preset, RenderSpec, Sampling, SurfaceKind, SurfaceSpec,
};
use crate::shadow::TableSize;
use crate::solid_space::{GasObject, Motion, NoiseSpace};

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
/// motion ([`Motion`]); time 0 is the still, value for value.
pub fn gas_object(p: &Preset, sampling: &Sampling) -> GasObject {
    let motion = motion(p);
    let t = sampling.time;
    let mut turbulence = Turbulence::new(lattice(&p.object), sampling.pixel_size);
    if t != 0.0 {
        turbulence = turbulence.with_offsets(|k, f| motion.octave_offset(k, f, t));
    }
    let space = noise_space(&p.object);
    let rise = space.world_velocity(motion.velocity).y * t;
    GasObject::new(
        p.model.build_at(turbulence, motion.velocity * t, rise),
        space.at(motion.velocity, t),
        p.bounds(),
    )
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
