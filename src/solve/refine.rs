//! The solve: every right-hand side at once, refined until the residual
//! stops improving ([`solve_refined`]), and the residuals it is judged by.

use std::time::{Duration, Instant};

use faer::Mat;
use faer::sparse::SparseColMatRef;

use super::{Factor, SolveError, SolveParams};
use crate::math::Real;

/// A refined solution.
#[derive(Clone, Debug)]
pub struct Solution {
    /// $x = K^{-1} b$, one column per right-hand side.
    pub x: Mat<Real>,
    /// Largest relative residual over the columns,
    /// $\max_c \|b_c - K x_c\|_2 / \|b_c\|_2$ (0 for a zero column).
    pub relative_residual: Real,
    /// The same before refinement.
    pub initial_residual: Real,
    /// Largest normwise backward error over the columns,
    /// $\max_c \|b_c - K x_c\|_\infty / (\|K\|_\infty \|x_c\|_\infty +
    /// \|b_c\|_\infty)$ ([`backward_error`]): the relative change of K and
    /// b of which x is the exact solution. What a solve is judged by
    /// ([`SolveParams::max_backward_error`]).
    pub backward_error: Real,
    /// Refinement steps taken (each one a solve with the residual).
    pub refinement_steps: usize,
    /// Whether the refinement's residuals were accumulated in compensated
    /// (double-double) arithmetic: switched on when the plain f64 residual
    /// is above [`COMPENSATED_BELOW`], where its own rounding could matter.
    pub compensated: bool,
    /// Wall time of the solves and residuals.
    pub time: Duration,
}

/// Plain f64 residuals are trusted below this relative size; above it the
/// refinement switches to compensated residuals. The rounding error of a
/// plain residual is about $\epsilon\,|K||x| / |b|$, which reaches 1e-12
/// only for $|K||x| / |b| \gtrsim 10^4$.
pub const COMPENSATED_BELOW: Real = 1e-12;

/// Solve $K x = b$ for every column of `b` with `factor`, then refine:
/// $x \leftarrow x + K^{-1}(b - K x)$ while the relative residual keeps
/// dropping by at least a factor 2, at most `params.max_refinement` times.
/// A normwise backward error ([`backward_error`]) above
/// `params.max_backward_error` or a non-finite solution is an error. The
/// backward error, not the residual relative to b, is the test: the
/// solution of a badly conditioned system rounded to double can have
/// $\|b - K x\| \gg \|b\|$ when $|K||x| \gg |b|$, while a solve that
/// failed (a singular or unstable factorization) has a backward error of
/// order 1.
pub fn solve_refined(
    factor: &Factor<'_>,
    k: SparseColMatRef<'_, usize, Real>,
    b: &Mat<Real>,
    params: &SolveParams,
) -> Result<Solution, SolveError> {
    let start = Instant::now();
    params.validate()?;
    if k.nrows() != k.ncols() || b.nrows() != k.nrows() || factor.n() != k.nrows() {
        return Err(SolveError::Mismatch(format!(
            "K is {} x {}, the factor {n} x {n}, the right-hand side has {} rows",
            k.nrows(),
            k.ncols(),
            b.nrows(),
            n = factor.n()
        )));
    }
    let rows = k
        .to_row_major()
        .map_err(|e| SolveError::Faer(format!("{e:?}")))?;
    let rows = rows.as_ref();
    let mut x = b.clone();
    factor.solve_in_place(x.as_mut());
    let mut compensated = false;
    let mut r = residual_rows(rows, &x, b, compensated);
    let b_norm: Vec<Real> = (0..b.ncols()).map(|c| b.col(c).norm_l2()).collect();
    let rel = |r: &Mat<Real>| max_relative(r, &b_norm);
    let mut current = rel(&r);
    if current > COMPENSATED_BELOW {
        compensated = true;
        r = residual_rows(rows, &x, b, compensated);
        current = rel(&r);
    }
    let initial = current;
    let mut steps = 0;
    while steps < params.max_refinement && current.is_finite() && current > 0.0 {
        let mut dx = r.clone();
        factor.solve_in_place(dx.as_mut());
        let x_new = &x + &dx;
        let r_new = residual_rows(rows, &x_new, b, compensated);
        let next = rel(&r_new);
        // NOTE: written so that a NaN residual also stops the refinement
        if next.is_nan() || next >= current {
            break;
        }
        steps += 1;
        x = x_new;
        r = r_new;
        let improved_enough = next <= 0.5 * current;
        current = next;
        if !improved_enough {
            break;
        }
    }
    let finite = (0..x.ncols()).all(|c| x.col_as_slice(c).iter().all(|v| v.is_finite()));
    let backward = backward_error(&r, norm_inf(rows), &x, b);
    if !finite || backward.is_nan() || backward > params.max_backward_error {
        return Err(SolveError::Inaccurate {
            residual: current,
            backward_error: backward,
            steps,
            max: params.max_backward_error,
        });
    }
    Ok(Solution {
        x,
        relative_residual: current,
        initial_residual: initial,
        backward_error: backward,
        refinement_steps: steps,
        compensated,
        time: start.elapsed(),
    })
}

