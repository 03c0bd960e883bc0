use super::settle::{SettleError, checked_max_kinetic_energy, settle_system};
use super::system::{Integrator, Newtonian, System, Viscous};
use crate::law::{ContactLaw, Friction, FrictionModel, Frictional, Frictionless};
use crate::math::{Real, Vec2};
use crate::pile::{Dynamics, Pile, StopRule};

impl<F: FrictionModel> System<F> {
    /// The state of a saved pile, at rest, with every stored tangential
    /// spring restored (so the forces are those the pile was frozen with).
    pub fn from_pile(pile: &Pile, law: ContactLaw, skin: Real) -> Self {
        let mut sys = System::<F>::new(pile.width, &pile.mobile, &pile.floor, law, skin);
        let n = pile.mobile.len() as u32;
        for c in &pile.contacts {
            let (i, j) = if c.floor {
                (c.i, c.j + n)
            } else {
                (c.i.min(c.j), c.i.max(c.j))
            };
            let s = if !c.floor && c.i > c.j { -c.s } else { c.s };
            sys.set_spring(i, j, s);
        }
        sys.compute_forces(0.0);
        sys
    }
}

/// How the floor disk moves during the push.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RampShape {
    /// Constant velocity $|\delta r_0|/T$ (the paper's slow push).
    #[default]
    Linear,
    /// Velocity $(|\delta r_0|/T)(1 - \cos 2\pi t/T)$: zero at both ends, so
    /// the floor disk starts and stops without a jolt. A ramp much longer
    /// than the period of the softest modes leaves them almost unexcited
    /// (docs/convergence.md).
    Smooth,
}

impl RampShape {
    /// Fraction of the push done at $\tau = t/T \in [0, 1]$ and its
    /// derivative $d/d\tau$ (both dimensionless).
    pub fn profile(self, tau: Real) -> (Real, Real) {
        let tau = tau.clamp(0.0, 1.0);
        match self {
            RampShape::Linear => (tau, 1.0),
            RampShape::Smooth => {
                let w = 2.0 * std::f64::consts::PI;
                (tau - (w * tau).sin() / w, 1.0 - (w * tau).cos())
            }
        }
    }

    /// `linear` or `smooth`.
    pub fn as_str(self) -> &'static str {
        match self {
            RampShape::Linear => "linear",
            RampShape::Smooth => "smooth",
        }
    }
}

/// What the displacements of the pushed pile are measured from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Reference {
    /// The unpushed pile relaxed to the threshold before the push
    /// (PHYSICS.md): its leftover motion enters d.
    #[default]
    Relaxed,
    /// An unpushed copy of the pile integrated alongside from the moment the
    /// push starts: $d_i = (x_i - x_i^{twin})/|\delta r_0|$ at the same time.
    /// The pile's own leftover motion (slow modes still ringing from
    /// settling) is in both and cancels to first order, so the relaxation
    /// before the push need not remove it; twice the MD cost after the push.
    Twin,
}

impl Reference {
    /// `relaxed` or `twin`.
    pub fn as_str(self) -> &'static str {
        match self {
            Reference::Relaxed => "relaxed",
            Reference::Twin => "twin",
        }
    }
}

/// Which rule ended the relaxation after the push.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Every disk's kinetic energy below `stop_ke` (with a twin: the kinetic
    /// energy of the difference motion).
    KineticEnergy,
    /// The largest change of any $d_i$ over a check interval below
    /// `stop_dx`.
    Displacement,
}

impl StopReason {
    /// `kinetic_energy` or `displacement`.
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::KineticEnergy => "kinetic_energy",
            StopReason::Displacement => "displacement",
        }
    }
}

