//! Equilibration of a badly scaled matrix before its factorization
//! ([`equilibration`]): rows and columns in very different units make
//! pivots look zero against their columns and refinement stall, although
//! the scaled system $R K C\, y = R b$, $x = C y$, is well posed.
//!
//! The scalings are powers of two, so scaling changes no digit of an entry,
//! and a Cholesky factorization of $D K D$ is exactly $D$ times that of $K$.

use faer::sparse::{SparseColMat, SparseColMatRef};

use crate::math::Real;

/// Diagonal scalings $R = \operatorname{diag}(2^{r_i})$ (rows) and
/// $C = \operatorname{diag}(2^{c_j})$ (columns) with $R K C$
/// equilibrated; $R = C$ for a symmetric $K$. Held as exponents, since a
/// matrix with entries near both ends of the range of doubles can need a
/// scaling beyond it ($2^{1030}$ for a column of $10^{-155}$ in a row of
/// $10^{155}$); every product with one is formed by [`ldexp`], exact
/// unless its result leaves the range.
#[derive(Clone, Debug, PartialEq)]
pub struct Scaling {
    /// $r_i$, the exponents of the row scalings.
    pub row: Vec<i32>,
    /// $c_j$, the exponents of the column scalings.
    pub col: Vec<i32>,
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
/// |k_{ij}|$. Every scaling is a power of two, found from the binary
/// exponents of the entries (so no product under- or overflows on the
/// way); an empty row or column keeps 1 (the matrix is singular, which
/// the factorization says).
pub fn equilibration(k: SparseColMatRef<'_, usize, Real>, symmetric: bool) -> Option<Scaling> {
    let n = k.nrows();
    if n == 0 || k.ncols() != n {
        return None;
    }
    // LAPACK's dgesvx also scales a matrix whose largest entry is near the
    // ends of the range (beyond 2^969, its 1 / (SAFMIN / EPS)), however
    // even its rows are: its factorization could over- or underflow
    // NOTE: one pass over the entries decides for a well-scaled matrix
    // (the common case, timed as part of the factorization)
    let row_max = row_max_exponents(k);
    let top = row_max.iter().copied().max().unwrap_or(NO_ENTRY);
    let extreme = top != NO_ENTRY && top.abs() > EXTREME;
    let s = if symmetric {
        let d = ruiz(k, extreme, &row_max)?;
        Scaling {
            row: d.clone(),
            col: d,
        }
    } else {
        let row: Vec<i32> = row_max.iter().map(|&m| inverse(m)).collect();
        let mut col_max = vec![NO_ENTRY; n];
        for_each_entry(k, |i, j, e| col_max[j] = col_max[j].max(e + row[i]));
        let col: Vec<i32> = col_max.iter().map(|&m| inverse(m)).collect();
        Scaling { row, col }
    };
    let spread = |v: &[i32]| {
        let (lo, hi) = min_max(v);
        (2.0 as Real).powi(hi - lo)
    };
    (extreme || spread(&s.row) >= THRESHOLD || spread(&s.col) >= THRESHOLD).then_some(s)
}

/// A matrix whose largest entry is beyond $2^{\pm 969}$ is equilibrated
/// whatever its spread (LAPACK's `dgesvx`: $1 / (\text{SAFMIN} /
/// \epsilon)$).
pub const EXTREME: i32 = 969;

/// Ruiz's symmetric scaling (exponents), `None` if the first pass
/// already finds it within [`THRESHOLD`] (unless the entries are
/// `extreme`). `first` is the first pass's [`row_max_exponents`] of `k`.
fn ruiz(k: SparseColMatRef<'_, usize, Real>, extreme: bool, first: &[i32]) -> Option<Vec<i32>> {
    let n = k.nrows();
    let mut d = vec![0i32; n];
    let mut row_max = first.to_vec();
    for pass in 0..RUIZ_PASSES {
        if pass > 0 {
            row_max.iter_mut().for_each(|m| *m = NO_ENTRY);
            for_each_entry(k, |i, j, e| {
                row_max[i] = row_max[i].max(e + d[i] + d[j]);
            });
        }
        // 2^-round(m / 2): the inverse square root of the row's largest
        let step: Vec<i32> = row_max
            .iter()
            .map(|&m| {
                if m == NO_ENTRY {
                    0
                } else {
                    -(m as f64 / 2.0).round() as i32
                }
            })
            .collect();
        if pass == 0 {
            let (lo, hi) = min_max(&step);
            if !extreme && (2.0 as Real).powi(hi - lo) < THRESHOLD {
                return None;
            }
        }
        // done when every row's largest entry is within a factor of 2 of 1
        if step.iter().all(|&s| s.abs() <= 1) {
            break;
        }
        d.iter_mut().zip(&step).for_each(|(di, s)| *di += s);
    }
    Some(d)
}

/// The exponent [`exponent`] gives a zero (and the largest exponent of a
/// row or column with no nonzero entry): far below any entry's.
pub const NO_ENTRY: i32 = i32::MIN / 4;

/// The exponent of $1 / 2^m$; 0 (a scaling of 1) for an empty row or
/// column.
fn inverse(m: i32) -> i32 {
    if m == NO_ENTRY { 0 } else { -m }
}

/// $\mathrm{round}(\log_2 |v|)$ from the bits of `v` (subnormals
/// included), [`NO_ENTRY`] for a zero or non-finite `v`.
pub fn exponent(v: Real) -> i32 {
    if !(v.is_finite() && v != 0.0) {
        return NO_ENTRY;
    }
    let (v, shift) = if v.abs() < Real::MIN_POSITIVE {
        (v * (2.0 as Real).powi(64), 64)
    } else {
        (v, 0)
    };
    let bits = v.abs().to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32 - 1023;
    // mantissa 1.m >= sqrt(2) rounds up in the logarithmic sense
    let m = Real::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    e - shift + i32::from(m >= std::f64::consts::SQRT_2)
}

/// $x\, 2^e$, exact unless the result leaves the range of doubles (in two
/// steps, so a factor $2^e$ beyond the range does not overflow on the
/// way).
pub fn ldexp(x: Real, e: i32) -> Real {
    let e = e.clamp(-2040, 2040);
    let h = e / 2;
    x * pow2(h) * pow2(e - h)
}

/// $2^e$ for $|e| \le 1020$, from its bits.
fn pow2(e: i32) -> Real {
    Real::from_bits(((e + 1023) as u64) << 52)
}

/// The smallest and the largest of the exponents.
fn min_max(v: &[i32]) -> (i32, i32) {
    v.iter()
        .fold((i32::MAX, i32::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)))
}

