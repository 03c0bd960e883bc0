//! DEM physics against independent results: the analytic spring-dashpot
//! collision, energy conservation, static force balance, pure rolling.

use isopile::dem::{
    Integrator, Newtonian, StopRule, System, floor_disks, initial_disks, settle_system,
};
use isopile::law::{ContactLaw, Frictional, Frictionless};
use isopile::math::Vec2;
use isopile::pile::{Disk, Origin, Recipe};

fn disk(x: f64, y: f64, radius: f64) -> Disk {
    Disk {
        x,
        y,
        radius,
        mass: 4.0 * radius * radius,
    }
}

/// Two equal disks meet head on with a linear spring-dashpot: the overlap
/// is a damped oscillator of reduced mass m/2, so the contact lasts
/// $\pi/\omega_d$ and the restitution coefficient is
/// $e = \exp(-\pi\zeta/\sqrt{1-\zeta^2})$.
#[test]
fn head_on_collision_matches_the_analytic_spring_dashpot() {
    let k_n: f64 = 1e4;
    let m_eff: f64 = 0.5;
    let zeta: f64 = 0.1;
    let gamma_n = 2.0 * zeta * (k_n * m_eff).sqrt();
    let law = ContactLaw {
        gamma_n,
        ..ContactLaw::frictionless(k_n)
    };
    let mobile = [disk(5.0, 50.0, 0.5), disk(6.05, 50.0, 0.5)];
    let mut sys = System::<Frictionless>::new(20.0, &mobile, &floor_disks(20), law, 0.1);
    sys.gravity = 0.0;
    sys.vel[0] = Vec2::new(0.5, 0.0);
    sys.vel[1] = Vec2::new(-0.5, 0.0);
    sys.compute_forces(0.0);
    let omega0 = (k_n / m_eff).sqrt();
    let omega_d = omega0 * (1.0 - zeta * zeta).sqrt();
    let t_c = std::f64::consts::PI / omega_d;
    let e = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let dt = t_c / 2000.0;
    let overlap = |s: &System<Frictionless>| 1.0 - (s.pos[1].x - s.pos[0].x);
    let (mut t, mut start, mut end) = (0.0, None, None);
    let mut prev = overlap(&sys);
    while end.is_none() && t < 1.0 {
        Newtonian.step(&mut sys, dt);
        t += dt;
        let d = overlap(&sys);
        // linear interpolation of the zero crossings
        if start.is_none() && d > 0.0 {
            start = Some(t - dt * d / (d - prev));
        } else if start.is_some() && d <= 0.0 {
            end = Some(t - dt * d / (d - prev));
        }
        prev = d;
    }
    let duration = end.unwrap() - start.unwrap();
    let v_out = sys.vel[1].x - sys.vel[0].x;
    assert!(
        (duration / t_c - 1.0).abs() < 2e-3,
        "duration {duration} vs {t_c}"
    );
    assert!(
        (v_out / 1.0 / e - 1.0).abs() < 2e-3,
        "restitution {v_out} vs {e}"
    );
}

/// Without damping and gravity, velocity Verlet conserves the energy
/// $\sum \frac12 m v^2 + \sum \frac12 k_n \delta^2$ up to a bounded
/// O(dt^2) error: here below 1e-3 of the initial energy over 20 time units
/// and hundreds of collisions (disk-disk and disk-floor).
#[test]
fn energy_is_conserved_without_damping_or_gravity() {
    let scene = Recipe {
        n: 60,
        width: 8,
        seed: 11,
        ..Recipe::default()
    };
    let mobile = initial_disks(&scene.scene());
    let law = ContactLaw::frictionless(1e4).undamped();
    let mut sys = System::<Frictionless>::new(8.0, &mobile, &floor_disks(8), law, 0.1);
    sys.gravity = 0.0;
    for (i, v) in sys.vel.iter_mut().enumerate() {
        let a = i as f64 * 2.399;
        *v = Vec2::new(a.cos(), a.sin());
    }
    sys.compute_forces(0.0);
    let e0 = sys.total_energy();
    let dt = scene.time_step();
    let mut worst: f64 = 0.0;
    for _ in 0..(20.0 / dt) as usize {
        Newtonian.step(&mut sys, dt);
        worst = worst.max((sys.total_energy() - e0).abs() / e0);
    }
    assert!(worst < 1e-3, "relative energy error {worst}");
    assert!(worst > 0.0);
}

