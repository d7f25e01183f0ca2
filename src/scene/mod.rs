//! The scene layer: the one translator between descriptions (preset files, the presets
//! stored in our `.vdb` files, command-line values) and the runtime objects the bake, the
//! shadow tables and the renderer use.
//!
//! - [`crate::preset`] parses and validates descriptions (command-line values are merged in
//!   as a partial preset first, [`crate::preset::Override`]);
//! - [`build`] turns lights and surfaces into runtime objects;
//! - [`budget`] estimates memory and work from the validated scene and refuses a job up
//!   front;
//! - [`job`] assembles a render job from a preset or a `.vdb` file.

pub mod budget;
pub mod build;
pub mod job;

pub use budget::{BudgetError, Estimate};
pub use job::{Density, RenderJob, RenderOptions, SceneError, surfaces_of};
