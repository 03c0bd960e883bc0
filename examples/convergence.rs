//! Convergence of the MD slow push to the linear solve (issue 5): the error
//! of D_y and d against push size and stop threshold, with prestress on and
//! off, for one pile. Prints a markdown table.
//!
//!     cargo run --release --example convergence -- PILE [--pushes 1,1e-3] [--stops 1e-15,1e-21] [--site K]
//!         [--reference relaxed|twin] [--ramp-shape linear|smooth] [--ramp T] [--stop-dx 1e-6,...] [--absolute]
//!
//! `--stops` are kinetic-energy thresholds (m0 g sigma0) of both
//! relaxations; with `--stop-dx` the relaxation after the push stops on the
//! largest change of d per check instead, one row per value (the relaxation
//! before the push then uses the first `--stops` value). Each MD run takes
//! seconds to minutes on N = 1200 piles.

use std::time::Instant;

use clap::Parser;
use isopile::dem::{PushParams, RampShape, Reference, slow_push};
use isopile::pile::{ImportOptions, load};
use isopile::response::{ResponseParams, Site, center_site, push_floor_disk};
use isopile::stiffness::{Prestress, StiffnessParams};

fn list(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|e| format!("{v}: {e}")))
        .collect()
}

#[derive(Parser)]
struct Args {
    /// Pile file.
    #[arg(default_value = "data/piles/response-frictionless-kn1e3.json")]
    pile: String,
    /// Pushes in m0/k_n.
    #[arg(long, value_parser = list, default_value = "1,1e-1,1e-2,1e-3")]
    pushes: std::vec::Vec<f64>,
    /// Kinetic-energy thresholds.
    #[arg(long, value_parser = list, default_value = "1e-15,1e-18,1e-21")]
    stops: std::vec::Vec<f64>,
    /// Displacement thresholds for the relaxation after the push.
    #[arg(long, value_parser = list)]
    stop_dx: Option<std::vec::Vec<f64>>,
    /// Push site [default: the centre one].
    #[arg(long)]
    site: Option<u32>,
    /// `relaxed` or `twin`.
    #[arg(long, default_value = "relaxed")]
    reference: String,
    /// `linear` or `smooth`.
    #[arg(long, default_value = "linear")]
    ramp_shape: String,
    /// Duration of the push.
    #[arg(long, default_value_t = 5.0)]
    ramp: f64,
    /// Absolute coordinates instead of the anchored frame.
    #[arg(long)]
    absolute: bool,
    /// Guard on each relaxation's simulated time.
    #[arg(long, default_value_t = 20000.0)]
    max_time: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    let pile = load(std::path::Path::new(&a.pile), &ImportOptions::default())?.pile;
    let site = a.site.unwrap_or_else(|| center_site(&pile));
    let reference = match a.reference.as_str() {
        "relaxed" => Reference::Relaxed,
        "twin" => Reference::Twin,
        r => return Err(format!("--reference {r}: expected relaxed or twin").into()),
    };
    let shape = match a.ramp_shape.as_str() {
        "linear" => RampShape::Linear,
        "smooth" => RampShape::Smooth,
        r => return Err(format!("--ramp-shape {r}: expected linear or smooth").into()),
    };
    let linear = |prestress| -> Result<Vec<[f64; 3]>, Box<dyn std::error::Error>> {
        let p = ResponseParams {
            stiffness: StiffnessParams {
                prestress,
                ..Default::default()
            },
            site: Site::Index(site),
            ..Default::default()
        };
        Ok(push_floor_disk(&pile, &p)?.d.remove(0))
    };
    let on = linear(Prestress::On)?;
    let off = linear(Prestress::Off)?;
    let dy = |d: &[[f64; 3]]| d.iter().map(|v| v[1].abs()).sum::<f64>();
    println!(
        "pile `{}`, site {site}; {} ramp of {} time units, reference {}{}; D_y linear: prestress on {:.6}, off {:.6}\n",
        a.pile,
        shape.as_str(),
        a.ramp,
        reference.as_str(),
        if a.absolute {
            ", absolute coordinates"
        } else {
            ""
        },
        dy(&on),
        dy(&off)
    );
    println!(
        "| push (m0/k_n) | stop rule | D_y MD | error D_y (on) | error d (on) | error D_y (off) | contacts changed | MD s |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    // (stop_ke, stop_dx) per row
    let rules: Vec<(f64, Option<f64>)> = match &a.stop_dx {
        Some(dx) => dx.iter().map(|&t| (a.stops[0], Some(t))).collect(),
        None => a.stops.iter().map(|&s| (s, None)).collect(),
    };
    for &push in &a.pushes {
        for &(stop, stop_dx) in &rules {
            let mut p = PushParams::for_pile(&pile, site as usize);
            p.push = push / pile.law.k_n;
            p.stop_ke = stop;
            p.stop_dx = stop_dx;
            p.reference = reference;
            p.ramp_shape = shape;
            p.ramp = a.ramp;
            p.anchored = !a.absolute;
            p.max_time = a.max_time;
            let rule = match stop_dx {
                Some(t) => format!("dx {t:.0e}"),
                None => format!("KE {stop:.0e}"),
            };
            let t = Instant::now();
            let row = match slow_push(&pile, &p) {
                Ok(md) => {
                    let d_md = md.d_y_sum();
                    let err_d = {
                        let (mut n, mut m) = (0.0, 0.0);
                        for (a, b) in md.d.iter().zip(&on) {
                            n += (a.x - b[0]).powi(2) + (a.y - b[1]).powi(2);
                            m += b[0] * b[0] + b[1] * b[1];
                        }
                        (n / m).sqrt()
                    };
                    format!(
                        "| {push:.0e} | {rule} | {d_md:.6} | {:.2e} | {err_d:.2e} | {:.2e} | {} | {:.1} |",
                        (d_md - dy(&on)).abs() / dy(&on),
                        (d_md - dy(&off)).abs() / dy(&off),
                        md.opened.len() + md.closed.len(),
                        t.elapsed().as_secs_f64()
                    )
                }
                Err(e) => format!(
                    "| {push:.0e} | {rule} | failed: {e} | | | | | {:.1} |",
                    t.elapsed().as_secs_f64()
                ),
            };
            println!("{row}");
        }
    }
    Ok(())
}
