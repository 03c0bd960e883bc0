//! The direct solver on a user's Matrix Market matrix: read, analyse,
//! factorize, solve with refinement, time each stage (the facade behind
//! `isopile solve`).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use faer::Mat;
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};

use super::scaling::equilibration;
use super::{
    Method, PivotReport, Solution, SolveError, SolveParams, analyze_ordered, factorize,
    forward_error_bound, lu_pivots, solve_refined,
};
use crate::math::Real;
use crate::matrix_market::{MatrixMarket, MmError, SparseMatrix, Symmetry, read_matrix_market};

/// Knobs of [`solve_matrix_market`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MtxSolveParams {
    /// Ordering, threads, pivot tolerance, refinement; the default tries
    /// $LL^\top$ first ([`super::Cholesky::LltFirst`]).
    pub solve: SolveParams,
    /// Analyse, factorize and solve this many times and report the median
    /// time of each stage (default 1).
    pub repeat: usize,
}

impl Default for MtxSolveParams {
    fn default() -> Self {
        Self {
            solve: SolveParams {
                cholesky: super::Cholesky::LltFirst,
                ..SolveParams::default()
            },
            repeat: 1,
        }
    }
}

/// Where the right-hand side came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Rhs {
    /// Read from this file.
    File(PathBuf),
    /// $b = A \mathbf{1}$, so the exact solution is all ones.
    AOnes,
}

/// The outcome of [`solve_matrix_market`].
#[derive(Clone, Debug)]
pub struct MtxSolve {
    /// Dimension.
    pub n: usize,
    /// Stored entries of $A$ (both triangles, duplicates summed).
    pub nnz_a: usize,
    /// Storage of $L$ ($LDL^\top$ only).
    pub nnz_l: Option<usize>,
    /// $LDL^\top$ (symmetric $A$) or $LU$ (unsymmetric $A$, or a symmetric
    /// one whose $LDL^\top$ failed: see [`MtxSolve::ldlt_fallback`]).
    pub method: Method,
    /// Whether the symmetric $A$ was factorized as $LL^\top$ (positive
    /// definite) rather than $LDL^\top$.
    pub llt: bool,
    /// Whether $A$ was found symmetric (header or values).
    pub symmetric: bool,
    /// Ordering name (`AMD`, `METIS ND`, `COLAMD`).
    pub ordering: &'static str,
    /// `supernodal` or `simplicial`; for the $LU$ after a failed
    /// $LDL^\top$, which says so.
    pub kind: &'static str,
    /// Why a symmetric $A$ was factorized as $LU$ with partial pivoting
    /// rather than $LDL^\top$ (unpivoted $LDL^\top$ breaks down on
    /// symmetric indefinite matrices such as $[[0, 1], [1, 0]]$): e.g.
    /// `LDL^T had a zero pivot in column 1`. `None` when no fallback was
    /// needed.
    pub ldlt_fallback: Option<String>,
    /// The exponents of the smallest and largest power-of-two scaling of
    /// the rows and columns when the matrix was equilibrated before its
    /// factorization
    /// ([`super::scaling::equilibration`]); `None` when it was scaled well.
    pub equilibration: Option<(i32, i32)>,
    /// Median analysis time (ordering and symbolic factorization), s.
    pub analyze_s: Real,
    /// Median numeric factorization time, s.
    pub factor_s: Real,
    /// Median solve time (all right-hand sides, refinement included), s.
    pub solve_s: Real,
    /// Every repetition's (analyze, factor, solve) times, s.
    pub runs: Vec<[Real; 3]>,
    /// $\max_c \|b_c - A x_c\|_2 / \|b_c\|_2$ after refinement.
    pub relative_residual: Real,
    /// The normwise backward error after refinement, largest over the
    /// columns ([`super::backward_error`], in the $\infty$-norm): what the
    /// solve is accepted by.
    pub backward_error: Real,
    /// LAPACK's forward error bound of the solution, largest over the
    /// columns: $\|x - x_\text{true}\|_\infty / \|x\|_\infty$ is at
    /// most about this ([`forward_error_bound`]).
    pub forward_error_bound: Real,
    /// The same before refinement.
    pub initial_residual: Real,
    /// Refinement steps.
    pub refinement_steps: usize,
    /// Pivot report ($LDL^\top$).
    pub pivots: PivotReport,
    /// The right-hand side used.
    pub rhs: Rhs,
    /// $\max_i |x_i - 1|$ when the right-hand side is $A\mathbf 1$.
    pub error_vs_ones: Option<Real>,
    /// The solution, one column per right-hand side.
    pub x: Mat<Real>,
    /// Stored entries of $A$ (both triangles) at a position listed
    /// before, summed into it (as scipy and CHOLMOD do): 0 for a file that
    /// lists each position once.
    pub duplicates_summed: usize,
}

