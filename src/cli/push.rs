//! `isopile push`: slow-push MD of a floor disk, checked against the linear
//! solve on the same pile.

use std::path::PathBuf;

use anyhow::{Result, anyhow};

use isopile::dem::{PushParams, RampShape, Reference};
use isopile::report::{PushReport, push_json, push_table};
use isopile::response::{MdCheckError, Prestress, Site, md_check};

use super::args::{
    Format, ImportArgs, ModelArgs, load_pile_with, one_site, parse_site, pile_or_default,
    warn_if_not_static,
};
use super::util::stdout;

/// Push a floor disk slowly in MD and compare with `isopile respond`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file [default: the bundled frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// Push site: `center` or a floor disk index k.
    #[arg(long, default_value = "center", value_parser = parse_site)]
    site: Site,
    /// Push |delta r0| in sigma0 [default: m0/k_n, the paper's choice].
    #[arg(long)]
    push: Option<f64>,
    /// Duration of the push, sqrt(sigma0/g).
    #[arg(long, default_value_t = 5.0)]
    ramp: f64,
    /// Velocity profile of the push: `linear` (constant velocity) or
    /// `smooth` ((1 - cos 2 pi t/T) / T: starts and stops at rest; with a
    /// ramp much longer than the softest mode's period it leaves it
    /// unexcited).
    #[arg(long, value_enum, default_value = "linear")]
    ramp_shape: ShapeArg,
    /// Relax before and after the push until every disk's kinetic energy
    /// stays below this (m0 g sigma0). Must shrink with the push.
    #[arg(long, default_value = "1e-15")]
    stop_ke: f64,
    /// Stop the relaxation after the push instead when the largest change
    /// of any d_i = delta r_i / push over one check interval (0.5 time
    /// units) stays below this, 8 checks in a row.
    #[arg(long)]
    stop_dx: Option<f64>,
    /// Measure d from the unpushed pile `relaxed` to --stop-ke before the
    /// push, or from an unpushed `twin` integrated alongside (cancels the
    /// pile's own slow leftover motion; twice the MD after the push).
    #[arg(long, value_enum, default_value = "relaxed")]
    reference: ReferenceArg,
    /// Integrate absolute coordinates instead of displacements from the
    /// pile's positions (shows the round-off floor; for comparison only).
    #[arg(long)]
    absolute: bool,
    /// Guard on each relaxation's simulated time.
    #[arg(long, default_value_t = 5000.0)]
    max_time: f64,
    /// Time step of the MD [default: the settling rule with the pile's
    /// lightest disk, 0.05 sqrt(m_min/k_n) Newtonian].
    #[arg(long)]
    dt: Option<f64>,
    #[command(flatten)]
    model: ModelArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    #[command(flatten)]
    import: ImportArgs,
}

/// `--ramp-shape`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ShapeArg {
    Linear,
    Smooth,
}

/// `--reference`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ReferenceArg {
    Relaxed,
    Twin,
}

impl Args {
    /// Whether the output asked for is JSON (an error is then printed as
    /// JSON on stdout too).
    pub fn json(&self) -> bool {
        matches!(self.format, Format::Json)
    }
}

pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    let pile = &loaded.pile;
    let eq = loaded.report.equilibrium;
    warn_if_not_static(&path, &loaded);
    let site = one_site(
        pile,
        args.site,
        &path,
        "--site all is not available for the MD push: push one site at a time",
    )?;
    let mut p = PushParams::for_pile(pile, site as usize);
    p.push = args.push.unwrap_or(1.0 / pile.law.k_n);
    p.ramp = args.ramp;
    p.ramp_shape = match args.ramp_shape {
        ShapeArg::Linear => RampShape::Linear,
        ShapeArg::Smooth => RampShape::Smooth,
    };
    p.stop_ke = args.stop_ke;
    p.stop_dx = args.stop_dx;
    p.reference = match args.reference {
        ReferenceArg::Relaxed => Reference::Relaxed,
        ReferenceArg::Twin => Reference::Twin,
    };
    p.anchored = !args.absolute;
    p.max_time = args.max_time;
    if let Some(dt) = args.dt {
        p.dt = dt;
    }
    let stiffness = args.model.stiffness();
    let checked = md_check(pile, stiffness, p, &mut |w| say!("warning: {w}")).map_err(|e| {
        let pile = path.display();
        match e {
            MdCheckError::Linear(e) => {
                anyhow!(e).context(format!("linear response of pile {pile}"))
            }
            MdCheckError::Push(e) => anyhow!(e).context(format!("MD push of pile {pile}")),
            e => e.into(),
        }
    })?;
    if checked.comparison.absolute {
        say!(
            "note: floor disk {site} touches no mobile disk: the linear response is zero, so the \
             errors reported are absolute"
        );
    }
    let report = PushReport {
        path: &path,
        site,
        pile,
        equilibrium: &eq,
        check: &checked,
        prestress: stiffness.prestress == Prestress::On,
    };
    let mut w = stdout();
    match args.format {
        Format::Json => push_json(&mut w, &report)?,
        Format::Table => push_table(&mut w, &report)?,
    }
    Ok(())
}
