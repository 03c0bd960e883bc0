//! Ensemble studies: the paper's Table 1 and Figs. 2-10 from one spec.
//!
//! A [`StudySpec`] (TOML, `data/studies/`) lists ensembles of realizations
//! (procedure x k_n x seed). [`run()`] settles and measures the pending ones
//! in parallel and appends one [`Record`] per finished realization to
//! `records.jsonl` in the results directory, so an interrupted study
//! resumes where it stopped; `--shard i/n` runs every n-th realization and
//! [`store::merge`] joins the shards. [`report`] turns the records into
//! Table 1, the figures and the CSV behind them.

pub mod error;
pub mod record;
pub mod report;
pub mod run;
pub mod spec;
pub mod store;
pub mod text;

pub use error::{StudyError, chain};
pub use record::{
    CostRecord, CountRecord, MapsRecord, Record, ResponseRecord, SettleRecord, ZetaRecord,
    pile_file_name,
};
pub use run::{Event, RunOptions, RunSummary, run};
pub use spec::{
    EnsembleSpec, Measure, Procedure, Realization, ResponseModel, SavePiles, SiteSpec, SpecError,
    StudySpec, UnknownProcedure,
};
pub use store::{MergeSummary, Shard, ShardError, merge};
pub use text::{record_warnings, write_merge_summary, write_plan, write_run_summary};
