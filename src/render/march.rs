//! The volume ray march of one camera ray: the chapter's low-albedo illumination model.

use glam::Vec3;

use super::equiangular::{LampSamples, MAX_LAMPS};
use super::glow::{Glow, GlowSampler};
use super::phase::Phase;
use super::rng::Rng;
use super::{RenderSettings, ShadowLookups, ShadowMode};
use crate::aabb::Aabb;
use crate::field::{Sample, ray_box};
use crate::geometry::{Hit, SURFACE_EPSILON, Surfaces};
use crate::light::Light;
use crate::occupancy::Occupancy;
use crate::shadow::{ShadowTable, march_optical_path};

/// The optical depth (extinction × density bound × step) above which the view march halves
/// its step. One density sample a step stands for the step's mean density, and the step's
/// scattering `1 − e^{−σt Δt}` is concave in it: where the density varies within a deep
/// step (a thin dense sheet), the mean of the sampled absorptions is below the absorption
/// of the mean, and the gas renders dark (−1.3 % on a sheet at a one-voxel step). Halving
/// the step until none is deeper than this (by the density's bound in the cells it
/// crosses, [`Occupancy::bound_at`]) bounds that error; thinner gas keeps its steps.
pub const MAX_STEP_DEPTH: f32 = 0.25;

/// The salt of the equiangular samples' stream ([`super::rng::Rng::split`]).
const EQUIANGULAR_SALT: u64 = 0x6571_7569_616e_6775;

/// Most halvings of the view march's step (a 64th of it).
pub const MAX_HALVINGS: u32 = 6;

/// The halvings that bring a step of optical depth `depth` to [`MAX_STEP_DEPTH`] or less
/// (at most [`MAX_HALVINGS`]); none for an unknown (infinite) or a shallow one.
pub fn halvings(depth: f32) -> u32 {
    if !depth.is_finite() || depth <= MAX_STEP_DEPTH {
        return 0;
    }
    ((depth / MAX_STEP_DEPTH).log2().ceil() as u32).min(MAX_HALVINGS)
}

/// Where a camera ray's walks of bounces start ([`super::walk`]): for each walk, one of
/// the march's scattering steps, chosen with probability proportional to its weight
/// `T · (1 − e^{−σt Δt})` (reservoir sampling: one pass, a random number a step and walk
/// from a stream of its own, so the march's own samples are those of a render without
/// bounces), and the weights' sum.
pub struct FirstVertex {
    /// The sum of the weights offered.
    pub total: f32,
    /// The chosen steps, one per walk ([`WALKS`], each chosen on its own): their points as
    /// the ray's parameter, and the gas's colour there.
    pub chosen: [(f32, Vec3); WALKS],
    rng: Rng,
}

/// Walks a camera sample starts, each from a first vertex chosen on its own: the march is
/// most of a sample's cost, so its scattering steps start several walks (the bounced
/// light's noise falls as their number's square root, at a few per cent more time).
pub const WALKS: usize = 4;

impl FirstVertex {
    /// None chosen yet, choosing with `rng`.
    pub fn new(rng: Rng) -> Self {
        Self {
            total: 0.0,
            chosen: [(0.0, Vec3::ONE); WALKS],
            rng,
        }
    }

    /// Offers the step at `t` of weight `w` and colour `color`.
    #[inline]
    fn offer(&mut self, t: f32, w: f32, color: Vec3) {
        if w.is_nan() || w <= 0.0 {
            return;
        }
        self.total += w;
        for c in &mut self.chosen {
            if self.rng.next_f32() * self.total < w {
                *c = (t, color);
            }
        }
    }
}

/// What one ray sees: radiance and the transmittance left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaySample {
    /// Scattered light reaching the eye (background not included).
    pub radiance: Vec3,
    /// Transmittance from the eye through the gas.
    pub transmittance: f32,
}

