//! `isopile import`: piles made elsewhere (LAMMPS dump/data, CSV) to pile files.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::ValueEnum;

use isopile::pile::{ImportFormat, load_as, write_pile};
use isopile::report::import_summary;

use super::args::{ImportArgs, say_loaded};
use super::util::{stdout, write_atomic};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FormatArg {
    Auto,
    LammpsDump,
    LammpsData,
    Csv,
}

/// Import a LAMMPS dump, LAMMPS data file or CSV file as a pile file.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The file to import.
    file: PathBuf,
    /// Output pile file.
    #[arg(short = 'o', long, default_value = "pile.json")]
    output: PathBuf,
    /// Input format (`auto` guesses it from the file's first lines).
    #[arg(long, value_enum, default_value = "auto")]
    format: FormatArg,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn run(args: Args) -> Result<()> {
    let format = match args.format {
        FormatArg::Auto => None,
        FormatArg::LammpsDump => Some(ImportFormat::LammpsDump),
        FormatArg::LammpsData => Some(ImportFormat::LammpsData),
        FormatArg::Csv => Some(ImportFormat::Csv),
    };
    let loaded = load_as(&args.file, format, &args.import.options()?)?;
    say_loaded(&args.file, &loaded);
    let pile = &loaded.pile;
    write_atomic(&args.output, |w| Ok(write_pile(pile, w)?))?;
    let mut out = stdout();
    import_summary(&mut out, &args.output, &args.file, &loaded)?;
    out.flush()?;
    Ok(())
}
