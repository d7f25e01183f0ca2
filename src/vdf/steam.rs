//! Steam rising from a teacup: `steam_slab1` with the spherical cosine falloff and the
//! exponential height falloff (Figures 7.2 and 7.3, Table 7.1).
//!
//! | key | chapter | default | meaning |
//! |---|---|---|---|
//! | `max_density` | `parms[1]` | 0.57 | maximum density of the steam |
//! | `exponent` | `parms[2]` | 6.0 | exponent of the power function |
//! | `falloff_jitter` | `parms[3]` | 0.1 | randomness added to the squared-distance falloff |
//! | `height_falloff_start` | `parms[4]` | 0.05 | height above the centre, in radii, where the height falloff starts |
//! | `height_falloff_end` | – | 0.95 | height, in radii, where it reaches 0 |
//! | `height_jitter` | – | 0.1 | world-space randomness added to the height (the listing's `offset[indx]*.1`) |
//! | `center` | `vol.shape.center` | `[0, 0, 0]` | world centre of the falloffs: the top of the tea |
//! | `radius` | `1/sqrt(vol.shape.inv_rad_sq.y)` | 1.0 | world radius of the falloffs |
//! | `spherical_falloff` | – | `true` | apply the cosine falloff beyond 25 % of the squared radius |
//! | `height_falloff` | – | `true` | apply the exponential falloff with height |
//! | `power_eval` | – | `"table"` | `"table"` or `"exact"` |
//!
//! With both falloffs off this is `basic_gas` on the slab (Figure 7.2 left); with only the
//! spherical one, Figure 7.2 right; with both, Figure 7.3.
//!
//! Departures from the listing, each chosen from what the text describes:
//! - The height falloff's start is `parms[4]`, as Table 7.1 says; the listing hard-codes
//!   0.05 (the default) and the scale 1.111111 = 1 / (0.95 − 0.05), so the ramp runs from
//!   `height_falloff_start` to `height_falloff_end` (0.95 radii).
//! - The listing multiplies the height factor by `parms[1]` once more (`offset2 *= parms[1]`),
//!   which cuts the density by 0.57 in one step where the ramp begins; the text describes a
//!   ramp "exponentially ... to 0", so the factor runs continuously from 1 to 0 here.
//! - The factor `1 − (e^x − 1)/(e − 1)` goes negative past the ramp's end; it is clamped to 0.
//! - `vol.shape.inv_rad.y` (never defined in Table 7.1) is read as `1 / radius`.
//!
//! In motion (`[animation]`, [`crate::solid_space::Motion`]; the chapter gives no listing):
//! the solid space rises at `velocity` (default 1.2 noise units a second up, about one world
//! unit a second at the presets' vertical noise scale) and its turbulence evolves at
//! `evolution` (0.12), while the falloffs stay over the cup. Their jitter (the offset table,
//! whose cells are steps) is looked up at the still's noise point ([`Steam::moved`]): read at
//! the moving point it made the steam flicker — the mean frame-to-frame change stopped
//! shrinking with the frame step.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{BLOCK_VOXELS, VoxelBlock, densities_by_point, turbulence_block};
use super::{POWER_EVAL_KEY, ParamError, Vdf, check_keys, exponent_key, max_density_key};
use crate::aabb::Aabb;
use crate::noise::Turbulence;
use crate::params::{Key, Range, Type, key};
use crate::shaping::{OffsetTable, PowerEval, PowerFunction, RAMP_SIZE, RampTable};

/// The fraction of the squared radius beyond which the spherical falloff starts.
const SPHERE_FALLOFF_START: f32 = 0.25;

