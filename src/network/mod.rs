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

use crate::geometry::ContactGeometry;
use crate::law::Friction;
use crate::math::{Real, Vec2};
use crate::pile::{Pile, touching_pairs};

/// The other end of a contact: a mobile disk or a floor disk, by index.
pub use crate::pile::Body;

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
    /// Two disks overlap by more than the smaller radius
    /// ([`MAX_OVERLAP_FRACTION`]): not a pile of elastic disks.
    #[error(
        "impossible overlap between mobile disk {i} and {j:?}: delta = {delta} is more than \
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
    /// The pile fails the one validation every reader runs
    /// ([`crate::pile::check`]): a pile built in code gets the same
    /// refusal as a file.
    #[error("the pile is not valid: {0}")]
    Pile(#[from] crate::pile::PileError),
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

/// Largest overlap accepted, as a fraction of the smaller radius: the
/// limit of every pile reader ([`crate::pile::MAX_OVERLAP_FRACTION`]).
pub use crate::pile::MAX_OVERLAP_FRACTION;

impl ContactNetwork {
    /// Contacts of `pile` recomputed from its geometry (overlap > 0), springs
    /// from the file, rattlers found with `rule` (see [`find_rattlers`]).
    pub fn from_pile(pile: &Pile, rule: RattlerRule) -> Result<Self, NetworkError> {
        // NOTE: the readers have run it on a pile from a file; a pile built
        // in code (or edited after reading) has not, and every analysis
        // starts here
        crate::pile::check(
            pile,
            &crate::pile::CheckOptions::default(),
            &crate::pile::FieldNames,
        )?;
        Self::from_pile_unchecked(pile, rule)
    }

    /// [`ContactNetwork::from_pile`] without the validation of the pile:
    /// for geometries the readers refuse on purpose (fixed walls appended
    /// to the floor list, a floor with a gap), analysed as they are. The
    /// caller answers for the pile: NaN or negative radii, say, are not
    /// caught here.
    pub fn from_pile_unchecked(pile: &Pile, rule: RattlerRule) -> Result<Self, NetworkError> {
        let n = pile.mobile.len();
        let touching = touching_pairs(pile).map_err(|(a, j)| match a {
            Body::Mobile(i) => NetworkError::Coincident { i, j },
            Body::Floor(_) => NetworkError::Coincident { i: 0, j },
        })?;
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
        let mut contacts = Vec::with_capacity(touching.len());
        for t in touching {
            let ri = pile.mobile[t.i as usize].radius;
            let rj = pile.disk(t.j).radius;
            if t.geom.delta > MAX_OVERLAP_FRACTION * ri.min(rj) {
                return Err(NetworkError::ImpossibleOverlap {
                    i: t.i,
                    j: t.j,
                    delta: t.geom.delta,
                });
            }
            let s = springs.get(&(t.i, t.j)).copied().unwrap_or(0.0);
            contacts.push(NetContact {
                i: t.i,
                j: t.j,
                geom: t.geom,
                s,
            });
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
/// A disk is held when its contacts with non-rattlers and the floor can
/// carry its weight: there are contact forces, compressive in the normal
/// direction ($f_n \ge 0$), that balance gravity $-m g \hat y$.
///
/// - Frictionless (forces along $n$ only): $\hat y$ lies in the cone of the
///   contact normals (pointing into the disk). This is the gravity-aware
///   form of "contacts not all on one side": normals that positively span
///   the plane can balance any load, and a disk resting on two lower
///   neighbours (all contacts below it) is held too.
/// - Frictional (the tangential spring has no slip threshold, PHYSICS.md
///   § Contact law, so $f_t$ is unbounded in both signs): force and torque
///   balance, $\sum_c (f_{n,c} n_c + f_{t,c} t_c) = \hat y$ and
///   $\sum_c a_c f_{t,c} = 0$ with every $f_{n,c} \ge 0$. Three generic
///   contacts always suffice; two suffice unless both contact forces and the
///   weight are confined to one side (in wrench space) of the plane the two
///   tangential forces span; one suffices only when it is straight below
///   (an inverted pendulum: held, but with a floppy rolling mode that the
///   rank of the counting report then finds).
///
/// Removing a rattler can make a neighbour a rattler, so the rule is applied
/// until nothing changes. This is a local rule; a floppy cluster of several
/// disks is found by the rank of the counting report, not here.
///
/// NOTE: why force balance and not a contact count: a frictional disk with
/// two contacts has 4 constraints on 3 degrees of freedom and is held by
/// any count; a frictionless disk with two lower contacts has 2 on 2 and is
/// the isostatic building block of a pile under gravity, but its contacts
/// are all on one side. Asking whether the weight can be carried decides
/// both the way a settled pile does, and it does not depend on a tolerance
/// except for exactly degenerate geometry ([`HELD_TOLERANCE`]).
///
/// # Panics
/// If a contact names a mobile disk at or beyond `n` (the contacts of a
/// [`ContactNetwork`] of `n` mobile disks never do).
pub fn find_rattlers(n: usize, contacts: &[NetContact], rule: RattlerRule) -> Vec<bool> {
    let mut rattler = vec![false; n];
    // (contact index, normal into the disk, arm of the disk)
    let mut touching: Vec<Vec<(usize, Vec2, Real)>> = vec![Vec::new(); n];
    for (k, c) in contacts.iter().enumerate() {
        touching[c.i as usize].push((k, c.geom.n, c.geom.arm_i));
        if let Body::Mobile(j) = c.j {
            touching[j as usize].push((k, -c.geom.n, c.geom.arm_j));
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
    let mut held_contacts: Vec<(Vec2, Real)> = Vec::new();
    loop {
        let mut changed = false;
        for i in 0..n {
            if rattler[i] {
                continue;
            }
            held_contacts.clear();
            held_contacts.extend(
                touching[i]
                    .iter()
                    .filter(|(k, _, _)| other_alive(*k, i, &rattler))
                    .map(|&(_, nv, a)| (nv, a)),
            );
            let held = match rule {
                RattlerRule::Frictionless => weight_in_cone_2d(held_contacts.iter().map(|c| c.0)),
                RattlerRule::Frictional => carries_weight_frictional(&held_contacts),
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

/// Tolerance of the force-balance tests of [`find_rattlers`], on unit
/// vectors: a normal within about $10^{-9}$ rad of the boundary of a cone
/// counts as inside.
pub const HELD_TOLERANCE: Real = 1e-9;

fn cross(a: Vec2, b: Vec2) -> Real {
    a.x * b.y - a.y * b.x
}

/// Whether $b$ lies in the cone of the 2D vectors `gen` (Caratheodory: one
/// generator or a pair suffices in 2D).
fn in_cone_2d(b: Vec2, gens: &[Vec2]) -> bool {
    let b = b / b.norm();
    let unit: Vec<Vec2> = gens
        .iter()
        .filter(|g| g.norm() > 1e-14)
        .map(|g| g / g.norm())
        .collect();
    if unit
        .iter()
        .any(|g| g.dot(&b) > 0.0 && cross(*g, b).abs() <= HELD_TOLERANCE)
    {
        return true;
    }
    for (p, &ga) in unit.iter().enumerate() {
        for &gb in &unit[p + 1..] {
            let det = cross(ga, gb);
            if det.abs() <= HELD_TOLERANCE {
                continue;
            }
            // b = alpha ga + beta gb
            let alpha = cross(b, gb) / det;
            let beta = cross(ga, b) / det;
            if alpha >= -HELD_TOLERANCE && beta >= -HELD_TOLERANCE {
                return true;
            }
        }
    }
    false
}

fn weight_in_cone_2d(normals: impl Iterator<Item = Vec2>) -> bool {
    let gens: Vec<Vec2> = normals.collect();
    in_cone_2d(Vec2::new(0.0, 1.0), &gens)
}

/// Frictional force balance of one disk: is $(0, 1, 0)$ in
/// $\mathrm{cone}\{(n_c, 0)\} + \mathrm{span}\{(t_c, -a_c)\}$ (coordinates
/// force x, force y, torque)? Project out the span of the tangential
/// wrenches and test the cone in what is left.
fn carries_weight_frictional(contacts: &[(Vec2, Real)]) -> bool {
    type V3 = nalgebra::Vector3<Real>;
    if contacts.is_empty() {
        return false;
    }
    // Orthonormal basis of the span of the tangential wrenches (Gram-Schmidt).
    let mut basis: Vec<V3> = Vec::new();
    for &(nv, a) in contacts {
        let mut v = V3::new(-nv.y, nv.x, -a);
        let scale = v.norm();
        for q in &basis {
            v -= q * q.dot(&v);
        }
        if v.norm() > 1e-9 * scale && basis.len() < 3 {
            basis.push(v / v.norm());
        }
    }
    let project = |v: V3| -> V3 {
        let mut v = v;
        for q in &basis {
            v -= q * q.dot(&v);
        }
        v
    };
    let b = project(V3::new(0.0, 1.0, 0.0));
    match basis.len() {
        3 => true,
        2 => {
            // the complement is a line along q: need a ray on b's side
            let q = basis[0].cross(&basis[1]);
            let qb = q.dot(&b);
            if qb.abs() <= HELD_TOLERANCE {
                return true;
            }
            contacts
                .iter()
                .any(|&(nv, _)| q.dot(&V3::new(nv.x, nv.y, 0.0)) * qb.signum() > HELD_TOLERANCE)
        }
        _ => {
            // one tangential wrench: the complement is a plane; work in a basis of it
            let l = basis[0];
            let e1 = if l.x.abs() < 0.9 { V3::x() } else { V3::y() };
            let u = (e1 - l * l.dot(&e1)).normalize();
            let w = l.cross(&u);
            let to2 = |v: V3| Vec2::new(u.dot(&v), w.dot(&v));
            let gens: Vec<Vec2> = contacts
                .iter()
                .map(|&(nv, _)| to2(project(V3::new(nv.x, nv.y, 0.0))))
                .collect();
            let b2 = to2(b);
            if b2.norm() <= HELD_TOLERANCE {
                return true;
            }
            in_cone_2d(b2, &gens)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(i: u32, j: Body, n: Vec2) -> NetContact {
        let n = n / n.norm();
        let geom = ContactGeometry {
            n,
            t: Vec2::new(-n.y, n.x),
            l: 1.0,
            delta: 0.0,
            arm_i: 0.5,
            arm_j: 0.5,
            image: 0,
        };
        NetContact { i, j, geom, s: 0.0 }
    }

    #[test]
    fn a_disk_on_two_lower_neighbours_is_held_either_way() {
        let c = [
            contact(0, Body::Floor(0), Vec2::new(0.5, 0.8)),
            contact(0, Body::Floor(1), Vec2::new(-0.5, 0.8)),
        ];
        assert_eq!(find_rattlers(1, &c, RattlerRule::Frictionless), vec![false]);
        assert_eq!(find_rattlers(1, &c, RattlerRule::Frictional), vec![false]);
    }

    #[test]
    fn contacts_above_only_do_not_hold_a_frictionless_disk() {
        let c = [
            contact(0, Body::Floor(0), Vec2::new(0.5, -0.8)),
            contact(0, Body::Floor(1), Vec2::new(-0.5, -0.8)),
        ];
        assert_eq!(find_rattlers(1, &c, RattlerRule::Frictionless), vec![true]);
    }

    #[test]
    fn one_contact_holds_only_when_straight_below_and_frictional() {
        let below = [contact(0, Body::Floor(0), Vec2::new(0.0, 1.0))];
        let tilted = [contact(0, Body::Floor(0), Vec2::new(0.1, 1.0))];
        assert_eq!(
            find_rattlers(1, &below, RattlerRule::Frictional),
            vec![false]
        );
        assert_eq!(
            find_rattlers(1, &tilted, RattlerRule::Frictional),
            vec![true]
        );
        assert_eq!(
            find_rattlers(1, &tilted, RattlerRule::Frictionless),
            vec![true]
        );
        assert_eq!(find_rattlers(1, &[], RattlerRule::Frictional), vec![true]);
    }

    #[test]
    fn removal_is_iterative() {
        // disk 1 rests on disk 0 alone (tilted: a rattler), disk 0 on two floor disks;
        // disk 2 rests only on disk 1, so it goes once disk 1 has gone.
        let c = [
            contact(0, Body::Floor(0), Vec2::new(0.5, 0.8)),
            contact(0, Body::Floor(1), Vec2::new(-0.5, 0.8)),
            contact(0, Body::Mobile(1), Vec2::new(-0.2, -1.0)),
            contact(1, Body::Mobile(2), Vec2::new(0.0, -1.0)),
        ];
        assert_eq!(
            find_rattlers(3, &c, RattlerRule::Frictionless),
            vec![false, true, true]
        );
    }
}
