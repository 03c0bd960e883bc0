//! Hostile and everyday-messy inputs across every command (issue 11): each
//! refusal must exit 1 (2 for a usage error), name the file and the field
//! or line and the value, and leave the directory exactly as it was: no
//! partial output, no temporary file, no replaced file. Warnings go on with
//! exit 0. Every case runs in a fresh directory holding an `OLD` file at
//! the output path, so "intact" is checked byte for byte.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

use isopile::law::Friction;
use isopile::pile::{Pile, Recipe, write_pile};
use serde_json::{Value, json};

use crate::util::*;

// ---- the harness ----

/// Every file and directory under `root` with its content (directories
/// as `None`).
fn snapshot(root: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            let rel = p.strip_prefix(root).unwrap().to_path_buf();
            if m.is_dir() {
                out.insert(rel, None);
                stack.push(p);
            } else if m.is_file() {
                out.insert(rel, Some(std::fs::read(&p).unwrap_or_default()));
            } else {
                // a FIFO or a link: its kind, not its content (reading a
                // FIFO would block)
                out.insert(rel, Some(format!("{:?}", m.file_type()).into_bytes()));
            }
        }
    }
    out
}

/// Run and expect a refusal: exit `code`, no panic, every needle in
/// stderr, and the directory unchanged.
#[track_caller]
fn refuse_with(d: &Dir, code: i32, args: &[&str], needles: &[&str]) {
    let before = snapshot(&d.path);
    let o = d.run(args);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(code),
        "{args:?}: expected exit {code}, stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: panic: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}: {err}");
    }
    let after = snapshot(&d.path);
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>(),
        "{args:?}: files appeared or vanished"
    );
    for (k, v) in &before {
        assert_eq!(v, &after[k], "{args:?}: {} changed", k.display());
    }
}

#[track_caller]
fn refuse(d: &Dir, args: &[&str], needles: &[&str]) {
    refuse_with(d, 1, args, needles)
}

/// Run and expect success with every needle in stderr (warnings, notes).
#[track_caller]
fn accept(d: &Dir, args: &[&str], needles: &[&str]) -> Output {
    let o = d.run(args);
    let err = stderr(&o);
    assert!(o.status.success(), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: panic: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}: {err}");
    }
    o
}

/// A directory with `name` holding `text` and an old output `out.json`.
fn dir_with(name: &str, file: &str, text: &str) -> Dir {
    let d = Dir::new(name);
    d.write(file, text);
    d.write("out.json", "OLD");
    d
}

// ---- the piles the cases start from ----

fn settled(friction: Friction) -> Pile {
    let scene = Recipe {
        n: 30,
        width: 6,
        k_n: 1e3,
        friction,
        seed: 4,
        ..Recipe::default()
    };
    crate::util::dem_settle(&scene).unwrap().pile
}

fn piles() -> &'static (Pile, Pile) {
    static P: OnceLock<(Pile, Pile)> = OnceLock::new();
    P.get_or_init(|| {
        (
            settled(Friction::Frictionless),
            settled(Friction::Frictional),
        )
    })
}

fn json_of(p: &Pile) -> Value {
    let mut b = Vec::new();
    write_pile(p, &mut b).unwrap();
    serde_json::from_slice(&b).unwrap()
}

fn frictionless() -> Value {
    json_of(&piles().0)
}

fn frictional() -> Value {
    json_of(&piles().1)
}

/// The version-1 file of the pile of version-2 file `v`: a flat scene
/// (the recipe of its parts, the optional values left to their defaults,
/// which the test piles use), the law without its friction, the run.
fn to_v1(v: &Value) -> Value {
    let mut v = v.clone();
    let o = v["origin"].clone();
    let (sc, st, law) = (&o["scene"], &o["settle"], v["law"].clone());
    let scene = json!({
        "n": sc["n"], "width": sc["width"], "k_n": law["k_n"], "friction": law["friction"],
        "dynamics": st["dynamics"], "init": sc["init"], "seed": sc["seed"],
        "stop_ke": st["stop_ke"], "dt": null, "max_time": st["max_time"], "k_t": null,
        "gamma_n": null, "gamma_t": null, "gamma": null, "finish": st["finish"],
        "finish_from": null, "integrator": st["integrator"], "implicit_tol": null,
    });
    let m = v.as_object_mut().unwrap();
    m.remove("origin");
    m["law"].as_object_mut().unwrap().remove("friction");
    m.insert("version".into(), Value::from(1));
    m.insert("scene".into(), scene);
    m.insert("run".into(), o["run"].clone());
    v
}

fn text(v: &Value) -> String {
    serde_json::to_string_pretty(v).unwrap()
}

/// Refuse `pile` (a JSON document) in every command that reads piles.
#[track_caller]
fn refused_everywhere(name: &str, v: &Value, needles: &[&str]) {
    let d = dir_with(name, "p.json", &text(v));
    let mut all = vec!["p.json"];
    all.extend_from_slice(needles);
    for cmd in [
        vec!["info", "p.json"],
        vec!["respond", "p.json", "--out", "r"],
        vec!["count", "p.json", "--out", "c"],
        vec!["push", "p.json"],
        vec!["export", "p.json", "--to", "mtx", "-o", "e"],
        vec!["tradeoff", "p.json", "--no-md"],
    ] {
        refuse(&d, &cmd, &all);
    }
}

fn floor_mut(v: &mut Value) -> &mut Vec<Value> {
    v["floor"].as_array_mut().unwrap()
}

fn mobile_mut(v: &mut Value) -> &mut Vec<Value> {
    v["mobile"].as_array_mut().unwrap()
}

fn contacts_mut(v: &mut Value) -> &mut Vec<Value> {
    v["contacts"].as_array_mut().unwrap()
}

// ---- pile files: the floor ----

#[test]
fn a_floor_disk_listed_twice_is_refused() {
    let mut v = frictionless();
    let f = floor_mut(&mut v)[2].clone();
    floor_mut(&mut v).push(f);
    refused_everywhere("floor-twice", &v, &["floor[2]", "floor[6]", "listed twice"]);
}

#[test]
fn overlapping_floor_disks_are_refused() {
    let mut v = frictionless();
    floor_mut(&mut v)[3]["x"] = Value::from(3.2);
    refused_everywhere("floor-overlap", &v, &["floor[2]", "floor[3]", "overlap"]);
}

#[test]
fn a_gap_in_the_floor_is_refused() {
    let mut v = frictionless();
    floor_mut(&mut v).remove(4);
    // the contacts naming floor disk 5 now point past the end
    contacts_mut(&mut v).retain(|c| !(c["floor"] == true && c["j"].as_u64() >= Some(4)));
    refused_everywhere("floor-gap", &v, &["floor[3]", "floor[4]", "gap"]);
}

#[test]
fn a_width_the_floor_does_not_cover_is_refused() {
    let mut v = frictionless();
    v["width"] = Value::from(8.0);
    v["origin"]["scene"]["width"] = Value::from(8);
    refused_everywhere(
        "floor-width",
        &v,
        &["does not cover the width 8", "floor[5]", "floor[0]"],
    );
}

#[test]
fn a_strip_narrower_than_two_diameters_is_refused() {
    let mut v = frictionless();
    v["width"] = Value::from(1.5);
    refused_everywhere(
        "narrow",
        &v,
        &["field `width`", "twice the largest diameter", "1.5"],
    );
}

#[test]
fn a_mobile_disk_below_the_floor_is_refused() {
    let mut v = frictionless();
    mobile_mut(&mut v)[7]["y"] = Value::from(-0.25);
    refused_everywhere("below", &v, &["mobile[7]", "below the floor", "-0.25"]);
}

// ---- pile files: numbers and the law ----

#[test]
fn a_version_1_law_that_disagrees_with_the_scene_is_refused() {
    let v1 = to_v1(&frictionless());
    let d = dir_with("v1-good", "p.json", &text(&v1));
    accept(&d, &["info", "p.json"], &[]);
    let mut v = v1;
    v["law"]["k_n"] = Value::from(5e3);
    refused_everywhere("law", &v, &["law.k_n", "5000.0", "scene"]);
}

#[test]
fn a_scene_n_that_disagrees_with_the_disks_is_refused() {
    let mut v = frictionless();
    v["origin"]["scene"]["n"] = Value::from(31);
    refused_everywhere("scene-n", &v, &["origin.scene.n", "31"]);
    let mut v = to_v1(&frictionless());
    v["scene"]["n"] = Value::from(31);
    refused_everywhere("scene-n-v1", &v, &["field `scene.n`", "31"]);
}

#[test]
fn settle_parameters_out_of_range_are_refused() {
    let mut v = frictionless();
    v["origin"]["settle"]["dt"] = Value::from(-1.0);
    refused_everywhere("settle-dt", &v, &["origin.settle.dt", "-1.0"]);
    let mut v = frictionless();
    v["origin"]["settle"]["stop"]["checks_in_a_row"] = Value::from(0);
    refused_everywhere("settle-stop", &v, &["origin.settle.stop.checks_in_a_row"]);
}

#[test]
fn a_tiny_radius_is_named_as_a_radius() {
    let mut v = frictionless();
    mobile_mut(&mut v)[3]["radius"] = Value::from(1e-300);
    refused_everywhere("tiny-r", &v, &["mobile[3].radius", "1e-300"]);
}

#[test]
fn a_negative_radius_is_refused() {
    let mut v = frictionless();
    mobile_mut(&mut v)[17]["radius"] = Value::from(-0.45);
    refused_everywhere("neg-r", &v, &["mobile[17].radius", "-0.45", "positive"]);
}

#[test]
fn huge_coordinates_are_refused() {
    for (k, y) in [(0, 1e12), (1, 1e300)] {
        let mut v = frictionless();
        mobile_mut(&mut v)[k]["y"] = Value::from(y);
        refused_everywhere(
            &format!("huge-{k}"),
            &v,
            &[&format!("mobile[{k}].y"), "at most"],
        );
    }
}

#[test]
fn extreme_stiffness_is_refused() {
    for (k, k_n) in [(0, 1e300), (1, 1e-300)] {
        let mut v = frictionless();
        v["law"]["k_n"] = Value::from(k_n);
        refused_everywhere(&format!("kn-{k}"), &v, &["k_n", &format!("{k_n:?}")]);
    }
}

#[test]
fn an_x_outside_the_strip_is_refused() {
    let mut v = frictionless();
    mobile_mut(&mut v)[4]["x"] = Value::from(7.5);
    refused_everywhere("x-out", &v, &["mobile[4].x", "7.5", "periodic strip"]);
}

#[test]
fn an_empty_pile_is_refused() {
    let mut v = frictionless();
    mobile_mut(&mut v).clear();
    contacts_mut(&mut v).clear();
    refused_everywhere("empty", &v, &["field `mobile`", "empty"]);
}

#[test]
fn a_truncated_pile_file_is_refused() {
    let t = text(&frictionless());
    let d = dir_with("trunc", "p.json", &t[..t.len() / 2]);
    refuse(
        &d,
        &["info", "p.json"],
        &["p.json", "not a valid pile document", "line"],
    );
    refuse(
        &d,
        &["respond", "p.json"],
        &["p.json", "not a valid pile document"],
    );
}