impl MtxSolve {
    /// The factorization in a word, for reports: `llt`, `ldlt` or `lu`
    /// (why a symmetric $A$ fell back to $LU$ is
    /// [`MtxSolve::ldlt_fallback`]).
    pub fn factorization(&self) -> &'static str {
        match self.method {
            Method::Ldlt if self.llt => "llt",
            Method::Ldlt => "ldlt",
            Method::Lu => "lu",
        }
    }
}

/// Why [`solve_matrix_market`] failed; every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MtxSolveError {
    /// The file could not be opened.
    #[error("reading matrix file {}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a valid Matrix Market file.
    #[error("reading matrix file {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: MmError,
    },
    /// Something else is wrong with a file's matrix.
    #[error("matrix file {}: {why}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What.
        why: String,
    },
    /// The solution solves the equations with a small backward error, but
    /// its forward error bound says some part of it has no correct digit.
    #[error(
        "matrix file {}: the matrix is singular or too badly conditioned to working precision: \
         the solution's forward error bound is {bound:.1e} (||x - x_true||_inf / ||x||_inf, \
         LAPACK's estimate), so no digit of some of its entries can be trusted, although its \
         backward error is small{}",
        path.display(),
        match pivot {
            Some((count, column, tol)) => format!(
                "; LU with partial pivoting has {count} zero pivot(s) (|u_jj| <= {tol:e} \
                 max_i |a_ij|), the first in column {column} (1-based)"
            ),
            None => String::new(),
        }
    )]
    NoCorrectDigits {
        /// The file.
        path: PathBuf,
        /// The bound.
        bound: Real,
        /// The zero pivots of $LU$ with partial pivoting, if it has any:
        /// their count, the 1-based column of the first, the tolerance.
        pivot: Option<(usize, usize, Real)>,
    },
    /// The matrix is singular: $LU$ with partial pivoting has a zero
    /// pivot ($|u_{jj}| \le$ `tol` times the largest entry of its column),
    /// after rows and columns in very different units were equilibrated.
    #[error(
        "matrix file {}: the matrix is singular to working precision, or too badly conditioned \
         for this solver: {count} zero pivot(s) of {n} in LU with partial pivoting (|u_jj| <= \
         {tol:e} max_i |a_ij|), the first zero pivot in column {column} (1-based), with rows \
         and columns equilibrated first, so different units are not the cause",
        path.display()
    )]
    Singular {
        /// The file.
        path: PathBuf,
        /// Zero pivots found.
        count: usize,
        /// Dimension.
        n: usize,
        /// 1-based column of the first.
        column: usize,
        /// The relative pivot tolerance.
        tol: Real,
    },
    /// The refined solution does not satisfy the equations, although no
    /// pivot of $LU$ with partial pivoting is zero.
    #[error(
        "matrix file {}: {}",
        path.display(),
        inaccurate(*residual, *backward_error, *steps, *max)
    )]
    Inaccurate {
        /// The file.
        path: PathBuf,
        /// Relative residual reached (NaN or infinite for a solution that
        /// is not finite).
        residual: Real,
        /// Normwise backward error reached ([`super::backward_error`]).
        backward_error: Real,
        /// Refinement steps taken.
        steps: usize,
        /// The bound.
        max: Real,
    },
    /// The solve failed otherwise.
    #[error("matrix file {}", path.display())]
    Solve {
        /// The file.
        path: PathBuf,
        /// The error.
        source: SolveError,
    },
}

