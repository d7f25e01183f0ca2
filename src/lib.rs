//! gasvdb: David Ebert's procedural gases ("Procedural Modeling of Gases", in *Texturing &
//! Modeling: A Procedural Approach*) baked into OpenVDB files, rendered with the chapter's
//! volume marcher.
//!
//! Data flows one way: [`preset`] (descriptions) → [`scene`] (the one translator into
//! runtime objects) → model ([`vdf`], placed by a [`GasObject`]) → [`bake()`] → sparse
//! [`grid`] → VDB file ([`vdb`], gasvdb's own keys in [`schema`]) / [`shadow`] tables →
//! [`render`]. The [`pipeline`] runs whole jobs (bakes, parts and merges, renders,
//! sequences) and enforces every rule of them; the command line and the Python package
//! are thin layers over it. The README's "What is where" table lists every module and the
//! file it lives in.
//!
//! Modules are private and their items re-exported from their parent (as vdb-rs and the
//! `exr` crate do): this crate root for the small ones (bounding boxes, the baker, fields,
//! lights, occupancy, progress, shaping, shards, solid spaces), a public module for each
//! layer.
//!
//! ## Entry points
//!
//! | to | call |
//! |---|---|
//! | load a preset (embedded name or file, with command-line values) | [`load_preset`], [`load_preset_with`] |
//! | bake it (options checked, memory budgeted) | [`bake_preset`] → [`Baked`], or [`pipeline::bake_file`] |
//! | write the `.vdb` file and its sidecar (atomically) | [`Baked::write`] |
//! | bake or render frames | [`pipeline::bake_sequence`], [`pipeline::render_sequence`] |
//! | read any float `.vdb` file | [`read_vdb`] |
//! | render a preset or a file | [`RenderJob::from_input`], [`RenderJob::render`] |
//! | compare two images | [`compare()`] |
//!
//! ```
//! use gasvdb::prelude::*;
//!
//! // The steam of Figure 7.3 at a coarse resolution, with no shadow tables.
//! let steam = load_preset_with("steam-teacup", &[Override::new("grid.resolution", "24", "example")])?;
//! let options = BakeOptions { shadows: None, ..BakeOptions::default() };
//! let baked = bake_preset(&steam, &options, &())?;
//! assert!(baked.report.active_voxels > 0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]
#![warn(unreachable_pub)]
#![deny(dead_code)]

mod aabb;
pub mod atomic_file;
mod bake;
mod blackbody;
mod color_space;
mod compare;
mod drand48;
mod emission;
pub mod export;
mod field;
mod flow;
pub mod geometry;
pub mod grid;
mod input;
mod light;
pub mod limits;
pub mod nanovdb;
pub mod noise;
mod noise_space;
mod occupancy;
mod params;
pub mod pipeline;
pub mod preset;
mod progress;
pub mod render;
pub mod scene;
pub mod schema;
pub mod shadow;
mod shaping;
mod shard;
mod solid_space;
pub mod vdb;
pub mod vdf;

pub use aabb::Aabb;
pub use bake::{BakeError, BakeReport, BakeSettings, bake, bake_part, index_range};
pub use blackbody::radiance as blackbody_radiance;
pub use color_space::{ColorIndex, ColorParams, ColorSpace};
pub use compare::{
    BIN, Difference, LOCAL_BIN, LocalDifference, SizeMismatch, binned, compare, difference_image,
    local_difference,
};
pub use drand48::Drand48;
pub use emission::{EmissionParams, Flame, MAX_TEMPERATURE, TEMPERATURE_SCALE};
pub use field::{
    DenseDensity, DenseSampler, DensityField, GridField, MAX_DENSE_CELLS, ModelField, ModelSampler,
    Sample, integrate_segment, ray_box,
};
pub use flow::{
    Advection, Flow, FlowError, FlowOctave, FlowParams, Flowing, KindKeys, LATTICE_VOXELS,
    MIN_BAND_VOXELS, Obstacle, ObstacleKind, ObstacleSpec, OctaveSpec,
};
pub use grid::voxel_center;
pub use light::{Light, LightShape};
pub use occupancy::Occupancy;
pub use params::{Key, KeyInfo, Range, Type as KeyType, tidy_floats};
pub use pipeline::{
    BakeOptions, Baked, DensityValues, FileFormat, JobError, bake_preset, write_vdb,
};
pub use pipeline::{RenderJob, RenderOptions};
pub use preset::{LoadedPreset, Override, load as load_preset, load_with as load_preset_with};
pub use progress::Progress;
pub use render::{Image, ShadowMode};
pub use shaping::{
    OFFSET_SIZE, OFFSET_TABLE_SEED, OffsetTable, POW_TABLE_SIZE, PowerEval, PowerFunction,
    RAMP_SIZE, RampTable, ease, sine_veins,
};
pub use shard::Shard;
pub use solid_space::{GasObject, Motion, NoiseSpace};
pub use vdb::read_file as read_vdb;

/// The entry points in one `use gasvdb::prelude::*;`.
pub mod prelude {
    pub use crate::compare::compare;
    pub use crate::pipeline::{
        BakeOptions, Baked, JobError, RenderJob, RenderOptions, bake_preset,
    };
    pub use crate::preset::{
        LoadedPreset, Override, load as load_preset, load_with as load_preset_with,
    };
    pub use crate::render::{Image, ShadowMode};
    pub use crate::vdb::{Codec, Storage, read_file as read_vdb};
}
