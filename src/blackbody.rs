//! Blackbody emission as Cycles computes it, so that gasvdb's fire and Blender's agree.
//!
//! **The curve.** Cycles' Principled Volume (Blender 4.2 to 5.0, SVM on the CPU) turns a
//! temperature `T` in kelvin into a Rec.709 linear colour with a piecewise fit
//! (`svm_math_blackbody_color_rec709` in Cycles' `kernel/svm/math_util.h`, its coefficients
//! in `kernel/tables.h`, unchanged from v4.2.0 to v5.0.0 of github:blender/cycles; the fit
//! is from Cycles commit 4997cab, 2022). Between 800 K and 12 000 K it has seven pieces
//! split at 965, 1167, 1449, 1902, 3315 and 6365 K: red and green are `a/T + b·T + c`, blue a
//! cubic in `T`. Below 800 K and from 12 000 K the colour is constant. The coefficients are
//! fitted so that the colour's Rec.709 luminance is 1 (within 2·10⁻⁴); green is negative
//! below about 965 K and blue below about 1902 K, and the Principled Volume does not clamp
//! them. The same numbers are below ([`color_rec709`]): they are the fit's data, needed to
//! reproduce it; the code is ours.
//!
//! **The intensity.** The Principled Volume emits, per unit length, `tint · σ ·
//! mix(1, T⁴, I) · colour(T)` with `σ = 5.670373·10⁻⁸ · 10⁻⁶ / π` (Stefan–Boltzmann scaled),
//! `I` its *Blackbody Intensity* (no emission when `I ≤ 0`) and `T = Temperature (socket) ·
//! max(attribute, 0)`; emission is not scaled by the density and is skipped for shadow rays
//! ([`radiance`]). Measured in bpy 5.0.1 (`tools/blender/blackbody_slab.py`: a 1 m slab of
//! Density 0 at a Temperature socket of 900 … 6500 K, orthographic, 16 samples): 1500 K gave
//! (0.29828, 0.03966, −0.00587), 3000 K (2.5890, 1.2343, 0.3980), 6500 K (33.590, 31.705,
//! 33.356), the fit's values within 0.1 %; the tests hold this module to those figures.
//! (`blender-volumes.md` gives other figures for 1500 and 3000 K, a colour of luminance
//! 1.5 and 1.1; they were not reproduced: `docs/emission.md` records these.)
//!
//! Departures: none in the curve or the intensity. Cycles evaluates the term wherever its
//! volume shader runs, including where the temperature is 0 (`σ·(1 − I)`, about 10⁻¹²
//! per unit length); gasvdb evaluates it only where the temperature grid is active.

use glam::Vec3;

/// σ of the Principled Volume's blackbody: `5.670373e-8 · 1e-6 / π`.
pub(crate) const SIGMA: f32 = 5.670373e-8 * 1.0e-6 / std::f32::consts::PI;

/// Red: `a/T + b·T + c` per piece.
// The fit's coefficients as Cycles writes them (nine digits, rounded to f32 as its float
// literals are).
#[allow(clippy::excessive_precision)]
const RED: [[f32; 3]; 7] = [
    [1.61919106e+03, -2.05010916e-03, 5.02995757e+00],
    [2.48845471e+03, -1.11330907e-03, 3.22621544e+00],
    [3.34143193e+03, -4.86551192e-04, 1.76486769e+00],
    [4.09461742e+03, -1.27446582e-04, 7.25731635e-01],
    [4.67028036e+03, 2.91258199e-05, 1.26703442e-01],
    [4.59509185e+03, 2.87495649e-05, 1.50345020e-01],
    [3.78717450e+03, 9.35907826e-06, 3.99075871e-01],
];

/// Green: `a/T + b·T + c` per piece.
// The fit's coefficients as Cycles writes them (nine digits, rounded to f32 as its float
// literals are).
#[allow(clippy::excessive_precision)]
const GREEN: [[f32; 3]; 7] = [
    [-4.88999748e+02, 6.04330754e-04, -7.55807526e-02],
    [-7.55994277e+02, 3.16730098e-04, 4.78306139e-01],
    [-1.02363977e+03, 1.20223470e-04, 9.36662319e-01],
    [-1.26571316e+03, 4.87340896e-06, 1.27054498e+00],
    [-1.42529332e+03, -4.01150431e-05, 1.43972784e+00],
    [-1.17554822e+03, -2.16378048e-05, 1.30408023e+00],
    [-5.00799571e+02, -4.59832026e-06, 1.09098763e+00],
];

