//! Line-and-mark panels with error bars, on linear or log axes, drawn the
//! same on every backend (the figures of paper Figs. 2, 3, 4 and 6).
//!
//! Log axes are drawn on a linear axis of $\log_{10}$ of the data, with
//! the tick labels written back as the values, so that one code path
//! serves every combination of axes.

use crate::study::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::draw::Figure;
use crate::draw::text::{Align, draw_axis_titles, draw_label, plain};

/// A mark, as in the paper's captions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// $+$
    Plus,
    /// $\times$
    Cross,
    /// $*$
    Star,
    /// $\square$
    Square,
    /// $\blacksquare$
    FilledSquare,
    /// $\odot$
    CircleDot,
    /// $\circ$
    Circle,
    /// $\triangle$
    Triangle,
}

/// The element of mark `$m` (a [`Mark`] variant name) of size 5 px at
/// `$c`, on any coordinate type. A macro, since plotters' type-erased
/// elements cannot be drawn on a backend that borrows.
macro_rules! mark_element {
    (Plus, $c:expr, $col:expr) => {
        EmptyElement::at($c)
            + PathElement::new(vec![(-5, 0), (5, 0)], $col.stroke_width(2))
            + PathElement::new(vec![(0, -5), (0, 5)], $col.stroke_width(2))
    };
    (Cross, $c:expr, $col:expr) => {
        EmptyElement::at($c)
            + PathElement::new(vec![(-4, -4), (4, 4)], $col.stroke_width(2))
            + PathElement::new(vec![(-4, 4), (4, -4)], $col.stroke_width(2))
    };
    (Star, $c:expr, $col:expr) => {
        EmptyElement::at($c)
            + PathElement::new(vec![(-5, 0), (5, 0)], $col.stroke_width(2))
            + PathElement::new(vec![(0, -5), (0, 5)], $col.stroke_width(2))
            + PathElement::new(vec![(-4, -4), (4, 4)], $col.stroke_width(1))
            + PathElement::new(vec![(-4, 4), (4, -4)], $col.stroke_width(1))
    };
    (Square, $c:expr, $col:expr) => {
        EmptyElement::at($c) + Rectangle::new([(-4, -4), (4, 4)], $col.stroke_width(2))
    };
    (FilledSquare, $c:expr, $col:expr) => {
        EmptyElement::at($c) + Rectangle::new([(-4, -4), (4, 4)], $col.filled())
    };
    (CircleDot, $c:expr, $col:expr) => {
        EmptyElement::at($c)
            + Circle::new((0, 0), 5, $col.stroke_width(2))
            + Circle::new((0, 0), 1, $col.filled())
    };
    (Circle, $c:expr, $col:expr) => {
        EmptyElement::at($c) + Circle::new((0, 0), 5, $col.stroke_width(2))
    };
    (Triangle, $c:expr, $col:expr) => {
        EmptyElement::at($c)
            + PathElement::new(
                vec![(0, -5), (5, 4), (-5, 4), (0, -5)],
                $col.stroke_width(2),
            )
    };
}

/// Draw the marks of `$pts` (`(x, y, _)` triples) and register the legend
/// entry `$label`.
macro_rules! draw_marks {
    ($chart:expr, $pts:expr, $m:expr, $col:expr, $label:expr) => {{
        let color: RGBColor = $col;
        macro_rules! arm {
            ($k:ident) => {{
                $chart
                    .draw_series($pts.iter().map(|p| mark_element!($k, (p.0, p.1), color)))?
                    .label($label)
                    .legend(move |(x, y)| mark_element!($k, (x + 10, y), color));
            }};
        }
        match $m {
            Mark::Plus => arm!(Plus),
            Mark::Cross => arm!(Cross),
            Mark::Star => arm!(Star),
            Mark::Square => arm!(Square),
            Mark::FilledSquare => arm!(FilledSquare),
            Mark::CircleDot => arm!(CircleDot),
            Mark::Circle => arm!(Circle),
            Mark::Triangle => arm!(Triangle),
        }
    }};
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Mark.
    pub mark: Mark,
    /// Points $(x, y, \sigma_y)$; $\sigma_y = 0$ draws no error bar.
    pub points: Vec<(f64, f64, f64)>,
    /// A line through the points (in order), e.g. a fit.
    pub line: Option<Vec<(f64, f64)>>,
    /// Join the points with a thin line.
    pub join: bool,
}

