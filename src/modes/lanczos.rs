//! Thick-restart Lanczos for the largest eigenvalues of a symmetric
//! operator (Wu & Simon 2000; Stewart's Krylov-Schur in its symmetric
//! form).
//!
//! With an orthonormal basis $V_m$ of a Krylov space of the operator $A$,
//! the projected matrix $H_m = V_m^\top A V_m$ gives Ritz pairs
//! $(\theta_i, V_m s_i)$ whose residual norm is $|\beta_m\, e_m^\top s_i|$,
//! with $\beta_m$ the norm of the part of $A v_m$ outside the basis. When
//! the wanted pairs have not converged at $m$ = `ncv`, the basis shrinks to
//! the best `keep` Ritz vectors plus the residual direction (a thick
//! restart: $H$ becomes a diagonal plus one arrow row) and grows again.
//! Every new vector is orthogonalized against the whole basis twice
//! (classical Gram-Schmidt with one reorthogonalization, DGKS), so no
//! spurious copies of converged eigenvalues appear.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::math::Real;

/// Knobs of [`largest`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanczosParams {
    /// Wanted eigenpairs.
    pub nev: usize,
    /// Largest basis size (at least `nev + 2`, at most the dimension).
    pub ncv: usize,
    /// A Ritz pair is converged when its residual norm is at most
    /// `tol` $|\theta|$.
    pub tol: Real,
    /// At most this many restarts.
    pub max_restarts: usize,
    /// Seed of the random start vector.
    pub seed: u64,
}

/// The result of [`largest`].
#[derive(Clone, Debug)]
pub struct LanczosOutcome {
    /// The `nev` largest Ritz values, descending.
    pub values: Vec<Real>,
    /// Their Ritz vectors (unit norm).
    pub vectors: Vec<Vec<Real>>,
    /// Their residual norms $\|A y - \theta y\|$.
    pub residuals: Vec<Real>,
    /// Whether all `nev` converged.
    pub converged: bool,
    /// Restarts done.
    pub restarts: usize,
    /// Applications of the operator.
    pub matvecs: usize,
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[Real]) -> Real {
    dot(a, a).sqrt()
}

/// Orthogonalize `w` against `basis` twice; returns the coefficients of
/// the first pass plus the second's (the projection $V^\top w$).
fn orthogonalize(basis: &[Vec<Real>], w: &mut [Real]) -> Vec<Real> {
    let mut h = vec![0.0; basis.len()];
    for _ in 0..2 {
        for (k, v) in basis.iter().enumerate() {
            let c = dot(v, w);
            h[k] += c;
            for (wi, vi) in w.iter_mut().zip(v) {
                *wi -= c * vi;
            }
        }
    }
    h
}

