//! Jacobi-preconditioned conjugate gradients: the iterative alternative to
//! the direct solve, for the accuracy-against-time comparison.

use faer::sparse::SparseColMat;

use crate::math::Real;

/// What a CG solve did.
#[derive(Clone, Debug)]
pub struct CgOutcome {
    /// The iterate.
    pub x: Vec<Real>,
    /// Iterations taken.
    pub iterations: usize,
    /// $\|b - A x\| / \|b\|$ at the end (recomputed, not the recursive one).
    pub relative_residual: Real,
    /// Whether `tol` was reached within `max_iter`.
    pub converged: bool,
}

/// $y = A x$ for a CSC matrix holding both triangles.
fn matvec(a: &SparseColMat<usize, Real>, x: &[Real], y: &mut [Real]) {
    let a = a.as_ref();
    y.iter_mut().for_each(|v| *v = 0.0);
    for (j, &xj) in x.iter().enumerate() {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            y[i] += v * xj;
        }
    }
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solve $A x = b$ for symmetric positive definite $A$ (both triangles
/// stored) by conjugate gradients with the Jacobi preconditioner
/// $M = \mathrm{diag}(A)$, from $x = 0$, until $\|r\| \le$ `tol` $\|b\|$.
pub fn conjugate_gradient(
    a: &SparseColMat<usize, Real>,
    b: &[Real],
    tol: Real,
    max_iter: usize,
) -> CgOutcome {
    let n = b.len();
    let ar = a.as_ref();
    let mut inv_diag = vec![1.0; n];
    for (j, d) in inv_diag.iter_mut().enumerate() {
        for (&i, &v) in ar.row_idx_of_col_raw(j).iter().zip(ar.val_of_col(j)) {
            if i == j && v > 0.0 {
                *d = 1.0 / v;
            }
        }
    }
    let b_norm = dot(b, b).sqrt();
    let mut x = vec![0.0; n];
    if b_norm == 0.0 {
        return CgOutcome {
            x,
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    let mut r = b.to_vec();
    let mut z: Vec<Real> = r.iter().zip(&inv_diag).map(|(r, d)| r * d).collect();
    let mut p = z.clone();
    let mut ap = vec![0.0; n];
    let mut rz = dot(&r, &z);
    let mut iterations = 0;
    while iterations < max_iter && dot(&r, &r).sqrt() > tol * b_norm {
        matvec(a, &p, &mut ap);
        let alpha = rz / dot(&p, &ap);
        for k in 0..n {
            x[k] += alpha * p[k];
            r[k] -= alpha * ap[k];
            z[k] = r[k] * inv_diag[k];
        }
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for k in 0..n {
            p[k] = z[k] + beta * p[k];
        }
        iterations += 1;
    }
    matvec(a, &x, &mut ap);
    let res: Real = ap
        .iter()
        .zip(b)
        .map(|(y, b)| (b - y) * (b - y))
        .sum::<Real>()
        .sqrt()
        / b_norm;
    CgOutcome {
        x,
        iterations,
        relative_residual: res,
        converged: res <= tol * (1.0 + 1e-6),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    #[test]
    fn cg_solves_a_1d_laplacian_to_the_tolerance() {
        let n = 50;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -1.0));
                t.push(Triplet::new(i + 1, i, -1.0));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        for tol in [1e-4, 1e-10] {
            let out = conjugate_gradient(&a, &b, tol, 1000);
            assert!(
                out.converged && out.relative_residual <= tol * 1.000001,
                "{tol}: {out:?}"
            );
            assert!(out.iterations <= n + 5);
        }
    }
}
