//! Reading a pile from a path, whatever the format.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::check::{CheckOptions, PileError, PileReport};
use super::import::{Frame, ImportError, ImportFormat, ImportOptions, import_pile};
use super::io::read_pile_text;
use super::recipe::Recipe;
use super::types::{Origin, Pile};

/// A pile read by [`load`], with what its reader has to say.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The pile.
    pub pile: Pile,
    /// What [`check`](super::check) measured.
    pub report: PileReport,
    /// `None` for a pile file, else the format it was imported from.
    pub imported: Option<ImportFormat>,
    /// The version of a pile file (1 or 2; `None` for an imported file).
    pub version: Option<u32>,
    /// Notes of the reader (e.g. which frame of a dump was read).
    pub notes: Vec<String>,
    /// Warnings: the pile is used, with what they say.
    pub warnings: Vec<String>,
}

impl Loaded {
    /// The equilibrium warning of the pile ([`Equilibrium::warning`]),
    /// with the likely cause for an imported frictional pile: its
    /// tangential springs start at zero, so the friction forces that held
    /// it are gone until it settles again.
    ///
    /// [`Equilibrium::warning`]: super::check::Equilibrium::warning
    pub fn static_warning(&self) -> Option<String> {
        let w = self.report.equilibrium.warning()?;
        let reset = self.pile.law.friction == crate::law::Friction::Frictional
            && matches!(self.pile.origin, Origin::Imported { .. });
        Some(if reset {
            format!(
                "{w}; this frictional pile was imported, and its tangential springs start at \
                 zero (CSV, dumps and data files carry no contact history): keep the pile file \
                 of a frictional pile, or settle it again"
            )
        } else {
            w
        })
    }
}

/// Why a path could not be read as a pile.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("reading {}", path.display())]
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

/// Largest pile file, or file to import, that isopile reads: 2 GiB (a pile
/// of [`MAX_DISKS`](super::MAX_DISKS) disks with its contacts is about 1 GiB).
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// Largest scene or study spec file: 16 MiB.
pub const MAX_SPEC_BYTES: u64 = 16 << 20;

/// Read a text file of at most `limit` bytes, refusing binary data (a NUL
/// byte in the first MiB) and files larger than the limit before reading
/// them whole (a device such as `/dev/zero` never ends), and with its line
/// endings made `\n` (Windows `\r\n` and old Mac `\r` alike).
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind};
    let f = std::fs::File::open(path)?;
    if f.metadata()?.is_dir() {
        return Err(Error::new(ErrorKind::InvalidInput, "is a directory"));
    }
    crate::inputs::note(path);
    let mut bytes = Vec::new();
    let mut r = f.take(limit + 1);
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let k = r.read(&mut chunk)?;
        if k == 0 {
            break;
        }
        if bytes.len() < (1 << 20) {
            if let Some(z) = chunk[..k].iter().position(|&b| b == 0) {
                return Err(Error::new(
                    ErrorKind::InvalidData,
                    format!(
                        "binary data (a NUL byte at offset {}), not a text file",
                        bytes.len() + z
                    ),
                ));
            }
        }
        bytes.extend_from_slice(&chunk[..k]);
        if bytes.len() as u64 > limit {
            return Err(Error::new(
                ErrorKind::InvalidData,
                format!("larger than {limit} bytes, the most isopile reads for this file"),
            ));
        }
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::new(
            ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    Ok(if text.contains('\r') {
        text.replace("\r\n", "\n").replace('\r', "\n")
    } else {
        text
    })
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
    let text = read_text(path, MAX_FILE_BYTES).map_err(io)?;
    let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let is_json = body.trim_start().starts_with('{');
    if format.is_none() && is_json {
        let check = CheckOptions {
            max_overlap: opts.max_overlap,
        };
        let (pile, report, version) =
            read_pile_text(body, &check).map_err(|source| LoadError::Pile {
                path: path.to_path_buf(),
                source,
            })?;
        let mut warnings: Vec<String> = report
            .warnings
            .iter()
            .map(|w| w.describe(&super::check::FieldNames))
            .collect();
        let ignored = ignored_for_pile_files(opts);
        if !ignored.is_empty() {
            warnings.push(format!(
                "{} ignored: a pile file names its floor, width, law and state itself (they \
                 apply to LAMMPS and CSV files)",
                ignored.join(", ")
            ));
        }
        return Ok(Loaded {
            pile,
            report,
            imported: None,
            version: Some(version),
            notes: Vec::new(),
            warnings,
        });
    }
    let format = format
        .or_else(|| ImportFormat::detect(body))
        .ok_or_else(|| LoadError::Unknown {
            path: path.to_path_buf(),
        })?;
    let frame_note = (format != ImportFormat::LammpsDump && opts.frame != Frame::Last).then(|| {
        format!(
            "--frame ignored: a {} holds one configuration (frames are a LAMMPS dump's)",
            format.as_str()
        )
    });
    let mut im = import_pile(body, format, opts).map_err(|source| LoadError::Import {
        path: path.to_path_buf(),
        format,
        source,
    })?;
    if let Origin::Imported { source, .. } = &mut im.pile.origin {
        *source = path.file_name().map(|f| f.to_string_lossy().into_owned());
    }
    im.warnings.extend(frame_note);
    Ok(Loaded {
        pile: im.pile,
        report: im.report,
        imported: Some(format),
        version: None,
        notes: im.notes,
        warnings: im.warnings,
    })
}

