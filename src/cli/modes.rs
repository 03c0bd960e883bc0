//! `isopile modes`: the soft modes of a pile (lowest eigenpairs of K).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};

use isopile::modes::{EigenSolver, Mass, ModesParams, soft_modes};
use isopile::report::{modes_json, modes_table, write_modes};
use isopile::response::Site;

use super::args::{
    Format, ImportArgs, ModelArgs, load_pile_with, parse_site, pile_or_default, warn_if_not_static,
};
use super::util::stdout;

/// The lowest eigenpairs of a pile's stiffness, and which carry the push.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file [default: the bundled frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// Number of lowest modes.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=10000))]
    count: u32,
    /// Mass matrix: vibration modes (on) or stiffness modes (off).
    #[arg(long, value_enum, default_value = "on")]
    mass: Mass,
    /// Eigensolver.
    #[arg(long, value_enum, default_value = "auto")]
    solver: EigenSolver,
    /// Push site whose response d the modes are compared with (`center` or
    /// a floor disk index).
    #[arg(long, default_value = "center", value_parser = parse_site)]
    site: Site,
    #[command(flatten)]
    model: ModelArgs,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Write modes.csv, modes.vtp (mode shapes) and, with the dense solver,
    /// dos.csv and dos.png into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    import: ImportArgs,
}

impl Args {
    /// Whether the output asked for is JSON (an error is then printed as
    /// JSON on stdout too).
    pub fn json(&self) -> bool {
        matches!(self.format, Format::Json)
    }
}

pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    warn_if_not_static(&path, &loaded);
    let pile = loaded.pile;
    let params = ModesParams {
        count: args.count as usize,
        mass: args.mass,
        solver: args.solver,
        stiffness: args.model.stiffness(),
        site: args.site,
        ..Default::default()
    };
    let m =
        soft_modes(&pile, &params).with_context(|| format!("modes of pile {}", path.display()))?;
    if let Some(w) = &m.scaling {
        say!("warning: {}: {w}", path.display());
    }
    if let Some(w) = m.indefinite_warning() {
        say!("warning: {}: {w}", path.display());
    }
    if m.modes.len() < args.count as usize {
        say!(
            "note: --count {} asks for more modes than K_ff has dofs ({}): all {} are reported",
            args.count,
            m.n_dof,
            m.modes.len()
        );
    }
    if let Some(dir) = &args.out {
        write_modes(dir, &pile, &m)?;
    }
    let mut w = stdout();
    match args.format {
        Format::Json => modes_json(&mut w, &path, &m)?,
        Format::Table => modes_table(&mut w, &path, &m)?,
    }
    w.flush()?;
    Ok(())
}
