//! Forming a pile: the DEM, then the quasi-static finish.
//!
//! Reads a [`Scene`], its [`ContactLaw`] and [`SettleParams`]; produces a
//! settled [`Pile`](crate::pile::Pile).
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

mod implicit;
mod newton;

pub use implicit::{IMPLICIT_SKIN, ImplicitParams, settle_implicit};
pub use newton::{FinishError, FinishParams, NewtonOutcome, newton};

use crate::dem::{
    Integrator, Newtonian, Progress, RunSummary, SKIN, SettleError, Settled, StopRule, System,
    Viscous, floor_disks, freeze, initial_disks, settle_system_from,
};
use crate::law::{ContactLaw, Friction, FrictionModel, Frictional, Frictionless};
use crate::math::Real;
use crate::pile::{
    Disk, Dynamics, Finish, FinishInfo, Origin, Recipe, RunInfo, Scene, SettleParams,
};

/// How much lower the kinetic-energy threshold is set after a finish that
/// did not hold, before the next try.
pub const RETRY_FACTOR: Real = 1e-2;

/// How the DEM advances between finish attempts: the explicit integrators
/// of [`crate::dem`] at the scene's fixed step, or the implicit viscous
/// step ([`settle_implicit`]).
enum Stepper<I: Integrator> {
    Explicit(I),
    Implicit { gamma: Real, params: ImplicitParams },
}

impl<I: Integrator> Stepper<I> {
    /// Integrate until every disk's kinetic energy stays below `stop`,
    /// continuing a run at `(steps, time)`.
    #[allow(clippy::too_many_arguments)]
    fn advance<F: FrictionModel>(
        &self,
        sys: &mut System<F>,
        dt: Real,
        stop: Real,
        max_time: Real,
        rule: &StopRule,
        progress: &mut dyn FnMut(&Progress),
        at: (u64, Real),
    ) -> Result<RunSummary, SettleError> {
        match self {
            Stepper::Explicit(integrator) => {
                settle_system_from(sys, integrator, dt, stop, max_time, rule, progress, at.0)
            }
            Stepper::Implicit { gamma, params } => {
                settle_implicit(sys, *gamma, dt, stop, max_time, rule, params, progress, at)
            }
        }
    }

    fn describe(&self, dt: Real) -> String {
        match self {
            Stepper::Explicit(_) => String::new(),
            Stepper::Implicit { params, .. } => format!(
                "; the viscous equation by backward Euler with an adaptive step (local error \
                 {:e} sigma0 per step, at most {} time units; from dt = {dt:e})",
                params.tolerance, params.dt_max
            ),
        }
    }
}

/// Settle `scene` with contact law `law` by `params`: the DEM (explicit,
/// or for viscous settles the implicit step of [`settle_implicit`] unless
/// `params.integrator` is explicit), to `stop_ke` for [`Finish::None`], or
/// to `finish_from` and then the quasi-static finish.
///
/// The finished pile is a static equilibrium of the contact law: its
/// velocities are zero (`run.max_kinetic_energy = 0`), its force and
/// torque imbalance at most [`FinishParams::tolerance`], and its contact
/// network the one the DEM had reached. `run.finish` records the attempt.
/// The parts are first checked with the limits of a scene file
/// ([`Recipe::from_parts`]).
pub fn settle(
    scene: &Scene,
    law: &ContactLaw,
    params: &SettleParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    let implicit = params.is_implicit(law);
    if params.finish == Finish::None && !implicit {
        return crate::dem::settle(scene, law, params, progress);
    }
    Recipe::from_parts(scene, law, params).validate()?;
    params.stop.validate()?;
    let mobile = initial_disks(scene);
    let floor = floor_disks(scene.width);
    let parts = (scene, law, params);
    let viscous = Viscous {
        gamma: params.gamma,
    };
    let stepped = |stepper, progress: &mut dyn FnMut(&Progress)| {
        by_friction(parts, stepper, &mobile, &floor, progress)
    };
    match (params.dynamics, implicit) {
        (Dynamics::Newtonian, _) => by_friction(
            parts,
            Stepper::Explicit(Newtonian),
            &mobile,
            &floor,
            progress,
        ),
        (Dynamics::Viscous, false) => stepped(Stepper::Explicit(viscous), progress),
        (Dynamics::Viscous, true) => stepped(
            Stepper::Implicit {
                gamma: params.gamma,
                params: ImplicitParams {
                    tolerance: params.implicit_tol,
                    ..ImplicitParams::default()
                },
            },
            progress,
        ),
    }
}

/// The three parts of a settle.
type Parts<'a> = (&'a Scene, &'a ContactLaw, &'a SettleParams);

