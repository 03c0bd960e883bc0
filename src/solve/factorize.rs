//! The numeric stage: one factorization per set of values ([`factorize`]),
//! its pivots, and the zero mode behind a zero pivot ([`null_vector`]).

use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::reborrow::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    simplicial::SimplicialLdltRef, supernodal::SupernodalLdltRef,
};
use faer::sparse::linalg::lu::simplicial::SimplicialLu;
use faer::sparse::linalg::lu::{LuSymbolicParams, factorize_symbolic_lu, simplicial};
use faer::sparse::linalg::solvers::Lu;
use faer::{Conj, MatMut, Par};

use super::scaling::Scaling;
use super::symbolic::{CholSymbolic, RawRef};

use super::{
    Analysis, Cholesky, LuAnalysis, Method, OnZeroPivot, SolveError, SolveParams, Supernodal,
    analyze_with,
};
use crate::math::Real;

/// What the pivots of an $LDL^\top$ factorization (or of an $LU$, from
/// [`lu_pivots`]) say.
///
/// A pivot is measured against the largest entry of its column of $K$,
/// $s_k = \max_i |K_{ik}|$ (the diagonal included), not against $K_{kk}$
/// alone: a zero diagonal entry (a saddle-point or KKT matrix) makes no
/// pivot zero by itself. For the stiffness matrices of piles $s_k$ is
/// $K_{kk}$ or of its order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PivotReport {
    /// Pivots with $|d_k| \le$ `pivot_tol` $s_k$.
    pub n_zero: usize,
    /// The dof of the first of them, in elimination order.
    pub first_zero: Option<usize>,
    /// Clearly negative pivots: $K$ is indefinite (the configuration is
    /// unstable under its prestress).
    pub n_negative: usize,
    /// The dof of the first of them.
    pub first_negative: Option<usize>,
    /// Smallest $|d_k| / s_k$.
    pub min_ratio: Real,
}

/// A numeric factorization, ready to solve.
pub struct Factor<'a> {
    analysis: &'a Analysis,
    par: Par,
    /// The values hold $L$ of $LL^\top$ (not $LDL^\top$).
    llt: bool,
    pub(super) l_values: Vec<Real>,
    lu: Option<Lu<usize, Real>>,
    /// The pivot report ($LDL^\top$ and $LL^\top$; empty for LU).
    pub pivots: PivotReport,
    /// Wall time of the numeric factorization.
    pub time: Duration,
    /// The equilibration $R K C$ that was factorized, if any: the solves
    /// undo it, so this factor solves with $K$ itself.
    scaling: Option<Scaling>,
}

/// Numeric factorization of `k` on the pattern analysed in `analysis`.
///
/// For $LDL^\top$ the pivots are read and zero pivots are an error
/// ([`SolveError::Singular`]); negative pivots are reported in
/// [`Factor::pivots`]. Runs on `params.threads` threads (default one).
pub fn factorize<'a>(
    analysis: &'a Analysis,
    k: SparseColMatRef<'_, usize, Real>,
    params: &SolveParams,
) -> Result<Factor<'a>, SolveError> {
    params.validate()?;
    if k.nrows() != analysis.n() || k.ncols() != analysis.n() {
        return Err(SolveError::Mismatch(format!(
            "a {} x {} matrix on the analysis of a {n} x {n} one",
            k.nrows(),
            k.ncols(),
            n = analysis.n()
        )));
    }
    if super::analyze::pattern_digest(k.symbolic()) != analysis.pattern() {
        return Err(SolveError::Mismatch(
            "the matrix's sparsity pattern is not the one analysed".into(),
        ));
    }
    match analysis {
        Analysis::Ldlt(a) => factorize_ldlt(analysis, &a.symbolic, k, params),
        Analysis::Lu(a) => factorize_lu(analysis, a, k, params),
    }
}

