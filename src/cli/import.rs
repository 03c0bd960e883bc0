//! `isopile import`: piles made elsewhere (LAMMPS dump/data, CSV) to pile files.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::ValueEnum;

use isopile::law::Friction;
use isopile::pile::{FloorSelect, Frame, ImportFormat, ImportOptions, load_as, write_pile};

use super::util::{say_loaded, stdout, write_atomic};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FormatArg {
    Auto,
    LammpsDump,
    LammpsData,
    Csv,
}

/// How to read a pile file made elsewhere; every command that reads piles
/// takes these flags.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ImportArgs {
    /// LAMMPS files (or a CSV type column): atoms of this type are the fixed floor.
    #[arg(long)]
    pub floor_type: Option<i64>,
    /// Disks whose centre lies below this height are the fixed floor.
    #[arg(long, conflicts_with = "floor_type")]
    pub floor_below: Option<f64>,
    /// CSV files: width of the periodic strip (or a `# width=W` line).
    #[arg(long = "import-width")]
    pub width: Option<f64>,
    /// Normal stiffness to store with an imported pile [default: 1e4].
    #[arg(long = "import-kn")]
    pub k_n: Option<f64>,
    /// Friction of an imported pile's contacts [default: none].
    #[arg(long = "import-friction", value_parser = ["none", "infinite"])]
    pub friction: Option<String>,
    /// Largest overlap accepted, as a fraction of the smaller radius, for
    /// every reader (pile files too) [default: 1, the most any command accepts].
    #[arg(long)]
    pub max_overlap: Option<f64>,
    /// LAMMPS dumps with several frames: `first`, `last` or a frame number
    /// counted from 1 [default: last].
    #[arg(long, value_parser = Frame::parse)]
    pub frame: Option<Frame>,
}

impl ImportArgs {
    /// The library options these flags give, checked.
    pub fn options(&self) -> Result<ImportOptions> {
        let d = ImportOptions::default();
        let o = ImportOptions {
            floor: match (self.floor_type, self.floor_below) {
                (Some(t), _) => Some(FloorSelect::Type(t)),
                (None, Some(y)) => Some(FloorSelect::Below(y)),
                _ => None,
            },
            width: self.width,
            k_n: self.k_n.unwrap_or(d.k_n),
            friction: match self.friction.as_deref() {
                Some("infinite") => Friction::Frictional,
                _ => Friction::Frictionless,
            },
            max_overlap: self.max_overlap.unwrap_or(d.max_overlap),
            frame: self.frame.unwrap_or(d.frame),
        };
        o.validate()?;
        Ok(o)
    }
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
