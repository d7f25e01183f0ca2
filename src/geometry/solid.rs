//! Solids: where a point lies relative to an object, as a signed distance (negative inside).
//! This is what the chapter's shaping functions are made of — the steam's distance from
//! the cup, Perlin's hypertextures' distance to a surface — for any object: the primitives
//! below in closed form (the exact distances of Quílez's catalogue), and triangle meshes by
//! their nearest triangle (parry3d) with the sign of their winding number.
//!
//! Local frames are the surfaces' ([`super::Shape`]): the sphere, the box and the torus
//! centred on the origin (the torus ringing the y axis), the cylinder along y from 0 to its
//! height; a mesh is in its own coordinates. A [`Placement`] puts each in the world.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::placement::Placement;
use super::teacup::Teacup;
use super::triangles::TriangleMesh;
use crate::aabb::Aabb;

/// A solid in its local frame.
#[derive(Clone, Debug, PartialEq)]
pub enum SolidShape {
    /// A ball of `radius` about the origin.
    Sphere {
        /// Radius.
        radius: f32,
    },
    /// The box `|x| ≤ half.x, |y| ≤ half.y, |z| ≤ half.z`.
    Box {
        /// Half extents.
        half: Vec3,
    },
    /// The closed cylinder `√(x² + z²) ≤ radius`, `0 ≤ y ≤ height`.
    Cylinder {
        /// Radius.
        radius: f32,
        /// Height.
        height: f32,
    },
    /// The torus of ring radius `major` about the y axis and tube radius `minor`.
    Torus {
        /// Ring radius.
        major: f32,
        /// Tube radius.
        minor: f32,
    },
    /// A triangle mesh: inside is where its winding number is at least ½.
    Mesh(Arc<TriangleMesh>),
    /// The teacup (its base's centre at the origin): walls, tea, handle and saucer.
    Teacup(Teacup),
}

/// A placed solid.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// The shape in its local frame.
    pub shape: SolidShape,
    /// Where it is.
    pub placement: Placement,
}

impl SolidShape {
    /// The signed distance at local point `p`.
    #[inline]
    fn signed_distance(&self, p: Vec3) -> f32 {
        match self {
            SolidShape::Sphere { radius } => p.length() - radius,
            SolidShape::Box { half } => {
                let q = p.abs() - *half;
                q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
            }
            SolidShape::Cylinder { radius, height } => {
                let h = 0.5 * height;
                let d = Vec2::new(Vec2::new(p.x, p.z).length() - radius, (p.y - h).abs() - h);
                d.max_element().min(0.0) + d.max(Vec2::ZERO).length()
            }
            SolidShape::Torus { major, minor } => {
                Vec2::new(Vec2::new(p.x, p.z).length() - major, p.y).length() - minor
            }
            SolidShape::Mesh(mesh) => mesh.signed_distance(p),
            SolidShape::Teacup(cup) => cup.signed_distance(p),
        }
    }

    /// The signed distance at local point `p` and its gradient (a unit vector where the
    /// distance is smooth), in closed form; `None` for a mesh. Where the gradient is not
    /// defined (a sphere's centre, a cylinder's axis) it is one of its one-sided limits.
    #[inline]
    fn distance_gradient(&self, p: Vec3) -> Option<(f32, Vec3)> {
        // The unit vector of `v`, or `fallback` where `v` vanishes.
        let unit = |v: Vec3, fallback: Vec3| v.try_normalize().unwrap_or(fallback);
        // The sign of a coordinate, +1 at 0.
        let sign = |x: f32| if x < 0.0 { -1.0 } else { 1.0 };
        Some(match self {
            SolidShape::Sphere { radius } => (p.length() - radius, unit(p, Vec3::Y)),
            SolidShape::Box { half } => {
                let s = Vec3::new(sign(p.x), sign(p.y), sign(p.z));
                let q = p.abs() - *half;
                let out = q.max(Vec3::ZERO);
                let m = q.max_element();
                if m > 0.0 {
                    (out.length(), unit(out * s, Vec3::Y))
                } else {
                    let axis = if q.x >= q.y && q.x >= q.z {
                        Vec3::X
                    } else if q.y >= q.z {
                        Vec3::Y
                    } else {
                        Vec3::Z
                    };
                    (m, axis * s)
                }
            }
            SolidShape::Cylinder { radius, height } => {
                let h = 0.5 * height;
                let r = Vec2::new(p.x, p.z).length();
                let radial = if r > 0.0 {
                    Vec3::new(p.x / r, 0.0, p.z / r)
                } else {
                    Vec3::X
                };
                let along = Vec3::Y * sign(p.y - h);
                let d = Vec2::new(r - radius, (p.y - h).abs() - h);
                let out = d.max(Vec2::ZERO);
                if d.max_element() > 0.0 {
                    let g = out / out.length();
                    (out.length(), radial * g.x + along * g.y)
                } else if d.x >= d.y {
                    (d.x, radial)
                } else {
                    (d.y, along)
                }
            }
            SolidShape::Torus { major, minor } => {
                let r = Vec2::new(p.x, p.z).length();
                let radial = if r > 0.0 {
                    Vec3::new(p.x / r, 0.0, p.z / r)
                } else {
                    Vec3::X
                };
                let q = Vec2::new(r - major, p.y);
                let l = q.length();
                let g = if l > 0.0 { q / l } else { Vec2::Y };
                (l - minor, radial * g.x + Vec3::Y * g.y)
            }
            // A union of parts: its normal by differences.
            SolidShape::Mesh(_) | SolidShape::Teacup(_) => return None,
        })
    }

