//! Where a shape sits in the world: `world = rotation · (scale · local) + translation`, the
//! rotation given as Euler angles in degrees about x, then y, then z (the convention of
//! every placed thing in a preset: surfaces, `[shape]`, vessels).

use glam::{Mat3, Quat, Vec3};

/// The rotation of Euler angles `degrees`, applied about x, then y, then z.
pub fn rotation_from_degrees(degrees: Vec3) -> Quat {
    let r = degrees * (std::f32::consts::PI / 180.0);
    Quat::from_mat3(
        &(Mat3::from_rotation_z(r.z) * Mat3::from_rotation_y(r.y) * Mat3::from_rotation_x(r.x)),
    )
}

/// A similarity transform from a shape's local frame to the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    rotation: Quat,
    inverse: Quat,
    translation: Vec3,
    scale: f32,
}

impl Default for Placement {
    /// The identity.
    fn default() -> Self {
        Self::new(Vec3::ZERO, Vec3::ZERO, 1.0)
    }
}

impl Placement {
    /// The placement at `translation`, rotated by Euler angles `rotation_deg` (degrees,
    /// about x, then y, then z), uniformly scaled by `scale` (> 0).
    pub fn new(translation: Vec3, rotation_deg: Vec3, scale: f32) -> Self {
        let rotation = rotation_from_degrees(rotation_deg);
        Self {
            rotation,
            inverse: rotation.inverse(),
            translation,
            scale,
        }
    }

    /// The local point of world point `p`.
    #[inline]
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        self.inverse * (p - self.translation) / self.scale
    }

    /// The world point of local point `p`.
    #[inline]
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        self.rotation * (p * self.scale) + self.translation
    }

    /// The placement's numbers as bits (rotation, translation, scale): equal words, the
    /// same placement (a memo's key).
    pub(crate) fn key_words(&self) -> [u32; 8] {
        let q = self.rotation.to_array();
        let t = self.translation.to_array();
        [q[0], q[1], q[2], q[3], t[0], t[1], t[2], self.scale].map(f32::to_bits)
    }

    /// World units per local unit.
    #[inline]
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The rotation.
    pub fn rotation(&self) -> Quat {
        self.rotation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_and_world_are_inverse() {
        let p = Placement::new(Vec3::new(1.0, -2.0, 0.5), Vec3::new(30.0, 45.0, -60.0), 2.5);
        for q in [Vec3::ZERO, Vec3::new(0.3, 0.7, -1.1), Vec3::splat(10.0)] {
            assert!((p.to_local(p.to_world(q)) - q).length() < 1e-5);
        }
        // 90° about y turns +x into −z.
        let r = Placement::new(Vec3::ZERO, Vec3::new(0.0, 90.0, 0.0), 1.0);
        assert!((r.to_world(Vec3::X) - Vec3::NEG_Z).length() < 1e-6);
    }
}
