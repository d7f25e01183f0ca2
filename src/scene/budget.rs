//! Budgets checked before work starts: the memory a job will need (grid, shadow tables,
//! image) and the work along its rays, estimated from the validated scene and refused up
//! front with a message that names the key, the estimate and the limit.
//!
//! The grid's estimate is an upper bound: every leaf of the object's bounds that the
//! model's support box does not rule out, stored. The tables' is exact (4 bytes a point,
//! twice that while a bake writes them). A grid read from a file is already in memory and
//! is budgeted by what it holds.

use crate::grid::Leaf;
use crate::limits::{MAX_SAMPLES_PER_RAY, human_bytes};
use crate::preset::{CameraSpec, Preset, RenderSpec};
use crate::solid_space::GasObject;

/// Memory of one stored leaf, with its share of the tree's nodes.
const LEAF_BYTES: u64 = std::mem::size_of::<Leaf>() as u64 + 16;
/// Memory of one table point.
const TABLE_POINT_BYTES: u64 = 4;
/// Memory of one pixel: the image, the EXR or PNG being encoded.
const PIXEL_BYTES: u64 = 48;
/// Memory of the process before any grid: the program, its threads' stacks, the noise
/// lattice and tables, the preset (measured: 31 MiB peak for a bake of 8³ voxels).
pub const PROCESS_BYTES: u64 = 48 << 20;

/// A job that would need more than it may have: the key whose value costs the most, and
/// the estimate against the limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}key `{key}` {message}", origin.as_deref().map(|o| format!("{o}: ")).unwrap_or_default())]
pub struct BudgetError {
    /// Where the key is set (a preset file, `preset NAME`, a `.vdb` file), when known.
    pub origin: Option<String>,
    /// The preset key to change.
    pub key: String,
    /// Its value, what it needs, and the limit.
    pub message: String,
}

impl BudgetError {
    /// The error with the origin of its key.
    pub fn in_origin(self, origin: &str) -> BudgetError {
        BudgetError {
            origin: Some(origin.to_string()),
            ..self
        }
    }
}

/// One part of an estimate: the key that sets it, its value, bytes, and how it is made up.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The preset key whose value decides this part.
    pub key: String,
    /// Its value, as written.
    pub value: String,
    /// Bytes.
    pub bytes: u64,
    /// How the bytes are made up.
    pub detail: String,
}

/// The memory a job is estimated to need, part by part.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimate {
    /// The parts.
    pub parts: Vec<Part>,
}

impl Estimate {
    /// All parts together.
    pub fn total(&self) -> u64 {
        self.parts.iter().map(|p| p.bytes).sum()
    }

    /// Adds a part.
    pub fn add(&mut self, key: &str, value: impl ToString, bytes: u64, detail: String) {
        self.parts.push(Part {
            key: key.to_string(),
            value: value.to_string(),
            bytes,
            detail,
        });
    }

    /// Refuses the job when the total exceeds `limit`, naming the costliest part.
    pub fn check(&self, limit: u64) -> Result<(), BudgetError> {
        let total = self.total();
        if total <= limit {
            return Ok(());
        }
        let worst = self
            .parts
            .iter()
            .max_by_key(|p| p.bytes)
            .cloned()
            .unwrap_or(Part {
                key: "?".into(),
                value: String::new(),
                bytes: total,
                detail: String::new(),
            });
        let detail = if worst.detail.is_empty() {
            String::new()
        } else {
            format!(" ({})", worst.detail)
        };
        Err(BudgetError {
            origin: None,
            key: worst.key,
            message: format!(
                "= {} needs {}{detail}: the job would need {} in all, more than the memory limit of {} (the `max_memory` option, `--max-memory` on the command line)",
                worst.value,
                human_bytes(worst.bytes),
                human_bytes(total),
                human_bytes(limit)
            ),
        })
    }
}

/// The grid key of a preset and its value, for messages.
fn grid_key(p: &Preset) -> (&'static str, String) {
    match (p.grid.voxel_size, p.grid.resolution) {
        (Some(v), _) => ("grid.voxel_size", v.to_string()),
        (None, Some(r)) => ("grid.resolution", r.to_string()),
        (None, None) => (
            "grid.resolution",
            format!("{} (default)", crate::limits::DEFAULT_RESOLUTION),
        ),
    }
}

/// The leaves of 8³ voxels of `voxel_size` that cover box `b`.
fn leaves(b: &crate::aabb::Aabb, voxel_size: f32) -> u64 {
    if b.is_empty() {
        return 0;
    }
    let lo = (b.min / voxel_size).floor().as_ivec3();
    let hi = (b.max / voxel_size).ceil().as_ivec3();
    crate::grid::leaves_covering(lo, hi)
}

