//! `gasvdb compare`: how far one EXR image is from another.

use std::path::PathBuf;

use clap::Args;

use serde_json::json;

use super::{CliError, output, parse_non_negative};
use gasvdb::render::Image;
use gasvdb::{BIN, binned, compare, difference_image};

/// Options of `gasvdb compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The image under test (EXR).
    pub test: PathBuf,
    /// The reference image (EXR); the PSNR's peak is its largest value.
    pub reference: PathBuf,
    /// Write a false-colour difference image (PNG: red where the test is brighter, blue darker).
    #[arg(long, value_name = "FILE.png")]
    pub diff: Option<PathBuf>,
    /// Fail (exit 1) when the binned RMSE exceeds this.
    #[arg(long, value_name = "X", value_parser = parse_non_negative, conflicts_with = "min_psnr")]
    pub max_rmse: Option<f32>,
    /// Fail (exit 1) when the binned PSNR is below this many dB.
    #[arg(long, value_name = "DB", allow_hyphen_values = true)]
    pub min_psnr: Option<f64>,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

fn load(path: &std::path::Path) -> Result<Image, CliError> {
    Ok(gasvdb::pipeline::read_image(path)?)
}

/// Runs `gasvdb compare`.
pub fn run(args: &CompareArgs) -> Result<(), CliError> {
    if let Some(diff) = &args.diff {
        let inputs = [
            (args.test.clone(), "the test image".to_string()),
            (args.reference.clone(), "the reference image".to_string()),
        ];
        gasvdb::pipeline::check_outputs(&[(diff.as_path(), "the --diff image")], &inputs)?;
    }
    let (a, b) = (load(&args.test)?, load(&args.reference)?);
    let full = compare(&a, &b).map_err(|e| CliError::bad_input(e.to_string()))?;
    let bin = compare(&binned(&a, BIN), &binned(&b, BIN))
        .map_err(|e| CliError::bad_input(e.to_string()))?;
    let local = gasvdb::local_difference(&a, &b).map_err(|e| CliError::bad_input(e.to_string()))?;
    if args.json {
        let figures = |m: &gasvdb::Difference| json!({ "rmse": m.rmse, "psnr": finite(m.psnr), "mean_ratio": finite(m.mean_ratio) });
        output::json(&json!({
            "test": args.test.display().to_string(),
            "reference": args.reference.display().to_string(),
            "pixels": figures(&full),
            "bins": figures(&bin),
            "bin": BIN,
            "local": json!({
                "bin": gasvdb::LOCAL_BIN,
                "relative_rms": local.rms,
                "relative_p99": local.p99,
                "bins": local.bins,
            }),
        }))?;
    } else {
        output::line(format!(
            "{:<10} {:>12} {:>10} {:>11}",
            "", "RMSE", "PSNR dB", "mean ratio"
        ))?;
        output::line(format!(
            "{:<10} {:>12.6} {:>10.2} {:>11.4}",
            "pixels", full.rmse, full.psnr, full.mean_ratio
        ))?;
        output::line(format!(
            "{:<10} {:>12.6} {:>10.2} {:>11.4}",
            format!("{BIN}x{BIN} bins"),
            bin.rmse,
            bin.psnr,
            bin.mean_ratio
        ))?;
        output::line(format!(
            "{l}x{l} bins, relative luminance difference: RMS {:.3} %, 99th percentile {:.3} % ({} bins of at least 1 % of the brightest)",
            local.rms * 100.0,
            local.p99 * 100.0,
            local.bins,
            l = gasvdb::LOCAL_BIN
        ))?;
    }
    if let Some(path) = &args.diff {
        gasvdb::atomic_file::prepare(path, &Default::default())
            .map_err(|e| CliError::bad_input(format!("{}: {e}", path.display())))?;
    }
    if let Some(path) = &args.diff {
        let peak = b
            .rgba
            .iter()
            .flat_map(|p| [p[0], p[1], p[2]])
            .fold(0.0f32, f32::max);
        let png = difference_image(&a, &b, (peak * 0.1).max(1e-6))
            .to_png(0.0)
            .map_err(|e| CliError::failure(e.to_string()))?;
        gasvdb::atomic_file::write_atomic(path, &png)
            .map_err(|e| CliError::failure(format!("writing {}: {e}", path.display())))?;
    }
    if let Some(x) = args.max_rmse
        && bin.rmse > x as f64
    {
        return Err(CliError::failure(format!(
            "binned RMSE {:.6} exceeds {x}",
            bin.rmse
        )));
    }
    if let Some(db) = args.min_psnr
        && bin.psnr < db
    {
        return Err(CliError::failure(format!(
            "binned PSNR {:.2} dB is below {db} dB",
            bin.psnr
        )));
    }
    Ok(())
}

/// A finite figure as JSON, `null` for ∞ (identical images) or NaN.
fn finite(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}
