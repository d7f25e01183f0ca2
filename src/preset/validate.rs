//! The one validation of a scene description: every key's range, and the quantities the
//! keys imply (voxels, leaves, noise-space coordinates, the largest density), checked
//! against [`crate::limits`]. A failure is the dotted key and what was expected; the parser
//! adds the file, line and column, or the command-line option that set the key.

use glam::Vec3;

use super::{CameraSpec, LightKind, LightSpec, Preset, RenderSpec, SurfaceKind, SurfaceSpec, View};
use crate::limits::*;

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

/// Checks that every component of a world position lies within [`MAX_WORLD_COORDINATE`].
fn world_point(key: &str, p: [f32; 3]) -> Result<(), Invalid> {
    match p.iter().position(|c| c.abs() > MAX_WORLD_COORDINATE) {
        Some(i) => fail(
            format!("{key}[{i}]"),
            format!(
                "expected world coordinates within ±{MAX_WORLD_COORDINATE:e}, found {}",
                show(p[i])
            ),
        ),
        None => Ok(()),
    }
}

/// Checks colour or intensity components: `0 ≤ c ≤` [`MAX_RADIANCE`].
fn radiance(key: &str, c: [f32; 3]) -> Result<(), Invalid> {
    match c.iter().position(|v| !(0.0..=MAX_RADIANCE).contains(v)) {
        Some(i) => fail(
            format!("{key}[{i}]"),
            format!("expected 0 to {MAX_RADIANCE:e}, found {}", show(c[i])),
        ),
        None => Ok(()),
    }
}

impl Preset {
    /// Checks every value's range and what the values imply; on failure the dotted key and
    /// what was expected.
    pub fn validate(&self) -> Result<(), Invalid> {
        self.validate_model()?;
        self.validate_object()?;
        self.validate_grid()?;
        self.validate_animation()?;
        validate_view(&self.lights, &self.camera, &self.render, &self.surfaces)
    }

    fn validate_model(&self) -> Result<(), Invalid> {
        let model_key = format!("model.{}", self.model.name());
        self.model
            .validate()
            .map_err(|e| (format!("{model_key}.{}", e.key), e.message))?;
        let bound = self.model.density_bound();
        if bound.is_nan() || bound > MAX_DENSITY as f64 {
            return fail(
                format!("{model_key}.{}", self.model.density_key()),
                format!(
                    "these parameters can give densities up to {bound:e}, beyond the limit of {MAX_DENSITY:e}"
                ),
            );
        }
        Ok(())
    }

