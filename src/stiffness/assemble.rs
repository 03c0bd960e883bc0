use faer::sparse::{SparseColMat, Triplet};

use super::block::{add_geometric, material_block};
use super::dof::{Component, DofMap};
use super::{Prestress, StiffnessParams};
use crate::law::{ContactLaw, Friction};
use crate::math::Real;
use crate::network::{Body, ContactNetwork};

/// The assembled stiffness of a network.
#[derive(Clone, Debug)]
pub struct Stiffness {
    /// $K_{ff}$: free dofs by free dofs ([`DofMap::dof`] numbering),
    /// both triangles stored.
    pub ff: SparseColMat<usize, Real>,
    /// $K_{fb}$: free dofs by boundary columns ([`DofMap::boundary`]).
    pub fb: SparseColMat<usize, Real>,
    /// Numbering of the dofs.
    pub dofs: DofMap,
    /// Whether $K_{ff}$ is symmetric: always, except with tangential
    /// prestress ($f_t \ne 0$ at some contact with the geometric part on).
    pub symmetric: bool,
    /// Tangential springs on (3 dofs per disk).
    pub frictional: bool,
    /// Geometric part included.
    pub prestress: bool,
    /// Normal stiffness used (m0 g / sigma0).
    pub k_n: Real,
    /// Tangential stiffness used (0 without springs).
    pub k_t: Real,
    /// Contacts assembled (between non-rattlers and the floor).
    pub n_contacts: usize,
}

/// Why a stiffness matrix could not be assembled.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StiffnessError {
    /// Every mobile disk is a rattler: there is nothing to solve.
    #[error(
        "no degrees of freedom: all {n_mobile} mobile disks are rattlers (no disk is held by its contacts)"
    )]
    NoDofs {
        /// Number of mobile disks.
        n_mobile: usize,
    },
    /// faer could not build the matrix (index overflow or out of memory).
    #[error("building the sparse matrix: {0:?}")]
    Sparse(faer::sparse::CreationError),
    /// The contact law is not one a pile could have.
    #[error("the contact law: {0}")]
    Law(#[from] crate::law::LawError),
    /// A push of a floor disk the pile does not have.
    #[error("no floor disk {site}: the pile has {n_floor} (sites 0..{n_floor})")]
    NoFloorDisk {
        /// The floor disk asked for.
        site: u32,
        /// Number of floor disks.
        n_floor: usize,
    },
}

/// Assemble $K_{ff}$ and $K_{fb}$ from one [`contact_block`](super::contact_block) per active
/// contact of `network` (contacts with rattlers left out).
///
/// `friction` is how the pile was made and `law` its contact law; `params`
/// chooses the tangential springs and the prestress. The rattlers of
/// `network` should have been found with the rule that matches
/// [`StiffnessParams::frictional`]. Duplicate entries are summed by faer's
/// triplet constructor.
pub fn assemble(
    network: &ContactNetwork,
    law: &ContactLaw,
    friction: Friction,
    params: &StiffnessParams,
) -> Result<Stiffness, StiffnessError> {
    assemble_into(network, law, friction, params, None)
}

/// [`assemble`], and with the prestress on also the material part alone
/// of $K_{ff}$ (the rigidity matrix, whose null space is the floppy
/// modes), from the same element blocks in the same pass: $K$ is each
/// contact's material block plus its geometric part, the material matrix
/// the material blocks. `None` without prestress: $K$ is its material part.
pub fn assemble_with_material(
    network: &ContactNetwork,
    law: &ContactLaw,
    friction: Friction,
    params: &StiffnessParams,
) -> Result<(Stiffness, Option<SparseColMat<usize, Real>>), StiffnessError> {
    if params.prestress == Prestress::Off {
        return Ok((assemble(network, law, friction, params)?, None));
    }
    let mut material = Vec::new();
    let k = assemble_into(network, law, friction, params, Some(&mut material))?;
    let n = k.dofs.n_dof();
    let m = SparseColMat::try_new_from_triplets(n, n, &material).map_err(StiffnessError::Sparse)?;
    Ok((k, Some(m)))
}

