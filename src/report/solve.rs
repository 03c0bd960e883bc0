//! The report of `isopile solve`: its table and its JSON document.

use std::io::Write;
use std::path::Path;

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;

use crate::solve::{Method, MtxSolve};

/// The JSON document of `isopile solve --format json` for the solve `s`
/// of the matrix at `matrix` on `threads` threads.
pub fn solve_json(w: &mut impl Write, matrix: &Path, threads: u32, s: &MtxSolve) -> Result<()> {
    let factorization = s.factorization();
    let v = serde_json::json!({
        "matrix": matrix.display().to_string(),
        "n": s.n,
        "nnz_a": s.nnz_a,
        "nnz_l": s.nnz_l,
        "factorization": factorization,
        "ldlt_fallback": s.ldlt_fallback,
        "equilibrated": s.equilibration.is_some(),
        "scaling_range": s.equilibration.map(|(lo, hi)| [pow2(lo), pow2(hi)]),
        "scaling_exponents": s.equilibration.map(|(lo, hi)| [lo, hi]),
        "symmetric": s.symmetric,
        "ordering": s.ordering,
        "kind": s.kind,
        "repeat": s.runs.len(),
        "threads": threads,
        "analyze_s": s.analyze_s,
        "factor_s": s.factor_s,
        "solve_s": s.solve_s,
        "runs": s.runs,
        "relative_residual": s.relative_residual,
        "backward_error": s.backward_error,
        "forward_error_bound": s.forward_error_bound,
        "initial_residual": s.initial_residual,
        "refinement_steps": s.refinement_steps,
        // LU knows no inertia
        "negative_pivots": (s.method == Method::Ldlt).then_some(s.pivots.n_negative),
        "error_vs_ones": s.error_vs_ones,
        "duplicates_summed": s.duplicates_summed,
    });
    serde_json::to_writer_pretty(&mut *w, &v)?;
    writeln!(w)?;
    Ok(())
}

/// $2^e$ (infinite or zero beyond the range of doubles, which JSON writes
/// as null or 0).
fn pow2(e: i32) -> f64 {
    2f64.powi(e)
}

/// The table of `isopile solve` for the solve `s` of the matrix at `matrix`.
pub fn solve_table(w: &mut impl Write, matrix: &Path, s: &MtxSolve) -> Result<()> {
    let factorization = s.factorization();
    writeln!(w, "matrix             {}", matrix.display())?;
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
    if let Some((lo, hi)) = s.equilibration {
        writeln!(
            w,
            "equilibrated       R A C factorized, scalings 2^{} .. 2^{} (powers of two): rows \
             and columns in different units, or entries near the ends of the range of doubles",
            lo, hi
        )?;
    }
    writeln!(w, "analyze_s          {:.6}", s.analyze_s)?;
    writeln!(w, "factor_s           {:.6}", s.factor_s)?;
    writeln!(w, "solve_s            {:.6}", s.solve_s)?;
    writeln!(
        w,
        "relative_residual  {:.3e} (after {} refinement step(s), {:.3e} before)",
        s.relative_residual, s.refinement_steps, s.initial_residual
    )?;
    writeln!(
        w,
        "backward_error     {:.1e} (||b - A x||_inf / (||A||_inf ||x||_inf + ||b||_inf))",
        s.backward_error
    )?;
    writeln!(
        w,
        "error_bound        {:.1e} (||x - x_true||_inf / ||x||_inf, LAPACK's forward error \
         bound)",
        s.forward_error_bound
    )?;
    if s.forward_error_bound > 1e-8 {
        writeln!(
            w,
            "note               A is badly conditioned: x has at least about {} correct digit(s) (its \
             error bound is {:.1e}), whatever its residual",
            (-s.forward_error_bound.log10()).floor().max(0.0),
            s.forward_error_bound
        )?;
    }
    if let Some(e) = s.error_vs_ones {
        writeln!(w, "rhs                b = A 1; max |x - 1| = {e:.3e}")?;
    }
    if s.duplicates_summed > 0 {
        writeln!(
            w,
            "note               {} stored {} of A repeat{} a position listed before, summed into it",
            s.duplicates_summed,
            if s.duplicates_summed == 1 {
                "entry"
            } else {
                "entries"
            },
            if s.duplicates_summed == 1 { "s" } else { "" }
        )?;
    }
    if s.pivots.n_negative > 0 {
        writeln!(
            w,
            "note               A is indefinite: {} negative pivot(s)",
            s.pivots.n_negative
        )?;
    }
    Ok(())
}
