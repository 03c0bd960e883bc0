//! The report of `isopile tradeoff`: its table and its accuracy-against-time
//! plot.

use std::io::Write;
use std::path::Path;

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;
use plotters::prelude::*;

use super::{encode_png, register_font, write_atomic};
use crate::math::Real;
use crate::pile::{Finish, Pile};
use crate::response::{SettleRow, TradeoffRow};

/// The table of `isopile tradeoff`: one line per row of
/// [`crate::response::tradeoff`] for the push of floor disk `site` of the
/// pile at `path`; an error that is not a number reads `n/a`.
pub fn tradeoff_table(
    w: &mut impl Write,
    path: &Path,
    site: u32,
    rows: &[TradeoffRow],
) -> Result<()> {
    writeln!(
        w,
        "pile    {}  (site {site}, errors against the refined direct solve)",
        path.display()
    )?;
    writeln!(
        w,
        "{:<14} {:<42} {:>12} {:>12} {:>12}",
        "method", "knob", "error d", "error D_y", "seconds"
    )?;
    let sci = |v: f64| {
        if v.is_finite() {
            format!("{v:.2e}")
        } else {
            "n/a".to_string()
        }
    };
    for r in rows {
        writeln!(
            w,
            "{:<14} {:<42} {:>12} {:>12} {:>12.4}",
            r.method,
            r.knob,
            sci(r.error_d),
            sci(r.error_d_y),
            r.seconds
        )?;
    }
    Ok(())
}

/// The header of `isopile tradeoff --settle`.
pub fn tradeoff_settle_header(w: &mut impl Write, pile: &Pile) -> Result<()> {
    writeln!(
        w,
        "\nsettling {} from scratch (seed {}): the DEM alone to each stop_ke, then the finish; \
         D_y of the centre push on each pile, and its difference from the last row above",
        pile.procedure(),
        pile.seed()
    )?;
    writeln!(
        w,
        "{:<22} {:>8} {:>8} {:>14} {:>10} {:>12} {:>10}",
        "settle", "contacts", "z", "D_y centre", "rel. diff", "sim. time", "seconds"
    )?;
    Ok(())
}

/// One row of `isopile tradeoff --settle`; `previous` is the $D_y$ of
/// the row before it (the difference column).
pub fn tradeoff_settle_row(
    w: &mut impl Write,
    r: &SettleRow,
    previous: Option<Real>,
) -> Result<()> {
    let how = match r.finish {
        Finish::None => format!("DEM to KE < {:.0e}", r.stop_ke),
        Finish::Newton => format!("finish from {:.0e}", r.stop_ke),
    };
    let d_y = r
        .d_y_center
        .map_or("failed".to_string(), |d| format!("{d:.9}"));
    let diff = match (r.d_y_center, previous) {
        (Some(d), Some(p)) if p != 0.0 => format!("{:.1e}", ((d - p) / p).abs()),
        _ => "-".to_string(),
    };
    writeln!(
        w,
        "{how:<22} {:>8} {:>8.4} {d_y:>14} {diff:>10} {:>12.1} {:>10.2}",
        r.contacts, r.z, r.sim_time, r.seconds
    )?;
    Ok(())
}

/// Before any work: the plot `png` of `isopile tradeoff --plot` must be a
/// `.png` name in a directory that exists, and a path [`super::check_output_path`]
/// accepts (not a directory, nor a file the command reads).
pub fn check_plot_path(png: &Path) -> Result<()> {
    let (flag, path) = ("--plot", png.to_path_buf());
    if png.extension().and_then(|e| e.to_str()) != Some("png") {
        return Err(WriteError::NotPng { flag, path });
    }
    let dir = png
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        let dir = dir.to_path_buf();
        return Err(WriteError::FlagNoDirectory { flag, path, dir });
    }
    super::check_output_path(png)
}

/// Draw the rows of [`crate::response::tradeoff`] as a log-log PNG at
/// `png`: wall time (s) against the relative L2 error of d, one series per
/// method (direct, CG, MD); errors below 1e-16 are drawn at 1e-16. `name`
/// (the pile's file name) goes into the caption.
pub fn plot_tradeoff(png: &Path, name: &str, rows: &[TradeoffRow]) -> Result<()> {
    register_font()?;
    let floor = 1e-16;
    let pts: Vec<(&str, f64, f64)> = rows
        .iter()
        .filter(|r| r.error_d.is_finite())
        .map(|r| (r.method, r.seconds.max(1e-6), r.error_d.max(floor)))
        .collect();
    let (t0, t1) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    // drawn into a buffer, then written as any output (a failed write is
    // an I/O error naming the file, not a backend's)
    let (w, h) = (900u32, 600u32);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("accuracy against time: {name}"), ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (t0 / 3.0..t1 * 3.0).log_scale(),
                (floor / 2.0..2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc("relative L2 error of d (1e-16: exact)")
            .label_style(("sans-serif", 15))
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let colors = [("direct", BLUE), ("CG", RED), ("MD", GREEN)];
        for (prefix, color) in colors {
            let series: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.0.contains(prefix))
                .map(|p| (p.1, p.2))
                .collect();
            if series.is_empty() {
                continue;
            }
            chart
                .draw_series(
                    series
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 6, color.filled())),
                )?
                .label(prefix)
                .legend(move |(x, y)| Circle::new((x, y), 6, color.filled()));
            chart.draw_series(LineSeries::new(series, color))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()?;
        root.present()?;
    }
    let bytes = encode_png(&rgb, w, h)?;
    write_atomic(png, |out| Ok(out.write_all(&bytes)?))
}