#[test]
fn an_unknown_version_is_refused() {
    let mut v = frictionless();
    v["version"] = Value::from(7);
    refused_everywhere("version", &v, &["field `version`", "7"]);
}

#[test]
fn a_contact_index_out_of_range_is_refused() {
    let mut v = frictionless();
    contacts_mut(&mut v)[0]["j"] = Value::from(999);
    refused_everywhere("idx", &v, &["contacts[0].j", "999"]);
}

// ---- pile files: stored contacts against the geometry ----

#[test]
fn a_stored_contact_whose_disks_do_not_touch_is_refused() {
    let mut v = frictionless();
    // a floor contact re-pointed at the floor disk on the far side
    let k = contacts_mut(&mut v)
        .iter()
        .position(|c| c["floor"] == true)
        .unwrap();
    let j = contacts_mut(&mut v)[k]["j"].as_u64().unwrap();
    contacts_mut(&mut v)[k]["j"] = Value::from((j + 3) % 6);
    refused_everywhere("no-touch", &v, &[&format!("contacts[{k}]"), "do not touch"]);
}

#[test]
fn a_stored_overlap_that_disagrees_with_the_positions_is_refused() {
    let mut v = frictionless();
    let d = contacts_mut(&mut v)[5]["delta"].as_f64().unwrap();
    contacts_mut(&mut v)[5]["delta"] = Value::from(d * 1.5);
    refused_everywhere(
        "delta",
        &v,
        &["contacts[5].delta", "disagrees", "beyond round-off"],
    );
}

#[test]
fn a_wrong_periodic_image_is_refused() {
    let mut v = frictionless();
    contacts_mut(&mut v)[2]["image"] = Value::from(3);
    refused_everywhere("image", &v, &["contacts[2]", "image"]);
}

#[test]
fn a_pair_stored_twice_is_refused() {
    let mut v = frictional();
    let c = contacts_mut(&mut v)[1].clone();
    contacts_mut(&mut v).push(c);
    refused_everywhere("twice", &v, &["contacts[1]", "same pair"]);
}

#[test]
fn a_spring_on_a_frictionless_pile_is_refused() {
    let mut v = frictionless();
    contacts_mut(&mut v)[0]["s"] = Value::from(1e-4);
    refused_everywhere("spring", &v, &["contacts[0]", "frictionless", "0.0001"]);
}

#[test]
fn a_frictional_pair_with_no_stored_spring_is_a_warning_with_counts() {
    let mut v = frictional();
    contacts_mut(&mut v).remove(3);
    let d = dir_with("missing-spring", "p.json", &text(&v));
    for cmd in [
        vec!["info", "p.json"],
        vec!["respond", "p.json"],
        vec!["count", "p.json"],
    ] {
        accept(&d, &cmd, &["p.json", "1 overlapping pair(s)", "s = 0"]);
    }
}

// ---- equilibrium and honest verdicts ----

#[test]
fn respond_and_count_warn_about_a_pile_that_is_not_static() {
    let mut v = frictionless();
    for m in mobile_mut(&mut v) {
        let w = m["mass"].as_f64().unwrap();
        m["mass"] = Value::from(2.0 * w);
    }
    let d = dir_with("not-static", "p.json", &text(&v));
    for cmd in [vec!["respond", "p.json"], vec!["count", "p.json"]] {
        accept(&d, &cmd, &["p.json", "not in static equilibrium", "m0 g"]);
    }
    let o = accept(&d, &["respond", "p.json", "--format", "json"], &[]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["max_force_imbalance"].as_f64().unwrap() > 0.5, "{j}");
    assert_eq!(j["static"], false);
    // the settled pile itself is static and says so
    let d = dir_with("static", "p.json", &text(&frictionless()));
    let o = accept(&d, &["respond", "p.json", "--format", "json"], &[]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["max_force_imbalance"].as_f64().unwrap() < 1e-5, "{j}");
    assert!(!stderr(&o).contains("equilibrium"));
}

#[test]
fn count_refuses_disks_in_the_air() {
    let mut v = frictionless();
    for m in mobile_mut(&mut v) {
        let y = m["y"].as_f64().unwrap();
        m["y"] = Value::from(y + 10.0);
    }
    contacts_mut(&mut v).clear();
    let d = dir_with("air", "p.json", &text(&v));
    refuse(
        &d,
        &["count", "p.json"],
        &["p.json", "no mobile degree of freedom", "in the air"],
    );
    refuse(
        &d,
        &["respond", "p.json"],
        &["p.json", "no degrees of freedom"],
    );
}

#[test]
fn count_refuses_a_single_unheld_disk() {
    let csv =
        "# width=3\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n1.3,0.95,0.45,0\n";
    let d = dir_with("one", "p.csv", csv);
    refuse(
        &d,
        &["count", "p.csv"],
        &["p.csv", "no mobile degree of freedom"],
    );
}

// ---- LAMMPS dumps ----

fn dump_frame(p: &Pile, timestep: u64, dy: f64, extra: &str) -> String {
    let atoms: Vec<(u32, f64, f64, f64)> = p
        .mobile
        .iter()
        .map(|d| (1, d.x, d.y + dy, d.radius))
        .chain(p.floor.iter().map(|d| (2, d.x, d.y, d.radius)))
        .collect();
    let mut s = format!(
        "ITEM: TIMESTEP\n{timestep}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp ff pp\n0 {:?}\n-0.5 40\n-0.5 0.5\nITEM: ATOMS id type x y z radius\n",
        atoms.len(),
        p.width
    );
    for (k, (t, x, y, r)) in atoms.iter().enumerate() {
        s += &format!("{} {t} {x:?} {y:?} 0 {r:?}\n", k + 1);
    }
    s + extra
}

#[test]
fn a_multi_frame_dump_is_read_at_its_last_frame_and_says_so() {
    let p = &piles().0;
    // frame 1: the disks higher up, in the air; frame 2: the settled pile
    let text = dump_frame(p, 0, 5.0, "") + &dump_frame(p, 90000, 0.0, "");
    let d = dir_with("frames", "p.dump", &text);
    let o = accept(
        &d,
        &["count", "p.dump", "--floor-type", "2", "--format", "json"],
        &[
            "p.dump",
            "2 frames",
            "the last",
            "timestep 90000",
            "--frame",
        ],
    );
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let n_mm = j["piles"][0]["n_mm"].as_u64().unwrap() as usize;
    let want = p.contacts.iter().filter(|c| !c.floor).count();
    assert_eq!(n_mm, want, "the last frame is the settled pile");
    // the first frame, asked for, is a pile in the air
    refuse(
        &d,
        &["count", "p.dump", "--floor-type", "2", "--frame", "first"],
        &["no mobile degree of freedom"],
    );
    refuse(
        &d,
        &["info", "p.dump", "--floor-type", "2", "--frame", "3"],
        &["p.dump", "--frame 3", "2 frame(s)"],
    );
    refuse_with(
        &d,
        2,
        &["info", "p.dump", "--frame", "0"],
        &["counted from 1"],
    );
}

#[test]
fn dump_rows_beyond_or_short_of_the_count_are_refused() {
    let p = &piles().0;
    let good = dump_frame(p, 0, 0.0, "");
    let n = p.mobile.len() + p.floor.len();
    let extra = good.clone() + &format!("{} 1 2.5 9.0 0 0.45\n", n + 1);
    let d = dir_with("rows", "more.dump", &extra);
    refuse(
        &d,
        &["info", "more.dump", "--floor-type", "2"],
        &["more.dump", &format!("line {}", n + 10), "more rows"],
    );
    // short: a frame that ends early, followed by a complete frame
    let lines: Vec<&str> = good.lines().collect();
    let short = lines[..lines.len() - 3].join("\n") + "\n" + &good;
    d.write("short.dump", &short);
    refuse(
        &d,
        &[
            "import",
            "short.dump",
            "--floor-type",
            "2",
            "--frame",
            "first",
            "-o",
            "out.json",
        ],
        &["short.dump", "holds only", &format!("{} rows", n - 3)],
    );
}

#[test]
fn dump_duplicate_ids_non_integer_types_and_varying_z_are_refused() {
    let p = &piles().0;
    let good = dump_frame(p, 0, 0.0, "");
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    // line 11 is the second atom
    let dup = {
        let mut l = lines.clone();
        l[10] = l[10].replacen("2 ", "1 ", 1);
        l.join("\n") + "\n"
    };
    let d = dir_with("dump-rows", "dup.dump", &dup);
    refuse(
        &d,
        &["info", "dup.dump", "--floor-type", "2"],
        &["dup.dump", "line 11", "atom id 1 appears twice"],
    );
    let f: Vec<String> = lines[12].split(' ').map(String::from).collect();
    lines[12] = format!("{} 1.5 {}", f[0], f[2..].join(" "));
    d.write("type.dump", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["respond", "type.dump", "--floor-type", "2"],
        &["type.dump", "line 13", "column type", "1.5"],
    );
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines[14] = lines[14].replace(" 0 0.", " 0.25 0.");
    d.write("z.dump", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["count", "z.dump", "--floor-type", "2"],
        &["z.dump", "line 15", "column z", "0.25", "2D"],
    );
}

#[test]
fn a_dump_that_declares_too_many_atoms_is_refused_before_allocating() {
    let p = &piles().0;
    let good = dump_frame(p, 0, 0.0, "");
    let n = p.mobile.len() + p.floor.len();
    for (k, count) in ["1000000000000000000", "99999"].iter().enumerate() {
        let t = good.replacen(&format!("ATOMS\n{n}\n"), &format!("ATOMS\n{count}\n"), 1);
        let d = dir_with(&format!("count-{k}"), "big.dump", &t);
        refuse(
            &d,
            &["import", "big.dump", "--floor-type", "2", "-o", "out.json"],
            &["big.dump", "line 4", count],
        );
    }
}

#[test]
fn a_dump_floor_type_that_matches_nothing_is_refused() {
    let d = dir_with("ftype", "p.dump", &dump_frame(&piles().0, 0, 0.0, ""));
    refuse(
        &d,
        &["info", "p.dump", "--floor-type", "7"],
        &["p.dump", "--floor-type 7", "types present: 1, 2"],
    );
}

#[test]
fn a_dump_floor_that_does_not_tile_is_refused_naming_lines() {
    let p = &piles().0;
    let mut q = p.clone();
    q.floor[2].x += 0.2;
    let d = dir_with("dump-floor", "p.dump", &dump_frame(&q, 0, 0.0, ""));
    refuse(
        &d,
        &["respond", "p.dump", "--floor-type", "2"],
        &["p.dump", "floor disk of line", "gap of 0.2", "tile"],
    );
}

