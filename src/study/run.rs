//! Running a study: settle and measure each pending realization, in
//! parallel, appending every finished one to the results directory.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use super::error::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;
use rayon::prelude::*;

use super::record::{
    CostRecord, CountRecord, Record, ResponseRecord, SettleRecord, pile_file_name,
};
use super::report::arrows::ArrowField;
use super::spec::{Measure, Realization, ResponseModel, SiteSpec, StudySpec};
use super::store::{self, Shard};
use crate::count::{self, CountParams, NumericPolicy};
use crate::dem::SettleError;
use crate::form::settle;
use crate::pile::{Pile, write_pile};
use crate::report::write_atomic;
use crate::response::{self, ResponseParams, Site};
use crate::stiffness::{Dofs, Prestress, StiffnessParams, Tangential};

/// How to run a study.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Results directory.
    pub dir: PathBuf,
    /// Worker threads (realizations in parallel).
    pub jobs: usize,
    /// Only this shard's realizations.
    pub shard: Option<Shard>,
    /// Continue a directory that already holds records.
    pub resume: bool,
    /// Stop after this many realizations have finished in this run (for
    /// measuring the cost of a part of a study; the rest stays pending).
    pub limit: Option<usize>,
}

/// What a run found and did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Realizations of this run's shard (or of the study).
    pub total: usize,
    /// Already done before this run.
    pub skipped: usize,
    /// Finished in this run.
    pub finished: usize,
    /// Realizations finished in this run whose record carries an error.
    pub failed: usize,
    /// Realizations of this run's shard recorded with an error before this
    /// run. `--resume` does not retry them: a realization is settled from
    /// its spec and seed alone, so it fails the same way again.
    pub failed_before: usize,
    /// The first (lowest index) realization of this run's shard whose
    /// record carries an error, finished now or before: its key and error.
    pub first_error: Option<(String, String)>,
    /// Sum over finished realizations of their CPU time (wall time where
    /// the platform has no per-thread clock), seconds.
    pub cpu_seconds: f64,
    /// Wall time of the run, seconds.
    pub wall_seconds: f64,
    /// Worker threads the run used: `--jobs`, at most [`MAX_JOBS`] and
    /// at most one per pending realization.
    pub threads: usize,
}

/// Reported to the caller as realizations start and finish.
#[derive(Clone, Debug)]
pub enum Event<'a> {
    /// The run starts with this many pending realizations.
    Start {
        /// Pending in this run.
        pending: usize,
        /// Already done.
        skipped: usize,
    },
    /// One realization finished.
    Finished {
        /// Its record.
        record: &'a Record,
        /// Its cost.
        cost: &'a CostRecord,
    },
}

/// The pending realizations of `spec` for a run, expensive ones first.
pub fn pending(
    spec: &StudySpec,
    shard: Option<Shard>,
    done: &BTreeSet<String>,
) -> Vec<Realization> {
    let mut v: Vec<Realization> = spec
        .realizations()
        .into_iter()
        .filter(|r| shard.is_none_or(|s| s.contains(r.index)))
        .filter(|r| !done.contains(&r.key))
        .collect();
    v.sort_by(|a, b| {
        b.cost_estimate()
            .total_cmp(&a.cost_estimate())
            .then(a.index.cmp(&b.index))
    });
    v
}