/// A disk resting in the hollow of two floor disks: each contact carries
/// $f_n = k_n\delta$ along $n = (\pm 1/2, y)/l$, so $2 k_n \delta\, y/l = m g$.
#[test]
fn disk_on_two_floor_disks_has_the_static_overlap_of_force_balance() {
    let (r, k_n) = (0.45, 1e4);
    let m = 4.0 * r * r;
    let law = ContactLaw::frictionless(k_n);
    let mobile = [disk(1.0, 0.9, r)];
    let mut sys = System::<Frictionless>::new(20.0, &mobile, &floor_disks(20), law, 0.1);
    let rule = StopRule::default();
    let dt = 0.05 * (0.81 / k_n).sqrt();
    settle_system(&mut sys, &Newtonian, dt, 1e-22, 500.0, &rule, &mut |_| {}).unwrap();
    // bisection on the force balance for the height y
    let balance = |y: f64| {
        let l = (0.25 + y * y).sqrt();
        2.0 * k_n * (r + 0.5 - l) * y / l - m
    };
    let (mut lo, mut hi) = (0.5, 0.95);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if balance(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let y = 0.5 * (lo + hi);
    let delta_exact = r + 0.5 - (0.25 + y * y).sqrt();
    let p = sys.pos[0];
    let delta = r + 0.5 - ((p.x - 0.5).powi(2) + p.y * p.y).sqrt();
    assert!((p.x - 1.0).abs() < 1e-12, "x drifted: {}", p.x);
    assert!(
        (delta / delta_exact - 1.0).abs() < 1e-8,
        "delta {delta} vs {delta_exact}"
    );
}

/// The same disk far from the origin (x = 60, where a coordinate carries
/// 7e-15 sigma0 of round-off): in absolute coordinates at k_n = 1e6 the
/// velocity cannot move the disk by less than half a unit in the last place
/// per step, so the disk sticks with the velocity that balances the
/// rounded force, about $k_n\,7\cdot10^{-15}/\gamma_n$ (by that estimate
/// a kinetic energy of order 1e-24, far above 1e-32); anchored, it keeps
/// relaxing below 1e-32 and comes to the force balance of the bisection.
#[test]
fn anchored_disk_relaxes_below_the_round_off_floor_of_absolute_coordinates() {
    let (r, k_n) = (0.45, 1e6);
    let m = 4.0 * r * r;
    let law = ContactLaw::frictionless(k_n);
    let mobile = [disk(60.0, 0.9, r)];
    let dt = 0.05 * (0.81 / k_n).sqrt();
    let rule = StopRule::default();
    let mut sys = System::<Frictionless>::new(64.0, &mobile, &floor_disks(64), law, 0.1);
    settle_system(&mut sys, &Newtonian, dt, 1e-18, 50.0, &rule, &mut |_| {}).unwrap();
    let mut absolute = sys.clone();
    let stuck = settle_system(
        &mut absolute,
        &Newtonian,
        dt,
        1e-32,
        10.0,
        &rule,
        &mut |_| {},
    );
    assert!(stuck.is_err(), "absolute coordinates relaxed below 1e-32");
    sys.anchor();
    settle_system(&mut sys, &Newtonian, dt, 1e-32, 10.0, &rule, &mut |_| {}).unwrap();
    // force balance 2 k_n delta y / l = m g, with y from the displacement
    let y = |y: f64| {
        let l = (0.25 + y * y).sqrt();
        2.0 * k_n * (r + 0.5 - l) * y / l - m
    };
    let (mut lo, mut hi) = (0.5, 0.95);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if y(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let y_exact = 0.5 * (lo + hi);
    assert!(
        (sys.pos[0].y - y_exact).abs() < 1e-14,
        "{} vs {y_exact}",
        sys.pos[0].y
    );
    let u = sys.displacements().unwrap()[0];
    assert!(u.norm() > 0.0 && u.norm() < 1e-6, "{u}");
}

/// A frictional disk rolling over the top of a floor disk without slipping
/// (contact point at rest: $v\cdot t = a_i\omega_i$): the slip rate stays
/// zero, so the damper takes no energy, the spring holds exactly the
/// friction that rolling needs, and
/// kinetic + potential + spring energy stays constant while the disk rolls
/// 20 degrees down the floor disk.
#[test]
fn frictional_disk_rolls_over_a_floor_disk_without_losing_energy() {
    let k_n: f64 = 1e5;
    // A tenth of the paper's damping: the overdamped spring lags the
    // friction it must supply by gamma_t / k_t, which would blur the check.
    let law = ContactLaw {
        gamma_n: 0.2 * k_n.sqrt(),
        gamma_t: 0.2 * k_n.sqrt(),
        ..ContactLaw::frictional(k_n)
    };
    let (r, m) = (0.5, 1.0);
    let delta0 = m / k_n; // static overlap on top
    let mobile = [disk(0.5, 1.0 - delta0, r)];
    let mut sys = System::<Frictional>::new(20.0, &mobile, &floor_disks(20), law, 0.1);
    let v = 0.3;
    let arm = r - 0.5 * delta0;
    sys.vel[0] = Vec2::new(v, 0.0);
    // t = (-1, 0) on top, so v.t = -v and rolling needs omega = -v / a_i
    sys.spin[0] = -v / arm;
    sys.compute_forces(0.0);
    let e0 = sys.total_energy();
    let dt = 0.05 * (0.81 / k_n).sqrt();
    let mut s_now = 0.0;
    let mut angle;
    loop {
        Newtonian.step(&mut sys, dt);
        let p = sys.pos[0] - Vec2::new(0.5, 0.0);
        angle = p.x.atan2(p.y);
        if let Some(&(_, _, s)) = sys.touching().first() {
            s_now = s;
        }
        if angle > 20f64.to_radians() {
            break;
        }
    }
    let e1 = sys.total_energy();
    let ke = 0.5 * m * sys.vel[0].norm_squared() + 0.5 * sys.inertia(0) * sys.spin[0].powi(2);
    // the kinetic energy grew by the potential drop, m g (1 - cos 20) ~ 0.06
    assert!(
        ke > 0.5 * m * v * v * 1.5,
        "disk did not roll down: ke {ke}"
    );
    assert!(
        ((e1 - e0) / (ke - 0.5 * 1.5 * v * v)).abs() < 1e-3,
        "energy lost {}",
        e0 - e1
    );
    // Rolling down a circle needs friction: with I = m r^2/2 the tangential
    // equations give |f_t| = m g sin(angle) / 3, held by the spring k_t |s|.
    let f_needed = m * angle.sin() / 3.0;
    assert!(
        (law.k_t * s_now.abs() / f_needed - 1.0).abs() < 1e-2,
        "friction {} vs {f_needed}",
        law.k_t * s_now
    );
    // still rolling: omega = -|v| / a (clockwise)
    let w_roll = -sys.vel[0].norm() / arm;
    assert!(
        (sys.spin[0] / w_roll - 1.0).abs() < 1e-2,
        "omega {} vs {w_roll}",
        sys.spin[0]
    );
}

/// Pushing floor disk 0 under a disk resting on floor disks 0 and 1: in the
/// stiff limit both overlaps stay fixed, so $n_0\cdot(u - \epsilon\hat y) = 0$
/// and $n_1 \cdot u = 0$, giving $d = (y, 1/2)$ with y the disk's height.
/// Elastic corrections are of order $m g / (k_n \sigma_0)$ = 1e-5 here.
#[test]
fn slow_push_of_a_floor_disk_under_one_disk_matches_the_stiff_limit() {
    use isopile::dem::{PushParams, freeze, slow_push};
    use isopile::pile::RunInfo;
    let (r, k_n) = (0.45, 1e5);
    let law = ContactLaw::frictionless(k_n);
    let mobile = [disk(1.0, 0.9, r)];
    let floor = floor_disks(20);
    let mut sys = System::<Frictionless>::new(20.0, &mobile, &floor, law, 0.1);
    let dt = 0.05 * (0.81 / k_n).sqrt();
    settle_system(
        &mut sys,
        &Newtonian,
        dt,
        1e-20,
        500.0,
        &StopRule::default(),
        &mut |_| {},
    )
    .unwrap();
    let recipe = Recipe {
        n: 1,
        k_n,
        ..Recipe::default()
    };
    let run = RunInfo {
        steps: 0,
        time: 0.0,
        dt,
        max_kinetic_energy: 0.0,
        stop_rule: String::new(),
        finish: None,
    };
    let origin = Origin::Settled {
        scene: recipe.scene(),
        settle: recipe.settle_params(),
        run,
    };
    let pile = freeze(&sys, &floor, origin);
    let y = pile.mobile[0].y;
    let mut params = PushParams::for_pile(&pile, 0);
    params.push = 1e-3 / k_n;
    params.stop_ke = 1e-24;
    params.ramp = 1.0;
    let out = slow_push(&pile, &params).unwrap();
    assert!(out.opened.is_empty() && out.closed.is_empty());
    let d = out.d[0];
    assert!((d.x / y - 1.0).abs() < 1e-3, "d_x = {} vs {y}", d.x);
    assert!((d.y / 0.5 - 1.0).abs() < 1e-3, "d_y = {} vs 0.5", d.y);
    assert!((out.d_y_sum() - d.y.abs()).abs() < 1e-15);

    params.site = 20;
    let err = slow_push(&pile, &params).unwrap_err();
    assert!(
        err.to_string().contains("push site 20 is out of range"),
        "{err}"
    );
}
