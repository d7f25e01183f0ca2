//! Empty-space skipping: a coarse grid of cells that may hold density, and a 3D DDA that
//! turns a ray into the parameter intervals crossing such cells (what OpenVDB's
//! `VolumeRayIntersector` does with its hierarchical DDA). Missing leaves and inactive
//! tiles cost no samples.

use glam::{DVec3, IVec3, UVec3, Vec3};

use crate::aabb::Aabb;
use crate::grid::{Grid, LEAF_LOG2_DIM, Transform};
use crate::solid_space::GasObject;

/// Most cells an occupancy grid holds; coarser cells are used beyond.
const MAX_CELLS: u64 = 1 << 24;

/// Which cells of index space may hold density.
#[derive(Clone, Debug)]
pub struct Occupancy {
    transform: Transform,
    /// Voxels per cell along each axis (8 · 2^k).
    cell: i32,
    /// The first cell.
    lo: IVec3,
    dims: UVec3,
    occupied: Vec<bool>,
    /// Per cell, the largest density a sample in it can read (its own and its neighbours'
    /// values: the trilinear filter's reach); infinite where it is not known.
    bound: Vec<f32>,
}

impl Occupancy {
    fn empty(transform: Transform) -> Self {
        Self {
            transform,
            cell: 1 << LEAF_LOG2_DIM,
            lo: IVec3::ZERO,
            dims: UVec3::ZERO,
            occupied: Vec::new(),
            bound: Vec::new(),
        }
    }

    /// Cells of `size` voxels covering index boxes `boxes` (inclusive voxel ranges, each
    /// with the largest value in it), grown by one cell for the trilinear filter's reach.
    fn from_boxes(
        transform: Transform,
        lo: IVec3,
        hi: IVec3,
        mut each: impl FnMut(&mut dyn FnMut(IVec3, IVec3, f32)),
    ) -> Self {
        let mut cell = 1i32 << LEAF_LOG2_DIM;
        let cells = |cell: i32| ((hi - lo).as_i64vec3() / cell as i64 + 3).max(glam::I64Vec3::ONE);
        while cells(cell).element_product() as u64 > MAX_CELLS {
            cell *= 2;
        }
        let c_lo = lo.div_euclid(IVec3::splat(cell)) - IVec3::ONE;
        let c_hi = hi.div_euclid(IVec3::splat(cell)) + IVec3::ONE;
        let dims = (c_hi - c_lo + IVec3::ONE).as_uvec3();
        let mut occ = Self {
            transform,
            cell,
            lo: c_lo,
            dims,
            occupied: vec![false; (dims.x * dims.y * dims.z) as usize],
            bound: vec![0.0; (dims.x * dims.y * dims.z) as usize],
        };
        let mut marks = Vec::new();
        each(&mut |a: IVec3, b: IVec3, max: f32| {
            let ca = a.div_euclid(IVec3::splat(cell));
            let cb = b.div_euclid(IVec3::splat(cell));
            marks.push((ca, cb, max));
        });
        for (ca, cb, max) in marks {
            // NaN counts as unknown: as large as can be.
            let max = if max.is_nan() { f32::INFINITY } else { max };
            for x in ca.x - 1..=cb.x + 1 {
                for y in ca.y - 1..=cb.y + 1 {
                    for z in ca.z - 1..=cb.z + 1 {
                        if let Some(i) = occ.cell_index(IVec3::new(x, y, z)) {
                            occ.occupied[i] = true;
                            occ.bound[i] = occ.bound[i].max(max);
                        }
                    }
                }
            }
        }
        occ
    }

