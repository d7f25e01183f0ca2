//! Envelopes: any model's density multiplied by a function of where the point lies
//! relative to a solid (`[shape]`). This is the chapter's own way of shaping a gas — the
//! steam's spherical and height attenuations are functions of the distance from the cup —
//! carried to any object, and Perlin's hypertextures', which the chapter cites: the
//! distance to the surface is perturbed by turbulence before it is ramped, so the edge of
//! the envelope is gas, not a smooth shell.
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `kind` | – | `mesh`, `sphere`, `box`, `cylinder` or `torus` ([`crate::geometry::SolidShape`]) |
//! | `mode` | `"inside"` | `inside`: the gas fills the solid; `shell`: a layer of `thickness` on either side of its surface |
//! | `falloff` | 0 | world units over which the density ramps (the chapter's `ease`) from 0 at the edge to full |
//! | `thickness` | – | `shell` only: the layer's half width, world units |
//! | `turbulence` | 0 | world units by which the turbulence moves the edge, either way |
//!
//! With `d` the signed distance (negative inside) and `t` the object's turbulence at the
//! point, the perturbed distance is `d' = d − turbulence · (2 t / t_max − 1)` (`t_max` the
//! turbulence's upper bound, so the perturbation lies within ±`turbulence` and averages
//! about 0), and the factor is `ramp(−d' / falloff)` inside, `ramp((thickness − |d'|) /
//! falloff)` for a shell, with `ramp(x) = ease(x, ½, ½)` on `[0, 1]` (a step when `falloff`
//! is 0).
//!
//! Culling: the signed distance changes by at most the distance moved, so a region whose
//! centre is farther outside than its half diagonal plus `turbulence` (plus `thickness` for
//! a shell) holds no gas and is never evaluated, and one as far inside the full part
//! evaluates the model alone ([`Vdf::within`]). An open mesh's sign may also change across
//! its holes: a region there is classified only when its centre and corners agree.

use glam::{IVec3, Vec3};

use super::{PointBlock, Restriction, Vdf, VoxelBlock};
use crate::aabb::Aabb;
use crate::geometry::{ENVELOPE_SIDES, Solid, SolidShape, memo_key};
use crate::noise::Turbulence;
use crate::shaping::ease;

/// Where the gas is relative to the solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EnvelopeMode {
    /// The gas fills the solid, ramping up over `falloff` inward from the surface.
    Inside,
    /// The gas is a layer within `thickness` of the surface on either side, ramping up over
    /// `falloff` inward from the layer's edges.
    Shell {
        /// Half width of the layer.
        thickness: f32,
    },
}

/// A solid and how the gas fills it.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// The solid.
    pub solid: Solid,
    /// Inside or shell.
    pub mode: EnvelopeMode,
    /// World units of the ramp (≥ 0).
    pub falloff: f32,
    /// World units by which the turbulence moves the edge (≥ 0).
    pub turbulence: f32,
}

/// Most voxels of a block whose distances and sides are carried between neighbours.
const MAX_CARRIED: usize = 512;

/// A distance a little beyond `reach`: searched that far, a point found no nearer lies
/// strictly past the ramp and the perturbation (even when `reach` is 0).
#[inline]
fn beyond(reach: f32) -> f32 {
    reach * 1.0001 + 1e-30
}

/// How a region of space lies relative to an envelope.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cover {
    /// The factor is 0 throughout.
    Empty,
    /// The factor is 1 throughout.
    Full,
    /// Anything in between.
    Partial,
}

impl Envelope {
    /// Distance within which the ramp and the perturbation act: beyond it the factor is 0
    /// or 1 by the side alone.
    fn reach(&self) -> f32 {
        let band = match self.mode {
            EnvelopeMode::Inside => 0.0,
            EnvelopeMode::Shell { thickness } => thickness,
        };
        band + self.falloff + self.turbulence
    }

