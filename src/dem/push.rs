use super::settle::{SettleError, StopRule, settle_system};
use super::system::{Integrator, Newtonian, System, Viscous};
use crate::law::{ContactLaw, Friction, FrictionModel, Frictional, Frictionless};
use crate::math::{Real, Vec2};
use crate::pile::{Dynamics, Pile};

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

/// The slow push of one floor disk, in molecular dynamics (paper Sec. 4).
#[derive(Clone, Debug)]
pub struct PushParams {
    /// Floor disk pushed (index k, centred at $x = k + 1/2$).
    pub site: usize,
    /// Push $|\delta r_0|$ (sigma0); the paper's choice is $m_0/k_n$.
    pub push: Real,
    /// Duration of the push at constant velocity (sqrt(sigma0/g)): slow,
    /// since tangential springs are path dependent (PHYSICS.md).
    pub ramp: Real,
    /// Kinetic-energy threshold for the relaxations before and after the
    /// push (m0 g sigma0). Must shrink with the push: the leftover velocity
    /// sets a position error.
    pub stop_ke: Real,
    /// Guard on the simulated time of each relaxation.
    pub max_time: Real,
    /// How the threshold must hold.
    pub rule: StopRule,
    /// Friction model simulated (the pile's by default; `Frictional` on a
    /// frictionless pile is the frictional response of a frictionless pile,
    /// springs starting at 0).
    pub friction: Friction,
    /// Contact law simulated (the pile's by default).
    pub law: ContactLaw,
    /// Equation of motion and drag (the pile's scene by default).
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
    /// The paper's push for `pile` at `site`: $|\delta r_0| = m_0/k_n$, over
    /// 5 time units, relaxed to 1e-15 with the dynamics that made the pile.
    pub fn for_pile(pile: &Pile, site: usize) -> Self {
        Self {
            site,
            push: 1.0 / pile.law.k_n,
            ramp: 5.0,
            stop_ke: 1e-15,
            max_time: 5000.0,
            rule: StopRule::default(),
            friction: pile.scene.friction,
            law: pile.law,
            dynamics: pile.scene.dynamics,
            gamma: pile.scene.drag(),
            dt: pile.run.dt,
            anchored: true,
        }
    }
}

/// What the slow push did.
#[derive(Clone, Debug)]
pub struct PushOutcome {
    /// Displacement of every mobile disk divided by the push,
    /// $d_i = \delta r_i / |\delta r_0|$, measured from the relaxed unpushed
    /// pile.
    pub d: Vec<Vec2>,
    /// Contacts (i, j) in the system numbering (floor disks follow the
    /// mobile ones) that opened during the push.
    pub opened: Vec<(u32, u32)>,
    /// Contacts that closed during the push.
    pub closed: Vec<(u32, u32)>,
    /// Steps and simulated time of the relaxation before the push.
    pub pre_relax: (u64, Real),
    /// Steps and simulated time of the push and the relaxation after it.
    pub push_relax: (u64, Real),
    /// Largest per-disk kinetic energy at the end.
    pub max_kinetic_energy: Real,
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
    /// No such floor disk.
    #[error("push site {site} is out of range: the pile has floor disks 0..{n_floor}")]
    SiteOutOfRange {
        /// Requested site.
        site: usize,
        /// Number of floor disks.
        n_floor: usize,
    },
    /// A parameter outside its range.
    #[error("push parameter `{field}` must be positive and finite, got {value}")]
    Invalid {
        /// Name of the parameter.
        field: &'static str,
        /// Its value.
        value: Real,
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
}

/// Push floor disk `params.site` up by `params.push` at constant velocity
/// over `params.ramp`, in MD with the same contact law and integrator as
/// settling, and measure the displacements.
///
/// 1. Relax the unpushed pile to `stop_ke` (a pile settled to 1e-15 is
///    still drifting) and take its positions as the reference.
/// 2. Move the floor disk at $v = |\delta r_0| / T_{ramp}$ (its velocity
///    enters the contact damping and the spring increments), then hold it.
/// 3. Relax to `stop_ke` again; $d_i = (x_i - x_i^{ref}) / |\delta r_0|$.
pub fn slow_push(pile: &Pile, params: &PushParams) -> Result<PushOutcome, PushError> {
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
        ("dt", params.dt),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(PushError::Invalid { field, value });
        }
    }
    match (params.friction, params.dynamics) {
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

fn run<F: FrictionModel, I: Integrator>(
    pile: &Pile,
    p: &PushParams,
    integrator: I,
) -> Result<PushOutcome, PushError> {
    let mut sys = System::<F>::from_pile(pile, p.law, 0.1);
    let n = sys.n_mobile;
    let dt = p.dt;
    // both relaxations: the same integrator, threshold and rule
    let relax = |sys: &mut System<F>, stage: &'static str| {
        settle_system(
            sys,
            &integrator,
            dt,
            p.stop_ke,
            p.max_time,
            &p.rule,
            &mut |_| {},
        )
        .map_err(|source| PushError::Relax { stage, source })
    };
    if p.anchored {
        sys.anchor();
    }
    // positions relative to the origin of the frame (or absolute ones)
    let here = |sys: &System<F>, k: usize| match sys.displacements() {
        Some(u) => u[k],
        None => sys.pos[k],
    };
    let pre = relax(&mut sys, "before")?;
    let reference: Vec<Vec2> = (0..n).map(|i| here(&sys, i)).collect();
    let before: Vec<(u32, u32)> = sys.touching().into_iter().map(|(i, j, _)| (i, j)).collect();

    let k = n + p.site;
    let start = here(&sys, k);
    let ramp_steps = ((p.ramp / dt).ceil() as u64).max(1);
    let v = p.push / (ramp_steps as Real * dt);
    sys.floor_vel[p.site] = Vec2::new(0.0, v);
    for step in 1..=ramp_steps {
        let at = start + Vec2::new(0.0, p.push * (step as Real / ramp_steps as Real));
        if !sys.set_displacement(k, at) {
            sys.pos[k] = at;
        }
        integrator.step(&mut sys, dt);
    }
    sys.floor_vel[p.site] = Vec2::zeros();
    let post = relax(&mut sys, "after")?;

    let after: Vec<(u32, u32)> = sys.touching().into_iter().map(|(i, j, _)| (i, j)).collect();
    let opened = before
        .iter()
        .filter(|c| after.binary_search(c).is_err())
        .copied()
        .collect();
    let closed = after
        .iter()
        .filter(|c| before.binary_search(c).is_err())
        .copied()
        .collect();
    let d = (0..n)
        .map(|i| (here(&sys, i) - reference[i]) / p.push)
        .collect();
    Ok(PushOutcome {
        d,
        opened,
        closed,
        pre_relax: (pre.steps, pre.time),
        push_relax: (post.steps + ramp_steps, post.time + ramp_steps as Real * dt),
        max_kinetic_energy: post.max_kinetic_energy,
    })
}
