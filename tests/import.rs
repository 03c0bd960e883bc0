//! Piles made elsewhere: LAMMPS dump and data files and CSV, written here in
//! those tools' own formats, import to the same pile.

use isopile::pile::{Pile, Recipe, read_pile};

use crate::util::*;

fn source_pile() -> Pile {
    let scene = Recipe {
        n: 50,
        width: 8,
        k_n: 1e3,
        seed: 21,
        ..Recipe::default()
    };
    crate::util::dem_settle(&scene).unwrap().pile
}

/// All disks, floor last, as (type, x, y, radius, mass); type 2 = floor.
fn atoms(p: &Pile) -> Vec<(u32, f64, f64, f64, f64)> {
    let m = p.mobile.iter().map(|d| (1, d.x, d.y, d.radius, d.mass));
    let f = p.floor.iter().map(|d| (2, d.x, d.y, d.radius, d.mass));
    m.chain(f).collect()
}

fn lammps_dump(p: &Pile) -> String {
    let a = atoms(p);
    let mut s = format!(
        "ITEM: TIMESTEP\n250000\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp ff pp\n0.0000000000000000e+00 {:e}\n-5.0e-01 4.0e+01\n-5.0e-01 5.0e-01\nITEM: ATOMS id type x y z radius mass vx vy\n",
        a.len(),
        p.width
    );
    for (k, (t, x, y, r, m)) in a.iter().enumerate() {
        s += &format!("{} {t} {x:?} {y:?} 0 {r:?} {m:?} 0 0\n", k + 1);
    }
    s
}

fn lammps_data(p: &Pile) -> String {
    let a = atoms(p);
    let mut s = format!(
        "LAMMPS data file via write_data, version 2Aug2023, timestep = 250000, units = lj\n\n{} atoms\n2 atom types\n\n0 {:?} xlo xhi\n-0.5 40 ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n",
        a.len(),
        p.width
    );
    for (k, (t, x, y, r, m)) in a.iter().enumerate() {
        let density = m / (4.0 / 3.0 * std::f64::consts::PI * r * r * r);
        s += &format!(
            "{} {t} {:?} {density:?} {x:?} {y:?} 0 0 0 0\n",
            k + 1,
            2.0 * r
        );
    }
    s += "\nVelocities\n\n";
    for k in 0..a.len() {
        s += &format!("{} 0 0 0 0 0 0\n", k + 1);
    }
    s
}

fn csv(p: &Pile) -> String {
    let mut s = format!("# width={:?}\nx,y,radius,fixed,mass\n", p.width);
    for (t, x, y, r, m) in atoms(p) {
        s += &format!("{x:?},{y:?},{r:?},{},{m:?}\n", if t == 2 { 1 } else { 0 });
    }
    s
}

fn import(d: &Dir, file: &str, extra: &[&str]) -> Pile {
    let out = format!("{file}.pile.json");
    let mut args = vec!["import", file, "-o", &out];
    args.extend_from_slice(extra);
    let o = d.run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("tangential springs start at zero"));
    read_pile(std::fs::File::open(d.join(&out)).unwrap()).unwrap()
}

