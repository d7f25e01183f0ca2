//! gasvdb: David Ebert's procedural gases ("Procedural Modeling of Gases", in *Texturing &
//! Modeling: A Procedural Approach*) baked into OpenVDB files, rendered with the chapter's
//! volume marcher.
//!
//! Data flows one way: [`preset`] → model ([`vdf`], placed by [`solid_space`]) → [`bake`] →
//! sparse [`grid`] → VDB file ([`vdb`], gasvdb's own keys in [`schema`]) / [`shadow`]
//! tables → [`render`]. The [`scene`] layer translates descriptions into runtime objects
//! and checks a job's budget before work starts.
//!
//! ## Entry points
//!
//! The few calls most programs need are re-exported here and in [`prelude`]:
//!
//! | to | call |
//! |---|---|
//! | load a preset (embedded name or file, with command-line values) | [`load_preset`], [`preset::load_with`] |
//! | bake it | [`bake_preset`] → [`Baked`] |
//! | write the `.vdb` file (atomically) | [`write_vdb`] |
//! | read any float `.vdb` file | [`read_vdb`] |
//! | render a preset or a file | [`RenderJob::from_input`], [`RenderJob::render`] |
//! | compare two images | [`compare::compare`] |
//!
//! ```
//! use gasvdb::prelude::*;
//!
//! // The steam of Figure 7.3 at a coarse resolution, with no shadow tables.
//! let steam = load_preset_with("steam-teacup", &[Override::new("grid.resolution", "24", "example")])?;
//! let baked = bake_preset(&steam, &BakeOptions::default(), &())?;
//! assert!(baked.report.active_voxels > 0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Where each concept lives
//!
//! | concept | module |
//! |---|---|
//! | drand48, the chapter's random numbers | [`drand48`] |
//! | noise lattice, `calc_noise`, `turbulence` | [`noise`] |
//! | power table, sine veins, ramp and offset tables, `ease` | [`shaping`] |
//! | solid spaces: noise space and gas objects | [`solid_space`] |
//! | volume density functions (`basic_gas`, fog, steam, smoke) | [`vdf`] |
//! | presets: scene files, validation, command-line values | [`preset`] |
//! | every limit, named once | [`limits`] |
//! | descriptions → runtime objects, budgets, render jobs | [`scene`] |
//! | sparse 5-4-3 grids, transforms, trilinear sampling | [`grid`] |
//! | baking a gas into a grid | [`bake`] |
//! | the `.vdb` format (knows nothing of gases) | [`vdb`] |
//! | gasvdb's grids and metadata keys, read and written | [`schema`] |
//! | preset → bake → file | [`pipeline`] |
//! | lights | [`light`] |
//! | surfaces and the teacup | [`geometry`] |
//! | density fields (grid or model) and line integrals | [`field`] |
//! | shadow tables ("Volumetric Shadowing") | [`shadow`] |
//! | the volume marcher, camera, phase functions, images | [`render`] |
//! | image comparison | [`compare`] |
//! | Mitsuba export | [`export`] |
//! | atomic output files, progress | [`atomic_file`], [`progress`] |
//!
//! The command-line tool (`src/main.rs`, `src/cli/`) is a thin layer over this library,
//! built with the default `cli` feature; it is not part of the library.

#![warn(missing_docs)]

pub mod aabb;
pub mod atomic_file;
pub mod bake;
pub mod compare;
pub mod drand48;
pub mod export;
pub mod field;
pub mod geometry;
pub mod grid;
pub mod light;
pub mod limits;
pub mod noise;
pub mod occupancy;
pub mod pipeline;
pub mod preset;
pub mod progress;
pub mod render;
pub mod scene;
pub mod schema;
pub mod shadow;
pub mod shaping;
pub mod shard;
pub mod solid_space;
pub mod vdb;
pub mod vdf;

pub use pipeline::{BakeOptions, Baked, bake_preset, write_vdb};
pub use preset::{LoadedPreset, Override, load as load_preset, load_with as load_preset_with};
pub use render::{Image, ShadowMode};
pub use scene::{RenderJob, RenderOptions};
pub use vdb::read_file as read_vdb;

/// The entry points in one `use gasvdb::prelude::*;`.
pub mod prelude {
    pub use crate::compare::compare;
    pub use crate::pipeline::{BakeOptions, Baked, bake_preset, write_vdb};
    pub use crate::preset::{
        LoadedPreset, Override, load as load_preset, load_with as load_preset_with,
    };
    pub use crate::render::{Image, ShadowMode};
    pub use crate::scene::{RenderJob, RenderOptions};
    pub use crate::vdb::{Codec, Storage, read_file as read_vdb};
}
