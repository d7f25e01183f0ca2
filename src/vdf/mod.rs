//! Volume density functions (vdf): the chapter's gas models, one file each.
//!
//! A [`Vdf`] gives the density at a point, from the point in noise space (`pnt`) and in
//! world space (`pnt_world`), plus a conservative world box outside which it is exactly 0.
//! Models are built from their parameters ([`ModelSpec`]), as pbrt builds a medium from its
//! parameter list; the mapping from world to noise space belongs to the
//! [`GasObject`](crate::solid_space::GasObject), not to the model.
//!
//! | model | file | chapter |
//! |---|---|---|
//! | `basic_gas` | [`basic_gas`] | `basic_gas`, Figure 7.1 |
//! | `patchy_fog` | [`patchy_fog`] | "Patchy Fog" |
//! | `steam` | [`steam`] | `steam_slab1` and its height falloff, Figures 7.2 and 7.3 |
//! | `smoke_column` | [`smoke_column`] | `smoke_stream`, Table 7.2, Figure 7.4 |
//! | `flame` | [`flame`] | a fire's smoke above the flame of `[emission]` (Inakage's flames, Perlin's hypertextures) |
//! | `[shape]` around any of them | [`envelope`] | solid spaces' shaping by distance; Perlin's hypertextures |

mod basic_gas;
mod envelope;
mod flame;
mod patchy_fog;
mod smoke_column;
mod steam;

use glam::{IVec3, Vec3};
use serde::{Deserialize, Serialize};

use crate::aabb::Aabb;
use crate::noise::{BLOCK_MAX, Turbulence};
use crate::noise_space::NoiseSpace;
use crate::params::{Key, Type};

pub use basic_gas::{BasicGas, BasicGasParams, Shaping};
pub use envelope::{Envelope, EnvelopeMode, Enveloped};
pub use flame::{FlameParams, FlameSmoke, SOOT_START};
pub use patchy_fog::PatchyFogParams;
pub use smoke_column::{SmokeColumn, SmokeColumnParams};
pub use steam::{Steam, SteamParams};

/// How a model is evaluated over a region ([`Vdf::restrict`]).
#[derive(Clone, Copy)]
pub enum Restriction<'a> {
    /// The density is exactly 0 throughout.
    Empty,
    /// The model as it is.
    Whole,
    /// This model, which gives the same values there.
    Model(&'a dyn Vdf),
}

/// A block of voxel centres a bake evaluates at once: the voxels `lo..=hi` (inclusive index
/// ranges) of cubic voxels of `voxel_size`, whose world points are
/// [`voxel_center`](crate::voxel_center) and noise points `space` maps them to; the
/// density is 0 outside the object's `bounds`. Voxels are ordered x slowest, z fastest.
pub struct VoxelBlock<'a> {
    /// The first voxel's index.
    pub lo: IVec3,
    /// The last voxel's index (inclusive).
    pub hi: IVec3,
    /// World size of a voxel.
    pub voxel_size: f64,
    /// The object's noise space.
    pub space: &'a NoiseSpace,
    /// The object's world bounds.
    pub bounds: &'a Aabb,
}

/// A block's coordinates along each axis: a voxel's world and noise-space coordinate along
/// an axis depends on its index along that axis alone (the noise space is a scale and a
/// translation per axis), so a block of `nx·ny·nz` voxels has `nx + ny + nz` of each. The
/// values are exactly those [`crate::voxel_center`] and [`NoiseSpace::to_noise`] give each
/// voxel.
pub struct BlockAxes {
    /// World coordinates along x, y, z (the first `dims[a]` of each).
    pub world: [[f32; BLOCK_MAX]; 3],
    /// Noise-space coordinates along x, y, z.
    pub noise: [[f32; BLOCK_MAX]; 3],
    /// Voxels along x, y, z.
    pub dims: [usize; 3],
    /// Whether each coordinate lies within the object's bounds along its axis (a voxel is
    /// inside when its three are).
    pub inside: [[bool; BLOCK_MAX]; 3],
}

impl BlockAxes {
    /// The world coordinates along axis `a`.
    pub fn world(&self, a: usize) -> &[f32] {
        &self.world[a][..self.dims[a]]
    }

    /// The noise-space coordinates along axis `a`.
    pub fn noise(&self, a: usize) -> &[f32] {
        &self.noise[a][..self.dims[a]]
    }

    /// Voxels in the block.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// True when the block holds no voxel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when every voxel lies within the object's bounds.
    pub fn all_inside(&self) -> bool {
        (0..3).all(|a| self.inside[a][..self.dims[a]].iter().all(|&i| i))
    }

