//! `isopile solve`: the direct sparse solver on a Matrix Market matrix.

use std::path::PathBuf;

use anyhow::Result;

use isopile::report::{solve_json, solve_table, write_atomic, write_mtx_dense};
use isopile::response::{MtxSolveParams, Ordering, SolveParams, solve_matrix_market};

use super::args::Format;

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
    ordering: Ordering,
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

impl Args {
    /// Whether the output asked for is JSON (an error is then printed as
    /// JSON on stdout too).
    pub fn json(&self) -> bool {
        matches!(self.format, Format::Json)
    }
}

pub fn run(args: Args) -> Result<()> {
    let params = MtxSolveParams {
        solve: SolveParams {
            ordering: args.ordering,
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
    let mut w = super::util::stdout();
    match args.format {
        Format::Json => solve_json(&mut w, &args.matrix, args.threads, &s)?,
        Format::Table => solve_table(&mut w, &args.matrix, &s)?,
    }
    Ok(())
}
