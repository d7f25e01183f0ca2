//! Mitsuba 3 export: the density as a `.vol` grid and a scene XML with the same camera,
//! lights and medium, rendered with the volumetric path tracer.
//!
//! | gasvdb | Mitsuba 3 |
//! |---|---|
//! | density grid ρ | `gridvolume` `sigma_t` from `density.vol` (binary VOL version 3, float32, x fastest) |
//! | τ | the medium's `scale` (σt = τ·ρ) |
//! | albedo a | `albedo` (σs = a·τ·ρ) |
//! | albedo a and the `color` grid c | `albedo` a `gridvolume` of a·c from `albedo.vol` (3 channels, the density's lattice) |
//! | `temperature` (emission) | none: Mitsuba 3's `heterogeneous` medium emits nothing (3.9.1 refuses an emission volume), so the export leaves the glow out and says so |
//! | phase: one HG lobe / two lobes | `hg` / `blendphase` of two `hg` |
//! | sun: direction, irradiance | `directional`: `direction`, `irradiance` |
//! | point light: position, intensity | `point`: `position`, `intensity` |
//! | pinhole camera, vertical field of view | `perspective`, `fov_axis` = `y`, `lookat` |
//! | single scattering | `volpath`, `max_depth` = 2 |
//!
//! Placement: the VOL file's bounding box is the voxels' extent (index box ± half a voxel
//! in world space), and Mitsuba puts its texels at the cell centres, so a voxel lands where
//! OpenVDB puts it. The grid is padded with one voxel of zeros on every side so that the
//! edges interpolate to 0 as OpenVDB's BoxSampler does.

use std::fmt::Write as _;

use glam::{IVec3, Vec3};

use crate::geometry::Surfaces;
use crate::grid::Grid;
use crate::light::{Light, LightShape};
use crate::preset::{CameraSpec, RenderSpec};

/// What a Mitsuba scene is made of: plain data (a render job's, which
/// [`crate::pipeline::export_mitsuba`] hands over), so that the exporter runs no job.
#[derive(Clone, Copy, Debug)]
pub struct MitsubaInput<'a> {
    /// The scene's name, for the XML's comment.
    pub name: &'a str,
    /// The density ρ.
    pub grid: &'a Grid,
    /// τ, albedo and phase.
    pub render: &'a RenderSpec,
    /// The camera.
    pub camera: &'a CameraSpec,
    /// The lights.
    pub lights: &'a [Light],
    /// The surfaces.
    pub surfaces: &'a Surfaces,
    /// The scattering colour, one grid per channel (the `color` grid), if any.
    pub color: Option<&'a [Grid; 3]>,
}

/// Magic bytes of a VOL file, then its version.
pub const VOL_MAGIC: &[u8; 3] = b"VOL";
/// VOL format version written.
pub const VOL_VERSION: u8 = 3;
/// VOL encoding: 32-bit float.
pub const VOL_FLOAT32: i32 = 1;
/// The largest grid exported (voxels, padding included).
pub const MAX_VOXELS: u64 = 1 << 28;

/// Why a job cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Something the exporter does not map.
    #[error("cannot export to Mitsuba: {0}")]
    Unsupported(String),
}

/// The exported files' contents.
pub struct MitsubaScene {
    /// `density.vol`.
    pub vol: Vec<u8>,
    /// `albedo.vol`, when the gas has a colour.
    pub albedo_vol: Option<Vec<u8>>,
    /// `scene.xml`.
    pub xml: String,
    /// One OBJ file a surface (`surface_N.obj`, world space, Y up), named in the scene.
    pub meshes: Vec<(String, String)>,
}

/// The VOL file of a grid with an axis-aligned transform.
pub fn vol_file(grid: &Grid) -> Result<Vec<u8>, ExportError> {
    vol_channels(grid, &[grid], 1.0)
}

