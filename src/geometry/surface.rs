//! Surfaces in the scene: planes, disks, spheres, boxes, cylinders, tori and triangle
//! meshes, each placed by a transform and shaded with a diffuse colour and an optional
//! specular highlight.
//!
//! Intersections are exact (closed form) for every primitive but the torus, which is sphere
//! traced on its signed distance function to [`TORUS_TOLERANCE`] of its tube radius; a
//! mesh's are parry3d's ray casts through its hierarchy.
//! Every shape is two-sided; rays that start inside a shape find its inner side.
//!
//! Local frames (before the transform): the plane and the disk lie in y = 0 with normal +y;
//! the cylinder's axis is y, from y = 0 to its height; the torus rings the y axis in the
//! xz-plane; the sphere and the box are centred on the origin.

use std::sync::Arc;

use glam::{Quat, Vec2, Vec3};

use super::triangles::TriangleMesh;

/// Tolerance of the torus's sphere tracing, as a fraction of its tube radius.
pub(super) const TORUS_TOLERANCE: f32 = 1e-5;
/// Most sphere-tracing steps per torus ray.
const TORUS_MAX_STEPS: usize = 4096;
/// Offset (world units) that keeps shadow rays from finding the surface they start on.
pub const SURFACE_EPSILON: f32 = 1e-4;

/// A primitive in its local frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// The plane y = 0, infinite, or `|x| ≤ half_size.x, |z| ≤ half_size.y`.
    Plane {
        /// Half extents along x and z, or `None` for an infinite plane.
        half_size: Option<Vec2>,
    },
    /// The annulus `inner_radius ≤ √(x² + z²) ≤ radius` in y = 0 (a full disk for inner 0).
    Disk {
        /// Outer radius.
        radius: f32,
        /// Inner radius (a hole in the middle).
        inner_radius: f32,
    },
    /// A sphere about the origin.
    Sphere {
        /// Radius.
        radius: f32,
    },
    /// A box `|x| ≤ h.x, |y| ≤ h.y, |z| ≤ h.z`.
    Box {
        /// Half extents.
        half: Vec3,
    },
    /// The cylinder `√(x² + z²) = radius`, `0 ≤ y ≤ height`, open or with both caps.
    Cylinder {
        /// Radius.
        radius: f32,
        /// Height.
        height: f32,
        /// Whether the ends are closed by disks.
        capped: bool,
    },
    /// The torus of ring radius `major` (around the y axis) and tube radius `minor`.
    Torus {
        /// Ring radius.
        major: f32,
        /// Tube radius.
        minor: f32,
    },
    /// A triangle mesh in its own coordinates.
    Mesh(Arc<TriangleMesh>),
}

/// How a surface reflects light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Diffuse (Lambertian) reflectance, RGB.
    pub color: Vec3,
    /// Strength of the Blinn-Phong highlight (0: none).
    pub specular: f32,
    /// Blinn-Phong exponent.
    pub shininess: f32,
}

/// A placed, shaded primitive: `world = rotation · (scale · local) + translation`.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The shape.
    pub shape: Shape,
    /// Rotation.
    pub rotation: Quat,
    /// Translation.
    pub translation: Vec3,
    /// Uniform scale (> 0).
    pub scale: f32,
    /// The material.
    pub material: Material,
}

/// A ray's first hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (world units for a unit direction).
    pub t: f32,
    /// Unit world normal, facing the ray's origin.
    pub normal: Vec3,
    /// The surface's material.
    pub material: Material,
}

