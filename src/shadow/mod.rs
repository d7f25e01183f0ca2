//! Shadow tables ("Volumetric Shadowing"): for each light, the summed density between
//! points of a grid and the light, computed once and looked up trilinearly, so that the
//! marcher needs no shadow ray per sample.
//!
//! The chapter extends Kajiya's table (light at infinity) to lights anywhere, even inside
//! the volume. Each table value is the optical path `∫ρ ds` in world units along the
//! straight segment from the table point to the light (for a sun, to where the ray leaves
//! the volume); transmittance is then `exp(−τ · value)` for any extinction scale τ, so one
//! table serves every τ. (The chapter's `light_atten = 1 − e^{−τ·sum·step}` is one minus
//! this transmittance, with the sum taken in steps.)
//!
//! Neither kind of light costs a march per table point. Both are sweeps that reuse the
//! upstream neighbours' sums: the value at a point is the value where its ray to the light
//! crosses an upstream layer of the table (interpolated bilinearly there) plus the integral
//! over that short segment. The layer is four layers upstream rather than the next one
//! ([`SWEEP_STRIDE`]): every interpolation blurs the field of paths a little, and through the
//! convex exponential a blur darkens dense gas (4.5 % on the steam slab at 64³ with one
//! layer, 1.6 % with four, 1.0 % for exact values at the table points).
//! - A sun sweeps plane by plane along the axis its direction is most aligned with,
//!   starting at the face nearest the light.
//! - A point light sweeps shell by shell outward from the light, a shell being the points at
//!   one Chebyshev distance (in table cells) from it. The table's lattice is shifted so that
//!   the light sits on a lattice point: then a point's ray crosses the next shell in
//!   (toward the light) on a plane of table points whose four interpolation corners all lie
//!   in that shell, already computed. The value at the light itself is 0.
//!
//! Either way the cost is of order N³ for an N³ table (times a few density samples per
//! segment), and every layer is computed in parallel.
//!
//! How many points a table has is chosen by its measured accuracy ([`sizing`]) unless a
//! resolution is given.

mod sizing;

pub use sizing::{MAX_AUTO_RESOLUTION, PROBES, START_RESOLUTION, TableSize};

use glam::{IVec3, UVec3, Vec3};
use rayon::prelude::*;

use crate::aabb::Aabb;
use crate::field::{DensityField, Sample, integrate_segment, ray_box};
use crate::geometry::{NoOccluders, Occluder};
use crate::grid::{Grid, LEAF_DIM, Leaf, Node, Transform};
use crate::light::{Light, LightShape};
use crate::limits::{
    MAX_SHADOW_RESOLUTION as MAX_RESOLUTION, MIN_SHADOW_RESOLUTION as MIN_RESOLUTION,
};
use crate::occupancy::Occupancy;
use crate::progress::Progress;

/// Planes (or shells) between a point and the upstream layer its ray is continued from.
/// Each continuation interpolates, which blurs the path field a little and, through the
/// convex exponential, darkens dense gas; skipping layers cuts the number of interpolations
/// along a ray by this factor for this factor more density samples.
pub const SWEEP_STRIDE: u32 = 4;
/// Density samples per density voxel along each segment.
const SAMPLES_PER_VOXEL: f32 = 2.0;
/// Most density samples per table cell along each segment.
pub const SAMPLES_PER_CELL: f32 = 8.0;

/// Optical path stored for table points that a surface hides from the light: far beyond
/// any gas's, so that `exp(−τ·value)` is 0 for every τ a render uses.
pub const OPAQUE_PATH: f32 = 1.0e3;

/// How to build a table ([`ShadowTable::build`]): its size, where its densities come from,
/// what surfaces shadow it and who hears of its progress.
#[derive(Clone, Copy)]
pub struct TableBuild<'a> {
    /// Points per axis, or the accuracy to size by.
    pub size: TableSize,
    /// The grid or the model.
    pub source: ShadowSource,
    /// Surfaces between the table's points and the light.
    pub occluders: &'a dyn Occluder,
    /// Progress of the sweeps.
    pub progress: &'a dyn Progress,
}

impl TableBuild<'static> {
    /// `n` points per axis from `source`, no surfaces, no progress.
    pub fn fixed(n: u32, source: ShadowSource) -> Self {
        TableBuild {
            size: TableSize::Fixed(n),
            source,
            occluders: &NoOccluders,
            progress: &(),
        }
    }
}

