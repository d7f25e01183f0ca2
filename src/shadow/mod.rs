//! Shadow tables ("Volumetric Shadowing"): for each light, the summed density between
//! points of a lattice and the light, computed once and looked up trilinearly, so that the
//! marcher needs no shadow ray per sample.
//!
//! The chapter extends Kajiya's table (light at infinity) to lights anywhere, even inside
//! the volume. Each table value is the optical path `∫ρ ds` in world units along the
//! straight segment from the table point to the light (for a sun, to where the ray leaves
//! the density); transmittance is then `exp(−τ · value)` for any extinction scale τ, so
//! one table serves every τ. (The chapter's `light_atten = 1 − e^{−τ·sum·step}` is one
//! minus this transmittance, with the sum taken in steps.)
//!
//! ## Where the values are, and what they cost
//!
//! A table holds values only where the marcher looks them up: over the gas's support (a
//! grid's leaves and tiles, each grown by the trilinear filter's reach, [`DensityField::support`])
//! and the table cells around it, in 8³ blocks of a lattice ([`ShadowLattice`]), the other
//! blocks not stored at all. A lookup that needs a block not stored (a point outside the
//! gas) is `None`, and the
//! renderer traces that shadow ray instead. Its cells are cubes of a size chosen for the
//! density (the [`sizing`] rule), not a fixed number per axis of the gas's box, so that a
//! tall thin column gets as many cells along its height as across.
//!
//! Every table of a bake reads its densities from one dense copy of the field
//! ([`crate::field::DenseDensity`]): a sample is eight array reads rather than a walk of the tree.
//!
//! - **A sun** ([`sun`]): the lattice is in light space, its third axis along the light's
//!   direction of travel, stored with an affine transform. A table point's path is then the
//!   running sum of the density along its own lattice column: a prefix sum per column,
//!   exact to the density samples (one per density voxel), with no interpolation between
//!   columns, so no blur of the path field; columns of blocks are summed in parallel.
//! - **A point light** ([`point`]): lattices in the light's perspective, each column a ray
//!   out of the light: one frustum around a light outside the gas, the six faces of a cube
//!   around one inside it or close beside it. A table point's path is again the running
//!   sum down its column ([`sweep`]), so the table is built as a sun's is, over the gas's
//!   blocks only, and nothing streaks from the lamp.
//!
//! A surface between a table point and the light makes that point [`OPAQUE_PATH`]. The
//! values and layout are the same for any number of threads.
//!
//! Before a render a table marks, for the render's extinction, the cells whose
//! interpolation it does not trust ([`ShadowTable::trust_for`]): where the path bends
//! within a cell (the lit skin of dense gas, a thin sheet's shadow edge) or lies beside a
//! lamp; lookups there are traced instead (`None` from [`ShadowTable::transmittance`]).

mod lattice;
mod point;
mod sizing;
mod sun;
mod sweep;

pub use lattice::{Projection, ShadowLattice};
pub use point::MAX_FRUSTUM_SLOPE;
pub use sizing::{
    CANDIDATES, COARSE_CANDIDATES, HOPELESS, LOCAL_FACTOR, PROBES, STALLED, TRACED_SHARE,
    TableError, TableSize,
};

use glam::Vec3;

use crate::aabb::Aabb;
use crate::field::DenseDensity;
use crate::field::{DensityField, Sample, ray_box};
use crate::geometry::{NoOccluders, Occluder};
use crate::light::{Light, LightShape};
use crate::limits::MAX_SHADOW_RESOLUTION as MAX_RESOLUTION;
use crate::occupancy::Occupancy;
use crate::progress::Progress;

/// Optical path stored for table points that a surface hides from the light: far beyond
/// any gas's, so that `exp(−τ·value)` is 0 for every τ a render uses.
pub const OPAQUE_PATH: f32 = 1.0e3;

/// The largest error in transmittance a lookup may make in a cell, as the path's curvature
/// around the cell bounds it ([`ShadowTable::trust_for`]); in a cell past it the ray is
/// traced.
pub const TRUSTED_ERROR: f32 = 0.02;

/// The largest error a lookup may make in a cell relative to the cell's light, where at
/// least [`LIT`] of it reaches the cell ([`ShadowTable::trust_for`]).
pub const TRUSTED_RELATIVE_ERROR: f32 = 0.1;

/// The least transmittance of a cell whose relative error is bounded
/// ([`TRUSTED_RELATIVE_ERROR`]); darker cells are held to [`TRUSTED_ERROR`] alone.
pub const LIT: f32 = 0.01;

