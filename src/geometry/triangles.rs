//! Triangle meshes given as vertices and triangles (read from Wavefront OBJ by
//! [`read_obj`](super::read_obj), or arrays from Python and Blender), checked once when made
//! and ready for the queries the envelopes, the vessels and the mesh surfaces ask: the
//! distance to the surface (parry3d's BVH), which side of it a point is on (the generalised
//! winding number, [`super::winding_number`]) and the first hit of a ray (parry3d).
//!
//! A mesh is *closed* when every edge is shared by exactly two triangles that traverse it in
//! opposite directions: then the winding number is a whole number off the surface, and
//! inside and outside change only across it. An open mesh (a cup without a bottom, a
//! single-sheet bowl) is still classified by its winding number, which reads its holes as
//! closed by the smoothest surface spanning them.

use glam::Vec3;
use parry3d::query::{PointQuery, Ray, RayCast};
use parry3d::shape::TriMesh;

use super::winding_number::WindingNumbers;
use crate::aabb::Aabb;
use crate::limits::{MAX_MESH_TRIANGLES, MAX_MESH_VERTICES, MAX_WORLD_COORDINATE};

/// Why a mesh cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read the mesh: {0}")]
    Io(#[from] std::io::Error),
    /// The file is not a Wavefront OBJ that can be read.
    #[error("not a readable Wavefront OBJ: {0}")]
    Invalid(String),
    /// The file or the arrays are larger than a mesh may be.
    #[error("{what} is more than the {limit} a mesh may have")]
    TooLarge {
        /// What was counted, e.g. `100000000 triangles`.
        what: String,
        /// The limit, e.g. `16777216 triangles`.
        limit: String,
    },
    /// No triangle at all (points and lines do not enclose anything).
    #[error("the mesh has no triangles (only {vertices} vertices); an envelope needs faces")]
    NoTriangles {
        /// Vertices it has.
        vertices: usize,
    },
    /// A vertex coordinate is not a finite number within the world's limits.
    #[error(
        "vertex {index}{line} is {value:?}: expected finite coordinates within ±{MAX_WORLD_COORDINATE:e}"
    )]
    BadVertex {
        /// 0-based vertex index.
        index: usize,
        /// ` (line N)` of an OBJ file (filled in by its reader), else empty.
        line: String,
        /// The coordinates.
        value: [f32; 3],
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {index} refers to vertex {vertex}, but there are {vertices} vertices")]
    BadIndex {
        /// 0-based triangle index.
        index: usize,
        /// The vertex index it holds.
        vertex: u32,
        /// Vertices there are.
        vertices: usize,
    },
    /// Every triangle has zero area.
    #[error("all {0} triangles have zero area")]
    Degenerate(usize),
}

/// A checked triangle mesh with its acceleration structures.
pub struct TriangleMesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    digest: u64,
    closed: bool,
    open_edges: usize,
    turned_outward: bool,
    bounds: Aabb,
    parry: TriMesh,
    winding: WindingNumbers,
}

impl std::fmt::Debug for TriangleMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TriangleMesh")
            .field("vertices", &self.positions.len())
            .field("triangles", &self.triangles.len())
            .field("closed", &self.closed)
            .field("digest", &format_args!("{:016x}", self.digest))
            .finish()
    }
}

impl PartialEq for TriangleMesh {
    /// Meshes are equal when their vertices and triangles are (by digest and counts).
    fn eq(&self, other: &Self) -> bool {
        self.digest == other.digest
            && self.positions.len() == other.positions.len()
            && self.triangles.len() == other.triangles.len()
    }
}

/// Checks the sizes of a mesh of `vertices` and `triangles` against the limits, before
/// anything of that size is read or allocated.
pub fn check_mesh_size(vertices: u64, triangles: u64) -> Result<(), MeshError> {
    if triangles > MAX_MESH_TRIANGLES {
        return Err(MeshError::TooLarge {
            what: format!("{triangles} triangles"),
            limit: format!("{MAX_MESH_TRIANGLES} triangles"),
        });
    }
    if vertices > MAX_MESH_VERTICES {
        return Err(MeshError::TooLarge {
            what: format!("{vertices} vertices"),
            limit: format!("{MAX_MESH_VERTICES} vertices"),
        });
    }
    Ok(())
}

