//! Solid spaces ("A Procedural Framework: Solid Spaces"): a gas object is a volume density
//! function evaluated through the object's own noise space.
//!
//! "I allow the user to input scale and translation factors for each object to position
//! the object in the noise space." The mapping belongs to the object, not to the model: a
//! [`GasObject`] holds a model, its [`NoiseSpace`] and its world bounds, and hands each model
//! both points the chapter's procedures take, `pnt` (noise space) and `pnt_world`.

use glam::{IVec3, Vec3};

use crate::aabb::Aabb;
use crate::vdf::{PointBlock, Restriction, Vdf, VoxelBlock};

pub use crate::noise_space::NoiseSpace;

/// The motion of a solid space: how the gas moves through its fixed envelope in time.
///
/// The chapter animates a gas by moving its solid space through the object (it gives no
/// listing for it): the object and its shaping stay where they are, while the point at
/// which noise and turbulence are evaluated moves. At time `t` (seconds):
///
/// - **Flow**: the noise-space point is the still's minus `velocity · t`, so the gas's
///   features move with `velocity` noise-space units per second — `velocity / noise_scale`
///   world units per second ([`NoiseSpace::world_velocity`]). This is the smoke's
///   `parms[7]`, "speed for rising" (2.0 up), the steam's rise and the fog's wind.
/// - **Evolution**: turbulence octave `k` (frequency `f = 2^k`) drifts further, relative to
///   the flow, by `evolution · f^(-1/3)` noise units per second along its own fixed direction:
///   Kolmogorov's scaling of eddy speeds with size (`u ∝ ℓ^{1/3}`), so a small eddy turns
///   over in a shorter time than a large one (`ℓ/u ∝ ℓ^{2/3}`) and the structure changes
///   shape, not only place. The offsets are added in each octave's lattice coordinates
///   ([`crate::noise::Turbulence::with_offsets`]).
/// - The smoke column's helix advances upward with the flow (see its model).
///
/// Frame `f` of a sequence is at `t = (f − 1) / fps`: frame 1 is the still, value for value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Noise-space units per second the solid space's features move.
    pub velocity: Vec3,
    /// Noise-space units per second of the coarsest octave's drift relative to the flow.
    pub evolution: f32,
}

impl Motion {
    /// The drift of octave `k` (of lattice frequency `frequency`) at time `t`, in that
    /// octave's lattice units.
    pub fn octave_offset(&self, k: usize, frequency: f32, t: f32) -> Vec3 {
        if t == 0.0 || self.evolution == 0.0 {
            return Vec3::ZERO;
        }
        // Fixed directions, one per octave, spread by the golden angle.
        let a = k as f32 * 2.399_963 + 0.5;
        let direction = Vec3::new(a.cos(), 0.5 * (1.7 * a).sin(), a.sin()).normalize();
        direction * (self.evolution * t * frequency.powf(2.0 / 3.0))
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

    /// The block of the voxels `lo..=hi` of cubic voxels of `voxel_size`, in this object.
    pub fn block(&self, lo: IVec3, hi: IVec3, voxel_size: f64) -> VoxelBlock<'_> {
        VoxelBlock {
            lo,
            hi,
            voxel_size,
            space: &self.space,
            bounds: &self.bounds,
        }
    }

    /// The model to evaluate over the world box `region` ([`Vdf::restrict`]): `None` when
    /// the density is exactly 0 throughout, else the model or one that gives exactly its
    /// values there at less cost.
    pub fn restrict(&self, region: &Aabb) -> Option<&dyn Vdf> {
        let r = region.intersect(&self.bounds);
        if r.is_empty() {
            return None;
        }
        let (a, b) = (self.space.to_noise(r.min), self.space.to_noise(r.max));
        match self.vdf.restrict(&Aabb::new(a.min(b), a.max(b)), &r) {
            Restriction::Empty => None,
            Restriction::Whole => Some(self.vdf.as_ref()),
            Restriction::Model(m) => Some(m),
        }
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

    /// The velocity (world units per second) of the gas's features at `world` when its
    /// solid space flows at `flow` world units per second ([`Vdf::velocity`]).
    pub fn velocity(&self, world: Vec3, flow: Vec3) -> Vec3 {
        self.vdf.velocity(world, flow)
    }

    /// The velocities of a block of points ([`Vdf::velocity_block`]).
    pub fn velocity_block(&self, block: &PointBlock<'_>, flow: Vec3, out: &mut [Vec3]) {
        self.vdf.velocity_block(block, flow, out)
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
