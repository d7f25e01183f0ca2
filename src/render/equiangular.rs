//! Equiangular sampling of point lights along a camera ray (Kulla & Fajardo 2012,
//! "Importance Sampling Techniques for Path Tracing in Participating Media"), combined with
//! the march's own samples by multiple importance sampling (the power heuristic).
//!
//! A lamp's light along a ray falls as `1/(h² + (t − Δ)²)`, `h` the ray's distance from the
//! lamp and `Δ` the parameter nearest it. The march samples a point jittered in each step,
//! so where a ray passes close to a lamp inside dense gas one step holds a spike that its
//! one sample hits or misses: the render is noisy and converges slowly with the step. An
//! equiangular sample is drawn with density `h / ((θ_b − θ_a)(h² + (t − Δ)²))`, uniform in
//! the angle seen from the lamp, which cancels the spike. Each of the two estimates of a
//! lamp's single scattering is weighed by its density squared over the sum of both squared
//! (Veach's power heuristic; the march's density at `t` is one over the step holding `t`),
//! so together they are the integral, and each is used where it is good: equiangular
//! beside the lamp, the march far from it. A lamp is sampled so only on rays that pass it
//! within a quarter step: farther, the march's one jittered sample a step is stratified
//! and less noisy than one equiangular sample a ray, and the balance heuristic gave the
//! equiangular sample too much of the light there (measured on seeded lamps in puffs,
//! `tests/equiangular.rs`). Most of those renders' noise was the roulette's, which
//! `Marcher::lamp_boost` mends.

use glam::Vec3;

use super::rng::Rng;
use crate::light::{Light, LightShape};

/// Point lights of a ray that get an equiangular sample (the first ones of the list; the
/// march alone samples any beyond, as it does every sun): a fixed bound keeps a ray's state
/// on the stack.
pub(super) const MAX_LAMPS: usize = 8;

/// A lamp is sampled equiangularly on rays that pass it within this many march steps.
pub(super) const RESOLVED_STEPS: f32 = 0.25;

/// One lamp's equiangular sample on one ray.
#[derive(Clone, Copy, Debug)]
pub(super) struct Equiangular {
    /// The light's index in the scene's list.
    pub(super) light: usize,
    /// The ray parameter nearest the lamp.
    delta: f32,
    /// The ray's distance from the lamp (at least a tiny fraction of the range).
    h: f32,
    /// The angles of the range's ends seen from the lamp.
    theta_a: f32,
    theta_b: f32,
    /// The sample: its ray parameter.
    pub(super) t: f32,
    /// Whether the sample is used: only where the ray passes the lamp closer than the
    /// march can resolve (see [`LampSamples::draw`]); the lamp's place along the ray serves
    /// either way.
    pub(super) sampled: bool,
}

impl Equiangular {
    /// The sample of the point light `light` (index `index`) on the ray `o + t·d` (unit `d`)
    /// over `t ∈ [t_a, t_b]`, drawn with `rng` and used where the ray passes the lamp
    /// within `max_h`; `None` for a sun or an empty range.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn draw(
        index: usize,
        light: &Light,
        o: Vec3,
        d: Vec3,
        t_a: f32,
        t_b: f32,
        max_h: f32,
        rng: &mut Rng,
    ) -> Option<Equiangular> {
        let LightShape::Point { position } = light.shape else {
            return None;
        };
        if t_b.partial_cmp(&t_a) != Some(std::cmp::Ordering::Greater)
            || !t_a.is_finite()
            || !t_b.is_finite()
        {
            return None;
        }
        let delta = (position - o).dot(d);
        // A lamp on the ray itself: a tiny distance keeps the density finite (its spike is
        // then as narrow as floats allow).
        let h = (o + d * delta - position)
            .length()
            .max((t_b - t_a) * 1e-6)
            .max(f32::MIN_POSITIVE);
        let theta_a = ((t_a - delta) / h).atan();
        let theta_b = ((t_b - delta) / h).atan();
        if theta_b.partial_cmp(&theta_a) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let theta = theta_a + rng.next_f32() * (theta_b - theta_a);
        let t = (delta + h * theta.tan()).clamp(t_a, t_b);
        Some(Equiangular {
            light: index,
            delta,
            h,
            theta_a,
            theta_b,
            t,
            sampled: h <= max_h,
        })
    }

    /// The squared distance from the lamp to the nearest point of the ray at or after `t`.
    #[inline]
    pub(super) fn distance2_ahead(&self, t: f32) -> f32 {
        let x = (t - self.delta).max(0.0);
        self.h * self.h + x * x
    }

    /// The density with which this lamp's samples are drawn, at ray parameter `t` (within
    /// the range).
    #[inline]
    pub(super) fn pdf(&self, t: f32) -> f32 {
        let x = t - self.delta;
        self.h / ((self.theta_b - self.theta_a) * (self.h * self.h + x * x))
    }
}

/// The equiangular samples of a ray's lamps, at most [`MAX_LAMPS`].
#[derive(Clone, Copy, Debug)]
pub(super) struct LampSamples {
    samples: [Option<Equiangular>; MAX_LAMPS],
}

