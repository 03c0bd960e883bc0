//! DEM step throughput in particle-steps per second.
//!
//! Each case settles a scene for 20 time units from its random start (the
//! disks land and form a pile with its contact network), then times 200
//! more steps from a copy of that state. Throughput = N x steps / time.
//! Also: the broad phase, cell list against brute force, on the same pile;
//! the random start alone (`initial_disks`); and a whole settle, start
//! included, of the peer benchmark's scene (N = 400, k_n = 1e4,
//! frictionless, seed 1), whose throughput is N x steps over the whole
//! time, the figure `benches/peer/run.sh` compares with LAMMPS.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use isopile::dem::{Integrator, Newtonian, System, floor_disks, initial_disks, settle};
use isopile::geometry::{CellList, brute_force_pairs};
use isopile::law::{Friction, FrictionModel, Frictional, Frictionless};
use isopile::pile::Recipe;

const STEPS: u64 = 200;

fn landed<F: FrictionModel>(scene: &Recipe) -> System<F> {
    let mobile = initial_disks(&scene.scene());
    let mut sys = System::<F>::new(
        scene.width as f64,
        &mobile,
        &floor_disks(scene.width),
        scene.contact_law(),
        0.1,
    );
    let dt = scene.time_step();
    for _ in 0..(20.0 / dt) as usize {
        Newtonian.step(&mut sys, dt);
    }
    sys
}

fn bench_case<F: FrictionModel>(c: &mut Criterion, scene: &Recipe) {
    let sys = landed::<F>(scene);
    let dt = scene.time_step();
    let name = format!(
        "dem_step/N{}_kn{:e}_{}",
        scene.n,
        scene.k_n,
        if F::FRICTION == Friction::Frictional {
            "frictional"
        } else {
            "frictionless"
        }
    );
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(STEPS * scene.n as u64));
    g.sample_size(20);
    g.bench_function("newtonian", |b| {
        b.iter_batched_ref(
            || sys.clone(),
            |s| {
                for _ in 0..STEPS {
                    Newtonian.step(s, dt);
                }
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn dem_step(c: &mut Criterion) {
    for (n, width) in [(400, 20), (1200, 60)] {
        for k_n in [1e4, 1e6] {
            let scene = Recipe {
                n,
                width,
                k_n,
                ..Recipe::default()
            };
            bench_case::<Frictionless>(c, &scene);
            let scene = Recipe {
                friction: Friction::Frictional,
                ..scene
            };
            bench_case::<Frictional>(c, &scene);
        }
    }
}

fn broad_phase(c: &mut Criterion) {
    let scene = Recipe {
        n: 1200,
        width: 60,
        ..Recipe::default()
    };
    let sys = landed::<Frictionless>(&scene);
    let mut g = c.benchmark_group("broad_phase/N1200");
    g.sample_size(20);
    let mut cells = CellList::new();
    let mut out = Vec::new();
    g.bench_function("cell_list", |b| {
        b.iter(|| {
            cells.pairs(&sys.pos, &sys.radius, 60.0, 0.1, 1200, &mut out);
            black_box(out.len())
        })
    });
    g.bench_function("brute_force", |b| {
        b.iter(|| black_box(brute_force_pairs(&sys.pos, &sys.radius, 60.0, 0.1, 1200).len()))
    });
    g.finish();
}

fn random_start(c: &mut Criterion) {
    let mut g = c.benchmark_group("random_start");
    g.sample_size(20);
    for (n, width) in [(400, 20), (1200, 60)] {
        let scene = Recipe {
            n,
            width,
            ..Recipe::default()
        };
        g.bench_function(format!("N{n}"), |b| {
            b.iter(|| black_box(initial_disks(&scene.scene()).len()))
        });
    }
    g.finish();
}

fn whole_settle(c: &mut Criterion) {
    let scene = Recipe::default();
    assert_eq!((scene.n, scene.k_n), (400, 1e4));
    let (what, law, params) = scene.resolve().unwrap();
    let steps = |pile: isopile::pile::Pile| pile.run().unwrap().steps;
    let settled = || settle(&what, &law, &params, &mut |_| {}).unwrap().pile;
    let n_steps = steps(settled());
    let mut g = c.benchmark_group("whole_settle/N400_kn1e4_frictionless");
    g.throughput(Throughput::Elements(n_steps * scene.n as u64));
    g.sample_size(10);
    g.bench_function("newtonian_random_start", |b| {
        b.iter(|| black_box(steps(settled())))
    });
    g.finish();
}

criterion_group!(benches, dem_step, broad_phase, random_start, whole_settle);
criterion_main!(benches);
