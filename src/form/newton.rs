//! The quasi-static finish: the static equilibrium of a frozen contact
//! network by Newton's method.

use std::collections::BTreeSet;

use faer::Mat;

use crate::dem::System;
use crate::geometry::contact_geometry;
use crate::law::FrictionModel;
use crate::math::{Real, Vec2, wrap_x};
use crate::network::{ContactNetwork, NetworkError, RattlerRule};
use crate::pile::{Contact, Disk, Origin, Pile, Recipe, RunInfo, Scene, touching_pairs};
use crate::solve::{self, Method, OnZeroPivot, SolveError, SolveParams};
use crate::stiffness::{self, Component, Prestress, StiffnessError, StiffnessParams, Tangential};

/// Knobs of [`newton`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinishParams {
    /// Converged when the largest force (m0 g) and torque (m0 g sigma0) on
    /// a disk of the network is at most this (default 1e-12).
    pub tolerance: Real,
    /// Give up after this many Newton steps (default 40).
    pub max_iterations: u32,
    /// The linear solves.
    pub solve: SolveParams,
}

impl Default for FinishParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 40,
            solve: SolveParams {
                on_zero_pivot: OnZeroPivot::Fail,
                ..SolveParams::default()
            },
        }
    }
}

/// What a successful finish did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOutcome {
    /// Newton steps taken.
    pub iterations: u32,
    /// Largest force or torque imbalance at the end.
    pub residual: Real,
    /// Largest displacement of a disk from the start, sigma0.
    pub moved: Real,
}