/// The slow push of one floor disk, in molecular dynamics (paper Sec. 4).
#[derive(Clone, Debug)]
pub struct PushParams {
    /// Floor disk pushed (index k, centred at $x = k + 1/2$).
    pub site: usize,
    /// Push $|\delta r_0|$ (sigma0); the paper's choice is $m_0/k_n$.
    pub push: Real,
    /// Duration of the push (sqrt(sigma0/g)): slow, since tangential
    /// springs are path dependent (PHYSICS.md).
    pub ramp: Real,
    /// Velocity profile of the push.
    pub ramp_shape: RampShape,
    /// Kinetic-energy threshold (m0 g sigma0) of the relaxation before the
    /// push, and of the one after it unless `stop_dx` is set. Must shrink
    /// with the push: the leftover velocity sets a position error.
    pub stop_ke: Real,
    /// If set, the relaxation after the push stops instead when the largest
    /// change of any $d_i = \delta r_i/|\delta r_0|$ over one check interval
    /// (dimensionless) stays below it.
    pub stop_dx: Option<Real>,
    /// What d is measured from.
    pub reference: Reference,
    /// Guard on the simulated time of each relaxation.
    pub max_time: Real,
    /// How the thresholds must hold: checks spaced `check_interval`,
    /// `checks_in_a_row` consecutive passes.
    pub rule: StopRule,
    /// Contact law simulated, and with its friction the friction model (the
    /// pile's by default; a frictional law on a frictionless pile is the
    /// frictional response of a frictionless pile, springs starting at 0).
    pub law: ContactLaw,
    /// Equation of motion and drag (the pile's settle's by default,
    /// [`Pile::dynamics`]).
    pub dynamics: Dynamics,
    /// Drag of the viscous equation.
    pub gamma: Real,
    /// Time step (the pile's by default).
    pub dt: Real,
    /// Integrate displacements from the pile's positions
    /// ([`System::anchor`]) rather than absolute coordinates (default
    /// `true`). Absolute coordinates of order L carry ~1e-15 sigma0 of
    /// round-off, which the contacts turn into force noise that keeps the
    /// soft modes wandering: it limits pushes far below $m_0/k_n$ at large
    /// $k_n$ (docs/convergence.md).
    pub anchored: bool,
}

impl PushParams {
    /// The paper's push for `pile` at `site`: $|\delta r_0| = m_0/k_n$ at
    /// constant velocity over 5 time units, relaxed to 1e-15 with the
    /// dynamics that made the pile, d measured from the relaxed unpushed
    /// pile.
    pub fn for_pile(pile: &Pile, site: usize) -> Self {
        Self {
            site,
            push: 1.0 / pile.law.k_n,
            ramp: 5.0,
            ramp_shape: RampShape::Linear,
            stop_ke: 1e-15,
            stop_dx: None,
            reference: Reference::Relaxed,
            max_time: 5000.0,
            rule: StopRule::default(),
            law: pile.law,
            dynamics: pile.dynamics(),
            gamma: pile.drag(),
            dt: push_time_step(pile),
            anchored: true,
        }
    }
}

/// The time step of the push MD: the settling rule of
/// [`Recipe::time_step`](crate::pile::Recipe::time_step) with the pile's own
/// lightest disk (Newtonian: $0.05\sqrt{m_{min}/k_n}$; an imported pile's
/// disks may be far lighter than the paper's $0.81\,m_0$), or the step the
/// pile was settled with when that lies within a factor 10 below it (for
/// an imported pile, the step of the recipe version 1 stood in for it,
/// [`Recipe::for_import`](crate::pile::Recipe::for_import), as it was).
pub fn push_time_step(pile: &Pile) -> Real {
    let rule = match pile.dynamics() {
        Dynamics::Newtonian => {
            let m_min = pile
                .mobile
                .iter()
                .map(|d| d.mass)
                .fold(Real::INFINITY, Real::min);
            0.05 * (m_min / pile.law.k_n).sqrt()
        }
        Dynamics::Viscous => 0.08 * pile.drag() / pile.law.k_n,
    };
    let run = match (pile.run(), pile.import_recipe()) {
        (Some(run), _) => run.dt,
        (None, Some(stand_in)) => stand_in.time_step(),
        (None, None) => Real::NAN,
    };
    if run.is_finite() && run <= rule && run >= 0.1 * rule {
        run
    } else {
        rule
    }
}

