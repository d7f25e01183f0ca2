//! Emission: the `[emission]` section, a flame and its temperature as solid spaces of any
//! gas model ("Procedural Modeling of Gases" names Inakage's flames and Perlin's
//! hypertextures as volume density functions of the same kind as its gases).
//!
//! | key | default | unit | meaning |
//! |---|---|---|---|
//! | `center` | the source's | world units | centre of the source disk: the base of the flame |
//! | `radius` | the source's | world units | radius of the source disk |
//! | `height` | the soot's | world units | mean height of the flame's tips above the source |
//! | `wander` | 0.05 | world units | how far the turbulence displaces the flame's axis at its tip |
//! | `flicker` | 0.4 | – | how far the turbulence moves the tongues' tips, as a share of `height` |
//! | `sharpness` | 1.5 | – | exponent of the falloff from the axis (higher: a thinner bright core) |
//! | `core_temperature` | 1900 | kelvin | temperature at the flame's hot core over the source |
//! | `tip_temperature` | 1100 | kelvin | temperature where the flame fades at its edges and tips |
//! | `intensity` | 1.0 | – | Cycles' *Blackbody Intensity*: the emitted radiance is this times σT⁴·10⁻⁶/π per unit length |
//!
//! `center` and `radius` may be left out: the flame then burns over the gas's one source,
//! the `[vessel]`'s opening when there is one (which then refuses them), else the flame
//! model's disk (`[model.flame]`'s `center` and `radius`, the soot's), else the origin and
//! 0.1. `height` left out is the flame model's `flame_height`, else 0.5. A fire has one
//! source and one flame height: each is set once.
//!
//! ## The flame
//!
//! At a world point `w` with noise point `pnt`, `q = w − center`, `h = q.y / height`:
//!
//! - **Axis**: the flame's axis is displaced horizontally by `wander · h^1.5 · (u₁, u₂)`,
//!   where `uᵢ = turbulence(pnt + offsetᵢ) − 1` (the turbulence of Ebert's noise, whose
//!   mean is about 1, centred), so the base stays on the source and the tip wanders.
//! - **Tongues**: the height fraction is `h' = h / (1 + flicker · 2u₃)`, `u₃` the centred
//!   turbulence of the noise point stretched ×2.5 along the flame (`pnt.y · 0.4`): columns of
//!   the flame reach higher or lower, as tongues do.
//! - **Profile**: the flame's radius at `h'` is `radius · (1 − h')^0.7 · (1 + 1.2·h')`, a
//!   teardrop over the source, 0 from `h' = 1`.
//! - **Falloff**: with `r` the horizontal distance from the displaced axis and `s = 1 −
//!   r / R(h')`, the flame is `ease(s)^sharpness` (the chapter's `ease`, Parent's), faded
//!   in over the bottom 5 % of the height: 1 on the axis, 0 at the edge.
//! - **Breakup**: toward the tips the flame is multiplied by `1 − min(1, 2·flicker·h') ·
//!   (1 − k)`, `k = clamp(0.5 + 1.5·u₄, 0, 1)` of a finer turbulence stretched ×2 along the
//!   flame (noise point × (1.5, 0.5, 1.5)): it survives in tongues where `u₄` is high.
//! - **Temperature** (kelvin): `tip + (core − tip) · flame^0.5 · (1 − min(h, 1))^0.35`:
//!   hottest in the core over the source, cooling toward the edges and with height. It is
//!   defined where the flame is > 0; the grid `temperature` holds it divided by
//!   [`TEMPERATURE_SCALE`] (Blender's convention, see below).
//!
//! The flame moves as the gas does: it is evaluated through the same moving noise space and
//! evolving turbulence as the density ([`crate::solid_space::Motion`]), so it rises and
//! flickers with the smoke.
//!
//! ## Grids and Blender's conventions
//!
//! Cycles' Principled Volume takes the blackbody temperature as `Temperature (socket) ×
//! temperature attribute` (`../shared/reference/blender-volumes.md`, read in Cycles'
//! `svm_closure.h`): the grid is a multiplier of the socket, whose default is 1000 K. The
//! `temperature` grid therefore holds kelvin / 1000, so that a Principled Volume at its
//! default Temperature reads it as kelvin (`gasvdb:temperature_scale` = 1000 says so). The
//! `flame` grid holds the flame in 0–1 (Mantaflow's convention; Blender reaches it through
//! an Attribute node).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::aabb::Aabb;
use crate::noise::Turbulence;
use crate::params::{Key, Range, Type, key, optional};
use crate::shaping::ease;
use crate::vdf::{ParamError, Vdf, check_keys};