/// Why a finish did not hold; the DEM goes on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FinishError {
    /// The equilibrium of the network is not one: a contact opened, or a
    /// new pair came into contact.
    #[error("the contact network changed: {opened} contact(s) opened, {closed} closed")]
    NetworkChanged {
        /// Contacts of the start that no longer overlap.
        opened: usize,
        /// Pairs that overlap at the end and did not at the start.
        closed: usize,
    },
    /// Newton did not reach the tolerance.
    #[error("Newton did not converge: residual {residual:e} after {iterations} step(s)")]
    NotConverged {
        /// Residual reached.
        residual: Real,
        /// Steps taken.
        iterations: u32,
    },
    /// The equilibrium found is unstable (negative pivots of K).
    #[error("the equilibrium found is unstable: {negative} negative pivot(s) of K")]
    Unstable {
        /// Negative pivots.
        negative: usize,
    },
    /// The network has no stiffness to solve with.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The stiffness could not be assembled.
    #[error(transparent)]
    Stiffness(#[from] StiffnessError),
    /// A linear solve failed (floppy modes, say).
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// The contact pairs of a system, `(i, j)` in its numbering.
fn pair_set<F: FrictionModel>(s: &System<F>) -> BTreeSet<(u32, u32)> {
    s.touching().into_iter().map(|(i, j, _)| (i, j)).collect()
}

/// The network the finish solves: the pile of the system with its rattlers
/// (by the rule of its friction) moved into the fixed floor, so that their
/// contacts act on the disks around them as fixed bodies would: they stay
/// where the DEM left them. `mobile[k]` is the system index of the k-th
/// mobile disk of the returned pile.
struct Frozen {
    pile: Pile,
    mobile: Vec<usize>,
}

fn frozen<F: FrictionModel>(s: &System<F>, floor: &[Disk]) -> Result<Frozen, FinishError> {
    let n = s.n_mobile;
    let rule = RattlerRule::from(F::FRICTION);
    let disk = |i: usize| Disk {
        x: wrap_x(s.pos[i].x, s.width),
        y: s.pos[i].y,
        radius: s.radius[i],
        mass: s.mass.get(i).copied().unwrap_or(1.0),
    };
    let touching = s.touching();
    let contact = |a: &Disk, b: &Disk, i: u32, j: u32, on_floor: bool, sv: Real| {
        let g = contact_geometry(a.center(), a.radius, b.center(), b.radius, s.width);
        Contact {
            i,
            j,
            floor: on_floor,
            image: g.map_or(0, |g| g.image),
            delta: g.map_or(0.0, |g| g.delta),
            s: sv,
        }
    };
    // a working pile: its origin is never read
    let origin = working_origin(n, s.width);
    // the rattlers of the whole system
    let mobile: Vec<Disk> = (0..n).map(disk).collect();
    let mut contacts = Vec::with_capacity(touching.len());
    for &(i, j, sv) in &touching {
        let (a, ju) = (&mobile[i as usize], j as usize);
        if ju < n {
            contacts.push(contact(a, &mobile[ju], i, j, false, sv));
        } else {
            contacts.push(contact(a, &floor[ju - n], i, j - n as u32, true, sv));
        }
    }
    let all = Pile {
        width: s.width,
        floor: floor.to_vec(),
        mobile: mobile.clone(),
        contacts,
        law: s.law,
        origin: origin.clone(),
        isopile_version: String::new(),
    };
    let rattler = ContactNetwork::from_pile(&all, rule)?.rattler;
    // renumber: non-rattlers stay mobile, rattlers join the floor
    let keep: Vec<usize> = (0..n).filter(|&i| !rattler[i]).collect();
    let mut new_index = vec![None; n];
    for (k, &i) in keep.iter().enumerate() {
        new_index[i] = Some(k as u32);
    }
    let mut fixed: Vec<Disk> = floor.to_vec();
    let mut floor_index = vec![0u32; n];
    for i in (0..n).filter(|&i| rattler[i]) {
        floor_index[i] = fixed.len() as u32;
        fixed.push(mobile[i]);
    }
    let body = |i: usize| -> (u32, bool) {
        if i >= n {
            ((i - n) as u32, true)
        } else {
            match new_index[i] {
                Some(k) => (k, false),
                None => (floor_index[i], true),
            }
        }
    };
    let mut contacts = Vec::with_capacity(touching.len());
    for &(i, j, sv) in &touching {
        let (bi, bj) = (body(i as usize), body(j as usize));
        let (xi, xj) = (
            &mobile[i as usize],
            if (j as usize) < n {
                &mobile[j as usize]
            } else {
                &floor[j as usize - n]
            },
        );
        match (bi, bj) {
            ((a, false), (b, false)) => contacts.push(contact(xi, xj, a, b, false, sv)),
            ((a, false), (b, true)) => contacts.push(contact(xi, xj, a, b, true, sv)),
            // the pair seen from j: the normal and the tangent flip, and
            // with them the spring
            ((a, true), (b, false)) => contacts.push(contact(xj, xi, b, a, true, -sv)),
            _ => {}
        }
    }
    let pile = Pile {
        width: s.width,
        floor: fixed,
        mobile: keep.iter().map(|&i| mobile[i]).collect(),
        contacts,
        law: s.law,
        origin: working_origin(keep.len(), s.width),
        isopile_version: String::new(),
    };
    Ok(Frozen { pile, mobile: keep })
}

/// The origin of a pile the finish builds to work on (never written or
/// printed): settled, with a scene of `n` disks on the strip of width
/// `width` rounded, default parameters and an empty run.
fn working_origin(n: usize, width: Real) -> Origin {
    Origin::Settled {
        scene: Scene {
            n,
            width: width.round().max(3.0) as u32,
            ..Scene::default()
        },
        settle: Recipe::default().settle_params(),
        run: RunInfo {
            steps: 0,
            time: 0.0,
            dt: 0.0,
            max_kinetic_energy: 0.0,
            stop_rule: String::new(),
            finish: None,
        },
    }
}

/// Force and torque on the dofs of `dofs` (numbered in `fz.pile`), from
/// the last force evaluation of `s`; and the largest magnitude.
fn residual<F: FrictionModel>(
    s: &System<F>,
    fz: &Frozen,
    dofs: &stiffness::DofMap,
) -> (Vec<Real>, Real) {
    let mut r = vec![0.0; dofs.n_dof()];
    let mut max: Real = 0.0;
    for (q, v) in r.iter_mut().enumerate() {
        let (k, c) = dofs.owner(q);
        let i = fz.mobile[k as usize];
        *v = match c {
            Component::Ux => s.force[i].x,
            Component::Uy => s.force[i].y,
            Component::Theta => F::value(s.torque[i]),
        };
        max = max.max(v.abs());
    }
    // the force, not its components, is what the tolerance bounds
    for &i in &fz.mobile {
        max = max.max(s.force[i].norm());
    }
    (r, max)
}

/// Move the disks of `s` by `alpha` times the solution `dq` (translations
/// in the anchored frame; rotations through the springs), advance every
/// spring by $ds = v_t$ with velocities $\alpha\,dq$ over a unit time, as
/// the DEM does, and evaluate the forces.
fn apply<F: FrictionModel>(
    s: &mut System<F>,
    fz: &Frozen,
    dofs: &stiffness::DofMap,
    dq: &[Real],
    alpha: Real,
    spin_of: &dyn Fn(Real) -> F::Spin,
) {
    let mut du = vec![Vec2::zeros(); fz.mobile.len()];
    let mut dth = vec![0.0; fz.mobile.len()];
    for (q, &v) in dq.iter().enumerate() {
        let (k, c) = dofs.owner(q);
        match c {
            Component::Ux => du[k as usize].x = alpha * v,
            Component::Uy => du[k as usize].y = alpha * v,
            Component::Theta => dth[k as usize] = alpha * v,
        }
    }
    let disp: Vec<Vec2> = s.displacements().map(|d| d.to_vec()).unwrap_or_default();
    for (k, &i) in fz.mobile.iter().enumerate() {
        let base = disp.get(i).copied().unwrap_or_else(Vec2::zeros);
        s.set_displacement(i, base + du[k]);
        s.vel[i] = du[k];
        s.spin[i] = spin_of(dth[k]);
    }
    s.compute_forces(1.0);
    for &i in &fz.mobile {
        s.vel[i] = Vec2::zeros();
        s.spin[i] = F::Spin::default();
    }
}

/// Solve the static equilibrium of the contact network of `sys` with the
/// same contact law (springs $f_n = k_n \delta$, $f_t = -k_t s$ with the
/// springs as elastic state from their current values), by Newton's method
/// on the translations (and rotations with tangential springs):
/// $K\,\Delta q = F(q)$ with the analytic $K$ of [`crate::stiffness`]
/// (material and geometric part) and a backtracking line search on
/// $\|F\|$, until the largest force and torque on a disk is at most
/// `params.tolerance`. Rattlers (by the rule of the friction) stay where
/// they are and act as fixed bodies. Works on a copy: `sys` is untouched,
/// so the DEM can go on from it if the finish does not hold.
///
/// Then the network is checked: no contact opened, none closed (the
/// neighbour list and a cell-list sweep of the result), and the
/// equilibrium is stable (no negative pivot of a symmetric K).
pub fn newton<F: FrictionModel>(
    sys: &System<F>,
    floor: &[Disk],
    params: &FinishParams,
) -> Result<(System<F>, NewtonOutcome), FinishError> {
    let mut s = sys.clone();
    s.law = sys.law.undamped();
    s.vel.iter_mut().for_each(|v| *v = Vec2::zeros());
    s.spin.iter_mut().for_each(|w| *w = F::Spin::default());
    s.floor_vel.iter_mut().for_each(|v| *v = Vec2::zeros());
    s.anchor();
    s.compute_forces(0.0);
    let start = pair_set(&s);
    let start_pos = s.pos.clone();
    let spin_of = |w: Real| -> F::Spin { F::spin_from(w) };
    let stiff = StiffnessParams {
        tangential: Tangential::Auto,
        prestress: Prestress::On,
    };
    let fz = frozen(&s, floor)?;
    let mut iterations = 0u32;
    let (mut r, mut res) = {
        let net = ContactNetwork::from_pile(&fz.pile, RattlerRule::from(F::FRICTION))?;
        let k = stiffness::assemble(&net, &s.law, F::FRICTION, &stiff)?;
        residual(&s, &fz, &k.dofs)
    };
    let mut last_k = None;
    while res > params.tolerance {
        if iterations >= params.max_iterations {
            return Err(FinishError::NotConverged {
                residual: res,
                iterations,
            });
        }
        let fz = frozen(&s, floor)?;
        let net = ContactNetwork::from_pile(&fz.pile, RattlerRule::from(F::FRICTION))?;
        let k = stiffness::assemble(&net, &s.law, F::FRICTION, &stiff)?;
        let (rk, resk) = residual(&s, &fz, &k.dofs);
        r = rk;
        res = resk;
        if res <= params.tolerance {
            last_k = Some(k);
            break;
        }
        let a = solve::analyze(k.ff.as_ref(), solve::Kind::for_symmetric(k.symmetric))?;
        let f = solve::factorize(&a, k.ff.as_ref(), &params.solve)?;
        let b = Mat::from_fn(r.len(), 1, |i, _| r[i]);
        let sol = solve::solve_refined(&f, k.ff.as_ref(), &b, &params.solve)?;
        let dq: Vec<Real> = (0..r.len()).map(|i| sol.x[(i, 0)]).collect();
        let norm = |v: &[Real]| v.iter().map(|x| x * x).sum::<Real>().sqrt();
        let r0 = norm(&r);
        let mut accepted = false;
        let mut alpha = 1.0;
        for _ in 0..12 {
            let mut trial = s.clone();
            apply(&mut trial, &fz, &k.dofs, &dq, alpha, &spin_of);
            let (rt, rest) = residual(&trial, &fz, &k.dofs);
            if norm(&rt) < r0 || rest <= params.tolerance {
                s = trial;
                r = rt;
                res = rest;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        iterations += 1;
        if !accepted {
            return Err(FinishError::NotConverged {
                residual: res,
                iterations,
            });
        }
        last_k = Some(k);
    }
    let _ = r;
    // the network must be the one the DEM had reached
    let end = pair_set(&s);
    if end != start {
        return Err(FinishError::NetworkChanged {
            opened: start.difference(&end).count(),
            closed: end.difference(&start).count(),
        });
    }
    let n = s.n_mobile as u32;
    let sweep = frozen_pairs(&s, floor, n);
    if sweep != start {
        return Err(FinishError::NetworkChanged {
            opened: start.difference(&sweep).count(),
            closed: sweep.difference(&start).count(),
        });
    }
    if let Some(k) = &last_k {
        if k.symmetric {
            let a = solve::analyze(k.ff.as_ref(), solve::Kind::Ldlt)?;
            let report = SolveParams {
                on_zero_pivot: OnZeroPivot::Report,
                ..params.solve
            };
            let f = solve::factorize(&a, k.ff.as_ref(), &report)?;
            if a.method() == Method::Ldlt && f.pivots.n_negative > 0 {
                return Err(FinishError::Unstable {
                    negative: f.pivots.n_negative,
                });
            }
        }
    }
    // the pile keeps the law it was settled with (the finish evaluated
    // the static law, without damping)
    s.law = sys.law;
    let moved = s
        .pos
        .iter()
        .zip(&start_pos)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, Real::max);
    Ok((
        s,
        NewtonOutcome {
            iterations,
            residual: res,
            moved,
        },
    ))
}

/// The pairs of a cell-list sweep over the system's positions (not its
/// neighbour list), in its numbering.
fn frozen_pairs<F: FrictionModel>(s: &System<F>, floor: &[Disk], n: u32) -> BTreeSet<(u32, u32)> {
    let mobile: Vec<Disk> = (0..s.n_mobile)
        .map(|i| Disk {
            x: wrap_x(s.pos[i].x, s.width),
            y: s.pos[i].y,
            radius: s.radius[i],
            mass: 1.0,
        })
        .collect();
    let p = Pile {
        width: s.width,
        floor: floor.to_vec(),
        mobile,
        contacts: Vec::new(),
        law: s.law,
        origin: working_origin(s.n_mobile, s.width),
        isopile_version: String::new(),
    };
    match touching_pairs(&p) {
        Ok(t) => t
            .into_iter()
            .map(|t| match t.j {
                crate::pile::Body::Mobile(j) => (t.i.min(j), t.i.max(j)),
                crate::pile::Body::Floor(k) => (t.i, n + k),
            })
            .collect(),
        Err(_) => BTreeSet::new(),
    }
}
