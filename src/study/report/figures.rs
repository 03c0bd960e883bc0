//! Paper Figs. 2, 3, 4 and 6: the data behind them (as CSV) and the
//! panels ([`super::plot`]).

use plotters::chart::SeriesLabelPosition;
use plotters::style::RGBColor;

use super::data::{Group, ResponseSeries};
use super::fit::{mean, standard_error};
use super::io::{Csv, num};
use super::plot::{Axis, Mark, Panel, Series, XyFigure};
use super::table::Row;
use crate::math::Real;

/// Colour and mark of a preparation `dynamics-init`, as in the caption of
/// paper Fig. 2: Newtonian lattice $+$, Newtonian random $\times$,
/// viscous lattice $*$, viscous random $\square$.
pub fn style(preparation: &str) -> (RGBColor, Mark) {
    match preparation {
        "newtonian-lattice" => (RGBColor(31, 119, 180), Mark::Plus),
        "newtonian-random" => (RGBColor(214, 39, 40), Mark::Cross),
        "viscous-lattice" => (RGBColor(44, 160, 44), Mark::Star),
        _ => (RGBColor(148, 103, 189), Mark::Square),
    }
}

fn axis(label: &str, log: bool) -> Axis {
    Axis {
        label: label.into(),
        log,
    }
}

/// `1e3` style for a $k_n$.
pub fn k_label(k: Real) -> String {
    let e = k.log10();
    if (e - e.round()).abs() < 1e-9 {
        format!("1e{}", e.round() as i32)
    } else {
        format!("{k}")
    }
}

/// Fig. 2: mean $z$ against $k_n$ (log x), frictionless (a) and
/// frictional (b), one series per procedure, error bars one standard error
/// over seeds. Also its CSV.
pub fn fig2(groups: &[&Group]) -> (XyFigure, Csv) {
    let mut csv = Csv::new(&[
        "ensemble",
        "procedure",
        "k_n",
        "realizations",
        "failed",
        "z_mean",
        "z_se",
    ]);
    let mut panels = Vec::new();
    for (frictional, title) in [(false, "(a) frictionless"), (true, "(b) frictional")] {
        let mut series = Vec::new();
        for g in groups.iter().filter(|g| g.frictional() == frictional) {
            let mut pts = Vec::new();
            for p in &g.points {
                let z = p.z();
                csv.push(vec![
                    g.ensemble.name.clone(),
                    g.name.clone(),
                    num(p.k_n),
                    z.len().to_string(),
                    p.failed().to_string(),
                    num(mean(&z)),
                    num(if z.is_empty() {
                        f64::NAN
                    } else {
                        standard_error(&z)
                    }),
                ]);
                if !z.is_empty() {
                    pts.push((p.k_n, mean(&z), standard_error(&z)));
                }
            }
            let (color, mark) = style(&g.preparation());
            series.push(Series {
                label: g.preparation(),
                color,
                mark,
                points: pts,
                line: None,
                join: true,
            });
        }
        if !series.is_empty() {
            panels.push(Panel {
                title: title.into(),
                x: axis("k_n [m_0 g / σ_0]", true),
                y: axis("z", false),
                series,
                legend: SeriesLabelPosition::UpperRight,
            });
        }
    }
    (
        XyFigure {
            panels,
            panel_size: (620, 480),
        },
        csv,
    )
}

/// Fig. 3: $z - z_\infty$ against $k_n$ in log-log with the fitted
/// $z_\infty$ of each procedure, and the fit $A k_n^{-\alpha}$ as a line.
/// Points with $z \le z_\infty$ cannot be drawn on a log axis (they stay in
/// the CSV).
pub fn fig3(rows: &[&Row]) -> (XyFigure, Csv) {
    let mut csv = Csv::new(&[
        "ensemble",
        "procedure",
        "k_n",
        "z_inf",
        "z_minus_z_inf",
        "z_se",
        "fit",
    ]);
    let mut panels = Vec::new();
    for (frictional, title) in [(false, "(a) frictionless"), (true, "(b) frictional")] {
        let mut series = Vec::new();
        for r in rows.iter().filter(|r| r.frictional == frictional) {
            let Some(f) = r.fit else { continue };
            let prep = r
                .procedure
                .rsplit_once('-')
                .map(|p| p.0.to_string())
                .unwrap_or_default();
            let (color, mark) = style(&prep);
            let mut pts = Vec::new();
            for s in &r.samples {
                let dz = s.mean() - f.z_inf;
                let fit = f.a * s.k_n.powf(-f.alpha);
                csv.push(vec![
                    r.ensemble.clone(),
                    r.procedure.clone(),
                    num(s.k_n),
                    num(f.z_inf),
                    num(dz),
                    num(s.standard_error()),
                    num(fit),
                ]);
                pts.push((s.k_n, dz, s.standard_error()));
            }
            let (k0, k1) = r.samples.iter().fold((f64::MAX, f64::MIN), |(a, b), s| {
                (a.min(s.k_n), b.max(s.k_n))
            });
            let line = (0..=40)
                .map(|i| {
                    let k = k0 * (k1 / k0).powf(i as f64 / 40.0);
                    (k, f.a * k.powf(-f.alpha))
                })
                .collect();
            series.push(Series {
                label: format!("{prep}: z∞ = {:.3}, α = {:.2}", f.z_inf, f.alpha),
                color,
                mark,
                points: pts,
                line: Some(line),
                join: false,
            });
        }
        if !series.is_empty() {
            panels.push(Panel {
                title: title.into(),
                x: axis("k_n [m_0 g / σ_0]", true),
                y: axis("z − z∞", true),
                series,
                legend: SeriesLabelPosition::UpperRight,
            });
        }
    }
    (
        XyFigure {
            panels,
            panel_size: (620, 480),
        },
        csv,
    )
}

