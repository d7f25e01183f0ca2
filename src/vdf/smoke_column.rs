//! A single rising column of smoke: `smoke_stream` (Figure 7.4) with Table 7.2's values.
//!
//! | key | chapter | default | meaning |
//! |---|---|---|---|
//! | `density_scale` | `parms[1]` | 0.93 | density scaling factor |
//! | `zero_density_height` | `parms[2]` | 1.6 | height for 0 density (end of the density ramp) |
//! | `turbulence_start_height` | `parms[3]` | 0.175 | height to start adding turbulence |
//! | `max_turbulence_height` | `parms[4]` | 0.685 | height (length) for maximum turbulence |
//! | `ramp_start_height` | `parms[5]` | 0.0 | height to start ramping the density off |
//! | `bottom_y` | `parms[6]` | −0.88 | world y of the column's bottom (`center.y`) |
//! | `radius` | `parms[8]` | 0.04 | radius of the column |
//! | `swirl_radius` | `parms[9]` | 0.08 | maximum radius of swirling |
//! | `swirl_angle_deg` | `theta_swirl` | 45 | angle of the helical swirl |
//! | `bottom_x`, `bottom_z` | `bottom.x/z` | 0, 0 | world x and z of the column's axis |
//!
//! | `path` | – | `[]` | points of a path the smoke follows (world units), smoothed as a Catmull-Rom curve |
//!
//! Heights are measured from the bottom. `parms[7]` (speed for rising) is never read by the
//! still-image procedure; animation (`[animation]`, [`crate::solid_space::Motion`]) moves
//! the solid space up at that speed (`velocity = [0, 2, 0]`, its default) and advances the
//! helix with the stream: the helix's phase is taken at `y − rise` (`rise` the world
//! height the flow has risen since the still), so the swirl climbs instead of standing.
//!
//! **Along a path** (`path = [[x, y, z], …]`, beyond the chapter): the path replaces the
//! vertical axis. Each point's coordinates along the curve ([`Curve::coordinates`]: arc
//! length `s` and the offsets `(u, v)` in the normal plane of its rotation-minimising frame)
//! make the point `bottom + (u, s, v)` of a virtual, straight column standing on the path's
//! first point (so a straight path up the y axis is the chapter's column there), whose
//! density the chapter's procedure gives: heights are arc lengths, the radial
//! distance is measured in the normal plane, and the turbulence, the swirl and the ramps
//! follow the curve. The noise is looked up at the virtual point too (`pnt + (virtual −
//! world) · noise_scale`), so the whole column, its turbulence included, bends with the
//! path and its features flow along it in motion. The path's first point is the bottom:
//! `bottom_x`, `bottom_y` and `bottom_z` are not used with a path (and an error when set to
//! other values). Without a path the column is the chapter's, value for value.
//!
//! Readings of the listing: `fast_turbulence(pnt)` is called without a pixel size, and uses
//! the object's; `ease` is the sine ease-in/ease-out of [`crate::shaping::ease`]; the
//! listing's `rad_sq2` has a branch for every height that reaches it.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use std::sync::Arc;

use super::{BLOCK_VOXELS, VoxelBlock, densities_by_point, turbulence_block};
use super::{ParamError, Vdf, check_keys};
use crate::aabb::Aabb;
use crate::geometry::Curve;
use crate::limits::{MAX_PATH_POINTS, MAX_WORLD_COORDINATE};
use crate::noise::Turbulence;
use crate::params::{Key, Range, Type, key};
use crate::shaping::ease;

/// Turbulence above which the turbulence added to the height is positive.
const TURB_OFFSET: f32 = 0.875;
/// The turbulence weight is `WEIGHT_BASE + WEIGHT_EASE · t_ease`.
const WEIGHT_BASE: f32 = 0.2;
const WEIGHT_EASE: f32 = 0.8;
/// The eased turbulence never exceeds this.
const MAX_T_EASE: f32 = 2.5;
/// Weight of the turbulence added to the height.
const HEIGHT_TURB: f32 = 0.1;
/// Amplitudes of the two helices along x and z.
const HELIX_X: f32 = 0.01;
const HELIX_Z: f32 = 0.0075;
const HELIX_X_WOBBLE: f32 = 0.11;
const HELIX_Z_WOBBLE: f32 = 0.085;
const HELIX_EASE: f32 = 0.1;
const HELIX_Z_TURB: f32 = 0.03;
/// The centre moves by the turbulence along x and by 0.75 of it along z.
const CENTER_Z_TURB: f32 = 0.75;
/// Turbulence added to the radial falloff.
pub(crate) const DENSITY_TURB: f32 = 0.05;
/// The column widens over heights up to this many times the zero-density height.
const WIDENING_LENGTH: f32 = 1.75;