#[test]
fn lammps_dump_data_and_csv_import_to_the_same_pile() {
    let p = source_pile();
    let d = Dir::new("import-same");
    d.write("pile.dump", &lammps_dump(&p));
    d.write("pile.data", &lammps_data(&p));
    d.write("pile.csv", &csv(&p));
    let a = import(&d, "pile.dump", &["--floor-type", "2"]);
    let b = import(&d, "pile.data", &["--floor-type", "2"]);
    let c = import(&d, "pile.csv", &[]);
    let e = import(&d, "pile.dump", &["--floor-below", "0.1"]);
    for q in [&a, &b, &c, &e] {
        assert_eq!(q.width, p.width);
        assert_eq!(q.mobile.len(), p.mobile.len());
        assert_eq!(q.floor.len(), p.floor.len());
        for (u, v) in q.mobile.iter().zip(&p.mobile) {
            assert_eq!((u.x, u.y, u.radius), (v.x, v.y, v.radius));
            assert!((u.mass / v.mass - 1.0).abs() < 1e-12);
        }
        let key = |p: &Pile| {
            p.contacts
                .iter()
                .map(|c| (c.i, c.j, c.floor, c.image))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            key(q),
            key(&p),
            "contacts must be recomputed to the same network"
        );
        assert!(q.contacts.iter().all(|c| c.s == 0.0));
    }
    assert_eq!(a.contacts, c.contacts);
    assert_eq!(a.contacts, b.contacts);
    // every command reads the foreign file directly
    let o = d.run(&["info", "pile.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = d.run(&["info", "pile.dump", "--floor-type", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `text` with every number of 17 significant digits rounded to 6, as
/// `%g` writes them (the other fields untouched).
fn with_six_digits(text: &str) -> String {
    let round = |w: &str| match w.parse::<f64>() {
        Ok(v) if w.len() > 10 => format!("{v:.5e}"),
        _ => w.to_string(),
    };
    text.lines()
        .map(|l| {
            let sep = if l.contains(',') { "," } else { " " };
            l.split(sep).map(round).collect::<Vec<_>>().join(sep)
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn positions_of_six_digits_are_warned_about_in_every_format() {
    let p = source_pile();
    let d = Dir::new("import-coarse");
    d.write("full.csv", &csv(&p));
    d.write("g.dump", &with_six_digits(&lammps_dump(&p)));
    d.write("g.data", &with_six_digits(&lammps_data(&p)));
    d.write("g.csv", &with_six_digits(&csv(&p)));
    let warned =
        "positions carry at most 6 significant digits (as %g writes them): a resolution of";
    let o = d.run(&["import", "full.csv", "-o", "full.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains(warned), "{}", stderr(&o));
    for (file, extra) in [
        ("g.dump", &["--floor-type", "2"][..]),
        ("g.data", &["--floor-type", "2"][..]),
        ("g.csv", &[][..]),
    ] {
        let out = format!("{file}.json");
        let mut args = vec!["import", file, "-o", &out];
        args.extend_from_slice(extra);
        let o = d.run(&args);
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        assert!(stderr(&o).contains(warned), "{file}: {}", stderr(&o));
        // the pile file keeps the warning
        let text = std::fs::read_to_string(d.join(&out)).unwrap();
        assert!(text.contains(warned), "{file}: warning not stored");
        // and every command that reads the file directly says it too
        let mut args = vec!["info", file];
        args.extend_from_slice(extra);
        let o = d.run(&args);
        assert!(stderr(&o).contains(warned), "info {file}: {}", stderr(&o));
    }
}

#[test]
fn bad_foreign_files_are_rejected_naming_line_and_column() {
    let p = source_pile();
    let d = Dir::new("import-bad");
    let good = csv(&p);
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let row: Vec<&str> = lines[2].split(',').collect();
    lines[2] = format!("{},NaN,{}", row[0], row[2..].join(","));
    let nan = lines.join("\n");
    d.write("nan.csv", &nan);
    assert_error(
        &d.run(&["import", "nan.csv", "-o", "x.json"]),
        &["nan.csv", "line 3", "column y", "must be finite"],
    );

    d.write(
        "cols.csv",
        &good.replace("x,y,radius,fixed,mass", "x,height,radius,fixed,mass"),
    );
    assert_error(
        &d.run(&["import", "cols.csv", "-o", "x.json"]),
        &["cols.csv", "line 2", "x and y"],
    );

    d.write(
        "nohead.csv",
        &good.lines().skip(2).collect::<Vec<_>>().join("\n"),
    );
    assert_error(
        &d.run(&["import", "nohead.csv", "-o", "x.json"]),
        &["nohead.csv"],
    );

    let mut over = good.clone();
    let m = &p.mobile[0];
    over += &format!("{:?},{:?},{:?},0,1\n", m.x, m.y + 0.1, m.radius);
    d.write("overlap.csv", &over);
    assert_error(
        &d.run(&["import", "overlap.csv", "-o", "x.json"]),
        &["overlap.csv", "lines 3 and", "overlap by"],
    );

    d.write("nofloor.csv", &good.replace(",1,", ",0,"));
    assert_error(
        &d.run(&["import", "nofloor.csv", "-o", "x.json"]),
        &["nofloor.csv", "no floor"],
    );

    d.write(
        "nowidth.csv",
        &good.lines().skip(1).collect::<Vec<_>>().join("\n"),
    );
    assert_error(
        &d.run(&["import", "nowidth.csv", "-o", "x.json"]),
        &["nowidth.csv", "--import-width"],
    );
    assert_error(
        &d.run(&[
            "import",
            "nowidth.csv",
            "--import-width",
            "5",
            "-o",
            "x.json",
        ]),
        &["does not fit the periodic width 5"],
    );

    let dump = lammps_dump(&p);
    d.write("nofloor.dump", &dump);
    assert_error(
        &d.run(&["import", "nofloor.dump", "-o", "x.json"]),
        &["nofloor.dump", "--floor-type"],
    );
    d.write("short.dump", &dump[..dump.len() * 2 / 3]);
    assert_error(
        &d.run(&["import", "short.dump", "--floor-type", "2", "-o", "x.json"]),
        &["short.dump", "line"],
    );
    d.write(
        "ff.dump",
        &dump.replace("BOX BOUNDS pp ff pp", "BOX BOUNDS ff ff pp"),
    );
    assert_error(
        &d.run(&["import", "ff.dump", "--floor-type", "2", "-o", "x.json"]),
        &["ff.dump", "line 5", "not periodic"],
    );
    d.write(
        "noradius.dump",
        &dump.replace("z radius mass", "z size mass"),
    );
    assert_error(
        &d.run(&[
            "import",
            "noradius.dump",
            "--floor-type",
            "2",
            "-o",
            "x.json",
        ]),
        &["noradius.dump", "line 9", "radius or diameter"],
    );
    assert!(d.files().iter().all(|f| f != "x.json"), "{:?}", d.files());
}

/// What LAMMPS writes and a reader must not take at face value: a dump cut
/// off inside its last line (a dump still being written) is refused; a
/// dump without masses, and a data file (which does not record its
/// boundaries) with contacts across the x bounds, are read with a warning
/// that says so; a triclinic box with zero tilts is the orthogonal strip,
/// one with a tilt is refused; `info` prints no kinetic energy it does not
/// know.
#[test]
fn lammps_files_are_read_for_what_they_say_and_warned_about_what_they_do_not() {
    let p = source_pile();
    let d = Dir::new("import-lammps-edges");
    let dump = lammps_dump(&p);
    // cut inside the last number
    let cut = &dump[..dump.trim_end().len() - 3];
    d.write("cut.dump", cut);
    let o = d.run(&["info", "cut.dump", "--floor-type", "2"]);
    let last = cut.lines().count().to_string();
    assert_error(&o, &["cut.dump", &format!("line {last}"), "cut off"]);
    // no mass column
    let no_mass = dump
        .replace("radius mass vx vy", "radius vx vy")
        .lines()
        .map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            if w.len() == 9 && !l.starts_with("ITEM") {
                [&w[..6], &w[7..]].concat().join(" ")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    d.write("nomass.dump", &no_mass);
    let o = d.run(&["info", "nomass.dump", "--floor-type", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no mass column"), "{}", stderr(&o));
    // a data file: contacts across x, so it says it took x as periodic
    d.write("pile.data", &lammps_data(&p));
    let crossing = p.contacts.iter().filter(|c| c.image != 0).count();
    let o = d.run(&["info", "pile.data", "--floor-type", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).contains("does not record its boundaries"),
        crossing > 0,
        "{crossing} crossing contacts: {}",
        stderr(&o)
    );
    assert!(crossing > 0, "the source pile should wrap");
    // the max KE column: n/a for an imported pile
    let line = stdout(&o)
        .lines()
        .find(|l| l.starts_with("pile.data"))
        .unwrap()
        .to_string();
    assert!(line.contains("n/a"), "{line}");
    // triclinic with zero tilts: the same pile; with a tilt: refused
    let tri = dump
        .replace(
            "ITEM: BOX BOUNDS pp ff pp",
            "ITEM: BOX BOUNDS xy xz yz pp ff pp",
        )
        .replace(
            &format!("0.0000000000000000e+00 {:e}\n", p.width),
            &format!("0.0000000000000000e+00 {:e} 0\n", p.width),
        )
        .replace("-5.0e-01 4.0e+01\n", "-5.0e-01 4.0e+01 0\n")
        .replace("-5.0e-01 5.0e-01\n", "-5.0e-01 5.0e-01 0\n");
    d.write("tri.dump", &tri);
    d.write("plain.dump", &dump);
    let a = import(&d, "tri.dump", &["--floor-type", "2"]);
    let b = import(&d, "plain.dump", &["--floor-type", "2"]);
    assert_eq!(a.mobile.len(), b.mobile.len());
    for (u, v) in a.mobile.iter().zip(&b.mobile) {
        assert_eq!((u.x, u.y, u.radius), (v.x, v.y, v.radius));
    }
    assert_eq!(a.contacts.len(), b.contacts.len());
    d.write("tilt.dump", &tri.replacen(" 0\n", " 0.5\n", 1));
    let o = d.run(&["info", "tilt.dump", "--floor-type", "2"]);
    assert_error(&o, &["tilt.dump", "tilt"]);
}

/// LAMMPS type labels (`write_data ... types labels`, a dump's `typelabel`
/// column): `--floor-type wall` selects the floor by its label, and the
/// pile is the one the numbered files give; a number where the dump has
/// only labels, or a label it lacks, is refused naming the labels.
#[test]
fn lammps_type_labels_select_the_floor() {
    let p = source_pile();
    let d = Dir::new("import-type-labels");
    let label = |t: &str| if t == "2" { "wall" } else { "grain" };
    let data = lammps_data(&p);
    let mut labelled = String::new();
    let mut in_atoms = false;
    for l in data.lines() {
        if l.starts_with("Atoms") {
            labelled += "Atom Type Labels\n\n1 grain\n2 wall\n\n";
            in_atoms = true;
        } else if l.starts_with("Velocities") {
            in_atoms = false;
        }
        let w: Vec<&str> = l.split(' ').collect();
        if in_atoms && w.len() == 10 {
            let mut w = w.clone();
            w[1] = label(w[1]);
            labelled += &(w.join(" ") + "\n");
        } else {
            labelled += &(l.to_string() + "\n");
        }
    }
    d.write("labels.data", &labelled);
    d.write("plain.data", &data);
    let dump = lammps_dump(&p).replace("id type x y", "id typelabel x y");
    let dump: String = dump
        .lines()
        .map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            if w.len() == 9 && !l.starts_with("ITEM") {
                let mut w = w.clone();
                w[1] = label(w[1]);
                w.join(" ") + "\n"
            } else {
                l.to_string() + "\n"
            }
        })
        .collect();
    d.write("labels.dump", &dump);
    let reference = import(&d, "plain.data", &["--floor-type", "2"]);
    for file in ["labels.data", "labels.dump"] {
        let q = import(&d, file, &["--floor-type", "wall"]);
        assert_eq!(q.floor.len(), reference.floor.len(), "{file}");
        assert_eq!(q.mobile.len(), reference.mobile.len(), "{file}");
        assert_eq!(q.contacts.len(), reference.contacts.len(), "{file}");
    }
    let o = d.run(&["info", "labels.dump", "--floor-type", "2"]);
    assert_error(&o, &["labels.dump", "by label", "grain, wall"]);
    let o = d.run(&["info", "labels.dump", "--floor-type", "floor"]);
    assert_error(&o, &["labels.dump", "\"floor\"", "grain, wall"]);
    let o = d.run(&["info", "plain.data", "--floor-type", "wall"]);
    assert_error(&o, &["plain.data", "names no type labels"]);
}