/// Kelvin per unit of the `temperature` grid: Cycles' Principled Volume multiplies the grid
/// by its Temperature socket, 1000 K by default.
pub const TEMPERATURE_SCALE: f32 = 1000.0;

/// Hottest temperature a flame may have, in kelvin (Cycles' blackbody fit ends at 12 000 K).
pub const MAX_TEMPERATURE: f32 = 12_000.0;

/// Largest `intensity` (Cycles' Blackbody Intensity) a preset may give.
pub(crate) const MAX_INTENSITY: f32 = 1.0e4;

/// Noise-space offsets of the decorrelated turbulences the flame reads.
const OFFSET_U1: Vec3 = Vec3::new(11.3, 0.0, 5.7);
const OFFSET_U2: Vec3 = Vec3::new(-7.9, 0.0, 13.1);
const OFFSET_U3: Vec3 = Vec3::new(23.5, 0.0, -17.3);
const OFFSET_U4: Vec3 = Vec3::new(-29.1, 0.0, 31.7);

/// The mean of the turbulence of Ebert's noise (octaves of noise in [0, 1) weighted 1, ½,
/// …): the flame's displacements are turbulence less this.
const TURBULENCE_MEAN: f32 = 1.0;

/// Share of the height over which the flame fades in above the source.
const BASE_FADE: f32 = 0.05;

/// Parameters of the `[emission]` section; see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmissionParams {
    /// World centre of the source disk; `None`: the gas's source's ([`Self::source`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub center: Option<[f32; 3]>,
    /// World radius of the source disk; `None`: the gas's source's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
    /// World height of the mean tip above the source; `None`: the soot's flame height
    /// ([`Self::height`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<f32>,
    /// World displacement of the axis at the tip.
    pub wander: f32,
    /// Share of the height by which the tongues' tips move.
    pub flicker: f32,
    /// Exponent of the falloff from the axis.
    pub sharpness: f32,
    /// Kelvin at the core.
    pub core_temperature: f32,
    /// Kelvin at the edges and tips.
    pub tip_temperature: f32,
    /// Cycles' Blackbody Intensity.
    pub intensity: f32,
}

impl Default for EmissionParams {
    fn default() -> Self {
        Self {
            center: None,
            radius: None,
            height: None,
            wander: 0.05,
            flicker: 0.4,
            sharpness: 1.5,
            core_temperature: 1900.0,
            tip_temperature: 1100.0,
            intensity: 1.0,
        }
    }
}

/// The source disk of a flame whose preset gives none and has no other source.
const DEFAULT_SOURCE: ([f32; 3], f32) = ([0.0; 3], 0.1);

/// The height of a flame whose preset gives none and has no soot.
const DEFAULT_HEIGHT: f32 = 0.5;