    /// Calls `f(index, world, noise, inside)` for every voxel, in the block's order.
    #[inline]
    pub fn for_each(&self, mut f: impl FnMut(usize, Vec3, Vec3, bool)) {
        self.for_each_at(|i, _, w, n, inside| f(i, w, n, inside));
    }

    /// [`for_each`](Self::for_each) with each voxel's place along the three axes
    /// (`f(index, [x, y, z], world, noise, inside)`).
    #[inline]
    pub fn for_each_at(&self, mut f: impl FnMut(usize, [usize; 3], Vec3, Vec3, bool)) {
        let mut i = 0;
        for x in 0..self.dims[0] {
            for y in 0..self.dims[1] {
                for z in 0..self.dims[2] {
                    let w = Vec3::new(self.world[0][x], self.world[1][y], self.world[2][z]);
                    let n = Vec3::new(self.noise[0][x], self.noise[1][y], self.noise[2][z]);
                    let inside = self.inside[0][x] && self.inside[1][y] && self.inside[2][z];
                    f(i, [x, y, z], w, n, inside);
                    i += 1;
                }
            }
        }
    }
}

impl VoxelBlock<'_> {
    /// The block's coordinates along each axis, or `None` when a side is longer than
    /// [`BLOCK_MAX`].
    pub fn axes(&self) -> Option<BlockAxes> {
        let n = self.hi - self.lo + IVec3::ONE;
        if n.cmplt(IVec3::ONE).any() || n.max_element() > BLOCK_MAX as i32 {
            return None;
        }
        let mut axes = BlockAxes {
            world: [[0.0; BLOCK_MAX]; 3],
            noise: [[0.0; BLOCK_MAX]; 3],
            dims: [n.x as usize, n.y as usize, n.z as usize],
            inside: [[false; BLOCK_MAX]; 3],
        };
        for a in 0..3 {
            for i in 0..axes.dims[a] {
                let mut ijk = self.lo;
                ijk[a] += i as i32;
                let w = crate::grid::voxel_center(ijk, self.voxel_size);
                let p = self.space.to_noise(w);
                axes.world[a][i] = w[a];
                axes.noise[a][i] = p[a];
                axes.inside[a][i] = w[a] >= self.bounds.min[a] && w[a] <= self.bounds.max[a];
            }
        }
        Some(axes)
    }

    /// Voxels in the block.
    pub fn len(&self) -> usize {
        let n = (self.hi - self.lo + IVec3::ONE).max(IVec3::ZERO);
        (n.x * n.y * n.z) as usize
    }

    /// True when the block holds no voxel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The world points of the voxels, in order.
    pub fn points(&self) -> impl Iterator<Item = Vec3> + '_ {
        (self.lo.x..=self.hi.x).flat_map(move |x| {
            (self.lo.y..=self.hi.y).flat_map(move |y| {
                (self.lo.z..=self.hi.z)
                    .map(move |z| crate::grid::voxel_center(IVec3::new(x, y, z), self.voxel_size))
            })
        })
    }
}

/// Turbulence (a sum of octaves of noise in [0, 1) weighted 1, ½, ¼, …) stays below this.
pub const TURBULENCE_BOUND: f64 = 2.0;

/// Points of a [`PointBlock`]: 8³, a leaf's.
pub const BLOCK_POINTS: usize = 512;

/// The points a [`Vdf::velocity_block`] is asked at: `origin + i·axes[0] + j·axes[1] +
/// k·axes[2]` for `i, j, k` in `0..8` (a leaf's voxels; point `n = 64i + 8j + k`), the axes
/// orthogonal and of one length, those `wanted(n)`.
pub struct PointBlock<'a> {
    /// Point 0.
    pub origin: Vec3,
    /// The steps from a point to the next along i, j and k.
    pub axes: [Vec3; 3],
    /// Which points are asked for.
    pub wanted: &'a dyn Fn(usize) -> bool,
}

impl PointBlock<'_> {
    /// Point `n` (`64i + 8j + k`).
    #[inline]
    pub fn point(&self, n: usize) -> Vec3 {
        let (i, j, k) = ((n >> 6) as f32, ((n >> 3) & 7) as f32, (n & 7) as f32);
        self.origin + self.axes[0] * i + self.axes[1] * j + self.axes[2] * k
    }
}

/// A volume density function in solid space.
pub trait Vdf: Send + Sync {
    /// The density at `pnt` (noise space), which is `pnt_world` (world space) mapped through
    /// the object's noise space. Never negative.
    fn density(&self, pnt: Vec3, pnt_world: Vec3) -> f32;

