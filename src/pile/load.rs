//! Reading a pile from a path, whatever the format.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::check::{CheckOptions, PileError, PileReport};
use super::import::{ImportError, ImportFormat, ImportOptions, import_pile};
use super::io::read_pile_with;
use super::types::Pile;

/// A pile read by [`load`], with what its reader has to say.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The pile.
    pub pile: Pile,
    /// What [`check`](super::check) measured.
    pub report: PileReport,
    /// `None` for a pile file, else the format it was imported from.
    pub imported: Option<ImportFormat>,
    /// Notes of the reader (e.g. which frame of a dump was read).
    pub notes: Vec<String>,
    /// Warnings: the pile is used, with what they say.
    pub warnings: Vec<String>,
}

/// Why a path could not be read as a pile.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("reading pile file {}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A pile file that is refused.
    #[error("reading pile file {}", path.display())]
    Pile {
        /// The path.
        path: PathBuf,
        /// The cause.
        #[source]
        source: PileError,
    },
    /// A foreign file that is refused.
    #[error("importing {} as a {}", path.display(), format.as_str())]
    Import {
        /// The path.
        path: PathBuf,
        /// The format it was read as.
        format: ImportFormat,
        /// The cause.
        #[source]
        source: ImportError,
    },
    /// Not a format isopile reads.
    #[error(
        "reading {}: not a pile file, LAMMPS dump, LAMMPS data file or CSV with a header naming \
         x, y, radius",
        path.display()
    )]
    Unknown {
        /// The path.
        path: PathBuf,
    },
}

/// Read the pile at `path`: a pile file (its first non-blank byte is `{`)
/// or, by the format its first lines show, a LAMMPS dump, a LAMMPS data
/// file or CSV, imported with `opts`. Import options other than
/// `max_overlap` do not apply to pile files, which name their floor.
pub fn load(path: &Path, opts: &ImportOptions) -> Result<Loaded, LoadError> {
    load_as(path, None, opts)
}

/// [`load`] with the foreign format given instead of guessed.
pub fn load_as(
    path: &Path,
    format: Option<ImportFormat>,
    opts: &ImportOptions,
) -> Result<Loaded, LoadError> {
    let io = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(io)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        ))
    })?;
    let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let is_json = body.trim_start().starts_with('{');
    if format.is_none() && is_json {
        let check = CheckOptions {
            max_overlap: opts.max_overlap,
        };
        let (pile, report) =
            read_pile_with(body.as_bytes(), &check).map_err(|source| LoadError::Pile {
                path: path.to_path_buf(),
                source,
            })?;
        let warnings = report
            .warnings
            .iter()
            .map(|w| w.describe(&super::check::FieldNames))
            .collect();
        return Ok(Loaded {
            pile,
            report,
            imported: None,
            notes: Vec::new(),
            warnings,
        });
    }
    let format = format
        .or_else(|| ImportFormat::detect(body))
        .ok_or_else(|| LoadError::Unknown {
            path: path.to_path_buf(),
        })?;
    let im = import_pile(body, format, opts).map_err(|source| LoadError::Import {
        path: path.to_path_buf(),
        format,
        source,
    })?;
    Ok(Loaded {
        pile: im.pile,
        report: im.report,
        imported: Some(format),
        notes: im.notes,
        warnings: im.warnings,
    })
}
