//! What makes a gas glow and colours it in the march: the emission of its `temperature`
//! (blackbody, as Cycles' Principled Volume emits it: [`crate::blackbody`]) and the
//! scattering colour of its `color` grid.
//!
//! Per step of length Δt with extinction σt, the emission adds `T · E · (1 − e^{−σt Δt}) /
//! σt` (`T · E · Δt` where σt Δt is tiny), E the radiance emitted per unit length: the exact
//! integral over a step of constant density and emission, so it does not depend on the step,
//! and E is not scaled by the density (Cycles' rule). The colour c multiplies the albedo
//! channel by channel; the extinction stays grey, the rest is absorbed. Emission is not
//! seen by shadow rays or shadow tables, as in Cycles.

use glam::Vec3;

use crate::grid::{BoxSampler, Grid};

/// The glow of a scene: the temperature (kelvin) and the colour, each on a grid, and the
/// Blackbody Intensity the temperature emits with.
#[derive(Clone, Debug)]
pub struct Glow {
    /// Temperature in kelvin, Y-up world placement.
    pub temperature: Option<Grid>,
    /// Cycles' Blackbody Intensity.
    pub intensity: f32,
    /// The scattering colour, one grid per channel (red, green, blue).
    pub color: Option<[Grid; 3]>,
}

impl Glow {
    /// True when the glow adds nothing (no temperature that emits, no colour).
    pub fn is_empty(&self) -> bool {
        (self.temperature.is_none() || self.intensity <= 0.0) && self.color.is_none()
    }

    /// A sampler of this glow (one per thread).
    pub fn sampler(&self) -> GlowSampler<'_> {
        GlowSampler {
            temperature: self
                .temperature
                .as_ref()
                .filter(|_| self.intensity > 0.0)
                .map(|g| BoxSampler::new(&g.tree, &g.transform)),
            intensity: self.intensity,
            color: self.color.as_ref().map(|[r, g, b]| {
                [
                    BoxSampler::new(&r.tree, &r.transform),
                    BoxSampler::new(&g.tree, &g.transform),
                    BoxSampler::new(&b.tree, &b.transform),
                ]
            }),
        }
    }
}

/// Samples a [`Glow`] at world points.
pub struct GlowSampler<'a> {
    temperature: Option<BoxSampler<'a>>,
    intensity: f32,
    color: Option<[BoxSampler<'a>; 3]>,
}

impl GlowSampler<'_> {
    /// The radiance emitted per unit length at world point `p` (0 where the temperature
    /// is): the blackbody of each of the eight voxels around `p`, weighed trilinearly —
    /// the expectation of Cycles 5.0's stochastic lookup of the temperature, which picks one
    /// voxel with its trilinear weight and takes its blackbody. (Blackbody of the
    /// interpolated temperature is what Cycles 4.2 does; by Jensen's inequality it is the
    /// dimmer where the temperature varies from voxel to voxel: `docs/emission.md`.)
    #[inline]
    pub fn emission(&mut self, p: Vec3) -> Vec3 {
        let Some(t) = &mut self.temperature else {
            return Vec3::ZERO;
        };
        let (corners, f) = t.cell_index(t.to_index(p));
        if corners.iter().all(|&k| k <= 0.0) {
            return Vec3::ZERO;
        }
        let w = crate::grid::trilinear_weights(f);
        let mut sum = Vec3::ZERO;
        for (k, w) in corners.iter().zip(w) {
            if *k > 0.0 && w > 0.0 {
                sum += crate::blackbody::radiance(*k, self.intensity) * w;
            }
        }
        sum
    }

    /// True when the glow emits.
    #[inline]
    pub fn emits(&self) -> bool {
        self.temperature.is_some()
    }

    /// The scattering colour at world point `p` (white without a colour grid).
    #[inline]
    pub fn color(&mut self, p: Vec3) -> Vec3 {
        match &mut self.color {
            Some([r, g, b]) => Vec3::new(r.sample_world(p), g.sample_world(p), b.sample_world(p)),
            None => Vec3::ONE,
        }
    }
}
