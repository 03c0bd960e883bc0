//! `isopile::study::report`: the Table 1 fit and its bootstrap on synthetic
//! data with known parameters, and the report on synthetic records.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use isopile::pile::write_pile;
use isopile::study::record::pile_file_name;
use isopile::study::report::fit::{Sample, bootstrap_fit, fit_power_law, fit_samples};
use isopile::study::report::{ReportOptions, write_report_with};
use isopile::study::{
    CountRecord, MapsRecord, Realization, Record, ResponseModel, ResponseRecord, StudySpec,
    ZetaRecord,
};

use crate::util::Dir;

const K_N: [f64; 5] = [1e2, 1e3, 1e4, 1e5, 1e6];

/// z = z_inf + a k^-alpha plus Gaussian noise of `sd` (Box-Muller), `seeds`
/// per k_n.
fn synthetic(
    z_inf: f64,
    a: f64,
    alpha: f64,
    sd: f64,
    seeds: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Sample> {
    K_N.iter()
        .map(|&k| Sample {
            k_n: k,
            values: (0..seeds)
                .map(|_| {
                    let (u, v): (f64, f64) = (rng.random(), rng.random());
                    let g = (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                    z_inf + a * k.powf(-alpha) + sd * g
                })
                .collect(),
        })
        .collect()
}

#[test]
fn study_report_fit_recovers_exact_power_law() {
    let z: Vec<f64> = K_N.iter().map(|k| 3.09 + 1.7 * k.powf(-0.47)).collect();
    let f = fit_power_law(&K_N, &z, &[1.0, 4.0, 2.0, 1.0, 3.0]).unwrap();
    assert!((f.z_inf - 3.09).abs() < 1e-7, "{f:?}");
    assert!((f.alpha - 0.47).abs() < 1e-6, "{f:?}");
    assert!((f.a - 1.7).abs() < 1e-5, "{f:?}");
    assert!(f.chi2 < 1e-16 && !f.at_bound);
}

#[test]
fn study_report_fit_recovers_noisy_data_within_its_bootstrap_error() {
    // the bootstrap error must also be the right size: compare it with the
    // spread of the fit over independent data sets
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut z_fits, mut alpha_fits, mut z_sds, mut alpha_sds) = (vec![], vec![], vec![], vec![]);
    for _ in 0..30 {
        let s = synthetic(3.97, 3.0, 0.65, 0.01, 10, &mut rng);
        let f = fit_samples(&s).unwrap();
        let b = bootstrap_fit(&s, 200, 1);
        assert!((f.z_inf - 3.97).abs() < 4.0 * b.z_inf_sd, "{f:?} {b:?}");
        assert!((f.alpha - 0.65).abs() < 4.0 * b.alpha_sd, "{f:?} {b:?}");
        z_fits.push(f.z_inf);
        alpha_fits.push(f.alpha);
        z_sds.push(b.z_inf_sd);
        alpha_sds.push(b.alpha_sd);
    }
    let sd = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    for (what, truth, boot) in [
        ("z_inf", sd(&z_fits), mean(&z_sds)),
        ("alpha", sd(&alpha_fits), mean(&alpha_sds)),
    ] {
        assert!(
            boot > 0.5 * truth && boot < 2.0 * truth,
            "{what}: bootstrap sd {boot} against the spread over data sets {truth}"
        );
    }
}

#[test]
fn study_report_bootstrap_is_deterministic_and_shrinks_with_seeds() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let few = synthetic(3.1, 1.5, 0.5, 0.02, 4, &mut rng);
    let a = bootstrap_fit(&few, 300, 11);
    assert_eq!(a, bootstrap_fit(&few, 300, 11));
    assert_ne!(a, bootstrap_fit(&few, 300, 12));
    // one small data set's spread is itself noisy: average over ten
    let spread = |seeds: usize, rng: &mut ChaCha8Rng| {
        (0..10).fold((0.0, 0.0), |acc, _| {
            let b = bootstrap_fit(&synthetic(3.1, 1.5, 0.5, 0.02, seeds, rng), 200, 5);
            (acc.0 + b.z_inf_sd / 10.0, acc.1 + b.alpha_sd / 10.0)
        })
    };
    let (z4, a4) = spread(4, &mut rng);
    let (z36, a36) = spread(36, &mut rng);
    // sqrt(36 / 4) = 3 times smaller in expectation
    assert!(z36 < 0.6 * z4, "z_inf sd {z4} with 4 seeds, {z36} with 36");
    assert!(a36 < 0.6 * a4, "alpha sd {a4} with 4 seeds, {a36} with 36");
}

