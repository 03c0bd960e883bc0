//! Direct sparse solve of $K_{ff}\,d = b$ with faer.
//!
//! Reads a sparse $K_{ff}$ (from [`crate::stiffness`]); produces the
//! solution for one or many right-hand sides, its relative residual after
//! iterative refinement, and a report on the pivots. Entry points:
//! [`analyze`] (fill-reducing ordering and symbolic factorization, once per
//! pattern), [`factorize`] (numeric, once per set of values) and
//! [`solve_refined`] (every right-hand side at once); the same on a Matrix
//! Market file, timed: [`solve_matrix_market`] (`isopile solve`). Next
//! stage: [`crate::response`].
//!
//! Symmetric $K$: sparse $LDL^\top$ (faer's low-level Cholesky API, AMD
//! ordering below [`ND_MIN_DOFS`] dofs and METIS nested dissection above,
//! see [`ordering`]; supernodal by default, see [`Supernodal`]), chosen
//! over $LL^\top$ because it does not stop at the first non-positive pivot,
//! so the pivots can be inspected: a floppy mode shows up as a pivot that is
//! zero up to round-off, an unstable configuration as a negative one.
//! Unsymmetric $K$ (tangential prestress): sparse $LU$ with partial
//! pivoting (faer's `Lu`, COLAMD ordering).
//!
//! NOTE: faer's $LDL^\top$ does not fail on a singular $K$ (round-off leaves
//! tiny pivots of either sign), so [`factorize`] never relies on the
//! factorization's error: it reads the pivots, and [`solve_refined`] checks
//! the residual.

mod cg;
mod mtx_solve;
pub mod ordering;
pub use cg::{CgOutcome, conjugate_gradient};
pub use mtx_solve::{MtxSolve, MtxSolveError, MtxSolveParams, solve_matrix_market};
pub use ordering::{ND_MIN_DOFS, Ordering, OrderingError};

use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering, factorize_symbolic_cholesky, simplicial::SimplicialLdltRef,
    supernodal::SupernodalLdltRef,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::{Conj, Mat, MatMut, Par, Side};

use crate::math::Real;

/// Which factorization is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Sparse $LDL^\top$ of a symmetric $K$.
    Ldlt,
    /// Sparse $LU$ with partial pivoting of an unsymmetric $K$.
    Lu,
}

impl Method {
    /// Name for reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Ldlt => "sparse LDL^T (faer, AMD)",
            Method::Lu => "sparse LU (faer, COLAMD, partial pivoting)",
        }
    }
}

/// Simplicial or supernodal Cholesky.
///
/// The default is [`Supernodal::Always`]: faer's own rule
/// ([`Supernodal::Auto`]) picks simplicial for the paper's N = 1200 piles
/// and for wide 1e5-disk piles, but forcing supernodal was measured as fast
/// or faster everywhere (`benches/solve.rs`, 2 shared cores): N = 1200
/// frictional response (3600 dofs) factorization 1.8 ms instead of 3.7 ms,
/// all 60 sites solved and refined in 9.6 ms instead of 14.2 ms
/// (frictionless, 2400 dofs), a wide 1e5-disk lattice analysed and
/// factorized in 0.55 s instead of 0.86 s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Supernodal {
    /// faer's rule: supernodal when flops / nnz(L) > 40.
    Auto,
    /// Always supernodal (dense blocks).
    #[default]
    Always,
    /// Always simplicial.
    Never,
}

/// What [`factorize`] does when an $LDL^\top$ pivot is zero (within
/// [`SolveParams::pivot_tol`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnZeroPivot {
    /// Fail with [`SolveError::Singular`]: right for a positive
    /// semi-definite $K$ (the material part), whose zero pivots are
    /// floppy modes.
    #[default]
    Fail,
    /// Report it in [`Factor::pivots`] and go on: right for an indefinite
    /// $K$ (prestress on), whose elimination can pass near zero without $K$
    /// being singular; the residual of the refined solve decides.
    Report,
}