/// [`factorize`] of a symmetric $K$: $LL^\top$ first when asked, else (or
/// when that fails) $LDL^\top$ with its pivots read.
fn factorize_ldlt<'a>(
    analysis: &'a Analysis,
    sym: &CholSymbolic,
    k: SparseColMatRef<'_, usize, Real>,
    params: &SolveParams,
) -> Result<Factor<'a>, SolveError> {
    let start = Instant::now();
    let par = params.par();
    let factor = |llt, l_values, pivots, time| Factor {
        analysis,
        par,
        llt,
        l_values,
        lu: None,
        pivots,
        time,
        scaling: None,
    };
    let mut l_values = vec![0.0; sym.len_val()];
    super::symbolic::populate(&mut l_values);
    if params.cholesky == Cholesky::LltFirst {
        let ok = sym.factorize_llt(&mut l_values, k, par);
        // NOTE: LL^T succeeds on a singular K whose last pivot is a
        // positive round-off (1e-17 of the diagonal): its pivots l_kk^2
        // are read like those of LDL^T, and a zero one sends K to LDL^T,
        // which reports it
        let pivots = ok.then(|| pivot_report(sym, &l_values, k, params.pivot_tol, true));
        if let Some(pivots) = pivots.filter(|p| p.n_zero == 0) {
            return Ok(factor(true, l_values, pivots, start.elapsed()));
        }
    }
    // NOTE: a ZeroPivot error (exact zero or NaN pivot) is a singular K
    // too; it is reported the same way as a round-off zero pivot.
    let res = ldlt_numeric(sym, &mut l_values, k, par);
    let n = analysis.n();
    if let Err(e) = res {
        // NOTE: faer reports the pivot as a 1-based count of the steps
        // done (`index = k + 1` for elimination step k).
        let step = match e {
            faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } => {
                index.saturating_sub(1).min(n.saturating_sub(1))
            }
        };
        let first = sym.perm_fwd().map(|p| p[step]).unwrap_or(step);
        return Err(SolveError::Singular {
            count: 1,
            n,
            first,
            tol: params.pivot_tol,
        });
    }
    let time = start.elapsed();
    let pivots = pivot_report(sym, &l_values, k, params.pivot_tol, false);
    if pivots.n_zero > 0 && params.on_zero_pivot == OnZeroPivot::Fail {
        return Err(SolveError::Singular {
            count: pivots.n_zero,
            n,
            first: pivots.first_zero.unwrap_or(0),
            tol: params.pivot_tol,
        });
    }
    Ok(factor(false, l_values, pivots, time))
}

/// [`factorize`] of an unsymmetric $K$: faer's sparse $LU$.
fn factorize_lu<'a>(
    analysis: &'a Analysis,
    a: &LuAnalysis,
    k: SparseColMatRef<'_, usize, Real>,
    params: &SolveParams,
) -> Result<Factor<'a>, SolveError> {
    let start = Instant::now();
    let lu = Lu::try_new_with_symbolic(a.symbolic.clone(), k).map_err(|e| match e {
        faer::sparse::linalg::LuError::SymbolicSingular { index } => SolveError::Singular {
            count: 1,
            n: a.n,
            first: lu_step_column(k, index),
            tol: 0.0,
        },
        e => SolveError::Faer(format!("{e:?}")),
    })?;
    Ok(Factor {
        analysis,
        par: params.par(),
        llt: false,
        l_values: Vec::new(),
        lu: Some(lu),
        pivots: PivotReport::default(),
        time: start.elapsed(),
        scaling: None,
    })
}

/// The column of `k` that faer's sparse $LU$ eliminates at `step`.
///
/// faer reports a structurally singular $K$ by the elimination step at
/// which no pivot was found, in its fill-reducing column order; the
/// high-level [`Lu`] does not show that order, so it is computed again
/// here (the same call `SymbolicLu::try_new` makes, deterministic). Only
/// on the error path.
fn lu_step_column(k: SparseColMatRef<'_, usize, Real>, step: usize) -> usize {
    factorize_symbolic_lu(k.symbolic(), Default::default())
        .ok()
        .and_then(|s| s.col_perm().arrays().0.get(step).copied())
        .unwrap_or(step)
}

