//! Assembly on a fixed pattern: blocks for a superset of the contacts (a
//! neighbour list), so the sparsity of $K_{ff}$ stays the same while
//! contacts open and close. Its symbolic factorization can then be reused,
//! and filling the values needs no sort. For the implicit viscous step,
//! which assembles $D/dt + K$ many times between two neighbour-list
//! builds.

use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};

use super::block::contact_block;
use super::dof::{Component, DofMap};
use super::{StiffnessError, StiffnessParams};
use crate::law::{ContactLaw, Friction};
use crate::math::Real;
use crate::network::{Body, NetContact};

const COMP: [Component; 3] = [Component::Ux, Component::Uy, Component::Theta];

/// The pattern of $K_{ff}$ plus its diagonal for a set of candidate pairs.
#[derive(Clone, Debug)]
pub struct FixedPattern {
    dofs: DofMap,
    frictional: bool,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    /// Each candidate pair's key ([`key`]) and the offset of its entries
    /// in the value list, sorted by key.
    slots: Vec<(u64, usize)>,
    /// The local entries of a block against a mobile and a floor disk j.
    locals_mobile: Vec<(usize, usize)>,
    locals_floor: Vec<(usize, usize)>,
    /// Offset of the diagonal entries.
    diag: usize,
    n_values: usize,
}

/// A pair as one sortable number: i, then j (floor disks after mobile).
fn key(i: u32, j: Body) -> u64 {
    let j = match j {
        Body::Mobile(j) => u64::from(j),
        Body::Floor(j) => (1 << 31) + u64::from(j),
    };
    (u64::from(i) << 32) | j
}

/// The local entries (p, q) of a contact block that land in $K_{ff}$: the
/// dofs of i and, for a mobile j, of j.
fn locals(frictional: bool, mobile_j: bool) -> Vec<(usize, usize)> {
    let own: &[usize] = if frictional { &[0, 1, 2] } else { &[0, 1] };
    let mut idx: Vec<usize> = own.to_vec();
    if mobile_j {
        idx.extend(own.iter().map(|p| p + 3));
    }
    let mut out = Vec::with_capacity(idx.len() * idx.len());
    for &p in &idx {
        for &q in &idx {
            out.push((p, q));
        }
    }
    out
}

impl FixedPattern {
    /// The pattern of every block of `pairs` (mobile disk, other disk),
    /// on the dofs of `dofs` (no rattler: every mobile disk has dofs), and
    /// the diagonal.
    pub fn new(dofs: DofMap, pairs: &[(u32, Body)]) -> Result<Self, StiffnessError> {
        let frictional = dofs.has_rotation();
        let n = dofs.n_dof();
        if n != dofs.n_mobile() * dofs.per_disk() {
            // the slots assume every mobile disk has its dofs
            return Err(StiffnessError::NoDofs {
                n_mobile: dofs.n_mobile(),
            });
        }
        let dof = |i: u32, p: usize| dofs.dof(i, COMP[p % 3]);
        let mut idx: Vec<Pair<usize, usize>> = Vec::new();
        let mut slots = Vec::with_capacity(pairs.len());
        for &(i, j) in pairs {
            let jm = match j {
                Body::Mobile(j) => Some(j),
                Body::Floor(_) => None,
            };
            slots.push((key(i, j), idx.len()));
            for (p, q) in locals(frictional, jm.is_some()) {
                let who = |r: usize| if r < 3 { Some(i) } else { jm };
                let (Some(a), Some(b)) = (who(p), who(q)) else {
                    continue;
                };
                if let (Some(row), Some(col)) = (dof(a, p), dof(b, q)) {
                    idx.push(Pair::new(row, col));
                }
            }
        }
        // a pair listed twice keeps its first slot (the second stays zero)
        slots.sort_by_key(|e| e.0);
        slots.dedup_by_key(|e| e.0);
        let diag = idx.len();
        idx.extend((0..n).map(|q| Pair::new(q, q)));
        let n_values = idx.len();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &idx)
            .map_err(StiffnessError::Sparse)?;
        Ok(Self {
            dofs,
            frictional,
            symbolic,
            argsort,
            slots,
            locals_mobile: locals(frictional, true),
            locals_floor: locals(frictional, false),
            diag,
            n_values,
        })
    }

    /// Numbering of the dofs.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// $K_{ff} + \mathrm{diag}(d)$ of `contacts` on this pattern: the
    /// element blocks of [`contact_block`] at the slots of their pairs,
    /// with `law` and `params` as in [`super::assemble`]. `None` if a
    /// contact is not among the candidate pairs (the neighbour list is
    /// stale).
    pub fn fill(
        &self,
        contacts: &[NetContact],
        law: &ContactLaw,
        friction: Friction,
        params: &StiffnessParams,
        d: &[Real],
    ) -> Option<SparseColMat<usize, Real>> {
        let k_t = params.k_t(friction, law.k_n, law.k_t);
        let use_s = self.frictional && friction == Friction::Frictional;
        let mut vals = vec![0.0; self.n_values];
        for c in contacts {
            let k = key(c.i, c.j);
            let at = self.slots[self.slots.binary_search_by_key(&k, |e| e.0).ok()?].1;
            let s = if use_s { c.s } else { 0.0 };
            let block = contact_block(&c.geom, s, law.k_n, k_t, params.prestress);
            let jm = matches!(c.j, Body::Mobile(_));
            let locals = if jm {
                &self.locals_mobile
            } else {
                &self.locals_floor
            };
            for (k, &(p, q)) in locals.iter().enumerate() {
                vals[at + k] += block[p][q];
            }
        }
        for (q, v) in d.iter().enumerate().take(self.dofs.n_dof()) {
            vals[self.diag + q] += v;
        }
        SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, &vals).ok()
    }
}
