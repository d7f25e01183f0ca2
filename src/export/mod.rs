//! Exports of a render job to other renderers' scene formats, for cross-checking: Mitsuba
//! 3 (`mitsuba.rs`: the density as a `.vol` grid and a scene XML).

mod mitsuba;

pub use mitsuba::{
    ExportError, MAX_VOXELS, MitsubaScene, VOL_FLOAT32, VOL_MAGIC, VOL_VERSION, export as mitsuba,
    vol_file,
};
