use super::init::{floor_disks, initial_disks};
use super::system::{Integrator, Newtonian, System, Viscous};
use crate::law::{ContactLaw, Friction, FrictionModel, Frictional, Frictionless};
use crate::math::{Real, min_image, wrap_x};
use crate::pile::{
    Contact, Disk, Dynamics, Origin, Pile, Recipe, RunInfo, Scene, SceneError, SettleParams,
    StopRule,
};

/// Where a settling run is, reported at every check.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Simulated time.
    pub time: Real,
    /// Steps so far.
    pub steps: u64,
    /// Largest per-disk kinetic energy now.
    pub max_kinetic_energy: Real,
    /// The threshold.
    pub stop_ke: Real,
    /// The guard on simulated time.
    pub max_time: Real,
    /// Consecutive checks passed so far, and how many are needed.
    pub checks_passed: (u32, u32),
}

/// Why settling failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SettleError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// `max_time` passed before the pile settled.
    #[error(
        "the pile did not settle within max_time = {max_time:?} (stopped at t = {time:.4} after \
         {steps} steps): {}",
        not_settled_why(*max_kinetic, *stop_ke)
    )]
    NotSettled {
        /// The guard.
        max_time: Real,
        /// Simulated time reached.
        time: Real,
        /// Steps taken.
        steps: u64,
        /// Largest per-disk kinetic energy at the end.
        max_kinetic: Real,
        /// The threshold.
        stop_ke: Real,
    },
    /// `max_time` passed before the kinetic energy fell to the threshold
    /// where the quasi-static finish takes over.
    #[error(
        "the pile did not come to rest within max_time = {max_time:?} (stopped at t = {time:.4} \
         after {steps} steps): max kinetic energy {max_kinetic:e} never fell to finish_from = \
         {finish_from:e}, where the quasi-static finish would take over (the scene's stop_ke is \
         {stop_ke:e}); check its damping (gamma_n) or raise --max-time"
    )]
    NeverCalm {
        /// The guard.
        max_time: Real,
        /// Simulated time reached.
        time: Real,
        /// Steps taken.
        steps: u64,
        /// Largest per-disk kinetic energy at the end.
        max_kinetic: Real,
        /// The finish threshold.
        finish_from: Real,
        /// The scene's own stop threshold.
        stop_ke: Real,
    },
    /// The adaptive implicit step cannot keep its local error below the
    /// tolerance even at its smallest step (a tolerance far below what a
    /// landing disk allows): it would crawl on at that step for ever.
    #[error(
        "the implicit step cannot meet implicit_tol = {tolerance:e} sigma0 at t = {time}: its \
         local error is {error:.1e} sigma0 even at the smallest step, {dt_min:e}; raise \
         --implicit-tol (default 3e-4) or use --integrator explicit"
    )]
    ToleranceUnreachable {
        /// Simulated time.
        time: Real,
        /// The tolerance asked for, sigma0 per step.
        tolerance: Real,
        /// The local error at the smallest step, sigma0.
        error: Real,
        /// The smallest step.
        dt_min: Real,
    },
    /// The integration blew up.
    #[error(
        "the integration became unstable at t = {time} (disk {disk}: {what}); try a smaller --dt than {dt}"
    )]
    Unstable {
        /// Simulated time.
        time: Real,
        /// The first bad disk.
        disk: usize,
        /// What went wrong.
        what: &'static str,
        /// The step used.
        dt: Real,
    },
}

/// Why a settle that ran out of time did not stop: its kinetic energy, or
/// (below the threshold at the end) the consecutive checks the stop rule
/// asks for, which did not all fit before `max_time`.
fn not_settled_why(max_kinetic: Real, stop_ke: Real) -> String {
    if max_kinetic > stop_ke {
        format!(
            "max kinetic energy {max_kinetic:e} is still above stop_ke = {stop_ke:e}; raise \
             --max-time or --stop-ke"
        )
    } else {
        format!(
            "max kinetic energy {max_kinetic:e} is below stop_ke = {stop_ke:e} now, but not yet \
             for all the consecutive checks the stop rule asks for; raise --max-time"
        )
    }
}

/// A settled pile and what settling cost.
#[derive(Clone, Debug)]
pub struct Settled {
    /// The pile.
    pub pile: Pile,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
}

/// Summary of a run of [`settle_system`].
#[derive(Clone, Copy, Debug)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time.
    pub time: Real,
    /// Largest per-disk kinetic energy at the end.
    pub max_kinetic_energy: Real,
}