    /// A world box outside which [`density`](Self::density) is exactly 0, whatever the
    /// noise space; [`Aabb::EVERYWHERE`] when the model has no bounded support.
    fn support(&self) -> Aabb {
        Aabb::EVERYWHERE
    }

    /// False only when the density is exactly 0 everywhere in the world box `world_region`,
    /// whose noise-space box is `noise_region` (baking skips such leaves). The default tests
    /// the world box against the support.
    fn may_be_nonzero(&self, noise_region: &Aabb, world_region: &Aabb) -> bool {
        let _ = noise_region;
        !world_region.intersect(&self.support()).is_empty()
    }

    /// The velocity of the gas's features at `pnt_world` when the solid space flows at
    /// `flow` (world units per second): the flow itself, unless the model carries its
    /// space along a path (the smoke's column bent along its curve).
    fn velocity(&self, pnt_world: Vec3, flow: Vec3) -> Vec3 {
        let _ = pnt_world;
        flow
    }

    /// [`velocity`](Self::velocity) at a block's wanted points, into `out[n]` (the others
    /// are left as they are). The default asks each point; a model whose velocity is a
    /// stencil (a flow's curl) shares it between neighbours.
    fn velocity_block(&self, block: &PointBlock<'_>, flow: Vec3, out: &mut [Vec3]) {
        for (n, v) in out.iter_mut().enumerate().take(BLOCK_POINTS) {
            if (block.wanted)(n) {
                *v = self.velocity(block.point(n), flow);
            }
        }
    }

    /// How to evaluate the model over the world box `world_region` (noise box
    /// `noise_region`): not at all ([`Restriction::Empty`], the density is 0 there), as it
    /// is, or by a model that gives exactly its values there at less cost (an envelope that
    /// is 1 throughout the region gives its inner model). The bake asks once per leaf and
    /// per block of voxels. The default asks [`may_be_nonzero`](Self::may_be_nonzero).
    fn restrict(&self, noise_region: &Aabb, world_region: &Aabb) -> Restriction<'_> {
        if self.may_be_nonzero(noise_region, world_region) {
            Restriction::Whole
        } else {
            Restriction::Empty
        }
    }

    /// The turbulence this model's density is a function of, point by point, when it is one
    /// (basic_gas: `density(p) = f(turbulence(p))`, [`density_of_turbulence`](Self::density_of_turbulence)).
    /// An envelope over the same turbulence then takes it once a point.
    fn turbulence(&self) -> Option<&Turbulence> {
        None
    }

    /// The density at a point whose [`turbulence`](Self::turbulence) is `t` there: exactly
    /// [`density`](Self::density) at that point. `None` for a model that is not such a
    /// function.
    fn density_of_turbulence(&self, t: f32) -> Option<f32> {
        let _ = t;
        None
    }

    /// The densities at the voxels of `block` into `out` (`block.len()` values), each
    /// exactly what [`density`](Self::density) gives there (0 outside `block.bounds`): a
    /// model may share work across the block. The default evaluates voxel by voxel.
    fn densities(&self, block: &VoxelBlock, out: &mut [f32]) {
        densities_by_point(self, block, out);
    }
}

/// [`Vdf::densities`] voxel by voxel: the default, and what a model's batched form falls
/// back to for a block it cannot batch.
pub fn densities_by_point<V: Vdf + ?Sized>(vdf: &V, block: &VoxelBlock, out: &mut [f32]) {
    for (o, w) in out.iter_mut().zip(block.points()) {
        *o = if block.bounds.contains(w) {
            vdf.density(block.space.to_noise(w), w)
        } else {
            0.0
        };
    }
}

/// The turbulence of every voxel of `axes`, into `turb` (the block's order).
pub(crate) fn turbulence_block(turbulence: &Turbulence, axes: &BlockAxes, turb: &mut [f32]) {
    turbulence.block(axes.noise(0), axes.noise(1), axes.noise(2), turb);
}

/// Most voxels of a block a model evaluates at once.
pub(crate) const BLOCK_VOXELS: usize = BLOCK_MAX * BLOCK_MAX * BLOCK_MAX;

/// A parameter outside its range: the key (relative to the model's table) and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct ParamError {
    /// The parameter's key, e.g. `exponent` or `center[1]`.
    pub key: String,
    /// What was expected.
    pub message: String,
}

impl ParamError {
    pub(crate) fn new(key: &str, message: impl Into<String>) -> Self {
        Self {
            key: key.to_string(),
            message: message.into(),
        }
    }
}

