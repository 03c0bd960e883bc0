//! The power-law fit of paper Table 1, $z - z_\infty = A k_n^{-\alpha}$,
//! and its bootstrap over seeds.
//!
//! For a fixed $\alpha$ the model is linear in $(z_\infty, A)$ with the
//! regressor $x = k_n^{-\alpha}$, so [`fit_power_law`] solves a weighted
//! linear least-squares problem for every $\alpha$ of a grid, keeps the
//! $\alpha$ of least $\chi^2(\alpha)$ (the profile of the three-parameter
//! problem) and refines it by golden-section search. [`bootstrap_fit`]
//! resamples the seeds within each $k_n$ and refits.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::math::Real;

/// Lower end of the $\alpha$ search.
pub const ALPHA_MIN: Real = 0.01;
/// Upper end of the $\alpha$ search.
pub const ALPHA_MAX: Real = 3.0;
/// Grid points of the coarse $\alpha$ search (step 0.01 over the range).
const ALPHA_GRID: usize = 300;

/// A fit of $z - z_\infty = A k_n^{-\alpha}$.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLawFit {
    /// $z_\infty$.
    pub z_inf: Real,
    /// Amplitude $A$.
    pub a: Real,
    /// Exponent $\alpha$.
    pub alpha: Real,
    /// $\chi^2 = \sum_k w_k (z_k - z_\infty - A k_k^{-\alpha})^2$ at the
    /// optimum (with $w_k = 1/\mathrm{se}_k^2$, the usual $\chi^2$).
    pub chi2: Real,
    /// The optimum sits on an end of the search range
    /// [[`ALPHA_MIN`], [`ALPHA_MAX`]]: $\alpha$ is not determined by the
    /// data (too few points, or no power law).
    pub at_bound: bool,
}

/// Weighted least squares of $z_k = z_\infty + A x_k$ with weights
/// $w_k$: centred normal equations
/// $A = \sum w (x - \bar x)(z - \bar z) / \sum w (x - \bar x)^2$,
/// $z_\infty = \bar z - A \bar x$. Returns $(z_\infty, A, \chi^2)$, or
/// `None` if the $x_k$ do not vary.
pub fn weighted_line(x: &[Real], z: &[Real], w: &[Real]) -> Option<(Real, Real, Real)> {
    let sw: Real = w.iter().sum();
    if sw.is_nan() || sw <= 0.0 {
        return None;
    }
    let xbar = x.iter().zip(w).map(|(x, w)| w * x).sum::<Real>() / sw;
    let zbar = z.iter().zip(w).map(|(z, w)| w * z).sum::<Real>() / sw;
    let (mut sxx, mut sxz) = (0.0, 0.0);
    for k in 0..x.len() {
        let dx = x[k] - xbar;
        sxx += w[k] * dx * dx;
        sxz += w[k] * dx * (z[k] - zbar);
    }
    // NOTE: relative test: x = k_n^-alpha can be ~1e-18 everywhere for a
    // large alpha, and that is still a fine regressor if it varies.
    let scale = x.iter().fold(0.0, |m: Real, v| m.max(v.abs()));
    if sxx.is_nan() || sxx <= (1e-14 * scale).powi(2) * sw {
        return None;
    }
    let a = sxz / sxx;
    let z_inf = zbar - a * xbar;
    let chi2 = (0..x.len())
        .map(|k| w[k] * (z[k] - z_inf - a * x[k]).powi(2))
        .sum();
    Some((z_inf, a, chi2))
}

/// $\chi^2$ profile at fixed $\alpha$ ([`weighted_line`] on
/// $x = k_n^{-\alpha}$); infinite where the line is undetermined.
fn profile(k_n: &[Real], z: &[Real], w: &[Real], alpha: Real) -> (Real, Option<(Real, Real)>) {
    let x: Vec<Real> = k_n.iter().map(|k| k.powf(-alpha)).collect();
    match weighted_line(&x, z, w) {
        Some((z_inf, a, chi2)) => (chi2, Some((z_inf, a))),
        None => (Real::INFINITY, None),
    }
}