const SPEC: &str = r#"
name = "synthetic"
[[ensemble]]
name = "structure"
procedures = ["newtonian-random-frictionless", "viscous-random-frictional", "viscous-lattice-frictional"]
k_n = [1e2, 1e3, 1e4, 1e5]
seeds = 3
n = 12
width = 4
measure = ["count", "zeta"]

[[ensemble]]
name = "response"
procedures = ["newtonian-random-frictionless", "newtonian-random-frictional"]
k_n = [1e3, 1e4]
seeds = 2
n = 12
width = 4
measure = ["count", "d_y", "maps"]
responses = ["native", "frictional"]
save_piles = "first"
"#;

/// The paper's-style truth of the synthetic structure piles.
fn truth(procedure: &str) -> (f64, f64, f64) {
    match procedure {
        "newtonian-random-frictionless" => (3.98, 4.0, 0.65),
        _ => (3.04, 2.0, 0.46),
    }
}

fn count(z: f64) -> CountRecord {
    CountRecord {
        n: 12,
        n_mm: 0,
        n_mf: 0,
        z,
        z_prime: z,
        z_bulk: None,
        z_active: z,
        rattlers: 0,
        n_dof: 24,
        n_con: 24,
        rank: 24,
        floppy_modes: 0,
        self_stress_states: 0,
        rank_method: isopile::count::RankMethod::Numeric,
    }
}

fn maps(scale: f64, ny: usize) -> MapsRecord {
    let nx = 4;
    let v: Vec<f64> = (0..nx * ny).map(|b| scale / (1.0 + b as f64)).collect();
    MapsRecord {
        nx,
        ny,
        x0: -2.0,
        d_y_hat: v.clone(),
        delta_x: v
            .iter()
            .enumerate()
            .map(|(b, x)| if b % nx < 2 { -x } else { *x })
            .collect(),
        delta_y: v,
        count: vec![1.0; nx * ny],
    }
}

/// One record per realization: structure z exactly on the truth's power
/// law (seed scatter symmetric about it: -0.01, 0, +0.01), except the
/// viscous-lattice k_n = 1e5 piles, which fail, leaving 3 k_n.
fn records(spec: &StudySpec, with_maps: bool) -> Vec<Record> {
    spec.realizations()
        .into_iter()
        .map(|r: Realization| {
            let procedure = r.scene.procedure();
            let k = r.scene.k_n;
            let frictional = procedure.ends_with("frictional");
            let mut rec = Record {
                index: r.index,
                key: r.key.clone(),
                ensemble: r.ensemble.clone(),
                procedure: procedure.clone(),
                k_n: k,
                seed: r.scene.seed,
                scene: r.scene.clone(),
                settle: None,
                count: None,
                zeta: None,
                responses: vec![],
                error: None,
            };
            if procedure == "viscous-lattice-frictional" && k == 1e5 {
                rec.error = Some("pile did not settle within max_time".into());
                return rec;
            }
            let scatter = 0.01 * (r.scene.seed as f64 - 2.0);
            if r.ensemble == "structure" {
                let (z_inf, a, alpha) = truth(&procedure);
                rec.count = Some(count(z_inf + a * k.powf(-alpha) + scatter));
                if frictional {
                    let edges: Vec<f64> = (0..=8).map(|e| 10f64.powi(e - 4)).collect();
                    rec.zeta = Some(ZetaRecord {
                        edges,
                        counts: vec![1, 2, 5, 9, 20, 9, 3, 1],
                        below: 2,
                        above: 0,
                        max: 900.0,
                    });
                }
            } else {
                rec.count = Some(count(if frictional { 3.3 } else { 4.1 }));
                let models: &[(ResponseModel, bool)] = if frictional {
                    &[(ResponseModel::Native, true)]
                } else {
                    &[
                        (ResponseModel::Native, false),
                        (ResponseModel::Frictional, true),
                    ]
                };
                rec.responses = models
                    .iter()
                    .map(|&(model, tangential)| ResponseRecord {
                        model,
                        tangential,
                        sites: vec![0, 1, 2, 3],
                        center_site: Some(3),
                        d_y: vec![10.0, 12.0, 11.0, 13.0 + r.scene.seed as f64],
                        relative_residual: Some(1e-15),
                        maps: with_maps.then(|| maps(1.0 + k.log10(), 3 + r.scene.seed as usize)),
                        error: None,
                    })
                    .collect();
            }
            rec
        })
        .collect()
}