/// Knobs of the solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveParams {
    /// A pivot $d_k$ counts as zero when $|d_k| \le$ `pivot_tol` $K_{kk}$.
    /// Default 1e-11: round-off pivots of a floppy mode are $\sim 10^{-16}$
    /// to $10^{-13}$ of the diagonal, while the softest genuine modes of
    /// the paper's piles stay above $10^{-9}$.
    pub pivot_tol: Real,
    /// At most this many refinement steps (default 10).
    pub max_refinement: usize,
    /// Largest relative residual accepted after refinement (default 1e-8);
    /// above it the system is declared singular.
    pub max_residual: Real,
    /// Simplicial or supernodal $LDL^\top$ (default: always supernodal).
    pub supernodal: Supernodal,
    /// Zero pivots fail the factorization (default) or are reported.
    pub on_zero_pivot: OnZeroPivot,
    /// Fill-reducing ordering of $LDL^\top$ (default [`Ordering::Auto`]:
    /// AMD below [`ND_MIN_DOFS`] dofs, nested dissection above).
    pub ordering: Ordering,
    /// Threads of the numeric factorization and the solves (default 1;
    /// more use faer's rayon parallelism).
    pub threads: usize,
    /// Which Cholesky factorization of a symmetric $K$ (default
    /// [`Cholesky::Ldlt`], whose pivots are read).
    pub cholesky: Cholesky,
}

/// $LDL^\top$, or $LL^\top$ first for speed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Cholesky {
    /// $LDL^\top$ with the pivot report (zero pivots are an error).
    #[default]
    Ldlt,
    /// $LL^\top$, 10-15 % faster on the supernodal factorizations of 2D disk
    /// networks (no $D$ scaling); a non-positive pivot (an indefinite or
    /// singular $K$) falls back to $LDL^\top$. No pivot report: an $LL^\top$
    /// that succeeds has positive pivots, and the refinement's residual
    /// judges the rest.
    LltFirst,
}

impl Default for SolveParams {
    fn default() -> Self {
        Self {
            pivot_tol: 1e-11,
            max_refinement: 10,
            max_residual: 1e-8,
            supernodal: Supernodal::Always,
            on_zero_pivot: OnZeroPivot::Fail,
            ordering: Ordering::Auto,
            threads: 1,
            cholesky: Cholesky::Ldlt,
        }
    }
}

impl SolveParams {
    /// faer's parallelism for [`SolveParams::threads`].
    pub fn par(&self) -> Par {
        if self.threads <= 1 {
            Par::Seq
        } else {
            Par::rayon(self.threads)
        }
    }
}

/// Why the solve failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// Zero pivots: $K$ is singular (floppy modes left in the system).
    #[error(
        "the stiffness matrix is singular: {count} zero pivot(s) of {n} (|d| <= {tol:e} K_kk), \
         the first at dof {first}; the network has floppy modes (run `isopile count` on the pile)"
    )]
    Singular {
        /// Number of zero pivots.
        count: usize,
        /// Number of dofs.
        n: usize,
        /// The dof of the first zero pivot in elimination order.
        first: usize,
        /// The tolerance used.
        tol: Real,
    },
    /// The refined solution does not satisfy the equations.
    #[error(
        "the solve did not converge: relative residual {residual:e} after {steps} refinement \
         steps (accepted: {max:e}); the stiffness matrix is singular or too badly conditioned \
         (run `isopile count` on the pile)"
    )]
    Inaccurate {
        /// Relative residual reached.
        residual: Real,
        /// Refinement steps taken.
        steps: usize,
        /// The bound.
        max: Real,
    },
    /// faer reported a failure (structurally singular, memory, overflow).
    #[error("sparse factorization failed: {0}")]
    Faer(String),
    /// The fill-reducing ordering failed.
    #[error(transparent)]
    Ordering(#[from] OrderingError),
}

/// The pattern-only stage: ordering and symbolic factorization.
pub struct Analysis {
    method: Method,
    ordering: Ordering,
    n: usize,
    chol: Option<SymbolicCholesky<usize>>,
    lu: Option<SymbolicLu<usize>>,
    /// Wall time of the analysis.
    pub time: Duration,
}

impl Analysis {
    /// Which factorization this analysis prepares.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Dimension of $K$.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Storage of the Cholesky factor $L$ (explicit zeros of supernodes
    /// included); `None` for LU.
    pub fn nnz_l(&self) -> Option<usize> {
        self.chol.as_ref().map(|c| c.len_val())
    }