impl EmissionParams {
    /// The parameter table.
    pub const KEYS: &'static [Key] = &[
        optional(
            "center",
            Type::Vec3,
            Range::Within(crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "centre of the source disk, the base of the flame (left out: the vessel's opening or the soot's source, else the origin)",
        ),
        optional(
            "radius",
            Type::Float,
            Range::AboveTo(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "radius of the source disk (left out: the vessel's or the soot's source's, else 0.1)",
        ),
        optional(
            "height",
            Type::Float,
            Range::AboveTo(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "mean height of the flame's tips above the source (left out: the soot's flame_height, else 0.5)",
        ),
        key(
            "wander",
            Type::Float,
            Range::Between(0.0, crate::limits::MAX_WORLD_COORDINATE as f64),
            "world units",
            "how far the turbulence displaces the flame's axis at its tip",
        ),
        key(
            "flicker",
            Type::Float,
            Range::Between(0.0, 0.45),
            "",
            "how far the turbulence moves the tongues' tips, as a share of the height",
        ),
        key(
            "sharpness",
            Type::Float,
            Range::Between(0.1, 10.0),
            "",
            "exponent of the falloff from the axis: higher gives a thinner bright core",
        ),
        key(
            "core_temperature",
            Type::Float,
            Range::AboveTo(0.0, MAX_TEMPERATURE as f64),
            "kelvin",
            "temperature at the flame's core over the source",
        )
        // From a candle's glowing soot to a gas flame's hottest.
        .soft(800.0, 3500.0),
        key(
            "tip_temperature",
            Type::Float,
            Range::Between(0.0, MAX_TEMPERATURE as f64),
            "kelvin",
            "temperature where the flame fades at its edges and tips",
        )
        .soft(500.0, 3000.0),
        key(
            "intensity",
            Type::Float,
            Range::Between(0.0, MAX_INTENSITY as f64),
            "",
            "Cycles' Blackbody Intensity: radiance per unit length is this times σT⁴·1e-6/π",
        )
        .soft(0.0, 100.0),
    ];

    /// The source disk's centre and radius: the ones given, else the origin and 0.1 (the
    /// scene fills them in from the gas's source first: `scene::emission`).
    pub fn source(&self) -> (Vec3, f32) {
        (
            Vec3::from(self.center.unwrap_or(DEFAULT_SOURCE.0)),
            self.radius.unwrap_or(DEFAULT_SOURCE.1),
        )
    }

    /// The mean height of the tips: the one given, else 0.5 (the scene fills it in from
    /// the soot's `flame_height` first).
    pub fn height(&self) -> f32 {
        self.height.unwrap_or(DEFAULT_HEIGHT)
    }

    /// Checks every key's range, and that the flame cools from its core to its tips (a tip
    /// hotter than the core is no flame: its edges would outshine its heart).
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)?;
        if self.tip_temperature > self.core_temperature {
            return Err(ParamError::new(
                "tip_temperature",
                format!(
                    "the tips ({} K) must be no hotter than the core (core_temperature = {} K): a flame cools from its core outwards",
                    self.tip_temperature, self.core_temperature
                ),
            ));
        }
        Ok(())
    }
}

/// The flame of an `[emission]` section over a turbulence: a [`Vdf`] whose "density" is the
/// flame in 0–1, so that it is baked, bounded and skipped as any gas is.
#[derive(Clone, Debug)]
pub struct Flame {
    params: EmissionParams,
    turbulence: Turbulence,
    center: Vec3,
    radius: f32,
    height: f32,
}

impl Flame {
    /// The flame of `params` over `turbulence` (the gas's, moved and evolved to the frame).
    pub fn new(params: &EmissionParams, turbulence: Turbulence) -> Self {
        let (center, radius) = params.source();
        Self {
            params: params.clone(),
            turbulence,
            center,
            radius,
            height: params.height(),
        }
    }

    /// The centred turbulence at `p`.
    #[inline]
    fn centred(&self, p: Vec3) -> f32 {
        self.turbulence.fast(p) - TURBULENCE_MEAN
    }
}

/// The temperature in kelvin at world height `y` of a point where the flame of `params`
/// is `flame` (see the module's doc).
pub(crate) fn temperature(params: &EmissionParams, flame: f32, y: f32) -> f32 {
    let h = ((y - params.source().0.y) / params.height()).clamp(0.0, 1.0);
    let (core, tip) = (params.core_temperature, params.tip_temperature);
    tip + (core - tip) * flame.clamp(0.0, 1.0).sqrt() * (1.0 - h).powf(0.35)
}

