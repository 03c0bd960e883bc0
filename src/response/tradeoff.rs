//! What accuracy costs in time: every way isopile has to get the response
//! of one push site, timed, with its error against the refined direct solve
//! (`isopile tradeoff`).

use std::time::Instant;

use super::{
    Comparison, ResponseError, ResponseParams, Site, compare, push_floor_disk, stiffness_system,
    translational,
};
use crate::dem::{PushError, PushParams, SettleError, slow_push};
use crate::law::ContactLaw;
use crate::math::Real;
use crate::pile::{Finish, Pile, Scene, SettleParams};
use crate::solve::{SolveParams, conjugate_gradient};
use crate::stiffness::{Component, StiffnessParams};

/// Tolerances of the conjugate-gradient rows, $\|r\| \le tol\,\|b\|$.
pub const CG_TOLERANCES: [Real; 5] = [1e-4, 1e-6, 1e-8, 1e-10, 1e-12];

/// Knobs of [`tradeoff`].
#[derive(Clone, Debug, PartialEq)]
pub struct TradeoffParams {
    /// Stop thresholds of the MD rows (m0 g sigma0), one row each; empty:
    /// no MD rows. A threshold below the pile's round-off floor never holds
    /// and runs to `md_max_time`.
    pub md_stop_ke: Vec<Real>,
    /// Guard on each MD relaxation's simulated time (sqrt(sigma0/g)).
    pub md_max_time: Real,
    /// MD push in units of $m_0/k_n$ (the paper's push is 1).
    pub push: Real,
}

impl TradeoffParams {
    /// Refuse knobs that would make meaningless rows, before any work.
    pub fn validate(&self) -> Result<(), TradeoffError> {
        if let Some(&s) = self
            .md_stop_ke
            .iter()
            .find(|&&s| !(s.is_finite() && s > 0.0 && s <= 1.0))
        {
            return Err(TradeoffError::StopKe(s));
        }
        if !(self.push.is_finite() && self.push > 0.0) {
            return Err(TradeoffError::PushSize(self.push));
        }
        // in units of m0/k_n the push is its force k_n push, in m0 g
        if self.push < super::md_check::MIN_PUSH_FORCE {
            return Err(TradeoffError::PushTooSmall(self.push));
        }
        if !(self.md_max_time.is_finite() && self.md_max_time > 0.0) {
            return Err(TradeoffError::MaxTime(self.md_max_time));
        }
        Ok(())
    }
}

impl Default for TradeoffParams {
    fn default() -> Self {
        Self {
            md_stop_ke: vec![1e-9, 1e-12, 1e-15, 1e-18, 1e-21],
            md_max_time: 5000.0,
            push: 1.0,
        }
    }
}

/// One way of getting the response, and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct TradeoffRow {
    /// `direct LDL^T`, `direct LU`, `CG (Jacobi)` or `MD push`.
    pub method: &'static str,
    /// Its setting and what it did, in words.
    pub knob: String,
    /// [`Comparison::error_d`](super::Comparison::error_d) against the
    /// refined direct solve (NaN when the row has no answer).
    pub error_d: Real,
    /// [`Comparison::error_d_y`](super::Comparison::error_d_y), likewise.
    pub error_d_y: Real,
    /// Wall time (s).
    pub seconds: Real,
    /// Why a row has no answer (an MD run that did not settle).
    pub note: Option<String>,
}

/// Why the table could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TradeoffError {
    /// The reference, the refined direct solve, failed.
    #[error(transparent)]
    Reference(ResponseError),
    /// Another direct solve or the assembly for CG failed.
    #[error(transparent)]
    Response(#[from] ResponseError),
    /// The MD push parameters are refused.
    #[error(transparent)]
    Push(PushError),
    /// A stop threshold of the MD rows is not in (0, 1].
    #[error("--md-stop-ke: every threshold must be positive and at most 1 m0 g sigma0, got {0:?}")]
    StopKe(Real),
    /// The MD push is not positive and finite.
    #[error("--push must be positive and finite (units of m0/k_n), got {0:?}")]
    PushSize(Real),
    /// The MD push is below the round-off of the contact forces.
    #[error(
        "--push {0:?} m0/k_n: its force, {0:e} m0 g, is below the round-off of the contact forces \
         (about 1e-12 m0 g), so the MD rows would measure round-off; push at least 1e-12"
    )]
    PushTooSmall(Real),
    /// The MD time guard is not positive and finite.
    #[error("--md-max-time must be positive and finite, got {0:?}")]
    MaxTime(Real),
}