/// Fig. 4: the $\zeta = |f_t|/f_n$ distributions of the frictional
/// procedures at the largest $k_n$ with $\zeta$ data: per realization the
/// fraction of contacts in each bin (bins of the record; contacts below the
/// first edge, $f_t = 0$ included, count in the total), averaged over
/// realizations, error bars one standard error. Log-log; empty bins are
/// not drawn. Marks: viscous $+$ and Newtonian $\square$ from random
/// starts, as in the paper; lattice starts $*$ (viscous) and $\times$
/// (Newtonian).
pub fn fig4(groups: &[&Group]) -> (XyFigure, Csv) {
    let mut csv = Csv::new(&[
        "ensemble",
        "procedure",
        "k_n",
        "realizations",
        "z_mean",
        "zeta_lo",
        "zeta_hi",
        "fraction_mean",
        "fraction_se",
        "below_first_edge",
    ]);
    let mut series = Vec::new();
    for g in groups.iter().filter(|g| g.frictional()) {
        let Some(p) = g
            .points
            .iter()
            .rev()
            .find(|p| p.ok().any(|r| r.zeta.is_some()))
        else {
            continue;
        };
        let hs: Vec<_> = p.ok().filter_map(|r| r.zeta.as_ref()).collect();
        let edges = &hs[0].edges;
        let hs: Vec<_> = hs.into_iter().filter(|h| &h.edges == edges).collect();
        let nb = edges.len() - 1;
        let fr: Vec<Vec<Real>> = hs
            .iter()
            .map(|h| {
                let total = (h.counts.iter().sum::<u64>() + h.below + h.above).max(1) as Real;
                h.counts.iter().map(|&c| c as Real / total).collect()
            })
            .collect();
        let below: Vec<Real> = hs
            .iter()
            .map(|h| {
                h.below as Real / (h.counts.iter().sum::<u64>() + h.below + h.above).max(1) as Real
            })
            .collect();
        let z = p.z();
        let mut pts = Vec::new();
        for b in 0..nb {
            let v: Vec<Real> = fr.iter().map(|f| f[b]).collect();
            csv.push(vec![
                g.ensemble.name.clone(),
                g.name.clone(),
                num(p.k_n),
                hs.len().to_string(),
                num(mean(&z)),
                num(edges[b]),
                num(edges[b + 1]),
                num(mean(&v)),
                num(standard_error(&v)),
                num(mean(&below)),
            ]);
            pts.push((
                (edges[b] * edges[b + 1]).sqrt(),
                mean(&v),
                standard_error(&v),
            ));
        }
        let prep = g.preparation();
        let (color, mark) = match prep.as_str() {
            "viscous-random" => (RGBColor(214, 39, 40), Mark::Plus),
            "newtonian-random" => (RGBColor(31, 119, 180), Mark::Square),
            "viscous-lattice" => (RGBColor(44, 160, 44), Mark::Star),
            _ => (RGBColor(120, 120, 120), Mark::Cross),
        };
        let zs = if z.is_empty() {
            String::new()
        } else {
            format!(", z = {:.2}", mean(&z))
        };
        series.push(Series {
            label: format!("{prep}, k_n = {}{zs} ({} piles)", k_label(p.k_n), hs.len()),
            color,
            mark,
            points: pts,
            line: None,
            join: true,
        });
    }
    let panels = if series.is_empty() {
        Vec::new()
    } else {
        vec![Panel {
            title: "ζ = |f_t| / f_n, fraction of contacts per bin (4 bins per decade)".into(),
            x: axis("ζ", true),
            y: axis("fraction of contacts", true),
            series,
            legend: SeriesLabelPosition::LowerRight,
        }]
    };
    (
        XyFigure {
            panels,
            panel_size: (760, 520),
        },
        csv,
    )
}

