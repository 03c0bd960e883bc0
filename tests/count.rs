//! `isopile count` and the counting library (issue 4).

use std::sync::OnceLock;

use isopile::count::{
    CountParams, CountReport, NumericPolicy, Tangential, Verdict, count, count_unchecked,
};
use isopile::law::{ContactLaw, Friction};
use isopile::math::wrap_x;
use isopile::pile::{Body, Contact, Disk, Pile, Recipe, write_pile};

use crate::util::*;

const SQRT3_2: f64 = 0.866_025_403_784_438_6;

fn disk(x: f64, y: f64, r: f64) -> Disk {
    Disk {
        x,
        y,
        radius: r,
        mass: (2.0 * r) * (2.0 * r),
    }
}

/// A hand-built pile on `width` floor disks of diameter 1 at x = k + 1/2;
/// contacts are recomputed from the overlaps by the network, so `contacts`
/// stays empty.
fn hand_pile(width: u32, mobile: Vec<Disk>, friction: Friction) -> Pile {
    let k_n = 1e3;
    let law = match friction {
        Friction::Frictionless => ContactLaw::frictionless(k_n),
        Friction::Frictional => ContactLaw::frictional(k_n),
    };
    let recipe = Recipe {
        n: mobile.len(),
        width,
        k_n,
        friction,
        ..Recipe::default()
    };
    Pile {
        width: width as f64,
        floor: (0..width).map(|k| disk(k as f64 + 0.5, 0.0, 0.5)).collect(),
        mobile,
        contacts: Vec::new(),
        law,
        origin: crate::util::hand_origin(&recipe, 0.0),
        isopile_version: "test".into(),
    }
}

fn count_all(p: &Pile) -> CountReport {
    count(
        p,
        &CountParams {
            numeric: NumericPolicy::Always,
            ..CountParams::default()
        },
    )
    .unwrap()
}

/// Radius a hair above 1/2 so touching lattice neighbours overlap.
const R: f64 = 0.5001;

#[test]
fn disk_on_two_floor_disks_is_isostatic() {
    let p = hand_pile(4, vec![disk(1.0, SQRT3_2, R)], Friction::Frictionless);
    let r = count_all(&p);
    let g = &r.rigidity;
    assert_eq!((r.coordination.n_mm, r.coordination.n_mf), (0, 2));
    assert!(r.coordination.rattlers.is_empty());
    assert_eq!(
        (
            g.n_dof,
            g.n_con,
            g.rank,
            g.floppy_modes,
            g.self_stress_states
        ),
        (2, 2, 2, 0, 0)
    );
    assert_eq!(g.verdict(), Verdict::Isostatic);
    assert_eq!(g.pebble_agrees(), Some(true));
    assert_eq!(r.clusters.count(), 1);
    assert!(r.clusters.grounded[0]);
}

#[test]
fn frictional_disk_on_one_floor_disk_is_floppy() {
    // straight above floor disk 1: it carries its weight but can roll
    let p = hand_pile(4, vec![disk(1.5, 1.0 - 1e-4, 0.5)], Friction::Frictional);
    let r = count_all(&p);
    let g = &r.rigidity;
    assert!(r.coordination.rattlers.is_empty());
    assert_eq!(
        (
            g.n_dof,
            g.n_con,
            g.rank,
            g.floppy_modes,
            g.self_stress_states
        ),
        (3, 2, 2, 1, 0)
    );
    assert_eq!(g.verdict(), Verdict::NotRigid);
    assert_eq!(g.pebble_agrees(), Some(true));
    // the same disk on two floor disks is held by 4 constraints on 3 dof
    let p = hand_pile(4, vec![disk(1.0, SQRT3_2, R)], Friction::Frictional);
    let g = count_all(&p).rigidity;
    assert_eq!(
        (
            g.n_dof,
            g.n_con,
            g.rank,
            g.floppy_modes,
            g.self_stress_states
        ),
        (3, 4, 3, 0, 1)
    );
}

