//! Surfaces composited with the gas, against closed forms.

mod common;

use std::f32::consts::PI;

use common::UnitBox;
use gasvdb::Aabb;
use gasvdb::ModelField;
use gasvdb::geometry::{Material, Shape, Surface, Surfaces};
use gasvdb::render::{self, Camera, Phase, RenderSettings, Scene, ShadowMode};
use gasvdb::shadow::{OPAQUE_PATH, ShadowSource, ShadowTable, TableBuild};
use gasvdb::{GasObject, NoiseSpace};
use gasvdb::{Light, LightShape};
use glam::{Vec2, Vec3};

const RHO: f32 = 0.5;
const TAU: f32 = 3.0;
const E: f32 = 2.0;

fn white() -> Material {
    Material {
        color: Vec3::splat(0.8),
        specular: 0.0,
        shininess: 1.0,
    }
}

fn sun_behind_camera() -> Light {
    Light {
        name: "sun".into(),
        shape: LightShape::Sun { direction: Vec3::Z },
        intensity: Vec3::splat(E),
    }
}

fn settings() -> RenderSettings {
    RenderSettings {
        extinction: TAU,
        albedo: 1.0,
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        background_attenuation: 0.0,
        spp: 16,
        step: 1.0 / 128.0,
        shadow_step: 1.0 / 256.0,
        min_transmittance: 0.0,
        shadows: ShadowMode::Table,
        seed: 3,
        bounces: 0,
        equiangular: true,
    }
}

/// Renders the unit box of gas (model) with `surfaces`, a camera on the z axis looking +z.
fn render_box(surfaces: Vec<Surface>, light: Light, size: u32, fov: f32) -> render::Image {
    let gas = GasObject::new(
        Box::new(UnitBox(RHO)),
        NoiseSpace::default(),
        Aabb::EVERYWHERE,
    );
    let field = ModelField::new(&gas, 1.0 / 64.0);
    let surfaces = Surfaces::new(surfaces);
    let table = ShadowTable::build(
        &field,
        &light,
        &TableBuild {
            occluders: &surfaces,
            ..TableBuild::fixed(64, ShadowSource::Model)
        },
    );
    let scene = Scene {
        field: &field,
        lights: vec![light],
        tables: vec![table],
        phase: Phase::isotropic(),
        camera: Camera::new(
            Vec3::new(0.5, 0.5, -4.0),
            Vec3::new(0.5, 0.5, 0.5),
            Vec3::Y,
            fov,
            size,
            size,
        ),
        surfaces,
        glow: None,
        occupancy: None,
    };
    render::render(&scene, &settings(), &())
}

/// Single scattering of the slab over depths 0..d with the sun behind the camera.
fn inscatter(d: f32) -> f32 {
    E / (4.0 * PI) * (1.0 - (-2.0 * TAU * RHO * d).exp()) / 2.0
}

#[test]
fn a_plane_behind_a_slab_is_attenuated_and_the_slab_adds_its_light() {
    // The plane z = 2 (local y = 0 turned 90° about x), facing the camera and the sun.
    let plane = Surface::placed(
        Shape::Plane { half_size: None },
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::new(90.0, 0.0, 0.0),
        1.0,
        white(),
    );
    let img = render_box(vec![plane], sun_behind_camera(), 8, 2.0);
    // Lit through the slab (e^{−τρ}) and seen through it (e^{−τρ}).
    let want = 0.8 / PI * E * (-2.0 * TAU * RHO).exp() + inscatter(1.0);
    let depth = img.depth.as_ref().expect("a depth channel");
    for (p, z) in img.rgba.iter().zip(depth) {
        assert!((p[0] - want).abs() < 0.01 * want, "{} vs {want}", p[0]);
        assert_eq!(p[3], 1.0);
        assert!((z - 6.0).abs() < 0.01, "depth {z}");
    }
}

