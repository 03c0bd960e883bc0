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
        assert_eq!(
            v["contacts_closed_before_push"], 0,
            "a settled pile is static"
        );
        assert_eq!(
            v["contacts_opened_before_push"], 0,
            "a settled pile is static"
        );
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
    // an unpushed twin as the reference, a smooth ramp and the displacement
    // rule: the same answer, and the report says which rule stopped it
    for friction in ["none", "infinite"] {
        let v = json(&d.run(&[
            "push",
            &format!("{friction}.json"),
            "--push",
            "1e-6",
            "--reference",
            "twin",
            "--ramp-shape",
            "smooth",
            "--ramp",
            "10",
            "--stop-dx",
            "1e-7",
            "--format",
            "json",
        ]));
        assert_eq!(v["stop_rule"], "displacement", "{v}");
        assert_eq!(v["reference"], "twin", "{v}");
        assert_eq!(v["contacts_changed"], 0);
        let e = v["relative_error_D_y"].as_f64().unwrap();
        assert!(e < 1e-4, "{friction} twin: D_y error {e}");
        assert!(v["last_change_d"].as_f64().unwrap() < 1e-7, "{v}");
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
    assert_error(
        &d.run(&["push", "p.json", "--stop-dx=0"]),
        &["stop_dx", "positive"],
    );
    assert_error(
        &d.run(&["push", "p.json", "--max-time=-5"]),
        &["max_time", "positive"],
    );
    // unknown choices: clap's usage error (exit 2) lists the valid ones
    for (flag, bad, valid) in [
        ("--ramp-shape", "cubic", ["linear", "smooth"]),
        ("--reference", "old", ["relaxed", "twin"]),
    ] {
        let o = d.run(&["push", "p.json", flag, bad]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(!err.contains("panicked"), "{err}");
        for v in [bad, valid[0], valid[1]] {
            assert!(err.contains(v), "{v} not in: {err}");
        }
    }
    assert_error(&d.run(&["push", "missing.json"]), &["missing.json"]);
}

/// The bundled N = 1200 response piles at push 1e-3 m0/k_n (slow: about 4
/// CPU-minutes in all; run with `cargo test --release -- --ignored`).
///
/// Anchored (the default) the KE has no round-off floor, so three piles
/// relax to KE < 1e-22 or 1e-24 after a linear push. The frictionless
/// k_n = 1e6 pile still rings in a soft mode of period ~60 time units
/// from settling, far larger than this push: it needs an unpushed twin as
/// the reference, a smooth ramp long against that period, and the
/// displacement rule (docs/convergence.md).
#[test]
#[ignore]
fn md_push_agrees_with_the_linear_solve_on_the_bundled_response_piles() {
    let d = Dir::new("push-bundled");
    // the centre site 29 of the frictional k_n = 1e3 pile touches no mobile
    // disk (its response is zero); site 34 does
    let relaxed = |stop: &'static str| vec!["--stop-ke", stop];
    let twin = vec![
        "--reference",
        "twin",
        "--ramp-shape",
        "smooth",
        "--ramp",
        "50",
        "--stop-dx",
        "1e-6",
    ];
    for (name, site, how) in [
        ("frictionless-kn1e3", "center", relaxed("1e-22")),
        ("frictional-kn1e3", "34", relaxed("1e-22")),
        ("frictional-kn1e6", "center", relaxed("1e-24")),
        ("frictionless-kn1e6", "center", twin),
    ] {
        let pile = data(&format!("piles/response-{name}.json"));
        let k_n: f64 = if name.ends_with("1e3") { 1e3 } else { 1e6 };
        let push = format!("{:e}", 1e-3 / k_n);
        let mut args = vec![
            "push",
            pile.to_str().unwrap(),
            "--push",
            &push,
            "--site",
            site,
            "--max-time",
            "20000",
            "--format",
            "json",
        ];
        args.extend(how);
        let v = json(&d.run(&args));
        eprintln!("{name}: {v}");
        assert_eq!(v["contacts_changed"], 0, "{name}");
        // README: errors of D_y 1e-7 to 3e-6 and of d 5e-7 to 3e-5
        assert!(
            v["relative_error_D_y"].as_f64().unwrap() < 1e-5,
            "{name}: {v}"
        );
        assert!(
            v["relative_error_d"].as_f64().unwrap() < 1e-4,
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

/// A pile that is not static (a disk left in the air) moves while the MD
/// relaxes it before the push: `push` warns as `respond` does, and its
/// report counts the contacts that closed then instead of saying the
/// linear regime holds.
#[test]
fn push_on_a_pile_that_is_not_static_says_so() {
    let d = Dir::new("push-not-static");
    let (fl, _) = settled();
    let mut v: serde_json::Value = {
        let mut b = Vec::new();
        isopile::pile::write_pile(fl, &mut b).unwrap();
        serde_json::from_slice(&b).unwrap()
    };
    let mobile = v["mobile"].as_array_mut().unwrap();
    let top = mobile
        .iter()
        .map(|m| m["y"].as_f64().unwrap())
        .fold(f64::MIN, f64::max);
    let mut extra = mobile[0].clone();
    extra["y"] = serde_json::json!(top + 3.0);
    mobile.push(extra);
    let n = v["origin"]["scene"]["n"].as_u64().unwrap();
    v["origin"]["scene"]["n"] = serde_json::json!(n + 1);
    d.write("p.json", &serde_json::to_string(&v).unwrap());
    let o = d.run(&["push", "p.json", "--max-time", "200"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("not in static equilibrium"), "{err}");
    assert!(err.contains("relaxed before the push"), "{err}");
    let out = stdout(&o);
    assert!(
        out.contains("while the pile relaxed before the push"),
        "{out}"
    );
    assert!(!out.contains("the linear regime holds"), "{out}");
}
