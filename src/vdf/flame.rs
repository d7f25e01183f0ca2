//! A fire's smoke: the soot a turbulent flame gives off, rising in a widening plume from
//! the flame's upper part. The flame itself, and its temperature, are the `[emission]`
//! section's ([`crate::emission`]), which any model may carry; this model is the density
//! above it (the cited flames — Inakage's, Perlin's hypertextures — are volume density
//! functions of the chapter's kind: a falloff from a turbulence-displaced axis).
//!
//! | key | default | unit | meaning |
//! |---|---|---|---|
//! | `center` | `[0, 0, 0]` | world units | centre of the flame's source disk |
//! | `radius` | 0.1 | world units | radius of the source disk |
//! | `flame_height` | 0.5 | world units | height of the flame: the soot starts at 60 % of it |
//! | `soot_height` | 1.0 | world units | how far the soot rises before it has thinned away |
//! | `spread` | 1.5 | radii per `soot_height` | how much the plume widens as it rises |
//! | `wander` | 0.15 | world units | how far the turbulence displaces the plume's axis at its top |
//! | `max_density` | 1.0 | – | the soot's densest |
//! | `exponent` | 2.0 | – | exponent of the turbulence (basic_gas's power): higher gives patchier smoke |
//!
//! At world point `w`, `q = w − center`, `h = (q.y − 0.6·flame_height) / soot_height`:
//! outside `0 < h < 1` the density is 0. The axis is displaced by `wander · h ·
//! (u₁, u₂)`, `uᵢ` the centred turbulence at offset noise points (as the flame's); the
//! plume's radius is `radius · (0.6 + spread · h)`; with `s = 1 − r / R` the density is
//! `max_density · ease(s) · min(1, h / 0.1) · (1 − h)^1.5 · turbulence^exponent`.
//!
//! In motion: the solid space rises (default 1.5 noise units a second up) and evolves
//! (0.3), so the smoke rises and the flame of `[emission]` flickers with it.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{ParamError, Vdf, check_keys, exponent_key, max_density_key};
use crate::aabb::Aabb;
use crate::noise::Turbulence;
use crate::params::{Key, Range, Type, key};
use crate::shaping::ease;

/// Share of the flame's height where the soot begins.
pub const SOOT_START: f32 = 0.6;

/// Noise-space offsets of the plume's two axis turbulences.
const OFFSET_U1: Vec3 = Vec3::new(-3.1, 0.0, 9.4);
const OFFSET_U2: Vec3 = Vec3::new(15.2, 0.0, -4.6);

/// Parameters of the flame's smoke; see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlameParams {
    /// World centre of the source disk.
    pub center: [f32; 3],
    /// World radius of the source disk.
    pub radius: f32,
    /// World height of the flame.
    pub flame_height: f32,
    /// World rise of the soot.
    pub soot_height: f32,
    /// Widening of the plume, in radii over its height.
    pub spread: f32,
    /// World displacement of the plume's axis at its top.
    pub wander: f32,
    /// The soot's densest.
    pub max_density: f32,
    /// Exponent of the turbulence.
    pub exponent: f32,
}

impl Default for FlameParams {
    fn default() -> Self {
        Self {
            center: [0.0; 3],
            radius: 0.1,
            flame_height: 0.5,
            soot_height: 1.0,
            spread: 1.5,
            wander: 0.15,
            max_density: 1.0,
            exponent: 2.0,
        }
    }
}

impl FlameParams {
    /// The parameter table.
    pub const KEYS: &'static [Key] = &[
        key(
            "center",
            Type::Vec3,
            Range::Within(crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "centre of the flame's source disk",
        ),
        key(
            "radius",
            Type::Float,
            Range::AboveTo(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "radius of the source disk",
        ),
        key(
            "flame_height",
            Type::Float,
            Range::AboveTo(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "height of the flame: the soot starts at 60 % of it",
        ),
        key(
            "soot_height",
            Type::Float,
            Range::AboveTo(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "how far the soot rises before it has thinned away",
        ),
        key(
            "spread",
            Type::Float,
            Range::Between(0.0, 100.0),
            "radii",
            "how much the plume widens over its height",
        ),
        key(
            "wander",
            Type::Float,
            Range::Between(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "how far the turbulence displaces the plume's axis at its top",
        ),
        max_density_key("the soot's densest"),
        exponent_key("exponent of the turbulence: higher gives patchier smoke"),
    ];

    /// Checks every key's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)
    }
}

/// The flame's smoke.
#[derive(Clone, Debug)]
pub struct FlameSmoke {
    p: FlameParams,
    turbulence: Turbulence,
    center: Vec3,
}

impl FlameSmoke {
    /// The smoke of `params` over `turbulence`.
    pub fn new(params: &FlameParams, turbulence: Turbulence) -> Self {
        Self {
            p: params.clone(),
            turbulence,
            center: Vec3::from(params.center),
        }
    }
}

impl Vdf for FlameSmoke {
    fn density(&self, pnt: Vec3, w: Vec3) -> f32 {
        let p = &self.p;
        let q = w - self.center;
        let h = (q.y - SOOT_START * p.flame_height) / p.soot_height;
        if h <= 0.0 || h >= 1.0 {
            return 0.0;
        }
        let centred = |o: Vec3| self.turbulence.fast(pnt + o) - 1.0;
        let axis = Vec3::new(centred(OFFSET_U1), 0.0, centred(OFFSET_U2)) * (p.wander * h);
        let d = q - axis;
        let r = (d.x * d.x + d.z * d.z).sqrt();
        let radius = p.radius * (0.6 + p.spread * h);
        let s = 1.0 - r / radius;
        if s <= 0.0 {
            return 0.0;
        }
        let turb = self.turbulence.fast(pnt).max(0.0);
        p.max_density
            * ease(s, 0.2, 0.6)
            * (h / 0.1).min(1.0)
            * (1.0 - h).powf(1.5)
            * turb.powf(p.exponent)
    }

    /// The plume's box: its widest radius plus the axis's reach, from where the soot starts
    /// to its top.
    fn support(&self) -> Aabb {
        let p = &self.p;
        let side = p.radius * (0.6 + p.spread) + p.wander;
        let c = self.center;
        let y0 = c.y + SOOT_START * p.flame_height;
        Aabb::new(
            Vec3::new(c.x - side, y0, c.z - side),
            Vec3::new(c.x + side, y0 + p.soot_height, c.z + side),
        )
    }
}
