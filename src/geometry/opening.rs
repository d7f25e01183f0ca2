//! The opening of a vessel: where steam leaves a cup. The mesh, placed in the world (whose
//! y axis is up), is cut by the horizontal plane [`SLICE_DEPTH`] of its height below its
//! top; the cut's loops are closed polygons (a thick-walled cup gives two, the inner and the
//! outer wall; a single-sheet cup one). The opening is the smallest loop around the middle
//! of the cut — the inner wall — with its area's centroid as centre and the radius of the
//! disk of the same area.

use std::collections::HashMap;

use glam::{Vec2, Vec3};

use super::placement::Placement;
use super::triangles::TriangleMesh;

/// Depth of the cut below the top, as a fraction of the mesh's height.
pub const SLICE_DEPTH: f32 = 0.02;

/// A vessel's opening: a horizontal disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opening {
    /// World centre of the disk.
    pub center: Vec3,
    /// Its radius.
    pub radius: f32,
}

/// The opening of `mesh` placed by `placement`, or `None` when the cut finds no loop.
pub fn opening(mesh: &TriangleMesh, placement: &Placement) -> Option<Opening> {
    let world: Vec<Vec3> = mesh
        .positions()
        .iter()
        .map(|p| placement.to_world(*p))
        .collect();
    let (lo, hi) = world
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
    let height = hi - lo;
    if height.is_nan() || height <= 0.0 {
        return None;
    }
    let mut y = hi - SLICE_DEPTH * height;
    // Keep the plane off every vertex, so each crossing is on an edge's interior.
    while world.iter().any(|p| p.y == y) {
        y -= 1e-4 * height;
    }
    // One crossing point per edge the plane cuts; each cut triangle joins two of them.
    let mut points: HashMap<(u32, u32), usize> = HashMap::new();
    let mut xz: Vec<Vec2> = Vec::new();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    let mut crossing = |a: u32, b: u32| -> usize {
        let key = (a.min(b), a.max(b));
        *points.entry(key).or_insert_with(|| {
            let (p, q) = (world[a as usize], world[b as usize]);
            let t = (y - p.y) / (q.y - p.y);
            let c = p + (q - p) * t;
            xz.push(Vec2::new(c.x, c.z));
            xz.len() - 1
        })
    };
    for t in mesh.triangles() {
        let above = t.map(|i| world[i as usize].y > y);
        let cut: Vec<usize> = (0..3)
            .filter(|&k| above[k] != above[(k + 1) % 3])
            .map(|k| crossing(t[k], t[(k + 1) % 3]))
            .collect();
        if let [a, b] = cut[..] {
            pairs.push((a, b));
        }
    }
    let mut links: Vec<Vec<usize>> = vec![Vec::new(); xz.len()];
    for (a, b) in pairs {
        links[a].push(b);
        links[b].push(a);
    }
    // Walk the loops (an open mesh's chain is closed by its chord).
    let mut seen = vec![false; xz.len()];
    let mut loops: Vec<Vec<Vec2>> = Vec::new();
    for start in 0..xz.len() {
        if seen[start] {
            continue;
        }
        let mut chain = vec![start];
        seen[start] = true;
        let mut current = start;
        while let Some(&next) = links[current].iter().find(|&&n| !seen[n]) {
            seen[next] = true;
            chain.push(next);
            current = next;
        }
        if chain.len() >= 3 {
            loops.push(chain.iter().map(|&i| xz[i]).collect());
        }
    }
    let area_and_centroid = |poly: &[Vec2]| {
        let (mut a, mut c) = (0.0f32, Vec2::ZERO);
        for k in 0..poly.len() {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            let cross = p.perp_dot(q);
            a += cross;
            c += (p + q) * cross;
        }
        let a = 0.5 * a;
        (a.abs(), if a != 0.0 { c / (6.0 * a) } else { poly[0] })
    };
    let contains = |poly: &[Vec2], p: Vec2| {
        let mut inside = false;
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
        }
        inside
    };
    let all: Vec<Vec2> = loops.iter().flatten().copied().collect();
    let middle = all.iter().copied().sum::<Vec2>() / all.len().max(1) as f32;
    let around: Vec<&Vec<Vec2>> = loops.iter().filter(|l| contains(l, middle)).collect();
    let candidates = if around.is_empty() {
        loops.iter().collect()
    } else {
        around
    };
    let best = candidates
        .into_iter()
        .map(|l| area_and_centroid(l))
        .filter(|(a, _)| *a > 0.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    let (area, centre) = best;
    Some(Opening {
        center: Vec3::new(centre.x, y, centre.y),
        radius: (area / std::f32::consts::PI).sqrt(),
    })
}
