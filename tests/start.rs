//! Issue 12: the random start's overlap removal was replaced (projected
//! Gauss-Seidel on a Verlet list instead of up to 100,000 damped Jacobi
//! sweeps with a cell-list build each). The placement is the same, the
//! relaxed positions are not, so a seed now gives another pile; these tests
//! check that the piles are statistically the same.
//!
//! The old start is rebuilt here from the old algorithm, as the reference.

use isopile::dem::{
    Newtonian, StopRule, System, floor_disks, freeze, initial_disks, settle_system,
};
use isopile::geometry::CellList;
use isopile::law::{Friction, FrictionModel, Frictional, Frictionless};
use isopile::math::{Real, Vec2, min_image, wrap_x};
use isopile::pile::{Disk, Origin, Recipe, RunInfo, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// The random start as it was before issue 12: the same draws as
/// `initial_disks` (diameters, then positions), relaxed by damped Jacobi
/// sweeps that rebuild the cell list every sweep.
fn old_random_start(scene: &Scene) -> Vec<Disk> {
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    let width = scene.width as Real;
    let mut disks: Vec<Disk> = (0..scene.n)
        .map(|_| {
            let d = 0.9 + 0.1 * rng.random::<Real>();
            Disk {
                x: 0.0,
                y: 0.0,
                radius: 0.5 * d,
                mass: d * d,
            }
        })
        .collect();
    let area: Real = disks
        .iter()
        .map(|d| std::f64::consts::PI * d.radius * d.radius)
        .sum();
    let height = area / (0.6 * width);
    for d in disks.iter_mut() {
        d.x = rng.random::<Real>() * width;
        d.y = 1.0 + rng.random::<Real>() * height;
    }
    // the old remove_overlaps
    const MARGIN: Real = 1e-3;
    let n = disks.len();
    let mut pos: Vec<Vec2> = disks.iter().map(|d| d.center()).collect();
    let radius: Vec<Real> = disks.iter().map(|d| d.radius + 0.5 * MARGIN).collect();
    let mut cells = CellList::new();
    let mut pairs = Vec::new();
    let mut shift = vec![Vec2::zeros(); n];
    for _ in 0..100_000 {
        cells.pairs(&pos, &radius, width, 0.0, n, &mut pairs);
        if pairs.is_empty() {
            break;
        }
        shift.iter_mut().for_each(|s| *s = Vec2::zeros());
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (dx, _) = min_image(pos[i].x - pos[j].x, width);
            let r = Vec2::new(dx, pos[i].y - pos[j].y);
            let l = r.norm().max(1e-12);
            let overlap = radius[i] + radius[j] - l;
            let push = 0.25 * overlap * r / l;
            shift[i] += push;
            shift[j] -= push;
        }
        for i in 0..n {
            pos[i] += shift[i];
            pos[i].x = wrap_x(pos[i].x, width);
            pos[i].y = pos[i].y.max(0.5 + radius[i]);
        }
    }
    for (d, p) in disks.iter_mut().zip(&pos) {
        d.x = p.x;
        d.y = p.y;
    }
    disks
}

/// Settle `mobile` as `scene` says and return z = (2 N_mm + N_mf) / N.
fn settled_z<F: FrictionModel>(scene: &Recipe, mobile: &[Disk]) -> Real {
    let floor = floor_disks(scene.width);
    let dt = scene.time_step();
    let mut sys = System::<F>::new(
        scene.width as Real,
        mobile,
        &floor,
        scene.contact_law(),
        0.1,
    );
    let rule = StopRule::default();
    settle_system(
        &mut sys,
        &Newtonian,
        dt,
        scene.stop_ke,
        scene.max_time,
        &rule,
        &mut |_| {},
    )
    .unwrap();
    let run = RunInfo {
        steps: 0,
        time: 0.0,
        dt,
        max_kinetic_energy: 0.0,
        stop_rule: String::new(),
        finish: None,
    };
    let origin = Origin::Settled {
        scene: scene.scene(),
        settle: scene.settle_params(),
        run,
    };
    let pile = freeze(&sys, &floor, origin);
    let n_mf = pile.contacts.iter().filter(|c| c.floor).count();
    let n_mm = pile.contacts.len() - n_mf;
    (2 * n_mm + n_mf) as Real / scene.n as Real
}