/// Where a table's densities come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ShadowSource {
    /// The baked sparse grid, sampled trilinearly (the default).
    Grid,
    /// The procedural model, evaluated directly.
    Model,
}

impl ShadowSource {
    /// `"grid"` or `"model"`.
    pub fn name(self) -> &'static str {
        match self {
            ShadowSource::Grid => "grid",
            ShadowSource::Model => "model",
        }
    }
}

/// One light's shadow table.
#[derive(Clone, Debug)]
pub struct ShadowTable {
    light: Light,
    source: ShadowSource,
    origin: Vec3,
    spacing: Vec3,
    dims: UVec3,
    values: Vec<f32>,
}

impl ShadowTable {
    /// The table of `light` over `field` for `how`: its size fixed or chosen by accuracy
    /// ([`sizing`]), its densities from `how.source`, shadowed by `how.occluders`, each try
    /// a phase `shadow table NAME (N³)` of `how.progress`. This is the one way to build a
    /// table; in parallel on the current rayon pool.
    pub fn build<F: DensityField>(field: &F, light: &Light, how: &TableBuild<'_>) -> ShadowTable {
        match how.size {
            TableSize::Fixed(n) => Self::build_at(field, light, n, how),
            TableSize::Accurate {
                tolerance,
                extinction,
            } => Self::build_accurate(field, light, tolerance, extinction, how),
        }
    }

    /// One table per light, in order ([`build`](Self::build)).
    pub fn build_each<F: DensityField>(
        field: &F,
        lights: &[Light],
        how: &TableBuild<'_>,
    ) -> Vec<ShadowTable> {
        lights.iter().map(|l| Self::build(field, l, how)).collect()
    }

    /// The table with `resolution` points per axis, covering the field's bounds plus one
    /// cell. A table point whose straight path to the light meets a surface more than one
    /// table cell away gets [`OPAQUE_PATH`], so the lookup stays one trilinear fetch.
    /// (Within one cell the point counts as lit, so that gas lying on a surface is not
    /// darkened by the table points just under it; the cost is a leak of light one cell
    /// deep behind a wall.)
    fn build_at<F: DensityField>(
        field: &F,
        light: &Light,
        resolution: u32,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        let mut table = Self::zeros(field, light, resolution, how.source);
        how.progress.phase(
            &format!("shadow table {} ({}³)", light.name, table.dims.x),
            u64::from(table.dims.x) * u64::from(table.dims.y) * u64::from(table.dims.z),
        );
        let step = table.sample_step(field);
        match light.shape {
            LightShape::Sun { direction } => table.sweep_sun(field, -direction, step, how.progress),
            LightShape::Point { position } => {
                table.sweep_point(field, position, step, how.progress)
            }
        }
        table.occlude(how.occluders);
        table
    }

    /// Marks the points that surfaces hide from the light.
    fn occlude(&mut self, occluders: &dyn Occluder) {
        if occluders.is_empty() {
            return;
        }
        let slack = self.spacing.max_element();
        let reach = self.bounds().size().length() * 4.0 + 1.0;
        let (origin, spacing, dims) = (self.origin, self.spacing, self.dims);
        let light = &self.light;
        self.values.par_iter_mut().enumerate().for_each(|(idx, v)| {
            let p = origin + spacing * coord_of(dims, idx).as_vec3();
            let (dir, dist) = light.toward(p);
            let end = p + dir * dist.min(reach);
            if occluders.blocks(p, end).is_some_and(|t| t > slack) {
                *v = OPAQUE_PATH;
            }
        });
    }

    /// A table of zeros in the layout of `light` over `field`.
    fn zeros<F: DensityField>(
        field: &F,
        light: &Light,
        resolution: u32,
        source: ShadowSource,
    ) -> ShadowTable {
        let n = resolution.clamp(MIN_RESOLUTION, MAX_RESOLUTION);
        let (origin, spacing, dims) = Self::layout(field, light, n);
        ShadowTable {
            light: light.clone(),
            source,
            origin,
            spacing,
            dims,
            values: vec![0.0; dims.x as usize * dims.y as usize * dims.z as usize],
        }
    }