/// Parameters of the smoke column (Table 7.2); see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmokeColumnParams {
    /// Density scaling factor (`parms[1]`).
    pub density_scale: f32,
    /// Height for 0 density, the end of the ramp (`parms[2]`).
    pub zero_density_height: f32,
    /// Height to start adding turbulence (`parms[3]`).
    pub turbulence_start_height: f32,
    /// Height (length) for maximum turbulence (`parms[4]`), > 0.
    pub max_turbulence_height: f32,
    /// Height to start ramping the density off (`parms[5]`).
    pub ramp_start_height: f32,
    /// World y of the bottom of the column (`parms[6]`).
    pub bottom_y: f32,
    /// Radius of the column (`parms[8]`), > 0.
    pub radius: f32,
    /// Maximum radius of swirling (`parms[9]`).
    pub swirl_radius: f32,
    /// Angle of the swirl in degrees (the listing's `theta_swirl`).
    pub swirl_angle_deg: f32,
    /// World x of the column's axis.
    pub bottom_x: f32,
    /// World z of the column's axis.
    pub bottom_z: f32,
    /// Points of the path the smoke follows instead of the vertical axis (none: the axis).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f32; 3]>,
}

impl Default for SmokeColumnParams {
    fn default() -> Self {
        Self {
            density_scale: 0.93,
            zero_density_height: 1.6,
            turbulence_start_height: 0.175,
            max_turbulence_height: 0.685,
            ramp_start_height: 0.0,
            bottom_y: -0.88,
            radius: 0.04,
            swirl_radius: 0.08,
            swirl_angle_deg: 45.0,
            bottom_x: 0.0,
            bottom_z: 0.0,
            path: Vec::new(),
        }
    }
}