/// Rows of 3, 2, 1 disks on a triangular lattice over floor disks 0..3.
fn triangle_patch(friction: Friction) -> Pile {
    let mut m = Vec::new();
    for (row, xs) in [vec![1.0, 2.0, 3.0], vec![1.5, 2.5], vec![2.0]]
        .into_iter()
        .enumerate()
    {
        for x in xs {
            m.push(disk(x, (row + 1) as f64 * SQRT3_2, R));
        }
    }
    hand_pile(6, m, friction)
}

#[test]
fn complete_triangular_patch_has_self_stress() {
    let r = count_all(&triangle_patch(Friction::Frictionless));
    let g = &r.rigidity;
    assert_eq!((r.coordination.n_mm, r.coordination.n_mf), (9, 6));
    assert_eq!((g.n_dof, g.n_con, g.rank), (12, 15, 12));
    assert_eq!((g.floppy_modes, g.self_stress_states), (0, 3));
    assert_eq!(g.verdict(), Verdict::Hyperstatic);
    assert_eq!(g.pebble_agrees(), Some(true));
    assert_eq!(r.clusters.count(), 1);
    assert_eq!(r.clusters.largest(), 6);
    let g = count_all(&triangle_patch(Friction::Frictional)).rigidity;
    assert_eq!(
        (
            g.n_dof,
            g.n_con,
            g.rank,
            g.floppy_modes,
            g.self_stress_states
        ),
        (18, 30, 18, 0, 12)
    );
    assert_eq!(g.pebble_agrees(), Some(true));
}

#[test]
fn square_patch_has_floppy_modes() {
    // two columns of two disks standing on floor disks 1 and 2
    let m = vec![
        disk(1.5, 1.0 - 1e-4, R),
        disk(2.5, 1.0 - 1e-4, R),
        disk(1.5, 2.0 - 2e-4, R),
        disk(2.5, 2.0 - 2e-4, R),
    ];
    let r = count_all(&hand_pile(4, m, Friction::Frictionless));
    let g = &r.rigidity;
    assert!(
        r.coordination.rattlers.is_empty(),
        "{:?}",
        r.coordination.rattlers
    );
    assert_eq!((r.coordination.n_mm, r.coordination.n_mf), (4, 2));
    assert_eq!(
        (
            g.n_dof,
            g.n_con,
            g.rank,
            g.floppy_modes,
            g.self_stress_states
        ),
        (8, 6, 6, 2, 0)
    );
    assert_eq!(g.verdict(), Verdict::NotRigid);
    assert_eq!(g.pebble_agrees(), Some(true));
    assert!(r.clusters.largest() < 4);
}

/// Small settled piles, both frictions, a few seeds (settled once per run).
fn random_piles() -> &'static [Pile] {
    static PILES: OnceLock<Vec<Pile>> = OnceLock::new();
    PILES.get_or_init(|| {
        let mut scenes = Vec::new();
        for seed in 1..=3 {
            for friction in [Friction::Frictionless, Friction::Frictional] {
                scenes.push(Recipe {
                    n: 60,
                    width: 8,
                    k_n: 1e3,
                    friction,
                    seed,
                    ..Recipe::default()
                });
            }
        }
        scenes.push(Recipe {
            n: 40,
            width: 6,
            k_n: 1e3,
            friction: Friction::Frictional,
            seed: 9,
            ..Recipe::default()
        });
        use rayon::prelude::*;
        scenes
            .par_iter()
            .map(|s| dem_settle(s).unwrap().pile)
            .collect()
    })
}