    /// The step of the density samples along the sweeps' segments: half a density voxel,
    /// but no finer than [`SAMPLES_PER_CELL`] per table cell, so that a table's cost is
    /// bounded by its own points whatever the grid holds (a root tile of 4096³ voxels costs
    /// what a leaf does).
    fn sample_step<F: DensityField>(&self, field: &F) -> f32 {
        (field.step() / SAMPLES_PER_VOXEL).max(self.spacing.min_element() / SAMPLES_PER_CELL)
    }

    /// Where the `n³` table points of `light` go over `field`: its bounds plus one cell, the
    /// lattice shifted for a point light so that the light sits on a lattice point.
    fn layout<F: DensityField>(field: &F, light: &Light, n: u32) -> (Vec3, Vec3, UVec3) {
        let base = field.bounds();
        let base = if base.is_empty() || !base.is_finite() {
            Aabb::centered(Vec3::ZERO, Vec3::splat(field.step().max(1e-3)))
        } else {
            base
        };
        let size = base.size().max(Vec3::splat(field.step().max(1e-6)));
        let cell = size / (n - 1) as f32;
        let extended = Aabb::new(base.min - cell, base.min + size + cell);
        let dims = UVec3::splat(n);
        match light.shape {
            LightShape::Sun { .. } => (extended.min, extended.size() / (n - 1) as f32, dims),
            LightShape::Point { position } => {
                // One cell more than needed, so the lattice can shift to hold the light.
                let spacing = extended.size() / (n - 2).max(1) as f32;
                let k = ((position - extended.min) / spacing).ceil();
                (position - k * spacing, spacing, dims)
            }
        }
    }

    /// The light.
    pub fn light(&self) -> &Light {
        &self.light
    }

    /// Where the densities came from.
    pub fn source(&self) -> ShadowSource {
        self.source
    }

    /// Points per axis.
    pub fn dims(&self) -> UVec3 {
        self.dims
    }

    /// World position of table point (0, 0, 0).
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// World distance between neighbouring table points, per axis.
    pub fn spacing(&self) -> Vec3 {
        self.spacing
    }