/// Parameters of the steam model; see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SteamParams {
    /// Maximum density (`parms[1]`).
    pub max_density: f32,
    /// Exponent of the power function (`parms[2]`), > 0.
    pub exponent: f32,
    /// Randomness in the spherical falloff (`parms[3]`): up to this much is added to the
    /// squared distance in radii².
    pub falloff_jitter: f32,
    /// Height above the centre, in radii, where the height falloff starts (`parms[4]`).
    pub height_falloff_start: f32,
    /// Height above the centre, in radii, where the height falloff reaches 0.
    pub height_falloff_end: f32,
    /// World-space randomness added to the height before the falloff.
    pub height_jitter: f32,
    /// World centre of both falloffs (`vol.shape.center`).
    pub center: [f32; 3],
    /// World radius of both falloffs (the slab's radius).
    pub radius: f32,
    /// Apply the spherical cosine falloff.
    pub spherical_falloff: bool,
    /// Apply the exponential height falloff.
    pub height_falloff: bool,
    /// Table lookup or exact `powf`.
    pub power_eval: PowerEval,
}

impl Default for SteamParams {
    fn default() -> Self {
        Self {
            max_density: 0.57,
            exponent: 6.0,
            falloff_jitter: 0.1,
            height_falloff_start: 0.05,
            height_falloff_end: 0.95,
            height_jitter: 0.1,
            center: [0.0; 3],
            radius: 1.0,
            spherical_falloff: true,
            height_falloff: true,
            power_eval: PowerEval::Table,
        }
    }
}

impl SteamParams {
    /// Checks the ranges; the height falloff must end above where it starts.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)?;
        if self.height_falloff_end <= self.height_falloff_start {
            return Err(ParamError::new(
                "height_falloff_end",
                format!(
                    "expected a value above height_falloff_start ({}), found {}",
                    self.height_falloff_start, self.height_falloff_end
                ),
            ));
        }
        Ok(())
    }

    /// The parameter table (Table 7.1).
    pub const KEYS: &'static [Key] = &[
        max_density_key("maximum density of the steam (parms[1])"),
        exponent_key("exponent of the power function (parms[2])"),
        key(
            "falloff_jitter",
            Type::Float,
            Range::AtLeast(0.0),
            "radii²",
            "randomness added to the squared distance of the spherical falloff (parms[3])",
        ),
        key(
            "height_falloff_start",
            Type::Float,
            Range::AtLeast(0.0),
            "radii",
            "height above the centre where the height falloff starts (parms[4])",
        ),
        key(
            "height_falloff_end",
            Type::Float,
            Range::Above(0.0),
            "radii",
            "height above the centre where it reaches 0",
        ),
        key(
            "height_jitter",
            Type::Float,
            Range::AtLeast(0.0),
            "world units",
            "randomness added to the height before the falloff",
        ),
        key(
            "center",
            Type::Vec3,
            Range::Finite,
            "world units",
            "centre of both falloffs: the top of the tea",
        ),
        key(
            "radius",
            Type::Float,
            Range::Above(0.0),
            "world units",
            "radius of both falloffs",
        ),
        key(
            "spherical_falloff",
            Type::Bool,
            Range::Finite,
            "",
            "apply the cosine falloff beyond 25 % of the squared radius",
        ),
        key(
            "height_falloff",
            Type::Bool,
            Range::Finite,
            "",
            "apply the exponential falloff with height",
        ),
        POWER_EVAL_KEY,
    ];
}

/// The steam model.
#[derive(Clone, Debug)]
pub struct Steam {
    power: PowerFunction,
    turbulence: Turbulence,
    ramp: RampTable,
    offset: OffsetTable,
    center: Vec3,
    inv_radius: f32,
    inv_radius_sq: f32,
    falloff_jitter: f32,
    height_start: f32,
    inv_height_length: f32,
    height_end: f32,
    height_jitter: f32,
    spherical: bool,
    height: bool,
    radius: f32,
    /// Noise-space displacement of the moving solid space since the still: the falloffs'
    /// jitter is looked up at the still's point, so the envelope stays put (0 for a still).
    jitter_shift: Vec3,
}

