//! The kinds of picture: what each draws of a pile, as [`Panel`]s and
//! legends. Pure functions of their data (a pile, its network, a response,
//! a count report, a mode); [`super::draw`] computes that data.

use plotters::style::RGBColor;

use super::color::{self, CLUSTER_PALETTE, LogScale};
use super::picture::{Arrow, DiskMark, LegendItem, Panel, Segment};
use crate::count::CountReport;
use crate::law::Friction;
use crate::math::Real;
use crate::modes::Mode;
use crate::network::{ContactNetwork, NetContact, RattlerRule};
use crate::pile::Pile;

/// The paper's class of a displacement $|d|$ (Fig. 5): 0 for $\ge 1$, 1 for
/// $[0.5, 1)$, 2 for $[0.1, 0.5)$, `None` below 0.1.
pub fn class(d: Real) -> Option<usize> {
    if d >= 1.0 {
        Some(0)
    } else if d >= 0.5 {
        Some(1)
    } else if d >= 0.1 {
        Some(2)
    } else {
        None
    }
}

/// How the arrows of a response are coloured (`isopile draw --scale`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Scale {
    /// The paper's three classes (Fig. 5): red $|d| \ge 1$, green
    /// $0.5 \le |d| < 1$, black $0.1 \le |d| < 0.5$; no arrow below 0.1.
    #[default]
    #[value(help = "The paper's classes: red |d| >= 1, green 0.5-1, black 0.1-0.5")]
    Classes,
    /// A logarithmic colour scale of $|d|$ from [`D_MIN`]; no arrow below it.
    #[value(help = "A logarithmic colour scale of |d| from 0.01")]
    Continuous,
}

/// Smallest $|d_i|$ that gets an arrow on the continuous scale.
pub const D_MIN: Real = 0.01;

/// Length of a response arrow (sigma0): they all have the same length,
/// as in the paper's Fig. 5; the colour tells $|d_i|$.
pub const RESPONSE_ARROW: Real = 0.8;

/// Line width of the strongest contact of a force-chain picture (sigma0).
pub const FORCE_WIDTH: Real = 0.3;

/// Line width of the contacts of the other pictures (sigma0).
pub const THIN_WIDTH: Real = 0.03;

/// Line width of the contacts of a $\zeta$ picture (sigma0).
pub const ZETA_WIDTH: Real = 0.12;

/// Length of the longest arrow of a mode picture (sigma0).
pub const MODE_ARROW: Real = 0.9;

/// A mode's disks moving less than this fraction of its largest $|v_i|$
/// get no arrow.
pub const MODE_MIN: Real = 0.03;

/// Most decades a colour scale spans.
const DECADES: i32 = 6;

/// The title line: file, N, L, $k_n$, procedure and $z = (2 N_{mm} +
/// N_{mf}) / N$ of the contacts drawn.
pub fn title(pile: &Pile, net: &ContactNetwork, label: &str) -> String {
    let (n_mm, n_mf) = net.counts();
    let n = pile.mobile.len();
    let z = (2 * n_mm + n_mf) as Real / n.max(1) as Real;
    let head = if label.is_empty() {
        String::new()
    } else {
        format!("{label}: ")
    };
    format!(
        "{head}N = {n}, L = {}, k_n = {:e}, {}, z = {z:.3}",
        pile.width,
        pile.law.k_n,
        pile.procedure()
    )
}

/// The pile as outlines on a filled floor, in the view shifted by `offset`.
pub fn base_panel(pile: &Pile, offset: Real, caption: Vec<String>) -> Panel {
    Panel {
        caption,
        width: pile.width,
        offset,
        floor: pile
            .floor
            .iter()
            .map(|d| DiskMark::filled(d.x, d.y, d.radius, color::FLOOR))
            .collect(),
        mobile: pile
            .mobile
            .iter()
            .map(|d| DiskMark::outlined(d.x, d.y, d.radius))
            .collect(),
        ..Panel::default()
    }
}

/// The segment of a contact, from the centre of mobile disk i to the
/// centre of the image of j that touches it.
fn segment(pile: &Pile, c: &NetContact, width: Real, color: RGBColor) -> Segment {
    let d = &pile.mobile[c.i as usize];
    let r = c.geom.n * c.geom.l;
    Segment {
        x: d.x,
        y: d.y,
        dx: -r.x,
        dy: -r.y,
        width,
        color,
    }
}

