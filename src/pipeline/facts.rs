//! What one of our files means to a tool that imports it (Blender, a USD writer, a
//! script): the facts derived from its density grid's metadata and stored preset, so that
//! no importer repeats gasvdb's defaults or its arithmetic. `gasvdb info --json` prints
//! them as the grid's `gasvdb` object; `tools/blender/` reads nothing else.
//!
//! Everything is in the file's own units and axes: lengths × `gasvdb:scale`, and a Z-up
//! file's points turned as its grid was, (x, y, z) → (x, −z, y).

use serde::Serialize;

use crate::grid::UpAxis;
use crate::light::LightShape;
use crate::preset::{self, CameraSpec, LightSpec, PhaseLobe, Preset};
use crate::schema::{self, META_UP};
use crate::vdb::{MetaValue, VdbGrid};

/// What a gasvdb density grid is, for an importer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GasFacts {
    /// The preset's name.
    pub preset: String,
    /// The model's name.
    pub model: String,
    /// `y` or `z`: the file's up axis.
    pub up: &'static str,
    /// File units per world unit of the preset.
    pub scale: f32,
    /// What the values are (`gasvdb:density_units`).
    pub density_units: String,
    /// K: the values are K·ρ.
    pub density_scale: f32,
    /// τ per file unit: σt = τ·ρ.
    pub extinction: f32,
    /// The factor that turns a value of the grid into σt per file unit: τ / K (1 for a
    /// render-ready file).
    pub value_to_extinction: f32,
    /// Scattering albedo.
    pub albedo: f32,
    /// The phase function's lobes.
    pub phase: Vec<PhaseLobe>,
    /// PNG exposure of gasvdb's own render, stops.
    pub exposure: f32,
    /// The lights, in file units and axes: a sun's direction of travel (unit length), a
    /// point light's position, and its intensity in W/sr at file distances (the preset's
    /// times scale², so that the light on the gas is the same).
    pub lights: Vec<LightSpec>,
    /// The camera in file units and axes.
    pub camera: CameraSpec,
    /// Whether the preset has surfaces (`gasvdb export obj` writes them).
    pub surfaces: bool,
    /// Frames per second of `[animation]`.
    pub fps: f32,
    /// The first and last frame of `[animation]`.
    pub frames: [u32; 2],
    /// The frame this file is, for a frame of a sequence.
    pub frame: Option<u32>,
    /// The preset's `[emission]`, for a Principled Volume's blackbody: `None` when it has
    /// none.
    pub emission: Option<EmissionFacts>,
    /// Whether the preset has a `[color]` (its `color` grid scales the scattering colour).
    pub color: bool,
}

/// What a glowing gas's emission is, for an importer: Cycles' Principled Volume emits
/// `σ · mix(1, T⁴, intensity) · blackbody(T)` per unit length, `T = temperature_scale ×
/// the temperature grid` ([`crate::blackbody`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EmissionFacts {
    /// Blackbody Intensity per file unit: the preset's `intensity` / `scale` (emission per
    /// unit length; exact where T⁴ ≫ 1, that is wherever anything glows).
    pub intensity: f32,
    /// Kelvin per unit of the `temperature` grid: the Temperature socket to set.
    pub temperature_scale: f32,
    /// The temperature grid's name.
    pub temperature_grid: &'static str,
}

/// The facts of `grid`, or `None` for a grid gasvdb did not bake (no stored preset) or one
/// whose stored preset no longer parses.
pub fn gas_facts(grid: &VdbGrid) -> Option<GasFacts> {
    let text = grid.metadata.get(schema::META_PARAMETERS)?.as_str()?;
    let name = grid
        .metadata
        .get(schema::META_PRESET)
        .and_then(MetaValue::as_str)
        .unwrap_or("preset");
    let p = preset::parse_stored(name, "the stored preset", text, &[])
        .ok()?
        .preset;
    let float = |key: &str| match grid.metadata.get(key) {
        Some(MetaValue::Float(v)) if v.is_finite() && *v > 0.0 => Some(*v),
        Some(MetaValue::Double(v)) if v.is_finite() && *v > 0.0 => Some(*v as f32),
        _ => None,
    };
    let up = match grid.metadata.get(META_UP).and_then(MetaValue::as_str) {
        Some("z") => UpAxis::Z,
        _ => UpAxis::Y,
    };
    let scale = float(schema::META_SCALE).unwrap_or(1.0);
    let density_scale = float(schema::META_DENSITY_SCALE).unwrap_or(1.0);
    // τ per file unit as the bake recorded it (`gasvdb:extinction`), else from the preset.
    let extinction = float(schema::META_EXTINCTION).unwrap_or(p.render.extinction / scale);
    let frame = match grid.metadata.get(schema::META_FRAME) {
        Some(MetaValue::Int32(f)) if *f >= 1 => Some(*f as u32),
        _ => None,
    };
    Some(GasFacts {
        preset: name.to_string(),
        model: p.model.name().to_string(),
        up: up.name(),
        scale,
        density_units: grid
            .metadata
            .get(schema::META_DENSITY_UNITS)
            .and_then(MetaValue::as_str)
            .unwrap_or(schema::UNITS_DENSITY)
            .to_string(),
        density_scale,
        extinction,
        value_to_extinction: extinction / density_scale,
        albedo: p.render.albedo,
        phase: p.render.phase.clone(),
        exposure: p.render.exposure,
        lights: lights(&p, scale, up),
        camera: camera(&p, scale, up),
        surfaces: !p.surfaces.is_empty(),
        fps: p.animation.fps(),
        frames: p.animation.frames(),
        frame,
        emission: p.emission.as_ref().map(|e| EmissionFacts {
            intensity: e.intensity / scale,
            temperature_scale: crate::emission::TEMPERATURE_SCALE,
            temperature_grid: schema::TEMPERATURE_GRID,
        }),
        color: p.color.is_some(),
    })
}

/// A point or direction of the preset in the file's axes.
fn axes(v: [f32; 3], up: UpAxis) -> [f32; 3] {
    match up {
        UpAxis::Y => v,
        UpAxis::Z => [v[0], -v[2], v[1]],
    }
}

fn scaled(v: [f32; 3], s: f32) -> [f32; 3] {
    v.map(|c| c * s)
}

fn lights(p: &Preset, scale: f32, up: UpAxis) -> Vec<LightSpec> {
    p.lights
        .iter()
        .map(|l| match crate::scene::light(l).shape {
            LightShape::Sun { direction } => LightSpec {
                direction: Some(axes(direction.to_array(), up)),
                ..l.clone()
            },
            LightShape::Point { position } => LightSpec {
                position: Some(axes(scaled(position.to_array(), scale), up)),
                intensity: scaled(l.intensity, scale * scale),
                ..l.clone()
            },
        })
        .collect()
}

fn camera(p: &Preset, scale: f32, up: UpAxis) -> CameraSpec {
    let c = &p.camera;
    CameraSpec {
        position: axes(scaled(c.position, scale), up),
        look_at: axes(scaled(c.look_at, scale), up),
        up: axes(c.up, up),
        ..c.clone()
    }
}
