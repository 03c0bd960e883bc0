//! `isopile import`: piles made elsewhere (LAMMPS dump/data, CSV) to pile files.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::ValueEnum;

use isopile::pile::{ImportFormat, load_as, write_pile};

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
    /// Input format [default: auto, from the file's first lines].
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
    let r = &loaded.report;
    let mut out = stdout();
    writeln!(out, "pile        {}", args.output.display())?;
    writeln!(out, "from        {}", args.file.display())?;
    writeln!(
        out,
        "N           {} mobile, {} floor disks, width {}",
        pile.mobile.len(),
        pile.floor.len(),
        pile.width
    )?;
    writeln!(
        out,
        "contacts    N_mm = {}, N_mf = {} (recomputed from geometry)",
        r.n_mm, r.n_mf
    )?;
    writeln!(out, "z           {:.4}", r.z)?;
    writeln!(
        out,
        "balance     largest force imbalance {:.2e} m0 g, torque {:.2e} m0 g sigma0",
        r.equilibrium.max_force, r.equilibrium.max_torque
    )?;
    if loaded.imported.is_some() {
        writeln!(
            out,
            "note        tangential springs start at zero: the file carries no contact history"
        )?;
    } else {
        writeln!(
            out,
            "note        a pile file: checked, and written with its contacts and springs"
        )?;
    }
    out.flush()?;
    Ok(())
}