/// The largest [`exponent`] of each row's stored entries ([`NO_ENTRY`] for
/// a row with no finite nonzero entry): the exponent of the row's
/// largest finite $|k_{ij}|$, since [`exponent`] does not decrease with
/// $|v|$, so one float maximum per entry instead of one exponent.
fn row_max_exponents(k: SparseColMatRef<'_, usize, Real>) -> Vec<i32> {
    let mut top = vec![0.0 as Real; k.nrows()];
    for j in 0..k.ncols() {
        for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
            let a = v.abs();
            // NaN fails both comparisons, like an infinity the first
            if a < Real::INFINITY && a > top[i] {
                top[i] = a;
            }
        }
    }
    top.into_iter().map(exponent).collect()
}

/// `f(i, j, exponent(k_ij))` for every stored nonzero entry.
fn for_each_entry(k: SparseColMatRef<'_, usize, Real>, mut f: impl FnMut(usize, usize, i32)) {
    for j in 0..k.ncols() {
        for (i, &v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            let e = exponent(v);
            if e != NO_ENTRY {
                f(i, j, e);
            }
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
                    .map(|(i, &v)| ldexp(v, self.row[i] + cj)),
            );
        }
        SparseColMat::new(k.symbolic().to_owned().expect("pattern fits"), values)
    }

    /// The smallest and largest scaling over rows and columns, as
    /// exponents of 2, for reports.
    pub fn range(&self) -> (i32, i32) {
        let (a, b) = min_max(&self.row);
        let (c, d) = min_max(&self.col);
        (a.min(c), b.max(d))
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
                assert_eq!(v, k[(i, j)] * (2.0 as Real).powi(s.row[i] + s.col[j]));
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
        assert!(s.row[1] - s.row[0] >= 40, "{s:?}");
    }

    /// The row maxima from one float maximum per entry are the maxima of
    /// the entries' exponents, computed one by one (zeros, subnormals,
    /// infinities and NaN among them).
    #[test]
    fn row_maxima_are_the_largest_exponents() {
        let specials = [
            0.0,
            5e-324,
            -3e-310,
            1.0,
            -1.41,
            1.42,
            1e300,
            Real::INFINITY,
            Real::NAN,
        ];
        let mut t = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                let v = specials[(i * 7 + j * 5) % specials.len()] * if i == j { 3.0 } else { 1.0 };
                t.push((i, j, v));
            }
        }
        t.push((5, 0, 0.0));
        let k = matrix(6, &t);
        let mut brute = vec![NO_ENTRY; 6];
        for_each_entry(k.as_ref(), |i, _, e| brute[i] = brute[i].max(e));
        assert_eq!(row_max_exponents(k.as_ref()), brute);
        assert!(brute.iter().any(|&e| e == exponent(1e300 * 3.0)));
    }

    /// The binary exponents of entries (subnormals too) and the two-step
    /// products with powers of two beyond the range of doubles, against
    /// `powi` and `log2` where those can say.
    #[test]
    fn exponents_and_products_with_powers_of_two_are_exact() {
        for v in [1.0, 1.4, 1.5, 3.0, 1e300, -7e-300, 5e-324, 3e-310, 0.1] {
            let e = exponent(v);
            assert_eq!(e, (v as Real).abs().log2().round() as i32, "{v:e}");
        }
        assert_eq!(exponent(0.0), NO_ENTRY);
        assert_eq!(exponent(Real::NAN), NO_ENTRY);
        let tiny = (2.0 as Real).powi(-515);
        assert_eq!(ldexp(tiny, 1029), (2.0 as Real).powi(514));
        assert_eq!(ldexp(3.0, -1075), 2.0 * 5e-324); // 1.5 ulps, rounded to even
        assert_eq!(ldexp(1.0, -1076), 0.0);
        assert_eq!(ldexp(1.0, 1024), Real::INFINITY);
        assert_eq!(ldexp(1e300, -1000), 1e300 * (2.0 as Real).powi(-1000));
        assert_eq!(ldexp(-0.75, 7), -96.0);
    }
}
