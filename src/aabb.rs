//! Axis-aligned boxes in world space: object bounds and the support of a density.

use glam::Vec3;

/// A closed axis-aligned box `[min, max]`. A box with `min > max` on any axis is empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The lowest corner.
    pub min: Vec3,
    /// The highest corner.
    pub max: Vec3,
}

impl Aabb {
    /// All of space: the support of a density that is not zero anywhere in particular.
    pub const EVERYWHERE: Aabb = Aabb {
        min: Vec3::splat(f32::NEG_INFINITY),
        max: Vec3::splat(f32::INFINITY),
    };

    /// The box with corners `min` and `max`.
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// The box of the given centre and half extents.
    pub fn centered(center: Vec3, half: Vec3) -> Self {
        Self::new(center - half, center + half)
    }

    /// True when no point lies inside (some `min > max`, or a NaN corner).
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// True when every corner is a finite number.
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// True when `p` lies inside or on the boundary.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The common part of two boxes (possibly empty).
    pub fn intersect(&self, other: &Aabb) -> Aabb {
        Aabb::new(self.min.max(other.min), self.max.min(other.max))
    }

    /// The box's extent `max - min` per axis.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// The box's centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contains_intersect_empty() {
        let a = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert!(a.contains(Vec3::splat(0.5)) && a.contains(Vec3::ONE));
        assert!(!a.contains(Vec3::new(0.5, 1.01, 0.5)));
        let b = Aabb::new(Vec3::splat(0.5), Vec3::splat(2.0));
        assert_eq!(a.intersect(&b), Aabb::new(Vec3::splat(0.5), Vec3::ONE));
        let c = Aabb::new(Vec3::splat(3.0), Vec3::splat(4.0));
        assert!(a.intersect(&c).is_empty());
        assert!(!Aabb::EVERYWHERE.is_empty() && !Aabb::EVERYWHERE.is_finite());
        assert!(Aabb::new(Vec3::splat(f32::NAN), Vec3::ONE).is_empty());
        assert_eq!(Aabb::EVERYWHERE.intersect(&a), a);
    }
}
