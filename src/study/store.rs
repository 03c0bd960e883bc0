//! The results directory of a study.
//!
//! ```text
//! DIR/spec.toml                      the spec the records belong to
//! DIR/records.jsonl                  one Record per line (unsharded run, or merged)
//! DIR/records.shard-I-of-N.jsonl     the same for shard I of N
//! DIR/costs.jsonl, costs.shard-...   wall times (CostRecord), not deterministic
//! DIR/piles/<key>.json               kept piles (`save_piles = true`)
//! ```
//!
//! A record is appended with one `write` of a whole line to a file opened
//! for appending, then synced, so an interrupted study leaves complete lines
//! and at most one torn last line; reading drops a torn last line (and
//! [`prepare`] rewrites the file without it before appending again). A
//! finished run rewrites its records file sorted by realization index, so
//! the same study gives the same bytes however it was run.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::record::{CostRecord, Record};
use super::spec::StudySpec;
use crate::report::write_atomic;

/// Which part of a study a run computes: `index % count == number - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub number: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parse `i/n` with 1 <= i <= n.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let (a, b) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Syntax(s.to_string()))?;
        let number = |part: &str| {
            part.trim()
                .parse::<usize>()
                .map_err(|_| ShardError::NotANumber {
                    shard: s.to_string(),
                    part: part.to_string(),
                })
        };
        let (number, count) = (number(a)?, number(b)?);
        if count == 0 || number == 0 || number > count {
            return Err(ShardError::Range(s.to_string()));
        }
        Ok(Shard { number, count })
    }

    /// Whether realization `index` belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.number - 1
    }

    fn suffix(&self) -> String {
        format!("shard-{}-of-{}", self.number, self.count)
    }
}

/// Why a `--shard` value is not `i/n` with 1 <= i <= n.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not of the form `i/n`.
    #[error("shard `{0}` must be i/n, e.g. 1/4")]
    Syntax(String),
    /// `i` or `n` is not a whole number.
    #[error("shard `{shard}`: `{part}` is not a whole number")]
    NotANumber {
        /// The value given.
        shard: String,
        /// The part that is not a number.
        part: String,
    },
    /// Not 1 <= i <= n.
    #[error("shard `{0}` must have 1 <= i <= n")]
    Range(String),
}

/// Records file of a run (`records.jsonl`, or the shard's).
pub fn records_path(dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        None => dir.join("records.jsonl"),
        Some(s) => dir.join(format!("records.{}.jsonl", s.suffix())),
    }
}

/// Costs file of a run.
pub fn costs_path(dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        None => dir.join("costs.jsonl"),
        Some(s) => dir.join(format!("costs.{}.jsonl", s.suffix())),
    }
}

/// Directory of kept piles.
pub fn piles_dir(dir: &Path) -> PathBuf {
    dir.join("piles")
}

/// A torn last line of a JSON-lines file, dropped when it was read: what
/// an interrupted write (a kill, a full disk, a copy cut short) leaves.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TornLine {
    /// The file.
    pub path: PathBuf,
    /// 1-based number of the line.
    pub line: usize,
    /// Its length in bytes (without a newline).
    pub bytes: usize,
    /// Whether it ends with a newline (then it is not valid JSON).
    pub newline: bool,
}

impl std::fmt::Display for TornLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: line {} is torn ({} bytes, {}; an interrupted write) and was dropped",
            self.path.display(),
            self.line,
            self.bytes,
            if self.newline {
                "not a valid record"
            } else {
                "no newline at its end"
            }
        )
    }
}

/// Lines of a JSON-lines file: the parsed values, and whether a torn last
/// line (no newline, or not valid JSON) was dropped. A bad line anywhere
/// else is an error naming the file and line.
pub fn read_jsonl<T: DeserializeOwned>(path: &Path) -> Result<(Vec<T>, bool)> {
    let (v, torn) = read_jsonl_torn(path)?;
    Ok((v, torn.is_some()))
}

/// [`read_jsonl`], saying which line was torn.
pub fn read_jsonl_torn<T: DeserializeOwned>(path: &Path) -> Result<(Vec<T>, Option<TornLine>)> {
    let text = std::fs::read_to_string(path).map_err(StudyError::io("reading", path))?;
    let complete = text.ends_with('\n') || text.is_empty();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::with_capacity(lines.len());
    let mut torn = None;
    for (k, line) in lines.iter().enumerate() {
        let last = k + 1 == lines.len();
        if line.trim().is_empty() {
            continue;
        }
        let torn_line = || TornLine {
            path: path.to_path_buf(),
            line: k + 1,
            bytes: line.len(),
            newline: complete,
        };
        match serde_json::from_str::<T>(line) {
            Ok(v) if !last || complete => out.push(v),
            Ok(_) => torn = Some(torn_line()),
            // a single write of `line + "\n"` cut short ends without the
            // newline; a complete line that does not parse is corrupt
            Err(_) if last && !complete => torn = Some(torn_line()),
            Err(error) => {
                return Err(StudyError::BadLine {
                    path: path.to_path_buf(),
                    line: k + 1,
                    error,
                });
            }
        }
    }
    Ok((out, torn))
}