    /// Cells holding the grid's leaves and active tiles, each with the largest value a
    /// sample in it can read ([`Occupancy::bound_at`]).
    pub fn from_grid(grid: &Grid) -> Self {
        let Some((lo, hi)) = grid.tree.active_bbox() else {
            return Self::empty(grid.transform);
        };
        Self::from_boxes(grid.transform, lo, hi, |mark| {
            grid.tree.visit_leaves(&mut |l| {
                use crate::grid::Node;
                mark(l.origin(), l.origin() + IVec3::splat(7), leaf_max(l));
            });
            grid.tree.visit_active_tiles(&mut |o, log2, v| {
                mark(o, o + IVec3::splat((1 << log2) - 1), v)
            });
        })
    }

    /// Cells holding the leaves and active tiles of any of `grids`, in the index space of
    /// the first (a glowing gas's density and temperature: where there is density or
    /// emission). A grid on another lattice marks the cells its boxes cover. The first is
    /// the density: its values bound the cells' ([`Occupancy::bound_at`]); the others add
    /// cells, not density.
    pub fn from_grids(grids: &[&Grid]) -> Self {
        let Some(first) = grids.first() else {
            return Self::empty(Transform::uniform(1.0));
        };
        let base = first.transform;
        // Each grid's boxes in the first's index space.
        let mut boxes: Vec<(IVec3, IVec3, f32)> = Vec::new();
        for (n, g) in grids.iter().enumerate() {
            let same = g.transform == base;
            let density = n == 0;
            let mut push = |a: IVec3, b: IVec3, max: f32| {
                let max = if density { max } else { 0.0 };
                if same {
                    boxes.push((a, b, max));
                } else {
                    let (lo, hi) = g.transform.world_bounds(a, b);
                    let (ia, ib) = (base.world_to_index(lo), base.world_to_index(hi));
                    let (l, h) = (ia.min(ib).floor(), ia.max(ib).ceil());
                    let limit = (i32::MAX / 4) as f64;
                    if l.abs().max_element() < limit && h.abs().max_element() < limit {
                        boxes.push((l.as_ivec3(), h.as_ivec3(), max));
                    }
                }
            };
            g.tree.visit_leaves(&mut |l| {
                use crate::grid::Node;
                push(l.origin(), l.origin() + IVec3::splat(7), leaf_max(l));
            });
            g.tree.visit_active_tiles(&mut |o, log2, v| {
                push(o, o + IVec3::splat((1 << log2) - 1), v)
            });
        }
        let Some(lo) = boxes.iter().map(|b| b.0).reduce(IVec3::min) else {
            return Self::empty(base);
        };
        let hi = boxes.iter().map(|b| b.1).fold(lo, IVec3::max);
        Self::from_boxes(base, lo, hi, |mark| {
            for &(a, b, max) in &boxes {
                mark(a, b, max);
            }
        })
    }

    /// Cells where the model may be nonzero, at the resolution of voxels of `voxel_size`.
    pub fn from_model(gas: &GasObject, voxel_size: f32) -> Self {
        let transform = Transform::uniform(voxel_size as f64);
        let b = gas.bounds();
        if b.is_empty() || !b.is_finite() {
            return Self::empty(transform);
        }
        let lo = (b.min / voxel_size).floor().as_ivec3();
        let hi = (b.max / voxel_size).ceil().as_ivec3();
        Self::from_boxes(transform, lo, hi, |mark| {
            let cell = 1i32 << LEAF_LOG2_DIM;
            let (c_lo, c_hi) = (
                lo.div_euclid(IVec3::splat(cell)),
                hi.div_euclid(IVec3::splat(cell)),
            );
            for x in c_lo.x..=c_hi.x {
                for y in c_lo.y..=c_hi.y {
                    for z in c_lo.z..=c_hi.z {
                        let a = IVec3::new(x, y, z) * cell;
                        let region = Aabb::new(
                            (a - 1).as_vec3() * voxel_size,
                            (a + cell).as_vec3() * voxel_size,
                        );
                        if gas.may_be_nonzero(&region) {
                            mark(a, a + IVec3::splat(cell - 1), f32::INFINITY);
                        }
                    }
                }
            }
        })
    }

