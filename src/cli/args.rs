//! The flags several subcommands share, defined once: the pile and how to
//! read it, the mechanical model, the push site and the output format.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::ValueEnum;

pub use isopile::pile::piles_or_bundled;
use isopile::pile::{FloorSelect, Frame, Friction, ImportOptions, Loaded, Pile, default_pile};
use isopile::response::{Prestress, Site, StiffnessParams, Tangential, sites};

/// How to read a pile file made elsewhere; every command that reads piles
/// takes these flags.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ImportArgs {
    /// LAMMPS files (or a CSV type column): atoms of this type (a number,
    /// or a LAMMPS type label) are the fixed floor.
    #[arg(long)]
    pub floor_type: Option<String>,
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
    #[arg(long = "import-friction", value_enum)]
    pub friction: Option<Friction>,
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
            floor: match (&self.floor_type, self.floor_below) {
                (Some(t), _) => Some(match t.trim().parse::<i64>() {
                    Ok(t) => FloorSelect::Type(t),
                    Err(_) if is_type_label(t) => FloorSelect::TypeLabel(t.clone()),
                    Err(_) => anyhow::bail!(
                        "--floor-type {t:?}: expected a type number or a LAMMPS type label (a \
                         word that does not start with a digit)"
                    ),
                }),
                (None, Some(y)) => Some(FloorSelect::Below(y)),
                _ => None,
            },
            width: self.width,
            k_n: self.k_n.unwrap_or(d.k_n),
            friction: self.friction.unwrap_or(Friction::Frictionless),
            max_overlap: self.max_overlap.unwrap_or(d.max_overlap),
            frame: self.frame.unwrap_or(d.frame),
        };
        o.validate()?;
        Ok(o)
    }
}

/// A LAMMPS type label: a non-empty word that does not start with a digit
/// and holds no whitespace or `#`.
fn is_type_label(t: &str) -> bool {
    !t.is_empty()
        && !t.starts_with(|c: char| c.is_ascii_digit())
        && !t.contains(|c: char| c.is_whitespace() || c == '#')
}

/// The mechanical model of a response: which parts of K are on.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct ModelArgs {
    /// Tangential springs: as the pile was made, on (s = 0 and k_t = 0.2 k_n
    /// on a frictionless pile), or off.
    #[arg(long, value_enum, default_value = "auto")]
    tangential: Tangential,
    /// Geometric (prestress) part of K.
    #[arg(long, value_enum, default_value = "on")]
    prestress: Prestress,
}

impl ModelArgs {
    /// Whether both flags are at their defaults (as the pile was made, with
    /// prestress).
    pub fn is_default(&self) -> bool {
        self.tangential == Tangential::Auto && self.prestress == Prestress::On
    }

    /// The library's stiffness parameters for these flags.
    pub fn stiffness(&self) -> StiffnessParams {
        StiffnessParams {
            tangential: self.tangential,
            prestress: self.prestress,
        }
    }
}

/// Output on stdout: a table for people, json for scripts.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    Table,
    Json,
}

/// `--site`: `center`, `all` or a floor disk index.
pub fn parse_site(s: &str) -> Result<Site, String> {
    match s {
        "center" | "centre" => Ok(Site::Center),
        "all" => Ok(Site::All),
        _ => s
            .parse::<u32>()
            .map(Site::Index)
            .map_err(|_| format!("expected `center`, `all` or a floor disk index, got {s:?}")),
    }
}

/// The one floor disk `site` names on `pile`, for the commands that push
/// one site at a time (`--site all` is refused with `all_refused`).
pub fn one_site(pile: &Pile, site: Site, path: &Path, all_refused: &str) -> Result<u32> {
    if site == Site::All {
        anyhow::bail!("{all_refused}");
    }
    sites(pile, site)
        .with_context(|| format!("pile {}", path.display()))?
        .first()
        .copied()
        .context("no push site")
}

/// Read a pile in any format isopile reads (pile file, LAMMPS dump or data
/// file, CSV) with the command's import flags; the reader's notes and
/// warnings go to stderr, naming the file.
pub fn load_pile_with(path: &Path, import: &ImportArgs) -> Result<Loaded> {
    let opts = import.options()?;
    let loaded = isopile::pile::load(path, &opts)?;
    say_loaded(path, &loaded);
    Ok(loaded)
}

/// Print a loaded pile's notes and warnings to stderr.
pub fn say_loaded(path: &Path, loaded: &Loaded) {
    for n in &loaded.notes {
        say!("note: {}: {n}", path.display());
    }
    for w in &loaded.warnings {
        say!("warning: {}: {w}", path.display());
    }
}

/// Warn when a pile about to be analysed is not static (`respond`, `count`).
pub fn warn_if_not_static(path: &Path, loaded: &Loaded) {
    if let Some(w) = loaded.static_warning() {
        say!("warning: {}: {w}", path.display());
    }
}

/// The pile a command uses when none is given ([`default_pile`]).
pub fn pile_or_default(pile: &Option<PathBuf>) -> PathBuf {
    pile.clone().unwrap_or_else(default_pile)
}

/// A value parser for a flag's enum that lists its possible values without
/// their docs (`[possible values: auto, on, off]`), for the flags whose help
/// shows the values on one line.
pub fn plain<E: ValueEnum + Clone + Send + Sync + 'static>()
-> impl clap::builder::TypedValueParser<Value = E> {
    use clap::builder::TypedValueParser;
    let values = E::value_variants()
        .iter()
        .filter_map(|v| v.to_possible_value())
        .map(|p| p.help(None::<&'static str>));
    clap::builder::PossibleValuesParser::new(values)
        .map(|s| E::from_str(&s, false).expect("a possible value"))
}
