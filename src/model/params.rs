//! Parameters Θ = {α, ω_1..ω_M} and their prior (paper Sec. 4.1).

use rand::Rng;
use rand_distr::{Distribution, Gamma, StandardNormal};
use serde::{Deserialize, Serialize};

/// Mixture parameters: weights α on the simplex and one reward vector ω_m per mode.
///
/// ```
/// use mixrank::model::Params;
///
/// let p = Params { alpha: vec![0.3, 0.7], omega: vec![1.0, 0.0, 0.0, -1.0], d: 2 };
/// assert_eq!(p.modes(), 2);
/// assert_eq!(p.omega(1), &[0.0, -1.0]);
/// // Sorted by weight, the heavier mode comes first.
/// assert_eq!(p.sorted_by_weight().alpha, vec![0.7, 0.3]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Mixing coefficients α_m, summing to 1.
    pub alpha: Vec<f64>,
    /// Reward weights, mode-major: `omega[m * d + f]`.
    pub omega: Vec<f64>,
    /// Feature dimension d.
    pub d: usize,
}

impl Params {
    /// Number of modes M.
    pub fn modes(&self) -> usize {
        self.alpha.len()
    }

    /// The reward weights ω_m of mode `m`.
    #[inline]
    pub fn omega(&self, m: usize) -> &[f64] {
        &self.omega[m * self.d..(m + 1) * self.d]
    }

    /// The parameters with modes sorted by decreasing α (a stable order for display and storage).
    pub fn sorted_by_weight(&self) -> Params {
        let mut order: Vec<usize> = (0..self.modes()).collect();
        order.sort_by(|&a, &b| self.alpha[b].total_cmp(&self.alpha[a]).then(a.cmp(&b)));
        Params {
            alpha: order.iter().map(|&m| self.alpha[m]).collect(),
            omega: order.iter().flat_map(|&m| self.omega(m).to_vec()).collect(),
            d: self.d,
        }
    }
}

/// The prior: ω_m ~ N(0, s²I) independently, α ~ Dirichlet(c, …, c). The paper uses s = 1, c = 1.
///
/// ```
/// use mixrank::model::Prior;
///
/// let prior = Prior::default();
/// prior.validate().unwrap();
/// let theta = prior.sample(2, 3, &mut mixrank::rng::seeded(1));
/// assert_eq!((theta.modes(), theta.d), (2, 3));
/// assert!((theta.alpha.iter().sum::<f64>() - 1.0).abs() < 1e-12);
/// assert!(Prior { omega_std: 0.0, ..Prior::default() }.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prior {
    /// Standard deviation s of each reward weight.
    pub omega_std: f64,
    /// Dirichlet concentration c of the mixing coefficients (1 = uniform on the simplex).
    pub concentration: f64,
}

impl Default for Prior {
    fn default() -> Self {
        Prior {
            omega_std: 1.0,
            concentration: 1.0,
        }
    }
}

impl Prior {
    /// Checks that both values are positive and finite.
    pub fn validate(&self) -> crate::Result<()> {
        if !(self.omega_std.is_finite() && self.omega_std > 0.0) {
            return Err(crate::Error::param(
                "prior omega_std",
                "must be positive and finite",
            ));
        }
        if !(self.concentration.is_finite() && self.concentration > 0.0) {
            return Err(crate::Error::param(
                "prior concentration",
                "must be positive and finite",
            ));
        }
        Ok(())
    }

    /// ln P(ω) up to a constant.
    #[inline]
    pub fn ln_omega(&self, omega: &[f64]) -> f64 {
        let ss: f64 = omega.iter().map(|w| w * w).sum();
        -0.5 * ss / (self.omega_std * self.omega_std)
    }

    /// ln P(α) up to a constant (0 for the uniform Dirichlet).
    #[inline]
    pub fn ln_alpha(&self, alpha: &[f64]) -> f64 {
        if self.concentration == 1.0 {
            return 0.0;
        }
        (self.concentration - 1.0) * alpha.iter().map(|a| a.ln()).sum::<f64>()
    }

    /// ln P(Θ) up to a constant.
    pub fn ln_prior(&self, params: &Params) -> f64 {
        self.ln_omega(&params.omega) + self.ln_alpha(&params.alpha)
    }

    /// Draws mixing coefficients from the Dirichlet part.
    pub fn sample_alpha<R: Rng + ?Sized>(&self, modes: usize, rng: &mut R, out: &mut [f64]) {
        debug_assert_eq!(out.len(), modes);
        if modes == 1 {
            out[0] = 1.0;
            return;
        }
        // Normalised Gamma(c, 1) draws; c = 1 gives exponentials, drawn directly.
        let mut total = 0.0;
        for a in out.iter_mut() {
            let g: f64 = if self.concentration == 1.0 {
                -(1.0 - rng.gen::<f64>()).ln()
            } else {
                Gamma::new(self.concentration, 1.0)
                    .map(|g| g.sample(rng))
                    .unwrap_or(1.0)
            };
            *a = g.max(f64::MIN_POSITIVE);
            total += *a;
        }
        for a in out.iter_mut() {
            *a /= total;
        }
    }

    /// Draws Θ from the prior with `modes` components over `d` features.
    pub fn sample<R: Rng + ?Sized>(&self, modes: usize, d: usize, rng: &mut R) -> Params {
        let mut alpha = vec![0.0; modes];
        self.sample_alpha(modes, rng, &mut alpha);
        let omega = (0..modes * d)
            .map(|_| self.omega_std * rng.sample::<f64, _>(StandardNormal))
            .collect();
        Params { alpha, omega, d }
    }
}

/// The largest M for which a mixture of M Plackett–Luce models over queries of size K is
/// generically identifiable, ⌊(K−2)/2⌋! (paper Sec. 4.4, after Zhao et al. 2016).
pub fn identifiable_modes(query_size: usize) -> usize {
    let h = query_size.saturating_sub(2) / 2;
    (1..=h).product::<usize>().max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiability_bound() {
        assert_eq!(identifiable_modes(4), 1);
        assert_eq!(identifiable_modes(6), 2);
        assert_eq!(identifiable_modes(8), 6);
        assert_eq!(identifiable_modes(10), 24);
    }

    #[test]
    fn sorted_by_weight_orders_modes() {
        let p = Params {
            alpha: vec![0.2, 0.8],
            omega: vec![1.0, 2.0, 3.0, 4.0],
            d: 2,
        };
        let s = p.sorted_by_weight();
        assert_eq!(s.alpha, vec![0.8, 0.2]);
        assert_eq!(s.omega, vec![3.0, 4.0, 1.0, 2.0]);
    }
}
