//! Solid geometry of a scene: the surfaces composited with the gas (planes, disks, spheres,
//! boxes, cylinders, tori) and the teacup group built from them. Below both the renderer,
//! which shades them, and the shadow tables, which they occlude.

pub mod mesh;
pub mod surface;
pub mod teacup;

pub use surface::{Hit, Material, SURFACE_EPSILON, Shape, Surface, Surfaces};
