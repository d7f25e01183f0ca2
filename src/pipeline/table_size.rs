//! How many points a job's shadow tables get: the preset's `render.shadow_resolution`,
//! else sized by accuracy ([`crate::shadow::TableSize::Accurate`]) — for a still on its own
//! density, and for a frame of an animated preset once for the whole animation.
//!
//! Sized frame by frame, a sequence's tables jumped between sizes (96³, 144³, 216³, 256³
//! over smoke-column's frames), and with them the error of each frame's light: the
//! sequence flickered by about 0.5 % in brightness. So every frame of an animated preset
//! gets one size: the largest the accuracy rule picks over three frames spread over the
//! preset's `[animation]` frames (its first, middle and last, [`sizing_frames`]). It depends on the
//! preset and the bake's options alone, not on the frames a job asks for, so a frame baked
//! alone, in a sequence, in shards or on another node of a cluster has the same table, byte
//! for byte. The size is worked out once per process and preset (a sequence's first frame
//! pays for it, the others reuse it).

use std::collections::HashMap;
use std::sync::Mutex;

use super::{BakeOptions, JobError, Stage, bake_id_of};
use crate::bake;
use crate::field::GridField;
use crate::preset::LoadedPreset;
use crate::scene::build;
use crate::shadow::{ShadowTable, TableBuild, TableSize};

/// Sizes worked out so far, by the bake id of the preset and options without their frame.
static SIZES: Mutex<Option<HashMap<String, f32>>> = Mutex::new(None);

/// The frames of `[first, last]` the size is chosen on: the first, the middle and the last.
pub(super) fn sizing_frames([first, last]: [u32; 2]) -> Vec<u32> {
    let mut frames = vec![first, first + (last - first) / 2, last];
    frames.dedup();
    frames
}

/// The table size of a bake of `loaded` with `options`: fixed when the preset gives one;
/// for a frame of an animated preset sized by accuracy, the one size of every frame (the
/// module's rule) as a fixed size; else the accuracy rule on the bake's own density.
pub(crate) fn of_bake(loaded: &LoadedPreset, options: &BakeOptions) -> Result<TableSize, JobError> {
    let p = &loaded.preset;
    let size = build::table_size(&p.render);
    let (Some(_), TableSize::Accurate { .. }, false) = (options.frame, size, p.lights.is_empty())
    else {
        return Ok(size);
    };
    let still = BakeOptions {
        frame: None,
        ..options.clone()
    };
    let (_, key) = bake_id_of(loaded, &still)?;
    if let Some(n) = SIZES
        .lock()
        .ok()
        .and_then(|s| s.as_ref().and_then(|m| m.get(&key).copied()))
    {
        return Ok(TableSize::Cell(n));
    }
    let lights = build::lights(&p.lights);
    let surfaces = build::surfaces(&p.surfaces);
    let how = TableBuild {
        size,
        source: crate::shadow::ShadowSource::Grid,
        occluders: &surfaces,
        progress: &(),
        // Only the size is kept: its estimate is not reported.
        view: None,
    };
    // The finest cell any sizing frame needs, in density voxels.
    let mut n = f32::INFINITY;
    for frame in sizing_frames(p.animation.frames()) {
        let options = BakeOptions {
            frame: Some(frame),
            ..options.clone()
        };
        let stage = Stage::of(loaded, &options, true)?;
        let (mut grid, _) = bake::bake(&stage.gas, &stage.settings(&options), &())?;
        grid.tree.prune_inactive();
        let field = GridField::new(&grid);
        let step = crate::field::DensityField::step(&field).max(1e-6);
        for table in ShadowTable::build_each(&field, &lights, &how) {
            n = n.min(table.cell_size() / step);
        }
    }
    if !n.is_finite() {
        return Ok(size);
    }
    // To the nearest candidate, so that the rounding of a cell size read back is no
    // different size.
    let n = crate::shadow::COARSE_CANDIDATES
        .into_iter()
        .chain(crate::shadow::CANDIDATES)
        .min_by(|a, b| (a - n).abs().total_cmp(&(b - n).abs()))
        .unwrap_or(n);
    if let Ok(mut sizes) = SIZES.lock() {
        sizes.get_or_insert_with(HashMap::new).insert(key, n);
    }
    Ok(TableSize::Cell(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizing_frames_spread_over_the_animation() {
        assert_eq!(sizing_frames([1, 48]), vec![1, 24, 48]);
        assert_eq!(sizing_frames([5, 5]), vec![5]);
        assert_eq!(sizing_frames([1, 2]), vec![1, 2]);
    }
}