/// A VOL file on `lattice`'s voxels (its active box, padded by one) of `channels`, each
/// value times `factor`: one channel for the density, three for the albedo.
fn vol_channels(lattice: &Grid, channels: &[&Grid], factor: f32) -> Result<Vec<u8>, ExportError> {
    let grid = lattice;
    grid.transform
        .axis_scale()
        .filter(|s| s.cmpgt(glam::DVec3::ZERO).all())
        .ok_or_else(|| {
            ExportError::Unsupported(
                "the grid's transform is not an axis-aligned positive scale".into(),
            )
        })?;
    let (lo, hi) = grid
        .tree
        .active_bbox()
        .unwrap_or((IVec3::ZERO, IVec3::ZERO));
    let (lo, hi) = (lo - IVec3::ONE, hi + IVec3::ONE);
    let n = (hi - lo + IVec3::ONE).as_u64vec3();
    if n.element_product() > MAX_VOXELS {
        return Err(ExportError::Unsupported(format!(
            "{}×{}×{} voxels is more than {MAX_VOXELS}",
            n.x, n.y, n.z
        )));
    }
    let (wlo, whi) = grid.transform.world_bounds(lo, hi);
    let mut out = Vec::with_capacity(48 + 4 * n.element_product() as usize);
    out.extend_from_slice(VOL_MAGIC);
    out.push(VOL_VERSION);
    for v in [
        VOL_FLOAT32,
        n.x as i32,
        n.y as i32,
        n.z as i32,
        channels.len() as i32,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [wlo.x, wlo.y, wlo.z, whi.x, whi.y, whi.z] {
        out.extend_from_slice(&(v as f32).to_le_bytes());
    }
    let mut accessors: Vec<_> = channels.iter().map(|g| g.tree.accessor()).collect();
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                for acc in &mut accessors {
                    let v = acc.get(IVec3::new(x, y, z)) * factor;
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    Ok(out)
}

fn v3(v: Vec3) -> String {
    format!("{}, {}, {}", v.x, v.y, v.z)
}

/// The scene of `job`, rendered with `spp` samples and `max_depth` (2 = single
/// scattering).
pub fn export(
    job: &MitsubaInput<'_>,
    spp: u32,
    max_depth: u32,
) -> Result<MitsubaScene, ExportError> {
    let vol = vol_file(job.grid)?;
    let r = &job.render;
    let albedo_vol = match job.color {
        Some([cr, cg, cb]) => Some(vol_channels(job.grid, &[cr, cg, cb], r.albedo)?),
        None => None,
    };
    let c = &job.camera;
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"utf-8\"?>");
    let _ = writeln!(
        x,
        "<!-- Written by gasvdb {} from {}. -->",
        env!("CARGO_PKG_VERSION"),
        job.name
    );
    let _ = writeln!(x, "<scene version=\"3.0.0\">");
    let _ = writeln!(
        x,
        "  <integrator type=\"volpath\">\n    <integer name=\"max_depth\" value=\"{max_depth}\"/>\n  </integrator>"
    );
    let _ = writeln!(
        x,
        "  <sensor type=\"perspective\">\n    <float name=\"fov\" value=\"{}\"/>\n    <string name=\"fov_axis\" value=\"y\"/>\n    <transform name=\"to_world\">\n      <lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>\n    </transform>\n    <sampler type=\"independent\">\n      <integer name=\"sample_count\" value=\"{spp}\"/>\n    </sampler>\n    <film type=\"hdrfilm\">\n      <integer name=\"width\" value=\"{}\"/>\n      <integer name=\"height\" value=\"{}\"/>\n      <string name=\"pixel_format\" value=\"rgba\"/>\n      <rfilter type=\"box\"/>\n    </film>\n  </sensor>",
        c.fov_deg,
        v3(Vec3::from(c.position)),
        v3(Vec3::from(c.look_at)),
        v3(Vec3::from(c.up)),
        c.width,
        c.height
    );
    for l in job.lights {
        match l.shape {
            LightShape::Sun { direction } => {
                let _ = writeln!(
                    x,
                    "  <emitter type=\"directional\">\n    <vector name=\"direction\" value=\"{}\"/>\n    <rgb name=\"irradiance\" value=\"{}\"/>\n  </emitter>",
                    v3(direction),
                    v3(l.intensity)
                );
            }
            LightShape::Point { position } => {
                let _ = writeln!(
                    x,
                    "  <emitter type=\"point\">\n    <point name=\"position\" value=\"{}\"/>\n    <rgb name=\"intensity\" value=\"{}\"/>\n  </emitter>",
                    v3(position),
                    v3(l.intensity)
                );
            }
        }
    }
    let phase = match r.phase.as_slice() {
        [one] => format!(
            "    <phase type=\"hg\">\n      <float name=\"g\" value=\"{}\"/>\n    </phase>",
            one.g
        ),
        [a, b] => format!(
            "    <phase type=\"blendphase\">\n      <float name=\"weight\" value=\"{}\"/>\n      <phase type=\"hg\">\n        <float name=\"g\" value=\"{}\"/>\n      </phase>\n      <phase type=\"hg\">\n        <float name=\"g\" value=\"{}\"/>\n      </phase>\n    </phase>",
            b.weight / (a.weight + b.weight).max(1e-12),
            a.g,
            b.g
        ),
        _ => {
            return Err(ExportError::Unsupported(
                "Mitsuba's blendphase takes at most two lobes".into(),
            ));
        }
    };
    let albedo = if albedo_vol.is_some() {
        "    <volume name=\"albedo\" type=\"gridvolume\">\n      <string name=\"filename\" value=\"albedo.vol\"/>\n      <boolean name=\"use_grid_bbox\" value=\"true\"/>\n    </volume>".to_string()
    } else {
        format!(
            "    <rgb name=\"albedo\" value=\"{a}, {a}, {a}\"/>",
            a = r.albedo
        )
    };
    let _ = writeln!(
        x,
        "  <medium type=\"heterogeneous\" id=\"gas\">\n    <volume name=\"sigma_t\" type=\"gridvolume\">\n      <string name=\"filename\" value=\"density.vol\"/>\n      <boolean name=\"use_grid_bbox\" value=\"true\"/>\n    </volume>\n    <float name=\"scale\" value=\"{}\"/>\n{albedo}\n{phase}\n  </medium>",
        r.extinction,
    );
    // The container: a null-BSDF cube over the grid's bounding box (the VOL header's).
    let b = |i: usize| {
        f32::from_le_bytes([
            vol[24 + 4 * i],
            vol[25 + 4 * i],
            vol[26 + 4 * i],
            vol[27 + 4 * i],
        ])
    };
    let (lo, hi) = (Vec3::new(b(0), b(1), b(2)), Vec3::new(b(3), b(4), b(5)));
    let _ = writeln!(
        x,
        "  <shape type=\"cube\">\n    <transform name=\"to_world\">\n      <scale value=\"{}\"/>\n      <translate value=\"{}\"/>\n    </transform>\n    <bsdf type=\"null\"/>\n    <ref name=\"interior\" id=\"gas\"/>\n  </shape>",
        v3((hi - lo) * 0.5),
        v3((hi + lo) * 0.5)
    );
    // Surfaces as meshes with diffuse BSDFs of their colours.
    let mut meshes = Vec::new();
    for (i, s) in job.surfaces.list().iter().enumerate() {
        let file = format!("surface_{i}.obj");
        let _ = writeln!(
            x,
            "  <shape type=\"obj\">\n    <string name=\"filename\" value=\"{file}\"/>\n    <bsdf type=\"diffuse\">\n      <rgb name=\"reflectance\" value=\"{}\"/>\n    </bsdf>\n  </shape>",
            v3(s.material.color)
        );
        meshes.push((file, crate::geometry::surface_obj(s)));
    }
    let _ = writeln!(x, "</scene>");
    Ok(MitsubaScene {
        vol,
        albedo_vol,
        xml: x,
        meshes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;

    #[test]
    fn vol_header_bounds_and_order() {
        let mut g = Grid::new(Transform::uniform(0.5));
        g.tree.set(IVec3::new(0, 0, 0), 1.0);
        g.tree.set(IVec3::new(2, 1, 0), 2.0);
        let v = vol_file(&g).unwrap();
        assert_eq!(&v[..4], b"VOL\x03");
        let i = |k: usize| i32::from_le_bytes(v[4 + 4 * k..8 + 4 * k].try_into().unwrap());
        assert_eq!((i(0), i(1), i(2), i(3), i(4)), (1, 5, 4, 3, 1));
        let f = |k: usize| f32::from_le_bytes(v[24 + 4 * k..28 + 4 * k].try_into().unwrap());
        // Index −1..3 on x at 0.5: world −0.75..1.75.
        assert_eq!((f(0), f(3)), (-0.75, 1.75));
        // x fastest: voxel (2, 1, 0) is at ((z·ny + y)·nx + x) with the padding offset of 1.
        let at = |x: usize, y: usize, z: usize| {
            f32::from_le_bytes(
                v[48 + 4 * ((z * 4 + y) * 5 + x)..52 + 4 * ((z * 4 + y) * 5 + x)]
                    .try_into()
                    .unwrap(),
            )
        };
        assert_eq!(at(1, 1, 1), 1.0);
        assert_eq!(at(3, 2, 1), 2.0);
        assert_eq!(at(0, 0, 0), 0.0);
    }
}
