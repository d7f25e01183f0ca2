//! The one validation of a scene description: every key's own range from its section's
//! table (`keys.rs`, and each model's under `src/vdf/`), then what the keys imply together
//! (a box with its max above its min, voxels, leaves, noise-space coordinates, the largest
//! density), checked against [`crate::limits`]. A failure is the dotted key and what was
//! expected; the parser adds the file, line and column, or the command-line option that
//! set the key.

use glam::Vec3;
use serde::Serialize;

use super::keys;
use super::{
    CameraSpec, LightKind, LightSpec, Preset, RenderSpec, ShapeKind, ShapeMode, SurfaceKind,
    SurfaceSpec, VesselKind, View,
};
use crate::limits::*;
use crate::params::Key;

/// A failed check: the dotted key and what was expected.
pub type Invalid = (String, String);

/// A number as people read it: plain when moderate, in exponent form when huge or tiny.
fn show(x: f32) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn fail<T>(key: impl Into<String>, message: impl Into<String>) -> Result<T, Invalid> {
    Err((key.into(), message.into()))
}

/// Checks a section's keys against its table: `value` serialised, each key's range.
fn table<T: Serialize>(prefix: &str, value: &T, keys: &[Key]) -> Result<(), Invalid> {
    let v = toml::Value::try_from(value)
        .map_err(|e| (prefix.to_string(), format!("cannot read the section: {e}")))?;
    crate::params::check(prefix, &v, keys)
}

impl Preset {
    /// Checks every value's range and what the values imply; on failure the dotted key and
    /// what was expected.
    pub fn validate(&self) -> Result<(), Invalid> {
        self.validate_model()?;
        self.validate_object()?;
        self.validate_grid()?;
        self.validate_animation()?;
        self.validate_shape()?;
        self.validate_vessel()?;
        self.validate_glow()?;
        validate_view(&self.lights, &self.camera, &self.render, &self.surfaces)
    }

    fn validate_shape(&self) -> Result<(), Invalid> {
        let Some(s) = &self.shape else {
            return Ok(());
        };
        let key = |k: &str| format!("shape.{k}");
        let kind = format!("{:?}", s.kind).to_lowercase();
        let (required, set) = s.kind_keys();
        kind_keys(&format!("a {kind} shape"), required, &[], &set, &key)?;
        if s.mesh.is_some() && s.kind != ShapeKind::Mesh {
            return fail(key("mesh"), format!("`mesh` is not used by a {kind} shape"));
        }
        if s.mesh_digest.is_some() && s.kind != ShapeKind::Mesh {
            return fail(
                key("mesh_digest"),
                format!("`mesh_digest` is not used by a {kind} shape"),
            );
        }
        mesh_digest(s.mesh_digest.as_deref(), &key)?;
        table("shape", s, keys::SHAPE)?;
        match (s.mode, s.thickness) {
            (ShapeMode::Shell, None) => fail(key("thickness"), "a shell needs `thickness`"),
            (ShapeMode::Inside, Some(_)) => fail(
                key("thickness"),
                "`thickness` is used by a shell only (mode = \"shell\")",
            ),
            _ => Ok(()),
        }
    }

    /// `[emission]`, `[color]` and `[flow]`: each key's range from its table, then what the
    /// keys imply (a colour ramp's ends differ, an obstacle has its type's sizes).
    fn validate_glow(&self) -> Result<(), Invalid> {
        if let Some(e) = &self.emission {
            table("emission", e, crate::emission::EmissionParams::KEYS)?;
            e.validate()
                .map_err(|e| (format!("emission.{}", e.key), e.message))?;
        }
        if let Some(c) = &self.color {
            table("color", c, crate::color_space::ColorParams::KEYS)?;
            c.validate()
                .map_err(|e| (format!("color.{}", e.key), e.message))?;
        }
        if let Some(f) = &self.flow {
            f.validate()
                .map_err(|e| (format!("flow.{}", e.key), e.message))?;
            for (i, o) in f.obstacles.iter().enumerate() {
                let key = |k: &str| format!("flow.obstacle[{i}].{k}");
                let kind = format!("{:?}", o.kind).to_lowercase();
                let (required, optional, set) = o.kind_keys();
                kind_keys(
                    &format!("a {kind} obstacle"),
                    required,
                    optional,
                    &set,
                    &key,
                )?;
                for (given, name) in [
                    (o.mesh.is_some(), "mesh"),
                    (o.mesh_digest.is_some(), "mesh_digest"),
                ] {
                    if given && o.kind != crate::flow::ObstacleKind::Mesh {
                        return fail(
                            key(name),
                            format!("`{name}` is not used by a {kind} obstacle"),
                        );
                    }
                }
                mesh_digest(o.mesh_digest.as_deref(), &key)?;
            }
        }
        Ok(())
    }

