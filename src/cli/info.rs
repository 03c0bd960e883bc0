//! `isopile info`: read, validate and summarize pile files.

use std::path::PathBuf;

use anyhow::Result;

use super::import::ImportArgs;
use super::util::{bundled_piles, load_pile_with};

/// Validate pile files and print what each holds.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile files (default: the bundled piles in data/piles).
    piles: Vec<PathBuf>,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn run(args: Args) -> Result<()> {
    let paths = if args.piles.is_empty() {
        bundled_piles()?
    } else {
        args.piles
    };
    let piles = paths
        .iter()
        .map(|p| load_pile_with(p, &args.import))
        .collect::<Result<Vec<_>>>()?;
    println!(
        "{:<48} {:>5} {:>4} {:>8} {:<32} {:>6} {:>6} {:>7} {:>10}",
        "pile", "N", "L", "k_n", "procedure", "N_mm", "N_mf", "z", "max KE"
    );
    for (path, p) in paths.iter().zip(&piles) {
        let n_mf = p.contacts.iter().filter(|c| c.floor).count();
        println!(
            "{:<48} {:>5} {:>4} {:>8.0e} {:<32} {:>6} {:>6} {:>7.4} {:>10.2e}",
            path.display(),
            p.mobile.len(),
            p.width,
            p.law.k_n,
            p.scene.procedure(),
            p.contacts.len() - n_mf,
            n_mf,
            p.coordination(),
            p.run.max_kinetic_energy
        );
    }
    Ok(())
}
