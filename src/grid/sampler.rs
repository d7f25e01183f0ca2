//! Trilinear sampling of a grid, with voxel values at integer index coordinates (OpenVDB's
//! `BoxSampler` convention): index point `x` interpolates the eight voxels around it, and
//! inactive voxels contribute their stored value (the background, 0, for fog volumes).

use glam::{IVec3, Vec3};

use super::transform::Transform;
use super::tree::{Accessor, Tree};

/// Samples a tree trilinearly, caching the last leaf it touched.
pub struct BoxSampler<'a> {
    accessor: Accessor<'a>,
    transform: &'a Transform,
}

impl<'a> BoxSampler<'a> {
    /// A sampler of `tree` placed by `transform`.
    pub fn new(tree: &'a Tree, transform: &'a Transform) -> Self {
        Self {
            accessor: tree.accessor(),
            transform,
        }
    }

    /// The trilinear value at index-space point `x`.
    #[inline]
    pub fn sample_index(&mut self, x: Vec3) -> f32 {
        let f = x.floor();
        let i = f.as_ivec3();
        let t = x - f;
        let mut v = [0.0f32; 8];
        for (n, slot) in v.iter_mut().enumerate() {
            let c = IVec3::new((n >> 2) as i32 & 1, (n >> 1) as i32 & 1, n as i32 & 1);
            *slot = self.accessor.get(i + c);
        }
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let x00 = lerp(v[0], v[4], t.x);
        let x01 = lerp(v[1], v[5], t.x);
        let x10 = lerp(v[2], v[6], t.x);
        let x11 = lerp(v[3], v[7], t.x);
        lerp(lerp(x00, x01, t.z), lerp(x10, x11, t.z), t.y)
    }

    /// The trilinear value at a world point.
    #[inline]
    pub fn sample_world(&mut self, p: Vec3) -> f32 {
        let x = self.transform.world_to_index(p.as_dvec3());
        self.sample_index(x.as_vec3())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_voxel_centres() {
        let mut tree = Tree::new(0.0);
        tree.set(IVec3::new(0, 0, 0), 1.0);
        tree.set(IVec3::new(1, 0, 0), 3.0);
        tree.set(IVec3::new(7, 7, 7), 2.0);
        tree.set(IVec3::new(8, 8, 8), 4.0);
        let t = Transform::uniform(0.5);
        let mut s = BoxSampler::new(&tree, &t);
        assert_eq!(s.sample_index(Vec3::ZERO), 1.0);
        assert_eq!(s.sample_index(Vec3::new(0.5, 0.0, 0.0)), 2.0);
        assert_eq!(s.sample_index(Vec3::new(0.25, 0.0, 0.0)), 1.5);
        assert_eq!(s.sample_world(Vec3::new(0.25, 0.0, 0.0)), 2.0);
        // Across a leaf boundary: the midpoint of (7,7,7)..(8,8,8) averages the 8 corners.
        assert!((s.sample_index(Vec3::splat(7.5)) - (2.0 + 4.0) / 8.0).abs() < 1e-6);
        assert_eq!(s.sample_index(Vec3::splat(-5.0)), 0.0);
    }
}