    /// The world box the table points span.
    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            self.origin,
            self.origin + self.spacing * (self.dims - UVec3::ONE).as_vec3(),
        )
    }

    #[inline]
    fn index(&self, i: u32, j: u32, k: u32) -> usize {
        ((i as usize * self.dims.y as usize) + j as usize) * self.dims.z as usize + k as usize
    }

    /// Every value, x slowest and z fastest.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The value at table point `(i, j, k)`.
    pub fn value(&self, i: u32, j: u32, k: u32) -> f32 {
        self.values[self.index(i, j, k)]
    }

    /// The world position of table point `ijk`.
    #[inline]
    pub fn point(&self, ijk: UVec3) -> Vec3 {
        self.origin + self.spacing * ijk.as_vec3()
    }

    /// The lattice cell of table-index point `x` (clamped to the table) and the fraction of
    /// `x` inside it.
    #[inline]
    fn cell(&self, x: Vec3) -> (UVec3, Vec3) {
        let top = (self.dims - UVec3::ONE).as_vec3();
        let x = x.clamp(Vec3::ZERO, top);
        let i = x
            .floor()
            .as_uvec3()
            .min(self.dims - UVec3::splat(2).min(self.dims));
        (i, x - i.as_vec3())
    }

    /// Trilinear value at a table-index point inside the table (clamped to it).
    #[inline]
    fn trilinear(&self, x: Vec3) -> f32 {
        let (i, t) = self.cell(x);
        let v = |di: u32, dj: u32, dk: u32| self.values[self.index(i.x + di, i.y + dj, i.z + dk)];
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let z00 = lerp(v(0, 0, 0), v(0, 0, 1), t.z);
        let z01 = lerp(v(0, 1, 0), v(0, 1, 1), t.z);
        let z10 = lerp(v(1, 0, 0), v(1, 0, 1), t.z);
        let z11 = lerp(v(1, 1, 0), v(1, 1, 1), t.z);
        lerp(lerp(z00, z01, t.y), lerp(z10, z11, t.y), t.x)
    }

    /// True when a table point that the lookup at world point `p` interpolates is one a
    /// surface hides from the light ([`OPAQUE_PATH`]): `p` lies in a surface's shadow edge.
    pub fn in_surface_shadow(&self, p: Vec3) -> bool {
        let (i, _) = self.cell((p - self.origin) / self.spacing);
        (0..8u32).any(|c| {
            let (di, dj, dk) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
            self.values[self.index(i.x + di, i.y + dj, i.z + dk)] >= OPAQUE_PATH
        })
    }

    /// The optical path `∫ρ ds` from world point `p` to the light.
    ///
    /// Inside the table: the trilinear interpolation of the eight table points around `p`.
    /// Outside: all density lies inside the table, so the path is the table's value where
    /// the ray toward the light enters the table, or 0 (transmittance 1) when it never does
    /// before reaching the light.
    #[inline]
    pub fn optical_path(&self, p: Vec3) -> f32 {
        let x = (p - self.origin) / self.spacing;
        let top = (self.dims - UVec3::ONE).as_vec3();
        if x.cmpge(Vec3::ZERO).all() && x.cmple(top).all() {
            return self.trilinear(x);
        }
        let (dir, dist) = self.light.toward(p);
        match ray_box(p, dir, &self.bounds()) {
            Some((t0, _)) if t0 <= dist => {
                self.trilinear((p + dir * t0 - self.origin) / self.spacing)
            }
            _ => 0.0,
        }
    }

    /// The transmittance from `p` to the light for extinction scale `tau`.
    #[inline]
    pub fn transmittance(&self, p: Vec3, tau: f32) -> f32 {
        (-tau * self.optical_path(p)).exp()
    }

    /// Bilinear value on the plane `axis = plane` at the other two coordinates `(b, c)`
    /// (table-index units, inside the table).
    #[inline]
    fn bilinear_on_plane(&self, axis: usize, plane: u32, b: f32, c: f32) -> f32 {
        let (ab, ac) = other_axes(axis);
        bilinear_by(self.dims[ab], self.dims[ac], b, c, |rb, rc| {
            let mut ijk = [0u32; 3];
            ijk[axis] = plane;
            ijk[ab] = rb;
            ijk[ac] = rc;
            self.values[self.index(ijk[0], ijk[1], ijk[2])]
        })
    }

    /// The plane sweep of a sun; `u` is the unit direction toward the light.
    fn sweep_sun<F: DensityField>(
        &mut self,
        field: &F,
        u: Vec3,
        step: f32,
        progress: &dyn Progress,
    ) {
        let occupancy = field.occupancy();
        let axis = u.abs().max_position();
        let (ab, ac) = other_axes(axis);
        let n = self.dims[axis];
        let toward_high = u[axis] > 0.0;
        let box_ = self.bounds();
        let (nb, nc) = (self.dims[ab], self.dims[ac]);
        // The last SWEEP_STRIDE + 1 planes as dense arrays, plane s at s mod the length: the
        // upstream lookups read a compact plane rather than the table's strided layout.
        // Plane 0 (facing the light) is all zeros.
        let ring_len = SWEEP_STRIDE as usize + 1;
        let mut ring = vec![vec![0.0f32; (nb * nc) as usize]; ring_len];
        progress.advance(u64::from(nb * nc));
        for s in 1..n {
            let a = if toward_high { n - 1 - s } else { s };
            // The upstream plane SWEEP_STRIDE planes toward the light (or the first plane),
            // the distance along u to it, and the shift of the other two coordinates.
            let k = s.min(SWEEP_STRIDE);
            let t_step = k as f32 * self.spacing[axis] / u[axis].abs();
            let shift_b = u[ab] * t_step / self.spacing[ab];
            let shift_c = u[ac] * t_step / self.spacing[ac];
            let this = &*self;
            let mut plane = std::mem::take(&mut ring[s as usize % ring_len]);
            let up = &ring[(s - k) as usize % ring_len];
            plane.par_chunks_mut(nc as usize).enumerate().for_each_init(
                || field.sampler(),
                |sampler, (b, row)| {
                    for (c, out) in row.iter_mut().enumerate() {
                        let mut ijk = UVec3::ZERO;
                        ijk[axis] = a;
                        ijk[ab] = b as u32;
                        ijk[ac] = c as u32;
                        let p = this.point(ijk);
                        let (qb, qc) = (b as f32 + shift_b, c as f32 + shift_c);
                        *out = if qb >= 0.0
                            && qb <= (nb - 1) as f32
                            && qc >= 0.0
                            && qc <= (nc - 1) as f32
                        {
                            bilinear(up, nb, nc, qb, qc)
                                + segment_integral(occupancy, sampler, p, p + u * t_step, step)
                        } else {
                            exit_integral(sampler, p, u, f32::INFINITY, &box_, step)
                        };
                    }
                },
            );
            self.store_plane(axis, a, &plane);
            ring[s as usize % ring_len] = plane;
            progress.advance(u64::from(nb * nc));
        }
    }

    /// Writes the dense plane `plane` (rows along the first other axis) into the table at
    /// `axis = a`: a copy for x planes, else in parallel over the x slabs it crosses.
    fn store_plane(&mut self, axis: usize, a: u32, plane: &[f32]) {
        let (ny, nz) = (self.dims.y as usize, self.dims.z as usize);
        let a = a as usize;
        match axis {
            0 => self.values[a * ny * nz..(a + 1) * ny * nz].copy_from_slice(plane),
            // Plane rows are x, columns z: slab x holds row x at y = a.
            1 => self
                .values
                .par_chunks_mut(ny * nz)
                .zip(plane.par_chunks(nz))
                .for_each(|(slab, row)| slab[a * nz..(a + 1) * nz].copy_from_slice(row)),
            // Plane rows are x, columns y: slab x holds row x at z = a, stride nz.
            _ => self
                .values
                .par_chunks_mut(ny * nz)
                .zip(plane.par_chunks(ny))
                .for_each(|(slab, row)| {
                    for (y, v) in row.iter().enumerate() {
                        slab[y * nz + a] = *v;
                    }
                }),
        }
    }

    /// The shell sweep of a point light at `light` (a lattice point of the table).
    fn sweep_point<F: DensityField>(
        &mut self,
        field: &F,
        light: Vec3,
        step: f32,
        progress: &dyn Progress,
    ) {
        let occupancy = field.occupancy();
        let l = ((light - self.origin) / self.spacing).round().as_i64vec3();
        let hi = (self.dims - UVec3::ONE).as_i64vec3();
        // Chebyshev distances from the light to the nearest and farthest table points.
        let below = (-l).max(glam::I64Vec3::ZERO);
        let above = (l - hi).max(glam::I64Vec3::ZERO);
        let s_min = below.max(above).max_element();
        let s_max = l.abs().max((hi - l).abs()).max_element();
        let box_ = self.bounds();
        let mut points: Vec<UVec3> = Vec::new();
        let mut values: Vec<f32> = Vec::new();
        for s in s_min..=s_max {
            shell_points(l, s, hi, &mut points);
            progress.advance(points.len() as u64);
            if points.is_empty() {
                continue;
            }
            let this = &*self;
            values.clear();
            values.par_extend(points.par_iter().map_init(
                || field.sampler(),
                |sampler, &ijk| {
                    this.point_light_value(sampler, occupancy, ijk, (l, s), light, &box_, step)
                },
            ));
            for (ijk, v) in points.iter().zip(&values) {
                let idx = self.index(ijk.x, ijk.y, ijk.z);
                self.values[idx] = *v;
            }
        }
    }

    /// The value at `ijk` on shell `s` around the light at lattice point `l`.
    #[allow(clippy::too_many_arguments)]
    fn point_light_value(
        &self,
        sampler: &mut impl Sample,
        occupancy: &Occupancy,
        ijk: UVec3,
        (l, s): (glam::I64Vec3, i64),
        light: Vec3,
        box_: &Aabb,
        step: f32,
    ) -> f32 {
        if s == 0 {
            return 0.0;
        }
        let p = self.point(ijk);
        let rel = ijk.as_i64vec3() - l;
        let axis = rel.abs().max_position();
        let (ab, ac) = other_axes(axis);
        // Where the segment to the light crosses shell s − k (k = SWEEP_STRIDE, or s near the
        // light): on the plane axis = l ± (s − k), whose interpolation corners lie on that shell.
        let k = s.min(SWEEP_STRIDE as i64);
        // In f64: the light may lie far outside the table, where f32 index coordinates
        // would no longer tell neighbouring planes apart.
        let f = (s - k) as f64 / s as f64;
        let q_idx = l.as_dvec3() + rel.as_dvec3() * f;
        let top = (self.dims - UVec3::ONE).as_dvec3();
        let plane = l[axis] + rel[axis].signum() * (s - k);
        let inside = q_idx.cmpge(glam::DVec3::ZERO).all()
            && q_idx.cmple(top).all()
            && (0..=self.dims[axis] as i64 - 1).contains(&plane);
        if inside {
            let q_idx = q_idx.as_vec3();
            let q = self.origin + self.spacing * q_idx;
            self.bilinear_on_plane(axis, plane as u32, q_idx[ab], q_idx[ac])
                + segment_integral(occupancy, sampler, p, q, step)
        } else {
            // The segment leaves the (convex) table before the next shell: nothing is beyond.
            let d = light - p;
            let dist = d.length();
            exit_integral(sampler, p, d / dist, dist, box_, step)
        }
    }

    /// The table as a grid: one voxel per table point, all active, placed by a
    /// ScaleTranslate map (voxel centres on the table points).
    pub fn to_grid(&self) -> Grid {
        let transform = Transform::scale_translate(self.spacing.as_dvec3(), self.origin.as_dvec3());
        let mut grid = Grid::new(transform);
        let n = self.dims.as_ivec3();
        let leaves = (n + IVec3::splat(LEAF_DIM - 1)) / LEAF_DIM;
        for li in 0..leaves.x {
            for lj in 0..leaves.y {
                for lk in 0..leaves.z {
                    let origin = IVec3::new(li, lj, lk) * LEAF_DIM;
                    let mut leaf = Box::new(Leaf::new(origin, 0.0));
                    for x in 0..LEAF_DIM {
                        for y in 0..LEAF_DIM {
                            for z in 0..LEAF_DIM {
                                let ijk = origin + IVec3::new(x, y, z);
                                if ijk.cmplt(n).all() {
                                    let u = ijk.as_uvec3();
                                    let i = crate::grid::leaf::offset(ijk);
                                    leaf.values[i] = self.value(u.x, u.y, u.z);
                                    leaf.mask.set(i, true);
                                }
                            }
                        }
                    }
                    match leaf.constant_value() {
                        Some(v) => {
                            grid.tree
                                .set_tile(leaf.origin(), crate::grid::LEAF_LOG2_DIM, v, true)
                        }
                        None => grid.tree.insert_leaf(leaf),
                    }
                }
            }
        }
        grid
    }

    /// A table from its parts, as [`to_grid`](Self::to_grid) and the accessors give them
    /// (how [`crate::schema`] reads one back); `None` when the values do not fill `dims`.
    pub fn from_parts(
        light: Light,
        source: ShadowSource,
        origin: Vec3,
        spacing: Vec3,
        dims: UVec3,
        values: Vec<f32>,
    ) -> Option<ShadowTable> {
        let ok = dims.cmpge(UVec3::splat(MIN_RESOLUTION)).all()
            && dims.cmple(UVec3::splat(MAX_RESOLUTION)).all()
            && values.len() == (dims.x as usize * dims.y as usize * dims.z as usize)
            && origin.is_finite()
            && spacing.is_finite()
            && spacing.cmpgt(Vec3::ZERO).all();
        ok.then_some(ShadowTable {
            light,
            source,
            origin,
            spacing,
            dims,
            values,
        })
    }
}

