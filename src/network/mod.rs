//! Contact network of a settled pile.
//!
//! Reads a [`Pile`]; produces a [`ContactNetwork`] with one [`NetContact`]
//! per touching pair ($\delta > 0$), recomputed from the disk positions (the
//! tangential spring $s$ is taken from the pile file where the file has the
//! contact, else 0), split into mobile-mobile and mobile-floor, and the
//! rattlers: mobile disks that carry no stiffness, removed iteratively.
//! Entry point: [`ContactNetwork::from_pile`]. Next stages: the stiffness
//! assembly and the counting report.

use std::collections::HashMap;

use crate::geometry::{CellList, ContactGeometry, contact_geometry};
use crate::law::Friction;
use crate::math::{Real, Vec2};
use crate::pile::Pile;

/// The other end of a contact: a mobile disk or a floor disk, by index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Body {
    /// Index into `pile.mobile`.
    Mobile(u32),
    /// Index into `pile.floor`.
    Floor(u32),
}

/// One contact of the network: mobile disk `i` touches `j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetContact {
    /// Mobile disk index (for mobile-mobile contacts, i < j).
    pub i: u32,
    /// The other disk.
    pub j: Body,
    /// Frame of the contact, $n$ from j to i.
    pub geom: ContactGeometry,
    /// Tangential spring $s$ (sigma0); the static tangential force is
    /// $f_t = -k_t s$ along $t$.
    pub s: Real,
}

/// Which rattler rule to apply: the degrees of freedom a disk has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RattlerRule {
    /// 2 degrees of freedom per disk, 1 constraint per contact.
    Frictionless,
    /// 3 degrees of freedom per disk, 2 constraints per contact.
    Frictional,
}

impl From<Friction> for RattlerRule {
    fn from(f: Friction) -> Self {
        match f {
            Friction::Frictionless => RattlerRule::Frictionless,
            Friction::Frictional => RattlerRule::Frictional,
        }
    }
}

/// Why a pile has no usable contact network.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NetworkError {
    /// Two disks overlap by more than half the smaller radius: not a pile
    /// of elastic disks in the linear regime.
    #[error(
        "impossible overlap between mobile disk {i} and {j:?}: delta = {delta} is more than half \
         the smaller radius; the pile is not a settled pile of these disks"
    )]
    ImpossibleOverlap {
        /// Mobile disk.
        i: u32,
        /// The other disk.
        j: Body,
        /// The overlap.
        delta: Real,
    },
    /// Two disk centres coincide.
    #[error("mobile disk {i} and {j:?} have the same centre")]
    Coincident {
        /// Mobile disk.
        i: u32,
        /// The other disk.
        j: Body,
    },
}

/// The contact network of a pile and its rattlers.
#[derive(Clone, Debug)]
pub struct ContactNetwork {
    /// Strip width L (sigma0).
    pub width: Real,
    /// Number of mobile disks N.
    pub n_mobile: usize,
    /// Number of floor disks (= L for the paper's floor).
    pub n_floor: usize,
    /// Every touching pair, sorted by (i, j).
    pub contacts: Vec<NetContact>,
    /// `rattler[i]`: mobile disk i carries no stiffness and is left out.
    pub rattler: Vec<bool>,
    /// The rule the rattlers were found with.
    pub rule: RattlerRule,
}

/// Largest overlap accepted, as a fraction of the smaller radius.
pub const MAX_OVERLAP_FRACTION: Real = 0.5;

