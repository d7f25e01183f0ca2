//! Colour solid spaces: the `[color]` section, a colour ramp over space ("solid color
//! textures": the chapter's solid spaces carry colour as well as geometry), indexed by the
//! gas's turbulence, its height or its density.
//!
//! | key | default | unit | meaning |
//! |---|---|---|---|
//! | `index` | `"turbulence"` | – | what indexes the ramp: `turbulence` (of the gas's noise point), `height` (world y) or `density` (the model's ρ) |
//! | `from` | 0.5 | the index's | index value at which the ramp is `low` |
//! | `to` | 1.5 | the index's | index value at which it is `high` |
//! | `low` | `[0.55, 0.62, 0.8]` | linear RGB, 0–1 | colour at `from` and below |
//! | `high` | `[0.95, 0.9, 0.8]` | linear RGB, 0–1 | colour at `to` and above |
//!
//! Between them the ramp is `low + (high − low) · ease(t, 0.3, 0.7)`, `t = (x − from) /
//! (to − from)` clamped to 0–1 (the chapter's `ease`); `from` may be above `to` (a falling
//! ramp). The colour is the gas's scattering colour per voxel: the marcher's albedo times
//! the colour, channel by channel, as Cycles' Principled Volume's *Color Attribute* scales
//! its Color (`../shared/reference/blender-volumes.md`): the extinction does not change, the
//! rest of it is absorbed. The bake writes it as the Vec3s grid `color` on the density's
//! active voxels, evaluated through the same moving noise space and evolving turbulence as
//! the density, so it moves with the gas.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::noise::Turbulence;
use crate::noise_space::NoiseSpace;
use crate::params::{Key, Range, Type, key};
use crate::shaping::ease;
use crate::vdf::{ParamError, check_keys};

/// What indexes a colour ramp.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorIndex {
    /// The turbulence at the gas's noise point.
    #[default]
    Turbulence,
    /// The world height (y).
    Height,
    /// The model's density ρ.
    Density,
}

/// Parameters of the `[color]` section; see the module's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ColorParams {
    /// What indexes the ramp.
    pub index: ColorIndex,
    /// Index value of `low`.
    pub from: f32,
    /// Index value of `high`.
    pub to: f32,
    /// Colour at `from`.
    pub low: [f32; 3],
    /// Colour at `to`.
    pub high: [f32; 3],
}

impl Default for ColorParams {
    fn default() -> Self {
        Self {
            index: ColorIndex::Turbulence,
            from: 0.5,
            to: 1.5,
            low: [0.55, 0.62, 0.8],
            high: [0.95, 0.9, 0.8],
        }
    }
}

impl ColorParams {
    /// The parameter table.
    pub const KEYS: &'static [Key] = &[
        key(
            "index",
            Type::Choice(&["turbulence", "height", "density"]),
            Range::Finite,
            "",
            "what indexes the ramp: the gas's turbulence, the world height or the model's density",
        ),
        key(
            "from",
            Type::Float,
            Range::Within(crate::limits::MAX_WORLD_COORDINATE as f64),
            "",
            "index value at which the ramp is `low`",
        ),
        key(
            "to",
            Type::Float,
            Range::Within(crate::limits::MAX_WORLD_COORDINATE as f64),
            "",
            "index value at which the ramp is `high`",
        ),
        key(
            "low",
            Type::Color,
            Range::Between(0.0, 1.0),
            "linear RGB",
            "scattering colour at `from` and below",
        ),
        key(
            "high",
            Type::Color,
            Range::Between(0.0, 1.0),
            "linear RGB",
            "scattering colour at `to` and above",
        ),
    ];

    /// Checks every key's range; `from` and `to` must differ.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_keys(self, Self::KEYS)?;
        if self.from == self.to {
            return Err(ParamError::new(
                "to",
                format!("expected a value other than `from` ({})", self.from),
            ));
        }
        Ok(())
    }

    /// The ramp's colour at index value `x`.
    pub fn ramp(&self, x: f32) -> Vec3 {
        let t = ((x - self.from) / (self.to - self.from)).clamp(0.0, 1.0);
        let (lo, hi) = (Vec3::from(self.low), Vec3::from(self.high));
        lo + (hi - lo) * ease(t, 0.3, 0.7)
    }
}

/// A colour solid space placed like its gas: the ramp, the gas's turbulence and noise space.
pub struct ColorSpace {
    params: ColorParams,
    turbulence: Turbulence,
    space: NoiseSpace,
}

impl ColorSpace {
    /// The colour space of `params` over the gas's `turbulence` and noise `space` (both
    /// moved to the frame's time).
    pub fn new(params: &ColorParams, turbulence: Turbulence, space: NoiseSpace) -> Self {
        Self {
            params: params.clone(),
            turbulence,
            space,
        }
    }