/// The compatibility matrix C (rows: constraints, columns: dofs) built here
/// from the contact frames, independently of the library's: a normal row
/// $(n, -n)$ on $(u_i, u_j)$, and with rotations a tangential row
/// $(t, -t, -a_i, -a_j)$ on $(u_i, u_j, \theta_i, \theta_j)$; the floor is
/// pinned.
fn independent_compatibility(p: &Pile, frictional: bool) -> (nalgebra::DMatrix<f64>, usize) {
    use isopile::network::{Body, ContactNetwork, RattlerRule};
    let rule = if frictional {
        RattlerRule::Frictional
    } else {
        RattlerRule::Frictionless
    };
    let net = ContactNetwork::from_pile(p, rule).unwrap();
    let per = if frictional { 3 } else { 2 };
    let mut col = vec![None; net.n_mobile];
    let mut n = 0;
    for (i, &r) in net.rattler.iter().enumerate() {
        if !r {
            col[i] = Some(n);
            n += per;
        }
    }
    let active: Vec<_> = net.active_contacts().collect();
    let m = active.len() * if frictional { 2 } else { 1 };
    let mut c = nalgebra::DMatrix::<f64>::zeros(m, n);
    for (k, a) in active.iter().enumerate() {
        let g = &a.geom;
        let rows = if frictional { 2 * k } else { k };
        let ci = col[a.i as usize].unwrap();
        c[(rows, ci)] = g.n.x;
        c[(rows, ci + 1)] = g.n.y;
        if frictional {
            c[(rows + 1, ci)] = g.t.x;
            c[(rows + 1, ci + 1)] = g.t.y;
            c[(rows + 1, ci + 2)] = -g.arm_i;
        }
        if let Body::Mobile(j) = a.j {
            let cj = col[j as usize].unwrap();
            c[(rows, cj)] = -g.n.x;
            c[(rows, cj + 1)] = -g.n.y;
            if frictional {
                c[(rows + 1, cj)] = -g.t.x;
                c[(rows + 1, cj + 1)] = -g.t.y;
                c[(rows + 1, cj + 2)] = -g.arm_j;
            }
        }
    }
    (c, m)
}

/// Dimension of the null space of `a` (columns) from its own SVD: the
/// singular values below 1e-9 of the largest, and the columns beyond the
/// rows.
fn nullity(a: &nalgebra::DMatrix<f64>) -> usize {
    if a.ncols() == 0 {
        return 0;
    }
    if a.nrows() == 0 {
        return a.ncols();
    }
    let sv = a.clone().svd(false, false).singular_values;
    let big = sv.max();
    let rank = sv.iter().filter(|&&s| s > 1e-9 * big).count();
    a.ncols() - rank
}

/// Maxwell-Calladine from three independent computations: the floppy
/// modes N_f are the null space of C, the states of self-stress N_s the
/// null space of C^T, each from a dense SVD of its own matrix built here;
/// and N_f is again the null space of the material stiffness the library
/// assembles (C^T k C, a different code path). The count must agree with
/// all three, on settled piles of both frictions with both models.
#[test]
fn floppy_modes_and_self_stress_are_the_null_spaces_of_c_and_its_transpose() {
    use isopile::network::{ContactNetwork, RattlerRule};
    use isopile::stiffness::{Prestress, StiffnessParams, assemble};
    for p in random_piles() {
        for (tangential, frictional) in [(Tangential::Off, false), (Tangential::On, true)] {
            let r = count(
                p,
                &CountParams {
                    tangential,
                    numeric: NumericPolicy::Always,
                    ..CountParams::default()
                },
            )
            .unwrap();
            let g = &r.rigidity;
            let what = format!(
                "{} seed {} tangential {tangential:?}",
                p.procedure(),
                p.seed()
            );
            let (c, m) = independent_compatibility(p, frictional);
            assert_eq!((g.n_con, g.n_dof), (m, c.ncols()), "{what}");
            let n_f = nullity(&c);
            let n_s = nullity(&c.transpose());
            assert_eq!(g.floppy_modes, n_f, "{what}: N_f against null(C)");
            assert_eq!(g.self_stress_states, n_s, "{what}: N_s against null(C^T)");
            // the material stiffness of the library: its null space is N_f
            let rule = if frictional {
                RattlerRule::Frictional
            } else {
                RattlerRule::Frictionless
            };
            let net = ContactNetwork::from_pile(p, rule).unwrap();
            let k = assemble(
                &net,
                &p.law,
                p.law.friction,
                &StiffnessParams {
                    tangential: if frictional {
                        isopile::stiffness::Tangential::On
                    } else {
                        isopile::stiffness::Tangential::Off
                    },
                    prestress: Prestress::Off,
                },
            )
            .unwrap();
            let eig = k.ff_dense().symmetric_eigen().eigenvalues;
            let top = eig.amax();
            let zero = eig.iter().filter(|&&l| l.abs() < 1e-9 * top).count();
            assert_eq!(zero, n_f, "{what}: null(K_material) against null(C)");
            assert_eq!(g.pebble_rank, c.ncols() - n_f, "{what}: pebble game");
        }
    }
}

