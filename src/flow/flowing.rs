//! A gas carried by a flow ([`Flow`], `[flow]`): its whole solid space — the
//! noise space and the envelope — is advected, by backtracing each sample point through
//! the flow and evaluating the still gas where the point came from.
//!
//! The chapter moves a solid space at one velocity, forever; a flow's paths bend and
//! converge, so a space carried along them for ever would stretch without end. As in
//! Neyret's advected textures ("Advected Textures", SCA 2003) two **phases** are blended:
//! phase `k` restarts every `period` seconds, half a period apart; a point at time `t` is
//! backtraced over its phase's age `a_k = (t + k·period/2) mod period` and weighted by the
//! triangle `w_k = 1 − |2a_k / period − 1|`: 0 when the phase restarts (undeformed) and when
//! it is oldest (most deformed), 1 half-way; the weights sum to 1 at any time, so frames
//! change smoothly. The still gas is the model at the frame's time with the turbulence's
//! evolution, its solid space not otherwise moved (the flow is the motion).
//!
//! The backtrace is `steps` (rounded up to a power of two) midpoint (RK2) steps through the
//! flow's velocity sampled at the frame's time on a lattice over the gas (at most [`crate::limits::MAX_FLOW_LATTICE`]
//! nodes an axis, at least [`LATTICE_VOXELS`] voxels apart: the flow is smooth at its
//! octaves' sizes), interpolated trilinearly; its path is at most the lattice's top speed
//! times the period. It is taken once per lattice node and phase — one step, then the map
//! composed with itself (a steady flow's map over `2s` is its map over `s` twice) — and a
//! voxel's point of origin interpolated from its cell's nodes: the still gas keeps its detail to the voxel,
//! the deformation is the lattice's. No density lies inside an
//! obstacle. The velocity a bake writes in `vel` is the flow's own at each voxel
//! ([`Flow::velocity`]).

use glam::{UVec3, Vec3};
use rayon::prelude::*;

use super::Flow;
use crate::aabb::Aabb;
use crate::limits::MAX_FLOW_LATTICE as MAX_LATTICE;
use crate::noise::BLOCK_MAX;
use crate::noise_space::NoiseSpace;
use crate::vdf::{PointBlock, Vdf, VoxelBlock, densities_by_point};

/// The flow's velocity at a time, on a regular lattice, looked up trilinearly.
struct VelocityLattice {
    origin: Vec3,
    cell: f32,
    dims: UVec3,
    values: Vec<Vec3>,
}