impl SmokeColumnParams {
    /// Checks the ranges: the ramp must end above where it starts, radii are positive.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)?;
        if self.ramp_start_height >= self.zero_density_height {
            return Err(ParamError::new(
                "ramp_start_height",
                format!(
                    "expected a value below zero_density_height ({}), found {}",
                    self.zero_density_height, self.ramp_start_height
                ),
            ));
        }
        if self.path.len() > MAX_PATH_POINTS {
            return Err(ParamError::new(
                "path",
                format!(
                    "expected at most {MAX_PATH_POINTS} points, found {}",
                    self.path.len()
                ),
            ));
        }
        if !self.path.is_empty() {
            let points: Vec<Vec3> = self.path.iter().map(|p| Vec3::from(*p)).collect();
            Curve::new(&points).map_err(|e| ParamError::new("path", e.to_string()))?;
            let d = Self::default();
            for (name, value, default) in [
                ("bottom_x", self.bottom_x, d.bottom_x),
                ("bottom_y", self.bottom_y, d.bottom_y),
                ("bottom_z", self.bottom_z, d.bottom_z),
            ] {
                if value != default {
                    return Err(ParamError::new(
                        name,
                        "not used with a path: the path's first point is the column's bottom",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The parameter table (Table 7.2).
    pub const KEYS: &'static [Key] = &[
        key(
            "density_scale",
            Type::Float,
            Range::AtLeast(0.0),
            "",
            "density scaling factor (parms[1])",
        )
        .soft(0.0, 2.0),
        key(
            "zero_density_height",
            Type::Float,
            Range::Above(0.0),
            "world units",
            "height for 0 density, the end of the ramp (parms[2])",
        ),
        key(
            "turbulence_start_height",
            Type::Float,
            Range::AtLeast(0.0),
            "world units",
            "height to start adding turbulence (parms[3])",
        ),
        key(
            "max_turbulence_height",
            Type::Float,
            Range::Above(0.0),
            "world units",
            "height (length) for maximum turbulence (parms[4])",
        ),
        key(
            "ramp_start_height",
            Type::Float,
            Range::AtLeast(0.0),
            "world units",
            "height to start ramping the density off (parms[5])",
        ),
        key(
            "bottom_y",
            Type::Float,
            Range::Finite,
            "world units",
            "world y of the column's bottom (parms[6])",
        ),
        key(
            "radius",
            Type::Float,
            Range::Above(0.0),
            "world units",
            "radius of the column (parms[8])",
        ),
        key(
            "swirl_radius",
            Type::Float,
            Range::AtLeast(0.0),
            "world units",
            "maximum radius of swirling (parms[9])",
        ),
        key(
            "swirl_angle_deg",
            Type::Float,
            Range::Finite,
            "degrees",
            "angle of the helical swirl (theta_swirl)",
        ),
        key(
            "bottom_x",
            Type::Float,
            Range::Finite,
            "world units",
            "world x of the column's axis",
        ),
        key(
            "bottom_z",
            Type::Float,
            Range::Finite,
            "world units",
            "world z of the column's axis",
        ),
        key(
            "path",
            Type::Points,
            Range::Within(MAX_WORLD_COORDINATE as f64),
            "world units",
            "points of a path the smoke follows instead of the vertical axis, smoothed as a Catmull-Rom curve (its first point is the bottom)",
        ),
    ];
}

/// The smoke column model.
#[derive(Clone, Debug)]
pub struct SmokeColumn {
    turbulence: Turbulence,
    bottom: Vec3,
    density_scale: f32,
    turb_start: f32,
    radius: f32,
    rad_sq: f32,
    big_radius: f32,
    inv_max_turb_length: f32,
    st_d_ramp: f32,
    end_d_ramp: f32,
    d_ramp_length: f32,
    cos_theta2: f32,
    sin_theta2: f32,
    support: Aabb,
    /// World height the flow has risen since the still (0 for a still).
    rise: f32,
    /// The path the column follows, if any.
    along: Option<Arc<Along>>,
}

/// A column bent along a path: the curve, the noise scale that maps the virtual column's
/// offsets to noise space, and where along it smoke can be.
#[derive(Debug)]
struct Along {
    curve: Curve,
    scale: Vec3,
    /// The curve in stretches of [`STRETCH_RADII`] radii of arc length. Smoke at `p` has its foot on the
    /// curve in some stretch and lies within that stretch's reach of it, whatever the
    /// curve's bends.
    stretches: Vec<Stretch>,
    /// The support: the box of the stretches' balls.
    support: Aabb,
}

/// A piece of the path: arc lengths `a..b` (past the ends, of the straight continuations).
#[derive(Debug)]
struct Stretch {
    a: f32,
    b: f32,
    /// The point at the middle of the piece and its frame.
    centre: Vec3,
    tangent: Vec3,
    normal: Vec3,
    binormal: Vec3,
    /// Every point of the piece is within `rho` of `centre`.
    rho: f32,
    /// The frame turns by at most this angle (radians) over the piece.
    turn: f32,
    /// How far from the curve the straight column's smoke reaches at these heights, over
    /// the whole ranges of noise and turbulence ([`SmokeColumn::reach`]).
    reach: f32,
}

/// Arc length of a path's stretches ([`Along::stretches`]), in radii of the column: an
/// eighth of the stem's width, so a stretch's box is about a block of voxels at the
/// presets' resolutions.
const STRETCH_RADII: f32 = 0.125;

impl SmokeColumn {
    /// The model at a time when the flow has risen `rise` world units: the helix's phase
    /// moves up with it.
    pub fn risen(mut self, rise: f32) -> Self {
        self.rise = rise;
        self
    }

    /// The model for validated `params` over `turbulence`, in a noise space of
    /// `noise_scale` noise units per world unit (which a path's virtual column needs).
    pub fn new(params: &SmokeColumnParams, turbulence: Turbulence, noise_scale: Vec3) -> Self {
        let theta = params.swirl_angle_deg.to_radians();
        let points: Vec<Vec3> = params.path.iter().map(|p| Vec3::from(*p)).collect();
        let curve = (!points.is_empty())
            .then(|| Curve::new(&points).ok())
            .flatten();
        let bottom = match points.first() {
            Some(first) if curve.is_some() => *first,
            _ => Vec3::new(params.bottom_x, params.bottom_y, params.bottom_z),
        };
        let mut column = Self {
            bottom,
            density_scale: params.density_scale,
            turb_start: params.turbulence_start_height,
            radius: params.radius,
            rad_sq: params.radius * params.radius,
            big_radius: params.swirl_radius,
            inv_max_turb_length: 1.0 / params.max_turbulence_height,
            st_d_ramp: params.ramp_start_height,
            end_d_ramp: params.zero_density_height,
            d_ramp_length: params.zero_density_height - params.ramp_start_height,
            cos_theta2: HELIX_X * theta.cos(),
            sin_theta2: HELIX_Z * theta.sin(),
            support: Aabb::EVERYWHERE,
            turbulence,
            rise: 0.0,
            along: None,
        };
        column.support = column.compute_support();
        if let Some(curve) = curve {
            column.along = column.along_path(curve, noise_scale).map(Arc::new);
        }
        column
    }

    /// The column of `self` (its bottom at the path's first point) bent along `curve`: the
    /// stretches' balls from the reach of the straight column's smoke at their heights, over
    /// the whole ranges of noise and turbulence. `None` when no smoke can be anywhere.
    fn along_path(&self, curve: Curve, scale: Vec3) -> Option<Along> {
        if self.support.is_empty() {
            return None;
        }
        // The straight column's support in heights above its bottom.
        let (s_lo, s_hi) = (
            self.support.min.y - self.bottom.y,
            self.support.max.y - self.bottom.y,
        );
        let noise = Interval::new(0.0, self.turbulence.noise_upper_bound());
        let turb = Interval::new(0.0, self.turbulence.upper_bound());
        let (start, end) = (curve.frame_at(0.0), curve.frame_at(curve.length()));
        // The point at arc length `a`, on the straight continuations past the ends.
        let point = |a: f32| {
            if a < 0.0 {
                start.0 + start.1 * a
            } else if a > curve.length() {
                end.0 + end.1 * (a - curve.length())
            } else {
                curve.frame_at(a).0
            }
        };
        let mut stretches = Vec::new();
        let mut a = s_lo.min(0.0);
        while a < s_hi {
            let b = (a + STRETCH_RADII * self.radius).min(s_hi);
            let (y0, y1) = (self.bottom.y + a, self.bottom.y + b);
            if let Some((x, z, _, _)) = self.reach(y0, y1, noise, turb) {
                let (x, z) = (x + -self.bottom.x, z + -self.bottom.z);
                let reach =
                    Vec3::new(x.lo.abs().max(x.hi.abs()), 0.0, z.lo.abs().max(z.hi.abs())).length();
                let mid = 0.5 * (a + b);
                let (centre, tangent, normal, binormal) = if mid < 0.0 {
                    (point(mid), start.1, start.2, start.3)
                } else if mid > curve.length() {
                    (point(mid), end.1, end.2, end.3)
                } else {
                    curve.frame_at(mid)
                };
                // The piece's samples at sixteenths, with what lies between them and how far
                // the arcs stray from the chords.
                let rho = (0..=16)
                    .map(|i| point(a + (b - a) * i as f32 / 16.0).distance(centre))
                    .fold(0.0f32, f32::max)
                    + (b - a) / 32.0
                    + curve.max_deviation();
                let turn = curve.max_curvature_between(a, b) * (b - a) * 1.01;
                stretches.push(Stretch {
                    a,
                    b,
                    centre,
                    tangent,
                    normal,
                    binormal,
                    rho,
                    turn,
                    reach,
                });
            }
            a = b;
        }
        let support =
            stretches
                .iter()
                .fold(Aabb::new(Vec3::INFINITY, Vec3::NEG_INFINITY), |acc, t| {
                    let r = Vec3::splat(t.rho + t.reach);
                    Aabb::new(acc.min.min(t.centre - r), acc.max.max(t.centre + r))
                });
        Some(Along {
            curve,
            scale,
            stretches,
            support,
        })
    }

    /// The eased turbulence amount for a height above the turbulence start (the listing's
    /// `t_ease`): eased up to the maximum-turbulence length, then whole lengths plus an
    /// eased fraction, capped at 2.5.
    pub fn t_ease(&self, height: f32) -> f32 {
        let t = height * self.inv_max_turb_length;
        if t > 1.0 {
            let whole = t.trunc();
            (whole + ease(t - whole, 0.001, 0.999)).min(MAX_T_EASE)
        } else {
            ease(t, 0.5, 0.999)
        }
    }

    /// The density ramp with height: 1 up to the ramp start, then eased to 0 at the
    /// zero-density height.
    pub fn height_ramp(&self, height: f32) -> f32 {
        if height > self.st_d_ramp {
            1.0 - ease((height - self.st_d_ramp) / self.d_ramp_length, 0.5, 0.5)
        } else {
            1.0
        }
    }

    /// A conservative support: [`reach`](Self::reach) over all heights.
    fn compute_support(&self) -> Aabb {
        let all = Aabb::new(Vec3::splat(f32::NEG_INFINITY), Vec3::splat(f32::INFINITY));
        let noise = Interval::new(0.0, self.turbulence.noise_upper_bound());
        let turb = Interval::new(0.0, self.turbulence.upper_bound());
        match self.reach(f32::NEG_INFINITY, f32::INFINITY, noise, turb) {
            Some((x, z, y_min, y_max)) => all.intersect(&Aabb::new(
                Vec3::new(x.lo, y_min, z.lo),
                Vec3::new(x.hi, y_max, z.hi),
            )),
            None => Aabb::new(Vec3::ONE, Vec3::ZERO),
        }
    }

    /// Where smoke can be for world heights in `[y_lo, y_hi]`, by interval arithmetic over
    /// the ranges the noise and turbulence take there: the x and z ranges and the heights
    /// `y_min..y_max` that can hold density, or `None` when none can.
    /// Every step of `density` is monotone or bounded on these intervals, so the answer is
    /// conservative: density is exactly 0 outside it.
    fn reach(
        &self,
        y_lo: f32,
        y_hi: f32,
        noise: Interval,
        turb: Interval,
    ) -> Option<(Interval, Interval, f32, f32)> {
        let noise_max = noise.hi;
        // Density needs height ≥ 0 before the turbulence (world.y ≥ bottom − noise·radius).
        let y_min = self.bottom.y - noise_max * self.radius;
        let height = Interval::new(
            (y_lo - self.bottom.y + noise.lo * self.radius).max(0.0),
            y_hi - self.bottom.y + noise_max * self.radius,
        );
        if height.hi < 0.0 || height.lo > height.hi {
            return None;
        }
        let h1 = Interval::new(
            (height.lo - self.turb_start).max(0.0),
            (height.hi - self.turb_start).max(0.0),
        );
        // t_ease grows with the height.
        let t_ease = Interval::new(self.t_ease(h1.lo), self.t_ease(h1.hi.min(1e6)));
        let weight = t_ease * WEIGHT_EASE + WEIGHT_BASE;
        let turb_amount = (turb + -TURB_OFFSET) * weight;
        let path_turb = turb * weight;
        // Above the top there is no smoke: height + 0.1·turb_amount > end.
        let h2 = h1 + turb_amount * HEIGHT_TURB;
        if h2.lo > self.end_d_ramp {
            return None;
        }
        let y_max =
            self.bottom.y + self.turb_start + self.end_d_ramp - HEIGHT_TURB * turb_amount.lo;
        // The column's radius grows with the height, up to `radius`.
        let widening = ease(
            h2.hi.min(self.end_d_ramp) / (WIDENING_LENGTH * self.end_d_ramp),
            0.5,
            0.5,
        );
        let r = (0.5 + 0.5 * widening) * self.radius;
        let ease_factor = t_ease * HELIX_EASE + 1.0;
        let hel_x = Interval::point(self.cos_theta2)
            * (path_turb + 1.0)
            * Interval::new(1.0 - HELIX_X_WOBBLE, 1.0 + HELIX_X_WOBBLE)
            * ease_factor
            + path_turb * self.big_radius;
        let hel_z = Interval::point(self.sin_theta2)
            * (path_turb + 1.0)
            * Interval::new(1.0 - HELIX_Z_WOBBLE, 1.0 + HELIX_Z_WOBBLE)
            * ease_factor
            + path_turb * HELIX_Z_TURB;
        let shift = turb_amount * self.big_radius;
        // Density needs |world.x + hel_x − (bottom.x − shift)| ≤ r, likewise for z.
        let x = Interval::new(-r, r) + -(hel_x + shift) + self.bottom.x;
        let z = Interval::new(-r, r) + -(hel_z + -(shift * CENTER_Z_TURB)) + self.bottom.z;
        Some((x, z, y_min, y_max))
    }
}

impl SmokeColumn {
    /// The density of the (virtual) straight column: the chapter's `smoke_stream`.
    #[inline]
    fn column_density(&self, pnt: Vec3, pnt_world: Vec3) -> f32 {
        let noise = self.turbulence.lattice().fast_noise(pnt);
        self.column_from(noise, || self.turbulence.fast(pnt), pnt_world)
    }

    /// `smoke_stream` at `pnt_world` from the noise and (when it gets that far) the
    /// turbulence at its noise point.
    #[inline]
    fn column_from(&self, noise: f32, turbulence: impl FnOnce() -> f32, pnt_world: Vec3) -> f32 {
        let mut height = pnt_world.y - self.bottom.y + noise * self.radius;
        // No smoke below the bottom of the column.
        if height < 0.0 {
            return 0.0;
        }
        height = (height - self.turb_start).max(0.0);
        let t_ease = self.t_ease(height);
        // The amount of turbulence to add in.
        let fast_turb = turbulence();
        let weight = WEIGHT_BASE + WEIGHT_EASE * t_ease;
        let mut turb_amount = (fast_turb - TURB_OFFSET) * weight;
        let path_turb = fast_turb * weight;
        // Turbulence added to the height; above the top there is no smoke.
        height += HEIGHT_TURB * turb_amount;
        if height > self.end_d_ramp {
            return 0.0;
        }
        // The column widens as the smoke rises.
        let rad_sq2 = if height <= 0.0 {
            self.rad_sq * 0.25
        } else {
            let r = (0.5 + 0.5 * ease(height / (WIDENING_LENGTH * self.end_d_ramp), 0.5, 0.5))
                * self.radius;
            r * r
        };
        // The helical path of the unperturbed flow, perturbed by turbulence.
        let angle = (pnt_world.y - self.rise) * std::f32::consts::TAU;
        let ease_factor = 1.0 + t_ease * HELIX_EASE;
        let hel_x = self.cos_theta2
            * (1.0 + path_turb)
            * (1.0 + angle.cos() * HELIX_X_WOBBLE)
            * ease_factor
            + self.big_radius * path_turb;
        let hel_z = self.sin_theta2
            * (1.0 + path_turb)
            * (1.0 + angle.sin() * HELIX_Z_WOBBLE)
            * ease_factor
            + HELIX_Z_TURB * path_turb;
        let direction_x = pnt_world.x + hel_x;
        let direction_z = pnt_world.z + hel_z;
        // The centre moves with the turbulence of the moved point.
        turb_amount *= self.big_radius;
        let center_x = self.bottom.x - turb_amount;
        let center_z = self.bottom.z + CENTER_Z_TURB * turb_amount;
        // Radial falloff of the density with the squared distance from the centre.
        let (dx, dz) = (center_x - direction_x, center_z - direction_z);
        let dist_sq = dx * dx + dz * dz;
        if dist_sq > rad_sq2 {
            return 0.0;
        }
        let density = (1.0 - dist_sq / rad_sq2 + fast_turb * DENSITY_TURB) * self.density_scale;
        density * self.height_ramp(height)
    }

    /// The virtual column's culling ([`Vdf::may_be_nonzero`] of the straight column).
    fn column_may_be_nonzero(&self, noise_region: &Aabb, region: &Aabb) -> bool {
        let (nl, nh) = self
            .turbulence
            .lattice()
            .range_over(noise_region.min, noise_region.max);
        let (tl, th) = self
            .turbulence
            .range_over(noise_region.min, noise_region.max);
        match self.reach(
            region.min.y,
            region.max.y,
            Interval::new(nl, nh),
            Interval::new(tl, th),
        ) {
            None => false,
            Some((x, z, y_min, y_max)) => {
                region.max.y >= y_min
                    && region.min.y <= y_max
                    && region.max.x >= x.lo
                    && region.min.x <= x.hi
                    && region.max.z >= z.lo
                    && region.min.z <= z.hi
            }
        }
    }

    /// Culling along the path: for each stretch whose ball the region meets and that can be
    /// the foot of its points (their offset from the foot is perpendicular to the curve),
    /// the box of the virtual column the region's points can map to through that stretch
    /// (its arc lengths, and offsets in its frame give or take the region's and the piece's
    /// sizes and the frame's turn), tested as the straight column tests a region.
    fn along_may_be_nonzero(&self, along: &Along, noise_region: &Aabb, region: &Aabb) -> bool {
        let c = region.center();
        let h = 0.5 * region.size().length();
        // pnt = world · scale + T, and T is the same for the virtual point.
        let t = noise_region.center() - c * along.scale;
        along.stretches.iter().any(|st| {
            let to_c = c - st.centre;
            let dist = to_c.length();
            if dist > st.rho + st.reach + h {
                return false;
            }
            let slack = (h + st.rho + (dist + h + st.rho) * st.turn) * 1.01 + 1e-6;
            // The offset from the foot is perpendicular to the curve there.
            if to_c.dot(st.tangent).abs() > slack {
                return false;
            }
            let (u, v) = (to_c.dot(st.normal), to_c.dot(st.binormal));
            let virtual_region = Aabb::new(
                self.bottom + Vec3::new(u - slack, st.a, v - slack),
                self.bottom + Vec3::new(u + slack, st.b, v + slack),
            );
            let (lo, hi) = (
                virtual_region.min * along.scale + t,
                virtual_region.max * along.scale + t,
            );
            self.column_may_be_nonzero(&Aabb::new(lo.min(hi), lo.max(hi)), &virtual_region)
        })
    }
}

impl Vdf for SmokeColumn {
    /// Without a path: the block's noise and turbulence as tensor products, then the
    /// column voxel by voxel (the per-point values, bit for bit). Along a path each voxel
    /// has its own virtual point: voxel by voxel.
    fn densities(&self, block: &VoxelBlock, out: &mut [f32]) {
        let axes = match (&self.along, block.axes()) {
            (None, Some(axes)) => axes,
            _ => return densities_by_point(self, block, out),
        };
        let mut noise = [0.0f32; BLOCK_VOXELS];
        let mut turb = [0.0f32; BLOCK_VOXELS];
        self.turbulence
            .lattice()
            .block(axes.noise(0), axes.noise(1), axes.noise(2), &mut noise);
        turbulence_block(&self.turbulence, &axes, &mut turb);
        axes.for_each(|i, w, _, inside| {
            out[i] = if inside {
                self.column_from(noise[i], || turb[i], w)
            } else {
                0.0
            };
        });
    }

    #[inline]
    fn density(&self, pnt: Vec3, pnt_world: Vec3) -> f32 {
        match &self.along {
            None => self.column_density(pnt, pnt_world),
            Some(along) => {
                let k = along.curve.coordinates(pnt_world);
                let v = self.bottom + Vec3::new(k.u, k.s, k.v);
                self.column_density(pnt + (v - pnt_world) * along.scale, v)
            }
        }
    }

    /// Along a path the virtual column's flow is turned into the frame at the point's foot:
    /// its rise runs along the curve.
    fn velocity(&self, pnt_world: Vec3, flow: Vec3) -> Vec3 {
        match &self.along {
            None => flow,
            Some(along) => {
                let k = along.curve.coordinates(pnt_world);
                let (_, t, n, b) = along.curve.frame_at(k.s);
                n * flow.x + t * flow.y + b * flow.z
            }
        }
    }

    fn support(&self) -> Aabb {
        match &self.along {
            None => self.support,
            Some(along) => along.support,
        }
    }

    /// Heights bound the column's swirl and width: the region may hold smoke only where
    /// `reach` over its heights overlaps it (in the virtual column's frame along a path).
    fn may_be_nonzero(&self, noise_region: &Aabb, region: &Aabb) -> bool {
        match &self.along {
            None => self.column_may_be_nonzero(noise_region, region),
            Some(along) => self.along_may_be_nonzero(along, noise_region, region),
        }
    }
}

/// A closed interval of reals, for the conservative support computation.
#[derive(Clone, Copy, Debug)]
struct Interval {
    lo: f32,
    hi: f32,
}

impl Interval {
    fn new(lo: f32, hi: f32) -> Self {
        Self { lo, hi }
    }

    fn point(v: f32) -> Self {
        Self::new(v, v)
    }
}

impl std::ops::Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval::new(self.lo + o.lo, self.hi + o.hi)
    }
}

impl std::ops::Add<f32> for Interval {
    type Output = Interval;
    fn add(self, o: f32) -> Interval {
        Interval::new(self.lo + o, self.hi + o)
    }
}

impl std::ops::Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval::new(-self.hi, -self.lo)
    }
}