/// The smallest root of `a t² + 2 b t + c` in `(t_min, t_max)`, if any.
fn quadratic_root(
    a: f32,
    b: f32,
    c: f32,
    t_min: f32,
    t_max: f32,
    mut accept: impl FnMut(f32) -> bool,
) -> Option<f32> {
    if a == 0.0 {
        return None;
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    // Numerically stable pair of roots.
    let q = -(b + b.signum() * s);
    let (r0, r1) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    let (r0, r1) = if r0 <= r1 { (r0, r1) } else { (r1, r0) };
    [r0, r1]
        .into_iter()
        .find(|&t| t > t_min && t < t_max && accept(t))
}

impl Shape {
    /// The first hit of the local ray `o + t·d` with `t_min < t < t_max`: `t` and the
    /// local outward normal.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
        if let Shape::Mesh(mesh) = self {
            return mesh.intersect(o, d, t_min, t_max);
        }
        match *self {
            Shape::Plane { half_size } => {
                if d.y == 0.0 {
                    return None;
                }
                let t = -o.y / d.y;
                let p = o + d * t;
                let inside = half_size.is_none_or(|h| p.x.abs() <= h.x && p.z.abs() <= h.y);
                (t > t_min && t < t_max && inside).then_some((t, Vec3::Y))
            }
            Shape::Disk {
                radius,
                inner_radius,
            } => {
                if d.y == 0.0 {
                    return None;
                }
                let t = -o.y / d.y;
                let p = o + d * t;
                let r2 = p.x * p.x + p.z * p.z;
                (t > t_min
                    && t < t_max
                    && r2 <= radius * radius
                    && r2 >= inner_radius * inner_radius)
                    .then_some((t, Vec3::Y))
            }
            Shape::Sphere { radius } => {
                let t = quadratic_root(
                    d.dot(d),
                    o.dot(d),
                    o.dot(o) - radius * radius,
                    t_min,
                    t_max,
                    |_| true,
                )?;
                Some((t, (o + d * t) / radius))
            }
            Shape::Box { half } => {
                let inv = d.recip();
                let ta = (-half - o) * inv;
                let tb = (half - o) * inv;
                let (lo, hi) = (ta.min(tb), ta.max(tb));
                let t_near = lo.max_element();
                let t_far = hi.min_element();
                if t_near > t_far {
                    return None;
                }
                let (t, axis_t) = if t_near > t_min && t_near < t_max {
                    (t_near, lo)
                } else if t_far > t_min && t_far < t_max {
                    (t_far, hi)
                } else {
                    return None;
                };
                let axis = (0..3).find(|&a| axis_t[a] == t).unwrap_or(0);
                let mut n = Vec3::ZERO;
                n[axis] = (o[axis] + d[axis] * t).signum();
                Some((t, n))
            }
            Shape::Cylinder {
                radius,
                height,
                capped,
            } => {
                let mut best: Option<(f32, Vec3)> = None;
                let side = quadratic_root(
                    d.x * d.x + d.z * d.z,
                    o.x * d.x + o.z * d.z,
                    o.x * o.x + o.z * o.z - radius * radius,
                    t_min,
                    t_max,
                    |t| {
                        let y = o.y + d.y * t;
                        (0.0..=height).contains(&y)
                    },
                );
                if let Some(t) = side {
                    let p = o + d * t;
                    best = Some((t, Vec3::new(p.x, 0.0, p.z) / radius));
                }
                if capped && d.y != 0.0 {
                    for (y, n) in [(0.0, Vec3::NEG_Y), (height, Vec3::Y)] {
                        let t = (y - o.y) / d.y;
                        let p = o + d * t;
                        if t > t_min
                            && t < best.map_or(t_max, |b| b.0)
                            && p.x * p.x + p.z * p.z <= radius * radius
                        {
                            best = Some((t, n));
                        }
                    }
                }
                best
            }
            Shape::Torus { major, minor } => torus_intersect(major, minor, o, d, t_min, t_max),
            Shape::Mesh(_) => None,
        }
    }
}

/// Signed distance to the torus.
#[inline]
fn torus_sdf(major: f32, minor: f32, p: Vec3) -> f32 {
    let q = Vec2::new(Vec2::new(p.x, p.z).length() - major, p.y);
    q.length() - minor
}