/// The import options set away from their defaults, which a pile file
/// does not use (named as the command line names them).
fn ignored_for_pile_files(opts: &ImportOptions) -> Vec<&'static str> {
    let d = ImportOptions::default();
    let mut out = Vec::new();
    if opts.floor.is_some() {
        out.push("the floor choice (--floor-type, --floor-below)");
    }
    if opts.width.is_some() {
        out.push("--import-width");
    }
    if opts.k_n != d.k_n {
        out.push("--import-kn");
    }
    if opts.friction != d.friction {
        out.push("--import-friction");
    }
    if opts.frame != d.frame {
        out.push("--frame");
    }
    out
}

/// Why a scene file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("reading scene file {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file holds no setting at all (empty, or only comments): a copy
    /// that failed, most likely; to settle the defaults, give no scene.
    #[error(
        "scene file {} sets nothing (it is empty or holds only comments); give no scene file to \
         settle the defaults",
        path.display()
    )]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The file is no valid scene (TOML).
    #[error("reading scene file {}", path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: toml::de::Error,
    },
}

/// Read the scene file (TOML, the keys of [`Recipe`]) at `path`, at most
/// [`MAX_SPEC_BYTES`]; not validated, so flags may still change it.
pub fn read_scene(path: &Path) -> Result<Recipe, SceneFileError> {
    let text = read_text(path, MAX_SPEC_BYTES).map_err(|source| SceneFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let recipe = toml::from_str::<Recipe>(&text).map_err(|source| SceneFileError::Toml {
        path: path.to_path_buf(),
        source,
    })?;
    if toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.is_empty()) {
        return Err(SceneFileError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(recipe)
}

/// The directory of the bundled piles, `data/piles` of the source tree.
pub fn bundled_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/piles")
}

/// The pile a command uses when none is given: the bundled frictionless
/// k_n = 1e6 response pile.
pub fn default_pile() -> PathBuf {
    bundled_dir().join("response-frictionless-kn1e6.json")
}

/// Why the bundled piles could not be listed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BundledError {
    /// The directory could not be read.
    #[error("no pile files given, and reading the bundled piles in {} failed", dir.display())]
    Io {
        /// The directory.
        dir: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The directory holds no pile file.
    #[error("no pile files given, and there are no bundled piles in {}", .0.display())]
    Empty(PathBuf),
}

/// The piles of a command that reads several: `given`, or when none is
/// given the bundled piles, `data/piles/*.json`, sorted by name.
pub fn piles_or_bundled(given: &[PathBuf]) -> Result<Vec<PathBuf>, BundledError> {
    if !given.is_empty() {
        return Ok(given.to_vec());
    }
    let dir = bundled_dir();
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|source| BundledError::Io {
            dir: dir.clone(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(BundledError::Empty(dir));
    }
    Ok(v)
}
