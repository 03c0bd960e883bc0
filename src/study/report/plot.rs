//! Line-and-mark panels with error bars, on linear or log axes, drawn the
//! same on every backend (the figures of paper Figs. 2, 3, 4 and 6).
//!
//! Log axes are drawn on a linear axis of $\log_{10}$ of the data, with
//! the tick labels written back as the values, so that one code path
//! serves every combination of axes.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::draw::Figure;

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

/// Tick label of a log axis at $\log_{10} x = v$.
pub fn log_label(v: f64) -> String {
    let x = 10f64.powf(v);
    if (v - v.round()).abs() < 1e-6 {
        let k = v.round() as i32;
        if (-2..=2).contains(&k) {
            format!("{}", 10f64.powi(k))
        } else {
            format!("1e{k}")
        }
    } else {
        let e = x.log10().floor() as i32;
        let digits = (1 - e).max(0) as usize;
        format!("{x:.digits$}")
    }
}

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
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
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
        // label a log axis at whole decades only when it spans more than one
        let (dx, dy) = (x1 - x0, y1 - y0);
        let digits = |span: f64| ((1.0 - span.log10().floor()).max(0.0) as usize).min(4);
        let (x_digits, y_digits) = (digits(dx), digits(dy));
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let log_tick = |v: f64, span: f64| {
            if span > 1.5 && (v - v.round()).abs() > 1e-6 {
                String::new()
            } else {
                log_label(v)
            }
        };
        let fx = move |v: &f64| {
            if lx {
                log_tick(*v, dx)
            } else {
                format!("{v:.x_digits$}")
            }
        };
        let fy = move |v: &f64| {
            if ly {
                log_tick(*v, dy)
            } else {
                format!("{v:.y_digits$}")
            }
        };
        chart
            .configure_mesh()
            .x_desc(&self.x.label)
            .y_desc(&self.y.label)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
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
            draw_marks!(chart, pts, s.mark, color, s.label.clone());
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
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
        assert_eq!(log_label(2f64.log10()), "2.0");
        assert_eq!(log_label(1.5), "32");
    }
}