fn fig6_style(s: &ResponseSeries) -> (RGBColor, Mark) {
    match (s.group.frictional(), s.tangential) {
        (false, false) => (RGBColor(0, 0, 0), Mark::CircleDot),
        (true, true) => (RGBColor(214, 39, 40), Mark::FilledSquare),
        (false, true) => (RGBColor(31, 119, 180), Mark::Square),
        (true, false) => (RGBColor(44, 160, 44), Mark::Triangle),
    }
}

/// Factor on $k_n$ that sets the centre-site points of Fig. 6 beside the
/// all-site ones.
const CENTER_NUDGE: Real = 1.15;

/// The open mark of a series' centre-site points in Fig. 6.
fn center_mark(s: &ResponseSeries) -> Mark {
    match (s.group.frictional(), s.tangential) {
        (false, false) => Mark::Circle,
        (true, true) => Mark::Triangle,
        (false, true) => Mark::Cross,
        (true, false) => Mark::Plus,
    }
}

/// Fig. 6: $D_y$ (mean over the push sites of a pile, then mean and
/// standard error over piles) against $k_n$ (a, log-log) and against the
/// mean $z$ of the piles (b, log y), for every response series: paper's
/// $\odot$ frictionless piles, $\blacksquare$ frictional piles,
/// $\square$ frictional response of frictionless piles. Panel (b) needs
/// counted piles.
pub fn fig6(series: &[&ResponseSeries]) -> (XyFigure, Csv) {
    let mut csv = Csv::new(&[
        "ensemble",
        "procedure",
        "model",
        "tangential",
        "k_n",
        "realizations",
        "failed_responses",
        "sites_per_pile",
        "d_y_mean",
        "d_y_se",
        "center_realizations",
        "d_y_center_mean",
        "d_y_center_se",
        "z_mean",
        "z_se",
    ]);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for s in series {
        let (color, mark) = fig6_style(s);
        let (mut pa, mut pb) = (Vec::new(), Vec::new());
        let (mut ca, mut cb) = (Vec::new(), Vec::new());
        for p in &s.points {
            let d = p.d_y();
            let c = p.d_y_center();
            let se = |v: &[Real]| {
                if v.is_empty() {
                    f64::NAN
                } else {
                    standard_error(v)
                }
            };
            let sites = p.responses.first().map(|r| r.1.sites.len()).unwrap_or(0);
            csv.push(vec![
                s.group.ensemble.name.clone(),
                s.group.name.clone(),
                s.model_name().into(),
                s.tangential.to_string(),
                num(p.k_n),
                d.len().to_string(),
                p.failed.to_string(),
                sites.to_string(),
                num(mean(&d)),
                num(se(&d)),
                c.len().to_string(),
                num(mean(&c)),
                num(se(&c)),
                num(mean(&p.z)),
                num(if p.z.is_empty() {
                    f64::NAN
                } else {
                    standard_error(&p.z)
                }),
            ]);
            // the centre site beside the all-site mean, nudged right so
            // that the error bars stay apart (the CSV has the true k_n, z)
            if !c.is_empty() && sites > 1 {
                ca.push((p.k_n * CENTER_NUDGE, mean(&c), standard_error(&c)));
                if !p.z.is_empty() {
                    cb.push((mean(&p.z) + 0.01, mean(&c), standard_error(&c)));
                }
            }
            if d.is_empty() {
                continue;
            }
            pa.push((p.k_n, mean(&d), standard_error(&d)));
            if !p.z.is_empty() {
                pb.push((mean(&p.z), mean(&d), standard_error(&d)));
            }
        }
        let all_sites = ca.is_empty();
        let mk = |points, centre: bool| Series {
            label: match (centre, all_sites) {
                (true, _) => format!("{}, centre site", s.label()),
                (false, true) => s.label(),
                (false, false) => format!("{}, all sites", s.label()),
            },
            color,
            mark: if centre { center_mark(s) } else { mark },
            points,
            line: None,
            join: true,
        };
        a.push(mk(pa, false));
        if !pb.is_empty() {
            b.push(mk(pb, false));
        }
        if !ca.is_empty() {
            a.push(mk(ca, true));
        }
        if !cb.is_empty() {
            b.push(mk(cb, true));
        }
    }
    let mut panels = vec![Panel {
        title: "(a) D_y against k_n".into(),
        x: axis("k_n [m_0 g / σ_0]", true),
        y: axis("D_y", true),
        series: a,
        legend: SeriesLabelPosition::UpperLeft,
    }];
    if !b.is_empty() {
        panels.push(Panel {
            title: "(b) D_y against z".into(),
            x: axis("z", false),
            y: axis("D_y", true),
            series: b,
            legend: SeriesLabelPosition::UpperRight,
        });
    }
    (
        XyFigure {
            panels,
            panel_size: (640, 500),
        },
        csv,
    )
}