impl Steam {
    /// The model at a time when its solid space has moved `shift` noise units: the
    /// jitter of its falloffs (the offset table) stays with the envelope, not the flow —
    /// otherwise the table's cells, which are steps, would make the gas flicker.
    pub fn moved(mut self, shift: Vec3) -> Self {
        self.jitter_shift = shift;
        self
    }

    /// The model for validated `params` over `turbulence`.
    pub fn new(params: &SteamParams, turbulence: Turbulence) -> Self {
        Self {
            power: PowerFunction::new(params.max_density, params.exponent, params.power_eval),
            turbulence,
            ramp: RampTable::default(),
            offset: OffsetTable::default(),
            center: Vec3::from(params.center),
            inv_radius: 1.0 / params.radius,
            inv_radius_sq: 1.0 / (params.radius * params.radius),
            falloff_jitter: params.falloff_jitter,
            height_start: params.height_falloff_start,
            inv_height_length: 1.0 / (params.height_falloff_end - params.height_falloff_start),
            height_end: params.height_falloff_end,
            height_jitter: params.height_jitter,
            spherical: params.spherical_falloff,
            height: params.height_falloff,
            radius: params.radius,
            jitter_shift: Vec3::ZERO,
        }
    }

    /// The spherical falloff factor for a jittered squared distance in radii²
    /// (`density_max` in the listing): 1 inside 25 %, then the cosine ramp to 0 at 1.
    #[inline]
    pub fn sphere_factor(&self, density_max: f32) -> f32 {
        if density_max < SPHERE_FALLOFF_START {
            return 1.0;
        }
        let i = (density_max - SPHERE_FALLOFF_START) * 4.0 / 3.0 * RAMP_SIZE as f32;
        self.ramp.get(i as usize)
    }

    /// The height falloff factor for a jittered height above the centre in radii:
    /// 1 up to the start, then `1 − (e^x − 1)/(e − 1)` for `x` running 0 → 1 to the end.
    #[inline]
    pub fn height_factor(&self, height_in_radii: f32) -> f32 {
        if height_in_radii <= self.height_start {
            return 1.0;
        }
        let x = (height_in_radii - self.height_start) * self.inv_height_length;
        (1.0 - (x.exp() - 1.0) / (std::f32::consts::E - 1.0)).max(0.0)
    }
}

impl Steam {
    /// The density at a point whose turbulence is `turb`: the power function, then the
    /// falloffs.
    #[inline]
    fn shaped(&self, turb: f32, pnt: Vec3, pnt_world: Vec3) -> f32 {
        let mut density = self.power.eval(turb);
        let indx = OffsetTable::index(pnt + self.jitter_shift);
        let offset = self.offset.get(indx);
        if self.spherical {
            let diff = self.center - pnt_world;
            let density_max = diff.dot(diff) * self.inv_radius_sq + self.falloff_jitter * offset;
            density *= self.sphere_factor(density_max);
        }
        if self.height {
            let dist = pnt_world.y - self.center.y;
            if dist > 0.0 {
                density *=
                    self.height_factor((dist + offset * self.height_jitter) * self.inv_radius);
            }
        }
        density
    }
}

impl Vdf for Steam {
    fn density(&self, pnt: Vec3, pnt_world: Vec3) -> f32 {
        self.shaped(self.turbulence.fast(pnt), pnt, pnt_world)
    }

    /// The block's turbulence as one tensor product, then the falloffs voxel by voxel: the
    /// per-point values, bit for bit.
    fn densities(&self, block: &VoxelBlock, out: &mut [f32]) {
        let Some(axes) = block.axes() else {
            return densities_by_point(self, block, out);
        };
        let mut turb = [0.0f32; BLOCK_VOXELS];
        turbulence_block(&self.turbulence, &axes, &mut turb);
        axes.for_each(|i, w, n, inside| {
            out[i] = if inside {
                self.shaped(turb[i], n, w)
            } else {
                0.0
            };
        });
    }