/// How to build a table ([`ShadowTable::build`]): its size, where its densities come from,
/// what surfaces shadow it and who hears of its progress.
#[derive(Clone, Copy)]
pub struct TableBuild<'a> {
    /// Points per axis, a cell size, or the accuracy to size by.
    pub size: TableSize,
    /// The grid or the model.
    pub source: ShadowSource,
    /// Surfaces between the table's points and the light.
    pub occluders: &'a dyn Occluder,
    /// Progress of the sweeps.
    pub progress: &'a dyn Progress,
    /// The camera whose render the sizing's estimate of the error is for
    /// ([`ShadowTable::estimate`]); `None`: the gas seen from everywhere at once.
    pub view: Option<View<'a>>,
}

/// A view the tables' error is estimated for: the light a probe of the sizing scatters is
/// weighed as the camera's image weighs it, so that the estimate is of that render's error.
#[derive(Clone, Copy)]
pub struct View<'a> {
    /// The eye: the probe's light is dimmed by the gas between them (a traced ray).
    pub eye: Vec3,
    /// The image's weight of light scattered at `p` from the light toward `toward` (unit):
    /// 0 outside the view; else the phase function toward the eye times the pinhole's
    /// weight of a volume element there (cos³ off its axis over the squared distance).
    pub weight: &'a (dyn Fn(Vec3, Vec3) -> f32 + Sync),
}

