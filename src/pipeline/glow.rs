//! The glow grids of a bake: the flame and temperature of `[emission]` and the colour of
//! `[color]` ([`crate::emission`], [`crate::color_space`]), sampled on the density's
//! lattice, and the choice of which grids a bake writes (`--grids`, Python's `grids=`).
//!
//! - `flame` is baked as any gas is (its own sparse grid over its own support: the flame's
//!   voxels where there is no smoke too), values in 0–1.
//! - `temperature` is active where the flame is: kelvin / [`TEMPERATURE_SCALE`].
//! - `color` (Vec3s) is active on the density's active voxels.
//!
//! All three are turned and scaled as the density is (`--up z`, `--scale`), and carry its
//! frame, time and bake id.

use glam::Vec3;

use super::{BakeOptions, JobError};
use crate::bake::{self, BakeSettings};
use crate::emission::{TEMPERATURE_SCALE, temperature};
use crate::grid::{Grid, LEAF_SIZE, Leaf, Node, UpAxis};
use crate::preset::{Preset, Sampling};
use crate::progress::Progress;
use crate::scene::build;
use crate::schema::{self, COLOR_GRID, DENSITY_GRID, FLAME_GRID, TEMPERATURE_GRID, VELOCITY_GRID};
use crate::vdb::{MetaValue, Metadata, VdbGrid};

/// Which grids a bake writes beside the density (which it always writes: its shadow
/// tables, its metadata and every reader need it). The default writes every grid the
/// preset makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridSet {
    /// A frame's `vel`.
    pub velocity: bool,
    /// `[emission]`'s `flame`.
    pub flame: bool,
    /// `[emission]`'s `temperature`.
    pub temperature: bool,
    /// `[color]`'s `color`.
    pub color: bool,
    /// Whether the grids were asked for by name ([`parse`](Self::parse)): each is then
    /// checked to be one the preset makes; the default set writes what there is.
    pub asked: bool,
}

impl Default for GridSet {
    fn default() -> Self {
        Self::ALL
    }
}

impl GridSet {
    /// Every grid the preset makes.
    pub const ALL: GridSet = GridSet {
        velocity: true,
        flame: true,
        temperature: true,
        color: true,
        asked: false,
    };

    /// The names a bake may be asked for.
    pub const NAMES: [&'static str; 5] = [
        DENSITY_GRID,
        VELOCITY_GRID,
        FLAME_GRID,
        TEMPERATURE_GRID,
        COLOR_GRID,
    ];

