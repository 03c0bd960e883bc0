//! `isopile respond`: the stiffness, the direct solve and the floor-push
//! response, on hand-built piles with known answers and on small settled
//! piles.

use std::sync::OnceLock;

use isopile::dem::{StopRule, settle};
use isopile::law::{ContactLaw, Friction};
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::pile::{Disk, Pile, RunInfo, Scene, write_pile};
use isopile::response::{ResponseParams, Site, push_floor_disk};
use isopile::stiffness::{self, Component, Prestress, StiffnessParams, Tangential};

use crate::util::*;

fn disk(x: f64, y: f64, radius: f64) -> Disk {
    Disk {
        x,
        y,
        radius,
        mass: (2.0 * radius) * (2.0 * radius),
    }
}

/// A pile built by hand: the floor list may hold extra fixed disks
/// (walls) after the L floor disks.
fn hand_pile(
    width: f64,
    floor: Vec<Disk>,
    mobile: Vec<Disk>,
    law: ContactLaw,
    friction: Friction,
) -> Pile {
    let scene = Scene {
        n: mobile.len(),
        width: width as u32,
        k_n: law.k_n,
        friction,
        ..Scene::default()
    };
    Pile {
        width,
        floor,
        mobile,
        contacts: Vec::new(),
        scene,
        law,
        run: RunInfo {
            steps: 0,
            time: 0.0,
            dt: 1e-3,
            max_kinetic_energy: 0.0,
            stop_rule: "built by hand".into(),
        },
        isopile_version: "test".into(),
    }
}

fn floor_row(l: usize) -> Vec<Disk> {
    (0..l).map(|k| disk(k as f64 + 0.5, 0.0, 0.5)).collect()
}

fn params(t: Tangential, p: Prestress, site: Site) -> ResponseParams {
    ResponseParams {
        stiffness: StiffnessParams {
            tangential: t,
            prestress: p,
        },
        site,
        ..Default::default()
    }
}

/// Small settled piles, made once per test binary: (frictionless,
/// frictional), N = 60, L = 8, k_n = 1e3.
fn settled() -> &'static (Pile, Pile) {
    static PILES: OnceLock<(Pile, Pile)> = OnceLock::new();
    PILES.get_or_init(|| {
        let make = |friction| {
            let scene = Scene {
                n: 60,
                width: 8,
                k_n: 1e3,
                friction,
                seed: 2,
                ..Scene::default()
            };
            settle(&scene, &StopRule::default(), &mut |_| {})
                .expect("settles")
                .pile
        };
        (make(Friction::Frictionless), make(Friction::Frictional))
    })
}

#[test]
fn one_disk_on_two_floor_disks_moves_as_the_kinematics_says() {
    // Disk of radius 0.5 in the pocket between floor disks 1 and 2, both
    // contacts overlapping by 1e-3. Isostatic: without prestress the
    // response is pure kinematics, n_c . (d - d_floor) = 0 per contact.
    let l = 1.0 - 1e-3;
    let h = (l * l - 0.25f64).sqrt();
    let law = ContactLaw::frictionless(1e4);
    let pile = hand_pile(
        4.0,
        floor_row(4),
        vec![disk(2.0, h, 0.5)],
        law,
        Friction::Frictionless,
    );
    let r = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::Off, Site::Index(1)),
    )
    .unwrap();
    // n1 from floor 1 (x = 1.5) to the disk, n2 from floor 2 (x = 2.5)
    let (n1, n2) = ([0.5 / l, h / l], [-0.5 / l, h / l]);
    // n1 . d = n1_y, n2 . d = 0
    let det = n1[0] * n2[1] - n1[1] * n2[0];
    let dx = (n1[1] * n2[1]) / det;
    let dy = (-n1[1] * n2[0]) / det;
    let d = r.d[0][0];
    assert!(
        (d[0] - dx).abs() < 1e-12 && (d[1] - dy).abs() < 1e-12,
        "{d:?} vs ({dx}, {dy})"
    );
    assert!((r.d_y_sum() - dy.abs()).abs() < 1e-12);
    assert!(r.diagnostics.relative_residual <= 1e-14);
    // with prestress the answer moves by O(delta) only
    let rp = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::On, Site::Index(1)),
    )
    .unwrap();
    let change = (rp.d[0][0][0] - dx).abs() + (rp.d[0][0][1] - dy).abs();
    assert!(change < 1e-2 * dx.abs(), "{:?} vs {d:?}", rp.d[0][0]);
    assert!(
        change > 1e-6,
        "prestress must change something: {:?} vs {d:?}",
        rp.d[0][0]
    );
    // pushing a floor disk that touches nothing moves nothing
    let r0 = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::On, Site::Index(3)),
    )
    .unwrap();
    assert_eq!(r0.d_y_sum(), 0.0);
}

