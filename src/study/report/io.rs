//! Atomic output: every file of a report is written beside its final name
//! and renamed, so an interrupted report never leaves a half-written file.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

pub use crate::report::write_atomic;
use crate::report::write_atomic_path;

/// A CSV table: a header and rows of already formatted fields.
#[derive(Clone, Debug, Default)]
pub struct Csv {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Csv {
        Csv {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row.
    #[track_caller]
    pub fn push(&mut self, row: Vec<String>) {
        assert_eq!(row.len(), self.header.len(), "csv row of the wrong length");
        self.rows.push(row);
    }

    /// Write the table to `dir/name` atomically; returns `name`.
    pub fn write(&self, dir: &Path, name: &str) -> Result<String> {
        write_atomic(&dir.join(name), |w| {
            let mut c = csv::Writer::from_writer(w);
            c.write_record(&self.header)?;
            for r in &self.rows {
                c.write_record(r)?;
            }
            c.flush()?;
            Ok(())
        })?;
        Ok(name.to_string())
    }
}

/// A number for a CSV or a table: shortest round-trip form; empty for NaN.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

/// A figure drawn on any plotters backend, so that one drawing routine
/// makes both the PNG and the SVG.
pub trait Figure {
    /// Pixel size (width, height).
    fn size(&self) -> (u32, u32);
    /// Draw on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Render `fig` as `dir/name.png` and `dir/name.svg` (both atomically);
/// returns the two file names.
pub fn save_figure(fig: &impl Figure, dir: &Path, name: &str) -> Result<Vec<String>> {
    let png = dir.join(format!("{name}.png"));
    // the bitmap backend picks its encoder by extension
    write_atomic_path(&png, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, fig.size()).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
        Ok(())
    })?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size()).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    write_atomic(&dir.join(format!("{name}.svg")), |w| {
        w.write_all(svg.as_bytes())?;
        Ok(())
    })?;
    Ok(vec![format!("{name}.png"), format!("{name}.svg")])
}

/// Register the embedded DejaVu Sans as plotters' `sans-serif` (no system
/// fonts, no fontconfig).
pub fn register_font() -> Result<()> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../../assets/DejaVuSans.ttf"),
        )
        .is_ok()
    });
    anyhow::ensure!(ok, "the embedded font is not a valid TrueType font");
    Ok(())
}