/// Adds the baked grid's upper bound: the leaves of `gas`'s bounds (the preset's box
/// clipped to the model's support) at `voxel_size`, all stored, and the tree's nodes over
/// the preset's whole box.
pub fn add_grid(estimate: &mut Estimate, p: &Preset, gas: &GasObject, voxel_size: f32) {
    estimate.add(
        "max_memory",
        "(the process)",
        PROCESS_BYTES,
        "the program, its threads, the noise tables".into(),
    );
    let stored = leaves(&gas.bounds(), voxel_size);
    let visited = leaves(&p.bounds(), voxel_size);
    let (key, value) = grid_key(p);
    estimate.add(
        key,
        value,
        stored * LEAF_BYTES + visited * 16,
        format!(
            "at most {stored} leaves of 8³ voxels of {voxel_size}, {} each",
            human_bytes(LEAF_BYTES)
        ),
    );
    add_meshes(estimate, p);
    add_flow(estimate, p, voxel_size);
}

/// Adds a `[flow]`'s lattices ([`crate::flow::Flowing`]): the velocity, the potential it is
/// the curl of (one more node a side) and each phase's map, one vector a node, over the
/// preset's box at the lattice's spacing.
fn add_flow(estimate: &mut Estimate, p: &Preset, voxel_size: f32) {
    if p.flow.is_none() {
        return;
    }
    let size = p.bounds().size();
    let cell = (size.max_element() / (crate::limits::MAX_FLOW_LATTICE - 1) as f32)
        .max(crate::flow::LATTICE_VOXELS * voxel_size);
    let max = f64::from(crate::limits::MAX_FLOW_LATTICE);
    let nodes: f64 = (size / cell.max(f32::MIN_POSITIVE))
        .to_array()
        .iter()
        .map(|&n| (f64::from(n).ceil() + 3.0).min(max + 2.0))
        .product();
    estimate.add(
        "flow",
        "(the lattices)",
        (4.0 * 12.0 * nodes) as u64,
        format!("the flow's velocity, potential and two phases' maps over {nodes:.0} nodes"),
    );
}

/// The grids a bake writes beside its density, each asked for: the glow grids of a flame
/// (`flame`, of the flame's own bounds, and the `temperature` made from it), the `color`
/// vectors of the density's voxels, and a frame's `vel` vectors.
#[derive(Clone, Copy)]
pub struct OtherGrids<'a> {
    /// The flame's gas object, when `flame` or `temperature` is written.
    pub flame: Option<&'a GasObject>,
    /// Whether `color` is written.
    pub color: bool,
    /// Whether `vel` is written.
    pub velocity: bool,
}

/// Adds the upper bound of the grids a bake writes beside the density (`others`), at their
/// peak while they are made: the flame's grid, the temperature made from it and one turned
/// copy (3 float grids of the flame's bounds); the colour's three channels, their turned
/// copies and the vectors they are joined into (8 floats a voxel of the density's bounds:
/// coloured-fog's measured peak is 7 above patchy-fog's); a frame's velocity vectors (3
/// floats a voxel). Without them a glowing or coloured gas was
/// estimated as its density alone.
pub fn add_other_grids(
    estimate: &mut Estimate,
    p: &Preset,
    gas: &GasObject,
    voxel_size: f32,
    others: OtherGrids<'_>,
) {
    let (key, value) = grid_key(p);
    let stored = leaves(&gas.bounds(), voxel_size);
    if let Some(flame) = others.flame {
        let n = leaves(&flame.bounds(), voxel_size);
        estimate.add(
            key,
            value.clone(),
            3 * n * LEAF_BYTES,
            format!("the flame and temperature grids: at most {n} leaves each, and a turned copy"),
        );
    }
    if others.color {
        estimate.add(
            key,
            value.clone(),
            8 * stored * LEAF_BYTES,
            format!("the color grid: 3 channels of at most {stored} leaves, turned copies and the joined vectors"),
        );
    }
    if others.velocity {
        estimate.add(
            key,
            value,
            3 * stored * LEAF_BYTES,
            format!("the vel grid: vectors on at most {stored} leaves"),
        );
    }
}

/// A mesh of a preset: its key, the mesh if loaded, and its file.
type MeshRef<'a> = (
    String,
    &'a Option<std::sync::Arc<crate::geometry::TriangleMesh>>,
    &'a Option<String>,
);

