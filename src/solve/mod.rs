//! Direct sparse solve of $K_{ff}\,d = b$ with faer.
//!
//! Reads a sparse $K_{ff}$ (from [`crate::stiffness`]); produces the
//! solution for one or many right-hand sides, its relative residual after
//! iterative refinement, and a report on the pivots. Entry points:
//! [`analyze`] (fill-reducing ordering and symbolic factorization, once per
//! pattern), [`factorize`] (numeric, once per set of values) and
//! [`solve_refined`] (every right-hand side at once); the same on a Matrix
//! Market file, timed: [`solve_matrix_market`] (`isopile solve`). Next
//! stage: [`crate::response`]. One file per verb: `analyze.rs`,
//! `factorize.rs`, `refine.rs`; the knobs and errors are here.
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

mod analyze;
mod cg;
mod factorize;
mod mtx_solve;
pub mod ordering;
mod refine;
pub mod scaling;
pub mod symbolic;
pub use analyze::{
    Analysis, Kind, LdltAnalysis, LuAnalysis, analyze, analyze_ordered, analyze_with,
    pattern_digest,
};
pub use cg::{CgOutcome, conjugate_gradient};
pub use factorize::{Factor, NullVector, PivotReport, diagonal, factorize, lu_pivots, null_vector};
pub use mtx_solve::{
    MAX_FORWARD_ERROR, MtxSolve, MtxSolveError, MtxSolveParams, solve_matrix_market,
};
pub use ordering::{ND_MIN_DOFS, Ordering, OrderingError};
pub use refine::{
    COMPENSATED_BELOW, Solution, backward_error, forward_error_bound, norm_inf, residual,
    residual_rows, solve_refined,
};

#[cfg(test)]
use factorize::ldlt_pivots;
use factorize::mul_ref;

use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::{Mat, Par, Side};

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
    /// A pivot $d_k$ counts as zero when $|d_k| \le$ `pivot_tol` $s_k$,
    /// $s_k = \max_i |K_{ik}|$ the largest entry of its column (for a
    /// stiffness matrix $K_{kk}$ or of its order; see [`PivotReport`]).
    /// Default 1e-11: round-off pivots of a floppy mode are $\sim 10^{-16}$
    /// to $10^{-13}$ of the diagonal, while the softest genuine modes of
    /// the paper's piles stay above $10^{-9}$.
    pub pivot_tol: Real,
    /// At most this many refinement steps (default 10).
    pub max_refinement: usize,
    /// Largest normwise backward error accepted after refinement (default
    /// 1e-8; [`refine::backward_error`]); above it the solve is declared
    /// failed (a backward-stable factorization reaches about 1e-16, a
    /// singular or unstable one about 1).
    pub max_backward_error: Real,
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
    /// singular $K$) falls back to $LDL^\top$, and so does a pivot
    /// $l_{kk}^2$ that is zero within [`SolveParams::pivot_tol`] (a
    /// singular $K$ whose last pivot is a positive round-off). The pivot
    /// report of a successful $LL^\top$ has no zero or negative pivots.
    LltFirst,
}

impl Default for SolveParams {
    fn default() -> Self {
        Self {
            pivot_tol: 1e-11,
            max_refinement: 10,
            max_backward_error: 1e-8,
            supernodal: Supernodal::Always,
            on_zero_pivot: OnZeroPivot::Fail,
            ordering: Ordering::Auto,
            threads: 1,
            cholesky: Cholesky::Ldlt,
        }
    }
}