/// $f_n = k_n \delta$ and $\zeta = |f_t| / f_n$ with $f_t = -k_t s$
/// (PHYSICS.md § Reports).
fn forces(pile: &Pile, c: &NetContact) -> (Real, Real) {
    let f_n = pile.law.k_n * c.geom.delta;
    let f_t = -pile.law.k_t * c.s;
    (f_n, f_t.abs() / f_n)
}

/// Whether a pile carries tangential forces to colour.
pub fn has_friction(pile: &Pile) -> bool {
    pile.law.friction == Friction::Frictional && pile.law.k_t > 0.0
}

/// The largest round number (1, 2 or 5 times a power of ten) at most `v`.
fn round_below(v: Real) -> Real {
    let p = 10f64.powf(v.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&x| x <= v * (1.0 + 1e-12))
        .unwrap_or(p)
}

/// The legend entry of the floor: a filled disk.
fn floor_legend() -> LegendItem {
    LegendItem::Disk {
        mark: DiskMark::filled(0.0, 0.0, 0.5, color::FLOOR),
        text: "floor disk (fixed)".into(),
    }
}

/// The legend entry of the rattlers: a hatched disk, with how many of the
/// `total` mobile disks (`n`) are rattlers.
fn rattler_legend(n: usize, total: usize) -> LegendItem {
    LegendItem::Disk {
        mark: DiskMark {
            hatch: true,
            ..DiskMark::outlined(0.0, 0.0, 0.5)
        },
        text: format!("rattler ({n} of {total} disks)"),
    }
}

/// The log colour scale of $\zeta = |f_t| / f_n$ over the contacts (whole
/// decades, at most [`DECADES`]); `None` if no contact has $\zeta > 0$.
fn zeta_scale(pile: &Pile, net: &ContactNetwork) -> Option<LogScale> {
    LogScale::around(net.contacts.iter().map(|c| forces(pile, c).1), DECADES)
}

/// Force chains: every contact a segment between the centres, its width in
/// proportion to $f_n$; coloured by $\zeta$ on a frictional pile.
pub fn forces_panel(
    pile: &Pile,
    net: &ContactNetwork,
    title: String,
) -> (Panel, Vec<LegendItem>, String) {
    let f_max = net
        .contacts
        .iter()
        .map(|c| forces(pile, c).0)
        .fold(0.0, Real::max);
    let scale = has_friction(pile).then(|| zeta_scale(pile, net)).flatten();
    let mut what = format!(
        "force chains: a segment between the centres of every contact, its width in proportion to \
         f_n = k_n delta (largest {f_max:.3} m0 g)"
    );
    if has_friction(pile) {
        what += match scale {
            Some(_) => ", its colour zeta = |f_t|/f_n",
            None => "; f_t = 0 at every contact",
        };
    }
    let mut panel = base_panel(pile, 0.0, vec![title, what.clone()]);
    for c in &net.contacts {
        let (f_n, zeta) = forces(pile, c);
        let color = scale.map_or(color::BLACK, |s| s.color(zeta));
        let width = if f_max > 0.0 {
            FORCE_WIDTH * f_n / f_max
        } else {
            0.0
        };
        panel.segments.push(segment(pile, c, width, color));
    }
    let mut legend = vec![floor_legend()];
    if f_max > 0.0 {
        let top = round_below(f_max);
        let sample = if scale.is_some() {
            color::CONTACT
        } else {
            color::BLACK
        };
        for f in [top, top / 2.0, top / 5.0] {
            legend.push(LegendItem::Line {
                width: FORCE_WIDTH * f / f_max,
                color: sample,
                text: format!("f_n = {f} m0 g"),
            });
        }
    }
    if let Some(s) = scale {
        legend.push(LegendItem::Scale {
            scale: s,
            label: "zeta = |f_t|/f_n".into(),
        });
    }
    (panel, legend, what)
}

/// $\zeta = |f_t| / f_n$ on every contact, all of one width.
pub fn zeta_panel(
    pile: &Pile,
    net: &ContactNetwork,
    title: String,
) -> (Panel, Vec<LegendItem>, String) {
    let scale = zeta_scale(pile, net);
    let zmax = net
        .contacts
        .iter()
        .map(|c| forces(pile, c).1)
        .fold(0.0, Real::max);
    let what = match scale {
        Some(_) => format!(
            "zeta = |f_t|/f_n at every contact (largest {zmax:.3e}; paper Fig. 4), f_n = k_n delta, f_t = -k_t s"
        ),
        None => "zeta = |f_t|/f_n: f_t = 0 at every contact".to_string(),
    };
    let mut panel = base_panel(pile, 0.0, vec![title, what.clone()]);
    for c in &net.contacts {
        let zeta = forces(pile, c).1;
        let color = scale.map_or(color::CONTACT, |s| s.color(zeta));
        panel.segments.push(segment(pile, c, ZETA_WIDTH, color));
    }
    let mut legend = vec![floor_legend()];
    if let Some(s) = scale {
        legend.push(LegendItem::Scale {
            scale: s,
            label: "zeta = |f_t|/f_n".into(),
        });
    }
    (panel, legend, what)
}

