//! The viscous equation $\gamma\,\dot x = F$ by backward Euler with an
//! adaptive step: collective motion resolved, stiff contact modes not.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{Pair, SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, MatMut, Par, Side};

use crate::dem::{
    Integrator, Progress, RunSummary, SettleError, StopCheck, StopRule, System, Viscous,
    checked_max_kinetic_energy,
};
use crate::geometry::contact_geometry;
use crate::law::{Friction, FrictionModel};
use crate::math::{Real, Vec2};
use crate::network::{Body, ContactNetwork, NetContact, RattlerRule};
use crate::stiffness::{
    Component, DofMap, FixedPattern, Prestress, StiffnessParams, Tangential, contact_block,
};

/// Knobs of the implicit viscous step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImplicitParams {
    /// Local position error allowed per step, sigma0: the backward-Euler
    /// error $\frac{dt}{2}|v_{n+1} - v_n|$ of every disk (rotations as the
    /// arc $R\,\Delta\theta$). Default 3e-4 sigma0 ([`crate::pile::DEFAULT_IMPLICIT_TOLERANCE`]).
    pub tolerance: Real,
    /// Largest step: the check interval of the stop rule, so the
    /// kinetic-energy checks keep their spacing (default 0.5).
    pub dt_max: Real,
    /// Smallest step before the run is declared unstable.
    pub dt_min: Real,
    /// Largest displacement of a disk in one step, sigma0 (default 0.04).
    pub max_move: Real,
    /// Newton iterations per step before the step is retried shorter.
    pub max_newton: u32,
}

impl Default for ImplicitParams {
    fn default() -> Self {
        Self {
            tolerance: crate::pile::DEFAULT_IMPLICIT_TOLERANCE,
            dt_max: 0.5,
            dt_min: 1e-12,
            max_move: 0.04,
            max_newton: 12,
        }
    }
}

/// Neighbour-list skin of an implicit run (sigma0): wide, so the list is
/// rebuilt only every few steps of up to [`ImplicitParams::max_move`].
pub const IMPLICIT_SKIN: Real = 0.15;

/// Rounds of the active-set prediction per Newton iteration.
const PREDICTION_ROUNDS: usize = 3;

/// A step whose Newton iterates already show this many times the local
/// error allowed is abandoned before Newton converges (it would be
/// rejected anyway).
const TOO_LONG: Real = 2.0;

/// The step-size controller: the next step is
/// $dt\,s\,(\epsilon/e_n)^{a}\,(e_{n-1}/\epsilon)^{b}$ for the local errors
/// $e_n$, $e_{n-1}$ of this and the last step and the tolerance
/// $\epsilon$, each error at least [`ERROR_FLOOR`] $\epsilon$, the factor
/// clamped to [`SHRINK_MIN`, `GROW_MAX`]: a PI controller
/// (Gustafsson's, a = 0.7/2, b = 0.4/2 for a first-order method), which
/// rejects fewer steps than the plain $(\epsilon/e_n)^{1/2}$ rule where
/// disks land and the error is first order in dt. Measured on N = 400,
/// k_n = 1e5, seeds 1-3: 11 % of the attempts rejected against 23 %, 15 %
/// less CPU.
const SAFETY: Real = 0.9;
const PI_A: Real = 0.35;
const PI_B: Real = 0.2;
const GROW_MAX: Real = 1.5;
const SHRINK_MIN: Real = 0.2;
/// The smallest local error the controller sees, in units of the
/// tolerance: a falling disk's drift rate is constant, so its error is
/// round-off (1e-22 and below), and the ratio of two such errors would
/// shrink the step for nothing (it held N = 100 k_n = 1e5 at dt ~ 1e-5
/// for 140 000 steps before this floor).
const ERROR_FLOOR: Real = 1e-4;

/// Below this many explicit steps `dt0` a step Newton cannot converge on
/// is replaced by explicit steps.
const EXPLICIT_BELOW: Real = 4.0;
/// The first run of explicit steps, and the longest.
const MIN_BURST: u64 = 2_000;
const MAX_BURST: u64 = 256_000;

/// Counters of an implicit run, printed to stderr at its end when the
/// environment variable `ISOPILE_IMPLICIT_STATS` is set (diagnostics).
#[derive(Clone, Copy, Debug, Default)]
struct Stats {
    accepted: u64,
    rejected_error: u64,
    rejected_too_long: u64,
    rejected_newton: u64,
    bursts: u64,
    analyses: u64,
    factorizations: u64,
    solves: u64,
    newton_iterations: u64,
    prediction_rounds: u64,
    force_evaluations: u64,
}

thread_local! {
    static STATS: std::cell::Cell<Stats> = std::cell::Cell::new(Stats::default());
}

fn count(f: impl FnOnce(&mut Stats)) {
    STATS.with(|c| {
        let mut s = c.get();
        f(&mut s);
        c.set(s);
    });
}