    fn validate_vessel(&self) -> Result<(), Invalid> {
        let Some(v) = &self.vessel else {
            return Ok(());
        };
        let key = |k: &str| format!("vessel.{k}");
        use crate::vdf::ModelSpec;
        let rises = matches!(self.model, ModelSpec::Steam(_) | ModelSpec::Flame(_));
        if !rises && self.emission.is_none() {
            return fail(
                "vessel",
                format!(
                    "only steam, a flame's soot or an [emission]'s flame rises from a vessel; this preset's model is {} and it has no [emission]",
                    self.model.name()
                ),
            );
        }
        let set: Vec<&str> = [
            (v.mesh.is_some(), "mesh"),
            (v.mesh_digest.is_some(), "mesh_digest"),
            (v.radius.is_some(), "radius"),
            (v.rotation_deg != [0.0; 3], "rotation_deg"),
            (v.scale != 1.0, "scale"),
        ]
        .into_iter()
        .filter_map(|(s, n)| s.then_some(n))
        .collect();
        match v.kind {
            VesselKind::Disk => kind_keys("a disk vessel", &["radius"], &[], &set, &key)?,
            VesselKind::Mesh => kind_keys(
                "a mesh vessel",
                &[],
                &["mesh", "mesh_digest", "rotation_deg", "scale"],
                &set,
                &key,
            )?,
        }
        mesh_digest(v.mesh_digest.as_deref(), &key)?;
        table("vessel", v, keys::VESSEL)?;
        // What the vessel places: the model's source and the flame's, each left at its
        // default by the preset.
        let mut placed = Vec::new();
        if let ModelSpec::Steam(m) = &self.model {
            let d = crate::vdf::SteamParams::default();
            placed.push(("model.steam", m.center != d.center, m.radius != d.radius));
        }
        if let ModelSpec::Flame(m) = &self.model {
            let d = crate::vdf::FlameParams::default();
            placed.push(("model.flame", m.center != d.center, m.radius != d.radius));
        }
        if let Some(e) = &self.emission {
            placed.push(("emission", e.center.is_some(), e.radius.is_some()));
        }
        for (section, center, radius) in placed {
            if center || radius {
                let which = if center { "center" } else { "radius" };
                return fail(
                    format!("{section}.{which}"),
                    "the centre and radius come from the [vessel] (its opening, and `spread` times its radius): leave them out",
                );
            }
        }
        Ok(())
    }

    fn validate_model(&self) -> Result<(), Invalid> {
        let model_key = format!("model.{}", self.model.name());
        self.model
            .validate()
            .map_err(|e| (format!("{model_key}.{}", e.key), e.message))?;
        let bound = self.model.density_bound();
        if bound.is_nan() || bound > MAX_DENSITY as f64 {
            let key = self.model.density_bound_key(MAX_DENSITY as f64);
            return fail(
                format!("{model_key}.{key}"),
                format!(
                    "these parameters can give densities up to {bound:e}, beyond the limit of {MAX_DENSITY:e} (lower `{key}`)"
                ),
            );
        }
        Ok(())
    }

    fn validate_object(&self) -> Result<(), Invalid> {
        let o = &self.object;
        table("object", o, keys::OBJECT)?;
        let bounds = self.bounds();
        if bounds.is_empty() || bounds.size().min_element() <= 0.0 {
            return fail(
                "object.bounds_max",
                format!(
                    "expected bounds_max above bounds_min on every axis (a non-empty box), found {:?} .. {:?}",
                    o.bounds_min, o.bounds_max
                ),
            );
        }
        let (a, b) = (
            self.to_noise(bounds.min, 0.0),
            self.to_noise(bounds.max, 0.0),
        );
        let reach = a.abs().max(b.abs());
        if let Some(i) = (0..3).find(|&i| reach[i].is_nan() || reach[i] > MAX_NOISE_COORDINATE) {
            return fail(
                format!("object.noise_scale[{i}]"),
                format!(
                    "the bounds reach noise-space coordinate {:e} along axis {i}, beyond ±{MAX_NOISE_COORDINATE:e} (the lattice's fractions would lose their digits): use a smaller scale",
                    reach[i]
                ),
            );
        }
        Ok(())
    }

