//! Convergence of the MD slow push to the linear solve (issue 5): the error
//! of D_y and d against push size and stop threshold, with prestress on and
//! off, for one pile. Prints a markdown table.
//!
//!     cargo run --release --example convergence -- PILE [PUSHES] [THRESHOLDS] [SITE]
//!     cargo run --release --example convergence -- data/piles/response-frictionless-kn1e3.json 1,1e-3 1e-15,1e-21 29
//!
//! Each MD run relaxes the unpushed pile and then the pushed one to the
//! threshold; on N = 1200 piles a run takes seconds to minutes.

use std::time::Instant;

use isopile::dem::{PushParams, slow_push};
use isopile::pile::read_pile;
use isopile::response::{ResponseParams, Site, center_site, push_floor_disk};
use isopile::stiffness::{Prestress, StiffnessParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/piles/response-frictionless-kn1e3.json".into());
    let pushes: Vec<f64> = std::env::args()
        .nth(2)
        .map(|s| s.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or_else(|| vec![1.0, 1e-1, 1e-2, 1e-3]);
    let stops: Vec<f64> = std::env::args()
        .nth(3)
        .map(|s| s.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or_else(|| vec![1e-15, 1e-18, 1e-21]);
    let pile = read_pile(std::fs::File::open(&path)?)?;
    // optional 4th argument: the site (default the centre one)
    let site = std::env::args()
        .nth(4)
        .map(|s| s.parse().unwrap())
        .unwrap_or_else(|| center_site(&pile));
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
        "pile `{path}`, site {site}; D_y linear: prestress on {:.6}, off {:.6}\n",
        dy(&on),
        dy(&off)
    );
    println!(
        "| push (m0/k_n) | stop_ke | D_y MD | error D_y (on) | error d (on) | error D_y (off) | contacts changed | MD s |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for &push in &pushes {
        for &stop in &stops {
            let mut p = PushParams::for_pile(&pile, site as usize);
            p.push = push / pile.law.k_n;
            p.stop_ke = stop;
            p.max_time = 20000.0;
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
                        "| {push:.0e} | {stop:.0e} | {d_md:.6} | {:.2e} | {err_d:.2e} | {:.2e} | {} | {:.1} |",
                        (d_md - dy(&on)).abs() / dy(&on),
                        (d_md - dy(&off)).abs() / dy(&off),
                        md.opened.len() + md.closed.len(),
                        t.elapsed().as_secs_f64()
                    )
                }
                Err(e) => format!(
                    "| {push:.0e} | {stop:.0e} | failed: {e} | | | | | {:.1} |",
                    t.elapsed().as_secs_f64()
                ),
            };
            println!("{row}");
        }
    }
    Ok(())
}
