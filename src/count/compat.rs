//! The compatibility matrix of a contact network and its numerical rank.
//!
//! One row per constraint, one column per degree of freedom (PHYSICS.md §
//! Static linear response, the $b_n$, $b_t$ of a contact):
//! $n \cdot (u_i - u_j)$ for every active contact, and with tangential
//! springs also $t \cdot (u_i - u_j) - a_i \theta_i - a_j \theta_j$. Floor
//! disks are fixed (no columns); a contact through the periodic boundary
//! uses the minimum-image frame stored in [`NetContact::geom`], so the
//! matrix is that of the strip, not of the plane.
//!
//! The rotation column of disk i holds $R_i \theta_i$ (so its entries are
//! $a_i / R_i \approx 1$, like the translation ones); scaling a column does
//! not change the rank.

use faer::Mat;

use crate::math::Real;
use crate::network::{Body, NetContact};

/// Which degrees of freedom and constraints the count uses: the model's
/// ([`crate::stiffness::Dofs`]).
pub use crate::stiffness::Dofs;

/// Dense compatibility matrix: rows constraints, columns degrees of freedom.
///
/// `column_of[i]` is the first column of mobile disk i (`None` for a
/// rattler); `radius[i]` scales its rotation column.
pub fn compatibility_matrix(
    contacts: &[&NetContact],
    column_of: &[Option<usize>],
    radius: &[Real],
    dofs: Dofs,
) -> Mat<Real> {
    let nd = dofs.per_disk();
    let n_cols = column_of.iter().flatten().count() * nd;
    let n_rows = contacts.len() * dofs.per_contact();
    let mut c = Mat::<Real>::zeros(n_rows, n_cols);
    for (k, ct) in contacts.iter().enumerate() {
        let g = &ct.geom;
        let i = ct.i as usize;
        let ci = column_of[i].expect("active contacts touch no rattler");
        let cj = match ct.j {
            Body::Mobile(j) => Some((
                j as usize,
                column_of[j as usize].expect("active contacts touch no rattler"),
            )),
            Body::Floor(_) => None,
        };
        let r = k * dofs.per_contact();
        c[(r, ci)] = g.n.x;
        c[(r, ci + 1)] = g.n.y;
        if let Some((_, cj)) = cj {
            c[(r, cj)] = -g.n.x;
            c[(r, cj + 1)] = -g.n.y;
        }
        if dofs == Dofs::Frictional {
            c[(r + 1, ci)] = g.t.x;
            c[(r + 1, ci + 1)] = g.t.y;
            c[(r + 1, ci + 2)] = -g.arm_i / radius[i];
            if let Some((j, cj)) = cj {
                c[(r + 1, cj)] = -g.t.x;
                c[(r + 1, cj + 1)] = -g.t.y;
                c[(r + 1, cj + 2)] = -g.arm_j / radius[j];
            }
        }
    }
    c
}

/// The numerical rank of a matrix and the singular values around the cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NumericRank {
    /// Number of singular values above `tolerance`.
    pub rank: usize,
    /// Largest singular value.
    pub sigma_max: Real,
    /// The cut: $\max(m, n)\,\varepsilon\,\sigma_{max}$ (the LAPACK / NumPy
    /// default).
    pub tolerance: Real,
    /// Smallest singular value kept (`None` if the rank is 0).
    pub smallest_kept: Option<Real>,
    /// Largest singular value dropped (`None` if the rank is full).
    pub largest_dropped: Option<Real>,
}

/// Why the numerical rank could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RankError {
    /// The SVD did not converge.
    #[error(
        "the singular value decomposition of the {rows} x {cols} compatibility matrix did not converge"
    )]
    NoConvergence {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
}

/// Numerical rank by the singular values (faer dense SVD), tolerance
/// $\max(m, n)\,\varepsilon\,\sigma_{max}$.
pub fn numeric_rank(c: &Mat<Real>) -> Result<NumericRank, RankError> {
    let (m, n) = (c.nrows(), c.ncols());
    if m == 0 || n == 0 {
        return Ok(NumericRank {
            rank: 0,
            sigma_max: 0.0,
            tolerance: 0.0,
            smallest_kept: None,
            largest_dropped: None,
        });
    }
    let s = c
        .singular_values()
        .map_err(|_| RankError::NoConvergence { rows: m, cols: n })?;
    let sigma_max = s[0];
    let tolerance = m.max(n) as Real * Real::EPSILON * sigma_max;
    let rank = s.iter().filter(|&&x| x > tolerance).count();
    Ok(NumericRank {
        rank,
        sigma_max,
        tolerance,
        smallest_kept: rank.checked_sub(1).map(|k| s[k]),
        largest_dropped: s.get(rank).copied(),
    })
}