/// Blue: `((a·T + b)·T + c)·T + d` per piece.
// The fit's coefficients as Cycles writes them (nine digits, rounded to f32 as its float
// literals are).
#[allow(clippy::excessive_precision)]
const BLUE: [[f32; 4]; 7] = [
    [
        5.96945309e-11,
        -4.85742887e-08,
        -9.70622247e-05,
        -4.07936148e-03,
    ],
    [
        2.40430366e-11,
        5.55021075e-08,
        -1.98503712e-04,
        2.89312858e-02,
    ],
    [
        -1.40949732e-11,
        1.89878968e-07,
        -3.56632824e-04,
        9.10767778e-02,
    ],
    [
        -3.61460868e-11,
        2.84822009e-07,
        -4.93211319e-04,
        1.56723440e-01,
    ],
    [
        -1.97075738e-11,
        1.75359352e-07,
        -2.50542825e-04,
        -2.22783266e-02,
    ],
    [
        -1.61997957e-13,
        -1.64216008e-08,
        3.86216271e-04,
        -7.38077418e-01,
    ],
    [
        6.72650283e-13,
        -2.73078809e-08,
        4.24098264e-04,
        -7.52335691e-01,
    ],
];

/// The lower ends of the pieces 1 to 6, in kelvin.
const SPLITS: [f32; 6] = [965.0, 1167.0, 1449.0, 1902.0, 3315.0, 6365.0];

/// The colour below 800 K.
const BELOW: Vec3 = Vec3::new(5.413_294_5, -0.203_193_9, -0.082_253_52);
/// The colour from 12 000 K.
const ABOVE: Vec3 = Vec3::new(0.826_295_5, 0.994_508, 1.566_307_7);

/// Cycles' blackbody colour of `t` kelvin, Rec.709 linear, luminance about 1, unclamped
/// (see the module's doc). NaN falls into the first piece, as in Cycles.
pub(crate) fn color_rec709(t: f32) -> Vec3 {
    if t >= 12_000.0 {
        return ABOVE;
    }
    if t < 800.0 {
        return BELOW;
    }
    let i = SPLITS.iter().rposition(|&s| t >= s).map_or(0, |k| k + 1);
    let inv = 1.0 / t;
    let (r, g, b) = (RED[i], GREEN[i], BLUE[i]);
    Vec3::new(
        r[0] * inv + r[1] * t + r[2],
        g[0] * inv + g[1] * t + g[2],
        ((b[0] * t + b[1]) * t + b[2]) * t + b[3],
    )
}

/// The radiance emitted per unit length at `t` kelvin with Blackbody Intensity
/// `intensity`: `σ · mix(1, T⁴, I) · colour(T)`; 0 when `intensity ≤ 0`. Negative `t` is
/// read as 0, as Cycles does.
pub fn radiance(t: f32, intensity: f32) -> Vec3 {
    if intensity <= 0.0 {
        return Vec3::ZERO;
    }
    let t = t.max(0.0);
    let t2 = t * t;
    let scale = SIGMA * ((1.0 - intensity) + intensity * t2 * t2);
    if scale <= 0.0 {
        return Vec3::ZERO;
    }
    color_rec709(t) * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    fn luminance(c: Vec3) -> f32 {
        0.212_672_9 * c.x + 0.715_152_2 * c.y + 0.072_175 * c.z
    }

    /// The fit's luminance is 1 over its range, as Cycles' coefficients are made.
    #[test]
    fn the_curve_has_unit_luminance() {
        let mut t = 800.0;
        while t < 12_000.0 {
            let l = luminance(color_rec709(t));
            assert!((l - 1.0).abs() < 2e-3, "{t} K: luminance {l}");
            t += 37.0;
        }
        assert_eq!(color_rec709(20_000.0), ABOVE);
        assert_eq!(color_rec709(-5.0), BELOW);
    }

    /// What Cycles rendered in bpy 5.0.1 through a 1 m slab with Blackbody Intensity 1
    /// (`tools/blender/blackbody_slab.py`): within 0.5 % per channel, for the channels
    /// above 1 % of the brightest.
    #[test]
    fn the_slab_matches_what_cycles_rendered() {
        for (t, seen) in [
            (900.0, Vec3::new(0.059021, -0.00088835, -0.0010334)),
            (1200.0, Vec3::new(0.148419, 0.0085295, -0.0032866)),
            (1500.0, Vec3::new(0.298275, 0.0396609, -0.0058696)),
            (2000.0, Vec3::new(0.727777, 0.186804, 0.0058950)),
            (3000.0, Vec3::new(2.588965, 1.234342, 0.397989)),
            (6500.0, Vec3::new(33.59021, 31.70541, 33.35564)),
        ] {
            let ours = radiance(t, 1.0);
            for k in 0..3 {
                if seen[k].abs() < 0.01 * seen.max_element() {
                    continue;
                }
                let r = ours[k] / seen[k];
                assert!(
                    (r - 1.0).abs() < 0.005,
                    "{t} K channel {k}: {ours} vs {seen}"
                );
            }
        }
        assert_eq!(radiance(2000.0, 0.0), Vec3::ZERO);
        assert!(radiance(2000.0, 2.0).x > radiance(2000.0, 1.0).x * 1.99);
    }
}
