//! [`StudyError`]: why a study, a merge or a report stopped.

use std::path::PathBuf;

use crate::draw::DrawError;
use crate::report::WriteError;

use super::spec::SpecError;

/// Why a study run, a merge or a report stopped. Each message is the text
/// the user sees; the error it wraps, if any, is its
/// [`source`](std::error::Error::source), so the CLI's `error: {e:#}` (or
/// [`chain`]) reads "creating out/piles: Permission denied (os error 13)".
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// An I/O error on `path` while `doing` it ("reading", "creating",
    /// "appending to", "reading directory").
    #[error("{doing} {}", path.display())]
    Io {
        /// What was being done, as the message says it.
        doing: &'static str,
        /// The path it was done to.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A records or costs file could not be opened for appending.
    #[error("opening {} for appending", .path.display())]
    OpenAppend {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// `dir/spec.toml` could not be read: `dir` is likely no results
    /// directory.
    #[error("reading {} (is {} a study results directory?)", path.display(), dir.display())]
    NoSpec {
        /// The spec file.
        path: PathBuf,
        /// The directory it was looked for in.
        dir: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The spec stored in a results directory is invalid.
    #[error("in {}", path.display())]
    Spec {
        /// The spec file.
        path: PathBuf,
        /// What is wrong with it (boxed: a spec error is large).
        #[source]
        source: Box<SpecError>,
    },
    /// A line of a records (or costs) file other than the last is not a
    /// valid record: the file is damaged.
    #[error("{}: line {line}: not a valid record: {error}", path.display())]
    BadLine {
        /// The JSON-lines file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The parse error (part of the message, not a source).
        error: serde_json::Error,
    },
    /// One realization is in two records files with different results.
    #[error(
        "realization {key} is in {} and in {} with different results; were they made by \
         different isopile versions?",
        first.display(),
        second.display()
    )]
    Conflict {
        /// The realization's key.
        key: String,
        /// The file read first.
        first: PathBuf,
        /// The file that disagrees.
        second: PathBuf,
    },
    /// A record (or cost line) whose key, index or recipe is not the
    /// spec's: a records file edited by hand, or copied from another study.
    #[error(
        "{}: the record of {key} is not a realization of this study's spec: {why}",
        path.display()
    )]
    Foreign {
        /// The JSON-lines file.
        path: PathBuf,
        /// The record's key.
        key: String,
        /// What disagrees.
        why: String,
    },
    /// The results directory names a file.
    #[error("results directory {} is a file; choose another --out", .0.display())]
    ResultsIsFile(PathBuf),
    /// The results directory holds a different spec.
    #[error(
        "{} holds a different study (its spec.toml differs from this spec); choose another --out",
        .0.display()
    )]
    DifferentSpec(PathBuf),
    /// The results directory holds finished records and `--resume` was not
    /// given.
    #[error(
        "{} already holds {count} finished realization(s) (and any line cut short by an \
         interrupted run); pass --resume to continue the study, or choose another --out",
        path.display()
    )]
    NotResumed {
        /// The records file.
        path: PathBuf,
        /// Records it holds.
        count: usize,
    },
    /// A study spec file could not be read.
    #[error("reading study spec {}", path.display())]
    ReadSpec {
        /// The spec file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A study spec file is invalid.
    #[error("in study spec {}", path.display())]
    InSpec {
        /// The spec file.
        path: PathBuf,
        /// What is wrong with it (boxed: a spec error is large).
        #[source]
        source: Box<SpecError>,
    },
    /// Realizations of a run ended with an error (their records, with the
    /// error, are written), or were recorded with one before and are not
    /// retried.
    #[error("{}", failed_message(*failed, *finished, *failed_before, key, error))]
    RealizationsFailed {
        /// Realizations finished in this run with an error.
        failed: usize,
        /// Realizations finished in this run.
        finished: usize,
        /// Realizations of the run's shard recorded with an error before.
        failed_before: usize,
        /// Key of the first failed realization (lowest index).
        key: String,
        /// Its error.
        error: String,
    },
    /// `study report` of a results directory that holds no record yet
    /// (and the torn last lines dropped, if any).
    #[error(
        "{} holds no finished realizations{}",
        dir.display(),
        torn.iter().map(|t| format!(" ({t})")).collect::<String>()
    )]
    NoRecords {
        /// The results directory.
        dir: PathBuf,
        /// Torn last lines of its records files, dropped.
        torn: Vec<super::store::TornLine>,
    },
    /// Another run is writing the same shard of the results directory.
    #[error(
        "another isopile study is running into {}{}: wait for it to end (then --resume), or use \
         another --out or --shard",
        dir.display(),
        shard.as_ref().map(|s| format!(" ({s})")).unwrap_or_default()
    )]
    Busy {
        /// The results directory.
        dir: PathBuf,
        /// The shard, if the run is one.
        shard: Option<String>,
    },
    /// The merge target is a file.
    #[error("merge target {} is a file, not a directory", .0.display())]
    MergeIntoFile(PathBuf),
    /// The merge target is not empty and holds no study.
    #[error(
        "merge target {} is not empty and holds no study (no spec.toml): refusing to merge into \
         it; choose an empty or new --out",
        .0.display()
    )]
    MergeIntoNonStudy(PathBuf),
    /// The merge target holds another study.
    #[error(
        "merge target {} holds a different study (its spec.toml differs from the shards'): \
         refusing to merge into it; choose an empty or new --out",
        .0.display()
    )]
    MergeIntoOtherStudy(PathBuf),
    /// The merge target holds a file that is not part of a study.
    #[error(
        "merge target {} holds {name}, which is not part of a study results directory: refusing \
         to merge into it; choose an empty or new --out",
        dir.display()
    )]
    MergeIntoForeign {
        /// The merge target.
        dir: PathBuf,
        /// The foreign file's name.
        name: String,
    },
    /// `study merge` without a results directory.
    #[error("study merge needs at least one results directory")]
    MergeNothing,
    /// Two inputs of a merge hold different specs.
    #[error(
        "{} and {} hold different studies (their spec.toml differ)",
        first.display(),
        other.display()
    )]
    MergeDifferent {
        /// The first input.
        first: PathBuf,
        /// The input that differs.
        other: PathBuf,
    },
    /// Copying a kept pile into the merge target failed.
    #[error("copying {} to {}", from.display(), to.display())]
    Copy {
        /// The pile file.
        from: PathBuf,
        /// Its copy.
        to: PathBuf,
        /// Why.
        #[source]
        source: WriteError,
    },
    /// The worker threads would not start.
    #[error("starting the worker threads")]
    Threads(#[source] rayon::ThreadPoolBuildError),
    /// An output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Draw(#[from] DrawError),
    /// An I/O error without more context.
    #[error(transparent)]
    Os(#[from] std::io::Error),
    /// A JSON encoding error.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// Formatting the report's text failed.
    #[error(transparent)]
    Fmt(#[from] std::fmt::Error),
    /// A Fig. 5 panel: the kept pile file would not read.
    #[error("reading pile file {}", path.display())]
    Pile {
        /// The pile file.
        path: PathBuf,
        /// Why.
        #[source]
        source: crate::pile::PileError,
    },
    /// A Fig. 5 panel: the field recorded beside a kept pile is not one
    /// of that pile.
    #[error("Fig. 5 field {}: {why}", path.display())]
    Field {
        /// The field file (`<pile stem>.fig5.json`).
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
    /// A Fig. 5 panel: no mobile disk touches the floor.
    #[error("no mobile disk touches the floor")]
    NoSite,
    /// A Fig. 5 panel: the response would not solve.
    #[error("response of {} at site {site}", path.display())]
    Response {
        /// The pile file.
        path: PathBuf,
        /// The site pushed.
        site: u32,
        /// Why.
        #[source]
        source: crate::response::ResponseError,
    },
}

impl StudyError {
    /// The kind of the I/O error behind this one, if there is one
    /// ([`WriteError::io_kind`]).
    pub fn io_kind(&self) -> Option<std::io::ErrorKind> {
        match self {
            StudyError::Io { source, .. }
            | StudyError::OpenAppend { source, .. }
            | StudyError::NoSpec { source, .. }
            | StudyError::ReadSpec { source, .. }
            | StudyError::Os(source) => Some(source.kind()),
            StudyError::Json(e) => e.io_error_kind(),
            StudyError::Write(e) | StudyError::Copy { source: e, .. } => e.io_kind(),
            StudyError::Draw(e) => e.io_kind(),
            _ => None,
        }
    }

    /// An I/O error on `path` while `doing` it.
    pub fn io(
        doing: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| StudyError::Io {
            doing,
            path,
            source,
        }
    }
}

/// The message of [`StudyError::RealizationsFailed`].
fn failed_message(
    failed: usize,
    finished: usize,
    failed_before: usize,
    key: &str,
    error: &str,
) -> String {
    const NOT_RETRIED: &str = "not retried: the same spec fails the same way";
    let what = match (failed, failed_before) {
        (0, b) => format!("{b} realization(s) recorded with errors ({NOT_RETRIED})"),
        (f, 0) => format!("{f} of {finished} realization(s) of this run ended with an error"),
        (f, b) => format!(
            "{f} of {finished} realization(s) of this run ended with an error, and {b} were \
             recorded with errors before ({NOT_RETRIED})"
        ),
    };
    format!(
        "{what}; first error: {key}: {error} (the records are kept: `isopile study report` \
         lists every failure)"
    )
}

/// `e` and its sources, joined by ": " (as the CLI prints an error).
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(x) = next {
        s.push_str(": ");
        s.push_str(&x.to_string());
        next = x.source();
    }
    s
}
