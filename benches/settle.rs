//! Whole settles with and without the speed-ups of issue 12, side by side
//! in one run (the ratios are what to read; this machine is noisy):
//!
//! - `finish`: a Newtonian frictionless scene (N = 100, L = 10,
//!   k_n = 1e5) to KE < 1e-15 by the DEM alone against the DEM to 1e-9
//!   and the quasi-static finish (`Finish::Newton`, the default).
//! - `implicit`: a viscous frictionless scene (N = 100, L = 10,
//!   k_n = 1e5) by explicit steps at 0.08 gamma/k_n against the implicit
//!   backward-Euler step (the default for frictionless viscous scenes).
//!
//! `cargo bench --bench settle`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use isopile::dem::StopRule;
use isopile::form::settle;
use isopile::pile::{Dynamics, Finish, Integration, Scene};

fn scene(dynamics: Dynamics) -> Scene {
    Scene {
        n: 100,
        width: 10,
        k_n: 1e5,
        dynamics,
        seed: 1,
        ..Scene::default()
    }
}

fn run(scene: &Scene) -> usize {
    let pile = settle(scene, &StopRule::default(), &mut |_| {}).expect("the bench scene settles");
    pile.pile.contacts.len()
}

fn bench_finish(c: &mut Criterion) {
    let mut g = c.benchmark_group("finish");
    g.sample_size(10);
    for (name, finish) in [
        ("dem_to_1e-15", Finish::None),
        ("newton_from_1e-9", Finish::Newton),
    ] {
        let s = Scene {
            finish,
            ..scene(Dynamics::Newtonian)
        };
        g.bench_function(name, |b| b.iter(|| black_box(run(&s))));
    }
    g.finish();
}

fn bench_implicit(c: &mut Criterion) {
    let mut g = c.benchmark_group("implicit");
    g.sample_size(10);
    for (name, integrator) in [
        ("explicit", Integration::Explicit),
        ("implicit", Integration::Implicit),
    ] {
        let s = Scene {
            integrator,
            ..scene(Dynamics::Viscous)
        };
        g.bench_function(name, |b| b.iter(|| black_box(run(&s))));
    }
    g.finish();
}

criterion_group!(benches, bench_finish, bench_implicit);
criterion_main!(benches);
