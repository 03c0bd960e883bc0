//! `isopile info`: read, validate and summarize pile files.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;

use super::args::{ImportArgs, load_pile_with, piles_or_bundled};
use super::util::stdout;

/// Validate pile files (the checks every command makes) and print what
/// each holds, the contacts counted from the geometry.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile files (default: the bundled piles in data/piles).
    piles: Vec<PathBuf>,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn run(args: Args) -> Result<()> {
    let paths = piles_or_bundled(&args.piles)?;
    let piles = paths
        .iter()
        .map(|p| load_pile_with(p, &args.import))
        .collect::<Result<Vec<_>>>()?;
    let mut out = stdout();
    writeln!(
        out,
        "{:<48} {:>5} {:>4} {:>8} {:<32} {:>6} {:>6} {:>7} {:>10} {:>10}",
        "pile", "N", "L", "k_n", "procedure", "N_mm", "N_mf", "z", "max KE", "imbalance"
    )?;
    for (path, l) in paths.iter().zip(&piles) {
        let (p, r) = (&l.pile, &l.report);
        writeln!(
            out,
            "{:<48} {:>5} {:>4} {:>8.0e} {:<32} {:>6} {:>6} {:>7.4} {:>10.2e} {:>10.2e}",
            path.display(),
            p.mobile.len(),
            p.width,
            p.law.k_n,
            p.scene.procedure(),
            r.n_mm,
            r.n_mf,
            r.z,
            p.run.max_kinetic_energy,
            r.equilibrium.max_force.max(r.equilibrium.max_torque)
        )?;
    }
    writeln!(
        out,
        "(contacts and z from the positions; imbalance: largest net force or torque on a mobile disk, m0 g)"
    )?;
    out.flush()?;
    Ok(())
}