/// Append one value as a JSON line with a single write, then sync.
pub fn append_jsonl<T: Serialize>(file: &mut File, path: &Path, value: &T) -> Result<()> {
    let mut line = serde_json::to_string(value)?;
    line.push('\n');
    file.write_all(line.as_bytes())
        .and_then(|()| file.sync_data())
        .map_err(StudyError::io("appending to", path))
}

/// Rewrite a JSON-lines file atomically with `values`.
pub fn write_jsonl<T: Serialize>(path: &Path, values: &[T]) -> Result<()> {
    write_atomic(path, |w| {
        for v in values {
            serde_json::to_writer(&mut *w, v)?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Open a JSON-lines file for appending (created if missing).
pub fn open_append(path: &Path) -> Result<File> {
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|source| StudyError::OpenAppend {
            path: path.to_path_buf(),
            source,
        })
}

/// Every records file in `dir` (unsharded and shards), sorted by name.
pub fn record_files(dir: &Path) -> Result<Vec<PathBuf>> {
    files_like(dir, "records")
}

fn files_like(dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    let mut v = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(v),
        Err(e) => return Err(StudyError::io("reading directory", dir)(e)),
    };
    for e in entries {
        let p = e?.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with(&format!("{stem}.")) && name.ends_with(".jsonl") {
            v.push(p);
        }
    }
    v.sort();
    Ok(v)
}

/// Records of every records file in `dir`, one per key, sorted by index. A
/// key found twice must hold the same record (else an error: the files
/// come from different studies or isopile versions).
pub fn load_records(dir: &Path) -> Result<Vec<Record>> {
    Ok(load_records_torn(dir)?.0)
}

/// [`load_records`], and the torn last lines it dropped (one per records
/// file at most).
pub fn load_records_torn(dir: &Path) -> Result<(Vec<Record>, Vec<TornLine>)> {
    let known = Known::of(&load_spec(dir)?);
    let mut by_key: BTreeMap<String, (Record, PathBuf)> = BTreeMap::new();
    let mut torn = Vec::new();
    for path in record_files(dir)? {
        let (records, t) = read_jsonl_torn::<Record>(&path)?;
        torn.extend(t);
        insert_records(&mut by_key, records, &path, &known)?;
    }
    Ok((sorted(by_key), torn))
}

/// The realizations of a spec by key, to check records against.
struct Known(std::collections::HashMap<String, super::Realization>);

impl Known {
    fn of(spec: &StudySpec) -> Known {
        Known(
            spec.realizations()
                .into_iter()
                .map(|r| (r.key.clone(), r))
                .collect(),
        )
    }

    /// `r` is the record of one of the spec's realizations: its key, index
    /// and recipe (and the ensemble, procedure, k_n and seed it repeats)
    /// are the spec's.
    fn check(&self, r: &Record, path: &Path) -> Result<()> {
        let foreign = |why: String| StudyError::Foreign {
            path: path.to_path_buf(),
            key: r.key.clone(),
            why,
        };
        let Some(z) = self.0.get(&r.key) else {
            return Err(foreign("the spec has no realization of this key".into()));
        };
        if r.index != z.index {
            return Err(foreign(format!(
                "its index is {}, the spec's {}",
                r.index, z.index
            )));
        }
        if r.scene != z.scene
            || r.ensemble != z.ensemble
            || r.procedure != z.scene.procedure()
            || r.k_n != z.scene.k_n
            || r.seed != z.scene.seed
        {
            return Err(foreign(
                "its ensemble, procedure, k_n, seed or recipe differs from the spec's for this key"
                    .into(),
            ));
        }
        if let Some(c) = &r.count {
            // the count's numbers are tied to each other: an edited one
            // shows (z from the contacts, the Maxwell-Calladine count)
            use crate::math::Real;
            let n = c.n.max(1) as Real;
            let close = |a: Real, b: Real| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
            let z_contacts = (2 * c.n_mm + c.n_mf) as Real / n;
            let z_prime = 2.0 * (c.n_mm + c.n_mf) as Real / n;
            if c.n != z.scene.n
                || !close(c.z, z_contacts)
                || !close(c.z_prime, z_prime)
                || c.rank > c.n_dof.min(c.n_con)
                || c.floppy_modes != c.n_dof - c.rank
                || c.self_stress_states != c.n_con - c.rank
            {
                return Err(foreign(format!(
                    "its count does not hold together (z = {} against (2 N_mm + N_mf) / N = \
                     {z_contacts}, \
                     or N, z', the rank, N_f or N_s edited)",
                    c.z
                )));
            }
        }
        Ok(())
    }

    fn check_cost(&self, c: &CostRecord, path: &Path) -> Result<()> {
        if self.0.contains_key(&c.key) {
            Ok(())
        } else {
            Err(StudyError::Foreign {
                path: path.to_path_buf(),
                key: c.key.clone(),
                why: "the spec has no realization of this key".into(),
            })
        }
    }
}

fn insert_records(
    by_key: &mut BTreeMap<String, (Record, PathBuf)>,
    records: Vec<Record>,
    path: &Path,
    known: &Known,
) -> Result<()> {
    for r in records {
        known.check(&r, path)?;
        if let Some((old, old_path)) = by_key.get(&r.key) {
            if *old != r {
                return Err(StudyError::Conflict {
                    key: r.key,
                    first: old_path.clone(),
                    second: path.to_path_buf(),
                });
            }
            continue;
        }
        by_key.insert(r.key.clone(), (r, path.to_path_buf()));
    }
    Ok(())
}

fn sorted(by_key: BTreeMap<String, (Record, PathBuf)>) -> Vec<Record> {
    let mut v: Vec<Record> = by_key.into_values().map(|(r, _)| r).collect();
    v.sort_by_key(|r| r.index);
    v
}

/// Cost records of every costs file in `dir` (last one per key wins).
pub fn load_costs(dir: &Path) -> Result<Vec<CostRecord>> {
    let known = Known::of(&load_spec(dir)?);
    let mut by_key = BTreeMap::new();
    for path in files_like(dir, "costs")? {
        let (costs, _) = read_jsonl::<CostRecord>(&path)?;
        for c in costs {
            known.check_cost(&c, &path)?;
            by_key.insert(c.key.clone(), c);
        }
    }
    Ok(by_key.into_values().collect())
}

/// The spec stored in a results directory.
pub fn load_spec(dir: &Path) -> Result<StudySpec> {
    let path = dir.join("spec.toml");
    let text = crate::pile::read_text(&path, crate::pile::MAX_SPEC_BYTES).map_err(|source| {
        StudyError::NoSpec {
            path: path.clone(),
            dir: dir.to_path_buf(),
            source,
        }
    })?;
    StudySpec::from_toml(&text).map_err(|source| StudyError::Spec {
        path,
        source: Box::new(source),
    })
}

/// Make `dir` ready for a run of `spec` (text `spec_text`): create it, store
/// the spec, or check that the stored one is the same study. Without
/// `resume`, a directory that already holds records for this run is an
/// error. Returns the records already done (in any records file of `dir`,
/// sorted by index; failed ones included). A torn last line of the run's
/// records file is removed.
pub fn prepare(
    dir: &Path,
    spec: &StudySpec,
    spec_text: &str,
    shard: Option<Shard>,
    resume: bool,
) -> Result<Vec<Record>> {
    if dir.exists() && !dir.is_dir() {
        return Err(StudyError::ResultsIsFile(dir.to_path_buf()));
    }
    std::fs::create_dir_all(dir).map_err(StudyError::io("creating", dir))?;
    let spec_path = dir.join("spec.toml");
    if spec_path.exists() {
        let stored = load_spec(dir)?;
        if stored != *spec {
            return Err(StudyError::DifferentSpec(dir.to_path_buf()));
        }
    } else {
        write_atomic(&spec_path, |w| Ok(w.write_all(spec_text.as_bytes())?))?;
    }
    let own = records_path(dir, shard);
    if own.exists() {
        let (records, torn) = read_jsonl::<Record>(&own)?;
        // a file of only a torn line is a run that was cut short too
        if !resume && (!records.is_empty() || torn) {
            return Err(StudyError::NotResumed {
                path: own,
                count: records.len(),
            });
        }
        if torn {
            write_jsonl(&own, &records)?;
        }
    }
    // The costs file is appended beside the records: a torn last line
    // would glue itself to the next one, so it is repaired the same way.
    let costs = costs_path(dir, shard);
    if costs.exists() {
        let (lines, torn) = read_jsonl::<CostRecord>(&costs)?;
        if torn {
            write_jsonl(&costs, &lines)?;
        }
    }
    load_records(dir)
}

/// Rewrite the run's records file sorted by index (the canonical form).
pub fn finalize(dir: &Path, shard: Option<Shard>) -> Result<usize> {
    let path = records_path(dir, shard);
    let (mut records, _) = read_jsonl::<Record>(&path)?;
    records.sort_by_key(|r| r.index);
    records.dedup_by(|a, b| a.key == b.key);
    write_jsonl(&path, &records)?;
    Ok(records.len())
}

/// Whether two paths name the same existing directory.
fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// `study merge --out DIR` may write into DIR only if DIR is missing or
/// empty, is one of the inputs, or holds an earlier merge of the same spec
/// (its `spec.toml` equal, and nothing but a study's files): never one
/// study's spec beside another's records, never over unrelated files.
/// Name of the lock file of a run's shard ([`lock_run`]).
fn lock_name(shard: Option<Shard>) -> String {
    match shard {
        None => ".isopile-lock".into(),
        Some(s) => format!(".isopile-lock.{}", s.suffix()),
    }
}

/// The lock of a run on its shard of a results directory: held while the
/// run lives, its file removed when it ends.
pub struct RunLock {
    path: PathBuf,
    _file: std::fs::File,
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Take the lock of `shard` of the results directory `dir` (created if
/// missing): a second run of the same shard into the same directory is
/// refused while the first lives, since both would append to one records
/// file and the first's final rewrite would drop the second's records.
/// Shards of one study may run into one directory at once.
pub fn lock_run(dir: &Path, shard: Option<Shard>) -> Result<RunLock> {
    if dir.exists() && !dir.is_dir() {
        return Err(StudyError::ResultsIsFile(dir.to_path_buf()));
    }
    std::fs::create_dir_all(dir).map_err(StudyError::io("creating", dir))?;
    let path = dir.join(lock_name(shard));
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(StudyError::io("creating the lock", &path))?;
    #[cfg(unix)]
    {
        use std::os::unix::io::AsRawFd;
        // SAFETY: flock on a file descriptor this function owns.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            return Err(StudyError::Busy {
                dir: dir.to_path_buf(),
                shard: shard.map(|s| s.suffix()),
            });
        }
    }
    Ok(RunLock { path, _file: file })
}

fn check_merge_target(out: &Path, inputs: &[PathBuf], spec: &StudySpec) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(StudyError::MergeIntoFile(out.to_path_buf()));
    }
    if !out.is_dir() {
        return Ok(());
    }
    let same = same_dir;
    let names: Vec<String> = std::fs::read_dir(out)
        .map_err(StudyError::io("reading directory", out))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if names.is_empty() || inputs.iter().any(|d| same(d, out)) {
        return Ok(());
    }
    if !names.iter().any(|n| n == "spec.toml") {
        return Err(StudyError::MergeIntoNonStudy(out.to_path_buf()));
    }
    let stored = load_spec(out)?;
    if stored != *spec {
        return Err(StudyError::MergeIntoOtherStudy(out.to_path_buf()));
    }
    let study_file = |n: &str| {
        n.starts_with(".isopile-lock")
            || n == "spec.toml"
            || n == "piles"
            || n == "report"
            || ((n.starts_with("records.") || n.starts_with("costs.")) && n.ends_with(".jsonl"))
    };
    if let Some(n) = names.iter().find(|n| !study_file(n)) {
        return Err(StudyError::MergeIntoForeign {
            dir: out.to_path_buf(),
            name: n.clone(),
        });
    }
    Ok(())
}

