//! The pile file: exact round trip, determinism, and rejection of bad files.

use isopile::pile::{Origin, Recipe, load, read_pile, write_pile};

use crate::util::*;

fn small_scene() -> Recipe {
    Recipe {
        n: 40,
        width: 8,
        k_n: 1e3,
        seed: 5,
        ..Recipe::default()
    }
}

fn small_pile_text() -> String {
    let p = crate::util::dem_settle(&small_scene()).unwrap().pile;
    let mut buf = Vec::new();
    write_pile(&p, &mut buf).unwrap();
    String::from_utf8(buf).unwrap()
}

#[test]
fn pile_round_trips_exactly() {
    let scene = Recipe {
        friction: isopile::law::Friction::Frictional,
        ..small_scene()
    };
    let p = crate::util::dem_settle(&scene).unwrap().pile;
    assert!(
        p.contacts.iter().any(|c| c.s != 0.0),
        "frictional pile should store springs"
    );
    let mut a = Vec::new();
    write_pile(&p, &mut a).unwrap();
    let q = read_pile(&a[..]).unwrap();
    assert_eq!(p, q, "every float must come back bit for bit");
    let mut b = Vec::new();
    write_pile(&q, &mut b).unwrap();
    assert_eq!(a, b);
}

#[test]
fn same_scene_and_seed_give_byte_identical_piles() {
    let d = Dir::new("determinism");
    let args = |out: &str| {
        vec![
            "settle",
            "--n",
            "60",
            "--width",
            "8",
            "--kn",
            "1e3",
            "--friction",
            "infinite",
            "--seed",
            "9",
            "-o",
            out,
            "--quiet",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    for out in ["a.json", "b.json"] {
        let a = args(out);
        let o = d.run(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = std::fs::read(d.join("a.json")).unwrap();
    let b = std::fs::read(d.join("b.json")).unwrap();
    assert_eq!(a, b);
    // a different seed gives a different pile
    let o = d.run(&[
        "settle",
        "--n",
        "60",
        "--width",
        "8",
        "--kn",
        "1e3",
        "--friction",
        "infinite",
        "--seed",
        "10",
        "-o",
        "c.json",
        "--quiet",
    ]);
    assert!(o.status.success());
    assert_ne!(a, std::fs::read(d.join("c.json")).unwrap());
}

#[test]
fn scene_file_and_flags_with_flags_winning() {
    let d = Dir::new("scene-file");
    d.write(
        "s.toml",
        "n = 30\nwidth = 6\nk_n = 1e3\nfriction = \"infinite\"\nseed = 4\n",
    );
    let o = d.run(&[
        "settle", "s.toml", "--n", "25", "-o", "p.json", "--quiet", "--csv", "csv",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
    assert_eq!(p.mobile.len(), 25);
    assert_eq!(p.width, 6.0);
    assert_eq!(p.law.k_t, 0.2e3);
    let disks = std::fs::read_to_string(d.join("csv/disks.csv")).unwrap();
    assert!(disks.starts_with("id,kind,index,x,y,radius,mass\n"));
    assert_eq!(disks.lines().count(), 1 + 25 + 6);
    let contacts = std::fs::read_to_string(d.join("csv/contacts.csv")).unwrap();
    assert!(contacts.starts_with("i,j,j_kind,image,delta,s,f_n,f_t\n"));
    assert_eq!(contacts.lines().count(), 1 + p.contacts.len());
}

#[test]
fn bad_scenes_are_rejected_by_name() {
    let d = Dir::new("bad-scene");
    d.write("typo.toml", "n = 30\nwidht = 6\n");
    assert_error(
        &d.run(&["settle", "typo.toml", "--quiet"]),
        &["typo.toml", "widht"],
    );
    assert_error(&d.run(&["settle", "--kn=-5", "--quiet"]), &["k_n", "-5"]);
    assert_error(&d.run(&["settle", "--n", "0", "--quiet"]), &["empty"]);
    assert_error(
        &d.run(&["settle", "missing.toml", "--quiet"]),
        &["missing.toml"],
    );
    // unknown flag values are usage errors (clap's exit code 2)
    let o = d.run(&["settle", "--friction", "some"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        d.files().iter().all(|f| !f.ends_with(".json")),
        "{:?}",
        d.files()
    );
}

#[test]
fn max_time_guard_fails_cleanly_without_a_pile_file() {
    let d = Dir::new("max-time");
    let o = d.run(&[
        "settle",
        "--n",
        "40",
        "--width",
        "8",
        "--kn",
        "1e3",
        "--max-time",
        "2",
        "-o",
        "p.json",
        "--quiet",
    ]);
    assert_error(
        &o,
        &["did not come to rest", "max_time", "finish_from = 1e-9"],
    );
    assert_eq!(d.files(), Vec::<String>::new());
}

#[test]
fn malformed_pile_files_are_rejected_with_the_field_and_value() {
    let d = Dir::new("malformed");
    let good = small_pile_text();
    d.write("good.json", &good);
    let o = d.run(&["info", "good.json"]);
    assert!(o.status.success(), "{}", stderr(&o));

    let truncated = &good[..good.len() / 2];
    d.write("truncated.json", truncated);
    assert_error(
        &d.run(&["info", "truncated.json"]),
        &["truncated.json", "EOF"],
    );

    let mobile_start = good.find("\"mobile\"").unwrap();
    let r_at = good[mobile_start..].find("\"radius\":").unwrap() + mobile_start;
    let neg = format!(
        "{}\"radius\":-0.45,{}",
        &good[..r_at],
        good[r_at..].split_once(',').unwrap().1
    );
    d.write("negative.json", &neg);
    assert_error(
        &d.run(&["info", "negative.json"]),
        &["negative.json", "mobile[0].radius", "-0.45"],
    );

    let nan = good.replacen("\"width\": 8.0", "\"width\": NaN", 1);
    assert_ne!(nan, good);
    d.write("nan.json", &nan);
    assert_error(&d.run(&["info", "nan.json"]), &["nan.json", "line 5"]);

    let big = good.replacen("\"width\": 8.0", "\"width\": 1e999", 1);
    d.write("inf.json", &big);
    assert_error(&d.run(&["info", "inf.json"]), &["inf.json"]);

    let c_at = good.find("\"contacts\": [").unwrap();
    let i_at = good[c_at..].find("\"i\":").unwrap() + c_at;
    let bad_index = format!(
        "{}\"i\":4000,{}",
        &good[..i_at],
        good[i_at..].split_once(',').unwrap().1
    );
    d.write("index.json", &bad_index);
    assert_error(
        &d.run(&["info", "index.json"]),
        &["index.json", "contacts[0].i", "4000"],
    );

    let version = good.replacen("\"version\": 2", "\"version\": 7", 1);
    d.write("version.json", &version);
    assert_error(
        &d.run(&["info", "version.json"]),
        &["version.json", "unknown pile version 7"],
    );

    let format = good.replacen("isopile-pile", "something-else", 1);
    d.write("format.json", &format);
    assert_error(
        &d.run(&["info", "format.json"]),
        &["format.json", "something-else"],
    );

    d.write("empty.json", "");
    assert_error(&d.run(&["info", "empty.json"]), &["empty.json"]);
    assert_error(
        &d.run(&["info", "nothing-here.json"]),
        &["nothing-here.json"],
    );
}

/// Every bundled pile is a version-1 file: it still loads, and the
/// version-2 file written from it reads back as the same pile, and writes
/// the same bytes again.
#[test]
fn version_1_files_load_and_read_as_their_version_2_file() {
    let dir = data("piles");
    let mut seen = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains("\"version\": 1,"),
            "{}: the bundled piles stay version-1 files",
            path.display()
        );
        let loaded = load(&path, &Default::default()).unwrap();
        assert_eq!(loaded.version, Some(1));
        let v1 = loaded.pile;
        let Origin::Settled { scene, settle, run } = &v1.origin else {
            panic!("{}: a settled pile", path.display());
        };
        assert_eq!(scene.n, v1.mobile.len());
        assert_eq!(
            settle.dt, run.dt,
            "the recipe's step is the one the run used"
        );
        let mut v2 = Vec::new();
        write_pile(&v1, &mut v2).unwrap();
        assert!(
            std::str::from_utf8(&v2)
                .unwrap()
                .contains("\"version\": 2,")
        );
        let back = read_pile(&v2[..]).unwrap();
        assert_eq!(
            back,
            v1,
            "{}: v1 and v2 of the same pile differ",
            path.display()
        );
        let mut again = Vec::new();
        write_pile(&back, &mut again).unwrap();
        assert_eq!(again, v2);
        seen += 1;
    }
    assert_eq!(seen, 5);
}

/// A version-2 write and read round-trips an imported pile exactly, with
/// its origin (format, file name, warnings).
#[test]
fn an_imported_pile_round_trips_with_its_origin() {
    let d = Dir::new("import-origin");
    d.write(
        "p.csv",
        "# width=3\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n1.0,0.8,0.45,0\n",
    );
    let loaded = load(&d.join("p.csv"), &Default::default()).unwrap();
    assert_eq!(loaded.version, None);
    let p = loaded.pile;
    match &p.origin {
        Origin::Imported { format, source, .. } => {
            assert_eq!(*format, isopile::pile::ImportFormat::Csv);
            assert_eq!(source.as_deref(), Some("p.csv"));
        }
        o => panic!("not imported: {o:?}"),
    }
    // labelled as what it is, never as a procedure it did not go through
    assert_eq!(p.procedure(), "imported-csv-frictionless");
    assert_eq!(p.seed(), 1);
    let mut a = Vec::new();
    write_pile(&p, &mut a).unwrap();
    let q = read_pile(&a[..]).unwrap();
    assert_eq!(p, q);
    let o = d.run(&["import", "p.csv", "-o", "p.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = d.run(&["info", "p.json", "p.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("pile v2"), "{out}");
    assert!(out.contains(" CSV\n"), "{out}");
}
