//! `isopile tradeoff`: what accuracy costs in time, for every way isopile
//! has to get the response of a pile.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use plotters::prelude::*;

use isopile::dem::{PushError, PushParams, slow_push};
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::response::{ResponseParams, Site, push_floor_disk};
use isopile::solve::{SolveParams, conjugate_gradient};
use isopile::stiffness::{Component, StiffnessParams, assemble};

use super::args::{ImportArgs, load_pile_with, one_site, parse_site, pile_or_default};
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
    /// pile's round-off floor never holds and runs to --md-max-time.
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
    /// Also re-settle the pile's scene at stop thresholds 1e-9 .. 1e-15 and
    /// report z and time (settling from scratch: minutes).
    #[arg(long)]
    settle: bool,
    #[command(flatten)]
    import: ImportArgs,
}

struct Row {
    method: &'static str,
    knob: String,
    error_d: f64,
    error_dy: f64,
    seconds: f64,
}

fn errors(d: &[[f64; 2]], reference: &[[f64; 2]]) -> (f64, f64) {
    let (mut num, mut den) = (0.0, 0.0);
    for (a, b) in d.iter().zip(reference) {
        num += (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        den += b[0] * b[0] + b[1] * b[1];
    }
    let dy = |v: &[[f64; 2]]| v.iter().map(|x| x[1].abs()).sum::<f64>();
    (
        (num / den).sqrt(),
        (dy(d) - dy(reference)).abs() / dy(reference),
    )
}

/// Refuse options that would make meaningless rows, before any work.
fn check_options(args: &Args) -> Result<()> {
    for &s in &args.md_stop_ke {
        if !(s.is_finite() && s > 0.0 && s <= 1.0) {
            bail!(
                "--md-stop-ke: every threshold must be positive and at most 1 m0 g sigma0, got {s:?}"
            );
        }
    }
    if !(args.push.is_finite() && args.push > 0.0) {
        bail!(
            "--push must be positive and finite (units of m0/k_n), got {:?}",
            args.push
        );
    }
    if !(args.md_max_time.is_finite() && args.md_max_time > 0.0) {
        bail!(
            "--md-max-time must be positive and finite, got {:?}",
            args.md_max_time
        );
    }
    if let Some(p) = &args.plot {
        if p.extension().and_then(|e| e.to_str()) != Some("png") {
            bail!(
                "--plot {}: the plot is a PNG; give a file name ending in .png",
                p.display()
            );
        }
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            bail!(
                "--plot {}: the directory {} does not exist",
                p.display(),
                dir.display()
            );
        }
    }
    Ok(())
}

