//! File helpers shared by the subcommands.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use isopile::pile::Loaded;

pub use isopile::report::{OutputSet, write_atomic};

/// Read a pile in any format isopile reads (pile file, LAMMPS dump or data
/// file, CSV) with the command's import flags; the reader's notes and
/// warnings go to stderr, naming the file.
pub fn load_pile_with(path: &Path, import: &super::import::ImportArgs) -> Result<Loaded> {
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
    if let Some(w) = loaded.report.equilibrium.warning() {
        say!("warning: {}: {w}", path.display());
    }
}

/// Directory of the bundled data (`data/` of the source tree).
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data")
}

/// The pile a command uses when none is given: the bundled frictionless
/// k_n = 1e6 response pile.
pub fn pile_or_default(pile: &Option<PathBuf>) -> PathBuf {
    pile.clone()
        .unwrap_or_else(|| data_dir().join("piles/response-frictionless-kn1e6.json"))
}

/// The bundled piles, `data/piles/*.json`, sorted by name.
pub fn bundled_piles() -> Result<Vec<PathBuf>> {
    let dir = data_dir().join("piles");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| {
            format!(
                "no pile files given, and reading the bundled piles in {} failed",
                dir.display()
            )
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    anyhow::ensure!(
        !v.is_empty(),
        "no pile files given, and there are no bundled piles in {}",
        dir.display()
    );
    Ok(v)
}

/// Standard output for a command's report. A write error names standard
/// output and keeps its kind, so `cli::run` ends a closed pipe quietly
/// (status 0) and reports any other failure (`> /dev/full`) in one line.
pub struct Out(std::io::StdoutLock<'static>);

/// The command's standard output.
pub fn stdout() -> Out {
    Out(std::io::stdout().lock())
}

fn named(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("writing to standard output: {e}"))
}

impl Write for Out {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf).map_err(named)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush().map_err(named)
    }
}
