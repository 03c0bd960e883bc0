//! `isopile solve`: the direct sparse solver on a Matrix Market matrix.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::ValueEnum;

use isopile::report::{write_atomic, write_mtx_dense};
use isopile::solve::{Method, MtxSolveParams, Ordering, SolveParams, solve_matrix_market};

use super::args::Format;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum OrderingArg {
    /// AMD below 150000 dofs, METIS nested dissection above.
    Auto,
    /// Approximate minimum degree.
    Amd,
    /// METIS nested dissection.
    Nd,
}

/// Solve A x = b for a Matrix Market matrix A and report the times.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Matrix A (Matrix Market, coordinate or array, real).
    matrix: PathBuf,
    /// Right-hand sides B (Matrix Market, one column each) [default: b = A 1].
    #[arg(long)]
    rhs: Option<PathBuf>,
    /// Fill-reducing ordering of the LDL^T (LU always uses COLAMD).
    #[arg(long, value_enum, default_value = "auto")]
    ordering: OrderingArg,
    /// Repeat analysis, factorization and solve; report the medians.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Threads of the factorization and solve.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=256))]
    threads: u32,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Write the solution X (Matrix Market array) to this file.
    #[arg(short = 'o', long)]
    out: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let params = MtxSolveParams {
        solve: SolveParams {
            ordering: match args.ordering {
                OrderingArg::Auto => Ordering::Auto,
                OrderingArg::Amd => Ordering::Amd,
                OrderingArg::Nd => Ordering::NestedDissection,
            },
            threads: args.threads as usize,
            ..MtxSolveParams::default().solve
        },
        repeat: args.repeat as usize,
    };
    let s = solve_matrix_market(&args.matrix, args.rhs.as_deref(), &params)?;
    if let Some(out) = &args.out {
        let note = format!("isopile solve of {}", args.matrix.display());
        write_atomic(out, |w| Ok(write_mtx_dense(s.x.as_ref(), &note, w)?))?;
    }
    let factorization = match s.method {
        Method::Ldlt if s.llt => "llt",
        Method::Ldlt => "ldlt",
        Method::Lu => "lu",
    };
    let mut w = super::util::stdout();
    match args.format {
        Format::Json => {
            let v = serde_json::json!({
                "matrix": args.matrix.display().to_string(),
                "n": s.n,
                "nnz_a": s.nnz_a,
                "nnz_l": s.nnz_l,
                "factorization": factorization,
                "symmetric": s.symmetric,
                "ordering": s.ordering,
                "kind": s.kind,
                "repeat": s.runs.len(),
                "threads": args.threads,
                "analyze_s": s.analyze_s,
                "factor_s": s.factor_s,
                "solve_s": s.solve_s,
                "runs": s.runs,
                "relative_residual": s.relative_residual,
                "initial_residual": s.initial_residual,
                "refinement_steps": s.refinement_steps,
                "negative_pivots": s.pivots.n_negative,
                "error_vs_ones": s.error_vs_ones,
            });
            serde_json::to_writer_pretty(&mut w, &v)?;
            writeln!(w)?;
        }
        Format::Table => {
            writeln!(w, "matrix             {}", args.matrix.display())?;
            writeln!(w, "n                  {}", s.n)?;
            writeln!(w, "nnz_a              {}", s.nnz_a)?;
            match s.nnz_l {
                Some(v) => writeln!(w, "nnz_l              {v}")?,
                None => writeln!(w, "nnz_l              n/a (LU)")?,
            }
            writeln!(
                w,
                "factorization      {factorization} ({}, {})",
                if s.symmetric {
                    "symmetric"
                } else {
                    "unsymmetric"
                },
                s.kind
            )?;
            writeln!(w, "ordering           {}", s.ordering)?;
            writeln!(w, "analyze_s          {:.6}", s.analyze_s)?;
            writeln!(w, "factor_s           {:.6}", s.factor_s)?;
            writeln!(w, "solve_s            {:.6}", s.solve_s)?;
            writeln!(
                w,
                "relative_residual  {:.3e} (after {} refinement step(s), {:.3e} before)",
                s.relative_residual, s.refinement_steps, s.initial_residual
            )?;
            if let Some(e) = s.error_vs_ones {
                writeln!(w, "rhs                b = A 1; max |x - 1| = {e:.3e}")?;
            }
            if s.pivots.n_negative > 0 {
                writeln!(
                    w,
                    "note               A is indefinite: {} negative pivot(s)",
                    s.pivots.n_negative
                )?;
            }
        }
    }
    Ok(())
}