pub fn run(args: Args) -> Result<()> {
    check_options(&args)?;
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    let pile = &loaded.pile;
    let site = one_site(
        pile,
        args.site,
        &path,
        "--site all is not available for tradeoff: name one site",
    )?;
    let mut rows = Vec::new();
    let translational = |d: &[[f64; 3]]| d.iter().map(|v| [v[0], v[1]]).collect::<Vec<_>>();

    // the reference: refined direct solve
    let params = ResponseParams {
        site: Site::Index(site),
        ..Default::default()
    };
    let t = Instant::now();
    let reference = push_floor_disk(pile, &params)
        .with_context(|| format!("response of {}", path.display()))?;
    let ref_seconds = t.elapsed().as_secs_f64();
    let d_ref = translational(&reference.d[0]);
    let method = if reference.diagnostics.symmetric {
        "direct LDL^T"
    } else {
        "direct LU"
    };
    rows.push(Row {
        method,
        knob: format!("refined ({} steps)", reference.diagnostics.refinement_steps),
        error_d: 0.0,
        error_dy: 0.0,
        seconds: ref_seconds,
    });
    let unrefined = ResponseParams {
        solve: SolveParams {
            max_refinement: 0,
            ..Default::default()
        },
        ..params
    };
    let t = Instant::now();
    let r = push_floor_disk(pile, &unrefined)?;
    let s = t.elapsed().as_secs_f64();
    let (e, edy) = errors(&translational(&r.d[0]), &d_ref);
    rows.push(Row {
        method,
        knob: "no refinement".into(),
        error_d: e,
        error_dy: edy,
        seconds: s,
    });

    // conjugate gradients on the same K (symmetric case)
    if reference.diagnostics.symmetric {
        let rule = if reference.diagnostics.frictional {
            RattlerRule::Frictional
        } else {
            RattlerRule::Frictionless
        };
        for tol in [1e-4, 1e-6, 1e-8, 1e-10, 1e-12] {
            let t = Instant::now();
            let network = ContactNetwork::from_pile(pile, rule)?;
            let k = assemble(
                &network,
                &pile.law,
                pile.scene.friction,
                &StiffnessParams::default(),
            )?;
            let b = k.push_rhs(site);
            let out = conjugate_gradient(&k.ff, &b, tol, 20 * b.len());
            let s = t.elapsed().as_secs_f64();
            let d: Vec<[f64; 2]> = (0..pile.mobile.len() as u32)
                .map(
                    |i| match (k.dofs.dof(i, Component::Ux), k.dofs.dof(i, Component::Uy)) {
                        (Some(a), Some(b)) => [out.x[a], out.x[b]],
                        _ => [0.0, 0.0],
                    },
                )
                .collect();
            let (e, edy) = errors(&d, &d_ref);
            let knob = format!(
                "tol {tol:.0e}: {} iterations{}",
                out.iterations,
                if out.converged { "" } else { ", NOT converged" }
            );
            rows.push(Row {
                method: "CG (Jacobi)",
                knob,
                error_d: e,
                error_dy: edy,
                seconds: s,
            });
        }
    }

    // the MD push
    if !args.no_md {
        for &stop in &args.md_stop_ke {
            let mut p = PushParams::for_pile(pile, site as usize);
            p.push = args.push / pile.law.k_n;
            p.stop_ke = stop;
            p.max_time = args.md_max_time;
            let t = Instant::now();
            let md = match slow_push(pile, &p) {
                Ok(md) => md,
                Err(e @ (PushError::Invalid { .. } | PushError::Limit { .. })) => {
                    return Err(e).context(format!("--push {:?} m0/k_n", args.push));
                }
                Err(e) => {
                    // NOTE: a threshold below the pile's round-off floor never
                    // holds; report the row instead of failing the table.
                    say!("note: MD push at stop_ke {stop:.0e}: {e}");
                    rows.push(Row {
                        method: "MD push",
                        knob: format!("stop_ke {stop:.0e}: did not settle"),
                        error_d: f64::NAN,
                        error_dy: f64::NAN,
                        seconds: t.elapsed().as_secs_f64(),
                    });
                    continue;
                }
            };
            let s = t.elapsed().as_secs_f64();
            let d: Vec<[f64; 2]> = md.d.iter().map(|v| [v.x, v.y]).collect();
            let (e, edy) = errors(&d, &d_ref);
            let changed = md.opened.len() + md.closed.len();
            let knob = format!(
                "stop_ke {stop:.0e}{}",
                if changed > 0 {
                    format!(", {changed} contacts changed")
                } else {
                    String::new()
                }
            );
            rows.push(Row {
                method: "MD push",
                knob,
                error_d: e,
                error_dy: edy,
                seconds: s,
            });
        }
    }

    let mut out = stdout();
    writeln!(
        out,
        "pile    {}  (site {site}, errors against the refined direct solve)",
        path.display()
    )?;
    writeln!(
        out,
        "{:<14} {:<42} {:>12} {:>12} {:>12}",
        "method", "knob", "error d", "error D_y", "seconds"
    )?;
    let sci = |v: f64| {
        if v.is_finite() {
            format!("{v:.2e}")
        } else {
            "n/a".to_string()
        }
    };
    for r in &rows {
        writeln!(
            out,
            "{:<14} {:<42} {:>12} {:>12} {:>12.4}",
            r.method,
            r.knob,
            sci(r.error_d),
            sci(r.error_dy),
            r.seconds
        )?;
    }
    if args.settle {
        writeln!(
            out,
            "\nsettling {} from scratch (seed {}):",
            pile.scene.procedure(),
            pile.scene.seed
        )?;
        writeln!(
            out,
            "{:<10} {:>8} {:>12} {:>10}",
            "stop_ke", "z", "sim. time", "seconds"
        )?;
        for stop in [1e-9, 1e-11, 1e-13, 1e-15] {
            let scene = isopile::pile::Scene {
                stop_ke: stop,
                ..pile.scene.clone()
            };
            let t = Instant::now();
            let s = isopile::dem::settle(&scene, &isopile::dem::StopRule::default(), &mut |_| {})?;
            writeln!(
                out,
                "{:<10.0e} {:>8.4} {:>12.1} {:>10.2}",
                stop,
                s.pile.coordination(),
                s.pile.run.time,
                t.elapsed().as_secs_f64()
            )?;
        }
    }
    if let Some(png) = &args.plot {
        plot(png, &path, &rows)?;
        writeln!(out, "plot    {}", png.display())?;
    }
    out.flush()?;
    Ok(())
}

fn plot(png: &Path, pile: &Path, rows: &[Row]) -> Result<()> {
    isopile::report::register_font()?;
    let floor = 1e-16;
    let pts: Vec<(&str, f64, f64)> = rows
        .iter()
        .filter(|r| r.error_d.is_finite())
        .map(|r| (r.method, r.seconds.max(1e-6), r.error_d.max(floor)))
        .collect();
    let (t0, t1) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    isopile::report::write_atomic_path(png, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, (900, 600)).into_drawing_area();
        root.fill(&WHITE)?;
        let name = pile
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("accuracy against time: {name}"), ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (t0 / 3.0..t1 * 3.0).log_scale(),
                (floor / 2.0..2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc("relative L2 error of d (1e-16: exact)")
            .label_style(("sans-serif", 15))
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let colors = [("direct", BLUE), ("CG", RED), ("MD", GREEN)];
        for (prefix, color) in colors {
            let series: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.0.contains(prefix))
                .map(|p| (p.1, p.2))
                .collect();
            if series.is_empty() {
                continue;
            }
            chart
                .draw_series(
                    series
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 6, color.filled())),
                )?
                .label(prefix)
                .legend(move |(x, y)| Circle::new((x, y), 6, color.filled()));
            chart.draw_series(LineSeries::new(series, color))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()?;
        root.present()?;
        Ok(())
    })
}