impl ContactNetwork {
    /// Contacts of `pile` recomputed from its geometry (overlap > 0), springs
    /// from the file, rattlers found with `rule` (see [`find_rattlers`]).
    pub fn from_pile(pile: &Pile, rule: RattlerRule) -> Result<Self, NetworkError> {
        let n = pile.mobile.len();
        let pos: Vec<Vec2> = pile
            .mobile
            .iter()
            .chain(&pile.floor)
            .map(|d| d.center())
            .collect();
        let radius: Vec<Real> = pile
            .mobile
            .iter()
            .chain(&pile.floor)
            .map(|d| d.radius)
            .collect();
        let mut pairs = Vec::new();
        CellList::new().pairs(&pos, &radius, pile.width, 0.0, n, &mut pairs);
        // Springs keyed by (i, j) with i < j for mobile pairs. A pair stored
        // the other way round has the opposite spring: t flips with n, so s
        // (measured along t) flips too.
        let springs: HashMap<(u32, Body), Real> = pile
            .contacts
            .iter()
            .map(|c| match (c.floor, c.i < c.j) {
                (true, _) => ((c.i, Body::Floor(c.j)), c.s),
                (false, true) => ((c.i, Body::Mobile(c.j)), c.s),
                (false, false) => ((c.j, Body::Mobile(c.i)), -c.s),
            })
            .collect();
        let mut contacts = Vec::with_capacity(pairs.len());
        for &(a, b) in &pairs {
            let (ai, bi) = (a as usize, b as usize);
            let j = if bi < n {
                Body::Mobile(b)
            } else {
                Body::Floor(b - n as u32)
            };
            let geom = contact_geometry(pos[ai], radius[ai], pos[bi], radius[bi], pile.width)
                .ok_or(NetworkError::Coincident { i: a, j })?;
            if geom.delta <= 0.0 {
                continue;
            }
            if geom.delta > MAX_OVERLAP_FRACTION * radius[ai].min(radius[bi]) {
                return Err(NetworkError::ImpossibleOverlap {
                    i: a,
                    j,
                    delta: geom.delta,
                });
            }
            let s = springs.get(&(a, j)).copied().unwrap_or(0.0);
            contacts.push(NetContact { i: a, j, geom, s });
        }
        let rattler = find_rattlers(n, &contacts, rule);
        Ok(Self {
            width: pile.width,
            n_mobile: n,
            n_floor: pile.floor.len(),
            contacts,
            rattler,
            rule,
        })
    }

    /// Mobile-mobile and mobile-floor contact counts $(N_{mm}, N_{mf})$, all
    /// contacts (rattlers included).
    pub fn counts(&self) -> (usize, usize) {
        let n_mf = self
            .contacts
            .iter()
            .filter(|c| matches!(c.j, Body::Floor(_)))
            .count();
        (self.contacts.len() - n_mf, n_mf)
    }

    /// Indices of the rattlers, ascending.
    pub fn rattler_ids(&self) -> Vec<u32> {
        (0..self.n_mobile as u32)
            .filter(|&i| self.rattler[i as usize])
            .collect()
    }

    /// Contacts between non-rattlers (and the floor): the ones that carry
    /// stiffness.
    pub fn active_contacts(&self) -> impl Iterator<Item = &NetContact> {
        self.contacts.iter().filter(|c| {
            !self.rattler[c.i as usize]
                && match c.j {
                    Body::Mobile(j) => !self.rattler[j as usize],
                    Body::Floor(_) => true,
                }
        })
    }
}

/// Rattlers, removed iteratively until every remaining mobile disk is held.
///
/// A disk is held when its contacts with non-rattlers and the floor can fix
/// it: at least 2 contacts (one contact leaves a frictionless disk free to
/// slide along $t$, and a frictional disk free to roll about the contact
/// point: 2 constraints for 3 degrees of freedom), and, for frictionless
/// disks, contact normals that are not all parallel (two antiparallel
/// contacts leave the perpendicular direction free). Removing a rattler can
/// make a neighbour a rattler, so the rule is applied until nothing changes.
/// This is a local rule; a floppy cluster of several disks is found by the
/// rank of the counting report, not here.
pub fn find_rattlers(n: usize, contacts: &[NetContact], rule: RattlerRule) -> Vec<bool> {
    let mut rattler = vec![false; n];
    let mut touching: Vec<Vec<(usize, Vec2)>> = vec![Vec::new(); n];
    for (k, c) in contacts.iter().enumerate() {
        touching[c.i as usize].push((k, c.geom.n));
        if let Body::Mobile(j) = c.j {
            touching[j as usize].push((k, -c.geom.n));
        }
    }
    let other_alive = |k: usize, me: usize, rattler: &[bool]| -> bool {
        let c = &contacts[k];
        let o = match c.j {
            Body::Floor(_) => return true,
            Body::Mobile(j) => j as usize,
        };
        let o = if o == me { c.i as usize } else { o };
        !rattler[o]
    };
    loop {
        let mut changed = false;
        for i in 0..n {
            if rattler[i] {
                continue;
            }
            let normals: Vec<Vec2> = touching[i]
                .iter()
                .filter(|(k, _)| other_alive(*k, i, &rattler))
                .map(|&(_, nv)| nv)
                .collect();
            let held = normals.len() >= 2
                && match rule {
                    RattlerRule::Frictional => true,
                    RattlerRule::Frictionless => {
                        let a = normals[0];
                        normals.iter().any(|b| (a.x * b.y - a.y * b.x).abs() > 1e-9)
                    }
                };
            if !held {
                rattler[i] = true;
                changed = true;
            }
        }
        if !changed {
            return rattler;
        }
    }
}
