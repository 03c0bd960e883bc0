//! The lines `isopile study` prints: the plan of a dry run, the summary of
//! a run, of a merge and of a report.

use std::io::{self, Write};
use std::path::Path;

use super::record::Record;
use super::run::RunSummary;
use super::spec::StudySpec;
use super::store::{MergeSummary, Shard};

/// `--dry-run`: one line per ensemble (realizations, N, L, how many k_n
/// values and seeds), then how many of them `shard` runs into `dir`.
pub fn write_plan(
    w: &mut impl Write,
    spec: &StudySpec,
    shard: Option<Shard>,
    dir: &Path,
) -> io::Result<()> {
    let all = spec.realizations();
    for e in &spec.ensembles {
        let n = all.iter().filter(|r| r.ensemble == e.name).count();
        writeln!(
            w,
            "{:<12} {:>6} realizations (N = {}, L = {}, {} k_n value(s), {} seed(s))",
            e.name,
            n,
            e.n,
            e.width,
            e.k_n.len(),
            e.seeds
        )?;
    }
    let mine = all
        .iter()
        .filter(|r| shard.is_none_or(|s| s.contains(r.index)))
        .count();
    writeln!(
        w,
        "{mine} of {} realizations in this run, into {}",
        all.len(),
        dir.display()
    )
}

/// What a run did (and on how many threads), and where its results are.
pub fn write_run_summary(w: &mut impl Write, s: &RunSummary, dir: &Path) -> io::Result<()> {
    writeln!(
        w,
        "{} realization(s) finished ({} with errors), {} already done, {} of {} pending; \
         {:.1} s wall, {:.1} s summed over realizations on {} thread(s)",
        s.finished,
        s.failed,
        s.skipped,
        s.total - s.skipped - s.finished,
        s.total,
        s.wall_seconds,
        s.cpu_seconds,
        s.threads
    )?;
    writeln!(
        w,
        "results in {}; report: isopile study report {}",
        dir.display(),
        dir.display()
    )
}

/// The warnings of a finished realization, a line each: its error, and
/// the error of each response that failed.
pub fn record_warnings(record: &Record) -> Vec<String> {
    let key = &record.key;
    let responses = record.responses.iter().filter_map(|r| r.error.as_ref());
    (record
        .error
        .iter()
        .map(|err| format!("warning: {key}: {err}")))
    .chain(responses.map(|err| format!("warning: {key} response: {err}")))
    .collect()
}

/// What a merge into `out` wrote.
pub fn write_merge_summary(w: &mut impl Write, s: &MergeSummary, out: &Path) -> io::Result<()> {
    writeln!(
        w,
        "merged {} realization(s) into {} ({} missing, {} kept piles)",
        s.records,
        out.display(),
        s.missing,
        s.piles
    )
}
