//! Protocol variants against the paper's z at k_n = 1e3 and 1e6 (issue 15,
//! item 3): which choice the paper leaves open moves the coordination of a
//! soft pile (k_n = 1e3) towards the paper's 4.86 / 3.75 while keeping the
//! stiff one (k_n = 1e6) near 3.98 / 3.12?
//!
//!     cargo run --release --example protocol_variants -- [--seeds 10] [--seeds-stiff 5]
//!         [--n 400] [--width 20] [--only NAME,NAME] [--checks]
//!
//! Every pile is Newtonian from the random start (the procedure of the
//! paper's response piles, whose z = 4.86, 3.98, 3.75, 3.12 these are
//! compared with) unless the variant says otherwise, settled with the
//! library's default finish (DEM to a kinetic energy of 1e-9, then Newton
//! on the static equilibrium of the frozen network). Variants that are
//! pure counting are computed on the baseline piles; variants of the
//! physics are emulated through the library API without touching `src/`:
//!
//! - a scene with other parameters ([`Recipe`] overrides of k_n, gamma,
//!   dt, init, finish);
//! - a change of the load per stiffness ("m0 -> c m0"): in units of sigma0,
//!   m0 and g, a linear spring-dashpot pile depends on k_n only through
//!   k_n / (m0 g / sigma0); multiplying every mass by c at fixed k_n and
//!   gamma is the same system as k_n / c and gamma / c at the paper's
//!   masses (forces and masses scaled together; checked to the last bit
//!   for c = 4 by `--checks`);
//! - masses in proportion to d^3, a taller (looser) random start, a floor
//!   of smaller disks: the mobile disks or the floor built here and handed
//!   to [`System::new`], then the same DEM + finish loop as
//!   `isopile::form::settle` (checked to the last bit against it on the
//!   baseline by `--checks`).
//!
//! Prints one line per pile to stderr and the markdown table to stdout.

use std::collections::BTreeMap;
use std::time::Instant;

use clap::Parser;
use isopile::count::coordination;
use isopile::dem::{
    Newtonian, SKIN, SettleError, StopRule, System, floor_disks, freeze, initial_disks,
    settle_system_from,
};
use isopile::form::{FinishParams, newton};
use isopile::law::{Friction, FrictionModel, Frictional, Frictionless};
use isopile::math::{Real, min_image};
use isopile::network::{Body, ContactNetwork, RattlerRule};
use isopile::pile::{Disk, Finish, Init, Origin, Pile, Recipe, RunInfo};

#[derive(Parser)]
struct Args {
    /// Seeds (1..=S) per variant at k_n = 1e3.
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Seeds (1..=S) per variant at k_n = 1e6.
    #[arg(long, default_value_t = 5)]
    seeds_stiff: u64,
    /// Mobile disks N.
    #[arg(long, default_value_t = 400)]
    n: usize,
    /// Strip width L.
    #[arg(long, default_value_t = 20)]
    width: u32,
    /// Run only these physics variants (comma-separated names, see the
    /// table; `baseline` also gives the counting rows).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Run the two bitwise checks of the emulations first.
    #[arg(long)]
    checks: bool,
}

/// How a physics variant makes its pile.
#[derive(Clone, Copy)]
struct Setup {
    /// Masses `mass_scale * d^mass_exponent` (paper: 1 * d^2).
    mass_scale: Real,
    mass_exponent: Real,
    /// Random start stretched in height about y = 1: area fraction 0.6 /
    /// `stretch`.
    stretch: Real,
    /// Diameter of the floor disks (centres stay at spacing sigma0).
    floor_diameter: Real,
}

const PAPER: Setup = Setup {
    mass_scale: 1.0,
    mass_exponent: 2.0,
    stretch: 1.0,
    floor_diameter: 1.0,
};

/// One physics variant: a scene edit at nominal stiffness `k`, and the
/// disks.
struct Variant {
    name: &'static str,
    what: &'static str,
    scene: fn(&mut Recipe, Real),
    setup: Setup,
    /// Also run at k_n = 1e6.
    stiff: bool,
}

/// Load per stiffness times c, damping in absolute units: k_n / c,
/// gamma = 2 sqrt(k_n) / c (= masses c d^2 at the nominal k_n, gamma).
fn load_scale(s: &mut Recipe, k: Real, c: Real) {
    s.k_n = k / c;
    let g = 2.0 * k.sqrt() / c;
    s.gamma_n = Some(g);
    if s.friction == Friction::Frictional {
        s.gamma_t = Some(g);
    }
}

