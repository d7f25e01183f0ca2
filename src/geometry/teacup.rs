//! The teacup group (Figures 7.2 and 7.3): a thin-walled open cup with a bottom and a rim,
//! tea inside, a torus handle, a saucer, and a table plane under it, built from the
//! primitives of [`surface`](super::surface).
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `radius` | – | outer radius of the cup |
//! | `height` | – | height of the cup from its base to the rim |
//! | `wall` | 0.06 · radius | wall thickness (also the thickness of the bottom) |
//! | `tea_level` | 0.9 · height | height of the tea's surface above the base |
//! | `tea_color` | (0.25, 0.12, 0.05) | colour of the tea |
//! | `saucer_radius` | 1.7 · radius | radius of the saucer |
//! | `table` | true | whether a table plane carries the saucer |
//! | `table_color` | (0.55, 0.40, 0.28) | colour of the table |
//! | `position` | (0, 0, 0) | world position of the centre of the cup's base |
//!
//! The cup, saucer and handle take the surface's `color`, `specular` and `shininess`.

use glam::{Quat, Vec3};

use super::surface::{Material, Shape, Surface};

/// The teacup's parts in world space.
#[allow(clippy::too_many_arguments)]
pub(crate) fn teacup(
    radius: f32,
    height: f32,
    wall: Option<f32>,
    tea_level: Option<f32>,
    tea_color: Option<Vec3>,
    saucer_radius: Option<f32>,
    table: Option<Vec3>,
    placement: &Surface,
) -> Vec<Surface> {
    let china = placement.material;
    // Validation keeps the wall below half the radius and the height; the clamps only keep
    // a cup built from unchecked values well formed.
    let wall = wall
        .unwrap_or(0.06 * radius)
        .min(radius * 0.5)
        .min(height * 0.5);
    let tea = Material {
        color: tea_color.unwrap_or(Vec3::new(0.25, 0.12, 0.05)),
        specular: 0.3,
        shininess: 64.0,
    };
    let inner = radius - wall;
    let tea_level = tea_level.unwrap_or(0.9 * height).max(wall).min(height);
    let saucer_radius = saucer_radius.unwrap_or(1.7 * radius);
    let saucer_thickness = 0.05 * radius;
    let minor = 0.05 * height;
    let major = 0.28 * height;
    let flat = Quat::IDENTITY;
    // Local parts: (shape, translation, rotation, material).
    let mut parts = vec![
        (
            Shape::Cylinder {
                radius,
                height,
                capped: false,
            },
            Vec3::ZERO,
            flat,
            china,
        ),
        (
            Shape::Cylinder {
                radius: inner,
                height: height - wall,
                capped: false,
            },
            Vec3::new(0.0, wall, 0.0),
            flat,
            china,
        ),
        (
            Shape::Disk {
                radius,
                inner_radius: inner,
            },
            Vec3::new(0.0, height, 0.0),
            flat,
            china,
        ),
        (
            Shape::Disk {
                radius,
                inner_radius: 0.0,
            },
            Vec3::ZERO,
            flat,
            china,
        ),
        (
            Shape::Disk {
                radius: inner,
                inner_radius: 0.0,
            },
            Vec3::new(0.0, tea_level, 0.0),
            flat,
            tea,
        ),
        // The handle: a vertical ring whose inner edge sits inside the wall.
        (
            Shape::Torus { major, minor },
            Vec3::new(radius + major + minor - 0.5 * wall, 0.55 * height, 0.0),
            Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
            china,
        ),
        (
            Shape::Cylinder {
                radius: saucer_radius,
                height: saucer_thickness,
                capped: true,
            },
            Vec3::new(0.0, -saucer_thickness, 0.0),
            flat,
            china,
        ),
    ];
    if let Some(color) = table {
        let wood = Material {
            color,
            specular: 0.0,
            shininess: 1.0,
        };
        parts.push((
            Shape::Plane { half_size: None },
            Vec3::new(0.0, -saucer_thickness, 0.0),
            flat,
            wood,
        ));
    }
    parts
        .into_iter()
        .map(|(shape, t, r, material)| Surface {
            shape,
            rotation: placement.rotation * r,
            translation: placement.rotation * (t * placement.scale) + placement.translation,
            scale: placement.scale,
            material,
        })
        .collect()
}