/// A special position the generic count gets wrong: a disk squeezed
/// between two floor disks along the floor line, its two contact normals
/// collinear. The pebble game sees two bars on a vertex with two dofs
/// (rigid at generic positions); at this position both constraints are
/// horizontal, so the disk slides up and down freely: the true rank is one
/// less. The count must take the rank from the geometry, say that the
/// pebble game disagrees, and report the floppy mode and the state of
/// self-stress. (The floor here has a gap where the disk sits, which the
/// pile readers and `count` refuse; `count_unchecked` takes it as it is.)
#[test]
fn collinear_contacts_lose_rank_that_the_generic_count_keeps() {
    let mut p = hand_pile(8, vec![disk(3.5, 0.0, 0.5 + 1e-4)], Friction::Frictionless);
    p.floor.remove(3);
    let e = count(&p, &CountParams::default()).unwrap_err().to_string();
    assert!(e.contains("floor must tile the strip"), "{e}");
    let r = count_unchecked(
        &p,
        &CountParams {
            numeric: NumericPolicy::Always,
            remove_rattlers: false,
            ..CountParams::default()
        },
    )
    .unwrap();
    let g = &r.rigidity;
    assert_eq!((g.n_dof, g.n_con), (2, 2));
    assert_eq!(g.pebble_rank, 2, "generic: both bars independent");
    assert_eq!(g.rank, 1, "the geometry loses one: {g:?}");
    assert_eq!(g.pebble_agrees(), Some(false));
    assert_eq!((g.floppy_modes, g.self_stress_states), (1, 1));
    // and independently
    let (c, _) = independent_compatibility_all(&p);
    assert_eq!(nullity(&c), 1);
    assert_eq!(nullity(&c.transpose()), 1);
}

/// [`independent_compatibility`] for frictionless disks with no rattler
/// removed (the hand-built case above).
fn independent_compatibility_all(p: &Pile) -> (nalgebra::DMatrix<f64>, usize) {
    use isopile::network::Body;
    let t = isopile::pile::touching_pairs(p).unwrap();
    let n = 2 * p.mobile.len();
    let mut c = nalgebra::DMatrix::<f64>::zeros(t.len(), n);
    for (k, a) in t.iter().enumerate() {
        let ci = 2 * a.i as usize;
        c[(k, ci)] = a.geom.n.x;
        c[(k, ci + 1)] = a.geom.n.y;
        if let Body::Mobile(j) = a.j {
            c[(k, 2 * j as usize)] = -a.geom.n.x;
            c[(k, 2 * j as usize + 1)] = -a.geom.n.y;
        }
    }
    let m = t.len();
    (c, m)
}

#[test]
fn settled_frictionless_piles_are_rigid() {
    for p in random_piles()
        .iter()
        .filter(|p| p.law.friction == Friction::Frictionless)
    {
        let g = count_all(p).rigidity;
        assert_eq!(g.floppy_modes, 0, "seed {}: {g:?}", p.seed());
    }
}