impl LampSamples {
    /// One sample per point light among the first [`MAX_LAMPS`] of `lights` on the ray
    /// `o + t·d` over `[t_a, t_b]`, drawn with `rng`, used where the ray passes the lamp
    /// within [`RESOLVED_STEPS`] of the march's `step`: farther, one jittered sample a
    /// step resolves the lamp's spike, and its stratified samples are less noisy than
    /// one equiangular sample a ray (measured on seeded lamps in puffs).
    pub(super) fn draw(
        lights: &[Light],
        o: Vec3,
        d: Vec3,
        t_a: f32,
        t_b: f32,
        step: f32,
        rng: &mut Rng,
    ) -> Self {
        let mut samples = [None; MAX_LAMPS];
        for (i, (slot, light)) in samples.iter_mut().zip(lights).enumerate() {
            *slot = Equiangular::draw(i, light, o, d, t_a, t_b, RESOLVED_STEPS * step, rng);
        }
        Self { samples }
    }

    /// None (a ray that meets no gas, or equiangular sampling off).
    pub(super) fn none() -> Self {
        Self {
            samples: [None; MAX_LAMPS],
        }
    }

    /// True when there is no lamp.
    pub(super) fn is_empty(&self) -> bool {
        self.samples.iter().all(Option::is_none)
    }

    /// True when some lamp's sample is used.
    pub(super) fn any_sampled(&self) -> bool {
        self.iter().next().is_some()
    }

    /// Light `i`'s sample (`None` past [`MAX_LAMPS`], for a sun, or where none was drawn).
    pub(super) fn get(&self, i: usize) -> Option<&Equiangular> {
        self.samples.get(i).and_then(Option::as_ref)
    }

    /// The samples used.
    pub(super) fn iter(&self) -> impl Iterator<Item = &Equiangular> {
        self.samples.iter().flatten().filter(|e| e.sampled)
    }

    /// Per light (index < [`MAX_LAMPS`]), the power heuristic's weight of a march sample
    /// at `t` in a step of length `dt` (march density `p_m = 1/dt`): `p_m² / (p_m² +
    /// p_e(t)²)`, 1 for a light without an equiangular sample used.
    #[inline]
    pub(super) fn march_weights(&self, t: f32, dt: f32) -> [f32; MAX_LAMPS] {
        let pm = 1.0 / dt;
        self.samples.map(|s| {
            s.filter(|e| e.sampled).map_or(1.0, |e| {
                let pe = e.pdf(t);
                pm * pm / (pm * pm + pe * pe)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lamp(p: Vec3) -> Light {
        Light {
            name: "lamp".into(),
            shape: LightShape::Point { position: p },
            intensity: Vec3::ONE,
        }
    }

    /// The samples are distributed with the density `pdf` says (a histogram against it),
    /// and `pdf` integrates to 1 over the range.
    #[test]
    fn samples_follow_their_density() {
        let (o, d) = (Vec3::ZERO, Vec3::X);
        let light = lamp(Vec3::new(0.7, 0.05, 0.0));
        let (a, b) = (0.2, 1.6);
        let mut rng = Rng::for_sample(3, 1, 2, 0);
        let bins = 28;
        let mut counts = vec![0u32; bins];
        let n = 200_000;
        let mut e0 = None;
        for _ in 0..n {
            let e = Equiangular::draw(0, &light, o, d, a, b, 1.0, &mut rng).unwrap();
            let k = (((e.t - a) / (b - a)) * bins as f32) as usize;
            counts[k.min(bins - 1)] += 1;
            e0 = Some(e);
        }
        let e = e0.unwrap();
        let width = (b - a) / bins as f32;
        let mut integral = 0.0;
        for (k, &c) in counts.iter().enumerate() {
            // The bin's probability by a fine midpoint sum of the density.
            let p: f32 = (0..100)
                .map(|j| e.pdf(a + width * (k as f32 + (j as f32 + 0.5) / 100.0)) * width / 100.0)
                .sum();
            integral += p;
            let expected = p * n as f32;
            let sigma = expected.sqrt().max(1.0);
            assert!(
                (c as f32 - expected).abs() < 5.0 * sigma,
                "bin {k}: {c} against {expected}"
            );
        }
        assert!((integral - 1.0).abs() < 1e-3, "{integral}");
    }

    /// The march's weight and the lamp's sum to one wherever both sample.
    #[test]
    fn weights_sum_to_one() {
        let lights = [
            lamp(Vec3::new(0.5, 0.1, 0.0)),
            lamp(Vec3::new(2.0, -3.0, 1.0)),
        ];
        let mut rng = Rng::for_sample(1, 0, 0, 0);
        let s = LampSamples::draw(&lights, Vec3::ZERO, Vec3::X, 0.0, 2.0, 1.0, &mut rng);
        for k in 0..50 {
            let (t, dt) = (k as f32 * 0.04, 0.01 + k as f32 * 0.001);
            let w = s.march_weights(t, dt);
            for e in s.iter() {
                let (pe, pm) = (e.pdf(t), 1.0 / dt);
                let we = pe * pe / (pe * pe + pm * pm);
                assert!((w[e.light] + we - 1.0).abs() < 1e-5);
            }
            assert_eq!(w[2], 1.0);
        }
    }
}
