//! The picture model and its one renderer: panels of disks, contact
//! segments and arrows in the periodic strip, each under its caption, and
//! a legend below them all.
//!
//! Every panel is drawn in a view shifted periodically by
//! [`Panel::offset`] ($x' = (x - \mathrm{offset}) \bmod L$), so a response
//! can put its pushed disk in the middle. A disk or a contact segment that
//! crosses the periodic boundary of the view is drawn on both sides, and
//! what overhangs the strip is masked. Arrows are drawn once per disk, on
//! top, and never masked.
//!
//! In the SVG, every contact segment, arrow shaft and hatching of the piles
//! is one `<polyline>` (an arrow's head is a `<polygon>`); the legend draws
//! with `<line>`, `<rect>`, `<circle>`, `<polygon>` and `<text>` only, so
//! the pile's elements can be counted.

use super::DrawError;

type Result<T, E = DrawError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

use super::color::{self, LogScale};
use super::figure::Figure;
use crate::math::{Real, wrap_x};
use crate::report::register_font;

/// A disk as drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskMark {
    /// Centre x (sigma0, pile coordinates).
    pub x: Real,
    /// Centre y (sigma0; the floor line is 0).
    pub y: Real,
    /// Radius (sigma0).
    pub radius: Real,
    /// Fill colour, if filled.
    pub fill: Option<RGBColor>,
    /// Outline colour, if outlined.
    pub outline: Option<RGBColor>,
    /// Hatched (a rattler).
    pub hatch: bool,
}

impl DiskMark {
    /// An outlined, unfilled disk.
    pub fn outlined(x: Real, y: Real, radius: Real) -> DiskMark {
        DiskMark {
            x,
            y,
            radius,
            fill: None,
            outline: Some(color::OUTLINE),
            hatch: false,
        }
    }

    /// A filled disk without outline.
    pub fn filled(x: Real, y: Real, radius: Real, fill: RGBColor) -> DiskMark {
        DiskMark {
            fill: Some(fill),
            outline: None,
            ..DiskMark::outlined(x, y, radius)
        }
    }
}

/// A contact drawn as a segment from the centre $(x, y)$ of one disk to
/// $(x + dx, y + dy)$, the centre of the other (minimum image).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start x (sigma0, pile coordinates).
    pub x: Real,
    /// Start y.
    pub y: Real,
    /// To the other end, x (sigma0; $|dx| < L/2$).
    pub dx: Real,
    /// To the other end, y.
    pub dy: Real,
    /// Line width (sigma0; at least one pixel is drawn).
    pub width: Real,
    /// Colour.
    pub color: RGBColor,
}

/// An arrow centred on $(x, y)$ along $(dx, dy)$, its length (sigma0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrow {
    /// Centre x (sigma0, pile coordinates).
    pub x: Real,
    /// Centre y.
    pub y: Real,
    /// The arrow, tail to tip, x (sigma0).
    pub dx: Real,
    /// The arrow, tail to tip, y (sigma0).
    pub dy: Real,
    /// Colour.
    pub color: RGBColor,
}

/// One pile in a picture.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// Lines above the pile (wrapped to the width when drawn).
    pub caption: Vec<String>,
    /// Strip width L (sigma0).
    pub width: Real,
    /// The view: pile x is drawn at $(x - \mathrm{offset}) \bmod L$.
    pub offset: Real,
    /// Floor disks (drawn first).
    pub floor: Vec<DiskMark>,
    /// Mobile disks.
    pub mobile: Vec<DiskMark>,
    /// Contact segments (over the disks).
    pub segments: Vec<Segment>,
    /// Arrows (over everything, never masked).
    pub arrows: Vec<Arrow>,
    /// The pushed floor disk, marked by a red ring and a red triangle.
    pub pushed: Option<usize>,
}

