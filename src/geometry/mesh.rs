//! Surfaces as triangle meshes, for renderers that take meshes (Blender, Mitsuba): each
//! primitive tessellated in its local frame, placed like the surface, and written as
//! Wavefront OBJ with a diffuse material (MTL `Kd`) of the surface's colour.
//!
//! The curved primitives are tessellated finely enough that a silhouette's chord error is
//! below `radius · (1 − cos(π / SEGMENTS))` (0.05 % of the radius at 128 segments), under a
//! pixel for the presets' framings. An infinite plane becomes a square [`FAR_PLANE`] units
//! on a side.

use std::f32::consts::{PI, TAU};
use std::fmt::Write as _;

use glam::{Vec2, Vec3};

use super::surface::{Material, Shape, Surface};

/// Segments around a circle.
pub const SEGMENTS: u32 = 128;
/// Half the side of the square that stands for an infinite plane.
pub const FAR_PLANE: f32 = 1.0e4;

/// Triangles in world space with per-vertex normals.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals (unit).
    pub normals: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from the normals' side.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    fn vertex(&mut self, p: Vec3, n: Vec3) -> u32 {
        self.positions.push(p);
        self.normals.push(n.normalize_or(Vec3::Y));
        (self.positions.len() - 1) as u32
    }

    /// A grid of `(nu + 1) × (nv + 1)` vertices from `f(u, v) -> (position, normal)`,
    /// `u, v ∈ [0, 1]`, as quads split in two.
    fn grid(&mut self, nu: u32, nv: u32, f: impl Fn(f32, f32) -> (Vec3, Vec3)) {
        let base = self.positions.len() as u32;
        for i in 0..=nu {
            for j in 0..=nv {
                let (p, n) = f(i as f32 / nu as f32, j as f32 / nv as f32);
                self.vertex(p, n);
            }
        }
        let row = nv + 1;
        for i in 0..nu {
            for j in 0..nv {
                let a = base + i * row + j;
                let (b, c, d) = (a + row, a + row + 1, a + 1);
                self.triangles.push([a, b, c]);
                self.triangles.push([a, c, d]);
            }
        }
    }
}

/// The surface as a mesh in world space (an infinite plane [`FAR_PLANE`] units across).
pub fn tessellate(surface: &Surface) -> Mesh {
    tessellate_with(surface, FAR_PLANE)
}

/// The surface as a mesh in world space, an infinite plane a square of half side `far`.
pub(crate) fn tessellate_with(surface: &Surface, far: f32) -> Mesh {
    let mut m = Mesh::default();
    match surface.shape {
        Shape::Plane { half_size } => {
            let h = half_size.unwrap_or(Vec2::splat(far));
            m.grid(1, 1, |u, v| {
                (
                    Vec3::new((2.0 * u - 1.0) * h.x, 0.0, (1.0 - 2.0 * v) * h.y),
                    Vec3::Y,
                )
            });
        }
        Shape::Disk {
            radius,
            inner_radius,
        } => m.grid(SEGMENTS, 1, |u, v| {
            let a = -u * TAU;
            let r = inner_radius + (radius - inner_radius) * v;
            (Vec3::new(r * a.cos(), 0.0, r * a.sin()), Vec3::Y)
        }),
        Shape::Sphere { radius } => m.grid(SEGMENTS, SEGMENTS / 2, |u, v| {
            let (a, b) = (u * TAU, v * PI);
            let n = Vec3::new(b.sin() * a.cos(), b.cos(), b.sin() * a.sin());
            (n * radius, n)
        }),
        Shape::Box { half } => {
            for (axis, sign) in [
                (0, 1.0),
                (0, -1.0),
                (1, 1.0),
                (1, -1.0),
                (2, 1.0),
                (2, -1.0),
            ] {
                let n =
                    Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
                let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
                m.grid(1, 1, |u, v| {
                    let mut p = n * half;
                    p[ua] = (2.0 * u - 1.0) * half[ua] * sign;
                    p[va] = (2.0 * v - 1.0) * half[va];
                    (p, n)
                });
            }
        }
        Shape::Cylinder {
            radius,
            height,
            capped,
        } => {
            m.grid(SEGMENTS, 1, |u, v| {
                let a = -u * TAU;
                let n = Vec3::new(a.cos(), 0.0, a.sin());
                (n * radius + Vec3::Y * (v * height), n)
            });
            if capped {
                for (y, n) in [(0.0, Vec3::NEG_Y), (height, Vec3::Y)] {
                    m.grid(SEGMENTS, 1, |u, v| {
                        let a = u * TAU * n.y.signum();
                        let r = radius * v;
                        (Vec3::new(r * a.cos(), y, r * a.sin()), n)
                    });
                }
            }
        }
        Shape::Torus { major, minor } => m.grid(SEGMENTS, SEGMENTS / 2, |u, v| {
            let (a, b) = (-u * TAU, v * TAU);
            let ring = Vec3::new(a.cos(), 0.0, a.sin());
            let n = ring * b.cos() + Vec3::Y * b.sin();
            (ring * major + n * minor, n)
        }),
        Shape::Mesh(ref mesh) => {
            // Vertex normals: the area-weighted sum of the faces' normals.
            let mut normals = vec![Vec3::ZERO; mesh.positions().len()];
            for t in mesh.triangles() {
                let [a, b, c] = t.map(|i| mesh.positions()[i as usize]);
                let n = (b - a).cross(c - a);
                for &i in t {
                    normals[i as usize] += n;
                }
            }
            for (p, n) in mesh.positions().iter().zip(normals) {
                m.vertex(*p, n);
            }
            m.triangles.extend_from_slice(mesh.triangles());
        }
    }
    for p in &mut m.positions {
        *p = surface.rotation * (*p * surface.scale) + surface.translation;
    }
    for n in &mut m.normals {
        *n = (surface.rotation * *n).normalize_or(Vec3::Y);
    }
    m
}