fn variants() -> Vec<Variant> {
    fn nothing(_: &mut Recipe, _: Real) {}
    vec![
        Variant {
            name: "baseline",
            what: "PHYSICS.md: m = m0 d^2, gamma = 2 sqrt(k_n), random start at 0.6, finish",
            scene: nothing,
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "dem-only",
            what: "no finish: DEM alone to KE < 1e-15 at 8 checks 0.5 apart",
            scene: |s, _| s.finish = Finish::None,
            setup: PAPER,
            stiff: false,
        },
        Variant {
            name: "dt/2",
            what: "time step halved",
            scene: |s, _| s.dt = Some(0.5 * s.time_step()),
            setup: PAPER,
            stiff: false,
        },
        Variant {
            name: "tall-start",
            what: "random start at area fraction 0.3 (twice as tall)",
            scene: nothing,
            setup: Setup {
                stretch: 2.0,
                ..PAPER
            },
            stiff: true,
        },
        Variant {
            name: "lattice",
            what: "triangular-lattice start (Table 1, row 1)",
            scene: |s, _| s.init = Init::Lattice,
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "floor-0.9",
            what: "floor disks of diameter 0.9 at spacing sigma0 (gaps of 0.1)",
            scene: nothing,
            setup: Setup {
                floor_diameter: 0.9,
                ..PAPER
            },
            stiff: false,
        },
        Variant {
            name: "mass-d3",
            what: "m = m0 d^3",
            scene: nothing,
            setup: Setup {
                mass_exponent: 3.0,
                ..PAPER
            },
            stiff: true,
        },
        Variant {
            name: "damp-mred",
            what: "mass-scaled damping gamma = 2 sqrt(k_n m_red), m_red = 0.45 (one value for all pairs)",
            scene: |s, k| {
                let g = 2.0 * (0.45 * k).sqrt();
                s.gamma_n = Some(g);
                if s.friction == Friction::Frictional {
                    s.gamma_t = Some(g);
                }
            },
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "kn-per-mred",
            what: "k_n and gamma per unit reduced mass: k_n m_red, gamma m_red, m_red = 0.45",
            scene: |s, k| load_scale(s, k, 1.0 / 0.45),
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "load-x2",
            what: "load per stiffness x2 (k_n/2, gamma/2: e.g. two disk springs and two dashpots in series)",
            scene: |s, k| load_scale(s, k, 2.0),
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "load-xpi",
            what: "load per stiffness x pi (m = pi d^2: unit density, d read as a radius)",
            scene: |s, k| load_scale(s, k, std::f64::consts::PI),
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "load-x4",
            what: "load per stiffness x4 (m = (2d)^2: m0 of a disk of radius sigma0)",
            scene: |s, k| load_scale(s, k, 4.0),
            setup: PAPER,
            stiff: true,
        },
        Variant {
            name: "kn/pi",
            what: "k_n / pi with the paper's damping rule at k_n / pi (stiffness unit only)",
            scene: |s, k| s.k_n = k / std::f64::consts::PI,
            setup: PAPER,
            stiff: true,
        },
    ]
}

/// The paper's z for Newtonian random piles (Sec. 4, N = 1200, L = 60).
fn paper(f: Friction) -> (&'static str, &'static str) {
    match f {
        Friction::Frictionless => ("4.86", "3.98"),
        Friction::Frictional => ("3.75", "3.12"),
    }
}

fn fname(f: Friction) -> &'static str {
    match f {
        Friction::Frictionless => "frictionless",
        Friction::Frictional => "frictional",
    }
}

fn base_scene(args: &Args, friction: Friction, k: Real, seed: u64) -> Recipe {
    Recipe {
        n: args.n,
        width: args.width,
        k_n: k,
        friction,
        seed,
        ..Recipe::default()
    }
}