/// Sphere tracing of the torus from where the ray enters its bounding sphere.
fn torus_intersect(
    major: f32,
    minor: f32,
    o: Vec3,
    d: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    let r = major + minor;
    let len = d.length();
    let u = d / len;
    // The bounding sphere in unit-direction parameters.
    let b = o.dot(u);
    let c = o.dot(o) - r * r;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let (enter, exit) = ((-b - s).max(t_min * len), (-b + s).min(t_max * len));
    if enter > exit {
        return None;
    }
    let tol = TORUS_TOLERANCE * minor;
    let mut t = enter;
    let start_sign = torus_sdf(major, minor, o + u * t).signum();
    for _ in 0..TORUS_MAX_STEPS {
        let p = o + u * t;
        let dist = torus_sdf(major, minor, p);
        if dist.abs() < tol && t > t_min * len {
            let ring = Vec2::new(p.x, p.z).normalize_or(Vec2::X) * major;
            let n = (p - Vec3::new(ring.x, 0.0, ring.y)).normalize_or(Vec3::Y);
            return Some((t / len, n));
        }
        // Inside the tube the distance to the surface is −dist: step by its magnitude.
        t += (dist * start_sign).abs().max(tol * 0.5);
        if t > exit {
            return None;
        }
    }
    None
}

impl Surface {
    /// The first hit of the world ray `o + t·d` with `t_min < t < t_max`.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        let inv = self.rotation.inverse();
        let lo = inv * (o - self.translation) / self.scale;
        let ld = inv * d / self.scale;
        let (t, n) = self.shape.intersect(lo, ld, t_min, t_max)?;
        let mut normal = (self.rotation * n).normalize_or(Vec3::Y);
        if normal.dot(d) > 0.0 {
            normal = -normal;
        }
        Some(Hit {
            t,
            normal,
            material: self.material,
        })
    }

    /// A surface of `shape` at `translation`, rotated by Euler angles `rotation_deg`
    /// (degrees, applied about x, then y, then z), uniformly scaled.
    pub fn placed(
        shape: Shape,
        translation: Vec3,
        rotation_deg: Vec3,
        scale: f32,
        material: Material,
    ) -> Self {
        Self {
            shape,
            rotation: super::placement::rotation_from_degrees(rotation_deg),
            translation,
            scale,
            material,
        }
    }
}

/// All surfaces of a scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Surfaces {
    list: Vec<Surface>,
}

impl Surfaces {
    /// The scene's surfaces.
    pub fn new(list: Vec<Surface>) -> Self {
        Self { list }
    }

    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The surfaces.
    pub fn list(&self) -> &[Surface] {
        &self.list
    }

    /// The nearest hit of the ray `o + t·d`, `0 < t < t_max`.
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for s in &self.list {
            let limit = best.map_or(t_max, |b| b.t);
            if let Some(h) = s.intersect(o, d, 0.0, limit) {
                best = Some(h);
            }
        }
        best
    }

    /// True when a surface blocks the segment from `o` along `d` up to `t_max`.
    #[inline]
    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        self.list
            .iter()
            .any(|s| s.intersect(o, d, 0.0, t_max).is_some())
    }
}

/// Something solid between points and lights (the scene's surfaces, for shadow tables).
pub trait Occluder: Sync {
    /// The distance from `a` to the first solid hit on the segment `a → b`, if any.
    fn blocks(&self, a: Vec3, b: Vec3) -> Option<f32>;

    /// True when nothing is there at all (the occlusion pass is skipped).
    fn is_empty(&self) -> bool {
        false
    }
}

/// No surfaces at all.
pub struct NoOccluders;

impl Occluder for NoOccluders {
    fn blocks(&self, _a: Vec3, _b: Vec3) -> Option<f32> {
        None
    }

    fn is_empty(&self) -> bool {
        true
    }
}

impl Occluder for Surfaces {
    fn blocks(&self, a: Vec3, b: Vec3) -> Option<f32> {
        let d = b - a;
        let len = d.length();
        if len == 0.0 || self.list.is_empty() {
            return None;
        }
        self.intersect(a, d / len, len).map(|h| h.t)
    }

    fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hit(shape: &Shape, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
        shape.intersect(o, d, 0.0, f32::INFINITY)
    }

    #[test]
    fn planes_and_disks() {
        let p = Shape::Plane { half_size: None };
        assert_eq!(
            hit(&p, Vec3::new(3.0, 2.0, 1.0), Vec3::NEG_Y),
            Some((2.0, Vec3::Y))
        );
        assert_eq!(hit(&p, Vec3::new(0.0, 2.0, 0.0), Vec3::X), None, "parallel");
        assert_eq!(hit(&p, Vec3::new(0.0, 2.0, 0.0), Vec3::Y), None, "away");
        let f = Shape::Plane {
            half_size: Some(Vec2::new(1.0, 0.5)),
        };
        assert!(hit(&f, Vec3::new(0.9, 1.0, 0.4), Vec3::NEG_Y).is_some());
        assert!(hit(&f, Vec3::new(0.9, 1.0, 0.6), Vec3::NEG_Y).is_none());
        let ring = Shape::Disk {
            radius: 1.0,
            inner_radius: 0.5,
        };
        assert!(hit(&ring, Vec3::new(0.75, 1.0, 0.0), Vec3::NEG_Y).is_some());
        assert!(
            hit(&ring, Vec3::new(0.25, 1.0, 0.0), Vec3::NEG_Y).is_none(),
            "hole"
        );
        assert!(hit(&ring, Vec3::new(1.01, 1.0, 0.0), Vec3::NEG_Y).is_none());
    }

    #[test]
    fn spheres_from_outside_inside_and_grazing() {
        let s = Shape::Sphere { radius: 1.0 };
        let (t, n) = hit(&s, Vec3::new(0.0, 0.0, -5.0), Vec3::Z).unwrap();
        assert!((t - 4.0).abs() < 1e-6 && (n - Vec3::NEG_Z).length() < 1e-6);
        let (t, n) = hit(&s, Vec3::ZERO, Vec3::X).unwrap();
        assert!(
            (t - 1.0).abs() < 1e-6 && (n - Vec3::X).length() < 1e-6,
            "from inside"
        );
        // Grazing: passing at 0.9999 of the radius hits near the tangent point; at 1.001 misses.
        let (t, _) = hit(&s, Vec3::new(0.9999, 0.0, -5.0), Vec3::Z).unwrap();
        assert!((t - 5.0).abs() < 0.02, "{t}");
        assert!(hit(&s, Vec3::new(1.001, 0.0, -5.0), Vec3::Z).is_none());
        assert!(
            hit(&s, Vec3::new(0.0, 0.0, 5.0), Vec3::Z).is_none(),
            "behind"
        );
    }

    #[test]
    fn boxes() {
        let b = Shape::Box {
            half: Vec3::new(1.0, 2.0, 3.0),
        };
        let (t, n) = hit(&b, Vec3::new(-5.0, 0.5, 0.5), Vec3::X).unwrap();
        assert!((t - 4.0).abs() < 1e-6 && n == Vec3::NEG_X);
        let (t, n) = hit(&b, Vec3::ZERO, Vec3::Y).unwrap();
        assert!((t - 2.0).abs() < 1e-6 && n == Vec3::Y, "from inside");
        assert!(hit(&b, Vec3::new(-5.0, 2.5, 0.0), Vec3::X).is_none());
        // Grazing along a face plane stays a hit of that face's edge or a clean miss.
        assert!(hit(&b, Vec3::new(-5.0, 2.0 + 1e-4, 0.0), Vec3::X).is_none());
    }

