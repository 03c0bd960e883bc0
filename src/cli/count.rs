//! `isopile count`: the isostaticity counting report (issue 4).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;
use rayon::prelude::*;

use isopile::count::{CountParams, NUMERIC_MAX_DOF, NumericPolicy, Tangential, count, summarize};
use isopile::report::{Counted, count_json, count_table, write_count_csv, write_count_files};

use super::args::{ImportArgs, load_pile_with, piles_or_bundled, plain, warn_if_not_static};
use super::util::stdout;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Format {
    Table,
    Json,
    Csv,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum NumericArg {
    Auto,
    Always,
    Never,
}

/// Count contacts, rattlers, floppy modes and states of self-stress.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile files; none: the bundled piles (data/piles/*.json).
    piles: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Rotations and tangential constraints: auto = as the pile was made.
    #[arg(long, default_value = "auto", value_parser = plain::<Tangential>())]
    tangential: Tangential,
    /// Numerical rank (dense SVD): auto = when N_dof <= --max-numeric-dof.
    #[arg(long, value_enum, default_value = "auto")]
    numeric: NumericArg,
    /// Largest N_dof for the automatic numerical rank.
    #[arg(long, default_value_t = NUMERIC_MAX_DOF)]
    max_numeric_dof: usize,
    /// Also write per-disk CSV (rattler, bulk, rigid cluster), the zeta
    /// histograms, summary.csv and groups.csv into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    import: ImportArgs,
}

impl Args {
    /// Whether the output asked for is JSON (an error is then printed as
    /// JSON on stdout too).
    pub fn json(&self) -> bool {
        matches!(self.format, Format::Json)
    }
}

pub fn run(args: Args) -> Result<()> {
    let paths = piles_or_bundled(&args.piles)?;
    let params = CountParams {
        tangential: args.tangential,
        numeric: match args.numeric {
            NumericArg::Auto => NumericPolicy::UpTo(args.max_numeric_dof),
            NumericArg::Always => NumericPolicy::Always,
            NumericArg::Never => NumericPolicy::Never,
        },
        remove_rattlers: true,
        clusters: true,
    };
    // One pile per thread; each SVD runs on one core.
    faer::set_global_parallelism(faer::Par::Seq);
    let counted: Vec<Counted> = paths
        .par_iter()
        .map(|path| -> Result<Counted> {
            let loaded = load_pile_with(path, &args.import)?;
            warn_if_not_static(path, &loaded);
            let report = count(&loaded.pile, &params)
                .with_context(|| format!("counting pile file {}", path.display()))?;
            let r = &report.rigidity;
            if let Some(w) = r.generic_warning() {
                say!("warning: {}: {w}", path.display());
            }
            if let Some(w) = r.clusters_warning() {
                say!("warning: {}: {w}", path.display());
            }
            Ok(Counted {
                path: path.clone(),
                loaded,
                report,
            })
        })
        .collect::<Result<_>>()?;
    for (k, a) in counted.iter().enumerate() {
        let same = |b: &&Counted| b.loaded.pile.mobile == a.loaded.pile.mobile;
        if let Some(b) = counted[..k].iter().find(same) {
            say!(
                "warning: {} holds the same disks as {}: it is counted twice in the group \
                 statistics, as two realizations",
                a.path.display(),
                b.path.display()
            );
        }
    }
    let groups = summarize(counted.iter().map(|c| (&c.loaded.pile, &c.report)));
    // the files first: a run whose files fail prints no report
    if let Some(dir) = &args.out {
        write_count_files(dir, &counted, &groups, &mut |note| say!("note: {note}"))?;
    }
    let mut w = stdout();
    match args.format {
        Format::Table => count_table(&mut w, &counted, &groups)?,
        Format::Json => count_json(&mut w, &counted, &groups)?,
        Format::Csv => write_count_csv(&mut w, &counted)?,
    }
    w.flush()?;
    Ok(())
}