/// What the slow push did.
#[derive(Clone, Debug)]
pub struct PushOutcome {
    /// Displacement of every mobile disk divided by the push,
    /// $d_i = \delta r_i / |\delta r_0|$, measured from the relaxed unpushed
    /// pile or from its twin.
    pub d: Vec<Vec2>,
    /// Contacts (i, j) in the system numbering (floor disks follow the
    /// mobile ones) that opened during the push (with a twin: open in the
    /// pushed pile, closed in the twin).
    pub opened: Vec<(u32, u32)>,
    /// Contacts that closed during the push.
    pub closed: Vec<(u32, u32)>,
    /// Contacts that opened during the relaxation before the push (the
    /// pile as given against the relaxed one): none for a static pile.
    pub relax_opened: Vec<(u32, u32)>,
    /// Contacts that closed during the relaxation before the push.
    pub relax_closed: Vec<(u32, u32)>,
    /// Steps and simulated time of the relaxation before the push.
    pub pre_relax: (u64, Real),
    /// Steps and simulated time of the push and the relaxation after it
    /// (of one system; a twin doubles the work).
    pub push_relax: (u64, Real),
    /// Largest per-disk kinetic energy at the end (with a twin: of the
    /// difference motion), m0 g sigma0.
    pub max_kinetic_energy: Real,
    /// The rule that ended the relaxation after the push.
    pub stopped_by: StopReason,
    /// Largest change of any $d_i$ over the last check interval.
    pub last_change: Real,
    /// Estimate of how much more the largest $d_i$ would change if the run
    /// went on (dimensionless, like d): the largest change over the last
    /// `checks_in_a_row` checks against the largest over the
    /// `checks_in_a_row` before gives a decay ratio r per check, and the
    /// remaining change is about `largest of the last window * r / (1 - r)`
    /// (an upper estimate for a steady geometric decay). `None` when the
    /// changes no longer decay (a floor) or the run was too short.
    pub remaining_estimate: Option<Real>,
}

impl PushOutcome {
    /// $D_y = \sum_i |d_{iy}|$.
    pub fn d_y_sum(&self) -> Real {
        self.d.iter().map(|d| d.y.abs()).sum()
    }
}

/// Why a push failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PushError {
    /// The pile is one the readers refuse ([`crate::pile::check`]).
    #[error(transparent)]
    Pile(#[from] crate::pile::PileError),
    /// No such floor disk.
    #[error("push site {site} is out of range: the pile has floor disks 0..{n_floor}")]
    SiteOutOfRange {
        /// Requested site.
        site: usize,
        /// Number of floor disks.
        n_floor: usize,
    },
    /// A parameter outside its range.
    #[error("push parameter `{field}` must be positive and finite, got {value:?}")]
    Invalid {
        /// Name of the parameter.
        field: &'static str,
        /// Its value.
        value: Real,
    },
    /// A parameter beyond its limit.
    #[error("push parameter `{field}` = {value:?} {reason}")]
    Limit {
        /// Name of the parameter.
        field: &'static str,
        /// Its value.
        value: Real,
        /// The limit, in words.
        reason: &'static str,
    },
    /// A relaxation did not finish.
    #[error("relaxing the pile {stage} the push")]
    Relax {
        /// "before" or "after".
        stage: &'static str,
        /// Why.
        #[source]
        source: SettleError,
    },
    /// The displacement rule did not hold within `max_time`.
    #[error(
        "the pile did not relax after the push within max_time = {time}: the largest change of \
         d over a check interval is still {change:e}, above stop_dx = {stop_dx:e}; raise \
         --max-time or --stop-dx"
    )]
    NotRelaxed {
        /// Simulated time reached.
        time: Real,
        /// Largest change of d over the last check interval.
        change: Real,
        /// The threshold.
        stop_dx: Real,
    },
}