/// The pivots of $LU$ with partial pivoting of `k`, for judging whether a
/// `k` whose solve with faer's $LU$ failed is singular (faer's supernodal
/// $LU$ does not show its $U$): faer's simplicial (left-looking) $LU$ on a
/// COLAMD column order, several times slower than [`factorize`]'s on
/// matrices with much fill, its pivots $u_{jj}$ read. A pivot with
/// $|u_{jj}| \le$ `pivot_tol` $\max_i |K_{ic}|$ (c the column of $K$
/// eliminated at step j) is zero; [`PivotReport::first_zero`] is that
/// column. A structurally singular `k` reports the column at which no
/// pivot was found. No negative pivots (the signs of LU pivots mean
/// nothing).
pub fn lu_pivots(
    k: SparseColMatRef<'_, usize, Real>,
    pivot_tol: Real,
) -> Result<PivotReport, SolveError> {
    let n = k.nrows();
    let faer_err = |e: &dyn std::fmt::Debug| SolveError::Faer(format!("{e:?}"));
    let symbolic = factorize_symbolic_lu(
        k.symbolic(),
        LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        },
    )
    .map_err(|e| faer_err(&e))?;
    let (col_fwd, col_inv) = symbolic.col_perm().arrays();
    let mut row_fwd = vec![0usize; n];
    let mut row_inv = vec![0usize; n];
    let mut lu = SimplicialLu::new();
    let mut mem = MemBuffer::new(simplicial::factorize_simplicial_numeric_lu_scratch::<
        usize,
        Real,
    >(n, n));
    let res = simplicial::factorize_simplicial_numeric_lu(
        &mut row_fwd,
        &mut row_inv,
        &mut lu,
        k,
        faer::perm::PermRef::new_checked(col_fwd, col_inv, n),
        MemStack::new(&mut mem),
    );
    match res {
        Ok(()) => {}
        // NOTE: the index is the elimination step j, which eliminates
        // column col_fwd[j] of K
        Err(faer::sparse::linalg::LuError::SymbolicSingular { index }) => {
            return Ok(PivotReport {
                n_zero: 1,
                first_zero: col_fwd.get(index).copied(),
                min_ratio: 0.0,
                ..Default::default()
            });
        }
        Err(e) => return Err(faer_err(&e)),
    }
    let scale = column_scale(k);
    let u = lu.u_factor_unsorted();
    let mut pivots = PivotReport {
        min_ratio: Real::INFINITY,
        ..Default::default()
    };
    for (j, &col) in col_fwd.iter().enumerate() {
        let ujj = u
            .row_idx_of_col_raw(j)
            .iter()
            .zip(u.val_of_col(j))
            .find(|&(&i, _)| i == j)
            .map_or(0.0, |(_, &v)| v);
        let ratio = ratio_to(ujj, scale[col]);
        pivots.min_ratio = pivots.min_ratio.min(ratio);
        if !ujj.is_finite() || ratio <= pivot_tol {
            pivots.n_zero += 1;
            pivots.first_zero.get_or_insert(col);
        }
    }
    Ok(pivots)
}

/// $|d| / s$, the size of a pivot against its scale (0 for a zero
/// scale: a column with no nonzero entry makes a zero pivot).
fn ratio_to(d: Real, s: Real) -> Real {
    if s > 0.0 { d.abs() / s } else { 0.0 }
}

/// The scale $s_k = \max_i |K_{ik}|$ of every column (the diagonal
/// included), against which pivots are judged.
pub(super) fn column_scale(k: SparseColMatRef<'_, usize, Real>) -> Vec<Real> {
    (0..k.ncols())
        .map(|j| {
            k.val_of_col(j)
                .iter()
                .fold(0.0, |m: Real, v| m.max(v.abs()))
        })
        .collect()
}

/// The numeric $LDL^\top$ of `k` into `l_values` (faer's, no pivoting).
fn ldlt_numeric(
    sym: &CholSymbolic,
    l_values: &mut [Real],
    k: SparseColMatRef<'_, usize, Real>,
    par: Par,
) -> Result<(), faer::linalg::cholesky::ldlt::factor::LdltError> {
    sym.factorize_ldlt(l_values, k, par)
}

/// A zero mode of a symmetric $K$ found from its first zero pivot.
#[derive(Clone, Debug, PartialEq)]
pub struct NullVector {
    /// $v$ with $K v \approx 0$, in the dof numbering of $K$, scaled to a
    /// largest component of 1.
    pub v: Vec<Real>,
    /// The dof whose pivot was zero.
    pub pivot_dof: usize,
    /// $\|K v\|_2 / (\max_k |K_{kk}| \, \|v\|_2)$: small for a true zero mode.
    pub relative_residual: Real,
}