impl TriangleMesh {
    /// The mesh of `positions` and `triangles` (counter-clockwise seen from outside, for
    /// closed meshes), checked: sizes within the limits, at least one triangle of non-zero
    /// area, finite coordinates, indices in range.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        check_mesh_size(positions.len() as u64, triangles.len() as u64)?;
        if let Some((index, p)) = positions
            .iter()
            .enumerate()
            .find(|(_, p)| !(p.is_finite() && p.abs().max_element() <= MAX_WORLD_COORDINATE))
        {
            return Err(MeshError::BadVertex {
                index,
                line: String::new(),
                value: p.to_array(),
            });
        }
        if triangles.is_empty() {
            return Err(MeshError::NoTriangles {
                vertices: positions.len(),
            });
        }
        for (index, t) in triangles.iter().enumerate() {
            if let Some(&vertex) = t.iter().find(|&&v| v as usize >= positions.len()) {
                return Err(MeshError::BadIndex {
                    index,
                    vertex,
                    vertices: positions.len(),
                });
            }
        }
        let area = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (b - a).cross(c - a).length()
        };
        if triangles.iter().all(|t| area(t) == 0.0) {
            return Err(MeshError::Degenerate(triangles.len()));
        }
        // A mesh wound inside out (its faces seen from inside: a winding number of -1
        // within) is turned outward, so that it works as its outward twin.
        let mut triangles = triangles;
        let turned_outward = signed_volume(&positions, &triangles) < 0.0;
        if turned_outward {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }
        // The vertices in the order the triangles first use them, unused ones dropped: the
        // mesh's content, whatever order it came in (a Wavefront OBJ reader renumbers them
        // so; Blender's arrays keep loose vertices), so that its digest and its file
        // ([`TriangleMesh::to_obj`]) are the same for the same triangles.
        let (positions, triangles) = in_first_use_order(positions, triangles);
        let to_parry = |p: &Vec3| parry3d::math::Vector::new(p.x, p.y, p.z);
        let parry = TriMesh::new(positions.iter().map(to_parry).collect(), triangles.clone())
            .map_err(|e| MeshError::Invalid(format!("{e:?}")))?;
        let winding = WindingNumbers::new(&positions, &triangles);
        let bounds = positions
            .iter()
            .fold(Aabb::new(Vec3::INFINITY, Vec3::NEG_INFINITY), |b, p| {
                Aabb::new(b.min.min(*p), b.max.max(*p))
            });
        let open_edges = open_edges(&triangles);
        let closed = open_edges == 0;
        let digest = digest(&positions, &triangles);
        Ok(Self {
            positions,
            triangles,
            digest,
            closed,
            open_edges,
            turned_outward,
            bounds,
            parry,
            winding,
        })
    }

    /// The mesh as Wavefront OBJ text: its vertices (each coordinate in the fewest digits
    /// that read back as the same `f32`) and triangles, so that [`super::parse_obj`] of the
    /// text gives this mesh again, digest and all.
    pub fn to_obj(&self) -> String {
        use std::fmt::Write;
        let mut out = String::with_capacity(32 * (self.positions.len() + self.triangles.len()));
        let _ = writeln!(out, "# gasvdb mesh {}", self.digest());
        for p in &self.positions {
            let _ = writeln!(out, "v {} {} {}", p.x, p.y, p.z);
        }
        for t in &self.triangles {
            let _ = writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        out
    }

    /// The vertices.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The triangles, as indices into [`positions`](Self::positions).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// True when every edge is shared by two oppositely oriented triangles.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Directed edges without their opposite (an edge of a hole, of a truncated file's
    /// missing faces, or one shared by faces wound against each other): 0 when closed.
    pub fn open_edges(&self) -> usize {
        self.open_edges
    }

    /// True when the triangles as given were wound inside out (a negative signed volume)
    /// and were turned outward.
    pub fn was_inside_out(&self) -> bool {
        self.turned_outward
    }

    /// What is doubtful about the mesh as a solid (an envelope's or a vessel's), one
    /// sentence each: turned outward, or open.
    pub fn doubts(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.turned_outward {
            out.push(
                "its faces are wound inside out (seen from inside); it was turned outward and used as its outward twin".to_string(),
            );
        }
        if !self.closed {
            out.push(format!(
                "it is not closed ({} edges have no opposite face: a hole, or a truncated file?); its inside is read from its generalised winding number, which may leak gas through the holes",
                self.open_edges
            ));
        }
        out
    }

    /// The box of the vertices.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// A 64-bit digest of the vertices and triangles, as 16 hex digits: what identifies
    /// the mesh in a bake's id.
    pub fn digest(&self) -> String {
        format!("{:016x}", self.digest)
    }

    /// The digest as a number ([`Self::digest`]).
    pub(crate) fn digest_bits(&self) -> u64 {
        self.digest
    }

    /// Memory the mesh and its acceleration structures take, in bytes (an estimate for the
    /// job's budget: [`crate::limits::MESH_BYTES_PER_TRIANGLE`] a triangle).
    pub fn memory(&self) -> u64 {
        mesh_memory(self.triangles.len() as u64)
    }

    /// The distance from `p` to the surface, or `None` when it is more than `max`.
    #[inline]
    pub fn distance_within(&self, p: Vec3, max: f32) -> Option<f32> {
        let q = parry3d::math::Vector::new(p.x, p.y, p.z);
        self.parry
            .project_local_point_with_max_dist(q, false, max)
            .map(|proj| {
                let c = proj.point;
                Vec3::new(c.x, c.y, c.z).distance(p)
            })
    }

    /// The distance from `p` to the surface.
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        let q = parry3d::math::Vector::new(p.x, p.y, p.z);
        let c = self.parry.project_local_point(q, false).point;
        Vec3::new(c.x, c.y, c.z).distance(p)
    }

    /// The generalised winding number at `p`: 1 inside a closed mesh, 0 outside.
    #[inline]
    pub fn winding_number(&self, p: Vec3) -> f32 {
        self.winding.at(p)
    }

    /// True when `p` is inside (winding number at least ½).
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        self.winding_number(p) >= 0.5
    }

    /// The signed distance at `p`: negative inside.
    #[inline]
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        let d = self.distance(p);
        if self.contains(p) { -d } else { d }
    }

    /// The first hit of the ray `o + t·d` with `t_min < t < t_max`: `t` and the unit
    /// normal of the triangle hit.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
        if t_max <= t_min {
            return None;
        }
        let start = o + d * t_min;
        let ray = Ray::new(
            parry3d::math::Vector::new(start.x, start.y, start.z),
            parry3d::math::Vector::new(d.x, d.y, d.z),
        );
        let hit = self
            .parry
            .cast_local_ray_and_get_normal(&ray, t_max - t_min, false)?;
        let n = hit.normal;
        let t = t_min + hit.time_of_impact;
        (t > t_min && t < t_max).then(|| (t, Vec3::new(n.x, n.y, n.z).normalize_or(Vec3::Y)))
    }
}