/// Largest push [`slow_push`] accepts, sigma0: half a diameter.
pub const MAX_PUSH: Real = 0.5;

/// Push floor disk `params.site` up by `params.push` over `params.ramp`,
/// in MD with the same contact law and integrator as settling, and measure
/// the displacements.
///
/// 1. Anchor the system (unless `anchored` is off) and relax the unpushed
///    pile to `stop_ke` (a pile settled to 1e-15 is still drifting); its
///    positions are the reference, or, with [`Reference::Twin`], an
///    unpushed copy starts here and is integrated alongside.
/// 2. Move the floor disk with the [`RampShape`] profile (its velocity
///    enters the contact damping and the spring increments), then hold it.
/// 3. Relax until the kinetic-energy rule holds, or the displacement rule
///    if `stop_dx` is set; $d_i = (x_i - x_i^{ref}) / |\delta r_0|$.
pub fn slow_push(pile: &Pile, params: &PushParams) -> Result<PushOutcome, PushError> {
    // a pile built or edited in code has not met the readers' check
    crate::pile::check(
        pile,
        &crate::pile::CheckOptions::default(),
        &crate::pile::FieldNames,
    )?;
    if params.site >= pile.floor.len() {
        return Err(PushError::SiteOutOfRange {
            site: params.site,
            n_floor: pile.floor.len(),
        });
    }
    for (field, value) in [
        ("push", params.push),
        ("ramp", params.ramp),
        ("stop_ke", params.stop_ke),
        ("stop_dx", params.stop_dx.unwrap_or(1.0)),
        ("max_time", params.max_time),
        ("dt", params.dt),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(PushError::Invalid { field, value });
        }
    }
    if params.push > MAX_PUSH {
        return Err(PushError::Limit {
            field: "push",
            value: params.push,
            reason: "is more than half a diameter (0.5 sigma0): not a small push; the linear \
                     response it checks is per unit push",
        });
    }
    for (field, t) in [("ramp", params.ramp), ("max_time", params.max_time)] {
        if (t / params.dt).is_nan() || t / params.dt > crate::pile::MAX_STEPS {
            return Err(PushError::Limit {
                field,
                value: t,
                reason: "over dt asks for more than 1e11 integration steps; shorten it or raise dt",
            });
        }
    }
    match (params.law.friction, params.dynamics) {
        (Friction::Frictionless, Dynamics::Newtonian) => {
            run::<Frictionless, _>(pile, params, Newtonian)
        }
        (Friction::Frictional, Dynamics::Newtonian) => {
            run::<Frictional, _>(pile, params, Newtonian)
        }
        (Friction::Frictionless, Dynamics::Viscous) => run::<Frictionless, _>(
            pile,
            params,
            Viscous {
                gamma: params.gamma,
            },
        ),
        (Friction::Frictional, Dynamics::Viscous) => run::<Frictional, _>(
            pile,
            params,
            Viscous {
                gamma: params.gamma,
            },
        ),
    }
}

/// Position of disk k: its displacement in an anchored system, else its
/// centre (sigma0).
fn here<F: FrictionModel>(sys: &System<F>, k: usize) -> Vec2 {
    match sys.displacements() {
        Some(u) => u[k],
        None => sys.pos[k],
    }
}

/// Touching pairs (i, j), sorted.
fn contacts<F: FrictionModel>(sys: &System<F>) -> Vec<(u32, u32)> {
    sys.touching().into_iter().map(|(i, j, _)| (i, j)).collect()
}

/// The contacts of the sorted list `from` missing in `to` (opened) and
/// those of `to` missing in `from` (closed).
type Changes = (Vec<(u32, u32)>, Vec<(u32, u32)>);
fn network_changes(from: &[(u32, u32)], to: &[(u32, u32)]) -> Changes {
    let missing = |a: &[(u32, u32)], b: &[(u32, u32)]| {
        a.iter()
            .filter(|c| b.binary_search(c).is_err())
            .copied()
            .collect()
    };
    (missing(from, to), missing(to, from))
}