/// [`run`] with the friction model of the law, resolved at compile time.
fn by_friction<I: Integrator>(
    parts: Parts<'_>,
    stepper: Stepper<I>,
    mobile: &[Disk],
    floor: &[Disk],
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    match parts.1.friction {
        Friction::Frictionless => run::<Frictionless, I>(parts, stepper, mobile, floor, progress),
        Friction::Frictional => run::<Frictional, I>(parts, stepper, mobile, floor, progress),
    }
}

fn run<F: FrictionModel, I: Integrator>(
    (scene, law, settle): Parts<'_>,
    stepper: Stepper<I>,
    mobile: &[Disk],
    floor: &[Disk],
    progress: &mut dyn FnMut(&Progress),
) -> Result<Settled, SettleError> {
    let dt = settle.dt;
    let rule = &settle.stop;
    let mut sys = System::<F>::new(scene.width as Real, mobile, floor, *law, SKIN);
    let params = FinishParams::default();
    let finishing = settle.finish == Finish::Newton;
    let mut threshold = if finishing {
        settle.finish_from
    } else {
        settle.stop_ke
    };
    let origin = |run| Origin::Settled {
        scene: *scene,
        settle: *settle,
        run,
    };
    let mut at = (0u64, 0.0);
    let mut retries = 0u32;
    let how = stepper.describe(dt);
    loop {
        // the DEM to the threshold, or to the paper's stop if that is lower
        let stop = threshold.max(settle.stop_ke);
        let summary = stepper
            .advance(&mut sys, dt, stop, settle.max_time, rule, progress, at)
            .map_err(|e| match e {
                SettleError::NotSettled {
                    max_time,
                    time,
                    steps,
                    max_kinetic,
                    stop_ke,
                } if stop > settle.stop_ke => SettleError::NeverCalm {
                    max_time,
                    time,
                    steps,
                    max_kinetic,
                    finish_from: stop_ke,
                    stop_ke: settle.stop_ke,
                },
                e => e,
            })?;
        at = (summary.steps, summary.time);
        let mean_dt = if summary.steps > 0 {
            summary.time / summary.steps as Real
        } else {
            dt
        };
        if stop <= settle.stop_ke {
            // the DEM met the scene's own stop rule
            let run = RunInfo {
                steps: summary.steps,
                time: summary.time,
                dt: mean_dt,
                max_kinetic_energy: summary.max_kinetic_energy,
                stop_rule: if finishing {
                    format!(
                        "{}{how}; the quasi-static finish did not hold in {retries} attempt(s) \
                         down to {threshold:e}, so the DEM's own rule ended the run",
                        rule.describe(settle.stop_ke)
                    )
                } else {
                    format!("{}{how}", rule.describe(settle.stop_ke))
                },
                finish: finishing.then(|| FinishInfo {
                    method: "dem".into(),
                    from_ke: threshold,
                    iterations: 0,
                    residual: None,
                    stored_imbalance: None,
                    retries,
                }),
            };
            return Ok(Settled {
                pile: freeze(&sys, floor, origin(run)),
                rebuilds: sys.rebuilds,
            });
        }
        match newton(&sys, floor, &params) {
            Ok((done, outcome)) => {
                let run = RunInfo {
                    steps: summary.steps,
                    time: summary.time,
                    dt: mean_dt,
                    max_kinetic_energy: 0.0,
                    stop_rule: format!(
                        "{}{how} (threshold of the quasi-static finish), then Newton to the \
                         static equilibrium of the contact network: force and torque imbalance at \
                         most {:e} m0 g, no contact opened or closed",
                        rule.describe(threshold),
                        params.tolerance
                    ),
                    finish: Some(FinishInfo {
                        method: "newton".into(),
                        from_ke: threshold,
                        iterations: outcome.iterations,
                        residual: Some(outcome.residual),
                        stored_imbalance: None,
                        retries,
                    }),
                };
                let mut pile = freeze(&done, floor, origin(run));
                // What the written coordinates hold: the balance Newton
                // found, up to their rounding to doubles (k_n ulp(x)).
                let stored = stored_imbalance(&pile);
                if let Origin::Settled { run, .. } = &mut pile.origin {
                    if let Some(f) = &mut run.finish {
                        f.stored_imbalance = stored;
                    }
                    if let Some(e) = stored {
                        run.stop_rule.push_str(&format!(
                            " (in the displacements Newton solved for; the written \
                             coordinates, rounded to doubles, hold it to {e:.1e} m0 g)"
                        ));
                    }
                }
                return Ok(Settled {
                    pile,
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

/// The largest force or torque imbalance of `pile` as stored, m0 g (the
/// [`Equilibrium`](crate::pile::Equilibrium) every analysis reports);
/// `None` if the pile does not pass its check.
fn stored_imbalance(pile: &crate::pile::Pile) -> Option<Real> {
    let r = crate::pile::check(
        pile,
        &crate::pile::CheckOptions::default(),
        &crate::pile::FieldNames,
    )
    .ok()?;
    Some(r.equilibrium.max_force.max(r.equilibrium.max_torque))
}