    fn validate_grid(&self) -> Result<(), Invalid> {
        table("grid", &self.grid, keys::GRID)?;
        let longest = self.bounds().size().max_element();
        let voxel = match (self.grid.resolution, self.grid.voxel_size) {
            (Some(_), Some(_)) => {
                return fail(
                    "grid.voxel_size",
                    "give either grid.resolution or grid.voxel_size, not both",
                );
            }
            (None, Some(v)) => {
                let (lo, hi) = (longest / MAX_RESOLUTION as f32, longest);
                if !(v.is_finite() && v >= lo && v <= hi) {
                    return fail(
                        "grid.voxel_size",
                        format!(
                            "expected {lo:e} to {hi} ({MIN_RESOLUTION} to {MAX_RESOLUTION} voxels along the longest axis of the bounds, {longest}), found {}",
                            show(v)
                        ),
                    );
                }
                v
            }
            _ => self.voxel_size(),
        };
        let key = match self.grid.voxel_size {
            Some(_) => "grid.voxel_size",
            None => "grid.resolution",
        };
        let size = self.bounds().size();
        // The bake's index range of voxel centres inside the bounds, and its leaves.
        let b = self.bounds();
        let range = |x: Vec3, round: fn(glam::DVec3) -> glam::DVec3| {
            round(x.as_dvec3() / voxel as f64)
                .clamp(glam::DVec3::splat(-1e9), glam::DVec3::splat(1e9))
                .as_ivec3()
        };
        let leaves = crate::grid::leaves_covering(
            range(b.min, glam::DVec3::ceil),
            range(b.max, glam::DVec3::floor),
        ) as f64;
        if leaves > MAX_LEAVES as f64 {
            return fail(
                key,
                format!(
                    "voxels of {voxel} over bounds of {} × {} × {} take {leaves:.3e} leaves of 8³, more than the {MAX_LEAVES} a bake may cover",
                    size.x, size.y, size.z
                ),
            );
        }
        let far = Vec3::from(self.object.bounds_min)
            .abs()
            .max(Vec3::from(self.object.bounds_max).abs())
            .max_element() as f64
            / voxel as f64;
        if far > MAX_VOXELS_FROM_ORIGIN {
            return fail(
                "object.bounds_min",
                format!(
                    "the bounds lie {far:.3e} voxels (of {voxel}) from the origin, beyond {MAX_VOXELS_FROM_ORIGIN:e}: 32-bit positions there cannot tell voxels apart; move the object toward the origin or use larger voxels"
                ),
            );
        }
        if self.object.pixel_size.is_none() {
            let pixel = self.pixel_size_for(voxel);
            if pixel.is_nan() || pixel < MIN_PIXEL_SIZE {
                return fail(
                    "object.noise_scale",
                    format!(
                        "a voxel of {voxel} is {pixel:e} noise units across, finer than the smallest turbulence pixel ({MIN_PIXEL_SIZE:e}): use larger scales or set object.pixel_size"
                    ),
                );
            }
        }
        Ok(())
    }
}

impl Preset {
    fn validate_animation(&self) -> Result<(), Invalid> {
        let a = &self.animation;
        table("animation", a, keys::ANIMATION)?;
        if let Some([first, last]) = a.frames
            && first > last
        {
            return fail(
                "animation.frames",
                format!(
                    "expected [first, last] with 1 <= first <= last <= {MAX_FRAME}, found [{first}, {last}]"
                ),
            );
        }
        Ok(())
    }
}

impl Preset {
    /// Checks that the gas can be evaluated at `frame` (of `[animation]`'s time line): its
    /// moved solid space must keep the bounds' noise coordinates within
    /// ±[`MAX_NOISE_COORDINATE`].
    pub(super) fn validate_frame(&self, frame: u32) -> Result<(), Invalid> {
        if !(1..=MAX_FRAME).contains(&frame) {
            return fail(
                "animation.frames",
                format!("expected frames 1 to {MAX_FRAME}, found {frame}"),
            );
        }
        self.validate_time(self.animation.time_of(frame), &format!("frame {frame}"))
    }

    /// Checks that the gas can be evaluated at `t` seconds (`when` names it in the message).
    pub(super) fn validate_time(&self, t: f32, when: &str) -> Result<(), Invalid> {
        if !(t.is_finite() && t >= 0.0) {
            return fail("animation", format!("expected a time >= 0 s, found {t}"));
        }
        let b = self.bounds();
        let reach = self
            .to_noise(b.min, t)
            .abs()
            .max(self.to_noise(b.max, t).abs())
            .max_element();
        if reach.is_nan() || reach > MAX_NOISE_COORDINATE {
            return fail(
                "animation.velocity",
                format!(
                    "at {when} ({t} s) the moving solid space reaches noise coordinate {}, beyond ±{MAX_NOISE_COORDINATE:e}",
                    show(reach)
                ),
            );
        }
        Ok(())
    }
}