#[test]
fn a_vertical_chain_above_the_pushed_floor_disk_moves_rigidly() {
    // m disks stacked on floor disk 2, each held sideways by two fixed
    // "wall" disks (extra floor-list entries) touching it horizontally.
    // Horizontal frictionless contacts do not resist vertical motion, so a
    // unit push lifts the whole chain by 1: D_y = m.
    let m = 7;
    let gap = 1.0 - 1e-3; // centre distance along the chain
    let law = ContactLaw::frictionless(1e4);
    let mut floor = floor_row(6);
    let mut mobile = Vec::new();
    for n in 1..=m {
        let y = n as f64 * gap;
        mobile.push(disk(2.5, y, 0.5));
        // walls with a tiny overlap: their prestress is negligible
        floor.push(disk(2.5 - 1.0 + 1e-9, y, 0.5));
        floor.push(disk(2.5 + 1.0 - 1e-9, y, 0.5));
    }
    let pile = hand_pile(6.0, floor, mobile, law, Friction::Frictionless);
    let r = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::Off, Site::Index(2)),
    )
    .unwrap();
    assert!(r.rattlers.is_empty());
    for d in &r.d[0] {
        assert!((d[0]).abs() < 1e-12 && (d[1] - 1.0).abs() < 1e-12, "{d:?}");
    }
    assert!(
        (r.d_y_sum() - m as f64).abs() < 1e-10,
        "D_y = {}",
        r.d_y_sum()
    );
    let rp = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::On, Site::Index(2)),
    )
    .unwrap();
    assert!(
        (rp.d_y_sum() - m as f64).abs() < 1e-6,
        "D_y = {}",
        rp.d_y_sum()
    );
    // the linear limit: the chain contacts only compress or stay, the
    // walls do not change at first order, so nothing opens
    assert!(r.linear_limit[0].is_none_or(|v| v > 1e-3));
}

/// Every combination of the flags on both small settled piles:
/// the sparse solution equals a dense nalgebra LU solve to 1e-10, and the
/// relative residual is at most 1e-10.
#[test]
fn sparse_solution_equals_dense_solve_on_small_settled_piles() {
    let (fl, fr) = settled();
    for pile in [fl, fr] {
        for t in [Tangential::Auto, Tangential::On, Tangential::Off] {
            for p in [Prestress::On, Prestress::Off] {
                let rp = params(t, p, Site::All);
                if pile.scene.friction == Friction::Frictional && t == Tangential::Off {
                    // a frictional pile (z ~ 3.2 < 4) without its tangential
                    // springs has floppy modes: an error, not a response
                    let e = push_floor_disk(pile, &rp).unwrap_err().to_string();
                    assert!(e.contains("singular") && e.contains("isopile count"), "{e}");
                    continue;
                }
                let r = push_floor_disk(pile, &rp)
                    .unwrap_or_else(|e| panic!("{:?} {t:?} {p:?}: {e}", pile.scene.friction));
                assert!(
                    r.diagnostics.relative_residual <= 1e-10,
                    "residual {}",
                    r.diagnostics.relative_residual
                );
                let frictional = rp.stiffness.frictional(pile.scene.friction);
                let rule = if frictional {
                    RattlerRule::Frictional
                } else {
                    RattlerRule::Frictionless
                };
                let net = ContactNetwork::from_pile(pile, rule).unwrap();
                let k = stiffness::assemble(&net, &pile.law, pile.scene.friction, &rp.stiffness)
                    .unwrap();
                assert_eq!(k.dofs, r.dofs);
                let dense = k.ff_dense().lu();
                for (s, &site) in r.sites.iter().enumerate() {
                    let b = nalgebra::DVector::from_vec(k.push_rhs(site));
                    let x = dense.solve(&b).expect("dense solve");
                    let scale = x.amax().max(1.0);
                    for q in 0..k.dofs.n_dof() {
                        let (i, c) = k.dofs.owner(q);
                        let slot = match c {
                            Component::Ux => 0,
                            Component::Uy => 1,
                            Component::Theta => 2,
                        };
                        let got = r.d[s][i as usize][slot];
                        assert!(
                            (got - x[q]).abs() <= 1e-10 * scale,
                            "site {site} dof {q}: {got} vs dense {}",
                            x[q]
                        );
                    }
                }
                assert!(r.d_y.iter().all(|v| v.is_finite() && *v > 0.0 || *v == 0.0));
            }
        }
    }
}