/// The shifts (0, and $\pm L$ where the span crosses the boundary) at
/// which something spanning $[lo, hi]$ in the view is drawn.
fn shifts(lo: Real, hi: Real, l: Real) -> impl Iterator<Item = Real> {
    [Some(0.0), (lo < 0.0).then_some(l), (hi > l).then_some(-l)]
        .into_iter()
        .flatten()
}

impl Panel {
    /// $x$ in the view, in $[0, L)$.
    pub fn view_x(&self, x: Real) -> Real {
        wrap_x(x - self.offset, self.width)
    }

    /// Top of the pile (sigma0), at least the top of the floor.
    fn top(&self) -> Real {
        self.mobile
            .iter()
            .map(|d| d.y + d.radius)
            .chain(self.floor.iter().map(|d| d.y + d.radius))
            .fold(0.5, Real::max)
    }

    /// Bottom of the floor (sigma0).
    fn bottom(&self) -> Real {
        self.floor
            .iter()
            .map(|d| d.y - d.radius)
            .chain(self.mobile.iter().map(|d| d.y - d.radius))
            .fold(-0.5, Real::min)
    }

    /// Segments drawn a second time, on the other side of the periodic
    /// boundary of the view.
    pub fn segment_copies(&self) -> usize {
        self.segments
            .iter()
            .map(|s| {
                let x = self.view_x(s.x);
                shifts(x.min(x + s.dx), x.max(x + s.dx), self.width).count() - 1
            })
            .sum()
    }

    /// Mobile disks drawn a second time across the boundary, and how many
    /// of them are hatched.
    pub fn disk_copies(&self) -> (usize, usize) {
        let mut n = (0, 0);
        for d in &self.mobile {
            let x = self.view_x(d.x);
            let c = shifts(x - d.radius, x + d.radius, self.width).count() - 1;
            n.0 += c;
            if d.hatch {
                n.1 += c;
            }
        }
        n
    }
}

/// One entry of the legend: a glyph and its text.
#[derive(Clone, Debug, PartialEq)]
pub enum LegendItem {
    /// A filled square.
    Swatch {
        /// Fill.
        color: RGBColor,
        /// Text.
        text: String,
    },
    /// A small disk as the pile draws it.
    Disk {
        /// The disk's look (position and radius are ignored).
        mark: DiskMark,
        /// Text.
        text: String,
    },
    /// A contact segment of this width (sigma0) and colour.
    Line {
        /// Width (sigma0).
        width: Real,
        /// Colour.
        color: RGBColor,
        /// Text.
        text: String,
    },
    /// An arrow.
    Arrow {
        /// Colour.
        color: RGBColor,
        /// Text.
        text: String,
    },
    /// The pushed floor disk's mark.
    Pushed {
        /// Text.
        text: String,
    },
    /// A logarithmic colour bar with a tick at every decade.
    Scale {
        /// The scale.
        scale: LogScale,
        /// Text before the bar.
        label: String,
    },
    /// Text alone, on a line of its own.
    Note(String),
}

/// A picture: panels stacked top to bottom on a common scale, then the
/// legend.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// Width in pixels; the height follows from the piles.
    pub width_px: u32,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Legend entries, laid out left to right and wrapped.
    pub legend: Vec<LegendItem>,
}

/// Room left and right of every strip, and above its top disk (sigma0):
/// enough for the arrows of the disks at its edges.
const MARGIN: Real = 0.5;

/// Legend rows: (top, height, entries as (x, index)), px.
type LegendRows = Vec<(i32, i32, Vec<(i32, usize)>)>;

/// Where everything goes.
struct Layout {
    /// Pixels per sigma0.
    s: Real,
    /// Text size (px).
    font: f64,
    /// Left and right padding (px).
    pad: i32,
    /// Per panel: top of its caption, its wrapped lines, top of the pile
    /// band, height of the pile band (px) and the pile's top (sigma0).
    panels: Vec<(i32, Vec<String>, i32, i32, Real)>,
    /// Legend rows: (top, height, entries as (x, index)).
    legend: LegendRows,
    /// Wrapped lines of the notes, by entry index.
    notes: Vec<(usize, Vec<String>)>,
    /// Total height (px).
    height: i32,
}

