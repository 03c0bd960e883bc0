//! `isopile info`: read, validate and summarize pile files.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Result, bail};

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
    let (mut good, mut piles, mut failed) = (Vec::new(), Vec::new(), Vec::new());
    for p in &paths {
        match load_pile_with(p, &args.import) {
            Ok(l) => {
                good.push(p.clone());
                piles.push(l);
            }
            Err(e) => failed.push(e),
        }
    }
    // one file: its error alone; several: a row for every file that loads,
    // an error line for every one that does not
    if paths.len() == 1
        && let Some(e) = failed.pop()
    {
        return Err(e);
    }
    if !piles.is_empty() {
        let mut out = stdout();
        info_table(&mut out, &good, &piles)?;
        out.flush()?;
    }
    for e in &failed {
        say!("error: {}", super::error_message(e));
    }
    if !failed.is_empty() {
        bail!(
            "{} of {} pile files did not load (each named above)",
            failed.len(),
            paths.len()
        );
    }
    Ok(())
}