fn fingerprint(r: &CountReport) -> Vec<String> {
    let c = &r.coordination;
    let g = &r.rigidity;
    let mut sizes: Vec<usize> = r.clusters.members.iter().map(|m| m.len()).collect();
    sizes.sort_unstable();
    vec![
        format!("{} {} {} {}", c.n, c.n_mm, c.n_mf, c.rattlers.len()),
        format!(
            "{:.12} {:.12} {:.12} {}",
            c.z, c.z_prime, c.z_bulk, c.n_bulk
        ),
        format!(
            "{} {} {} {} {}",
            g.n_dof,
            g.n_con,
            g.rank,
            g.pebble_rank,
            g.numeric.unwrap().rank
        ),
        format!("{sizes:?}"),
        format!(
            "{:?}",
            r.zeta.as_ref().map(|z| (&z.counts, z.below, z.above))
        ),
    ]
}

#[test]
fn counts_are_invariant_under_relabelling_and_shifting_in_x() {
    for p in random_piles() {
        let base = fingerprint(&count_all(p));
        // relabel: reverse-interleave the mobile disks, keep the contacts' springs
        let n = p.mobile.len();
        let perm: Vec<usize> = (0..n)
            .map(|k| if k % 2 == 0 { n - 1 - k / 2 } else { k / 2 })
            .collect();
        let mut inv = vec![0; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old] = new;
        }
        let mut q = p.clone();
        q.mobile = perm.iter().map(|&old| p.mobile[old]).collect();
        q.contacts = p
            .contacts
            .iter()
            .map(|c| {
                let mut c: Contact = *c;
                c.i = inv[c.i as usize] as u32;
                if !c.floor {
                    c.j = inv[c.j as usize] as u32;
                }
                c
            })
            .collect();
        assert_eq!(
            fingerprint(&count_all(&q)),
            base,
            "relabelled seed {}",
            p.seed()
        );
        // shift everything (floor included) by a non-lattice amount, wrapped
        for dx in [0.37, 3.9] {
            let mut q = p.clone();
            for d in q.mobile.iter_mut().chain(q.floor.iter_mut()) {
                d.x = wrap_x(d.x + dx, q.width);
            }
            // the stored periodic images follow the shift (a pair that now
            // touches across the boundary is stored through its new image)
            let images: std::collections::HashMap<(u32, u32, bool), i32> =
                isopile::pile::touching_pairs(&q)
                    .unwrap()
                    .into_iter()
                    .map(|t| match t.j {
                        Body::Mobile(j) => ((t.i, j, false), t.geom.image),
                        Body::Floor(k) => ((t.i, k, true), t.geom.image),
                    })
                    .collect();
            for c in &mut q.contacts {
                let (a, b) = if c.floor || c.i < c.j {
                    (c.i, c.j)
                } else {
                    (c.j, c.i)
                };
                let image = images[&(a, b, c.floor)];
                c.image = if c.floor || c.i < c.j { image } else { -image };
            }
            assert_eq!(
                fingerprint(&count_all(&q)),
                base,
                "shifted by {dx}, seed {}",
                p.seed()
            );
        }
    }
}

#[test]
fn frictional_piles_report_zeta() {
    for p in random_piles() {
        let r = count_all(p);
        match p.law.friction {
            Friction::Frictionless => assert!(r.zeta.is_none()),
            Friction::Frictional => {
                let z = r.zeta.unwrap();
                let total: u64 = z.counts.iter().sum::<u64>() + z.below + z.above;
                assert_eq!(total as usize, r.coordination.n_mm + r.coordination.n_mf);
                assert_eq!(z.edges.len(), z.counts.len() + 1);
                assert!((z.edges[z.counts.len()] - 1e4).abs() < 1e-6);
                assert!(z.max > 0.0);
            }
        }
    }
}

fn write_pile_file(d: &Dir, name: &str, p: &Pile) -> std::path::PathBuf {
    let path = d.join(name);
    write_pile(p, std::fs::File::create(&path).unwrap()).unwrap();
    path
}