/// Estimated bytes of a mesh of `triangles` triangles with its acceleration structures.
pub fn mesh_memory(triangles: u64) -> u64 {
    triangles.saturating_mul(crate::limits::MESH_BYTES_PER_TRIANGLE)
}

/// Six times the signed volume the triangles enclose (positive when wound
/// counter-clockwise seen from outside), about the vertices' first point to keep the sums
/// small; in f64.
fn signed_volume(positions: &[Vec3], triangles: &[[u32; 3]]) -> f64 {
    let o = positions.first().copied().unwrap_or(Vec3::ZERO).as_dvec3();
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3() - o);
            a.dot(b.cross(c))
        })
        .sum()
}

/// Directed edges that do not appear exactly once with their reverse exactly once. The
/// edges are sorted as 64-bit keys (in parallel): no hash map of millions of entries.
fn open_edges(triangles: &[[u32; 3]]) -> usize {
    use rayon::prelude::*;
    let mut edges: Vec<u64> = triangles
        .par_iter()
        .flat_map_iter(|t| {
            (0..3).filter_map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a != b).then_some(u64::from(a) << 32 | u64::from(b))
            })
        })
        .collect();
    edges.par_sort_unstable();
    // Runs of equal keys: (key, count).
    let count = |key: u64| {
        let start = edges.partition_point(|&e| e < key);
        edges[start..].iter().take_while(|&&e| e == key).count()
    };
    edges
        .par_chunk_by(|a, b| a == b)
        .filter(|run| {
            let e = run[0];
            let reverse = e.rotate_right(32);
            !(run.len() == 1 && count(reverse) == 1)
        })
        .count()
}

