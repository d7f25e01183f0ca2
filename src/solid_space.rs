//! Solid spaces ("A Procedural Framework: Solid Spaces"): a gas object is a volume density
//! function evaluated through the object's own noise space.
//!
//! "I allow the user to input scale and translation factors for each object to position
//! the object in the noise space." The mapping belongs to the object, not to the model: a
//! [`GasObject`] holds a model, its [`NoiseSpace`] and its world bounds, and hands each model
//! both points the chapter's procedures take, `pnt` (noise space) and `pnt_world`.

use glam::Vec3;

use crate::aabb::Aabb;
use crate::vdf::Vdf;

/// The per-object map from world space to noise (turbulence) space:
/// `pnt = pnt_world · scale + translation`, per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseSpace {
    /// Noise-space units per world unit, per axis.
    pub scale: Vec3,
    /// Added after scaling.
    pub translation: Vec3,
}

impl Default for NoiseSpace {
    /// Noise space equal to world space.
    fn default() -> Self {
        Self {
            scale: Vec3::ONE,
            translation: Vec3::ZERO,
        }
    }
}

impl NoiseSpace {
    /// The noise-space point of a world point.
    #[inline]
    pub fn to_noise(&self, world: Vec3) -> Vec3 {
        world * self.scale + self.translation
    }

    /// The size in noise space of a world-space cell of `world_size` per axis: the largest
    /// of its scaled extents, so turbulence summed down to it holds no detail finer than
    /// the cell on any axis.
    pub fn noise_size_of(&self, world_size: Vec3) -> f32 {
        (world_size * self.scale).abs().max_element()
    }
}

/// A gas in the scene: a volume density function placed in world space.
///
/// The density is exactly 0 outside [`bounds`](Self::bounds), which is the object's world
/// box clipped to the model's own support.
pub struct GasObject {
    vdf: Box<dyn Vdf>,
    space: NoiseSpace,
    bounds: Aabb,
}

impl GasObject {
    /// The object with model `vdf`, noise space `space`, limited to `world_bounds`.
    pub fn new(vdf: Box<dyn Vdf>, space: NoiseSpace, world_bounds: Aabb) -> Self {
        let bounds = world_bounds.intersect(&vdf.support());
        Self { vdf, space, bounds }
    }

    /// The density at a world point.
    #[inline]
    pub fn density(&self, world: Vec3) -> f32 {
        if !self.bounds.contains(world) {
            return 0.0;
        }
        self.vdf.density(self.space.to_noise(world), world)
    }

    /// False only when the density is exactly 0 everywhere in the world box `region`.
    pub fn may_be_nonzero(&self, region: &Aabb) -> bool {
        let r = region.intersect(&self.bounds);
        if r.is_empty() {
            return false;
        }
        let (a, b) = (self.space.to_noise(r.min), self.space.to_noise(r.max));
        self.vdf.may_be_nonzero(&Aabb::new(a.min(b), a.max(b)), &r)
    }

    /// A conservative world box outside which the density is exactly 0 (may be empty).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The object's noise space.
    pub fn noise_space(&self) -> &NoiseSpace {
        &self.space
    }

    /// The model.
    pub fn vdf(&self) -> &dyn Vdf {
        self.vdf.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct One;
    impl Vdf for One {
        fn density(&self, pnt: Vec3, _world: Vec3) -> f32 {
            pnt.x
        }
        fn support(&self) -> Aabb {
            Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
        }
    }

    #[test]
    fn object_maps_to_noise_space_and_clips() {
        let space = NoiseSpace {
            scale: Vec3::new(2.0, 1.0, 1.0),
            translation: Vec3::new(10.0, 0.0, 0.0),
        };
        let obj = GasObject::new(
            Box::new(One),
            space,
            Aabb::new(Vec3::ZERO, Vec3::splat(5.0)),
        );
        assert_eq!(obj.bounds(), Aabb::new(Vec3::ZERO, Vec3::ONE));
        assert_eq!(obj.density(Vec3::new(0.5, 0.5, 0.5)), 11.0);
        assert_eq!(obj.density(Vec3::new(-0.5, 0.5, 0.5)), 0.0);
        assert_eq!(obj.density(Vec3::new(0.5, 1.5, 0.5)), 0.0);
        assert_eq!(space.noise_size_of(Vec3::splat(0.1)), 0.2);
    }
}