/// An axis: label and scale.
#[derive(Clone, Debug)]
pub struct Axis {
    /// Label.
    pub label: String,
    /// Logarithmic.
    pub log: bool,
}

/// One panel.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// x axis.
    pub x: Axis,
    /// y axis.
    pub y: Axis,
    /// Series.
    pub series: Vec<Series>,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

/// Panels side by side.
#[derive(Clone, Debug)]
pub struct XyFigure {
    /// Panels, left to right.
    pub panels: Vec<Panel>,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
}

fn tr(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

/// Tick label of a log axis at $\log_{10} x = v$: a round value (one
/// significant digit, or 1.5) as a plain number between 0.01 and 999
/// (`0.05`, `2`, `20`, `500`) and as `1e3`, `2e4` beyond; any other value
/// to two significant digits.
pub fn log_label(v: f64) -> String {
    let x = 10f64.powf(v);
    let k = (v + 1e-9).floor() as i32;
    let m = x / 10f64.powi(k);
    let tenth = (m * 10.0).round() / 10.0;
    let round =
        (m - m.round()).abs() < 1e-6 || (tenth - 1.5).abs() < 1e-9 && (m - 1.5).abs() < 1e-6;
    if round {
        let m = if (m - 1.5).abs() < 1e-6 {
            1.5
        } else {
            m.round()
        };
        let decimals = if m.fract() != 0.0 { 1 } else { 0 };
        if (-2..=2).contains(&k) {
            let digits = ((decimals - k).max(0)) as usize;
            format!("{x:.digits$}")
        } else if m == 1.0 {
            format!("1e{k}")
        } else {
            format!("{m}e{k}")
        }
    } else {
        let digits = (1 - k).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// Tick marks of one axis.
struct Ticks {
    /// Labelled ticks (grid lines), in axis units ($\log_{10}$ on a log axis).
    bold: Vec<f64>,
    /// Unlabelled grid lines.
    light: Vec<f64>,
    /// Decimals of a linear axis's labels.
    digits: usize,
}

/// Round ticks over `[lo, hi]`: on a log axis (`lo`, `hi` are
/// $\log_{10}$) the decades when the axis spans more than 2.5 of them,
/// else 1, 2, 5 times a power of ten (1, 2, 3, 5, 7 within one decade),
/// with a light line at every integer multiple; on a linear axis
/// multiples of 1, 2 or 5 times a power of ten, 4 to 9 of them.
fn ticks(lo: f64, hi: f64, log: bool) -> Ticks {
    let within = |v: f64| v >= lo - 1e-9 && v <= hi + 1e-9;
    if log {
        let span = hi - lo;
        let mantissas: &[f64] = if span > 2.5 {
            &[1.0]
        } else if span > 0.8 {
            &[1.0, 2.0, 5.0]
        } else {
            &[1.0, 1.5, 2.0, 3.0, 5.0, 7.0]
        };
        let (k0, k1) = (lo.floor() as i32 - 1, hi.ceil() as i32 + 1);
        let mut bold = Vec::new();
        let mut light = Vec::new();
        for k in k0..=k1 {
            for m in 1..10 {
                let v = (m as f64).log10() + k as f64;
                if !within(v) {
                    continue;
                }
                if mantissas.contains(&(m as f64)) {
                    bold.push(v);
                } else if span <= 6.0 {
                    light.push(v);
                }
            }
            if mantissas.contains(&1.5) {
                let v = 1.5f64.log10() + k as f64;
                if within(v) {
                    bold.push(v);
                }
            }
        }
        bold.sort_by(f64::total_cmp);
        return Ticks {
            bold,
            light,
            digits: 0,
        };
    }
    let span = (hi - lo).max(1e-12);
    let raw = span / 8.0;
    let p = 10f64.powf(raw.log10().floor());
    let (step, sub) = [(1.0, 5.0), (2.0, 4.0), (5.0, 5.0), (10.0, 5.0)]
        .into_iter()
        .find(|(m, _)| m * p >= raw * 0.999)
        .map(|(m, sub)| (m * p, sub))
        .unwrap_or((10.0 * p, 5.0));
    let multiples = |d: f64| -> Vec<f64> {
        let (a, b) = ((lo / d).ceil() as i64, (hi / d).floor() as i64);
        (a..=b).map(|i| i as f64 * d).collect()
    };
    let bold = multiples(step);
    let light = multiples(step / sub)
        .into_iter()
        .filter(|v| bold.iter().all(|b| (b - v).abs() > 1e-9 * step))
        .collect();
    Ticks {
        bold,
        light,
        digits: (-(step.log10().floor()) as i64).max(0) as usize,
    }
}

impl Ticks {
    fn axis(&self, lo: f64, hi: f64) -> TickAxis {
        TickAxis {
            lo,
            hi,
            bold: self.bold.clone(),
            light: self.light.clone(),
        }
    }
}

/// A linear axis over `lo..hi` whose grid lines are the given ticks
/// (plotters' own `f64` axis picks its own).
#[derive(Clone, Debug)]
struct TickAxis {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl plotters::coord::ranged1d::Ranged for TickAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Height of a panel's title line, px.
const TITLE_H: u32 = 30;

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.06 * span
    } else if log {
        0.3
    } else {
        0.05 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

impl Panel {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::draw::DrawError>
    where
        DB::ErrorType: 'static,
    {
        let (lx, ly) = (self.x.log, self.y.log);
        // ranges from the drawable points only (a zero on a log axis is
        // not drawn); on a log axis an error bar reaching 0 must not
        // stretch the range to -infinity, so only its upper end counts
        let drawable = self.series.iter().flat_map(|s| {
            s.points
                .iter()
                .filter(|p| tr(p.0, lx).is_some() && tr(p.1, ly).is_some())
        });
        let lines = self
            .series
            .iter()
            .flat_map(|s| s.line.iter().flatten())
            .filter(|p| tr(p.0, lx).is_some() && tr(p.1, ly).is_some());
        let (x0, x1) = range(
            drawable
                .clone()
                .map(|p| p.0)
                .chain(lines.clone().map(|p| p.0))
                .filter_map(|v| tr(v, lx)),
            lx,
        );
        let ys: Vec<f64> = drawable
            .flat_map(|p| {
                if ly {
                    vec![p.1, p.1 + p.2]
                } else {
                    vec![p.1 - p.2, p.1, p.1 + p.2]
                }
            })
            .chain(lines.map(|p| p.1))
            .filter_map(|v| tr(v, ly))
            .collect();
        let (y0, mut y1) = range(ys.into_iter(), ly);
        // headroom for a legend in an upper corner, one line per series
        if matches!(
            self.legend,
            SeriesLabelPosition::UpperLeft
                | SeriesLabelPosition::UpperRight
                | SeriesLabelPosition::UpperMiddle
        ) {
            y1 += (y1 - y0) * 0.07 * self.series.len() as f64;
        }
        let (xt, yt) = (ticks(x0, x1, lx), ticks(y0, y1, ly));
        let (x_digits, y_digits) = (xt.digits, yt.digits);
        let (title_area, body) = area.split_vertically(TITLE_H);
        draw_label(
            &title_area,
            &self.title,
            (title_area.dim_in_pixel().0 as i32 / 2, 6),
            17.0,
            Align::Centre,
            false,
            &BLACK,
        )?;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .margin_top(0)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(xt.axis(x0, x1), yt.axis(y0, y1))?;
        let fx = move |v: &f64| {
            if lx {
                log_label(*v)
            } else {
                format!("{v:.x_digits$}")
            }
        };
        let fy = move |v: &f64| {
            if ly {
                log_label(*v)
            } else {
                format!("{v:.y_digits$}")
            }
        };
        chart
            .configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        // axis titles with real subscripts, centred on the plotting area
        let plot = chart.plotting_area().get_pixel_range();
        draw_axis_titles(&body, &plot, &self.x.label, &self.y.label, 15.0)?;
        let clip_y = |v: f64| tr(v, ly).unwrap_or(y0).clamp(y0, y1);
        for s in &self.series {
            let color = s.color;
            let pts: Vec<(f64, f64, f64)> = s
                .points
                .iter()
                .filter_map(|&(x, y, e)| Some((tr(x, lx)?, tr(y, ly)?, e)))
                .collect();
            let raw: Vec<(f64, f64, f64)> = s
                .points
                .iter()
                .filter(|p| tr(p.0, lx).is_some() && tr(p.1, ly).is_some())
                .copied()
                .collect();
            if let Some(line) = &s.line {
                let l: Vec<(f64, f64)> = line
                    .iter()
                    .filter_map(|&(x, y)| Some((tr(x, lx)?, tr(y, ly)?)))
                    .collect();
                chart.draw_series(LineSeries::new(l, color.stroke_width(1)))?;
            }
            if s.join {
                chart.draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    color.mix(0.5).stroke_width(1),
                ))?;
            }
            chart.draw_series(
                raw.iter()
                    .zip(&pts)
                    .filter(|(r, _)| r.2 > 0.0)
                    .map(|(r, p)| {
                        ErrorBar::new_vertical(
                            p.0,
                            clip_y(r.1 - r.2),
                            p.1,
                            clip_y(r.1 + r.2),
                            color.stroke_width(1),
                            6,
                        )
                    }),
            )?;
            draw_marks!(chart, pts, s.mark, color, plain(&s.label));
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 13))
                .position(self.legend.clone())
                .draw()?;
        }
        Ok(())
    }
}

