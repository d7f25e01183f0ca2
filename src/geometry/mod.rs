//! Solid geometry of a scene: the surfaces composited with the gas (planes, disks, spheres,
//! boxes, cylinders, tori) and the teacup group built from them. Below both the renderer,
//! which shades them, and the shadow tables, which they occlude.

mod mesh;
mod surface;
pub(crate) mod teacup;

pub use mesh::{FAR_PLANE, Mesh, SEGMENTS, surface_obj, tessellate, to_obj};
pub use surface::{
    Hit, Material, NoOccluders, Occluder, SURFACE_EPSILON, Shape, Surface, Surfaces,
};