#[test]
fn cli_table_json_csv_and_out_dir() {
    let d = Dir::new("count-cli");
    let piles = random_piles();
    write_pile_file(&d, "a.json", &piles[0]);
    write_pile_file(&d, "b.json", &piles[1]);
    write_pile_file(&d, "c.json", &piles[2]);
    assert_eq!(d.files(), ["a.json", "b.json", "c.json"]);
    let o = d.run(&["count", "a.json", "b.json", "c.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for needle in [
        "N_mm",
        "z_bulk",
        "verdict",
        "a.json",
        "b.json",
        "mean +- standard error",
        "zeta",
    ] {
        assert!(out.contains(needle), "table lacks {needle:?}:\n{out}");
    }
    let o = d.run(&["count", "a.json", "b.json", "c.json", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let first = &v["piles"][0];
    for key in [
        "n",
        "n_mm",
        "n_mf",
        "z",
        "z_prime",
        "z_bulk",
        "rattlers",
        "n_dof",
        "n_con",
        "rank",
        "floppy_modes",
        "self_stress_states",
        "verdict",
    ] {
        assert!(!first[key].is_null(), "json lacks {key}: {first}");
    }
    let (n_con, n_dof) = (
        first["n_con"].as_i64().unwrap(),
        first["n_dof"].as_i64().unwrap(),
    );
    let (n_s, n_f) = (
        first["self_stress_states"].as_i64().unwrap(),
        first["floppy_modes"].as_i64().unwrap(),
    );
    assert_eq!(n_con - n_dof, n_s - n_f);
    // a and c are the same procedure and k_n: one group of 2, b another
    let groups = v["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 2);
    assert!(
        groups
            .iter()
            .any(|g| g["piles"] == 2 && g["z"]["stderr"].is_number())
    );
    let o = d.run(&["count", "a.json", "--format", "csv", "--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = stdout(&o);
    assert!(
        csv.starts_with("file,procedure,k_n,seed,n,n_mm,n_mf,z,z_prime"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 2);
    let disks = std::fs::read_to_string(d.join("out/a-disks.csv")).unwrap();
    assert!(
        disks.starts_with("i,x,y,radius,contacts,rattler,bulk,cluster"),
        "{disks}"
    );
    assert_eq!(disks.lines().count(), piles[0].mobile.len() + 1);
    assert!(d.join("out/summary.csv").exists() && d.join("out/groups.csv").exists());
    let o = d.run(&["count", "b.json", "--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("out/b-zeta.csv").exists());
}

#[test]
fn cli_bad_input_names_the_file() {
    let d = Dir::new("count-bad");
    d.write(
        "bad.json",
        "{\"format\": \"isopile-pile\", \"version\": 1, \"width\": ",
    );
    assert_error(&d.run(&["count", "bad.json"]), &["bad.json"]);
    assert_error(&d.run(&["count", "missing.json"]), &["missing.json"]);
    d.write("notpile.json", "{\"format\": \"something else\"}");
    assert_error(
        &d.run(&["count", "notpile.json"]),
        &["notpile.json", "format"],
    );
}

#[test]
fn a_floating_band_around_the_strip_is_where_the_planar_pebble_count_falls_short() {
    // two rows of 3 disks, triangulated, closing around a strip of width 3,
    // far above the floor: rank 2N - 2 on the strip (no rotation), 2N - 3
    // for the planar pebble count. The report flags it.
    let mut m = Vec::new();
    for x in [0.5, 1.5, 2.5] {
        m.push(disk(x, 5.0, R));
    }
    for x in [1.0, 2.0, 0.0] {
        m.push(disk(x, 5.0 + SQRT3_2, R));
    }
    let p = hand_pile(3, m, Friction::Frictionless);
    let params = CountParams {
        numeric: NumericPolicy::Always,
        remove_rattlers: false,
        ..CountParams::default()
    };
    let r = count(&p, &params).unwrap();
    let g = &r.rigidity;
    assert_eq!((r.coordination.n_mm, r.coordination.n_mf), (12, 0));
    assert_eq!((g.n_dof, g.n_con), (12, 12));
    assert_eq!(g.numeric.unwrap().rank, 10);
    assert_eq!(g.pebble_rank, 9);
    assert!(!r.clusters.pebble_exact_on_strip());
    // the settled piles have no such cluster
    for p in random_piles() {
        assert!(count_all(p).clusters.pebble_exact_on_strip());
    }
}

/// Four disks on a floor, the middle one (x = 2.5) standing exactly
/// upright between its floor disk and the big disk above: held by two
/// collinear contacts, it moves sideways freely, one floppy mode the
/// pebble game's generic rank (8 of 8 dofs) does not see. The SVD finds
/// rank 7; the pebble count alone is warned about, and so are its
/// clusters once the SVD disagrees with them.
#[test]
fn a_geometry_the_pebble_game_cannot_see_is_warned_about() {
    let d = Dir::new("count-collinear");
    let mut csv = String::from("# width=20\nx,y,radius,fixed\n");
    for k in 0..20 {
        csv.push_str(&format!("{},0,0.5,1\n", k as f64 + 0.5));
    }
    csv.push_str(
        "1.0,0.8660242490837078,0.5,0\n4.0,0.8660242490837078,0.5,0\n2.5,0.799999,0.3,0\n\
         2.5,4.961933517764121,3.861935517764121,0\n",
    );
    std::fs::write(d.join("p.csv"), csv).unwrap();
    let o = d.run(&["count", "p.csv", "--numeric", "never", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "1 disk(s) are held by exactly two collinear contacts (the first: mobile disk 2)"
        ),
        "{}",
        stderr(&o)
    );
    let o = d.run(&["count", "p.csv", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let p = &v["piles"][0];
    assert_eq!(
        (p["rank"].as_u64(), p["pebble_rank"].as_u64()),
        (Some(7), Some(8)),
        "{p}"
    );
    assert!(
        stderr(&o).contains("clusters may join disks"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("collinear contacts"), "{}", stderr(&o));
}

/// A figure no pile of a group has (z_bulk of piles without a bulk) is
/// said to be missing, not printed as "NaN +- n/a (1 pile)", and its
/// groups.csv fields are empty, as summary.csv's are.
#[test]
fn a_figure_no_pile_has_is_missing_in_the_group_statistics() {
    let d = Dir::new("count-missing-figure");
    for (n, w, name) in [("1", "3", "a.json"), ("3", "5", "b.json")] {
        let o = d.run(&[
            "settle", "--n", n, "--width", w, "--kn", "1e3", "-o", name, "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = d.run(&["count", "a.json", "b.json", "--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("z_bulk"))
        .unwrap();
    assert!(
        line.contains("no pile has it") && !line.contains("NaN"),
        "{line}"
    );
    let groups = std::fs::read_to_string(d.join("out/groups.csv")).unwrap();
    let row = groups.lines().find(|l| l.contains(",z_bulk,")).unwrap();
    assert!(row.ends_with(",z_bulk,,"), "{row}");
}

/// Two files holding the same disks (a copy under another name) are
/// counted, with a warning naming both that the group statistics count
/// the pile twice; distinct piles raise no such warning.
#[test]
fn two_files_of_the_same_pile_are_warned_about() {
    let d = Dir::new("count-duplicates");
    let piles = random_piles();
    write_pile_file(&d, "a.json", &piles[0]);
    write_pile_file(&d, "copy.json", &piles[0]);
    write_pile_file(&d, "b.json", &piles[1]);
    let o = d.run(&["count", "a.json", "b.json", "copy.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("copy.json holds the same disks as a.json"),
        "{err}"
    );
    assert_eq!(err.matches("holds the same disks").count(), 1, "{err}");
    let o = d.run(&["count", "a.json", "b.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("same disks"), "{}", stderr(&o));
}
