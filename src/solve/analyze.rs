//! The pattern-only stage: fill-reducing ordering and symbolic
//! factorization, once per pattern ([`analyze`]).

use std::time::{Duration, Instant};

use faer::Side;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::linalg::solvers::SymbolicLu;

use super::symbolic::{self, CholSymbolic, RawRef};
use super::{Method, Ordering, SolveError, Supernodal, ordering};
use crate::math::Real;

/// The pattern-only stage of one method: ordering and symbolic
/// factorization. Which method is the variant, so an analysis cannot hold
/// both or neither.
// NOTE: one per analysis, held for many factorizations: the size of the
// larger variant costs nothing, and boxing it would add an indirection.
#[allow(clippy::large_enum_variant)]
pub enum Analysis {
    /// Of $LDL^\top$ (symmetric $K$).
    Ldlt(LdltAnalysis),
    /// Of $LU$ (unsymmetric $K$).
    Lu(LuAnalysis),
}

/// The symbolic $LDL^\top$ of a symmetric $K$.
pub struct LdltAnalysis {
    /// The symbolic Cholesky (permutation, elimination tree, supernodes).
    pub symbolic: CholSymbolic,
    /// The fill-reducing ordering used (resolved: never `Auto`).
    pub ordering: Ordering,
    /// Wall time of the analysis.
    pub time: Duration,
    /// [`pattern_digest`] of the matrix analysed.
    pub pattern: u64,
}

/// The symbolic $LU$ of an unsymmetric $K$ (COLAMD ordering).
pub struct LuAnalysis {
    /// faer's symbolic LU.
    pub symbolic: SymbolicLu<usize>,
    /// Dimension of $K$.
    pub n: usize,
    /// Wall time of the analysis.
    pub time: Duration,
    /// [`pattern_digest`] of the matrix analysed.
    pub pattern: u64,
}

impl Analysis {
    /// Which factorization this analysis prepares.
    pub fn method(&self) -> Method {
        match self {
            Analysis::Ldlt(_) => Method::Ldlt,
            Analysis::Lu(_) => Method::Lu,
        }
    }

    /// The symbolic $LDL^\top$, if that is the method.
    pub(super) fn chol(&self) -> Option<&CholSymbolic> {
        match self {
            Analysis::Ldlt(a) => Some(&a.symbolic),
            Analysis::Lu(_) => None,
        }
    }

    /// Dimension of $K$.
    pub fn n(&self) -> usize {
        match self {
            Analysis::Ldlt(a) => a.symbolic.nrows(),
            Analysis::Lu(a) => a.n,
        }
    }

    /// [`pattern_digest`] of the matrix analysed.
    pub fn pattern(&self) -> u64 {
        match self {
            Analysis::Ldlt(a) => a.pattern,
            Analysis::Lu(a) => a.pattern,
        }
    }

    /// Wall time of the analysis.
    pub fn time(&self) -> Duration {
        match self {
            Analysis::Ldlt(a) => a.time,
            Analysis::Lu(a) => a.time,
        }
    }

    /// Storage of the Cholesky factor $L$ (explicit zeros of supernodes
    /// included); `None` for LU.
    pub fn nnz_l(&self) -> Option<usize> {
        self.chol().map(|c| c.len_val())
    }

    /// `simplicial` or `supernodal` for $LDL^\top$.
    pub fn kind(&self) -> &'static str {
        match self.chol() {
            Some(c) => match c.raw() {
                RawRef::Simplicial(_) => "simplicial",
                RawRef::Supernodal(_) => "supernodal",
            },
            None => "supernodal/simplicial (faer LU)",
        }
    }

    /// The ordering used.
    pub fn ordering(&self) -> &'static str {
        match self {
            Analysis::Ldlt(a) => a.ordering.as_str(),
            Analysis::Lu(_) => "COLAMD",
        }
    }
}

/// Which factorization a matrix is analysed for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// $LDL^\top$ (symmetric K, definite or not).
    Ldlt,
    /// $LU$ with partial pivoting (K with tangential springs and
    /// prestress is not symmetric).
    Lu,
}

impl Kind {
    /// $LDL^\top$ for a symmetric matrix, else $LU$.
    pub fn for_symmetric(symmetric: bool) -> Self {
        if symmetric { Kind::Ldlt } else { Kind::Lu }
    }
}

/// Ordering and symbolic factorization of `k` (only its pattern is read)
/// for the factorization `kind`.
pub fn analyze(k: SparseColMatRef<'_, usize, Real>, kind: Kind) -> Result<Analysis, SolveError> {
    analyze_with(k, kind, Supernodal::default())
}