/// [`assemble`], the free-free entries of the material blocks also pushed
/// to `material` when given.
fn assemble_into(
    network: &ContactNetwork,
    law: &ContactLaw,
    friction: Friction,
    params: &StiffnessParams,
    mut material: Option<&mut Vec<Triplet<usize, usize, Real>>>,
) -> Result<Stiffness, StiffnessError> {
    law.validate()?;
    let frictional = params.frictional(friction);
    let k_n = law.k_n;
    let k_t = params.k_t(friction, law.k_n, law.k_t);
    let prestress = params.prestress == Prestress::On;
    // NOTE: on a frictionless pile with `--tangential on` the springs start
    // at s = 0, whatever the file holds (it holds 0 anyway).
    let use_s = frictional && friction == Friction::Frictional;
    let per_disk = if frictional { 3 } else { 2 };
    let dofs = DofMap::new(&network.rattler, network.n_floor, per_disk);
    if dofs.n_dof() == 0 {
        return Err(StiffnessError::NoDofs {
            n_mobile: network.n_mobile,
        });
    }
    let local: &[usize] = if frictional {
        &[0, 1, 2, 3, 4, 5]
    } else {
        &[0, 1, 3, 4]
    };
    const COMP: [Component; 3] = [Component::Ux, Component::Uy, Component::Theta];
    #[derive(Clone, Copy)]
    enum Slot {
        Free(usize),
        Bound(usize),
    }
    let mut ff = Vec::new();
    let mut fb = Vec::new();
    let mut symmetric = true;
    let mut n_contacts = 0;
    for c in network.active_contacts() {
        n_contacts += 1;
        let s = if use_s { c.s } else { 0.0 };
        if prestress && frictional && s != 0.0 && k_t != 0.0 {
            symmetric = false;
        }
        let km = material_block(&c.geom, k_n, k_t);
        let mut block = km;
        if prestress {
            add_geometric(&mut block, &c.geom, k_n * c.geom.delta, -k_t * s);
        }
        let slot = |p: usize| -> Option<Slot> {
            let comp = COMP[p % 3];
            if p < 3 {
                dofs.dof(c.i, comp).map(Slot::Free)
            } else {
                match c.j {
                    Body::Mobile(j) => dofs.dof(j, comp).map(Slot::Free),
                    Body::Floor(k) => dofs.boundary(k, comp).map(Slot::Bound),
                }
            }
        };
        for &p in local {
            let Some(Slot::Free(row)) = slot(p) else {
                continue;
            };
            for &q in local {
                let (v, vm) = (block[p][q], km[p][q]);
                match slot(q) {
                    Some(Slot::Free(col)) => {
                        if v != 0.0 {
                            ff.push(Triplet::new(row, col, v));
                        }
                        if let Some(m) = material.as_deref_mut().filter(|_| vm != 0.0) {
                            m.push(Triplet::new(row, col, vm));
                        }
                    }
                    Some(Slot::Bound(col)) if v != 0.0 => fb.push(Triplet::new(row, col, v)),
                    _ => {}
                }
            }
        }
    }
    let n = dofs.n_dof();
    // Every diagonal entry is stored, an explicit zero where no contact
    // stiffens the dof (u_x of a disk held only by vertical contacts, with
    // no prestress): a shift K - sigma M then changes it like any other.
    // Only missing ones are added, so that other piles' triplets, and the
    // order faer sums them in, stay as they were.
    let mut has = vec![false; n];
    for t in &ff {
        if t.row == t.col {
            has[t.row] = true;
        }
    }
    for q in (0..n).filter(|&q| !has[q]) {
        ff.push(Triplet::new(q, q, 0.0));
        if let Some(m) = material.as_deref_mut() {
            m.push(Triplet::new(q, q, 0.0));
        }
    }
    let ff = SparseColMat::try_new_from_triplets(n, n, &ff).map_err(StiffnessError::Sparse)?;
    let fb = SparseColMat::try_new_from_triplets(n, dofs.n_boundary(), &fb)
        .map_err(StiffnessError::Sparse)?;
    Ok(Stiffness {
        ff,
        fb,
        dofs,
        symmetric,
        frictional,
        prestress,
        k_n,
        k_t,
        n_contacts,
    })
}