/// The `p.nev` largest eigenvalues of the symmetric operator `apply`
/// ($y \leftarrow A x$ on vectors of length `n`) and their eigenvectors.
pub fn largest(
    n: usize,
    mut apply: impl FnMut(&[Real], &mut [Real]),
    p: &LanczosParams,
) -> LanczosOutcome {
    let nev = p.nev.min(n);
    let ncv = p.ncv.max(nev + 2).min(n);
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let random_unit = |rng: &mut ChaCha8Rng, basis: &[Vec<Real>]| -> Option<Vec<Real>> {
        for _ in 0..5 {
            let mut v: Vec<Real> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            orthogonalize(basis, &mut v);
            let nv = norm(&v);
            if nv > 1e-8 {
                v.iter_mut().for_each(|x| *x /= nv);
                return Some(v);
            }
        }
        None
    };
    let mut basis: Vec<Vec<Real>> = Vec::with_capacity(ncv + 1);
    let Some(v0) = random_unit(&mut rng, &basis) else {
        return LanczosOutcome {
            values: Vec::new(),
            vectors: Vec::new(),
            residuals: Vec::new(),
            converged: nev == 0,
            restarts: 0,
            matvecs: 0,
        };
    };
    basis.push(v0);
    // H is ncv x ncv, row-major; after a restart its leading keep x keep
    // block is diagonal and row/column `keep` holds the arrow
    let mut h = vec![0.0; ncv * ncv];
    let mut start = 0;
    let mut matvecs = 0;
    let mut restarts = 0;
    let mut w = vec![0.0; n];
    loop {
        let mut beta = 0.0;
        let mut filled = start;
        let mut exhausted = false;
        for j in start..ncv {
            apply(&basis[j], &mut w);
            matvecs += 1;
            let coef = orthogonalize(&basis, &mut w);
            for (i, &c) in coef.iter().enumerate() {
                h[i * ncv + j] = c;
                h[j * ncv + i] = c;
            }
            filled = j + 1;
            beta = norm(&w);
            let scale = coef.iter().fold(0.0, |a: Real, c| a.max(c.abs()));
            if beta <= 1e-13 * scale.max(Real::MIN_POSITIVE) {
                // an invariant subspace: continue with a fresh direction
                beta = 0.0;
                match random_unit(&mut rng, &basis) {
                    Some(v) => w.copy_from_slice(&v),
                    None => {
                        exhausted = true;
                        break;
                    }
                }
            } else {
                w.iter_mut().for_each(|x| *x /= beta);
            }
            if j + 1 < ncv {
                h[(j + 1) * ncv + j] = beta;
                h[j * ncv + j + 1] = beta;
            }
            basis.push(w.clone());
        }
        let m = filled;
        let hm = DMatrix::from_fn(m, m, |i, j| 0.5 * (h[i * ncv + j] + h[j * ncv + i]));
        let eig = SymmetricEigen::new(hm);
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let resid = |i: usize| (beta * eig.eigenvectors[(m - 1, i)]).abs();
        let converged = order
            .iter()
            .take(nev)
            .all(|&i| resid(i) <= p.tol * eig.eigenvalues[i].abs());
        let ritz = |cols: &[usize]| -> Vec<Vec<Real>> {
            cols.iter()
                .map(|&i| {
                    let mut y = vec![0.0; n];
                    for (l, v) in basis.iter().take(m).enumerate() {
                        let s = eig.eigenvectors[(l, i)];
                        for (yk, vk) in y.iter_mut().zip(v) {
                            *yk += s * vk;
                        }
                    }
                    y
                })
                .collect()
        };
        if converged || exhausted || restarts >= p.max_restarts || m == n {
            let top: Vec<usize> = order.iter().take(nev).copied().collect();
            return LanczosOutcome {
                values: top.iter().map(|&i| eig.eigenvalues[i]).collect(),
                vectors: ritz(&top),
                residuals: top.iter().map(|&i| resid(i)).collect(),
                converged: converged || exhausted || m == n,
                restarts,
                matvecs,
            };
        }
        // thick restart: keep the best `keep` Ritz vectors and the
        // residual direction
        let keep = (nev + (ncv - nev) / 2).min(ncv - 1);
        let kept: Vec<usize> = order.iter().take(keep).copied().collect();
        let residual_dir = basis[m].clone();
        let mut new_basis = ritz(&kept);
        new_basis.push(residual_dir);
        basis = new_basis;
        h.iter_mut().for_each(|x| *x = 0.0);
        for (a, &i) in kept.iter().enumerate() {
            h[a * ncv + a] = eig.eigenvalues[i];
            let b = beta * eig.eigenvectors[(m - 1, i)];
            h[a * ncv + keep] = b;
            h[keep * ncv + a] = b;
        }
        start = keep;
        restarts += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_eigenvalues_of_a_diagonal_operator() {
        let n = 400;
        let d: Vec<Real> = (0..n).map(|i| 1.0 / (1.0 + i as Real)).collect();
        let p = LanczosParams {
            nev: 6,
            ncv: 20,
            tol: 1e-12,
            max_restarts: 500,
            seed: 1,
        };
        let out = largest(
            n,
            |x, y| {
                for i in 0..n {
                    y[i] = d[i] * x[i];
                }
            },
            &p,
        );
        assert!(out.converged, "{out:?}");
        for (k, v) in out.values.iter().enumerate() {
            assert!((v - d[k]).abs() < 1e-12, "{k}: {v} vs {}", d[k]);
        }
        assert!(out.restarts > 0, "the test should exercise restarts");
    }

    #[test]
    fn a_double_eigenvalue_is_found_twice() {
        let n = 100;
        let mut d: Vec<Real> = (0..n).map(|i| i as Real / n as Real).collect();
        d[99] = 5.0;
        d[98] = 5.0;
        let p = LanczosParams {
            nev: 3,
            ncv: 16,
            tol: 1e-12,
            max_restarts: 500,
            seed: 2,
        };
        let out = largest(
            n,
            |x, y| y.iter_mut().enumerate().for_each(|(i, v)| *v = d[i] * x[i]),
            &p,
        );
        assert!((out.values[0] - 5.0).abs() < 1e-10 && (out.values[1] - 5.0).abs() < 1e-10);
        assert!((out.values[2] - 0.97).abs() < 1e-10, "{:?}", out.values);
    }
}
