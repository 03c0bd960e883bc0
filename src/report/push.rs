//! The report of `isopile push`: the MD push against the linear solve.

use std::io::Write;
use std::path::Path;

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;

use crate::dem::{Reference, StopReason};
use crate::math::Real;
use crate::pile::{Equilibrium, Pile};
use crate::response::MdCheck;

/// What `isopile push` reports: the pile, the push, its outcome and its
/// [`Comparison`](crate::response::Comparison) with the linear response.
#[derive(Clone, Copy, Debug)]
pub struct PushReport<'a> {
    /// The pile file.
    pub path: &'a Path,
    /// The floor disk pushed.
    pub site: u32,
    /// The pile.
    pub pile: &'a Pile,
    /// Its force and torque balance before the push.
    pub equilibrium: &'a Equilibrium,
    /// The push simulated, what the MD did, and its $d$ against the
    /// linear $d$.
    pub check: &'a MdCheck,
    /// The linear solve's geometric part on.
    pub prestress: bool,
}

/// The JSON document of `isopile push --format json`.
pub fn push_json(w: &mut impl Write, r: &PushReport) -> Result<()> {
    let (path, site, eq, p, md) = (r.path, r.site, r.equilibrium, &r.check.params, &r.check.md);
    let c = &r.check.comparison;
    let changed = md.opened.len() + md.closed.len();
    let v = serde_json::json!({
        "pile": path.display().to_string(),
        "site": site,
        "push": p.push,
        "ramp": p.ramp,
        "ramp_shape": p.ramp_shape.as_str(),
        "stop_ke": p.stop_ke,
        "stop_dx": p.stop_dx,
        "stop_rule": md.stopped_by.as_str(),
        "reference": p.reference.as_str(),
        "anchored": p.anchored,
        "last_change_d": md.last_change,
        "remaining_change_d_estimate": md.remaining_estimate,
        "max_kinetic_energy": md.max_kinetic_energy,
        "max_force_imbalance": eq.max_force,
        "max_torque_imbalance": eq.max_torque,
        "tangential": r.check.frictional,
        "prestress": r.prestress,
        "D_y_md": c.d_y,
        "D_y_linear": c.d_y_reference,
        "relative_error_d": c.error_d,
        "relative_error_D_y": c.error_d_y,
        "max_disk_error": c.max_disk_error,
        "max_disk_error_id": c.max_disk,
        "contacts_changed": changed,
        "contacts_opened": md.opened.len(),
        "contacts_closed": md.closed.len(),
        "contacts_opened_before_push": md.relax_opened.len(),
        "contacts_closed_before_push": md.relax_closed.len(),
        "md_steps": md.pre_relax.0 + md.push_relax.0,
        "md_time": [md.pre_relax.1, md.push_relax.1],
        "md_seconds": r.check.md_seconds,
        "linear_seconds": r.check.linear_seconds,
    });
    writeln!(w, "{}", serde_json::to_string_pretty(&v)?)?;
    Ok(())
}

/// The largest relative error of d (and D_y) between the MD push and the
/// linear solve for which `push` says the linear regime holds. A push of
/// 1/k_n (the default) agrees to 1e-6 or better on the bundled piles; one
/// of half a diameter on a single disk is off by 49 %.
pub const LINEAR_AGREEMENT: Real = 1e-2;

