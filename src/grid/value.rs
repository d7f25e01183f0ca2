//! What a tree may hold: float densities, or vectors (a `vel` grid).

/// A voxel value of a tree: `f32` (OpenVDB's `FloatGrid`) or [`glam::Vec3`] (`Vec3SGrid`).
/// `Default` is the value of a child's slot in an internal node's tile table (0, as
/// OpenVDB writes).
pub trait Value: Copy + PartialEq + Default + Send + Sync + std::fmt::Debug + 'static {}

impl Value for f32 {}

impl Value for glam::Vec3 {}