/// The embedded sans-serif at `size` px.
fn font(size: f64) -> FontDesc<'static> {
    ("sans-serif", size).into_font()
}

/// Width of `text` at `size` px, from the embedded font (an estimate if
/// the font cannot be measured).
fn text_width(text: &str, size: f64) -> i32 {
    match font(size).box_size(text) {
        Ok((w, _)) => w as i32,
        Err(_) => (0.6 * size * text.chars().count() as f64).ceil() as i32,
    }
}

/// `text` broken at spaces into lines at most `max` px wide (a word
/// longer than that gets a line of its own).
fn wrap(text: &str, size: f64, max: i32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && text_width(&candidate, size) > max {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    lines.push(line);
    lines
}

/// A decade as a tick label: `0.01` .. `1000`, else `1e-4`.
fn decade_label(v: Real) -> String {
    let k = v.log10().round() as i32;
    if (-2..=3).contains(&k) {
        format!("{}", 10f64.powi(k))
    } else {
        format!("1e{k}")
    }
}

impl Picture {
    /// Where everything goes at `width_px`: the scale (px per sigma0, the
    /// widest strip and its margins filling the width), the font size
    /// (width / 60, 10 to 40 px), the wrapped captions, the pile bands and
    /// the legend's rows.
    fn layout(&self) -> Layout {
        let _ = register_font();
        let w = self.width_px as i32;
        let font = (self.width_px as f64 / 60.0).clamp(10.0, 40.0);
        let pad = (0.6 * font).round() as i32;
        let lmax = self.panels.iter().map(|p| p.width).fold(1.0, Real::max);
        let s = ((w - 2 * pad).max(1) as Real / (lmax + 2.0 * MARGIN)).max(1e-3);
        let line = (1.3 * font).round() as i32;
        let mut y = 0;
        let mut panels = Vec::new();
        for p in &self.panels {
            let top = y + (0.4 * font).round() as i32;
            let lines: Vec<String> = p
                .caption
                .iter()
                .flat_map(|c| wrap(c, font, w - 2 * pad))
                .collect();
            let band = top + lines.len() as i32 * line + (0.2 * font).round() as i32;
            let ymax = p.top() + 0.5 * MARGIN;
            // clamped, so that an absurd pile gives an absurd height, not an
            // overflow (the caller refuses it, see `check_size`)
            let h = ((ymax - p.bottom() + 0.15) * s).ceil().min(1e9) as i32;
            panels.push((top, lines, band, h, ymax));
            y = band.saturating_add(h);
        }
        // the legend, flowed left to right
        let glyph = (2.0 * font).round() as i32;
        let gap = (0.5 * font).round() as i32;
        let space = (1.5 * font).round() as i32;
        let row_h = (1.5 * font).round() as i32;
        let bar = (12.0 * font).round() as i32;
        let mut notes = Vec::new();
        let mut legend = Vec::new();
        let mut x = pad;
        let mut row: Vec<(i32, usize)> = Vec::new();
        let mut row_height = row_h;
        y += (0.5 * font).round() as i32;
        let flush =
            |legend: &mut LegendRows, y: &mut i32, row: &mut Vec<(i32, usize)>, h: &mut i32| {
                if !row.is_empty() {
                    legend.push((*y, *h, std::mem::take(row)));
                    *y += *h;
                }
                *h = row_h;
            };
        for (k, item) in self.legend.iter().enumerate() {
            let (iw, ih) = match item {
                LegendItem::Swatch { text, .. }
                | LegendItem::Disk { text, .. }
                | LegendItem::Line { text, .. }
                | LegendItem::Arrow { text, .. }
                | LegendItem::Pushed { text } => (glyph + gap + text_width(text, font), row_h),
                LegendItem::Scale { label, .. } => {
                    (text_width(label, font) + gap + bar + glyph, 2 * row_h)
                }
                LegendItem::Note(text) => {
                    flush(&mut legend, &mut y, &mut row, &mut row_height);
                    let lines = wrap(text, font, w - 2 * pad);
                    let h = lines.len() as i32 * line + (0.3 * font) as i32;
                    legend.push((y, h, vec![(pad, k)]));
                    notes.push((k, lines));
                    y += h;
                    x = pad;
                    continue;
                }
            };
            if x > pad && x + iw > w - pad {
                flush(&mut legend, &mut y, &mut row, &mut row_height);
                x = pad;
            }
            row.push((x, k));
            row_height = row_height.max(ih);
            x += iw + space;
        }
        flush(&mut legend, &mut y, &mut row, &mut row_height);
        Layout {
            s,
            font,
            pad,
            panels,
            legend,
            notes,
            height: y + (0.3 * font).round() as i32,
        }
    }
}

/// Separate straight lines, each drawn as a line of the backend (`<line>`
/// in SVG): the legend's strokes, kept apart from the pile's polylines.
struct Lines {
    ends: Vec<BackendCoord>,
    style: ShapeStyle,
}

impl<'a> PointCollection<'a, BackendCoord> for &'a Lines {
    type Point = &'a BackendCoord;
    type IntoIter = &'a [BackendCoord];
    fn point_iter(self) -> &'a [BackendCoord] {
        &self.ends
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Lines {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut ends: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        while let (Some(a), Some(b)) = (ends.next(), ends.next()) {
            backend.draw_line(a, b, &self.style)?;
        }
        Ok(())
    }
}

