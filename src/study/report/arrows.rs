//! Paper Fig. 5: the displacement arrows of one kept pile pushed at its
//! centre site.
//!
//! The field drawn is the one [`ArrowField`] recorded at measure time
//! beside the kept pile file (`piles/<key>.fig5.json`; the records keep
//! only $D_y$ and maps); for results made before isopile recorded it, the
//! response is solved again from the pile file, the same solve. The panels are drawn by [`crate::draw`], the code of
//! `isopile draw --what response`: every mobile disk with $|d_i| \ge 0.1$
//! gets an arrow of fixed length along $d_i$, coloured by the paper's
//! classes ([`class`]): red $|d_i| \ge 1$, green $0.5 \le |d_i| < 1$, black
//! $0.1 \le |d_i| < 0.5$. The pile is drawn shifted periodically so that the
//! pushed floor disk is at the middle.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::study::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::io::{Csv, num};
use crate::draw::{Figure, Picture, Scale, kinds};
pub use crate::draw::{class, push_site};
use crate::math::{Real, min_image};
use crate::pile::{Pile, read_pile};
use crate::response::{ResponseError, ResponseParams, Site, push_floor_disk};

/// What Fig. 5 draws of one kept pile: the native response (tangential
/// springs as the pile was made, prestress on) to the push of floor disk
/// `site` ([`push_site`]), $d_i = \delta r_i / |\delta r_0|$ of every
/// mobile disk (dimensionless; zero for rattlers). Written by the study
/// when it keeps a pile, read by the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArrowField {
    /// Floor disk pushed.
    pub site: u32,
    /// $(d_x, d_y)$ of every mobile disk, in pile order.
    pub d: Vec<[Real; 2]>,
}

impl ArrowField {
    /// Solve the field of `pile`; `Ok(None)` when no mobile disk touches
    /// the floor (there is no site to push).
    pub fn solve(pile: &Pile) -> Result<Option<ArrowField>, (u32, ResponseError)> {
        let Some(site) = push_site(pile) else {
            return Ok(None);
        };
        let params = ResponseParams {
            site: Site::Index(site),
            ..Default::default()
        };
        let r = push_floor_disk(pile, &params).map_err(|e| (site, e))?;
        let d = r.d[0].iter().map(|v| [v[0], v[1]]).collect();
        Ok(Some(ArrowField { site, d }))
    }

    /// Where the field of the pile file `pile_path` is kept:
    /// `<stem>.fig5.json` beside it.
    pub fn path(pile_path: &Path) -> PathBuf {
        pile_path.with_extension("fig5.json")
    }

    /// The recorded field of `pile` (read from `path`), checked against
    /// the pile; `Ok(None)` if there is no such file.
    pub fn read(path: &Path, pile: &Pile) -> Result<Option<ArrowField>> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(StudyError::io("reading", path)(e)),
        };
        let bad = |why: String| StudyError::Field {
            path: path.to_path_buf(),
            why,
        };
        let f: ArrowField = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if f.d.len() != pile.mobile.len() || f.site as usize >= pile.floor.len() {
            return Err(bad(format!(
                "{} displacements at site {} for a pile of {} mobile and {} floor disks",
                f.d.len(),
                f.site,
                pile.mobile.len(),
                pile.floor.len()
            )));
        }
        if f.d.iter().flatten().any(|x| !x.is_finite()) {
            return Err(bad("a displacement that is not a finite number".into()));
        }
        Ok(Some(f))
    }

    /// The field as one line of JSON (shortest round-trip floats).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a field of floats always serializes")
    }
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
    /// Read the pile file at `path` and the field recorded beside it
    /// ([`ArrowField::path`]); if none was recorded (results made before
    /// the study kept it), solve the same field from the pile. Returns the
    /// panel and whether its field was solved again.
    pub fn from_file(path: &Path, title: String) -> Result<(ArrowPanel, bool)> {
        let f = std::fs::File::open(path).map_err(StudyError::io("opening", path))?;
        let pile = read_pile(std::io::BufReader::new(f)).map_err(|source| StudyError::Pile {
            path: path.to_path_buf(),
            source,
        })?;
        let (field, solved) = match ArrowField::read(&ArrowField::path(path), &pile)? {
            Some(f) => (f, false),
            None => {
                let f = ArrowField::solve(&pile)
                    .map_err(|(site, source)| StudyError::Response {
                        path: path.to_path_buf(),
                        site,
                        source,
                    })?
                    .ok_or(StudyError::NoSite)?;
                (f, true)
            }
        };
        let panel = ArrowPanel {
            title: format!("{title}, site {}", field.site),
            pile,
            site: field.site,
            d: field.d,
        };
        Ok((panel, solved))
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