    /// `simplicial` or `supernodal` for $LDL^\top$.
    pub fn kind(&self) -> &'static str {
        match &self.chol {
            Some(c) => match c.raw() {
                SymbolicCholeskyRaw::Simplicial(_) => "simplicial",
                SymbolicCholeskyRaw::Supernodal(_) => "supernodal",
            },
            None => "supernodal/simplicial (faer LU)",
        }
    }

    /// The ordering used.
    pub fn ordering(&self) -> &'static str {
        match self.method {
            Method::Ldlt => self.ordering.as_str(),
            Method::Lu => "COLAMD",
        }
    }
}

/// Ordering and symbolic factorization of `k` (only its pattern is read):
/// $LDL^\top$ when `symmetric`, else $LU$.
pub fn analyze(
    k: SparseColMatRef<'_, usize, Real>,
    symmetric: bool,
) -> Result<Analysis, SolveError> {
    analyze_with(k, symmetric, Supernodal::default())
}

/// [`analyze`] with the choice of simplicial or supernodal $LDL^\top$
/// (ordering [`Ordering::Auto`]).
pub fn analyze_with(
    k: SparseColMatRef<'_, usize, Real>,
    symmetric: bool,
    supernodal: Supernodal,
) -> Result<Analysis, SolveError> {
    analyze_ordered(k, symmetric, supernodal, Ordering::Auto)
}

/// [`analyze`] with the choice of simplicial or supernodal $LDL^\top$
/// and of the fill-reducing ordering ([`ordering`]; $LU$ always uses
/// COLAMD).
pub fn analyze_ordered(
    k: SparseColMatRef<'_, usize, Real>,
    symmetric: bool,
    supernodal: Supernodal,
    ordering: Ordering,
) -> Result<Analysis, SolveError> {
    let start = Instant::now();
    let ordering = ordering.resolve(k.nrows());
    let n = k.nrows();
    assert_eq!(n, k.ncols(), "K must be square");
    let faer_err = |e: &dyn std::fmt::Debug| SolveError::Faer(format!("{e:?}"));
    let (method, chol, lu) = if symmetric {
        let threshold = match supernodal {
            Supernodal::Auto => SupernodalThreshold::AUTO,
            Supernodal::Always => SupernodalThreshold::FORCE_SUPERNODAL,
            Supernodal::Never => SupernodalThreshold::FORCE_SIMPLICIAL,
        };
        let sp = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let s = match ordering {
            Ordering::NestedDissection => {
                let fwd = ordering::order(k.symbolic(), ordering)?;
                let mut inv = vec![0; n];
                for (step, &dof) in fwd.iter().enumerate() {
                    inv[dof] = step;
                }
                let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
                factorize_symbolic_cholesky(
                    k.symbolic(),
                    Side::Lower,
                    SymmetricOrdering::Custom(perm),
                    sp,
                )
            }
            _ => factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Amd, sp),
        }
        .map_err(|e| faer_err(&e))?;
        (Method::Ldlt, Some(s), None)
    } else {
        let s = SymbolicLu::try_new(k.symbolic()).map_err(|e| faer_err(&e))?;
        (Method::Lu, None, Some(s))
    };
    Ok(Analysis {
        method,
        ordering,
        n,
        chol,
        lu,
        time: start.elapsed(),
    })
}

/// What the pivots of an $LDL^\top$ factorization say.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PivotReport {
    /// Pivots with $|d_k| \le$ `pivot_tol` $K_{kk}$.
    pub n_zero: usize,
    /// The dof of the first of them, in elimination order.
    pub first_zero: Option<usize>,
    /// Clearly negative pivots: $K$ is indefinite (the configuration is
    /// unstable under its prestress).
    pub n_negative: usize,
    /// The dof of the first of them.
    pub first_negative: Option<usize>,
    /// Smallest $|d_k| / K_{kk}$.
    pub min_ratio: Real,
}

