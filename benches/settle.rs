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

use isopile::form::settle;
use isopile::pile::{Dynamics, Finish, Integration, Recipe};

fn scene(dynamics: Dynamics) -> Recipe {
    Recipe {
        n: 100,
        width: 10,
        k_n: 1e5,
        dynamics,
        seed: 1,
        ..Recipe::default()
    }
}

fn run(scene: &Recipe) -> usize {
    let (what, law, params) = scene.resolve().expect("a valid bench scene");
    let pile = settle(&what, &law, &params, &mut |_| {}).expect("the bench scene settles");
    pile.pile.contacts.len()
}

fn bench_finish(c: &mut Criterion) {
    let mut g = c.benchmark_group("finish");
    g.sample_size(10);
    for (name, finish) in [
        ("dem_to_1e-15", Finish::None),
        ("newton_from_1e-9", Finish::Newton),
    ] {
        let s = Recipe {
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
        let s = Recipe {
            integrator,
            ..scene(Dynamics::Viscous)
        };
        g.bench_function(name, |b| b.iter(|| black_box(run(&s))));
    }
    g.finish();
}

criterion_group!(benches, bench_finish, bench_implicit);
criterion_main!(benches);