    /// The factor for signed distance `d` and perturbation `p` (`d' = d − p`).
    #[inline]
    fn factor(&self, d: f32, p: f32) -> f32 {
        let d = d - p;
        let x = match self.mode {
            EnvelopeMode::Inside => -d,
            EnvelopeMode::Shell { thickness } => thickness - d.abs(),
        };
        if self.falloff > 0.0 {
            if x <= 0.0 {
                0.0
            } else if x >= self.falloff {
                1.0
            } else {
                ease(x / self.falloff, 0.5, 0.5)
            }
        } else if x > 0.0 {
            1.0
        } else {
            0.0
        }
    }

    /// The cover of the box `region` (centre `c`, half diagonal `h`), the perturbation
    /// ranging over `p_lo..=p_hi` there. Every point of the region is within `h` of `c`, and
    /// distances change by at most the distance moved; the nearest triangle is searched only
    /// as far as a decision needs, and the side asked only when one can be made.
    fn cover(&self, region: &Aabb, p_lo: f32, p_hi: f32) -> Cover {
        let c = region.center();
        let h = 0.5 * region.size().length();
        let solid = &self.solid;
        match self.mode {
            EnvelopeMode::Shell { thickness } => {
                let p_abs = p_lo.abs().max(p_hi.abs());
                let empty_at = h + thickness + p_abs;
                let u = solid.distance_within(c, empty_at);
                if u >= empty_at {
                    Cover::Empty
                } else if u + h + p_abs <= thickness - self.falloff
                    && (self.falloff > 0.0 || u + h + p_abs < thickness)
                {
                    Cover::Full
                } else {
                    Cover::Partial
                }
            }
            EnvelopeMode::Inside => {
                // Outside, empty when d − h ≥ p_hi; inside, full when −d + h ≤ p_lo − falloff.
                let (empty_at, full_at) = (h + p_hi, h + self.falloff - p_lo);
                let u = solid.distance_within(c, empty_at.max(full_at).max(0.0) * 1.0001);
                if u < empty_at.min(full_at) {
                    return Cover::Partial;
                }
                let inside = solid.contains(c);
                // An open mesh's side may also change where no surface is: decide only when
                // the corners are on the centre's side.
                if !solid.sign_is_regular() {
                    let agree = (0..8).all(|k| {
                        let q = Vec3::new(
                            if k & 1 == 0 {
                                region.min.x
                            } else {
                                region.max.x
                            },
                            if k & 2 == 0 {
                                region.min.y
                            } else {
                                region.max.y
                            },
                            if k & 4 == 0 {
                                region.min.z
                            } else {
                                region.max.z
                            },
                        );
                        solid.contains(q) == inside
                    });
                    if !agree {
                        return Cover::Partial;
                    }
                }
                if !inside && u >= empty_at {
                    Cover::Empty
                } else if inside && u >= full_at && (self.falloff > 0.0 || u > full_at) {
                    Cover::Full
                } else {
                    Cover::Partial
                }
            }
        }
    }
}

/// A model inside an envelope.
pub struct Enveloped {
    model: Box<dyn Vdf>,
    envelope: Envelope,
    turbulence: Turbulence,
    /// `2 / t_max`: the perturbation is `turbulence · (t · this − 1)`.
    perturb_scale: f32,
    support: Aabb,
    /// The model's density is a function of this same turbulence ([`Vdf::turbulence`]):
    /// a point in the band takes it once for both.
    shares_turbulence: bool,
}

impl Enveloped {
    /// `model` inside `envelope`, the edge perturbed by `turbulence` (the object's).
    pub fn new(model: Box<dyn Vdf>, envelope: Envelope, turbulence: Turbulence) -> Self {
        let t_max = turbulence.upper_bound();
        let perturb_scale = if t_max > 0.0 { 2.0 / t_max } else { 0.0 };
        let grown = envelope.reach() - envelope.falloff;
        let b = envelope.solid.bounds();
        let reach = Aabb::new(b.min - Vec3::splat(grown), b.max + Vec3::splat(grown));
        let support = model.support().intersect(&reach);
        let shares_turbulence = model.turbulence().is_some_and(|t| t.same_as(&turbulence));
        Self {
            model,
            envelope,
            turbulence,
            perturb_scale,
            support,
            shares_turbulence,
        }
    }