/// The head of an arrow from `tail` to `tip` (any units), `head` long:
/// the middle of its base (where the shaft ends) and its two back corners.
fn arrow_head(
    tail: (Real, Real),
    tip: (Real, Real),
    head: Real,
) -> ((Real, Real), (Real, Real), (Real, Real)) {
    let (dx, dy) = (tip.0 - tail.0, tip.1 - tail.1);
    let len = dx.hypot(dy).max(1e-300);
    let (ux, uy) = (dx / len, dy / len);
    let back = (tip.0 - head * ux, tip.1 - head * uy);
    let side = (-uy * 0.45 * head, ux * 0.45 * head);
    (
        back,
        (back.0 + side.0, back.1 + side.1),
        (back.0 - side.0, back.1 - side.1),
    )
}

/// The chords of a disk's hatching, as one zig-zag: parallel chords at 45
/// degrees, joined end to end (any units, y up).
fn hatch_points(cx: Real, cy: Real, r: Real) -> Vec<(Real, Real)> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let (dir, nrm) = ((h, h), (h, -h));
    let mut pts = Vec::with_capacity(10);
    for (k, c) in [-0.6, -0.3, 0.0, 0.3, 0.6].iter().enumerate() {
        let c = c * r;
        let half = 0.92 * (r * r - c * c).sqrt();
        let mid = (cx + c * nrm.0, cy + c * nrm.1);
        let a = (mid.0 - half * dir.0, mid.1 - half * dir.1);
        let b = (mid.0 + half * dir.0, mid.1 + half * dir.1);
        if k % 2 == 0 {
            pts.extend([a, b]);
        } else {
            pts.extend([b, a]);
        }
    }
    pts
}

/// The mark of the pushed floor disk: a red ring and a red triangle
/// pointing up, centred on `c` (px), of radius `r` (px).
fn push_mark<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    r: i32,
    stroke: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.draw(&Circle::new(c, r, rgb(color::RED).stroke_width(stroke)))?;
    let f = r as Real;
    let at = |dx: Real, dy: Real| (c.0 + dx.round() as i32, c.1 - dy.round() as i32);
    let tri = vec![
        at(0.0, 0.7 * f),
        at(-0.5 * f, -0.45 * f),
        at(0.5 * f, -0.45 * f),
    ];
    root.draw(&Polygon::new(tri, rgb(color::RED).filled()))?;
    Ok(())
}

