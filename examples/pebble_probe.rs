//! Time the counting report (pebble game, no SVD) on the 1e5-disk lattice
//! pile of `benches/count.rs`.
//!
//! ```text
//! cargo run --release --example pebble_probe -- SIDE frictional|frictionless RMIN RMAX
//! ```
use std::time::Instant;

use isopile::count::{CountParams, NumericPolicy, count};
use isopile::law::{ContactLaw, Friction};
use isopile::pile::{Disk, ImportFormat, Origin, Pile};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let side: usize = a[0].parse().unwrap();
    let friction = if a[1] == "frictional" {
        Friction::Frictional
    } else {
        Friction::Frictionless
    };
    let radii: (f64, f64) = (a[2].parse().unwrap(), a[3].parse().unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let width = side as u32;
    let mut mobile = Vec::new();
    for r in 0..side {
        for c in 0..side {
            let x = c as f64 + if r % 2 == 1 { 0.5 } else { 0.0 };
            let y = 0.78 + r as f64 * 0.724;
            let radius = rng.random_range(radii.0..radii.1);
            let jx = rng.random_range(-0.01..0.01);
            let jy = rng.random_range(-0.01..0.01);
            mobile.push(Disk {
                x: (x + jx).rem_euclid(width as f64),
                y: y + jy,
                radius,
                mass: 4.0 * radius * radius,
            });
        }
    }
    let law = match friction {
        Friction::Frictionless => ContactLaw::frictionless(1e3),
        Friction::Frictional => ContactLaw::frictional(1e3),
    };
    let pile = Pile {
        width: width as f64,
        floor: (0..width)
            .map(|k| Disk {
                x: k as f64 + 0.5,
                y: 0.0,
                radius: 0.5,
                mass: 1.0,
            })
            .collect(),
        mobile,
        contacts: Vec::new(),
        law,
        origin: Origin::Imported {
            format: ImportFormat::Csv,
            source: Some("built".into()),
            warnings: Vec::new(),
        },
        isopile_version: "probe".into(),
    };
    for clusters in [false, true] {
        let t = Instant::now();
        let r = count(
            &pile,
            &CountParams {
                numeric: NumericPolicy::Never,
                clusters,
                ..Default::default()
            },
        )
        .unwrap();
        println!(
            "clusters {clusters}: {:.2} s; N = {}, z = {:.3}, rank {}, N_f {}, N_s {}, clusters {}, largest {}",
            t.elapsed().as_secs_f64(),
            r.coordination.n,
            r.coordination.z,
            r.rigidity.rank,
            r.rigidity.floppy_modes,
            r.rigidity.self_stress_states,
            r.clusters.count(),
            r.clusters.largest()
        );
    }
}
