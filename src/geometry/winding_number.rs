//! The generalised winding number of a triangle mesh (Jacobson, Kavan and Sorkine-Hornung,
//! "Robust Inside-Outside Segmentation using Generalized Winding Numbers", 2013): the solid
//! angle the surface subtends at a point, over 4π. It is 1 inside a closed mesh and 0
//! outside, and degrades gracefully for meshes with holes, which is why it decides the
//! sign of the envelopes' distances.
//!
//! Evaluated in O(log n) as Barill et al.'s "Fast Winding Numbers for Soups and Clouds"
//! (2018) do: a bounding-volume hierarchy whose nodes carry the first-order (dipole)
//! expansion of their triangles — the area-weighted normal sum at the area-weighted
//! centroid. A node farther than [`BETA`] times its radius contributes its dipole; nearer
//! ones are opened, down to leaves whose triangles contribute their exact solid angles
//! (Van Oosterom and Strackee's formula). The traversal order is fixed, so a point's value
//! does not depend on threads.

use glam::Vec3;

/// A node is expanded when the point is nearer than this many times its radius. At 2 the
/// first-order error stays within a few hundredths of the exact winding number (what the
/// sign needs: inside is ≥ ½); Barill et al. use 2 as well.
const BETA: f32 = 2.0;
/// Most triangles in a leaf.
const LEAF_TRIANGLES: usize = 8;
/// Depth of the traversal stack: a median split of 2²⁴ triangles is 21 levels deep.
const STACK: usize = 64;

/// One node: its dipole and either two children or a run of triangles.
#[derive(Clone, Copy, Debug)]
struct Node {
    /// Area-weighted centroid of its triangles.
    center: Vec3,
    /// Sum of area × unit normal (half the sum of the edge cross products).
    normal: Vec3,
    /// Largest distance from `center` to a vertex of its triangles.
    radius: f32,
    /// Leaf: first triangle in `triangles`; inner node: index of the first child (the
    /// second follows it).
    first: u32,
    /// Leaf: number of triangles; inner node: 0.
    count: u32,
}

/// The hierarchy over a mesh's triangles.
pub(crate) struct WindingNumbers {
    nodes: Vec<Node>,
    /// The triangles' corners, in leaf order.
    triangles: Vec<[Vec3; 3]>,
}

impl WindingNumbers {
    /// The hierarchy of the triangles `triangles` over `positions` (indices checked).
    pub(crate) fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        let mut corners: Vec<[Vec3; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| positions[i as usize]))
            .collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_TRIANGLES + 1);
        nodes.push(node_of(&corners, 0));
        // Split breadth-first with an explicit work list: (node, first, count).
        let mut work = vec![(0usize, 0usize, corners.len())];
        while let Some((index, first, count)) = work.pop() {
            if count <= LEAF_TRIANGLES {
                continue;
            }
            let run = &mut corners[first..first + count];
            let centroid = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
            let (lo, hi) = run
                .iter()
                .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), t| {
                    (lo.min(centroid(t)), hi.max(centroid(t)))
                });
            let extent = hi - lo;
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            let half = count / 2;
            run.select_nth_unstable_by(half, |a, b| {
                centroid(a)[axis].total_cmp(&centroid(b)[axis])
            });
            let child = nodes.len();
            nodes.push(node_of(&corners[first..first + half], first));
            nodes.push(node_of(&corners[first + half..first + count], first + half));
            nodes[index].first = child as u32;
            nodes[index].count = 0;
            work.push((child, first, half));
            work.push((child + 1, first + half, count - half));
        }
        Self {
            nodes,
            triangles: corners,
        }
    }

    /// The winding number at `p`.
    pub(crate) fn at(&self, p: Vec3) -> f32 {
        let mut stack = [0u32; STACK];
        let mut depth = 1;
        let mut sum = 0.0f64;
        while depth > 0 {
            depth -= 1;
            let node = &self.nodes[stack[depth] as usize];
            let r = node.center - p;
            let dist = r.length();
            if node.count > 0 {
                if dist > BETA * node.radius {
                    sum += dipole(r, dist, node.normal);
                } else {
                    let first = node.first as usize;
                    for t in &self.triangles[first..first + node.count as usize] {
                        sum += solid_angle(t, p) as f64;
                    }
                }
            } else if dist > BETA * node.radius || depth + 2 > STACK {
                sum += dipole(r, dist, node.normal);
            } else {
                stack[depth] = node.first;
                stack[depth + 1] = node.first + 1;
                depth += 2;
            }
        }
        (sum / (4.0 * std::f64::consts::PI)) as f32
    }
}