impl Vdf for Flame {
    fn density(&self, pnt: Vec3, w: Vec3) -> f32 {
        let p = &self.params;
        let q = w - self.center;
        let h = q.y / self.height;
        if h <= 0.0 {
            return 0.0;
        }
        let u3 = self.centred(Vec3::new(pnt.x, pnt.y * 0.4, pnt.z) + OFFSET_U3);
        let hh = h / (1.0 + p.flicker * 2.0 * u3).max(0.1);
        if hh >= 1.0 {
            return 0.0;
        }
        // (Beyond the tallest tongue, 1 + 2·flicker heights, there is no flame.)
        let reach = p.wander * h.min(1.0 + 2.0 * p.flicker).powf(1.5);
        let axis = if reach > 0.0 {
            Vec3::new(
                self.centred(pnt + OFFSET_U1),
                0.0,
                self.centred(pnt + OFFSET_U2),
            ) * reach
        } else {
            Vec3::ZERO
        };
        let d = q - axis;
        let r = (d.x * d.x + d.z * d.z).sqrt();
        let radius = self.radius * (1.0 - hh).powf(0.7) * (1.0 + 1.2 * hh);
        let s = 1.0 - r / radius;
        if s <= 0.0 {
            return 0.0;
        }
        let fade = (h / BASE_FADE).min(1.0);
        // Tongues: toward the tips the flame survives where a finer, vertically stretched
        // turbulence is high.
        let u4 = self.centred(Vec3::new(pnt.x * 1.5, pnt.y * 0.5, pnt.z * 1.5) + OFFSET_U4);
        let keep = (0.5 + 1.5 * u4).clamp(0.0, 1.0);
        let breakup = 1.0 - (2.0 * p.flicker * hh).min(1.0) * (1.0 - keep);
        ease(s, 0.1, 0.6).powf(p.sharpness) * fade * breakup
    }

    /// The source's cylinder: the widest profile (1.06 radii) plus the axis's reach, up to
    /// the tallest tongue. The flame is where `h / (1 + 2·flicker·u₃) < 1`, and the centred
    /// turbulence `u₃` is below 1 (turbulence below 2, its mean 1), so `h < 1 + 2·flicker`.
    fn support(&self) -> Aabb {
        let p = &self.params;
        let top = self.height * (1.0 + 2.0 * p.flicker);
        let reach_h = (top / self.height).powf(1.5);
        let side = self.radius * 1.1 + p.wander * reach_h;
        let c = self.center;
        Aabb::new(
            Vec3::new(c.x - side, c.y, c.z - side),
            Vec3::new(c.x + side, c.y + top, c.z + side),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flame() -> Flame {
        Flame::new(&EmissionParams::default(), Turbulence::ebert(0.01))
    }

    /// The flame is 0 outside its support, between 0 and 1 inside, brightest on the axis
    /// near the source.
    #[test]
    fn the_flame_is_bounded_and_lies_within_its_support() {
        let f = flame();
        let s = f.support();
        let mut inside = 0;
        for i in 0..40_000u32 {
            let t = |k: u32| {
                ((i.wrapping_mul(2654435761).wrapping_add(k * 40503)) % 10_000) as f32 / 10_000.0
            };
            let w = Vec3::new(t(1) * 0.6 - 0.3, t(2) * 1.4 - 0.2, t(3) * 0.6 - 0.3);
            let v = f.density(w * 12.0 + 5.0, w);
            assert!((0.0..=1.0).contains(&v), "{w} {v}");
            if v > 0.0 {
                assert!(s.contains(w), "{w} outside {s:?}");
                inside += 1;
            }
        }
        assert!(inside > 100, "{inside}");
        let w = Vec3::new(0.0, 0.1, 0.0);
        assert!(f.density(w * 12.0 + 5.0, w) > 0.5);
    }

    #[test]
    fn the_temperature_cools_with_height_and_toward_the_edge() {
        let p = EmissionParams::default();
        assert_eq!(temperature(&p, 1.0, 0.0), p.core_temperature);
        assert!(temperature(&p, 1.0, 0.25) < p.core_temperature);
        assert!(temperature(&p, 0.2, 0.0) < temperature(&p, 0.8, 0.0));
        assert_eq!(temperature(&p, 1.0, 10.0), p.tip_temperature);
    }
}