/// A colour as a plotters style (1 px stroke, not filled).
fn rgb(c: RGBColor) -> ShapeStyle {
    c.into()
}

impl Figure for Picture {
    fn size(&self) -> (u32, u32) {
        let l = self.layout();
        (self.width_px, l.height.max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let lay = self.layout();
        let s = lay.s;
        let w = self.width_px as i32;
        let px_w = |width: Real| ((width * s).round() as u32).max(1);
        for (p, (top, lines, band, h, ymax)) in self.panels.iter().zip(&lay.panels) {
            for (k, l) in lines.iter().enumerate() {
                let y = top + k as i32 * (1.3 * lay.font).round() as i32;
                root.draw(&Text::new(
                    l.clone(),
                    (lay.pad, y),
                    font(lay.font).color(&color::TEXT),
                ))?;
            }
            let x0 = lay.pad as Real + MARGIN * s;
            // view x (sigma0) and y to pixels
            let px = |xv: Real, y: Real| -> (i32, i32) {
                (
                    (x0 + xv * s).round() as i32,
                    (*band as Real + (ymax - y) * s).round() as i32,
                )
            };
            let l = p.width;
            // fills first, then hatching, then outlines, so that no disk's
            // fill hides a neighbour's outline where they overlap
            for pass in 0..3 {
                for d in p.floor.iter().chain(&p.mobile) {
                    let xv = p.view_x(d.x);
                    let r = ((d.radius * s).round() as i32).max(1);
                    for sh in shifts(xv - d.radius, xv + d.radius, l) {
                        let c = px(xv + sh, d.y);
                        match (pass, d.fill, d.outline) {
                            (0, Some(f), _) => {
                                root.draw(&Circle::new(c, r, rgb(f).filled()))?;
                            }
                            (1, _, _) if d.hatch => {
                                let pts: Vec<(i32, i32)> = hatch_points(xv + sh, d.y, d.radius)
                                    .into_iter()
                                    .map(|(x, y)| px(x, y))
                                    .collect();
                                root.draw(&PathElement::new(
                                    pts,
                                    rgb(color::HATCH).stroke_width(1),
                                ))?;
                            }
                            (2, _, Some(o)) => {
                                root.draw(&Circle::new(c, r, rgb(o).stroke_width(1)))?;
                            }
                            _ => {}
                        }
                    }
                }
            }
            for g in &p.segments {
                let xv = p.view_x(g.x);
                let style = rgb(g.color).stroke_width(px_w(g.width));
                for sh in shifts(xv.min(xv + g.dx), xv.max(xv + g.dx), l) {
                    root.draw(&PathElement::new(
                        vec![px(xv + sh, g.y), px(xv + sh + g.dx, g.y + g.dy)],
                        style,
                    ))?;
                }
            }
            // mask what overhangs the strip, then mark its boundary
            let (left, right) = (px(0.0, 0.0).0, px(l, 0.0).0);
            let bottom = band + h;
            root.draw(&Rectangle::new(
                [(0, *band), (left, bottom)],
                WHITE.filled(),
            ))?;
            root.draw(&Rectangle::new(
                [(right, *band), (w, bottom)],
                WHITE.filled(),
            ))?;
            for x in [left, right] {
                root.draw(&Rectangle::new(
                    [(x, *band), (x + 1, bottom)],
                    rgb(color::BOUNDARY).filled(),
                ))?;
            }
            let stroke = ((0.04 * s).round() as u32).max(1);
            for a in &p.arrows {
                let xv = p.view_x(a.x);
                let len = a.dx.hypot(a.dy);
                let head = (0.25 as Real).min(0.45 * len);
                let tail = (xv - 0.5 * a.dx, a.y - 0.5 * a.dy);
                let tip = (xv + 0.5 * a.dx, a.y + 0.5 * a.dy);
                let (back, left, right) = arrow_head(tail, tip, head);
                let c = rgb(a.color);
                // the shaft a polyline (one per arrow), the head a triangle
                root.draw(&PathElement::new(
                    vec![px(tail.0, tail.1), px(back.0, back.1)],
                    c.stroke_width(stroke),
                ))?;
                root.draw(&Polygon::new(
                    vec![px(tip.0, tip.1), px(left.0, left.1), px(right.0, right.1)],
                    c.filled(),
                ))?;
            }
            if let Some(k) = p.pushed.and_then(|k| p.floor.get(k)) {
                let r = ((k.radius * s).round() as i32).max(1);
                push_mark(root, px(p.view_x(k.x), k.y), r, (2 * stroke).max(2))?;
            }
        }
        // the legend
        let glyph = (2.0 * lay.font).round() as i32;
        let gap = (0.5 * lay.font).round() as i32;
        let bar = (12.0 * lay.font).round() as i32;
        let row_h = (1.5 * lay.font).round() as i32;
        let f = font(lay.font).color(&color::TEXT);
        let small = font(0.85 * lay.font).color(&color::TEXT);
        for (top, _, entries) in &lay.legend {
            let mid = top + row_h / 2;
            for &(x, k) in entries {
                let label_pos = (x + glyph + gap, mid - (0.5 * lay.font).round() as i32);
                match &self.legend[k] {
                    LegendItem::Swatch { color: c, text } => {
                        let e = (0.4 * lay.font).round() as i32;
                        root.draw(&Rectangle::new(
                            [(x + glyph / 2 - e, mid - e), (x + glyph / 2 + e, mid + e)],
                            rgb(*c).filled(),
                        ))?;
                        root.draw(&Text::new(text.clone(), label_pos, f.clone()))?;
                    }
                    LegendItem::Disk { mark, text } => {
                        let r = (0.55 * lay.font).round() as i32;
                        let c = (x + glyph / 2, mid);
                        if let Some(fill) = mark.fill {
                            root.draw(&Circle::new(c, r, rgb(fill).filled()))?;
                        }
                        if mark.hatch {
                            let pts = hatch_points(c.0 as Real, -(c.1 as Real), r as Real);
                            let ends: Vec<(i32, i32)> = pts
                                .windows(2)
                                .flat_map(|w| {
                                    [w[0], w[1]]
                                        .map(|(x, y)| (x.round() as i32, (-y).round() as i32))
                                })
                                .collect();
                            root.draw(&Lines {
                                ends,
                                style: rgb(color::HATCH).stroke_width(1),
                            })?;
                        }
                        if let Some(o) = mark.outline {
                            root.draw(&Circle::new(c, r, rgb(o).stroke_width(1)))?;
                        }
                        root.draw(&Text::new(text.clone(), label_pos, f.clone()))?;
                    }
                    LegendItem::Line {
                        width,
                        color: c,
                        text,
                    } => {
                        let t = (px_w(*width) as i32).min(row_h);
                        root.draw(&Rectangle::new(
                            [(x, mid - t / 2), (x + glyph, mid - t / 2 + t)],
                            rgb(*c).filled(),
                        ))?;
                        root.draw(&Text::new(text.clone(), label_pos, f.clone()))?;
                    }
                    LegendItem::Arrow { color: c, text } => {
                        let at = |f: Real| (x as Real + f * glyph as Real, mid as Real);
                        let (tail, tip) = (at(0.1), at(0.9));
                        let (back, left, right) = arrow_head(tail, tip, 0.35 * glyph as Real);
                        let i = |p: (Real, Real)| (p.0.round() as i32, p.1.round() as i32);
                        let stroke = ((0.04 * s).round() as u32).clamp(1, 4);
                        root.draw(&Lines {
                            ends: vec![i(tail), i(back)],
                            style: rgb(*c).stroke_width(stroke),
                        })?;
                        root.draw(&Polygon::new(
                            vec![i(tip), i(left), i(right)],
                            rgb(*c).filled(),
                        ))?;
                        root.draw(&Text::new(text.clone(), label_pos, f.clone()))?;
                    }
                    LegendItem::Pushed { text } => {
                        let r = (0.55 * lay.font).round() as i32;
                        let c = (x + glyph / 2, mid);
                        root.draw(&Circle::new(c, r, rgb(color::FLOOR).filled()))?;
                        push_mark(root, c, r, 2)?;
                        root.draw(&Text::new(text.clone(), label_pos, f.clone()))?;
                    }
                    LegendItem::Scale { scale, label } => {
                        root.draw(&Text::new(
                            label.clone(),
                            (x, mid - (0.5 * lay.font).round() as i32),
                            f.clone(),
                        ))?;
                        let bx = x + text_width(label, lay.font) + gap;
                        let steps = 64;
                        let e = (0.4 * lay.font).round() as i32;
                        for i in 0..steps {
                            let a = bx + bar * i / steps;
                            let b = bx + bar * (i + 1) / steps;
                            let c = color::scale_color((i as Real + 0.5) / steps as Real);
                            root.draw(&Rectangle::new(
                                [(a, mid - e), (b, mid + e)],
                                rgb(c).filled(),
                            ))?;
                        }
                        let decades = (scale.hi / scale.lo).log10().round() as i32;
                        for d in 0..=decades {
                            let v = scale.lo * 10f64.powi(d);
                            let tx = bx + (bar as Real * scale.t(v)).round() as i32;
                            root.draw(&Lines {
                                ends: vec![(tx, mid + e), (tx, mid + e + gap / 2)],
                                style: rgb(color::TEXT).stroke_width(1),
                            })?;
                            let t = decade_label(v);
                            let tw = text_width(&t, 0.85 * lay.font);
                            root.draw(&Text::new(
                                t,
                                (tx - tw / 2, mid + e + gap / 2 + 1),
                                small.clone(),
                            ))?;
                        }
                    }
                    LegendItem::Note(_) => {
                        let lines = lay
                            .notes
                            .iter()
                            .find(|(i, _)| *i == k)
                            .map(|(_, l)| l.clone())
                            .unwrap_or_default();
                        for (j, l) in lines.iter().enumerate() {
                            let y = top + j as i32 * (1.3 * lay.font).round() as i32;
                            root.draw(&Text::new(l.clone(), (x, y), f.clone()))?;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_across_the_boundary_is_drawn_twice() {
        assert_eq!(shifts(1.0, 2.0, 10.0).collect::<Vec<_>>(), vec![0.0]);
        assert_eq!(shifts(-0.5, 0.5, 10.0).collect::<Vec<_>>(), vec![0.0, 10.0]);
        assert_eq!(
            shifts(9.5, 10.5, 10.0).collect::<Vec<_>>(),
            vec![0.0, -10.0]
        );
        // touching the boundary is not crossing it
        assert_eq!(shifts(0.0, 10.0, 10.0).count(), 1);
    }

    #[test]
    fn hatching_stays_inside_the_disk() {
        let pts = hatch_points(1.0, 2.0, 0.5);
        assert_eq!(pts.len(), 10);
        for (x, y) in pts {
            assert!((x - 1.0).hypot(y - 2.0) < 0.5);
        }
    }

    #[test]
    fn decades_read_as_numbers_near_one() {
        assert_eq!(decade_label(0.01), "0.01");
        assert_eq!(decade_label(1.0), "1");
        assert_eq!(decade_label(1000.0), "1000");
        assert_eq!(decade_label(1e-4), "1e-4");
        assert_eq!(decade_label(1e6), "1e6");
    }
}
