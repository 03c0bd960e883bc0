use std::io::Write;
use std::path::{Path, PathBuf};

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;
use plotters::prelude::*;

use super::{OutputSet, VtkField, register_font, write_vtp};
use crate::modes::{Dos, Mass, Modes, SolverUsed};
use crate::pile::Pile;

/// Write the modes of `pile` into `dir` (created if needed):
/// - `modes.csv`: one row per mode (eigenvalue, $\omega$, kind,
///   participation, shares of x / y / theta, push coefficient and overlap,
///   residual);
/// - `modes.vtp`: the pile with one point array `mode_K` per mode, its
///   $(v_x, v_y)$ on every disk (ParaView: glyph or warp by it);
/// - with a density of states, `dos.csv` and `dos.png`.
///
/// Returns the files written.
pub fn write_modes(dir: &Path, pile: &Pile, m: &Modes) -> Result<Vec<PathBuf>> {
    // every file, or none
    let mut set = OutputSet::new();
    set.dir(dir)?;
    let p = dir.join("modes.csv");
    set.file(&p, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record([
            "mode",
            "eigenvalue",
            "omega",
            "kind",
            "participation",
            "share_x",
            "share_y",
            "share_theta",
            "push_coefficient",
            "push_overlap",
            "residual",
        ])?;
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
        for (k, mode) in m.modes.iter().enumerate() {
            let omega = if mode.eigenvalue > 0.0 {
                mode.eigenvalue.sqrt().to_string()
            } else {
                String::new()
            };
            c.write_record([
                k.to_string(),
                mode.eigenvalue.to_string(),
                omega,
                mode.kind.as_str().to_string(),
                mode.participation.to_string(),
                mode.share[0].to_string(),
                mode.share[1].to_string(),
                mode.share[2].to_string(),
                opt(mode.push_coefficient),
                opt(mode.push_overlap),
                mode.residual.to_string(),
            ])?;
        }
        c.flush()?;
        Ok(())
    })?;
    let names: Vec<String> = (0..m.modes.len()).map(|k| format!("mode_{k:03}")).collect();
    let shapes: Vec<Vec<[f64; 2]>> = m
        .modes
        .iter()
        .map(|mode| mode.shape.iter().map(|v| [v[0], v[1]]).collect())
        .collect();
    let fields: Vec<VtkField<'_>> = names
        .iter()
        .zip(&shapes)
        .map(|(name, values)| VtkField { name, values })
        .collect();
    set.file(&dir.join("modes.vtp"), |w| Ok(write_vtp(pile, &fields, w)?))?;
    if let Some(dos) = &m.dos {
        set.file(&dir.join("dos.csv"), |w| {
            let mut c = csv::Writer::from_writer(w);
            c.write_record(["omega_lo", "omega_hi", "count", "density"])?;
            for (b, &n) in dos.counts.iter().enumerate() {
                let (lo, hi) = (dos.edges[b], dos.edges[b + 1]);
                c.write_record([
                    lo.to_string(),
                    hi.to_string(),
                    n.to_string(),
                    (n as f64 / (m.n_dof as f64 * (hi - lo))).to_string(),
                ])?;
            }
            c.flush()?;
            Ok(())
        })?;
        draw_dos(&mut set, &dir.join("dos.png"), dos, m)?;
    }
    set.commit()
}

/// The density of states $D(\omega)$ (per dof, per unit $\omega$) as bars.
fn draw_dos(set: &mut OutputSet, path: &Path, dos: &Dos, m: &Modes) -> Result<()> {
    register_font()?;
    let n = m.n_dof as f64;
    let dens: Vec<f64> = dos
        .counts
        .iter()
        .enumerate()
        .map(|(b, &c)| c as f64 / (n * (dos.edges[b + 1] - dos.edges[b])))
        .collect();
    let top = dens.iter().fold(0.0, |a: f64, &v| a.max(v)).max(1e-300) * 1.1;
    let x_max = dos.edges.last().copied().unwrap_or(1.0).max(1e-300);
    let x_label = match m.mass {
        Mass::On => "omega (sqrt(g / sigma0))",
        Mass::Off => "sqrt(lambda) (sqrt(m0 g / sigma0))",
    };
    set.file_path(path, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, (800, 500)).into_drawing_area();
        root.fill(&WHITE)?;
        let caption = format!(
            "density of states, {} dofs ({} zero, {} negative, not shown)",
            m.n_dof, dos.n_zero, dos.n_negative
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("D(omega)")
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(dens.iter().enumerate().map(|(b, &d)| {
            Rectangle::new(
                [(dos.edges[b], 0.0), (dos.edges[b + 1], d)],
                RGBColor(60, 110, 180).filled(),
            )
        }))?;
        root.present()?;
        Ok(())
    })
}

fn solver_name(m: &Modes) -> String {
    match m.solver {
        SolverUsed::Dense => "dense self-adjoint eigendecomposition (faer)".into(),
        SolverUsed::Lanczos {
            shift,
            restarts,
            matvecs,
            below_check,
        } => format!(
            "shift-invert Lanczos, sigma = {shift:.3e}, {restarts} restart(s), {matvecs} solves, Sylvester count {below_check}"
        ),
    }
}

