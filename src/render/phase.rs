//! Phase functions: weighted sums of Henyey-Greenstein lobes (Blinn 1982), each
//! normalised to integrate to 1 over the sphere, so the isotropic lobe is 1/4π.

use std::f32::consts::PI;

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
}