#[test]
fn dump_coordinates_of_1e300_are_refused() {
    let p = &piles().0;
    let t = dump_frame(p, 0, 0.0, "");
    let mut lines: Vec<String> = t.lines().map(String::from).collect();
    let f: Vec<String> = lines[9].split(' ').map(String::from).collect();
    lines[9] = format!("{} {} {} 1e300 0 {}", f[0], f[1], f[2], f[5]);
    let d = dir_with("huge-dump", "p.dump", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["count", "p.dump", "--floor-type", "2"],
        &["p.dump", "line 10", "1e300"],
    );
}

// ---- LAMMPS data files ----

fn data_file(p: &Pile, style: &str, extra_row: &str) -> String {
    let atoms: Vec<(u32, f64, f64, f64, f64)> = p
        .mobile
        .iter()
        .map(|d| (1, d.x, d.y, d.radius, d.mass))
        .chain(p.floor.iter().map(|d| (2, d.x, d.y, d.radius, d.mass)))
        .collect();
    let mut s = format!(
        "LAMMPS data file\n\n{} atoms\n2 atom types\n\n0 {:?} xlo xhi\n-0.5 40 ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms{style}\n\n",
        atoms.len(),
        p.width
    );
    for (k, (t, x, y, r, m)) in atoms.iter().enumerate() {
        let rho = m / (4.0 / 3.0 * std::f64::consts::PI * r * r * r);
        s += &format!("{} {t} {:?} {rho:?} {x:?} {y:?} 0\n", k + 1, 2.0 * r);
    }
    s + extra_row + "\nVelocities\n\n1 0 0 0 0 0 0\n"
}

#[test]
fn a_data_file_in_another_atom_style_says_so() {
    let d = dir_with("style", "p.data", &data_file(&piles().0, " # atomic", ""));
    refuse(
        &d,
        &["info", "p.data", "--floor-type", "2"],
        &[
            "p.data",
            "line 10",
            "atom style \"atomic\" is not supported",
        ],
    );
    d.write(
        "q.data",
        &data_file(&piles().0, "", "").replace(" 0\n", "\n"),
    );
    refuse(
        &d,
        &["info", "q.data", "--floor-type", "2"],
        &["q.data", "line 12", "atom style sphere", "6 columns"],
    );
}

#[test]
fn data_file_rows_ids_types_and_z_are_checked() {
    let p = &piles().0;
    let n = p.mobile.len() + p.floor.len();
    let d = dir_with(
        "data-rows",
        "more.data",
        &data_file(p, " # sphere", &format!("{} 1 0.9 1.0 2.0 9.0 0\n", n + 1)),
    );
    refuse(
        &d,
        &["respond", "more.data", "--floor-type", "2"],
        &["more.data", &format!("line {}", n + 12), "more rows"],
    );
    let good = data_file(p, " # sphere", "");
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    // rows start on line 12 (index 11): atom 2 on line 13, ...
    lines[12] = lines[12].replacen("2 ", "1 ", 1);
    d.write("dup.data", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["info", "dup.data", "--floor-type", "2"],
        &["dup.data", "line 13", "atom id 1 appears twice"],
    );
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    lines[13] = lines[13].replacen(" 1 ", " x ", 1);
    d.write("type.data", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["count", "type.data", "--floor-type", "2"],
        &["type.data", "line 14", "column type", "\"x\""],
    );
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let l = lines[14].clone();
    lines[14] = l[..l.len() - 1].to_string() + "0.3";
    d.write("z.data", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["info", "z.data", "--floor-type", "2"],
        &["z.data", "line 15", "column z", "0.3"],
    );
    let big = good.replacen(&format!("\n{n} atoms\n"), "\n4000000000 atoms\n", 1);
    d.write("big.data", &big);
    refuse(
        &d,
        &["info", "big.data", "--floor-type", "2"],
        &["big.data", "line 3", "4000000000"],
    );
}

// ---- CSV ----

fn csv_of(p: &Pile, type_column: bool) -> String {
    let mut s = format!(
        "# width={:?}\nx,y,radius,fixed{}\n",
        p.width,
        if type_column { ",type" } else { "" }
    );
    for (d, fixed) in p
        .mobile
        .iter()
        .map(|d| (d, 0))
        .chain(p.floor.iter().map(|d| (d, 1)))
    {
        s += &format!("{:?},{:?},{:?},{fixed}", d.x, d.y, d.radius);
        if type_column {
            s += &format!(",{}", fixed + 1);
        }
        s += "\n";
    }
    s
}

#[test]
fn a_csv_with_a_byte_order_mark_reads() {
    let d = dir_with(
        "bom",
        "p.csv",
        &format!("\u{feff}{}", csv_of(&piles().0, false)),
    );
    accept(&d, &["info", "p.csv"], &[]);
    accept(&d, &["import", "p.csv", "-o", "new.json"], &[]);
}