/// The zero mode behind the first zero pivot of a symmetric $K$, for
/// naming the disks that carry it.
///
/// With $K = P^\top L D L^\top P$ and a zero pivot $d_k$ at elimination
/// step k, $v = P^\top L^{-\top} e_k$ gives $K v = P^\top L D e_k = d_k P^\top L
/// e_k \approx 0$. The back substitution only reads the columns of L
/// before step k, which the zero pivot has not yet spoiled. Uses a
/// simplicial factorization (its L is one sparse matrix); meant for the
/// error path. `None` if no pivot is zero.
pub fn null_vector(k: SparseColMatRef<'_, usize, Real>, pivot_tol: Real) -> Option<NullVector> {
    let a = analyze_with(k, super::Kind::Ldlt, Supernodal::Never).ok()?;
    let sym = a.chol()?;
    let RawRef::Simplicial(ss) = sym.raw() else {
        return None;
    };
    let mut l_values = vec![0.0; sym.len_val()];
    let res = ldlt_numeric(sym, &mut l_values, k, Par::Seq);
    let n = a.n();
    let fwd: Vec<usize> = match sym.perm_fwd() {
        Some(p) => p.to_vec(),
        None => (0..n).collect(),
    };
    let diag = diagonal(k);
    let scale = column_scale(k);
    let d = ldlt_pivots(sym, &l_values);
    let step = match res {
        // an exact zero (or NaN) pivot stops faer at that step
        Err(faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index }) => {
            index.saturating_sub(1).min(n.saturating_sub(1))
        }
        Ok(_) => {
            (0..n).find(|&s| !d[s].is_finite() || ratio_to(d[s], scale[fwd[s]]) <= pivot_tol)?
        }
    };
    // L^T x = e_step by back substitution (unit lower L, CSC, diagonal
    // slot holding D).
    let (cp, ri) = (ss.col_ptr(), ss.row_idx());
    let vals = SimplicialLdltRef::new(ss, &l_values).values();
    let mut x = vec![0.0; n];
    x[step] = 1.0;
    for j in (0..step).rev() {
        let mut acc = 0.0;
        for p in cp[j]..cp[j + 1] {
            let i = ri[p];
            if i > j && i <= step {
                acc += vals[p] * x[i];
            }
        }
        x[j] = -acc;
    }
    let mut v = vec![0.0; n];
    for (s, &xs) in x.iter().enumerate() {
        v[fwd[s]] = xs;
    }
    let big = v.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    if !(big.is_finite() && big > 0.0) {
        return None;
    }
    v.iter_mut().for_each(|x| *x /= big);
    let kv = mul_ref(k, &v);
    let k_max = diag.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    let norm = |u: &[Real]| u.iter().map(|x| x * x).sum::<Real>().sqrt();
    Some(NullVector {
        relative_residual: norm(&kv) / (k_max * norm(&v)).max(Real::MIN_POSITIVE),
        v,
        pivot_dof: fwd[step],
    })
}

pub(super) fn mul_ref(k: SparseColMatRef<'_, usize, Real>, x: &[Real]) -> Vec<Real> {
    let mut y = vec![0.0; k.nrows()];
    for (j, &xj) in x.iter().enumerate() {
        for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
            y[i] += v * xj;
        }
    }
    y
}

/// The pivots $d_k$ of an $LDL^\top$ factor, in elimination order.
pub(super) fn ldlt_pivots(sym: &CholSymbolic, l_values: &[Real]) -> Vec<Real> {
    match sym.raw() {
        RawRef::Simplicial(s) => {
            let l = SimplicialLdltRef::new(s, l_values);
            let (cp, ri) = (s.col_ptr(), s.row_idx());
            let vals = l.values();
            (0..s.ncols())
                .map(|j| {
                    let range = cp[j]..cp[j + 1];
                    let pos = ri[range.clone()]
                        .iter()
                        .position(|&r| r == j)
                        .expect("diagonal stored");
                    vals[range.start + pos]
                })
                .collect()
        }
        RawRef::Supernodal(s) => {
            let l = SupernodalLdltRef::new(s, l_values);
            let mut d = Vec::with_capacity(s.ncols());
            for sn in 0..s.n_supernodes() {
                let v = l.supernode(sn).val();
                let ncols = v.ncols();
                for c in 0..ncols {
                    d.push(v[(c, c)]);
                }
            }
            d
        }
    }
}

/// The pivots of the factor in `l_values` judged against the columns of
/// `k`: of $LDL^\top$, or of $LL^\top$ (`llt`: the pivots are $l_{kk}^2$).
fn pivot_report(
    sym: &CholSymbolic,
    l_values: &[Real],
    k: SparseColMatRef<'_, usize, Real>,
    tol: Real,
    llt: bool,
) -> PivotReport {
    let mut d = ldlt_pivots(sym, l_values);
    if llt {
        d.iter_mut().for_each(|v| *v *= *v);
    }
    let n = d.len();
    let fwd: Vec<usize> = match sym.perm_fwd() {
        Some(p) => p.to_vec(),
        None => (0..n).collect(),
    };
    // NOTE: against the column's largest entry, not K_kk: a zero K_kk
    // (a KKT matrix) with a pivot of order one is no zero pivot
    let scale = column_scale(k);
    let mut r = PivotReport {
        min_ratio: Real::INFINITY,
        ..Default::default()
    };
    for (step, &dk) in d.iter().enumerate() {
        let dof = fwd[step];
        let ratio = ratio_to(dk, scale[dof]);
        r.min_ratio = r.min_ratio.min(ratio);
        if !dk.is_finite() || ratio <= tol {
            r.n_zero += 1;
            r.first_zero.get_or_insert(dof);
        } else if dk < 0.0 {
            r.n_negative += 1;
            r.first_negative.get_or_insert(dof);
        }
    }
    r
}