impl VelocityLattice {
    /// `flow`'s velocity at time `t` over `region`, nodes at least `min_cell` apart: the
    /// curl of its potential by central differences over the nodes (one potential a node,
    /// where the flow's own curl takes six).
    fn new(flow: &Flow, t: f32, region: &Aabb, min_cell: f32) -> Self {
        let size = region.size().max(Vec3::splat(min_cell));
        let cell = (size.max_element() / (MAX_LATTICE - 1) as f32).max(min_cell);
        let dims = ((size / cell).ceil().as_uvec3() + UVec3::ONE).min(UVec3::splat(MAX_LATTICE));
        let origin = region.min;
        // The potential on the nodes and one more layer around them.
        let pd = dims + UVec3::splat(2);
        let potential: Vec<Vec3> = (0..(pd.x * pd.y * pd.z) as usize)
            .into_par_iter()
            .map(|i| {
                let i = i as u32;
                let (x, y, z) = (i / (pd.y * pd.z), (i / pd.z) % pd.y, i % pd.z);
                let node = UVec3::new(x, y, z).as_vec3() - Vec3::ONE;
                flow.potential(origin + node * cell, t)
            })
            .collect();
        let psi = |x: u32, y: u32, z: u32| potential[((x * pd.y + y) * pd.z + z) as usize];
        let values = (0..(dims.x * dims.y * dims.z) as usize)
            .into_par_iter()
            .map(|i| {
                let i = i as u32;
                let (x, y, z) = (
                    i / (dims.y * dims.z) + 1,
                    (i / dims.z) % dims.y + 1,
                    i % dims.z + 1,
                );
                let dx = psi(x + 1, y, z) - psi(x - 1, y, z);
                let dy = psi(x, y + 1, z) - psi(x, y - 1, z);
                let dz = psi(x, y, z + 1) - psi(x, y, z - 1);
                Vec3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x) / (2.0 * cell)
            })
            .collect();
        Self {
            origin,
            cell,
            dims,
            values,
        }
    }

    /// The largest speed on the lattice.
    fn top_speed(&self) -> f32 {
        self.values.iter().map(|v| v.length()).fold(0.0, f32::max)
    }

    /// The velocity at `p`, trilinear, clamped to the lattice.
    #[inline]
    fn at(&self, p: Vec3) -> Vec3 {
        self.lerp(&self.values, p)
    }

    /// The node `i`'s world point.
    fn node(&self, i: usize) -> Vec3 {
        let (d, i) = (self.dims, i as u32);
        let ijk = UVec3::new(i / (d.y * d.z), (i / d.z) % d.y, i % d.z);
        self.origin + ijk.as_vec3() * self.cell
    }

    /// `values` (one a node) at `p`, trilinear, clamped to the lattice.
    #[inline]
    fn lerp(&self, values: &[Vec3], p: Vec3) -> Vec3 {
        let (base, t) = self.cell(p);
        self.blend(values, base, t)
    }

    /// The cell of `p` (clamped to the lattice): its first node's offset into a node's
    /// values and the fractions along each axis.
    #[inline]
    fn cell(&self, p: Vec3) -> (usize, Vec3) {
        let c = [0, 1, 2].map(|a| self.axis_cell(a, p[a]));
        (c[0].0 + c[1].0 + c[2].0, Vec3::new(c[0].1, c[1].1, c[2].1))
    }

    /// Along axis `a`, the cell of coordinate `x` (clamped to the lattice): its first
    /// node's offset into `values` (the axis's stride times its index) and the fraction.
    #[inline]
    fn axis_cell(&self, a: usize, x: f32) -> (usize, f32) {
        let n = self.dims[a];
        let u = ((x - self.origin[a]) / self.cell).clamp(0.0, (n - 1) as f32);
        // u ≥ 0: truncation is the floor (and no call to floorf).
        let i = (u as u32).min(n.saturating_sub(2));
        (i as usize * self.stride(a), u - i as f32)
    }

    /// Offset into `values` of one step along axis `a`.
    #[inline]
    fn stride(&self, a: usize) -> usize {
        let d = self.dims;
        [(d.y * d.z) as usize, d.z as usize, 1][a]
    }

    /// The trilinear blend of the cell whose first node is `base`, at fractions `t` (no
    /// step along an axis one node long).
    #[inline]
    fn blend(&self, values: &[Vec3], base: usize, t: Vec3) -> Vec3 {
        let d = self.dims;
        let step = |a: usize| if d[a] > 1 { self.stride(a) } else { 0 };
        let (ox, oy, oz) = (step(0), step(1), step(2));
        let lerp = |a: Vec3, b: Vec3, t: f32| a + (b - a) * t;
        let edge = |o: usize| lerp(values[o], values[o + oy], t.y);
        let face = |o: usize| lerp(edge(o), edge(o + ox), t.x);
        lerp(face(base), face(base + oz), t.z)
    }
}

/// The velocity lattice's least spacing, in density voxels: the flow is smooth at its
/// octaves' sizes, and the backtrace maps are interpolated between its nodes.
pub const LATTICE_VOXELS: f32 = 2.0;

/// The most lattice nodes whose origins bound a region's sources ([`Flowing`]'s
/// `may_be_nonzero`); a larger region is bounded by the longest backtrace.
const SCANNED_NODES: usize = 4096;

/// How a gas is carried: at which time, in phases of how long, backtraced in how many
/// steps, over a velocity lattice at least how fine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Advection {
    /// The frame's time, seconds.
    pub time: f32,
    /// A phase's length, seconds.
    pub period: f32,
    /// Midpoint steps of a backtrace (rounded up to a power of two).
    pub steps: u32,
    /// The density's voxel: the lattice's nodes are at least this far apart.
    pub voxel: f32,
}