#[test]
fn floor_type_on_a_csv_is_honoured_with_a_type_column_and_refused_without() {
    let p = &piles().0;
    // a type column and no fixed column: the floor by --floor-type
    let typed: String = csv_of(p, true)
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            if l.starts_with('#') || f.len() < 5 {
                l.to_string()
            } else {
                format!("{},{},{},{}", f[0], f[1], f[2], f[4])
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let d = dir_with("csv-type", "t.csv", &typed);
    let o = accept(
        &d,
        &["import", "t.csv", "--floor-type", "2", "-o", "new.json"],
        &[],
    );
    assert!(stdout(&o).contains(&format!(
        "{} mobile, {} floor",
        p.mobile.len(),
        p.floor.len()
    )));
    d.write("n.csv", &csv_of(p, false));
    refuse(
        &d,
        &["info", "n.csv", "--floor-type", "2"],
        &["n.csv", "column fixed", "--floor-type"],
    );
}

#[test]
fn a_csv_radius_of_1e_300_is_called_a_radius() {
    let p = &piles().0;
    let t = csv_of(p, false);
    let mut lines: Vec<String> = t.lines().map(String::from).collect();
    let f: Vec<String> = lines[4].split(',').map(String::from).collect();
    lines[4] = format!("{},{},1e-300,{}", f[0], f[1], f[3]);
    let d = dir_with("csv-r", "p.csv", &(lines.join("\n") + "\n"));
    refuse(
        &d,
        &["info", "p.csv"],
        &["p.csv", "line 5", "radius 1e-300"],
    );
    let o = d.run(&["info", "p.csv"]);
    assert!(!stderr(&o).contains("mass"), "{}", stderr(&o));
}

#[test]
fn a_csv_floor_disk_overlapping_its_neighbour_names_the_lines() {
    let p = &piles().0;
    let mut q = p.clone();
    q.floor[4].x -= 0.3;
    let d = dir_with("csv-floor", "p.csv", &csv_of(&q, false));
    let l4 = 3 + p.mobile.len() + 4;
    refuse(
        &d,
        &["count", "p.csv"],
        &["p.csv", &format!("line {l4}"), "overlap", "tile"],
    );
}

#[test]
fn bad_import_options_are_refused() {
    let d = dir_with("opts", "p.csv", &csv_of(&piles().0, false));
    refuse(
        &d,
        &["info", "p.csv", "--max-overlap", "NaN"],
        &["--max-overlap", "NaN"],
    );
    refuse(
        &d,
        &["respond", "p.csv", "--max-overlap", "5"],
        &["--max-overlap", "5.0", "(0, 1]"],
    );
    refuse(
        &d,
        &["count", "p.csv", "--max-overlap", "0"],
        &["--max-overlap"],
    );
    refuse(
        &d,
        &["import", "p.csv", "--import-width=-3", "-o", "out.json"],
        &["--import-width", "-3.0"],
    );
    refuse(
        &d,
        &["info", "p.csv", "--import-kn", "1e300"],
        &["--import-kn", "1e300"],
    );
    refuse(
        &d,
        &["info", "p.csv", "--floor-below", "NaN"],
        &["--floor-below", "NaN"],
    );
    // the same overlap limit for a pile file
    let v = frictionless();
    d.write("p.json", &text(&v));
    refuse(
        &d,
        &["info", "p.json", "--max-overlap", "2"],
        &["--max-overlap"],
    );
    refuse(
        &d,
        &["info", "p.json", "--max-overlap", "0.0001"],
        &["p.json", "overlap by", "more than the 0.01 % accepted"],
    );
}

#[test]
fn one_overlap_limit_for_every_reader() {
    // the same pile as a pile file and as CSV: refused or accepted alike
    let p = &piles().0;
    let d = dir_with("limit", "p.csv", &csv_of(p, false));
    d.write("p.json", &text(&json_of(p)));
    let max = p
        .contacts
        .iter()
        .map(|c| c.delta / p.mobile[c.i as usize].radius.min(p.other(c).radius))
        .fold(0.0, f64::max);
    let below = format!("{}", 0.5 * max);
    let above = format!("{}", 2.0 * max);
    for f in ["p.json", "p.csv"] {
        refuse(
            &d,
            &["info", f, "--max-overlap", &below],
            &[f, "overlap by"],
        );
        accept(&d, &["info", f, "--max-overlap", &above], &[]);
    }
}

// ---- scenes: limits before any work starts ----

#[test]
fn extreme_scenes_are_refused_before_settling() {
    let d = Dir::new("scenes");
    d.write("out.json", "OLD");
    for (args, needles) in [
        (vec!["--kn", "1e-300"], vec!["k_n", "1e-300"]),
        (vec!["--kn", "1e300"], vec!["k_n", "1e300"]),
        (
            vec!["--dt", "1e-300"],
            vec!["max_time", "integration steps, more than the 1e11"],
        ),
        (vec!["--n", "4000000000"], vec!["field `n`", "4000000000"]),
        (vec!["--width", "2000000000"], vec!["width", "2000000000"]),
        (vec!["--stop-ke", "1e300"], vec!["stop_ke", "1e300"]),
        (vec!["--max-time", "NaN"], vec!["max_time", "NaN"]),
    ] {
        let mut a = vec!["settle", "-q", "-o", "out.json"];
        a.extend(args);
        let t = std::time::Instant::now();
        refuse(&d, &a, &needles);
        assert!(t.elapsed().as_secs_f64() < 5.0, "{a:?} did work first");
    }
    d.write("s.toml", "n = 20\nwidth = 5\nk_n = 1e3\ncolour = \"red\"\n");
    refuse(
        &d,
        &["settle", "s.toml", "-q", "-o", "out.json"],
        &["s.toml", "colour"],
    );
}

#[test]
fn settle_refuses_unwritable_outputs_before_it_settles() {
    let d = Dir::new("settle-out");
    d.write("out.json", "OLD");
    d.write("file", "OLD");
    std::fs::create_dir(d.join("adir")).unwrap();
    let base = ["settle", "--n", "12", "--width", "4", "--kn", "1e3", "-q"];
    for (extra, needles) in [
        (
            vec!["-o", "missing/p.json"],
            vec!["missing", "does not exist"],
        ),
        (vec!["-o", "adir"], vec!["adir", "is a directory"]),
        (
            vec!["-o", "out.json", "--csv", "file"],
            vec!["file", "is a file"],
        ),
    ] {
        let mut a: Vec<&str> = base.to_vec();
        a.extend(extra);
        refuse(&d, &a, &needles);
    }
}

#[test]
fn settle_with_csv_is_all_or_nothing() {
    let d = Dir::new("settle-set");
    d.write("out.json", "OLD");
    std::fs::create_dir_all(d.join("csv/contacts.csv")).unwrap();
    refuse(
        &d,
        &[
            "settle", "--n", "12", "--width", "4", "--kn", "1e3", "-q", "-o", "out.json", "--csv",
            "csv",
        ],
        &["contacts.csv", "is a directory"],
    );
}

#[cfg(unix)]
#[test]
fn devices_stay_devices_and_links_stay_links() {
    let d = Dir::new("special");
    let o = d.run(&[
        "settle",
        "--n",
        "12",
        "--width",
        "4",
        "--kn",
        "1e3",
        "-q",
        "-o",
        "/dev/null",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
    d.write("target.json", "OLD");
    std::os::unix::fs::symlink("target.json", d.join("link.json")).unwrap();
    let o = d.run(&[
        "settle",
        "--n",
        "12",
        "--width",
        "4",
        "--kn",
        "1e3",
        "-q",
        "-o",
        "link.json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = std::fs::symlink_metadata(d.join("link.json")).unwrap();
    assert!(
        m.file_type().is_symlink(),
        "the link was replaced by a file"
    );
    let t = std::fs::read_to_string(d.join("target.json")).unwrap();
    assert!(t.contains("isopile-pile"), "written through the link");
    assert_eq!(d.files(), vec!["link.json", "target.json"]);
    // a FIFO with no reader: an error, not a hang, and still a FIFO
    let fifo = d.join("fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    refuse(&d, &["import", "target.json", "-o", "fifo"], &["FIFO"]);
    assert!(!std::fs::metadata(&fifo).unwrap().is_file());
    let _ = std::fs::remove_file(&fifo);
}

// ---- the MD push ----

#[test]
fn extreme_pushes_are_refused_before_any_md() {
    let d = dir_with("push", "p.json", &text(&frictionless()));
    for (args, needles) in [
        (
            vec!["--push", "1e300"],
            vec!["push", "1e300", "half a diameter"],
        ),
        (vec!["--push", "NaN"], vec!["push", "NaN"]),
        (vec!["--push=-1e-3"], vec!["push", "-0.001"]),
        (
            vec!["--ramp", "1e300"],
            vec!["ramp", "1e11 integration steps"],
        ),
        (vec!["--site", "99"], vec!["site 99", "6 floor disks"]),
    ] {
        let mut a = vec!["push", "p.json"];
        a.extend(args);
        let t = std::time::Instant::now();
        refuse(&d, &a, &needles);
        assert!(t.elapsed().as_secs_f64() < 5.0, "{a:?} ran the MD first");
    }
}

// ---- outputs of several files: all or nothing ----

#[test]
fn export_is_all_or_nothing() {
    let d = dir_with("export", "p.json", &text(&frictionless()));
    std::fs::create_dir_all(d.join("e/K_fb.mtx")).unwrap();
    std::fs::write(d.join("e/dofs.csv"), "OLD").unwrap();
    refuse(
        &d,
        &["export", "p.json", "--to", "mtx", "-o", "e"],
        &["K_fb.mtx", "is a directory"],
    );
    d.write("afile", "OLD");
    refuse(
        &d,
        &["export", "p.json", "--to", "vtk", "-o", "afile"],
        &["afile", "is a file"],
    );
    refuse(
        &d,
        &["export", "p.json", "--to", "csv", "-o", "afile/x"],
        &["afile"],
    );
    refuse(
        &d,
        &[
            "export", "p.json", "--to", "vtk", "--site", "99", "-o", "new",
        ],
        &["99"],
    );
    // and when it works, every file is there and nothing else
    let o = accept(&d, &["export", "p.json", "--to", "mtx", "-o", "ok"], &[]);
    assert_eq!(stdout(&o).lines().count(), 4);
    let mut names: Vec<String> = std::fs::read_dir(d.join("ok"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["K_fb.mtx", "K_ff.mtx", "dofs.csv", "rhs.mtx"]);
}

#[test]
fn respond_out_is_all_or_nothing() {
    let d = dir_with("respond-out", "p.json", &text(&frictionless()));
    std::fs::create_dir_all(d.join("r/maps.csv")).unwrap();
    std::fs::write(d.join("r/d.csv"), "OLD").unwrap();
    refuse(
        &d,
        &["respond", "p.json", "--out", "r"],
        &["maps.csv", "is a directory"],
    );
    d.write("afile", "OLD");
    refuse(
        &d,
        &["respond", "p.json", "--out", "afile"],
        &["afile", "is a file"],
    );
    refuse(
        &d,
        &["respond", "p.json", "--out", "new/deeper", "--site", "99"],
        &["99"],
    );
}

#[test]
fn count_out_is_all_or_nothing_and_keeps_piles_of_the_same_stem_apart() {
    let (a, b) = piles();
    let d = Dir::new("count-out");
    std::fs::create_dir_all(d.join("one")).unwrap();
    std::fs::create_dir_all(d.join("two")).unwrap();
    d.write("one/pile.json", &text(&json_of(a)));
    d.write("two/pile.json", &text(&json_of(b)));
    std::fs::create_dir_all(d.join("c/summary.csv")).unwrap();
    refuse(
        &d,
        &["count", "one/pile.json", "two/pile.json", "--out", "c"],
        &["summary.csv", "is a directory"],
    );
    let o = accept(
        &d,
        &["count", "one/pile.json", "two/pile.json", "--out", "ok"],
        &["shares its file stem"],
    );
    let _ = o;
    let one = std::fs::read_to_string(d.join("ok/pile.1-disks.csv")).unwrap();
    let two = std::fs::read_to_string(d.join("ok/pile.2-disks.csv")).unwrap();
    assert_eq!(one.lines().count(), a.mobile.len() + 1);
    assert_ne!(one, two, "one pile's file overwrote the other's");
    assert!(
        d.join("ok/pile.2-zeta.csv").exists(),
        "the frictional pile's zeta file"
    );
}

// ---- standard output: closed pipes and full disks ----

fn commands(d: &Dir) -> Vec<Vec<String>> {
    d.write("p.json", &text(&frictionless()));
    d.write("p.csv", &csv_of(&piles().0, false));
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        s(&["info", "p.json"]),
        s(&["count", "p.json"]),
        s(&["respond", "p.json"]),
        s(&["respond", "p.json", "--format", "json"]),
        s(&["export", "p.json", "--to", "csv", "-o", "x"]),
        s(&["import", "p.csv", "-o", "y.json"]),
        s(&[
            "settle", "--n", "12", "--width", "4", "--kn", "1e3", "-q", "-o", "z.json",
        ]),
        s(&["tradeoff", "p.json", "--no-md"]),
        s(&["push", "p.json", "--push", "1e-3"]),
        s(&[
            "study",
            &data("studies/quick.toml").display().to_string(),
            "--dry-run",
        ]),
    ]
}

#[cfg(unix)]
#[test]
fn a_full_disk_on_stdout_is_a_one_line_error_in_every_command() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let d = Dir::new("full");
    for c in commands(&d) {
        let o = Command::new(env!("CARGO_BIN_EXE_isopile"))
            .args(&c)
            .current_dir(&d.path)
            .stdout(
                std::fs::OpenOptions::new()
                    .write(true)
                    .open("/dev/full")
                    .unwrap(),
            )
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{c:?}: {err}");
        assert!(!err.contains("panicked"), "{c:?}: {err}");
        assert!(err.contains("writing to standard output"), "{c:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{c:?}: {err}");
    }
}

#[test]
fn a_closed_pipe_ends_quietly_in_every_command() {
    let d = Dir::new("pipe");
    for c in commands(&d) {
        let mut child = Command::new(env!("CARGO_BIN_EXE_isopile"))
            .args(&c)
            .current_dir(&d.path)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // read one byte, then close the pipe
        let mut out = child.stdout.take().unwrap();
        let mut one = [0u8; 1];
        let _ = out.read(&mut one);
        drop(out);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{c:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{c:?}: {err}");
    }
}

// ---- studies ----

const TINY: &str = r#"
name = "tiny"
[[ensemble]]
name = "s"
procedures = ["newtonian-random-frictionless"]
k_n = [1e3]
seeds = 2
n = 12
width = 4
measure = ["count"]
"#;

#[test]
fn bad_specs_name_the_field() {
    let d = Dir::new("specs");
    for (k, (from, to, needles)) in [
        (
            "k_n = [1e3]",
            "k_n = [1e3, 1e3]",
            vec!["field `k_n`", "listed twice"],
        ),
        (
            "procedures = [\"newtonian-random-frictionless\"]",
            "procedures = [\"all\", \"newtonian-random-frictionless\"]",
            vec!["field `procedures`", "newtonian-random-frictionless"],
        ),
        (
            "seeds = 2",
            "seeds = 2\nfirst_seed = 18446744073709551615",
            vec!["field `seeds`", "overflow"],
        ),
        (
            "name = \"tiny\"",
            "name = \"../escape\"",
            vec!["field `name`", "../escape"],
        ),
        (
            "name = \"s\"",
            "name = \"a/b\"",
            vec!["field `name`", "a/b"],
        ),
        (
            "seeds = 2",
            "seeds = 4000000000",
            vec!["field `seeds`", "1000000 realizations"],
        ),
        ("k_n = [1e3]", "k_n = [1e-300]", vec!["k_n", "1e-300"]),
    ]
    .into_iter()
    .enumerate()
    {
        let f = format!("s{k}.toml");
        d.write(&f, &TINY.replace(from, to));
        let t = std::time::Instant::now();
        refuse(
            &d,
            &["study", &f, "--out", "res"],
            &[&f, needles[0], needles[1]],
        );
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }
}

#[test]
fn study_merge_refuses_a_directory_of_another_study_or_of_anything() {
    let d = Dir::new("merge");
    d.write("a.toml", TINY);
    d.write("b.toml", &TINY.replace("seeds = 2", "seeds = 3"));
    for (spec, out) in [("a.toml", "ra"), ("b.toml", "rb")] {
        let o = d.run(&["study", spec, "--out", out, "-q", "--jobs", "1"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    refuse(
        &d,
        &["study", "merge", "ra", "--out", "rb"],
        &["rb", "different study"],
    );
    std::fs::create_dir(d.join("stuff")).unwrap();
    d.write("stuff/notes.txt", "mine");
    refuse(
        &d,
        &["study", "merge", "ra", "--out", "stuff"],
        &["stuff", "not empty"],
    );
    d.write("ra/notes.txt", "mine");
    std::fs::create_dir(d.join("rc")).unwrap();
    let o = d.run(&["study", "merge", "rb", "--out", "rc"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // again into the earlier merge of the same spec: fine
    let o = d.run(&["study", "merge", "rb", "--out", "rc"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_torn_costs_line_is_repaired_on_resume() {
    let d = Dir::new("costs");
    d.write("t.toml", TINY);
    let o = d.run(&[
        "study", "t.toml", "--out", "r", "-q", "--jobs", "1", "--limit", "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let costs = d.join("r/costs.jsonl");
    let mut t = std::fs::read_to_string(&costs).unwrap();
    t.push_str("{\"key\": \"s/newt");
    std::fs::write(&costs, t).unwrap();
    let o = d.run(&[
        "study", "t.toml", "--out", "r", "-q", "--jobs", "1", "--resume",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = std::fs::read_to_string(&costs).unwrap();
    assert_eq!(t.lines().count(), 2, "{t}");
    for l in t.lines() {
        serde_json::from_str::<Value>(l).unwrap_or_else(|e| panic!("{l}: {e}"));
    }
}

// ---- found by a hostile tester (see the issue 11 note) ----

#[cfg(unix)]
#[test]
fn a_closed_or_full_stderr_is_no_panic() {
    let mut v = frictional();
    contacts_mut(&mut v).remove(3); // a warning to print
    let d = dir_with("stderr", "p.json", &text(&v));
    d.write("bad.json", "{");
    for args in [vec!["info", "p.json"], vec!["info", "bad.json"]] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_isopile"))
            .args(&args)
            .current_dir(&d.path)
            .stdout(Stdio::null())
            .stderr(full)
            .output()
            .unwrap();
        assert_ne!(o.status.code(), Some(101), "{args:?} panicked");
    }
}

#[test]
fn reading_a_device_that_never_ends_is_refused_at_once() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    let d = Dir::new("zero");
    let t = std::time::Instant::now();
    refuse(&d, &["info", "/dev/zero"], &["/dev/zero", "binary data"]);
    refuse(
        &d,
        &["study", "/dev/zero", "--out", "r"],
        &["/dev/zero", "binary data"],
    );
    refuse(
        &d,
        &["settle", "/dev/zero", "-q", "-o", "p.json"],
        &["/dev/zero", "binary data"],
    );
    assert!(t.elapsed().as_secs_f64() < 10.0);
}

#[test]
fn a_dense_svd_too_large_for_memory_is_refused_not_attempted() {
    // a 100 x 100 lattice: 20000 dofs, about 30000 constraints
    let w = 100;
    let mut s = format!("# width={w}\nx,y,radius,fixed\n");
    for k in 0..w {
        s += &format!("{},0,0.5,1\n", k as f64 + 0.5);
    }
    for row in 0..100 {
        for k in 0..w {
            let x = (k as f64 + if row % 2 == 0 { 1.0 } else { 0.5 }) % w as f64;
            let y = (row + 1) as f64 * 0.75f64.sqrt() * (1.0 - 1e-4);
            s += &format!("{x},{y},0.50001,0\n");
        }
    }
    let d = dir_with("svd", "lattice.csv", &s);
    refuse(
        &d,
        &["count", "lattice.csv", "--numeric", "always"],
        &["lattice.csv", "GiB", "pebble game"],
    );
    accept(&d, &["count", "lattice.csv", "--numeric", "never"], &[]);
}

#[test]
fn many_jobs_for_a_small_study_do_not_start_many_threads() {
    let d = Dir::new("jobs");
    d.write("t.toml", TINY);
    let t = std::time::Instant::now();
    let o = d.run(&["study", "t.toml", "--out", "r", "-q", "--jobs", "100000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(t.elapsed().as_secs_f64() < 20.0);
}

#[test]
fn run_fields_are_checked() {
    for (k, (f, val)) in [("dt", -1.0), ("time", f64::MAX * 0.0 - 1.0)]
        .iter()
        .enumerate()
    {
        let mut v = frictionless();
        v["origin"]["run"][f] = Value::from(*val);
        refused_everywhere(&format!("run-{k}"), &v, &[&format!("run.{f}")]);
    }
}

#[test]
fn a_device_in_an_output_set_fails_before_any_file_lands() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let d = Dir::new("set-device");
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "12",
            "--width",
            "4",
            "--kn",
            "1e3",
            "-q",
            "-o",
            "/dev/full",
            "--csv",
            "newdir",
        ],
        &["/dev/full"],
    );
    let d = dir_with("set-device2", "p.json", &text(&frictionless()));
    std::fs::create_dir(d.join("e")).unwrap();
    std::fs::write(d.join("e/contacts.csv"), "OLD").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink("/dev/full", d.join("e/disks.csv")).unwrap();
    refuse(
        &d,
        &["export", "p.json", "--to", "csv", "-o", "e"],
        &["disks.csv"],
    );
}

#[test]
fn one_file_named_twice_is_refused_before_settling() {
    // a settle that would end in an error of its own (not settled by
    // t = 0.01): the refusal must name the file twice, so it came first
    let d = Dir::new("twice-out");
    std::fs::create_dir(d.join("d")).unwrap();
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "400",
            "--width",
            "20",
            "--max-time",
            "0.01",
            "-q",
            "-o",
            "d/disks.csv",
            "--csv",
            "d",
        ],
        &["d/disks.csv", "twice"],
    );
}

#[test]
fn count_out_keeps_every_pile_apart_even_against_a_numbered_stem() {
    let (a, b) = piles();
    let d = Dir::new("stems");
    std::fs::create_dir_all(d.join("p1")).unwrap();
    std::fs::create_dir_all(d.join("p2")).unwrap();
    d.write("p1/a.json", &text(&json_of(a)));
    d.write("p2/a.json", &text(&json_of(b)));
    d.write("a.1.json", &text(&json_of(b)));
    accept(
        &d,
        &["count", "p1/a.json", "p2/a.json", "a.1.json", "--out", "c"],
        &[],
    );
    let names: Vec<String> = std::fs::read_dir(d.join("c"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with("-disks.csv"))
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn merging_more_shards_into_an_earlier_merge_keeps_its_records() {
    let d = Dir::new("merge-more");
    d.write("t.toml", &TINY.replace("seeds = 2", "seeds = 4"));
    for (s, out) in [("1/2", "a"), ("2/2", "b")] {
        let o = d.run(&[
            "study", "t.toml", "--shard", s, "--out", out, "-q", "--jobs", "1",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = d.run(&["study", "merge", "a", "--out", "m"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = d.run(&["study", "merge", "b", "--out", "m"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("merged 4 realization(s)"),
        "{}",
        stdout(&o)
    );
    let n = std::fs::read_to_string(d.join("m/records.jsonl"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(n, 4);
}

#[test]
fn tradeoff_refuses_meaningless_options_and_keeps_other_files() {
    let d = dir_with("tradeoff-opts", "p.json", &text(&frictionless()));
    d.write("plot.tmp.png", "PRECIOUS");
    for (args, needles) in [
        (vec!["--md-stop-ke=-1"], vec!["--md-stop-ke", "-1"]),
        (vec!["--md-stop-ke", "nan"], vec!["--md-stop-ke", "NaN"]),
        (vec!["--md-max-time", "0"], vec!["--md-max-time"]),
        // a push whose force is below the round-off of the contact forces
        (
            vec!["--push", "1e-20"],
            vec!["--push", "1e-20", "round-off"],
        ),
        (vec!["--plot", "p.svg"], vec!["p.svg", ".png"]),
        (
            vec!["--plot", "nodir/p.png"],
            vec!["nodir", "does not exist"],
        ),
    ] {
        let mut a = vec!["tradeoff", "p.json", "--no-md"];
        a.extend(args);
        refuse(&d, &a, &needles);
    }
    accept(
        &d,
        &["tradeoff", "p.json", "--no-md", "--plot", "plot.png"],
        &[],
    );
    assert_eq!(
        std::fs::read_to_string(d.join("plot.tmp.png")).unwrap(),
        "PRECIOUS"
    );
}

#[cfg(unix)]
#[test]
fn writing_to_dev_stdout_writes_to_the_stream() {
    let d = dir_with("devstdout", "p.json", &text(&frictionless()));
    d.write("log.txt", "PREVIOUS\n");
    let log = std::fs::OpenOptions::new()
        .append(true)
        .open(d.join("log.txt"))
        .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_isopile"))
        .args(["import", "p.json", "-o", "/dev/stdout"])
        .current_dir(&d.path)
        .stdout(log)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let t = std::fs::read_to_string(d.join("log.txt")).unwrap();
    assert!(t.starts_with("PREVIOUS\n"), "{t}");
    assert!(t.contains("isopile-pile"));
    // and into a pipe
    let o = Command::new(env!("CARGO_BIN_EXE_isopile"))
        .args(["import", "p.json", "-o", "/dev/stdout"])
        .current_dir(&d.path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("isopile-pile"));
}

#[test]
fn a_partial_contact_list_is_completed_from_the_geometry_with_a_warning() {
    let mut v = frictionless();
    let all = contacts_mut(&mut v).len();
    contacts_mut(&mut v).truncate(10);
    let d = dir_with("partial", "p.json", &text(&v));
    accept(
        &d,
        &["info", "p.json"],
        &["missing from the stored contacts"],
    );
    accept(&d, &["export", "p.json", "--to", "csv", "-o", "e"], &[]);
    let n = std::fs::read_to_string(d.join("e/contacts.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(n, all + 1, "export writes the contacts every command uses");
}

#[test]
fn pushes_below_round_off_are_refused_and_loose_thresholds_warned() {
    let d = dir_with("push-small", "p.json", &text(&frictionless()));
    refuse(
        &d,
        &["push", "p.json", "--push", "1e-300"],
        &["--push", "round-off"],
    );
    let o = d.run(&["push", "p.json", "--push", "1e-12", "--max-time", "20"]);
    assert!(
        stderr(&o).contains("no longer bounds the error"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn more_impossible_piles_are_refused() {
    let mut v = frictionless();
    mobile_mut(&mut v)[3]["mass"] = Value::from(1e300);
    refused_everywhere("mass", &v, &["mobile[3].mass", "1e300"]);
    let mut v = frictionless();
    v["origin"]["scene"]["width"] = Value::from(20);
    refused_everywhere("scene-width", &v, &["origin.scene.width", "20"]);
    let mut v = frictionless();
    v["law"]["mu"] = Value::from(0.3);
    refused_everywhere("law-field", &v, &["mu"]);
}

#[test]
fn data_file_tilt_factors_are_refused_and_a_title_named_atoms_is_a_title() {
    let p = &piles().0;
    let good = data_file(p, " # sphere", "");
    let tilted = good.replacen(
        "-0.5 0.5 zlo zhi\n",
        "-0.5 0.5 zlo zhi\n2.0 0.0 0.0 xy xz yz\n",
        1,
    );
    let d = dir_with("tilt", "t.data", &tilted);
    refuse(
        &d,
        &["info", "t.data", "--floor-type", "2"],
        &["t.data", "line 9", "triclinic"],
    );
    d.write("title.data", &good.replacen("LAMMPS data file", "Atoms", 1));
    accept(&d, &["info", "title.data", "--floor-type", "2"], &[]);
}

#[test]
fn everyday_csv_dialects_read() {
    let p = &piles().0;
    let plain = csv_of(p, false);
    // R's write.csv: quoted header, a row-name column, TRUE/FALSE
    let mut r = format!(
        "# Width = {:?}\n\"\",\"x\",\"y\",\"radius\",\"fixed\"\n",
        p.width
    );
    for (k, l) in plain.lines().skip(2).enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let fixed = if f[3] == "1" { "TRUE" } else { "FALSE" };
        r += &format!("\"{}\",{},{},{},{fixed}\n", k + 1, f[0], f[1], f[2]);
    }
    let tabs = plain.replace(',', "\t");
    let cr = plain.replace('\n', "\r");
    let d = dir_with("dialects", "r.csv", &r);
    d.write("tabs.csv", &tabs);
    d.write("cr.csv", &cr);
    for f in ["r.csv", "tabs.csv", "cr.csv"] {
        let o = accept(&d, &["info", f], &[]);
        assert!(
            stdout(&o).contains(&format!(" {} ", p.mobile.len())),
            "{f}: {}",
            stdout(&o)
        );
    }
    // ambiguities are refused
    d.write(
        "both.csv",
        &plain.replace("x,y,radius,fixed", "x,y,radius,diameter"),
    );
    refuse(
        &d,
        &["info", "both.csv"],
        &["both.csv", "both radius and diameter"],
    );
    d.write(
        "dup.csv",
        &plain.replace("x,y,radius,fixed", "x,y,radius,x"),
    );
    refuse(&d, &["info", "dup.csv"], &["dup.csv", "line 2", "twice"]);
    d.write("widths.csv", &format!("# width=7\n{plain}"));
    refuse(&d, &["info", "widths.csv"], &["widths.csv", "disagrees"]);
}

#[test]
fn negative_option_values_need_no_equals_sign() {
    // the floor at y = -1, marked by --floor-below -0.5
    let p = &piles().0;
    let mut t = format!("# width={:?}\nx,y,radius\n", p.width);
    for d in p.mobile.iter().chain(&p.floor) {
        t += &format!("{:?},{:?},{:?}\n", d.x, d.y - 1.0, d.radius);
    }
    let d = dir_with("negative", "p.csv", &t);
    accept(&d, &["info", "p.csv", "--floor-below", "-0.5"], &[]);
}

#[test]
fn study_limits_at_the_edges() {
    let d = Dir::new("study-edges");
    d.write(
        "top.toml",
        &TINY.replace("seeds = 2", "seeds = 1\nfirst_seed = 18446744073709551615"),
    );
    let o = d.run(&["study", "top.toml", "--dry-run"]);
    assert!(o.status.success(), "the top seed fits: {}", stderr(&o));
    d.write("dot.toml", &TINY.replace("name = \"s\"", "name = \".\""));
    refuse(&d, &["study", "dot.toml", "--dry-run"], &["field `name`"]);
    d.write(
        "soft.toml",
        &TINY
            .replace("k_n = [1e3]", "k_n = [1.0]")
            .replace("n = 12", "n = 120"),
    );
    refuse(
        &d,
        &["study", "soft.toml", "--dry-run"],
        &["too soft", "30 layers"],
    );
}

#[test]
fn a_strip_too_narrow_to_be_a_scene_is_refused_as_such() {
    // two floor disks under one mobile disk: the width, not a made-up
    // scene field, is what the message must name
    let csv = "# Width = 2\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n1.0,0.85,0.48,0\n";
    let d = dir_with("narrow", "w2.csv", csv);
    refuse(&d, &["info", "w2.csv"], &["w2.csv", "width is 2", "2.5"]);
}

/// No command writes over a file it reads, under any name of it (the
/// same path, `./path`, a symbolic link, a hard link): the input stays
/// byte for byte.
#[test]
fn no_output_replaces_an_input_under_any_of_its_names() {
    let d = Dir::new("hostile-output-is-input");
    d.write("scene.toml", "n = 12\nwidth = 4\nk_n = 1e3\nseed = 2\n");
    d.write("pile.json", &text(&frictionless()));
    let csv = "x,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n3.5,0,0.5,1\n\
               1.0,0.86,0.5,0\n";
    d.write("disks.csv", &format!("# width=4\n{csv}"));
    std::os::unix::fs::symlink("pile.json", d.join("link.json")).unwrap();
    std::fs::hard_link(d.join("pile.json"), d.join("hard.json")).unwrap();
    for args in [
        &["settle", "scene.toml", "-q", "-o", "scene.toml"][..],
        &["settle", "scene.toml", "-q", "-o", "./scene.toml"],
        &[
            "import",
            "disks.csv",
            "--import-width",
            "4",
            "-o",
            "disks.csv",
        ],
        &["import", "pile.json", "-o", "pile.json"],
        &["import", "pile.json", "-o", "link.json"],
        &["import", "link.json", "-o", "hard.json"],
        // export writes disks.csv into the directory the input is in
        &[
            "export",
            "disks.csv",
            "--import-width",
            "4",
            "--to",
            "csv",
            "-o",
            ".",
        ],
    ] {
        refuse(
            &d,
            args,
            &["is the input", "never writes over a file it reads"],
        );
    }
}

/// A law's friction and its tangential springs go together: a frictional
/// law with k_t = 0 (made easily from a scene) or a frictionless one with
/// springs would be analysed with a stiffness the file does not say.
#[test]
fn a_law_whose_k_t_disagrees_with_its_friction_is_refused() {
    let mut v = frictional();
    v["law"]["k_t"] = json!(0.0);
    refused_everywhere(
        "hostile-frictional-kt0",
        &v,
        &["law.k_t", "must be positive for a frictional law", "0.0"],
    );
    let mut v = frictionless();
    v["law"]["k_t"] = json!(200.0);
    refused_everywhere(
        "hostile-frictionless-kt",
        &v,
        &["law.k_t", "must be 0 for a frictionless law", "200"],
    );
    let d = Dir::new("hostile-scene-kt0");
    d.write(
        "s.toml",
        "n = 12\nwidth = 4\nk_n = 1e3\nfriction = \"infinite\"\nk_t = 0.0\n",
    );
    d.write("f.toml", "n = 12\nwidth = 4\nk_n = 1e3\nk_t = 200.0\n");
    refuse(
        &d,
        &["settle", "s.toml", "-q", "-o", "p.json"],
        &["k_t", "must be positive", "0.0"],
    );
    refuse(
        &d,
        &["settle", "f.toml", "-q", "-o", "p.json"],
        &["k_t", "frictional scenes only"],
    );
}

/// Import options a pile file does not use are named as ignored, not
/// dropped in silence; a CSV whose first comment mentions atoms is still
/// CSV; a CSV with a header and no rows says so.
#[test]
fn import_options_a_file_does_not_use_are_named_and_csv_is_detected_past_comments() {
    let d = Dir::new("hostile-import-ignored");
    d.write("p.json", &text(&frictionless()));
    let o = accept(
        &d,
        &[
            "import",
            "p.json",
            "--import-kn",
            "1e5",
            "--import-friction",
            "infinite",
            "-o",
            "q.json",
        ],
        &[
            "--import-kn, --import-friction ignored",
            "a pile file names",
        ],
    );
    assert!(o.status.success());
    let csv = "x,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n3.5,0,0.5,1\n\
               1.0,0.86,0.5,0\n";
    d.write(
        "c.csv",
        &format!("#1200 atoms from LAMMPS\n# width=4\n{csv}"),
    );
    accept(
        &d,
        &["import", "c.csv", "--frame", "2", "-o", "c.json"],
        &["--frame ignored", "CSV"],
    );
    let p = isopile::pile::read_pile(std::fs::File::open(d.join("c.json")).unwrap()).unwrap();
    assert_eq!((p.mobile.len(), p.floor.len()), (1, 4));
    d.write("h.csv", "# width=4\nx,y,radius,fixed\n");
    refuse(
        &d,
        &["import", "h.csv", "-o", "h.json"],
        &["h.csv", "no disks", "no rows"],
    );
}

#[test]
fn every_command_that_solves_a_pile_says_it_is_not_static() {
    // radii swollen by 30 %: overlaps far beyond the weight they carry
    let mut v = frictionless();
    for d in mobile_mut(&mut v) {
        let r = d["radius"].as_f64().unwrap();
        d["radius"] = Value::from(1.3 * r);
    }
    contacts_mut(&mut v).clear();
    let d = dir_with("not-static", "p.json", &text(&v));
    let warned = "not in static equilibrium";
    for args in [
        &["respond", "p.json"][..],
        &["tradeoff", "p.json", "--no-md"][..],
        &["export", "p.json", "--to", "vtk", "-o", "v"][..],
        &["export", "p.json", "--to", "mtx", "-o", "m"][..],
    ] {
        let o = d.run(args);
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains(warned),
            "{args:?}: no imbalance warning: {err}"
        );
    }
}

#[test]
fn scene_and_settle_mistakes_are_named_for_what_they_are() {
    let d = Dir::new("scene-mistakes");
    // contact dashpots in a viscous scene: the drag is its damping
    d.write(
        "v.toml",
        "n = 10\nwidth = 4\nk_n = 1e3\ndynamics = \"viscous\"\ngamma_n = 50\n",
    );
    refuse(
        &d,
        &["settle", "v.toml", "-q", "-o", "v.json"],
        &["gamma_n", "50", "newtonian", "gamma"],
    );
    // a Newtonian step far beyond stability: the energy blows up and the
    // error names the step, not the damping
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "10",
            "--width",
            "4",
            "--dt",
            "0.5",
            "--max-time",
            "50",
            "-q",
            "-o",
            "p.json",
        ],
        &["unstable", "--dt"],
    );
}

#[test]
fn pile_fields_that_do_not_parse_are_named_by_their_path() {
    let mut v = frictionless();
    contacts_mut(&mut v)[0]["i"] = Value::from(-1);
    let d = dir_with("json-paths", "neg.json", &text(&v));
    refuse(&d, &["info", "neg.json"], &["contacts[0].i", "-1"]);
    // Python's json.dump writes NaN for a float nan
    let mut v = frictionless();
    let t = text(&v);
    let r = format!("\"radius\": {}", mobile_mut(&mut v)[2]["radius"]);
    assert_eq!(t.matches(&r).count(), 1, "{r}");
    d.write("nan.json", &t.replacen(&r, "\"radius\": NaN", 1));
    refuse(
        &d,
        &["info", "nan.json"],
        &["mobile", "radius", "NaN", "not finite"],
    );
}

#[test]
fn count_with_an_output_that_cannot_be_written_prints_no_report() {
    let d = dir_with("count-out", "p.json", &text(&frictionless()));
    let before = d.run(&["count", "p.json", "--out", "p.json"]);
    assert_eq!(before.status.code(), Some(1), "{}", stderr(&before));
    assert!(
        stderr(&before).contains("not a directory"),
        "{}",
        stderr(&before)
    );
    assert!(
        stdout(&before).is_empty(),
        "a report from a failed run: {}",
        stdout(&before)
    );
}

#[test]
fn settle_and_draw_options_hold_as_given_or_are_refused() {
    let d = dir_with("options-as-given", "p.json", &text(&frictionless()));
    // the max_time guard ends the run at max_time, not a check interval on
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "10",
            "--width",
            "4",
            "--kn",
            "1e3",
            "--max-time",
            "0.5",
            "-q",
            "-o",
            "s.json",
        ],
        &["max_time = 0.5", "stopped at t = 0.50"],
    );
    // the integrator is a choice of the viscous equation only: a Newtonian
    // pile must not record one it did not use
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "10",
            "--width",
            "4",
            "--integrator",
            "implicit",
            "-q",
            "-o",
            "s.json",
        ],
        &["integrator", "implicit", "viscous"],
    );
    // a trailing slash names a directory, never a file of that name
    refuse(
        &d,
        &["settle", "--n", "10", "--width", "4", "-q", "-o", "newdir/"],
        &["newdir/", "is a directory"],
    );
    std::fs::create_dir(d.join("pics")).unwrap();
    refuse(
        &d,
        &["draw", "p.json", "-o", "pics"],
        &["pics", "is a directory"],
    );
}

#[test]
fn an_imported_frictional_pile_out_of_balance_is_told_why() {
    // CSV carries no spring history: the friction forces that held the
    // pile are gone, and the warning says so rather than blaming digits
    let d = dir_with("frictional-roundtrip", "p.json", &text(&frictional()));
    accept(&d, &["export", "p.json", "--to", "csv", "-o", "ex"], &[]);
    let width = format!("{}", piles().1.width);
    accept(
        &d,
        &[
            "import",
            "ex/disks.csv",
            "-o",
            "rt.json",
            "--import-width",
            &width,
            "--import-kn",
            "1e3",
            "--import-friction",
            "infinite",
        ],
        &[],
    );
    accept(
        &d,
        &["respond", "rt.json"],
        &[
            "not in static equilibrium",
            "tangential springs start at zero",
        ],
    );
    // the pile file itself is balanced: no warning
    let o = accept(&d, &["respond", "p.json"], &[]);
    assert!(!stderr(&o).contains("static equilibrium"), "{}", stderr(&o));
}

/// An error that quotes a value from the file (an unknown name here)
/// stays readable when the value is a megabyte long: the message is cut,
/// saying how much was left out, and the field is still named.
#[test]
fn a_huge_value_in_an_error_is_cut_short() {
    let d = Dir::new("hostile-huge-value");
    let text = std::fs::read_to_string(data("piles/structure-frictionless-kn1e4.json")).unwrap();
    let huge = "x".repeat(1 << 20);
    d.write(
        "p.json",
        &text.replacen(
            "\"friction\":\"none\"",
            &format!("\"friction\":\"{huge}\""),
            1,
        ),
    );
    let o = d.run(&["info", "p.json"]);
    assert_error(&o, &["p.json", "friction", "more bytes"]);
    assert!(stderr(&o).len() < 10_000, "{} bytes", stderr(&o).len());
}

/// `info` on several files: a row for each pile that loads, an error for
/// each that does not, and a failing exit.
#[test]
fn info_on_several_files_reports_the_good_and_names_the_bad() {
    let d = Dir::new("hostile-info-several");
    let good = std::fs::read_to_string(data("piles/structure-frictionless-kn1e4.json")).unwrap();
    d.write("good.json", &good);
    d.write("bad.json", &good.replacen("\"radius\":", "\"radius\":-", 1));
    let o = d.run(&["info", "good.json", "missing.json", "bad.json"]);
    assert_error(&o, &["missing.json", "bad.json", "2 of 3 pile files"]);
    let out = stdout(&o);
    assert!(out.contains("good.json"), "{out}");
    assert!(
        !out.contains("bad.json") && !out.contains("missing.json"),
        "{out}"
    );
}

/// `-o -` is standard output, as for most Unix tools: the pile alone on
/// stdout (the settle report moves to stderr), and no file named `-`; an
/// output of several files refuses it.
#[test]
fn dash_is_standard_output_and_never_a_file() {
    let d = Dir::new("hostile-dash");
    let o = d.run(&[
        "settle", "--n", "12", "--width", "4", "--kn", "1e3", "-o", "-",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let pile: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("stdout is the pile");
    assert_eq!(pile["mobile"].as_array().map(|m| m.len()), Some(12));
    assert!(stderr(&o).contains("settled"), "{}", stderr(&o));
    let p = data("piles/structure-frictionless-kn1e4.json");
    let p = p.to_str().unwrap();
    for args in [
        vec!["export", p, "--to", "csv", "-o", "-"],
        vec!["count", p, "--out", "-"],
    ] {
        assert_error(&d.run(&args), &["standard output", "directory"]);
    }
    assert!(!d.join("-").exists());
}

/// A Newtonian MD push of a law without damping never relaxes: refused at
/// once, naming the field, instead of running to --max-time and blaming it.
#[test]
fn an_undamped_pile_is_refused_by_push() {
    let mut v = frictionless();
    v["law"]["gamma_n"] = Value::from(0.0);
    let d = dir_with("push-undamped", "p.json", &text(&v));
    refuse(&d, &["push", "p.json"], &["gamma_n = 0", "never relaxes"]);
}

/// With `--format json`, a refusal is also one JSON object on stdout
/// (`{"error": ...}`, the message stderr has), for every command that
/// writes JSON, so a script reading stdout never parses an empty output.
#[test]
fn a_refusal_asked_for_json_is_json_on_stdout_too() {
    let d = dir_with("json-error", "bad.json", "{\"version\": 2, \"width\": ");
    for cmd in ["respond", "push", "count", "modes", "solve"] {
        let file = if cmd == "solve" {
            "bad.mtx"
        } else {
            "bad.json"
        };
        if cmd == "solve" {
            d.write(
                "bad.mtx",
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 x\n",
            );
        }
        let o = d.run(&[cmd, file, "--format", "json"]);
        assert_error(&o, &[file]);
        let v: Value = serde_json::from_str(stdout(&o).trim())
            .unwrap_or_else(|e| panic!("{cmd}: stdout is no JSON ({e}): {:?}", stdout(&o)));
        let msg = v["error"].as_str().unwrap_or_else(|| panic!("{cmd}: {v}"));
        assert!(msg.contains(file), "{cmd}: {msg}");
        assert!(stderr(&o).contains(msg), "{cmd}: stderr lacks {msg:?}");
        // and a table run keeps stdout empty on error
        let o = d.run(&[cmd, file]);
        assert_error(&o, &[file]);
        assert_eq!(stdout(&o), "", "{cmd}");
    }
}

/// A command line that does not parse, asked for JSON, is JSON on stdout
/// too (exit 2, clap's message): a script never meets an empty stdout.
#[test]
fn a_usage_error_asked_for_json_is_json_on_stdout_too() {
    let d = Dir::new("json-usage");
    for args in [
        vec!["respond", "p.json", "--site", "x", "--format", "json"],
        vec!["push", "p.json", "--site", "x", "--format=json"],
        vec![
            "count",
            "p.json",
            "--tangential",
            "bogus",
            "--format",
            "json",
        ],
        vec!["modes", "p.json", "--count", "0", "--format", "json"],
        vec!["solve", "a.mtx", "--repeat", "0", "--format", "json"],
    ] {
        let o = d.run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let v: Value = serde_json::from_str(stdout(&o).trim())
            .unwrap_or_else(|e| panic!("{args:?}: stdout is no JSON ({e}): {:?}", stdout(&o)));
        let msg = v["error"].as_str().unwrap();
        assert!(msg.contains("invalid value"), "{args:?}: {msg}");
        assert!(stderr(&o).contains(msg), "{args:?}: stderr lacks {msg:?}");
    }
    // without --format json stdout stays empty
    let o = d.run(&["respond", "p.json", "--site", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stdout(&o), "");
}

/// A sparse right-hand-side file whose header asks for a dense block
/// beyond the limit is refused before it is allocated; duplicates that
/// overflow are refused naming the entry and the file they are in;
/// duplicates that do not are summed, and the report says so.
#[test]
fn solve_refuses_a_huge_rhs_block_and_overflowing_duplicates() {
    let n = 40_000;
    let mut a = format!("%%MatrixMarket matrix coordinate real general\n{n} {n} {n}\n");
    for i in 1..=n {
        a += &format!("{i} {i} 2\n");
    }
    let d = dir_with("solve-rhs", "a.mtx", &a);
    d.write(
        "wide.mtx",
        &format!("%%MatrixMarket matrix coordinate real general\n{n} 4096 1\n1 1 1\n"),
    );
    refuse(
        &d,
        &["solve", "a.mtx", "--rhs", "wide.mtx", "-o", "out.json"],
        &["wide.mtx", "4096 right-hand sides", "at most 134217728"],
    );
    d.write(
        "dup.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 4\n1 1 4\n2 2 1\n",
    );
    let o = accept(&d, &["solve", "dup.mtx", "--format", "json"], &[]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["duplicates_summed"], 1);
    // A = diag(8, 1), b = A 1: the solution is 1 only if the duplicates
    // were summed
    assert!(v["error_vs_ones"].as_f64().unwrap() < 1e-14, "{v}");
    let o = accept(&d, &["solve", "dup.mtx"], &[]);
    assert!(
        stdout(&o).contains("1 stored entry of A repeats"),
        "{}",
        stdout(&o)
    );
    d.write(
        "inf.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 2 3\n2 1 1e308\n2 1 1e308\n2 2 1\n",
    );
    refuse(
        &d,
        &["solve", "inf.mtx"],
        &["inf.mtx", "entry (2, 1) is inf", "duplicates"],
    );
    d.write(
        "b.mtx",
        "%%MatrixMarket matrix coordinate real general\n2 1 2\n2 1 -1e308\n2 1 -1e308\n",
    );
    refuse(
        &d,
        &["solve", "dup.mtx", "--rhs", "b.mtx"],
        &["b.mtx", "entry (2, 1) of the right-hand side is -inf"],
    );
}

/// An implicit tolerance below its floor is refused before any step (it
/// made the adaptive step crawl for ever), from the flag and from a scene.
#[test]
fn an_implicit_tolerance_below_its_floor_is_refused() {
    let d = dir_with(
        "implicit-tol",
        "s.toml",
        "dynamics = \"viscous\"\nimplicit_tol = 1e-13\n",
    );
    refuse(
        &d,
        &["settle", "s.toml", "-q", "-o", "out.json"],
        &["s.toml", "implicit_tol", "1e-13", "[1e-8, 0.1]"],
    );
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "10",
            "--width",
            "4",
            "--dynamics",
            "viscous",
            "--implicit-tol",
            "1e-20",
            "-q",
            "-o",
            "out.json",
        ],
        &["implicit_tol", "1e-20"],
    );
}

/// A scene file that sets nothing (a copy that failed) is refused, not
/// read as the defaults; a pile file and its table directory under one
/// name are refused before the settle, not after it.
#[test]
fn an_empty_scene_and_one_name_for_two_outputs_are_refused_before_settling() {
    let d = dir_with("empty-scene", "e.toml", "");
    d.write("c.toml", "# only a comment\n\n");
    for f in ["e.toml", "c.toml"] {
        refuse(
            &d,
            &["settle", f, "-q", "-o", "out.json"],
            &[f, "sets nothing"],
        );
    }
    // --max-time 0.01 would fail the settle: the clash is found first
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "20",
            "--width",
            "6",
            "--max-time",
            "0.01",
            "-q",
            "-o",
            "D",
            "--csv",
            "D",
        ],
        &["output D is written twice"],
    );
}

/// A stored spring beyond the coordinate limit is a unit mistake: refused
/// everywhere (it made the imbalance infinite, written as null in JSON).
#[test]
fn a_spring_beyond_the_coordinate_limit_is_refused() {
    let mut v = frictional();
    contacts_mut(&mut v)[0]["s"] = Value::from(1e300);
    refused_everywhere(
        "huge-spring",
        &v,
        &["contacts[0].s", "1e300", "at most 1e6"],
    );
}

/// Data files: an atom type beyond the declared count, and a type label
/// given to two types, are refused naming the lines (LAMMPS refuses
/// both).
#[test]
fn data_file_types_beyond_the_header_and_ambiguous_labels_are_refused() {
    let p = &piles().0;
    let good = data_file(p, " # sphere", "");
    let d = dir_with(
        "data-types",
        "t.data",
        &good.replace("2 atom types", "1 atom types"),
    );
    let first_floor = 12 + p.mobile.len();
    refuse(
        &d,
        &["info", "t.data", "--floor-type", "2"],
        &[
            "t.data",
            &format!("line {first_floor}"),
            "atom type 2 lies outside the 1..=1 atom types",
            "line 4",
        ],
    );
    d.write(
        "l.data",
        &good.replace(
            "\nAtoms # sphere",
            "\nAtom Type Labels\n\n1 wall\n2 wall\n\nAtoms # sphere",
        ),
    );
    refuse(
        &d,
        &["info", "l.data", "--floor-type", "wall"],
        &["l.data", "line 13", "\"wall\" is given twice"],
    );
}

/// Dumps: a last frame cut after its header says so; y bounds that are
/// not ylo < yhi are refused; atoms outside them are named in a note.
#[test]
fn dump_cut_frames_and_y_bounds_are_named() {
    let p = &piles().0;
    let good = dump_frame(p, 0, 0.0, "");
    let d = dir_with(
        "dump-y",
        "cut.dump",
        &(good.clone() + "ITEM: TIMESTEP\n100\n"),
    );
    refuse(
        &d,
        &["info", "cut.dump", "--floor-type", "2"],
        &[
            "cut.dump",
            "frame 2 of 2",
            "timestep 100",
            "cut short",
            "--frame",
        ],
    );
    accept(
        &d,
        &["info", "cut.dump", "--floor-type", "2", "--frame", "1"],
        &[],
    );
    d.write("inv.dump", &good.replace("\n-0.5 40\n", "\n40 -0.5\n"));
    refuse(
        &d,
        &["info", "inv.dump", "--floor-type", "2"],
        &["inv.dump", "line 7", "ylo < yhi"],
    );
    d.write("low.dump", &good.replace("\n-0.5 40\n", "\n-0.5 1\n"));
    accept(
        &d,
        &["info", "low.dump", "--floor-type", "2"],
        &["low.dump", "outside the box's y bounds (line 7)"],
    );
}

/// CSV: an empty `fixed` cell is refused, not read as mobile.
#[test]
fn a_csv_with_an_empty_fixed_cell_is_refused() {
    let d = dir_with(
        "csv-fixed",
        "p.csv",
        "# width=3\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,\n2.5,0,0.5,1\n1.0,0.8,0.45,0\n",
    );
    refuse(
        &d,
        &["info", "p.csv"],
        &["p.csv", "line 4", "column fixed is empty"],
    );
}

/// `tradeoff --plot` over the pile it reads is refused before the table
/// is computed, and a plot that cannot be written names the file.
#[test]
fn a_tradeoff_plot_over_its_input_is_refused_first() {
    let d = dir_with("tradeoff-plot", "p.png", &text(&frictionless()));
    let o = d.run(&["tradeoff", "p.png", "--no-md", "--plot", "p.png"]);
    assert_error(&o, &["p.png", "reads"]);
    assert_eq!(stdout(&o), "", "refused before the table");
}

/// `push` says the linear regime holds only when the MD agrees with the
/// linear solve, not merely when no contact opened: half a diameter of
/// push on one disk on the floor keeps its two contacts and is off by
/// about half.
#[test]
fn push_says_the_linear_regime_holds_only_when_md_agrees() {
    let d = Dir::new("push-verdict");
    accept(
        &d,
        &["settle", "--n", "1", "--width", "3", "-q", "-o", "one.json"],
        &[],
    );
    let o = accept(
        &d,
        &["push", "one.json", "--site", "0", "--push", "0.5"],
        &[],
    );
    let out = stdout(&o);
    assert!(!out.contains("the linear regime holds"), "{out}");
    assert!(out.contains("beyond the linear regime"), "{out}");
    let o = accept(&d, &["push", "one.json", "--site", "0"], &[]);
    assert!(
        stdout(&o).contains("the linear regime holds"),
        "{}",
        stdout(&o)
    );
}

/// A settle out of time whose kinetic energy is already below the stop
/// threshold says the checks did not all fit, not that it is above.
#[test]
fn a_settle_out_of_time_below_its_threshold_says_why() {
    let d = Dir::new("settle-why");
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "10",
            "--width",
            "4",
            "--finish",
            "none",
            "--max-time",
            "2",
            "--stop-ke",
            "1",
            "-q",
            "-o",
            "x.json",
        ],
        &[
            "is below stop_ke = 1e0 now",
            "consecutive checks",
            "--max-time",
        ],
    );
}

/// An output directory the settle cannot write into is refused before the
/// settle (a probe file), not after it; `--implicit-tol` on a scene of
/// explicit steps is named as unused.
#[test]
fn settle_checks_its_output_can_be_written_before_settling() {
    let d = Dir::new("settle-probe");
    // /proc takes no new file; --max-time 0.01 would fail the settle itself
    refuse(
        &d,
        &[
            "settle",
            "--n",
            "20",
            "--width",
            "6",
            "--max-time",
            "0.01",
            "-q",
            "-o",
            "/proc/isopile-pile.json",
        ],
        &["/proc/", "isopile-pile.json"],
    );
    accept(
        &d,
        &[
            "settle",
            "--n",
            "10",
            "--width",
            "4",
            "--implicit-tol",
            "1e-3",
            "-q",
            "-o",
            "p.json",
        ],
        &["--implicit-tol is not used"],
    );
}

/// Study specs: a name too long for a pile file, a measurement listed
/// twice, zeta on an ensemble with no frictional procedure; a model
/// listed twice is named as the spec spells it; a results directory `-`
/// is refused (it would be a directory named `-`).
#[test]
fn study_spec_names_measures_and_stdout_directories_are_checked() {
    let d = Dir::new("study-spec-more");
    let spec = |name: &str, procs: &str, measure: &str, responses: &str| {
        format!(
            "name = \"x\"\n[[ensemble]]\nname = \"{name}\"\nprocedures = [{procs}]\nk_n = [1e3]\n\
             seeds = 1\nn = 10\nwidth = 4\nmeasure = [{measure}]\nresponses = [{responses}]\n"
        )
    };
    let fl = "\"newtonian-random-frictionless\"";
    let cases = [
        (
            spec(&"e".repeat(101), fl, "\"count\"", "\"native\""),
            vec!["name", "at most 100 bytes"],
        ),
        (
            spec("s", fl, "\"count\", \"count\"", "\"native\""),
            vec!["measure", "count (listed twice)"],
        ),
        (
            spec("s", fl, "\"zeta\"", "\"native\""),
            vec!["measure", "zeta", "frictionless"],
        ),
        (
            spec("s", fl, "\"d_y\"", "\"native\", \"native\""),
            vec!["responses", "native (listed twice)"],
        ),
    ];
    for (k, (text, needles)) in cases.iter().enumerate() {
        let f = format!("s{k}.toml");
        d.write(&f, text);
        let mut all = vec![f.as_str()];
        all.extend(needles.iter().copied());
        refuse(&d, &["study", &f, "--out", "o", "--quiet"], &all);
    }
    d.write("ok.toml", &spec("s", fl, "\"count\"", "\"native\""));
    refuse(
        &d,
        &["study", "ok.toml", "--out", "-", "--quiet"],
        &["standard output"],
    );
    refuse(
        &d,
        &["study", "merge", "o", "--out", "-"],
        &["standard output"],
    );
}

/// An output directory that is a symbolic link to nothing is named as
/// such (not "File exists"), and nothing is created at the link's target.
#[test]
fn an_output_directory_that_is_a_dangling_link_says_so() {
    let d = Dir::new("dangling-dir");
    d.write("p.json", &text(&frictionless()));
    std::os::unix::fs::symlink(d.join("nowhere"), d.join("dang")).unwrap();
    refuse(
        &d,
        &["export", "p.json", "--to", "mtx", "-o", "dang"],
        &["dang", "symbolic link", "nowhere", "does not exist"],
    );
    assert!(!d.join("nowhere").exists());
}

/// Flags the kind of output does not read are named as unused: `draw
/// --site/--mode/--scale` where the picture has no push, mode or arrows,
/// `export --to csv` with a site or model flags.
#[test]
fn flags_a_picture_or_an_export_does_not_read_are_named() {
    let d = Dir::new("unused-flags");
    d.write("p.json", &text(&frictionless()));
    let o = accept(
        &d,
        &[
            "draw", "p.json", "--what", "forces", "--site", "2", "--mode", "1", "-o", "f.svg",
        ],
        &["note: --site, --mode not used by --what forces"],
    );
    assert!(o.status.success());
    let o = d.run(&[
        "draw",
        "p.json",
        "--what",
        "response",
        "--scale",
        "continuous",
        "-o",
        "r.svg",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("not used"), "{}", stderr(&o));
    accept(
        &d,
        &[
            "draw",
            "p.json",
            "--what",
            "rattlers",
            "--scale",
            "continuous",
            "-o",
            "a.svg",
        ],
        &["--scale not used by --what rattlers"],
    );
    accept(
        &d,
        &[
            "export",
            "p.json",
            "--to",
            "csv",
            "--prestress",
            "off",
            "-o",
            "e",
        ],
        &["not used by --to csv"],
    );
    let o = d.run(&["export", "p.json", "--to", "csv", "-o", "e2"]);
    assert!(!stderr(&o).contains("not used"), "{}", stderr(&o));
}

/// A message cut for length keeps its end, where the reason is: an output
/// name of 3000 bytes is refused as too long, and the message says so.
#[test]
fn a_long_message_keeps_its_reason() {
    let d = Dir::new("long-message");
    let name = format!("{}.json", "d".repeat(3000));
    refuse(
        &d,
        &["settle", "--n", "5", "--width", "4", "-q", "-o", &name],
        &["more bytes", "File name too long"],
    );
}
