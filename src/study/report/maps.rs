//! Paper Figs. 7-10: the maps $\hat d_y(r)$ and $\Delta(r)$ averaged over
//! realizations, as heat maps and contour lines.
//!
//! Each [`MapsRecord`] is already the mean over the push sites of its
//! pile; [`average`] takes the mean over piles, bin by bin, padding piles
//! of fewer rows (lower piles) with zeros, which is what the paper's
//! $\langle \sum_i \ldots \delta(r - r_i) \rangle$ means for a bin above a
//! pile. $x$ is relative to the push site in $[-L/2, L/2)$, $y$ from the
//! floor line; bins are $\sigma_0 \times \sigma_0$.
//!
//! $\Delta = (\Delta_x, \Delta_y)$ is drawn as two heat maps (Figs. 8, 9:
//! one row each) on a diverging signed-log colour scale, rather than as
//! arrows: the field spans decades, and arrows long enough to see near the
//! push hide everything else.

use crate::study::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::{ResponseSeries, same_k_n};
use super::figures::k_label;
use super::fit::mean;
use super::io::{Csv, num};
use super::plot::log_label;
use crate::draw::Figure;
use crate::draw::text::{Align, draw_axis_titles, draw_label};
use crate::math::Real;
use crate::study::MapsRecord;

/// Maps averaged over piles: the bin-by-bin mean (on the grid of the
/// tallest pile) and how many piles it averages.
#[derive(Clone, Debug, PartialEq)]
pub struct MeanMap {
    /// The mean maps.
    pub map: MapsRecord,
    /// Piles averaged.
    pub realizations: usize,
}

/// Mean of `maps` bin by bin, $\bar m(b) = \frac{1}{n}\sum_r m_r(b)$, rows
/// missing from a lower pile counting as zero. Maps whose $n_x$ or $x_0$
/// differ from the first one's are left out. `None` for no maps.
pub fn average(maps: &[&MapsRecord]) -> Option<MeanMap> {
    let first = maps.first()?;
    let same: Vec<&&MapsRecord> = maps
        .iter()
        .filter(|m| m.nx == first.nx && m.x0 == first.x0)
        .collect();
    let nx = first.nx;
    let ny = same.iter().map(|m| m.ny).max()?;
    let n = same.len() as Real;
    let realizations = same.len();
    let mut out = MapsRecord {
        nx,
        ny,
        x0: first.x0,
        d_y_hat: vec![0.0; nx * ny],
        delta_x: vec![0.0; nx * ny],
        delta_y: vec![0.0; nx * ny],
        count: vec![0.0; nx * ny],
    };
    for m in same {
        for b in 0..m.nx * m.ny {
            out.d_y_hat[b] += m.d_y_hat[b] / n;
            out.delta_x[b] += m.delta_x[b] / n;
            out.delta_y[b] += m.delta_y[b] / n;
            out.count[b] += m.count[b] / n;
        }
    }
    Some(MeanMap {
        map: out,
        realizations,
    })
}

