//! The reports of `isopile respond`: its table, its JSON document and its
//! `--out` files.

use std::io::Write;
use std::path::Path;

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;

use super::OutputSet;
use crate::pile::{Loaded, Pile};
use crate::response::{Body, Maps, Method, Response};

/// The lines `isopile respond` prints on stderr about a response `r`: a
/// note when the one site pushed moves nothing, and a warning when $K$ is
/// indefinite (negative pivots: unstable under its prestress).
pub fn response_notes(r: &Response) -> Vec<String> {
    let mut lines = Vec::new();
    if let [site] = r.sites[..] {
        if r.d_y[0] == 0.0 {
            lines.push(format!(
                "note: floor disk {site} touches no mobile disk (or only rattlers), so its push moves \
                 nothing and D_y = 0; try another --site, or --site all"
            ));
        }
    }
    let p = &r.diagnostics.pivots;
    if p.n_negative > 0 {
        let what = p.first_negative.map(|q| {
            let (i, c) = r.dofs.owner(q);
            format!(" (the first at {} of mobile disk {i})", c.as_str())
        });
        lines.push(format!(
            "warning: the stiffness matrix is indefinite: {} negative pivot(s){}; the pile is \
             unstable under its prestress, so its linear response is not a static response \
             (compare with --prestress off)",
            p.n_negative,
            what.unwrap_or_default()
        ));
    }
    lines
}

/// Write the response `r` of `pile` and its maps `m` into `dir`: `d.csv`
/// (`id, x, y, d_x, d_y, d_theta`, with a leading `site` column for several
/// sites) and `maps.csv` (`x, y, d_y_hat, delta_x, delta_y, disks` per
/// sigma0 bin), both or neither.
pub fn write_response_files(dir: &Path, pile: &Pile, r: &Response, m: &Maps) -> Result<()> {
    let mut set = OutputSet::new();
    set.dir(dir)?;
    let all = r.sites.len() > 1;
    set.file(&dir.join("d.csv"), |w| {
        let mut c = csv::Writer::from_writer(w);
        if all {
            c.write_record(["site", "id", "x", "y", "d_x", "d_y", "d_theta"])?;
        } else {
            c.write_record(["id", "x", "y", "d_x", "d_y", "d_theta"])?;
        }
        for (s, &site) in r.sites.iter().enumerate() {
            for (i, disk) in pile.mobile.iter().enumerate() {
                let d = r.d[s][i];
                let mut row = Vec::with_capacity(7);
                if all {
                    row.push(site.to_string());
                }
                row.extend([i.to_string(), disk.x.to_string(), disk.y.to_string()]);
                row.extend(d.iter().map(|v| v.to_string()));
                c.write_record(&row)?;
            }
        }
        c.flush()?;
        Ok(())
    })?;
    set.file(&dir.join("maps.csv"), |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["x", "y", "d_y_hat", "delta_x", "delta_y", "disks"])?;
        for iy in 0..m.ny {
            for ix in 0..m.nx {
                let b = iy * m.nx + ix;
                c.write_record([
                    (m.x0 + ix as f64 + 0.5).to_string(),
                    (iy as f64 + 0.5).to_string(),
                    m.d_y_hat[b].to_string(),
                    m.delta_x[b].to_string(),
                    m.delta_y[b].to_string(),
                    m.count[b].to_string(),
                ])?;
            }
        }
        c.flush()?;
        Ok(())
    })?;
    set.commit()?;
    Ok(())
}

fn secs(d: std::time::Duration) -> f64 {
    d.as_secs_f64()
}

fn body(b: Body) -> String {
    match b {
        Body::Mobile(j) => format!("mobile {j}"),
        Body::Floor(k) => format!("floor {k}"),
    }
}