/// LAPACK's forward error bound (`dgerfs`' FERR) of every column of `x`,
/// a solution of $K x = b$ by `factor`:
/// $\|x - x_\text{true}\|_\infty / \|x\|_\infty \le
/// \| |K^{-1}| w \|_\infty / \|x\|_\infty$ with
/// $w = |r| + (m + 1)\,\epsilon\,(|K||x| + |b|)$, $r = b - K x$
/// (compensated), m the most entries in a row. The norm of $|K^{-1}| w$ is
/// estimated by Hager and Higham's 1-norm estimator (LAPACK's `dlacn2`)
/// on $\operatorname{diag}(w) K^{-\top}$: a few solves with $K$ and
/// $K^\top$. Unlike a residual it sees an error that a badly conditioned
/// part of $K$ hides behind a large, well-conditioned one, and unlike a
/// condition number it is not fooled by rows in different units. An
/// estimate (almost always within a factor of 3, never below the true
/// value in practice); 0 for a zero column.
pub fn forward_error_bound(
    factor: &Factor<'_>,
    rows: faer::sparse::SparseRowMatRef<'_, usize, Real>,
    x: &Mat<Real>,
    b: &Mat<Real>,
) -> Vec<Real> {
    let (n, m) = (x.nrows(), x.ncols());
    if n == 0 {
        return vec![0.0; m];
    }
    let r = residual_rows(rows, x, b, true);
    let row_nnz = (0..n)
        .map(|i| rows.col_idx_of_row_raw(i).len())
        .max()
        .unwrap_or(0);
    let eps = (row_nnz + 1) as Real * Real::EPSILON;
    // NOTE: eps enters each term first, so that |K||x| + |b| near the top
    // of the range of doubles (x of 1e308) does not overflow to inf
    let w = Mat::from_fn(n, m, |i, c| {
        let ax: Real = rows
            .col_idx_of_row_raw(i)
            .iter()
            .zip(rows.val_of_row(i))
            .map(|(&j, &v)| ((eps * v) * x[(j, c)]).abs())
            .sum();
        r[(i, c)].abs() + ax + eps * b[(i, c)].abs()
    });
    // B v = diag(w) K^-T v and B^T v = K^-1 diag(w) v, column by column
    let apply_b = |v: &Mat<Real>| {
        let mut y = v.clone();
        factor.solve_transpose_in_place(y.as_mut());
        Mat::from_fn(n, m, |i, c| w[(i, c)] * y[(i, c)])
    };
    let apply_bt = |v: &Mat<Real>| {
        let mut y = Mat::from_fn(n, m, |i, c| w[(i, c)] * v[(i, c)]);
        factor.solve_in_place(y.as_mut());
        y
    };
    let norm1 = |y: &Mat<Real>, c: usize| y.col(c).iter().map(|v| v.abs()).sum::<Real>();
    let sign = |v: Real| if v >= 0.0 { 1.0 } else { -1.0 };
    let mut v = Mat::from_fn(n, m, |_, _| 1.0 / n as Real);
    let mut y = apply_b(&v);
    let mut est: Vec<Real> = (0..m).map(|c| norm1(&y, c)).collect();
    let mut done = vec![false; m];
    let mut xi = Mat::from_fn(n, m, |i, c| sign(y[(i, c)]));
    for _ in 0..4 {
        let z = apply_bt(&xi);
        for c in 0..m {
            if done[c] {
                continue;
            }
            let (j, zj) = (0..n)
                .map(|i| (i, z[(i, c)].abs()))
                .fold((0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
            let ztv: Real = (0..n).map(|i| z[(i, c)] * v[(i, c)]).sum();
            if zj <= ztv {
                done[c] = true;
                continue;
            }
            for i in 0..n {
                v[(i, c)] = if i == j { 1.0 } else { 0.0 };
            }
        }
        if done.iter().all(|&d| d) {
            break;
        }
        y = apply_b(&v);
        for c in 0..m {
            if done[c] {
                continue;
            }
            let e = norm1(&y, c);
            let same = (0..n).all(|i| sign(y[(i, c)]) == xi[(i, c)]);
            if e <= est[c] || same {
                est[c] = est[c].max(e);
                done[c] = true;
                continue;
            }
            est[c] = e;
            for i in 0..n {
                xi[(i, c)] = sign(y[(i, c)]);
            }
        }
        if done.iter().all(|&d| d) {
            break;
        }
    }
    // Higham's extra test vector guards against the estimator's blind spots
    let alt = Mat::from_fn(n, m, |i, _| {
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        s * (1.0 + i as Real / (n.max(2) - 1) as Real)
    });
    let y = apply_b(&alt);
    (0..m)
        .map(|c| {
            let e = est[c].max(2.0 * norm1(&y, c) / (3.0 * n as Real));
            let xmax = x.col(c).iter().fold(0.0, |a: Real, v| a.max(v.abs()));
            if xmax > 0.0 {
                e / xmax
            } else if e > 0.0 {
                Real::INFINITY
            } else {
                0.0
            }
        })
        .collect()
}

/// $\max_c \|r_c\|_2 / \|b_c\|_2$ over the columns of the residual `r`
/// (`b_norm` the norms of b's columns; a zero column counts absolutely);
/// NaN if any column's is.
pub(super) fn max_relative(r: &Mat<Real>, b_norm: &[Real]) -> Real {
    (0..r.ncols())
        .map(|c| {
            if b_norm[c] > 0.0 {
                r.col(c).norm_l2() / b_norm[c]
            } else {
                r.col(c).norm_l2()
            }
        })
        .fold(0.0, |a: Real, v| {
            if v.is_nan() || a.is_nan() {
                Real::NAN
            } else {
                a.max(v)
            }
        })
}

/// $\|K\|_\infty = \max_i \sum_j |K_{ij}|$ from the rows of $K$.
pub fn norm_inf(rows: faer::sparse::SparseRowMatRef<'_, usize, Real>) -> Real {
    (0..rows.nrows())
        .map(|i| rows.val_of_row(i).iter().map(|v| v.abs()).sum::<Real>())
        .fold(0.0, Real::max)
}

/// The normwise backward error (Rigal and Gaches) of the solution `x` with
/// residual `r = b - K x`, largest over the columns:
/// $\eta = \|r\|_\infty / (\|K\|_\infty \|x\|_\infty + \|b\|_\infty)$, the
/// smallest $\epsilon$ such that $(K + \Delta K)\, x = b + \Delta b$ with
/// $\|\Delta K\| \le \epsilon \|K\|$, $\|\Delta b\| \le \epsilon \|b\|$.
/// About 1e-16 for a backward-stable solve whatever the conditioning;
/// 0 for a zero residual, NaN if any column's is (or an infinite one
/// with nothing to divide by).
pub fn backward_error(r: &Mat<Real>, k_inf: Real, x: &Mat<Real>, b: &Mat<Real>) -> Real {
    let max_abs = |m: &Mat<Real>, c: usize| m.col(c).iter().fold(0.0, |a: Real, v| a.max(v.abs()));
    (0..r.ncols())
        .map(|c| {
            let num = r.col(c).iter().fold(0.0, |a: Real, v| {
                if v.is_nan() || a.is_nan() {
                    Real::NAN
                } else {
                    a.max(v.abs())
                }
            });
            let (xmax, bmax) = (max_abs(x, c), max_abs(b, c));
            if num == 0.0 {
                return 0.0;
            }
            let den = k_inf * xmax + bmax;
            if den.is_finite() && den > 0.0 {
                num / den
            } else if den > 0.0 {
                // |K| |x| beyond the range of doubles: divide in steps
                (num / xmax) / k_inf
            } else {
                Real::NAN
            }
        })
        .fold(0.0, |a: Real, v| {
            if v.is_nan() || a.is_nan() {
                Real::NAN
            } else {
                a.max(v)
            }
        })
}

/// $b - K x$ for every column, from the rows of $K$ (CSR), one sparse dot
/// product per entry. With `compensated`, each dot product is accumulated
/// in double-double arithmetic (Dekker's exact product, Knuth's two-sum),
/// so the residual is accurate even when $|K||x| \gg |b|$.
pub fn residual_rows(
    rows: faer::sparse::SparseRowMatRef<'_, usize, Real>,
    x: &Mat<Real>,
    b: &Mat<Real>,
    compensated: bool,
) -> Mat<Real> {
    let n = rows.nrows();
    let mut out = Mat::zeros(n, b.ncols());
    for c in 0..b.ncols() {
        let xc = x.col_as_slice(c);
        let bc = b.col_as_slice(c);
        for i in 0..n {
            let idx = rows.col_idx_of_row_raw(i);
            let val = rows.val_of_row(i);
            out[(i, c)] = if compensated {
                let (mut hi, mut lo) = (bc[i], 0.0);
                for (&j, &v) in idx.iter().zip(val) {
                    let (p, pe) = two_product(v, xc[j]);
                    let (s, e) = two_sum(hi, -p);
                    hi = s;
                    lo += e - pe;
                }
                hi + lo
            } else {
                let mut acc = bc[i];
                for (&j, &v) in idx.iter().zip(val) {
                    acc -= v * xc[j];
                }
                acc
            };
        }
    }
    out
}

/// $b - K x$ from the columns of $K$ (compensated); see [`residual_rows`].
pub fn residual(k: SparseColMatRef<'_, usize, Real>, x: &Mat<Real>, b: &Mat<Real>) -> Mat<Real> {
    let rows = k.to_row_major().expect("transpose fits in memory");
    residual_rows(rows.as_ref(), x, b, true)
}

/// $a b = p + e$ exactly (Dekker), without relying on a hardware FMA.
/// Values beyond $2^{996}$ are split scaled down by $2^{28}$ (exactly, a
/// power of two), since Dekker's $(2^{27} + 1)\,v$ would overflow for
/// them; exact whenever $p$ and the partial products are finite.
#[inline(always)]
fn two_product(a: Real, b: Real) -> (Real, Real) {
    const SPLIT: Real = 134_217_729.0; // 2^27 + 1
    const BIG: Real = 6.696_928_794_914_171e299; // 2^996
    const DOWN: Real = 3.725_290_298_461_914e-9; // 2^-28
    const UP: Real = 268_435_456.0; // 2^28
    let p = a * b;
    let split = |v: Real| {
        if v.abs() > BIG {
            let v = v * DOWN;
            let c = SPLIT * v;
            let hi = c - (c - v);
            (hi * UP, (v - hi) * UP)
        } else {
            let c = SPLIT * v;
            let hi = c - (c - v);
            (hi, v - hi)
        }
    };
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let e = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    (p, e)
}

/// $a + b = s + e$ exactly (Knuth).
#[inline(always)]
fn two_sum(a: Real, b: Real) -> (Real, Real) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dekker's product is exact: its error term is the one a fused
    /// multiply-add gives, also for factors beyond 2^996, where the split
    /// alone would overflow.
    #[test]
    fn the_exact_product_is_exact_near_the_top_of_the_range() {
        let pairs = [
            (0.1, 0.3),
            (2e300, 5e-301),
            (1.5e300, 1.0 + Real::EPSILON),
            (3e305, 0.25 + 1e-17),
            (-7e299, 3.3e-5),
            (1.7e308, 0.999_999_999_999_9),
        ];
        for (a, b) in pairs {
            for (a, b) in [(a, b), (b, a)] {
                let (p, e) = two_product(a, b);
                assert_eq!(p, a * b);
                assert_eq!(e, a.mul_add(b, -p), "{a:e} * {b:e}");
            }
        }
    }
}