/// Fit $z_k - z_\infty = A k_{n,k}^{-\alpha}$ to the points
/// $(k_{n,k}, z_k)$ with weights $w_k$, $\alpha \in$
/// [[`ALPHA_MIN`], [`ALPHA_MAX`]]: a grid search of the profile
/// $\chi^2(\alpha)$ followed by golden-section refinement to $10^{-10}$ in
/// $\alpha$. `None` for fewer than three distinct $k_n$ (three parameters)
/// or when no $\alpha$ gives a determined line.
pub fn fit_power_law(k_n: &[Real], z: &[Real], w: &[Real]) -> Option<PowerLawFit> {
    assert_eq!(k_n.len(), z.len());
    assert_eq!(k_n.len(), w.len());
    let mut distinct: Vec<Real> = k_n.to_vec();
    distinct.sort_by(Real::total_cmp);
    distinct.dedup();
    if distinct.len() < 3 || k_n.iter().any(|k| k.is_nan() || *k <= 0.0) {
        return None;
    }
    let step = (ALPHA_MAX - ALPHA_MIN) / (ALPHA_GRID - 1) as Real;
    let grid = |i: usize| ALPHA_MIN + step * i as Real;
    let (mut best, mut best_chi2) = (0, Real::INFINITY);
    for i in 0..ALPHA_GRID {
        let c = profile(k_n, z, w, grid(i)).0;
        if c < best_chi2 {
            best = i;
            best_chi2 = c;
        }
    }
    if !best_chi2.is_finite() {
        return None;
    }
    // golden section on the bracket around the best grid point
    let (mut lo, mut hi) = (
        grid(best.saturating_sub(1)),
        grid((best + 1).min(ALPHA_GRID - 1)),
    );
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let f = |a: Real| profile(k_n, z, w, a).0;
    let (mut c, mut d) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut fc, mut fd) = (f(c), f(d));
    while hi - lo > 1e-10 {
        if fc < fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - g * (hi - lo);
            fc = f(c);
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + g * (hi - lo);
            fd = f(d);
        }
    }
    let mut alpha = 0.5 * (lo + hi);
    let (mut chi2, mut line) = profile(k_n, z, w, alpha);
    if best_chi2 < chi2 || line.is_none() {
        alpha = grid(best);
        (chi2, line) = profile(k_n, z, w, alpha);
    }
    let (z_inf, a) = line?;
    let at_bound = alpha - ALPHA_MIN < 0.5 * step || ALPHA_MAX - alpha < 0.5 * step;
    Some(PowerLawFit {
        z_inf,
        a,
        alpha,
        chi2,
        at_bound,
    })
}

/// The values of one $k_n$: one $z$ per seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// $k_n$.
    pub k_n: Real,
    /// One value per realization (seed).
    pub values: Vec<Real>,
}

impl Sample {
    /// Mean $\bar z$.
    pub fn mean(&self) -> Real {
        mean(&self.values)
    }

    /// Standard error of the mean, $s / \sqrt{n}$ with the sample standard
    /// deviation $s$ (divisor $n - 1$); 0 for a single value.
    pub fn standard_error(&self) -> Real {
        standard_error(&self.values)
    }
}

/// Arithmetic mean (NaN for no values).
pub fn mean(v: &[Real]) -> Real {
    v.iter().sum::<Real>() / v.len() as Real
}

/// Standard error of the mean, $s/\sqrt n$, $s^2 = \sum (v - \bar v)^2/(n-1)$;
/// 0 for fewer than two values.
pub fn standard_error(v: &[Real]) -> Real {
    let n = v.len();
    if n < 2 {
        return 0.0;
    }
    let m = mean(v);
    let s2 = v.iter().map(|x| (x - m).powi(2)).sum::<Real>() / (n - 1) as Real;
    (s2 / n as Real).sqrt()
}

