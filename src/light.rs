//! Lights: suns (at infinity) and point lights.

use glam::Vec3;

/// Where a light is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightShape {
    /// A light at infinity; `direction` (unit) is the way its light travels.
    Sun {
        /// Unit direction of travel, from the light into the scene.
        direction: Vec3,
    },
    /// A light at a point, its intensity falling off as 1/r².
    Point {
        /// World position.
        position: Vec3,
    },
}

/// A light.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Unique name (the shadow grid is `shadow.<name>`).
    pub name: String,
    /// Sun or point.
    pub shape: LightShape,
    /// RGB: irradiance for a sun, intensity for a point light.
    pub intensity: Vec3,
}

impl Light {
    /// The unit direction from `p` toward the light, and the distance to it (∞ for a sun).
    #[inline]
    pub fn toward(&self, p: Vec3) -> (Vec3, f32) {
        match self.shape {
            LightShape::Sun { direction } => (-direction, f32::INFINITY),
            LightShape::Point { position } => {
                let d = position - p;
                let r = d.length();
                if r > 0.0 { (d / r, r) } else { (Vec3::Y, 0.0) }
            }
        }
    }

    /// `"sun"` or `"point"`.
    pub fn kind_name(&self) -> &'static str {
        match self.shape {
            LightShape::Sun { .. } => "sun",
            LightShape::Point { .. } => "point",
        }
    }
}