fn opts() -> ReportOptions {
    ReportOptions {
        bootstrap_replicates: 50,
        costs: Some(vec![]),
        ..Default::default()
    }
}

#[test]
fn study_report_writes_every_file_and_recovers_table1() {
    let spec = StudySpec::from_toml(SPEC).unwrap();
    let recs = records(&spec, true);
    let dir = Dir::new("study-report");
    // keep one pile of each friction (a real, settled one) for Fig. 5
    std::fs::create_dir_all(dir.join("results/piles")).unwrap();
    for r in &recs {
        if r.ensemble == "response" && r.k_n == 1e4 && r.seed == 1 {
            let pile = crate::util::dem_settle(&r.scene).unwrap().pile;
            let f = std::fs::File::create(dir.join("results/piles").join(pile_file_name(&r.key)))
                .unwrap();
            write_pile(&pile, f).unwrap();
        }
    }
    let out = dir.join("report");
    let s = write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap();
    let mut expected = vec![
        "table1.md".to_string(),
        "table1.csv".into(),
        "report.md".into(),
    ];
    for f in [
        "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10",
    ] {
        for ext in ["png", "svg", "csv"] {
            expected.push(format!("{f}.{ext}"));
        }
    }
    for e in &expected {
        assert!(s.files.contains(e), "{e} not in {:?}", s.files);
        let bytes = std::fs::read(out.join(e)).unwrap();
        assert!(bytes.len() > 100, "{e} is nearly empty");
        if e.ends_with(".png") {
            assert_eq!(&bytes[1..4], b"PNG", "{e}");
        }
        if e.ends_with(".svg") {
            assert!(String::from_utf8_lossy(&bytes).contains("<svg"), "{e}");
        }
    }
    assert!(s.not_measured.is_empty(), "{:?}", s.not_measured);
    // no temporary files left behind
    for f in std::fs::read_dir(&out).unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "{name}");
    }

    // Table 1: the means lie exactly on the power law, so the fit returns it
    let mut table = csv::Reader::from_path(out.join("table1.csv")).unwrap();
    let head = table.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = table.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let procedure = &row[col("procedure")];
        let (z_inf, _, alpha) = truth(procedure);
        let failed: usize = row[col("failed")].parse().unwrap();
        if procedure == "viscous-lattice-frictional" {
            assert_eq!(failed, 3);
            assert!(
                row[col("note")].contains("3 failed"),
                "{:?}",
                &row[col("note")]
            );
        } else {
            assert_eq!(failed, 0);
        }
        let got: f64 = row[col("z_inf")].parse().unwrap();
        let got_alpha: f64 = row[col("alpha")].parse().unwrap();
        assert!((got - z_inf).abs() < 1e-6, "{procedure}: z_inf {got}");
        assert!(
            (got_alpha - alpha).abs() < 1e-5,
            "{procedure}: alpha {got_alpha}"
        );
        let paper: f64 = row[col("paper_z_inf")].parse().unwrap();
        let diff: f64 = row[col("diff_z_inf")].parse().unwrap();
        assert!((diff - (got - paper)).abs() < 1e-12);
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "| structure | viscous-lattice-frictional | 1e5 | 3 | 3 | 3 |",
        "fig10.png",
        "## Realizations",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    // Fig. 6's data: D_y per pile is the mean over its sites
    let fig6 = std::fs::read_to_string(out.join("fig6.csv")).unwrap();
    // seeds 1 and 2: (10 + 12 + 11 + 14) / 4 and (10 + 12 + 11 + 15) / 4
    assert!(
        fig6.contains(&format!(",{},", (47.0 / 4.0 + 48.0 / 4.0) / 2.0)),
        "{fig6}"
    );
    // and beside it the centre site alone (site 3: 13 + seed), the paper's
    // push: mean 14.5, standard error 0.5 over the two piles
    let mut lines = fig6.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let centre: Vec<(f64, f64, usize)> = rows
        .iter()
        .filter(|r| r[col("realizations")] == "2")
        .map(|r| {
            (
                r[col("d_y_center_mean")].parse().unwrap(),
                r[col("d_y_center_se")].parse().unwrap(),
                r[col("center_realizations")].parse().unwrap(),
            )
        })
        .collect();
    assert!(!centre.is_empty(), "{fig6}");
    for (m, se, n) in centre {
        assert_eq!(n, 2);
        assert!(
            (m - 14.5).abs() < 1e-12 && (se - 0.5).abs() < 1e-12,
            "{fig6}"
        );
    }
    assert!(md.contains("Sum rule"), "{md}");
    assert!(md.contains("N = "), "{md}");
}