/// Bilinear value of the dense `nb × nc` plane (row-major) at `(b, c)`, clamped to it.
#[inline]
fn bilinear(plane: &[f32], nb: u32, nc: u32, b: f32, c: f32) -> f32 {
    bilinear_by(nb, nc, b, c, |rb, rc| plane[(rb * nc + rc) as usize])
}

/// Bilinear value at `(b, c)` of an `nb × nc` lattice whose point `(row, column)` is
/// `at(row, column)`, clamped to the lattice.
#[inline]
fn bilinear_by(nb: u32, nc: u32, b: f32, c: f32, at: impl Fn(u32, u32) -> f32) -> f32 {
    let b = b.clamp(0.0, (nb - 1) as f32);
    let c = c.clamp(0.0, (nc - 1) as f32);
    let b0 = (b.floor() as u32).min(nb.saturating_sub(2));
    let c0 = (c.floor() as u32).min(nc.saturating_sub(2));
    let (tb, tc) = (b - b0 as f32, c - c0 as f32);
    let at = |db: u32, dc: u32| at((b0 + db).min(nb - 1), (c0 + dc).min(nc - 1));
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    lerp(
        lerp(at(0, 0), at(0, 1), tc),
        lerp(at(1, 0), at(1, 1), tc),
        tb,
    )
}

