//! `isopile respond`: the stiffness, the direct solve and the floor-push
//! response, on hand-built piles with known answers and on small settled
//! piles.

use std::sync::OnceLock;

use isopile::law::{ContactLaw, Friction};
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::pile::{Disk, Origin, Pile, Recipe, write_pile};
use isopile::response::{ResponseParams, Site, push_floor_disk, push_floor_disk_unchecked};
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
    let recipe = Recipe {
        n: mobile.len(),
        width: width as u32,
        k_n: law.k_n,
        friction,
        ..Recipe::default()
    };
    Pile {
        width,
        floor,
        mobile,
        contacts: Vec::new(),
        law: ContactLaw { friction, ..law },
        origin: crate::util::hand_origin(&recipe, 1e-3),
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
    // walls in the floor list are no floor that tiles the strip: refused,
    // unless asked for as they are
    let rp = params(Tangential::Auto, Prestress::Off, Site::Index(2));
    let e = push_floor_disk(&pile, &rp).unwrap_err().to_string();
    assert!(e.contains("floor must tile the strip"), "{e}");
    let r = push_floor_disk_unchecked(&pile, &rp).unwrap();
    assert!(r.rattlers.is_empty());
    for d in &r.d[0] {
        assert!((d[0]).abs() < 1e-12 && (d[1] - 1.0).abs() < 1e-12, "{d:?}");
    }
    assert!(
        (r.d_y_sum() - m as f64).abs() < 1e-10,
        "D_y = {}",
        r.d_y_sum()
    );
    let rp = push_floor_disk_unchecked(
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
                if pile.law.friction == Friction::Frictional && t == Tangential::Off {
                    // a frictional pile (z ~ 3.2 < 4) without its tangential
                    // springs has floppy modes: an error, not a response
                    let e = push_floor_disk(pile, &rp).unwrap_err().to_string();
                    assert!(e.contains("singular") && e.contains("isopile count"), "{e}");
                    continue;
                }
                let r = push_floor_disk(pile, &rp)
                    .unwrap_or_else(|e| panic!("{:?} {t:?} {p:?}: {e}", pile.law.friction));
                assert!(
                    r.diagnostics.relative_residual <= 1e-10,
                    "residual {}",
                    r.diagnostics.relative_residual
                );
                let frictional = rp.stiffness.frictional(pile.law.friction);
                let rule = if frictional {
                    RattlerRule::Frictional
                } else {
                    RattlerRule::Frictionless
                };
                let net = ContactNetwork::from_pile(pile, rule).unwrap();
                let k =
                    stiffness::assemble(&net, &pile.law, pile.law.friction, &rp.stiffness).unwrap();
                assert_eq!(k.dofs, r.dofs);
                let dense = k.ff_dense().lu();
                for (s, &site) in r.sites.iter().enumerate() {
                    let b = nalgebra::DVector::from_vec(k.push_rhs(site).unwrap());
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
    assert_error(&o, &["reading missing.json", "No such file"]);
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
    let dt = pile.run().expect("settled").dt;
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
        pile.law.friction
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
/// every model (the README quotes the largest).
#[test]
fn residual_bound_on_the_bundled_piles() {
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
        for t in [Tangential::Auto, Tangential::On] {
            for pre in [Prestress::On, Prestress::Off] {
                if name.starts_with("frictional") && t == Tangential::On {
                    continue; // the same as auto
                }
                let r = push_floor_disk(&pile, &params(t, pre, Site::All))
                    .unwrap_or_else(|e| panic!("{name} {t:?} {pre:?}: {e}"));
                let res = r.diagnostics.relative_residual;
                assert!(res <= 1e-13, "{name} {t:?} {pre:?}: residual {res}");
                assert!(r.d_y.iter().all(|v| v.is_finite()), "{name}");
            }
        }
    }
}

/// Piles settled at k_n = 1e8: genuinely stiff (overlaps ~1e-8 sigma0, a
/// condition number 1e5 times that of the k_n = 1e3 piles) and near
/// isostatic. (frictionless, frictional), N = 24, L = 6.
fn stiff() -> &'static (Pile, Pile) {
    static PILES: OnceLock<(Pile, Pile)> = OnceLock::new();
    PILES.get_or_init(|| {
        let make = |friction| {
            let scene = Recipe {
                n: 24,
                width: 6,
                k_n: 1e8,
                friction,
                seed: 1,
                ..Recipe::default()
            };
            crate::util::dem_settle(&scene).expect("settles").pile
        };
        std::thread::scope(|sc| {
            let a = sc.spawn(|| make(Friction::Frictionless));
            let b = make(Friction::Frictional);
            (a.join().unwrap(), b)
        })
    })
}

/// On the stiff, near-isostatic piles the refined solve reaches round-off
/// and equals a dense LU solve of the same K (nalgebra, full pivoting) for
/// every site and model; the counts show the piles are (near) isostatic.
#[test]
fn stiff_near_isostatic_piles_are_solved_to_round_off() {
    use isopile::count::{CountParams, count};
    let (fl, fr) = stiff();
    for pile in [fl, fr] {
        let c = count(pile, &CountParams::default()).unwrap();
        let g = &c.rigidity;
        assert_eq!(g.floppy_modes, 0, "{g:?}");
        assert!(
            (g.self_stress_states as f64) < 0.1 * g.n_con as f64,
            "near isostatic: {g:?}"
        );
        let max_delta = pile.contacts.iter().map(|c| c.delta).fold(0.0, f64::max);
        assert!(max_delta < 1e-6, "stiff: overlaps {max_delta}");
        for t in [Tangential::Auto, Tangential::On] {
            for pre in [Prestress::On, Prestress::Off] {
                let rp = params(t, pre, Site::All);
                let r = push_floor_disk(pile, &rp).unwrap();
                let res = r.diagnostics.relative_residual;
                assert!(res <= 1e-12, "{t:?} {pre:?}: residual {res}");
                // the dense solve, from the same network and assembly
                let frictional = rp.stiffness.frictional(pile.law.friction);
                let rule = if frictional {
                    RattlerRule::Frictional
                } else {
                    RattlerRule::Frictionless
                };
                let net = ContactNetwork::from_pile(pile, rule).unwrap();
                let k =
                    stiffness::assemble(&net, &pile.law, pile.law.friction, &rp.stiffness).unwrap();
                let lu = k.ff_dense().full_piv_lu();
                for (s, &site) in r.sites.iter().enumerate() {
                    let b = nalgebra::DVector::from_vec(k.push_rhs(site).unwrap());
                    let x = lu.solve(&b).unwrap();
                    let mut num = 0.0f64;
                    let mut den = 0.0f64;
                    for (i, di) in r.d[s].iter().enumerate() {
                        for (slot, comp) in [Component::Ux, Component::Uy, Component::Theta]
                            .iter()
                            .enumerate()
                        {
                            if let Some(q) = k.dofs.dof(i as u32, *comp) {
                                num += (di[slot] - x[q]).powi(2);
                                den += x[q] * x[q];
                            }
                        }
                    }
                    let e = (num / den.max(1e-300)).sqrt();
                    assert!(e <= 1e-9, "{t:?} {pre:?} site {site}: sparse vs dense {e}");
                }
                // the forward error bound: above the error against the dense
                // solve's (which has an error of its own of ~1e-15 of K's
                // condition), yet small enough to mean something
                let bound = r.diagnostics.forward_error_bound;
                assert!(bound > 0.0 && bound <= 1e-6, "{t:?} {pre:?}: bound {bound}");
                for (s, &site) in r.sites.iter().enumerate() {
                    let b = nalgebra::DVector::from_vec(k.push_rhs(site).unwrap());
                    let x = lu.solve(&b).unwrap();
                    let mut err = 0.0f64;
                    for (i, di) in r.d[s].iter().enumerate() {
                        for (slot, comp) in [Component::Ux, Component::Uy, Component::Theta]
                            .iter()
                            .enumerate()
                        {
                            if let Some(q) = k.dofs.dof(i as u32, *comp) {
                                err = err.max((di[slot] - x[q]).abs());
                            }
                        }
                    }
                    if x.amax() == 0.0 {
                        // the site touches no load-carrying disk
                        assert_eq!(err, 0.0, "site {site}");
                        continue;
                    }
                    let e_inf = err / x.amax();
                    assert!(
                        e_inf <= bound,
                        "{t:?} {pre:?} site {site}: error {e_inf} above the bound {bound}"
                    );
                }
            }
        }
    }
}

/// K against central finite differences of the DEM's own force routine
/// (`System::compute_forces`, anchored so displacements of 1e-9 sigma0 are
/// exact), through the whole chain a command runs: the pile, its network
/// from the cell list (`ContactNetwork::from_pile`), the assembly. Springs
/// advance by ds = v_t dt exactly as the DEM advances them. On piles with
/// contacts through the periodic boundary, at k_n = 1e3 and 1e8, both
/// frictions and the frictional response of a frictionless pile.
#[test]
fn k_is_the_tangent_of_the_dem_forces_through_the_network_and_the_boundary() {
    use isopile::dem::System;
    use isopile::law::{FrictionModel, Frictional, Frictionless};
    use isopile::math::Vec2;

    fn check<F: FrictionModel>(
        pile: &Pile,
        tangential: Tangential,
        set_spin: impl Fn(&mut System<F>, usize, f64),
        what: &str,
    ) {
        let sp = StiffnessParams {
            tangential,
            prestress: Prestress::On,
        };
        let frictional = sp.frictional(pile.law.friction);
        let rule = if frictional {
            RattlerRule::Frictional
        } else {
            RattlerRule::Frictionless
        };
        let net = ContactNetwork::from_pile(pile, rule).unwrap();
        assert!(
            net.contacts.iter().any(|c| c.geom.image != 0),
            "{what}: no contact through the periodic boundary"
        );
        let k = stiffness::assemble(&net, &pile.law, pile.law.friction, &sp).unwrap();
        let kd = k.ff_dense();
        let law = isopile::law::ContactLaw {
            k_t: k.k_t,
            ..pile.law
        }
        .undamped();
        let mut base = System::<F>::from_pile(pile, law, 0.1);
        base.anchor();
        let n = k.dofs.n_dof();
        let dt = 1.0;
        let h = 1e-9
            * pile
                .contacts
                .iter()
                .map(|c| c.delta)
                .fold(0.0, f64::max)
                .min(1e-3)
            / 1e-3;
        let force_at = |q: usize, sign: f64| -> Vec<f64> {
            let mut s = base.clone();
            let (i, comp) = k.dofs.owner(q);
            let i = i as usize;
            match comp {
                Component::Ux => {
                    s.set_displacement(i, Vec2::new(sign * h, 0.0));
                    s.vel[i] = Vec2::new(sign * h / dt, 0.0);
                }
                Component::Uy => {
                    s.set_displacement(i, Vec2::new(0.0, sign * h));
                    s.vel[i] = Vec2::new(0.0, sign * h / dt);
                }
                Component::Theta => set_spin(&mut s, i, sign * h / dt),
            }
            s.compute_forces(dt);
            (0..n)
                .map(|r| {
                    let (j, c) = k.dofs.owner(r);
                    match c {
                        Component::Ux => s.force[j as usize].x,
                        Component::Uy => s.force[j as usize].y,
                        Component::Theta => F::value(s.torque[j as usize]),
                    }
                })
                .collect()
        };
        let scale = kd.amax();
        let mut worst = 0.0f64;
        for col in 0..n {
            let (p, m) = (force_at(col, 1.0), force_at(col, -1.0));
            for row in 0..n {
                let fd = -(p[row] - m[row]) / (2.0 * h);
                worst = worst.max((kd[(row, col)] - fd).abs() / scale);
            }
        }
        assert!(worst < 1e-6, "{what}: K vs finite differences {worst:e}");
    }
    let (soft_fl, soft_fr) = settled();
    let (stiff_fl, stiff_fr) = stiff();
    for (p, kn) in [(soft_fl, "1e3"), (stiff_fl, "1e8")] {
        check::<Frictionless>(
            p,
            Tangential::Auto,
            |_, _, _| {},
            &format!("frictionless {kn}"),
        );
        check::<Frictional>(
            p,
            Tangential::On,
            |s, i, w| s.spin[i] = w,
            &format!("frictional response of frictionless {kn}"),
        );
    }
    for (p, kn) in [(soft_fr, "1e3"), (stiff_fr, "1e8")] {
        check::<Frictional>(
            p,
            Tangential::Auto,
            |s, i, w| s.spin[i] = w,
            &format!("frictional {kn}"),
        );
    }
}

/// A disk with a single contact, straight above a floor disk: held by the
/// rattler rule (it could carry its weight) but floppy. The error must name
/// that disk, with or without prestress and both frictions, whatever the
/// rest of the pile holds.
#[test]
fn a_floppy_mode_is_named_by_the_disk_that_carries_it() {
    let (fl, fr) = settled();
    for base in [fl, fr] {
        let mut p = base.clone();
        // a disk on top of the highest disk, straight above it
        let (top, d) = p
            .mobile
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.y.total_cmp(&b.1.y))
            .map(|(k, d)| (k, *d))
            .unwrap();
        let r = 0.45;
        p.mobile.push(isopile::pile::Disk {
            x: d.x,
            y: d.y + d.radius + r - 1e-5,
            radius: r,
            mass: 4.0 * r * r,
        });
        if let Origin::Settled { scene, .. } = &mut p.origin {
            scene.n += 1;
        }
        let new = p.mobile.len() - 1;
        for pre in [Prestress::On, Prestress::Off] {
            let e = push_floor_disk(&p, &params(Tangential::Auto, pre, Site::Center))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&format!("moves mobile disk {new} ")),
                "{:?} {pre:?}: the floppy disk {new} (on {top}) is not named: {e}",
                p.law.friction
            );
            assert!(e.contains("floppy"), "{e}");
        }
    }
}

