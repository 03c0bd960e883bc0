//! Equilibration of a badly scaled matrix before its factorization
//! ([`equilibration`]): rows and columns in very different units make
//! pivots look zero against their columns and refinement stall, although
//! the scaled system $R K C\, y = R b$, $x = C y$, is well posed.
//!
//! The scalings are powers of two, so scaling changes no digit of an entry,
//! and a Cholesky factorization of $D K D$ is exactly $D$ times that of $K$.

use faer::sparse::{SparseColMat, SparseColMatRef};

use crate::math::Real;

/// Diagonal scalings $R$ (rows) and $C$ (columns) with $R K C$
/// equilibrated; $R = C$ for a symmetric $K$.
#[derive(Clone, Debug, PartialEq)]
pub struct Scaling {
    /// $R_{ii}$, powers of two.
    pub row: Vec<Real>,
    /// $C_{jj}$, powers of two.
    pub col: Vec<Real>,
}

/// Scalings whose smallest and largest differ by less than this factor
/// are not applied: LAPACK's threshold (`dgeequ`, `dpoequ`: 0.1 on the
/// ratio of the scalings).
pub const THRESHOLD: Real = 10.0;

/// Ruiz passes for a symmetric matrix at most (each halves the spread of
/// the row norms in a logarithmic sense).
pub const RUIZ_PASSES: usize = 12;

/// The equilibration of `k`, or `None` when `k` is scaled well enough
/// (the scalings would lie within a factor of [`THRESHOLD`]).
///
/// Symmetric (`symmetric`): Ruiz's iteration $d_i \leftarrow d_i /
/// \sqrt{\max_j |d_i k_{ij} d_j|}$ until every row of $D K D$ has a
/// largest entry within a factor of 2 of 1, which keeps the symmetry (and
/// a zero diagonal, a saddle point, is no obstacle). Otherwise LAPACK's
/// `dgeequb`: $r_i = 1/\max_j |k_{ij}|$, then $c_j = 1/\max_i r_i
/// |k_{ij}|$. Every scaling is rounded to a power of two; an empty row or
/// column keeps 1 (the matrix is singular, which the factorization says).
pub fn equilibration(k: SparseColMatRef<'_, usize, Real>, symmetric: bool) -> Option<Scaling> {
    let n = k.nrows();
    if n == 0 || k.ncols() != n {
        return None;
    }
    let s = if symmetric {
        let d = ruiz(k)?;
        Scaling {
            row: d.clone(),
            col: d,
        }
    } else {
        let mut row_max = vec![0.0 as Real; n];
        for_each_entry(k, |i, _, v| row_max[i] = row_max[i].max(v.abs()));
        let row: Vec<Real> = row_max.iter().map(|&m| pow2_inverse(m)).collect();
        let mut col_max = vec![0.0 as Real; n];
        for_each_entry(k, |i, j, v| col_max[j] = col_max[j].max((row[i] * v).abs()));
        let col: Vec<Real> = col_max.iter().map(|&m| pow2_inverse(m)).collect();
        Scaling { row, col }
    };
    let spread = |v: &[Real]| {
        let (lo, hi) = min_max(v.iter());
        hi / lo
    };
    (spread(&s.row) >= THRESHOLD || spread(&s.col) >= THRESHOLD).then_some(s)
}

/// Ruiz's symmetric scaling (powers of two), `None` if the first pass
/// already finds it within [`THRESHOLD`].
fn ruiz(k: SparseColMatRef<'_, usize, Real>) -> Option<Vec<Real>> {
    let n = k.nrows();
    let mut d = vec![1.0 as Real; n];
    let mut row_max = vec![0.0 as Real; n];
    for pass in 0..RUIZ_PASSES {
        row_max.iter_mut().for_each(|m| *m = 0.0);
        for_each_entry(k, |i, j, v| {
            row_max[i] = row_max[i].max((d[i] * v * d[j]).abs());
        });
        let step: Vec<Real> = row_max.iter().map(|&m| pow2_inverse(m.sqrt())).collect();
        if pass == 0 {
            let (lo, hi) = min_max(step.iter());
            if hi / lo < THRESHOLD {
                return None;
            }
        }
        // done when every row's largest entry is within a factor of 2 of 1
        if step.iter().all(|&s| (0.5..=2.0).contains(&s)) {
            break;
        }
        d.iter_mut().zip(&step).for_each(|(di, s)| *di *= s);
    }
    Some(d)
}

/// $2^{-\mathrm{round}(\log_2 m)}$, 1 for a zero, subnormal-free or
/// non-finite `m`.
fn pow2_inverse(m: Real) -> Real {
    if !(m.is_finite() && m > 0.0) {
        return 1.0;
    }
    let e = m.log2().round().clamp(-1000.0, 1000.0) as i32;
    (2.0 as Real).powi(-e)
}

