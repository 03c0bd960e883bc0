//! One error metric between two displacement fields: the MD push against
//! the linear solve (`isopile push`), and every row of [`super::tradeoff`].

use crate::math::Real;

/// How far a displacement field $d$ is from a reference $d^{ref}$
/// (translations only, per unit push).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// $\|d - d^{ref}\|_2 / \|d^{ref}\|_2$ over all mobile disks, or the
    /// absolute $\|d - d^{ref}\|_2$ when the reference is zero
    /// ([`absolute`](Self::absolute)).
    pub error_d: Real,
    /// $|D_y - D_y^{ref}| / D_y^{ref}$ with $D_y = \sum_i |d_{iy}|$, or the
    /// absolute difference when $D_y^{ref} = 0$.
    pub error_d_y: Real,
    /// Largest per-disk error $|d_i - d_i^{ref}|$.
    pub max_disk_error: Real,
    /// The disk of the largest error (0 when every error is zero).
    pub max_disk: usize,
    /// $D_y$ of the field.
    pub d_y: Real,
    /// $D_y$ of the reference.
    pub d_y_reference: Real,
    /// The reference is zero (a push site that touches no mobile disk):
    /// the errors are absolute, never 0/0.
    pub absolute: bool,
}

/// The translations $(d_x, d_y)$ of a response's $(d_x, d_y, d_\theta)$.
pub fn translational(d: &[[Real; 3]]) -> Vec<[Real; 2]> {
    d.iter().map(|v| [v[0], v[1]]).collect()
}

/// Compare the displacement field `d` with `reference`, disk by disk.
pub fn compare(d: &[[Real; 2]], reference: &[[Real; 2]]) -> Comparison {
    let (mut num, mut den, mut worst) = (0.0 as Real, 0.0 as Real, (0.0 as Real, 0usize));
    for (i, (a, b)) in d.iter().zip(reference).enumerate() {
        let e = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        num += e * e;
        den += b[0] * b[0] + b[1] * b[1];
        if e > worst.0 {
            worst = (e, i);
        }
    }
    // NOTE: a push site that touches no mobile disk has d = 0 and D_y = 0 in
    // the linear solve; the errors are then absolute, never 0/0.
    let absolute = den == 0.0;
    let error_d = if absolute {
        num.sqrt()
    } else {
        (num / den).sqrt()
    };
    let d_y_of = |v: &[[Real; 2]]| v.iter().map(|x| x[1].abs()).sum::<Real>();
    let (d_y, d_y_reference) = (d_y_of(d), d_y_of(reference));
    let error_d_y = if d_y_reference == 0.0 {
        (d_y - d_y_reference).abs()
    } else {
        (d_y - d_y_reference).abs() / d_y_reference.abs()
    };
    Comparison {
        error_d,
        error_d_y,
        max_disk_error: worst.0,
        max_disk: worst.1,
        d_y,
        d_y_reference,
        absolute,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_errors_and_the_zero_reference() {
        let r = [[0.0, 1.0], [0.0, -1.0]];
        let c = compare(&[[0.0, 1.1], [0.0, -1.0]], &r);
        assert!((c.error_d - (0.01f64 / 2.0).sqrt()).abs() < 1e-15);
        assert!((c.error_d_y - 0.05).abs() < 1e-15);
        assert_eq!((c.max_disk, c.absolute), (0, false));
        let z = compare(&[[0.3, 0.4]], &[[0.0, 0.0]]);
        assert!(z.absolute && (z.error_d - 0.5).abs() < 1e-15 && (z.error_d_y - 0.4).abs() < 1e-15);
    }
}