    fn cell_index(&self, c: IVec3) -> Option<usize> {
        let r = c - self.lo;
        if r.cmplt(IVec3::ZERO).any() || r.cmpge(self.dims.as_ivec3()).any() {
            return None;
        }
        let r = r.as_uvec3();
        Some(((r.x * self.dims.y + r.y) * self.dims.z + r.z) as usize)
    }

    /// False when no cell the world segment `a → b` passes through may hold density (its
    /// index box's cells, so a test of a few cells for a short segment): then every sample
    /// on it is 0.
    #[inline]
    pub fn segment_may_hold(&self, a: Vec3, b: Vec3) -> bool {
        if self.occupied.is_empty() {
            return false;
        }
        let ia = self.transform.world_to_index(a.as_dvec3());
        let ib = self.transform.world_to_index(b.as_dvec3());
        let cell = f64::from(self.cell);
        let lo = (ia.min(ib) / cell).floor() - self.lo.as_dvec3();
        let hi = (ia.max(ib) / cell).floor() - self.lo.as_dvec3();
        let top = (self.dims.as_ivec3() - IVec3::ONE).as_dvec3();
        if hi.cmplt(DVec3::ZERO).any() || lo.cmpgt(top).any() || !(lo.is_finite() && hi.is_finite())
        {
            return false;
        }
        let lo = lo.max(DVec3::ZERO).as_uvec3();
        let hi = hi.min(top).as_uvec3();
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                let row = ((x * self.dims.y + y) * self.dims.z) as usize;
                if self.occupied[row + lo.z as usize..=row + hi.z as usize]
                    .iter()
                    .any(|&o| o)
                {
                    return true;
                }
            }
        }
        false
    }

    /// `count` world points spread uniformly over the occupied cells, the `i`-th from
    /// `pick(i)`: a number in `[0, 1)` choosing the cell and a point of the unit cube
    /// placing it there. Empty when no cell is occupied. Where the density may be, rather
    /// than over its whole box: the shadow sizing's probes ([`crate::shadow`]) land in the
    /// gas even when it fills a twelfth of its box.
    pub fn points(&self, count: u32, pick: impl Fn(u32) -> (f32, Vec3)) -> Vec<Vec3> {
        let cells: Vec<u32> = (0..self.occupied.len() as u32)
            .filter(|&i| self.occupied[i as usize])
            .collect();
        if cells.is_empty() {
            return Vec::new();
        }
        let (dy, dz) = (self.dims.y, self.dims.z);
        (0..count)
            .map(|i| {
                let (c, u) = pick(i);
                let k = ((c * cells.len() as f32) as usize).min(cells.len() - 1);
                let idx = cells[k];
                let r = UVec3::new(idx / (dy * dz), idx / dz % dy, idx % dz).as_ivec3();
                let first = (self.lo + r) * self.cell;
                let ijk = first.as_dvec3() + u.as_dvec3() * self.cell as f64;
                self.transform.index_to_world(ijk).as_vec3()
            })
            .collect()
    }

    /// Calls `f` with the world box of each cell that may hold density.
    pub fn each_box(&self, f: &mut dyn FnMut(Aabb)) {
        let (dy, dz) = (self.dims.y, self.dims.z);
        for (idx, _) in self.occupied.iter().enumerate().filter(|(_, o)| **o) {
            let idx = idx as u32;
            let r = UVec3::new(idx / (dy * dz), idx / dz % dy, idx % dz).as_ivec3();
            let first = (self.lo + r) * self.cell;
            let (a, b) = self
                .transform
                .world_bounds(first, first + IVec3::splat(self.cell - 1));
            f(Aabb::new(a.as_vec3(), b.as_vec3()));
        }
    }

    /// The largest density a sample at world point `p` can read (0 outside every occupied
    /// cell, infinite where not known).
    pub fn bound_at(&self, p: Vec3) -> f32 {
        let i = self.transform.world_to_index(p.as_dvec3()) / f64::from(self.cell);
        if !i.is_finite() || i.abs().max_element() > f64::from(i32::MAX / 2) {
            return 0.0;
        }
        self.cell_index(i.floor().as_ivec3())
            .map_or(0.0, |c| if self.occupied[c] { self.bound[c] } else { 0.0 })
    }

    /// Fraction of cells occupied (for reports).
    pub fn fill(&self) -> f32 {
        if self.occupied.is_empty() {
            return 0.0;
        }
        self.occupied.iter().filter(|o| **o).count() as f32 / self.occupied.len() as f32
    }

    /// Calls `f(t0, t1)` for each run of occupied cells the ray `o + t·d` (world space,
    /// `0 ≤ t ≤ t_max`) crosses, nearest first; stops when `f` returns false.
    pub fn intervals(&self, o: Vec3, d: Vec3, t_max: f32, mut f: impl FnMut(f32, f32) -> bool) {
        self.intervals_by(o, d, t_max, |_| 0, |t0, t1, _| f(t0, t1));
    }

    /// [`intervals`](Self::intervals) split where the class `class(bound)` of the cells'
    /// density bounds changes: `f(t0, t1, class)` for each run of occupied cells of one
    /// class (the marcher's step halvings, [`crate::render`]). A class that is the same for
    /// every cell gives the runs `intervals` gives.
    pub fn intervals_by(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        class: impl Fn(f32) -> u32,
        mut f: impl FnMut(f32, f32, u32) -> bool,
    ) {
        if self.occupied.is_empty() {
            return;
        }
        let cs = self.cell as f64;
        // The ray in cell space: the parameter t is the same in every affine space.
        let oi = self.transform.world_to_index(o.as_dvec3()) / cs;
        let di = (self.transform.world_to_index(o.as_dvec3() + d.as_dvec3()) / cs) - oi;
        let lo = self.lo.as_dvec3();
        let hi = lo + self.dims.as_dvec3();
        let Some((t0, t1)) = ray_box64(oi, di, lo, hi) else {
            return;
        };
        let t1 = t1.min(t_max as f64);
        if t0 >= t1 {
            return;
        }
        let mut t = t0;
        let start = oi + di * (t0 + 1e-9);
        let mut c = start
            .floor()
            .as_ivec3()
            .clamp(self.lo, self.lo + self.dims.as_ivec3() - 1);
        let step = IVec3::new(sign(di.x), sign(di.y), sign(di.z));
        let next_boundary = |c: IVec3, axis: usize| -> f64 {
            let edge = if step[axis] > 0 {
                c[axis] as f64 + 1.0
            } else {
                c[axis] as f64
            };
            if di[axis] == 0.0 {
                f64::INFINITY
            } else {
                (edge - oi[axis]) / di[axis]
            }
        };
        let mut t_next = DVec3::new(
            next_boundary(c, 0),
            next_boundary(c, 1),
            next_boundary(c, 2),
        );
        let t_delta = DVec3::new(
            if di.x == 0.0 {
                f64::INFINITY
            } else {
                1.0 / di.x.abs()
            },
            if di.y == 0.0 {
                f64::INFINITY
            } else {
                1.0 / di.y.abs()
            },
            if di.z == 0.0 {
                f64::INFINITY
            } else {
                1.0 / di.z.abs()
            },
        );
        let mut run: Option<(f64, u32)> = None;
        while let Some(i) = self.cell_index(c) {
            let axis = t_next.min_position();
            let t_exit = t_next[axis].min(t1);
            let here = self.occupied[i].then(|| class(self.bound[i]));
            match (run, here) {
                (Some((s, k)), Some(h)) if h != k => {
                    if !f(s as f32, t as f32, k) {
                        return;
                    }
                    run = Some((t, h));
                }
                (None, Some(h)) => run = Some((t, h)),
                (Some((s, k)), None) => {
                    run = None;
                    if !f(s as f32, t as f32, k) {
                        return;
                    }
                }
                _ => {}
            }
            t = t_exit;
            if t >= t1 {
                break;
            }
            c[axis] += step[axis];
            t_next[axis] += t_delta[axis];
        }
        if let Some((s, k)) = run {
            f(s as f32, t.min(t1) as f32, k);
        }
    }
}