    /// The colours of a leaf of 8³ voxels of `voxel_size` at index `origin` (Y-up world
    /// placement, voxel centres at `index · voxel_size`), the model's densities `density`
    /// (the leaf's order: x slowest, z fastest), into `out`: [`color`](Self::color) value for
    /// value, the turbulence of the whole leaf at once with the block kernel the bake uses.
    pub fn leaf_colors(
        &self,
        origin: glam::IVec3,
        voxel_size: f64,
        density: &[f32; crate::grid::LEAF_SIZE],
        out: &mut [Vec3; crate::grid::LEAF_SIZE],
    ) {
        let block = crate::vdf::VoxelBlock {
            lo: origin,
            hi: origin + glam::IVec3::splat(crate::grid::LEAF_DIM - 1),
            voxel_size,
            space: &self.space,
            bounds: &crate::aabb::Aabb::EVERYWHERE,
        };
        let Some(axes) = block.axes() else {
            for (i, (o, w)) in out.iter_mut().zip(block.points()).enumerate() {
                *o = self.color(w, density[i]);
            }
            return;
        };
        let mut turb = [0.0f32; crate::grid::LEAF_SIZE];
        if self.params.index == ColorIndex::Turbulence {
            self.turbulence
                .block(axes.noise(0), axes.noise(1), axes.noise(2), &mut turb);
        }
        axes.for_each(|i, w, _, _| {
            let x = match self.params.index {
                ColorIndex::Turbulence => turb[i],
                ColorIndex::Height => w.y,
                ColorIndex::Density => density[i],
            };
            out[i] = self.params.ramp(x);
        });
    }

    /// The colour at world point `w`, where the model's density is `density`.
    pub fn color(&self, w: Vec3, density: f32) -> Vec3 {
        let x = match self.params.index {
            ColorIndex::Turbulence => self.turbulence.fast(self.space.to_noise(w)),
            ColorIndex::Height => w.y,
            ColorIndex::Density => density,
        };
        self.params.ramp(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_runs_from_low_to_high_either_way() {
        let mut p = ColorParams::default();
        assert_eq!(p.ramp(-5.0), Vec3::from(p.low));
        assert_eq!(p.ramp(5.0), Vec3::from(p.high));
        let (lo, hi) = (Vec3::from(p.low), Vec3::from(p.high));
        let mid = p.ramp(1.0);
        assert!(mid.cmpge(lo.min(hi)).all() && mid.cmple(lo.max(hi)).all());
        assert!(mid != lo && mid != hi);
        (p.from, p.to) = (p.to, p.from);
        assert_eq!(p.ramp(-5.0), Vec3::from(p.high));
        assert!(p.validate().is_ok());
        p.to = p.from;
        assert_eq!(p.validate().unwrap_err().key, "to");
    }

    /// A leaf's colours at once are the point-by-point colours, bit for bit, for every
    /// index and a leaf anywhere.
    #[test]
    fn a_leaf_at_once_is_the_points_one_by_one() {
        use crate::grid::{LEAF_DIM, LEAF_SIZE};
        for index in [
            ColorIndex::Turbulence,
            ColorIndex::Height,
            ColorIndex::Density,
        ] {
            let p = ColorParams {
                index,
                from: 0.2,
                to: 1.7,
                ..ColorParams::default()
            };
            let space = NoiseSpace {
                scale: Vec3::new(3.0, 1.5, 2.5),
                translation: Vec3::new(7.0, 2.0, 5.0),
            };
            let s = ColorSpace::new(&p, Turbulence::ebert(0.01), space);
            let origin = glam::IVec3::new(-16, 8, 24);
            let mut density = [0.0f32; LEAF_SIZE];
            for (i, d) in density.iter_mut().enumerate() {
                *d = (i as f32 * 0.37).sin().abs() * 2.0;
            }
            let mut out = [Vec3::ZERO; LEAF_SIZE];
            s.leaf_colors(origin, 0.05, &density, &mut out);
            for (i, c) in out.iter().enumerate() {
                let ijk = origin
                    + glam::IVec3::new(i as i32 / 64, i as i32 / 8 % LEAF_DIM, i as i32 % LEAF_DIM);
                let w = crate::grid::voxel_center(ijk, 0.05);
                assert_eq!(*c, s.color(w, density[i]), "{index:?} {ijk}");
            }
        }
    }

    #[test]
    fn the_colour_follows_its_index() {
        let height = ColorParams {
            index: ColorIndex::Height,
            from: 0.0,
            to: 1.0,
            ..ColorParams::default()
        };
        let s = ColorSpace::new(&height, Turbulence::ebert(0.01), NoiseSpace::default());
        assert_eq!(
            s.color(Vec3::new(0.0, 2.0, 0.0), 0.0),
            Vec3::from(height.high)
        );
        let density = ColorParams {
            index: ColorIndex::Density,
            ..height
        };
        let s = ColorSpace::new(&density, Turbulence::ebert(0.01), NoiseSpace::default());
        assert_eq!(
            s.color(Vec3::new(0.0, 2.0, 0.0), 0.0),
            Vec3::from(density.low)
        );
    }
}
