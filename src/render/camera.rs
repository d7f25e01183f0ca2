//! A pinhole camera: position, look-at point, up, vertical field of view, image size.

use glam::Vec3;

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// tan(vfov / 2).
    tan_half: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// A camera at `position` looking at `look_at`, `up` roughly up, vertical field of view
    /// `fov_deg`, for a `width × height` image.
    pub fn new(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        fov_deg: f32,
        width: u32,
        height: u32,
    ) -> Self {
        let forward = (look_at - position).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(up).normalize_or(Vec3::X);
        let up = right.cross(forward);
        Self {
            position,
            forward,
            right,
            up,
            tan_half: (fov_deg.to_radians() * 0.5).tan(),
            width,
            height,
        }
    }

    /// The unit direction through image point `(x, y)` in pixels (0,0 the top-left corner).
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Vec3 {
        let aspect = self.width as f32 / self.height as f32;
        let sx = (2.0 * x / self.width as f32 - 1.0) * self.tan_half * aspect;
        let sy = (1.0 - 2.0 * y / self.height as f32) * self.tan_half;
        (self.forward + self.right * sx + self.up * sy).normalize()
    }

    /// The viewing direction.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The image's weight of a small volume of gas at `p`, per unit volume, up to a
    /// constant: 0 outside the view; else `cos³ θ / d²` (θ off the axis, d the distance),
    /// the pixels a pinhole gives a volume element there (its solid angle over the
    /// squared distance, pixels per solid angle falling as cos³ θ off the axis).
    pub fn image_weight(&self, p: Vec3) -> f32 {
        let v = p - self.position;
        let d2 = v.length_squared();
        if d2 <= 0.0 || !d2.is_finite() {
            return 0.0;
        }
        let dir = v / d2.sqrt();
        let z = dir.dot(self.forward);
        if z <= 0.0 {
            return 0.0;
        }
        let aspect = self.width as f32 / self.height.max(1) as f32;
        let sx = dir.dot(self.right) / (z * self.tan_half * aspect);
        let sy = dir.dot(self.up) / (z * self.tan_half);
        if sx.abs() > 1.0 || sy.abs() > 1.0 {
            return 0.0;
        }
        z * z * z / d2
    }

    /// The vertical field of view in degrees.
    pub fn fov_deg(&self) -> f32 {
        2.0 * self.tan_half.atan().to_degrees()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_and_corners() {
        let c = Camera::new(
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::ZERO,
            Vec3::Y,
            90.0,
            200,
            100,
        );
        assert!((c.ray(100.0, 50.0) - Vec3::NEG_Z).length() < 1e-6);
        // The top edge is 45° up with a 90° vertical field of view.
        let top = c.ray(100.0, 0.0);
        assert!((top.y - top.z.abs()).abs() < 1e-5 && top.y > 0.0);
        // The right edge is at x = 2 (aspect 2) for z = -1.
        let r = c.ray(200.0, 50.0);
        assert!((r.x / -r.z - 2.0).abs() < 1e-5);
        assert!((c.fov_deg() - 90.0).abs() < 1e-4);
    }
}