impl Figure for XyFigure {
    fn size(&self) -> (u32, u32) {
        (
            self.panel_size.0 * self.panels.len() as u32,
            self.panel_size.1,
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::draw::DrawError>
    where
        DB::ErrorType: 'static,
    {
        let areas = root.split_evenly((1, self.panels.len()));
        for (p, a) in self.panels.iter().zip(&areas) {
            p.draw(a)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_labels() {
        assert_eq!(log_label(3.0), "1e3");
        assert_eq!(log_label(2.0), "100");
        assert_eq!(log_label(6.0), "1e6");
        assert_eq!(log_label(0.0), "1");
        assert_eq!(log_label(2f64.log10()), "2");
        assert_eq!(log_label(20f64.log10()), "20");
        assert_eq!(log_label(0.05f64.log10()), "0.05");
        assert_eq!(log_label(2e4f64.log10()), "2e4");
        assert_eq!(log_label(1.5), "32");
    }

    #[test]
    fn log_ticks_are_round() {
        let t = ticks(20f64.log10() - 0.05, 200f64.log10(), true);
        let vals: Vec<String> = t.bold.iter().map(|&v| log_label(v)).collect();
        assert_eq!(vals, ["20", "50", "100", "200"]);
        let t = ticks(2.0, 6.0, true);
        let vals: Vec<String> = t.bold.iter().map(|&v| log_label(v)).collect();
        assert_eq!(vals, ["100", "1e3", "1e4", "1e5", "1e6"]);
        let t = ticks(3.0, 4.4, false);
        assert_eq!(t.bold.len(), 8);
        assert!((t.bold[1] - 3.2).abs() < 1e-12 && t.digits == 1);
    }
}
