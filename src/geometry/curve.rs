//! A smooth curve through points, the smoke's path: a centripetal Catmull-Rom spline
//! (Barry and Goldman's pyramid with knots spaced by the square root of the chord length, so
//! a sharp turn makes no cusp or loop), sampled densely, with arc length and rotation-
//! minimising frames (Wang, Jüttler, Zheng and Liu's double reflection, 2008), and each
//! world point's coordinates along it: arc length `s` and the offsets `(u, v)` in the
//! normal plane.
//!
//! The frame at the start is `N` = the world x axis made perpendicular to the tangent (z
//! when the tangent is near x), `B = N × T`: a straight path up the y axis has `(N, T, B)` =
//! (x, y, z), so its coordinates are the world's. Beyond either end the curve continues as
//! a straight line along its end tangent.

use glam::Vec3;
use parry3d::query::PointQueryWithLocation;
use parry3d::shape::{Polyline, SegmentPointLocation};

/// Samples of the spline between two control points.
pub const SAMPLES_PER_SPAN: usize = 32;
/// Control points closer than this (relative to the curve's size) are one point.
const DUPLICATE: f32 = 1e-6;

/// Why points do not make a curve.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// Fewer than two distinct points.
    #[error("a path needs at least two distinct points, found {0}")]
    TooFew(usize),
    /// A coordinate is not finite.
    #[error("point {0} is not finite")]
    NotFinite(usize),
}

/// A point's coordinates along a [`Curve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveCoordinates {
    /// Arc length of the nearest point (negative before the start, beyond the length after
    /// the end, along the straight continuations).
    pub s: f32,
    /// Offset along the frame's normal `N`.
    pub u: f32,
    /// Offset along the frame's binormal `B`.
    pub v: f32,
}

/// A sampled curve with its frames.
pub struct Curve {
    points: Vec<Vec3>,
    /// Arc length at each sample.
    arc: Vec<f32>,
    /// Unit tangent at each sample.
    tangents: Vec<Vec3>,
    /// Rotation-minimising normal at each sample.
    normals: Vec<Vec3>,
    polyline: Polyline,
    /// The curvature at each sample: turning angle over segment length (0 at the ends).
    curvature: Vec<f32>,
    /// The largest of them.
    max_curvature: f32,
    /// An upper bound of how far the smooth arcs stray from the chords between samples.
    max_deviation: f32,
}

impl std::fmt::Debug for Curve {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Curve")
            .field("samples", &self.points.len())
            .field("length", &self.length())
            .finish()
    }
}

/// The point at parameter `t` of the centripetal Catmull-Rom span from `p[1]` to `p[2]`,
/// `t ∈ [0, 1]`.
fn catmull_rom(p: [Vec3; 4], t: f32) -> Vec3 {
    let knot = |a: Vec3, b: Vec3| a.distance(b).sqrt().max(1e-12);
    let t0 = 0.0;
    let t1 = t0 + knot(p[0], p[1]);
    let t2 = t1 + knot(p[1], p[2]);
    let t3 = t2 + knot(p[2], p[3]);
    let t = t1 + (t2 - t1) * t;
    let lerp = |a: Vec3, b: Vec3, ta: f32, tb: f32| (a * (tb - t) + b * (t - ta)) / (tb - ta);
    let a1 = lerp(p[0], p[1], t0, t1);
    let a2 = lerp(p[1], p[2], t1, t2);
    let a3 = lerp(p[2], p[3], t2, t3);
    let b1 = lerp(a1, a2, t0, t2);
    let b2 = lerp(a2, a3, t1, t3);
    lerp(b1, b2, t1, t2)
}

