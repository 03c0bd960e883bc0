//! `isopile study`: a tiny study end to end, kill and resume, shards and
//! merge, bad specs.

use std::io::Write;
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use isopile::study::store::{load_records, read_jsonl};
use isopile::study::{Record, StudySpec};

use crate::util::{Dir, assert_error, stderr, stdout};

/// Two k_n, two seeds, N = 60: a structure ensemble (count, zeta) and a
/// response ensemble (count, D_y at every site, maps, both models).
const TINY: &str = r#"
name = "tiny"
[[ensemble]]
name = "structure"
procedures = ["newtonian-lattice-frictionless", "viscous-lattice-frictional"]
k_n = [1e2, 1e3]
seeds = 2
n = 60
width = 6
measure = ["count", "zeta"]

[[ensemble]]
name = "response"
procedures = ["newtonian-random-frictionless", "newtonian-random-frictional"]
k_n = [1e2, 1e3]
seeds = 2
n = 60
width = 6
measure = ["count", "d_y", "maps"]
responses = ["native", "frictional"]
save_piles = "all"
"#;

/// Four realizations that cannot settle within `max_time = 0.5` (the
/// audit's `failing.toml`): every one is recorded with a settling error.
const FAILING: &str = r#"
name = "failing"
[[ensemble]]
name = "s"
procedures = ["newtonian-random-frictionless", "newtonian-random-frictional"]
k_n = [1e3]
seeds = 2
max_time = 0.5
n = 20
width = 5
measure = ["count", "zeta", "d_y", "maps"]
sites = "all"
responses = ["native", "frictional"]
save_piles = "first"
"#;