/// The table `isopile respond` prints for the response `r` of the pile
/// `loaded` read from `path`.
pub fn response_table(
    w: &mut impl Write,
    path: &Path,
    loaded: &Loaded,
    r: &Response,
) -> Result<()> {
    let pile = &loaded.pile;
    let eq = &loaded.report.equilibrium;
    let dg = &r.diagnostics;
    let k_n = pile.law.k_n;
    writeln!(w, "pile          {}", path.display())?;
    writeln!(
        w,
        "procedure     {} (seed {}, k_n = {:e}), N = {}, L = {}",
        pile.procedure(),
        pile.seed(),
        k_n,
        pile.mobile.len(),
        pile.width
    )?;
    if r.sites.len() == 1 {
        let s = r.sites[0];
        writeln!(
            w,
            "site          {s} (floor disk at x = {})",
            pile.floor[s as usize].x
        )?;
        writeln!(
            w,
            "D_y           {:.6}  = sum_i |d_iy| per unit push",
            r.d_y[0]
        )?;
    } else {
        let (lo, hi) = r
            .d_y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        writeln!(w, "site          all {} floor disks", r.sites.len())?;
        writeln!(
            w,
            "D_y           {:.6}  mean over sites (min {lo:.6}, max {hi:.6})",
            r.d_y_mean()
        )?;
    }
    writeln!(
        w,
        "balance       largest force imbalance {:.2e} m0 g (disk {}), torque {:.2e} m0 g sigma0{}",
        eq.max_force,
        eq.force_disk,
        eq.max_torque,
        if eq.is_static() { "" } else { "  NOT STATIC" }
    )?;
    writeln!(
        w,
        "residual      {:.2e}  relative, after {} refinement step(s) ({:.2e} before)",
        dg.relative_residual, dg.refinement_steps, dg.initial_residual
    )?;
    writeln!(
        w,
        "error bound   {:.2e}  of max |d| (forward, LAPACK's FERR){}",
        dg.forward_error_bound,
        if dg.forward_error_bound > 1e-8 {
            format!(
                "; about {} correct digit(s)",
                (-dg.forward_error_bound.log10()).floor().max(0.0)
            )
        } else {
            String::new()
        }
    )?;
    let lim = r.smallest_linear_limit();
    let first = r
        .linear_limit
        .iter()
        .position(|v| *v == Some(lim))
        .and_then(|s| r.first_opening.get(s).copied().flatten());
    if let (true, Some((i, j))) = (lim.is_finite(), first) {
        writeln!(
            w,
            "linear limit  push < {lim:.3e} sigma0 = {:.3e} m0/k_n (contact mobile {i} - {} opens first)",
            lim * k_n,
            body(j)
        )?;
    } else {
        writeln!(w, "linear limit  none: no contact opens under the push")?;
    }
    writeln!(
        w,
        "system        n_dof = {}, contacts = {}, nnz(K) = {}, nnz(L) = {}",
        dg.n_dof,
        dg.n_contacts,
        dg.nnz_k,
        dg.nnz_l.map_or("n/a (LU)".to_string(), |v| v.to_string())
    )?;
    writeln!(
        w,
        "solver        {}, {}, ordering {}, K {}",
        dg.method.as_str(),
        dg.kind,
        dg.ordering,
        if dg.symmetric {
            "symmetric"
        } else {
            "unsymmetric"
        }
    )?;
    writeln!(
        w,
        "model         tangential {}, prestress {}, k_n = {:e}, k_t = {:e}",
        if dg.frictional { "on" } else { "off" },
        if dg.prestress { "on" } else { "off" },
        dg.k_n,
        dg.k_t
    )?;
    let shown: Vec<String> = r.rattlers.iter().take(20).map(|v| v.to_string()).collect();
    writeln!(
        w,
        "rattlers      {}{}{}",
        r.rattlers.len(),
        if r.rattlers.is_empty() { "" } else { ": " },
        shown.join(" ") + if r.rattlers.len() > 20 { " ..." } else { "" }
    )?;
    writeln!(
        w,
        "pivots        min |d_k|/K_kk = {:.2e}, negative = {}{}",
        dg.pivots.min_ratio,
        dg.pivots.n_negative,
        if dg.method == Method::Lu {
            " (material part)"
        } else {
            ""
        }
    )?;
    let t = &dg.timings;
    writeln!(
        w,
        "timings (s)   network {:.4}, assembly {:.4}, analysis {:.4}, factorization {:.4}, solve {:.4}{}",
        secs(t.network),
        secs(t.assembly),
        secs(t.analysis),
        secs(t.factorization),
        secs(t.solve),
        if t.floppy_check.is_zero() {
            String::new()
        } else {
            format!(", floppy check {:.4}", secs(t.floppy_check))
        }
    )?;
    Ok(())
}

/// The JSON document of `isopile respond --format json` (keys `D_y`,
/// `relative_residual`, `n_dof`, `site`, `rattlers`, `timings`, ...).
pub fn response_json(w: &mut impl Write, path: &Path, loaded: &Loaded, r: &Response) -> Result<()> {
    use serde_json::json;
    let pile = &loaded.pile;
    let eq = &loaded.report.equilibrium;
    let dg = &r.diagnostics;
    let t = &dg.timings;
    let site = if r.sites.len() == 1 {
        json!(r.sites[0])
    } else {
        json!("all")
    };
    let lim = r.smallest_linear_limit();
    let v = json!({
        "pile": path.display().to_string(),
        "procedure": pile.procedure(),
        "k_n": pile.law.k_n,
        "n_mobile": pile.mobile.len(),
        "site": site,
        "sites": r.sites,
        "D_y": r.d_y_mean(),
        "D_y_sites": r.d_y,
        "relative_residual": dg.relative_residual,
        "initial_residual": dg.initial_residual,
        "forward_error_bound": dg.forward_error_bound,
        "refinement_steps": dg.refinement_steps,
        "n_dof": dg.n_dof,
        "nnz_k": dg.nnz_k,
        "nnz_l": dg.nnz_l,
        "n_contacts": dg.n_contacts,
        "factorization": match dg.method { Method::Ldlt => "ldlt", Method::Lu => "lu" },
        "kind": dg.kind,
        "ordering": dg.ordering,
        "symmetric": dg.symmetric,
        "tangential": dg.frictional,
        "prestress": dg.prestress,
        "k_t": dg.k_t,
        "rattlers": r.rattlers,
        "max_force_imbalance": eq.max_force,
        "max_torque_imbalance": eq.max_torque,
        "static": eq.is_static(),
        "negative_pivots": dg.pivots.n_negative,
        "indefinite": dg.pivots.n_negative > 0,
        "min_pivot_ratio": dg.pivots.min_ratio,
        "linear_limit": if lim.is_finite() { json!(lim) } else { json!(null) },
        "linear_limit_sites": r.linear_limit,
        "timings": {
            "network": secs(t.network),
            "assembly": secs(t.assembly),
            "analysis": secs(t.analysis),
            "factorization": secs(t.factorization),
            "solve": secs(t.solve),
            "floppy_check": secs(t.floppy_check),
        },
    });
    serde_json::to_writer_pretty(&mut *w, &v)?;
    writeln!(w)?;
    Ok(())
}