impl Stiffness {
    /// Number of stored entries of $K_{ff}$ (both triangles).
    pub fn nnz(&self) -> usize {
        self.ff.compute_nnz()
    }

    /// Right-hand side of a unit push of floor disk `k` upward:
    /// $-K_{fb} e_y$ (dense, length $N_{dof}$). An error if the pile has
    /// no floor disk `k`.
    pub fn push_rhs(&self, k: u32) -> Result<Vec<Real>, StiffnessError> {
        let n_floor = self.dofs.n_boundary() / self.dofs.per_disk();
        if k as usize >= n_floor {
            return Err(StiffnessError::NoFloorDisk { site: k, n_floor });
        }
        let col = self
            .dofs
            .boundary(k, Component::Uy)
            .expect("u_y exists for every floor disk");
        let mut b = vec![0.0; self.dofs.n_dof()];
        let fb = self.fb.as_ref();
        let rows = fb.row_idx_of_col_raw(col);
        let vals = fb.val_of_col(col);
        for (&r, &v) in rows.iter().zip(vals) {
            b[r] -= v;
        }
        Ok(b)
    }

    /// $K_{ff}$ as a dense nalgebra matrix (for tests and small piles).
    pub fn ff_dense(&self) -> nalgebra::DMatrix<Real> {
        let n = self.dofs.n_dof();
        let mut m = nalgebra::DMatrix::zeros(n, n);
        let k = self.ff.as_ref();
        for j in 0..n {
            for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
                m[(i, j)] += v;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::super::Tangential;
    use super::*;
    use crate::geometry::contact_geometry;
    use crate::math::Vec2;
    use crate::network::{NetContact, RattlerRule};

    const WIDTH: Real = 40.0;

    /// A hexagonal patch of slightly overlapping disks, and 40 floor disks.
    fn patch_disks() -> (Vec<Vec2>, Vec<Real>, Vec<Vec2>) {
        let mut pos = Vec::new();
        let mut rad = Vec::new();
        for row in 0..4 {
            for col in 0..5 {
                let x = 10.5 + col as Real * 0.97 + if row % 2 == 1 { 0.485 } else { 0.0 };
                let y = 0.98 + row as Real * 0.84;
                pos.push(Vec2::new(x + 0.003 * ((row * 7 + col * 3) % 5) as Real, y));
                rad.push(0.49 + 0.002 * ((row + col) % 3) as Real);
            }
        }
        let floor = (0..40).map(|k| Vec2::new(k as Real + 0.5, 0.0)).collect();
        (pos, rad, floor)
    }

    /// The network of [`patch_disks`], springs `s * ((i + j) % 3)`.
    fn patch(floor: bool, s: Real) -> ContactNetwork {
        let (pos, rad, floor_pos) = patch_disks();
        let n = pos.len();
        let mut contacts = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let g = contact_geometry(pos[i], rad[i], pos[j], rad[j], WIDTH).unwrap();
                if g.delta > 0.0 {
                    contacts.push(NetContact {
                        i: i as u32,
                        j: Body::Mobile(j as u32),
                        geom: g,
                        s: s * ((i + j) % 3) as Real,
                    });
                }
            }
            if floor {
                for (k, fp) in floor_pos.iter().enumerate() {
                    let g = contact_geometry(pos[i], rad[i], *fp, 0.5, WIDTH).unwrap();
                    if g.delta > 0.0 {
                        contacts.push(NetContact {
                            i: i as u32,
                            j: Body::Floor(k as u32),
                            geom: g,
                            s,
                        });
                    }
                }
            }
        }
        assert!(contacts.len() > 30);
        ContactNetwork {
            width: WIDTH,
            n_mobile: n,
            n_floor: 40,
            contacts,
            rattler: vec![false; n],
            rule: RattlerRule::Frictional,
        }
    }

    fn params(t: Tangential, p: Prestress) -> StiffnessParams {
        StiffnessParams {
            tangential: t,
            prestress: p,
        }
    }