impl std::ops::Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        let c = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        Interval::new(
            c.iter().copied().fold(f32::INFINITY, f32::min),
            c.iter().copied().fold(f32::NEG_INFINITY, f32::max),
        )
    }
}

impl std::ops::Mul<f32> for Interval {
    type Output = Interval;
    fn mul(self, o: f32) -> Interval {
        self * Interval::point(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;
    use crate::noise::{NoiseLattice, turbulence};

    const PIXEL: f32 = 1.0 / 128.0;

    fn column(params: &SmokeColumnParams) -> SmokeColumn {
        SmokeColumn::new(
            params,
            Turbulence::new(NoiseLattice::ebert(), PIXEL),
            Vec3::splat(4.0),
        )
    }

    /// Parent's ease, written out again in f64 from its definition.
    fn ease64(t: f64, k1: f64, k2: f64) -> f64 {
        use std::f64::consts::PI;
        let f = k1 * 2.0 / PI + k2 - k1 + (1.0 - k2) * 2.0 / PI;
        let s = if t < k1 {
            k1 * (2.0 / PI) * ((t / k1 * PI / 2.0 - PI / 2.0).sin() + 1.0)
        } else if t < k2 {
            2.0 * k1 / PI + t - k1
        } else {
            2.0 * k1 / PI + k2 - k1
                + (1.0 - k2) * (2.0 / PI) * ((t - k2) / (1.0 - k2) * PI / 2.0).sin()
        };
        s / f
    }

    /// `smoke_stream` transcribed from the listing in f64, with Table 7.2's values.
    fn reference(pnt: Vec3, w: Vec3) -> f64 {
        use std::f64::consts::PI;
        let l = NoiseLattice::ebert();
        let parms = [0.0, 0.93, 1.6, 0.175, 0.685, 0.0, -0.88, 2.0, 0.04, 0.08];
        let (radius, big_radius) = (parms[8], parms[9]);
        let (st_d_ramp, end_d_ramp) = (parms[5], parms[2]);
        let theta = 45.0 * PI / 180.0;
        let (cos2, sin2) = (0.01 * theta.cos(), 0.0075 * theta.sin());
        let (wx, wy, wz) = (w.x as f64, w.y as f64, w.z as f64);
        let mut height = wy - parms[6] + l.noise(pnt) as f64 * radius;
        if height < 0.0 {
            return 0.0;
        }
        height -= parms[3];
        if height < 0.0 {
            height = 0.0;
        }
        let mut t_ease = height / parms[4];
        if t_ease > 1.0 {
            t_ease = t_ease.trunc() + ease64(t_ease - t_ease.trunc(), 0.001, 0.999);
            if t_ease > 2.5 {
                t_ease = 2.5;
            }
        } else {
            t_ease = ease64(t_ease, 0.5, 0.999);
        }
        let fast_turb = turbulence(&l, pnt, PIXEL) as f64;
        let mut turb_amount = (fast_turb - 0.875) * (0.2 + 0.8 * t_ease);
        let path_turb = fast_turb * (0.2 + 0.8 * t_ease);
        height += 0.1 * turb_amount;
        if height > end_d_ramp {
            return 0.0;
        }
        let rad_sq2 = if height <= 0.0 {
            radius * radius * 0.25
        } else {
            let r = (0.5 + 0.5 * ease64(height / (1.75 * end_d_ramp), 0.5, 0.5)) * radius;
            r * r
        };
        let hx =
            cos2 * (1.0 + path_turb) * (1.0 + (wy * PI * 2.0).cos() * 0.11) * (1.0 + t_ease * 0.1)
                + big_radius * path_turb;
        let hz =
            sin2 * (1.0 + path_turb) * (1.0 + (wy * PI * 2.0).sin() * 0.085) * (1.0 + t_ease * 0.1)
                + 0.03 * path_turb;
        turb_amount *= big_radius;
        let (cx, cz) = (-turb_amount, 0.75 * turb_amount);
        let (dx, dz) = (cx - (wx + hx), cz - (wz + hz));
        let dist_sq = dx * dx + dz * dz;
        if dist_sq > rad_sq2 {
            return 0.0;
        }
        let mut density = (1.0 - dist_sq / rad_sq2 + fast_turb * 0.05) * parms[1];
        if height > st_d_ramp {
            density *= 1.0 - ease64((height - st_d_ramp) / (end_d_ramp - st_d_ramp), 0.5, 0.5);
        }
        density
    }

    fn space(w: Vec3) -> Vec3 {
        w * 4.0 + Vec3::new(10.0, 10.0, 10.0)
    }

    #[test]
    fn values_match_the_listing() {
        let c = column(&SmokeColumnParams::default());
        // Points on a lattice through the column; enough of them carry smoke.
        let mut nonzero = 0;
        for iy in 0..40 {
            for ix in -6..=6 {
                for iz in -3..=3 {
                    let w = Vec3::new(
                        ix as f32 * 0.03 - 0.1,
                        -0.9 + iy as f32 * 0.05,
                        iz as f32 * 0.03,
                    );
                    let want = reference(space(w), w);
                    let got = c.density(space(w), w) as f64;
                    // Near the listing's hard thresholds f32 and f64 may fall on either side.
                    if (got - want).abs() > 1e-4 {
                        let near_edge = (got == 0.0) != (want == 0.0);
                        assert!(near_edge && got.max(want) < 0.05, "{w}: {got} vs {want}");
                    }
                    if want > 0.0 {
                        nonzero += 1;
                    }
                }
            }
        }
        assert!(nonzero > 50, "only {nonzero} points with smoke");
    }

    #[test]
    fn zero_outside_support() {
        let c = column(&SmokeColumnParams::default());
        let s = c.support();
        assert!(s.is_finite() && !s.is_empty());
        assert!(s.min.y < -0.88 && s.max.y > 0.9 && s.max.y < 1.2, "{s:?}");
        let mut rng = Drand48::seeded(21);
        for _ in 0..100_000 {
            let mut r = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f64() as f32;
            let w = Vec3::new(r(-1.5, 1.5), r(-1.5, 1.5), r(-1.5, 1.5));
            if !s.contains(w) {
                assert_eq!(c.density(space(w), w), 0.0, "{w}");
            }
        }
    }

    #[test]
    fn smooth_at_the_bottom_turbulent_above_and_fading_at_the_top() {
        let c = column(&SmokeColumnParams::default());
        let s = c.support();
        // Per height slice: mean density, and how many points have smoke.
        let slice = |y: f32| {
            let (mut sum, mut count) = (0.0f64, 0);
            for i in 0..80 {
                for k in 0..80 {
                    let x = s.min.x + (s.max.x - s.min.x) * (i as f32 + 0.5) / 80.0;
                    let z = s.min.z + (s.max.z - s.min.z) * (k as f32 + 0.5) / 80.0;
                    let w = Vec3::new(x, y, z);
                    let d = c.density(space(w), w) as f64;
                    sum += d;
                    count += (d > 0.0) as usize;
                }
            }
            (sum, count)
        };
        let heights = [0.2f32, 0.45, 0.7, 0.85];
        let sums: Vec<f64> = heights.iter().map(|&y| slice(y).0).collect();
        for pair in sums.windows(2) {
            assert!(
                pair[1] < pair[0],
                "slice sums not decreasing towards the top: {sums:?}"
            );
        }
        assert_eq!(slice(s.max.y + 0.01).0, 0.0);
        // The ramp with height is monotone from 1 to 0.
        let mut last = 1.0;
        for i in 0..=160 {
            let r = c.height_ramp(i as f32 * 0.01);
            assert!(r <= last);
            last = r;
        }
        assert_eq!(c.height_ramp(1.6), 0.0);
        // The eased turbulence grows with height up to its cap.
        let mut last = 0.0;
        for i in 0..=400 {
            let t = c.t_ease(i as f32 * 0.01);
            assert!(t >= last && t <= 2.5);
            last = t;
        }
        assert_eq!(c.t_ease(100.0), 2.5);
    }

    #[test]
    fn regions_without_smoke_are_recognised() {
        let c = column(&SmokeColumnParams::default());
        let s = c.support();
        let mut rng = Drand48::seeded(5);
        let mut culled = 0;
        for _ in 0..3000 {
            let mut r = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f64() as f32;
            let lo = Vec3::new(
                r(s.min.x, s.max.x),
                r(s.min.y, s.max.y),
                r(s.min.z, s.max.z),
            );
            let region = Aabb::new(lo, lo + Vec3::splat(0.064));
            if c.may_be_nonzero(&Aabb::new(space(region.min), space(region.max)), &region) {
                continue;
            }
            culled += 1;
            for _ in 0..20 {
                let w = Vec3::new(
                    r(region.min.x, region.max.x),
                    r(region.min.y, region.max.y),
                    r(region.min.z, region.max.z),
                );
                assert_eq!(c.density(space(w), w), 0.0, "{w} in a culled region");
            }
        }
        assert!(culled > 1000, "only {culled} of 3000 regions culled");
    }

    #[test]
    fn validation() {
        assert!(SmokeColumnParams::default().validate().is_ok());
        let bad = SmokeColumnParams {
            radius: -1.0,
            ..SmokeColumnParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "radius");
        let bad = SmokeColumnParams {
            ramp_start_height: 2.0,
            ..SmokeColumnParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "ramp_start_height");
    }
}
