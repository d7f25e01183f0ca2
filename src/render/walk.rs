//! Light that bounces: multiple scattering by Monte-Carlo random walks (`render.bounces`,
//! `gasvdb render --bounces N`), on top of the march's single scattering.
//!
//! The march ([`super::march`]) gathers, along a camera ray, the light each light sends
//! after one scattering. With `N` bounces (Cycles' volume bounces; Mitsuba's `volpath` at
//! `max_depth` N + 2) a camera sample also walks:
//!
//! 1. **The first vertex.** One of the march's scattering steps along the camera ray,
//!    chosen with probability proportional to the light it scatters, `T · (1 − e^{−σt Δt})`
//!    ([`FirstVertex`], reservoir sampling in the march's one pass), the walk weighted by
//!    their sum: every camera sample through gas starts walks (a free flight from the
//!    camera would start one only where it collides, a few samples in thin steam carrying
//!    all the light: speckle). [`WALKS`] walks start from each march, each from its own
//!    choice and weighted by its share: the march is most of a sample's cost. The first
//!    vertex's direct light is the march's, so it is not gathered again.
//! 2. **Each bounce.** A new direction drawn from the phase function (a lobe by its weight,
//!    then Henyey-Greenstein's inverse, [`super::Phase::sample`]), a free flight by delta
//!    tracking (Woodcock tracking, as pbrt-v4's grid media: tentative collisions at the rate
//!    `μ = τ · bound` of the majorant, each accepted with probability `ρ / bound`, over the
//!    runs of occupied cells of one density bound, [`crate::occupancy::Occupancy::intervals_by`]: the
//!    leaf's largest voxel and its neighbours', a true bound of the trilinear density;
//!    empty cells cost nothing), and at the vertex it reaches next-event estimation to every light: its
//!    light times the phase function times the transmittance toward it, from the light's
//!    shadow table where the table trusts its value, else (unless a surface is in the way)
//!    by ratio tracking over the same
//!    majorants (unbiased: a marched optical depth's error becomes a bias through the
//!    exponential, +6 % on a lamp beside a dense puff at 2 bounces).
//! 3. **Weights.** A real collision scatters a fraction `albedo` (times the gas's colour);
//!    phase sampling has weight 1. After the third bounce a walk goes on with probability
//!    its largest weight (Russian roulette) and carries its weight divided by it.
//!
//! A walk that leaves the gas, or meets a surface, ends: surfaces are lit directly and
//! do not reflect light into the gas, the background does not light it, and the emission
//! of a glowing gas reaches the eye straight (through the march) but is not scattered. The
//! ambient term stays the march's (it stands in for the orders not traced).
//!
//! `N = 0` walks nothing: the image is the march's, byte for byte. A walk's random numbers
//! come from a stream of the sample's own beside the march's (whose samples are then those
//! of the render without bounces), so an image is the same for any number of threads.

use glam::Vec3;

use super::ShadowLookups;
use super::glow::GlowSampler;
use super::march::{FirstVertex, Marcher, WALKS};
use super::rng::Rng;
use crate::field::Sample;
use crate::light::Light;

/// Bounces after which a walk plays Russian roulette.
const ROULETTE_AFTER: u32 = 3;

/// Transmittance below which ratio tracking plays Russian roulette.
const ROULETTE_TRANSMITTANCE: f32 = 0.01;

