//! Coordination numbers: N, N_mm, N_mf, z, z' and z in the bulk.

use crate::math::{Real, min_image, wrap_x};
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
    /// bulk); see [`BULK_DEPTH`] and [`surface_depths`].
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

/// Depth of each mobile disk below the free surface (sigma0).
///
/// The surface over $x$ is $h(x) = \max\{y_j + R_j : |x_j - x| \le
/// \sigma_0/2\}$, the top of the highest disk whose centre lies in the
/// sigma0-wide column centred at $x$ (periodic); the depth of disk i is
/// $\min_{|x - x_i| \le \sigma_0} h(x) - y_i$, so a disk beside a dip of
/// the surface is not called deep. The definition moves with the pile, so
/// shifting the pile in x changes no depth.
pub fn surface_depths(pile: &Pile) -> Vec<Real> {
    let width = pile.width;
    let columns = (width.floor() as usize).max(1);
    let col_width = width / columns as Real;
    let col = |x: Real| ((wrap_x(x, width) / col_width) as usize).min(columns - 1);
    let mut in_col: Vec<Vec<usize>> = vec![Vec::new(); columns];
    for (j, d) in pile.mobile.iter().enumerate() {
        in_col[col(d.x)].push(j);
    }
    // columns within 1.5 sigma0 of a disk: |dk| <= ceil(1.5 / col_width) + 1
    let reach = ((1.5 / col_width).ceil() as isize + 1).min(columns as isize / 2);
    let mut near: Vec<(Real, Real)> = Vec::new();
    let mut breaks: Vec<Real> = Vec::new();
    pile.mobile
        .iter()
        .map(|d| {
            near.clear();
            let k = col(d.x) as isize;
            let mut ks: Vec<usize> = (-reach..=reach)
                .map(|dk| (k + dk).rem_euclid(columns as isize) as usize)
                .collect();
            ks.sort_unstable();
            ks.dedup();
            for kk in ks {
                for &j in &in_col[kk] {
                    let o = &pile.mobile[j];
                    let (dx, _) = min_image(o.x - d.x, width);
                    if dx.abs() <= 1.5 {
                        near.push((dx, o.y + o.radius));
                    }
                }
            }
            breaks.clear();
            breaks.extend([-1.0, 1.0]);
            for &(dx, _) in &near {
                for b in [dx - 0.5, dx + 0.5] {
                    if b > -1.0 && b < 1.0 {
                        breaks.push(b);
                    }
                }
            }
            breaks.sort_by(Real::total_cmp);
            let h = |x: Real| {
                near.iter()
                    .filter(|(dx, _)| (dx - x).abs() <= 0.5)
                    .map(|&(_, top)| top)
                    .fold(0.0, Real::max)
            };
            let mut lowest = Real::INFINITY;
            for w in breaks.windows(2) {
                lowest = lowest.min(h(0.5 * (w[0] + w[1])));
            }
            for &b in &breaks {
                lowest = lowest.min(h(b));
            }
            lowest - d.y
        })
        .collect()
}

/// Coordination of `pile` with the contacts and rattlers of `net`.
///
/// Bulk: $y_i > 2\sigma_0$ above the floor line (y = 0, the floor disk
/// centres) and more than $2\sigma_0$ below the free surface
/// ([`surface_depths`]).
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
    let depth = surface_depths(pile);
    let bulk: Vec<bool> = pile
        .mobile
        .iter()
        .zip(&depth)
        .map(|(d, &h)| d.y > BULK_DEPTH && h > BULK_DEPTH)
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