/// Stop thresholds (m0 g sigma0) of `isopile tradeoff --settle`.
pub const SETTLE_STOPS: [Real; 4] = [1e-9, 1e-11, 1e-13, 1e-15];

/// A pile settled again from scratch, by the DEM alone to one stop
/// threshold or with the quasi-static finish ([`resettle`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleRow {
    /// How the settle ended: [`Finish::None`] (the DEM to `stop_ke`) or
    /// [`Finish::Newton`] (the finish, tried from `stop_ke` =
    /// `finish_from`).
    pub finish: Finish,
    /// The stop threshold, or the finish's starting threshold (m0 g sigma0).
    pub stop_ke: Real,
    /// Contacts of the pile it made.
    pub contacts: usize,
    /// Coordination number $z$ of the pile it made.
    pub z: Real,
    /// $D_y$ of the push of the centre floor disk on that pile (the
    /// default response); `None` if the response fails (a floppy pile).
    pub d_y_center: Option<Real>,
    /// Simulated time of the settle.
    pub sim_time: Real,
    /// Wall time of the settle alone (s).
    pub seconds: Real,
}

/// The settles of `isopile tradeoff --settle`: the DEM alone to each of
/// [`SETTLE_STOPS`], then the quasi-static finish from the settle's
/// `finish_from` (default [`DEFAULT_FINISH_FROM`](crate::pile::DEFAULT_FINISH_FROM)).
pub fn settle_ends(params: &SettleParams) -> Vec<(Finish, Real)> {
    let finish_from = params.finish_from;
    SETTLE_STOPS
        .iter()
        .map(|&stop| (Finish::None, stop))
        .chain([(Finish::Newton, finish_from)])
        .collect()
}

/// Settle `scene` with `law` and `params` from scratch to `stop_ke` by the
/// DEM alone ([`Finish::None`]), or with the quasi-static finish from
/// `stop_ke` ([`Finish::Newton`]), and push the centre floor disk of the
/// pile it makes: what the threshold costs, and what $z$ and $D_y$ it gives.
pub fn resettle(
    (scene, law, params): (&Scene, &ContactLaw, &SettleParams),
    finish: Finish,
    stop_ke: Real,
) -> Result<SettleRow, SettleError> {
    let params = match finish {
        Finish::None => SettleParams {
            stop_ke,
            finish,
            ..*params
        },
        Finish::Newton => SettleParams {
            finish_from: stop_ke,
            finish,
            ..*params
        },
    };
    let t = Instant::now();
    let s = crate::form::settle(scene, law, &params, &mut |_| {})?;
    let seconds = t.elapsed().as_secs_f64();
    let d_y_center = push_floor_disk(&s.pile, &ResponseParams::default())
        .ok()
        .and_then(|r| r.d_y.first().copied());
    Ok(SettleRow {
        finish,
        stop_ke,
        contacts: s.pile.contacts.len(),
        z: s.pile.coordination(),
        d_y_center,
        sim_time: s.pile.run().map_or(0.0, |r| r.time),
        seconds,
    })
}

/// Every row of the table for the push of floor disk `site`: the direct
/// solve refined (the reference) and unrefined, conjugate gradients on the
/// same $K_{ff}$ at [`CG_TOLERANCES`] (symmetric $K$ only), and the MD push
/// at each of `params.md_stop_ke`. Errors are those of [`compare`].
pub fn tradeoff(
    pile: &Pile,
    site: u32,
    params: &TradeoffParams,
) -> Result<Vec<TradeoffRow>, TradeoffError> {
    let mut rows = Vec::new();
    let direct = ResponseParams {
        site: Site::Index(site),
        ..Default::default()
    };
    let t = Instant::now();
    let reference = push_floor_disk(pile, &direct).map_err(TradeoffError::Reference)?;
    let ref_seconds = t.elapsed().as_secs_f64();
    let d_ref = translational(&reference.d[0]);
    let method = if reference.diagnostics.symmetric {
        "direct LDL^T"
    } else {
        "direct LU"
    };
    let knob = format!("refined ({} steps)", reference.diagnostics.refinement_steps);
    let exact = compare(&d_ref, &d_ref);
    rows.push(TradeoffRow {
        error_d: 0.0,
        error_d_y: 0.0,
        ..row(method, knob, Some(exact), ref_seconds)
    });
    let unrefined = ResponseParams {
        solve: SolveParams {
            max_refinement: 0,
            ..Default::default()
        },
        ..direct
    };
    let t = Instant::now();
    let r = push_floor_disk(pile, &unrefined)?;
    let s = t.elapsed().as_secs_f64();
    let e = compare(&translational(&r.d[0]), &d_ref);
    rows.push(row(method, "no refinement".into(), Some(e), s));

    // conjugate gradients on the same K (symmetric positive definite case)
    let negative = reference.diagnostics.pivots.n_negative;
    if !reference.diagnostics.symmetric {
        rows.push(TradeoffRow {
            note: Some(
                "not run: K is not symmetric (tangential springs under prestress), and CG needs \
                 a symmetric K"
                    .into(),
            ),
            ..row("CG (Jacobi)", "-".into(), None, 0.0)
        });
    } else if negative > 0 {
        rows.push(TradeoffRow {
            note: Some(format!(
                "not run: K is indefinite ({negative} negative pivot(s): the pile is unstable \
                 under its prestress), and CG needs a positive definite K"
            )),
            ..row("CG (Jacobi)", "-".into(), None, 0.0)
        });
    } else {
        cg_rows(pile, site, &d_ref, &mut rows)?;
    }
    md_rows(pile, site, params, &d_ref, &mut rows)?;
    Ok(rows)
}