/// The contact network of a system as it is: every touching pair (from
/// its neighbour list) with its spring, no rattler removed (the viscous
/// drag holds every disk).
fn network_of<F: FrictionModel>(s: &System<F>) -> ContactNetwork {
    let n = s.n_mobile;
    let contacts = s
        .touching_in_list_order()
        .into_iter()
        .filter_map(|(i, j, sv)| {
            let (iu, ju) = (i as usize, j as usize);
            let g = contact_geometry(s.pos[iu], s.radius[iu], s.pos[ju], s.radius[ju], s.width)?;
            let j = if ju < n {
                Body::Mobile(j)
            } else {
                Body::Floor(j - n as u32)
            };
            Some(NetContact {
                i,
                j,
                geom: g,
                s: sv,
            })
        })
        .collect();
    ContactNetwork {
        width: s.width,
        n_mobile: n,
        n_floor: s.pos.len() - n,
        contacts,
        rattler: vec![false; n],
        rule: RattlerRule::from(F::FRICTION),
    }
}

/// Force (or torque) on a dof, and its drag per unit $\gamma$ (1, or
/// $R^2/2$ for a rotation).
fn component<F: FrictionModel>(s: &System<F>, i: usize, c: Component) -> (Real, Real) {
    match c {
        Component::Ux => (s.force[i].x, 1.0),
        Component::Uy => (s.force[i].y, 1.0),
        Component::Theta => (F::value(s.torque[i]), 0.5 * s.radius[i] * s.radius[i]),
    }
}

/// The state after a step `delta` (dof order of `dofs`) of length `dt`
/// from `base`: disks moved, springs advanced by $b_t \cdot \Delta$ as the
/// DEM advances them, forces evaluated there; drift rates $\Delta / dt$.
fn stepped<F: FrictionModel>(
    base: &System<F>,
    dofs: &DofMap,
    delta: &[Real],
    dt: Real,
) -> System<F> {
    let mut s = base.clone();
    let n = s.n_mobile;
    let mut du = vec![Vec2::zeros(); n];
    let mut dth = vec![0.0; n];
    for (q, &v) in delta.iter().enumerate() {
        let (i, c) = dofs.owner(q);
        match c {
            Component::Ux => du[i as usize].x = v,
            Component::Uy => du[i as usize].y = v,
            Component::Theta => dth[i as usize] = v,
        }
    }
    for i in 0..n {
        s.pos[i] += du[i];
        s.vel[i] = du[i] / dt;
        s.spin[i] = F::spin_from(dth[i] / dt);
    }
    s.compute_forces(dt);
    count(|c| c.force_evaluations += 1);
    s
}

/// $G(\Delta) = D\,\Delta/dt - F(q_n + \Delta)$, in m0 g.
fn residual<F: FrictionModel>(
    s: &System<F>,
    dofs: &DofMap,
    delta: &[Real],
    gamma: Real,
    dt: Real,
) -> Vec<Real> {
    (0..dofs.n_dof())
        .map(|q| {
            let (i, c) = dofs.owner(q);
            let (f, d) = component(s, i as usize, c);
            gamma * d * delta[q] / dt - f
        })
        .collect()
}

/// The symbolic analysis of J on a pattern: $LDL^\top$ (AMD, supernodal)
/// when J is symmetric, else $LU$ (COLAMD).
// one of each per pattern or factorization: the size does not matter
#[allow(clippy::large_enum_variant)]
enum Symbolic {
    /// J is assembled straight into its lower triangle in AMD order and
    /// factorized with the identity ordering, so no factorization permutes
    /// it again.
    Ldlt {
        symbolic: SymbolicCholesky<usize>,
        /// The pattern of the permuted lower triangle.
        lower: SymbolicSparseColMat<usize>,
        /// `fwd[k]`: the dof eliminated k-th.
        fwd: Vec<usize>,
        /// Each pair's key (as [`pair_key`]) and the offset of its entries
        /// in `dest`, sorted by key.
        slots: Vec<(u64, usize)>,
        /// Where each local entry (p, q) of a pair's block (in the order of
        /// [`LOCALS_MOBILE`] or [`LOCALS_FLOOR`]) lands in the values of
        /// `lower`; `usize::MAX` for one in the upper triangle.
        dest: Vec<usize>,
        /// Where each dof's diagonal entry lands.
        diag: Vec<usize>,
    },
    Lu(SymbolicLu<usize>),
}

/// A pair as one sortable number: i, then j (floor disks after mobile).
fn pair_key(i: u32, j: Body) -> u64 {
    let j = match j {
        Body::Mobile(j) => u64::from(j),
        Body::Floor(j) => (1 << 31) + u64::from(j),
    };
    (u64::from(i) << 32) | j
}

/// The local entries (p, q) of a frictionless contact block (0, 1 disk i;
/// 3, 4 disk j) that land in J, against a mobile and a floor disk j.
const LOCALS_MOBILE: [(usize, usize); 16] = {
    let idx = [0, 1, 3, 4];
    let mut out = [(0, 0); 16];
    let mut k = 0;
    while k < 16 {
        out[k] = (idx[k / 4], idx[k % 4]);
        k += 1;
    }
    out
};
const LOCALS_FLOOR: [(usize, usize); 4] = [(0, 0), (0, 1), (1, 0), (1, 1)];