/// Settle with the library when the disks are the paper's, else with the
/// same loop on disks built here.
fn make_pile(scene: &Recipe, setup: Setup) -> Result<Pile, SettleError> {
    let rule = StopRule::default();
    let paper_disks = setup.mass_exponent == 2.0
        && setup.mass_scale == 1.0
        && setup.stretch == 1.0
        && setup.floor_diameter == 1.0;
    if paper_disks {
        let (what, law, params) = scene.resolve()?;
        return isopile::form::settle(&what, &law, &params, &mut |_| {}).map(|s| s.pile);
    }
    let (mobile, floor) = disks(scene, setup);
    settle_disks(scene, &mobile, &floor, &rule, setup.mass_scale)
}

fn disks(scene: &Recipe, setup: Setup) -> (Vec<Disk>, Vec<Disk>) {
    let mut mobile = initial_disks(&scene.scene());
    for d in &mut mobile {
        let diameter = 2.0 * d.radius;
        d.mass = setup.mass_scale * diameter.powf(setup.mass_exponent);
        if setup.mass_exponent == 2.0 {
            // bit for bit the library's d * d
            d.mass = setup.mass_scale * (diameter * diameter);
        }
        if setup.stretch != 1.0 {
            // stretching in y only moves pairs apart: still no overlap
            d.y = 1.0 + (d.y - 1.0) * setup.stretch;
        }
    }
    let mut floor = floor_disks(scene.width);
    for f in &mut floor {
        f.radius = 0.5 * setup.floor_diameter;
    }
    (mobile, floor)
}

/// `isopile::form::settle` for Newtonian scenes with the finish, on given
/// disks. Kinetic-energy thresholds and the finish tolerance are scaled by
/// `unit` (the mass unit of the disks), so a system with masses c d^2 stops
/// where the paper's would.
fn settle_disks(
    scene: &Recipe,
    mobile: &[Disk],
    floor: &[Disk],
    rule: &StopRule,
    unit: Real,
) -> Result<Pile, SettleError> {
    scene.validate()?;
    assert!(scene.finish == Finish::Newton);
    match scene.friction {
        Friction::Frictionless => run::<Frictionless>(scene, mobile, floor, rule, unit),
        Friction::Frictional => run::<Frictional>(scene, mobile, floor, rule, unit),
    }
}

fn run<F: FrictionModel>(
    scene: &Recipe,
    mobile: &[Disk],
    floor: &[Disk],
    rule: &StopRule,
    unit: Real,
) -> Result<Pile, SettleError> {
    let law = scene.contact_law();
    let dt = scene.time_step();
    let mut sys = System::<F>::new(scene.width as Real, mobile, floor, law, SKIN);
    let params = FinishParams {
        tolerance: FinishParams::default().tolerance * unit,
        ..FinishParams::default()
    };
    let stop_ke = scene.stop_ke * unit;
    let mut threshold = scene.finish_from.unwrap_or(1e-9) * unit;
    let mut steps = 0u64;
    loop {
        let stop = threshold.max(stop_ke);
        let s = settle_system_from(
            &mut sys,
            &Newtonian,
            dt,
            stop,
            scene.max_time,
            rule,
            &mut |_| {},
            steps,
        )?;
        steps = s.steps;
        let info = |ke| Origin::Settled {
            scene: scene.scene(),
            settle: scene.settle_params(),
            run: RunInfo {
                steps: s.steps,
                time: s.time,
                dt,
                max_kinetic_energy: ke,
                stop_rule: String::new(),
                finish: None,
            },
        };
        if stop <= stop_ke {
            return Ok(freeze(&sys, floor, info(s.max_kinetic_energy)));
        }
        match newton(&sys, floor, &params) {
            Ok((done, _)) => return Ok(freeze(&done, floor, info(0.0))),
            Err(_) => threshold *= 1e-2,
        }
    }
}

/// Counting figures of one pile.
#[derive(Clone, Copy, Debug, Default)]
struct Figures {
    z: Real,
    zp: Real,
    z_active: Real,
    zp_active: Real,
    z_bulk: Real,
    rattlers: Real,
    /// (z', z) counting every pair closer than the gap tolerance.
    tol: [(Real, Real); 3],
}

const TOLERANCES: [Real; 3] = [1e-3, 5e-3, 2e-2];

