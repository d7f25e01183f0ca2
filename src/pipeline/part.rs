//! Part files of a sharded bake ([`crate::shard`] says which leaves a shard bakes): baking
//! one, the codec of the bake's options they carry, and the merge that joins them into
//! exactly the file one bake writes.
//!
//! A part file holds its shard's `density` grid as the model's values (before the bake's
//! value scaling, axis turn and transform scaling, which the merge applies), in full 32-bit
//! floats, no shadow tables, and in its metadata the preset, the bake's options
//! ([`encode_options`]), `K/N`, the id of the whole bake and a digest of its own leaves
//! and tiles (`gasvdb:part_digest`), which the merge checks: a part damaged on its way
//! through a cluster's file system is refused, never merged.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::{BakeOptions, Baked, DensityValues, JobError, Stage, bake_id_of, finish};
use crate::bake::{self, BakeReport};
use crate::grid::{Grid, Transform, UpAxis};
use crate::preset::LoadedPreset;
use crate::progress::Progress;
use crate::schema::{self, DENSITY_GRID};
use crate::shadow::ShadowSource;
use crate::shard::Shard;
use crate::vdb::{Codec, MetaValue, Storage, VdbGrid};

/// Bakes shard `shard` of a preset's frame: a part file's `density` grid, the model's
/// values in full floats, no tables, with the whole bake's id, its options, `K/N` and the
/// digest of its values in its metadata.
pub fn bake_shard(
    loaded: &LoadedPreset,
    options: &BakeOptions,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<(VdbGrid, BakeReport), JobError> {
    let stage = Stage::of(loaded, options, false)?;
    let p = &loaded.preset;
    if p.emission.is_some() || p.color.is_some() {
        return Err(JobError::Option {
            option: "shard",
            message: format!(
                "a sharded bake writes the density only, and `{}` glows or has colour ([emission], [color]): bake it whole (its flame, temperature and colour grids cost far less than its density)",
                loaded.name
            ),
        });
    }
    let (grid, report) =
        bake::bake_part(&stage.gas, &stage.settings(options), Some(shard), progress)?;
    if progress.cancelled() {
        return Err(JobError::Cancelled);
    }
    let (toml, id) = bake_id_of(loaded, options)?;
    let mut metadata = schema::density_metadata(
        &loaded.name,
        loaded.preset.model.name(),
        toml,
        stage.sampling.pixel_size,
        UpAxis::Y,
    );
    metadata.insert(schema::META_BAKE_ID, MetaValue::String(id));
    metadata.insert(schema::META_SHARD, MetaValue::String(shard.to_string()));
    metadata.insert(
        schema::META_SHARD_OPTIONS,
        MetaValue::String(encode_options(options)),
    );
    metadata.insert(
        schema::META_PART_DIGEST,
        MetaValue::String(schema::tree_digest(&grid)),
    );
    let mut part = VdbGrid {
        name: DENSITY_GRID.into(),
        metadata,
        grid,
        storage: part_storage(options.storage),
    };
    schema::seal(&mut part);
    Ok((part, report))
}

/// How a part stores its density: the bake's codec, always full floats (the merge must see
/// the exact values; half floats are applied when the merged grid is written).
fn part_storage(storage: Storage) -> Storage {
    Storage {
        codec: storage.codec,
        half: false,
    }
}

/// What the merge keeps of the first part to compare the others with.
struct First {
    path: String,
    id: String,
    options: String,
    toml: String,
    name: String,
    count: u32,
    in_file: bool,
}

/// Joins the parts at `paths` (in any order) of one sharded bake and finishes it as
/// [`super::bake_preset`] does: the same [`Baked`] (and so, written the same way, the same
/// bytes; its `shadows_in_file` is the parts').
///
/// Refused, naming the files: a file that is not a part, a part whose values do not match
/// its digest, parts of different bakes or splits, of bakes with and without
/// `shadows_in_file`, a shard given twice or missing. The parts are read one at a time and
/// their leaves moved into the result, so memory is the result plus one part.
pub fn merge_parts(paths: &[PathBuf], progress: &dyn Progress) -> Result<Baked, JobError> {
    let text = |g: &VdbGrid, key: &str| {
        g.metadata
            .get(key)
            .and_then(|v| v.as_str())
            .map(str::to_string)
    };
    let mismatch = |s: String| JobError::Mismatch(s);
    let mut grid: Option<Grid> = None;
    let mut first: Option<First> = None;
    let mut seen: BTreeMap<u32, String> = BTreeMap::new();
    progress.phase("merging", paths.len() as u64);
    for path in paths {
        let shown = path.display().to_string();
        let file = crate::vdb::read_file(path).map_err(|source| JobError::Read {
            path: path.clone(),
            source,
        })?;
        let part = file
            .grids
            .into_iter()
            .filter_map(|g| g.grid)
            .find(|g| g.name == DENSITY_GRID)
            .ok_or_else(|| {
                mismatch(format!(
                    "{shown}: no `density` grid: not a part of a sharded bake"
                ))
            })?;
        // The part's metadata as written: a damaged key would merge into a file that
        // says something else of itself.
        if let Some(w) = schema::check_seal(&part) {
            return Err(mismatch(format!(
                "{shown}: {w}; the part is damaged: bake it again"
            )));
        }
        if part.metadata.get(schema::META_DIGEST).is_none() {
            return Err(mismatch(format!(
                "{shown}: no `{}`: a part of an older gasvdb, or damaged; bake it again",
                schema::META_DIGEST
            )));
        }
        let (Some(tag), Some(id), Some(opts), Some(toml)) = (
            text(&part, schema::META_SHARD),
            text(&part, schema::META_BAKE_ID),
            text(&part, schema::META_SHARD_OPTIONS),
            text(&part, schema::META_PARAMETERS),
        ) else {
            return Err(mismatch(format!(
                "{shown}: not a part of a sharded bake (no `{}`): bake it with `gasvdb bake PRESET --shard K/N`",
                schema::META_SHARD
            )));
        };
        let shard: Shard = tag
            .parse()
            .map_err(|e| mismatch(format!("{shown}: `{}`: {e}", schema::META_SHARD)))?;
        match text(&part, schema::META_PART_DIGEST) {
            Some(d) if d == schema::tree_digest(&part.grid) => {}
            Some(_) => {
                return Err(mismatch(format!(
                    "{shown}: its values do not match the digest written with them (`{}`): the part is damaged; bake shard {shard} again",
                    schema::META_PART_DIGEST
                )));
            }
            None => {
                return Err(mismatch(format!(
                    "{shown}: no `{}`: a part of an older gasvdb, or damaged; bake shard {shard} again",
                    schema::META_PART_DIGEST
                )));
            }
        }
        let in_file = decode_options(&opts)
            .map_err(|e| mismatch(format!("{shown}: `{}`: {e}", schema::META_SHARD_OPTIONS)))?
            .shadows_in_file;
        let name = text(&part, schema::META_PRESET).unwrap_or_default();
        match &first {
            None => {
                first = Some(First {
                    path: shown.clone(),
                    id: id.clone(),
                    options: opts,
                    toml,
                    name,
                    count: shard.count,
                    in_file,
                });
            }
            Some(f) => {
                if shard.count != f.count {
                    return Err(mismatch(format!(
                        "{shown} is shard {shard}, but {} is one of {}: the parts come from different splits",
                        f.path, f.count
                    )));
                }
                if in_file != f.in_file {
                    let with = |b: bool| if b { "with" } else { "without" };
                    return Err(mismatch(format!(
                        "{shown} was baked {} --shadows-in-file, {} {}: bake every shard the same way",
                        with(in_file),
                        f.path,
                        with(f.in_file)
                    )));
                }
                if id != f.id {
                    return Err(mismatch(format!(
                        "{shown} (preset `{name}`) belongs to a different bake than {} (preset `{}`): the preset or the options differ",
                        f.path, f.name
                    )));
                }
            }
        }
        if let Some(other) = seen.insert(shard.index, shown.clone()) {
            return Err(mismatch(format!(
                "shard {shard} is given twice: {other} and {shown}"
            )));
        }
        match &mut grid {
            None => grid = Some(part.grid),
            Some(g) => join_into(g, part.grid),
        }
        progress.advance(1);
    }
    let Some(first) = first else {
        return Err(mismatch("no parts to merge".into()));
    };
    let count = first.count;
    let missing: Vec<String> = (1..=count)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(mismatch(format!(
            "missing shard{} {} of bake {}",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", "),
            first.id
        )));
    }
    let origin = format!("the parts of {}", first.path);
    let loaded = crate::preset::parse(&first.name, &origin, &first.toml)?;
    let options = decode_options(&first.options).map_err(|e| {
        mismatch(format!(
            "{}: `{}`: {e}",
            first.path,
            schema::META_SHARD_OPTIONS
        ))
    })?;
    let (_, check) = bake_id_of(&loaded, &options)?;
    if check != first.id {
        return Err(mismatch(format!(
            "{}: the stored preset and options do not give the parts' bake id {} (written by another version of gasvdb?)",
            first.path, first.id
        )));
    }
    let stage = Stage::of(&loaded, &options, options.table_source().is_some())?;
    let grid =
        grid.unwrap_or_else(|| Grid::new(Transform::uniform(f64::from(stage.sampling.voxel_size))));
    let report = BakeReport {
        evaluated_leaves: 0,
        evaluated_voxels: 0,
        leaves: grid.tree.leaf_count(),
        tiles: 0,
        active_voxels: grid.tree.active_voxel_count(),
        seconds: 0.0,
    };
    finish(&loaded, &options, stage, grid, report, progress)
}

