//! The MD push of one floor disk checked against the linear response of
//! the same pile (`isopile push`).

use std::time::Instant;

use super::{
    Comparison, ResponseError, ResponseParams, Site, compare, push_floor_disk, translational,
};
use crate::dem::{PushError, PushOutcome, PushParams, slow_push};
use crate::math::Real;
use crate::pile::{Dynamics, MIN_MASS, Pile};
use crate::stiffness::StiffnessParams;

/// Smallest push force $k_n |\delta r_0|$ (m0 g) the MD can tell from the
/// round-off of its contact forces.
pub const MIN_PUSH_FORCE: Real = 1e-12;

/// Particle-steps of one relaxation above which [`md_check`] warns that
/// the push may run for hours (about an hour at 3e7 particle-steps/s).
pub const LONG_PUSH_WORK: Real = 1e11;

/// What [`md_check`] found: the MD push, the linear response of the same
/// site, and how far apart they are.
#[derive(Clone, Debug)]
pub struct MdCheck {
    /// The push the MD simulated: the caller's, with the contact law (and
    /// its friction) of the model ([`StiffnessParams::dynamic_law`]).
    pub params: PushParams,
    /// What the MD did.
    pub md: PushOutcome,
    /// The MD's $d$ against the linear $d$ ([`compare`]).
    pub comparison: Comparison,
    /// The response has tangential springs.
    pub frictional: bool,
    /// Wall time of the MD (s).
    pub md_seconds: f64,
    /// Wall time of the linear solve (s).
    pub linear_seconds: f64,
}

/// Why the check could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MdCheckError {
    /// The linear response failed.
    #[error(transparent)]
    Linear(ResponseError),
    /// The push is too small for the MD to resolve.
    #[error(
        "--push {push:?}: its force k_n push = {:.1e} m0 g is below the round-off of the contact \
         forces (about 1e-12 m0 g); push at least {:.1e} sigma0",
        push * k_n,
        MIN_PUSH_FORCE / k_n
    )]
    TooSmall {
        /// The push (sigma0).
        push: Real,
        /// The pile's normal stiffness.
        k_n: Real,
    },
    /// A Newtonian MD push of an undamped law: the pile cannot relax.
    #[error(
        "the pile's contact law has no normal damping (gamma_n = {gamma_n}): a Newtonian MD push \
         never relaxes, so the MD cannot check the linear response (give the pile file's \
         law.gamma_n a positive value, e.g. the settle default 2 sqrt(k_n))"
    )]
    Undamped {
        /// The law's normal damping.
        gamma_n: Real,
    },
    /// The MD push failed.
    #[error(transparent)]
    Push(PushError),
    /// The linear solve returned no field.
    #[error("no response")]
    NoResponse,
}

/// Push floor disk `params.site` of `pile` slowly in MD (`params`, its
/// friction and law replaced by the model's) and compare the displacement
/// field with the linear response under `stiffness`. `warn` hears, before
/// the MD runs, when the motion the stop rule still allows at
/// `params.stop_ke` is not small against the push (the rule then no longer
/// bounds the MD's error).
pub fn md_check(
    pile: &Pile,
    stiffness: StiffnessParams,
    mut params: PushParams,
    warn: &mut dyn FnMut(String),
) -> Result<MdCheck, MdCheckError> {
    let t = Instant::now();
    let lin = push_floor_disk(
        pile,
        &ResponseParams {
            stiffness,
            site: Site::Index(params.site as u32),
            ..Default::default()
        },
    )
    .map_err(MdCheckError::Linear)?;
    let linear_seconds = t.elapsed().as_secs_f64();
    let (p, k_n) = (&params, pile.law.k_n);
    if p.push.is_finite() && p.push > 0.0 && p.push * k_n < MIN_PUSH_FORCE {
        return Err(MdCheckError::TooSmall { push: p.push, k_n });
    }
    if p.dynamics == Dynamics::Newtonian && (p.law.gamma_n.is_nan() || p.law.gamma_n <= 0.0) {
        return Err(MdCheckError::Undamped {
            gamma_n: p.law.gamma_n,
        });
    }
    // PHYSICS.md: the leftover motion at the stop threshold sets a position
    // error, about the amplitude of a contact spring holding that energy
    let leftover = (2.0 * p.stop_ke / k_n).sqrt();
    if p.push.is_finite() && p.push > 0.0 && leftover > 1e-2 * p.push {
        warn(format!(
            "at --stop-ke {:e} a disk may stop while still moving with an amplitude of up to \
             sqrt(2 stop_ke/k_n) = {leftover:.1e} sigma0, which is not small against the push \
             {:.1e}: the stop rule no longer bounds the error of the MD's d (up to {:.0e} of it; \
             from a static pile it is usually far smaller, set by how slowly the push ramps, \
             and the error measured is printed below); for a bound of 1e-2, lower --stop-ke to \
             about {:.0e}",
            p.stop_ke,
            p.push,
            leftover / p.push,
            0.5 * k_n * (1e-2 * p.push).powi(2)
        ));
    }
    // NOTE: a relaxation stops at max_time at the latest; its work is
    // steps x disks, at some 3e7 particle-steps/s. Said when the step is
    // far below the settle rule for the paper's lightest disk (a light
    // disk, or --dt), not for a stiff pile at its usual step.
    let work = p.max_time / p.dt * pile.mobile.len() as Real;
    let usual = 0.05 * (MIN_MASS / k_n).sqrt();
    let valid = p.dt.is_finite() && p.dt > 0.0 && p.max_time.is_finite();
    if valid && work > LONG_PUSH_WORK && p.dt < 0.1 * usual && p.dynamics == Dynamics::Newtonian {
        warn(format!(
            "each relaxation of this push may take up to {:.1e} steps of dt = {:e} for {} disks \
             (max_time = {}): hours, with nothing printed meanwhile; a dt this small comes from \
             the lightest disk (mass {:e} m0) or --dt",
            p.max_time / p.dt,
            p.dt,
            pile.mobile.len(),
            p.max_time,
            pile.mobile
                .iter()
                .map(|d| d.mass)
                .fold(Real::INFINITY, Real::min)
        ));
    }
    let frictional = stiffness.frictional(pile.law.friction);
    params.law = stiffness.dynamic_law(pile.law.friction, &pile.law);
    let t = Instant::now();
    let md = slow_push(pile, &params).map_err(MdCheckError::Push)?;
    let relaxed = md.relax_opened.len() + md.relax_closed.len();
    if relaxed > 0 {
        warn(format!(
            "{} contact(s) opened and {} closed while the pile relaxed before the push: the pile \
             is not static, so the MD and the linear solve see different contact networks",
            md.relax_opened.len(),
            md.relax_closed.len()
        ));
    }
    let md_seconds = t.elapsed().as_secs_f64();
    let d_lin = lin.d.first().ok_or(MdCheckError::NoResponse)?;
    let d_md: Vec<[Real; 2]> = md.d.iter().map(|v| [v.x, v.y]).collect();
    let comparison = compare(&d_md, &translational(d_lin));
    Ok(MdCheck {
        params,
        md,
        comparison,
        frictional,
        md_seconds,
        linear_seconds,
    })
}