/// A numeric factorization, ready to solve.
pub struct Factor<'a> {
    analysis: &'a Analysis,
    par: Par,
    /// The values hold $L$ of $LL^\top$ (not $LDL^\top$).
    llt: bool,
    l_values: Vec<Real>,
    lu: Option<Lu<usize, Real>>,
    /// The pivot report ($LDL^\top$ only; empty for LU).
    pub pivots: PivotReport,
    /// Wall time of the numeric factorization.
    pub time: Duration,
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
    let start = Instant::now();
    let par = params.par();
    if let Some(sym) = &analysis.chol {
        let mut l_values = vec![0.0; sym.len_val()];
        if params.cholesky == Cholesky::LltFirst {
            let mut mem =
                MemBuffer::new(sym.factorize_numeric_llt_scratch::<Real>(par, Default::default()));
            let ok = sym
                .factorize_numeric_llt::<Real>(
                    &mut l_values,
                    k,
                    Side::Lower,
                    Default::default(),
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .is_ok();
            if ok {
                return Ok(Factor {
                    analysis,
                    par,
                    llt: true,
                    l_values,
                    lu: None,
                    pivots: PivotReport {
                        min_ratio: Real::NAN,
                        ..Default::default()
                    },
                    time: start.elapsed(),
                });
            }
        }
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<Real>(par, Default::default()));
        // NOTE: a ZeroPivot error (exact zero or NaN pivot) is a singular K
        // too; it is reported the same way as a round-off zero pivot.
        let res = sym.factorize_numeric_ldlt::<Real>(
            &mut l_values,
            k,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        let n = analysis.n;
        if let Err(e) = res {
            // NOTE: faer reports the pivot as a 1-based count of the steps
            // done (`index = k + 1` for elimination step k).
            let step = match e {
                faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } => {
                    index.saturating_sub(1).min(n - 1)
                }
            };
            let first = sym.perm().map(|p| p.arrays().0[step]).unwrap_or(step);
            return Err(SolveError::Singular {
                count: 1,
                n,
                first,
                tol: params.pivot_tol,
            });
        }
        let time = start.elapsed();
        let pivots = pivot_report(sym, &l_values, k, params.pivot_tol);
        if pivots.n_zero > 0 && params.on_zero_pivot == OnZeroPivot::Fail {
            return Err(SolveError::Singular {
                count: pivots.n_zero,
                n,
                first: pivots.first_zero.unwrap_or(0),
                tol: params.pivot_tol,
            });
        }
        Ok(Factor {
            analysis,
            par,
            llt: false,
            l_values,
            lu: None,
            pivots,
            time,
        })
    } else {
        let sym = analysis.lu.as_ref().expect("LU analysis");
        let lu = Lu::try_new_with_symbolic(sym.clone(), k).map_err(|e| match e {
            faer::sparse::linalg::LuError::SymbolicSingular { index } => SolveError::Singular {
                count: 1,
                n: analysis.n,
                first: index,
                tol: 0.0,
            },
            e => SolveError::Faer(format!("{e:?}")),
        })?;
        Ok(Factor {
            analysis,
            par,
            llt: false,
            l_values: Vec::new(),
            lu: Some(lu),
            pivots: PivotReport::default(),
            time: start.elapsed(),
        })
    }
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
    let a = analyze_with(k, true, Supernodal::Never).ok()?;
    let sym = a.chol.as_ref()?;
    let SymbolicCholeskyRaw::Simplicial(ss) = sym.raw() else {
        return None;
    };
    let mut l_values = vec![0.0; sym.len_val()];
    let par = Par::Seq;
    let mut mem =
        MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<Real>(par, Default::default()));
    let res = sym
        .factorize_numeric_ldlt::<Real>(
            &mut l_values,
            k,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map(|_| ());
    let n = a.n;
    let fwd: Vec<usize> = match sym.perm() {
        Some(p) => p.arrays().0.to_vec(),
        None => (0..n).collect(),
    };
    let diag = diagonal(k);
    let d = ldlt_pivots(sym, &l_values);
    let step = match res {
        // an exact zero (or NaN) pivot stops faer at that step
        Err(faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index }) => {
            index.saturating_sub(1).min(n.saturating_sub(1))
        }
        Ok(_) => (0..n).find(|&s| {
            let kk = diag[fwd[s]].abs();
            !d[s].is_finite() || kk == 0.0 || d[s].abs() <= pivot_tol * kk
        })?,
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

fn mul_ref(k: SparseColMatRef<'_, usize, Real>, x: &[Real]) -> Vec<Real> {
    let mut y = vec![0.0; k.nrows()];
    for (j, &xj) in x.iter().enumerate() {
        for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
            y[i] += v * xj;
        }
    }
    y
}

