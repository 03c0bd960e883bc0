//! `isopile study`: run a study spec, merge shards, write the report.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Subcommand;
use indicatif::{ProgressBar, ProgressStyle};

use isopile::study::report::report_results;
use isopile::study::{
    Event, RunOptions, Shard, StudySpec, merge, record_warnings, run, write_merge_summary,
    write_plan, write_run_summary,
};

use super::util::stdout;

/// Run a study (`isopile study SPEC`), or merge or report one.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<StudyCommand>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand, Debug)]
enum StudyCommand {
    /// Merge the results directories of the shards of one study.
    Merge(MergeArgs),
    /// Table 1 and the paper's figures (PNG, SVG and CSV) from a results directory.
    Report(ReportArgs),
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Study spec (TOML), e.g. data/studies/quick.toml.
    #[arg(required = true)]
    spec: Option<PathBuf>,
    /// Results directory [default: results/<study name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Realizations run in parallel [default: the number of cores].
    #[arg(long)]
    jobs: Option<usize>,
    /// Continue a results directory that already holds records; nothing
    /// finished is recomputed.
    #[arg(long)]
    resume: bool,
    /// Run every n-th realization only, `i/n` with 1 <= i <= n (for a
    /// cluster job array; join the shards with `isopile study merge`).
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Stop after this many realizations (the rest stays pending for
    /// `--resume`): to measure what part of a study costs.
    #[arg(long)]
    limit: Option<usize>,
    /// List the realizations and exit.
    #[arg(long)]
    dry_run: bool,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// Results directories to merge (the shards).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Merged results directory (may be one of the inputs).
    #[arg(long, short)]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
struct ReportArgs {
    /// Results directory of a study.
    dir: PathBuf,
    /// Where to write the report [default: DIR/report].
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// Run the subcommand.
pub fn run_cli(a: Args) -> Result<()> {
    let mut out = stdout();
    match a.command {
        Some(StudyCommand::Merge(m)) => {
            refuse_stdout(&m.out)?;
            let s = merge(&m.dirs, &m.out)?;
            for t in &s.torn {
                say!("warning: {t}");
            }
            Ok(write_merge_summary(&mut out, &s, &m.out)?)
        }
        Some(StudyCommand::Report(r)) => {
            let done = report_results(&r.dir, r.out.as_deref())?;
            for t in &done.torn {
                say!(
                    "warning: {t}; the report leaves its realization out (`isopile study SPEC \
                     --out {} --resume` repairs the file)",
                    r.dir.display()
                );
            }
            if done.failed > 0 {
                say!(
                    "warning: {} of {} realization(s) failed; the report says what each table \
                     and figure leaves out (its section Realizations lists them)",
                    done.failed,
                    done.records
                );
            }
            writeln!(
                out,
                "report of {} realization(s): {} file(s) in {}",
                done.records,
                done.summary.files.len(),
                done.dir.display()
            )?;
            Ok(())
        }
        None => run_study(a.run, &mut out),
    }?;
    out.flush()?;
    Ok(())
}

fn run_study(a: RunArgs, out: &mut impl Write) -> Result<()> {
    let Some(path) = a.spec else {
        bail!("isopile study needs a spec file, e.g. data/studies/quick.toml");
    };
    let (spec, text) = StudySpec::read(&path)?;
    let dir = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&spec.name));
    if a.dry_run {
        return Ok(write_plan(out, &spec, a.shard, &dir)?);
    }
    refuse_stdout(&dir)?;
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let opts = RunOptions {
        dir: dir.clone(),
        jobs,
        shard: a.shard,
        resume: a.resume,
        limit: a.limit,
    };
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} realizations  {elapsed} elapsed, ETA {eta}  {msg}",
            )
            .expect("valid template"),
        );
        b
    };
    let summary = run(&spec, &text, &opts, &|e| match e {
        Event::Start { pending, skipped } => {
            bar.set_length(pending as u64);
            if skipped > 0 {
                bar.println(format!("{skipped} realization(s) already done"));
            }
        }
        Event::Finished { record, cost } => {
            bar.inc(1);
            bar.set_message(format!("{} ({:.1} s)", record.key, cost.settle_seconds));
            for w in record_warnings(record) {
                bar.println(w);
            }
        }
    });
    bar.finish_and_clear();
    let summary = summary?;
    write_run_summary(out, &summary, &dir)?;
    out.flush()?;
    // failed realizations: their records are written, the run's status is 1
    Ok(summary.check()?)
}

/// A results directory named `-` (or `/dev/stdout`) is standard output,
/// which cannot hold one: refused, rather than a directory named `-`.
fn refuse_stdout(dir: &std::path::Path) -> Result<()> {
    if isopile::report::names_stdout(dir) {
        return Err(isopile::report::WriteError::StdoutDirectory.into());
    }
    Ok(())
}