/// Run (or resume) a study into `opts.dir`. `spec_text` is stored as
/// `spec.toml`. `on_event` is called from worker threads.
pub fn run(
    spec: &StudySpec,
    spec_text: &str,
    opts: &RunOptions,
    on_event: &(dyn Fn(Event<'_>) + Sync),
) -> Result<RunSummary> {
    let t0 = Instant::now();
    let _lock = store::lock_run(&opts.dir, opts.shard)?;
    let recorded = store::prepare(&opts.dir, spec, spec_text, opts.shard, opts.resume)?;
    let mine = |index: usize| opts.shard.is_none_or(|s| s.contains(index));
    // failed realizations already recorded: counted, never retried
    let mut first_error: Option<(usize, String, String)> = None;
    let mut failed_before = 0;
    for r in recorded.iter().filter(|r| mine(r.index)) {
        if let Some(e) = record_error(r) {
            failed_before += 1;
            if first_error.as_ref().is_none_or(|f| r.index < f.0) {
                first_error = Some((r.index, r.key.clone(), e));
            }
        }
    }
    let done: BTreeSet<String> = recorded.into_iter().map(|r| r.key).collect();
    let total = spec
        .realizations()
        .iter()
        .filter(|r| opts.shard.is_none_or(|s| s.contains(r.index)))
        .count();
    let mut todo = pending(spec, opts.shard, &done);
    if let Some(limit) = opts.limit {
        todo.truncate(limit);
    }
    let skipped = total - pending(spec, opts.shard, &done).len();
    on_event(Event::Start {
        pending: todo.len(),
        skipped,
    });
    if todo.iter().any(|r| r.save_pile) {
        let p = store::piles_dir(&opts.dir);
        std::fs::create_dir_all(&p).map_err(StudyError::io("creating", &p))?;
    }
    let rec_path = store::records_path(&opts.dir, opts.shard);
    let cost_path = store::costs_path(&opts.dir, opts.shard);
    let files = Mutex::new((
        store::open_append(&rec_path)?,
        store::open_append(&cost_path)?,
        0usize,
        0usize,
        0.0f64,
        first_error,
    ));
    // more threads than realizations (or than a machine can have) only cost
    let threads = opts.jobs.clamp(1, MAX_JOBS).min(todo.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(StudyError::Threads)?;
    let threads = pool.current_num_threads();
    pool.install(|| {
        todo.par_iter().try_for_each(|r| -> Result<()> {
            let (record, cost) = measure(r, &opts.dir, threads)?;
            let mut f = files.lock().unwrap_or_else(|e| e.into_inner());
            store::append_jsonl(&mut f.0, &rec_path, &record)?;
            store::append_jsonl(&mut f.1, &cost_path, &cost)?;
            f.2 += 1;
            if let Some(e) = record_error(&record) {
                f.3 += 1;
                if f.5.as_ref().is_none_or(|x| record.index < x.0) {
                    f.5 = Some((record.index, record.key.clone(), e));
                }
            }
            f.4 += cost
                .cpu_seconds
                .unwrap_or(cost.settle_seconds + cost.count_seconds + cost.response_seconds);
            drop(f);
            on_event(Event::Finished {
                record: &record,
                cost: &cost,
            });
            Ok(())
        })
    })?;
    let (_, _, finished, failed, cpu, first_error) =
        files.into_inner().unwrap_or_else(|e| e.into_inner());
    store::finalize(&opts.dir, opts.shard)?;
    Ok(RunSummary {
        total,
        skipped,
        finished,
        failed,
        failed_before,
        first_error: first_error.map(|(_, key, e)| (key, e)),
        cpu_seconds: cpu,
        wall_seconds: t0.elapsed().as_secs_f64(),
        threads,
    })
}

impl RunSummary {
    /// The outcome of the run as a status: `Ok` when no realization of its
    /// shard carries an error, else [`StudyError::RealizationsFailed`]
    /// (the CLI's exit status 1), naming how many failed in this run, how
    /// many were recorded with errors before, and the first error. The
    /// records stay written either way, for `--resume` and `study report`.
    pub fn check(&self) -> Result<()> {
        match &self.first_error {
            Some((key, error)) if self.failed + self.failed_before > 0 => {
                Err(StudyError::RealizationsFailed {
                    failed: self.failed,
                    finished: self.finished,
                    failed_before: self.failed_before,
                    key: key.clone(),
                    error: error.clone(),
                })
            }
            _ => Ok(()),
        }
    }
}

/// The error a record carries, if any: its own (settling or counting), or
/// that of its first failed response.
pub fn record_error(r: &Record) -> Option<String> {
    r.error.clone().or_else(|| {
        r.responses
            .iter()
            .find_map(|x| x.error.as_ref().map(|e| format!("response: {e}")))
    })
}

/// Most worker threads a study starts, whatever `--jobs` says.
pub const MAX_JOBS: usize = 1024;

/// Largest count (degrees of freedom) whose rank a study takes from the
/// singular values; above it the pebble game's rank is used (it agrees
/// with the SVD on every frictionless pile we checked). The dense SVD of
/// the 2400-dof frictionless N = 1200 response piles costs 10-56 s of CPU
/// each, more than settling most of them; the N = 400 structure piles
/// (800 dofs) take under a second.
pub const STUDY_NUMERIC_MAX_DOF: usize = 1000;

/// Settle one realization and take its measurements. Failures of the
/// physics (a pile that does not settle, a singular $K$) go into the
/// record; only a failure to write a kept pile is an error.
pub fn measure(r: &Realization, dir: &Path, threads: usize) -> Result<(Record, CostRecord)> {
    let scene = &r.scene;
    let mut record = Record {
        index: r.index,
        key: r.key.clone(),
        ensemble: r.ensemble.clone(),
        procedure: scene.procedure(),
        k_n: scene.k_n,
        seed: scene.seed,
        scene: scene.clone(),
        settle: None,
        count: None,
        zeta: None,
        responses: Vec::new(),
        error: None,
    };
    let mut cost = CostRecord {
        key: r.key.clone(),
        settle_seconds: 0.0,
        count_seconds: 0.0,
        response_seconds: 0.0,
        cpu_seconds: None,
        threads,
    };
    let cpu0 = thread_cpu_seconds();
    let t = Instant::now();
    let settled = scene
        .resolve()
        .map_err(SettleError::from)
        .and_then(|(what, law, params)| settle(&what, &law, &params, &mut |_| {}));
    cost.settle_seconds = t.elapsed().as_secs_f64();
    let pile = match settled {
        Ok(s) => s.pile,
        Err(e) => {
            record.error = Some(format!("settle: {e}"));
            cost.cpu_seconds = thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
            return Ok((record, cost));
        }
    };
    let run = pile.run().expect("a settled pile has a run");
    record.settle = Some(SettleRecord {
        steps: run.steps,
        time: run.time,
        max_kinetic_energy: run.max_kinetic_energy,
        finish: run.finish.clone(),
    });
    if r.save_pile {
        let path = store::piles_dir(dir).join(pile_file_name(&r.key));
        write_atomic(&path, |w| Ok(write_pile(&pile, w)?))?;
        // What the report's Fig. 5 draws of this pile, recorded now so the
        // report never solves; a pile with no field (no site, a singular
        // K) gets none, and the report says why when it draws.
        if let Ok(Some(field)) = ArrowField::solve(&pile) {
            write_atomic(&ArrowField::path(&path), |w| {
                Ok(writeln!(w, "{}", field.to_json())?)
            })?;
        }
    }

    let t = Instant::now();
    if r.measure.contains(&Measure::Count) || r.measure.contains(&Measure::Zeta) {
        let params = CountParams {
            clusters: false,
            numeric: NumericPolicy::UpTo(STUDY_NUMERIC_MAX_DOF),
            ..CountParams::default()
        };
        match count::count(&pile, &params) {
            Ok(c) => {
                if r.measure.contains(&Measure::Count) {
                    record.count = Some(count_record(&c));
                }
                if r.measure.contains(&Measure::Zeta) {
                    record.zeta = c.zeta;
                }
            }
            Err(e) => record.error = Some(format!("count: {e}")),
        }
    }
    cost.count_seconds = t.elapsed().as_secs_f64();

    let t = Instant::now();
    if r.measure.contains(&Measure::DY) || r.measure.contains(&Measure::Maps) {
        let mut seen = Vec::new();
        for &model in &r.responses {
            let dofs = model.tangential().dofs(scene.friction);
            if seen.contains(&dofs) {
                continue;
            }
            seen.push(dofs);
            record.responses.push(respond(&pile, model, dofs, r));
        }
    }
    cost.response_seconds = t.elapsed().as_secs_f64();
    cost.cpu_seconds = thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
    Ok((record, cost))
}

/// CPU time consumed by the calling thread, seconds.
#[cfg(unix)]
fn thread_cpu_seconds() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

#[cfg(not(unix))]
fn thread_cpu_seconds() -> Option<f64> {
    None
}

fn count_record(c: &count::CountReport) -> CountRecord {
    let co = &c.coordination;
    let ri = &c.rigidity;
    CountRecord {
        n: co.n,
        n_mm: co.n_mm,
        n_mf: co.n_mf,
        z: co.z,
        z_prime: co.z_prime,
        z_bulk: co.z_bulk.is_finite().then_some(co.z_bulk),
        z_active: co.z_active,
        rattlers: co.rattlers.len(),
        n_dof: ri.n_dof,
        n_con: ri.n_con,
        rank: ri.rank,
        floppy_modes: ri.floppy_modes,
        self_stress_states: ri.self_stress_states,
        rank_method: ri.method,
    }
}

/// The response of `pile` under the resolved degrees of freedom `dofs`
/// (with or without tangential springs, prestress on), at the sites of the
/// realization `r`, with maps if `r` measures them.
fn respond(pile: &Pile, model: ResponseModel, dofs: Dofs, r: &Realization) -> ResponseRecord {
    let tangential = dofs == Dofs::Frictional;
    let with_maps = r.measure.contains(&Measure::Maps);
    let params = ResponseParams {
        stiffness: StiffnessParams {
            // the resolved model, as an override of the pile's own
            tangential: match dofs {
                Dofs::Frictional => Tangential::On,
                Dofs::Frictionless => Tangential::Off,
            },
            prestress: Prestress::On,
        },
        site: match r.sites {
            SiteSpec::Center => Site::Center,
            SiteSpec::All => Site::All,
        },
        ..ResponseParams::default()
    };
    let center_site = Some(response::center_site(pile));
    let solved = response::push_floor_disk(pile, &params).and_then(|resp| {
        let maps = with_maps.then(|| response::maps(pile, &resp)).transpose()?;
        Ok((resp, maps))
    });
    match solved {
        Ok((resp, maps)) => ResponseRecord {
            model,
            tangential,
            sites: resp.sites.clone(),
            center_site,
            d_y: resp.d_y.clone(),
            relative_residual: Some(resp.diagnostics.relative_residual),
            maps,
            error: None,
        },
        Err(e) => ResponseRecord {
            model,
            tangential,
            sites: Vec::new(),
            center_site,
            d_y: Vec::new(),
            relative_residual: None,
            maps: None,
            error: Some(e.to_string()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(failed: usize, failed_before: usize) -> RunSummary {
        RunSummary {
            total: 10,
            skipped: 6,
            finished: 4,
            failed,
            failed_before,
            first_error: (failed + failed_before > 0).then(|| {
                (
                    "s/p/kn=1000/seed=1".to_string(),
                    "settle: too slow".to_string(),
                )
            }),
            cpu_seconds: 0.0,
            wall_seconds: 0.0,
            threads: 1,
        }
    }

    fn message(s: &RunSummary) -> String {
        let e = s.check().unwrap_err();
        assert!(matches!(e, StudyError::RealizationsFailed { .. }), "{e:?}");
        e.to_string()
    }

    #[test]
    fn a_run_without_failures_is_ok() {
        assert!(summary(0, 0).check().is_ok());
    }

    #[test]
    fn failures_of_the_run_and_recorded_ones_are_an_error_naming_the_first() {
        let m = message(&summary(2, 0));
        assert!(
            m.starts_with(
                "2 of 4 realization(s) of this run ended with an error; first error: \
                 s/p/kn=1000/seed=1: settle: too slow"
            ),
            "{m}"
        );
        let m = message(&summary(0, 3));
        assert!(
            m.starts_with(
                "3 realization(s) recorded with errors (not retried: the same spec fails the \
                 same way); first error: s/p/kn=1000/seed=1"
            ),
            "{m}"
        );
        let m = message(&summary(1, 3));
        assert!(
            m.contains(
                "1 of 4 realization(s) of this run ended with an error, and 3 were recorded"
            ),
            "{m}"
        );
    }

    #[test]
    fn a_record_error_is_its_own_or_its_first_failed_response() {
        let r = |error: Option<&str>, responses: &[Option<&str>]| Record {
            index: 0,
            key: "k".into(),
            ensemble: "s".into(),
            procedure: "newtonian-random-frictionless".into(),
            k_n: 1e3,
            seed: 1,
            scene: Default::default(),
            settle: None,
            count: None,
            zeta: None,
            responses: responses
                .iter()
                .map(|e| ResponseRecord {
                    model: ResponseModel::Native,
                    tangential: false,
                    sites: vec![],
                    center_site: None,
                    d_y: vec![],
                    relative_residual: None,
                    maps: None,
                    error: e.map(String::from),
                })
                .collect(),
            error: error.map(String::from),
        };
        assert_eq!(record_error(&r(None, &[None])), None);
        assert_eq!(
            record_error(&r(Some("settle: x"), &[])).as_deref(),
            Some("settle: x")
        );
        assert_eq!(
            record_error(&r(None, &[None, Some("singular")])).as_deref(),
            Some("response: singular")
        );
    }
}