/// The surfaces as one OBJ text (an object and a material per surface) and its MTL, the
/// OBJ naming `mtl_name` as its library; an infinite plane becomes a square of half side
/// `far` (a scene for a DCC wants a finite table, [`FAR_PLANE`] stands for the horizon).
pub fn to_obj(surfaces: &[Surface], mtl_name: &str, far: f32) -> (String, String) {
    let (mut obj, mut mtl) = (String::new(), String::new());
    let _ = writeln!(obj, "# gasvdb surfaces, Y up\nmtllib {mtl_name}");
    let mut offset = 1u32;
    for (i, s) in surfaces.iter().enumerate() {
        let m = tessellate_with(s, far);
        let name = format!("surface_{i}");
        write_material(&mut mtl, &name, &s.material);
        let _ = writeln!(obj, "o {name}\nusemtl {name}");
        for p in &m.positions {
            let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
        }
        for n in &m.normals {
            let _ = writeln!(obj, "vn {} {} {}", n.x, n.y, n.z);
        }
        for t in &m.triangles {
            let [a, b, c] = t.map(|k| k + offset);
            let _ = writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}");
        }
        offset += m.positions.len() as u32;
    }
    (obj, mtl)
}

fn write_material(mtl: &mut String, name: &str, m: &Material) {
    let c = m.color;
    let _ = writeln!(
        mtl,
        "newmtl {name}\nKd {} {} {}\nKs 0 0 0\nillum 1\n",
        c.x, c.y, c.z
    );
}

/// One surface as its own OBJ text (for renderers that take one mesh a shape).
pub fn surface_obj(surface: &Surface) -> String {
    let m = tessellate(surface);
    let mut obj = String::new();
    for p in &m.positions {
        let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
    }
    for n in &m.normals {
        let _ = writeln!(obj, "vn {} {} {}", n.x, n.y, n.z);
    }
    for t in &m.triangles {
        let [a, b, c] = t.map(|k| k + 1);
        let _ = writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}");
    }
    obj
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn meshes_lie_on_their_surfaces() {
        let mat = Material {
            color: Vec3::ONE,
            specular: 0.0,
            shininess: 1.0,
        };
        let shapes = [
            Shape::Sphere { radius: 0.7 },
            Shape::Cylinder {
                radius: 0.5,
                height: 1.0,
                capped: true,
            },
            Shape::Torus {
                major: 1.0,
                minor: 0.2,
            },
            Shape::Disk {
                radius: 1.0,
                inner_radius: 0.3,
            },
            Shape::Box {
                half: Vec3::new(0.2, 0.3, 0.4),
            },
        ];
        for shape in shapes {
            let s = Surface::placed(
                shape,
                Vec3::new(1.0, 2.0, 3.0),
                Vec3::new(10.0, 20.0, 30.0),
                1.5,
                mat,
            );
            let m = tessellate(&s);
            assert!(!m.triangles.is_empty());
            // Every triangle lies on the surface: a ray from just outside its centroid
            // along the normal hits the surface within the chord error.
            for t in m.triangles.iter().step_by(5) {
                let p = t.iter().map(|&k| m.positions[k as usize]).sum::<Vec3>() / 3.0;
                let n = t
                    .iter()
                    .map(|&k| m.normals[k as usize])
                    .sum::<Vec3>()
                    .normalize();
                let hit = s.intersect(p + n * 0.01, -n, 0.0, 0.1);
                assert!(
                    hit.is_some_and(|h| (h.t - 0.01).abs() < 3e-3),
                    "{:?} at {p}: {hit:?}",
                    s.shape
                );
            }
        }
        let _ = Quat::IDENTITY;
    }
}
