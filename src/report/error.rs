//! [`WriteError`]: why an output could not be written.

use std::path::PathBuf;

/// A boxed error of any kind, for [`WriteError::Other`].
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Why an output file or directory could not be written. Each message is
/// the text the user sees; the error it wraps, if any, is its
/// [`source`](std::error::Error::source), so the CLI's `error: {e:#}` reads
/// "writing out.csv: No space left on device (os error 28)".
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// An I/O error on `path` while `doing` it ("creating", "opening",
    /// "replacing", "output", "creating output directory", ...).
    #[error("{doing} {}", path.display())]
    Path {
        /// What was being done, as the message says it.
        doing: &'static str,
        /// The path it was done to.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The rename of a finished temporary file onto its target failed.
    #[error("renaming {} to {}", from.display(), to.display())]
    Rename {
        /// The temporary file.
        from: PathBuf,
        /// The output it was to become.
        to: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The directory an output would land in does not exist.
    #[error("output {}: the directory {} does not exist", path.display(), dir.display())]
    NoDirectory {
        /// The output.
        path: PathBuf,
        /// Its missing directory.
        dir: PathBuf,
    },
    /// `-` (standard output) given where a directory of files is written.
    #[error(
        "output - is standard output, which cannot hold a directory of several files; name a \
         directory"
    )]
    StdoutDirectory,
    /// An output file names a directory.
    #[error("output {} is a directory; give a file name", .0.display())]
    IsDirectory(PathBuf),
    /// An output file is one this run reads (`settle s.toml -o s.toml`).
    #[error(
        "output {} is the input {}: isopile never writes over a file it reads; give another name",
        path.display(),
        input.display()
    )]
    IsInput {
        /// The output.
        path: PathBuf,
        /// The input it is, as it was named.
        input: PathBuf,
    },
    /// An output file names a socket.
    #[error("output {} is a socket; isopile cannot write to it", .0.display())]
    Socket(PathBuf),
    /// An output file names a block device.
    #[error("output {} is a block device; isopile refuses to write to it", .0.display())]
    BlockDevice(PathBuf),
    /// An output's symbolic links do not end (more than 40 levels).
    #[error("output {}: too many levels of symbolic links", .0.display())]
    LinkLoop(PathBuf),
    /// An output is a FIFO that no process reads.
    #[error("no process is reading the FIFO {}", .0.display())]
    NoReader(PathBuf),
    /// An output directory names an existing file.
    #[error("output directory {} is a file, not a directory", .0.display())]
    DirIsFile(PathBuf),
    /// What was to be written could not be formed (a push of a floor disk
    /// the pile does not have).
    #[error(transparent)]
    Stiffness(#[from] crate::stiffness::StiffnessError),
    /// The directory a flag names for outputs is a file.
    #[error("{flag} {}: is a file, not a directory", path.display())]
    FlagDirIsFile {
        /// The flag (`--csv`).
        flag: &'static str,
        /// The file it names.
        path: PathBuf,
    },
    /// A plot a flag names is not a `.png` file name.
    #[error("{flag} {}: the plot is a PNG; give a file name ending in .png", path.display())]
    NotPng {
        /// The flag (`--plot`).
        flag: &'static str,
        /// The path it names.
        path: PathBuf,
    },
    /// The directory of an output a flag names does not exist.
    #[error("{flag} {}: the directory {} does not exist", path.display(), dir.display())]
    FlagNoDirectory {
        /// The flag (`--plot`).
        flag: &'static str,
        /// The output.
        path: PathBuf,
        /// Its missing directory.
        dir: PathBuf,
    },
    /// One command names the same output twice.
    #[error(
        "output {} is written twice in one command (also as {}): give the outputs different paths",
        path.display(),
        also.display()
    )]
    Twice {
        /// The second name of the output.
        path: PathBuf,
        /// The name it was staged under first.
        also: PathBuf,
    },
    /// An output path without a file name (`..`, `/`).
    #[error("output path {} has no file name", .0.display())]
    NoFileName(PathBuf),
    /// Writing the content of `path` failed; `source` says why.
    #[error("writing {}", path.display())]
    Writing {
        /// The output.
        path: PathBuf,
        /// Why.
        #[source]
        source: Box<WriteError>,
    },
    /// The embedded font would not load.
    #[error("the embedded font is not a valid TrueType font")]
    Font,
    /// A plotters backend failed (its message: plotters' error types are
    /// generic over the backend).
    #[error("{0}")]
    Plot(String),
    /// An I/O error without more context.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A JSON encoding error.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A CSV encoding error.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// A pile that would not encode.
    #[error(transparent)]
    Pile(#[from] crate::pile::PileError),
    /// An error of the code that writes the content (e.g. a pile encoder, a
    /// figure).
    #[error(transparent)]
    Other(BoxError),
}

impl WriteError {
    /// An I/O error on `path` while `doing` it.
    pub fn path(doing: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        WriteError::Path {
            doing,
            path: path.into(),
            source,
        }
    }

    /// The kind of the I/O error behind this one, if there is one: through
    /// the variants that show their inner error as their own (so a closed
    /// standard output is found however deep the write that met it).
    pub fn io_kind(&self) -> Option<std::io::ErrorKind> {
        match self {
            WriteError::Io(e) | WriteError::Path { source: e, .. } => Some(e.kind()),
            WriteError::Rename { source, .. } => Some(source.kind()),
            WriteError::Json(e) => e.io_error_kind(),
            WriteError::Csv(e) => match e.kind() {
                csv::ErrorKind::Io(io) => Some(io.kind()),
                _ => None,
            },
            WriteError::Writing { source, .. } => source.io_kind(),
            WriteError::Other(e) => e.downcast_ref::<std::io::Error>().map(|e| e.kind()),
            _ => None,
        }
    }

    /// A plotters error, by its message.
    pub fn plot(e: impl std::fmt::Display) -> Self {
        WriteError::Plot(e.to_string())
    }

    /// Any other error of the code that writes the content.
    pub fn other(e: impl Into<BoxError>) -> Self {
        WriteError::Other(e.into())
    }

    /// `self` as the reason writing `path` failed.
    pub fn writing(self, path: impl Into<PathBuf>) -> Self {
        WriteError::Writing {
            path: path.into(),
            source: Box::new(self),
        }
    }
}

/// `.io_at("creating", path)` on an I/O result.
pub(super) trait IoAt<T> {
    fn io_at(self, doing: &'static str, path: &std::path::Path) -> Result<T, WriteError>;
}

impl<T> IoAt<T> for std::io::Result<T> {
    fn io_at(self, doing: &'static str, path: &std::path::Path) -> Result<T, WriteError> {
        self.map_err(|e| WriteError::path(doing, path, e))
    }
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for WriteError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        WriteError::plot(e)
    }
}
