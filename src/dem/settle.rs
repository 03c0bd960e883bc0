use serde::{Deserialize, Serialize};

use super::init::{floor_disks, initial_disks};
use super::system::{Integrator, Newtonian, System, Viscous};
use crate::law::{Friction, FrictionModel, Frictional, Frictionless};
use crate::math::{Real, min_image, wrap_x};
use crate::pile::{Contact, Disk, Dynamics, Pile, RunInfo, Scene, SceneError};

/// When a pile counts as settled.
///
/// Every disk's kinetic energy must stay below the threshold at
/// `checks_in_a_row` consecutive checks spaced by `check_interval` of
/// simulated time, so a slow collective oscillation that passes the test
/// for an instant does not stop the run (PHYSICS.md § The pile).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopRule {
    /// Simulated time between checks (sqrt(sigma0/g)).
    pub check_interval: Real,
    /// Consecutive checks that must pass.
    pub checks_in_a_row: u32,
}

impl Default for StopRule {
    /// Checks every 0.5 time units, 8 in a row: 4 time units below the
    /// threshold, longer than the period of the slowest vertical mode of a
    /// 20-layer pile at k_n >= 1e3 (about $2\pi \cdot 20/\sqrt{k_n}$).
    fn default() -> Self {
        Self {
            check_interval: 0.5,
            checks_in_a_row: 8,
        }
    }
}

impl StopRule {
    /// The rule in words, as recorded in the pile file.
    pub fn describe(&self, stop_ke: Real) -> String {
        format!(
            "max per-disk kinetic energy (translational + rotational) < {stop_ke:e} m0 g sigma0 \
             at {} consecutive checks spaced {} sqrt(sigma0/g)",
            self.checks_in_a_row, self.check_interval
        )
    }
}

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
         {steps} steps): max kinetic energy {max_kinetic:e} is still above stop_ke = \
         {stop_ke:e}; raise --max-time or --stop-ke"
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

/// Settle a scene: build the initial configuration and the floor, integrate
/// under gravity with the scene's friction model and equation of motion
/// until [`StopRule`] holds, and freeze the result as a [`Pile`].
///
/// `progress` is called at every check (the CLI draws a progress bar).
pub fn settle(
    scene: &Scene,
    rule: &StopRule,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    scene.validate()?;
    let mobile = initial_disks(scene);
    let floor = floor_disks(scene.width);
    match (scene.friction, scene.dynamics) {
        (Friction::Frictionless, Dynamics::Newtonian) => {
            run::<Frictionless, _>(scene, Newtonian, &mobile, &floor, rule, progress)
        }
        (Friction::Frictional, Dynamics::Newtonian) => {
            run::<Frictional, _>(scene, Newtonian, &mobile, &floor, rule, progress)
        }
        (Friction::Frictionless, Dynamics::Viscous) => run::<Frictionless, _>(
            scene,
            Viscous {
                gamma: scene.drag(),
            },
            &mobile,
            &floor,
            rule,
            progress,
        ),
        (Friction::Frictional, Dynamics::Viscous) => run::<Frictional, _>(
            scene,
            Viscous {
                gamma: scene.drag(),
            },
            &mobile,
            &floor,
            rule,
            progress,
        ),
    }
}

/// Neighbour-list skin (sigma0).
pub const SKIN: Real = 0.1;

fn run<F: FrictionModel, I: Integrator>(
    scene: &Scene,
    integrator: I,
    mobile: &[Disk],
    floor: &[Disk],
    rule: &StopRule,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    let law = scene.contact_law();
    let dt = scene.time_step();
    let mut sys = System::<F>::new(scene.width as Real, mobile, floor, law, SKIN);
    let summary = settle_system(
        &mut sys,
        &integrator,
        dt,
        scene.stop_ke,
        scene.max_time,
        rule,
        progress,
    )?;
    let run = RunInfo {
        steps: summary.steps,
        time: summary.time,
        dt,
        max_kinetic_energy: summary.max_kinetic_energy,
        stop_rule: rule.describe(scene.stop_ke),
        finish: None,
    };
    Ok(Settled {
        pile: freeze(&sys, floor, scene.clone(), run),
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
    loop {
        integrator.steps(sys, dt, check_steps);
        steps += check_steps;
        let time = steps as Real * dt;
        let max_ke = checked_max_kinetic_energy(sys, integrator, time, dt)?;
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

/// Freeze a system into a [`Pile`]: mobile x wrapped into [0, L), contacts
/// (overlap > 0) with their springs and periodic images.
pub fn freeze<F: FrictionModel>(
    sys: &System<F>,
    floor: &[Disk],
    scene: Scene,
    run: RunInfo,
) -> Pile {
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
        scene,
        run,
        isopile_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}