    #[test]
    fn cylinders_open_and_capped() {
        let open = Shape::Cylinder {
            radius: 1.0,
            height: 2.0,
            capped: false,
        };
        let (t, n) = hit(&open, Vec3::new(-5.0, 1.0, 0.0), Vec3::X).unwrap();
        assert!((t - 4.0).abs() < 1e-6 && (n - Vec3::NEG_X).length() < 1e-6);
        let (t, _) = hit(&open, Vec3::new(0.0, 1.0, 0.0), Vec3::Z).unwrap();
        assert!((t - 1.0).abs() < 1e-6, "from inside: the inner wall");
        assert!(
            hit(&open, Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y).is_none(),
            "down the open axis"
        );
        assert!(
            hit(&open, Vec3::new(-5.0, 2.5, 0.0), Vec3::X).is_none(),
            "above"
        );
        let capped = Shape::Cylinder {
            radius: 1.0,
            height: 2.0,
            capped: true,
        };
        let (t, n) = hit(&capped, Vec3::new(0.2, 5.0, 0.0), Vec3::NEG_Y).unwrap();
        assert!((t - 3.0).abs() < 1e-6 && n == Vec3::Y);
        // Grazing the side at the radius.
        assert!(hit(&open, Vec3::new(-5.0, 1.0, 0.9999), Vec3::X).is_some());
        assert!(hit(&open, Vec3::new(-5.0, 1.0, 1.001), Vec3::X).is_none());
    }

    #[test]
    fn tori() {
        let t = Shape::Torus {
            major: 1.0,
            minor: 0.25,
        };
        let (d, n) = hit(&t, Vec3::new(-5.0, 0.0, 0.0), Vec3::X).unwrap();
        assert!(
            (d - 3.75).abs() < 1e-4 && (n - Vec3::NEG_X).length() < 1e-3,
            "{d} {n}"
        );
        assert!(
            hit(&t, Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y).is_none(),
            "through the hole"
        );
        // From inside the tube: out through its far wall.
        let (d, _) = hit(&t, Vec3::new(1.0, 0.0, 0.0), Vec3::Y).unwrap();
        assert!((d - 0.25).abs() < 1e-4, "{d}");
        // Grazing the top of the tube.
        assert!(hit(&t, Vec3::new(-5.0, 0.2499, 1.0), Vec3::X).is_some());
        assert!(hit(&t, Vec3::new(-5.0, 0.2502, 1.0), Vec3::X).is_none());
    }

    #[test]
    fn placed_surfaces_transform_rays_and_normals() {
        let m = Material {
            color: Vec3::ONE,
            specular: 0.0,
            shininess: 1.0,
        };
        // A unit sphere scaled by 2 at (0, 0, 10).
        let s = Surface::placed(
            Shape::Sphere { radius: 1.0 },
            Vec3::new(0.0, 0.0, 10.0),
            Vec3::ZERO,
            2.0,
            m,
        );
        let h = s
            .intersect(Vec3::ZERO, Vec3::Z, 0.0, f32::INFINITY)
            .unwrap();
        assert!((h.t - 8.0).abs() < 1e-5 && (h.normal - Vec3::NEG_Z).length() < 1e-5);
        // A plane rotated 90° about x becomes the plane z = 0 facing the ray.
        let p = Surface::placed(
            Shape::Plane { half_size: None },
            Vec3::ZERO,
            Vec3::new(90.0, 0.0, 0.0),
            1.0,
            m,
        );
        let h = p
            .intersect(Vec3::new(0.0, 0.0, -3.0), Vec3::Z, 0.0, f32::INFINITY)
            .unwrap();
        assert!((h.t - 3.0).abs() < 1e-5 && (h.normal - Vec3::NEG_Z).length() < 1e-5);
        let all = Surfaces::new(vec![s, p]);
        assert!(
            (all.intersect(Vec3::new(0.0, 0.0, -3.0), Vec3::Z, 100.0)
                .unwrap()
                .t
                - 3.0)
                .abs()
                < 1e-5
        );
        assert!(all.occluded(Vec3::new(0.0, 0.0, 1.0), Vec3::Z, 100.0));
        assert!(!all.occluded(Vec3::new(0.0, 0.0, 1.0), Vec3::Z, 5.0));
    }
}