/// The sparsity of $J = D/dt + K$ for the current neighbour list (every
/// pair that can touch before the list is rebuilt) and its symbolic
/// analysis, so each factorization only refills values.
struct Pattern {
    /// The assembly of the LU case (the symmetric one assembles itself).
    fixed: FixedPattern,
    symbolic: Symbolic,
    /// `System::rebuilds` of the list it was made from.
    list: u64,
}

impl Pattern {
    /// The pattern of the neighbour list of `s` on `dofs`.
    fn of<F: FrictionModel>(s: &System<F>, dofs: &DofMap) -> Option<Self> {
        let n = s.n_mobile as u32;
        let pairs: Vec<(u32, Body)> = s
            .neighbour_pairs()
            .map(|(i, j)| {
                let j = if j < n {
                    Body::Mobile(j)
                } else {
                    Body::Floor(j - n)
                };
                (i, j)
            })
            .collect();
        count(|c| c.analyses += 1);
        let fixed = FixedPattern::new(dofs.clone(), &pairs).ok()?;
        let ones = vec![1.0; dofs.n_dof()];
        let empty = fixed.fill(&[], &s.law, F::FRICTION, &stiff(Prestress::On), &ones)?;
        // frictional K with prestress is not symmetric (f_t != 0): LU
        let symbolic = if F::FRICTION == Friction::Frictionless && dofs.per_disk() == 2 {
            let params = || CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            };
            let amd = factorize_symbolic_cholesky(
                empty.symbolic(),
                Side::Lower,
                SymmetricOrdering::Amd,
                params(),
            )
            .ok()?;
            let n_dof = dofs.n_dof();
            let (fwd, inv) = match amd.perm() {
                Some(p) => {
                    let (f, i) = p.arrays();
                    (f.to_vec(), i.to_vec())
                }
                None => ((0..n_dof).collect(), (0..n_dof).collect()),
            };
            // every entry of the blocks and the diagonal, permuted; the
            // upper ones dropped
            let entry = |a: u32, pa: usize, b: u32, pb: usize| -> Option<(usize, usize)> {
                let comp = [Component::Ux, Component::Uy];
                let r = inv[dofs.dof(a, comp[pa % 3])?];
                let c = inv[dofs.dof(b, comp[pb % 3])?];
                (r >= c).then_some((r, c))
            };
            let mut slots: Vec<(u64, usize)> = Vec::with_capacity(pairs.len());
            let mut local: Vec<Option<(usize, usize)>> = Vec::new();
            for &(i, j) in &pairs {
                slots.push((pair_key(i, j), local.len()));
                match j {
                    Body::Mobile(j) => {
                        for &(p, q) in &LOCALS_MOBILE {
                            let who = |r: usize| if r < 3 { i } else { j };
                            local.push(entry(who(p), p, who(q), q));
                        }
                    }
                    Body::Floor(_) => {
                        for &(p, q) in &LOCALS_FLOOR {
                            local.push(entry(i, p, i, q));
                        }
                    }
                }
            }
            slots.sort_by_key(|e| e.0);
            slots.dedup_by_key(|e| e.0);
            let mut idx: Vec<Pair<usize, usize>> = local
                .iter()
                .flatten()
                .map(|&(r, c)| Pair::new(r, c))
                .collect();
            idx.extend((0..n_dof).map(|k| Pair::new(k, k)));
            let (lower, _) = SymbolicSparseColMat::try_new_from_indices(n_dof, n_dof, &idx).ok()?;
            let at = |(r, c): (usize, usize)| -> Option<usize> {
                let (start, end) = (lower.col_ptr()[c], lower.col_ptr()[c + 1]);
                let rows = &lower.row_idx()[start..end];
                rows.binary_search(&r).ok().map(|k| start + k)
            };
            let dest: Vec<usize> = local
                .iter()
                .map(|e| e.map_or(Some(usize::MAX), at))
                .collect::<Option<_>>()?;
            let diag: Vec<usize> = (0..n_dof)
                .map(|q| at((inv[q], inv[q])))
                .collect::<Option<_>>()?;
            // NOTE: with the identity ordering faer's analysis reads its
            // argument as the upper triangle, whatever the side
            let upper_idx: Vec<Pair<usize, usize>> =
                idx.iter().map(|p| Pair::new(p.col, p.row)).collect();
            let (upper, _) =
                SymbolicSparseColMat::try_new_from_indices(n_dof, n_dof, &upper_idx).ok()?;
            let symbolic = factorize_symbolic_cholesky(
                upper.as_ref(),
                Side::Upper,
                SymmetricOrdering::Identity,
                params(),
            )
            .ok()?;
            Symbolic::Ldlt {
                symbolic,
                lower,
                fwd,
                slots,
                dest,
                diag,
            }
        } else {
            Symbolic::Lu(SymbolicLu::try_new(empty.symbolic()).ok()?)
        };
        Some(Self {
            fixed,
            symbolic,
            list: s.rebuilds,
        })
    }
}

/// The stiffness terms of J: material and, with `prestress`, geometric.
fn stiff(prestress: Prestress) -> StiffnessParams {
    StiffnessParams {
        tangential: Tangential::Auto,
        prestress,
    }
}