fn inaccurate(residual: Real, backward_error: Real, steps: usize, max: Real) -> String {
    if residual.is_finite() && backward_error.is_finite() {
        format!(
            "the solve did not converge: backward error {backward_error:.3e} (relative residual \
             {residual:.3e}) after {steps} refinement step(s) (accepted: {max:e}); the matrix is \
             too badly conditioned for this solver"
        )
    } else {
        "the solution or its residual is not finite: it overflows the range of doubles \
         (|x| or |A||x| beyond 1.8e308), or the matrix is too badly conditioned for this solver \
         (no pivot of LU with partial pivoting is zero)"
            .into()
    }
}

/// Read the Matrix Market file at `path` (streamed; the reader refuses
/// binary data and overlong lines), noting it as an input so that no
/// output replaces it.
fn read(path: &Path) -> Result<MatrixMarket, MtxSolveError> {
    let open = |source| MtxSolveError::Open {
        path: path.to_path_buf(),
        source,
    };
    let f = std::fs::File::open(path).map_err(open)?;
    if f.metadata().map_err(open)?.is_dir() {
        return Err(open(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "is a directory",
        )));
    }
    crate::inputs::note(path);
    read_matrix_market(std::io::BufReader::new(f)).map_err(|source| MtxSolveError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Build the CSC matrix of `m` (duplicates summed), and say whether it is
/// symmetric: by its header, or because every entry equals its mirror to
/// $10^{-13}$ of the largest entry.
fn to_csc(
    m: &SparseMatrix,
    path: &Path,
) -> Result<(SparseColMat<usize, Real>, bool), MtxSolveError> {
    let invalid = |why: String| MtxSolveError::Invalid {
        path: path.to_path_buf(),
        why,
    };
    if m.nrows == 0 || m.ncols == 0 {
        return Err(invalid(format!(
            "the matrix is empty ({} x {}); `isopile solve` needs a square A with entries",
            m.nrows, m.ncols
        )));
    }
    if m.nrows != m.ncols {
        return Err(invalid(format!(
            "the matrix is not square ({} x {}); `isopile solve` needs a square A",
            m.nrows, m.ncols
        )));
    }
    let n = m.nrows;
    // every row and column needs an entry, else A is structurally
    // singular; checked before anything of size n is allocated
    if n > m.entries.len() {
        return Err(invalid(format!(
            "the matrix is structurally singular: {} entries cannot fill the {n} columns",
            m.entries.len()
        )));
    }
    let trip: Vec<Triplet<usize, usize, Real>> = m
        .entries
        .iter()
        .map(|&(i, j, v)| Triplet::new(i, j, v))
        .collect();
    let a = SparseColMat::try_new_from_triplets(n, n, &trip)
        .map_err(|e| invalid(format!("building the sparse matrix: {e:?}")))?;
    drop(trip);
    let ar = a.as_ref();
    // every value read is finite; a sum of duplicates can overflow
    for j in 0..n {
        let rows = ar.row_idx_of_col_raw(j);
        if let Some((&i, v)) = rows
            .iter()
            .zip(ar.val_of_col(j))
            .find(|(_, v)| !v.is_finite())
        {
            return Err(invalid(format!(
                "entry ({}, {}) is {v} after its duplicates are summed (they overflow the range \
                 of doubles)",
                i + 1,
                j + 1
            )));
        }
    }
    // rows and columns with no entry, or with only zeros (explicit zeros,
    // or duplicates that cancel: 1 and -1 listed at one position)
    let mut row_seen = vec![false; n];
    let mut row_nonzero = vec![false; n];
    for j in 0..n {
        let rows = ar.row_idx_of_col_raw(j);
        if rows.is_empty() {
            return Err(invalid(format!(
                "the matrix is singular: column {} has no entries",
                j + 1
            )));
        }
        let mut nonzero = false;
        for (&i, &v) in rows.iter().zip(ar.val_of_col(j)) {
            row_seen[i] = true;
            if v != 0.0 {
                row_nonzero[i] = true;
                nonzero = true;
            }
        }
        if !nonzero {
            return Err(invalid(format!(
                "the matrix is singular: column {} is zero (its entries are zeros or cancel)",
                j + 1
            )));
        }
    }
    if let Some(i) = row_seen.iter().position(|s| !s) {
        return Err(invalid(format!(
            "the matrix is singular: row {} has no entries",
            i + 1
        )));
    }
    if let Some(i) = row_nonzero.iter().position(|s| !s) {
        return Err(invalid(format!(
            "the matrix is singular: row {} is zero (its entries are zeros or cancel)",
            i + 1
        )));
    }
    let symmetric = match m.symmetry {
        Symmetry::Symmetric => true,
        Symmetry::SkewSymmetric => false,
        // NOTE: each pair is judged by its own size (and that of the two
        // diagonal entries it couples), never by the largest entry of the
        // matrix: one entry of 1e14 must not make 2 and 1.5 "equal"
        Symmetry::General => {
            let diag = super::diagonal(ar);
            let at = ar
                .transpose()
                .to_col_major()
                .map_err(|e| invalid(format!("{e:?}")))?;
            let atr = at.as_ref();
            (0..n).all(|j| {
                let (ri, rv) = (ar.row_idx_of_col_raw(j), ar.val_of_col(j));
                let (ti, tv) = (atr.row_idx_of_col_raw(j), atr.val_of_col(j));
                ri == ti
                    && ri.iter().zip(rv.iter().zip(tv)).all(|(&i, (a, b))| {
                        let scale = a.abs().max(b.abs()).max((diag[i] * diag[j]).abs().sqrt());
                        (a - b).abs() <= SYMMETRY_TOL * scale
                    })
            })
        }
    };
    Ok((a, symmetric))
}

/// $\max_c \|b_c - A x_c\|_2 / \|b_c\|_2$ and the normwise backward
/// error ([`super::backward_error`]), from residuals in compensated
/// arithmetic.
fn compensated_residuals(
    k: SparseColMatRef<'_, usize, Real>,
    x: &Mat<Real>,
    b: &Mat<Real>,
) -> (Real, Real) {
    let b_norm: Vec<Real> = (0..b.ncols()).map(|c| b.col(c).norm_l2()).collect();
    let rows = k.to_row_major().expect("transpose fits in memory");
    let r = super::residual_rows(rows.as_ref(), x, b, true);
    (
        super::refine::max_relative(&r, &b_norm),
        super::backward_error(&r, super::norm_inf(rows.as_ref()), x, b),
    )
}

/// A `general` matrix is solved as symmetric when every pair differs by
/// at most this fraction of its larger entry (or of the geometric mean of
/// the two diagonal entries it couples): round-off of an assembly, not a
/// different matrix.
pub const SYMMETRY_TOL: Real = 1e-13;

/// At most this many right-hand sides in one `--rhs` file.
pub const MAX_RHS_COLUMNS: usize = 4096;

/// At most this many values (rows x right-hand sides, 1 GiB of doubles) in
/// a sparse `--rhs` file's dense block, checked before it is allocated.
pub const MAX_RHS_ENTRIES: usize = 1 << 27;

/// A solution whose forward error bound reaches this is refused: it has no
/// correct digit somewhere.
pub const MAX_FORWARD_ERROR: Real = 1.0;

fn median(v: &mut [Real]) -> Real {
    v.sort_by(|a, b| a.total_cmp(b));
    let k = v.len();
    if k == 0 {
        0.0
    } else if k % 2 == 1 {
        v[k / 2]
    } else {
        0.5 * (v[k / 2 - 1] + v[k / 2])
    }
}

/// Read $A$ from the Matrix Market file `a` (and $B$ from `rhs`, dense or
/// coordinate, one column per right-hand side; without it $b = A\mathbf
/// 1$), and solve $A X = B$: $LL^\top$ or $LDL^\top$ if $A$ is
/// symmetric (then $LU$ with partial pivoting if $LDL^\top$ has a zero
/// pivot or does not converge), else $LU$, with iterative refinement
/// ([`solve_refined`]). $A$ is called singular ([`MtxSolveError::Singular`])
/// only when $LU$ has a zero pivot. The analysis, factorization and solve
/// are repeated `params.repeat` times and their median times reported.
pub fn solve_matrix_market(
    a: &Path,
    rhs: Option<&Path>,
    params: &MtxSolveParams,
) -> Result<MtxSolve, MtxSolveError> {
    let m = match read(a)? {
        MatrixMarket::Sparse(m) => m,
        MatrixMarket::Dense(d) => SparseMatrix {
            nrows: d.nrows,
            ncols: d.ncols,
            symmetry: Symmetry::General,
            entries: (0..d.ncols)
                .flat_map(|j| (0..d.nrows).map(move |i| (i, j)))
                .zip(&d.values)
                .filter(|(_, v)| **v != 0.0)
                .map(|((i, j), &v)| (i, j, v))
                .collect(),
        },
    };
    let (k, symmetric) = to_csc(&m, a)?;
    let duplicates_summed = m.entries.len().saturating_sub(k.compute_nnz());
    drop(m);
    let n = k.nrows();
    let (b, source) = match rhs {
        Some(p) => {
            let invalid = |why: String| MtxSolveError::Invalid {
                path: p.to_path_buf(),
                why,
            };
            let b = match read(p)? {
                MatrixMarket::Dense(d) => {
                    if d.nrows != n {
                        return Err(invalid(format!(
                            "the right-hand side has {} rows, the matrix {} has {n}",
                            d.nrows,
                            a.display()
                        )));
                    }
                    Mat::from_fn(n, d.ncols, |i, j| d.values[i + n * j])
                }
                MatrixMarket::Sparse(s) => {
                    if s.nrows != n {
                        return Err(invalid(format!(
                            "the right-hand side has {} rows, the matrix {} has {n}",
                            s.nrows,
                            a.display()
                        )));
                    }
                    // NOTE: a dense n x ncols block (and a few copies of
                    // it in the solve); bounded so a header cannot ask for
                    // an arbitrary allocation
                    if s.ncols > MAX_RHS_COLUMNS {
                        return Err(invalid(format!(
                            "{} right-hand sides; at most {MAX_RHS_COLUMNS} are accepted",
                            s.ncols
                        )));
                    }
                    if n.saturating_mul(s.ncols) > MAX_RHS_ENTRIES {
                        return Err(invalid(format!(
                            "{} right-hand sides of {n} rows make a dense block of {:.2e} \
                             values; at most {MAX_RHS_ENTRIES} (2^27) are accepted (solve \
                             fewer columns at a time)",
                            s.ncols,
                            n as f64 * s.ncols as f64
                        )));
                    }
                    let mut b = Mat::zeros(n, s.ncols);
                    for &(i, j, v) in &s.entries {
                        b[(i, j)] += v;
                    }
                    b
                }
            };
            // every value read is finite; a sum of duplicates can overflow
            for j in 0..b.ncols() {
                if let Some(i) = b.col(j).iter().position(|v| !v.is_finite()) {
                    return Err(invalid(format!(
                        "entry ({}, {}) of the right-hand side is {} after its duplicates are \
                         summed (they overflow the range of doubles)",
                        i + 1,
                        j + 1,
                        b[(i, j)]
                    )));
                }
            }
            if b.ncols() == 0 {
                return Err(invalid(
                    "the right-hand side has no columns: nothing to solve".into(),
                ));
            }
            (b, Rhs::File(p.to_path_buf()))
        }
        None => {
            let ones = vec![1.0; n];
            let ax = super::mul(&k, &ones);
            if let Some(i) = ax.iter().position(|v| !v.is_finite()) {
                return Err(MtxSolveError::Invalid {
                    path: a.to_path_buf(),
                    why: format!(
                        "the default right-hand side A 1 overflows the range of doubles in row {} \
                     (its entries sum beyond 1.8e308): give one with --rhs",
                        i + 1
                    ),
                });
            }
            (Mat::from_fn(n, 1, |i, _| ax[i]), Rhs::AOnes)
        }
    };
    let mut runs = Vec::new();
    let mut last = None;
    let repeat = params.repeat.max(1);
    for r in 0..repeat {
        let run = solve_once(k.as_ref(), symmetric, &b, &params.solve, a, r + 1 == repeat)?;
        runs.push(run.times);
        last = Some(run);
    }
    let Some(Run {
        forward_error_bound,
        nnz_l,
        method,
        ordering,
        kind,
        pivots,
        llt,
        sol,
        ldlt_fallback,
        equilibration,
        ..
    }) = last
    else {
        unreachable!("at least one repetition")
    };
    let forward_error_bound = forward_error_bound.unwrap_or(Real::INFINITY);
    // NOTE: the residual printed is the one the written x has: a plain f64
    // residual far below eps |A||x| / |b| is rounding noise (1e-31 where
    // the true one is 1e-15), so it is accumulated in double-double here
    let mut sol = sol;
    if !sol.compensated {
        let (relative, backward) = compensated_residuals(k.as_ref(), &sol.x, &b);
        sol.relative_residual = relative;
        sol.backward_error = backward;
        if sol.refinement_steps == 0 {
            sol.initial_residual = sol.relative_residual;
        }
        // the plain residual passed the test; the true one must pass too
        let max = params.solve.max_backward_error;
        if backward.is_nan() || backward > max {
            return Err(MtxSolveError::Inaccurate {
                path: a.to_path_buf(),
                residual: relative,
                backward_error: backward,
                steps: sol.refinement_steps,
                max,
            });
        }
    }
    // NOTE: the residual judges the solution as a whole; the bound sees a
    // part of it with no correct digit that a residual dominated by a
    // large, well-conditioned part hides (a singular block beside a block
    // 1e9 times larger)
    if forward_error_bound.is_nan() || forward_error_bound >= MAX_FORWARD_ERROR {
        // a zero pivot of LU, if there is one, names the column
        let kf = super::scaling::equilibration(k.as_ref(), symmetric).map(|s| s.apply(k.as_ref()));
        let kf = kf.as_ref().map_or(k.as_ref(), |m| m.as_ref());
        let pivot = match diagnose(kf, &params.solve, a) {
            Some(MtxSolveError::Singular {
                count, column, tol, ..
            }) => Some((count, column, tol)),
            _ => None,
        };
        return Err(MtxSolveError::NoCorrectDigits {
            path: a.to_path_buf(),
            bound: forward_error_bound,
            pivot,
        });
    }
    let col = |c: usize| runs.iter().map(|r| r[c]).collect::<Vec<_>>();
    let error_vs_ones = (source == Rhs::AOnes).then(|| {
        sol.x
            .col(0)
            .iter()
            .fold(0.0, |m: Real, v| m.max((v - 1.0).abs()))
    });
    Ok(MtxSolve {
        n,
        nnz_a: k.compute_nnz(),
        nnz_l,
        method,
        llt,
        symmetric,
        ordering,
        kind,
        ldlt_fallback,
        equilibration,
        analyze_s: median(&mut col(0)),
        factor_s: median(&mut col(1)),
        solve_s: median(&mut col(2)),
        runs,
        relative_residual: sol.relative_residual,
        backward_error: sol.backward_error,
        forward_error_bound,
        initial_residual: sol.initial_residual,
        refinement_steps: sol.refinement_steps,
        pivots,
        rhs: source,
        error_vs_ones,
        x: sol.x,
        duplicates_summed,
    })
}

/// What one analysis, factorization and solve gave.
struct Run {
    /// Seconds spent analysing, factorizing, solving (a failed $LDL^\top$
    /// included).
    times: [Real; 3],
    /// [`forward_error_bound`] of the solution (largest over the
    /// columns), if asked for.
    forward_error_bound: Option<Real>,
    nnz_l: Option<usize>,
    method: Method,
    ordering: &'static str,
    kind: &'static str,
    pivots: PivotReport,
    llt: bool,
    sol: Solution,
    ldlt_fallback: Option<String>,
    equilibration: Option<(i32, i32)>,
}

/// One analysis, factorization and solve of $A X = B$: $LL^\top$ or
/// $LDL^\top$ for a symmetric $A$, falling back to $LU$ with partial
/// pivoting when $LDL^\top$ has a zero pivot or its solve does not
/// converge; $LU$ for any other $A$. The matrix is called singular only
/// when $LU$ has a zero pivot ([`lu_pivots`], read when a solve with $LU$
/// fails; after a fallback also when a generic right-hand side does not
/// solve).
fn solve_once(
    k: SparseColMatRef<'_, usize, Real>,
    symmetric: bool,
    b: &Mat<Real>,
    sp: &SolveParams,
    path: &Path,
    bound: bool,
) -> Result<Run, MtxSolveError> {
    // the forward error bound of the solution (untimed; only when asked)
    let ferr_always =
        |factor: &super::Factor<'_>, sol: &Solution| -> Result<Option<Real>, MtxSolveError> {
            let rows = k.to_row_major().map_err(|e| MtxSolveError::Solve {
                path: path.to_path_buf(),
                source: SolveError::Faer(format!("{e:?}")),
            })?;
            let e = forward_error_bound(factor, rows.as_ref(), &sol.x, b);
            Ok(Some(e.into_iter().fold(0.0, |a: Real, v| {
                if v.is_nan() { Real::INFINITY } else { a.max(v) }
            })))
        };
    let ferr = |factor: &super::Factor<'_>, sol: &Solution| {
        if bound {
            ferr_always(factor, sol)
        } else {
            Ok(None)
        }
    };
    let other = |source: SolveError| MtxSolveError::Solve {
        path: path.to_path_buf(),
        source,
    };
    let secs = |d: Duration| d.as_secs_f64();
    let mut times = [0.0; 3];
    // rows and columns in very different units: factorize R A C instead
    // (the factor undoes it, so refinement and bound are against A)
    let t = Instant::now();
    let scaling = equilibration(k, symmetric);
    let scaled = scaling.as_ref().map(|s| s.apply(k));
    let kf = scaled.as_ref().map_or(k, |m| m.as_ref());
    times[1] += secs(t.elapsed());

    let mut ldlt_fallback = None;
    if symmetric {
        let analysis =
            analyze_ordered(k, super::Kind::Ldlt, sp.supernodal, sp.ordering).map_err(other)?;
        times[0] += secs(analysis.time());
        match factorize(&analysis, kf, sp).map(|f| undo(f, &scaling)) {
            Ok(factor) => {
                times[1] += secs(factor.time);
                match solve_refined(&factor, k, b, sp) {
                    Ok(sol) => {
                        times[2] += secs(sol.time);
                        // NOTE: unpivoted LDL^T can be unstable on an
                        // indefinite matrix (a saddle point with a tiny
                        // block): its solution refines to a small backward
                        // error, but its own error bound, from solves with
                        // the same factor, can say 1 where LU with partial
                        // pivoting certifies 1e-14; LL^T is stable
                        let unstable = !factor.is_llt();
                        let forward_error_bound = if bound || unstable {
                            ferr_always(&factor, &sol)?
                        } else {
                            None
                        };
                        if let Some(e) =
                            forward_error_bound.filter(|e| unstable && *e >= MAX_FORWARD_ERROR)
                        {
                            ldlt_fallback = Some(Fallback::NoCertainDigit(e));
                        } else {
                            return Ok(Run {
                                times,
                                forward_error_bound,
                                nnz_l: analysis.nnz_l(),
                                method: analysis.method(),
                                ordering: analysis.ordering(),
                                kind: analysis.kind(),
                                pivots: factor.pivots.clone(),
                                llt: factor.is_llt(),
                                sol,
                                ldlt_fallback: None,
                                equilibration: scaling.as_ref().map(|s| s.range()),
                            });
                        }
                    }
                    Err(SolveError::Inaccurate { residual, .. }) => {
                        ldlt_fallback = Some(Fallback::NotConverged(residual));
                    }
                    Err(e) => return Err(other(e)),
                }
            }
            Err(SolveError::Singular { first, .. }) => {
                ldlt_fallback = Some(Fallback::ZeroPivot(first));
            }
            Err(e) => return Err(other(e)),
        }
    }
    let analysis =
        analyze_ordered(k, super::Kind::Lu, sp.supernodal, sp.ordering).map_err(other)?;
    times[0] += secs(analysis.time());
    let factor = match factorize(&analysis, kf, sp).map(|f| undo(f, &scaling)) {
        Ok(f) => f,
        Err(SolveError::Singular {
            count, n, first, ..
        }) => {
            return Err(diagnose(kf, sp, path).unwrap_or(MtxSolveError::Singular {
                path: path.to_path_buf(),
                count,
                n,
                column: first + 1,
                tol: sp.pivot_tol,
            }));
        }
        Err(e) => return Err(other(e)),
    };
    times[1] += secs(factor.time);
    let sol = match solve_refined(&factor, k, b, sp) {
        Ok(sol) => sol,
        Err(SolveError::Inaccurate {
            residual,
            backward_error,
            steps,
            max,
        }) => {
            return Err(diagnose(kf, sp, path).unwrap_or(MtxSolveError::Inaccurate {
                path: path.to_path_buf(),
                residual,
                backward_error,
                steps,
                max,
            }));
        }
        Err(e) => return Err(other(e)),
    };
    times[2] += secs(sol.time);
    if ldlt_fallback.is_some() {
        // NOTE: LDL^T found a zero pivot, and an LU of a singular A can
        // still solve a consistent b (A 1, say) to round-off when its
        // zero pivot is a round-off one. A generic right-hand side is
        // not consistent: its solve fails for a singular A, and the
        // pivots of LU then name the column.
        let probe = Mat::from_fn(k.nrows(), 1, |i, _| generic(i));
        match solve_refined(&factor, k, &probe, sp) {
            Ok(p) => times[2] += secs(p.time),
            Err(SolveError::Inaccurate { .. }) => {
                if let Some(e) = diagnose(kf, sp, path) {
                    return Err(e);
                }
            }
            Err(e) => return Err(other(e)),
        }
    }
    let forward_error_bound = ferr(&factor, &sol)?;
    Ok(Run {
        times,
        forward_error_bound,
        nnz_l: analysis.nnz_l(),
        method: analysis.method(),
        ordering: analysis.ordering(),
        kind: match &ldlt_fallback {
            Some(Fallback::ZeroPivot(_)) => "faer LU; LDL^T had a zero pivot",
            Some(Fallback::NotConverged(_)) => "faer LU; the LDL^T solve did not converge",
            Some(Fallback::NoCertainDigit(_)) => "faer LU; the LDL^T solution had no certain digit",
            None => analysis.kind(),
        },
        pivots: PivotReport::default(),
        llt: false,
        sol,
        ldlt_fallback: ldlt_fallback.map(|f| f.to_string()),
        equilibration: scaling.as_ref().map(|s| s.range()),
    })
}