/// Checks every key of `params` against its table `keys` ([`crate::params::check`]).
pub(crate) fn check_keys<T: Serialize>(params: &T, keys: &[Key]) -> Result<(), ParamError> {
    let value = toml::Value::try_from(params)
        .map_err(|e| ParamError::new("", format!("cannot read the parameters: {e}")))?;
    crate::params::check("", &value, keys).map_err(|(key, message)| ParamError { key, message })
}

/// The `power_eval` key of the powered models: [`PowerEval`](crate::shaping::PowerEval).
pub(crate) const POWER_EVAL_KEY: Key = crate::params::key(
    "power_eval",
    Type::Choice(&["table", "exact"]),
    crate::params::Range::Finite,
    "",
    "the chapter's pow_table, or exact powf",
);

/// The `max_density` key of the powered models (`parms[1]`), described by `doc`.
pub(crate) const fn max_density_key(doc: &'static str) -> Key {
    crate::params::key(
        "max_density",
        Type::Float,
        crate::params::Range::AtLeast(0.0),
        "",
        doc,
    )
    // The chapter's figures use 0.5 to 0.93; the fire's soot up to 2.
    .soft(0.0, 2.0)
}

/// The `exponent` key of the powered models (`parms[2]`), described by `doc`.
pub(crate) const fn exponent_key(doc: &'static str) -> Key {
    crate::params::key(
        "exponent",
        Type::Float,
        crate::params::Range::Above(0.0),
        "",
        doc,
    )
    // The chapter's powers: 1 to 3 for gases and fog, 6 for steam.
    .soft(0.25, 8.0)
}

/// Which model, with its parameters: the `[model.NAME]` table of a preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelSpec {
    /// `basic_gas`: shaped turbulence.
    BasicGas(BasicGasParams),
    /// Patchy fog: `basic_gas` with the chapter's fog values.
    PatchyFog(PatchyFogParams),
    /// Steam rising from a teacup: `steam_slab1` with its falloffs.
    Steam(SteamParams),
    /// A rising column of smoke: `smoke_stream`.
    SmokeColumn(SmokeColumnParams),
    /// A fire's smoke, above the flame of `[emission]`.
    Flame(FlameParams),
}

