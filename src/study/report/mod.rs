//! Reports of a study: Table 1 (fits with bootstrap errors), Figs. 2-10 as
//! PNG and SVG, each with the CSV behind it.

use std::path::Path;

use super::{Record, StudySpec};

/// What [`write_report`] wrote.
#[derive(Clone, Debug, Default)]
pub struct ReportSummary {
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
}

/// Write the report of `records` (of the study `spec`, whose results
/// directory is `results_dir`, for kept piles) into `out_dir`.
pub fn write_report(
    spec: &StudySpec,
    records: &[Record],
    results_dir: &Path,
    out_dir: &Path,
) -> anyhow::Result<ReportSummary> {
    let _ = (spec, records, results_dir, out_dir);
    anyhow::bail!("study report is not implemented yet")
}