/// Standard errors below this count as zero in [`weights`]: identical
/// values over seeds leave a round-off spread of ~1e-16.
pub const SE_ZERO: Real = 1e-9;

/// Fit weights $w_k = 1/\mathrm{se}_k^2$ from the per-$k_n$ standard
/// errors. A zero standard error (below [`SE_ZERO`]: a single seed, or
/// identical values, common since $z$ comes in steps of $1/N$) is
/// replaced by the median of the positive ones; with none positive, every
/// weight is 1. The second value tells whether the weights are from the
/// data (`true`) or uniform.
pub fn weights(samples: &[Sample]) -> (Vec<Real>, bool) {
    let mut pos: Vec<Real> = samples
        .iter()
        .map(Sample::standard_error)
        .filter(|s| *s > SE_ZERO)
        .collect();
    if pos.is_empty() {
        return (vec![1.0; samples.len()], false);
    }
    pos.sort_by(Real::total_cmp);
    let median = pos[pos.len() / 2];
    let w = samples
        .iter()
        .map(|s| {
            let se = s.standard_error();
            let se = if se > SE_ZERO { se } else { median };
            1.0 / (se * se)
        })
        .collect();
    (w, true)
}

/// Fit the per-$k_n$ means of `samples` with the weights of [`weights`].
pub fn fit_samples(samples: &[Sample]) -> Option<PowerLawFit> {
    let (w, _) = weights(samples);
    let k: Vec<Real> = samples.iter().map(|s| s.k_n).collect();
    let z: Vec<Real> = samples.iter().map(Sample::mean).collect();
    fit_power_law(&k, &z, &w)
}

/// The bootstrap distribution of the fit parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bootstrap {
    /// Replicates drawn.
    pub replicates: usize,
    /// Replicates whose refit failed (not counted in the spreads).
    pub failed: usize,
    /// Replicates whose $\alpha$ sat on a bound of the search.
    pub at_bound: usize,
    /// Standard deviation of $z_\infty$ over the replicates.
    pub z_inf_sd: Real,
    /// Standard deviation of $\alpha$.
    pub alpha_sd: Real,
    /// Standard deviation of $A$.
    pub a_sd: Real,
}