/// The uninterrupted run, computed once for every test of this module.
fn baseline() -> &'static (Dir, Vec<u8>) {
    static BASE: OnceLock<(Dir, Vec<u8>)> = OnceLock::new();
    BASE.get_or_init(|| {
        let d = Dir::new("study-base");
        let spec = d.write("tiny.toml", TINY);
        let o = d.run(&["study", spec.to_str().unwrap(), "--out", "out", "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(d.join("out/records.jsonl")).unwrap();
        (d, bytes)
    })
}

fn records(dir: &Path) -> Vec<Record> {
    load_records(dir).unwrap()
}

#[test]
fn a_tiny_study_runs_end_to_end_with_every_measurement() {
    let (d, _) = baseline();
    let out = d.join("out");
    let spec = StudySpec::from_toml(TINY).unwrap();
    let rs = records(&out);
    assert_eq!(rs.len(), spec.realizations().len());
    assert_eq!(rs.len(), 16);
    for (k, r) in rs.iter().enumerate() {
        assert_eq!(r.index, k, "records sorted by index");
        assert!(r.error.is_none(), "{}: {:?}", r.key, r.error);
        let c = r.count.as_ref().expect("count measured everywhere");
        // z counts every contact of N disks: z = (2 N_mm + N_mf) / N.
        assert_eq!(c.z, (2 * c.n_mm + c.n_mf) as f64 / c.n as f64);
        // Maxwell-Calladine holds in every pile.
        assert_eq!(
            c.n_con as i64 - c.n_dof as i64,
            c.self_stress_states as i64 - c.floppy_modes as i64
        );
        let frictional = r.procedure.ends_with("-frictional");
        match r.ensemble.as_str() {
            "structure" => {
                assert!(r.responses.is_empty(), "no response was asked");
                assert_eq!(r.zeta.is_some(), frictional, "{}", r.key);
                if let Some(z) = &r.zeta {
                    let n = z.counts.iter().sum::<u64>() + z.below + z.above;
                    assert_eq!(
                        n as usize,
                        c.n_mm + c.n_mf,
                        "every contact in the histogram"
                    );
                }
            }
            "response" => {
                assert!(r.zeta.is_none(), "zeta was not asked");
                // Both models on frictionless piles, one on frictional ones.
                assert_eq!(r.responses.len(), if frictional { 1 } else { 2 });
                for resp in &r.responses {
                    assert!(resp.error.is_none(), "{}: {:?}", r.key, resp.error);
                    assert_eq!(resp.sites, (0..6).collect::<Vec<u32>>());
                    assert!(resp.relative_residual.unwrap() < 1e-10);
                    // The maps integrate to the site-averaged D_y (paper:
                    // D_y = integral of hat d_y).
                    let m = resp.maps.as_ref().unwrap();
                    let mean = resp.d_y.iter().sum::<f64>() / resp.d_y.len() as f64;
                    let integral: f64 = m.d_y_hat.iter().sum();
                    assert!(
                        (integral - mean).abs() <= 1e-9 * mean,
                        "{integral} vs {mean}"
                    );
                    let disks: f64 = m.count.iter().sum();
                    assert!((disks - (c.n - c.rattlers) as f64).abs() < 1e-9);
                    // Sum rule: pushing every floor disk at once lifts the
                    // whole pile rigidly, so by linearity the sum over the
                    // sites of d_i is (0, 1) for every disk, and the
                    // site-averaged Delta integrates to (0, N / L).
                    let dx: f64 = m.delta_x.iter().sum();
                    let dy: f64 = m.delta_y.iter().sum();
                    assert!(dx.abs() < 1e-8 * disks, "{}: sum Delta_x = {dx}", r.key);
                    let per_site = disks / 6.0;
                    assert!((dy - per_site).abs() < 1e-8 * per_site, "{}: {dy}", r.key);
                    // ... and D_y = sum |d_iy| >= sum d_iy on average.
                    assert!(mean >= per_site * (1.0 - 1e-12));
                }
                assert!(
                    out.join("piles")
                        .join(isopile::study::pile_file_name(&r.key))
                        .is_file()
                );
            }
            e => panic!("unknown ensemble {e}"),
        }
    }
    // The same pile under frictional springs moves less than frictionless
    // (paper Fig. 6), in the mean over the ensemble.
    let mean_of = |tangential: bool| {
        let v: Vec<f64> = rs
            .iter()
            .filter(|r| r.procedure == "newtonian-random-frictionless")
            .flat_map(|r| r.responses.iter().filter(|x| x.tangential == tangential))
            .flat_map(|x| x.d_y.iter().copied())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(mean_of(true) < mean_of(false));
}

/// `isopile study SPEC --out out --quiet --jobs JOBS` in `d`, running.
fn spawn_study(d: &Dir, spec: &Path, jobs: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_isopile"))
        .args([
            "study",
            spec.to_str().unwrap(),
            "--out",
            "out",
            "--quiet",
            "--jobs",
            jobs,
        ])
        .current_dir(&d.path)
        .spawn()
        .unwrap()
}

#[test]
fn a_killed_study_resumes_to_the_same_results_file() {
    let (_, expected) = baseline();
    let d = Dir::new("study-kill");
    let spec = d.write("tiny.toml", TINY);
    let records_file = d.join("out/records.jsonl");
    let mut child = spawn_study(&d, &spec, "2");
    // Kill it (SIGKILL) once some, not all, realizations are written.
    let t0 = Instant::now();
    loop {
        let lines = std::fs::read_to_string(&records_file)
            .map(|s| s.lines().count())
            .unwrap_or(0);
        if lines >= 3 {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "study wrote nothing"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let (partial, _) = read_jsonl::<Record>(&records_file).unwrap();
    assert!(partial.len() < 16, "killed before the end");
    // A torn line, as a kill in the middle of a write leaves.
    std::fs::OpenOptions::new()
        .append(true)
        .open(&records_file)
        .unwrap()
        .write_all(b"{\"index\":3,\"key\":\"struc")
        .unwrap();
    // Without --resume the directory is refused, and nothing changes.
    let o = d.run(&["study", spec.to_str().unwrap(), "--out", "out", "--quiet"]);
    assert_error(&o, &["--resume", "records.jsonl"]);
    let o = d.run(&[
        "study",
        spec.to_str().unwrap(),
        "--out",
        "out",
        "--quiet",
        "--resume",
        "--jobs",
        "5000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        crate::util::stdout(&o).contains(&format!("{} already done", partial.len())),
        "nothing finished is recomputed"
    );
    // the threads it ran on: one per pending realization at most
    assert!(
        stdout(&o).contains(&format!("on {} thread(s)", 16 - partial.len())),
        "{}",
        stdout(&o)
    );
    assert_eq!(std::fs::read(&records_file).unwrap(), *expected);
}

#[test]
fn two_shards_merged_equal_the_unsharded_run() {
    let (_, expected) = baseline();
    let d = Dir::new("study-shards");
    let spec = d.write("tiny.toml", TINY);
    for (i, out) in [(1, "a"), (2, "b")] {
        let shard = format!("{i}/2");
        let o = d.run(&[
            "study",
            spec.to_str().unwrap(),
            "--out",
            out,
            "--shard",
            &shard,
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let rs = records(&d.join(out));
        assert_eq!(rs.len(), 8);
        assert!(rs.iter().all(|r| r.index % 2 == i - 1));
    }
    let o = d.run(&["study", "merge", "a", "b", "--out", "m"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("torn"), "{}", stderr(&o));
    assert_eq!(std::fs::read(d.join("m/records.jsonl")).unwrap(), *expected);
    // a shard cut short mid-line: its torn last record is dropped, and said
    let cut = d.join("b/records.shard-2-of-2.jsonl");
    let text = std::fs::read_to_string(&cut).unwrap();
    std::fs::write(&cut, &text[..text.len() - 20]).unwrap();
    let o = d.run(&["study", "merge", "a", "b", "--out", "mt"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("records.shard-2-of-2.jsonl: line 8 is torn"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("1 missing"), "{}", stdout(&o));
    std::fs::write(&cut, &text).unwrap();
    // a results directory whose only record is torn: said, not just empty
    std::fs::create_dir(d.join("t")).unwrap();
    std::fs::copy(d.join("a/spec.toml"), d.join("t/spec.toml")).unwrap();
    std::fs::write(d.join("t/records.jsonl"), "{\"index\":3,\"key\":\"struc").unwrap();
    let o = d.run(&["study", "report", "t"]);
    assert_error(&o, &["no finished realizations", "line 1 is torn"]);
    let kept: Vec<String> = std::fs::read_dir(d.join("m/piles"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let fields = kept.iter().filter(|f| f.ends_with(".fig5.json")).count();
    assert_eq!(
        (kept.len() - fields, fields),
        (8, 8),
        "piles and their fields"
    );
    // Shards of a different study do not merge.
    let other = d.write(
        "other.toml",
        &TINY.replace(
            "seeds = 2\nn = 60\nwidth = 6\nmeasure = [\"count\", \"zeta\"]",
            "seeds = 1\nn = 60\nwidth = 6\nmeasure = [\"count\", \"zeta\"]",
        ),
    );
    let o = d.run(&[
        "study",
        other.to_str().unwrap(),
        "--out",
        "c",
        "--shard",
        "1/9",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = d.run(&["study", "merge", "a", "c", "--out", "m2"]);
    assert_error(&o, &["different studies"]);
}

#[test]
fn bad_specs_and_options_name_the_field() {
    let d = Dir::new("study-bad");
    let cases: [(&str, &[&str]); 6] = [
        (
            "name = \"x\"\n[[ensemble]]\nname = \"s\"\nprocedures = [\"all\"]\nk_n = [1e3]\nseeds = 0\nn = 10\nwidth = 4\nmeasure = [\"count\"]\n",
            &["seeds", "at least 1"],
        ),
        (
            "name = \"x\"\n[[ensemble]]\nname = \"s\"\nprocedures = [\"newtonian-sideways-frictionless\"]\nk_n = [1e3]\nseeds = 1\nn = 10\nwidth = 4\nmeasure = [\"count\"]\n",
            &["procedures", "newtonian-sideways-frictionless"],
        ),
        (
            "name = \"x\"\n[[ensemble]]\nname = \"s\"\nprocedures = [\"all\"]\nk_n = [-1e3]\nseeds = 1\nn = 10\nwidth = 4\nmeasure = [\"count\"]\n",
            &["k_n", "-1000"],
        ),
        (
            "name = \"x\"\n[[ensemble]]\nname = \"s\"\nprocedures = [\"all\"]\nk_n = [1e3]\nseeds = 1\nn = 10\nwidth = 4\nmeasure = [\"volume\"]\n",
            &["measure", "volume"],
        ),
        ("name = \"x\"\ncolour = 3\n", &["colour"]),
        // the study's own name: blamed on the study, not on an ensemble
        (
            "name = \"../evil\"\n[[ensemble]]\nname = \"s\"\nprocedures = [\"all\"]\nk_n = [1e3]\nseeds = 1\nn = 10\nwidth = 4\nmeasure = [\"count\"]\n",
            &["study field `name`", "\"../evil\"", "results/<name>"],
        ),
    ];
    for (k, (text, needles)) in cases.iter().enumerate() {
        let spec = d.write(&format!("bad{k}.toml"), text);
        let o = d.run(&["study", spec.to_str().unwrap(), "--out", "o", "--quiet"]);
        let mut all = vec![spec.file_name().unwrap().to_str().unwrap()];
        all.extend_from_slice(needles);
        assert_error(&o, &all);
        assert!(
            !stderr(&o).contains("ensemble ``"),
            "a study field blamed on a nameless ensemble: {}",
            stderr(&o)
        );
        assert!(!d.join("o").exists(), "no results directory for a bad spec");
    }
    let spec = d.write("tiny.toml", TINY);
    for shard in ["0/2", "3/2", "a/b", "1"] {
        let o = d.run(&["study", spec.to_str().unwrap(), "--shard", shard]);
        assert_eq!(o.status.code(), Some(2), "clap rejects --shard {shard}");
        assert!(stderr(&o).contains("shard"));
    }
    let o = d.run(&["study", "report", "nowhere"]);
    assert_error(&o, &["nowhere", "spec.toml"]);
}

/// Every committed record of the quick study reads into [`Record`] (whose
/// zeta histogram is the library's `count::ZetaHistogram`) and writes back
/// byte for byte: the record types keep the bytes of `records.jsonl`, also
/// for the parts `benches/reproduce.sh --limit` does not rerun.
#[test]
fn committed_records_round_trip_byte_for_byte() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/results/quick/records.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut zeta = 0;
    for (k, line) in text.lines().enumerate() {
        let r: Record = serde_json::from_str(line).unwrap();
        zeta += usize::from(r.zeta.is_some());
        let back = serde_json::to_string(&r).unwrap();
        assert_eq!(back, line, "line {} of {}", k + 1, path.display());
    }
    assert!(
        zeta > 0,
        "no record with a zeta histogram in {}",
        path.display()
    );
}

/// Copy a study's results directory (records, costs, spec, piles) to `to`.
fn copy_results(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.join("piles")).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
    for e in std::fs::read_dir(from.join("piles")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join("piles").join(p.file_name().unwrap())).unwrap();
    }
}

#[test]
fn kept_piles_record_the_field_fig5_draws_and_the_report_draws_it() {
    let (d, _) = baseline();
    let out = d.join("out");
    // The field kept beside each pile is the native response at its site:
    // sum |d_iy| equals the D_y the record took from the all-site solve.
    let mut checked = 0;
    for r in records(&out) {
        let pile = out
            .join("piles")
            .join(isopile::study::pile_file_name(&r.key));
        let field = pile.with_extension("fig5.json");
        if r.ensemble != "response" {
            assert!(!field.exists(), "{}: no pile kept, no field", r.key);
            continue;
        }
        let f: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&field).unwrap()).unwrap();
        let site = f["site"].as_u64().unwrap() as usize;
        let sum: f64 = f["d"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v[1].as_f64().unwrap().abs())
            .sum();
        let frictional = r.procedure.ends_with("-frictional");
        let native = r.responses.iter().find(|x| x.tangential == frictional);
        let d_y = native.unwrap().d_y[site];
        assert!(
            (sum - d_y).abs() <= 1e-10 * d_y,
            "{}: field {sum} vs record {d_y}",
            r.key
        );
        checked += 1;
    }
    assert_eq!(checked, 8);
    // The report draws the recorded field: with the fields removed it
    // solves the same one again (and says so), and a changed field changes
    // the figure's table.
    let report = |name: &str, edit: &dyn Fn(&Path)| {
        let dir = d.join(name);
        copy_results(&out, &dir);
        for e in std::fs::read_dir(dir.join("piles")).unwrap() {
            let p = e.unwrap().path();
            if p.to_string_lossy().ends_with(".fig5.json") {
                edit(&p);
            }
        }
        let o = d.run(&["study", "report", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        let md = std::fs::read_to_string(dir.join("report/report.md")).unwrap();
        let csv = std::fs::read_to_string(dir.join("report/fig5.csv")).ok();
        (md, csv)
    };
    let (md, recorded) = report("fig5-recorded", &|_| {});
    assert!(recorded.is_some(), "Fig. 5 drawn");
    assert!(!md.contains("solved again"), "{md}");
    let (md, solved) = report("fig5-solved", &|p| std::fs::remove_file(p).unwrap());
    assert!(md.contains("solved again from the pile file"), "{md}");
    assert_eq!(recorded, solved);
    let (_, changed) = report("fig5-changed", &|p| {
        let f: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        let n = f["d"].as_array().unwrap().len();
        let d: Vec<[f64; 2]> = vec![[0.0, 7.0]; n];
        let g = serde_json::json!({"site": f["site"], "d": d});
        std::fs::write(p, g.to_string()).unwrap();
    });
    let changed = changed.unwrap();
    let col = changed
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "d_y");
    let col = col.expect("a d_y column");
    let rows: Vec<&str> = changed.lines().skip(1).collect();
    assert!(!rows.is_empty());
    for row in rows {
        assert_eq!(row.split(',').nth(col), Some("7"), "{row}");
    }
    // A field that is not one of its pile is named, not drawn.
    let (md, _) = report("fig5-bad", &|p| {
        std::fs::write(p, r#"{"site": 0, "d": []}"#).unwrap()
    });
    assert!(
        md.contains("fig5.json") && md.contains("0 displacements"),
        "{md}"
    );
}

#[test]
fn a_study_with_failed_realizations_exits_1_and_resume_does_not_retry_them() {
    let d = Dir::new("study-failing");
    let spec = d.write("failing.toml", FAILING);
    let spec = spec.to_str().unwrap();
    let o = d.run(&["study", spec, "--out", "out", "--quiet", "--jobs", "1"]);
    // one line naming how many failed and the first error; exit status 1
    assert_error(
        &o,
        &[
            "4 of 4 realization(s) of this run ended with an error",
            "first error: s/newtonian-random-frictionless/kn=1000/seed=1: settle:",
            "max_time = 0.5",
        ],
    );
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(
        crate::util::stdout(&o).contains("4 realization(s) finished (4 with errors)"),
        "{}",
        crate::util::stdout(&o)
    );
    // the records stay written, each with its error
    let out = d.join("out");
    let rs = records(&out);
    assert_eq!(rs.len(), 4);
    assert!(rs.iter().all(|r| r.error.is_some()), "{rs:?}");
    let bytes = std::fs::read(out.join("records.jsonl")).unwrap();
    // --resume retries nothing (the same spec fails the same way) and
    // still exits 1, saying so
    let o = d.run(&["study", spec, "--out", "out", "--quiet", "--resume"]);
    assert_error(
        &o,
        &[
            "4 realization(s) recorded with errors (not retried: the same spec fails the same way)",
            "first error: s/newtonian-random-frictionless/kn=1000/seed=1: settle:",
        ],
    );
    let so = crate::util::stdout(&o);
    assert!(
        so.contains("0 realization(s) finished") && so.contains("4 already done"),
        "{so}"
    );
    assert_eq!(std::fs::read(out.join("records.jsonl")).unwrap(), bytes);
    // and the report of the directory still works, saying why it has no
    // table where the tables would be
    let o = d.run(&["study", "report", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: 4 of 4 realization(s) failed"),
        "{}",
        stderr(&o)
    );
    let md = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(
        md.contains(
            "## Table 1\n\nNo data in this study: 4 of 4 realization(s) failed (first error: \
             s/newtonian-random-frictionless/kn=1000/seed=1: settle:"
        ),
        "{md}"
    );
    assert!(!md.contains("Not measured by this spec"), "{md}");
}

#[test]
fn a_report_of_a_torn_records_file_says_which_line_it_dropped() {
    let (d, bytes) = baseline();
    let dir = d.join("torn");
    copy_results(&d.join("out"), &dir);
    // the first bytes of the file, as a copy cut short leaves it: the last
    // (16th) line torn in its middle
    let last_start = bytes[..bytes.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    let cut = last_start + (bytes.len() - 1 - last_start) / 2;
    std::fs::write(dir.join("records.jsonl"), &bytes[..cut]).unwrap();
    let torn = format!("line 16 is torn ({} bytes, no newline", cut - last_start);
    let o = d.run(&["study", "report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("warning:") && err.contains(&torn), "{err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(
        crate::util::stdout(&o).contains("report of 15 realization(s)"),
        "{}",
        crate::util::stdout(&o)
    );
    let md = std::fs::read_to_string(dir.join("report/report.md")).unwrap();
    assert!(
        md.contains("**Torn records file.**") && md.contains(&torn),
        "{md}"
    );
    // the untorn file reports without a word of it
    let o = d.run(&["study", "report", "out", "--out", "whole-report"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("torn"), "{}", stderr(&o));
    let md = std::fs::read_to_string(d.join("whole-report/report.md")).unwrap();
    assert!(!md.contains("torn"), "{md}");
}

#[test]
fn a_report_that_fails_partway_leaves_no_file_of_it() {
    let (d, _) = baseline();
    let dir = d.join("in-the-way");
    copy_results(&d.join("out"), &dir);
    // something in the way of one of the last outputs (the audit's case)
    std::fs::create_dir_all(dir.join("report/fig5.svg")).unwrap();
    let o = d.run(&["study", "report", dir.to_str().unwrap()]);
    assert_error(&o, &["fig5.svg", "is a directory"]);
    let left: Vec<String> = std::fs::read_dir(dir.join("report"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, vec!["fig5.svg"], "no figure, table or temporary file");
    // once the way is clear the whole report lands
    std::fs::remove_dir(dir.join("report/fig5.svg")).unwrap();
    let o = d.run(&["study", "report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("report/report.md").is_file());
    assert!(dir.join("report/fig5.svg").is_file());
}

#[test]
fn a_second_run_into_the_same_directory_is_refused_while_the_first_lives() {
    let d = Dir::new("study-lock");
    let spec = d.write("tiny.toml", TINY);
    let mut first = spawn_study(&d, &spec, "1");
    let lock = d.join("out/.isopile-lock");
    let t0 = Instant::now();
    while !lock.exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no lock taken");
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = d.run(&[
        "study",
        spec.to_str().unwrap(),
        "--out",
        "out",
        "--quiet",
        "--resume",
    ]);
    let still_running = first.try_wait().unwrap().is_none();
    first.kill().ok();
    first.wait().unwrap();
    assert!(
        still_running,
        "the first run ended before the second started"
    );
    assert_error(&o, &["another isopile study is running into", "out"]);
    // another shard of the same study may run beside it
    let o = d.run(&[
        "study",
        spec.to_str().unwrap(),
        "--out",
        "out2",
        "--quiet",
        "--shard",
        "1/2",
        "--limit",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !d.join("out2/.isopile-lock.shard-1-of-2").exists(),
        "lock left behind"
    );
}

/// Only a line without its newline is torn (a single write of `line +
/// "\n"` cut short): a complete last line that is not a record is corrupt,
/// an error naming it, never dropped as torn and recomputed; and a records
/// file holding only a torn line is not replaced without --resume.
#[test]
fn a_corrupt_last_record_is_an_error_and_a_torn_only_file_needs_resume() {
    let (d, bytes) = baseline();
    let spec = d.join("tiny.toml");
    let dir = d.join("corrupt-last");
    copy_results(&d.join("out"), &dir);
    let mut text = bytes.clone();
    text.extend_from_slice(b"{\"index\":1,\"key\":\"other\",\"corrupted\":true}\n");
    std::fs::write(dir.join("records.jsonl"), &text).unwrap();
    let o = d.run(&["study", "report", dir.to_str().unwrap()]);
    assert_error(&o, &["records.jsonl", "line 17"]);
    let study = |dir: &Path, more: &[&str]| {
        let args = [
            "study",
            spec.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ];
        d.run(&[&args[..], more].concat())
    };
    let o = study(&dir, &["--resume"]);
    assert_error(&o, &["records.jsonl", "line 17"]);
    assert_eq!(std::fs::read(dir.join("records.jsonl")).unwrap(), text);

    let dir = d.join("torn-only");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("spec.toml"), std::fs::read(&spec).unwrap()).unwrap();
    std::fs::write(dir.join("records.jsonl"), b"{\"index\":0,\"key\":\"x\"").unwrap();
    let o = study(&dir, &[]);
    assert_error(&o, &["--resume"]);
    assert_eq!(
        std::fs::read(dir.join("records.jsonl")).unwrap(),
        b"{\"index\":0,\"key\":\"x\""
    );
}

/// The report of a study run only in part says how many realizations of
/// the spec are still to run, in its first line.
#[test]
fn a_report_of_a_partial_run_says_what_is_not_run_yet() {
    let (d, _) = baseline();
    let spec = d.join("tiny.toml");
    let o = d.run(&[
        "study",
        spec.to_str().unwrap(),
        "--out",
        "partial",
        "--quiet",
        "--limit",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = d.run(&["study", "report", "partial"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(d.join("partial/report/report.md")).unwrap();
    assert!(
        md.contains(
            "3 record(s), 0 failed realization(s), 13 realization(s) of the spec not run yet"
        ),
        "{}",
        md.lines().take(6).collect::<Vec<_>>().join("\n")
    );
}

/// A records or costs line that is not a realization of the spec (a key
/// edited by hand, an index moved, a line from another study) is refused
/// by `report`, `merge` and `--resume`, naming the file and the key.
#[test]
fn records_that_are_not_the_specs_realizations_are_refused() {
    let (d, bytes) = baseline();
    let text = String::from_utf8(bytes.clone()).unwrap();
    let first = text.lines().next().unwrap();
    let r: serde_json::Value = serde_json::from_str(first).unwrap();
    let key = r["key"].as_str().unwrap().to_string();
    let edits: Vec<(&str, String, &str)> = vec![
        (
            "key",
            first.replacen(&key, &key.replace("seed=", "seed=99"), 1),
            "no realization of this key",
        ),
        (
            "index",
            first.replacen("\"index\":0", "\"index\":100000000000000", 1),
            "its index is 100000000000000",
        ),
        (
            "seed",
            first.replacen(
                &format!("\"seed\":{}", r["seed"]),
                &format!("\"seed\":{}", r["seed"].as_u64().unwrap() + 7),
                1,
            ),
            "differs from the spec's",
        ),
        (
            "z",
            {
                let z = r["count"]["z"].to_string();
                first.replacen(&format!("\"z\":{z}"), "\"z\":99.0", 1)
            },
            "its count does not hold together (z = 99",
        ),
    ];
    for (what, line, needle) in edits {
        assert_ne!(line, first, "{what}: the edit changed nothing");
        let dir = d.join(&format!("foreign-{what}"));
        copy_results(&d.join("out"), &dir);
        std::fs::write(dir.join("records.jsonl"), text.replacen(first, &line, 1)).unwrap();
        let o = d.run(&["study", "report", dir.to_str().unwrap()]);
        assert_error(&o, &["records.jsonl", "not a realization", needle]);
        assert!(!dir.join("report").exists(), "{what}: a report was written");
        let o = d.run(&[
            "study",
            "merge",
            dir.to_str().unwrap(),
            "--out",
            &format!("merged-{what}"),
        ]);
        assert_error(&o, &["records.jsonl", "not a realization"]);
        assert!(!d.join(&format!("merged-{what}")).exists(), "{what}");
        let before = std::fs::read(dir.join("records.jsonl")).unwrap();
        let o = d.run(&[
            "study",
            "tiny.toml",
            "--out",
            dir.to_str().unwrap(),
            "--resume",
            "--quiet",
        ]);
        assert_error(&o, &["records.jsonl", "not a realization"]);
        assert_eq!(std::fs::read(dir.join("records.jsonl")).unwrap(), before);
    }
    // a costs line of a key the spec does not have
    let dir = d.join("foreign-costs");
    copy_results(&d.join("out"), &dir);
    let costs = std::fs::read_to_string(dir.join("costs.jsonl")).unwrap();
    let c0 = costs.lines().next().unwrap();
    let c: serde_json::Value = serde_json::from_str(c0).unwrap();
    let ck = c["key"].as_str().unwrap();
    std::fs::write(
        dir.join("costs.jsonl"),
        costs.replacen(ck, "nowhere/x/kn=1/seed=1", 1),
    )
    .unwrap();
    let o = d.run(&["study", "report", dir.to_str().unwrap()]);
    assert_error(
        &o,
        &["costs.jsonl", "nowhere/x/kn=1/seed=1", "not a realization"],
    );
}