/// A row of the table: the errors of `e` (NaN without an answer, or
/// against a zero reference).
fn row(method: &'static str, knob: String, e: Option<Comparison>, seconds: Real) -> TradeoffRow {
    let of = |f: fn(&Comparison) -> Real| {
        e.map_or(Real::NAN, |e| if e.absolute { Real::NAN } else { f(&e) })
    };
    TradeoffRow {
        method,
        knob,
        error_d: of(|e| e.error_d),
        error_d_y: of(|e| e.error_d_y),
        seconds,
        note: None,
    }
}

/// The conjugate-gradient rows: Jacobi CG on the assembled $K_{ff}$ at
/// each of [`CG_TOLERANCES`], against `d_ref`.
fn cg_rows(
    pile: &Pile,
    site: u32,
    d_ref: &[[Real; 2]],
    rows: &mut Vec<TradeoffRow>,
) -> Result<(), TradeoffError> {
    for tol in CG_TOLERANCES {
        let t = Instant::now();
        let k = stiffness_system(pile, &StiffnessParams::default())?;
        let b = k.push_rhs(site).map_err(ResponseError::from)?;
        let out = conjugate_gradient(&k.ff, &b, tol, 20 * b.len());
        let s = t.elapsed().as_secs_f64();
        let d: Vec<[Real; 2]> = (0..pile.mobile.len() as u32)
            .map(
                |i| match (k.dofs.dof(i, Component::Ux), k.dofs.dof(i, Component::Uy)) {
                    (Some(a), Some(b)) => [out.x[a], out.x[b]],
                    _ => [0.0, 0.0],
                },
            )
            .collect();
        let knob = format!(
            "tol {tol:.0e}: {} iterations{}",
            out.iterations,
            if out.converged { "" } else { ", NOT converged" }
        );
        rows.push(row("CG (Jacobi)", knob, Some(compare(&d, d_ref)), s));
    }
    Ok(())
}

/// The MD rows: the push at each of `params.md_stop_ke`, against `d_ref`;
/// a run that does not settle is a row with a note.
fn md_rows(
    pile: &Pile,
    site: u32,
    params: &TradeoffParams,
    d_ref: &[[Real; 2]],
    rows: &mut Vec<TradeoffRow>,
) -> Result<(), TradeoffError> {
    for &stop in &params.md_stop_ke {
        let mut p = PushParams::for_pile(pile, site as usize);
        p.push = params.push / pile.law.k_n;
        p.stop_ke = stop;
        p.max_time = params.md_max_time;
        let t = Instant::now();
        let md = match slow_push(pile, &p) {
            Ok(md) => md,
            Err(e @ (PushError::Invalid { .. } | PushError::Limit { .. })) => {
                return Err(TradeoffError::Push(e));
            }
            Err(e) => {
                // NOTE: a threshold below the pile's round-off floor never
                // holds; report the row instead of failing the table.
                let knob = format!("stop_ke {stop:.0e}: did not settle");
                rows.push(TradeoffRow {
                    note: Some(format!("MD push at stop_ke {stop:.0e}: {e}")),
                    ..row("MD push", knob, None, t.elapsed().as_secs_f64())
                });
                continue;
            }
        };
        let s = t.elapsed().as_secs_f64();
        let d: Vec<[Real; 2]> = md.d.iter().map(|v| [v.x, v.y]).collect();
        let changed = md.opened.len() + md.closed.len();
        let knob = format!(
            "stop_ke {stop:.0e}{}",
            if changed > 0 {
                format!(", {changed} contacts changed")
            } else {
                String::new()
            }
        );
        rows.push(row("MD push", knob, Some(compare(&d, d_ref)), s));
    }
    Ok(())
}