impl ModelSpec {
    /// The model's name as written in presets (`basic_gas`, `steam`, …).
    pub fn name(&self) -> &'static str {
        match self {
            ModelSpec::BasicGas(_) => "basic_gas",
            ModelSpec::PatchyFog(_) => "patchy_fog",
            ModelSpec::Steam(_) => "steam",
            ModelSpec::SmokeColumn(_) => "smoke_column",
            ModelSpec::Flame(_) => "flame",
        }
    }

    /// Each model's name, parameter table and defaults (its `Default`, as TOML): the
    /// `model.NAME` sections of the schema.
    pub fn sections() -> Vec<(&'static str, &'static [Key], toml::Value)> {
        let toml = |v: Result<toml::Value, toml::ser::Error>| {
            v.unwrap_or(toml::Value::Table(Default::default()))
        };
        vec![
            (
                "basic_gas",
                BasicGasParams::KEYS,
                toml(toml::Value::try_from(BasicGasParams::default())),
            ),
            (
                "patchy_fog",
                PatchyFogParams::KEYS,
                toml(toml::Value::try_from(PatchyFogParams::default())),
            ),
            (
                "steam",
                SteamParams::KEYS,
                toml(toml::Value::try_from(SteamParams::default())),
            ),
            (
                "smoke_column",
                SmokeColumnParams::KEYS,
                toml(toml::Value::try_from(SmokeColumnParams::default())),
            ),
            (
                "flame",
                FlameParams::KEYS,
                toml(toml::Value::try_from(FlameParams::default())),
            ),
        ]
    }

    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            ModelSpec::BasicGas(p) => p.validate(),
            ModelSpec::PatchyFog(p) => p.validate(),
            ModelSpec::Steam(p) => p.validate(),
            ModelSpec::SmokeColumn(p) => p.validate(),
            ModelSpec::Flame(p) => p.validate(),
        }
    }

    /// An upper bound of the densities the model can give, from its parameters alone:
    /// turbulence is a sum of octaves of noise below 1 weighted 1, ½, ¼, …, so below
    /// [`TURBULENCE_BOUND`]; the powered models raise `max_density · turbulence` to their
    /// exponent, the smoke column scales `1 + 0.05 · turbulence` by its `density_scale`.
    pub fn density_bound(&self) -> f64 {
        let powered =
            |max: f32, exponent: f32| (TURBULENCE_BOUND * max as f64).powf(exponent as f64);
        match self {
            ModelSpec::BasicGas(p) => powered(p.max_density, p.exponent),
            ModelSpec::PatchyFog(p) => powered(p.max_density, p.exponent),
            ModelSpec::Steam(p) => powered(p.max_density, p.exponent),
            ModelSpec::SmokeColumn(p) => {
                (1.0 + smoke_column::DENSITY_TURB as f64 * TURBULENCE_BOUND)
                    * p.density_scale as f64
            }
            ModelSpec::Flame(p) => p.max_density as f64 * TURBULENCE_BOUND.powf(p.exponent as f64),
        }
    }

    /// The key to name when [`density_bound`](Self::density_bound) passes `limit`: the
    /// `exponent` when the power is what lifts it past (its bound at exponent 1 is within),
    /// else the key that scales the density ([`density_key`](Self::density_key)).
    pub fn density_bound_key(&self, limit: f64) -> &'static str {
        let linear = match self {
            ModelSpec::BasicGas(p) => Some(p.max_density),
            ModelSpec::PatchyFog(p) => Some(p.max_density),
            ModelSpec::Steam(p) => Some(p.max_density),
            ModelSpec::Flame(p) => Some(p.max_density),
            ModelSpec::SmokeColumn(_) => None,
        };
        match linear {
            Some(max) if TURBULENCE_BOUND * (max as f64) <= limit => "exponent",
            _ => self.density_key(),
        }
    }

    /// The key of the parameter that scales the density (`max_density` or `density_scale`).
    pub fn density_key(&self) -> &'static str {
        match self {
            ModelSpec::SmokeColumn(_) => "density_scale",
            _ => "max_density",
        }
    }

    /// Builds the model over `turbulence` (which fixes the lattice and the pixel size) in a
    /// noise space of `noise_scale` noise units per world unit. The parameters must have
    /// passed [`validate`](Self::validate).
    pub fn build(&self, turbulence: Turbulence, noise_scale: Vec3) -> Box<dyn Vdf> {
        self.build_at(turbulence, noise_scale, Vec3::ZERO, 0.0)
    }

    /// Builds the model at a time when its solid space has moved `shift` noise units and
    /// its flow risen `rise` world units since the still: the steam keeps its falloffs'
    /// jitter with the envelope ([`Steam::moved`]), the smoke's helix climbs with the
    /// stream ([`SmokeColumn::risen`]); the others need nothing beyond their turbulence.
    pub fn build_at(
        &self,
        turbulence: Turbulence,
        noise_scale: Vec3,
        shift: Vec3,
        rise: f32,
    ) -> Box<dyn Vdf> {
        match self {
            ModelSpec::BasicGas(p) => Box::new(BasicGas::new(p, turbulence)),
            ModelSpec::PatchyFog(p) => Box::new(BasicGas::new(&p.as_basic_gas(), turbulence)),
            ModelSpec::Steam(p) => Box::new(Steam::new(p, turbulence).moved(shift)),
            ModelSpec::SmokeColumn(p) => {
                Box::new(SmokeColumn::new(p, turbulence, noise_scale).risen(rise))
            }
            ModelSpec::Flame(p) => Box::new(FlameSmoke::new(p, turbulence)),
        }
    }

    /// The model's motion when the preset's `[animation]` gives none (noise-space units
    /// per second): the smoke's `parms[7]`, 2.0 up (Table 7.2); the steam rising 1.2 (about
    /// one world unit a second at the presets' vertical noise scale); the fog drifting on a
    /// wind of 0.4 along x and 0.15 along z; the basic gas rising 0.5; the fire's smoke and
    /// flame rising 1.5 and evolving at a fifth of that (0.3), so the flame flickers. For the
    /// others the evolution is a tenth of the flow's speed, so features are carried visibly farther than they change
    /// (at a half of it the carried pattern was no longer recognisable from frame to frame).
    pub fn default_motion(&self) -> (Vec3, f32) {
        match self {
            ModelSpec::BasicGas(_) => (Vec3::new(0.0, 0.5, 0.0), 0.05),
            ModelSpec::PatchyFog(_) => (Vec3::new(0.4, 0.0, 0.15), 0.04),
            ModelSpec::Steam(_) => (Vec3::new(0.0, 1.2, 0.0), 0.12),
            ModelSpec::SmokeColumn(_) => (Vec3::new(0.0, 2.0, 0.0), 0.2),
            ModelSpec::Flame(_) => (Vec3::new(0.0, 1.5, 0.0), 0.3),
        }
    }
}