#[test]
fn a_sphere_in_front_hides_the_slab_and_one_inside_is_seen_through_the_front_half() {
    // In front: only the sphere's shading, lit straight on (no gas between it and the sun).
    let front = Surface::placed(
        Shape::Sphere { radius: 0.5 },
        Vec3::new(0.5, 0.5, -1.0),
        Vec3::ZERO,
        1.0,
        white(),
    );
    let img = render_box(vec![front], sun_behind_camera(), 9, 2.0);
    let centre = img.pixel(4, 4);
    assert!((centre[0] - 0.8 / PI * E).abs() < 0.01, "{}", centre[0]);
    // Inside: the gas from z = 0 to the sphere's front at z = 0.3, then the sphere through it.
    let inside = Surface::placed(
        Shape::Sphere { radius: 0.2 },
        Vec3::new(0.5, 0.5, 0.5),
        Vec3::ZERO,
        1.0,
        white(),
    );
    let img = render_box(vec![inside], sun_behind_camera(), 9, 2.0);
    let t = (-TAU * RHO * 0.3f32).exp();
    let want = inscatter(0.3) + t * (0.8 / PI * E * t);
    let c = img.pixel(4, 4)[0];
    assert!((c - want).abs() < 0.015 * want, "{c} vs {want}");
    assert_eq!(img.pixel(4, 4)[3], 1.0);
}

#[test]
fn a_surface_between_a_point_light_and_the_gas_shadows_it() {
    // A point light above the box; a board over the half x < 0.5 between them.
    let light = Light {
        name: "bulb".into(),
        shape: LightShape::Point {
            position: Vec3::new(0.5, 3.0, 0.5),
        },
        intensity: Vec3::splat(9.0),
    };
    let board = Surface::placed(
        Shape::Plane {
            half_size: Some(Vec2::new(0.5, 2.0)),
        },
        Vec3::new(0.0, 2.0, 0.5),
        Vec3::ZERO,
        1.0,
        white(),
    );
    let gas = GasObject::new(
        Box::new(UnitBox(RHO)),
        NoiseSpace::default(),
        Aabb::EVERYWHERE,
    );
    let field = ModelField::new(&gas, 1.0 / 64.0);
    let occluders = Surfaces::new(vec![board.clone()]);
    let table = ShadowTable::build(
        &field,
        &light,
        &TableBuild {
            occluders: &occluders,
            ..TableBuild::fixed(64, ShadowSource::Model)
        },
    );
    let open = ShadowTable::build(&field, &light, &TableBuild::fixed(64, ShadowSource::Model));
    let shadowed = table.optical_path(Vec3::new(0.2, 0.6, 0.5)).unwrap();
    let lit = table.optical_path(Vec3::new(0.8, 0.6, 0.5)).unwrap();
    assert!(shadowed > 0.5 * OPAQUE_PATH, "under the board: {shadowed}");
    assert!(
        (lit - open.optical_path(Vec3::new(0.8, 0.6, 0.5)).unwrap()).abs() < 1e-6,
        "beside the board: {lit}"
    );
    // The jump across the shadow boundary (x = 0.5 projected from the light) in a few cells.
    let across: Vec<f32> = (0..11)
        .map(|i| {
            table
                .optical_path(Vec3::new(0.3 + i as f32 * 0.04, 0.6, 0.5))
                .unwrap()
        })
        .collect();
    assert!(across[0] > 100.0 && across[10] < 1.0, "{across:?}");
    // And in the image: the shadowed half of the box is darker than the lit half.
    let camera_side = Surface::placed(
        Shape::Sphere { radius: 1e-3 },
        Vec3::new(50.0, 50.0, 50.0),
        Vec3::ZERO,
        1.0,
        white(),
    );
    // Looking along +z, the image's right is world −x: the board's side.
    let img = render_box(vec![board, camera_side], light, 16, 12.0);
    let (lit, shadowed) = (img.pixel(3, 8)[0], img.pixel(12, 8)[0]);
    assert!(
        lit > 0.0 && shadowed < 0.2 * lit,
        "shadowed {shadowed} vs lit {lit}"
    );
}
