//! Paper Fig. 5: the displacement arrows of one kept pile pushed at its
//! centre site.
//!
//! The response is solved again from the pile file (the records keep only
//! $D_y$ and maps). The panels are drawn by [`crate::draw`], the code of
//! `isopile draw --what response`: every mobile disk with $|d_i| \ge 0.1$
//! gets an arrow of fixed length along $d_i$, coloured by the paper's
//! classes ([`class`]): red $|d_i| \ge 1$, green $0.5 \le |d_i| < 1$, black
//! $0.1 \le |d_i| < 0.5$. The pile is drawn shifted periodically so that the
//! pushed floor disk is at the middle.

use std::path::Path;

use crate::study::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::io::{Csv, num};
use crate::draw::{Figure, Picture, Scale, kinds};
pub use crate::draw::{class, push_site};
use crate::math::{Real, min_image};
use crate::pile::{Pile, read_pile};
use crate::response::{ResponseParams, Site, push_floor_disk};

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
        let f = std::fs::File::open(path).map_err(StudyError::io("opening", path))?;
        let pile = read_pile(std::io::BufReader::new(f)).map_err(|source| StudyError::Pile {
            path: path.to_path_buf(),
            source,
        })?;
        let site = push_site(&pile).ok_or(StudyError::NoSite)?;
        let params = ResponseParams {
            site: Site::Index(site),
            ..Default::default()
        };
        let r = push_floor_disk(&pile, &params).map_err(|source| StudyError::Response {
            path: path.to_path_buf(),
            site,
            source,
        })?;
        let d = r.d[0].iter().map(|v| [v[0], v[1]]).collect();
        Ok(ArrowPanel {
            title: format!("{title}, site {site}"),
            pile,
            site,
            d,
        })
    }

    /// x of a disk in the CSV: the push site in the middle, where the
    /// drawing puts it ([`kinds::centred_on`]).
    fn x(&self, x: Real) -> Real {
        let l = self.pile.width;
        let xs = self.pile.floor[self.site as usize].x;
        min_image(x - xs, l).0 + 0.5 * l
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

/// Fig. 5: panels stacked on a common scale, then the classes' legend.
#[derive(Clone, Debug)]
pub struct ArrowFigure {
    /// Panels, top to bottom.
    pub panels: Vec<ArrowPanel>,
}

/// Width of Fig. 5 (px).
const WIDTH: u32 = 1300;

impl ArrowFigure {
    /// The picture, as [`crate::draw`] lays it out.
    pub fn picture(&self) -> Picture {
        Picture {
            width_px: WIDTH,
            panels: self
                .panels
                .iter()
                .map(|p| {
                    let caption = vec![p.title.clone()];
                    kinds::response_panel(&p.pile, p.site, &p.d, Scale::Classes, caption)
                })
                .collect(),
            legend: kinds::response_legend(&[], Scale::Classes, None),
        }
    }
}

impl Figure for ArrowFigure {
    fn size(&self) -> (u32, u32) {
        self.picture().size()
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::draw::DrawError>
    where
        DB::ErrorType: 'static,
    {
        self.picture().draw(root)
    }
}