    /// The sphere of the falloff (density 0 at a squared distance ≥ 1 radius², the jitter
    /// only adds), cut above at the height falloff's end (the jitter only adds height).
    fn support(&self) -> Aabb {
        let mut support = Aabb::EVERYWHERE;
        if self.spherical {
            support = support.intersect(&Aabb::centered(self.center, Vec3::splat(self.radius)));
        }
        if self.height {
            let mut top = Aabb::EVERYWHERE;
            top.max.y = self.center.y + self.height_end * self.radius;
            support = support.intersect(&top);
        }
        support
    }

    /// Also false for regions of the support's box that lie wholly outside the sphere.
    fn may_be_nonzero(&self, _noise_region: &Aabb, region: &Aabb) -> bool {
        if region.intersect(&self.support()).is_empty() {
            return false;
        }
        if self.spherical {
            let nearest = self.center.clamp(region.min, region.max);
            if nearest.distance_squared(self.center) >= self.radius * self.radius {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;
    use crate::noise::{NoiseLattice, turbulence};

    const PIXEL: f32 = 1.0 / 64.0;

    fn steam(params: &SteamParams) -> Steam {
        Steam::new(params, Turbulence::new(NoiseLattice::ebert(), PIXEL))
    }

    /// The chapter's formulas, written out again here from the text.
    fn reference(params: &SteamParams, pnt: Vec3, world: Vec3) -> f64 {
        let lattice = NoiseLattice::ebert();
        let turb = turbulence(&lattice, pnt, PIXEL) as f64;
        let mut density = (turb * params.max_density as f64).powf(params.exponent as f64);
        let mut rng = Drand48::seeded(42);
        let offsets: Vec<f64> = (0..1024).map(|_| rng.next_f64() as f32 as f64).collect();
        let indx = (((pnt.x + pnt.y + pnt.z) * 100.0) as i32 & 1023) as usize;
        let c = Vec3::from(params.center);
        let r = params.radius as f64;
        let d = (c - world).as_dvec3();
        let dm = d.dot(d) / (r * r) + params.falloff_jitter as f64 * offsets[indx];
        if dm >= 0.25 {
            let i = (((dm - 0.25) * 4.0 / 3.0 * 200.0) as usize).min(199);
            density *= ((i as f64 / 199.0 * std::f64::consts::PI).cos() + 1.0) / 2.0;
        }
        let dist = (world.y - c.y) as f64;
        if dist > 0.0 {
            let h = (dist + offsets[indx] * 0.1) / r;
            if h > 0.05 {
                let x = (h - 0.05) * 1.111111;
                density *= (1.0 - (x.exp() - 1.0) / 1.718282).max(0.0);
            }
        }
        density
    }

    #[test]
    fn values_match_the_chapter_formulas() {
        let params = SteamParams {
            power_eval: PowerEval::Exact,
            center: [0.0, 0.2, 0.0],
            radius: 0.8,
            ..SteamParams::default()
        };
        let s = steam(&params);
        let mut checked_falloff = 0;
        for world in [
            Vec3::new(0.0, 0.2, 0.0),
            Vec3::new(0.1, 0.3, -0.1),
            Vec3::new(0.45, 0.25, 0.1),
            Vec3::new(-0.2, 0.6, 0.3),
            Vec3::new(0.05, 0.85, 0.0),
            Vec3::new(0.5, 0.5, 0.5),
        ] {
            let pnt = world * 3.0 + Vec3::splat(1.5);
            let want = reference(&params, pnt, world);
            let got = s.density(pnt, world) as f64;
            assert!(
                (got - want).abs() < 2e-5 * want.max(1e-3),
                "{world}: {got} vs {want}"
            );
            if want > 0.0 && (world.y > 0.3 || world.length() > 0.3) {
                checked_falloff += 1;
            }
        }
        assert!(checked_falloff >= 3);
    }

    #[test]
    fn zero_outside_support() {
        let params = SteamParams {
            center: [0.0, 0.0, 0.0],
            radius: 0.5,
            ..SteamParams::default()
        };
        let s = steam(&params);
        let support = s.support();
        assert!((support.max.y - 0.475).abs() < 1e-6 && support.min.y == -0.5);
        let mut rng = Drand48::seeded(9);
        let mut outside = 0;
        for _ in 0..50_000 {
            let mut c = || (rng.next_f64() * 3.0 - 1.5) as f32;
            let w = Vec3::new(c(), c(), c());
            if !support.contains(w) {
                outside += 1;
                assert_eq!(s.density(w * 2.0, w), 0.0, "{w}");
            }
        }
        assert!(outside > 40_000);
    }

    #[test]
    fn regions_outside_the_sphere_are_empty() {
        let s = steam(&SteamParams::default());
        assert!(!s.may_be_nonzero(
            &Aabb::EVERYWHERE,
            &Aabb::new(Vec3::splat(0.72), Vec3::splat(0.9))
        ));
        assert!(s.may_be_nonzero(
            &Aabb::EVERYWHERE,
            &Aabb::new(Vec3::splat(0.5), Vec3::splat(0.9))
        ));
        let mut rng = Drand48::seeded(4);
        for _ in 0..20_000 {
            let mut c = || (rng.next_f64() * 2.2 - 1.1) as f32;
            let w = Vec3::new(c(), c(), c());
            let cell = Aabb::new(w - Vec3::splat(0.05), w + Vec3::splat(0.05));
            if !s.may_be_nonzero(&Aabb::EVERYWHERE, &cell) {
                assert_eq!(s.density(w * 2.0, w), 0.0, "{w}");
            }
        }
    }

    #[test]
    fn density_falls_with_height() {
        // Over horizontal slices of the upper half, the steam's density relative to the
        // unshaped gas at the same points decreases with height, down to 0.
        let params = SteamParams {
            radius: 1.0,
            spherical_falloff: false,
            ..SteamParams::default()
        };
        let s = steam(&params);
        let plain = steam(&SteamParams {
            height_falloff: false,
            ..params.clone()
        });
        let mut means = Vec::new();
        for step in 0..10 {
            let y = 0.1 + step as f32 * 0.1;
            let (mut sum, mut unshaped) = (0.0, 0.0);
            for i in 0..60 {
                for k in 0..60 {
                    let w = Vec3::new(i as f32 / 30.0 - 1.0, y, k as f32 / 30.0 - 1.0);
                    sum += s.density(w * 4.0, w) as f64;
                    unshaped += plain.density(w * 4.0, w) as f64;
                }
            }
            means.push(sum / unshaped);
        }
        for pair in means.windows(2) {
            assert!(pair[1] < pair[0], "means not decreasing: {means:?}");
        }
        assert_eq!(*means.last().unwrap(), 0.0);
        // The factor itself is monotone from 1 to 0.
        let mut last = 1.0;
        for i in 0..=200 {
            let f = s.height_factor(i as f32 / 200.0);
            assert!(f <= last && f >= 0.0);
            last = f;
        }
        assert_eq!(s.height_factor(0.05), 1.0);
        assert_eq!(s.height_factor(0.95), 0.0);
    }

    #[test]
    fn plain_steam_is_basic_gas() {
        let params = SteamParams {
            spherical_falloff: false,
            height_falloff: false,
            power_eval: PowerEval::Exact,
            ..SteamParams::default()
        };
        let s = steam(&params);
        assert_eq!(s.support(), Aabb::EVERYWHERE);
        let p = Vec3::new(0.3, 2.0, -1.0);
        let want = (turbulence(&NoiseLattice::ebert(), p, PIXEL) as f64 * 0.57).powf(6.0);
        assert!((s.density(p, p) as f64 - want).abs() < 1e-4 * want.max(1e-3));
    }

    #[test]
    fn validation() {
        assert!(SteamParams::default().validate().is_ok());
        let bad = SteamParams {
            height_falloff_end: 0.01,
            ..SteamParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "height_falloff_end");
        let bad = SteamParams {
            radius: 0.0,
            ..SteamParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "radius");
    }
}