/// A model carried by a flow (the module's construction).
pub struct Flowing {
    still: Box<dyn Vdf>,
    space: NoiseSpace,
    flow: Flow,
    lattice: VelocityLattice,
    time: f32,
    /// Per phase: its weight and where each lattice node's point came from (empty when
    /// the weight is 0).
    phases: [(f32, Vec<Vec3>); 2],
    reach: f32,
}

impl Flowing {
    /// `still` (evaluated through `space`) carried by `flow` over `region` (the gas's world
    /// box) as `how` says.
    pub fn new(
        still: Box<dyn Vdf>,
        space: NoiseSpace,
        flow: Flow,
        region: &Aabb,
        how: Advection,
    ) -> Self {
        let lattice = VelocityLattice::new(&flow, how.time, region, LATTICE_VOXELS * how.voxel);
        let reach = lattice.top_speed() * how.period;
        let steps = how.steps.max(1);
        let phases = [0.0, 0.5].map(|k| {
            let age = (how.time + k * how.period).rem_euclid(how.period);
            let w = 1.0 - (2.0 * age / how.period - 1.0).abs();
            let map = if w > 0.0 {
                backtrace_map(&lattice, age, steps)
            } else {
                Vec::new()
            };
            (w, map)
        });
        Self {
            still,
            space,
            flow,
            lattice,
            time: how.time,
            phases,
            reach,
        }
    }

    /// `b` grown by the longest backtrace: where the gas at `b` may have come from.
    fn upstream(&self, b: &Aabb) -> Aabb {
        let r = Vec3::splat(self.reach);
        Aabb::new(b.min - r, b.max + r)
    }

    /// Where the gas in `region` comes from: a point's origin is its cell's nodes' origins
    /// blended with weights in [0, 1], so it lies in the box of the origins of the nodes of
    /// the cells `region` touches (over the phases that count). A region over more than
    /// [`SCANNED_NODES`] nodes is grown by the longest backtrace instead ([`Self::upstream`]).
    fn sources(&self, region: &Aabb) -> Aabb {
        let l = &self.lattice;
        let top = (l.dims - UVec3::ONE).as_vec3();
        let lo = ((region.min - l.origin) / l.cell)
            .floor()
            .clamp(Vec3::ZERO, top);
        let hi = ((region.max - l.origin) / l.cell)
            .ceil()
            .clamp(Vec3::ZERO, top);
        if !(lo.cmple(hi).all()) {
            return self.upstream(region);
        }
        let (lo, hi) = (lo.as_uvec3(), hi.as_uvec3());
        let n = hi - lo + UVec3::ONE;
        if (n.x as usize) * (n.y as usize) * (n.z as usize) > SCANNED_NODES {
            return self.upstream(region);
        }
        let mut b = Aabb::new(Vec3::INFINITY, Vec3::NEG_INFINITY);
        for (w, map) in &self.phases {
            if *w <= 0.0 {
                continue;
            }
            for x in lo.x..=hi.x {
                for y in lo.y..=hi.y {
                    let row = ((x * l.dims.y + y) * l.dims.z) as usize;
                    for p in &map[row + lo.z as usize..=row + hi.z as usize] {
                        b = Aabb::new(b.min.min(*p), b.max.max(*p));
                    }
                }
            }
        }
        // The blend's rounding: a hair more than the nodes' box.
        let pad = Vec3::splat(1e-4 * l.cell);
        Aabb::new(b.min - pad, b.max + pad)
    }

    /// The longest path a backtrace can take (world units).
    pub fn reach(&self) -> f32 {
        self.reach
    }

    /// The gas at the lattice cell `(base, t)` ([`VelocityLattice::cell`]): each phase's
    /// backtraced point there, the still gas at it, weighed by the phase.
    #[inline]
    fn phases_at(&self, base: usize, t: Vec3) -> f32 {
        let mut d = 0.0;
        for (w, map) in &self.phases {
            if *w > 0.0 {
                let x = self.lattice.blend(map, base, t);
                d += w * self.still.density(self.space.to_noise(x), x);
            }
        }
        d
    }
}

