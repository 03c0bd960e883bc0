//! `isopile settle` and the DEM.

use crate::util::*;

#[test]
fn settle_small_pile_writes_a_loadable_file() {
    let d = Dir::new("settle-small");
    let o = d.run(&[
        "settle", "--n", "40", "--width", "8", "--kn", "1e3", "--seed", "3", "-o", "p.json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("z "), "{}", stdout(&o));
    let pile = isopile::pile::read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
    assert_eq!(pile.mobile.len(), 40);
    assert!(pile.max_kinetic_energy().is_some_and(|ke| ke < 1e-15));
}

/// Run the DEM from the pile `form::settle` left and return the largest
/// per-disk kinetic energy seen at each check of the stop rule's window.
fn kinetic_energy_after<F: isopile::law::FrictionModel>(
    pile: &isopile::pile::Pile,
    scene: &isopile::pile::Recipe,
) -> Vec<f64> {
    use isopile::dem::{Integrator, Newtonian, StopRule, System};
    let rule = StopRule::default();
    let mut sys = System::<F>::from_pile(pile, scene.contact_law(), 0.1);
    let dt = scene.time_step();
    let per_check = (rule.check_interval / dt).round() as usize;
    (0..rule.checks_in_a_row)
        .map(|_| {
            for _ in 0..per_check {
                Newtonian.step(&mut sys, dt);
            }
            (0..pile.mobile.len())
                .map(|i| Newtonian.kinetic_energy(&sys, i))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The quasi-static finish leaves a static equilibrium of the DEM's own
/// force law: restarted from the finished pile (springs restored), the
/// DEM keeps every disk's kinetic energy below stop_ke for the whole
/// check window, frictionless and frictional.
#[test]
fn a_finished_pile_stays_at_rest_under_the_dem() {
    use isopile::law::{Friction, Frictional, Frictionless};
    use isopile::pile::{Finish, Recipe};
    for friction in [Friction::Frictionless, Friction::Frictional] {
        let scene = Recipe {
            n: 80,
            width: 10,
            k_n: 1e5,
            friction,
            seed: 2,
            finish: Finish::Newton,
            ..Recipe::default()
        };
        let settled = crate::util::form_settle(&scene).unwrap();
        let pile = settled.pile;
        let finish = pile
            .run()
            .and_then(|r| r.finish.as_ref())
            .expect("finished by Newton");
        assert!(
            finish.residual.is_some_and(|r| r <= 1e-10),
            "{friction:?}: residual {:?}",
            finish.residual
        );
        let ke = match friction {
            Friction::Frictionless => kinetic_energy_after::<Frictionless>(&pile, &scene),
            Friction::Frictional => kinetic_energy_after::<Frictional>(&pile, &scene),
        };
        for (k, e) in ke.iter().enumerate() {
            assert!(
                *e < scene.stop_ke,
                "{friction:?}: check {k}: max KE {e:e} >= stop_ke {:e}",
                scene.stop_ke
            );
        }
    }
}

/// The implicit viscous step ends at a static pile of the same law as the
/// explicit one: both settle the same scene to a finished equilibrium
/// whose DEM restart stays at rest, with contact numbers within a few
/// percent (one seed; the statistics over seeds are in the README).
#[test]
fn implicit_and_explicit_viscous_settles_end_at_rest() {
    use isopile::law::Frictionless;
    use isopile::pile::{Dynamics, Integration, Recipe};
    let mut z = Vec::new();
    for integrator in [Integration::Implicit, Integration::Explicit] {
        let scene = Recipe {
            n: 60,
            width: 8,
            k_n: 1e4,
            dynamics: Dynamics::Viscous,
            seed: 3,
            integrator,
            ..Recipe::default()
        };
        let pile = crate::util::form_settle(&scene).unwrap().pile;
        for e in kinetic_energy_after::<Frictionless>(&pile, &scene) {
            assert!(e < scene.stop_ke, "{integrator:?}: KE {e:e}");
        }
        let n_mf = pile.contacts.iter().filter(|c| c.floor).count();
        let n_mm = pile.contacts.len() - n_mf;
        z.push((2 * n_mm + n_mf) as f64 / pile.mobile.len() as f64);
    }
    assert!(
        (z[0] - z[1]).abs() < 0.25,
        "z implicit {} against explicit {}",
        z[0],
        z[1]
    );
}

/// The adaptive implicit step grows while disks fall freely: a free disk's
/// drift rate is constant, so its local error is round-off, and the step
/// controller must not read two round-off errors as a reason to shrink
/// (before the error floor it held this scene at dt ~ 1e-5 for 140 000
/// steps). The explicit step needs t / (0.08 gamma/k_n), about 7e5 steps,
/// for the same simulated time; the implicit one a few thousand.
#[test]
fn the_implicit_step_is_not_held_short_by_round_off_errors() {
    use isopile::pile::{Dynamics, Integration, Recipe};
    let scene = Recipe {
        n: 100,
        width: 10,
        k_n: 1e5,
        dynamics: Dynamics::Viscous,
        seed: 1,
        integrator: Integration::Implicit,
        ..Recipe::default()
    };
    let pile = crate::util::form_settle(&scene).unwrap().pile;
    let run = pile.run().unwrap();
    let explicit_steps = run.time / scene.dt.unwrap_or(0.08 * scene.drag() / scene.k_n);
    assert!(
        run.steps < 10_000 && (run.steps as f64) < explicit_steps / 50.0,
        "{} implicit steps over t = {} (explicit: {explicit_steps:.0})",
        run.steps,
        run.time
    );
}

/// `tradeoff --settle`'s rows: the DEM alone to 1e-15 and the quasi-static
/// finish from 1e-9 are two equilibria of one contact network, so they
/// have the same contacts and the same D_y of the centre push (to the
/// motion left at 1e-15); each row is a pile settled from scratch.
#[test]
fn resettle_rows_of_the_dem_and_the_finish_agree() {
    use isopile::pile::{Finish, Recipe};
    use isopile::response::{resettle, settle_ends};
    let scene = Recipe {
        n: 60,
        width: 8,
        k_n: 1e5,
        seed: 2,
        ..Recipe::default()
    };
    let (what, law, params) = scene.resolve().unwrap();
    let ends = settle_ends(&params);
    assert_eq!(ends.last(), Some(&(Finish::Newton, 1e-9)));
    let parts = (&what, &law, &params);
    let dem = resettle(parts, Finish::None, 1e-15).unwrap();
    let finish = resettle(parts, Finish::Newton, 1e-9).unwrap();
    assert_eq!(dem.contacts, finish.contacts);
    let (a, b) = (dem.d_y_center.unwrap(), finish.d_y_center.unwrap());
    assert!(
        ((a - b) / a).abs() < 1e-5,
        "D_y {a} (DEM) against {b} (finish)"
    );
    assert!(
        dem.sim_time > finish.sim_time,
        "the DEM to 1e-15 runs longer"
    );
}

/// The finish's `residual` is the balance in the displacements Newton
/// solved for; the written coordinates, rounded to doubles, hold it only
/// to about k_n ulp(x). `stored_imbalance` must be what the file holds:
/// the largest net force on a disk recomputed here, from the read-back
/// file's positions alone (all pairs, minimum image), with the law
/// f = k_n delta n and gravity m g.
#[test]
fn a_finished_pile_records_the_imbalance_its_file_holds() {
    let d = Dir::new("settle-stored-imbalance");
    let o = d.run(&[
        "settle", "--n", "20", "--width", "5", "--kn", "1e9", "--seed", "1", "-o", "p.json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = isopile::pile::read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
    let f = p.run().and_then(|r| r.finish.clone()).expect("finished");
    let (residual, stored) = (f.residual.unwrap(), f.stored_imbalance.unwrap());
    let (w, k_n) = (p.width, p.law.k_n);
    let mut worst = 0.0f64;
    for (i, a) in p.mobile.iter().enumerate() {
        let (mut fx, mut fy) = (0.0, -a.mass);
        let others = p.mobile.iter().enumerate().filter(|&(j, _)| j != i);
        for b in others.map(|(_, b)| b).chain(p.floor.iter()) {
            let dx = a.x - b.x - w * ((a.x - b.x) / w).round();
            let dy = a.y - b.y;
            let r = dx.hypot(dy);
            let delta = a.radius + b.radius - r;
            if delta > 0.0 {
                fx += k_n * delta * dx / r;
                fy += k_n * delta * dy / r;
            }
        }
        worst = worst.max(fx.hypot(fy));
    }
    assert!(residual <= 1e-12, "Newton's residual {residual:e}");
    assert!(
        (stored - worst).abs() <= 1e-3 * worst,
        "recorded stored imbalance {stored:e}, recomputed from the file {worst:e}"
    );
    // at k_n = 1e9 the rounding of x ~ 5 to doubles (ulp 8.9e-16) moves a
    // contact force by about 1e-6 m0 g: far above the solved residual
    assert!(worst > 1e3 * residual, "{worst:e} against {residual:e}");
    assert!(
        stdout(&o).contains(&format!("{stored:.1e}")),
        "{}",
        stdout(&o)
    );
}

/// The step-count guard bounds the fixed explicit step only: a stiff
/// frictionless viscous scene steps implicitly with an adaptive step and
/// settles with the default max_time (it was refused for asking 1.2e11
/// explicit steps), while a frictional one, explicit at dt, is still
/// refused, naming max_time.
#[test]
fn stiff_viscous_scenes_are_bounded_by_the_step_they_take() {
    let d = Dir::new("settle-stiff-viscous");
    let base = [
        "settle",
        "--n",
        "20",
        "--width",
        "5",
        "--kn",
        "1e7",
        "--dynamics",
        "viscous",
    ];
    let o = d.run(&[&base[..], &["-o", "p.json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let p = isopile::pile::read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
    let run = p.run().unwrap();
    assert!(run.steps < 100_000, "{} implicit steps", run.steps);
    let f = run.finish.as_ref().and_then(|f| f.stored_imbalance);
    assert!(f.is_some_and(|e| e < 1e-6), "{:?}", run.finish);
    let o = d.run(&[&base[..], &["--friction", "infinite", "-o", "q.json"]].concat());
    assert_error(&o, &["max_time", "integration steps"]);
}

/// `--finish-from` with `--finish none` has nothing to start: the settle
/// runs, says so in a note, and records no finish; with the finish on,
/// no note.
#[test]
fn finish_from_without_a_finish_is_noted() {
    let d = Dir::new("settle-finish-from-note");
    let base = [
        "settle", "--n", "12", "--width", "4", "--kn", "1e3", "--seed", "2",
    ];
    let o = d.run(
        &[
            &base[..],
            &["--finish", "none", "--finish-from", "1e-6", "-o", "a.json"],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("note: --finish-from is not used"),
        "{}",
        stderr(&o)
    );
    let p = isopile::pile::read_pile(std::fs::File::open(d.join("a.json")).unwrap()).unwrap();
    assert!(p.run().unwrap().finish.is_none());
    let o = d.run(&[&base[..], &["--finish-from", "1e-6", "-o", "b.json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("--finish-from is not used"),
        "{}",
        stderr(&o)
    );
}