/// The pivots $d_k$ of an $LDL^\top$ factor, in elimination order.
fn ldlt_pivots(sym: &SymbolicCholesky<usize>, l_values: &[Real]) -> Vec<Real> {
    match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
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
        SymbolicCholeskyRaw::Supernodal(s) => {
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

fn pivot_report(
    sym: &SymbolicCholesky<usize>,
    l_values: &[Real],
    k: SparseColMatRef<'_, usize, Real>,
    tol: Real,
) -> PivotReport {
    let d = ldlt_pivots(sym, l_values);
    let n = d.len();
    let fwd: Vec<usize> = match sym.perm() {
        Some(p) => p.arrays().0.to_vec(),
        None => (0..n).collect(),
    };
    let diag = diagonal(k);
    let mut r = PivotReport {
        min_ratio: Real::INFINITY,
        ..Default::default()
    };
    for (step, &dk) in d.iter().enumerate() {
        let dof = fwd[step];
        let kk = diag[dof].abs();
        let ratio = if kk > 0.0 { dk.abs() / kk } else { 0.0 };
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
    /// Which factorization this is.
    pub fn method(&self) -> Method {
        self.analysis.method
    }

    /// Whether a symmetric $K$ was factorized as $LL^\top$
    /// ([`Cholesky::LltFirst`] succeeded).
    pub fn is_llt(&self) -> bool {
        self.llt
    }

    /// Overwrite `rhs` (n x m, one right-hand side per column) with
    /// $K^{-1}$ `rhs`.
    pub fn solve_in_place(&self, rhs: MatMut<'_, Real>) {
        let par = self.par;
        if let Some(sym) = &self.analysis.chol {
            let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<Real>(rhs.ncols(), par));
            if self.llt {
                let llt = LltRef::new(sym, &self.l_values);
                llt.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
            } else {
                let ldlt = LdltRef::new(sym, &self.l_values);
                ldlt.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
            }
        } else {
            use faer::linalg::solvers::SolveCore;
            self.lu
                .as_ref()
                .expect("LU factor")
                .solve_in_place_with_conj(Conj::No, rhs);
        }
    }
}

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

/// The AMD elimination order faer uses for `k` (`fwd[step]` = the dof
/// eliminated at that step), for handing the same ordering to other
/// libraries.
pub fn amd_order(k: SparseColMatRef<'_, usize, Real>) -> Vec<usize> {
    let s = factorize_symbolic_cholesky(
        k.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .expect("symbolic analysis");
    match s.perm() {
        Some(p) => p.arrays().0.to_vec(),
        None => (0..k.nrows()).collect(),
    }
}

/// Convenience: dense columns as a faer matrix.
pub fn columns(n: usize, cols: &[Vec<Real>]) -> Mat<Real> {
    Mat::from_fn(n, cols.len(), |i, c| cols[c][i])
}

/// Sparse product $K x$ (plain f64), for tests and diagnostics.
pub fn mul(k: &SparseColMat<usize, Real>, x: &[Real]) -> Vec<Real> {
    mul_ref(k.as_ref(), x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    /// A 1D chain of springs, fixed at one end: SPD, tridiagonal.
    fn chain(n: usize, k: Real, free_end: bool) -> SparseColMat<usize, Real> {
        let mut t = Vec::new();
        for i in 0..n {
            let d = if free_end && i == n - 1 { k } else { 2.0 * k };
            t.push(Triplet::new(i, i, d));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -k));
                t.push(Triplet::new(i + 1, i, -k));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn ldlt_solves_and_refines_an_spd_chain() {
        let k = chain(200, 1e9, true);
        let a = analyze(k.as_ref(), true).unwrap();
        let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
        assert_eq!(f.pivots.n_negative, 0);
        let b = Mat::from_fn(200, 3, |i, c| if i == c * 50 { 1e9 } else { 0.0 });
        let s = solve_refined(&f, k.as_ref(), &b, &SolveParams::default()).unwrap();
        assert!(
            s.relative_residual <= 1e3 * Real::EPSILON,
            "{}",
            s.relative_residual
        );
    }

    #[test]
    fn pivots_multiply_to_the_determinant() {
        // det of the fixed-fixed chain of n springs k: (n+1) k^n, with the
        // pivots read from both the simplicial and the supernodal factor
        let n = 30;
        let k = chain(n, 2.0, false);
        for sn in [Supernodal::Never, Supernodal::Always] {
            let a = analyze_with(k.as_ref(), true, sn).unwrap();
            let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
            let d = ldlt_pivots(a.chol.as_ref().unwrap(), &f.l_values);
            assert_eq!(d.len(), n);
            let log_det: Real = d.iter().map(|v| v.ln()).sum();
            let want = ((n + 1) as Real).ln() + n as Real * 2.0f64.ln();
            assert!(
                (log_det - want).abs() < 1e-10,
                "{sn:?}: {log_det} vs {want}"
            );
        }
    }

    #[test]
    fn a_singular_matrix_is_caught_by_its_pivots() {
        // free-free chain: a rigid translation is a zero mode
        let n = 50;
        let mut t = Vec::new();
        for i in 0..n - 1 {
            for (a, b, v) in [
                (i, i, 1.0),
                (i + 1, i + 1, 1.0),
                (i, i + 1, -1.0),
                (i + 1, i, -1.0),
            ] {
                t.push(Triplet::new(a, b, v * 1e6));
            }
        }
        let k = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        for sn in [Supernodal::Never, Supernodal::Always] {
            let a = analyze_with(k.as_ref(), true, sn).unwrap();
            match factorize(&a, k.as_ref(), &SolveParams::default()) {
                Err(SolveError::Singular { count, .. }) => assert_eq!(count, 1),
                Err(e) => panic!("wrong error {e}"),
                Ok(f) => panic!("singular K factorized without error: {:?}", f.pivots),
            }
        }
    }

    #[test]
    fn an_indefinite_matrix_has_negative_pivots() {
        let mut t = Vec::new();
        for i in 0..10 {
            t.push(Triplet::new(i, i, if i == 4 { -3.0 } else { 2.0 }));
        }
        let k = SparseColMat::try_new_from_triplets(10, 10, &t).unwrap();
        for sn in [Supernodal::Never, Supernodal::Always] {
            let a = analyze_with(k.as_ref(), true, sn).unwrap();
            let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
            assert_eq!(f.pivots.n_negative, 1);
            assert_eq!(f.pivots.first_negative, Some(4));
        }
    }

    #[test]
    fn lu_solves_an_unsymmetric_system() {
        let n = 100;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 4.0));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -1.5));
                t.push(Triplet::new(i + 1, i, -0.5));
            }
        }
        let k = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        let a = analyze(k.as_ref(), false).unwrap();
        let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
        let b = Mat::from_fn(n, 1, |i, _| (i as Real).sin());
        let s = solve_refined(&f, k.as_ref(), &b, &SolveParams::default()).unwrap();
        assert!(s.relative_residual < 1e-14);
        let kx = mul(&k, &s.x.col(0).iter().copied().collect::<Vec<_>>());
        for i in 0..n {
            assert!((kx[i] - b[(i, 0)]).abs() < 1e-12);
        }
    }

    #[test]
    fn compensated_residual_is_exact_for_exactly_representable_data() {
        let k = chain(5, 3.0, true);
        let x = Mat::from_fn(5, 1, |i, _| (1u64 << 50) as Real + i as Real);
        let kx = mul(&k, &x.col(0).iter().copied().collect::<Vec<_>>());
        let b = Mat::from_fn(5, 1, |i, _| kx[i]);
        let r = residual(k.as_ref(), &x, &b);
        assert!(
            r.col(0).norm_l2()
                <= 1e-3 * kx.iter().map(|v| v.abs()).fold(0.0, Real::max) * Real::EPSILON
        );
    }
}