impl Marcher<'_> {
    /// The light reaching the eye along `o + t·d` (unit `d`) after two to `bounces + 1`
    /// scatterings (the module's walks), from the march's `first` vertices; zero for
    /// `bounces = 0`. `rng` is the walks' own stream.
    #[allow(clippy::too_many_arguments)]
    pub fn bounced(
        &self,
        s: &mut impl Sample,
        glow: &mut Option<GlowSampler>,
        o: Vec3,
        d: Vec3,
        first: &FirstVertex,
        bounces: u32,
        rng: &mut Rng,
        lookups: &mut ShadowLookups,
    ) -> Vec3 {
        let mut radiance = Vec3::ZERO;
        if bounces == 0 || self.lights.is_empty() || first.total.is_nan() || first.total <= 0.0 {
            return radiance;
        }
        let albedo = self.settings.albedo;
        let share = first.total / WALKS as f32;
        for &(t, color) in &first.chosen {
            let beta = color * (albedo * share);
            radiance += self.walk(s, glow, o + d * t, d, beta, bounces, rng, lookups);
        }
        radiance
    }

    /// One walk from `x`, reached along `w`, with weight `beta`: up to `bounces` vertices
    /// past it, each gathering its lights.
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        s: &mut impl Sample,
        glow: &mut Option<GlowSampler>,
        mut x: Vec3,
        mut w: Vec3,
        mut beta: Vec3,
        bounces: u32,
        rng: &mut Rng,
        lookups: &mut ShadowLookups,
    ) -> Vec3 {
        let albedo = self.settings.albedo;
        let mut radiance = Vec3::ZERO;
        for bounce in 0..bounces {
            if beta == Vec3::ZERO {
                break;
            }
            w = self
                .phase
                .sample(w, [rng.next_f32(), rng.next_f32(), rng.next_f32()]);
            let t_surface = self
                .surfaces
                .intersect(x, w, f32::INFINITY)
                .map_or(f32::INFINITY, |h| h.t);
            let Some(t) = self.free_flight(s, x, w, t_surface, rng) else {
                break;
            };
            x += w * t;
            let color = match glow {
                Some(g) => g.color(x),
                None => Vec3::ONE,
            };
            beta *= color * albedo;
            // A surface on the way (the cup's wall) hides the light, as it makes a table's
            // point opaque.
            let transmittance = |s: &mut _, p, light: &Light| {
                let (toward, dist) = light.toward(p);
                if self.surfaces.occluded(p, toward, dist) {
                    0.0
                } else {
                    self.ratio_tracked(s, p, light, rng)
                }
            };
            radiance += beta * self.gather_with(s, x, w, Vec3::ZERO, lookups, transmittance, None);
            if bounce + 1 >= ROULETTE_AFTER {
                let q = beta.max_element().min(0.95);
                if rng.next_f32() >= q {
                    break;
                }
                beta /= q;
            }
        }
        radiance
    }

    /// The transmittance from `p` to `light` by ratio tracking (Novák et al. 2014): the
    /// product of `1 − ρ / bound` at the tentative collisions of the same majorants as
    /// [`free_flight`](Self::free_flight)'s. Unbiased, where a marched optical depth's error
    /// turns into a bias through the exponential (bright, behind a dense edge).
    pub(super) fn ratio_tracked(
        &self,
        s: &mut impl Sample,
        p: Vec3,
        light: &Light,
        rng: &mut Rng,
    ) -> f32 {
        let (dir, dist) = light.toward(p);
        if dist == 0.0 {
            return 1.0;
        }
        let mut transmittance = 1.0f32;
        self.tentative_collisions(s, p, dir, dist, rng, |_, share, rng| {
            transmittance *= 1.0 - share.min(1.0);
            if transmittance < ROULETTE_TRANSMITTANCE {
                // Russian roulette, as the march's: the expectation is kept.
                if rng.next_f32() * ROULETTE_TRANSMITTANCE >= transmittance {
                    transmittance = 0.0;
                    return false;
                }
                transmittance = ROULETTE_TRANSMITTANCE;
            }
            true
        });
        transmittance
    }

    /// The distance along `o + t·d` (unit `d`) to the ray's first real collision before
    /// `t_max`, by delta tracking ([`Self::tentative_collisions`]); `None` when it leaves
    /// the gas (or reaches `t_max`) first.
    pub(super) fn free_flight(
        &self,
        s: &mut impl Sample,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        rng: &mut Rng,
    ) -> Option<f32> {
        let mut hit = None;
        self.tentative_collisions(s, o, d, t_max, rng, |t, share, rng| {
            if rng.next_f32() < share {
                hit = Some(t);
                return false;
            }
            true
        });
        hit
    }

    /// Delta tracking's tentative collisions along `o + t·d` (unit `d`) before `t_max`:
    /// `visit(t, ρ / bound, rng)` at each, nearest first, until it returns false; the
    /// majorant `τ · bound` a run of occupied cells of one density bound
    /// ([`crate::occupancy::Occupancy::intervals_by`]). Cells without a finite bound (a model rendered
    /// directly) are passed as empty: a walk needs a baked grid.
    fn tentative_collisions<S: Sample>(
        &self,
        s: &mut S,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        rng: &mut Rng,
        mut visit: impl FnMut(f32, f32, &mut Rng) -> bool,
    ) {
        let tau = self.settings.extinction;
        let lo = s.local(o);
        let ld = s.local(o + d) - lo;
        self.occupancy
            .intervals_by(o, d, t_max, f32::to_bits, |t0, t1, class| {
                let bound = f32::from_bits(class);
                let mu = tau * bound;
                if !(mu > 0.0 && mu.is_finite()) {
                    return true;
                }
                let mut t = t0;
                loop {
                    t -= (1.0 - rng.next_f32()).ln() / mu;
                    if t >= t1 {
                        return true;
                    }
                    let share = s.density_local(lo + ld * t) / bound;
                    if !visit(t, share, rng) {
                        return false;
                    }
                }
            });
    }
}