/// The table of `isopile push`.
pub fn push_table(w: &mut impl Write, r: &PushReport) -> Result<()> {
    let (path, site, pile, eq) = (r.path, r.site, r.pile, r.equilibrium);
    let (p, md, c) = (&r.check.params, &r.check.md, &r.check.comparison);
    let (rel_d, rel_dy, worst) = (c.error_d, c.error_d_y, (c.max_disk_error, c.max_disk));
    let (dy_md, dy_lin) = (c.d_y, c.d_y_reference);
    let (md_seconds, linear_seconds) = (r.check.md_seconds, r.check.linear_seconds);
    let changed = md.opened.len() + md.closed.len();
    let kind = if c.absolute { "absolute" } else { "relative" };
    writeln!(w, "pile          {}", path.display())?;
    writeln!(
        w,
        "site          {site} (floor disk at x = {:.1})",
        pile.floor.get(site as usize).map_or(f64::NAN, |f| f.x)
    )?;
    writeln!(
        w,
        "balance       largest force imbalance of the pile {:.2e} m0 g, torque {:.2e} m0 g sigma0",
        eq.max_force, eq.max_torque
    )?;
    let after = match p.stop_dx {
        Some(tol) => format!("largest change of d per check < {tol:.0e}"),
        None => format!("KE < {:.0e}", p.stop_ke),
    };
    writeln!(
        w,
        "push          {:.3e} sigma0 = {:.3e} m0/k_n, {} ramp over {} time units; relaxed to KE < {:.0e} before, {after} after",
        p.push,
        p.push * pile.law.k_n,
        p.ramp_shape.as_str(),
        // short however small (1e-300, not 300 digits)
        if (1e-3..1e6).contains(&p.ramp) {
            format!("{}", p.ramp)
        } else {
            format!("{:e}", p.ramp)
        },
        p.stop_ke,
    )?;
    writeln!(
        w,
        "reference     {}{}",
        match p.reference {
            Reference::Relaxed => "the unpushed pile, relaxed",
            Reference::Twin => "an unpushed twin integrated alongside",
        },
        if p.anchored {
            ""
        } else {
            " (absolute coordinates)"
        }
    )?;
    writeln!(
        w,
        "relaxation    stopped by the {} rule after {:.1} + {:.1} time units: last change of d {:.1e} per check, remaining ~{}",
        match md.stopped_by {
            StopReason::KineticEnergy => "kinetic-energy",
            StopReason::Displacement => "displacement",
        },
        md.pre_relax.1,
        md.push_relax.1,
        md.last_change,
        md.remaining_estimate
            .map(|e| format!("{e:.1e}"))
            .unwrap_or_else(|| "? (changes not decaying)".into())
    )?;
    writeln!(
        w,
        "model         tangential {}, prestress {}",
        if r.check.frictional { "on" } else { "off" },
        if r.prestress {
            "on"
        } else {
            "off (of the linear solve: the MD always has the geometric part, so this \
             measures what leaving it out costs)"
        }
    )?;
    writeln!(
        w,
        "D_y           MD {dy_md:.6}   linear {dy_lin:.6}   {kind} error {rel_dy:.2e}"
    )?;
    writeln!(
        w,
        "d             {kind} L2 error {rel_d:.2e}, largest per-disk error {:.2e} (disk {})",
        worst.0, worst.1
    )?;
    let relaxed = md.relax_opened.len() + md.relax_closed.len();
    if relaxed > 0 {
        writeln!(
            w,
            "contacts      {} opened, {} closed while the pile relaxed before the push: it was \
             not static, so the MD pushes another network than the linear solve (settle it \
             further)",
            md.relax_opened.len(),
            md.relax_closed.len()
        )?;
    }
    // NOTE: an unchanged network is not enough: a push that is large
    // against the disks' own scale is nonlinear in the geometry alone
    let agrees = rel_d.max(rel_dy) <= LINEAR_AGREEMENT;
    if changed == 0 && relaxed == 0 && agrees {
        writeln!(
            w,
            "contacts      none opened or closed: the linear regime holds"
        )?;
    } else if changed == 0 && relaxed == 0 {
        writeln!(
            w,
            "contacts      none opened or closed, but the MD and the linear d differ by more \
             than {LINEAR_AGREEMENT:.0e}: the push is beyond the linear regime of the geometry \
             (use a smaller --push)"
        )?;
    } else if changed == 0 {
        writeln!(w, "contacts      none opened or closed during the push")?;
    } else {
        writeln!(
            w,
            "contacts      {} opened, {} closed during the push: the network changed, so the linear answer is not expected to match (use a smaller --push)",
            md.opened.len(),
            md.closed.len()
        )?;
    }
    writeln!(
        w,
        "time          MD {md_seconds:.2} s ({} + {} steps), linear {linear_seconds:.4} s ({:.0}x)",
        md.pre_relax.0,
        md.push_relax.0,
        md_seconds / linear_seconds.max(1e-9)
    )?;
    Ok(())
}