impl Curve {
    /// The curve through `control` (at least two distinct finite points).
    pub fn new(control: &[Vec3]) -> Result<Curve, CurveError> {
        if let Some(i) = control.iter().position(|p| !p.is_finite()) {
            return Err(CurveError::NotFinite(i));
        }
        let size = control
            .iter()
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()))
            .max(1.0);
        let mut pts: Vec<Vec3> = Vec::with_capacity(control.len());
        for &p in control {
            if pts
                .last()
                .is_none_or(|q: &Vec3| q.distance(p) > DUPLICATE * size)
            {
                pts.push(p);
            }
        }
        if pts.len() < 2 {
            return Err(CurveError::TooFew(pts.len()));
        }
        let n = pts.len();
        let at = |i: isize| -> Vec3 {
            if i < 0 {
                2.0 * pts[0] - pts[1]
            } else if i as usize >= n {
                2.0 * pts[n - 1] - pts[n - 2]
            } else {
                pts[i as usize]
            }
        };
        let mut points = Vec::with_capacity((n - 1) * SAMPLES_PER_SPAN + 1);
        for i in 0..n - 1 {
            let i = i as isize;
            let span = [at(i - 1), at(i), at(i + 1), at(i + 2)];
            for j in 0..SAMPLES_PER_SPAN {
                let p = catmull_rom(span, j as f32 / SAMPLES_PER_SPAN as f32);
                if points
                    .last()
                    .is_none_or(|q: &Vec3| q.distance(p) > DUPLICATE * size)
                {
                    points.push(p);
                }
            }
        }
        let last = pts[n - 1];
        if points
            .last()
            .is_none_or(|q: &Vec3| q.distance(last) > DUPLICATE * size)
        {
            points.push(last);
        }
        let m = points.len();
        let mut arc = Vec::with_capacity(m);
        arc.push(0.0f32);
        for k in 1..m {
            arc.push(arc[k - 1] + points[k].distance(points[k - 1]));
        }
        let tangents: Vec<Vec3> = (0..m)
            .map(|k| {
                let (a, b) = (points[k.saturating_sub(1)], points[(k + 1).min(m - 1)]);
                (b - a).normalize_or(Vec3::Y)
            })
            .collect();
        // The first normal: x made perpendicular to the tangent (z when the tangent is
        // near x), then carried along by double reflection.
        let t0 = tangents[0];
        let reference = if t0.x.abs() > 0.9 { Vec3::Z } else { Vec3::X };
        let mut normals = Vec::with_capacity(m);
        normals.push((reference - reference.dot(t0) * t0).normalize_or(Vec3::X));
        for k in 0..m - 1 {
            let (r, t) = (normals[k], tangents[k]);
            let v1 = points[k + 1] - points[k];
            let c1 = v1.dot(v1);
            let r_l = r - (2.0 / c1) * v1.dot(r) * v1;
            let t_l = t - (2.0 / c1) * v1.dot(t) * v1;
            let v2 = tangents[k + 1] - t_l;
            let c2 = v2.dot(v2);
            let next = if c2 > 0.0 {
                r_l - (2.0 / c2) * v2.dot(r_l) * v2
            } else {
                r_l
            };
            let tk = tangents[k + 1];
            normals.push((next - next.dot(tk) * tk).normalize_or(r));
        }
        let polyline = Polyline::new(
            points
                .iter()
                .map(|p| parry3d::math::Vector::new(p.x, p.y, p.z))
                .collect(),
            None,
        );
        let curvature: Vec<f32> = (0..m)
            .map(|k| {
                if k == 0 || k + 1 == m {
                    return 0.0;
                }
                let (a, b) = (points[k] - points[k - 1], points[k + 1] - points[k]);
                a.angle_between(b) / (0.5 * (a.length() + b.length()))
            })
            .collect();
        let max_curvature = curvature.iter().copied().fold(0.0f32, f32::max);
        let mut curve = Curve {
            points,
            arc,
            tangents,
            normals,
            polyline,
            curvature,
            max_curvature,
            max_deviation: 0.0,
        };
        // Sampled at eighths, with half again for what lies between.
        let deviation = (0..m - 1)
            .map(|k| {
                let (a, b) = (curve.points[k], curve.points[k + 1]);
                (1..8)
                    .map(|i| {
                        let w = i as f32 / 8.0;
                        curve.hermite(k, w).0.distance(a.lerp(b, w))
                    })
                    .fold(0.0f32, f32::max)
            })
            .fold(0.0f32, f32::max);
        curve.max_deviation = 1.5 * deviation;
        Ok(curve)
    }

    /// The arc length from the first point to the last.
    pub fn length(&self) -> f32 {
        self.arc.last().copied().unwrap_or(0.0)
    }

    /// How far the smooth arcs may stray from the chords between the samples.
    pub fn max_deviation(&self) -> f32 {
        self.max_deviation
    }

    /// The largest curvature (1 / radius) of the sampled curve.
    pub fn max_curvature(&self) -> f32 {
        self.max_curvature
    }

    /// The largest curvature of the curve over arc lengths `from..=to` (clamped to the
    /// curve), with the samples on either side.
    pub fn max_curvature_between(&self, from: f32, to: f32) -> f32 {
        let a = self.arc.partition_point(|&x| x < from).saturating_sub(1);
        let b = self
            .arc
            .partition_point(|&x| x <= to)
            .min(self.arc.len() - 1);
        self.curvature[a..=b.max(a)]
            .iter()
            .copied()
            .fold(0.0f32, f32::max)
    }

    /// The samples.
    pub fn samples(&self) -> &[Vec3] {
        &self.points
    }

    /// The point and frame `(point, T, N, B)` at arc length `s` (clamped to the curve; on
    /// the smooth arcs between the samples, the normal interpolated).
    pub fn frame_at(&self, s: f32) -> (Vec3, Vec3, Vec3, Vec3) {
        let s = s.clamp(0.0, self.length());
        let k = self
            .arc
            .partition_point(|&a| a <= s)
            .clamp(1, self.points.len() - 1)
            - 1;
        let len = self.arc[k + 1] - self.arc[k];
        let w = if len > 0.0 {
            (s - self.arc[k]) / len
        } else {
            0.0
        };
        let (p, t) = self.hermite(k, w);
        let n = self.normals[k].lerp(self.normals[k + 1], w);
        let n = (n - n.dot(t) * t).normalize_or(self.normals[k]);
        (p, t, n, n.cross(t))
    }

    /// The coordinates of world point `p`: the nearest point of the curve (or of its
    /// straight continuations past the ends) gives the arc length, and the offset from it,
    /// in that point's frame, gives `(u, v)`. Off the ends the offset's length is the
    /// distance to the continuation; elsewhere it is the distance to the curve.
    #[inline]
    pub fn coordinates(&self, p: Vec3) -> CurveCoordinates {
        let q = parry3d::math::Vector::new(p.x, p.y, p.z);
        let (_, (segment, location)) = self.polyline.project_local_point_and_get_location(q, false);
        let last = self.points.len() - 1;
        let mut k = (segment as usize).min(last - 1);
        let mut w = match location {
            SegmentPointLocation::OnVertex(end) => end as f32,
            SegmentPointLocation::OnEdge([_, w]) => w,
        };
        // The polyline's foot, refined on the smooth curve: each segment is the cubic
        // Hermite arc through its samples with their tangents, so the foot (and with it `s`
        // and the frame) moves continuously across the samples instead of jumping at them.
        for _ in 0..2 {
            w = self.foot(k, w, p);
            if w < 0.0 && k > 0 {
                k -= 1;
                w = 1.0;
            } else if w > 1.0 && k + 1 < last {
                k += 1;
                w = 0.0;
            } else {
                break;
            }
        }
        let w = w.clamp(0.0, 1.0);
        let (c, t) = self.hermite(k, w);
        let n = self.normals[k].lerp(self.normals[k + 1], w);
        let n = (n - n.dot(t) * t).normalize_or(self.normals[k]);
        let s0 = self.arc[k] + w * (self.arc[k + 1] - self.arc[k]);
        let offset = p - c;
        let along = offset.dot(t);
        let perp = offset - along * t;
        let b = n.cross(t);
        let at_end = (s0 <= 0.0 && along < 0.0) || (s0 >= self.length() && along > 0.0);
        // Inside the curve's range the offset is scaled to the whole distance to the foot
        // (a foot found to within the Newton steps sees the point a hair off its normal
        // plane), so the offset's length is never less than the distance to the curve.
        let scale = if at_end {
            1.0
        } else {
            let l = perp.length();
            if l > 0.0 { offset.length() / l } else { 1.0 }
        };
        CurveCoordinates {
            s: s0 + along,
            u: perp.dot(n) * scale,
            v: perp.dot(b) * scale,
        }
    }

    /// The point and unit tangent at parameter `w ∈ [0, 1]` of segment `k`'s Hermite arc.
    #[inline]
    fn hermite(&self, k: usize, w: f32) -> (Vec3, Vec3) {
        let (p0, p1) = (self.points[k], self.points[k + 1]);
        let len = self.arc[k + 1] - self.arc[k];
        let (m0, m1) = (self.tangents[k] * len, self.tangents[k + 1] * len);
        let (w2, w3) = (w * w, w * w * w);
        let point = p0 * (2.0 * w3 - 3.0 * w2 + 1.0)
            + m0 * (w3 - 2.0 * w2 + w)
            + p1 * (-2.0 * w3 + 3.0 * w2)
            + m1 * (w3 - w2);
        let d = p0 * (6.0 * w2 - 6.0 * w)
            + m0 * (3.0 * w2 - 4.0 * w + 1.0)
            + p1 * (-6.0 * w2 + 6.0 * w)
            + m1 * (3.0 * w2 - 2.0 * w);
        (point, d.normalize_or(self.tangents[k]))
    }

    /// Newton steps from `w` toward the parameter of segment `k`'s arc nearest `p`: the
    /// root of `(P(w) − p) · P'(w)`, by the tangent alone (the arc is near arc-length
    /// parametrised, so `|P'| ≈ len`).
    #[inline]
    fn foot(&self, k: usize, mut w: f32, p: Vec3) -> f32 {
        let len = self.arc[k + 1] - self.arc[k];
        if len <= 0.0 {
            return w;
        }
        for _ in 0..3 {
            let (c, t) = self.hermite(k, w);
            let step = (p - c).dot(t) / len;
            w += step;
            if step.abs() < 1e-6 || !(-0.5..=1.5).contains(&w) {
                break;
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_path_up_y_has_the_worlds_coordinates() {
        let c = Curve::new(&[Vec3::new(1.0, 0.0, 2.0), Vec3::new(1.0, 3.0, 2.0)]).unwrap();
        assert!((c.length() - 3.0).abs() < 1e-5);
        let k = c.coordinates(Vec3::new(1.25, 1.5, 1.9));
        assert!(
            (k.s - 1.5).abs() < 1e-5 && (k.u - 0.25).abs() < 1e-5 && (k.v + 0.1).abs() < 1e-5,
            "{k:?}"
        );
        // Past the ends: straight continuations.
        let below = c.coordinates(Vec3::new(1.1, -0.5, 2.0));
        assert!(
            (below.s + 0.5).abs() < 1e-5 && (below.u - 0.1).abs() < 1e-5,
            "{below:?}"
        );
        let above = c.coordinates(Vec3::new(1.0, 4.0, 2.3));
        assert!(
            (above.s - 4.0).abs() < 1e-5 && (above.v - 0.3).abs() < 1e-5,
            "{above:?}"
        );
        assert!(Curve::new(&[Vec3::ONE, Vec3::ONE]).is_err());
    }

    #[test]
    fn frames_stay_perpendicular_and_coordinates_invert_the_frame() {
        let pts = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.3, 0.5, 0.0),
            Vec3::new(-0.2, 1.0, 0.2),
            Vec3::new(0.1, 1.6, -0.1),
        ];
        let c = Curve::new(&pts).unwrap();
        // Through its control points.
        for p in pts {
            let d = c
                .samples()
                .iter()
                .map(|q| q.distance(p))
                .fold(f32::MAX, f32::min);
            assert!(d < 1e-5, "{p}: {d}");
        }
        // Moving along the curve, the coordinates move smoothly (no jump at the samples).
        let mut last: Option<CurveCoordinates> = None;
        for i in 0..2000 {
            let q = c.frame_at(c.length() * i as f32 / 2000.0).0 + Vec3::new(0.02, 0.01, 0.03);
            let k = c.coordinates(q);
            if let Some(l) = last {
                assert!(
                    (k.s - l.s).abs() < 0.01 && (k.u - l.u).abs() < 0.01,
                    "{l:?} → {k:?}"
                );
            }
            last = Some(k);
        }
        for i in 1..40 {
            let s = c.length() * i as f32 / 40.0;
            let (p, t, n, b) = c.frame_at(s);
            assert!(t.dot(n).abs() < 1e-4 && (n.length() - 1.0).abs() < 1e-4);
            assert!((b.length() - 1.0).abs() < 1e-4);
            // A point at (u, v) = (0.03, −0.02) off the curve comes back.
            let q = p + 0.03 * n - 0.02 * b;
            let k = c.coordinates(q);
            assert!(
                (k.s - s).abs() < 2e-3 && (k.u - 0.03).abs() < 2e-3 && (k.v + 0.02).abs() < 2e-3,
                "{s}: {k:?}"
            );
        }
    }
}
