//! isopile as a library: a pile built in code gets the refusals a pile
//! file gets, from every analysis, and the helpers refuse inputs that do
//! not fit together instead of panicking.

use isopile::count::{CountParams, count};
use isopile::draw::{DrawParams, draw};
use isopile::modes::{ModesParams, soft_modes};
use isopile::pile::Pile;
use isopile::response::{ResponseParams, Site, maps, push_floor_disk};

use crate::util::settled;

/// The error of `r` in words, `Ok(())` if it succeeded.
fn words<T, E: std::fmt::Display>(r: Result<T, E>) -> Result<(), String> {
    r.map(|_| ()).map_err(|e| e.to_string())
}

/// Every analysis of `p` fails, and each error names `needle`.
fn refused_everywhere(p: &Pile, needle: &str) {
    let errors = [
        words(push_floor_disk(p, &ResponseParams::default())),
        words(count(p, &CountParams::default())),
        words(soft_modes(p, &ModesParams::default())),
        words(draw(p, &DrawParams::default())),
        words(isopile::dem::slow_push(
            p,
            &isopile::dem::PushParams::for_pile(p, 0),
        )),
        words(isopile::pile::write_pile(p, Vec::new())),
    ];
    let what = [
        "respond",
        "count",
        "modes",
        "draw",
        "slow_push",
        "write_pile",
    ];
    for (what, e) in what.iter().zip(errors) {
        let e = e.expect_err(&format!(
            "{what} accepted a pile the readers refuse ({needle})"
        ));
        assert!(e.contains(needle), "{what}: {e}");
    }
}

/// A hand edit of a pile, and what the refusal must name.
type Edit = (&'static str, fn(&mut Pile));

/// Hand-edited copies of a settled pile that `pile::check` (every reader)
/// refuses, and so must every analysis, the MD push (it blamed the time
/// step) and the writer (it wrote a NaN as `null`): NaN, negative or zero radius, a NaN position, a disk below the
/// floor, a law with k_n < 0 or NaN or a NaN spring. Before, the library
/// dropped such a disk as a rattler and answered (D_y 9.49 against 8.05),
/// or assembled a K of NaN.
#[test]
fn a_pile_built_in_code_is_validated_by_every_analysis() {
    let (fl, fr) = settled();
    let edits: [Edit; 8] = [
        ("width", |p| p.width = f64::INFINITY),
        ("width", |p| p.width = -8.0),
        ("mobile[3].radius", |p| p.mobile[3].radius = f64::NAN),
        ("mobile[3].radius", |p| p.mobile[3].radius = -0.5),
        ("mobile[3].x", |p| p.mobile[3].x = f64::NAN),
        ("below the floor", |p| p.mobile[3].y = -2.0),
        ("law.k_n", |p| p.law.k_n = -1e3),
        ("law.k_n", |p| p.law.k_n = f64::NAN),
    ];
    for (needle, edit) in &edits {
        let mut p = fl.clone();
        edit(&mut p);
        refused_everywhere(&p, needle);
    }
    let mut p = fr.clone();
    let c = p
        .contacts
        .iter_mut()
        .find(|c| c.s != 0.0)
        .expect("a spring");
    c.s = f64::NAN;
    refused_everywhere(&p, "contacts[");
}

/// The maps of a response are those of the pile it was solved on: another
/// pile (one disk more, or one moved) is refused, not binned (it panicked
/// or gave wrong maps).
#[test]
fn maps_refuse_a_response_of_another_pile() {
    let (fl, _) = settled();
    let r = push_floor_disk(
        fl,
        &ResponseParams {
            site: Site::All,
            ..ResponseParams::default()
        },
    )
    .unwrap();
    let m = maps(fl, &r).unwrap();
    assert!(m.count.iter().sum::<f64>() > 0.0);
    let mut more = fl.clone();
    let extra = more.mobile[0];
    more.mobile.push(isopile::pile::Disk {
        y: extra.y + 5.0,
        ..extra
    });
    let mut moved = fl.clone();
    moved.mobile[5].x += 1e-3;
    for other in [&more, &moved] {
        let e = maps(other, &r).unwrap_err().to_string();
        assert!(e.contains("not of this pile"), "{e}");
    }
}

/// A stop rule with no check would stop at once with the disks falling
/// (and the pile file it wrote was then refused on reading).
#[test]
fn a_stop_rule_with_no_check_is_refused() {
    use isopile::pile::{Recipe, StopRule};
    let recipe = Recipe {
        n: 12,
        width: 4,
        k_n: 1e3,
        ..Recipe::default()
    };
    let (scene, law, mut params) = recipe.resolve().unwrap();
    params.stop = StopRule {
        checks_in_a_row: 0,
        ..params.stop
    };
    let refused = |r: Result<_, isopile::dem::SettleError>| match r {
        Ok(_) => panic!("a stop rule with no check was accepted"),
        Err(e) => e.to_string(),
    };
    let e = refused(isopile::dem::settle(&scene, &law, &params, &mut |_| {}));
    assert!(e.contains("checks_in_a_row"), "{e}");
    let e = refused(isopile::form::settle(&scene, &law, &params, &mut |_| {}));
    assert!(e.contains("checks_in_a_row"), "{e}");
}

/// A right-hand side of the wrong length, and a matrix of another pattern
/// on an analysis: errors, not faer's assertions.
#[test]
fn solve_helpers_refuse_inputs_that_do_not_fit() {
    use faer::sparse::{SparseColMat, Triplet};
    use isopile::solve::{SolveParams, analyze, factorize, solve_refined};
    let m = |entries: &[(usize, usize, f64)]| {
        let t: Vec<_> = entries
            .iter()
            .map(|&(i, j, v)| Triplet::new(i, j, v))
            .collect();
        SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &t).unwrap()
    };
    let a = m(&[
        (0, 0, 4.0),
        (1, 1, 3.0),
        (2, 2, 2.0),
        (0, 1, 1.0),
        (1, 0, 1.0),
    ]);
    let other = m(&[
        (0, 0, 4.0),
        (1, 1, 3.0),
        (2, 2, 2.0),
        (1, 2, 1.0),
        (2, 1, 1.0),
    ]);
    let sp = SolveParams::default();
    let an = analyze(a.as_ref(), isopile::solve::Kind::Ldlt).unwrap();
    let e = factorize(&an, other.as_ref(), &sp)
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    assert!(e.contains("pattern"), "{e}");
    let f = factorize(&an, a.as_ref(), &sp).unwrap();
    let b = faer::Mat::<f64>::ones(2, 1);
    let e = solve_refined(&f, a.as_ref(), &b, &sp)
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    assert!(e.contains("right-hand side has 2 rows"), "{e}");
    let b = faer::Mat::<f64>::ones(3, 1);
    assert!(solve_refined(&f, a.as_ref(), &b, &sp).is_ok());
}