#[test]
fn study_report_without_maps_lists_them_as_not_measured() {
    let text = SPEC.replace(
        r#"measure = ["count", "d_y", "maps"]"#,
        r#"measure = ["count", "d_y"]"#,
    );
    let text = text.replace(r#"save_piles = "first""#, "");
    let spec = StudySpec::from_toml(&text).unwrap();
    let recs = records(&spec, false);
    let dir = Dir::new("study-report-no-maps");
    let s = write_report_with(&spec, &recs, &dir.path, &dir.join("report"), &opts()).unwrap();
    for f in ["fig5.png", "fig7.png", "fig8.png", "fig9.png", "fig10.png"] {
        assert!(!s.files.iter().any(|x| x == f), "{f} drawn");
        assert!(!dir.join("report").join(f).exists(), "{f} written");
    }
    assert!(s.files.iter().any(|x| x == "fig6.png"));
    let md = std::fs::read_to_string(dir.join("report/report.md")).unwrap();
    assert!(
        md.contains("Figs. 7, 8, 9, 10: not measured by this spec"),
        "{md}"
    );
    assert!(
        md.contains("Fig. 5 (frictionless): no kept frictionless pile"),
        "{md}"
    );
}

#[test]
fn study_report_with_two_k_n_says_there_is_no_fit() {
    let text = SPEC.replace("k_n = [1e2, 1e3, 1e4, 1e5]", "k_n = [1e2, 1e3]");
    let spec = StudySpec::from_toml(&text).unwrap();
    let recs = records(&spec, false);
    let dir = Dir::new("study-report-two-kn");
    let s = write_report_with(&spec, &recs, &dir.path, &dir.join("report"), &opts()).unwrap();
    let t = std::fs::read_to_string(dir.join("report/table1.md")).unwrap();
    assert!(
        t.contains("no fit: 2 k_n value(s) with counted piles, 3 needed"),
        "{t}"
    );
    // no procedure has a fit: Fig. 3 is not drawn, Fig. 2 is
    assert!(s.files.iter().any(|x| x == "fig2.png"));
    assert!(!s.files.iter().any(|x| x == "fig3.png"));
}

/// Records written before the centre site was kept (`center_site` absent)
/// get the centre of the floor the study settles every pile on: for
/// L = 4, floor disks at x = 0.5 .. 3.5, the one nearest x = 2 with ties
/// to the lower index, site 1, whose D_y is 12 in these records (site 3,
/// the one they name, has 13 + seed).
#[test]
fn fig6_centre_site_of_records_without_one_is_the_study_floor_centre() {
    let spec = StudySpec::from_toml(SPEC).unwrap();
    let centre_column = |recs: &[Record], name: &str| -> Vec<f64> {
        let dir = Dir::new(name);
        let out = dir.join("report");
        write_report_with(&spec, recs, &dir.join("results"), &out, &opts()).unwrap();
        let csv = std::fs::read_to_string(out.join("fig6.csv")).unwrap();
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let k = head.iter().position(|&c| c == "d_y_center_mean").unwrap();
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
            .collect()
    };
    let recs = records(&spec, false);
    let named = centre_column(&recs, "fig6-centre-named");
    assert!(!named.is_empty());
    // the response ensemble's seeds 1 and 2: 13 + 1.5 on average
    assert!(named.iter().all(|&v| (v - 14.5).abs() < 1e-12), "{named:?}");
    let mut old = recs.clone();
    for r in &mut old {
        for x in &mut r.responses {
            x.center_site = None;
        }
    }
    let derived = centre_column(&old, "fig6-centre-derived");
    assert_eq!(derived.len(), named.len());
    assert!(derived.iter().all(|&v| v == 12.0), "{derived:?}");
}

/// Names in `dir`, sorted.
fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A report is one set of files: when one of them cannot be written the
/// previous report stays as it was, with no new file beside it.
#[test]
fn study_report_that_fails_leaves_the_previous_report_untouched() {
    let spec = StudySpec::from_toml(SPEC).unwrap();
    let recs = records(&spec, true);
    let dir = Dir::new("study-report-all-or-nothing");
    let out = dir.join("report");
    write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap();
    let before = listing(&out);
    assert!(before.contains(&"report.md".to_string()), "{before:?}");
    // mark the previous report, and put a directory where a late output goes
    std::fs::write(out.join("report.md"), "old report").unwrap();
    std::fs::write(out.join("table1.csv"), "old table").unwrap();
    std::fs::remove_file(out.join("fig10.csv")).unwrap();
    std::fs::create_dir(out.join("fig10.csv")).unwrap();
    let e = write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap_err();
    assert!(e.to_string().contains("fig10.csv"), "{e}");
    assert_eq!(listing(&out), before, "no new file, no temporary file");
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).unwrap(),
        "old report"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("table1.csv")).unwrap(),
        "old table"
    );
    assert!(out.join("fig10.csv").is_dir());
    // into an empty directory: nothing at all
    let fresh = dir.join("fresh");
    std::fs::create_dir_all(fresh.join("fig6.png")).unwrap();
    assert!(write_report_with(&spec, &recs, &dir.join("results"), &fresh, &opts()).is_err());
    assert_eq!(listing(&fresh), vec!["fig6.png"]);
}