fn figures(pile: &Pile) -> Figures {
    let rule = RattlerRule::from(pile.law.friction);
    let net = ContactNetwork::from_pile(pile, rule).expect("a settled pile has a network");
    let c = coordination(pile, &net);
    let n = pile.mobile.len() as Real;
    // non-rattlers and their contacts
    let (mut mm, mut mf) = (0usize, 0usize);
    for k in &net.contacts {
        if net.rattler[k.i as usize] {
            continue;
        }
        match k.j {
            Body::Mobile(j) if !net.rattler[j as usize] => mm += 1,
            Body::Floor(_) => mf += 1,
            _ => {}
        }
    }
    let active = n - c.rattlers.len() as Real;
    let mut tol = [(0.0, 0.0); 3];
    for (t, &eps) in tol.iter_mut().zip(&TOLERANCES) {
        let (mm, mf) = pairs_within(pile, eps);
        *t = (2.0 * (mm + mf) as Real / n, (2 * mm + mf) as Real / n);
    }
    Figures {
        z: c.z,
        zp: c.z_prime,
        z_active: (2 * mm + mf) as Real / active,
        zp_active: 2.0 * (mm + mf) as Real / active,
        z_bulk: c.z_bulk,
        rattlers: c.rattlers.len() as Real,
        tol,
    }
}

/// Mobile-mobile and mobile-floor pairs with gap $l - R_i - R_j <$ `eps`.
fn pairs_within(pile: &Pile, eps: Real) -> (usize, usize) {
    let w = pile.width;
    let close = |a: &Disk, b: &Disk| {
        let (dx, _) = min_image(a.x - b.x, w);
        let dy = a.y - b.y;
        let reach = a.radius + b.radius + eps;
        dy.abs() < reach && dx * dx + dy * dy < reach * reach
    };
    let m = &pile.mobile;
    let mut mm = 0;
    for i in 0..m.len() {
        for j in i + 1..m.len() {
            mm += close(&m[i], &m[j]) as usize;
        }
    }
    let mf = m
        .iter()
        .map(|a| pile.floor.iter().filter(|b| close(a, b)).count())
        .sum();
    (mm, mf)
}

fn mean_se(v: &[Real]) -> String {
    let n = v.len() as Real;
    if v.is_empty() {
        return "—".into();
    }
    let mean = v.iter().sum::<Real>() / n;
    if v.len() < 2 {
        return format!("{mean:.3} (1 pile)");
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1.0);
    format!("{mean:.3} ± {:.3}", (var / n).sqrt())
}

/// The bitwise checks: the local settle loop against the library's, and
/// masses 4 d^2 against k_n / 4, gamma / 4.
fn checks(args: &Args) {
    for friction in [Friction::Frictionless, Friction::Frictional] {
        let scene = base_scene(args, friction, 1e3, 1);
        let lib = make_pile(&scene, PAPER).expect("settles");
        let (mobile, floor) = disks(&scene, PAPER);
        let ours =
            settle_disks(&scene, &mobile, &floor, &StopRule::default(), 1.0).expect("settles");
        let same = lib.mobile == ours.mobile;
        eprintln!(
            "check {}: local loop vs isopile::form::settle, k_n 1e3 seed 1: positions {}",
            fname(friction),
            if same { "identical" } else { "DIFFER" }
        );
        let mut scaled = scene.clone();
        load_scale(&mut scaled, 1e3, 4.0);
        // the same step as the heavy system's default rule at k_n = 1e3
        scaled.dt = Some(0.05 * (0.81 * 4.0 / 1e3 as Real).sqrt());
        let a = make_pile(&scaled, PAPER).expect("settles");
        let heavy = Setup {
            mass_scale: 4.0,
            ..PAPER
        };
        let (mobile, floor) = disks(&scene, heavy);
        let mut heavy_scene = scene.clone();
        heavy_scene.dt = scaled.dt;
        let b = settle_disks(&heavy_scene, &mobile, &floor, &StopRule::default(), 4.0)
            .expect("settles");
        let dmax = a
            .mobile
            .iter()
            .zip(&b.mobile)
            .map(|(p, q)| (p.x - q.x).abs().max((p.y - q.y).abs()))
            .fold(0.0, Real::max);
        eprintln!(
            "check {}: masses 4 d^2 at k_n 1e3 vs k_n 250, gamma 2 sqrt(1e3)/4: largest position \
             difference {dmax:e}, z' {:.4} vs {:.4}",
            fname(friction),
            figures(&b).zp,
            figures(&a).zp
        );
    }
}

type Key = (usize, Friction, u8);

