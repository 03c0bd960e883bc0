//! One drawing routine, two files: a [`Figure`] draws on any plotters
//! backend, so its PNG and its SVG come from the same code; both are
//! written atomically ([`crate::report::write_atomic`]).

use std::path::Path;

use super::DrawError;

type Result<T, E = DrawError> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::report::{register_font, write_atomic};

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

/// The file format of a picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureFormat {
    /// PNG (bitmap, RGB).
    Png,
    /// SVG (vector, text as `<text>` in DejaVu Sans).
    Svg,
}

impl PictureFormat {
    /// The format a file name asks for, by its extension (`.png`, `.svg`,
    /// any case); `None` for any other.
    pub fn from_path(path: &Path) -> Option<PictureFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(PictureFormat::Png),
            "svg" => Some(PictureFormat::Svg),
            _ => None,
        }
    }

    /// `PNG` or `SVG`.
    pub fn as_str(self) -> &'static str {
        match self {
            PictureFormat::Png => "PNG",
            PictureFormat::Svg => "SVG",
        }
    }
}

/// Draw `fig` as an SVG document.
pub fn render_svg(fig: &impl Figure) -> Result<String> {
    register_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size()).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    Ok(svg)
}

/// Draw `fig` as a PNG document: rendered into an RGB buffer, then
/// encoded losslessly and compressed hard ([`encode_png`]).
pub fn render_png(fig: &impl Figure) -> Result<Vec<u8>> {
    register_font()?;
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    encode_png(&rgb, w, h)
}

/// Encode an RGB buffer (`3 w h` bytes, rows top to bottom) as a PNG
/// ([`crate::report::encode_png`]: indexed when it has at most 256
/// colours, else RGB; lossless, compressed hard).
pub fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    if rgb.len() != w as usize * h as usize * 3 {
        return Err(DrawError::Buffer {
            len: rgb.len(),
            w,
            h,
        });
    }
    Ok(crate::report::encode_png(rgb, w, h)?)
}

/// Draw `fig` as the file `path`, PNG or SVG as `format` says, atomically.
pub fn write_figure(fig: &impl Figure, path: &Path, format: PictureFormat) -> Result<()> {
    register_font()?;
    match format {
        PictureFormat::Png => {
            let png = render_png(fig)?;
            Ok(write_atomic(path, |w| Ok(w.write_all(&png)?))?)
        }
        PictureFormat::Svg => {
            let svg = render_svg(fig)?;
            Ok(write_atomic(path, |w| Ok(w.write_all(svg.as_bytes())?))?)
        }
    }
}

/// Render `fig` as `dir/name.png` and `dir/name.svg` (both atomically);
/// returns the two file names. The study report's figures.
pub fn save_figure(fig: &impl Figure, dir: &Path, name: &str) -> Result<Vec<String>> {
    let mut files = Vec::new();
    for format in [PictureFormat::Png, PictureFormat::Svg] {
        let file = format!("{name}.{}", format.as_str().to_ascii_lowercase());
        write_figure(fig, &dir.join(&file), format)?;
        files.push(file);
    }
    Ok(files)
}