/// Bootstrap over seeds: each replicate draws, for every $k_n$
/// independently, as many values as it has, with replacement, from that
/// $k_n$'s values; refits the means with the weights of the original data
/// ([`weights`]; held fixed, since a resample can repeat one seed and have
/// zero spread); and the spreads are the standard deviations of the
/// replicate parameters. Deterministic: the generator is ChaCha8 seeded
/// with `seed`.
pub fn bootstrap_fit(samples: &[Sample], replicates: usize, seed: u64) -> Bootstrap {
    let (w, _) = weights(samples);
    let k: Vec<Real> = samples.iter().map(|s| s.k_n).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut zs, mut als, mut as_) = (Vec::new(), Vec::new(), Vec::new());
    let (mut failed, mut at_bound) = (0, 0);
    let mut z = vec![0.0; samples.len()];
    for _ in 0..replicates {
        for (zk, s) in z.iter_mut().zip(samples) {
            let n = s.values.len();
            let mut sum = 0.0;
            for _ in 0..n {
                sum += s.values[rng.random_range(0..n)];
            }
            *zk = sum / n as Real;
        }
        match fit_power_law(&k, &z, &w) {
            Some(f) => {
                if f.at_bound {
                    at_bound += 1;
                }
                zs.push(f.z_inf);
                als.push(f.alpha);
                as_.push(f.a);
            }
            None => failed += 1,
        }
    }
    let sd = |v: &[Real]| standard_error(v) * (v.len() as Real).sqrt();
    Bootstrap {
        replicates,
        failed,
        at_bound,
        z_inf_sd: sd(&zs),
        alpha_sd: sd(&als),
        a_sd: sd(&as_),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_data_is_recovered_to_high_precision() {
        let k = [1e2, 1e3, 1e4, 1e5, 1e6];
        let z: Vec<Real> = k
            .iter()
            .map(|k: &Real| 3.97 + 2.5 * k.powf(-0.65))
            .collect();
        let f = fit_power_law(&k, &z, &[1.0; 5]).unwrap();
        assert!((f.alpha - 0.65).abs() < 1e-6, "{f:?}");
        assert!((f.z_inf - 3.97).abs() < 1e-8, "{f:?}");
        assert!((f.a - 2.5).abs() < 1e-5, "{f:?}");
        assert!(!f.at_bound);
    }

    #[test]
    fn three_points_are_interpolated() {
        let k = [1e2, 1e3, 1e4];
        let z: Vec<Real> = k.iter().map(|k: &Real| 3.1 + 0.8 * k.powf(-0.5)).collect();
        let f = fit_power_law(&k, &z, &[1.0, 2.0, 3.0]).unwrap();
        assert!((f.alpha - 0.5).abs() < 1e-5 && (f.z_inf - 3.1).abs() < 1e-6);
    }

    #[test]
    fn two_k_n_values_give_no_fit() {
        assert!(fit_power_law(&[1e2, 1e3, 1e3], &[4.5, 4.2, 4.1], &[1.0; 3]).is_none());
    }

    #[test]
    fn a_straight_line_in_k_n_drives_alpha_to_the_bound() {
        // z rising linearly with log k_n is no decaying power law
        let k = [1e2, 1e3, 1e4, 1e5];
        let z = [3.0, 3.1, 3.2, 3.3];
        let f = fit_power_law(&k, &z, &[1.0; 4]).unwrap();
        assert!(f.at_bound, "{f:?}");
    }

    #[test]
    fn weighted_line_matches_the_hand_solution() {
        // points (0, 1), (1, 3), (2, 4) with weights 1, 1, 2: normal
        // equations [4 5; 5 9] (z_inf, A) = [12, 19] give A = 16/11,
        // z_inf = 13/11
        let (z_inf, a, _) =
            weighted_line(&[0.0, 1.0, 2.0], &[1.0, 3.0, 4.0], &[1.0, 1.0, 2.0]).unwrap();
        assert!((a - 16.0 / 11.0).abs() < 1e-14);
        assert!((z_inf - 13.0 / 11.0).abs() < 1e-14);
    }

    #[test]
    fn round_off_spread_gets_the_median_weight() {
        let s = |k: Real, v: &[Real]| Sample {
            k_n: k,
            values: v.to_vec(),
        };
        // three spread k_n and one whose values agree up to round-off
        let samples = [
            s(1e2, &[4.0, 4.0 + 0.2 * 3f64.sqrt()]),
            s(1e3, &[4.0, 4.0 + 0.4 * 3f64.sqrt()]),
            s(1e4, &[4.0, 4.0 + 0.6 * 3f64.sqrt()]),
            s(1e5, &[3.8, 3.8 + 1e-15, 3.8]),
        ];
        let (w, weighted) = weights(&samples);
        assert!(weighted);
        // the median of the three positive ones is the second
        let se: Vec<Real> = w.iter().map(|w| 1.0 / w.sqrt()).collect();
        assert!((se[1] - se[3]).abs() < 1e-12, "{se:?}");
        assert!((se[0] - samples[0].standard_error()).abs() < 1e-12);
    }

    #[test]
    fn standard_error_of_known_values() {
        // 1, 2, 3, 4: s^2 = 5/3, se = sqrt(5/12)
        assert!((standard_error(&[1.0, 2.0, 3.0, 4.0]) - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
        assert_eq!(standard_error(&[2.0]), 0.0);
    }
}
