//! The counting report on a pile of about 1e5 disks (issue 4: "the pebble
//! game on a 1e5-disk pile runs in seconds").
//!
//! The pile is built, not settled: a jittered triangular packing of 316
//! rows of 316 polydisperse disks (radii uniform in [0.45, 0.5] sigma0) on
//! the floor of a strip of width 300, contacts from the overlaps. The
//! lattice constant sets the coordination: 0.95 gives z near 3 (close to
//! the rigidity transition, many clusters), 0.92 gives z near 5 (mostly
//! redundant contacts). The numerical rank is off (`NumericPolicy::Never`).

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use isopile::count::{CountParams, NumericPolicy, Tangential, count};
use isopile::law::{ContactLaw, Friction};
use isopile::pile::{Disk, Pile, RunInfo, Scene};

fn lattice_pile(columns: usize, rows: usize, width: u32, shrink: f64, friction: Friction) -> Pile {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let a = width as f64 / columns as f64 * shrink;
    let mut mobile = Vec::with_capacity(columns * rows);
    for r in 0..rows {
        for c in 0..columns {
            let x = (c as f64 + if r % 2 == 1 { 0.5 } else { 0.0 }) * width as f64 / columns as f64;
            let y = 0.85 + r as f64 * a * 0.866;
            let radius = rng.random_range(0.45..0.5);
            let jx = rng.random_range(-0.02..0.02);
            let jy = rng.random_range(-0.02..0.02);
            let x = (x + jx).rem_euclid(width as f64);
            mobile.push(Disk {
                x,
                y: y + jy,
                radius,
                mass: 4.0 * radius * radius,
            });
        }
    }
    let k_n = 1e3;
    let law = match friction {
        Friction::Frictionless => ContactLaw::frictionless(k_n),
        Friction::Frictional => ContactLaw::frictional(k_n),
    };
    Pile {
        width: width as f64,
        floor: (0..width)
            .map(|k| Disk {
                x: k as f64 + 0.5,
                y: 0.0,
                radius: 0.5,
                mass: 1.0,
            })
            .collect(),
        scene: Scene {
            n: mobile.len(),
            width,
            k_n,
            friction,
            ..Scene::default()
        },
        mobile,
        contacts: Vec::new(),
        law,
        run: RunInfo {
            steps: 0,
            time: 0.0,
            dt: 0.0,
            max_kinetic_energy: 0.0,
            stop_rule: "built".into(),
        },
        isopile_version: "bench".into(),
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("count_1e5");
    g.sample_size(10);
    let params = CountParams {
        numeric: NumericPolicy::Never,
        tangential: Tangential::Auto,
        remove_rattlers: true,
    };
    for (name, shrink, friction) in [
        ("frictionless_z_low", 1.0, Friction::Frictionless),
        ("frictionless_z_high", 0.97, Friction::Frictionless),
        ("frictional_z_low", 1.0, Friction::Frictional),
    ] {
        let pile = lattice_pile(316, 316, 300, shrink, friction);
        let r = count(&pile, &params).unwrap();
        eprintln!(
            "{name}: N = {}, z = {:.3}, rattlers = {}, N_dof = {}, N_con = {}, pebble rank = {}, N_f = {}, N_s = {}, clusters = {}, largest = {}",
            r.coordination.n,
            r.coordination.z,
            r.coordination.rattlers.len(),
            r.rigidity.n_dof,
            r.rigidity.n_con,
            r.rigidity.rank,
            r.rigidity.floppy_modes,
            r.rigidity.self_stress_states,
            r.clusters.count(),
            r.clusters.largest()
        );
        g.bench_function(name, |b| b.iter(|| count(&pile, &params).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
