//! A solid's signed distance sampled on a lattice about it and looked up trilinearly: what a
//! flow asks of a mesh obstacle at every potential it evaluates (thousands a leaf), where
//! the mesh's own distance costs a search of its triangles and a winding number.
//!
//! The lattice covers the solid's box grown by `reach` (beyond which the asker needs no
//! more than "at least `reach` away") with nodes `cell` apart, at most
//! [`MAX_SAMPLED_NODES`] along an axis (the cell grows to fit); each node holds the exact
//! signed distance, clamped to `±2 · reach`. Outside the lattice the distance is `2 · reach`
//! (the lattice holds the solid). Within `exact` of the surface (by the sampled distance)
//! the solid's own distance is returned: a trilinear distance bends the level sets near a
//! mesh's edges and corners (their curvature there is one over the distance), where a flow
//! needs their true normal. Whether a point is inside is the sampled sign where the
//! sampled distance is more than a cell's diagonal from 0 (the distance is 1-Lipschitz, so
//! there the sign is the solid's), else the solid's own test.

use std::sync::Arc;

use glam::{UVec3, Vec3};
use rayon::prelude::*;

use super::Solid;

/// Most nodes a [`SampledDistance`] has along an axis.
pub const MAX_SAMPLED_NODES: u32 = 128;

/// A solid's signed distance on a lattice (the module's construction).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledDistance {
    solid: Solid,
    origin: Vec3,
    cell: f32,
    dims: UVec3,
    values: Arc<Vec<f32>>,
    far: f32,
    exact: f32,
}

impl SampledDistance {
    /// `solid`'s signed distance out to `reach` (world units, > 0), nodes at least `cell`
    /// apart (> 0), the solid's own within `exact` of its surface.
    pub fn new(solid: Solid, reach: f32, cell: f32, exact: f32) -> Self {
        let b = solid.bounds();
        let margin = Vec3::splat(reach + cell);
        let (lo, hi) = (b.min - margin, b.max + margin);
        let size = (hi - lo).max(Vec3::splat(cell));
        let cell = cell.max(size.max_element() / (MAX_SAMPLED_NODES - 1) as f32);
        let dims = ((size / cell).ceil().as_uvec3() + UVec3::ONE)
            .min(UVec3::splat(MAX_SAMPLED_NODES))
            .max(UVec3::splat(2));
        let far = 2.0 * reach;
        let values: Vec<f32> = (0..(dims.x * dims.y * dims.z) as usize)
            .into_par_iter()
            .map(|i| {
                let i = i as u32;
                let ijk = UVec3::new(i / (dims.y * dims.z), (i / dims.z) % dims.y, i % dims.z);
                let p = lo + ijk.as_vec3() * cell;
                solid.signed_distance_within(p, far).clamp(-far, far)
            })
            .collect();
        Self {
            solid,
            origin: lo,
            cell,
            dims,
            values: Arc::new(values),
            far,
            exact: exact.max(0.0),
        }
    }

    /// The solid sampled.
    pub fn solid(&self) -> &Solid {
        &self.solid
    }

    /// The nodes' spacing, world units.
    pub fn cell(&self) -> f32 {
        self.cell
    }

    /// The signed distance at `p`: the solid's own within `exact` of the surface, else
    /// trilinear between the nodes; `2 · reach` outside the lattice.
    #[inline]
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        let d = self.sampled(p);
        if d.abs() < self.exact + self.cell {
            self.solid.signed_distance_within(p, self.far)
        } else {
            d
        }
    }

    /// The trilinear distance at `p` (`2 · reach` outside the lattice).
    #[inline]
    fn sampled(&self, p: Vec3) -> f32 {
        let d = self.dims;
        let x = (p - self.origin) / self.cell;
        let top = (d - UVec3::ONE).as_vec3();
        if !(x.cmpge(Vec3::ZERO).all() && x.cmple(top).all()) {
            return self.far;
        }
        let i = x.as_uvec3().min(d - UVec3::splat(2));
        let t = x - i.as_vec3();
        let (sx, sy) = ((d.y * d.z) as usize, d.z as usize);
        let base = i.x as usize * sx + i.y as usize * sy + i.z as usize;
        let v = &self.values;
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let edge = |o: usize| lerp(v[o], v[o + sy], t.y);
        let face = |o: usize| lerp(edge(o), edge(o + sx), t.x);
        lerp(face(base), face(base + 1), t.z)
    }

    /// True when `p` is inside the solid: the sampled sign away from the surface, the
    /// solid's own test within a cell's diagonal of it.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        let d = self.sampled(p);
        if d.abs() > self.cell * 1.75 {
            d < 0.0
        } else {
            self.solid.contains(p)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Placement, SolidShape};

    /// A closed octahedron of "radius" `0.6` about a point, turned.
    fn octahedron() -> Solid {
        Solid {
            shape: SolidShape::Mesh(Arc::new(super::super::triangles::tests::octahedron())),
            placement: Placement::new(Vec3::new(0.2, 0.5, -0.1), Vec3::new(10.0, 30.0, 0.0), 0.6),
        }
    }

    #[test]
    fn the_sampled_distance_is_the_solids_within_a_cell() {
        let solid = octahedron();
        let s = SampledDistance::new(solid.clone(), 0.3, 0.02, 0.0);
        let mut r = crate::drand48::Drand48::seeded(7);
        let mut u = || r.next_f64() as f32 * 2.0 - 1.0;
        let (mut near, mut far) = (0, 0);
        for _ in 0..4000 {
            let p = Vec3::new(0.2, 0.5, -0.1) + Vec3::new(u(), u(), u()) * 1.2;
            let exact = solid.signed_distance(p);
            let sampled = s.signed_distance(p);
            if exact.abs() < 0.3 {
                near += 1;
                assert!(
                    (exact - sampled).abs() <= s.cell(),
                    "{p}: {exact} vs {sampled}"
                );
            } else {
                far += 1;
                assert!(sampled.abs() >= 0.3 - s.cell() && sampled.signum() == exact.signum());
            }
            assert_eq!(s.contains(p), solid.contains(p), "{p}: inside");
        }
        assert!(near > 300 && far > 300, "{near} near, {far} far");
    }
}