/// Copies the leaves and active tiles of `part` into `into` (then `part` is dropped).
fn join_into(into: &mut Grid, part: Grid) {
    let mut tiles = Vec::new();
    part.tree
        .visit_active_tiles(&mut |o, log2, v| tiles.push((o, log2, v)));
    part.tree
        .visit_leaves(&mut |leaf| into.tree.insert_leaf(Box::new(leaf.clone())));
    for (o, log2, v) in tiles {
        into.tree.set_tile(o, log2, v, true);
    }
}

/// The bake options of a part, as text: `key=value` pairs separated by `;`, floats as the
/// hex of their bits (so they come back exactly). Every field of [`BakeOptions`] that
/// decides the bake is written (the destructuring below makes a new field a compile error
/// here); the memory limit is not, as it does not change the file. The bake id digests
/// this text ([`bake_id_of`]).
pub(super) fn encode_options(o: &BakeOptions) -> String {
    let BakeOptions {
        cutoff,
        storage: Storage { codec, half },
        shadows,
        shadows_in_file,
        up,
        frame,
        values,
        scale,
        max_memory: _,
        grids: _,
    } = o;
    let bits = |x: f32| format!("{:08x}", x.to_bits());
    let codec = match codec {
        Codec::None => "none",
        Codec::Zip => "zip",
        Codec::Blosc => "blosc",
    };
    let values = match values {
        DensityValues::Raw => "raw".to_string(),
        DensityValues::Extinction => "extinction".to_string(),
        DensityValues::Scaled(k) => format!("scaled:{}", bits(*k)),
    };
    format!(
        "cutoff={};codec={codec};half={half};shadows={};up={};frame={};values={values};scale={};in_file={shadows_in_file}",
        bits(*cutoff),
        shadows.map_or("none", ShadowSource::name),
        up.name(),
        frame.map_or("none".to_string(), |f| f.to_string()),
        bits(*scale),
    )
}

