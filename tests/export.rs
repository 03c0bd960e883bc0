//! Export: Matrix Market read back and solved by a generic dense solver;
//! VTK PolyData checked structurally and for a round trip of its numbers.

use crate::util::*;

fn read_mtx(text: &str) -> (usize, usize, Vec<(usize, usize, f64)>) {
    let mut lines = text.lines().filter(|l| !l.starts_with('%'));
    let head: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let entries: Vec<(usize, usize, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (
                f[0].parse::<usize>().unwrap() - 1,
                f[1].parse::<usize>().unwrap() - 1,
                f[2].parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(entries.len(), head[2], "nnz line must match the entries");
    (head[0], head[1], entries)
}

fn small_pile(d: &Dir, friction: &str) {
    let o = d.run(&[
        "settle",
        "--n",
        "60",
        "--width",
        "8",
        "--kn",
        "1e3",
        "--seed",
        "4",
        "--friction",
        friction,
        "-o",
        "p.json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn matrix_market_export_solved_by_a_dense_lu_gives_our_d_y() {
    for friction in ["none", "infinite"] {
        let d = Dir::new("export-mtx");
        small_pile(&d, friction);
        let o = d.run(&["export", "p.json", "--to", "mtx", "-o", "m"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let (n, m, k) = read_mtx(&std::fs::read_to_string(d.join("m/K_ff.mtx")).unwrap());
        assert_eq!(n, m);
        let rhs = std::fs::read_to_string(d.join("m/rhs.mtx")).unwrap();
        let mut rl = rhs.lines().filter(|l| !l.starts_with('%'));
        assert_eq!(rl.next().unwrap(), format!("{n} 1"));
        let b: Vec<f64> = rl.map(|l| l.parse().unwrap()).collect();
        let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
        for &(i, j, v) in &k {
            a[(i, j)] += v;
        }
        // read back, the matrix is exactly the one isopile assembles
        let pile =
            isopile::pile::read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
        let rule = if friction == "none" {
            isopile::network::RattlerRule::Frictionless
        } else {
            isopile::network::RattlerRule::Frictional
        };
        let net = isopile::network::ContactNetwork::from_pile(&pile, rule).unwrap();
        let ours =
            isopile::stiffness::assemble(&net, &pile.law, pile.law.friction, &Default::default())
                .unwrap();
        assert_eq!(ours.ff_dense(), a, "{friction}: K_ff read back differs");
        let x = a
            .clone()
            .lu()
            .solve(&nalgebra::DVector::from_vec(b.clone()))
            .unwrap();
        let comps: Vec<String> = std::fs::read_to_string(d.join("m/dofs.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().to_string())
            .collect();
        assert_eq!(comps.len(), n);
        let dy: f64 = x
            .iter()
            .zip(&comps)
            .filter(|(_, c)| *c == "u_y")
            .map(|(v, _)| v.abs())
            .sum();
        let o = d.run(&["respond", "p.json", "--format", "json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let ours = v["D_y"].as_f64().unwrap();
        assert!(
            (dy - ours).abs() <= 1e-10 * ours,
            "{friction}: dense LU {dy} vs respond {ours}"
        );
        // K_fb has one column per floor dof
        let (nb_rows, _, _) = read_mtx(&std::fs::read_to_string(d.join("m/K_fb.mtx")).unwrap());
        assert_eq!(nb_rows, n);
    }
}

fn attr(tag: &str, name: &str) -> usize {
    let k = tag.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
    tag[k..tag[k..].find('"').unwrap() + k].parse().unwrap()
}

fn data_array(text: &str, section: &str, name: &str) -> Vec<f64> {
    let s = &text[text.find(&format!("<{section}")).unwrap()..];
    let s = &s[..s.find(&format!("</{section}>")).unwrap()];
    let k = s.find(&format!("Name=\"{name}\"")).unwrap();
    let body = &s[k..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
    body.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn vtk_polydata_is_structurally_sound_and_round_trips() {
    let d = Dir::new("export-vtk");
    small_pile(&d, "infinite");
    let o = d.run(&["export", "p.json", "--to", "vtk", "-o", "v"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(d.join("v/pile.vtp")).unwrap();
    assert!(text.starts_with("<?xml") && text.contains("<VTKFile type=\"PolyData\""));
    let piece = &text[text.find("<Piece").unwrap()..];
    let piece = &piece[..piece.find('>').unwrap()];
    let (np, nv, nl) = (
        attr(piece, "NumberOfPoints"),
        attr(piece, "NumberOfVerts"),
        attr(piece, "NumberOfLines"),
    );
    let pile = isopile::pile::read_pile(std::fs::File::open(d.join("p.json")).unwrap()).unwrap();
    assert_eq!(nv, pile.mobile.len() + pile.floor.len());
    assert_eq!(nl, pile.contacts.len());
    let pts = data_array(&text, "Points", "Points");
    assert_eq!(pts.len(), 3 * np);
    for (k, disk) in pile.mobile.iter().enumerate() {
        assert_eq!(
            (pts[3 * k], pts[3 * k + 1]),
            (disk.x, disk.y),
            "point {k} must round-trip"
        );
    }
    for (name, len) in [("radius", np), ("floor", np), ("d", 3 * np)] {
        assert_eq!(data_array(&text, "PointData", name).len(), len, "{name}");
    }
    let f_n = data_array(&text, "CellData", "f_n");
    assert_eq!(f_n.len(), nv + nl);
    for (k, c) in pile.contacts.iter().enumerate() {
        assert_eq!(f_n[nv + k], pile.law.k_n * c.delta);
    }
    // offsets: verts 1..=nv, lines 2, 4, ..; every index a valid point
    let conn = data_array(&text, "Lines", "connectivity");
    let offs = data_array(&text, "Lines", "offsets");
    assert_eq!(conn.len(), 2 * nl);
    assert_eq!(offs, (1..=nl).map(|k| 2.0 * k as f64).collect::<Vec<_>>());
    assert!(conn.iter().all(|&p| (p as usize) < np));
    let voffs = data_array(&text, "Verts", "offsets");
    assert_eq!(voffs.len(), nv);
    assert_eq!(*voffs.last().unwrap() as usize, nv);
    // no contact line longer than a contact
    for pair in conn.chunks(2) {
        let (a, b) = (pair[0] as usize, pair[1] as usize);
        let l =
            ((pts[3 * a] - pts[3 * b]).powi(2) + (pts[3 * a + 1] - pts[3 * b + 1]).powi(2)).sqrt();
        assert!(l < 1.0 + 1e-9, "line {a}-{b} has length {l}");
    }
}
