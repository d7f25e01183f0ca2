//! A dense copy of a density field: the one copy every shadow table of a bake is built
//! from (every light and every sizing candidate), so that a table cell costs a few
//! array reads rather than a walk of the sparse tree per density sample.
//!
//! The copy's lattice is a grid's own voxels over its active box plus one voxel of margin
//! ([`DensityField::dense_copy`]): its trilinear value is the [`crate::grid::BoxSampler`]'s
//! exactly. The procedural model has no copy (it is evaluated where it is sampled), nor
//! has a grid of more than [`MAX_CELLS`] in its box (it is sampled through its tree).

#[cfg(doc)]
use super::DensityField;
use super::Sample;
use glam::{Mat3, UVec3, Vec3};

/// Most cells a copy holds (256 MiB of f32); a larger field is copied coarser.
pub const MAX_CELLS: u64 = 1 << 26;

/// The dense copy: values on a lattice, x slowest, with an affine map from world space.
#[derive(Clone, Debug)]
pub struct DenseDensity {
    /// World → lattice index (columns of the linear part, then the translation).
    linear: Mat3,
    translation: Vec3,
    /// World length of one lattice step along each lattice axis.
    step: f32,
    dims: UVec3,
    values: Vec<f32>,
}

impl DenseDensity {
    /// A copy from its parts: `world_to_index` as a linear part and translation, the world
    /// step of one lattice cell, the lattice's dims and its values (x slowest). The values
    /// on the lattice's outer layer must be those outside the data (the density's
    /// background), which is what a point outside the lattice reads.
    pub fn from_parts(
        linear: Mat3,
        translation: Vec3,
        step: f32,
        dims: UVec3,
        values: Vec<f32>,
    ) -> Option<DenseDensity> {
        let n = dims.x as usize * dims.y as usize * dims.z as usize;
        (values.len() == n && dims.cmpge(UVec3::splat(2)).all()).then_some(DenseDensity {
            linear,
            translation,
            step,
            dims,
            values,
        })
    }

    /// Lattice points per axis.
    pub fn dims(&self) -> UVec3 {
        self.dims
    }

    /// The world length of a lattice step (the shortest, for a grid's anisotropic voxels).
    pub fn step(&self) -> f32 {
        self.step
    }

    /// The lattice index of world point `p`.
    #[inline]
    pub fn to_index(&self, p: Vec3) -> Vec3 {
        self.linear * p + self.translation
    }

    /// World → lattice index: the linear part.
    pub fn linear(&self) -> Mat3 {
        self.linear
    }

    /// World → lattice index: the translation.
    pub fn translation(&self) -> Vec3 {
        self.translation
    }

    /// The trilinear value at lattice index point `x`; outside the lattice, the value of
    /// its nearest face (the margin: the density's background).
    #[inline]
    pub fn at_index(&self, x: Vec3) -> f32 {
        if self.values.is_empty() {
            return 0.0;
        }
        let top = (self.dims - UVec3::ONE).as_vec3();
        let x = x.clamp(Vec3::ZERO, top);
        let i = x.as_uvec3().min(self.dims - UVec3::splat(2));
        let t = x - i.as_vec3();
        let (ny, nz) = (self.dims.y as usize, self.dims.z as usize);
        let o = (i.x as usize * ny + i.y as usize) * nz + i.z as usize;
        let v = &self.values;
        let (sx, sy) = (ny * nz, nz);
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let z00 = lerp(v[o], v[o + 1], t.z);
        let z01 = lerp(v[o + sy], v[o + sy + 1], t.z);
        let z10 = lerp(v[o + sx], v[o + sx + 1], t.z);
        let z11 = lerp(v[o + sx + sy], v[o + sx + sy + 1], t.z);
        lerp(lerp(z00, z01, t.y), lerp(z10, z11, t.y), t.x)
    }

    /// A sampler of the copy (it keeps no state: the copy is its own cache).
    pub fn sampler(&self) -> DenseSampler<'_> {
        DenseSampler(self)
    }

    /// Calls `f(first, last)` for each run of lattice points along z whose values are not
    /// 0 (both ends included), x slowest.
    pub fn for_each_nonzero_run(&self, mut f: impl FnMut(UVec3, UVec3)) {
        let (ny, nz) = (self.dims.y as usize, self.dims.z as usize);
        for (r, row) in self.values.chunks_exact(nz.max(1)).enumerate() {
            let (x, y) = ((r / ny) as u32, (r % ny) as u32);
            let mut k = 0;
            while k < nz {
                if row[k] == 0.0 {
                    k += 1;
                    continue;
                }
                let start = k;
                while k < nz && row[k] != 0.0 {
                    k += 1;
                }
                f(
                    UVec3::new(x, y, start as u32),
                    UVec3::new(x, y, (k - 1) as u32),
                );
            }
        }
    }
}

/// Samples a [`DenseDensity`].
#[derive(Clone, Copy)]
pub struct DenseSampler<'a>(&'a DenseDensity);

impl Sample for DenseSampler<'_> {
    #[inline]
    fn density(&mut self, p: Vec3) -> f32 {
        self.0.at_index(self.0.to_index(p))
    }

    #[inline]
    fn local(&self, p: Vec3) -> Vec3 {
        self.0.to_index(p)
    }

    #[inline]
    fn density_local(&mut self, x: Vec3) -> f32 {
        self.0.at_index(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{DensityField, GridField};
    use crate::grid::{Grid, Transform};
    use glam::IVec3;

    #[test]
    fn a_grids_copy_samples_as_the_grid_does() {
        let mut grid = Grid::new(Transform::uniform(0.25));
        for (n, ijk) in [(0, 0, 0), (7, 8, 9), (8, 7, 3), (-5, 2, 15), (3, 3, 3)]
            .into_iter()
            .enumerate()
        {
            grid.tree
                .set(IVec3::new(ijk.0, ijk.1, ijk.2), 0.5 + n as f32 * 0.25);
        }
        let field = GridField::new(&grid);
        let copy = field.dense_copy().unwrap();
        let mut a = field.sampler();
        let mut b = copy.sampler();
        for n in 0..2000 {
            let u = |k: u32| ((n * 7919 + k * 104_729) % 1000) as f32 / 1000.0;
            let p = Vec3::new(u(1) * 6.0 - 2.0, u(2) * 4.0 - 1.0, u(3) * 6.0 - 1.0);
            let (x, y) = (a.density(p), b.density(p));
            assert!((x - y).abs() < 1e-6, "{p}: grid {x}, copy {y}");
        }
    }
}