/// Settle `scene` with contact law `law`: build the initial configuration
/// and the floor, integrate under gravity with the law's friction model and
/// the equation of motion of `params` (explicit steps of `params.dt`) until
/// `params.stop` holds below `params.stop_ke`, and freeze the result as a
/// [`Pile`] whose origin records the three. `params.finish` and
/// `params.integrator` are not read: the DEM alone is the paper's
/// procedure, and `form::settle` the one that reads them.
///
/// The parts are first checked with the limits of a scene file
/// ([`Recipe::from_parts`], [`Recipe::validate`]). `progress` is called at
/// every check (the CLI draws a progress bar).
pub fn settle(
    scene: &Scene,
    law: &ContactLaw,
    params: &SettleParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    Recipe::from_parts(scene, law, params).validate()?;
    params.stop.validate()?;
    let mobile = initial_disks(scene);
    let floor = floor_disks(scene.width);
    let parts = (scene, law, params);
    let viscous = Viscous {
        gamma: params.gamma,
    };
    match (law.friction, params.dynamics) {
        (Friction::Frictionless, Dynamics::Newtonian) => {
            run::<Frictionless, _>(parts, Newtonian, &mobile, &floor, progress)
        }
        (Friction::Frictional, Dynamics::Newtonian) => {
            run::<Frictional, _>(parts, Newtonian, &mobile, &floor, progress)
        }
        (Friction::Frictionless, Dynamics::Viscous) => {
            run::<Frictionless, _>(parts, viscous, &mobile, &floor, progress)
        }
        (Friction::Frictional, Dynamics::Viscous) => {
            run::<Frictional, _>(parts, viscous, &mobile, &floor, progress)
        }
    }
}

/// Neighbour-list skin (sigma0).
pub const SKIN: Real = 0.1;

fn run<F: FrictionModel, I: Integrator>(
    (scene, law, params): (&Scene, &ContactLaw, &SettleParams),
    integrator: I,
    mobile: &[Disk],
    floor: &[Disk],
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    let dt = params.dt;
    let rule = &params.stop;
    let mut sys = System::<F>::new(scene.width as Real, mobile, floor, *law, SKIN);
    let summary = settle_system(
        &mut sys,
        &integrator,
        dt,
        params.stop_ke,
        params.max_time,
        rule,
        progress,
    )?;
    let run = RunInfo {
        steps: summary.steps,
        time: summary.time,
        dt,
        max_kinetic_energy: summary.max_kinetic_energy,
        stop_rule: rule.describe(params.stop_ke),
        finish: None,
    };
    let origin = Origin::Settled {
        scene: *scene,
        settle: *params,
        run,
    };
    Ok(Settled {
        pile: freeze(&sys, floor, origin),
        rebuilds: sys.rebuilds,
    })
}

/// Largest per-disk kinetic energy of `sys` (m0 g sigma0), or the first
/// disk with a non-finite state or below the floor line.
pub fn checked_max_kinetic_energy<F: FrictionModel, I: Integrator>(
    sys: &System<F>,
    integrator: &I,
    time: Real,
    dt: Real,
) -> Result<Real, SettleError> {
    let mut max_ke: Real = 0.0;
    for i in 0..sys.n_mobile {
        let ke = integrator.kinetic_energy(sys, i);
        let y = sys.pos[i].y;
        if !ke.is_finite() || !y.is_finite() {
            return Err(SettleError::Unstable {
                time,
                disk: i,
                what: "non-finite velocity or position",
                dt,
            });
        }
        if y < 0.0 {
            return Err(SettleError::Unstable {
                time,
                disk: i,
                what: "fell through the floor",
                dt,
            });
        }
        max_ke = max_ke.max(ke);
    }
    Ok(max_ke)
}