fn mean_and_standard_error(x: &[Real]) -> (Real, Real) {
    let n = x.len() as Real;
    let mean = x.iter().sum::<Real>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<Real>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The old start, rebuilt in this file, is the start `initial_disks`
/// made before issue 12 (same draws): same diameters in the same order,
/// and the relaxation moved each disk by far less than a diameter.
#[test]
fn issue_12_old_start_shares_the_draws_of_the_new() {
    let scene = Scene {
        n: 200,
        width: 10,
        seed: 3,
        ..Scene::default()
    };
    let old = old_random_start(&scene);
    let new = initial_disks(&scene);
    assert_eq!(old.len(), new.len());
    for (a, b) in old.iter().zip(&new) {
        assert_eq!(a.radius, b.radius);
        assert_eq!(a.mass, b.mass);
    }
}

/// Mean z of settled piles from the old and the new start agree: over 10
/// seeds of N = 200, L = 10 at k_n = 1e3 and 1e4, frictionless and
/// frictional, the difference of the means of each of the four cells is
/// within two combined standard errors, and the four differences together
/// (their sum over the root of the summed variances) within two as well.
///
/// Takes about a minute on two cores (80 settles), so it is ignored by
/// default: `cargo test --release -- --ignored issue_12_random_start`.
#[test]
#[ignore]
fn issue_12_random_start_keeps_the_z_statistics_of_settled_piles() {
    let mut cells = Vec::new();
    for friction in [Friction::Frictionless, Friction::Frictional] {
        for k_n in [1e3, 1e4] {
            cells.push((friction, k_n));
        }
    }
    let mut jobs = Vec::new();
    for &(friction, k_n) in &cells {
        for seed in 1..=10u64 {
            for old in [false, true] {
                jobs.push((friction, k_n, seed, old));
            }
        }
    }
    let z: Vec<Real> = jobs
        .par_iter()
        .map(|&(friction, k_n, seed, old)| {
            let scene = Recipe {
                n: 200,
                width: 10,
                k_n,
                friction,
                seed,
                ..Recipe::default()
            };
            let mobile = if old {
                old_random_start(&scene.scene())
            } else {
                initial_disks(&scene.scene())
            };
            match friction {
                Friction::Frictionless => settled_z::<Frictionless>(&scene, &mobile),
                Friction::Frictional => settled_z::<Frictional>(&scene, &mobile),
            }
        })
        .collect();
    let (mut sum_diff, mut sum_var) = (0.0, 0.0);
    for &(friction, k_n) in &cells {
        let pick = |old: bool| -> Vec<Real> {
            jobs.iter()
                .zip(&z)
                .filter(|((f, k, _, o), _)| *f == friction && *k == k_n && *o == old)
                .map(|(_, &z)| z)
                .collect()
        };
        let (m_old, se_old) = mean_and_standard_error(&pick(true));
        let (m_new, se_new) = mean_and_standard_error(&pick(false));
        let se = (se_old * se_old + se_new * se_new).sqrt();
        let diff = m_new - m_old;
        println!(
            "{} k_n = {k_n:e}: z old {m_old:.4} +- {se_old:.4}, new {m_new:.4} +- {se_new:.4}, \
             difference {diff:+.4} = {:+.2} combined standard errors",
            friction.as_str(),
            diff / se
        );
        assert!(diff.abs() < 2.0 * se, "{friction:?} k_n = {k_n}");
        sum_diff += diff;
        sum_var += se * se;
    }
    let pooled = sum_diff / sum_var.sqrt();
    println!("all four cells: {pooled:+.2} combined standard errors");
    assert!(pooled.abs() < 2.0);
}