/// `∫ρ ds` along `a → b` ([`integrate_segment`]), or 0 without a sample where `occupancy`
/// says the segment crosses no cell that may hold density (the same value: every sample
/// there is 0). Most of a table lies in empty space.
#[inline]
fn segment_integral(
    occupancy: &Occupancy,
    s: &mut impl Sample,
    a: Vec3,
    b: Vec3,
    step: f32,
) -> f32 {
    if occupancy.segment_may_hold(a, b) {
        integrate_segment(s, a, b, step)
    } else {
        0.0
    }
}

/// The coordinate of flat index `idx` in a table of `dims` (x slowest, z fastest).
#[inline]
fn coord_of(dims: UVec3, idx: usize) -> UVec3 {
    let (ny, nz) = (dims.y as usize, dims.z as usize);
    UVec3::new(
        (idx / (ny * nz)) as u32,
        ((idx / nz) % ny) as u32,
        (idx % nz) as u32,
    )
}

/// The two axes other than `axis`, in increasing order.
#[inline]
fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// `∫ρ ds` from `p` along unit `dir` until the ray leaves `box_` or reaches `max_t`.
fn exit_integral(
    sampler: &mut impl Sample,
    p: Vec3,
    dir: Vec3,
    max_t: f32,
    box_: &Aabb,
    step: f32,
) -> f32 {
    match ray_box(p, dir, box_) {
        Some((t0, t1)) if t0 < max_t => {
            let t1 = t1.min(max_t);
            integrate_segment(sampler, p + dir * t0, p + dir * t1, step)
        }
        _ => 0.0,
    }
}