    /// The set of `names` (each one of [`NAMES`](Self::NAMES), `density` among them).
    pub fn parse<S: AsRef<str>>(names: &[S]) -> Result<GridSet, JobError> {
        let bad = |message: String| JobError::Option {
            option: "grids",
            message,
        };
        let mut set = GridSet {
            velocity: false,
            flame: false,
            temperature: false,
            color: false,
            asked: true,
        };
        let mut density = false;
        for name in names {
            match name.as_ref().trim() {
                DENSITY_GRID => density = true,
                VELOCITY_GRID => set.velocity = true,
                FLAME_GRID => set.flame = true,
                TEMPERATURE_GRID => set.temperature = true,
                COLOR_GRID => set.color = true,
                other => {
                    return Err(bad(format!(
                        "unknown grid `{other}`: expected some of {}",
                        Self::NAMES.join(", ")
                    )));
                }
            }
        }
        if !density {
            return Err(bad(format!(
                "`density` must be among the grids: it is always written (the shadow tables, the metadata and every reader need it); asked for: {}",
                names
                    .iter()
                    .map(|n| n.as_ref().trim().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        Ok(set)
    }

    /// Checks that the preset (and the frame) can make every grid asked for: `flame` and
    /// `temperature` need `[emission]`, `color` needs `[color]`, `vel` a frame. The default
    /// set asks for what there is and always passes; names asked for are each checked,
    /// all five as much as one.
    pub(super) fn check(&self, p: &Preset, frame: Option<u32>) -> Result<(), JobError> {
        if !self.asked {
            return Ok(());
        }
        let bad = |grid: &str, why: &str| {
            Err(JobError::Option {
                option: "grids",
                message: format!("`{grid}` cannot be written: {why}"),
            })
        };
        if (self.flame || self.temperature) && p.emission.is_none() {
            let g = if self.flame {
                FLAME_GRID
            } else {
                TEMPERATURE_GRID
            };
            return bad(g, "the preset has no [emission]");
        }
        if self.color && p.color.is_none() {
            return bad(COLOR_GRID, "the preset has no [color]");
        }
        if self.velocity && frame.is_none() {
            return bad(
                VELOCITY_GRID,
                "a still has no velocity: bake frames (`--frames A-B`; Python's `frames=(a, b)`)",
            );
        }
        Ok(())
    }
}

/// The flame and temperature of a frame, Y-up in world units, on voxels of `voxel_size`:
/// none without `[emission]` or when neither is asked for.
pub(super) fn bake_flame(
    p: &Preset,
    sampling: &Sampling,
    options: &BakeOptions,
    progress: &dyn Progress,
) -> Result<Option<(Grid, Grid)>, JobError> {
    let (Some(e), Some(flame)) = (build::emission(p), build::flame_object(p, sampling)) else {
        return Ok(None);
    };
    if !(options.grids.flame || options.grids.temperature) {
        return Ok(None);
    }
    let settings = BakeSettings {
        voxel_size: sampling.voxel_size,
        cutoff: options.cutoff,
    };
    let (mut grid, _) = bake::bake(&flame, &settings, progress)?;
    grid.tree.prune_inactive();
    let transform = grid.transform;
    let tree = grid.tree.map_active_at(0.0, |ijk, f| {
        let y = transform.index_to_world(ijk).y as f32;
        temperature(&e, f, y) / TEMPERATURE_SCALE
    });
    let temperature = Grid { tree, transform };
    Ok(Some((grid, temperature)))
}

/// The colour of `density` (its model's ρ, Y-up, in world units): the `[color]` space at
/// each active voxel, a leaf at a time ([`ColorSpace::leaf_colors`]), as three float grids
/// of the density's topology (turned and scaled as the density is, then joined by
/// [`joined`]). None without `[color]` or when not asked for.
pub(super) fn color_channels(
    p: &Preset,
    sampling: &Sampling,
    options: &BakeOptions,
    density: &Grid,
) -> Option<[Grid; 3]> {
    if !options.grids.color {
        return None;
    }
    let space = build::color_space(p, sampling)?;
    let transform = density.transform;
    let vs = f64::from(sampling.voxel_size);
    let mut channels = [
        Grid::new(transform),
        Grid::new(transform),
        Grid::new(transform),
    ];
    let mut colors = [Vec3::ZERO; LEAF_SIZE];
    density.tree.visit_leaves(&mut |leaf| {
        space.leaf_colors(leaf.origin(), vs, &leaf.values, &mut colors);
        for (k, channel) in channels.iter_mut().enumerate() {
            let mut l = Box::new(Leaf::new(leaf.origin(), 0.0));
            l.mask = leaf.mask.clone();
            for i in leaf.mask.iter_ones() {
                l.values[i] = colors[i][k];
            }
            channel.tree.insert_leaf(l);
        }
    });
    density.tree.visit_active_tiles(&mut |origin, log2, rho| {
        // A tile is one value: the colour at its centre.
        let centre = origin.as_dvec3() + glam::DVec3::splat(((1i64 << log2) as f64 - 1.0) / 2.0);
        let c = space.color(transform.index_to_world(centre).as_vec3(), rho);
        for (k, channel) in channels.iter_mut().enumerate() {
            channel.tree.set_tile(origin, log2, c[k], true);
        }
    });
    Some(channels)
}

/// Three float grids of one topology (a colour's channels, placed) as one Vec3s grid.
pub(super) fn joined([r, g, b]: [Grid; 3]) -> Grid<Vec3> {
    let accessors = std::cell::RefCell::new((g.tree.accessor(), b.tree.accessor()));
    let tree = r.tree.map_active_at(Vec3::ZERO, |ijk, v| {
        let at = ijk.floor().as_ivec3();
        let (ga, ba) = &mut *accessors.borrow_mut();
        Vec3::new(v, ga.get(at), ba.get(at))
    });
    Grid {
        tree,
        transform: r.transform,
    }
}

/// A Y-up glow grid turned to `up` and scaled by `scale` as the density is.
pub(super) fn placed(grid: Grid, up: UpAxis, scale: f32) -> Result<Grid, JobError> {
    let mut grid = match up {
        UpAxis::Y => grid,
        UpAxis::Z => grid.to_z_up().ok_or_else(|| {
            JobError::Invalid(
                "the flame grid's transform is not a uniform scale, so it cannot be turned Z-up"
                    .into(),
            )
        })?,
    };
    if scale != 1.0 {
        grid.transform = grid.transform.scaled(scale as f64);
    }
    Ok(grid)
}

/// The glow grids as written: `flame`, `temperature` and `color`, each sealed with its
/// digest, each asked for, with the metadata of [`schema::glow_metadata`].
pub(super) fn grids(
    p: &Preset,
    options: &BakeOptions,
    density: &VdbGrid,
    flame: Option<(Grid, Grid)>,
    color: Option<Grid<Vec3>>,
) -> (Vec<VdbGrid>, Option<VdbGrid<Vec3>>) {
    let storage = density.storage;
    let mut floats = Vec::new();
    if let (Some((f, t)), Some(e)) = (flame, &p.emission) {
        let named = |name: &str, grid: Grid, extra: &[(&str, MetaValue)]| {
            let mut g = VdbGrid {
                name: name.into(),
                metadata: schema::glow_metadata(&density.metadata, extra),
                grid,
                storage,
            };
            schema::seal(&mut g);
            g
        };
        if options.grids.flame {
            floats.push(named(
                FLAME_GRID,
                f,
                &[(
                    schema::META_FLAME_UNITS,
                    MetaValue::String(schema::FLAME_UNITS.into()),
                )],
            ));
        }
        if options.grids.temperature {
            floats.push(named(
                TEMPERATURE_GRID,
                t,
                &[
                    (
                        schema::META_TEMPERATURE_UNITS,
                        MetaValue::String(schema::TEMPERATURE_UNITS.into()),
                    ),
                    (
                        schema::META_TEMPERATURE_SCALE,
                        MetaValue::Float(TEMPERATURE_SCALE),
                    ),
                    (
                        schema::META_BLACKBODY_INTENSITY,
                        MetaValue::Float(e.intensity),
                    ),
                ],
            ));
        }
    }
    let color = color.map(|grid| {
        let mut metadata: Metadata = schema::glow_metadata(
            &density.metadata,
            &[(
                schema::META_COLOR_MEANING,
                MetaValue::String(schema::COLOR_MEANING.into()),
            )],
        );
        metadata.insert(
            crate::vdb::META_CLASS,
            MetaValue::String(schema::CLASS_UNKNOWN.into()),
        );
        let mut g = VdbGrid {
            name: COLOR_GRID.into(),
            metadata,
            grid,
            storage,
        };
        schema::seal(&mut g);
        g
    });
    (floats, color)
}
