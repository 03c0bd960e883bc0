//! Paper Fig. 5: the displacement arrows of one kept pile pushed at its
//! centre site.
//!
//! The response is solved again from the pile file (the records keep only
//! $D_y$ and maps). Every mobile disk with $|d_i| \ge 0.1$ gets an arrow of
//! fixed length along $d_i$, coloured by the paper's classes: red
//! $|d_i| \ge 1$, green $0.5 \le |d_i| < 1$, black $0.1 \le |d_i| < 0.5$.
//! The pile is drawn shifted periodically so that the pushed floor disk is
//! at the middle.

use std::path::Path;

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::io::{Csv, Figure, num};
use crate::math::{Real, min_image};
use crate::pile::{Pile, read_pile};
use crate::response::{ResponseParams, Site, center_site, push_floor_disk};

/// The paper's class of a displacement $|d|$: 0 for $\ge 1$, 1 for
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

const CLASS_COLORS: [RGBColor; 3] = [
    RGBColor(220, 20, 20),
    RGBColor(20, 160, 40),
    RGBColor(0, 0, 0),
];

/// The site pushed: the centre site if a mobile disk touches it, else the
/// nearest site (in floor index, periodically; lower first) that one does.
pub fn push_site(pile: &Pile) -> Option<u32> {
    let n = pile.floor.len() as i64;
    let touched = |k: i64| {
        let k = k.rem_euclid(n) as u32;
        pile.contacts
            .iter()
            .any(|c| c.floor && c.j == k)
            .then_some(k)
    };
    let c = center_site(pile) as i64;
    (0..=n / 2).find_map(|d| touched(c - d).or_else(|| touched(c + d)))
}

/// One panel of Fig. 5: a pile and its response to the push of `site`.
#[derive(Clone, Debug)]
pub struct ArrowPanel {
    /// Caption.
    pub title: String,
    /// The pile.
    pub pile: Pile,
    /// Site pushed.
    pub site: u32,
    /// $d_i$ of every mobile disk (zero for rattlers).
    pub d: Vec<[Real; 2]>,
}

impl ArrowPanel {
    /// Read the pile file at `path` and solve its native response at
    /// [`push_site`].
    pub fn from_file(path: &Path, title: String) -> Result<ArrowPanel> {
        let f = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
        let pile = read_pile(std::io::BufReader::new(f))
            .with_context(|| format!("reading pile file {}", path.display()))?;
        let site = push_site(&pile).context("no mobile disk touches the floor")?;
        let params = ResponseParams {
            site: Site::Index(site),
            ..Default::default()
        };
        let r = push_floor_disk(&pile, &params)
            .with_context(|| format!("response of {} at site {site}", path.display()))?;
        let d = r.d[0].iter().map(|v| [v[0], v[1]]).collect();
        Ok(ArrowPanel {
            title: format!("{title}, site {site}"),
            pile,
            site,
            d,
        })
    }

    /// x of a disk in the drawing: the push site in the middle.
    fn x(&self, x: Real) -> Real {
        let l = self.pile.width;
        let xs = self.pile.floor[self.site as usize].x;
        min_image(x - xs, l).0 + 0.5 * l
    }

    fn height(&self) -> Real {
        self.pile
            .mobile
            .iter()
            .map(|d| d.y + d.radius)
            .fold(1.0, Real::max)
    }

    /// Rows of the CSV: one per mobile disk.
    pub fn csv_rows(&self, panel: &str, c: &mut Csv) {
        for (i, (disk, d)) in self.pile.mobile.iter().zip(&self.d).enumerate() {
            let m = d[0].hypot(d[1]);
            c.push(vec![
                panel.into(),
                i.to_string(),
                num(self.x(disk.x)),
                num(disk.y),
                num(disk.radius),
                num(d[0]),
                num(d[1]),
                num(m),
                class(m).map(|k| k.to_string()).unwrap_or_default(),
            ]);
        }
    }
}

/// The CSV header of Fig. 5.
pub fn csv() -> Csv {
    Csv::new(&[
        "panel", "disk", "x", "y", "radius", "d_x", "d_y", "d_abs", "class",
    ])
}

/// Fig. 5: panels stacked, on a common scale of `SCALE` pixels per sigma0.
#[derive(Clone, Debug)]
pub struct ArrowFigure {
    /// Panels, top to bottom.
    pub panels: Vec<ArrowPanel>,
}