/// Segments of the contour $v = $ `level` of a field sampled at the nodes
/// $(i, j)$ of an `nx` x `ny` grid (`values[j * nx + i]`), by marching
/// squares with linear interpolation along the cell edges; saddle cells
/// are resolved by the mean of their four corners. Coordinates are node
/// indices.
pub fn marching_squares(
    values: &[Real],
    nx: usize,
    ny: usize,
    level: Real,
) -> Vec<[(Real, Real); 2]> {
    let mut segs = Vec::new();
    if nx < 2 || ny < 2 {
        return segs;
    }
    let v = |i: usize, j: usize| values[j * nx + i];
    let cross = |a: Real, b: Real| (level - a) / (b - a);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            let hi: Vec<bool> = c.iter().map(|&x| x > level).collect();
            let (x, y) = (i as Real, j as Real);
            // edge k joins corner k and corner k+1 (counter-clockwise from
            // the lower left): bottom, right, top, left
            let point = |k: usize| -> (Real, Real) {
                match k {
                    0 => (x + cross(c[0], c[1]), y),
                    1 => (x + 1.0, y + cross(c[1], c[2])),
                    2 => (x + 1.0 - cross(c[2], c[3]), y + 1.0),
                    _ => (x, y + 1.0 - cross(c[3], c[0])),
                }
            };
            let edges: Vec<usize> = (0..4).filter(|&k| hi[k] != hi[(k + 1) % 4]).collect();
            match edges.len() {
                2 => segs.push([point(edges[0]), point(edges[1])]),
                4 => {
                    let centre_hi = c.iter().sum::<Real>() / 4.0 > level;
                    // cut off the corners whose side is not the centre's:
                    // corner k lies between edges k-1 and k
                    for (k, &h) in hi.iter().enumerate() {
                        if h != centre_hi {
                            segs.push([point((k + 3) % 4), point(k)]);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    segs
}

/// [`marching_squares`] on a grid periodic in x (the strip of a pile):
/// node column `nx` is column 0 again, so a contour crosses the boundary
/// through the cells between the last column and the first. Coordinates
/// are node indices, x in `0..=nx`; a point at x > nx - 1 belongs as much
/// at x - nx.
pub fn marching_squares_periodic(
    values: &[Real],
    nx: usize,
    ny: usize,
    level: Real,
) -> Vec<[(Real, Real); 2]> {
    if nx < 2 {
        return marching_squares(values, nx, ny, level);
    }
    let wide: Vec<Real> = (0..ny)
        .flat_map(|j| (0..=nx).map(move |i| values[j * nx + i % nx]))
        .collect();
    marching_squares(&wide, nx + 1, ny, level)
}

/// The part of segment `[a, b]` with `lo <= x <= hi`, if any.
fn clip_x(a: (Real, Real), b: (Real, Real), lo: Real, hi: Real) -> Option<[(Real, Real); 2]> {
    let (mut a, mut b) = (a, b);
    if a.0 > b.0 {
        std::mem::swap(&mut a, &mut b);
    }
    if b.0 < lo || a.0 > hi {
        return None;
    }
    let at = |x: Real| {
        if (b.0 - a.0).abs() < 1e-15 {
            (x, a.1)
        } else {
            (x, a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
        }
    };
    let a = if a.0 < lo { at(lo) } else { a };
    let b = if b.0 > hi { at(hi) } else { b };
    Some([a, b])
}

/// Colour scale of a heat map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// Sequential, $\log_{10}$ over `decades` below `max`; values below
    /// (and zero) get the lowest colour.
    Log {
        /// Top of the scale.
        max: Real,
        /// Decades shown.
        decades: Real,
    },
    /// Diverging, sign times $\log_{10}|v|$ over `decades` below `max`:
    /// blue negative, red positive, white $|v| < $ max $10^{-\text{decades}}$.
    SignedLog {
        /// Top of $|v|$.
        max: Real,
        /// Decades shown.
        decades: Real,
    },
}

fn lerp(stops: &[(u8, u8, u8)], t: Real) -> RGBColor {
    let t = t.clamp(0.0, 1.0) * (stops.len() - 1) as Real;
    let k = (t.floor() as usize).min(stops.len() - 2);
    let f = t - k as Real;
    let c = |a: u8, b: u8| (a as Real + f * (b as Real - a as Real)).round() as u8;
    let (a, b) = (stops[k], stops[k + 1]);
    RGBColor(c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];
const DIVERGING: [(u8, u8, u8); 5] = [
    (33, 102, 172),
    (146, 197, 222),
    (247, 247, 247),
    (244, 165, 130),
    (178, 24, 43),
];

impl Scale {
    /// Position of `v` on the scale: $[0, 1]$ for [`Scale::Log`],
    /// $[-1, 1]$ for [`Scale::SignedLog`].
    pub fn position(&self, v: Real) -> Real {
        let (max, dec) = match *self {
            Scale::Log { max, decades } | Scale::SignedLog { max, decades } => (max, decades),
        };
        let m = v.abs();
        let t = if m > 0.0 && max > 0.0 {
            (1.0 + (m / max).log10() / dec).clamp(0.0, 1.0)
        } else {
            0.0
        };
        match self {
            Scale::Log { .. } => {
                if v > 0.0 {
                    t
                } else {
                    0.0
                }
            }
            Scale::SignedLog { .. } => t * v.signum(),
        }
    }

    /// Colour at scale position `t` ([`Scale::position`]).
    pub fn color_at(&self, t: Real) -> RGBColor {
        match self {
            Scale::Log { .. } => lerp(&VIRIDIS, t),
            Scale::SignedLog { .. } => lerp(&DIVERGING, 0.5 + 0.5 * t),
        }
    }

    /// Colour of `v`.
    pub fn color(&self, v: Real) -> RGBColor {
        self.color_at(self.position(v))
    }

    fn label(&self, t: Real) -> String {
        match *self {
            Scale::Log { max, decades } => log_label(max.log10() + (t - 1.0) * decades),
            Scale::SignedLog { max, decades } => {
                if t.abs() < 1e-9 {
                    "0".into()
                } else {
                    let s = if t < 0.0 { "−" } else { "" };
                    format!("{s}{}", log_label(max.log10() + (t.abs() - 1.0) * decades))
                }
            }
        }
    }
}

/// One map panel: a field on the grid of a [`MeanMap`].
#[derive(Clone, Debug)]
pub struct MapPanel {
    /// Caption.
    pub title: String,
    /// Bins in x.
    pub nx: usize,
    /// Bins in y.
    pub ny: usize,
    /// Left edge.
    pub x0: Real,
    /// The field, row-major.
    pub values: Vec<Real>,
    /// Whether any disk was ever in the bin (empty bins are drawn white).
    pub occupied: Vec<bool>,
}

/// How a row of panels is drawn.
#[derive(Clone, Debug)]
pub enum RowKind {
    /// Heat map with a colour bar.
    Heat(Scale),
    /// Contour lines at these levels, over the occupied bins in grey.
    Contour(Vec<Real>),
}

/// A row of panels.
#[derive(Clone, Debug)]
pub struct MapRow {
    /// Name of the row, beside its colour bar.
    pub label: String,
    /// Panels, one per column (`None`: no data for that column).
    pub panels: Vec<Option<MapPanel>>,
    /// How it is drawn.
    pub kind: RowKind,
}

/// Rows of map panels, each with its colour bar (or contour legend) on
/// the right.
#[derive(Clone, Debug)]
pub struct MapFigure {
    /// Rows.
    pub rows: Vec<MapRow>,
}

const PANEL_W: u32 = 380;
const BAR_W: u32 = 130;
const Y_AREA: u32 = 40;
const MARGIN: u32 = 8;

fn contour_color(k: usize, n: usize) -> RGBColor {
    lerp(
        &VIRIDIS[..4],
        if n > 1 {
            k as Real / (n - 1) as Real
        } else {
            0.0
        },
    )
}

impl MapFigure {
    fn cols(&self) -> usize {
        self.rows
            .iter()
            .map(|r| r.panels.len())
            .max()
            .unwrap_or(1)
            .max(1)
    }

    fn shape(&self) -> (usize, usize) {
        let all = || self.rows.iter().flat_map(|r| r.panels.iter().flatten());
        let nx = all().map(|p| p.nx).max().unwrap_or(1);
        let ny = all().map(|p| p.ny).max().unwrap_or(1);
        (nx.max(1), ny.max(1))
    }

    fn row_height(&self) -> u32 {
        let (nx, ny) = self.shape();
        let plot_w = (PANEL_W - Y_AREA - 2 * MARGIN) as Real;
        (plot_w * ny as Real / nx as Real).round() as u32 + 26 + 34 + 2 * MARGIN
    }
}

impl Figure for MapFigure {
    fn size(&self) -> (u32, u32) {
        (
            PANEL_W * self.cols() as u32 + BAR_W,
            self.row_height().max(150) * self.rows.len().max(1) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::draw::DrawError>
    where
        DB::ErrorType: 'static,
    {
        let (nx, ny) = self.shape();
        let h = self.row_height().max(150);
        let cols = self.cols();
        for (r, row) in self.rows.iter().enumerate() {
            let band = root.margin(r as u32 * h, 0, 0, 0);
            let band = band.shrink((0, 0), (PANEL_W * cols as u32 + BAR_W, h));
            let (left, bar) = band.split_horizontally(PANEL_W * cols as u32);
            let areas = left.split_evenly((1, cols));
            for (p, a) in row.panels.iter().zip(&areas) {
                let Some(p) = p else { continue };
                let x0 = p.x0;
                let (title_area, a) = a.split_vertically(22);
                draw_label(
                    &title_area,
                    &p.title,
                    (title_area.dim_in_pixel().0 as i32 / 2, 4),
                    14.0,
                    Align::Centre,
                    false,
                    &BLACK,
                )?;
                let mut chart = ChartBuilder::on(&a)
                    .margin(MARGIN)
                    .margin_top(0)
                    .x_label_area_size(34)
                    .y_label_area_size(Y_AREA)
                    .build_cartesian_2d(x0..x0 + nx as Real, 0.0..ny as Real)?;
                chart
                    .configure_mesh()
                    .disable_mesh()
                    .label_style(("sans-serif", 11))
                    .x_label_formatter(&|v| format!("{v:.0}"))
                    .y_label_formatter(&|v| format!("{v:.0}"))
                    .draw()?;
                let plot = chart.plotting_area().get_pixel_range();
                draw_axis_titles(&a, &plot, "x − x_{push} [σ_0]", "y [σ_0]", 12.0)?;
                let cells = (0..p.ny).flat_map(|iy| (0..p.nx).map(move |ix| (ix, iy)));
                match &row.kind {
                    RowKind::Heat(scale) => {
                        chart.draw_series(
                            cells
                                .filter(|&(ix, iy)| p.occupied[iy * p.nx + ix])
                                .map(|(ix, iy)| {
                                    let x = x0 + ix as Real;
                                    let y = iy as Real;
                                    Rectangle::new(
                                        [(x, y), (x + 1.0, y + 1.0)],
                                        scale.color(p.values[iy * p.nx + ix]).filled(),
                                    )
                                }),
                        )?;
                    }
                    RowKind::Contour(levels) => {
                        chart.draw_series(
                            cells
                                .filter(|&(ix, iy)| p.occupied[iy * p.nx + ix])
                                .map(|(ix, iy)| {
                                    let x = x0 + ix as Real;
                                    let y = iy as Real;
                                    Rectangle::new(
                                        [(x, y), (x + 1.0, y + 1.0)],
                                        RGBColor(238, 238, 238).filled(),
                                    )
                                }),
                        )?;
                        for (k, &l) in levels.iter().enumerate() {
                            let color = contour_color(k, levels.len());
                            // node (i, j) is the centre of bin (i, j); a map
                            // that spans the strip (x0 = -nx/2) wraps around it
                            let periodic = (p.x0 + 0.5 * p.nx as Real).abs() < 1e-9;
                            let t = |q: (Real, Real)| (x0 + q.0 + 0.5, q.1 + 0.5);
                            let lines: Vec<[(Real, Real); 2]> = if periodic {
                                let n = p.nx as Real;
                                marching_squares_periodic(&p.values, p.nx, p.ny, l)
                                    .into_iter()
                                    .flat_map(|[a, b]| {
                                        [0.0, -n].into_iter().filter_map(move |s| {
                                            clip_x((a.0 + s, a.1), (b.0 + s, b.1), -0.5, n - 0.5)
                                        })
                                    })
                                    .collect()
                            } else {
                                marching_squares(&p.values, p.nx, p.ny, l)
                            };
                            chart.draw_series(lines.into_iter().map(|[a, b]| {
                                PathElement::new(vec![t(a), t(b)], color.stroke_width(2))
                            }))?;
                        }
                    }
                }
            }
            // colour bar or legend
            let bar = bar.margin(30, 40, 8, 8);
            match &row.kind {
                RowKind::Heat(scale) => {
                    let (lo, hi) = match scale {
                        Scale::Log { .. } => (0.0, 1.0),
                        Scale::SignedLog { .. } => (-1.0, 1.0),
                    };
                    let s = *scale;
                    let fmt = move |v: &Real| s.label(*v);
                    let (cap, bar) = bar.split_vertically(24);
                    draw_label(
                        &cap,
                        &row.label,
                        (cap.dim_in_pixel().0 as i32 / 2, 2),
                        13.0,
                        Align::Centre,
                        false,
                        &BLACK,
                    )?;
                    let mut chart = ChartBuilder::on(&bar)
                        .y_label_area_size(0)
                        .right_y_label_area_size(62)
                        .build_cartesian_2d(0.0..1.0, lo..hi)?
                        .set_secondary_coord(0.0..1.0, lo..hi);
                    let n = 100;
                    chart.draw_series((0..n).map(|k| {
                        let a = lo + (hi - lo) * k as Real / n as Real;
                        let b = lo + (hi - lo) * (k + 1) as Real / n as Real;
                        Rectangle::new([(0.0, a), (1.0, b)], s.color_at(0.5 * (a + b)).filled())
                    }))?;
                    chart
                        .configure_secondary_axes()
                        .y_labels(if lo < 0.0 { 7 } else { 4 })
                        .y_label_formatter(&fmt)
                        .label_style(("sans-serif", 11))
                        .draw()?;
                }
                RowKind::Contour(levels) => {
                    draw_label(&bar, &row.label, (0, 0), 13.0, Align::Start, false, &BLACK)?;
                    for (k, l) in levels.iter().enumerate() {
                        let y = 22 + 18 * k as i32;
                        let c = contour_color(k, levels.len());
                        bar.draw(&PathElement::new(
                            vec![(0, y + 6), (22, y + 6)],
                            c.stroke_width(2),
                        ))?;
                        bar.draw(&Text::new(
                            format!("{l}"),
                            (28, y),
                            ("sans-serif", 12).into_font(),
                        ))?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// The averaged maps of one series, per $k_n$ with maps.
pub struct SeriesMaps<'s, 'g, 'a> {
    /// The series.
    pub series: &'s ResponseSeries<'g, 'a>,
    /// $(k_n, \bar z, \text{maps})$.
    pub maps: Vec<(Real, Real, MeanMap)>,
}

/// Average the maps of every series that has any.
pub fn series_maps<'s, 'g, 'a>(
    series: &'s [ResponseSeries<'g, 'a>],
) -> Vec<SeriesMaps<'s, 'g, 'a>> {
    series
        .iter()
        .filter_map(|s| {
            let maps: Vec<(Real, Real, MeanMap)> = s
                .points
                .iter()
                .filter_map(|p| {
                    let ms: Vec<&MapsRecord> = p
                        .responses
                        .iter()
                        .filter_map(|(_, r)| r.maps.as_ref())
                        .collect();
                    average(&ms).map(|m| (p.k_n, mean(&p.z), m))
                })
                .collect();
            (!maps.is_empty()).then_some(SeriesMaps { series: s, maps })
        })
        .collect()
}

fn panel(title: String, m: &MeanMap, values: &[Real]) -> MapPanel {
    MapPanel {
        title,
        nx: m.map.nx,
        ny: m.map.ny,
        x0: m.map.x0,
        values: values.to_vec(),
        occupied: m.map.count.iter().map(|&c| c > 0.0).collect(),
    }
}

fn title(s: &SeriesMaps, k_n: Real, z: Real, m: &MeanMap) -> String {
    let kind = if s.series.group.frictional() {
        "frictional"
    } else if s.series.tangential {
        "fr. response, frictionless"
    } else {
        "frictionless"
    };
    let z = if z.is_nan() {
        String::new()
    } else {
        format!(", z = {z:.2}")
    };
    format!(
        "{kind}, k_n = {}{z} ({} piles)",
        k_label(k_n),
        m.realizations
    )
}

/// Which fields a CSV carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fields {
    /// $\hat d_y$ and the disk count.
    DyHat,
    /// $\Delta_x$, $\Delta_y$ and the disk count.
    Delta,
    /// $\Delta_y$ and the disk count.
    DeltaY,
}

/// The CSV of a map figure: one line per bin of every averaged map.
pub fn maps_csv(sm: &[&SeriesMaps], fields: Fields) -> Csv {
    let mut head = vec![
        "ensemble",
        "procedure",
        "model",
        "k_n",
        "realizations",
        "x_lo",
        "y_lo",
    ];
    head.extend(match fields {
        Fields::DyHat => &["d_y_hat", "count"][..],
        Fields::Delta => &["delta_x", "delta_y", "count"][..],
        Fields::DeltaY => &["delta_y", "count"][..],
    });
    let mut c = Csv::new(&head);
    for s in sm {
        for (k_n, _, m) in &s.maps {
            for iy in 0..m.map.ny {
                for ix in 0..m.map.nx {
                    let b = iy * m.map.nx + ix;
                    let mut row = vec![
                        s.series.group.ensemble.name.clone(),
                        s.series.group.name.clone(),
                        s.series.model_name().into(),
                        num(*k_n),
                        m.realizations.to_string(),
                        num(m.map.x0 + ix as Real),
                        num(iy as Real),
                    ];
                    match fields {
                        Fields::DyHat => row.extend([num(m.map.d_y_hat[b]), num(m.map.count[b])]),
                        Fields::Delta => row.extend([
                            num(m.map.delta_x[b]),
                            num(m.map.delta_y[b]),
                            num(m.map.count[b]),
                        ]),
                        Fields::DeltaY => row.extend([num(m.map.delta_y[b]), num(m.map.count[b])]),
                    }
                    c.push(row);
                }
            }
        }
    }
    c
}

/// The $k_n$ of the columns: every $k_n$ with maps in any series, ascending.
fn columns(sm: &[&SeriesMaps]) -> Vec<Real> {
    let mut k: Vec<Real> = sm.iter().flat_map(|s| s.maps.iter().map(|m| m.0)).collect();
    k.sort_by(Real::total_cmp);
    k.dedup_by(|a, b| same_k_n(*a, *b));
    k
}

/// The panels of one series, one per column, made by `make`.
fn row_panels(
    s: &SeriesMaps,
    cols: &[Real],
    make: impl Fn(Real, Real, &MeanMap) -> MapPanel,
) -> Vec<Option<MapPanel>> {
    cols.iter()
        .map(|&k| {
            s.maps
                .iter()
                .find(|m| same_k_n(m.0, k))
                .map(|(k, z, m)| make(*k, *z, m))
        })
        .collect()
}

fn max_abs<'x>(v: impl Iterator<Item = &'x Real>) -> Real {
    v.fold(0.0, |m: Real, x| m.max(x.abs()))
}

/// Fig. 7: $\hat d_y$ on one log colour scale (3 decades below the
/// largest value of the figure), a row per series, a column per $k_n$.
pub fn fig7(sm: &[&SeriesMaps]) -> MapFigure {
    let cols = columns(sm);
    let max = max_abs(
        sm.iter()
            .flat_map(|s| s.maps.iter().flat_map(|m| m.2.map.d_y_hat.iter())),
    );
    let scale = Scale::Log { max, decades: 3.0 };
    MapFigure {
        rows: sm
            .iter()
            .map(|s| MapRow {
                label: "d\u{302}_y".into(),
                panels: row_panels(s, &cols, |k, z, m| {
                    panel(title(s, k, z, m), m, &m.map.d_y_hat)
                }),
                kind: RowKind::Heat(scale),
            })
            .collect(),
    }
}

/// Figs. 8 and 9: $\Delta_x$ and $\Delta_y$ as two rows of heat maps per
/// series, each component on its own diverging signed-log scale (3 decades
/// below its largest $|\Delta|$ in the figure).
pub fn fig_delta(sm: &[&SeriesMaps]) -> MapFigure {
    let cols = columns(sm);
    let mut rows = Vec::new();
    let mx = max_abs(
        sm.iter()
            .flat_map(|s| s.maps.iter().flat_map(|m| m.2.map.delta_x.iter())),
    );
    let my = max_abs(
        sm.iter()
            .flat_map(|s| s.maps.iter().flat_map(|m| m.2.map.delta_y.iter())),
    );
    for s in sm {
        for (name, max, get) in [
            (
                "Δ_x",
                mx,
                (|m: &MeanMap| m.map.delta_x.clone()) as fn(&MeanMap) -> Vec<Real>,
            ),
            ("Δ_y", my, |m: &MeanMap| m.map.delta_y.clone()),
        ] {
            rows.push(MapRow {
                label: name.into(),
                panels: row_panels(s, &cols, |k, z, m| {
                    panel(format!("{name}: {}", title(s, k, z, m)), m, &get(m))
                }),
                kind: RowKind::Heat(Scale::SignedLog { max, decades: 3.0 }),
            });
        }
    }
    MapFigure { rows }
}

/// Contour levels of Fig. 10, in units of the push.
pub const CONTOUR_LEVELS: [Real; 6] = [0.2, 0.1, 0.05, 0.02, 0.01, 0.005];

/// Fig. 10: contour lines of $\Delta_y$ at [`CONTOUR_LEVELS`], a row per
/// series, a column per $k_n$.
pub fn fig10(sm: &[&SeriesMaps]) -> MapFigure {
    let cols = columns(sm);
    MapFigure {
        rows: sm
            .iter()
            .map(|s| MapRow {
                label: "Δ_y levels".into(),
                panels: row_panels(s, &cols, |k, z, m| {
                    panel(title(s, k, z, m), m, &m.map.delta_y)
                }),
                kind: RowKind::Contour(CONTOUR_LEVELS.to_vec()),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contour_of_a_linear_field_is_a_straight_line() {
        // v = i on a 5 x 3 grid: the level 1.25 is the line i = 1.25
        let (nx, ny) = (5, 3);
        let v: Vec<Real> = (0..nx * ny).map(|b| (b % nx) as Real).collect();
        let segs = marching_squares(&v, nx, ny, 1.25);
        assert_eq!(segs.len(), ny - 1);
        for s in segs {
            for p in s {
                assert!((p.0 - 1.25).abs() < 1e-12, "{p:?}");
            }
        }
    }

    #[test]
    fn contour_of_a_cone_stays_on_its_circle() {
        let n = 41;
        let r = |i: usize, j: usize| {
            let (x, y) = (i as Real - 20.0, j as Real - 20.0);
            (x * x + y * y).sqrt()
        };
        let v: Vec<Real> = (0..n * n).map(|b| -r(b % n, b / n)).collect();
        let segs = marching_squares(&v, n, n, -10.0);
        assert!(segs.len() > 40);
        for s in segs {
            for p in s {
                let d = ((p.0 - 20.0).powi(2) + (p.1 - 20.0).powi(2)).sqrt();
                assert!((d - 10.0).abs() < 0.1, "{p:?} at {d}");
            }
        }
    }

    #[test]
    fn periodic_contours_cross_the_boundary() {
        // a bump at column 0 of a 4-column periodic grid: its contour
        // closes through the cells between column 3 and column 0
        let nx = 4;
        let ny = 3;
        let mut v = vec![0.0; nx * ny];
        v[nx] = 1.0; // node (0, 1)
        let open = marching_squares(&v, nx, ny, 0.5);
        let closed = marching_squares_periodic(&v, nx, ny, 0.5);
        assert_eq!(open.len(), 2);
        assert_eq!(closed.len(), 4);
        assert!(closed.iter().flatten().any(|p| p.0 > 3.0));
        let c = clip_x((3.0, 0.0), (4.0, 1.0), -0.5, 3.5).unwrap();
        assert!((c[1].0 - 3.5).abs() < 1e-12 && (c[1].1 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn saddle_cells_give_two_segments() {
        let v = [1.0, 0.0, 0.0, 1.0]; // corners (0,0) and (1,1) high
        assert_eq!(marching_squares(&v, 2, 2, 0.5).len(), 2);
    }

    #[test]
    fn average_pads_lower_piles_with_zeros() {
        let m = |ny: usize, v: Real| MapsRecord {
            nx: 2,
            ny,
            x0: -1.0,
            d_y_hat: vec![v; 2 * ny],
            delta_x: vec![v; 2 * ny],
            delta_y: vec![v; 2 * ny],
            count: vec![1.0; 2 * ny],
        };
        let (a, b) = (m(1, 2.0), m(2, 4.0));
        let avg = average(&[&a, &b]).unwrap();
        assert_eq!(avg.map.ny, 2);
        assert_eq!(avg.map.d_y_hat, vec![3.0, 3.0, 2.0, 2.0]);
        assert_eq!(avg.map.count, vec![1.0, 1.0, 0.5, 0.5]);
    }

    #[test]
    fn signed_log_scale_positions() {
        let s = Scale::SignedLog {
            max: 1.0,
            decades: 2.0,
        };
        assert_eq!(s.position(1.0), 1.0);
        assert!((s.position(-0.1) + 0.5).abs() < 1e-12);
        assert_eq!(s.position(1e-3), 0.0);
        assert_eq!(s.position(0.0), 0.0);
    }
}
