//! gasvdb: David Ebert's procedural gases ("Procedural Modeling of Gases", in *Texturing &
//! Modeling: A Procedural Approach*) baked into OpenVDB files.
//!
//! Data flows one way: [`preset`] → model ([`vdf`], placed by [`solid_space`]) → bake →
//! sparse grid → VDB file / shadow tables → render. Every concept of the chapter lives in
//! the module named after it:
//!
//! | concept | module |
//! |---|---|
//! | drand48, the chapter's random numbers | [`drand48`] |
//! | noise lattice, `calc_noise`, `turbulence` | [`noise`] |
//! | power table, sine veins, ramp and offset tables, `ease` | [`shaping`] |
//! | solid spaces: noise space and gas objects | [`solid_space`] |
//! | volume density functions (`basic_gas`, fog, steam, smoke) | [`vdf`] |
//! | presets: scene files, embedded and on disk | [`preset`] |
//! | sparse 5-4-3 grids, transforms, trilinear sampling | [`grid`] |
//! | baking a gas into a grid | [`bake`] |
//! | the `.vdb` format (knows nothing of gases) | [`vdb`] |
//! | preset → bake → file | [`pipeline`] |
//! | lights | [`light`] |
//! | density fields (grid or model) and line integrals | [`field`] |
//! | shadow tables ("Volumetric Shadowing") | [`shadow`] |
//! | the volume marcher, surfaces, the teacup, images | [`render`] |
//! | render jobs from presets and files | [`scene`] |
//! | image comparison | [`compare`] |
//! | Mitsuba export | [`export`] |
//! | atomic output files, progress | [`atomic_file`], [`progress`] |
//!
//! The command-line tool is a thin layer over this library ([`cli`]).

#![warn(missing_docs)]

pub mod aabb;
pub mod atomic_file;
pub mod bake;
pub mod cli;
pub mod compare;
pub mod drand48;
pub mod export;
pub mod field;
pub mod grid;
pub mod light;
pub mod noise;
pub mod pipeline;
pub mod preset;
pub mod progress;
pub mod render;
pub mod scene;
pub mod shadow;
pub mod shaping;
pub mod solid_space;
pub mod vdb;
pub mod vdf;