/// When every realization failed the report says so where each table and
/// figure would be, not that the spec did not measure them.
#[test]
fn study_report_of_failed_realizations_says_how_many_failed_where_the_tables_would_be() {
    let spec = StudySpec::from_toml(SPEC).unwrap();
    let mut recs = records(&spec, true);
    for r in &mut recs {
        r.count = None;
        r.zeta = None;
        r.responses.clear();
        r.error = Some("settle: the pile did not settle within max_time".into());
    }
    let dir = Dir::new("study-report-all-failed");
    let out = dir.join("report");
    let s = write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let first = "(first error: structure/newtonian-random-frictionless/kn=100/seed=1: settle: \
                 the pile did not settle within max_time)";
    for needle in [
        format!("## Table 1\n\nNo data in this study: 36 of 36 realization(s) failed {first}."),
        format!("Figs. 2 and 3: no data in this study: 36 of 36 realization(s) failed {first}"),
        "Fig. 4: no data in this study: 24 of 24 realization(s) failed".into(),
        "Fig. 6: no data in this study: 8 of 8 realization(s) failed (first error: \
         response/newtonian-random-frictionless/kn=1000/seed=1"
            .into(),
        "Figs. 7, 8, 9, 10: no data in this study: 8 of 8 realization(s) failed".into(),
        "## z of the response piles\n\nNo data in this study: 8 of 8 realization(s) failed".into(),
    ] {
        assert!(md.contains(&needle), "report.md lacks {needle:?}:\n{md}");
    }
    assert!(!md.contains("not measured by this spec"), "{md}");
    assert!(!md.contains("Not measured by this spec"), "{md}");
    assert!(
        s.not_measured.iter().all(|n| n.contains("no data")),
        "{:?}",
        s.not_measured
    );
    assert_eq!(s.files, vec!["report.md".to_string()]);
}

