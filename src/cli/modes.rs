//! `isopile modes`: the soft modes of a pile (lowest eigenpairs of K).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;

use isopile::modes::{EigenSolver, Mass, Modes, ModesParams, SolverUsed, soft_modes};
use isopile::report::write_modes;
use isopile::response::Site;

use super::args::{
    Format, ImportArgs, ModelArgs, load_pile_with, parse_site, pile_or_default, warn_if_not_static,
};
use super::util::stdout;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum MassArg {
    /// K v = omega^2 M v (masses and moments of inertia).
    On,
    /// K v = lambda v.
    Off,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SolverArg {
    /// Dense up to 2500 dofs, shift-invert Lanczos above.
    Auto,
    /// Dense self-adjoint eigendecomposition (all eigenpairs).
    Dense,
    /// Shift-invert Lanczos on the sparse factorization.
    Lanczos,
}

/// The lowest eigenpairs of a pile's stiffness, and which carry the push.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file [default: the bundled frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// Number of lowest modes.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=10000))]
    count: u32,
    /// Mass matrix: vibration modes (on) or stiffness modes (off).
    #[arg(long, value_enum, default_value = "on")]
    mass: MassArg,
    /// Eigensolver.
    #[arg(long, value_enum, default_value = "auto")]
    solver: SolverArg,
    /// Push site whose response d the modes are compared with (`center` or
    /// a floor disk index).
    #[arg(long, default_value = "center", value_parser = parse_site)]
    site: Site,
    #[command(flatten)]
    model: ModelArgs,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Write modes.csv, modes.vtp (mode shapes) and, with the dense solver,
    /// dos.csv and dos.png into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    warn_if_not_static(&path, &loaded);
    let pile = loaded.pile;
    let params = ModesParams {
        count: args.count as usize,
        mass: match args.mass {
            MassArg::On => Mass::On,
            MassArg::Off => Mass::Off,
        },
        solver: match args.solver {
            SolverArg::Auto => EigenSolver::Auto,
            SolverArg::Dense => EigenSolver::Dense,
            SolverArg::Lanczos => EigenSolver::Lanczos,
        },
        stiffness: args.model.stiffness(),
        site: args.site,
        ..Default::default()
    };
    let m =
        soft_modes(&pile, &params).with_context(|| format!("modes of pile {}", path.display()))?;
    if let Some(dir) = &args.out {
        write_modes(dir, &pile, &m)?;
    }
    let mut w = stdout();
    match args.format {
        Format::Json => print_json(&mut w, &path, &m)?,
        Format::Table => print_table(&mut w, &path, &m)?,
    }
    w.flush()?;
    Ok(())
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

fn print_table(w: &mut impl Write, path: &std::path::Path, m: &Modes) -> Result<()> {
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
        "spectrum    negative {}, zero {} (|lambda| <= 1e-10 lambda_scale, lambda_scale = {:.3e})",
        count(m.spectrum_negative),
        count(m.spectrum_zero),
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

fn print_json(w: &mut impl Write, path: &std::path::Path, m: &Modes) -> Result<()> {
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
        "push_error": m.push.as_ref().err(),
        "dos": m.dos.as_ref().map(|d| json!({"edges": d.edges, "counts": d.counts, "zero": d.n_zero, "negative": d.n_negative})),
        "rattlers": m.rattlers.len(),
    });
    serde_json::to_writer_pretty(&mut *w, &v)?;
    writeln!(w)?;
    Ok(())
}