impl View {
    /// Checks the lights, camera, render settings and surfaces.
    pub fn validate(&self) -> Result<(), Invalid> {
        validate_view(&self.lights, &self.camera, &self.render, &self.surfaces)
    }
}

/// Checks what surrounds the gas: lights, camera, render settings and surfaces.
pub fn validate_view(
    lights: &[LightSpec],
    camera: &CameraSpec,
    render: &RenderSpec,
    surfaces: &[SurfaceSpec],
) -> Result<(), Invalid> {
    let mut names = std::collections::HashSet::new();
    for (i, light) in lights.iter().enumerate() {
        let key = |k: &str| format!("light[{i}].{k}");
        table(&format!("light[{i}]"), light, keys::LIGHT)?;
        if light.name.is_empty() || !names.insert(light.name.as_str()) {
            return fail(
                key("name"),
                format!("expected a unique, non-empty name, found `{}`", light.name),
            );
        }
        match light.kind {
            LightKind::Sun => {
                if light.position.is_some() {
                    return fail(key("position"), "a sun has no position (it is at infinity)");
                }
                match light.direction {
                    Some(d) if Vec3::from(d).length() > 0.0 => {}
                    _ => return fail(key("direction"), "a sun needs a non-zero direction"),
                }
            }
            LightKind::Point => {
                if light.direction.is_some() {
                    return fail(
                        key("direction"),
                        "a point light has no direction (it shines every way)",
                    );
                }
                if light.position.is_none() {
                    return fail(key("position"), "a point light needs a position");
                }
            }
        }
    }
    for (i, surface) in surfaces.iter().enumerate() {
        surface.validate(&|k: &str| format!("surface[{i}].{k}"))?;
    }
    validate_camera(camera)?;
    validate_render(render)
}

fn validate_camera(c: &CameraSpec) -> Result<(), Invalid> {
    table("camera", c, keys::CAMERA)?;
    let pixels = c.width as u64 * c.height as u64;
    if pixels > MAX_PIXELS {
        return fail(
            "camera.height",
            format!(
                "{} × {} is {pixels} pixels, more than the limit of {MAX_PIXELS}",
                c.width, c.height
            ),
        );
    }
    let forward = Vec3::from(c.look_at) - Vec3::from(c.position);
    if forward.length() == 0.0 {
        return fail(
            "camera.look_at",
            "expected a point away from camera.position",
        );
    }
    if forward.cross(Vec3::from(c.up)).length() == 0.0 {
        return fail(
            "camera.up",
            "expected an up direction that is not zero and not along the view",
        );
    }
    Ok(())
}

fn validate_render(r: &RenderSpec) -> Result<(), Invalid> {
    table("render", r, keys::RENDER)?;
    if r.phase.is_empty() {
        return fail("render.phase", "expected at least one lobe");
    }
    for (i, lobe) in r.phase.iter().enumerate() {
        if !(lobe.g > -1.0 && lobe.g < 1.0) {
            return fail(
                format!("render.phase[{i}].g"),
                format!("expected -1 < g < 1, found {}", lobe.g),
            );
        }
        if !(0.0..=1.0).contains(&lobe.weight) {
            return fail(
                format!("render.phase[{i}].weight"),
                format!("expected a weight from 0 to 1, found {}", lobe.weight),
            );
        }
    }
    let total: f32 = r.phase.iter().map(|l| l.weight).sum();
    if (total - 1.0).abs() > 1e-3 {
        return fail(
            "render.phase",
            format!("expected lobe weights summing to 1, found {total}"),
        );
    }
    Ok(())
}

/// Checks that the keys `required` of a kind (`what`, e.g. `a disk surface`) are among
/// those `set`, and that every key set is required or `optional`.
/// A `mesh_digest`, when given, is a mesh's digest: 16 hex digits.
fn mesh_digest(digest: Option<&str>, key: &dyn Fn(&str) -> String) -> Result<(), Invalid> {
    match digest {
        Some(d) if d.len() != 16 || !d.bytes().all(|b| b.is_ascii_hexdigit()) => fail(
            key("mesh_digest"),
            format!("expected a mesh's digest, 16 hex digits, found `{d}`"),
        ),
        _ => Ok(()),
    }
}

