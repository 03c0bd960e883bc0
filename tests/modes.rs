//! `isopile modes`: the lowest eigenpairs of K against an independent
//! dense solve (nalgebra's SymmetricEigen of the assembled K), the dense
//! path against shift-invert Lanczos, and the CLI outputs.

use isopile::modes::{EigenSolver, Mass, ModeKind, ModesParams, soft_modes};
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::pile::{Pile, read_pile};
use isopile::stiffness::{StiffnessParams, Tangential, assemble};

use crate::util::{Dir, assert_error, data, stdout};

fn pile(name: &str) -> Pile {
    let f = std::fs::File::open(data(&format!("piles/{name}.json"))).unwrap();
    read_pile(std::io::BufReader::new(f)).unwrap()
}

/// The lowest `k` eigenvalues of K_ff by nalgebra (dense, all of them).
fn nalgebra_lowest(p: &Pile, k: usize) -> Vec<f64> {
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
