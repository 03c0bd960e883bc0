//! Diagnostic: the MD slow push, check by check (docs/convergence.md, the
//! round-off floor).
//!
//!     cargo run --release --example push_trace -- PILE --site 29 --push 1e-3 --pre 60 --post 60 [--every 2] [--absolute]
//!
//! Relaxes the unpushed pile for `--pre` time units, pushes by `--push`
//! m0/k_n at constant velocity over 5 time units, relaxes for `--post`,
//! printing every `--every` time units: the largest per-disk kinetic energy
//! (m0 g sigma0), the largest displacement of any disk over the interval
//! divided by the push, and after the push D_y(MD) and its relative error
//! against the linear solve (prestress on).

use clap::Parser;
use isopile::dem::{Integrator, Newtonian, System};
use isopile::law::{Friction, FrictionModel, Frictional, Frictionless};
use isopile::math::Vec2;
use isopile::pile::{Pile, read_pile};
use isopile::response::{ResponseParams, Site, push_floor_disk};

#[derive(Parser)]
struct Args {
    /// Pile file (Newtonian).
    pile: String,
    /// Push site (floor disk index).
    #[arg(long)]
    site: u32,
    /// Push in m0/k_n.
    #[arg(long, default_value_t = 1e-3)]
    push: f64,
    /// Relaxation before the push (time units).
    #[arg(long, default_value_t = 60.0)]
    pre: f64,
    /// Relaxation after the push (time units).
    #[arg(long, default_value_t = 60.0)]
    post: f64,
    /// Print interval (time units).
    #[arg(long, default_value_t = 2.0)]
    every: f64,
    /// Integrate absolute coordinates (the round-off floor).
    #[arg(long)]
    absolute: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    let pile = read_pile(std::fs::File::open(&a.pile)?)?;
    if a.site as usize >= pile.floor.len() || a.every.is_nan() || a.every <= 0.0 {
        return Err("--site must be a floor disk index and --every positive".into());
    }
    let lin = push_floor_disk(
        &pile,
        &ResponseParams {
            site: Site::Index(a.site),
            ..Default::default()
        },
    )?;
    println!("# D_y linear {}", lin.d_y[0]);
    match pile.law.friction {
        Friction::Frictionless => trace::<Frictionless>(&pile, &a, lin.d_y[0]),
        Friction::Frictional => trace::<Frictional>(&pile, &a, lin.d_y[0]),
    }
    Ok(())
}

fn trace<F: FrictionModel>(pile: &Pile, a: &Args, dy_lin: f64) {
    let mut sys = System::<F>::from_pile(pile, pile.law, 0.1);
    if !a.absolute {
        sys.anchor();
    }
    let n = sys.n_mobile;
    let dt = pile.run().map_or(1e-3, |r| r.dt);
    let push = a.push / pile.law.k_n;
    let here = |sys: &System<F>| match sys.displacements() {
        Some(u) => u.to_vec(),
        None => sys.pos.clone(),
    };
    let steps = ((a.every / dt).round() as u64).max(1);
    let max_ke = |sys: &System<F>| {
        (0..n)
            .map(|i| Newtonian.kinetic_energy(sys, i))
            .fold(0.0, f64::max)
    };
    let max_dx = |x: &[Vec2], y: &[Vec2]| {
        x[..n]
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max)
    };
    println!("# phase time max_KE max_dx/push [D_y error]");
    let mut last = here(&sys);
    let mut t = 0.0;
    while t < a.pre {
        for _ in 0..steps {
            Newtonian.step(&mut sys, dt);
        }
        t += a.every;
        let now = here(&sys);
        println!(
            "pre {t:.1} {:.3e} {:.3e}",
            max_ke(&sys),
            max_dx(&now, &last) / push
        );
        last = now;
    }
    let reference = here(&sys);
    let k = n + a.site as usize;
    let start = reference[k];
    let ramp_steps = (5.0 / dt).ceil() as u64;
    sys.floor_vel[a.site as usize] = Vec2::new(0.0, push / (ramp_steps as f64 * dt));
    for s in 1..=ramp_steps {
        let at = start + Vec2::new(0.0, push * (s as f64 / ramp_steps as f64));
        if !sys.set_displacement(k, at) {
            sys.pos[k] = at;
        }
        Newtonian.step(&mut sys, dt);
    }
    sys.floor_vel[a.site as usize] = Vec2::zeros();
    let mut t = 0.0;
    let mut last = here(&sys);
    while t < a.post {
        for _ in 0..steps {
            Newtonian.step(&mut sys, dt);
        }
        t += a.every;
        let now = here(&sys);
        let dy: f64 = (0..n)
            .map(|i| ((now[i].y - reference[i].y) / push).abs())
            .sum();
        println!(
            "post {t:.1} {:.3e} {:.3e} {dy:.6} {:.3e}",
            max_ke(&sys),
            max_dx(&now, &last) / push,
            (dy - dy_lin).abs() / dy_lin
        );
        last = now;
    }
}