/// The table of `isopile modes` for the modes `m` of the pile at `path`.
pub fn modes_table(w: &mut impl Write, path: &Path, m: &Modes) -> Result<()> {
    writeln!(w, "pile        {}", path.display())?;
    writeln!(
        w,
        "problem     {}, {} dofs, tangential {}, prestress {}{}",
        match m.mass {
            Mass::On => "K v = omega^2 M v",
            Mass::Off => "K v = lambda v",
        },
        m.n_dof,
        if m.frictional { "on" } else { "off" },
        if m.prestress { "on" } else { "off" },
        if m.symmetric {
            String::new()
        } else {
            format!(
                ", K unsymmetric: modes of (K + K^T)/2 (asymmetry {:.2e})",
                m.asymmetry
            )
        }
    )?;
    writeln!(w, "solver      {}", solver_name(m))?;
    let count = |v: Option<usize>| v.map_or("unknown".to_string(), |v| v.to_string());
    writeln!(
        w,
        "spectrum    negative {}, zero {} (|v^T K v| / v^T v <= {:.3e} = 1e-10 max K_qq), lambda_scale = {:.3e}",
        count(m.spectrum_negative),
        count(m.spectrum_zero),
        m.zero_threshold,
        m.lambda_scale
    )?;
    match &m.push {
        Ok(p) => writeln!(
            w,
            "push        site {}, |d|_M = {:.4e}; these {} modes carry {:.4} of it",
            p.site,
            p.norm,
            m.modes.len(),
            p.captured
        )?,
        Err(e) => writeln!(w, "push        no response ({e})")?,
    }
    writeln!(
        w,
        "{:>4}  {:>13}  {:>9}  {:>8}  {:>6}  {:>6}  {:>6}  {:>9}  {:>8}",
        "mode", "eigenvalue", "kind", "partic.", "x", "y", "theta", "push", "residual"
    )?;
    for (k, mode) in m.modes.iter().enumerate() {
        writeln!(
            w,
            "{k:>4}  {:>13.6e}  {:>9}  {:>8.4}  {:>6.3}  {:>6.3}  {:>6.3}  {:>9}  {:>8.1e}",
            mode.eigenvalue,
            mode.kind.as_str(),
            mode.participation,
            mode.share[0],
            mode.share[1],
            mode.share[2],
            mode.push_overlap
                .map_or("-".to_string(), |v| format!("{v:.3e}")),
            mode.residual
        )?;
    }
    Ok(())
}

/// The JSON document of `isopile modes --format json`.
pub fn modes_json(w: &mut impl Write, path: &Path, m: &Modes) -> Result<()> {
    use serde_json::json;
    let (solver, lanczos) = match m.solver {
        SolverUsed::Dense => ("dense", json!(null)),
        SolverUsed::Lanczos {
            shift,
            restarts,
            matvecs,
            below_check,
        } => (
            "lanczos",
            json!({"shift": shift, "restarts": restarts, "solves": matvecs, "sylvester_below_check": below_check}),
        ),
    };
    let v = json!({
        "pile": path.display().to_string(),
        "mass": m.mass == Mass::On,
        "n_dof": m.n_dof,
        "tangential": m.frictional,
        "prestress": m.prestress,
        "symmetric": m.symmetric,
        "asymmetry": m.asymmetry,
        "solver": solver,
        "lanczos": lanczos,
        "lambda_scale": m.lambda_scale,
        "spectrum_negative": m.spectrum_negative,
        "spectrum_zero": m.spectrum_zero,
        "eigenvalues": m.modes.iter().map(|x| x.eigenvalue).collect::<Vec<_>>(),
        "kind": m.modes.iter().map(|x| x.kind.as_str()).collect::<Vec<_>>(),
        "participation": m.modes.iter().map(|x| x.participation).collect::<Vec<_>>(),
        "share_x": m.modes.iter().map(|x| x.share[0]).collect::<Vec<_>>(),
        "share_y": m.modes.iter().map(|x| x.share[1]).collect::<Vec<_>>(),
        "share_theta": m.modes.iter().map(|x| x.share[2]).collect::<Vec<_>>(),
        "push_overlap": m.modes.iter().map(|x| x.push_overlap).collect::<Vec<_>>(),
        "push_coefficient": m.modes.iter().map(|x| x.push_coefficient).collect::<Vec<_>>(),
        "residual": m.modes.iter().map(|x| x.residual).collect::<Vec<_>>(),
        "push_site": m.push.as_ref().ok().map(|p| p.site),
        "push_captured": m.push.as_ref().ok().map(|p| p.captured),
        "push_error": m.push.as_ref().err().map(|e| e.to_string()),
        "dos": m.dos.as_ref().map(|d| json!({"edges": d.edges, "counts": d.counts, "zero": d.n_zero, "negative": d.n_negative})),
        "rattlers": m.rattlers.len(),
    });
    serde_json::to_writer_pretty(&mut *w, &v)?;
    writeln!(w)?;
    Ok(())
}
