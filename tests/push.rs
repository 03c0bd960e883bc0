//! Slow-push MD against the linear solve: the ground truth of `respond`.

use crate::util::*;

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_str(&stdout(o)).unwrap()
}

/// On a settled 100-disk pile at k_n = 1e3, the MD push of 1e-3 m0/k_n,
/// relaxed to KE < 1e-24, gives the D_y of the linear solve with prestress
/// to better than 1e-4 (we see about 5e-7), and the linear solve without
/// prestress does not (off by tens of percent): the geometric part of K is
/// physics, not a detail.
#[test]
fn md_push_agrees_with_the_linear_solve_on_a_small_pile() {
    let d = Dir::new("push-small");
    for friction in ["none", "infinite"] {
        let pile = format!("{friction}.json");
        let o = d.run(&[
            "settle",
            "--n",
            "100",
            "--width",
            "10",
            "--kn",
            "1e3",
            "--seed",
            "2",
            "--friction",
            friction,
            "-o",
            &pile,
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v = json(&d.run(&[
            "push",
            &pile,
            "--push",
            "1e-6",
            "--stop-ke",
            "1e-24",
            "--format",
            "json",
        ]));
        assert_eq!(v["contacts_changed"], 0);
        let e = v["relative_error_D_y"].as_f64().unwrap();
        assert!(e < 1e-4, "{friction}: D_y error {e}");
        assert!(v["relative_error_d"].as_f64().unwrap() < 1e-3, "{v}");
        let v = json(&d.run(&[
            "push",
            &pile,
            "--push",
            "1e-6",
            "--stop-ke",
            "1e-24",
            "--prestress",
            "off",
            "--format",
            "json",
        ]));
        assert!(
            v["relative_error_D_y"].as_f64().unwrap() > 1e-2,
            "prestress off should not match: {v}"
        );
    }
    // the frictional response of the frictionless pile
    let v = json(&d.run(&[
        "push",
        "none.json",
        "--tangential",
        "on",
        "--push",
        "1e-6",
        "--stop-ke",
        "1e-24",
        "--format",
        "json",
    ]));
    assert!(v["relative_error_D_y"].as_f64().unwrap() < 1e-4, "{v}");
}

#[test]
fn push_rejects_bad_sites_and_parameters() {
    let d = Dir::new("push-bad");
    let o = d.run(&[
        "settle", "--n", "30", "--width", "6", "--kn", "1e3", "-o", "p.json", "--quiet",
    ]);
    assert!(o.status.success());
    assert_error(
        &d.run(&["push", "p.json", "--site", "6"]),
        &["push site 6 is out of range"],
    );
    assert_error(
        &d.run(&["push", "p.json", "--site", "all"]),
        &["one site at a time"],
    );
    assert_error(&d.run(&["push", "p.json", "--push=-1"]), &["push", "-1"]);
    assert_error(&d.run(&["push", "missing.json"]), &["missing.json"]);
}

/// The bundled N = 1200 response piles (slow: minutes each; run with
/// `cargo test --release -- --ignored`).
#[test]
#[ignore]
fn md_push_agrees_with_the_linear_solve_on_the_bundled_response_piles() {
    let d = Dir::new("push-bundled");
    // the centre site 29 of the frictional k_n = 1e3 pile touches no mobile
    // disk (its response is zero); site 34 does
    for (name, site) in [
        ("frictionless-kn1e3", "center"),
        ("frictional-kn1e3", "34"),
        ("frictionless-kn1e6", "center"),
        ("frictional-kn1e6", "center"),
    ] {
        let pile = data(&format!("piles/response-{name}.json"));
        let k_n: f64 = if name.ends_with("1e3") { 1e3 } else { 1e6 };
        let push = format!("{:e}", 1e-3 / k_n);
        // NOTE: the per-disk KE cannot fall below the round-off floor of the
        // positions (about 2.5e-24 at k_n = 1e3, ~1e-21 at k_n = 1e6 on these
        // piles), so the thresholds sit just above it.
        let stop = if k_n > 1e4 { "1e-20" } else { "1e-22" };
        let v = json(&d.run(&[
            "push",
            pile.to_str().unwrap(),
            "--push",
            &push,
            "--stop-ke",
            stop,
            "--site",
            site,
            "--max-time",
            "20000",
            "--format",
            "json",
        ]));
        eprintln!("{name}: {v}");
        assert_eq!(v["contacts_changed"], 0, "{name}");
        assert!(
            v["relative_error_D_y"].as_f64().unwrap() < 1e-3,
            "{name}: {v}"
        );
    }
}

/// The tradeoff table: CG converges to the direct answer as its tolerance
/// shrinks, MD rows appear, and the plot is a PNG.
#[test]
fn tradeoff_table_and_plot() {
    let d = Dir::new("tradeoff");
    let o = d.run(&[
        "settle", "--n", "60", "--width", "8", "--kn", "1e3", "--seed", "2", "-o", "p.json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = d.run(&["tradeoff", "p.json", "--plot", "t.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let err_of = |knob: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.contains(knob))
            .unwrap_or_else(|| panic!("no row {knob}: {out}"));
        line.split_whitespace()
            .rev()
            .nth(2)
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(err_of("tol 1e-4") > err_of("tol 1e-12"));
    assert!(err_of("tol 1e-12") < 1e-9, "{out}");
    assert!(err_of("no refinement") < 1e-10, "{out}");
    assert!(out.contains("stop_ke 1e-15"), "{out}");
    let png = std::fs::read(d.join("t.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        !d.files().iter().any(|f| f.contains("tmp")),
        "{:?}",
        d.files()
    );
}