/// Keys [`encode_options`] writes, each once.
const OPTION_KEYS: [&str; 9] = [
    "cutoff", "codec", "half", "shadows", "up", "frame", "values", "scale", "in_file",
];

/// The options [`encode_options`] wrote (the memory limit the default), or what is wrong
/// with the text.
fn decode_options(s: &str) -> Result<BakeOptions, String> {
    let mut o = BakeOptions::default();
    let float = |v: &str| {
        u32::from_str_radix(v, 16)
            .map(f32::from_bits)
            .map_err(|_| format!("`{v}` is not a float's bits"))
    };
    let mut seen = Vec::new();
    for pair in s.split(';') {
        let (key, v) = pair
            .split_once('=')
            .ok_or_else(|| format!("`{pair}` is not key=value"))?;
        let wrong = || format!("`{key}` = `{v}` is not understood");
        match key {
            "cutoff" => o.cutoff = float(v)?,
            "codec" => {
                o.storage.codec = match v {
                    "none" => Codec::None,
                    "zip" => Codec::Zip,
                    "blosc" => Codec::Blosc,
                    _ => return Err(wrong()),
                }
            }
            "half" => o.storage.half = v.parse().map_err(|_| wrong())?,
            "shadows" => {
                o.shadows = match v {
                    "none" => None,
                    "grid" => Some(ShadowSource::Grid),
                    "model" => Some(ShadowSource::Model),
                    _ => return Err(wrong()),
                }
            }
            "up" => {
                o.up = match v {
                    "y" => UpAxis::Y,
                    "z" => UpAxis::Z,
                    _ => return Err(wrong()),
                }
            }
            "frame" => {
                o.frame = match v {
                    "none" => None,
                    f => Some(f.parse().map_err(|_| wrong())?),
                }
            }
            "values" => {
                o.values = match v.split_once(':') {
                    None if v == "raw" => DensityValues::Raw,
                    None if v == "extinction" => DensityValues::Extinction,
                    Some(("scaled", k)) => DensityValues::Scaled(float(k)?),
                    _ => return Err(wrong()),
                }
            }
            "scale" => o.scale = float(v)?,
            "in_file" => o.shadows_in_file = v.parse().map_err(|_| wrong())?,
            _ => return Err(format!("unknown option `{key}`")),
        }
        if seen.contains(&key) {
            return Err(format!("option `{key}` is given twice"));
        }
        seen.push(key);
    }
    if let Some(missing) = OPTION_KEYS.iter().find(|k| !seen.contains(k)) {
        return Err(format!("option `{missing}` is missing"));
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_round_trip() {
        let o = BakeOptions {
            cutoff: 0.125,
            storage: Storage {
                codec: Codec::Blosc,
                half: true,
            },
            shadows: Some(ShadowSource::Model),
            shadows_in_file: true,
            up: UpAxis::Z,
            frame: Some(17),
            values: DensityValues::Scaled(3.3),
            scale: 0.01,
            max_memory: crate::limits::DEFAULT_MAX_MEMORY,
            grids: super::super::GridSet::ALL,
        };
        let s = encode_options(&o);
        assert_eq!(decode_options(&s), Ok(o));
        let d = BakeOptions::default();
        assert_eq!(decode_options(&encode_options(&d)), Ok(d));
        assert!(decode_options("cutoff=00000000").is_err());
        assert!(decode_options(&s.replace("codec=blosc", "codec=lz4")).is_err());
        assert!(decode_options(&format!("{s};half=true")).is_err());
    }
}