/// What [`merge`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct MergeSummary {
    /// Records written.
    pub records: usize,
    /// Realizations of the spec still missing.
    pub missing: usize,
    /// Kept piles copied.
    pub piles: usize,
    /// Torn last lines of the inputs' records and costs, dropped (their
    /// realizations count as missing and run again on `--resume`).
    pub torn: Vec<TornLine>,
}

/// Merge the results directories `inputs` (shards of one study, e.g. from
/// different machines) into `out`: one `records.jsonl` sorted by index,
/// `costs.jsonl`, the spec, and the kept piles. Every input must hold the
/// same spec. `out` may be one of the inputs.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<MergeSummary> {
    if inputs.is_empty() {
        return Err(StudyError::MergeNothing);
    }
    let spec = load_spec(&inputs[0])?;
    check_merge_target(out, inputs, &spec)?;
    // an earlier merge into `out` is one of the inputs: merging more shards
    // into it keeps what it holds
    let mut inputs = inputs.to_vec();
    if out.join("spec.toml").is_file() && !inputs.iter().any(|d| same_dir(d, out)) {
        inputs.push(out.to_path_buf());
    }
    let inputs = &inputs[..];
    let spec_path = inputs[0].join("spec.toml");
    let spec_text = crate::pile::read_text(&spec_path, crate::pile::MAX_SPEC_BYTES)
        .map_err(StudyError::io("reading", &spec_path))?;
    let known = Known::of(&spec);
    let mut by_key = BTreeMap::new();
    let mut costs = BTreeMap::new();
    let mut torn = Vec::new();
    for dir in inputs {
        let s = load_spec(dir)?;
        if s != spec {
            return Err(StudyError::MergeDifferent {
                first: inputs[0].clone(),
                other: dir.clone(),
            });
        }
        for path in record_files(dir)? {
            let (records, t) = read_jsonl_torn::<Record>(&path)?;
            torn.extend(t);
            insert_records(&mut by_key, records, &path, &known)?;
        }
        for path in files_like(dir, "costs")? {
            let (c, t) = read_jsonl_torn::<CostRecord>(&path)?;
            torn.extend(t);
            for c in c {
                known.check_cost(&c, &path)?;
                costs.insert(c.key.clone(), c);
            }
        }
    }
    std::fs::create_dir_all(out).map_err(StudyError::io("creating", out))?;
    let dst = piles_dir(out);
    for dir in inputs {
        let src = piles_dir(dir);
        if !src.is_dir() || same_dir(&src, &dst) {
            continue;
        }
        std::fs::create_dir_all(&dst)?;
        for e in std::fs::read_dir(&src)? {
            let p = e?.path();
            let Some(name) = p.file_name() else { continue };
            let target = dst.join(name);
            if !target.exists() {
                crate::report::write_atomic(&target, |w| {
                    w.write_all(&std::fs::read(&p)?)?;
                    Ok(())
                })
                .map_err(|source| StudyError::Copy {
                    from: p.clone(),
                    to: target.clone(),
                    source,
                })?;
            }
        }
    }
    let piles = if dst.is_dir() {
        // pile files, not the Fig. 5 fields kept beside them
        std::fs::read_dir(&dst)?
            .filter_map(|e| e.ok())
            .filter(|e| !e.file_name().to_string_lossy().ends_with(".fig5.json"))
            .count()
    } else {
        0
    };
    let records = sorted(by_key);
    let total = spec.realizations().len();
    // an earlier merge's spec.toml is the same spec (checked above)
    if !out.join("spec.toml").is_file() {
        write_atomic(&out.join("spec.toml"), |w| {
            Ok(w.write_all(spec_text.as_bytes())?)
        })?;
    }
    write_jsonl(&records_path(out, None), &records)?;
    let costs: Vec<CostRecord> = costs.into_values().collect();
    write_jsonl(&costs_path(out, None), &costs)?;
    Ok(MergeSummary {
        records: records.len(),
        missing: total.saturating_sub(records.len()),
        piles,
        torn,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("isopile-store-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_torn_last_line_is_dropped_and_named() {
        let d = tmpdir("torn");
        let p = d.join("x.jsonl");
        std::fs::write(&p, "[1]\n[2]\n[3, 4").unwrap();
        let (v, torn) = read_jsonl_torn::<Vec<u32>>(&p).unwrap();
        assert_eq!(v, vec![vec![1], vec![2]]);
        let t = torn.unwrap();
        assert_eq!((t.line, t.bytes, t.newline), (3, 5, false));
        let m = t.to_string();
        assert!(m.contains("line 3 is torn (5 bytes, no newline"), "{m}");
        // a complete value without its newline is torn too
        std::fs::write(&p, "[1]\n[2]").unwrap();
        let (v, torn) = read_jsonl_torn::<Vec<u32>>(&p).unwrap();
        assert_eq!(
            (v.len(), torn.map(|t| (t.line, t.bytes))),
            (1, Some((2, 3)))
        );
        // a whole file has none
        std::fs::write(&p, "[1]\n[2]\n").unwrap();
        assert!(read_jsonl_torn::<Vec<u32>>(&p).unwrap().1.is_none());
        // a bad line in the middle is an error, not a torn line
        std::fs::write(&p, "[1]\n[2\n[3]\n").unwrap();
        assert!(read_jsonl_torn::<Vec<u32>>(&p).is_err());
        let _ = std::fs::remove_dir_all(&d);
    }
}