/// Rattlers hatched, over every contact drawn thin.
pub fn rattlers_panel(
    pile: &Pile,
    net: &ContactNetwork,
    title: String,
) -> (Panel, Vec<LegendItem>, String) {
    let n = net.rattler.iter().filter(|&&r| r).count();
    let rule = match net.rule {
        RattlerRule::Frictionless => "frictionless",
        RattlerRule::Frictional => "frictional",
    };
    let what = format!(
        "rattlers: {n} of {} mobile disks carry no load ({rule} rule: their contacts with the held \
         disks cannot carry their weight), hatched",
        pile.mobile.len()
    );
    let mut panel = base_panel(pile, 0.0, vec![title, what.clone()]);
    for (d, &r) in panel.mobile.iter_mut().zip(&net.rattler) {
        d.hatch = r;
    }
    for c in &net.contacts {
        panel
            .segments
            .push(segment(pile, c, THIN_WIDTH, color::CONTACT));
    }
    let legend = vec![
        floor_legend(),
        rattler_legend(n, pile.mobile.len()),
        LegendItem::Line {
            width: THIN_WIDTH,
            color: color::CONTACT,
            text: "contact".into(),
        },
    ];
    (panel, legend, what)
}

/// Rigid clusters coloured (the largest eight each its own colour, the rest
/// grey), rattlers hatched, the contacts between held disks drawn thin.
pub fn clusters_panel(
    pile: &Pile,
    net: &ContactNetwork,
    report: &CountReport,
    title: String,
) -> (Panel, Vec<LegendItem>, String) {
    let cl = &report.clusters;
    let rg = &report.rigidity;
    let rattlers = report.coordination.rattlers.len();
    let what = format!(
        "rigid clusters of the pebble game ({} dof per disk): {} cluster(s), the largest {} disks; \
         N_f = {}, N_s = {}; rattlers hatched",
        rg.dofs.per_disk(),
        cl.count(),
        cl.largest(),
        rg.floppy_modes,
        rg.self_stress_states
    );
    let mut panel = base_panel(pile, 0.0, vec![title, what.clone()]);
    for (i, d) in panel.mobile.iter_mut().enumerate() {
        match cl.cluster_of.get(i).copied().flatten() {
            Some(k) => {
                d.fill = Some(
                    CLUSTER_PALETTE
                        .get(k as usize)
                        .copied()
                        .unwrap_or(color::SMALL_CLUSTER),
                );
                d.outline = Some(color::CONTACT);
            }
            None => d.hatch = true,
        }
    }
    for c in net.active_contacts() {
        panel
            .segments
            .push(segment(pile, c, THIN_WIDTH, color::CONTACT));
    }
    let mut legend = vec![floor_legend()];
    let colored = cl.count().min(CLUSTER_PALETTE.len());
    for (k, &color) in CLUSTER_PALETTE.iter().enumerate().take(colored) {
        legend.push(LegendItem::Swatch {
            color,
            text: format!(
                "{} disks{}",
                cl.members[k].len(),
                if cl.grounded[k] {
                    ", rigid with the floor"
                } else {
                    ""
                }
            ),
        });
    }
    if cl.count() > colored {
        legend.push(LegendItem::Swatch {
            color: color::SMALL_CLUSTER,
            text: format!("{} smaller cluster(s)", cl.count() - colored),
        });
    }
    legend.push(rattler_legend(rattlers, pile.mobile.len()));
    (panel, legend, what)
}

/// The view offset that puts floor disk `site` in the middle.
pub fn centred_on(pile: &Pile, site: u32) -> Real {
    pile.floor[site as usize].x - 0.5 * pile.width
}

