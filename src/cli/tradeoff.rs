//! `isopile tradeoff`: what accuracy costs in time, for every way isopile
//! has to get the response of a pile.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;

use isopile::report::{
    check_plot_path, plot_tradeoff, tradeoff_settle_header, tradeoff_settle_row, tradeoff_table,
};
use isopile::response::{Site, TradeoffError, TradeoffParams, resettle, settle_ends, tradeoff};

use super::args::{
    ImportArgs, load_pile_with, one_site, parse_site, pile_or_default, warn_if_not_static,
};
use super::util::stdout;

/// Error against wall time of the direct solve (with and without
/// refinement), conjugate gradients at tolerances 1e-4 to 1e-12, and the MD
/// push at stop thresholds 1e-9 to 1e-21; errors against the refined direct
/// solution.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file [default: the bundled frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// Push site.
    #[arg(long, default_value = "center", value_parser = parse_site)]
    site: Site,
    /// Draw the table as a log-log PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Skip the MD rows (minutes on stiff piles).
    #[arg(long)]
    no_md: bool,
    /// Stop thresholds of the MD rows (m0 g sigma0). A threshold below the
    /// kinetic energy the round-off of the pile's forces keeps up may never
    /// hold; that relaxation then runs to --md-max-time.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1e-9,1e-12,1e-15,1e-18,1e-21"
    )]
    md_stop_ke: Vec<f64>,
    /// Guard on each MD relaxation's simulated time.
    #[arg(long, default_value_t = 5000.0)]
    md_max_time: f64,
    /// MD push, in units of m0/k_n (the paper's push is 1).
    #[arg(long, default_value_t = 1.0)]
    push: f64,
    /// Also re-settle the pile's scene by the DEM alone at stop thresholds
    /// 1e-9 .. 1e-15 and with the quasi-static finish, and report contacts,
    /// z, D_y of the centre push and time (settling from scratch: minutes).
    #[arg(long)]
    settle: bool,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn run(args: Args) -> Result<()> {
    let mut params = TradeoffParams {
        md_stop_ke: args.md_stop_ke.clone(),
        md_max_time: args.md_max_time,
        push: args.push,
    };
    params.validate()?;
    if args.no_md {
        params.md_stop_ke.clear();
    }
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    // after the pile is read, so that a plot over it is refused too
    if let Some(png) = &args.plot {
        check_plot_path(png)?;
    }
    warn_if_not_static(&path, &loaded);
    let pile = &loaded.pile;
    let site = one_site(
        pile,
        args.site,
        &path,
        "--site all is not available for tradeoff: name one site",
    )?;
    let rows = tradeoff(pile, site, &params).map_err(|e| match e {
        TradeoffError::Reference(e) => {
            anyhow::Error::new(e).context(format!("response of {}", path.display()))
        }
        TradeoffError::Push(e) => {
            anyhow::Error::new(e).context(format!("--push {:?} m0/k_n", args.push))
        }
        e => e.into(),
    })?;
    for note in rows.iter().filter_map(|r| r.note.as_ref()) {
        say!("note: {note}");
    }
    let mut out = stdout();
    tradeoff_table(&mut out, &path, site, &rows)?;
    if args.settle {
        let (Some(scene), Some(params)) = (pile.scene(), pile.settle_params()) else {
            anyhow::bail!("--settle settles the pile's scene again, and an imported pile has none");
        };
        tradeoff_settle_header(&mut out, pile)?;
        let mut previous = None;
        for (finish, stop) in settle_ends(params) {
            let row = resettle((scene, &pile.law, params), finish, stop)?;
            tradeoff_settle_row(&mut out, &row, previous)?;
            previous = row.d_y_center;
        }
    }
    if let Some(png) = &args.plot {
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        plot_tradeoff(png, &name, &rows)?;
        writeln!(out, "plot    {}", png.display())?;
    }
    out.flush()?;
    Ok(())
}
