//! File helpers shared by the subcommands.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use isopile::pile::{Pile, read_pile};

pub use isopile::report::write_atomic;

/// Read and validate a pile file, with the path in every error. Files that
/// are not pile files (LAMMPS dumps and data files, CSV) are imported with
/// the command's import flags.
pub fn load_pile_with(path: &Path, import: &super::import::ImportArgs) -> Result<Pile> {
    let mut f =
        File::open(path).with_context(|| format!("reading pile file {}", path.display()))?;
    let mut head = [0u8; 64];
    let k = std::io::Read::read(&mut f, &mut head)
        .with_context(|| format!("reading pile file {}", path.display()))?;
    let first = head[..k].iter().find(|b| !b.is_ascii_whitespace());
    if first.is_some_and(|&b| b != b'{') {
        return super::import::import_file(path, None, &import.options());
    }
    let f = File::open(path).with_context(|| format!("reading pile file {}", path.display()))?;
    read_pile(BufReader::new(f)).with_context(|| format!("reading pile file {}", path.display()))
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
        .with_context(|| format!("listing bundled piles in {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    anyhow::ensure!(!v.is_empty(), "no pile files in {}", dir.display());
    Ok(v)
}