    /// The perturbation of the edge at noise point `pnt`.
    #[inline]
    fn perturbation(&self, pnt: Vec3) -> f32 {
        if self.envelope.turbulence == 0.0 {
            return 0.0;
        }
        self.envelope.turbulence * (self.turbulence.fast(pnt) * self.perturb_scale - 1.0)
    }

    /// The envelope's factor at a point (world and noise space).
    #[inline]
    pub fn factor(&self, pnt: Vec3, pnt_world: Vec3) -> f32 {
        self.factor_and_turbulence(pnt, pnt_world).0
    }

    /// [`factor`](Self::factor), and the turbulence at `pnt` where it was taken (within the
    /// perturbation's reach of the surface).
    #[inline]
    fn factor_and_turbulence(&self, pnt: Vec3, pnt_world: Vec3) -> (f32, Option<f32>) {
        let e = &self.envelope;
        let reach = beyond(e.reach());
        let d = match e.mode {
            EnvelopeMode::Inside => e.solid.signed_distance_within(pnt_world, reach),
            EnvelopeMode::Shell { .. } => e.solid.distance(pnt_world),
        };
        if d.abs() >= reach || e.turbulence == 0.0 {
            return (e.factor(d, 0.0), None);
        }
        let t = self.turbulence.fast(pnt);
        (
            e.factor(d, e.turbulence * (t * self.perturb_scale - 1.0)),
            Some(t),
        )
    }

    /// The cover of a region (noise and world boxes).
    fn cover(&self, noise_region: &Aabb, world_region: &Aabb) -> Cover {
        let amp = self.envelope.turbulence;
        let (p_lo, p_hi) = if amp == 0.0 {
            (0.0, 0.0)
        } else {
            let (lo, hi) = self
                .turbulence
                .range_over(noise_region.min, noise_region.max);
            (
                amp * (lo * self.perturb_scale - 1.0),
                amp * (hi * self.perturb_scale - 1.0),
            )
        };
        self.envelope.cover(world_region, p_lo, p_hi)
    }
}

impl Enveloped {
    /// The factor for unsigned distance `u` (capped at the reach), the side, and the noise
    /// point (for the perturbation).
    #[inline]
    fn factor_of(&self, u: f32, inside: bool, pnt: Vec3) -> f32 {
        let e = &self.envelope;
        let d = if inside { -u } else { u };
        if u >= beyond(e.reach()) {
            return e.factor(d, 0.0);
        }
        e.factor(d, self.perturbation(pnt))
    }
}

