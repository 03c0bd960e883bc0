//! `isopile count` and the counting library (issue 4).

use std::sync::OnceLock;

use isopile::count::{CountParams, CountReport, NumericPolicy, Tangential, Verdict, count};
use isopile::dem::{StopRule, settle};
use isopile::law::{ContactLaw, Friction};
use isopile::math::wrap_x;
use isopile::pile::{Contact, Disk, Pile, RunInfo, Scene, write_pile};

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
    let scene = Scene {
        n: mobile.len(),
        width,
        k_n,
        friction,
        ..Scene::default()
    };
    Pile {
        width: width as f64,
        floor: (0..width).map(|k| disk(k as f64 + 0.5, 0.0, 0.5)).collect(),
        mobile,
        contacts: Vec::new(),
        scene,
        law,
        run: RunInfo {
            steps: 0,
            time: 0.0,
            dt: 0.0,
            max_kinetic_energy: 0.0,
            stop_rule: "hand-built".into(),
        },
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
                scenes.push(Scene {
                    n: 60,
                    width: 8,
                    k_n: 1e3,
                    friction,
                    seed,
                    ..Scene::default()
                });
            }
        }
        scenes.push(Scene {
            n: 40,
            width: 6,
            k_n: 1e3,
            friction: Friction::Frictional,
            seed: 9,
            ..Scene::default()
        });
        use rayon::prelude::*;
        scenes
            .par_iter()
            .map(|s| settle(s, &StopRule::default(), &mut |_| {}).unwrap().pile)
            .collect()
    })
}

#[test]
fn maxwell_calladine_and_pebble_equals_numeric_on_random_piles() {
    for p in random_piles() {
        for tangential in [Tangential::Auto, Tangential::On, Tangential::Off] {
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
                p.scene.procedure(),
                p.scene.seed
            );
            assert!(g.rank <= g.n_dof.min(g.n_con), "{what}");
            assert_eq!(
                g.n_con as i64 - g.n_dof as i64,
                g.self_stress_states as i64 - g.floppy_modes as i64,
                "{what}"
            );
            let nr = g.numeric.unwrap();
            assert_eq!(nr.rank, g.pebble_rank, "{what}: numeric {nr:?}");
            // a clear gap at the cut: the geometric rank is not a tolerance artefact
            if let (Some(kept), Some(dropped)) = (nr.smallest_kept, nr.largest_dropped) {
                assert!(
                    kept > 1e3 * nr.tolerance && dropped < nr.tolerance,
                    "{what}: {nr:?}"
                );
            }
            let c = &r.coordination;
            assert_eq!(c.n, p.mobile.len());
            assert!((c.z - (2 * c.n_mm + c.n_mf) as f64 / c.n as f64).abs() < 1e-12);
            let n_free = c.n - c.rattlers.len();
            assert_eq!(g.n_dof, n_free * g.dofs.per_disk(), "{what}");
        }
    }
}

#[test]
fn settled_frictionless_piles_are_rigid() {
    for p in random_piles()
        .iter()
        .filter(|p| p.scene.friction == Friction::Frictionless)
    {
        let g = count_all(p).rigidity;
        assert_eq!(g.floppy_modes, 0, "seed {}: {g:?}", p.scene.seed);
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
            p.scene.seed
        );
        // shift everything (floor included) by a non-lattice amount, wrapped
        for dx in [0.37, 3.9] {
            let mut q = p.clone();
            for d in q.mobile.iter_mut().chain(q.floor.iter_mut()) {
                d.x = wrap_x(d.x + dx, q.width);
            }
            assert_eq!(
                fingerprint(&count_all(&q)),
                base,
                "shifted by {dx}, seed {}",
                p.scene.seed
            );
        }
    }
}

#[test]
fn frictional_piles_report_zeta() {
    for p in random_piles() {
        let r = count_all(p);
        match p.scene.friction {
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