/// The smallest and the largest of positive scalings.
fn min_max<'a>(v: impl Iterator<Item = &'a Real>) -> (Real, Real) {
    v.fold((Real::INFINITY, 0.0 as Real), |(lo, hi), &x| {
        (lo.min(x), hi.max(x))
    })
}

/// `f(i, j, k_ij)` for every stored entry.
fn for_each_entry(k: SparseColMatRef<'_, usize, Real>, mut f: impl FnMut(usize, usize, Real)) {
    for j in 0..k.ncols() {
        for (i, &v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            f(i, j, v);
        }
    }
}

impl Scaling {
    /// $R K C$, same pattern.
    pub fn apply(&self, k: SparseColMatRef<'_, usize, Real>) -> SparseColMat<usize, Real> {
        let mut values = Vec::with_capacity(k.compute_nnz());
        for j in 0..k.ncols() {
            let cj = self.col[j];
            values.extend(
                k.row_idx_of_col(j)
                    .zip(k.val_of_col(j))
                    .map(|(i, &v)| self.row[i] * v * cj),
            );
        }
        SparseColMat::new(k.symbolic().to_owned().expect("pattern fits"), values)
    }

    /// The largest and smallest scaling over rows and columns, for reports.
    pub fn range(&self) -> (Real, Real) {
        min_max(self.row.iter().chain(&self.col))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::sparse as matrix;
    use super::*;

    #[test]
    fn a_well_scaled_matrix_is_left_alone() {
        let k = matrix(
            3,
            &[
                (0, 0, 4.0),
                (1, 1, 3.0),
                (2, 2, 0.5),
                (0, 1, -1.0),
                (1, 0, -1.0),
            ],
        );
        assert_eq!(equilibration(k.as_ref(), true), None);
        assert_eq!(equilibration(k.as_ref(), false), None);
    }

    /// $D A D$ with $D$ = (1, 2^-20, 2^20): Ruiz recovers $D^{-1}$ up to a
    /// common power of two, so the scaled matrix has entries of order one
    /// and every entry is the exact product.
    #[test]
    fn a_symmetrically_scaled_matrix_gets_its_scaling_back() {
        let d = [1.0, (2.0 as Real).powi(-20), (2.0 as Real).powi(20)];
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 1.0], [0.5, 1.0, 2.0]];
        let mut e = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                e.push((i, j, d[i] * a[i][j] * d[j]));
            }
        }
        let k = matrix(3, &e);
        let s = equilibration(k.as_ref(), true).expect("badly scaled");
        assert_eq!(s.row, s.col);
        let ks = s.apply(k.as_ref());
        for j in 0..3 {
            for (i, &v) in ks.row_idx_of_col(j).zip(ks.val_of_col(j)) {
                assert!((0.1..=8.0).contains(&v.abs()), "({i}, {j}) = {v}");
                assert_eq!(v, s.row[i] * k[(i, j)] * s.col[j]);
            }
        }
    }

    /// A saddle point (zero diagonal) with one row in other units: the
    /// symmetric scaling brings every row's largest entry near 1.
    #[test]
    fn a_saddle_point_matrix_is_equilibrated() {
        let k = matrix(
            4,
            &[
                (0, 0, 2.0),
                (1, 1, 3.0),
                (0, 2, 1e9),
                (2, 0, 1e9),
                (1, 2, 2e9),
                (2, 1, 2e9),
                (3, 3, 1e-6),
                (0, 3, 1e-7),
                (3, 0, 1e-7),
            ],
        );
        let s = equilibration(k.as_ref(), true).expect("badly scaled");
        let ks = s.apply(k.as_ref());
        let mut row_max = [0.0 as Real; 4];
        for j in 0..4 {
            for (i, &v) in ks.row_idx_of_col(j).zip(ks.val_of_col(j)) {
                row_max[i] = row_max[i].max(v.abs());
            }
        }
        assert!(
            row_max.iter().all(|m| (0.25..=4.0).contains(m)),
            "{row_max:?}"
        );
        assert!(
            ks.row_idx_of_col(2).all(|i| i != 2),
            "the zero diagonal stays"
        );
    }

    /// An unsymmetric matrix with a row 1e-13 of the others (audit 2's
    /// case): the row scaling undoes it.
    #[test]
    fn a_row_in_other_units_is_scaled_back() {
        let k = matrix(2, &[(0, 0, 2.0), (0, 1, 1.0), (1, 0, 1e-13), (1, 1, 3e-13)]);
        let s = equilibration(k.as_ref(), false).expect("badly scaled");
        assert!(s.row[1] / s.row[0] > 1e12);
    }
}
