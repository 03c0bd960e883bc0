//! `isopile import`: piles made elsewhere (LAMMPS dump/data, CSV) to pile files.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::ValueEnum;

use isopile::law::Friction;
use isopile::pile::{FloorSelect, ImportFormat, ImportOptions, Pile, import_pile, write_pile};

use super::util::write_atomic;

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
    /// LAMMPS files: atoms of this type are the fixed floor.
    #[arg(long)]
    pub floor_type: Option<i64>,
    /// Disks whose centre lies below this height are the fixed floor.
    #[arg(long)]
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
    /// Largest overlap accepted in an imported pile, as a fraction of the smaller radius [default: 0.1].
    #[arg(long)]
    pub max_overlap: Option<f64>,
}

impl ImportArgs {
    /// The library options these flags give.
    pub fn options(&self) -> ImportOptions {
        let d = ImportOptions::default();
        ImportOptions {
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
        }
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

/// Read a foreign pile file with the given options.
pub fn import_file(
    path: &Path,
    format: Option<ImportFormat>,
    opts: &ImportOptions,
) -> Result<Pile> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let format = match format.or_else(|| ImportFormat::detect(&text)) {
        Some(f) => f,
        None => anyhow::bail!(
            "reading {}: not a pile file, LAMMPS dump, LAMMPS data file or CSV with a header naming x, y, radius",
            path.display()
        ),
    };
    let pile = import_pile(&text, format, opts)
        .with_context(|| format!("importing {} as {format:?}", path.display()))?;
    if let Some(k) = pile.run.stop_rule.find("WARNING: ") {
        let w = &pile.run.stop_rule[k + 9..];
        let w = w.split(')').next().unwrap_or(w);
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(pile)
}

pub fn run(args: Args) -> Result<()> {
    let format = match args.format {
        FormatArg::Auto => None,
        FormatArg::LammpsDump => Some(ImportFormat::LammpsDump),
        FormatArg::LammpsData => Some(ImportFormat::LammpsData),
        FormatArg::Csv => Some(ImportFormat::Csv),
    };
    let pile = import_file(&args.file, format, &args.import.options())?;
    write_atomic(&args.output, |w| Ok(write_pile(&pile, w)?))?;
    let n_mf = pile.contacts.iter().filter(|c| c.floor).count();
    println!("pile        {}", args.output.display());
    println!("from        {}", args.file.display());
    println!(
        "N           {} mobile, {} floor disks, width {}",
        pile.mobile.len(),
        pile.floor.len(),
        pile.width
    );
    println!(
        "contacts    N_mm = {}, N_mf = {n_mf} (recomputed from geometry)",
        pile.contacts.len() - n_mf
    );
    println!("z           {:.4}", pile.coordination());
    println!("note        tangential springs start at zero: the file carries no contact history");
    Ok(())
}