/// Some realizations failed: every table of their piles says how many it
/// leaves out and how many it averages (the synthetic records lose the
/// viscous-lattice k_n = 1e5 piles, 3 of the 36 structure realizations).
#[test]
fn study_report_tables_state_the_failed_realizations_they_leave_out() {
    let spec = StudySpec::from_toml(SPEC).unwrap();
    let recs = records(&spec, false);
    let dir = Dir::new("study-report-some-failed");
    let out = dir.join("report");
    write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let note = "3 of the 36 realization(s) recorded failed and are left out (first error: \
                structure/viscous-lattice-frictional/kn=100000/seed=1: pile did not settle \
                within max_time); the other 33 are averaged";
    // under Table 1, its isostatic reference and its z' twin, and in the
    // captions of Figs. 2 and 3
    let n = md.matches(note).count();
    assert!(n >= 3 + 2, "{n} times in:\n{md}");
    // Fig. 4 is of the frictional piles only: 3 of their 24
    let fig4 = md.split("### fig4").nth(1).unwrap();
    let fig4 = fig4.split("### ").next().unwrap();
    assert!(
        fig4.contains("3 of the 24 realization(s) recorded failed and are left out"),
        "{fig4}"
    );
    for f in ["table1.md", "table1_zprime.md"] {
        let t = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(t.contains(note), "{f}:\n{t}");
    }
    // the response piles all settled: their tables state nothing
    let z = md.split("## z of the response piles").nth(1).unwrap();
    let z = z.split("## ").next().unwrap();
    assert!(!z.contains("failed"), "{z}");
}