const WIDTH: u32 = 1300;
const CAPTION: u32 = 30;
const LEGEND: u32 = 28;

impl ArrowFigure {
    fn scale(&self) -> Real {
        let l = self
            .panels
            .iter()
            .map(|p| p.pile.width)
            .fold(1.0, Real::max);
        (WIDTH - 20) as Real / l
    }

    fn panel_height(&self, p: &ArrowPanel) -> u32 {
        ((p.height() + 0.6) * self.scale()).ceil() as u32 + CAPTION + 10
    }
}

impl Figure for ArrowFigure {
    fn size(&self) -> (u32, u32) {
        let h: u32 = self.panels.iter().map(|p| self.panel_height(p)).sum();
        (WIDTH, h + LEGEND)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let s = self.scale();
        let mut top = 0;
        for p in &self.panels {
            let h = self.panel_height(p);
            let area = root.margin(top, 0, 0, 0).shrink((0, 0), (WIDTH, h));
            top += h;
            area.draw(&Text::new(
                p.title.clone(),
                (10, 6),
                ("sans-serif", 16).into_font(),
            ))?;
            let ymax = p.height() + 0.1;
            // pixel of a point (x, y) in sigma0
            let px = |x: Real, y: Real| -> (i32, i32) {
                (
                    (10.0 + x * s).round() as i32,
                    (CAPTION as Real + (ymax - y) * s).round() as i32,
                )
            };
            let r = |r: Real| (r * s).round().max(1.0) as i32;
            for (k, f) in p.pile.floor.iter().enumerate() {
                let c = px(p.x(f.x), f.y);
                let style = if k as u32 == p.site {
                    RGBColor(220, 20, 20).stroke_width(2)
                } else {
                    RGBColor(110, 110, 110).filled()
                };
                area.draw(&Circle::new(c, r(f.radius), style))?;
            }
            for disk in &p.pile.mobile {
                area.draw(&Circle::new(
                    px(p.x(disk.x), disk.y),
                    r(disk.radius),
                    RGBColor(170, 170, 170).stroke_width(1),
                ))?;
            }
            let arrow = |from: (Real, Real), dir: (Real, Real), color: RGBColor| {
                let len = 0.8;
                let tip = (from.0 + len * dir.0, from.1 + len * dir.1);
                let head = 0.25;
                let back = (tip.0 - head * dir.0, tip.1 - head * dir.1);
                let side = (-dir.1 * head * 0.6, dir.0 * head * 0.6);
                let st = color.stroke_width(2);
                vec![
                    PathElement::new(vec![px(from.0, from.1), px(tip.0, tip.1)], st),
                    PathElement::new(
                        vec![
                            px(back.0 + side.0, back.1 + side.1),
                            px(tip.0, tip.1),
                            px(back.0 - side.0, back.1 - side.1),
                        ],
                        st,
                    ),
                ]
            };
            for (disk, d) in p.pile.mobile.iter().zip(&p.d) {
                let m = d[0].hypot(d[1]);
                if let Some(k) = class(m) {
                    let from = (p.x(disk.x) - 0.4 * d[0] / m, disk.y - 0.4 * d[1] / m);
                    for e in arrow(from, (d[0] / m, d[1] / m), CLASS_COLORS[k]) {
                        area.draw(&e)?;
                    }
                }
            }
            let f = &p.pile.floor[p.site as usize];
            for e in arrow((p.x(f.x), f.y - 0.4), (0.0, 1.0), RGBColor(220, 20, 20)) {
                area.draw(&e)?;
            }
        }
        let legend = root.margin(top, 0, 0, 0);
        for (k, text) in ["|d| ≥ 1", "0.5 ≤ |d| < 1", "0.1 ≤ |d| < 0.5"]
            .iter()
            .enumerate()
        {
            let x = 20 + 200 * k as i32;
            legend.draw(&PathElement::new(
                vec![(x, 12), (x + 30, 12)],
                CLASS_COLORS[k].stroke_width(3),
            ))?;
            legend.draw(&Text::new(
                *text,
                (x + 38, 4),
                ("sans-serif", 15).into_font(),
            ))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::class;

    #[test]
    fn classes_follow_the_paper() {
        assert_eq!(class(1.0), Some(0));
        assert_eq!(class(0.99), Some(1));
        assert_eq!(class(0.5), Some(1));
        assert_eq!(class(0.49), Some(2));
        assert_eq!(class(0.1), Some(2));
        assert_eq!(class(0.09), None);
    }
}