    #[test]
    fn frictionless_k_is_symmetric_and_frictional_prestressed_is_not() {
        let net = patch(true, 1e-3);
        let law = ContactLaw::frictional(1e4);
        let k = assemble(
            &net,
            &law,
            Friction::Frictionless,
            &params(Tangential::Auto, Prestress::On),
        )
        .unwrap();
        assert!(k.symmetric && !k.frictional);
        let d = k.ff_dense();
        assert_eq!(d, d.transpose());
        let k = assemble(
            &net,
            &law,
            Friction::Frictional,
            &params(Tangential::Auto, Prestress::On),
        )
        .unwrap();
        assert!(!k.symmetric && k.frictional);
        let d = k.ff_dense();
        assert!((&d - d.transpose()).amax() > 1e-6 * d.amax());
        // frictional response of a frictionless pile: s = 0, symmetric
        let k = assemble(
            &net,
            &law,
            Friction::Frictionless,
            &params(Tangential::On, Prestress::On),
        )
        .unwrap();
        assert!(k.symmetric && k.frictional);
        assert_eq!(k.k_t, 0.2 * law.k_n);
        let d = k.ff_dense();
        assert!((&d - d.transpose()).amax() <= 1e-12 * d.amax());
    }

    #[test]
    fn material_k_is_psd_and_without_floor_translation_is_a_zero_mode() {
        let net = patch(false, 1e-3);
        let law = ContactLaw::frictional(1e4);
        for fr in [Friction::Frictionless, Friction::Frictional] {
            let k = assemble(&net, &law, fr, &params(Tangential::Auto, Prestress::Off)).unwrap();
            let d = k.ff_dense();
            let eig = d.clone().symmetric_eigen();
            let lmax = eig.eigenvalues.amax();
            assert!(
                eig.eigenvalues.iter().all(|&l| l >= -1e-10 * lmax),
                "material K must be PSD"
            );
            assert!(
                eig.eigenvalues.iter().filter(|&&l| l > 1e-8 * lmax).count() > k.dofs.n_dof() / 2
            );
            for p in [Prestress::Off, Prestress::On] {
                let k = assemble(&net, &law, fr, &params(Tangential::Auto, p)).unwrap();
                let d = k.ff_dense();
                let mut ux = nalgebra::DVector::zeros(k.dofs.n_dof());
                let mut uy = ux.clone();
                for i in 0..net.n_mobile as u32 {
                    ux[k.dofs.dof(i, Component::Ux).unwrap()] = 1.0;
                    uy[k.dofs.dof(i, Component::Uy).unwrap()] = 1.0;
                }
                let r = &d * &ux;
                assert!(
                    r.amax() <= 1e-10 * d.amax(),
                    "uniform x translation must be a zero mode: {}",
                    r.amax()
                );
                assert!((&d * &uy).amax() <= 1e-10 * d.amax());
            }
        }
        // with the floor, the x translation costs energy
        let net = patch(true, 0.0);
        let k = assemble(
            &net,
            &law,
            Friction::Frictionless,
            &params(Tangential::Auto, Prestress::Off),
        )
        .unwrap();
        let d = k.ff_dense();
        let mut ux = nalgebra::DVector::zeros(k.dofs.n_dof());
        for i in 0..net.n_mobile as u32 {
            ux[k.dofs.dof(i, Component::Ux).unwrap()] = 1.0;
        }
        assert!((&d * &ux).amax() > 1e-3 * d.amax());
    }

    #[test]
    fn fb_couples_floor_contacts_only() {
        let net = patch(true, 0.0);
        let law = ContactLaw::frictionless(1e4);
        let k = assemble(
            &net,
            &law,
            Friction::Frictionless,
            &StiffnessParams::default(),
        )
        .unwrap();
        let floor_sites: std::collections::BTreeSet<u32> = net
            .contacts
            .iter()
            .filter_map(|c| {
                if let Body::Floor(k) = c.j {
                    Some(k)
                } else {
                    None
                }
            })
            .collect();
        for site in 0..40 {
            let b = k.push_rhs(site).unwrap();
            let nz = b.iter().any(|&v| v != 0.0);
            assert_eq!(nz, floor_sites.contains(&site), "site {site}");
        }
    }

