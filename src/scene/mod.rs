//! The scene layer: the one translator between descriptions (preset files, the presets
//! stored in our `.vdb` files, command-line values) and the runtime objects the bake, the
//! shadow tables and the renderer use.
//!
//! - [`crate::preset`] parses and validates descriptions (command-line values are merged in
//!   as a partial preset first, [`crate::preset::Override`]); it builds nothing;
//! - [`build`] turns them into runtime objects: the gas object of a frame (lattice, noise
//!   space, motion, turbulence, model), lights, surfaces, table sizes;
//! - [`budget`] estimates memory and work from the validated scene and refuses a job up
//!   front.
//!
//! The jobs that use these objects are the pipeline's ([`crate::pipeline`]); nothing here
//! imports it.

pub(crate) mod budget;
pub(crate) mod build;

pub use budget::{
    BudgetError, Estimate, OtherGrids, PROCESS_BYTES, Part, add_dense_copy, add_grid, add_image,
    add_other_grids, add_tables, check_steps,
};
pub use build::{
    emission, envelope, gas_object, lattice, light, lights, model, motion, noise_space, surfaces,
    table_size, vessel_opening,
};