/// The numeric factorization of J.
#[allow(clippy::large_enum_variant)]
enum Numeric {
    /// The values of L and D, on [`Symbolic::Ldlt`].
    Ldlt(Vec<Real>),
    Lu(Lu<usize, Real>),
}

/// A factorization of $J = D/dt + K$ on a [`Pattern`].
struct Lin {
    numeric: Numeric,
}

impl Lin {
    /// Overwrite `rhs` with $J^{-1}$ `rhs`.
    fn solve(&self, pat: &Pattern, rhs: MatMut<'_, Real>) {
        count(|c| c.solves += rhs.ncols() as u64);
        match (&pat.symbolic, &self.numeric) {
            (
                Symbolic::Ldlt {
                    symbolic: sym, fwd, ..
                },
                Numeric::Ldlt(l),
            ) => {
                let mut rhs = rhs;
                let mut perm =
                    Mat::<Real>::from_fn(rhs.nrows(), rhs.ncols(), |r, c| rhs[(fwd[r], c)]);
                let mut mem =
                    MemBuffer::new(sym.solve_in_place_scratch::<Real>(perm.ncols(), Par::Seq));
                LdltRef::new(sym, l).solve_in_place_with_conj(
                    Conj::No,
                    perm.as_mut(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                );
                for c in 0..perm.ncols() {
                    for (r, &f) in fwd.iter().enumerate() {
                        rhs[(f, c)] = perm[(r, c)];
                    }
                }
            }
            (_, Numeric::Lu(lu)) => {
                use faer::linalg::solvers::SolveCore;
                lu.solve_in_place_with_conj(Conj::No, rhs);
            }
            (Symbolic::Lu(_), Numeric::Ldlt(_)) => unreachable!("an LDLT factor on an LU pattern"),
        }
    }
}

/// Assemble and factorize $J = D/dt + K$ at the state `s` on `pat`
/// (material and, with `prestress`, geometric part of K at its contacts,
/// and at the `extra` pairs that are not touching yet).
fn jacobian<F: FrictionModel>(
    s: &System<F>,
    dofs: &DofMap,
    pat: &Pattern,
    gamma: Real,
    dt: Real,
    prestress: Prestress,
    extra: &[NetContact],
) -> Option<Lin> {
    let mut net = network_of(s);
    net.contacts.extend_from_slice(extra);
    let d: Vec<Real> = (0..dofs.n_dof())
        .map(|q| {
            let (i, c) = dofs.owner(q);
            gamma * component(s, i as usize, c).1 / dt
        })
        .collect();
    count(|c| c.factorizations += 1);
    let numeric = match &pat.symbolic {
        Symbolic::Ldlt {
            symbolic: sym,
            lower,
            slots,
            dest,
            diag,
            ..
        } => {
            let params = stiff(prestress);
            let k_t = params.k_t(F::FRICTION, s.law.k_n, s.law.k_t);
            let mut vals = vec![0.0; lower.row_idx().len()];
            for c in &net.contacts {
                let at = slots[slots
                    .binary_search_by_key(&pair_key(c.i, c.j), |e| e.0)
                    .ok()?]
                .1;
                let block = contact_block(&c.geom, 0.0, s.law.k_n, k_t, prestress);
                let locals: &[(usize, usize)] = match c.j {
                    Body::Mobile(_) => &LOCALS_MOBILE,
                    Body::Floor(_) => &LOCALS_FLOOR,
                };
                for (k, &(p, q)) in locals.iter().enumerate() {
                    let to = dest[at + k];
                    if to != usize::MAX {
                        vals[to] += block[p][q];
                    }
                }
            }
            for (q, &v) in d.iter().enumerate() {
                vals[diag[q]] += v;
            }
            let j = SparseColMatRef::new(lower.as_ref(), &vals);
            let mut l = vec![0.0; sym.len_val()];
            let mut mem = MemBuffer::new(
                sym.factorize_numeric_ldlt_scratch::<Real>(Par::Seq, Default::default()),
            );
            // NOTE: only an exact zero or a NaN pivot fails; the direction
            // it gives is checked (finite, downhill) by the caller
            sym.factorize_numeric_ldlt::<Real>(
                &mut l,
                j,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .ok()?;
            Numeric::Ldlt(l)
        }
        Symbolic::Lu(sym) => {
            let j = pat
                .fixed
                .fill(&net.contacts, &s.law, F::FRICTION, &stiff(prestress), &d)?;
            Numeric::Lu(Lu::try_new_with_symbolic(sym.clone(), j.as_ref()).ok()?)
        }
    };
    Some(Lin { numeric })
}

/// The pairs that touch in `st` but not in `s`, with their geometry in
/// `s` (overlap $\delta \le 0$, a gap) and no spring: the contacts a
/// Newton step would make, so the next direction can include them.
fn predicted<F: FrictionModel>(
    s: &System<F>,
    st: &System<F>,
    known: &[NetContact],
) -> Vec<NetContact> {
    let n = s.n_mobile as u32;
    // `st` is `s` moved, on the same neighbour list: compare pair by pair
    debug_assert_eq!(s.listed_pairs().len(), st.listed_pairs().len());
    st.listed_pairs()
        .enumerate()
        .filter(|&(k, _)| st.pair_touches(k) && !s.pair_touches(k))
        .map(|(_, (i, j))| (i, j, ()))
        .filter_map(|(i, j, _)| {
            let body = if j < n {
                Body::Mobile(j)
            } else {
                Body::Floor(j - n)
            };
            if known.iter().any(|c| c.i == i && c.j == body) {
                return None;
            }
            let (iu, ju) = (i as usize, j as usize);
            let geom = contact_geometry(s.pos[iu], s.radius[iu], s.pos[ju], s.radius[ju], s.width)?;
            Some(NetContact {
                i,
                j: body,
                geom,
                s: 0.0,
            })
        })
        .collect()
}

/// The merit of a step, $\Phi(\Delta) = U(q_n + \Delta) - U(q_n) +
/// \sum_q D_q \Delta_q^2 / (2\,dt)$ (m0 g sigma0), with U the gravitational
/// and elastic energy of the contacts (springs as the force routine left
/// them). Its gradient is the residual G: backward Euler on a gradient flow
/// minimizes $\Phi$ (exactly for frictionless disks; the tangential springs
/// follow the path, so there it is close to, not exactly, a potential).
fn merit<F: FrictionModel>(
    base_springs: Real,
    st: &System<F>,
    dofs: &DofMap,
    delta: &[Real],
    gamma: Real,
    dt: Real,
) -> Real {
    let mut phi = st.spring_energy() - base_springs;
    for (q, &dq) in delta.iter().enumerate() {
        let (i, c) = dofs.owner(q);
        let iu = i as usize;
        if c == Component::Uy {
            phi += st.gravity * st.mass[iu] * dq;
        }
        phi += 0.5 * gamma * component(st, iu, c).1 * dq * dq / dt;
    }
    phi
}

fn max_abs(v: &[Real]) -> Real {
    v.iter().fold(0.0, |m: Real, x| m.max(x.abs()))
}

/// What one backward-Euler step found.
struct StepResult<F: FrictionModel> {
    state: System<F>,
    delta: Vec<Real>,
}

/// One backward-Euler step of length `dt` from `base`: Newton on
/// $G(\Delta) = D\,\Delta/dt - F(q_n + \Delta) = 0$ with the analytic
/// $J = D/dt + K$ refactored at every iterate (on the pattern's analysis),
/// each Newton step shortened by a backtracking line search on [`merit`]
/// (the force is not smooth where a contact forms, so a full step can
/// overshoot), from `guess`. Converged when $|G|_\infty \le$ `g_tol`
/// (m0 g). [`Reject::Newton`] if it does not converge in `max_newton` iterations or a
/// disk would move more than `max_move` (the caller shortens the step).
#[allow(clippy::too_many_arguments)]
fn be_step<F: FrictionModel>(
    base: &System<F>,
    dofs: &DofMap,
    pat: &Pattern,
    guess: &[Real],
    gamma: Real,
    dt: Real,
    g_tol: Real,
    p: &ImplicitParams,
    old: (&[Vec2], &[Real]),
) -> Result<StepResult<F>, Reject> {
    let n = base.n_mobile;
    let base_springs = base.spring_energy();
    let moved = |st: &System<F>| {
        (0..n)
            .map(|i| (st.pos[i] - base.pos[i]).norm())
            .fold(0.0, Real::max)
    };
    let mut delta: Vec<Real> = if guess.len() == dofs.n_dof() {
        guess.to_vec()
    } else {
        vec![0.0; dofs.n_dof()]
    };
    let mut s = stepped(base, dofs, &delta, dt);
    let m0 = moved(&s);
    if m0.is_nan() || m0 > p.max_move {
        delta.iter_mut().for_each(|d| *d = 0.0);
        s = stepped(base, dofs, &delta, dt);
    }
    let mut g = residual(&s, dofs, &delta, gamma, dt);
    let mut phi = merit(base_springs, &s, dofs, &delta, gamma, dt);
    // the round-off of the merit: the energies it is made of
    let phi_noise = 1e-13 * (base_springs + 1.0);
    // predictions that did not come true: the pair is left to the line
    // search from then on (an active set that would cycle otherwise)
    let mut refused: Vec<NetContact> = Vec::new();
    let mut last_extra: Vec<NetContact> = Vec::new();
    for it in 0..p.max_newton {
        count(|c| c.newton_iterations += 1);
        if !last_extra.is_empty() {
            let now = s.touching();
            let n = s.n_mobile as u32;
            for c in last_extra.drain(..) {
                let j = match c.j {
                    Body::Mobile(j) => j,
                    Body::Floor(j) => j + n,
                };
                if now
                    .binary_search_by_key(&(c.i, j), |&(i, j, _)| (i, j))
                    .is_err()
                {
                    refused.push(c);
                }
            }
        }
        let g_max = max_abs(&g);
        if g_max <= g_tol {
            return Ok(StepResult { state: s, delta });
        }
        if it >= 1 {
            let err = local_error(&s, old.0, old.1, dt);
            if err > TOO_LONG * p.tolerance {
                return Err(Reject::TooLong(err));
            }
        }
        // the Newton direction of the active branch of every contact in
        // `extra` (touching or not): its linearized force
        // $k_n \delta\, n$ ($\delta \le 0$ before it touches) joins G
        let direction = |prestress, extra: &[NetContact]| {
            let f = jacobian(&s, dofs, pat, gamma, dt, prestress, extra)?;
            let mut b = Mat::from_fn(g.len(), 1, |r, _| -g[r]);
            for c in extra {
                let fc = s.law.k_n * c.geom.delta * c.geom.n;
                for (body, sign) in [
                    (Some(c.i), 1.0),
                    (
                        match c.j {
                            Body::Mobile(j) => Some(j),
                            Body::Floor(_) => None,
                        },
                        -1.0,
                    ),
                ] {
                    let Some(k) = body else { continue };
                    for (comp, v) in [(Component::Ux, fc.x), (Component::Uy, fc.y)] {
                        if let Some(q) = dofs.dof(k, comp) {
                            b[(q, 0)] += sign * v;
                        }
                    }
                }
            }
            f.solve(pat, b.as_mut());
            let b: Vec<Real> = (0..g.len()).map(|q| b[(q, 0)]).collect();
            let slope: Real = b.iter().zip(&g).map(|(b, g)| b * g).sum();
            b.iter().all(|x| x.is_finite()).then_some((b, slope))
        };
        // the geometric part can make J indefinite at a long step; the
        // material part alone gives a descent direction
        let plain = |extra: &[NetContact]| match direction(Prestress::On, extra) {
            Some((b, slope)) if slope < 0.0 => Some((b, slope)),
            _ => direction(Prestress::Off, extra),
        };
        let (mut b, mut slope) = plain(&[]).ok_or(Reject::Newton)?;
        // contacts the full step would make: add them and solve again, a
        // few rounds (an active-set prediction)
        let mut extra: Vec<NetContact> = Vec::new();
        for _ in 0..PREDICTION_ROUNDS {
            let trial: Vec<Real> = delta.iter().zip(&b).map(|(d, b)| d + b).collect();
            let st = stepped(base, dofs, &trial, dt);
            let mut new = predicted(&s, &st, &extra);
            new.retain(|c| !refused.iter().any(|r| r.i == c.i && r.j == c.j));
            if new.is_empty() {
                break;
            }
            extra.extend(new);
            count(|c| c.prediction_rounds += 1);
            match plain(&extra) {
                Some((b2, s2)) if s2 < 0.0 => (b, slope) = (b2, s2),
                _ => break,
            }
        }
        last_extra.clone_from(&extra);
        let mut alpha: Real = 1.0;
        loop {
            let trial: Vec<Real> = delta.iter().zip(&b).map(|(d, b)| d + alpha * b).collect();
            let st = stepped(base, dofs, &trial, dt);
            let m = moved(&st);
            if m <= p.max_move {
                let gt = residual(&st, dofs, &trial, gamma, dt);
                let phi_t = merit(base_springs, &st, dofs, &trial, gamma, dt);
                let gt_max = max_abs(&gt);
                let armijo = phi_t <= phi + 1e-4 * alpha * slope;
                let below_noise = (alpha * slope).abs() < phi_noise;
                if gt_max.is_finite() && (armijo || below_noise || gt_max <= g_tol) {
                    delta = trial;
                    s = st;
                    g = gt;
                    phi = phi_t;
                    break;
                }
            }
            alpha *= 0.5;
            if alpha < 1e-10 {
                return Err(Reject::Newton);
            }
        }
    }
    let g_max = max_abs(&g);
    if g_max <= g_tol {
        Ok(StepResult { state: s, delta })
    } else {
        Err(Reject::Newton)
    }
}

/// The local error of a step to `s` (drift rates `s.vel`, `s.spin`) from
/// drift rates `v_old`, `w_old`: $\frac{dt}{2}\max_i |v_{n+1} - v_n|$
/// (rotations as the arc $R\,\Delta\omega$), sigma0.
fn local_error<F: FrictionModel>(s: &System<F>, v_old: &[Vec2], w_old: &[Real], dt: Real) -> Real {
    let mut err: Real = 0.0;
    for i in 0..s.n_mobile {
        let dv = (s.vel[i] - v_old[i]).norm();
        let dw = (F::value(s.spin[i]) - w_old[i]).abs() * s.radius[i];
        err = err.max(0.5 * dt * dv.max(dw));
    }
    err
}

/// Why a step was not taken.
enum Reject {
    /// Newton did not converge (or a disk moved too far).
    Newton,
    /// Its iterates already show a local error this much above the
    /// tolerance: the step is too long, whatever Newton does next.
    TooLong(Real),
}

/// Integrate the viscous equation by backward Euler from `sys` until the
/// stop rule holds (kinetic energy of the drift rates below `stop_ke` at
/// `rule.checks_in_a_row` checks, `rule.check_interval` apart) or
/// `max_time` passes; `start` = (steps, time) continues a run.
///
/// Each step solves $D\,\Delta/dt = F(q_n + \Delta)$ with $D = \gamma$ per
/// translation and $\gamma R^2/2$ per rotation (PHYSICS.md's rotational
/// analogue) by Newton's method on the analytic stiffness (the
/// factorization of $J = D/dt + K$ kept while it serves), contacts found
/// at every force evaluation; the step grows and shrinks with the local
/// error $\frac{dt}{2}|v_{n+1} - v_n|$ against `params.tolerance`, so the
/// falling and sliding of disks is followed while the contact modes,
/// $\gamma/k_n$ fast, are damped in one step (backward Euler is L-stable).
#[allow(clippy::too_many_arguments)]
pub fn settle_implicit<F: FrictionModel>(
    sys: &mut System<F>,
    gamma: Real,
    dt0: Real,
    stop_ke: Real,
    max_time: Real,
    rule: &StopRule,
    params: &ImplicitParams,
    progress: &mut dyn FnMut(&Progress),
    start: (u64, Real),
) -> Result<RunSummary, SettleError> {
    let (mut steps, mut time) = start;
    let mut dt = dt0.clamp(params.dt_min, params.dt_max);
    let n = sys.n_mobile;
    let per = if F::FRICTION == Friction::Frictional {
        3
    } else {
        2
    };
    let dofs = DofMap::new(&vec![false; n], sys.pos.len() - n, per);
    let mut v_old: Vec<Vec2> = sys.vel.clone();
    let mut w_old: Vec<Real> = sys.spin.iter().map(|&w| F::value(w)).collect();
    let mut guess: Vec<Real> = Vec::new();
    let mut next_check = time + rule.check_interval;
    let mut check = StopCheck::new(rule, stop_ke, max_time);
    sys.skin = IMPLICIT_SKIN;
    sys.rebuild_neighbours();
    sys.compute_forces(0.0);
    let mut listed_at = sys.pos.clone();
    let mut pattern: Option<Pattern> = None;
    // the round-off of the forces: a contact's overlap carries about
    // eps X of the coordinates X, times k_n, over a few contacts
    let x_max = sys
        .pos
        .iter()
        .fold(sys.width, |m: Real, p| m.max(p.x.abs()).max(p.y.abs()));
    let round_off = 1e-12 + 400.0 * Real::EPSILON * x_max * sys.law.k_n;
    // the drift rate of the stop rule: a force error below a tenth of the
    // drag at it does not move the kinetic-energy checks
    let m_max = sys.mass[..n].iter().fold(0.0, |m: Real, &x| m.max(x));
    let v_stop = (2.0 * stop_ke / m_max.max(Real::MIN_POSITIVE)).sqrt();
    let mut rejected = false;
    let mut err_prev: Real = 0.0;
    let mut burst = MIN_BURST;
    'steps: loop {
        if pattern.as_ref().is_none_or(|p| p.list != sys.rebuilds) {
            pattern = Pattern::of(sys, &dofs);
        }
        let Some(pat) = pattern.as_ref() else {
            return Err(SettleError::Unstable {
                time,
                disk: 0,
                what: "the implicit step could not analyse its Jacobian",
                dt,
            });
        };
        // a force error g moves a disk by about g dt / gamma in the step:
        // a hundredth of the local error allowed, and below the stop rule
        // and a tenth of the drift rates of the last step (the relative
        // accuracy of the motion) or of the stop rule's, whichever is larger
        let v_now = v_old.iter().fold(0.0, |m: Real, v| m.max(v.norm()));
        let g_tol = (0.01 * params.tolerance * gamma / dt)
            .min(0.1 * gamma * v_stop.max(0.1 * v_now))
            .max(round_off);
        'advance: {
            let outcome = be_step(
                sys,
                &dofs,
                pat,
                &guess,
                gamma,
                dt,
                g_tol,
                params,
                (&v_old, &w_old),
            );
            let step = match outcome {
                Ok(step) => Some(step),
                Err(Reject::TooLong(err)) => {
                    count(|c| c.rejected_too_long += 1);
                    dt *= (0.9 * params.tolerance / err).clamp(0.1, 0.9);
                    rejected = true;
                    guess.clear();
                    continue 'steps;
                }
                Err(Reject::Newton) if 0.5 * dt >= EXPLICIT_BELOW * dt0 => {
                    count(|c| c.rejected_newton += 1);
                    dt *= 0.5;
                    guess.clear();
                    continue 'steps;
                }
                Err(Reject::Newton) => None,
            };
            let Some(step) = step else {
                // Newton cannot follow at steps near the explicit one (an
                // infinite-friction contact's tangential force jumps to zero
                // as it opens, so G is not continuous there): explicit steps
                // for a while, twice as long each time in a row
                count(|c| c.bursts += 1);
                Viscous { gamma }.steps(sys, dt0, burst);
                steps += burst;
                time += burst as Real * dt0;
                burst = (2 * burst).min(MAX_BURST);
                sys.rebuild_neighbours();
                listed_at.clone_from(&sys.pos);
                for i in 0..n {
                    v_old[i] = sys.vel[i];
                    w_old[i] = F::value(sys.spin[i]);
                }
                dt = 4.0 * EXPLICIT_BELOW * dt0;
                err_prev = 0.0;
                guess.clear();
                break 'advance;
            };
            burst = MIN_BURST;
            let (s, delta) = (step.state, step.delta);
            // local error: the change of the drift rate over the step
            let err = local_error(&s, &v_old, &w_old, dt);
            if err > params.tolerance && dt <= params.dt_min {
                return Err(SettleError::ToleranceUnreachable {
                    time,
                    tolerance: params.tolerance,
                    error: err,
                    dt_min: params.dt_min,
                });
            }
            if err > params.tolerance {
                count(|c| c.rejected_error += 1);
                // where a disk lands its drift rate jumps whatever the step, so
                // the error is first order in dt there: shorten in proportion
                dt *= (0.9 * params.tolerance / err).clamp(0.1, 0.9);
                rejected = true;
                guess.iter_mut().for_each(|d| *d *= 0.5);
                guess.clear();
                continue 'steps;
            }
            *sys = s;
            count(|c| c.accepted += 1);
            steps += 1;
            time += dt;
            for i in 0..n {
                v_old[i] = sys.vel[i];
                w_old[i] = F::value(sys.spin[i]);
            }
            let e = (err / params.tolerance).max(ERROR_FLOOR);
            let e_prev = (err_prev / params.tolerance).max(ERROR_FLOOR);
            let grow = (SAFETY * e.powf(-PI_A) * e_prev.powf(PI_B)).clamp(SHRINK_MIN, GROW_MAX);
            err_prev = err;
            // no growth right after a rejection (the step that was too long)
            let grow = if rejected { grow.min(1.0) } else { grow };
            rejected = false;
            let dt_next = (dt * grow).min(params.dt_max);
            // the guess of the next step: the same drift over its length
            guess = delta.iter().map(|d| d * dt_next / dt).collect();
            dt = dt_next;
            let moved = (0..n)
                .map(|i| (sys.pos[i] - listed_at[i]).norm())
                .fold(0.0, Real::max);
            if moved + params.max_move > 0.5 * sys.skin {
                sys.rebuild_neighbours();
                listed_at.clone_from(&sys.pos);
            }
        }
        sys.compute_forces(0.0);
        if time >= next_check {
            next_check = time + rule.check_interval;
            let max_ke = checked_max_kinetic_energy(sys, &Viscous { gamma }, time, dt)?;
            if let Some(end) = check.record(time, steps, max_ke, progress) {
                if std::env::var_os("ISOPILE_IMPLICIT_STATS").is_some() {
                    eprintln!("implicit: {:?}", STATS.with(|c| c.take()));
                }
                return end;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::{Integrator, Viscous, floor_disks, initial_disks};
    use crate::law::Frictionless;
    use crate::pile::{Dynamics, Recipe};

    /// J of the Newton iteration against central differences of the
    /// residual G, along random directions, on a pile mid-settling.
    #[test]
    fn the_newton_jacobian_is_the_derivative_of_the_residual() {
        let scene = Recipe {
            n: 60,
            width: 8,
            k_n: 1e4,
            dynamics: Dynamics::Viscous,
            ..Recipe::default()
        };
        let mut sys = System::<Frictionless>::new(
            8.0,
            &initial_disks(&scene.scene()),
            &floor_disks(8),
            scene.contact_law(),
            IMPLICIT_SKIN,
        );
        let v = Viscous { gamma: 5.0 };
        let dt_e = scene.time_step();
        for _ in 0..(30.0 / dt_e) as usize {
            v.step(&mut sys, dt_e);
        }
        assert!(sys.touching().len() > 50);
        let n = sys.n_mobile;
        let dofs = DofMap::new(&vec![false; n], 8, 2);
        for dt in [1e-3, 1e-1] {
            let base = sys.clone();
            let s0 = stepped(&base, &dofs, &vec![0.0; dofs.n_dof()], dt);
            let pat = Pattern::of(&s0, &dofs).unwrap();
            let jac = jacobian(&s0, &dofs, &pat, 5.0, dt, Prestress::On, &[]).unwrap();
            // J v by solving: compare J^{-1} (J_fd v) with v
            let mut rng = 12345u64;
            let dir: Vec<Real> = (0..dofs.n_dof())
                .map(|_| {
                    rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1);
                    ((rng >> 33) as Real / (1u64 << 31) as Real) - 0.5
                })
                .collect();
            let h = 1e-8;
            let g = |t: Real| {
                let d: Vec<Real> = dir.iter().map(|x| t * x).collect();
                let s = stepped(&base, &dofs, &d, dt);
                residual(&s, &dofs, &d, 5.0, dt)
            };
            let (gp, gm) = (g(h), g(-h));
            let jv: Vec<Real> = gp
                .iter()
                .zip(&gm)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            let mut b = Mat::from_fn(jv.len(), 1, |r, _| jv[r]);
            jac.solve(&pat, b.as_mut());
            let err = (0..dir.len())
                .map(|q| (b[(q, 0)] - dir[q]).abs())
                .fold(0.0, Real::max);
            assert!(
                err < 1e-5,
                "dt {dt}: J^-1 (J_fd v) differs from v by {err:e}"
            );
        }
    }
}