/// `f`, a factor of the equilibrated matrix, made to solve with the
/// matrix itself.
fn undo<'a>(f: super::Factor<'a>, scaling: &Option<super::scaling::Scaling>) -> super::Factor<'a> {
    match scaling {
        Some(s) => f.undoing(s.clone()),
        None => f,
    }
}

/// A deterministic right-hand side entry with no structure: the
/// fractional part of $i \phi$ ($\phi$ the golden ratio), in $[-1, 1)$.
fn generic(i: usize) -> Real {
    let golden = 0.618_033_988_749_894_9;
    2.0 * ((i as Real + 1.0) * golden).fract() - 1.0
}

/// The singular-matrix error naming the first zero pivot of $LU$ with
/// partial pivoting ([`lu_pivots`]), after a failed solve with faer's
/// $LU$; `None` if no pivot is zero.
fn diagnose(
    k: SparseColMatRef<'_, usize, Real>,
    sp: &SolveParams,
    path: &Path,
) -> Option<MtxSolveError> {
    let p = lu_pivots(k, sp.pivot_tol).ok()?;
    (p.n_zero > 0).then(|| MtxSolveError::Singular {
        path: path.to_path_buf(),
        count: p.n_zero,
        n: k.nrows(),
        column: p.first_zero.unwrap_or(0) + 1,
        tol: sp.pivot_tol,
    })
}

/// Why $LDL^\top$ gave way to $LU$.
enum Fallback {
    /// A zero pivot at this column (0-based).
    ZeroPivot(usize),
    /// The refined solve stopped at this relative residual.
    NotConverged(Real),
    /// The refined solution's forward error bound reached 1.
    NoCertainDigit(Real),
}

impl std::fmt::Display for Fallback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Fallback::ZeroPivot(c) => write!(f, "LDL^T had a zero pivot in column {}", c + 1),
            Fallback::NotConverged(r) if r.is_finite() => write!(
                f,
                "the solve with LDL^T did not converge (relative residual {r:.1e})"
            ),
            Fallback::NotConverged(_) => write!(f, "the solve with LDL^T was not finite"),
            Fallback::NoCertainDigit(e) => write!(
                f,
                "the solution with LDL^T had a forward error bound of {e:.1e} (unpivoted LDL^T \
                 can be unstable on an indefinite matrix)"
            ),
        }
    }
}