impl SolveParams {
    /// Refuse tolerances that would make every pivot zero or none (NaN, a
    /// negative or non-finite tolerance) or zero threads.
    pub fn validate(&self) -> Result<(), SolveError> {
        for (field, value) in [
            ("pivot_tol", self.pivot_tol),
            ("max_backward_error", self.max_backward_error),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SolveError::Param {
                    field,
                    value,
                    reason: "must be finite and non-negative",
                });
            }
        }
        if self.threads == 0 {
            return Err(SolveError::Param {
                field: "threads",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }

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
        "the stiffness matrix is singular: {count} zero pivot(s) of {n} (|d| <= {tol:e} max_i |K_ik|), \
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
        "the solve did not converge: backward error {backward_error:e} (relative residual \
         {residual:e}) after {steps} refinement steps (accepted: {max:e}); the stiffness matrix \
         is singular or too badly conditioned (run `isopile count` on the pile)"
    )]
    Inaccurate {
        /// Relative residual reached.
        residual: Real,
        /// Normwise backward error reached ([`backward_error`]).
        backward_error: Real,
        /// Refinement steps taken.
        steps: usize,
        /// The bound.
        max: Real,
    },
    /// faer reported a failure (structurally singular, memory, overflow).
    #[error("sparse factorization failed: {0}")]
    Faer(String),
    /// The matrix, the right-hand side and the analysis do not fit
    /// together (their sizes, or the pattern of a matrix factorized on an
    /// analysis of another pattern).
    #[error("the solve's inputs do not fit together: {0}")]
    Mismatch(String),
    /// A knob of [`SolveParams`] outside its range.
    #[error("solve parameter {field} = {value:?} {reason}")]
    Param {
        /// The field.
        field: &'static str,
        /// Its value.
        value: Real,
        /// What it must be.
        reason: &'static str,
    },
    /// The fill-reducing ordering failed.
    #[error(transparent)]
    Ordering(#[from] OrderingError),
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
        let a = analyze(k.as_ref(), Kind::Ldlt).unwrap();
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
            let a = analyze_with(k.as_ref(), Kind::Ldlt, sn).unwrap();
            let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
            let d = ldlt_pivots(a.chol().unwrap(), &f.l_values);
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
            let a = analyze_with(k.as_ref(), Kind::Ldlt, sn).unwrap();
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
            let a = analyze_with(k.as_ref(), Kind::Ldlt, sn).unwrap();
            let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
            assert_eq!(f.pivots.n_negative, 1);
            assert_eq!(f.pivots.first_negative, Some(4));
        }
    }

    /// The n x n matrix of the entries `(row, column, value)`.
    pub(super) fn sparse(n: usize, t: &[(usize, usize, Real)]) -> SparseColMat<usize, Real> {
        let t: Vec<_> = t.iter().map(|&(i, j, v)| Triplet::new(i, j, v)).collect();
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    /// Same size and number of entries, one off-diagonal pair moved: the
    /// factorization refuses the matrix for the analysis of the other.
    #[test]
    fn a_factorization_refuses_another_pattern() {
        let a = sparse(
            4,
            &[
                (0, 0, 4.0),
                (1, 1, 4.0),
                (2, 2, 4.0),
                (3, 3, 4.0),
                (1, 0, 1.0),
                (0, 1, 1.0),
            ],
        );
        let b = sparse(
            4,
            &[
                (0, 0, 4.0),
                (1, 1, 4.0),
                (2, 2, 4.0),
                (3, 3, 4.0),
                (2, 0, 1.0),
                (0, 2, 1.0),
            ],
        );
        let an = analyze(a.as_ref(), Kind::Ldlt).unwrap();
        assert!(factorize(&an, a.as_ref(), &SolveParams::default()).is_ok());
        assert!(matches!(
            factorize(&an, b.as_ref(), &SolveParams::default()),
            Err(SolveError::Mismatch(_))
        ));
        // and digests of a few hundred random patterns of one size differ
        let mut seen = std::collections::HashSet::new();
        let mut state = 12345u64;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize % m
        };
        for _ in 0..300 {
            let mut t: Vec<_> = (0..20).map(|i| (i, i, 1.0)).collect();
            for _ in 0..30 {
                t.push((next(20), next(20), 1.0));
            }
            let m = sparse(20, &t);
            let d = pattern_digest(m.symbolic());
            let rows: Vec<Vec<usize>> = (0..20)
                .map(|j| m.symbolic().row_idx_of_col_raw(j).to_vec())
                .collect();
            seen.insert((d, rows));
        }
        let digests: std::collections::HashSet<u64> = seen.iter().map(|(d, _)| *d).collect();
        assert_eq!(digests.len(), seen.len(), "two patterns share a digest");
    }

    #[test]
    fn a_zero_diagonal_entry_is_no_zero_pivot() {
        // KKT [[2, 0, 1], [0, 2, 1], [1, 1, 0]], det -4: the pivots are
        // 2, 2, -1, the last one on a zero diagonal entry
        let k = sparse(
            3,
            &[
                (0, 0, 2.0),
                (1, 1, 2.0),
                (2, 0, 1.0),
                (0, 2, 1.0),
                (2, 1, 1.0),
                (1, 2, 1.0),
                (2, 2, 0.0),
            ],
        );
        let want = [1.0, 2.0, 3.0];
        let b = Mat::from_fn(3, 1, |i, _| mul(&k, &want)[i]);
        for sn in [Supernodal::Never, Supernodal::Always] {
            let a = analyze_with(k.as_ref(), Kind::Ldlt, sn).unwrap();
            let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
            assert_eq!(f.pivots.n_zero, 0, "{sn:?}: {:?}", f.pivots);
            assert_eq!(f.pivots.n_negative, 1, "{sn:?}");
            let s = solve_refined(&f, k.as_ref(), &b, &SolveParams::default()).unwrap();
            for (i, w) in want.iter().enumerate() {
                assert!((s.x[(i, 0)] - w).abs() <= 1e-14, "{sn:?}: {:?}", s.x);
            }
        }
    }

    #[test]
    fn lu_solves_what_ldlt_cannot_and_its_pivots_name_a_singular_column() {
        // [[0, 1], [1, 0]]: unpivoted LDL^T breaks down at once
        let k = sparse(2, &[(0, 1, 1.0), (1, 0, 1.0)]);
        let a = analyze(k.as_ref(), Kind::Ldlt).unwrap();
        assert!(matches!(
            factorize(&a, k.as_ref(), &SolveParams::default()),
            Err(SolveError::Singular { .. })
        ));
        let a = analyze(k.as_ref(), Kind::Lu).unwrap();
        let f = factorize(&a, k.as_ref(), &SolveParams::default()).unwrap();
        let b = Mat::from_fn(2, 1, |i, _| [2.0, 3.0][i]);
        let s = solve_refined(&f, k.as_ref(), &b, &SolveParams::default()).unwrap();
        assert_eq!((s.x[(0, 0)], s.x[(1, 0)]), (3.0, 2.0));
        let p = lu_pivots(k.as_ref(), 1e-11).unwrap();
        assert_eq!(p.n_zero, 0);
        assert!((p.min_ratio - 1.0).abs() < 1e-15, "{p:?}");
        // [[1, 2], [3, 6]]: column 2 is twice column 1; a round-off zero:
        // [[0.1, 0.3], [0.3, 0.9]]; two columns with one row between them
        for k in [
            sparse(2, &[(0, 0, 1.0), (0, 1, 2.0), (1, 0, 3.0), (1, 1, 6.0)]),
            sparse(2, &[(0, 0, 0.1), (0, 1, 0.3), (1, 0, 0.3), (1, 1, 0.9)]),
            sparse(3, &[(0, 0, 1.0), (0, 1, 1.0), (1, 2, 1.0), (2, 2, 1.0)]),
        ] {
            let p = lu_pivots(k.as_ref(), 1e-11).unwrap();
            assert_eq!(p.n_zero, 1, "{p:?}");
            assert!(p.first_zero.is_some_and(|c| c < 2), "{p:?}");
        }
    }

    #[test]
    fn llt_first_does_not_pass_a_round_off_zero_pivot() {
        // [[0.1, 0.3], [0.3, 0.9]] is singular; LL^T may end on a positive
        // round-off pivot, which must not pass for a factorization
        let k = sparse(2, &[(0, 0, 0.1), (0, 1, 0.3), (1, 0, 0.3), (1, 1, 0.9)]);
        let params = SolveParams {
            cholesky: Cholesky::LltFirst,
            ..SolveParams::default()
        };
        for sn in [Supernodal::Never, Supernodal::Always] {
            let a = analyze_with(k.as_ref(), Kind::Ldlt, sn).unwrap();
            match factorize(&a, k.as_ref(), &params) {
                Err(SolveError::Singular { count, .. }) => assert_eq!(count, 1),
                Err(e) => panic!("wrong error {e}"),
                Ok(f) => panic!("{sn:?}: factorized, llt {}: {:?}", f.is_llt(), f.pivots),
            }
        }
        // an SPD matrix still takes LL^T, with its pivots reported
        let k = chain(20, 3.0, true);
        let a = analyze(k.as_ref(), Kind::Ldlt).unwrap();
        let f = factorize(&a, k.as_ref(), &params).unwrap();
        assert!(f.is_llt());
        assert!(f.pivots.n_zero == 0 && f.pivots.n_negative == 0);
        assert!(f.pivots.min_ratio > 0.0 && f.pivots.min_ratio <= 1.0);
    }

    #[test]
    fn an_empty_matrix_has_an_empty_order() {
        let k = SparseColMat::<usize, Real>::try_new_from_triplets(0, 0, &[]).unwrap();
        for o in [Ordering::Auto, Ordering::Amd, Ordering::NestedDissection] {
            assert_eq!(
                ordering::order(k.symbolic(), o).unwrap(),
                Vec::<usize>::new()
            );
            let a = analyze_ordered(k.as_ref(), Kind::Ldlt, Supernodal::Always, o).unwrap();
            assert_eq!(a.n(), 0);
        }
        assert_eq!(ordering::compress(k.symbolic()).n_groups(), 0);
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
        let a = analyze(k.as_ref(), Kind::Lu).unwrap();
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