    fn validate_object(&self) -> Result<(), Invalid> {
        let o = &self.object;
        world_point("object.bounds_min", o.bounds_min)?;
        world_point("object.bounds_max", o.bounds_max)?;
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
        if let Some(i) = o.noise_scale.iter().position(|s| *s == 0.0) {
            return fail(
                format!("object.noise_scale[{i}]"),
                "expected a non-zero scale",
            );
        }
        if let Some(i) = o
            .noise_translation
            .iter()
            .position(|t| t.abs() > MAX_NOISE_COORDINATE)
        {
            return fail(
                format!("object.noise_translation[{i}]"),
                format!(
                    "expected noise-space coordinates within ±{MAX_NOISE_COORDINATE:e}, found {}",
                    show(o.noise_translation[i])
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
        if let Some(p) = o.pixel_size
            && !(p.is_finite() && p >= MIN_PIXEL_SIZE)
        {
            return fail(
                "object.pixel_size",
                format!("expected a pixel size >= {MIN_PIXEL_SIZE:e} (noise units), found {p}"),
            );
        }
        Ok(())
    }

    fn validate_grid(&self) -> Result<(), Invalid> {
        let longest = self.bounds().size().max_element();
        let voxel = match (self.grid.resolution, self.grid.voxel_size) {
            (Some(_), Some(_)) => {
                return fail(
                    "grid.voxel_size",
                    "give either grid.resolution or grid.voxel_size, not both",
                );
            }
            (Some(r), None) if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&r) => {
                return fail(
                    "grid.resolution",
                    format!("expected {MIN_RESOLUTION} to {MAX_RESOLUTION}, found {r}"),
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
        if let Some(fps) = a.fps
            && !(fps > 0.0 && fps <= MAX_FPS)
        {
            return fail(
                "animation.fps",
                format!("expected 0 < fps <= {MAX_FPS}, found {}", show(fps)),
            );
        }
        if let Some([first, last]) = a.frames
            && !(first >= 1 && first <= last && last <= MAX_FRAME)
        {
            return fail(
                "animation.frames",
                format!(
                    "expected [first, last] with 1 <= first <= last <= {MAX_FRAME}, found [{first}, {last}]"
                ),
            );
        }
        if let Some(e) = a.evolution
            && !(0.0..=MAX_NOISE_SPEED).contains(&e)
        {
            return fail(
                "animation.evolution",
                format!(
                    "expected 0 to {MAX_NOISE_SPEED} noise units per second, found {}",
                    show(e)
                ),
            );
        }
        let velocity = self.velocity();
        if let Some(i) =
            (0..3).find(|&i| velocity[i].is_nan() || velocity[i].abs() > MAX_NOISE_SPEED)
        {
            return fail(
                format!("animation.velocity[{i}]"),
                format!(
                    "expected a speed within ±{MAX_NOISE_SPEED} noise units per second, found {}",
                    show(velocity[i])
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
                match light.position {
                    Some(p) => world_point(&key("position"), p)?,
                    None => return fail(key("position"), "a point light needs a position"),
                }
            }
        }
        radiance(&key("intensity"), light.intensity)?;
    }
    for (i, surface) in surfaces.iter().enumerate() {
        surface.validate(&|k: &str| format!("surface[{i}].{k}"))?;
    }
    validate_camera(camera)?;
    validate_render(render)
}

fn validate_camera(c: &CameraSpec) -> Result<(), Invalid> {
    for (key, side) in [("camera.width", c.width), ("camera.height", c.height)] {
        if !(1..=MAX_IMAGE_SIDE).contains(&side) {
            return fail(
                key,
                format!("expected 1 to {MAX_IMAGE_SIDE} pixels, found {side}"),
            );
        }
    }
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
    if !(c.fov_deg > 0.0 && c.fov_deg < MAX_FOV_DEG) {
        return fail(
            "camera.fov_deg",
            format!(
                "expected 0 < fov_deg < {MAX_FOV_DEG} degrees, found {}",
                c.fov_deg
            ),
        );
    }
    world_point("camera.position", c.position)?;
    world_point("camera.look_at", c.look_at)?;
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
    if !(0.0..=MAX_EXTINCTION).contains(&r.extinction) {
        return fail(
            "render.extinction",
            format!("expected 0 to {MAX_EXTINCTION:e}, found {}", r.extinction),
        );
    }
    if !(0.0..=1.0).contains(&r.albedo) {
        return fail(
            "render.albedo",
            format!("expected 0 to 1, found {}", r.albedo),
        );
    }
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
    radiance("render.ambient", r.ambient)?;
    radiance("render.background", r.background)?;
    if !(0.0..=MAX_EXTINCTION).contains(&r.background_attenuation) {
        return fail(
            "render.background_attenuation",
            format!(
                "expected 0 to {MAX_EXTINCTION:e} per world unit, found {}",
                r.background_attenuation
            ),
        );
    }
    if !(-MAX_EXPOSURE_STOPS..=MAX_EXPOSURE_STOPS).contains(&r.exposure) {
        return fail(
            "render.exposure",
            format!(
                "expected -{MAX_EXPOSURE_STOPS} to {MAX_EXPOSURE_STOPS} stops, found {}",
                r.exposure
            ),
        );
    }
    if !(1..=MAX_SPP).contains(&r.spp) {
        return fail(
            "render.spp",
            format!("expected 1 to {MAX_SPP} samples per pixel, found {}", r.spp),
        );
    }
    for (key, step) in [
        ("render.step", r.step),
        ("render.shadow_step", r.shadow_step),
    ] {
        if let Some(s) = step
            && !(s.is_finite() && s > 0.0)
        {
            return fail(key, format!("expected a step > 0, found {s}"));
        }
    }
    if !(0.0..1.0).contains(&r.min_transmittance) {
        return fail(
            "render.min_transmittance",
            format!(
                "expected 0 <= min_transmittance < 1, found {}",
                r.min_transmittance
            ),
        );
    }
    if let Some(n) = r.shadow_resolution
        && !(MIN_SHADOW_RESOLUTION..=MAX_SHADOW_RESOLUTION).contains(&n)
    {
        return fail(
            "render.shadow_resolution",
            format!(
                "expected {MIN_SHADOW_RESOLUTION} to {MAX_SHADOW_RESOLUTION} points per axis, found {n}"
            ),
        );
    }
    if r.shadow_tolerance.is_nan() || r.shadow_tolerance <= 0.0 || r.shadow_tolerance >= 1.0 {
        return fail(
            "render.shadow_tolerance",
            format!(
                "expected 0 < shadow_tolerance < 1 (a relative error), found {}",
                r.shadow_tolerance
            ),
        );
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
        ]
        .into_iter()
        .filter_map(|(set, name)| set.then_some(name))
        .collect()
    }

    /// Checks that the kind's keys are there, that no other shape key is, and the ranges.
    fn validate(&self, key: &dyn Fn(&str) -> String) -> Result<(), Invalid> {
        let kind = format!("{:?}", self.kind).to_lowercase();
        let (required, optional) = self.keys();
        let set = self.set_keys();
        for r in required {
            if !set.contains(r) {
                return fail(key(r), format!("a {kind} surface needs `{r}`"));
            }
        }
        for s in &set {
            if !required.contains(s) && !optional.contains(s) {
                let mut allowed: Vec<&str> = required.iter().chain(optional).copied().collect();
                allowed.sort_unstable();
                return fail(
                    key(s),
                    format!(
                        "`{s}` is not used by a {kind} surface (its keys: {})",
                        allowed.join(", ")
                    ),
                );
            }
        }
        world_point(&key("position"), self.position)?;
        if let Some(i) = self.rotation_deg.iter().position(|a| a.abs() > 1.0e4) {
            return fail(
                key(&format!("rotation_deg[{i}]")),
                format!(
                    "expected an angle within ±10000 degrees, found {}",
                    self.rotation_deg[i]
                ),
            );
        }
        let length = |name: &str, v: Option<f32>| match v {
            Some(x) if !(x > 0.0 && x <= MAX_WORLD_COORDINATE) => fail(
                key(name),
                format!("expected a length > 0 and <= {MAX_WORLD_COORDINATE:e}, found {x}"),
            ),
            _ => Ok(()),
        };
        length("scale", Some(self.scale))?;
        length("radius", self.radius)?;
        length("height", self.height)?;
        length("major_radius", self.major_radius)?;
        length("minor_radius", self.minor_radius)?;
        length("wall", self.wall)?;
        length("saucer_radius", self.saucer_radius)?;
        for (name, v) in [("half_extents", self.half_extents.map(|h| h.to_vec()))]
            .into_iter()
            .chain([("size", self.size.map(|s| s.to_vec()))])
        {
            for x in v.into_iter().flatten() {
                length(name, Some(x))?;
            }
        }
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
        let colours = [("color", Some(self.color)), ("tea_color", self.tea_color)]
            .into_iter()
            .chain([("table_color", self.table_color)]);
        for (name, c) in colours {
            if let Some(c) = c {
                radiance(&key(name), c)?;
            }
        }
        if !(0.0..=MAX_RADIANCE).contains(&self.specular)
            || self.shininess.is_nan()
            || self.shininess < 0.0
        {
            return fail(
                key("specular"),
                "expected specular from 0 and shininess >= 0",
            );
        }
        Ok(())
    }
}
