//! Coordination numbers: N, N_mm, N_mf, z, z' and z in the bulk.

use crate::math::{Real, wrap_x};
use crate::network::{Body, ContactNetwork};
use crate::pile::Pile;

/// A disk is in the bulk when its centre is more than this far (sigma0)
/// from the floor line and from the free surface (issue 4).
pub const BULK_DEPTH: Real = 2.0;

/// Coordination of a pile (PHYSICS.md § Reports). Every mobile disk and
/// every contact counts here, rattlers included, as in the paper.
#[derive(Clone, Debug, PartialEq)]
pub struct Coordination {
    /// Mobile disks N.
    pub n: usize,
    /// Mobile-mobile contacts.
    pub n_mm: usize,
    /// Mobile-floor contacts.
    pub n_mf: usize,
    /// $z = (2 N_{mm} + N_{mf}) / N$.
    pub z: Real,
    /// $z' = 2 (N_{mm} + N_{mf}) / N$ (a floor contact counted twice, as a
    /// constraint on one disk).
    pub z_prime: Real,
    /// Mean number of contacts of a bulk disk (`NaN` if the pile has no
    /// bulk); see [`BULK_DEPTH`] and [`surface_heights`].
    pub z_bulk: Real,
    /// Bulk disks.
    pub n_bulk: usize,
    /// `bulk[i]`: disk i is in the bulk.
    pub bulk: Vec<bool>,
    /// Rattlers, ascending.
    pub rattlers: Vec<u32>,
    /// $z$ of the non-rattlers and their contacts, $(2 N_{mm}' + N_{mf}') /
    /// (N - N_{rattlers})$: the figure to compare with 4 (frictionless) and
    /// 3 (frictional) isostaticity.
    pub z_active: Real,
}

/// Height of the free surface over each sigma0-wide column of the strip:
/// the top ($y + R$) of the highest mobile disk whose centre lies in the
/// column (the floor line 0 for an empty column).
pub fn surface_heights(pile: &Pile) -> Vec<Real> {
    let columns = (pile.width.round() as usize).max(1);
    let mut h = vec![0.0; columns];
    for d in &pile.mobile {
        let k = column(d.x, pile.width, columns);
        h[k] = Real::max(h[k], d.y + d.radius);
    }
    h
}

fn column(x: Real, width: Real, columns: usize) -> usize {
    ((wrap_x(x, width) / width * columns as Real) as usize).min(columns - 1)
}

/// Coordination of `pile` with the contacts and rattlers of `net`.
///
/// Bulk: $y_i > 2\sigma_0$ above the floor line and
/// $h_i - y_i > 2\sigma_0$ below the surface, where $h_i$ is the lowest of
/// the [`surface_heights`] of the disk's column and its two neighbours (so
/// a disk beside a dip of the surface is not called bulk).
pub fn coordination(pile: &Pile, net: &ContactNetwork) -> Coordination {
    let n = net.n_mobile;
    let (n_mm, n_mf) = net.counts();
    let mut degree = vec![0usize; n];
    for c in &net.contacts {
        degree[c.i as usize] += 1;
        if let Body::Mobile(j) = c.j {
            degree[j as usize] += 1;
        }
    }
    let h = surface_heights(pile);
    let cols = h.len();
    let bulk: Vec<bool> = pile
        .mobile
        .iter()
        .map(|d| {
            let k = column(d.x, pile.width, cols);
            let top = [h[(k + cols - 1) % cols], h[k], h[(k + 1) % cols]]
                .into_iter()
                .fold(Real::INFINITY, Real::min);
            d.y > BULK_DEPTH && top - d.y > BULK_DEPTH
        })
        .collect();
    let n_bulk = bulk.iter().filter(|&&b| b).count();
    let bulk_ends: usize = (0..n).filter(|&i| bulk[i]).map(|i| degree[i]).sum();
    let rattlers = net.rattler_ids();
    let (mut a_mm, mut a_mf) = (0usize, 0usize);
    for c in net.active_contacts() {
        match c.j {
            Body::Mobile(_) => a_mm += 1,
            Body::Floor(_) => a_mf += 1,
        }
    }
    let n_active = n - rattlers.len();
    let nf = n as Real;
    Coordination {
        n,
        n_mm,
        n_mf,
        z: (2 * n_mm + n_mf) as Real / nf,
        z_prime: 2.0 * (n_mm + n_mf) as Real / nf,
        z_bulk: if n_bulk > 0 {
            bulk_ends as Real / n_bulk as Real
        } else {
            Real::NAN
        },
        n_bulk,
        bulk,
        rattlers,
        z_active: if n_active > 0 {
            (2 * a_mm + a_mf) as Real / n_active as Real
        } else {
            Real::NAN
        },
    }
}
