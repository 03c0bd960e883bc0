//! Coordination numbers: N, N_mm, N_mf, z, z' and z in the bulk.

use std::collections::BTreeMap;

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
    /// bulk); see [`BULK_DEPTH`] and [`surface_depths`].
    pub z_bulk: Real,
    /// Bulk disks.
    pub n_bulk: usize,
    /// Contacts of each mobile disk (from the geometry, rattlers included).
    pub degree: Vec<usize>,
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
    // Disk tops, with periodic copies covering [-2, L + 2).
    let mut tops: Vec<(Real, Real)> = Vec::with_capacity(pile.mobile.len() + 16);
    for d in &pile.mobile {
        let x = wrap_x(d.x, width);
        for shift in [-width, 0.0, width] {
            let xs = x + shift;
            if (-2.0..width + 2.0).contains(&xs) {
                tops.push((xs, d.y + d.radius));
            }
        }
    }
    // h is piecewise constant between the breakpoints x_j -+ 1/2; sweep
    // them in order with a multiset of the tops in the window.
    let mut events: Vec<(Real, bool, Real)> = Vec::with_capacity(2 * tops.len());
    for &(x, top) in &tops {
        events.push((x - 0.5, true, top));
        events.push((x + 0.5, false, top));
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    let mut active: BTreeMap<u64, usize> = BTreeMap::new(); // top bits -> count (tops > 0)
    let mut seg_start = vec![Real::NEG_INFINITY];
    let mut seg_h = vec![0.0];
    for &(x, enter, top) in &events {
        let key = top.max(0.0).to_bits();
        if enter {
            *active.entry(key).or_default() += 1;
        } else if let Some(c) = active.get_mut(&key) {
            *c -= 1;
            if *c == 0 {
                active.remove(&key);
            }
        }
        let h = active
            .keys()
            .next_back()
            .map_or(0.0, |&k| Real::from_bits(k));
        if x == *seg_start.last().expect("non-empty") {
            *seg_h.last_mut().expect("non-empty") = h;
        } else {
            seg_start.push(x);
            seg_h.push(h);
        }
    }
    // Range minimum over the segments meeting (x_i - 1, x_i + 1): sparse table.
    let m = seg_h.len();
    let mut table = vec![seg_h.clone()];
    let mut span = 1;
    while 2 * span <= m {
        let prev = table.last().expect("non-empty");
        let next: Vec<Real> = (0..=m - 2 * span)
            .map(|k| prev[k].min(prev[k + span]))
            .collect();
        table.push(next);
        span *= 2;
    }
    let range_min = |lo: usize, hi: usize| -> Real {
        let level = (usize::BITS - 1 - (hi - lo + 1).leading_zeros()) as usize;
        table[level][lo].min(table[level][hi + 1 - (1 << level)])
    };
    // segment k covers [seg_start[k], seg_start[k + 1])
    let segment_of = |x: Real| seg_start.partition_point(|&s| s <= x).saturating_sub(1);
    pile.mobile
        .iter()
        .map(|d| {
            let x = wrap_x(d.x, width);
            let lo = segment_of(x - 1.0);
            // the last segment starting strictly before x + 1
            let hi = seg_start
                .partition_point(|&s| s < x + 1.0)
                .saturating_sub(1)
                .max(lo);
            range_min(lo, hi) - d.y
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
        degree,
        bulk,
        rattlers,
        z_active: if n_active > 0 {
            (2 * a_mm + a_mf) as Real / n_active as Real
        } else {
            Real::NAN
        },
    }
}
