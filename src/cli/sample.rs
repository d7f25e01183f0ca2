//! `gasvdb presets` and `gasvdb sample`: the embedded presets, and densities at points.

use clap::Args;
use glam::Vec3;
use serde_json::json;

use super::{CliError, SceneArgs, float, load_preset, output, parse_number, parse_point, push};
use gasvdb::preset::{self, EMBEDDED};

/// Options of `gasvdb presets`.
#[derive(Debug, Args)]
pub struct PresetsArgs {
    /// Print the list as JSON: name, description, model, and the whole preset as TOML.
    #[arg(long)]
    pub json: bool,
}

/// Options of `gasvdb schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// Only the keys whose dotted name starts with this (`emission`, `model.steam`,
    /// `light[]`).
    pub section: Option<String>,
    /// Print the keys as JSON, as Python's `gasvdb.schema()` returns them.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gasvdb schema`: one line per key (key, type, default, range and unit, meaning),
/// or the JSON list.
pub fn schema(args: &SchemaArgs) -> Result<(), CliError> {
    let keys: Vec<gasvdb::KeyInfo> = preset::schema()
        .into_iter()
        .filter(|k| args.section.as_deref().is_none_or(|s| k.key.starts_with(s)))
        .collect();
    if keys.is_empty() {
        return Err(CliError::bad_input(format!(
            "no preset key starts with `{}`: `gasvdb schema` lists them all",
            args.section.as_deref().unwrap_or_default()
        )));
    }
    if args.json {
        let value = serde_json::to_value(&keys)
            .map_err(|e| CliError::failure(format!("writing JSON: {e}")))?;
        return output::json(&value);
    }
    let width = keys.iter().map(|k| k.key.len()).max().unwrap_or(0);
    for k in &keys {
        let default = k
            .default
            .as_ref()
            .map(|d| format!(" = {d}"))
            .unwrap_or_default();
        let range = if k.range.is_empty() {
            String::new()
        } else {
            format!("; {}", k.range)
        };
        let unit = if k.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", k.unit)
        };
        let optional = if k.optional { ", optional" } else { "" };
        output::line(format!(
            "{:width$}  {}{default}{optional}{range}{unit}: {}",
            k.key, k.ty, k.doc
        ))?;
    }
    Ok(())
}

/// Options of `gasvdb sample`.
#[derive(Debug, Args)]
pub struct SampleArgs {
    /// An embedded preset's name (see `gasvdb presets`) or the path of a preset file.
    pub preset: String,
    /// A world point `X,Y,Z` to sample; repeat for more points.
    #[arg(long = "at", value_name = "X,Y,Z", value_parser = parse_point, required = true, allow_hyphen_values = true)]
    pub at: Vec<Vec3>,
    /// Turbulence pixel size in noise space (`object.pixel_size`) [default: one voxel of
    /// the grid in noise space].
    #[arg(long, value_name = "SIZE", value_parser = parse_number, allow_hyphen_values = true)]
    pub pixel_size: Option<f32>,
    /// Time in seconds of the preset's `[animation]` (0 is the still, frame f is at
    /// (f − 1) / fps).
    #[arg(long, value_name = "SECONDS", default_value = "0", value_parser = super::parse_non_negative)]
    pub time: f32,
    /// Print the samples as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// Lists the embedded presets.
pub fn presets(args: &PresetsArgs) -> Result<(), CliError> {
    let width = EMBEDDED.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    let mut list = Vec::new();
    for (name, source) in EMBEDDED {
        let loaded = preset::load(name)?;
        if args.json {
            list.push(json!({
                "name": name,
                "description": loaded.preset.description,
                "model": loaded.preset.model.name(),
                "preset": source,
            }));
        } else {
            output::line(format!("{name:width$}  {}", loaded.preset.description))?;
        }
    }
    if args.json {
        output::json(&serde_json::Value::Array(list))?;
    }
    Ok(())
}

/// Prints the density at each `--at` point.
pub fn sample(args: &SampleArgs) -> Result<(), CliError> {
    let mut overrides = Vec::new();
    push(
        &mut overrides,
        "object.pixel_size",
        "--pixel-size",
        args.pixel_size,
        float,
    );
    overrides.extend(args.scene.set.iter().cloned());
    let loaded = load_preset(&args.preset, &overrides)?;
    let p = &loaded.preset;
    let sampling = p.sampling_at(args.time).map_err(|(key, message)| {
        CliError::bad_input(format!("{}: key `{key}`: {message}", loaded.origin))
    })?;
    let gas = gasvdb::scene::gas_object(p, &sampling)
        .map_err(|e| CliError::bad_input(format!("{}: flow: {e}", loaded.origin)))?;
    let samples: Vec<(Vec3, f32)> = args.at.iter().map(|&q| (q, gas.density(q))).collect();
    if args.json {
        let list: Vec<_> = samples
            .iter()
            .map(|(q, d)| json!({ "at": q.to_array(), "density": d }))
            .collect();
        return output::json(&serde_json::Value::Array(list));
    }
    for (q, d) in samples {
        output::line(format!("{} {} {} {d}", q.x, q.y, q.z))?;
    }
    Ok(())
}
