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
//! The cup, saucer and handle take the surface's `color`, `specular` and `shininess`. The
//! handle is a ring in the xy plane of radius 0.28 · height and tube 0.05 · height, centred
//! 0.55 · height up with its inner edge half the wall into the cup; the saucer is
//! 0.05 · radius thick, under the base.
//!
//! The same cup is a solid for a flow's obstacle (`[[flow.obstacle]] type = "teacup"`, the
//! same keys and defaults): its walls with the tea in them, the handle and the saucer
//! ([`Teacup::signed_distance`]); the table is not part of it.

use glam::{Quat, Vec2, Vec3};

use super::surface::{Material, Shape, Surface};
use crate::aabb::Aabb;

/// The cup's dimensions, the defaults applied: what its surfaces (the teacup group) and its solid
/// (a flow's obstacle, [`Teacup::signed_distance`]) are both made from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Teacup {
    /// Outer radius.
    pub radius: f32,
    /// Height from the base to the rim.
    pub height: f32,
    /// Wall thickness (and the bottom's).
    pub wall: f32,
    /// Height of the tea's surface above the base.
    pub tea_level: f32,
    /// Radius of the saucer.
    pub saucer_radius: f32,
}

impl Teacup {
    /// The cup of outer `radius` and `height`, the others defaulted as the module's table
    /// says. Validation keeps the wall below half the radius and the height; the clamps only
    /// keep a cup built from unchecked values well formed.
    pub fn new(
        radius: f32,
        height: f32,
        wall: Option<f32>,
        tea_level: Option<f32>,
        saucer_radius: Option<f32>,
    ) -> Self {
        let wall = wall
            .unwrap_or(0.06 * radius)
            .min(radius * 0.5)
            .min(height * 0.5);
        Self {
            radius,
            height,
            wall,
            tea_level: tea_level.unwrap_or(0.9 * height).max(wall).min(height),
            saucer_radius: saucer_radius.unwrap_or(1.7 * radius),
        }
    }

    /// The saucer's thickness (its top is the cup's base).
    fn saucer_thickness(&self) -> f32 {
        0.05 * self.radius
    }

    /// The handle: a vertical ring (in the xy plane) whose inner edge sits inside the wall:
    /// its centre, ring radius and tube radius.
    fn handle(&self) -> (Vec3, f32, f32) {
        let (major, minor) = (0.28 * self.height, 0.05 * self.height);
        let x = self.radius + major + minor - 0.5 * self.wall;
        (Vec3::new(x, 0.55 * self.height, 0.0), major, minor)
    }

    /// The signed distance at `p` (the cup's frame: the base's centre at the origin, y up)
    /// to the solid a flow goes around: the walls and the tea inside them (the cavity open
    /// from the tea's surface up), the handle and the saucer. Exact outside each part; the
    /// union of parts and the cavity's cut are bounds of the distance (Quílez's union and
    /// subtraction), so its gradient is a distance's gradient wherever it is smooth.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        // A closed cylinder along y from `base` of `radius` and `height`.
        let cylinder = |p: Vec3, base: f32, radius: f32, height: f32| {
            let h = 0.5 * height;
            let d = Vec2::new(
                Vec2::new(p.x, p.z).length() - radius,
                (p.y - base - h).abs() - h,
            );
            d.max_element().min(0.0) + d.max(Vec2::ZERO).length()
        };
        let cup = cylinder(p, 0.0, self.radius, self.height);
        // The cavity reaches a wall's thickness past the rim, so the rim is open.
        let cavity = cylinder(
            p,
            self.tea_level,
            self.radius - self.wall,
            self.height - self.tea_level + self.wall,
        );
        let walls = cup.max(-cavity);
        let (c, major, minor) = self.handle();
        // The ring about the handle's local y, turned to the xy plane: local (x, z, −y).
        let d = p - c;
        let handle = Vec2::new(Vec2::new(d.x, -d.y).length() - major, d.z).length() - minor;
        let t = self.saucer_thickness();
        let saucer = cylinder(p, -t, self.saucer_radius, t);
        walls.min(handle).min(saucer)
    }

    /// A box holding the solid, in the cup's frame.
    pub fn bounds(&self) -> Aabb {
        let (c, major, minor) = self.handle();
        let outer = self.radius.max(self.saucer_radius);
        let ring = major + minor;
        Aabb::new(
            Vec3::new(-outer, -self.saucer_thickness(), -outer),
            Vec3::new(outer.max(c.x + ring), self.height.max(c.y + ring), outer),
        )
    }
}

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
    let cup = Teacup::new(radius, height, wall, tea_level, saucer_radius);
    let Teacup {
        wall,
        tea_level,
        saucer_radius,
        ..
    } = cup;
    let tea = Material {
        color: tea_color.unwrap_or(Vec3::new(0.25, 0.12, 0.05)),
        specular: 0.3,
        shininess: 64.0,
    };
    let inner = radius - wall;
    let saucer_thickness = cup.saucer_thickness();
    let (handle, major, minor) = cup.handle();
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
            handle,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;

    /// Seeded cups: the distance is negative exactly in the walls, the tea, the handle and
    /// the saucer (as the module's table builds them), never changes faster than the point
    /// moves (a distance bound, whose gradient the flow's normal is), and is exact beside
    /// the outer wall; the box holds the solid.
    #[test]
    fn the_cups_distance_is_its_solid() {
        let mut r = Drand48::seeded(77);
        let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
        for _ in 0..20 {
            let (radius, height) = (u(0.2, 1.0), u(0.3, 1.2));
            let cup = Teacup::new(
                radius,
                height,
                Some(u(0.01, 0.08)),
                Some(u(0.3, 0.95) * height),
                None,
            );
            let b = cup.bounds();
            let inside = |p: Vec3| {
                let r = Vec2::new(p.x, p.z).length();
                let body = p.y > 0.0 && p.y < height && r < radius;
                let cavity = p.y > cup.tea_level && r < radius - cup.wall;
                let (c, major, minor) = cup.handle();
                let h = p - c;
                let ring = Vec2::new(Vec2::new(h.x, h.y).length() - major, h.z).length();
                let saucer = p.y < 0.0 && p.y > -0.05 * radius && r < cup.saucer_radius;
                (body && !cavity) || ring < minor || saucer
            };
            for _ in 0..2000 {
                let p = Vec3::new(u(-2.0, 2.0), u(-0.5, 1.5), u(-2.0, 2.0));
                let d = cup.signed_distance(p);
                if d.abs() > 1e-4 {
                    assert_eq!(d < 0.0, inside(p), "{d} at {p} of {cup:?}");
                }
                if d < 0.0 {
                    assert!(b.contains(p), "{p} outside the box {b:?}");
                }
                let q = p + Vec3::new(u(-0.1, 0.1), u(-0.1, 0.1), u(-0.1, 0.1));
                assert!((cup.signed_distance(q) - d).abs() <= (q - p).length() * 1.0001 + 1e-6);
            }
            // Beside the outer wall, away from the handle, rim and saucer: the wall's own.
            let p = Vec3::new(-(radius + 0.01), 0.5 * height, 0.0);
            assert!((cup.signed_distance(p) - 0.01).abs() < 1e-4);
        }
    }
}