#[test]
fn one_factorization_serves_every_site() {
    let (fl, _) = settled();
    let all = push_floor_disk(fl, &params(Tangential::Auto, Prestress::On, Site::All)).unwrap();
    assert_eq!(all.sites.len(), fl.floor.len());
    for k in [0u32, 3, 7] {
        let one =
            push_floor_disk(fl, &params(Tangential::Auto, Prestress::On, Site::Index(k))).unwrap();
        assert!((one.d_y[0] - all.d_y[k as usize]).abs() <= 1e-10 * one.d_y[0].max(1.0));
    }
    let c = push_floor_disk(fl, &params(Tangential::Auto, Prestress::On, Site::Center)).unwrap();
    assert_eq!(c.sites, vec![3], "centre of L = 8 is k = L/2 - 1");
}

#[test]
fn residual_bound_holds_at_kn_1e9() {
    // The settled piles with the springs made 1e6 times stiffer (forces
    // scale with them, so K scales uniformly; a stress test of the
    // residual's scaling, not of a new network).
    let (fl, fr) = settled();
    for pile in [fl, fr] {
        let mut p = pile.clone();
        p.law = ContactLaw {
            k_n: 1e9,
            k_t: if pile.law.k_t > 0.0 { 2e8 } else { 0.0 },
            ..p.law
        };
        for t in [Tangential::Auto, Tangential::On] {
            let r = push_floor_disk(&p, &params(t, Prestress::On, Site::All)).unwrap();
            assert!(
                r.diagnostics.relative_residual <= 1e-10,
                "{}",
                r.diagnostics.relative_residual
            );
            assert!(r.d_y.iter().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn frictional_prestress_makes_k_unsymmetric_and_lu_solves_it() {
    let (_, fr) = settled();
    let r = push_floor_disk(fr, &params(Tangential::Auto, Prestress::On, Site::Center)).unwrap();
    assert!(!r.diagnostics.symmetric);
    assert_eq!(r.diagnostics.method, isopile::solve::Method::Lu);
    let r = push_floor_disk(fr, &params(Tangential::Auto, Prestress::Off, Site::Center)).unwrap();
    assert!(r.diagnostics.symmetric);
}

/// Two disks, each on one floor disk straight below and touching each
/// other sideways: every disk has two non-parallel contacts, so the local
/// rattler rule keeps them, but the pair slides sideways freely.
fn floppy_pile() -> Pile {
    let law = ContactLaw::frictionless(1e4);
    let r = 0.5005;
    let mobile = vec![disk(1.5, 0.999, r), disk(2.5, 0.999, r)];
    hand_pile(6.0, floor_row(6), mobile, law, Friction::Frictionless)
}

#[test]
fn a_floppy_cluster_is_an_error_naming_the_pivot() {
    let pile = floppy_pile();
    for p in [Prestress::On, Prestress::Off] {
        let e = push_floor_disk(&pile, &params(Tangential::Auto, p, Site::Index(1))).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("singular")
                && msg.contains("isopile count")
                && msg.contains("mobile disk"),
            "{msg}"
        );
    }
}

// ---- the command line ----

fn write_pile_file(d: &Dir, name: &str, pile: &Pile) -> String {
    let mut buf = Vec::new();
    write_pile(pile, &mut buf).unwrap();
    d.write(name, std::str::from_utf8(&buf).unwrap());
    name.to_string()
}

#[test]
fn cli_prints_table_and_json_and_writes_csvs() {
    let d = Dir::new("respond-cli");
    let (fl, _) = settled();
    let f = write_pile_file(&d, "p.json", fl);
    let o = d.run(&["respond", &f]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for key in [
        "D_y",
        "residual",
        "timings",
        "site          3",
        "nnz(L)",
        "linear limit",
    ] {
        assert!(out.contains(key), "table lacks {key}: {out}");
    }
    assert_eq!(
        d.files(),
        vec!["p.json".to_string()],
        "no outputs without --out"
    );
    let o = d.run(&[
        "respond", &f, "--format", "json", "--site", "all", "--out", "res",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for key in [
        "D_y",
        "relative_residual",
        "n_dof",
        "site",
        "rattlers",
        "timings",
    ] {
        assert!(v.get(key).is_some(), "json lacks {key}");
    }
    assert_eq!(v["site"], "all");
    assert!(v["relative_residual"].as_f64().unwrap() <= 1e-10);
    let dcsv = std::fs::read_to_string(d.join("res/d.csv")).unwrap();
    assert!(dcsv.starts_with("site,id,x,y,d_x,d_y,d_theta\n"));
    assert_eq!(dcsv.lines().count(), 1 + 8 * 60);
    let maps = std::fs::read_to_string(d.join("res/maps.csv")).unwrap();
    assert!(maps.starts_with("x,y,d_y_hat,delta_x,delta_y,disks\n"));
    // the maps add up: sum of d_y_hat over bins = mean D_y
    let total: f64 = maps
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
        .sum();
    let dy = v["D_y"].as_f64().unwrap();
    assert!((total - dy).abs() <= 1e-9 * dy, "{total} vs {dy}");
    let o = d.run(&[
        "respond",
        &f,
        "--site",
        "5",
        "--tangential",
        "on",
        "--out",
        "one",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dcsv = std::fs::read_to_string(d.join("one/d.csv")).unwrap();
    assert!(dcsv.starts_with("id,x,y,d_x,d_y,d_theta\n"));
}

#[test]
fn cli_bad_input_gives_clear_errors_and_no_outputs() {
    let d = Dir::new("respond-bad");
    let o = d.run(&["respond", "missing.json", "--out", "res"]);
    assert_error(&o, &["reading pile file missing.json"]);
    d.write("junk.json", "{ not json");
    let o = d.run(&["respond", "junk.json", "--out", "res"]);
    assert_error(&o, &["junk.json", "not a valid pile document"]);
    let (fl, _) = settled();
    let f = write_pile_file(&d, "p.json", fl);
    let o = d.run(&["respond", &f, "--site", "8", "--out", "res"]);
    assert_error(
        &o,
        &["push site 8 is out of range", "8 floor disks", "p.json"],
    );
    let o = d.run(&["respond", &f, "--site", "middle"]);
    assert_eq!(o.status.code(), Some(2), "usage error: {}", stderr(&o));
    let g = write_pile_file(&d, "floppy.json", &floppy_pile());
    let o = d.run(&["respond", &g, "--site", "1", "--out", "res"]);
    assert_error(&o, &["floppy.json", "singular", "isopile count"]);
    assert!(
        !d.join("res").exists(),
        "no output directory after errors: {:?}",
        d.files()
    );
}

/// Ground truth (PHYSICS.md § Static linear response): the linear response
/// of a small settled pile matches the DEM's own slow push of the centre
/// floor disk (constant velocity over 20 time units, springs carried over
/// from the pile file), relaxed before and after to a kinetic energy of
/// 1e-25, divided by the push. The push is 3e-3 of the linear-regime limit,
/// so no contact opens; agreement to 1e-3 of the largest displacement.
/// Slow-ish: `cargo test --release -- --ignored`.
fn md_push_check<F: isopile::law::FrictionModel>(pile: &Pile) -> f64 {
    use isopile::dem::{Integrator, Newtonian, System};
    let n = pile.mobile.len();
    let r = push_floor_disk(pile, &params(Tangential::Auto, Prestress::On, Site::Center)).unwrap();
    let site = r.sites[0] as usize;
    let push = 3e-3 * r.linear_limit[0].expect("some contact opens");
    let dt = pile.run.dt;
    let mut sys = System::<F>::new(pile.width, &pile.mobile, &pile.floor, pile.law, 0.1);
    for c in &pile.contacts {
        let j = if c.floor { n as u32 + c.j } else { c.j };
        assert!(sys.set_spring(c.i.min(j), c.i.max(j), if c.i < j { c.s } else { -c.s }));
    }
    sys.compute_forces(0.0);
    let max_ke = |sys: &System<F>| {
        (0..n)
            .map(|i| Newtonian.kinetic_energy(sys, i))
            .fold(0.0, f64::max)
    };
    let relax = |sys: &mut System<F>, stop: f64| {
        for step in 0..5_000_000u64 {
            Newtonian.step(sys, dt);
            if step % 1000 == 0 && max_ke(sys) < stop {
                return;
            }
        }
        panic!("did not relax below {stop:e}: {:e}", max_ke(sys));
    };
    // NOTE: 1e-25 is near the round-off floor of the relaxation; the
    // leftover drift is then ~1e-12 sigma0, 1e-5 of the displacements
    let stop = 1e-25;
    relax(&mut sys, stop);
    let before: Vec<_> = sys.pos[..n].to_vec();
    let drift = (0..n)
        .map(|i| (before[i] - pile.mobile[i].center()).norm())
        .fold(0.0, f64::max);
    eprintln!("pre-push relaxation moved the disks by up to {drift:.3e} sigma0 (push {push:.3e})");
    let steps = (20.0 / dt).ceil() as usize;
    let dy = push / steps as f64;
    let floor = (n + site) as u32;
    for _ in 0..steps {
        // NOTE: the DEM gives floor disks no velocity, so the springs of the
        // pushed disk's contacts would not see its motion: add the
        // increment ds = (du_i - du_j) . t = -dy t_y by hand.
        if F::FRICTION == Friction::Frictional {
            for (i, j, s0) in sys.touching() {
                if j == floor {
                    let (iu, ju) = (i as usize, j as usize);
                    let g = isopile::geometry::contact_geometry(
                        sys.pos[iu],
                        sys.radius[iu],
                        sys.pos[ju],
                        sys.radius[ju],
                        sys.width,
                    )
                    .unwrap();
                    sys.set_spring(i, j, s0 - dy * g.t.y);
                }
            }
        }
        sys.pos[n + site].y += dy;
        Newtonian.step(&mut sys, dt);
    }
    relax(&mut sys, stop);
    let d_max = r.d[0]
        .iter()
        .map(|d| d[0].abs().max(d[1].abs()))
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (i, (x0, d)) in before.iter().zip(&r.d[0]).enumerate() {
        if r.rattlers.contains(&(i as u32)) {
            continue;
        }
        let md = (sys.pos[i] - x0) / push;
        worst = worst.max((md.x - d[0]).abs()).max((md.y - d[1]).abs());
    }
    eprintln!(
        "{:?}: MD vs linear, worst {worst:.3e} of max |d| {d_max:.3e}",
        pile.scene.friction
    );
    worst / d_max
}

#[test]
#[ignore = "slow: MD slow push; run with --release -- --ignored"]
fn linear_response_matches_a_slow_md_push_frictionless() {
    let rel = md_push_check::<isopile::law::Frictionless>(&settled().0);
    assert!(rel <= 1e-3, "{rel:e}");
}

#[test]
#[ignore = "slow: MD slow push; run with --release -- --ignored"]
fn linear_response_matches_a_slow_md_push_frictional() {
    let rel = md_push_check::<isopile::law::Frictional>(&settled().1);
    assert!(rel <= 1e-3, "{rel:e}");
}

/// The residual bound on the bundled N = 1200 piles, every site at once, for
/// every model. With the same forces, a pile at k_n = 1e9 has overlaps (and
/// so a prestress part of K relative to the material part, f_n/(l k_n) =
/// delta/l) 1000 times smaller than at k_n = 1e6: K(1e9) = 1000 K(1e6) with
/// the geometric part scaled by 1e-3, which lies between prestress on and
/// prestress off here. Both ends are checked.
#[test]
fn residual_bound_on_the_bundled_piles_and_their_stiff_limit() {
    for name in [
        "frictionless-kn1e3",
        "frictionless-kn1e6",
        "frictional-kn1e3",
        "frictional-kn1e6",
    ] {
        let pile = isopile::pile::read_pile(
            std::fs::File::open(data(&format!("piles/response-{name}.json"))).unwrap(),
        )
        .unwrap();
        let mimic_1e9 = {
            let mut p = pile.clone();
            p.law = ContactLaw {
                k_n: pile.law.k_n * 1e3,
                k_t: pile.law.k_t * 1e3,
                ..pile.law
            };
            p
        };
        for t in [Tangential::Auto, Tangential::On] {
            for pre in [Prestress::On, Prestress::Off] {
                if name.starts_with("frictional") && t == Tangential::On {
                    continue; // the same as auto
                }
                for p in [&pile, &mimic_1e9] {
                    let r = push_floor_disk(p, &params(t, pre, Site::All))
                        .unwrap_or_else(|e| panic!("{name} {t:?} {pre:?}: {e}"));
                    let res = r.diagnostics.relative_residual;
                    assert!(
                        res <= 1e-10,
                        "{name} {t:?} {pre:?} k_n {}: residual {res}",
                        p.law.k_n
                    );
                    assert!(r.d_y.iter().all(|v| v.is_finite()), "{name}");
                }
            }
        }
    }
}
