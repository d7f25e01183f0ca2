//! Phase functions: weighted sums of Henyey-Greenstein lobes (Blinn 1982), each
//! normalised to integrate to 1 over the sphere, so the isotropic lobe is 1/4π.

use std::f32::consts::PI;

use glam::Vec3;

/// One lobe: `weight · HG(cos θ; g)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lobe {
    /// Weight; the weights of a phase function sum to 1.
    pub weight: f32,
    /// Asymmetry in (−1, 1): > 0 scatters forward.
    pub g: f32,
}

/// The Henyey-Greenstein phase function at `cos_theta`, the cosine of the angle between
/// the direction light travels before and after scattering:
/// `(1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2})`.
#[inline]
pub(super) fn henyey_greenstein(cos_theta: f32, g: f32) -> f32 {
    let denom = 1.0 + g * g - 2.0 * g * cos_theta;
    (1.0 - g * g) / (4.0 * PI * denom * denom.sqrt())
}

/// A phase function: a weighted sum of lobes.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    lobes: Vec<Lobe>,
}

impl Phase {
    /// The isotropic phase function, 1/4π.
    pub fn isotropic() -> Self {
        Self {
            lobes: vec![Lobe {
                weight: 1.0,
                g: 0.0,
            }],
        }
    }

    /// The sum of `lobes` (validated by the preset: weights ≥ 0 summing to 1, |g| < 1).
    pub fn new(lobes: Vec<Lobe>) -> Self {
        Self { lobes }
    }

    /// The lobes.
    pub fn lobes(&self) -> &[Lobe] {
        &self.lobes
    }

    /// The phase function at `cos_theta`.
    #[inline]
    pub fn eval(&self, cos_theta: f32) -> f32 {
        self.lobes
            .iter()
            .map(|l| l.weight * henyey_greenstein(cos_theta, l.g))
            .sum()
    }

    /// The weights' sum (1 for a valid phase function).
    pub fn total_weight(&self) -> f32 {
        self.lobes.iter().map(|l| l.weight).sum()
    }

    /// A direction after scattering, for light travelling along `w` (unit) before, drawn
    /// with density [`eval`](Self::eval) of the angle between them (per unit solid angle,
    /// the weights summing to 1): a lobe chosen by its weight with `u[0]`, its cosine by
    /// the inverse of its distribution with `u[1]` (pbrt's, in this cosine's sign), the
    /// azimuth with `u[2]`. The estimator's weight `eval / pdf` is then 1.
    pub fn sample(&self, w: Vec3, u: [f32; 3]) -> Vec3 {
        let total = self.total_weight();
        let mut pick = u[0] * total;
        let mut g = self.lobes.last().map_or(0.0, |l| l.g);
        for l in &self.lobes {
            if pick < l.weight {
                g = l.g;
                break;
            }
            pick -= l.weight;
        }
        let cos = if g.abs() < 1e-3 {
            1.0 - 2.0 * u[1]
        } else {
            let f = (1.0 - g * g) / (1.0 - g + 2.0 * g * u[1]);
            ((1.0 + g * g - f * f) / (2.0 * g)).clamp(-1.0, 1.0)
        };
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let phi = 2.0 * PI * u[2];
        let (a, b) = w.any_orthonormal_pair();
        (w * cos + (a * phi.cos() + b * phi.sin()) * sin).normalize_or(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ p(cos θ) dω = 2π ∫_{-1}^{1} p(μ) dμ, by Simpson's rule.
    fn integral(f: impl Fn(f32) -> f32) -> f64 {
        let n = 200_000;
        let h = 2.0 / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let mu = -1.0 + i as f64 * h;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            s += w * f(mu as f32) as f64;
        }
        2.0 * std::f64::consts::PI * s * h / 3.0
    }

    #[test]
    fn lobes_integrate_to_one() {
        for g in [-0.9f32, -0.5, 0.0, 0.3, 0.7, 0.9] {
            let v = integral(|mu| henyey_greenstein(mu, g));
            assert!((v - 1.0).abs() < 1e-3, "g = {g}: {v}");
        }
        assert!((henyey_greenstein(0.3, 0.0) - 1.0 / (4.0 * PI)).abs() < 1e-7);
        let p = Phase::new(vec![
            Lobe {
                weight: 0.7,
                g: 0.6,
            },
            Lobe {
                weight: 0.3,
                g: -0.4,
            },
        ]);
        assert!((p.total_weight() - 1.0).abs() < 1e-6);
        assert!((integral(|mu| p.eval(mu)) - 1.0).abs() < 1e-3);
        // Forward scattering peaks at cos θ = 1.
        assert!(p.eval(1.0) > p.eval(0.0) && p.eval(1.0) > p.eval(-1.0));
    }

    /// Sampled directions follow the phase function: the histogram of their cosine with
    /// the incoming direction matches `2π · eval` integrated over each bin, for seeded sums
    /// of lobes (forward, backward, nearly isotropic) about seeded directions; and they
    /// are unit vectors.
    #[test]
    fn sampled_directions_follow_the_phase() {
        let mut r = crate::drand48::Drand48::seeded(19);
        let mut u = || r.next_f64() as f32;
        for case in 0..6 {
            let lobes = match case {
                0 => vec![Lobe {
                    weight: 1.0,
                    g: 0.0,
                }],
                1 => vec![Lobe {
                    weight: 1.0,
                    g: 0.85,
                }],
                2 => vec![Lobe {
                    weight: 1.0,
                    g: -0.6,
                }],
                3 => vec![Lobe {
                    weight: 1.0,
                    g: 0.0005,
                }],
                _ => {
                    let w = 0.2 + 0.6 * u();
                    vec![
                        Lobe {
                            weight: w,
                            g: 0.9 * u(),
                        },
                        Lobe {
                            weight: 1.0 - w,
                            g: -0.9 * u(),
                        },
                    ]
                }
            };
            let p = Phase::new(lobes);
            let w = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5).normalize();
            const BINS: usize = 20;
            let n = 200_000;
            let mut hist = [0u32; BINS];
            for _ in 0..n {
                let v = p.sample(w, [u(), u(), u()]);
                assert!((v.length() - 1.0).abs() < 1e-4);
                let c = v.dot(w).clamp(-1.0, 1.0);
                hist[(((c + 1.0) * 0.5 * BINS as f32) as usize).min(BINS - 1)] += 1;
            }
            for (b, &count) in hist.iter().enumerate() {
                let (lo, hi) = (
                    -1.0 + 2.0 * b as f32 / BINS as f32,
                    -1.0 + 2.0 * (b + 1) as f32 / BINS as f32,
                );
                let expected = integral(|mu| {
                    if (lo..hi).contains(&mu) {
                        p.eval(mu)
                    } else {
                        0.0
                    }
                }) * n as f64;
                let sigma = expected.sqrt().max(1.0);
                assert!(
                    (f64::from(count) - expected).abs() < 5.0 * sigma + 0.002 * n as f64,
                    "case {case} bin {b}: {count} vs {expected:.0}"
                );
            }
        }
    }
}