/// Adds the meshes the preset loaded (`[shape]`, `[vessel]`, mesh surfaces) with their
/// acceleration structures.
fn add_meshes(estimate: &mut Estimate, p: &Preset) {
    let mut meshes: Vec<MeshRef> = Vec::new();
    if let Some(s) = &p.shape {
        meshes.push(("shape.mesh".into(), &s.loaded, &s.mesh));
    }
    if let Some(v) = &p.vessel {
        meshes.push(("vessel.mesh".into(), &v.loaded, &v.mesh));
    }
    for (i, s) in p.surfaces.iter().enumerate() {
        meshes.push((format!("surface[{i}].mesh"), &s.loaded, &s.mesh));
    }
    for (key, loaded, reference) in meshes {
        if let Some(m) = loaded {
            estimate.add(
                &key,
                reference.clone().unwrap_or_else(|| "(arrays)".into()),
                m.memory(),
                format!("{} triangles", m.triangles().len()),
            );
        }
    }
}

/// Adds the shadow tables: one per light, `copies` arrays of `N³` points each (2 while a
/// bake writes them as grids, 1 in a render).
pub fn add_tables(estimate: &mut Estimate, render: &RenderSpec, lights: usize, copies: u64) {
    if lights == 0 {
        return;
    }
    let n = u64::from(
        render
            .shadow_resolution
            .unwrap_or(crate::limits::AUTO_SHADOW_RESOLUTION_MAX),
    );
    let per_light = n.pow(3) * TABLE_POINT_BYTES * copies;
    estimate.add(
        "render.shadow_resolution",
        n,
        per_light * lights as u64,
        format!(
            "{} per light, {lights} light{}",
            human_bytes(per_light),
            if lights == 1 { "" } else { "s" }
        ),
    );
}

/// Adds what building a bake's shadow tables holds beside the grid: the dense copy of the
/// density every table is built from (the voxels of `gas`'s bounds and a margin, at most
/// [`crate::field::MAX_DENSE_CELLS`] floats), and the sizing's occupancy and candidate
/// tables, 1.25 times the grid's leaves (measured: patchy-fog's peak at 512 and 800 is
/// 0.97 and 0.82 of the estimate with them, 1.27 of it without).
pub fn add_dense_copy(estimate: &mut Estimate, p: &Preset, gas: &GasObject, voxel_size: f32) {
    let b = gas.bounds();
    if b.is_empty() {
        return;
    }
    let (key, value) = grid_key(p);
    let stored = leaves(&b, voxel_size);
    estimate.add(
        key,
        value.clone(),
        stored * LEAF_BYTES * 5 / 4,
        format!("the shadow tables' occupancy and sizing: {stored} leaves' worth"),
    );
    let cells = ((b.max - b.min) / voxel_size)
        .ceil()
        .as_uvec3()
        .saturating_add(glam::UVec3::splat(3));
    let n = (u64::from(cells.x) * u64::from(cells.y) * u64::from(cells.z))
        .min(crate::field::MAX_DENSE_CELLS);
    estimate.add(
        key,
        value,
        n * 4,
        format!("the dense copy the shadow tables are built from: {n} floats"),
    );
}

/// Adds the image.
pub fn add_image(estimate: &mut Estimate, camera: &CameraSpec) {
    let pixels = camera.width as u64 * camera.height as u64;
    estimate.add(
        "camera.width",
        format!("{} (× {})", camera.width, camera.height),
        pixels * PIXEL_BYTES,
        format!("{pixels} pixels"),
    );
}

/// Refuses march and shadow steps that would take more than [`MAX_SAMPLES_PER_RAY`] steps
/// along the longest ray through the gas's box (its diagonal, `length`); the default step
/// (a voxel) is named after what sets it, `default_from` (`grid.resolution` for a preset,
/// the file's voxel size for a file).
pub fn check_steps(
    render: &RenderSpec,
    length: f32,
    default_step: f32,
    default_from: &str,
    traced: bool,
) -> Result<(), BudgetError> {
    let step = render.step.unwrap_or(default_step);
    let mut checks = vec![(
        if render.step.is_some() {
            "render.step"
        } else {
            default_from
        },
        step,
    )];
    if traced {
        checks.push(("render.shadow_step", render.shadow_step.unwrap_or(step)));
    }
    for (key, step) in checks {
        let samples = length as f64 / step as f64;
        if samples.is_nan() || samples > MAX_SAMPLES_PER_RAY {
            let least = (length as f64 / MAX_SAMPLES_PER_RAY) as f32;
            return Err(BudgetError {
                origin: None,
                key: key.to_string(),
                message: format!(
                    "= {step} gives {samples:.3e} steps along the longest ray through the gas ({length}), more than the limit of {MAX_SAMPLES_PER_RAY:e}: use a step of at least {least:e}"
                ),
            });
        }
    }
    Ok(())
}