impl Vdf for Enveloped {
    /// For a mesh, the side of each voxel is carried over from the voxel before when that
    /// one's distance to the surface exceeds the step between them (a ball that touches no
    /// surface lies on one side, when the mesh's sign is regular); only the others pay for
    /// a winding number. The values are those voxel by voxel.
    fn densities(&self, block: &VoxelBlock, out: &mut [f32]) {
        let solid = &self.envelope.solid;
        if !solid.is_mesh() {
            self.model.densities(block, out);
            for (o, w) in out.iter_mut().zip(block.points()) {
                if *o != 0.0 {
                    let pnt = block.space.to_noise(w);
                    let f = self.factor(pnt, w);
                    *o = if f == 1.0 { *o } else { *o * f };
                }
            }
            return;
        }
        let reach = beyond(self.envelope.reach());
        let vs = block.voxel_size as f32;
        // Distances are searched two voxels past the reach, so that a voxel deep inside
        // vouches for its neighbours.
        let lookahead = reach + 2.0 * vs;
        let shell = matches!(self.envelope.mode, EnvelopeMode::Shell { .. });
        let carry = solid.sign_is_regular();
        let dims = (block.hi - block.lo + IVec3::ONE).max(IVec3::ZERO);
        // Per voxel of the block: a lower bound of its distance and its side, once known:
        // the ones a bake of the same voxels kept (`ENVELOPE_SIDES`), else found below.
        let mut known = [(f32::NAN, false); MAX_CARRIED];
        let carried = block.len() <= MAX_CARRIED;
        let memo = match &solid.shape {
            SolidShape::Mesh(mesh) if carried => Some(memo_key(
                mesh.digest_bits(),
                &solid.placement,
                block.voxel_size,
                !shell,
            )),
            _ => None,
        };
        let n = block.len();
        let recalled = memo.is_some_and(|k| {
            ENVELOPE_SIDES.recall(k, lookahead, block.lo, block.hi, &mut known[..n])
        });
        let mut found = false;
        let at = |x: i32, y: i32, z: i32| ((x * dims.y + y) * dims.z + z) as usize;
        // The model over the whole block first (batched where it can be), then the
        // envelope where it left gas.
        self.model.densities(block, out);
        for (here, (o, w)) in out.iter_mut().zip(block.points()).enumerate() {
            let i = here as i32;
            let (x, y, z) = (i / (dims.y * dims.z), i / dims.z % dims.y, i % dims.z);
            let m = *o;
            if m == 0.0 {
                continue;
            }
            let pnt = block.space.to_noise(w);
            let (u, inside) = if recalled && !known[here].0.is_nan() {
                known[here]
            } else {
                found = true;
                // The face neighbour before this voxel with the largest known distance: the
                // distance moves by at most a voxel, and a side by none within it.
                let mut best = (f32::NAN, false);
                if carried {
                    for (nx, ny, nz) in [(x - 1, y, z), (x, y - 1, z), (x, y, z - 1)] {
                        if nx >= 0 && ny >= 0 && nz >= 0 {
                            let k = known[at(nx, ny, nz)];
                            if !k.0.is_nan() && (best.0.is_nan() || k.0 > best.0) {
                                best = k;
                            }
                        }
                    }
                }
                let u = if best.0 - vs >= reach {
                    best.0 - vs
                } else {
                    solid.distance_within(w, lookahead)
                };
                let inside = if shell {
                    false
                } else if carry && best.0 > vs {
                    best.1
                } else {
                    solid.contains(w)
                };
                (u, inside)
            };
            if carried {
                known[here] = (u, inside);
            }
            let u = u.min(reach);
            let f = if shell {
                if u >= reach {
                    0.0
                } else {
                    self.envelope.factor(u, self.perturbation(pnt))
                }
            } else {
                self.factor_of(u, inside, pnt)
            };
            *o = if f == 1.0 { m } else { m * f };
        }
        if let Some(k) = memo.filter(|_| found) {
            ENVELOPE_SIDES.keep(k, lookahead, block.lo, block.hi, &known[..n]);
        }
    }

    #[inline]
    /// The envelope first: outside it (beyond the perturbation's reach) a point costs a
    /// distance and no turbulence. The same value as the model's density times the factor.
    fn density(&self, pnt: Vec3, pnt_world: Vec3) -> f32 {
        let (f, t) = self.factor_and_turbulence(pnt, pnt_world);
        if f == 0.0 {
            return 0.0;
        }
        let m = t
            .filter(|_| self.shares_turbulence)
            .and_then(|t| self.model.density_of_turbulence(t))
            .unwrap_or_else(|| self.model.density(pnt, pnt_world));
        if f == 1.0 { m } else { m * f }
    }

    fn support(&self) -> Aabb {
        self.support
    }

    fn velocity(&self, pnt_world: Vec3, flow: Vec3) -> Vec3 {
        self.model.velocity(pnt_world, flow)
    }

    fn velocity_block(&self, block: &PointBlock<'_>, flow: Vec3, out: &mut [Vec3]) {
        self.model.velocity_block(block, flow, out)
    }

    fn may_be_nonzero(&self, noise_region: &Aabb, world_region: &Aabb) -> bool {
        !matches!(
            self.restrict(noise_region, world_region),
            Restriction::Empty
        )
    }

