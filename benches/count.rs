//! The counting report on a pile of about 1e5 disks, both frictions (issue
//! 14: "the pebble game on 1e5 disks in seconds", under 5 s per friction).
//!
//! The pile is built, not settled: a jittered, vertically squeezed
//! triangular packing of 316 rows of 316 disks on the floor of a strip of
//! width 316. Horizontal spacing 1, row spacing 0.724, so every disk
//! overlaps its two lower and two upper neighbours (centre distance 0.88)
//! and rests on them, the first row on two floor disks each; the radius
//! range then sets how many horizontal neighbours touch: radii in
//! [0.45, 0.5] give none (z close to 4, frictionless near isostatic), radii
//! in [0.47, 0.52] give about a third (z near 4.6, hyperstatic). Positions
//! are jittered by 0.01 so the geometry is generic. The numerical rank is
//! off (`NumericPolicy::Never`): this times the network, the rattlers, the
//! pebble game and the rigid-cluster decomposition.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use isopile::count::{CountParams, NumericPolicy, Tangential, count};
use isopile::law::{ContactLaw, Friction};
use isopile::pile::{Disk, ImportFormat, Origin, Pile};

fn lattice_pile(side: usize, radii: (f64, f64), friction: Friction) -> Pile {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let width = side as u32;
    let mut mobile = Vec::with_capacity(side * side);
    for r in 0..side {
        for c in 0..side {
            let x = c as f64 + if r % 2 == 1 { 0.5 } else { 0.0 };
            let y = 0.78 + r as f64 * 0.724;
            let radius = rng.random_range(radii.0..radii.1);
            let jx = rng.random_range(-0.01..0.01);
            let jy = rng.random_range(-0.01..0.01);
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
        origin: Origin::Imported {
            format: ImportFormat::Csv,
            source: Some("built".into()),
            warnings: Vec::new(),
        },
        mobile,
        contacts: Vec::new(),
        law,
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
        clusters: true,
    };
    for (name, radii, friction) in [
        ("frictionless_z4", (0.45, 0.5), Friction::Frictionless),
        ("frictionless_z4.6", (0.47, 0.52), Friction::Frictionless),
        ("frictional_z4", (0.45, 0.5), Friction::Frictional),
        ("frictional_z4.6", (0.47, 0.52), Friction::Frictional),
        // sparser networks: rattlers, floppy regions, many clusters
        ("frictionless_z3.95", (0.44, 0.48), Friction::Frictionless),
        ("frictional_z3.95", (0.44, 0.48), Friction::Frictional),
    ] {
        let pile = lattice_pile(316, radii, friction);
        run_case(&mut g, name, &pile, params);
    }
    g.finish();
}

fn run_case(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    pile: &Pile,
    params: CountParams,
) {
    {
        let t = std::time::Instant::now();
        let _ = count(
            pile,
            &CountParams {
                clusters: false,
                ..params
            },
        );
        eprintln!("{name}: rank only: {:.2} s", t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        let r = count(pile, &params).unwrap();
        eprintln!(
            "{name}: first count with clusters {:.2} s",
            t.elapsed().as_secs_f64()
        );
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
        g.bench_function(format!("{name}_rank"), |b| {
            b.iter(|| {
                count(
                    pile,
                    &CountParams {
                        clusters: false,
                        ..params
                    },
                )
                .unwrap()
            })
        });
        g.bench_function(format!("{name}_rank_and_clusters"), |b| {
            b.iter(|| count(pile, &params).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