/// [`analyze`] with the choice of simplicial or supernodal $LDL^\top$
/// (ordering [`Ordering::Auto`]).
pub fn analyze_with(
    k: SparseColMatRef<'_, usize, Real>,
    kind: Kind,
    supernodal: Supernodal,
) -> Result<Analysis, SolveError> {
    analyze_ordered(k, kind, supernodal, Ordering::Auto)
}

/// [`analyze`] with the choice of simplicial or supernodal $LDL^\top$
/// and of the fill-reducing ordering ([`ordering`]; $LU$ always uses
/// COLAMD).
pub fn analyze_ordered(
    k: SparseColMatRef<'_, usize, Real>,
    kind: Kind,
    supernodal: Supernodal,
    ordering: Ordering,
) -> Result<Analysis, SolveError> {
    let start = Instant::now();
    let ordering = ordering.resolve(k.nrows());
    let n = k.nrows();
    assert_eq!(n, k.ncols(), "K must be square");
    let faer_err = |e: &dyn std::fmt::Debug| SolveError::Faer(format!("{e:?}"));
    if kind == Kind::Ldlt {
        let threshold = match supernodal {
            Supernodal::Auto => SupernodalThreshold::AUTO,
            Supernodal::Always => SupernodalThreshold::FORCE_SUPERNODAL,
            Supernodal::Never => SupernodalThreshold::FORCE_SIMPLICIAL,
        };
        let sp = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let faer_custom = |fwd: &[usize]| {
            let mut inv = vec![0; n];
            for (step, &dof) in fwd.iter().enumerate() {
                inv[dof] = step;
            }
            let perm = faer::perm::PermRef::new_checked(fwd, &inv, n);
            factorize_symbolic_cholesky(
                k.symbolic(),
                Side::Lower,
                SymmetricOrdering::Custom(perm),
                sp,
            )
            .map(CholSymbolic::Faer)
            .map_err(|e| faer_err(&e))
        };
        let s = match ordering {
            Ordering::NestedDissection => {
                let (c, groups) = ordering::nd_groups(k.symbolic())?;
                // the tree and counts from the groups where the groups are
                // exactly the pattern's (else faer's analysis of the dofs)
                let grouped = (c.exact && supernodal != Supernodal::Never)
                    .then(|| symbolic::grouped(k.symbolic(), &c, &groups, threshold.0))
                    .flatten();
                match grouped {
                    Some(g) => CholSymbolic::Grouped(g),
                    None => faer_custom(&ordering::expand(&c, &groups))?,
                }
            }
            _ => factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Amd, sp)
                .map(CholSymbolic::Faer)
                .map_err(|e| faer_err(&e))?,
        };
        Ok(Analysis::Ldlt(LdltAnalysis {
            symbolic: s,
            ordering,
            time: start.elapsed(),
            pattern: pattern_digest(k.symbolic()),
        }))
    } else {
        let symbolic = SymbolicLu::try_new(k.symbolic()).map_err(|e| faer_err(&e))?;
        Ok(Analysis::Lu(LuAnalysis {
            symbolic,
            n,
            time: start.elapsed(),
            pattern: pattern_digest(k.symbolic()),
        }))
    }
}

/// A digest of a sparsity pattern (the dimensions, and each column's row
/// indices), so a factorization can refuse a matrix whose pattern is not
/// the one analysed. Compared within one process only; a guard against a
/// mix-up, not against an adversary: four independent multiply-rotate
/// lanes (so the pass runs at memory speed, about 0.05 s for the 6e7
/// entries of a 3e6-dof K), each column's length mixed in.
pub fn pattern_digest(a: faer::sparse::SymbolicSparseColMatRef<'_, usize>) -> u64 {
    const K: u64 = 0x9E37_79B9_7F4A_7C15;
    let mix = |h: u64, x: usize| (h ^ x as u64).wrapping_mul(K).rotate_left(29);
    let mut lanes = [
        a.nrows() as u64,
        a.ncols() as u64,
        0x243F_6A88_85A3_08D3,
        0x1319_8A2E_0370_7344,
    ];
    for j in 0..a.ncols() {
        let rows = a.row_idx_of_col_raw(j);
        lanes[0] = mix(lanes[0], rows.len());
        let mut chunks = rows.chunks_exact(4);
        for c in &mut chunks {
            for (h, &i) in lanes.iter_mut().zip(c) {
                *h = mix(*h, i);
            }
        }
        for (h, &i) in lanes.iter_mut().skip(1).zip(chunks.remainder()) {
            *h = mix(*h, i);
        }
    }
    lanes
        .iter()
        .fold(0u64, |acc, &h| mix(acc.rotate_left(17), h as usize))
}
