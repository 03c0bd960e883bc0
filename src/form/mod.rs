//! Forming a pile: the DEM, then the quasi-static finish.
//!
//! Reads a [`Scene`]; produces a settled [`Pile`](crate::pile::Pile).
//! Entry point: [`settle`]. It sits above both [`crate::dem`] (which
//! advances time and knows nothing of stiffness matrices) and
//! [`crate::stiffness`] / [`crate::solve`] (which the finish needs); the
//! slow-push MD ([`crate::dem::slow_push`]) never comes here, so it stays an
//! independent check of the linear solve.
//!
//! Most of a DEM settle is spent after the contact network has frozen,
//! with the pile creeping towards the equilibrium of a network that no
//! longer changes (issue 12: at $k_n = 10^6$, 3.1 M steps to a kinetic
//! energy of $10^{-9}$ and 13.8 M to $10^{-15}$, with the same contacts).
//! The finish ([`Finish::Newton`]) stops the DEM once every disk's kinetic
//! energy stays below `finish_from` and solves that equilibrium directly
//! ([`newton`]); if the network changes on the way, or Newton fails, the
//! DEM goes on from where it stopped and the finish is tried again later.

mod newton;

pub use newton::{FinishError, FinishParams, NewtonOutcome, newton};

use crate::dem::{
    Integrator, Newtonian, Progress, SKIN, SettleError, Settled, StopRule, System, Viscous,
    floor_disks, freeze, initial_disks, settle_system_from,
};
use crate::law::{Friction, FrictionModel, Frictional, Frictionless};
use crate::math::Real;
use crate::pile::{DEFAULT_FINISH_FROM, Disk, Dynamics, Finish, FinishInfo, RunInfo, Scene};

/// How much lower the kinetic-energy threshold is set after a finish that
/// did not hold, before the next try.
pub const RETRY_FACTOR: Real = 1e-2;

/// Settle `scene` as its `finish` says: the DEM alone
/// ([`crate::dem::settle`]) for [`Finish::None`], or the DEM to
/// `finish_from` and then the quasi-static finish.
///
/// The finished pile is a static equilibrium of the contact law: its
/// velocities are zero (`run.max_kinetic_energy = 0`), its force and
/// torque imbalance at most [`FinishParams::tolerance`], and its contact
/// network the one the DEM had reached. `run.finish` records the attempt.
pub fn settle(
    scene: &Scene,
    rule: &StopRule,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    if scene.finish == Finish::None {
        return crate::dem::settle(scene, rule, progress);
    }
    scene.validate()?;
    let mobile = initial_disks(scene);
    let floor = floor_disks(scene.width);
    let viscous = Viscous {
        gamma: scene.drag(),
    };
    match (scene.friction, scene.dynamics) {
        (Friction::Frictionless, Dynamics::Newtonian) => {
            run::<Frictionless, _>(scene, Newtonian, &mobile, &floor, rule, progress)
        }
        (Friction::Frictional, Dynamics::Newtonian) => {
            run::<Frictional, _>(scene, Newtonian, &mobile, &floor, rule, progress)
        }
        (Friction::Frictionless, Dynamics::Viscous) => {
            run::<Frictionless, _>(scene, viscous, &mobile, &floor, rule, progress)
        }
        (Friction::Frictional, Dynamics::Viscous) => {
            run::<Frictional, _>(scene, viscous, &mobile, &floor, rule, progress)
        }
    }
}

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
    let params = FinishParams::default();
    let mut threshold = scene.finish_from.unwrap_or(DEFAULT_FINISH_FROM);
    let mut steps = 0u64;
    let mut retries = 0u32;
    loop {
        // the DEM to the threshold, or to the paper's stop if that is lower
        let stop = threshold.max(scene.stop_ke);
        let summary = settle_system_from(
            &mut sys,
            &integrator,
            dt,
            stop,
            scene.max_time,
            rule,
            progress,
            steps,
        )?;
        steps = summary.steps;
        if stop <= scene.stop_ke {
            // the DEM met the scene's own stop rule first
            let run = RunInfo {
                steps,
                time: summary.time,
                dt,
                max_kinetic_energy: summary.max_kinetic_energy,
                stop_rule: format!(
                    "{}; the quasi-static finish did not hold in {retries} attempt(s) down to \
                     {threshold:e}, so the DEM's own rule ended the run",
                    rule.describe(scene.stop_ke)
                ),
                finish: Some(FinishInfo {
                    method: "dem".into(),
                    from_ke: threshold,
                    iterations: 0,
                    residual: None,
                    retries,
                }),
            };
            return Ok(Settled {
                pile: freeze(&sys, floor, scene.clone(), run),
                rebuilds: sys.rebuilds,
            });
        }
        match newton(&sys, floor, &params) {
            Ok((done, outcome)) => {
                let run = RunInfo {
                    steps,
                    time: summary.time,
                    dt,
                    max_kinetic_energy: 0.0,
                    stop_rule: format!(
                        "{} (threshold of the quasi-static finish), then Newton to the static \
                         equilibrium of the contact network: force and torque imbalance at most \
                         {:e} m0 g, no contact opened or closed",
                        StopRule::describe(rule, threshold),
                        params.tolerance
                    ),
                    finish: Some(FinishInfo {
                        method: "newton".into(),
                        from_ke: threshold,
                        iterations: outcome.iterations,
                        residual: Some(outcome.residual),
                        retries,
                    }),
                };
                return Ok(Settled {
                    pile: freeze(&done, floor, scene.clone(), run),
                    rebuilds: sys.rebuilds,
                });
            }
            Err(_) => {
                retries += 1;
                threshold *= RETRY_FACTOR;
            }
        }
    }
}
