//! Every preset key outside the models' own tables (`src/vdf/`), described once: the
//! sections `object`, `grid`, `animation`, `render`, `camera`, `light[]` and `surface[]`
//! ([`crate::params`]). The validation checks each key's own range from these tables;
//! what keys imply together (a box with its max above its min, leaves, noise-space reach,
//! the largest density) stays in `validate.rs`. [`schema`] lists every key with its
//! default, for the Python package and the Blender extension.

use serde::Serialize;

use crate::limits::*;
use crate::params::{Key, KeyInfo, MESH_DIGEST, Range, Type, describe, key, optional};

const WORLD: &str = "world units";
const NOISE: &str = "noise units";
const UNIT_NONE: &str = "";

/// The placement keys of surfaces, shapes and vessels.
const POSITION: Key = key(
    "position",
    Type::Vec3,
    Range::Within(MAX_WORLD_COORDINATE as f64),
    WORLD,
    "world position of the local origin",
);
const ROTATION: Key = key(
    "rotation_deg",
    Type::Vec3,
    Range::Within(1.0e4),
    "degrees",
    "rotation about x, then y, then z",
);
const SCALE: Key = key(
    "scale",
    Type::Float,
    Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
    UNIT_NONE,
    "uniform scale",
);
/// A size of a shape or a surface (a radius, a height).
const fn size(name: &'static str, doc: &'static str) -> Key {
    optional(
        name,
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        doc,
    )
}
/// The `mesh` key: an OBJ file.
const fn mesh_key(doc: &'static str) -> Key {
    optional("mesh", Type::Text, Range::Finite, UNIT_NONE, doc)
}
/// The `[shape]` section: the envelope of the gas (`crate::vdf::Envelope`).
pub(super) const SHAPE: &[Key] = &[
    key(
        "kind",
        Type::Choice(&["mesh", "sphere", "box", "cylinder", "torus"]),
        Range::Finite,
        UNIT_NONE,
        "the solid the gas fills",
    ),
    mesh_key("mesh: the Wavefront OBJ file, in world units (relative to the preset's file)"),
    MESH_DIGEST,
    POSITION,
    ROTATION,
    SCALE,
    size("radius", "sphere, cylinder: radius"),
    optional(
        "half_extents",
        Type::Vec3,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "box: half extents",
    ),
    size(
        "height",
        "cylinder: height (from its base at the local origin)",
    ),
    size("major_radius", "torus: ring radius"),
    size("minor_radius", "torus: tube radius"),
    key(
        "mode",
        Type::Choice(&["inside", "shell"]),
        Range::Finite,
        UNIT_NONE,
        "inside: the gas fills the solid; shell: a layer of `thickness` about its surface",
    ),
    key(
        "falloff",
        Type::Float,
        Range::Between(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "depth over which the density ramps from 0 at the edge to full (the chapter's ease)",
    ),
    size(
        "thickness",
        "shell: half width of the layer on either side of the surface",
    ),
    key(
        "turbulence",
        Type::Float,
        Range::Between(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "how far the turbulence moves the edge either way (a hypertexture's edge)",
    ),
];

/// The `[vessel]` section: what the steam rises from, or a flame burns over.
pub(super) const VESSEL: &[Key] = &[
    key(
        "kind",
        Type::Choice(&["mesh", "disk"]),
        Range::Finite,
        UNIT_NONE,
        "a mesh whose opening is found below its top, or the disk of the opening itself",
    ),
    mesh_key("mesh: the Wavefront OBJ file, Y up (relative to the preset's file)"),
    MESH_DIGEST,
    POSITION,
    ROTATION,
    SCALE,
    size("radius", "disk: radius of the opening"),
    key(
        "spread",
        Type::Float,
        Range::Above(0.0),
        UNIT_NONE,
        "the radius of the steam, the soot or the flame over the opening's",
    ),
];

/// The `[object]` section.
pub(super) const OBJECT: &[Key] = &[
    key(
        "bounds_min",
        Type::Vec3,
        Range::Within(MAX_WORLD_COORDINATE as f64),
        WORLD,
        "lowest corner of the gas's box (the density is 0 outside)",
    ),
    key(
        "bounds_max",
        Type::Vec3,
        Range::Within(MAX_WORLD_COORDINATE as f64),
        WORLD,
        "highest corner of the gas's box",
    ),
    key(
        "noise_scale",
        Type::Vec3,
        Range::NonZero,
        "noise units per world unit",
        "the solid space's scale: pnt = pnt_world · noise_scale + noise_translation",
    ),
    key(
        "noise_translation",
        Type::Vec3,
        Range::Within(MAX_NOISE_COORDINATE as f64),
        NOISE,
        "added to the scaled point: where the object sits in noise space",
    ),
    optional(
        "pixel_size",
        Type::Float,
        Range::AtLeast(MIN_PIXEL_SIZE as f64),
        NOISE,
        "the turbulence's pixel size (its finest octave); by default one voxel in noise space",
    ),
    optional(
        "noise_seed",
        Type::Int,
        Range::Finite,
        UNIT_NONE,
        "srand48 seed of the 64³ noise lattice; by default the book's unseeded lattice",
    ),
];

/// The `[grid]` section.
pub(super) const GRID: &[Key] = &[
    optional(
        "resolution",
        Type::Int,
        Range::Between(MIN_RESOLUTION as f64, MAX_RESOLUTION as f64),
        "voxels",
        "voxels along the longest axis of the bounds (default 128)",
    ),
    optional(
        "voxel_size",
        Type::Float,
        Range::Above(0.0),
        WORLD,
        "world size of a voxel (instead of resolution)",
    ),
];

/// The `[animation]` section.
pub(super) const ANIMATION: &[Key] = &[
    optional(
        "fps",
        Type::Float,
        Range::AboveTo(0.0, MAX_FPS as f64),
        "frames per second",
        "frame rate: frame f is at (f − 1) / fps seconds (default 24)",
    ),
    optional(
        "frames",
        Type::FramePair,
        Range::Between(1.0, MAX_FRAME as f64),
        "frames",
        "the first and last frame a sequence makes by default ([1, 48])",
    ),
    optional(
        "velocity",
        Type::Vec3,
        Range::Within(MAX_NOISE_SPEED as f64),
        "noise units per second",
        "how fast the gas's features move with the flow (default: the model's)",
    ),
    optional(
        "evolution",
        Type::Float,
        Range::Between(0.0, MAX_NOISE_SPEED as f64),
        "noise units per second",
        "how fast the turbulence changes relative to the flow (default: the model's)",
    ),
];

/// The `[render]` section.
pub(super) const RENDER: &[Key] = &[
    key(
        "extinction",
        Type::Float,
        Range::Between(0.0, MAX_EXTINCTION as f64),
        "per world unit",
        "τ: σt = τ·ρ",
    )
    .soft(0.0, 100.0),
    key(
        "albedo",
        Type::Float,
        Range::Between(0.0, 1.0),
        UNIT_NONE,
        "scattering albedo a: σs = a·τ·ρ",
    ),
    key(
        "phase",
        Type::Lobes,
        Range::Open(-1.0, 1.0),
        UNIT_NONE,
        "Henyey-Greenstein lobes { weight, g }, weights summing to 1",
    ),
    key(
        "ambient",
        Type::Color,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "ambient light for higher-order scattering (linear RGB)",
    ),
    key(
        "background",
        Type::Color,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "background colour (linear RGB)",
    ),
    key(
        "background_attenuation",
        Type::Float,
        Range::Between(0.0, MAX_EXTINCTION as f64),
        "per world unit",
        "atmospheric attenuation of the background",
    ),
    key(
        "spp",
        Type::Int,
        Range::Between(1.0, MAX_SPP as f64),
        "samples per pixel",
        "stratified samples per pixel",
    )
    .soft(1.0, 64.0),
    optional(
        "step",
        Type::Float,
        Range::Above(0.0),
        WORLD,
        "march step (default one voxel)",
    ),
    optional(
        "shadow_step",
        Type::Float,
        Range::Above(0.0),
        WORLD,
        "step of traced shadow rays (default the march step)",
    ),
    key(
        "min_transmittance",
        Type::Float,
        Range::BelowFrom(0.0, 1.0),
        UNIT_NONE,
        "below this transmittance a ray plays Russian roulette",
    ),
    optional(
        "shadow_resolution",
        Type::Int,
        Range::Between(MIN_SHADOW_RESOLUTION as f64, MAX_SHADOW_RESOLUTION as f64),
        "points per axis",
        "shadow-table size (default: sized by accuracy)",
    ),
    key(
        "shadow_tolerance",
        Type::Float,
        Range::Open(0.0, 1.0),
        UNIT_NONE,
        "relative error a table sized by accuracy may have",
    ),
    key(
        "exposure",
        Type::Float,
        Range::Between(-(MAX_EXPOSURE_STOPS as f64), MAX_EXPOSURE_STOPS as f64),
        "stops",
        "PNG exposure",
    ),
    key(
        "bounces",
        Type::Int,
        Range::Between(0.0, crate::limits::MAX_BOUNCES as f64),
        "",
        "volume bounces after the first scattering (multiple scattering; 0: the chapter's single scattering)",
    ),
];

/// The `[camera]` section.
pub(super) const CAMERA: &[Key] = &[
    key(
        "position",
        Type::Vec3,
        Range::Within(MAX_WORLD_COORDINATE as f64),
        WORLD,
        "the eye",
    ),
    key(
        "look_at",
        Type::Vec3,
        Range::Within(MAX_WORLD_COORDINATE as f64),
        WORLD,
        "the point looked at",
    ),
    key(
        "up",
        Type::Vec3,
        Range::Finite,
        UNIT_NONE,
        "the up direction",
    ),
    key(
        "fov_deg",
        Type::Float,
        Range::Open(0.0, MAX_FOV_DEG as f64),
        "degrees",
        "vertical field of view",
    )
    .soft(10.0, 120.0),
    key(
        "width",
        Type::Int,
        Range::Between(1.0, MAX_IMAGE_SIDE as f64),
        "pixels",
        "image width",
    ),
    key(
        "height",
        Type::Int,
        Range::Between(1.0, MAX_IMAGE_SIDE as f64),
        "pixels",
        "image height",
    ),
];

/// A `[[light]]` entry.
pub(super) const LIGHT: &[Key] = &[
    key(
        "name",
        Type::Text,
        Range::Finite,
        UNIT_NONE,
        "a unique name (its shadow grid is shadow.NAME)",
    ),
    key(
        "type",
        Type::Choice(&["sun", "point"]),
        Range::Finite,
        UNIT_NONE,
        "a sun (at infinity) or a point light",
    ),
    optional(
        "direction",
        Type::Vec3,
        Range::Finite,
        UNIT_NONE,
        "a sun's direction of travel",
    ),
    optional(
        "position",
        Type::Vec3,
        Range::Within(MAX_WORLD_COORDINATE as f64),
        WORLD,
        "a point light's position",
    ),
    key(
        "intensity",
        Type::Color,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "RGB: a sun's irradiance, a point light's intensity (W/sr)",
    ),
];

/// A `[[surface]]` entry (each kind takes some of the shape keys).
pub(super) const SURFACE: &[Key] = &[
    key(
        "type",
        Type::Choice(&[
            "plane", "disk", "sphere", "box", "cylinder", "torus", "teacup", "mesh",
        ]),
        Range::Finite,
        UNIT_NONE,
        "the shape",
    ),
    POSITION,
    ROTATION,
    SCALE,
    key(
        "color",
        Type::Color,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "diffuse colour (linear RGB)",
    ),
    key(
        "specular",
        Type::Float,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "strength of a Blinn-Phong highlight",
    ),
    key(
        "shininess",
        Type::Float,
        Range::AtLeast(0.0),
        UNIT_NONE,
        "Blinn-Phong exponent",
    ),
    optional(
        "size",
        Type::Vec2,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "plane: half extents [x, z] (omit for an infinite plane)",
    ),
    optional(
        "radius",
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "disk, sphere, cylinder, teacup: radius",
    ),
    optional(
        "inner_radius",
        Type::Float,
        Range::AtLeast(0.0),
        WORLD,
        "disk: radius of the hole",
    ),
    optional(
        "half_extents",
        Type::Vec3,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "box: half extents",
    ),
    optional(
        "height",
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "cylinder, teacup: height",
    ),
    optional(
        "capped",
        Type::Bool,
        Range::Finite,
        UNIT_NONE,
        "cylinder: closed ends",
    ),
    optional(
        "major_radius",
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "torus: ring radius",
    ),
    optional(
        "minor_radius",
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "torus: tube radius",
    ),
    optional(
        "wall",
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "teacup: wall thickness",
    ),
    optional(
        "tea_level",
        Type::Float,
        Range::AtLeast(0.0),
        WORLD,
        "teacup: height of the tea above the cup's base",
    ),
    optional(
        "tea_color",
        Type::Color,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "teacup: colour of the tea",
    ),
    optional(
        "saucer_radius",
        Type::Float,
        Range::AboveTo(0.0, MAX_WORLD_COORDINATE as f64),
        WORLD,
        "teacup: radius of the saucer",
    ),
    optional(
        "table_color",
        Type::Color,
        Range::Between(0.0, MAX_RADIANCE as f64),
        UNIT_NONE,
        "teacup: colour of the table",
    ),
    optional(
        "table",
        Type::Bool,
        Range::Finite,
        UNIT_NONE,
        "teacup: whether a table carries the saucer",
    ),
    mesh_key("mesh: the Wavefront OBJ file, in world units (relative to the preset's file)"),
];

/// The defaults serde gives a section: `minimal` (the section with only its required keys)
/// read and written back, those keys (`drop`) taken out again.
fn defaults_of<T: serde::de::DeserializeOwned + Serialize>(
    minimal: &str,
    drop: &[&str],
) -> toml::Value {
    let mut v = toml::from_str::<T>(minimal)
        .ok()
        .and_then(|t| toml::Value::try_from(t).ok())
        .unwrap_or(toml::Value::Table(Default::default()));
    if let Some(t) = v.as_table_mut() {
        for k in drop {
            t.remove(*k);
        }
    }
    v
}

/// Every key of a preset, section by section, with types, defaults, ranges, units and docs:
/// the models' parameters (`model.NAME.*`), `object`, `grid`, `animation`, `render`,
/// `camera`, `light[]` and `surface[]`. Defaults are what the preset's types give an
/// omitted key (a model's motion defaults are the model's: `ModelSpec::default_motion`).
pub fn schema() -> Vec<KeyInfo> {
    use super::{AnimationSpec, CameraSpec, LightSpec, ObjectSpec, RenderSpec, SurfaceSpec};
    let value = |v: toml::Value| Some(v);
    let mut out = Vec::new();
    for (name, keys, defaults) in crate::vdf::ModelSpec::sections() {
        out.extend(describe(&format!("model.{name}"), keys, Some(&defaults)));
    }
    let object = defaults_of::<ObjectSpec>(
        "bounds_min = [0, 0, 0]\nbounds_max = [1, 1, 1]",
        &["bounds_min", "bounds_max"],
    );
    out.extend(describe("object", OBJECT, value(object).as_ref()));
    let mut grid = toml::Table::new();
    grid.insert(
        "resolution".into(),
        toml::Value::Integer(DEFAULT_RESOLUTION.into()),
    );
    out.extend(describe("grid", GRID, Some(&toml::Value::Table(grid))));
    let a = AnimationSpec::default();
    let mut animation = toml::Table::new();
    animation.insert("fps".into(), toml::Value::Float(a.fps().into()));
    animation.insert(
        "frames".into(),
        toml::Value::Array(
            a.frames()
                .iter()
                .map(|&f| toml::Value::Integer(f.into()))
                .collect(),
        ),
    );
    out.extend(describe(
        "animation",
        ANIMATION,
        Some(&toml::Value::Table(animation)),
    ));
    let render = toml::Value::try_from(RenderSpec::default()).ok();
    out.extend(describe("render", RENDER, render.as_ref()));
    let camera = toml::Value::try_from(CameraSpec::default()).ok();
    out.extend(describe("camera", CAMERA, camera.as_ref()));
    let light = defaults_of::<LightSpec>("name = \"key\"\ntype = \"sun\"", &["name", "type"]);
    out.extend(describe("light[]", LIGHT, Some(&light)));
    let surface = defaults_of::<SurfaceSpec>("type = \"plane\"", &["type"]);
    out.extend(describe("surface[]", SURFACE, Some(&surface)));
    let shape = defaults_of::<super::ShapeSpec>("kind = \"sphere\"", &["kind"]);
    out.extend(describe("shape", SHAPE, Some(&shape)));
    let vessel = defaults_of::<super::VesselSpec>("kind = \"disk\"", &["kind"]);
    out.extend(describe("vessel", VESSEL, Some(&vessel)));
    let emission = toml::Value::try_from(crate::emission::EmissionParams::default()).ok();
    out.extend(describe(
        "emission",
        crate::emission::EmissionParams::KEYS,
        emission.as_ref(),
    ));
    let color = toml::Value::try_from(crate::color_space::ColorParams::default()).ok();
    out.extend(describe(
        "color",
        crate::color_space::ColorParams::KEYS,
        color.as_ref(),
    ));
    use crate::flow::{FlowParams, ObstacleSpec, OctaveSpec};
    let flow = toml::Value::try_from(FlowParams::default()).ok();
    out.extend(describe("flow", FlowParams::KEYS, flow.as_ref()));
    let octave = defaults_of::<OctaveSpec>("size = 1.0\nstrength = 1.0", &["size", "strength"]);
    out.extend(describe(
        "flow.octave[]",
        FlowParams::OCTAVE_KEYS,
        Some(&octave),
    ));
    let obstacle = defaults_of::<ObstacleSpec>(
        "type = \"sphere\"\nradius = 1.0\ninfluence = 1.0",
        &["type", "radius", "influence"],
    );
    out.extend(describe(
        "flow.obstacle[]",
        FlowParams::OBSTACLE_KEYS,
        Some(&obstacle),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_lists_every_section_with_defaults() {
        let s = schema();
        let find = |k: &str| {
            s.iter()
                .find(|i| i.key == k)
                .unwrap_or_else(|| panic!("{k}"))
        };
        let d = find("model.smoke_column.density_scale");
        assert_eq!(
            (d.ty, d.min, d.default.clone()),
            ("float", Some(0.0), Some(toml::Value::Float(0.93)))
        );
        assert_eq!(
            find("camera.fov_deg").default,
            Some(toml::Value::Float(40.0))
        );
        assert_eq!(find("object.noise_scale").ty, "vec3");
        assert!(find("grid.resolution").optional);
        assert_eq!(find("light[].type").choices, Some(vec!["sun", "point"]));
        for section in [
            "model.basic_gas",
            "model.patchy_fog",
            "model.steam",
            "object",
            "animation",
            "render",
            "surface[]",
        ] {
            assert!(s.iter().any(|i| i.section == section), "{section}");
        }
    }

    /// The names of a section's serialised fields and of its table agree: every field is
    /// described, every description is a field. The struct literals name every field (no
    /// `..`), so a new field does not compile until it is here, beside its table.
    #[test]
    fn every_field_of_every_section_is_in_its_table() {
        use super::super::*;
        use crate::vdf::{BasicGasParams, PatchyFogParams, SmokeColumnParams, SteamParams};
        fn same<T: Serialize>(what: &str, value: &T, keys: &[Key]) {
            let v = toml::Value::try_from(value).unwrap();
            let mut fields: Vec<&str> = v.as_table().unwrap().keys().map(String::as_str).collect();
            let mut names: Vec<&str> = keys.iter().map(|k| k.name).collect();
            fields.sort_unstable();
            names.sort_unstable();
            assert_eq!(fields, names, "{what}");
        }
        let v3 = Some([1.0f32; 3]);
        same(
            "surface",
            &SurfaceSpec {
                kind: SurfaceKind::Teacup,
                position: [0.0; 3],
                rotation_deg: [0.0; 3],
                scale: 1.0,
                color: [0.5; 3],
                specular: 0.0,
                shininess: 1.0,
                size: Some([1.0; 2]),
                radius: Some(1.0),
                inner_radius: Some(0.0),
                half_extents: v3,
                height: Some(1.0),
                capped: Some(true),
                major_radius: Some(1.0),
                minor_radius: Some(0.5),
                wall: Some(0.1),
                tea_level: Some(0.2),
                tea_color: v3,
                saucer_radius: Some(1.0),
                table_color: v3,
                table: Some(true),
                mesh: Some("m.obj".into()),
                loaded: None,
            },
            SURFACE,
        );
        same(
            "shape",
            &ShapeSpec {
                kind: ShapeKind::Box,
                mesh: Some("m.obj".into()),
                mesh_digest: Some("0123456789abcdef".into()),
                mesh_file: None,
                position: [0.0; 3],
                rotation_deg: [0.0; 3],
                scale: 1.0,
                radius: Some(1.0),
                half_extents: v3,
                height: Some(1.0),
                major_radius: Some(1.0),
                minor_radius: Some(0.5),
                mode: ShapeMode::Shell,
                falloff: 0.1,
                thickness: Some(0.1),
                turbulence: 0.1,
                loaded: None,
            },
            SHAPE,
        );
        same(
            "vessel",
            &VesselSpec {
                kind: VesselKind::Mesh,
                mesh: Some("m.obj".into()),
                mesh_digest: Some("0123456789abcdef".into()),
                mesh_file: None,
                position: [0.0; 3],
                rotation_deg: [0.0; 3],
                scale: 1.0,
                radius: Some(1.0),
                spread: 1.5,
                loaded: None,
            },
            VESSEL,
        );
        same(
            "light",
            &LightSpec {
                name: "a".into(),
                kind: LightKind::Point,
                direction: v3,
                position: v3,
                intensity: [1.0; 3],
            },
            LIGHT,
        );
        same(
            "camera",
            &CameraSpec {
                position: [0.0; 3],
                look_at: [0.0; 3],
                up: [0.0; 3],
                fov_deg: 1.0,
                width: 1,
                height: 1,
            },
            CAMERA,
        );
        same(
            "object",
            &ObjectSpec {
                bounds_min: [0.0; 3],
                bounds_max: [1.0; 3],
                noise_scale: [1.0; 3],
                noise_translation: [0.0; 3],
                pixel_size: Some(1.0),
                noise_seed: Some(1),
            },
            OBJECT,
        );
        same(
            "grid",
            &GridSpec {
                resolution: Some(1),
                voxel_size: Some(1.0),
            },
            GRID,
        );
        same(
            "animation",
            &AnimationSpec {
                fps: Some(1.0),
                frames: Some([1, 2]),
                velocity: v3,
                evolution: Some(1.0),
            },
            ANIMATION,
        );
        same(
            "render",
            &RenderSpec {
                extinction: 1.0,
                albedo: 1.0,
                phase: vec![],
                ambient: [0.0; 3],
                background: [0.0; 3],
                background_attenuation: 0.0,
                spp: 1,
                step: Some(1.0),
                shadow_step: Some(1.0),
                min_transmittance: 0.0,
                shadow_resolution: Some(2),
                shadow_tolerance: 0.1,
                exposure: 0.0,
                bounces: 1,
            },
            RENDER,
        );
        same(
            "basic_gas",
            &BasicGasParams::default(),
            BasicGasParams::KEYS,
        );
        same(
            "patchy_fog",
            &PatchyFogParams::default(),
            PatchyFogParams::KEYS,
        );
        same("steam", &SteamParams::default(), SteamParams::KEYS);
        same(
            "flame",
            &crate::vdf::FlameParams::default(),
            crate::vdf::FlameParams::KEYS,
        );
        same(
            "emission",
            &crate::emission::EmissionParams {
                center: v3,
                radius: Some(0.1),
                height: Some(0.5),
                wander: 0.05,
                flicker: 0.4,
                sharpness: 1.5,
                core_temperature: 1900.0,
                tip_temperature: 1100.0,
                intensity: 1.0,
            },
            crate::emission::EmissionParams::KEYS,
        );
        same(
            "color",
            &crate::color_space::ColorParams::default(),
            crate::color_space::ColorParams::KEYS,
        );
        same(
            "flow",
            &crate::flow::FlowParams::default(),
            crate::flow::FlowParams::KEYS,
        );
        same(
            "flow.octave",
            &crate::flow::OctaveSpec {
                size: 1.0,
                strength: 1.0,
                speed: 0.0,
            },
            crate::flow::FlowParams::OCTAVE_KEYS,
        );
        same(
            "flow.obstacle",
            &crate::flow::ObstacleSpec {
                kind: crate::flow::ObstacleKind::Torus,
                mesh: Some("a.obj".into()),
                mesh_digest: Some("0123456789abcdef".into()),
                mesh_file: None,
                center: [0.0; 3],
                rotation_deg: [0.0; 3],
                scale: 1.0,
                radius: Some(1.0),
                half_extents: v3,
                height: Some(1.0),
                major_radius: Some(1.0),
                minor_radius: Some(0.5),
                wall: Some(0.1),
                tea_level: Some(0.5),
                saucer_radius: Some(1.5),
                influence: 1.0,
                surface: 0.0,
                loaded: None,
            },
            crate::flow::FlowParams::OBSTACLE_KEYS,
        );
        same(
            "smoke_column",
            &SmokeColumnParams {
                path: vec![[0.0; 3], [0.0, 1.0, 0.0]],
                ..SmokeColumnParams::default()
            },
            SmokeColumnParams::KEYS,
        );
    }
}
