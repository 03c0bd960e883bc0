//! `isopile info`: read, validate and summarize pile files.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;

use isopile::report::info_table;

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
    info_table(&mut out, &paths, &piles)?;
    out.flush()?;
    Ok(())
}
