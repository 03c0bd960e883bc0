//! `isopile modes`: the lowest eigenpairs of K against an independent
//! dense solve (nalgebra's SymmetricEigen of the assembled K), the dense
//! path against shift-invert Lanczos, a very light disk against an
//! independent generalized solve, and the CLI outputs.

use isopile::modes::{EigenSolver, Mass, ModeKind, ModesError, ModesParams, soft_modes};
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::pile::{Pile, read_pile, write_pile};
use isopile::stiffness::{Component, Stiffness, StiffnessParams, Tangential, assemble};
use nalgebra::{DMatrix, DVector};

use crate::util::{Dir, assert_error, data, settled, stderr, stdout};

fn pile(name: &str) -> Pile {
    let f = std::fs::File::open(data(&format!("piles/{name}.json"))).unwrap();
    read_pile(std::io::BufReader::new(f)).unwrap()
}

/// The assembled stiffness (default model) and the symmetric part of K_ff,
/// dense.
fn dense_k(p: &Pile) -> (Stiffness, DMatrix<f64>) {
    let sp = StiffnessParams::default();
    let rule = if sp.frictional(p.law.friction) {
        RattlerRule::Frictional
    } else {
        RattlerRule::Frictionless
    };
    let net = ContactNetwork::from_pile(p, rule).unwrap();
    let s = assemble(&net, &p.law, p.law.friction, &sp).unwrap();
    let a = s.ff_dense();
    let a = if s.symmetric {
        a
    } else {
        (&a + a.transpose()) * 0.5
    };
    (s, a)
}

/// The lowest `k` eigenvalues of K_ff by nalgebra (dense, all of them).
fn nalgebra_lowest(p: &Pile, k: usize) -> Vec<f64> {
    let (_, a) = dense_k(p);
    let mut v: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v.truncate(k);
    v
}

fn check_against_nalgebra(name: &str) {
    let p = pile(name);
    let want = nalgebra_lowest(&p, 10);
    for solver in [EigenSolver::Dense, EigenSolver::Lanczos] {
        let m = soft_modes(
            &p,
            &ModesParams {
                mass: Mass::Off,
                solver,
                ..Default::default()
            },
        )
        .unwrap();
        let worst = m
            .modes
            .iter()
            .zip(&want)
            .map(|(mode, w)| (mode.eigenvalue - w).abs() / w.abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{name} {solver:?}: largest relative difference to nalgebra over 10 modes {worst:.1e}"
        );
        for (k, (mode, w)) in m.modes.iter().zip(&want).enumerate() {
            let rel = (mode.eigenvalue - w).abs() / w.abs();
            assert!(
                rel <= 1e-8,
                "{name} {solver:?} mode {k}: {} vs nalgebra {w} (rel {rel:e})",
                mode.eigenvalue
            );
            assert_eq!(mode.kind, ModeKind::Positive);
        }
    }
}

#[test]
fn lowest_eigenvalues_match_nalgebra_on_the_structure_pile() {
    check_against_nalgebra("structure-frictionless-kn1e4");
}

#[test]
fn lowest_eigenvalues_match_nalgebra_on_a_frictionless_response_pile() {
    check_against_nalgebra("response-frictionless-kn1e6");
}

// NOTE: nalgebra's unblocked dense eigensolver takes about a minute on the
// 3600-dof frictional piles; run with `cargo test --release -- --ignored`.
#[test]
#[ignore]
fn lowest_eigenvalues_match_nalgebra_on_every_response_pile() {
    for name in [
        "response-frictionless-kn1e3",
        "response-frictional-kn1e3",
        "response-frictional-kn1e6",
    ] {
        check_against_nalgebra(name);
    }
}