fn main() {
    let args = Args::parse();
    if args.checks {
        checks(&args);
    }
    let all = variants();
    let chosen: Vec<usize> = (0..all.len())
        .filter(|&v| args.only.is_empty() || args.only.iter().any(|o| o == all[v].name))
        .collect();
    let mut results: BTreeMap<Key, Vec<Figures>> = BTreeMap::new();
    let start = Instant::now();
    for (stiff, k, seeds) in [(0u8, 1e3, args.seeds), (1, 1e6, args.seeds_stiff)] {
        for &v in &chosen {
            let var = &all[v];
            if stiff == 1 && !var.stiff {
                continue;
            }
            for friction in [Friction::Frictionless, Friction::Frictional] {
                for seed in 1..=seeds {
                    let mut scene = base_scene(&args, friction, k, seed);
                    (var.scene)(&mut scene, k);
                    let t = Instant::now();
                    match make_pile(&scene, var.setup) {
                        Ok(pile) => {
                            let f = figures(&pile);
                            eprintln!(
                                "{:12} {:9} k_n {k:e} seed {seed:2}: z {:.4} z' {:.4} rattlers {:3} \
                                 ({:.1} s, t = {:.0})",
                                var.name,
                                fname(friction),
                                f.z,
                                f.zp,
                                f.rattlers,
                                t.elapsed().as_secs_f64(),
                                pile.run().map_or(0.0, |r| r.time)
                            );
                            results.entry((v, friction, stiff)).or_default().push(f);
                        }
                        Err(e) => eprintln!("{} seed {seed}: {e}", var.name),
                    }
                }
            }
        }
    }
    eprintln!("all piles: {:.0} s wall", start.elapsed().as_secs_f64());

    println!(
        "N = {}, L = {}, Newtonian; seeds 1..{} at k_n = 1e3, 1..{} at 1e6 (m0 g/sigma0). \
         z = (2 N_mm + N_mf)/N, z' = 2 (N_mm + N_mf)/N; mean ± standard error over piles. \
         Paper: Newtonian random, N = 1200, L = 60 (Sec. 4).\n",
        args.n, args.width, args.seeds, args.seeds_stiff
    );
    println!(
        "| variant | friction | z' at 1e3 | z at 1e3 | z' at 1e6 | z at 1e6 | paper z at 1e3 / 1e6 |"
    );
    println!("|---|---|---|---|---|---|---|");
    let row = |name: &str, f: Friction, v: usize, get: &dyn Fn(&Figures) -> (Real, Real)| {
        let col = |stiff: u8, which: usize| {
            results.get(&(v, f, stiff)).map_or("—".to_string(), |fs| {
                let xs: Vec<Real> = fs
                    .iter()
                    .map(|x| {
                        let (a, b) = get(x);
                        if which == 0 { a } else { b }
                    })
                    .filter(|x| x.is_finite())
                    .collect();
                mean_se(&xs)
            })
        };
        let (p3, p6) = paper(f);
        let paper = if all[v].name == "lattice" {
            match f {
                Friction::Frictionless => "— (z_inf 3.97)".to_string(),
                Friction::Frictional => "— (z_inf 3.15)".to_string(),
            }
        } else {
            format!("{p3} / {p6}")
        };
        println!(
            "| {name} | {} | {} | {} | {} | {} | {paper} |",
            fname(f),
            col(0, 0),
            col(0, 1),
            col(1, 0),
            col(1, 1)
        );
    };
    for &v in &chosen {
        for f in [Friction::Frictionless, Friction::Frictional] {
            row(all[v].name, f, v, &|x| (x.zp, x.z));
        }
        if all[v].name == "baseline" {
            for f in [Friction::Frictionless, Friction::Frictional] {
                row("count: non-rattlers only", f, v, &|x| {
                    (x.zp_active, x.z_active)
                });
            }
            for f in [Friction::Frictionless, Friction::Frictional] {
                row("count: bulk disks (z_bulk, both columns)", f, v, &|x| {
                    (x.z_bulk, x.z_bulk)
                });
            }
            for (t, eps) in TOLERANCES.iter().enumerate() {
                for f in [Friction::Frictionless, Friction::Frictional] {
                    row(&format!("count: gap < {eps:e} sigma0"), f, v, &|x| x.tol[t]);
                }
            }
        }
    }
    println!();
    for &v in &chosen {
        println!("- `{}`: {}", all[v].name, all[v].what);
    }
}