/// A response: fixed-length arrows along $d_i$ coloured by `scale`, the
/// pushed floor disk `site` marked and in the middle. `d` has one entry
/// per mobile disk.
pub fn response_panel(
    pile: &Pile,
    site: u32,
    d: &[[Real; 2]],
    scale: Scale,
    caption: Vec<String>,
) -> Panel {
    let mut panel = base_panel(pile, centred_on(pile, site), caption);
    panel.pushed = Some(site as usize);
    let continuous = continuous_scale(d);
    for (disk, d) in pile.mobile.iter().zip(d) {
        let m = d[0].hypot(d[1]);
        let color = match scale {
            Scale::Classes => class(m).map(color::class_color),
            Scale::Continuous => continuous.filter(|_| m >= D_MIN).map(|s| s.color(m)),
        };
        if let Some(color) = color {
            panel.arrows.push(Arrow {
                x: disk.x,
                y: disk.y,
                dx: RESPONSE_ARROW * d[0] / m,
                dy: RESPONSE_ARROW * d[1] / m,
                color,
            });
        }
    }
    panel
}

/// The continuous scale of $|d|$: from [`D_MIN`] to the decade above the
/// largest; `None` if no disk reaches [`D_MIN`].
fn continuous_scale(d: &[[Real; 2]]) -> Option<LogScale> {
    let max = d.iter().map(|v| v[0].hypot(v[1])).fold(0.0, Real::max);
    (max >= D_MIN).then(|| LogScale {
        lo: D_MIN,
        hi: 10f64.powf(max.log10().ceil()).max(10.0 * D_MIN),
    })
}

/// The legend of a response picture; `site` names the pushed disk (`None`
/// when the panels push different ones).
pub fn response_legend(d: &[[Real; 2]], scale: Scale, site: Option<u32>) -> Vec<LegendItem> {
    let mut legend = match scale {
        Scale::Classes => ["|d| ≥ 1", "0.5 ≤ |d| < 1", "0.1 ≤ |d| < 0.5"]
            .iter()
            .enumerate()
            .map(|(k, t)| LegendItem::Arrow {
                color: color::class_color(k),
                text: t.to_string(),
            })
            .collect(),
        Scale::Continuous => match continuous_scale(d) {
            Some(s) => vec![LegendItem::Scale {
                scale: s,
                label: "|d_i|".into(),
            }],
            None => vec![],
        },
    };
    legend.push(LegendItem::Pushed {
        text: match site {
            Some(k) => format!("pushed floor disk {k}"),
            None => "pushed floor disk".into(),
        },
    });
    let below = match scale {
        Scale::Classes => "0.1",
        Scale::Continuous => "0.01",
    };
    legend.push(LegendItem::Note(format!(
        "arrows of one length along d_i = delta r_i / |delta r_0|; disks with |d_i| < {below}: no arrow"
    )));
    legend
}

/// A soft mode: arrows along $(v_x, v_y)$ of every disk, their length in
/// proportion to $|v_i|$; `caption` names the mode.
pub fn mode_panel(pile: &Pile, mode: &Mode, caption: Vec<String>) -> (Panel, Vec<LegendItem>) {
    let mut panel = base_panel(pile, 0.0, caption);
    let vmax = mode
        .shape
        .iter()
        .map(|v| v[0].hypot(v[1]))
        .fold(0.0, Real::max);
    if vmax > 0.0 {
        for (disk, v) in pile.mobile.iter().zip(&mode.shape) {
            let m = v[0].hypot(v[1]);
            if m >= MODE_MIN * vmax {
                panel.arrows.push(Arrow {
                    x: disk.x,
                    y: disk.y,
                    dx: MODE_ARROW * v[0] / vmax,
                    dy: MODE_ARROW * v[1] / vmax,
                    color: color::MODE,
                });
            }
        }
    }
    let legend = vec![
        floor_legend(),
        LegendItem::Arrow {
            color: color::MODE,
            text: format!("(v_x, v_y), length in proportion to |v_i| (largest {vmax:.3e})"),
        },
        LegendItem::Note(format!(
            "disks moving less than {} % of the largest: no arrow; the rotation v_theta is not drawn",
            MODE_MIN * 100.0
        )),
    ];
    (panel, legend)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_follow_the_paper() {
        assert_eq!(class(1.0), Some(0));
        assert_eq!(class(0.99), Some(1));
        assert_eq!(class(0.5), Some(1));
        assert_eq!(class(0.49), Some(2));
        assert_eq!(class(0.1), Some(2));
        assert_eq!(class(0.09), None);
    }

    #[test]
    fn round_numbers_below() {
        assert_eq!(round_below(23.4), 20.0);
        assert_eq!(round_below(7.0), 5.0);
        assert_eq!(round_below(1.0), 1.0);
        assert_eq!(round_below(0.15), 0.1);
    }
}