/// Where each node of `lattice` was `age` seconds ago: `steps` (rounded up to a power of
/// two, `2^k`) midpoint steps through the lattice's steady velocity, taken as one step of
/// `age / 2^k` from every node, then `k` doublings: a steady flow's map over `2s` is its
/// map over `s` twice, `Φ₂ₛ(x) = Φₛ(x) + Dₛ(Φₛ(x))`, the displacement `Dₛ = Φₛ − id`
/// interpolated between the nodes (and held at the lattice's edge, as the velocity is).
/// Two lookups and `k` lookups a node, where stepping each path takes `2 · 2^k`.
fn backtrace_map(lattice: &VelocityLattice, age: f32, steps: u32) -> Vec<Vec3> {
    let steps = steps.max(1).next_power_of_two();
    let dt = -age / steps as f32;
    let n = lattice.values.len();
    let mut map: Vec<Vec3> = (0..n)
        .into_par_iter()
        .map(|i| {
            let x = lattice.node(i);
            let mid = x + 0.5 * dt * lattice.at(x);
            x + dt * lattice.at(mid)
        })
        .collect();
    let mut displacement = vec![Vec3::ZERO; n];
    for _ in 0..steps.trailing_zeros() {
        displacement
            .par_iter_mut()
            .zip(map.par_iter())
            .enumerate()
            .for_each(|(i, (d, m))| *d = *m - lattice.node(i));
        map.par_iter_mut()
            .for_each(|m| *m += lattice.lerp(&displacement, *m));
    }
    map
}

impl Vdf for Flowing {
    fn density(&self, _pnt: Vec3, world: Vec3) -> f32 {
        if self.flow.in_obstacle(world) {
            return 0.0;
        }
        let (base, t) = self.lattice.cell(world);
        self.phases_at(base, t)
    }

    /// The block's voxels a cell of the lattice at a time: each axis's cells and fractions
    /// found once (the values are [`density`](Vdf::density)'s, bit for bit); the obstacles
    /// asked only where the block's box meets one.
    fn densities(&self, block: &VoxelBlock, out: &mut [f32]) {
        let Some(axes) = block.axes() else {
            return densities_by_point(self, block, out);
        };
        let l = &self.lattice;
        let cells: [[(usize, f32); BLOCK_MAX]; 3] = std::array::from_fn(|a| {
            let mut c = [(0, 0.0); BLOCK_MAX];
            for (c, &x) in c.iter_mut().zip(axes.world(a)) {
                *c = l.axis_cell(a, x);
            }
            c
        });
        let world = |a: usize| axes.world(a);
        let (lo, hi) = (
            Vec3::new(world(0)[0], world(1)[0], world(2)[0]),
            Vec3::new(
                world(0)[axes.dims[0] - 1],
                world(1)[axes.dims[1] - 1],
                world(2)[axes.dims[2] - 1],
            ),
        );
        let obstacles = self.flow.may_meet_obstacle(&Aabb::new(lo, hi));
        axes.for_each_at(|i, [x, y, z], w, _, inside| {
            out[i] = if !inside || (obstacles && self.flow.in_obstacle(w)) {
                0.0
            } else {
                let (cx, cy, cz) = (cells[0][x], cells[1][y], cells[2][z]);
                self.phases_at(cx.0 + cy.0 + cz.0, Vec3::new(cx.1, cy.1, cz.1))
            };
        });
    }

    fn support(&self) -> Aabb {
        let s = self.still.support();
        if s == Aabb::EVERYWHERE || s.is_empty() {
            return s;
        }
        self.upstream(&s)
    }

    fn may_be_nonzero(&self, _noise_region: &Aabb, world_region: &Aabb) -> bool {
        let grown = self.sources(world_region);
        if grown.is_empty() {
            return false;
        }
        let (a, b) = (
            self.space.to_noise(grown.min),
            self.space.to_noise(grown.max),
        );
        self.still
            .may_be_nonzero(&Aabb::new(a.min(b), a.max(b)), &grown)
    }

    fn velocity(&self, world: Vec3, _flow: Vec3) -> Vec3 {
        self.flow.velocity(world, self.time)
    }