    /// The local box of the solid.
    fn bounds(&self) -> Aabb {
        let centred = |h: Vec3| Aabb::new(-h, h);
        match self {
            SolidShape::Sphere { radius } => centred(Vec3::splat(*radius)),
            SolidShape::Box { half } => centred(*half),
            SolidShape::Cylinder { radius, height } => Aabb::new(
                Vec3::new(-radius, 0.0, -radius),
                Vec3::new(*radius, *height, *radius),
            ),
            SolidShape::Torus { major, minor } => {
                centred(Vec3::new(major + minor, *minor, major + minor))
            }
            SolidShape::Mesh(mesh) => mesh.bounds(),
            SolidShape::Teacup(cup) => cup.bounds(),
        }
    }
}

impl Solid {
    /// The signed distance (world units) at world point `p`: negative inside.
    #[inline]
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.shape.signed_distance(self.placement.to_local(p)) * self.placement.scale()
    }

    /// The signed distance (world units) at world point `p` and its world gradient (the
    /// outward unit normal of the nearest surface point), in closed form; `None` for a mesh,
    /// whose distance is a search, and the teacup, a union of parts.
    #[inline]
    pub fn distance_and_normal(&self, p: Vec3) -> Option<(f32, Vec3)> {
        let (d, g) = self.shape.distance_gradient(self.placement.to_local(p))?;
        Some((d * self.placement.scale(), self.placement.rotation() * g))
    }

    /// The signed distance at `p` when its magnitude is below `reach`; otherwise `±reach`
    /// or beyond, with the right sign. For a mesh this asks parry3d for the nearest triangle
    /// within `reach` only, which is cheaper far from the surface.
    #[inline]
    pub fn signed_distance_within(&self, p: Vec3, reach: f32) -> f32 {
        if !self.is_mesh() {
            // A closed form: the distance itself, at the cost of one.
            return self.signed_distance(p);
        }
        let d = self.distance_within(p, reach);
        if self.contains(p) { -d } else { d }
    }

    /// The unsigned distance from `p` to the surface when below `reach`, else `reach`.
    #[inline]
    pub fn distance_within(&self, p: Vec3, reach: f32) -> f32 {
        match &self.shape {
            SolidShape::Mesh(mesh) => {
                let s = self.placement.scale();
                mesh.distance_within(self.placement.to_local(p), reach / s)
                    .map_or(reach, |d| (d * s).min(reach))
            }
            _ => self.signed_distance(p).abs().min(reach),
        }
    }

    /// True when `p` is inside (a mesh: its winding number is at least ½).
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        match &self.shape {
            SolidShape::Mesh(mesh) => mesh.contains(self.placement.to_local(p)),
            _ => self.signed_distance(p) < 0.0,
        }
    }

    /// True for a mesh (whose distances cost a search; the primitives' are closed forms).
    pub fn is_mesh(&self) -> bool {
        matches!(self.shape, SolidShape::Mesh(_))
    }

    /// The unsigned distance (world units) from `p` to the surface.
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        match &self.shape {
            SolidShape::Mesh(mesh) => {
                mesh.distance(self.placement.to_local(p)) * self.placement.scale()
            }
            _ => self.signed_distance(p).abs(),
        }
    }

    /// True when inside and outside change only across the surface (every primitive, and
    /// closed meshes): then a region farther from the surface than its own size lies wholly
    /// on one side.
    pub fn sign_is_regular(&self) -> bool {
        match &self.shape {
            SolidShape::Mesh(mesh) => mesh.is_closed(),
            _ => true,
        }
    }

    /// A world box holding the solid.
    pub fn bounds(&self) -> Aabb {
        let b = self.shape.bounds();
        let corners = (0..8).map(|k| {
            Vec3::new(
                if k & 1 == 0 { b.min.x } else { b.max.x },
                if k & 2 == 0 { b.min.y } else { b.max.y },
                if k & 4 == 0 { b.min.z } else { b.max.z },
            )
        });
        corners.fold(Aabb::new(Vec3::INFINITY, Vec3::NEG_INFINITY), |a, c| {
            let w = self.placement.to_world(c);
            Aabb::new(a.min.min(w), a.max.max(w))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placed(shape: SolidShape) -> Solid {
        Solid {
            shape,
            placement: Placement::default(),
        }
    }

    #[test]
    fn primitive_distances() {
        let s = placed(SolidShape::Sphere { radius: 2.0 });
        assert_eq!(s.signed_distance(Vec3::ZERO), -2.0);
        assert_eq!(s.signed_distance(Vec3::new(3.0, 0.0, 0.0)), 1.0);
        let b = placed(SolidShape::Box {
            half: Vec3::new(1.0, 2.0, 3.0),
        });
        assert_eq!(b.signed_distance(Vec3::new(0.0, 0.5, 0.0)), -1.0);
        assert_eq!(b.signed_distance(Vec3::new(4.0, 6.0, 0.0)), 5.0);
        let c = placed(SolidShape::Cylinder {
            radius: 1.0,
            height: 2.0,
        });
        assert_eq!(c.signed_distance(Vec3::new(0.0, 1.0, 0.0)), -1.0);
        assert_eq!(c.signed_distance(Vec3::new(0.0, 3.0, 0.0)), 1.0);
        assert_eq!(c.signed_distance(Vec3::new(2.0, 1.0, 0.0)), 1.0);
        let t = placed(SolidShape::Torus {
            major: 2.0,
            minor: 0.5,
        });
        assert_eq!(t.signed_distance(Vec3::new(2.0, 0.0, 0.0)), -0.5);
        assert_eq!(t.signed_distance(Vec3::ZERO), 1.5);
        // Placement: a sphere of local radius 1 scaled by 2 at (5, 0, 0).
        let moved = Solid {
            shape: SolidShape::Sphere { radius: 1.0 },
            placement: Placement::new(Vec3::new(5.0, 0.0, 0.0), Vec3::new(10.0, 20.0, 30.0), 2.0),
        };
        assert!((moved.signed_distance(Vec3::new(8.0, 0.0, 0.0)) - 1.0).abs() < 1e-5);
        assert!(moved.bounds().contains(Vec3::new(6.9, 0.0, 0.0)));
    }

    #[test]
    fn closed_form_normals_are_the_distances_gradients() {
        // Seeded placed primitives and points about them: the distance is the solid's own,
        // and where the distance is smooth (its central differences at two steps agree) the
        // normal is their direction.
        let mut r = crate::drand48::Drand48::seeded(41);
        let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
        let mut checked = 0;
        for k in 0..40 {
            let shape = match k % 4 {
                0 => SolidShape::Sphere {
                    radius: u(0.2, 1.0),
                },
                1 => SolidShape::Box {
                    half: Vec3::new(u(0.1, 1.0), u(0.1, 1.0), u(0.1, 1.0)),
                },
                2 => SolidShape::Cylinder {
                    radius: u(0.1, 1.0),
                    height: u(0.2, 2.0),
                },
                _ => SolidShape::Torus {
                    major: u(0.4, 1.0),
                    minor: u(0.05, 0.3),
                },
            };
            let solid = Solid {
                shape,
                placement: Placement::new(
                    Vec3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)),
                    Vec3::new(u(-90.0, 90.0), u(-90.0, 90.0), u(-90.0, 90.0)),
                    u(0.5, 2.0),
                ),
            };
            for _ in 0..50 {
                let p = Vec3::new(u(-3.0, 3.0), u(-3.0, 3.0), u(-3.0, 3.0));
                let Some((d, n)) = solid.distance_and_normal(p) else {
                    panic!("a primitive has a closed form");
                };
                assert!((d - solid.signed_distance(p)).abs() < 1e-5, "{d} at {p}");
                assert!(
                    (n.length() - 1.0).abs() < 1e-4,
                    "|n| = {} at {p}",
                    n.length()
                );
                let fd = |e: f32| {
                    let g = |a: Vec3| {
                        solid.signed_distance(p + a * e) - solid.signed_distance(p - a * e)
                    };
                    Vec3::new(g(Vec3::X), g(Vec3::Y), g(Vec3::Z)) / (2.0 * e)
                };
                let (a, b) = (fd(1e-3), fd(2e-3));
                if (a - b).length() < 1e-3 && (a.length() - 1.0).abs() < 1e-2 {
                    assert!(
                        (n - a.normalize()).length() < 1e-2,
                        "{n} vs {a} at {p} ({k})"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 1500, "only {checked} smooth points");
        let mesh = placed(SolidShape::Mesh(Arc::new(
            TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).expect("a mesh"),
        )));
        assert!(mesh.distance_and_normal(Vec3::ONE).is_none());
    }
}