/// The diagonal of `k`.
pub fn diagonal(k: SparseColMatRef<'_, usize, Real>) -> Vec<Real> {
    (0..k.ncols())
        .map(|j| {
            k.row_idx_of_col_raw(j)
                .iter()
                .zip(k.val_of_col(j))
                .filter(|&(&i, _)| i == j)
                .map(|(_, &v)| v)
                .sum()
        })
        .collect()
}

impl Factor<'_> {
    /// Dimension of the matrix factorized.
    pub fn n(&self) -> usize {
        self.analysis.n()
    }

    /// Which factorization this is.
    pub fn method(&self) -> Method {
        self.analysis.method()
    }

    /// Whether a symmetric $K$ was factorized as $LL^\top$
    /// ([`Cholesky::LltFirst`] succeeded).
    pub fn is_llt(&self) -> bool {
        self.llt
    }

    /// This factor (of $R K C$) made to solve with $K$: $K^{-1} = C (R K
    /// C)^{-1} R$.
    pub(super) fn undoing(mut self, scaling: Scaling) -> Self {
        self.scaling = Some(scaling);
        self
    }

    /// The equilibration the factorization ran on, if any.
    pub fn scaling(&self) -> Option<&Scaling> {
        self.scaling.as_ref()
    }

    /// Overwrite `rhs` (n x m, one right-hand side per column) with
    /// $K^{-1}$ `rhs`.
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, Real>) {
        // K^-1 = C (R K C)^-1 R
        match &self.scaling {
            None => self.solve_factored(rhs),
            Some(s) => {
                let shift = scale_rows(rhs.rb_mut(), &s.row);
                self.solve_factored(rhs.rb_mut());
                unscale_rows(rhs, &s.col, &shift);
            }
        }
    }

    /// `rhs` overwritten with (the factorized matrix)$^{-1}$ `rhs`.
    fn solve_factored(&self, rhs: MatMut<'_, Real>) {
        let par = self.par;
        if let Some(sym) = self.analysis.chol() {
            sym.solve_in_place(self.llt, &self.l_values, rhs, par);
        } else {
            use faer::linalg::solvers::SolveCore;
            self.lu
                .as_ref()
                .expect("LU factor")
                .solve_in_place_with_conj(Conj::No, rhs);
        }
    }

    /// Overwrite `rhs` with $K^{-\top}$ `rhs` (the same as
    /// [`Factor::solve_in_place`] for a symmetric $K$).
    pub fn solve_transpose_in_place(&self, mut rhs: MatMut<'_, Real>) {
        // K^-T = R (R K C)^-T C
        let shift = self
            .scaling
            .as_ref()
            .map(|s| scale_rows(rhs.rb_mut(), &s.col));
        match &self.lu {
            Some(lu) => {
                use faer::linalg::solvers::SolveCore;
                lu.solve_transpose_in_place_with_conj(Conj::No, rhs.rb_mut());
            }
            None => self.solve_factored(rhs.rb_mut()),
        }
        if let (Some(s), Some(shift)) = (&self.scaling, shift) {
            unscale_rows(rhs, &s.row, &shift);
        }
    }
}

/// Row i of `m` times $2^{e_i}$, each column then brought to a largest
/// entry near 1 by a power of two, so that neither this scaling nor the
/// one after the solve leaves the range of doubles on the way; returns
/// the exponent of each column's power of two, for [`unscale_rows`].
fn scale_rows(mut m: MatMut<'_, Real>, e: &[i32]) -> Vec<i32> {
    use super::scaling::{NO_ENTRY, exponent, ldexp};
    (0..m.ncols())
        .map(|c| {
            let top = (0..e.len())
                .map(|i| exponent(m[(i, c)]).saturating_add(e[i]))
                .max()
                .unwrap_or(0);
            // a zero column (every exponent far below any entry's) keeps 0
            let shift = if top <= NO_ENTRY / 2 { 0 } else { -top };
            for (i, &ei) in e.iter().enumerate() {
                m[(i, c)] = ldexp(m[(i, c)], ei + shift);
            }
            shift
        })
        .collect()
}

/// Row i of `m` times $2^{e_i}$, column c divided by $2^{\text{shift}_c}$:
/// the other half of [`scale_rows`].
fn unscale_rows(mut m: MatMut<'_, Real>, e: &[i32], shift: &[i32]) {
    use super::scaling::ldexp;
    for (c, &sc) in shift.iter().enumerate() {
        for (i, &ei) in e.iter().enumerate() {
            m[(i, c)] = ldexp(m[(i, c)], ei - sc);
        }
    }
}