/// The solid angle of a dipole of moment `normal` at offset `r` (length `dist`).
#[inline]
fn dipole(r: Vec3, dist: f32, normal: Vec3) -> f64 {
    (r.dot(normal) as f64) / (dist as f64).powi(3)
}

/// The signed solid angle triangle `t` subtends at `p` (Van Oosterom and Strackee): positive
/// when `p` is behind it (on the side its counter-clockwise normal points away from).
#[inline]
fn solid_angle(t: &[Vec3; 3], p: Vec3) -> f32 {
    let (a, b, c) = (t[0] - p, t[1] - p, t[2] - p);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let denom = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * det.atan2(denom)
}

/// The node over `run`, whose first triangle is `first`.
fn node_of(run: &[[Vec3; 3]], first: usize) -> Node {
    let mut area_sum = 0.0f32;
    let mut weighted = Vec3::ZERO;
    let mut normal = Vec3::ZERO;
    for t in run {
        let cross = (t[1] - t[0]).cross(t[2] - t[0]);
        let area = 0.5 * cross.length();
        area_sum += area;
        weighted += area * (t[0] + t[1] + t[2]) / 3.0;
        normal += 0.5 * cross;
    }
    let center = if area_sum > 0.0 {
        weighted / area_sum
    } else {
        run.iter().map(|t| t[0]).sum::<Vec3>() / run.len().max(1) as f32
    };
    let radius = run
        .iter()
        .flat_map(|t| t.iter())
        .map(|v| v.distance(center))
        .fold(0.0f32, f32::max);
    Node {
        center,
        normal,
        radius,
        first: first as u32,
        count: run.len() as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;

    /// A UV sphere of radius 1, `n` segments around, counter-clockwise from outside.
    fn sphere(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = vec![Vec3::Y, Vec3::NEG_Y];
        let rings = n / 2;
        for i in 1..rings {
            let th = std::f32::consts::PI * i as f32 / rings as f32;
            for j in 0..n {
                let ph = std::f32::consts::TAU * j as f32 / n as f32;
                p.push(Vec3::new(
                    th.sin() * ph.cos(),
                    th.cos(),
                    -th.sin() * ph.sin(),
                ));
            }
        }
        let at = |i: u32, j: u32| 2 + (i - 1) * n + j % n;
        let mut t = Vec::new();
        for j in 0..n {
            t.push([0, at(1, j), at(1, j + 1)]);
            t.push([1, at(rings - 1, j + 1), at(rings - 1, j)]);
        }
        for i in 1..rings - 1 {
            for j in 0..n {
                t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        (p, t)
    }

    #[test]
    fn one_inside_zero_outside_and_the_fast_sum_agrees_with_the_exact_one() {
        let (p, t) = sphere(48);
        let w = WindingNumbers::new(&p, &t);
        let exact = |q: Vec3| {
            t.iter()
                .map(|t| solid_angle(&t.map(|i| p[i as usize]), q) as f64)
                .sum::<f64>()
                / (4.0 * std::f64::consts::PI)
        };
        let mut rng = Drand48::seeded(3);
        for _ in 0..300 {
            let mut r = || (rng.next_f64() as f32 - 0.5) * 5.0;
            let q = Vec3::new(r(), r(), r());
            let (fast, slow) = (w.at(q) as f64, exact(q));
            assert!((fast - slow).abs() < 0.03, "{q}: {fast} vs {slow}");
            let inside = q.length() < 0.98;
            let outside = q.length() > 1.02;
            if inside {
                assert!((slow - 1.0).abs() < 1e-3, "{q}: {slow}");
            }
            if outside {
                assert!(slow.abs() < 1e-3, "{q}: {slow}");
            }
        }
    }
}