    /// The assembled $K_{ff}$ equals central differences (h = 1e-6 sigma0)
    /// of the total generalized force on the free dofs, summed over the
    /// contacts from the DEM's own contact routine (springs updated by
    /// $ds = v_t\,dt$), dof by dof, and $K_{fb}$ likewise by displacing the floor
    /// disks; relative agreement 1e-6.
    #[test]
    fn assembled_k_is_the_tangent_of_the_summed_dem_forces() {
        use super::super::block::tests::{PairCase, dem_force};
        let cases = [
            (
                Friction::Frictionless,
                Tangential::Auto,
                ContactLaw::frictionless(1e4),
                0.0,
            ),
            (
                Friction::Frictional,
                Tangential::Auto,
                ContactLaw::frictional(1e4),
                2e-3,
            ),
            (
                Friction::Frictionless,
                Tangential::On,
                ContactLaw::frictional(1e4),
                0.0,
            ),
        ];
        let (pos, rad, floor_pos) = patch_disks();
        for (fr, t, law, s) in cases {
            let net = patch(true, s);
            let k = assemble(&net, &law, fr, &params(t, Prestress::On)).unwrap();
            let d = k.ff_dense();
            let n = k.dofs.n_dof();
            const COMP: [Component; 3] = [Component::Ux, Component::Uy, Component::Theta];
            // perturb free dof `dof` (bound = false) or boundary column
            // `dof` (bound = true) by h
            let total = |dof: usize, bound: bool, h: Real| -> Vec<Real> {
                let mut g = vec![0.0; n];
                for c in net.active_contacts() {
                    let (x_j, r_j, j_mobile) = match c.j {
                        Body::Mobile(j) => (pos[j as usize], rad[j as usize], Some(j)),
                        Body::Floor(f) => (floor_pos[f as usize], 0.5, None),
                    };
                    let s0 = if fr == Friction::Frictional { c.s } else { 0.0 };
                    let pc = PairCase {
                        x_i: pos[c.i as usize],
                        r_i: rad[c.i as usize],
                        x_j,
                        r_j,
                        width: WIDTH,
                        s0,
                    };
                    let mut dq = [0.0; 6];
                    for (slot, comp) in COMP.iter().enumerate() {
                        if !bound && k.dofs.dof(c.i, *comp) == Some(dof) {
                            dq[slot] = h;
                        }
                        let j_dof = match c.j {
                            Body::Mobile(j) if !bound => k.dofs.dof(j, *comp),
                            Body::Floor(f) if bound => k.dofs.boundary(f, *comp),
                            _ => None,
                        };
                        if j_dof == Some(dof) {
                            dq[slot + 3] = h;
                        }
                    }
                    let f = dem_force(&pc, &dq, &law, k.frictional);
                    for (slot, comp) in COMP.iter().enumerate() {
                        if let Some(r) = k.dofs.dof(c.i, *comp) {
                            g[r] += f[slot];
                        }
                        if let Some(j) = j_mobile {
                            if let Some(r) = k.dofs.dof(j, *comp) {
                                g[r] += f[slot + 3];
                            }
                        }
                    }
                }
                g
            };
            let h = 1e-6;
            for col in 0..n {
                let (gp, gm) = (total(col, false, h), total(col, false, -h));
                for row in 0..n {
                    let fd = -(gp[row] - gm[row]) / (2.0 * h);
                    assert!(
                        (d[(row, col)] - fd).abs() <= 1e-6 * d.amax(),
                        "{fr:?} {t:?}: K[{row},{col}] = {} vs fd {fd}",
                        d[(row, col)]
                    );
                }
            }
            // and K_fb, column by column (floor disk displacements)
            let fb = k.fb.to_dense();
            for col in 0..k.dofs.n_boundary() {
                let (gp, gm) = (total(col, true, h), total(col, true, -h));
                for row in 0..n {
                    let fd = -(gp[row] - gm[row]) / (2.0 * h);
                    assert!(
                        (fb[(row, col)] - fd).abs() <= 1e-6 * d.amax(),
                        "{fr:?} {t:?}: K_fb[{row},{col}] = {} vs fd {fd}",
                        fb[(row, col)]
                    );
                }
            }
        }
    }
}