#[test]
fn dense_and_lanczos_agree_with_mass_and_tangential_springs() {
    // frictional response of a frictionless pile: 3 dofs per disk, M on
    let p = pile("structure-frictionless-kn1e4");
    let run = |solver| {
        soft_modes(
            &p,
            &ModesParams {
                count: 8,
                solver,
                stiffness: StiffnessParams {
                    tangential: Tangential::On,
                    ..Default::default()
                },
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (d, l) = (run(EigenSolver::Dense), run(EigenSolver::Lanczos));
    assert!(d.frictional && d.n_dof == 1200);
    for (a, b) in d.modes.iter().zip(&l.modes) {
        assert!((a.eigenvalue - b.eigenvalue).abs() <= 1e-9 * a.eigenvalue.abs());
        // same shape up to sign: |<a, M b>| = 1 (M = masses, inertia)
        let dot: f64 = a
            .shape
            .iter()
            .zip(&b.shape)
            .zip(&p.mobile)
            .map(|((x, y), disk)| {
                disk.mass * (x[0] * y[0] + x[1] * y[1])
                    + 0.5 * disk.mass * disk.radius * disk.radius * x[2] * y[2]
            })
            .sum();
        assert!((dot.abs() - 1.0).abs() < 1e-6, "overlap {dot}");
        let s: f64 = a.share.iter().sum();
        assert!((s - 1.0).abs() < 1e-12 && a.participation > 0.0 && a.participation <= 1.0);
        assert_eq!(a.push_overlap.is_some(), b.push_overlap.is_some());
    }
    // the whole basis carries all of d: the dense path can check it
    let all = soft_modes(
        &p,
        &ModesParams {
            count: 1200,
            solver: EigenSolver::Dense,
            stiffness: StiffnessParams {
                tangential: Tangential::On,
                ..Default::default()
            },
            ..Default::default()
        },
    )
    .unwrap();
    let captured = all.push.as_ref().unwrap().captured;
    assert!(
        (captured - 1.0).abs() < 1e-9,
        "all modes carry {captured} of d"
    );
    let dos = all.dos.as_ref().unwrap();
    assert_eq!(
        dos.counts.iter().sum::<usize>() + dos.n_zero + dos.n_negative,
        1200
    );
}

#[test]
fn cli_json_keys_and_out_files() {
    let dir = Dir::new("modes-cli");
    let pile = data("piles/structure-frictionless-kn1e4.json");
    let o = dir.run(&[
        "modes",
        pile.to_str().unwrap(),
        "--mass",
        "off",
        "--count",
        "4",
        "--format",
        "json",
        "--out",
        "out",
    ]);
    assert!(o.status.success(), "{}", crate::util::stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let ev: Vec<f64> = serde_json::from_value(v["eigenvalues"].clone()).unwrap();
    assert_eq!(ev.len(), 4);
    assert!(ev.windows(2).all(|w| w[0] <= w[1]), "ascending: {ev:?}");
    assert_eq!(v["participation"].as_array().unwrap().len(), 4);
    assert_eq!(v["push_overlap"].as_array().unwrap().len(), 4);
    for f in ["modes.csv", "modes.vtp", "dos.csv", "dos.png"] {
        assert!(dir.join("out").join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("out/modes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    let o = dir.run(&["modes", pile.to_str().unwrap(), "--site", "all"]);
    assert_error(&o, &["one site"]);
    let o = dir.run(&["modes", pile.to_str().unwrap(), "--site", "99"]);
    assert_error(&o, &["out of range"]);
}

/// The lowest `k` eigenvalues of K v = lambda M v by nalgebra, each with
/// the relative accuracy of the reduction used: lambda = 1 / mu with mu the
/// eigenvalues of B = M^{1/2} K^{-1} M^{1/2} (K positive definite). mu_max
/// = 1 / lambda_min is resolved to about n eps ||B|| absolute, so the low
/// lambda to about n eps cond(K) relative, whatever the masses; the badly
/// scaled M^{-1/2} K M^{-1/2} would lose the digits the tool is tested for.
fn generalized_lowest(p: &Pile, k: usize) -> (Vec<f64>, f64) {
    let (s, a) = dense_k(p);
    let n = a.nrows();
    let m = DVector::from_fn(n, |q, _| {
        let (i, c) = s.dofs.owner(q);
        let d = &p.mobile[i as usize];
        match c {
            Component::Theta => 0.5 * d.mass * d.radius * d.radius,
            _ => d.mass,
        }
    });
    let ev = a.clone().symmetric_eigenvalues();
    let (lo, hi) = (ev.min(), ev.max());
    assert!(lo > 0.0, "K must be positive definite here: lowest {lo}");
    let kinv = a.cholesky().expect("K positive definite").inverse();
    let sq = m.map(f64::sqrt);
    let b = DMatrix::from_fn(n, n, |i, j| sq[i] * kinv[(i, j)] * sq[j]);
    let b = (&b + b.transpose()) * 0.5;
    let mut lambda: Vec<f64> = b
        .symmetric_eigenvalues()
        .iter()
        .map(|mu| 1.0 / mu)
        .collect();
    lambda.sort_by(|a, b| a.total_cmp(b));
    lambda.truncate(k);
    (lambda, 10.0 * n as f64 * f64::EPSILON * hi / lo)
}

/// One interior disk of `p` made `factor` times lighter, and its index.
fn with_light_disk(p: &Pile, factor: f64) -> (Pile, u32) {
    let (s, _) = dense_k(p);
    // the disk with the largest K_xx: well inside the network
    let (q, _) = (0..s.dofs.n_dof())
        .filter(|&q| s.dofs.owner(q).1 == Component::Ux)
        .map(|q| (q, s.ff_dense()[(q, q)]))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let i = s.dofs.owner(q).0;
    let mut light = p.clone();
    light.mobile[i as usize].mass *= factor;
    (light, i)
}

#[test]
fn a_light_disk_keeps_accurate_eigenvalues_and_no_false_zero_modes() {
    // frictionless (x, y) and frictional (x, y, theta with I = m R^2 / 2)
    for (name, base) in [("frictionless", &settled().0), ("frictional", &settled().1)] {
        let (p, disk) = with_light_disk(base, 1e-8);
        let (want, slack) = generalized_lowest(&p, 8);
        for solver in [EigenSolver::Dense, EigenSolver::Lanczos] {
            let m = soft_modes(
                &p,
                &ModesParams {
                    count: 8,
                    solver,
                    ..Default::default()
                },
            )
            .unwrap();
            // badly scaled: lambda_scale over 1e8 times the lowest mode
            assert!(m.lambda_scale > 1e8 * want[0], "{name}: {}", m.lambda_scale);
            let w = m.scaling.as_ref().expect("a scaling warning");
            assert_eq!(w.disk, disk, "{name} {solver:?}: {w}");
            for (k, (mode, w)) in m.modes.iter().zip(&want).enumerate() {
                let rel = (mode.eigenvalue - w).abs() / w;
                eprintln!(
                    "{name} {solver:?} mode {k}: {:.12e} vs {w:.12e}, rel {rel:.1e}, residual {:.1e}",
                    mode.eigenvalue, mode.residual
                );
                assert_eq!(mode.kind, ModeKind::Positive, "{name} {solver:?} mode {k}");
                assert!(
                    rel <= mode.residual + slack,
                    "{name} {solver:?} mode {k}: {} vs {w}: rel {rel:e} above its residual {:e}",
                    mode.eigenvalue,
                    mode.residual
                );
                // the bound says something: a few digits at least
                assert!(mode.residual < 1e-2, "{name} {solver:?} mode {k}");
            }
            if solver == EigenSolver::Dense {
                assert_eq!((m.spectrum_zero, m.spectrum_negative), (Some(0), Some(0)));
                let dos = m.dos.as_ref().unwrap();
                assert_eq!((dos.n_zero, dos.n_negative), (0, 0));
            }
        }
        // the same pile with equal masses has no warning
        let m = soft_modes(base, &ModesParams::default()).unwrap();
        assert!(m.scaling.is_none(), "{name}: {:?}", m.scaling);
    }
}

#[test]
fn a_mass_below_round_off_is_refused_and_never_printed() {
    let (p, disk) = with_light_disk(&settled().0, 1e-300);
    let e = soft_modes(&p, &ModesParams::default()).unwrap_err();
    assert!(
        matches!(e, ModesError::MassRange { disk: d, .. } if d == disk),
        "{e}"
    );
    // K alone does not care
    let off = soft_modes(
        &p,
        &ModesParams {
            mass: Mass::Off,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        off.modes
            .iter()
            .all(|m| m.eigenvalue.is_finite() && m.residual.is_finite())
    );
    // the CLI: exit 1 naming the disk, no number printed; a light disk warns
    let dir = Dir::new("modes-light");
    for (file, pile) in [
        ("tiny.json", &p),
        ("light.json", &with_light_disk(&settled().0, 1e-8).0),
    ] {
        let mut buf = Vec::new();
        write_pile(pile, &mut buf).unwrap();
        dir.write(file, std::str::from_utf8(&buf).unwrap());
    }
    for solver in ["dense", "lanczos"] {
        let o = dir.run(&["modes", "tiny.json", "--solver", solver]);
        assert_error(&o, &[&format!("mobile disk {disk}"), "--mass off"]);
        assert!(stdout(&o).is_empty(), "{}", stdout(&o));
        let o = dir.run(&[
            "modes",
            "light.json",
            "--solver",
            solver,
            "--format",
            "json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("badly scaled")
                && stderr(&o).contains(&format!("mobile disk {disk}")),
            "{}",
            stderr(&o)
        );
        // every eigenvalue and residual a number (JSON writes null for a
        // non-finite one), every mode positive
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        for key in ["eigenvalues", "residual"] {
            let x = v[key].as_array().unwrap();
            assert!(
                x.len() == 10 && x.iter().all(|x| x.is_f64()),
                "{key}: {x:?}"
            );
        }
        assert!(
            v["kind"]
                .as_array()
                .unwrap()
                .iter()
                .all(|k| k == "positive"),
            "{}",
            v["kind"]
        );
    }
}

#[test]
fn auto_hands_a_badly_scaled_pile_to_lanczos() {
    // a disk 1e-15 times lighter: the dense solve resolves eigenvalues only
    // to ~1e-16 lambda_scale, about the size of the lowest mode
    let (p, _) = with_light_disk(&settled().0, 1e-15);
    let (want, _) = generalized_lowest(&p, 3);
    let m = soft_modes(
        &p,
        &ModesParams {
            count: 3,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        matches!(m.solver, isopile::modes::SolverUsed::Lanczos { .. }),
        "{:?}",
        m.solver
    );
    assert!(m.scaling.is_some());
    for (mode, w) in m.modes.iter().zip(&want) {
        let rel = (mode.eigenvalue - w).abs() / w;
        assert!(rel < 1e-6, "{} vs {w}: rel {rel:e}", mode.eigenvalue);
        assert_eq!(mode.kind, ModeKind::Positive);
    }
}

/// A disk standing exactly upright on one floor disk, prestress off: K =
/// diag(0, k_n) in (u_x, u_y), so the modes are 0 and k_n / m, exactly.
/// The zero u_x entry was not stored, so the shift of shift-invert Lanczos
/// could not reach it and every shift failed as singular; both solvers
/// must find the zero mode and k_n / m (m = d^2 = 1).
#[test]
fn a_dof_no_contact_stiffens_is_a_zero_mode_for_both_solvers() {
    let dir = Dir::new("modes-upright");
    std::fs::write(
        dir.join("p.csv"),
        "# width=4\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n3.5,0,0.5,1\n\
         1.5,0.9999,0.5,0\n",
    )
    .unwrap();
    for solver in ["dense", "lanczos"] {
        let o = dir.run(&[
            "modes",
            "p.csv",
            "--prestress",
            "off",
            "--solver",
            solver,
            "--import-kn",
            "1e4",
            "--format",
            "json",
        ]);
        assert!(o.status.success(), "{solver}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let ev: Vec<f64> = serde_json::from_value(v["eigenvalues"].clone()).unwrap();
        assert_eq!(ev.len(), 2, "{solver}: {ev:?}");
        assert!(ev[0].abs() <= 1e-9, "{solver}: zero mode {:e}", ev[0]);
        assert!((ev[1] - 1e4).abs() <= 1e-9 * 1e4, "{solver}: {:e}", ev[1]);
    }
}

/// An indefinite K is warned about on stderr, as `respond` does, not only
/// counted in the report: the frictional k_n = 1e6 pile without tangential
/// springs has 6 negative eigenvalues under its prestress (nalgebra's
/// count below), none with the prestress off.
#[test]
fn an_indefinite_stiffness_is_warned_about() {
    let dir = Dir::new("modes-indefinite");
    let p = data("piles/response-frictional-kn1e6.json");
    let p = p.to_str().unwrap();
    let q = pile("response-frictional-kn1e6");
    let net = ContactNetwork::from_pile(&q, RattlerRule::Frictionless).unwrap();
    let sp = StiffnessParams {
        tangential: Tangential::Off,
        ..StiffnessParams::default()
    };
    let s = assemble(&net, &q.law, q.law.friction, &sp).unwrap();
    let negative = nalgebra::SymmetricEigen::new(s.ff_dense())
        .eigenvalues
        .iter()
        .filter(|&&l| l < 0.0)
        .count();
    let o = dir.run(&["modes", p, "--tangential", "off", "--mass", "off"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "indefinite: {negative} negative eigenvalue(s) in the whole spectrum"
        )),
        "nalgebra counts {negative}: {}",
        stderr(&o)
    );
    let o = dir.run(&[
        "draw",
        p,
        "--what",
        "mode",
        "--tangential",
        "off",
        "-o",
        "m.svg",
    ]);
    assert!(stderr(&o).contains("indefinite"), "{}", stderr(&o));
    let o = dir.run(&["modes", p, "--tangential", "off", "--prestress", "off"]);
    assert!(!stderr(&o).contains("indefinite"), "{}", stderr(&o));
}