/// The table points at Chebyshev distance exactly `s` from lattice point `l`, within
/// `0..=hi`, each once (a point on an edge or corner of the shell goes with its first axis).
fn shell_points(l: glam::I64Vec3, s: i64, hi: glam::I64Vec3, out: &mut Vec<UVec3>) {
    out.clear();
    if s == 0 {
        if l.cmpge(glam::I64Vec3::ZERO).all() && l.cmple(hi).all() {
            out.push(l.as_uvec3());
        }
        return;
    }
    for axis in 0..3 {
        let (ab, ac) = other_axes(axis);
        for sign in [-1i64, 1] {
            let a = l[axis] + sign * s;
            if a < 0 || a > hi[axis] {
                continue;
            }
            // Axes before `axis` must be strictly inside the shell, axes after may touch it.
            let range = |b: usize| {
                let r = if b < axis { s - 1 } else { s };
                ((l[b] - r).max(0), (l[b] + r).min(hi[b]))
            };
            let (b0, b1) = range(ab);
            let (c0, c1) = range(ac);
            for b in b0..=b1 {
                for c in c0..=c1 {
                    let mut ijk = [0i64; 3];
                    ijk[axis] = a;
                    ijk[ab] = b;
                    ijk[ac] = c;
                    out.push(UVec3::new(ijk[0] as u32, ijk[1] as u32, ijk[2] as u32));
                }
            }
        }
    }
}

/// The optical path from `p` to the light by brute force: a march with steps of `step`
/// through `bounds` (the reference the tables are measured against, and the renderer's
/// traced shadows).
pub fn march_optical_path(
    sampler: &mut impl Sample,
    p: Vec3,
    light: &Light,
    bounds: &Aabb,
    step: f32,
) -> f32 {
    let (dir, dist) = light.toward(p);
    if dist == 0.0 {
        return 0.0;
    }
    exit_integral(sampler, p, dir, dist, bounds, step)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shells_cover_every_point_once() {
        for l in [
            glam::I64Vec3::new(3, 4, 5),
            glam::I64Vec3::new(-3, 2, 9),
            glam::I64Vec3::new(0, 0, 0),
        ] {
            let hi = glam::I64Vec3::new(7, 6, 8);
            let mut seen = std::collections::HashSet::new();
            let mut pts = Vec::new();
            for s in 0..=20 {
                shell_points(l, s, hi, &mut pts);
                for p in &pts {
                    let d = (p.as_i64vec3() - l).abs().max_element();
                    assert_eq!(d, s);
                    assert!(seen.insert(*p), "{p} twice");
                }
            }
            assert_eq!(seen.len(), 8 * 7 * 9);
        }
    }
}