/// Remaining change of the largest $d_i$ extrapolated from the decay of
/// the per-check changes `changes` (see [`PushOutcome::remaining_estimate`]).
fn remaining_estimate(changes: &[Real], window: usize) -> Option<Real> {
    let window = window.max(1);
    if changes.len() < 2 * window {
        return None;
    }
    let max = |s: &[Real]| s.iter().copied().fold(0.0, Real::max);
    let last = max(&changes[changes.len() - window..]);
    let before = max(&changes[changes.len() - 2 * window..changes.len() - window]);
    if !(before > 0.0 && last < before) {
        return None;
    }
    let r = (last / before).powf(1.0 / window as Real);
    Some(last * r / (1.0 - r))
}

fn run<F: FrictionModel, I: Integrator>(
    pile: &Pile,
    p: &PushParams,
    integrator: I,
) -> Result<PushOutcome, PushError> {
    let mut sys = System::<F>::from_pile(pile, p.law, 0.1);
    if p.anchored {
        sys.anchor();
    }
    let n = sys.n_mobile;
    let dt = p.dt;
    let given = contacts(&sys);
    let pre = settle_system(
        &mut sys,
        &integrator,
        dt,
        p.stop_ke,
        p.max_time,
        &p.rule,
        &mut |_| {},
    )
    .map_err(|source| PushError::Relax {
        stage: "before",
        source,
    })?;
    let reference: Vec<Vec2> = (0..n).map(|i| here(&sys, i)).collect();
    let before = contacts(&sys);
    let (relax_opened, relax_closed) = network_changes(&given, &before);
    let mut twin = (p.reference == Reference::Twin).then(|| sys.clone());
    let step_all = |sys: &mut System<F>, twin: &mut Option<System<F>>| {
        integrator.step(sys, dt);
        if let Some(t) = twin {
            integrator.step(t, dt);
        }
    };

    // the push
    let k = n + p.site;
    let start = here(&sys, k);
    let ramp_steps = ((p.ramp / dt).ceil() as u64).max(1);
    let v = p.push / (ramp_steps as Real * dt);
    for step in 1..=ramp_steps {
        let tau = step as Real / ramp_steps as Real;
        let (f, _) = p.ramp_shape.profile(tau);
        let (_, rate) = p.ramp_shape.profile(tau - 0.5 / ramp_steps as Real);
        let at = start + Vec2::new(0.0, p.push * f);
        if !sys.set_displacement(k, at) {
            sys.pos[k] = at;
        }
        sys.floor_vel[p.site] = Vec2::new(0.0, v * rate);
        step_all(&mut sys, &mut twin);
    }
    sys.floor_vel[p.site] = Vec2::zeros();

    // the relaxation after it, on the kinetic energy or on d
    let d_now = |sys: &System<F>, twin: &Option<System<F>>| -> Vec<Vec2> {
        (0..n)
            .map(|i| {
                let from = match twin {
                    Some(t) => here(t, i),
                    None => reference[i],
                };
                (here(sys, i) - from) / p.push
            })
            .collect()
    };
    let check_steps = ((p.rule.check_interval / dt).round() as u64).max(1);
    let mut d = d_now(&sys, &twin);
    let mut changes: Vec<Real> = Vec::new();
    let (mut steps, mut passed) = (0u64, 0u32);
    let (time, max_ke, stopped_by) = loop {
        for _ in 0..check_steps {
            step_all(&mut sys, &mut twin);
        }
        steps += check_steps;
        let time = steps as Real * dt;
        let after = |source| PushError::Relax {
            stage: "after",
            source,
        };
        let mut max_ke = checked_max_kinetic_energy(&sys, &integrator, time, dt).map_err(after)?;
        if let Some(t) = &twin {
            checked_max_kinetic_energy(t, &integrator, time, dt).map_err(after)?;
            max_ke = (0..n)
                .map(|i| {
                    let dv = sys.vel[i] - t.vel[i];
                    let dw = F::value(sys.spin[i]) - F::value(t.spin[i]);
                    0.5 * sys.mass[i] * dv.norm_squared() + 0.5 * sys.inertia(i) * dw * dw
                })
                .fold(0.0, Real::max);
        }
        let next = d_now(&sys, &twin);
        let change = next
            .iter()
            .zip(&d)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, Real::max);
        d = next;
        changes.push(change);
        let ok = match p.stop_dx {
            Some(tol) => change < tol,
            None => max_ke < p.stop_ke,
        };
        passed = if ok { passed + 1 } else { 0 };
        if passed >= p.rule.checks_in_a_row {
            let reason = if p.stop_dx.is_some() {
                StopReason::Displacement
            } else {
                StopReason::KineticEnergy
            };
            break (time, max_ke, reason);
        }
        if time >= p.max_time {
            return Err(match p.stop_dx {
                Some(stop_dx) => PushError::NotRelaxed {
                    time,
                    change,
                    stop_dx,
                },
                None => after(SettleError::NotSettled {
                    max_time: p.max_time,
                    time,
                    steps,
                    max_kinetic: max_ke,
                    stop_ke: p.stop_ke,
                }),
            });
        }
    };

    let now = contacts(&sys);
    let base = match &twin {
        Some(t) => contacts(t),
        None => before,
    };
    let (opened, closed) = network_changes(&base, &now);
    Ok(PushOutcome {
        d,
        opened,
        closed,
        relax_opened,
        relax_closed,
        pre_relax: (pre.steps, pre.time),
        push_relax: (steps + ramp_steps, time + ramp_steps as Real * dt),
        max_kinetic_energy: max_ke,
        stopped_by,
        last_change: *changes.last().unwrap_or(&0.0),
        remaining_estimate: remaining_estimate(&changes, p.rule.checks_in_a_row as usize),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both profiles go from 0 to the whole push; the smooth one starts and
    /// ends at rest, and its rate integrates to its fraction (midpoint rule).
    #[test]
    fn ramp_profiles_start_at_rest_and_end_at_the_push() {
        for shape in [RampShape::Linear, RampShape::Smooth] {
            assert_eq!(shape.profile(0.0).0, 0.0);
            assert!((shape.profile(1.0).0 - 1.0).abs() < 1e-15);
            let m = 10_000;
            let mut sum = 0.0;
            for i in 0..m {
                sum += shape.profile((i as Real + 0.5) / m as Real).1 / m as Real;
                let tau = (i + 1) as Real / m as Real;
                assert!(
                    (sum - shape.profile(tau).0).abs() < 1e-8,
                    "{shape:?} at {tau}"
                );
            }
        }
        let s = RampShape::Smooth;
        assert!(s.profile(0.0).1.abs() < 1e-15 && s.profile(1.0).1.abs() < 1e-15);
        assert!((s.profile(0.5).1 - 2.0).abs() < 1e-15);
        assert_eq!(s.profile(2.0), s.profile(1.0));
    }

    /// Changes decaying by 1/2 per check: windows of 4 give r = 1/2, and
    /// the tail after the largest change c of the last window is bounded by
    /// c (1/2 + 1/4 + ...) = c, which exceeds the true tail after the last
    /// change (1/128 (1/2 + ...) = 1/128).
    #[test]
    fn remaining_estimate_sums_a_geometric_tail() {
        let changes: Vec<Real> = (0..8).map(|k| 0.5f64.powi(k)).collect();
        let est = remaining_estimate(&changes, 4).unwrap();
        assert!((est - 1.0 / 16.0).abs() < 1e-12, "{est}");
        assert!(est >= 1.0 / 128.0);
        // a floor: no decay, no estimate
        assert_eq!(remaining_estimate(&[1e-7; 8], 4), None);
        assert_eq!(remaining_estimate(&changes[..5], 4), None);
    }
}