    fn velocity_block(&self, block: &PointBlock<'_>, _flow: Vec3, out: &mut [Vec3]) {
        self.flow.velocity_block(block, self.time, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drand48::Drand48;
    use crate::flow::{FlowOctave, Obstacle};
    use crate::geometry::{Placement, Solid, SolidShape};
    use crate::noise::Turbulence;
    use crate::vdf::{BasicGas, BasicGasParams, Envelope, EnvelopeMode, Enveloped, Shaping};
    use glam::IVec3;

    /// A seeded flowing gas: basic_gas in a turbulent cylinder, rising about a sphere.
    fn flowing(seed: i64, voxel: f32) -> Flowing {
        let mut r = Drand48::seeded(seed);
        let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
        let turbulence = Turbulence::ebert(voxel * 5.0);
        let gas = BasicGas::new(
            &BasicGasParams {
                max_density: 1.0,
                exponent: u(1.0, 3.0),
                shaping: Shaping::Power,
                ..Default::default()
            },
            turbulence.clone(),
        );
        let cylinder = Solid {
            shape: SolidShape::Cylinder {
                radius: u(0.2, 0.5),
                height: 3.0,
            },
            placement: Placement::new(Vec3::new(0.0, -1.0, 0.0), Vec3::ZERO, 1.0),
        };
        let still = Enveloped::new(
            Box::new(gas),
            Envelope {
                solid: cylinder,
                mode: EnvelopeMode::Inside,
                falloff: u(0.05, 0.2),
                turbulence: u(0.0, 0.15),
            },
            turbulence,
        );
        let ball = Obstacle {
            solid: Solid {
                shape: SolidShape::Sphere {
                    radius: u(0.1, 0.3),
                },
                placement: Placement::new(Vec3::new(u(-0.1, 0.1), 0.8, 0.0), Vec3::ZERO, 1.0),
            },
            influence: 0.2,
            surface: 3.0 * voxel,
        };
        let octaves = vec![FlowOctave {
            size: u(0.2, 0.5),
            strength: u(0.05, 0.2),
            speed: 0.3,
        }];
        let flow = Flow::new(u(0.3, 1.0), Vec3::Y, Vec3::ZERO, octaves, vec![ball], voxel)
            .expect("a valid flow");
        let space = NoiseSpace {
            scale: Vec3::splat(u(2.0, 6.0)),
            translation: Vec3::new(3.0, 7.0, 5.0),
        };
        let region = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0));
        let how = Advection {
            time: u(0.0, 3.0),
            period: 2.0,
            steps: 8,
            voxel,
        };
        Flowing::new(Box::new(still), space, flow, &region, how)
    }

    #[test]
    fn a_blocks_densities_are_each_voxels_own() {
        let voxel = 0.04f32;
        let bounds = Aabb::new(Vec3::new(-0.9, 0.05, -0.9), Vec3::new(0.9, 1.9, 0.9));
        for seed in 0..6 {
            let f = flowing(seed, voxel);
            let mut r = Drand48::seeded(500 + seed);
            let mut nonzero = 0;
            for b in 0..24 {
                let mut i = |lo: i32, hi: i32| lo + (r.next_f64() * f64::from(hi - lo)) as i32;
                // Blocks across the gas, the obstacle and the bounds' edges.
                let lo = IVec3::new(i(-26, 20), i(-2, 44), i(-26, 20));
                let size = if b % 3 == 0 {
                    IVec3::new(1, 7, 3)
                } else {
                    IVec3::splat(7)
                };
                let block = VoxelBlock {
                    lo,
                    hi: lo + size,
                    voxel_size: f64::from(voxel),
                    space: &f.space,
                    bounds: &bounds,
                };
                let mut out = vec![f32::NAN; block.len()];
                f.densities(&block, &mut out);
                let mut own = vec![f32::NAN; block.len()];
                densities_by_point(&f, &block, &mut own);
                for (n, (a, b)) in out.iter().zip(&own).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "seed {seed} block {b} voxel {n}");
                    nonzero += usize::from(*a > 0.0);
                }
            }
            assert!(nonzero > 200, "seed {seed}: only {nonzero} voxels of gas");
        }
    }
}
