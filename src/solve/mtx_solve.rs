//! The direct solver on a user's Matrix Market matrix: read, analyse,
//! factorize, solve with refinement, time each stage (the facade behind
//! `isopile solve`).

use std::path::{Path, PathBuf};
use std::time::Duration;

use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};

use super::{
    Method, PivotReport, SolveError, SolveParams, analyze_ordered, factorize, solve_refined,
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
    /// $LDL^\top$ (symmetric $A$) or $LU$.
    pub method: Method,
    /// Whether the symmetric $A$ was factorized as $LL^\top$ (positive
    /// definite) rather than $LDL^\top$.
    pub llt: bool,
    /// Whether $A$ was found symmetric (header or values).
    pub symmetric: bool,
    /// Ordering name (`AMD`, `METIS ND`, `COLAMD`).
    pub ordering: &'static str,
    /// `supernodal` or `simplicial`.
    pub kind: &'static str,
    /// Median analysis time (ordering and symbolic factorization), s.
    pub analyze_s: Real,
    /// Median numeric factorization time, s.
    pub factor_s: Real,
    /// Median solve time (all right-hand sides, refinement included), s.
    pub solve_s: Real,
    /// Every repetition's (analyze, factor, solve) times, s.
    pub runs: Vec<[Real; 3]>,
    /// $\max_c \|b_c - A x_c\| / \|b_c\|$ after refinement.
    pub relative_residual: Real,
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
    /// The matrix is singular.
    #[error(
        "matrix file {}: the matrix is singular: {count} zero pivot(s) of {n}, the first in column {column} (1-based)",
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
    let ar = a.as_ref();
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
        Symmetry::General => {
            let max = ar.val().iter().fold(0.0, |a: Real, v| a.max(v.abs()));
            let at = ar
                .transpose()
                .to_col_major()
                .map_err(|e| invalid(format!("{e:?}")))?;
            let atr = at.as_ref();
            (0..n).all(|j| {
                let (ri, rv) = (ar.row_idx_of_col_raw(j), ar.val_of_col(j));
                let (ti, tv) = (atr.row_idx_of_col_raw(j), atr.val_of_col(j));
                ri == ti && rv.iter().zip(tv).all(|(a, b)| (a - b).abs() <= 1e-13 * max)
            })
        }
    };
    Ok((a, symmetric))
}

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
/// 1$), and solve $A X = B$: $LDL^\top$ if $A$ is symmetric, else $LU$,
/// with iterative refinement ([`solve_refined`]). The analysis,
/// factorization and solve are repeated `params.repeat` times and their
/// median times reported.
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
                    // NOTE: a dense n x ncols block; ncols is bounded so a
                    // header cannot ask for an arbitrary allocation
                    if s.ncols > 4096 {
                        return Err(invalid(format!(
                            "{} right-hand sides; at most 4096 are accepted",
                            s.ncols
                        )));
                    }
                    let mut b = Mat::zeros(n, s.ncols);
                    for &(i, j, v) in &s.entries {
                        b[(i, j)] += v;
                    }
                    b
                }
            };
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
            (Mat::from_fn(n, 1, |i, _| ax[i]), Rhs::AOnes)
        }
    };
    let path = a.to_path_buf();
    let fail = |e: SolveError| match e {
        SolveError::Singular {
            count, n, first, ..
        } => MtxSolveError::Singular {
            path: path.clone(),
            count,
            n,
            column: first + 1,
        },
        source => MtxSolveError::Solve {
            path: path.clone(),
            source,
        },
    };
    let sp = params.solve;
    let mut runs = Vec::new();
    let mut last = None;
    for _ in 0..params.repeat.max(1) {
        let analysis = analyze_ordered(
            k.as_ref(),
            super::Kind::for_symmetric(symmetric),
            sp.supernodal,
            sp.ordering,
        )
        .map_err(fail)?;
        let factor = factorize(&analysis, k.as_ref(), &sp).map_err(fail)?;
        let sol = solve_refined(&factor, k.as_ref(), &b, &sp).map_err(fail)?;
        let secs = |d: Duration| d.as_secs_f64();
        runs.push([secs(analysis.time()), secs(factor.time), secs(sol.time)]);
        last = Some((
            analysis.nnz_l(),
            analysis.method(),
            analysis.ordering(),
            analysis.kind(),
            factor.pivots.clone(),
            factor.is_llt(),
            sol,
        ));
    }
    let Some((nnz_l, method, ordering, kind, pivots, llt, sol)) = last else {
        unreachable!("at least one repetition")
    };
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
        analyze_s: median(&mut col(0)),
        factor_s: median(&mut col(1)),
        solve_s: median(&mut col(2)),
        runs,
        relative_residual: sol.relative_residual,
        initial_residual: sol.initial_residual,
        refinement_steps: sol.refinement_steps,
        pivots,
        rhs: source,
        error_vs_ones,
        x: sol.x,
    })
}