/// Integrate `sys` until the stop rule holds (or `max_time` passes).
pub fn settle_system<F: FrictionModel, I: Integrator>(
    sys: &mut System<F>,
    integrator: &I,
    dt: Real,
    stop_ke: Real,
    max_time: Real,
    rule: &StopRule,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunSummary, SettleError> {
    settle_system_from(sys, integrator, dt, stop_ke, max_time, rule, progress, 0)
}

/// [`settle_system`] continuing a run that has taken `steps_done` steps
/// already: time, the `max_time` guard and the summary count from the
/// start of the whole run (the settle-then-finish sequence resumes the DEM
/// after a finish that did not hold).
#[allow(clippy::too_many_arguments)]
pub fn settle_system_from<F: FrictionModel, I: Integrator>(
    sys: &mut System<F>,
    integrator: &I,
    dt: Real,
    stop_ke: Real,
    max_time: Real,
    rule: &StopRule,
    progress: &mut dyn FnMut(&Progress),
    steps_done: u64,
) -> Result<RunSummary, SettleError> {
    let check_steps = ((rule.check_interval / dt).round() as u64).max(1);
    let mut steps = steps_done;
    let mut check = StopCheck::new(rule, stop_ke, max_time);
    let bound = integrator.energy_bound(sys);
    // the last check comes at max_time, not up to a check interval after it
    let last = (max_time / dt).ceil() as u64;
    loop {
        let chunk = check_steps.min(last.saturating_sub(steps).max(1));
        integrator.steps(sys, dt, chunk);
        steps += chunk;
        let time = steps as Real * dt;
        let max_ke = checked_max_kinetic_energy(sys, integrator, time, dt)?;
        if let Some(b) = bound.filter(|&b| max_ke > b) {
            let disk = (0..sys.n_mobile)
                .find(|&i| integrator.kinetic_energy(sys, i) > b)
                .unwrap_or(0);
            return Err(SettleError::Unstable {
                time,
                disk,
                what: "kinetic energy beyond all the energy the pile had (the step gains energy)",
                dt,
            });
        }
        if let Some(end) = check.record(time, steps, max_ke, progress) {
            return end;
        }
    }
}

/// The stop rule applied check by check: counts the checks in a row whose
/// largest kinetic energy is below `stop_ke`, reports each to `progress`,
/// and ends the run when enough have passed or `max_time` is reached.
pub struct StopCheck<'a> {
    rule: &'a StopRule,
    stop_ke: Real,
    max_time: Real,
    passed: u32,
}

impl<'a> StopCheck<'a> {
    /// No check passed yet.
    pub fn new(rule: &'a StopRule, stop_ke: Real, max_time: Real) -> Self {
        Self {
            rule,
            stop_ke,
            max_time,
            passed: 0,
        }
    }

    /// A check at `time` after `steps` steps with largest per-disk
    /// kinetic energy `max_ke` (m0 g sigma0): `Some` with the run's end
    /// (settled, or not within `max_time`), `None` to go on.
    pub fn record(
        &mut self,
        time: Real,
        steps: u64,
        max_ke: Real,
        progress: &mut dyn FnMut(&Progress),
    ) -> Option<Result<RunSummary, SettleError>> {
        self.passed = if max_ke < self.stop_ke {
            self.passed + 1
        } else {
            0
        };
        progress(&Progress {
            time,
            steps,
            max_kinetic_energy: max_ke,
            stop_ke: self.stop_ke,
            max_time: self.max_time,
            checks_passed: (self.passed, self.rule.checks_in_a_row),
        });
        if self.passed >= self.rule.checks_in_a_row {
            return Some(Ok(RunSummary {
                steps,
                time,
                max_kinetic_energy: max_ke,
            }));
        }
        (time >= self.max_time).then_some(Err(SettleError::NotSettled {
            max_time: self.max_time,
            time,
            steps,
            max_kinetic: max_ke,
            stop_ke: self.stop_ke,
        }))
    }
}

/// Freeze a system into a [`Pile`] of origin `origin`: mobile x wrapped
/// into [0, L), contacts (overlap > 0) with their springs and periodic
/// images, the system's contact law.
pub fn freeze<F: FrictionModel>(sys: &System<F>, floor: &[Disk], origin: Origin) -> Pile {
    let n = sys.n_mobile;
    let width = sys.width;
    let mobile: Vec<Disk> = (0..n)
        .map(|i| Disk {
            x: wrap_x(sys.pos[i].x, width),
            y: sys.pos[i].y,
            radius: sys.radius[i],
            mass: sys.mass[i],
        })
        .collect();
    let contacts = sys
        .touching()
        .into_iter()
        .map(|(i, j, s)| {
            let (iu, ju) = (i as usize, j as usize);
            let a = &mobile[iu];
            let (xj, floor_j, jj) = if ju < n {
                (mobile[ju].center(), false, j)
            } else {
                (floor[ju - n].center(), true, j - n as u32)
            };
            let (dx, image) = min_image(a.x - xj.x, width);
            let l = (dx * dx + (a.y - xj.y).powi(2)).sqrt();
            let delta = sys.radius[iu] + sys.radius[ju] - l;
            Contact {
                i,
                j: jj,
                floor: floor_j,
                image,
                delta,
                s,
            }
        })
        .collect();
    Pile {
        width,
        floor: floor.to_vec(),
        mobile,
        contacts,
        law: sys.law,
        origin,
        isopile_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}