/// The synthetic response records hold k_n = 1e3 and 1e4 only, z' = z =
/// 4.1 (frictionless) and 3.3 (frictional), and a frictional response of
/// frictionless piles far above N/L = 3: "Differences from the paper" says
/// what these numbers say, and "no data" where they say nothing.
#[test]
fn study_report_differences_are_derived_from_the_records() {
    let spec = StudySpec::from_toml(SPEC).unwrap();
    let recs = records(&spec, false);
    let dir = Dir::new("study-report-derived");
    let out = dir.join("report");
    write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let diff = md.split("## Differences from the paper").nth(1).unwrap();
    let diff = diff.split("## Figures").next().unwrap();
    for needle in [
        // no k_n = 1e6 piles: no claim about them
        "At k_n = 1e6 there is no data for this in this study; at 1e3 our piles are looser.",
        "which of the two the paper's stiff (k_n = 1e6) piles match: no data for this in this study",
        // the protocol study is cited for the gap at 1e3 the records show
        "protocol_variants",
        // D_y of the frictional response, not N/L: said with its numbers
        "sits at N/L or above it: its all-site mean is 11.875 here, N/L = 3",
        // lattice and random frictional z fall alike here
        "so these records do not show it falling more slowly from a lattice start",
        "(the bootstrap spread is the error quoted).",
        // no kept pile: nothing about Fig. 5's drift
        "**Fig. 5's drift.** No frictional pile is drawn in Fig. 5: no data for this in this study",
    ] {
        assert!(diff.contains(needle), "lacks {needle:?}:\n{diff}");
    }
    for canned in [
        "At k_n = 1e6 z' agrees with the paper",
        "the paper's stiff piles match z'",
        "sits at N/L exactly",
        "falls more slowly with k_n than from a random start",
        "psi_6",
        "on the plateau",
        "moves sideways by 0.1-0.5",
        "130 %",
    ] {
        assert!(!diff.contains(canned), "canned {canned:?}:\n{diff}");
    }

    // z' at the paper's two k_n: agreeing at 1e6, above it at 1e3
    let text = SPEC.replace("k_n = [1e3, 1e4]", "k_n = [1e3, 1e6]");
    let spec = StudySpec::from_toml(&text).unwrap();
    let paper = |procedure: &str, k: f64| match (procedure.ends_with("frictional"), k > 1e4) {
        (false, false) => 4.86,
        (false, true) => 3.98,
        (true, false) => 3.75,
        (true, true) => 3.12,
    };
    let with = |above_at_1e3: f64| {
        let mut recs = records(&spec, false);
        // the paper's response procedures at its two k_n, in both ensembles
        for r in recs.iter_mut().filter(|r| {
            r.procedure.starts_with("newtonian-random") && (r.k_n == 1e3 || r.k_n == 1e6)
        }) {
            let p = paper(&r.procedure, r.k_n);
            let z_prime = if r.k_n > 1e4 {
                p + 0.01
            } else {
                p + above_at_1e3
            };
            r.count = Some(CountRecord {
                z: z_prime - 0.1,
                z_prime,
                ..count(z_prime)
            });
        }
        let dir = Dir::new("study-report-derived-1e6");
        let out = dir.join("report");
        write_report_with(&spec, &recs, &dir.join("results"), &out, &opts()).unwrap();
        std::fs::read_to_string(out.join("report.md")).unwrap()
    };
    let md = with(-0.4);
    for needle in [
        "At k_n = 1e6 z' agrees with the paper; at 1e3 our piles are looser.",
        ", and the paper's stiff piles match z' (below)",
        "protocol_variants",
    ] {
        assert!(md.contains(needle), "lacks {needle:?}:\n{md}");
    }
    let md = with(0.2);
    assert!(
        md.contains(
            "At k_n = 1e6 z' agrees with the paper; at 1e3 our piles have more contacts than the \
             paper's (higher z')."
        ),
        "{md}"
    );
    assert!(!md.contains("protocol_variants"), "{md}");
}

/// The committed quick study's report, made again: every table and CSV is
/// the committed one, and report.md differs at most where a sentence the
/// records do not back was replaced (the frictional response of
/// frictionless piles is 20.000-20.023, not N/L = 20 exactly).
#[test]
fn the_quick_report_is_regenerated_but_for_sentences_its_records_do_not_back() {
    let quick = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/results/quick");
    let dir = Dir::new("quick-report");
    let out = dir.join("report");
    isopile::study::report::report_results(&quick, Some(&out)).unwrap();
    let committed = quick.join("report");
    for e in std::fs::read_dir(&committed).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".csv") || (name.ends_with(".md") && name != "report.md") {
            assert_eq!(
                std::fs::read_to_string(out.join(&name)).unwrap(),
                std::fs::read_to_string(committed.join(&name)).unwrap(),
                "{name}"
            );
        }
    }
    let new = std::fs::read_to_string(out.join("report.md")).unwrap();
    let old = std::fs::read_to_string(committed.join("report.md")).unwrap();
    let (new, old): (Vec<&str>, Vec<&str>) = (new.lines().collect(), old.lines().collect());
    assert_eq!(new.len(), old.len());
    for (a, b) in new.iter().zip(&old) {
        if a != b {
            assert!(
                a.starts_with("**Fig. 6's averaging.**"),
                "{a}\nagainst\n{b}"
            );
            assert!(
                a.contains("sits at N/L or above it: its all-site means are 20.000-20.023 here"),
                "{a}"
            );
        }
    }
}