impl TableBuild<'static> {
    /// `n` points along the longest axis from `source`, no surfaces, no progress.
    pub fn fixed(n: u32, source: ShadowSource) -> Self {
        TableBuild {
            size: TableSize::Fixed(n),
            source,
            occluders: &NoOccluders,
            progress: &(),
            view: None,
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

/// One light's shadow table: a sun's one lattice, or a point light's lattices in its
/// perspective (one frustum, or up to six faces of a cube around it).
#[derive(Clone, Debug)]
pub struct ShadowTable {
    light: Light,
    source: ShadowSource,
    lattices: Vec<ShadowLattice>,
    /// For a cube of faces: per face (`2·axis + negative`) its slot in `lattices`,
    /// [`EMPTY_FACE`] where the gas does not reach that face, or [`MISSING_FACE`] where a
    /// face built for the gas was not read back.
    cube: Option<[u8; 6]>,
    /// The sizing's measure of this table's error ([`sizing`]), when it was sized by
    /// accuracy: what `bake --json` reports as the render's expected error.
    estimate: Option<TableError>,
}

/// Cells of depth from a point light within which its table's lookups are traced
/// ([`ShadowTable::trust_for`]): the light is brightest there, and a traced ray that short
/// costs a few samples.
pub const LAMP_CELLS: f32 = 8.0;

/// A cube face the gas does not reach: nothing lies toward the light there.
const EMPTY_FACE: u8 = u8::MAX;
/// A cube face built but not at hand (not read back): its lookups are traced.
const MISSING_FACE: u8 = u8::MAX - 1;

/// Which lattice holds a point ([`ShadowTable::lattice_at`]).
enum Holder<'a> {
    Lattice(&'a ShadowLattice),
    /// A face the gas does not reach.
    Empty,
    /// A face not at hand.
    Missing,
}

impl ShadowTable {
    /// The table of `light` over `field` for `how`: its size fixed or chosen by accuracy
    /// ([`sizing`]), its densities from `how.source`, shadowed by `how.occluders`, each try
    /// a phase `shadow table NAME (…)` of `how.progress`. In parallel on the current rayon
    /// pool.
    pub fn build<F: DensityField>(field: &F, light: &Light, how: &TableBuild<'_>) -> ShadowTable {
        let dense = field.dense_copy();
        Self::build_from(field, dense.as_ref(), light, how)
    }

    /// One table per light, in order, from one dense copy of the field.
    pub fn build_each<F: DensityField>(
        field: &F,
        lights: &[Light],
        how: &TableBuild<'_>,
    ) -> Vec<ShadowTable> {
        if lights.is_empty() {
            return Vec::new();
        }
        let dense = field.dense_copy();
        lights
            .iter()
            .map(|l| Self::build_from(field, dense.as_ref(), l, how))
            .collect()
    }

    /// [`build`](Self::build) with the field's dense copy made already (`None`: the field
    /// has none, and is sampled itself).
    pub fn build_from<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        light: &Light,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        match how.size {
            TableSize::Fixed(n) => {
                let cell = Self::cell_for_points(field, light, n);
                // As many points as asked for: the job's memory budget has counted them.
                Self::build_at(field, dense, light, cell, false, how)
            }
            TableSize::Cell(c) => {
                Self::build_at(field, dense, light, c * field.step().max(1e-6), true, how)
            }
            TableSize::Accurate {
                tolerance,
                extinction,
            } => Self::build_accurate(field, dense, light, tolerance, extinction, how),
        }
    }

    /// The cell size that gives `n` points along the longest axis of the table's box.
    fn cell_for_points<F: DensityField>(field: &F, light: &Light, n: u32) -> f32 {
        let n = n.clamp(2, MAX_RESOLUTION);
        let extent = match light.shape {
            LightShape::Sun { direction } => sun::extent(field, direction),
            LightShape::Point { .. } => point::extent(field),
        };
        (extent.max_element() / (n - 1) as f32).max(1e-6)
    }

    /// The table with cubic cells of world size `cell`; with `capped`, coarser where that
    /// would span more than [`crate::limits::MAX_SHADOW_LATTICE`] points (a cell size
    /// chosen from the density's voxels, over a tile of 4096³ of them).
    fn build_at<F: DensityField>(
        field: &F,
        dense: Option<&DenseDensity>,
        light: &Light,
        cell: f32,
        capped: bool,
        how: &TableBuild<'_>,
    ) -> ShadowTable {
        let p = how.progress;
        let points = |c: f32| match light.shape {
            LightShape::Sun { direction } => ((sun::extent(field, direction) / c).ceil() + 3.0)
                .as_dvec3()
                .element_product(),
            LightShape::Point { position } => point::points(field, position, c),
        };
        let mut cell = cell;
        while capped && points(cell) > crate::limits::MAX_SHADOW_LATTICE as f64 {
            cell *= 1.25;
        }
        let mut lattices = match dense {
            Some(d) => Self::build_shape(field, Some(d), &|| d.sampler(), d.step(), light, cell, p),
            None => Self::build_shape(
                field,
                None,
                &|| field.sampler(),
                field.step(),
                light,
                cell,
                p,
            ),
        };
        for l in &mut lattices {
            l.occlude(light, how.occluders);
        }
        let table = ShadowTable::from_lattices(light.clone(), how.source, lattices);
        // The builders make one affine lattice for a sun and perspective ones on a point
        // light: always a table.
        table.unwrap_or_else(|| ShadowTable {
            light: light.clone(),
            source: how.source,
            lattices: Vec::new(),
            cube: None,
            estimate: None,
        })
    }

    /// The sun's or the point light's lattices, their densities from samplers `make` gives
    /// at steps of `step`, over the blocks `coverage` (the dense copy) or the support
    /// needs.
    #[allow(clippy::too_many_arguments)]
    fn build_shape<F: DensityField, S: Sample>(
        field: &F,
        coverage: Option<&DenseDensity>,
        make: &(dyn Fn() -> S + Sync),
        step: f32,
        light: &Light,
        cell: f32,
        progress: &dyn Progress,
    ) -> Vec<ShadowLattice> {
        match light.shape {
            LightShape::Sun { direction } => vec![sun::build(
                field, coverage, make, step, light, direction, cell, progress,
            )],
            LightShape::Point { position } => {
                point::build(field, coverage, make, step, light, position, cell, progress)
            }
        }
    }

    /// A table from its lattices (a sun's one affine lattice; a point light's one frustum
    /// or its cube's faces, each once, each with its apex on the light): `None` when they
    /// do not make one light's table.
    pub fn from_lattices(
        light: Light,
        source: ShadowSource,
        lattices: Vec<ShadowLattice>,
    ) -> Option<ShadowTable> {
        let cube = match light.shape {
            LightShape::Sun { .. } => {
                let one = lattices.len() == 1 && *lattices[0].projection() == Projection::Affine;
                one.then_some(None)?
            }
            LightShape::Point { position } => {
                let mut slots = [EMPTY_FACE; 6];
                let mut frustums = 0;
                for (i, l) in lattices.iter().enumerate() {
                    match *l.projection() {
                        Projection::Perspective { apex, face, .. } if apex == position => {
                            match face {
                                None => frustums += 1,
                                Some(f) if slots[usize::from(f)] == EMPTY_FACE => {
                                    slots[usize::from(f)] = i as u8
                                }
                                Some(_) => return None,
                            }
                        }
                        _ => return None,
                    }
                }
                match (frustums, lattices.len()) {
                    (1, 1) => None,
                    (0, n) if n > 0 => Some(slots),
                    _ => return None,
                }
            }
        };
        Some(ShadowTable {
            light,
            source,
            lattices,
            cube,
            estimate: None,
        })
    }

    /// The light.
    pub fn light(&self) -> &Light {
        &self.light
    }

    /// The sizing's measure of the table's error against traced shadow rays (the mean
    /// and local errors of the density-weighted light, and the share of lookups traced),
    /// when the table was sized by accuracy in this process; `None` for a table of a fixed
    /// size or read from a file.
    pub fn estimate(&self) -> Option<TableError> {
        self.estimate
    }

    /// The relative error of the gas's scattered light that `tables` (one per light) make
    /// against traced shadow rays, as their sizing estimated it: each table's signed
    /// [`TableError::bias`] weighed by its probes' light times its light's intensity
    /// (the mean of its colour). `None` when some table has no estimate, or none has light.
    pub fn combined_bias(tables: &[ShadowTable]) -> Option<f32> {
        let (mut diff, mut total) = (0.0f64, 0.0f64);
        for t in tables {
            let e = t.estimate?;
            let w = f64::from(e.light) * f64::from(t.light.intensity.element_sum() / 3.0);
            diff += w * f64::from(e.bias);
            total += w;
        }
        (total > 0.0).then(|| (diff / total) as f32)
    }

    /// Where the densities came from.
    pub fn source(&self) -> ShadowSource {
        self.source
    }

    /// The lattices: a sun's one, a point light's frustum or cube faces (in face order).
    pub fn lattices(&self) -> &[ShadowLattice] {
        &self.lattices
    }

    /// The most points along any axis of any of its lattices.
    pub fn resolution(&self) -> u32 {
        self.lattices
            .iter()
            .map(|l| l.dims().max_element())
            .max()
            .unwrap_or(0)
    }

    /// The world size of a cell (its longest edge; a perspective lattice's at its far
    /// end).
    pub fn cell_size(&self) -> f32 {
        self.lattices
            .iter()
            .map(ShadowLattice::cell_size)
            .fold(0.0, f32::max)
    }

    /// Points stored, over every lattice.
    pub fn stored_points(&self) -> u64 {
        self.lattices.iter().map(ShadowLattice::stored_points).sum()
    }

    /// For a cube of faces, the faces the gas reaches (bit `f` for face `f`): those it
    /// holds and those built but not at hand.
    pub fn faces_reached(&self) -> Option<u8> {
        self.cube.map(|slots| {
            (0..6)
                .filter(|&f| slots[f] != EMPTY_FACE)
                .fold(0u8, |m, f| m | 1 << f)
        })
    }

    /// The table with the faces of `reached` (bits as [`faces_reached`](Self::faces_reached))
    /// that it does not hold marked as not at hand, their lookups traced (a sidecar's face
    /// that could not be read). No change to a sun's or a frustum's table.
    pub fn with_faces_reached(mut self, reached: u8) -> ShadowTable {
        if let Some(slots) = &mut self.cube {
            for (f, slot) in slots.iter_mut().enumerate() {
                if reached >> f & 1 == 1 && *slot == EMPTY_FACE {
                    *slot = MISSING_FACE;
                }
            }
        }
        self
    }

    /// One table of two parts of a point light's cube (faces read from separate grids):
    /// the same light, source and faces reached, no face twice; `None` else.
    pub fn join(self, other: ShadowTable) -> Option<ShadowTable> {
        let reached = self.faces_reached()?;
        let same = self.light == other.light
            && self.source == other.source
            && other.faces_reached() == Some(reached);
        if !same {
            return None;
        }
        let mut lattices = self.lattices;
        lattices.extend(other.lattices);
        // Faces in their order, whichever order the grids came in.
        lattices.sort_by_key(|l| match l.projection() {
            Projection::Perspective { face, .. } => face.unwrap_or(u8::MAX),
            Projection::Affine => u8::MAX,
        });
        Some(
            ShadowTable::from_lattices(self.light, self.source, lattices)?
                .with_faces_reached(reached),
        )
    }

    /// The lattice that holds world point `p`.
    #[inline]
    fn lattice_at(&self, p: Vec3) -> Holder<'_> {
        let first = || match self.lattices.first() {
            Some(l) => Holder::Lattice(l),
            None => Holder::Missing,
        };
        let Some(slots) = &self.cube else {
            return first();
        };
        let LightShape::Point { position } = self.light.shape else {
            return first();
        };
        let q = p - position;
        if q == Vec3::ZERO {
            // The light itself: no path.
            return Holder::Empty;
        }
        let a = q.abs();
        let axis = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        match slots[2 * axis + usize::from(q[axis] < 0.0)] {
            EMPTY_FACE => Holder::Empty,
            MISSING_FACE => Holder::Missing,
            s => match self.lattices.get(usize::from(s)) {
                Some(l) => Holder::Lattice(l),
                None => Holder::Missing,
            },
        }
    }

    /// True when a table point that the lookup at world point `p` interpolates is one a
    /// surface hides from the light ([`OPAQUE_PATH`]): `p` lies in a surface's shadow edge.
    pub fn in_surface_shadow(&self, p: Vec3) -> bool {
        match self.lattice_at(p) {
            Holder::Lattice(l) => l.in_surface_shadow(p),
            _ => false,
        }
    }

    /// The optical path `∫ρ ds` from world point `p` to the light, the trilinear
    /// interpolation of the eight table points around `p`; 0 where the table knows that
    /// no density lies toward the light (beside a sun's lattice or before it, a face of
    /// the cube the gas does not reach); `None` where the table holds no value (no block
    /// stored there, past a point light's lattice, a face not at hand): the caller traces
    /// that ray.
    #[inline]
    pub fn optical_path(&self, p: Vec3) -> Option<f32> {
        match self.lattice_at(p) {
            Holder::Lattice(l) => l.optical_path(p),
            Holder::Empty => Some(0.0),
            Holder::Missing => None,
        }
    }

    /// The transmittance from `p` to the light for extinction scale `tau`, `None` where
    /// the table holds no value ([`optical_path`](Self::optical_path)) or, once the table
    /// was checked for this `tau` ([`trust_for`](Self::trust_for)), where its
    /// interpolation is not trusted: the caller traces those rays.
    #[inline]
    pub fn transmittance(&self, p: Vec3, tau: f32) -> Option<f32> {
        match self.lattice_at(p) {
            Holder::Lattice(l) => l.transmittance(p, tau),
            Holder::Empty => Some(1.0),
            Holder::Missing => None,
        }
    }

    /// The transmittance at `p` for `tau` as a render that marked the table for `tau`
    /// ([`trust_for`](Self::trust_for)) looks it up, `None` where that render traces the
    /// ray, the mark judged for this one cell ([`ShadowLattice::judged_transmittance`]).
    pub fn judged_transmittance(&self, p: Vec3, tau: f32) -> Option<f32> {
        match self.lattice_at(p) {
            Holder::Lattice(l) => l.judged_transmittance(p, tau),
            Holder::Empty => Some(1.0),
            Holder::Missing => None,
        }
    }

    /// Marks, for extinction `tau`, the cells of every lattice whose lookups are traced
    /// ([`ShadowLattice::trust_for`]).
    pub fn trust_for(&mut self, tau: f32) {
        for l in &mut self.lattices {
            l.trust_for(tau);
        }
    }

    /// The share of the stored cells [`trust_for`](Self::trust_for) marked as traced (0
    /// before it ran).
    pub fn untrusted_share(&self) -> f64 {
        let (marked, all) = self
            .lattices
            .iter()
            .map(ShadowLattice::untrusted_count)
            .fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
        marked as f64 / all.max(1) as f64
    }
}

/// The optical path from `p` to the light by brute force: a march with steps of `step`
/// through `bounds` (a box holding all density), over the runs of cells that `occupancy`
/// says may hold density, the empty ones skipped in one step each (the reference the
/// tables are measured against, and the renderer's traced shadows). Each run is
/// integrated by the midpoint rule on its own.
pub fn march_optical_path(
    sampler: &mut impl Sample,
    occupancy: &Occupancy,
    bounds: &Aabb,
    p: Vec3,
    light: &Light,
    step: f32,
) -> f32 {
    let (dir, dist) = light.toward(p);
    if dist == 0.0 {
        return 0.0;
    }
    let Some((b0, b1)) = ray_box(p, dir, bounds) else {
        return 0.0;
    };
    let b1 = b1.min(dist);
    let mut sum = 0.0;
    // The occupancy's cells reach a cell beyond the density (its filter's reach); the box
    // is tight, so each run is clipped to it.
    occupancy.intervals(p, dir, b1, |t0, t1| {
        let (t0, t1) = (t0.max(b0), t1.min(b1));
        if t0 < t1 {
            sum += sampler.integrate(p + dir * t0, p + dir * t1, step);
        }
        true
    });
    sum
}
