//! `isopile push`: slow-push MD of a floor disk, checked against the linear
//! solve on the same pile.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use isopile::dem::{PushParams, RampShape, Reference, slow_push};
use isopile::report::{PushReport, push_json, push_table};
use isopile::response::{Prestress, ResponseParams, Site, compare, push_floor_disk, translational};

use super::args::{
    Format, ImportArgs, ModelArgs, load_pile_with, one_site, parse_site, pile_or_default,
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
    #[arg(long, default_value_t = 1e-15)]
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

pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    let pile = &loaded.pile;
    let eq = loaded.report.equilibrium;
    let site = one_site(
        pile,
        args.site,
        &path,
        "--site all is not available for the MD push: push one site at a time",
    )?;
    let stiffness = args.model.stiffness();
    let t = Instant::now();
    let lin = push_floor_disk(
        pile,
        &ResponseParams {
            stiffness,
            site: Site::Index(site),
            ..Default::default()
        },
    )
    .with_context(|| format!("linear response of pile {}", path.display()))?;
    let linear_seconds = t.elapsed().as_secs_f64();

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
    let k_n = pile.law.k_n;
    if p.push.is_finite() && p.push > 0.0 && p.push * k_n < 1e-12 {
        bail!(
            "--push {:?}: its force k_n push = {:.1e} m0 g is below the round-off of the contact \
             forces (about 1e-12 m0 g); push at least {:.1e} sigma0",
            p.push,
            p.push * k_n,
            1e-12 / k_n
        );
    }
    // PHYSICS.md: the leftover motion at the stop threshold sets a position
    // error, about the amplitude of a contact spring holding that energy
    let leftover = (2.0 * p.stop_ke / k_n).sqrt();
    if p.push.is_finite() && leftover > 1e-2 * p.push {
        say!(
            "warning: at --stop-ke {:e} the pile's leftover motion, about sqrt(2 stop_ke/k_n) = \
             {leftover:.1e} sigma0, is not small against the push {:.1e}: expect an error of d \
             of about {:.0e}; lower --stop-ke to about {:.0e}",
            p.stop_ke,
            p.push,
            leftover / p.push,
            0.5 * k_n * (1e-2 * p.push).powi(2)
        );
    }
    let frictional = stiffness.frictional(pile.scene.friction);
    (p.friction, p.law) = stiffness.dynamic_law(pile.scene.friction, &pile.law);
    let t = Instant::now();
    let md = slow_push(pile, &p).with_context(|| format!("MD push of pile {}", path.display()))?;
    let md_seconds = t.elapsed().as_secs_f64();

    let d_lin = lin.d.first().context("no response")?;
    let d_md: Vec<[f64; 2]> = md.d.iter().map(|v| [v.x, v.y]).collect();
    let cmp = compare(&d_md, &translational(d_lin));
    if cmp.absolute {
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
        params: &p,
        md: &md,
        comparison: &cmp,
        frictional,
        prestress: stiffness.prestress == Prestress::On,
        md_seconds,
        linear_seconds,
    };
    let mut w = stdout();
    match args.format {
        Format::Json => push_json(&mut w, &report)?,
        Format::Table => push_table(&mut w, &report)?,
    }
    Ok(())
}