/// The largest value of a leaf (its inactive voxels too: the filter reads them), infinite
/// when one is NaN.
fn leaf_max(l: &crate::grid::Leaf) -> f32 {
    l.values.iter().fold(f32::NEG_INFINITY, |m, &v| {
        if v.is_nan() { f32::INFINITY } else { m.max(v) }
    })
}

fn sign(v: f64) -> i32 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// The parametric range (t ≥ 0) in which `o + t·d` lies inside `[lo, hi]`.
fn ray_box64(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<(f64, f64)> {
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
        } else {
            let (u, v) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
            t0 = t0.max(u.min(v));
            t1 = t1.min(u.max(v));
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_lie_in_occupied_cells_only() {
        let mut grid = Grid::new(Transform::uniform(0.5));
        grid.tree.set(IVec3::new(40, 3, 3), 1.0);
        grid.tree.set(IVec3::new(-90, 60, 3), 1.0);
        let occ = Occupancy::from_grid(&grid);
        let pick = |i: u32| {
            let u = |k: u32| ((i * 7919 + k * 104_729) % 1000) as f32 / 1000.0;
            (u(0), Vec3::new(u(1), u(2), u(3)))
        };
        let points = occ.points(500, pick);
        assert_eq!(points.len(), 500);
        assert_eq!(points, occ.points(500, pick));
        let (mut near_a, mut near_b) = (0, 0);
        for p in &points {
            // Every point in a cell that may hold density: within a cell (8 voxels) and its
            // one-cell margin of one of the two voxels.
            let q = *p / 0.5;
            let a = (q - Vec3::new(40.0, 3.0, 3.0)).abs().max_element();
            let b = (q - Vec3::new(-90.0, 60.0, 3.0)).abs().max_element();
            assert!(a < 24.0 || b < 24.0, "{p}");
            near_a += (a < 24.0) as u32;
            near_b += (b < 24.0) as u32;
            assert!(occ.segment_may_hold(*p, *p));
        }
        assert!(near_a > 100 && near_b > 100, "{near_a} {near_b}");
        assert!(
            Occupancy::from_grid(&Grid::new(Transform::uniform(1.0)))
                .points(10, pick)
                .is_empty()
        );
    }

    #[test]
    fn runs_split_where_the_bound_changes_class_and_cover_the_same_cells() {
        // Two leaves in a row along x, a thin one and a dense one 3 leaves apart.
        let mut grid = Grid::new(Transform::uniform(1.0));
        grid.tree.set(IVec3::new(0, 3, 3), 0.5);
        grid.tree.set(IVec3::new(24, 3, 3), 9.0);
        let occ = Occupancy::from_grid(&grid);
        assert_eq!(occ.bound_at(Vec3::new(3.0, 3.0, 3.0)), 0.5);
        assert_eq!(occ.bound_at(Vec3::new(27.0, 3.0, 3.0)), 9.0);
        // The dense leaf's reach: the cell before it reads it too.
        assert_eq!(occ.bound_at(Vec3::new(19.0, 3.0, 3.0)), 9.0);
        assert_eq!(occ.bound_at(Vec3::new(300.0, 3.0, 3.0)), 0.0);
        let (o, d) = (Vec3::new(-50.0, 3.5, 3.5), Vec3::X);
        let mut plain = Vec::new();
        occ.intervals(o, d, 1000.0, |a, b| {
            plain.push((a, b));
            true
        });
        let mut classed = Vec::new();
        occ.intervals_by(
            o,
            d,
            1000.0,
            |b| u32::from(b > 1.0),
            |a, b, k| {
                classed.push((a, b, k));
                true
            },
        );
        // One run plainly (the cells touch), split in two by class; the same cells.
        assert_eq!(plain.len(), 1, "{plain:?}");
        assert_eq!(classed.len(), 2, "{classed:?}");
        assert_eq!((classed[0].0, classed[1].1), plain[0]);
        assert_eq!(classed[0].1, classed[1].0);
        assert_eq!((classed[0].2, classed[1].2), (0, 1));
    }

    #[test]
    fn a_glows_cells_are_bounded_by_the_density_alone() {
        let mut density = Grid::new(Transform::uniform(1.0));
        density.tree.set(IVec3::new(0, 3, 3), 4.0);
        let mut temperature = Grid::new(Transform::uniform(1.0));
        temperature.tree.set(IVec3::new(60, 3, 3), 1500.0);
        let occ = Occupancy::from_grids(&[&density, &temperature]);
        assert_eq!(occ.bound_at(Vec3::new(3.0, 3.0, 3.0)), 4.0);
        // Emission without density: a cell to march, no density to halve the step for.
        assert!(occ.segment_may_hold(Vec3::new(61.0, 3.0, 3.0), Vec3::new(62.0, 3.0, 3.0)));
        assert_eq!(occ.bound_at(Vec3::new(63.0, 3.0, 3.0)), 0.0);
    }

    #[test]
    fn segments_through_empty_cells_hold_nothing() {
        let mut grid = Grid::new(Transform::uniform(1.0));
        grid.tree.set(IVec3::new(40, 3, 3), 1.0);
        let occ = Occupancy::from_grid(&grid);
        // Across the leaf at x 40..47, and within one cell of it (the filter's reach).
        assert!(occ.segment_may_hold(Vec3::new(30.0, 3.0, 3.0), Vec3::new(50.0, 3.0, 3.0)));
        assert!(occ.segment_may_hold(Vec3::new(34.0, 3.0, 3.0), Vec3::new(35.0, 3.0, 3.0)));
        // Far from it, outside the occupancy's range, and reversed.
        assert!(!occ.segment_may_hold(Vec3::new(80.0, 3.0, 3.0), Vec3::new(90.0, 3.0, 3.0)));
        assert!(!occ.segment_may_hold(Vec3::splat(-500.0), Vec3::splat(-400.0)));
        assert!(!occ.segment_may_hold(Vec3::new(90.0, 30.0, 3.0), Vec3::new(80.0, 30.0, 3.0)));
        assert!(occ.segment_may_hold(Vec3::new(50.0, 3.0, 3.0), Vec3::new(30.0, 3.0, 3.0)));
    }

    #[test]
    fn runs_cover_the_leaves_and_skip_the_gaps() {
        let mut grid = Grid::new(Transform::uniform(1.0));
        grid.tree.set(IVec3::new(4, 4, 4), 1.0);
        grid.tree.set(IVec3::new(100, 4, 4), 1.0);
        let occ = Occupancy::from_grid(&grid);
        let mut runs = Vec::new();
        occ.intervals(Vec3::new(-50.0, 4.0, 4.0), Vec3::X, 1000.0, |a, b| {
            runs.push((a, b));
            true
        });
        // Two runs: around the first leaf (cells −1..1 → x −8..16) and the second (88..112).
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert!(
            (runs[0].0 - 42.0).abs() < 1e-3 && (runs[0].1 - 66.0).abs() < 1e-3,
            "{runs:?}"
        );
        assert!(
            (runs[1].0 - 138.0).abs() < 1e-3 && (runs[1].1 - 162.0).abs() < 1e-3,
            "{runs:?}"
        );
        // A ray that misses everything has no run.
        let mut n = 0;
        occ.intervals(Vec3::new(-50.0, 60.0, 4.0), Vec3::X, 1000.0, |_, _| {
            n += 1;
            true
        });
        assert_eq!(n, 0);
        assert!(occ.fill() > 0.0 && occ.fill() < 0.5);
    }
}
