//! Solid geometry of a scene: the surfaces composited with the gas (planes, disks, spheres,
//! boxes, cylinders, tori, triangle meshes) and the teacup group built from them; the solids
//! whose signed distances shape the gas (`[shape]`), the opening of a vessel and the curve
//! of a smoke's path. Below the models, the renderer, which shades the surfaces, and the
//! shadow tables, which they occlude.
//!
//! | concept | file |
//! |---|---|
//! | surfaces and their ray intersections | `surface.rs` |
//! | surfaces as triangle meshes (OBJ export) | `mesh.rs` |
//! | the teacup group, and the cup as a solid | `teacup.rs` |
//! | placement (translation, Euler rotation, scale) | `placement.rs` |
//! | triangle meshes and their queries | `triangles.rs` |
//! | Wavefront OBJ reading | `obj.rs` |
//! | generalised winding numbers | `winding_number.rs` |
//! | signed distances of solids | `solid.rs` |
//! | a solid's signed distance on a lattice | `sampled.rs` |
//! | a mesh envelope's voxel distances and sides, kept between bakes | `side_memo.rs` |
//! | a vessel's opening | `opening.rs` |
//! | a smooth path with frames | `curve.rs` |

mod curve;
mod mesh;
mod mesh_cache;
mod obj;
mod opening;
mod placement;
mod sampled;
mod side_memo;
mod solid;
mod surface;
pub(crate) mod teacup;
pub use teacup::Teacup;
mod triangles;
mod winding_number;

pub use curve::{Curve, CurveCoordinates, CurveError, SAMPLES_PER_SPAN};
pub(crate) use mesh::tessellate_with;
pub use mesh::{FAR_PLANE, Mesh, SEGMENTS, surface_obj, tessellate, to_obj};
pub use mesh_cache::{CACHED_TRIANGLES, key_of as mesh_key, shared as shared_mesh};
pub use obj::{parse_obj, read_obj, read_obj_shared};
pub use opening::{Opening, SLICE_DEPTH, opening};
pub use placement::{Placement, rotation_from_degrees};
pub use sampled::{MAX_SAMPLED_NODES, SampledDistance};
pub use side_memo::{ENVELOPE_SIDES, MEMO_VOXELS, Side, SideMemo, memo_key};
pub use solid::{Solid, SolidShape};
pub use surface::{
    Hit, Material, NoOccluders, Occluder, SURFACE_EPSILON, Shape, Surface, Surfaces,
};
pub use triangles::{MeshError, TriangleMesh, check_mesh_size, mesh_memory};