/// `positions` renumbered in the order `triangles` first use them, the unused dropped
/// (untouched when they are in that order already).
fn in_first_use_order(
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut next = 0u32;
    let ordered = triangles.iter().flatten().all(|&v| {
        if v == next {
            next += 1;
        }
        v < next
    });
    if ordered && next as usize == positions.len() {
        return (positions, triangles);
    }
    let mut new_index = vec![u32::MAX; positions.len()];
    let mut kept = Vec::with_capacity(positions.len());
    let triangles = triangles
        .into_iter()
        .map(|t| {
            t.map(|v| {
                let slot = &mut new_index[v as usize];
                if *slot == u32::MAX {
                    *slot = kept.len() as u32;
                    kept.push(positions[v as usize]);
                }
                *slot
            })
        })
        .collect();
    (kept, triangles)
}

/// FNV-1a over the coordinates' and indices' bytes.
fn digest(positions: &[Vec3], triangles: &[[u32; 3]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: [u8; 4]| {
        for b in bytes {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for p in positions {
        for c in p.to_array() {
            eat(c.to_le_bytes());
        }
    }
    for t in triangles {
        for i in t {
            eat(i.to_le_bytes());
        }
    }
    h
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A closed octahedron of "radius" 1.
    pub(crate) fn octahedron() -> TriangleMesh {
        let p = vec![
            Vec3::X,
            Vec3::NEG_X,
            Vec3::Y,
            Vec3::NEG_Y,
            Vec3::Z,
            Vec3::NEG_Z,
        ];
        let t = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        TriangleMesh::new(p, t).unwrap()
    }

    #[test]
    fn checks_and_queries() {
        let m = octahedron();
        assert!(m.is_closed());
        assert!(m.contains(Vec3::ZERO));
        assert!(!m.contains(Vec3::splat(2.0)));
        // The face x + y + z = 1 is 1/√3 from the origin.
        assert!((m.signed_distance(Vec3::ZERO) + 1.0 / 3f32.sqrt()).abs() < 1e-6);
        assert!((m.distance(Vec3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        assert_eq!(m.distance_within(Vec3::new(5.0, 0.0, 0.0), 1.0), None);
        let (t, n) = m
            .intersect(Vec3::new(3.0, 0.0, 0.0), Vec3::NEG_X, 0.0, 10.0)
            .unwrap();
        assert!((t - 2.0).abs() < 1e-5 && n.x.abs() > 0.5, "{t} {n}");
        // Bad inputs.
        let e = TriangleMesh::new(vec![Vec3::ZERO; 3], vec![]).unwrap_err();
        assert!(matches!(e, MeshError::NoTriangles { vertices: 3 }), "{e}");
        let e = TriangleMesh::new(
            vec![Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)],
            vec![[0, 1, 2]],
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("vertex 2 is"), "{e}");
        let e = TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 3]]).unwrap_err();
        assert!(matches!(e, MeshError::BadIndex { vertex: 3, .. }), "{e}");
        let e = TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 1]]).unwrap_err();
        assert!(matches!(e, MeshError::Degenerate(1)), "{e}");
        let e = check_mesh_size(10, 100_000_000).unwrap_err();
        assert!(e.to_string().contains("100000000 triangles"), "{e}");
        // An open mesh: the octahedron without one face.
        let mut open = m.triangles().to_vec();
        open.pop();
        let open = TriangleMesh::new(m.positions().to_vec(), open).unwrap();
        assert!(!open.is_closed());
        assert_eq!(open.open_edges(), 3);
        assert!(open.contains(Vec3::ZERO));
        assert_eq!(open.doubts().len(), 1);
        assert!(m.doubts().is_empty() && !m.was_inside_out());
        // Inside out: every face reversed works as the outward mesh, and says so.
        let inverted: Vec<[u32; 3]> = m.triangles().iter().map(|t| [t[0], t[2], t[1]]).collect();
        let inv = TriangleMesh::new(m.positions().to_vec(), inverted).unwrap();
        assert!(inv.was_inside_out() && inv.is_closed());
        assert!(inv.contains(Vec3::ZERO) && !inv.contains(Vec3::splat(2.0)));
        assert!((inv.winding_number(Vec3::ZERO) - 1.0).abs() < 1e-4);
        assert!(inv.doubts()[0].contains("inside out"));
    }

    /// Seeded meshes in any vertex order, with loose vertices and awkward coordinates,
    /// inside out or not: the OBJ text reads back as the same mesh, digest and all, and
    /// the same triangles in another vertex order make the same mesh.
    #[test]
    fn the_obj_text_reads_back_as_the_same_mesh() {
        let mut rng = crate::drand48::Drand48::seeded(0x5eed);
        let base = octahedron();
        for case in 0..40 {
            let n = base.positions().len();
            // A random permutation of the vertices, plus loose ones.
            let mut order: Vec<usize> = (0..n).collect();
            for i in (1..n).rev() {
                order.swap(i, (rng.next_f64() * (i + 1) as f64) as usize % (i + 1));
            }
            let scale = (rng.next_f64() * 1e3) as f32 + 1e-3;
            let mut positions: Vec<Vec3> = order
                .iter()
                .map(|&i| base.positions()[i] * scale + Vec3::splat(rng.next_f64() as f32 / 3.0))
                .collect();
            let loose = case % 3;
            for _ in 0..loose {
                positions.push(Vec3::splat(rng.next_f64() as f32 * 7.1));
            }
            let inverse: Vec<u32> = (0..n)
                .map(|i| order.iter().position(|&o| o == i).unwrap_or(0) as u32)
                .collect();
            let mut triangles: Vec<[u32; 3]> = base
                .triangles()
                .iter()
                .map(|t| t.map(|v| inverse[v as usize]))
                .collect();
            if case % 2 == 1 {
                for t in &mut triangles {
                    t.swap(1, 2);
                }
            }
            let m = TriangleMesh::new(positions.clone(), triangles.clone()).unwrap();
            assert_eq!(
                m.positions().len(),
                n,
                "case {case}: loose vertices dropped"
            );
            let back = crate::geometry::parse_obj(m.to_obj().as_bytes()).unwrap();
            assert_eq!(back.digest(), m.digest(), "case {case}");
            assert_eq!(back.positions(), m.positions(), "case {case}");
            assert_eq!(back.triangles(), m.triangles(), "case {case}");
            // The same triangles listed from another vertex order: the same mesh.
            let mut shuffled_positions = positions;
            shuffled_positions.reverse();
            let last = shuffled_positions.len() as u32 - 1;
            let shuffled: Vec<[u32; 3]> = triangles.iter().map(|t| t.map(|v| last - v)).collect();
            let again = TriangleMesh::new(shuffled_positions, shuffled).unwrap();
            assert_eq!(again.digest(), m.digest(), "case {case}");
        }
    }
}
