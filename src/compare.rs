//! Numeric image comparison: RMSE, PSNR and the ratio of mean luminances, on the images as
//! they are and on 4×4-binned copies (so that Monte Carlo noise in a reference does not hide
//! a bias).

use crate::render::Image;

/// Side of the square bins of the binned comparison.
pub const BIN: u32 = 4;

/// How two images differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Difference {
    /// Root-mean-square difference over the RGB channels.
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB, the peak being the reference's largest RGB value.
    pub psnr: f64,
    /// Mean luminance of the test image over that of the reference.
    pub mean_ratio: f64,
}

/// Why two images cannot be compared.
#[derive(Debug, thiserror::Error)]
#[error("images differ in size: {0}×{1} and {2}×{3}")]
pub struct SizeMismatch(pub u32, pub u32, pub u32, pub u32);

/// Rec. 709 luminance.
fn luminance(p: &[f32; 4]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

/// `Ok` when the two images have one size.
fn same_size(test: &Image, reference: &Image) -> Result<(), SizeMismatch> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(SizeMismatch(
            test.width,
            test.height,
            reference.width,
            reference.height,
        ));
    }
    Ok(())
}

/// Compares `test` against `reference`.
pub fn compare(test: &Image, reference: &Image) -> Result<Difference, SizeMismatch> {
    same_size(test, reference)?;
    let mut se = 0.0f64;
    let mut peak = 0.0f64;
    let (mut lt, mut lr) = (0.0f64, 0.0f64);
    for (a, b) in test.rgba.iter().zip(&reference.rgba) {
        for c in 0..3 {
            let d = a[c] as f64 - b[c] as f64;
            se += d * d;
            peak = peak.max(b[c] as f64);
        }
        lt += luminance(a);
        lr += luminance(b);
    }
    let n = (test.rgba.len() * 3).max(1) as f64;
    let rmse = (se / n).sqrt();
    let psnr = if rmse == 0.0 {
        f64::INFINITY
    } else if peak == 0.0 {
        f64::NEG_INFINITY
    } else {
        20.0 * (peak / rmse).log10()
    };
    let mean_ratio = if lr == 0.0 {
        if lt == 0.0 { 1.0 } else { f64::INFINITY }
    } else {
        lt / lr
    };
    Ok(Difference {
        rmse,
        psnr,
        mean_ratio,
    })
}

/// Side of the bins of [`local_difference`]: the 8×8 pixels.
pub const LOCAL_BIN: u32 = 8;

/// How two renders differ locally: over bins of [`LOCAL_BIN`]² pixels whose reference
/// luminance is at least 1 % of the brightest bin's, the relative luminance difference
/// `(test − reference) / reference` of each bin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalDifference {
    /// Root mean square of the bins' relative differences.
    pub rms: f64,
    /// Their 99th percentile (of the absolute values).
    pub p99: f64,
    /// Bins counted.
    pub bins: usize,
}

/// The binned relative difference of `test` against `reference` ([`LocalDifference`]).
pub fn local_difference(test: &Image, reference: &Image) -> Result<LocalDifference, SizeMismatch> {
    same_size(test, reference)?;
    let (t, r) = (binned(test, LOCAL_BIN), binned(reference, LOCAL_BIN));
    let brightest = r.rgba.iter().map(luminance).fold(0.0f64, f64::max);
    let mut rel: Vec<f64> = t
        .rgba
        .iter()
        .zip(&r.rgba)
        .filter(|(_, b)| luminance(b) > 0.01 * brightest && brightest > 0.0)
        .map(|(a, b)| (luminance(a) - luminance(b)) / luminance(b))
        .collect();
    let bins = rel.len();
    if bins == 0 {
        return Ok(LocalDifference {
            rms: 0.0,
            p99: 0.0,
            bins,
        });
    }
    let rms = (rel.iter().map(|d| d * d).sum::<f64>() / bins as f64).sqrt();
    rel.iter_mut().for_each(|d| *d = d.abs());
    rel.sort_by(f64::total_cmp);
    let p99 = rel[((bins as f64 * 0.99).ceil() as usize).clamp(1, bins) - 1];
    Ok(LocalDifference { rms, p99, bins })
}

/// The image averaged over `bin × bin` blocks (a partial block at the edges is averaged
/// over the pixels it has).
pub fn binned(image: &Image, bin: u32) -> Image {
    let (w, h) = (image.width.div_ceil(bin), image.height.div_ceil(bin));
    let mut out = Image::new(w, h);
    for by in 0..h {
        for bx in 0..w {
            let mut sum = [0.0f64; 4];
            let mut n = 0.0;
            for y in by * bin..((by + 1) * bin).min(image.height) {
                for x in bx * bin..((bx + 1) * bin).min(image.width) {
                    let p = image.pixel(x, y);
                    for c in 0..4 {
                        sum[c] += p[c] as f64;
                    }
                    n += 1.0;
                }
            }
            out.rgba[(by * w + bx) as usize] = sum.map(|s| (s / n) as f32);
        }
    }
    out
}

/// A false-colour image of the absolute luminance difference, scaled so that `scale`
/// maps to white.
pub fn difference_image(test: &Image, reference: &Image, scale: f32) -> Image {
    let mut out = Image::new(test.width, test.height);
    for ((o, a), b) in out.rgba.iter_mut().zip(&test.rgba).zip(&reference.rgba) {
        let d = (luminance(a) - luminance(b)) as f32 / scale.max(1e-12);
        // Red where the test is brighter, blue where it is darker.
        *o = if d >= 0.0 {
            [d, 0.0, 0.0, 1.0]
        } else {
            [0.0, 0.0, -d, 1.0]
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(v: f32) -> Image {
        let mut i = Image::new(8, 4);
        i.rgba.iter_mut().for_each(|p| *p = [v, v, v, 1.0]);
        i
    }

    #[test]
    fn metrics() {
        let a = flat(0.5);
        let d = compare(&a, &a).unwrap();
        assert_eq!((d.rmse, d.psnr, d.mean_ratio), (0.0, f64::INFINITY, 1.0));
        let d = compare(&flat(0.55), &a).unwrap();
        assert!((d.rmse - 0.05).abs() < 1e-6);
        assert!((d.psnr - 20.0 * (0.5f64 / 0.05).log10()).abs() < 1e-4);
        assert!((d.mean_ratio - 1.1).abs() < 1e-6);
        assert!(compare(&Image::new(2, 2), &a).is_err());
        let b = binned(&a, 4);
        assert_eq!((b.width, b.height), (2, 1));
        assert_eq!(b.pixel(1, 0), [0.5, 0.5, 0.5, 1.0]);
    }
}