/// Everything a ray march needs that is the same for every ray.
pub struct Marcher<'a> {
    /// The render settings.
    pub settings: &'a RenderSettings,
    /// The phase function.
    pub phase: &'a Phase,
    /// The lights.
    pub lights: &'a [Light],
    /// One shadow table per light (used when the shadow mode is `Table`).
    pub tables: &'a [ShadowTable],
    /// Where density may be.
    pub occupancy: &'a Occupancy,
    /// A box holding all density (for traced shadow rays).
    pub bounds: Aabb,
    /// Solid surfaces.
    pub surfaces: &'a Surfaces,
    /// Emission and colour ([`Glow`]); `None`: neither.
    pub glow: Option<&'a Glow>,
}

impl Marcher<'_> {
    /// Marches the ray `o + t·d` (unit `d`) up to `t_max`.
    ///
    /// Per step of length Δt (the last one of a run shorter): density ρ at a point jittered
    /// inside the step, σt = τρ; the step scatters `a·(1 − e^{−σt Δt})·(Σ L_i·phase·T_i +
    /// ambient)` weighted by the transmittance so far, then the transmittance is multiplied
    /// by `e^{−σt Δt}`. For small σt Δt this is the chapter's `a·τ·ρ·Δt·I`; taken as the
    /// exact integral over a step of constant density it does not depend on the step size.
    /// Once the transmittance falls below `min_transmittance` (the chapter's 0.01) the ray
    /// plays Russian roulette, as Mitsuba and Cycles do: it survives with probability
    /// `T / min_transmittance` and then carries `min_transmittance`, else it stops with
    /// transmittance 0. Stopping outright would drop the last 1 % of the light and darken
    /// what lies behind dense gas; the roulette keeps the estimate unbiased at about the
    /// same cost. Ahead of a lamp the threshold is lowered by as much as the lamp may be
    /// brighter there (`lamp_boost`), and a ray passing a lamp within a quarter step also
    /// takes an equiangular sample of it (`src/render/equiangular.rs`), with
    /// `settings.equiangular`.
    ///
    /// With a glow ([`super::glow`]), each step also adds the emission `T · E · (1 −
    /// e^{−σt Δt}) / σt` (E the radiance per unit length, also where there is no density),
    /// and the albedo is multiplied by the colour.
    /// Each table lookup is counted in `lookups`, and each traced instead. With `first`,
    /// every step that scatters is offered to it, weighted by the light it scatters
    /// ([`FirstVertex`]: where a walk of bounces starts).
    #[allow(clippy::too_many_arguments)]
    pub fn march<S: Sample>(
        &self,
        s: &mut S,
        glow: &mut Option<GlowSampler>,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        rng: &mut Rng,
        lookups: &mut ShadowLookups,
        mut first: Option<&mut FirstVertex>,
    ) -> RaySample {
        let set = self.settings;
        let (tau, albedo, step) = (set.extinction, set.albedo, set.step);
        let mut radiance = Vec3::ZERO;
        let mut transmittance = 1.0f32;
        // The ray in the sampler's own coordinates too, so that a sample costs no transform.
        let lo = s.local(o);
        let ld = s.local(o + d) - lo;
        // Steps halved where a cell's density bound would make one deeper than
        // MAX_STEP_DEPTH (a gas no step is that deep in marches as it always did).
        let class = |bound: f32| halvings(tau * bound * step);
        // Each lamp's equiangular sample over the ray's stretch through the gas's box, from
        // a stream of its own (a render without lamps draws the march's numbers alone).
        let lamps = match ray_box(o, d, &self.bounds) {
            Some((a, b)) if set.equiangular => LampSamples::draw(
                self.lights,
                o,
                d,
                a,
                b.min(t_max),
                step,
                &mut rng.split(EQUIANGULAR_SALT),
            ),
            _ => LampSamples::none(),
        };
        let with_lamps = !lamps.is_empty();
        let use_equi = lamps.any_sampled();
        self.occupancy
            .intervals_by(o, d, t_max, class, |t0, t1, k| {
                let step = step * 0.5f32.powi(k as i32);
                let mut t = t0;
                while t < t1 {
                    let dt = step.min(t1 - t);
                    let tt = t + rng.next_f32() * dt;
                    let t_start = t;
                    t += dt;
                    let rho = s.density_local(lo + ld * tt);
                    let sigma_t = tau * rho.max(0.0);
                    if use_equi {
                        // A lamp's equiangular sample in this step: its density, the
                        // transmittance to it through the step's density, its weight by the
                        // power heuristic against the march's density 1/dt there.
                        for e in lamps.iter().filter(|e| e.t >= t_start && e.t < t) {
                            let rho_e = s.density_local(lo + ld * e.t);
                            if rho_e <= 0.0 || rho_e.is_nan() {
                                continue;
                            }
                            let p = o + d * e.t;
                            let color = match glow {
                                Some(g) => g.color(p),
                                None => Vec3::ONE,
                            };
                            let reaching = transmittance * (-sigma_t * (e.t - t_start)).exp();
                            let light =
                                self.one_light(s, e.light, p, d, lookups, &mut |s, p, l| {
                                    self.traced(s, p, l)
                                });
                            let (pe, pm) = (e.pdf(e.t), 1.0 / dt);
                            let w = tau * rho_e * pe / (pe * pe + pm * pm);
                            radiance += light * color * (reaching * albedo * w);
                        }
                    }
                    let (emitted, color) = match glow {
                        Some(g) if rho > 0.0 || g.emits() => {
                            let p = o + d * tt;
                            let e = g.emission(p);
                            let c = if rho > 0.0 { g.color(p) } else { Vec3::ONE };
                            (e, c)
                        }
                        _ => (Vec3::ZERO, Vec3::ONE),
                    };
                    if emitted != Vec3::ZERO {
                        // ∫₀^Δt e^{−σt s} ds, Δt where σt Δt is too small for the quotient.
                        let x = sigma_t * dt;
                        let length = if x > 1e-4 {
                            (1.0 - (-x).exp()) / sigma_t
                        } else {
                            dt * (1.0 - 0.5 * x)
                        };
                        radiance += emitted * (transmittance * length);
                    }
                    if rho <= 0.0 {
                        continue;
                    }
                    let p = o + d * tt;
                    let absorbed = 1.0 - (-sigma_t * dt).exp();
                    let traced = |s: &mut S, p, light: &Light| self.traced(s, p, light);
                    let weights = use_equi.then(|| lamps.march_weights(tt, dt));
                    let inscatter =
                        self.gather_with(s, p, d, set.ambient, lookups, traced, weights.as_ref());
                    if let Some(f) = first.as_deref_mut() {
                        f.offer(tt, transmittance * absorbed, color);
                    }
                    radiance += inscatter * color * (transmittance * albedo * absorbed);
                    transmittance *= 1.0 - absorbed;
                    if transmittance < set.min_transmittance {
                        // Russian roulette: go on with probability T / T_min carrying T_min,
                        // else stop with nothing left, so that the expected transmittance (and
                        // the light still to come) is what it was. Ahead of a lamp the light
                        // still to come may be far brighter than the light so far: the
                        // threshold is lowered by as much ([`Marcher::lamp_boost`]).
                        let floor = if with_lamps {
                            set.min_transmittance / self.lamp_boost(&lamps, t).max(1.0)
                        } else {
                            set.min_transmittance
                        };
                        if transmittance < floor {
                            let survive = transmittance / floor;
                            if rng.next_f32() >= survive {
                                transmittance = 0.0;
                                return false;
                            }
                            transmittance = floor;
                        }
                    }
                }
                true
            });
        RaySample {
            radiance,
            transmittance,
        }
    }

    /// How much brighter the lights may be ahead of ray parameter `t` than in the gas at
    /// large: the lights' intensities, a lamp's over the squared distance to the nearest
    /// point of the ray still ahead (its equiangular sample knows it), against the same with
    /// every lamp at half the gas box's diagonal. 1 or less away from every lamp; where a
    /// ray passes a voxel from a lamp inside dense gas, thousands: the roulette's threshold
    /// is divided by it, so that such a ray is not stopped before the light it is about to
    /// meet (the march alone was off by tens of per cent from seed to seed there).
    fn lamp_boost(&self, lamps: &LampSamples, t: f32) -> f32 {
        let r2 = (0.25 * self.bounds.size().length_squared()).max(f32::MIN_POSITIVE);
        let (mut ahead, mut reference) = (0.0f32, 0.0f32);
        for (i, light) in self.lights.iter().enumerate() {
            let intensity = light.intensity.max_element().max(0.0);
            match light.shape {
                crate::light::LightShape::Sun { .. } => {
                    ahead += intensity;
                    reference += intensity;
                }
                crate::light::LightShape::Point { .. } => {
                    let d2 = lamps.get(i).map_or(r2, |e| e.distance2_ahead(t));
                    ahead += intensity / d2.max(f32::MIN_POSITIVE);
                    reference += intensity / r2;
                }
            }
        }
        if reference > 0.0 {
            ahead / reference
        } else {
            1.0
        }
    }

    /// `start` plus the light of every light scattered at `p` into the way back along `d`
    /// (the path reached `p` travelling along `d`): `L_i · falloff · phase(cos θ) · T_i`,
    /// T_i the transmittance toward the light: its table's, counted in `lookups`, and
    /// `untrusted(s, p, light)` where the table holds no trusted value (and for traced
    /// shadows); with `weights`, each of the first [`MAX_LAMPS`] lights' light times its
    /// weight there (the march's share of a lamp sampled equiangularly too).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn gather_with<S: Sample>(
        &self,
        s: &mut S,
        p: Vec3,
        d: Vec3,
        start: Vec3,
        lookups: &mut ShadowLookups,
        mut untrusted: impl FnMut(&mut S, Vec3, &Light) -> f32,
        weights: Option<&[f32; MAX_LAMPS]>,
    ) -> Vec3 {
        let mut inscatter = start;
        for i in 0..self.lights.len() {
            let w = weights.and_then(|w| w.get(i)).copied().unwrap_or(1.0);
            if w > 0.0 {
                inscatter += self.one_light(s, i, p, d, lookups, &mut untrusted) * w;
            }
        }
        inscatter
    }

    /// Light `i`'s light scattered at `p` into the way back along `d`: `L_i · falloff ·
    /// phase(cos θ) · T_i` ([`gather_with`](Self::gather_with)).
    fn one_light<S: Sample>(
        &self,
        s: &mut S,
        i: usize,
        p: Vec3,
        d: Vec3,
        lookups: &mut ShadowLookups,
        untrusted: &mut impl FnMut(&mut S, Vec3, &Light) -> f32,
    ) -> Vec3 {
        let set = self.settings;
        let tau = set.extinction;
        let light = &self.lights[i];
        let (toward, dist) = light.toward(p);
        let attenuation = match set.shadows {
            ShadowMode::Off => 1.0,
            // Where a table holds no value (outside the gas) the ray is traced.
            ShadowMode::Table => match self.tables.get(i) {
                Some(table) => {
                    lookups.asked += 1;
                    table.transmittance(p, tau).unwrap_or_else(|| {
                        lookups.traced += 1;
                        untrusted(s, p, light)
                    })
                }
                None => 1.0,
            },
            ShadowMode::Traced => untrusted(s, p, light),
        };
        let falloff = if dist.is_finite() {
            1.0 / (dist * dist).max(1e-12)
        } else {
            1.0
        };
        // cos θ between the light's travel direction (−toward) and the way back (−d).
        let cos_theta = toward.dot(d);
        light.intensity * (falloff * attenuation * self.phase.eval(cos_theta))
    }

    /// The light a surface hit reflects toward the eye: Lambertian `color/π · E · cos`, a
    /// Blinn-Phong highlight, and `color · ambient`, each light shadowed by the other
    /// surfaces (a shadow ray) and by the gas (the density integrated along the same ray).
    pub fn shade(&self, s: &mut impl Sample, hit: &Hit, p: Vec3, d: Vec3) -> Vec3 {
        let set = self.settings;
        let m = &hit.material;
        let n = hit.normal;
        let origin = p + n * SURFACE_EPSILON;
        let mut out = m.color * set.ambient;
        for light in self.lights {
            let (toward, dist) = light.toward(origin);
            let cos = n.dot(toward);
            if cos <= 0.0 || self.surfaces.occluded(origin, toward, dist) {
                continue;
            }
            let gas = match set.shadows {
                ShadowMode::Off => 1.0,
                _ => self.traced(s, origin, light),
            };
            let falloff = if dist.is_finite() {
                1.0 / (dist * dist).max(1e-12)
            } else {
                1.0
            };
            let e = light.intensity * (falloff * gas);
            out += m.color * e * (cos / std::f32::consts::PI);
            if m.specular > 0.0 {
                let h = (toward - d).normalize_or(n);
                out += e * (m.specular * n.dot(h).max(0.0).powf(m.shininess));
            }
        }
        out
    }

    /// The transmittance from `p` to `light` through the gas, by a traced shadow ray.
    fn traced(&self, s: &mut impl Sample, p: Vec3, light: &Light) -> f32 {
        let set = self.settings;
        let depth = march_optical_path(s, self.occupancy, &self.bounds, p, light, set.shadow_step);
        (-set.extinction * depth).exp()
    }

    /// The distance from `o` along `d` to where the ray leaves the density's box (0 when
    /// it misses), for the background's atmospheric attenuation.
    pub fn exit_distance(&self, o: Vec3, d: Vec3) -> f32 {
        ray_box(o, d, &self.bounds).map_or(0.0, |(_, t1)| t1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each walk's first vertex is chosen in proportion to the steps' weights, on its own
    /// (the walks' choices are not one choice repeated), and the weights are summed; steps
    /// of no weight (or NaN) are never chosen.
    #[test]
    fn first_vertices_are_chosen_by_weight_each_on_its_own() {
        let weights = [0.1f32, 0.0, 0.4, f32::NAN, 0.2, 0.3];
        let mut counts = [[0u32; 6]; WALKS];
        let mut same = 0;
        let trials = 20_000;
        for n in 0..trials {
            let mut f = FirstVertex::new(Rng::for_sample(9, n, 0, 0));
            for (i, &w) in weights.iter().enumerate() {
                f.offer(i as f32, w, Vec3::splat(i as f32));
            }
            assert!((f.total - 1.0).abs() < 1e-6);
            for (k, &(t, color)) in f.chosen.iter().enumerate() {
                assert_eq!(color, Vec3::splat(t));
                counts[k][t as usize] += 1;
            }
            same += u32::from(f.chosen.iter().all(|c| c.0 == f.chosen[0].0));
        }
        for walk in &counts {
            for (i, &c) in walk.iter().enumerate() {
                let p = if weights[i].is_nan() { 0.0 } else { weights[i] };
                let expected = p * trials as f32;
                let sigma = (expected.max(1.0)).sqrt();
                assert!(
                    (c as f32 - expected).abs() < 5.0 * sigma,
                    "step {i}: {c} vs {expected}"
                );
            }
        }
        // Independent choices agree on all four walks with probability Σ p⁴ = 0.0354.
        let share = same as f32 / trials as f32;
        assert!(
            (share - 0.0354).abs() < 0.01,
            "all walks chose alike {share}"
        );
    }
}