    fn restrict(&self, noise_region: &Aabb, world_region: &Aabb) -> Restriction<'_> {
        if world_region.intersect(&self.support).is_empty() {
            return Restriction::Empty;
        }
        match self.cover(noise_region, world_region) {
            Cover::Empty => Restriction::Empty,
            Cover::Full => match self.model.restrict(noise_region, world_region) {
                Restriction::Whole => Restriction::Model(self.model.as_ref()),
                other => other,
            },
            Cover::Partial => {
                if self.model.may_be_nonzero(noise_region, world_region) {
                    Restriction::Whole
                } else {
                    Restriction::Empty
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;
    use crate::geometry::{Placement, SolidShape};
    use crate::noise::NoiseLattice;

    struct Constant;
    impl Vdf for Constant {
        fn density(&self, _: Vec3, _: Vec3) -> f32 {
            0.5
        }
    }

    fn torus(mode: EnvelopeMode, falloff: f32, turbulence: f32) -> Enveloped {
        let envelope = Envelope {
            solid: Solid {
                shape: SolidShape::Torus {
                    major: 1.0,
                    minor: 0.3,
                },
                placement: Placement::default(),
            },
            mode,
            falloff,
            turbulence,
        };
        Enveloped::new(
            Box::new(Constant),
            envelope,
            Turbulence::new(NoiseLattice::ebert(), 1.0 / 64.0),
        )
    }

    /// Every region the culling classifies holds the values it says, at random points.
    #[test]
    fn covers_hold_what_they_claim() {
        let mut rng = Drand48::seeded(9);
        for (mode, falloff, turb) in [
            (EnvelopeMode::Inside, 0.0, 0.0),
            (EnvelopeMode::Inside, 0.1, 0.05),
            (EnvelopeMode::Shell { thickness: 0.25 }, 0.05, 0.04),
        ] {
            let e = torus(mode, falloff, turb);
            let (mut empty, mut full) = (0, 0);
            for _ in 0..3000 {
                let mut r = |s: f32| (rng.next_f64() as f32 - 0.5) * s;
                let lo = Vec3::new(r(3.0), r(1.0), r(3.0));
                let region = Aabb::new(lo, lo + Vec3::splat(0.08));
                let noise = Aabb::new(region.min * 4.0 + 10.0, region.max * 4.0 + 10.0);
                let cover = e.cover(&noise, &region);
                empty += (cover == Cover::Empty) as u32;
                full += (cover == Cover::Full) as u32;
                for _ in 0..8 {
                    let w = region.min
                        + region.size() * Vec3::new(r(1.0) + 0.5, r(1.0) + 0.5, r(1.0) + 0.5);
                    let d = e.density(w * 4.0 + 10.0, w);
                    match cover {
                        Cover::Empty => assert_eq!(d, 0.0, "{mode:?} {w}"),
                        Cover::Full => assert_eq!(d, 0.5, "{mode:?} {w}"),
                        Cover::Partial => {}
                    }
                }
            }
            assert!(
                empty > 500 && full > 20,
                "{mode:?}: {empty} empty, {full} full"
            );
        }
    }

    #[test]
    fn the_hole_of_a_torus_is_empty_and_its_tube_full() {
        let e = torus(EnvelopeMode::Inside, 0.1, 0.05);
        assert_eq!(e.density(Vec3::ZERO, Vec3::ZERO), 0.0);
        assert_eq!(
            e.density(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 1.0)),
            0.5
        );
        // Near the surface the edge is perturbed: some points in the band are partial.
        let mut partial = 0;
        for i in 0..200 {
            let a = i as f32 * 0.0314;
            let w = Vec3::new(a.cos() * 1.27, 0.0, a.sin() * 1.27);
            let d = e.density(w * 4.0 + 10.0, w);
            partial += (d > 0.0 && d < 0.5) as u32;
        }
        assert!(partial > 20, "{partial}");
    }
}