/// A site out of range on a pile with no floor disks says so without
/// "sites 0 to 18446744073709551615" (an underflow that panicked in debug
/// builds).
#[test]
fn a_site_out_of_range_on_a_pile_without_floor_is_named_plainly() {
    let e = isopile::response::ResponseError::SiteOutOfRange {
        site: 3,
        n_floor: 0,
    }
    .to_string();
    assert!(
        e.contains("has 0 floor disks") && !e.contains("sites 0 to"),
        "{e}"
    );
}

/// Knobs that would hide what a result says are refused: a NaN zero
/// tolerance (it called every floppy mode positive), no mode, no bin, NaN
/// solve tolerances.
#[test]
fn knobs_out_of_range_are_refused() {
    use isopile::solve::SolveParams;
    let (fl, _) = settled();
    let base = ModesParams::default();
    for (what, p) in [
        (
            "zero_tol",
            ModesParams {
                zero_tol: f64::NAN,
                ..base
            },
        ),
        ("count", ModesParams { count: 0, ..base }),
        (
            "dos_bins",
            ModesParams {
                dos_bins: 0,
                ..base
            },
        ),
        ("tol", ModesParams { tol: -1.0, ..base }),
    ] {
        let e = soft_modes(fl, &p).map(|_| ()).expect_err(what).to_string();
        assert!(e.contains(what), "{e}");
    }
    for (what, solve) in [
        (
            "pivot_tol",
            SolveParams {
                pivot_tol: f64::NAN,
                ..SolveParams::default()
            },
        ),
        (
            "max_backward_error",
            SolveParams {
                max_backward_error: f64::NAN,
                ..SolveParams::default()
            },
        ),
    ] {
        let rp = ResponseParams {
            solve,
            ..ResponseParams::default()
        };
        let e = push_floor_disk(fl, &rp)
            .map(|_| ())
            .expect_err(what)
            .to_string();
        assert!(e.contains(what), "{e}");
    }
}

/// The right-hand side of a push of a floor disk the pile does not have
/// is an error naming the floor (it panicked).
#[test]
fn a_push_of_a_floor_disk_that_is_not_there_is_refused() {
    let (fl, _) = settled();
    let k = isopile::response::stiffness_system(fl, &Default::default()).unwrap();
    let n_floor = fl.floor.len() as u32;
    assert!(k.push_rhs(n_floor - 1).is_ok());
    for site in [n_floor, u32::MAX] {
        let e = k.push_rhs(site).unwrap_err().to_string();
        assert!(
            e.contains(&format!("no floor disk {site}")) && e.contains(&format!("has {n_floor}")),
            "{e}"
        );
    }
}