fn kind_keys(
    what: &str,
    required: &[&str],
    optional: &[&str],
    set: &[&str],
    key: &dyn Fn(&str) -> String,
) -> Result<(), Invalid> {
    for r in required {
        if !set.contains(r) {
            return fail(key(r), format!("{what} needs `{r}`"));
        }
    }
    for s in set {
        if !required.contains(s) && !optional.contains(s) {
            let mut allowed: Vec<&str> = required.iter().chain(optional).copied().collect();
            allowed.sort_unstable();
            return fail(
                key(s),
                format!(
                    "`{s}` is not used by {what} (its keys: {})",
                    if allowed.is_empty() {
                        "none".to_string()
                    } else {
                        allowed.join(", ")
                    }
                ),
            );
        }
    }
    Ok(())
}

impl SurfaceSpec {
    /// The keys this kind needs and the optional keys it may take, beside the common ones.
    fn keys(&self) -> (&'static [&'static str], &'static [&'static str]) {
        match self.kind {
            SurfaceKind::Plane => (&[], &["size"]),
            SurfaceKind::Disk => (&["radius"], &["inner_radius"]),
            SurfaceKind::Sphere => (&["radius"], &[]),
            SurfaceKind::Box => (&["half_extents"], &[]),
            SurfaceKind::Cylinder => (&["radius", "height"], &["capped"]),
            SurfaceKind::Torus => (&["major_radius", "minor_radius"], &[]),
            SurfaceKind::Mesh => (&[], &["mesh"]),
            SurfaceKind::Teacup => (
                &["radius", "height"],
                &[
                    "wall",
                    "tea_level",
                    "tea_color",
                    "saucer_radius",
                    "table_color",
                    "table",
                ],
            ),
        }
    }

    /// The shape keys that are set.
    fn set_keys(&self) -> Vec<&'static str> {
        [
            (self.size.is_some(), "size"),
            (self.radius.is_some(), "radius"),
            (self.inner_radius.is_some(), "inner_radius"),
            (self.half_extents.is_some(), "half_extents"),
            (self.height.is_some(), "height"),
            (self.capped.is_some(), "capped"),
            (self.major_radius.is_some(), "major_radius"),
            (self.minor_radius.is_some(), "minor_radius"),
            (self.wall.is_some(), "wall"),
            (self.tea_level.is_some(), "tea_level"),
            (self.tea_color.is_some(), "tea_color"),
            (self.saucer_radius.is_some(), "saucer_radius"),
            (self.table_color.is_some(), "table_color"),
            (self.table.is_some(), "table"),
            (self.mesh.is_some(), "mesh"),
        ]
        .into_iter()
        .filter_map(|(set, name)| set.then_some(name))
        .collect()
    }

    /// Checks that the kind's keys are there, that no other shape key is, and the ranges.
    fn validate(&self, key: &dyn Fn(&str) -> String) -> Result<(), Invalid> {
        let kind = format!("{:?}", self.kind).to_lowercase();
        let (required, optional) = self.keys();
        kind_keys(
            &format!("a {kind} surface"),
            required,
            optional,
            &self.set_keys(),
            key,
        )?;
        table(key("").trim_end_matches('.'), self, keys::SURFACE)?;
        if let (Some(i), Some(r)) = (self.inner_radius, self.radius)
            && !(0.0..r).contains(&i)
        {
            return fail(
                key("inner_radius"),
                format!("expected 0 <= inner_radius < radius ({r}), found {i}"),
            );
        }
        if self.kind == SurfaceKind::Teacup
            && let (Some(r), Some(h)) = (self.radius, self.height)
        {
            // The teacup's defaults, as `geometry::teacup` applies them.
            let wall = self.wall.unwrap_or(0.06 * r);
            if wall >= r * 0.5 || wall >= h * 0.5 {
                return fail(
                    key(if self.wall.is_some() {
                        "wall"
                    } else {
                        "radius"
                    }),
                    format!(
                        "the cup's wall ({wall}{}) must be thinner than half the radius ({}) and half the height ({})",
                        if self.wall.is_some() {
                            ""
                        } else {
                            ", 0.06 × radius"
                        },
                        r * 0.5,
                        h * 0.5
                    ),
                );
            }
            if let Some(t) = self.tea_level
                && !(wall..=h).contains(&t)
            {
                return fail(
                    key("tea_level"),
                    format!(
                        "expected a tea level from the wall ({wall}) to the height ({h}), found {t}"
                    ),
                );
            }
        }
        Ok(())
    }
}
