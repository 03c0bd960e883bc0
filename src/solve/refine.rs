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
    /// Refinement steps taken (each one a solve with the residual).
    pub refinement_steps: usize,
    /// Whether the residuals were accumulated in compensated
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
/// A residual above `params.max_residual` or a non-finite solution is an
/// error.
pub fn solve_refined(
    factor: &Factor<'_>,
    k: SparseColMatRef<'_, usize, Real>,
    b: &Mat<Real>,
    params: &SolveParams,
) -> Result<Solution, SolveError> {
    let start = Instant::now();
    let rows = k
        .to_row_major()
        .map_err(|e| SolveError::Faer(format!("{e:?}")))?;
    let rows = rows.as_ref();
    let mut x = b.clone();
    factor.solve_in_place(x.as_mut());
    let mut compensated = false;
    let mut r = residual_rows(rows, &x, b, compensated);
    let b_norm: Vec<Real> = (0..b.ncols()).map(|c| b.col(c).norm_l2()).collect();
    let rel = |r: &Mat<Real>| -> Real {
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
    };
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
    if !finite || current.is_nan() || current > params.max_residual {
        return Err(SolveError::Inaccurate {
            residual: current,
            steps,
            max: params.max_residual,
        });
    }
    Ok(Solution {
        x,
        relative_residual: current,
        initial_residual: initial,
        refinement_steps: steps,
        compensated,
        time: start.elapsed(),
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
#[inline(always)]
fn two_product(a: Real, b: Real) -> (Real, Real) {
    const SPLIT: Real = 134_217_729.0; // 2^27 + 1
    let p = a * b;
    let split = |v: Real| {
        let c = SPLIT * v;
        let hi = c - (c - v);
        (hi, v - hi)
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