/// A pile whose prestress makes K indefinite while its material part is
/// rigid: the same disk in the pocket of two floor disks, pressed in by a
/// large overlap (a strong compressive prestress, f_n/l ~ k_n delta/l) at a
/// wide angle, so the geometric part -(f_n/l) t t^T beats the material
/// stiffness of the sideways mode. Reported as indefinite (negative
/// pivots), never as singular or floppy.
#[test]
fn an_indefinite_k_is_reported_as_indefinite() {
    // a big disk (radius 2) in the pocket of floor disks 2 and 3, pressed
    // in by 0.4: its sideways material stiffness 2 k_n n_x^2 = 0.11 k_n is
    // beaten by the geometric part 2 (k_n delta / l) t_x^2 = 0.36 k_n
    let law = ContactLaw::frictionless(1e4);
    let (r, delta) = (2.0, 0.4);
    let l: f64 = 0.5 + r - delta;
    let h = (l * l - 0.25).sqrt();
    let pile = hand_pile(
        8.0,
        floor_row(8),
        vec![disk(3.0, h, r)],
        law,
        Friction::Frictionless,
    );
    let on = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::On, Site::Index(2)),
    );
    let off = push_floor_disk(
        &pile,
        &params(Tangential::Auto, Prestress::Off, Site::Index(2)),
    );
    assert!(off.is_ok(), "the material part is rigid: {:?}", off.err());
    match on {
        Ok(r) => {
            assert!(
                r.diagnostics.pivots.n_negative > 0,
                "{:?}",
                r.diagnostics.pivots
            );
        }
        Err(e) => {
            let e = e.to_string();
            assert!(e.contains("indefinite") && !e.contains("floppy"), "{e}");
        }
    }
}
