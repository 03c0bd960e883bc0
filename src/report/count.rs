//! The reports of `isopile count`: its table, JSON and CSV, and its
//! `--out` files.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;
use serde_json::{Value, json};

use super::OutputSet;
use crate::count::{CountReport, Group, RankMethod};
use crate::math::Real;
use crate::pile::Loaded;

/// A pile counted by `isopile count`: where it was read, what was read,
/// and its report.
pub struct Counted {
    /// The file it was read from.
    pub path: PathBuf,
    /// The pile and its reader's report.
    pub loaded: Loaded,
    /// Its count.
    pub report: CountReport,
}

fn name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, |v| json!(v))
}

fn pile_json(c: &Counted) -> Value {
    let (co, g, cl) = (
        &c.report.coordination,
        &c.report.rigidity,
        &c.report.clusters,
    );
    let nr = g.numeric;
    let mut v = json!({
        "file": c.path.display().to_string(),
        "procedure": c.loaded.pile.procedure(),
        "k_n": c.loaded.pile.law.k_n,
        "seed": c.loaded.pile.seed(),
        "n": co.n,
        "n_mm": co.n_mm,
        "n_mf": co.n_mf,
        "z": co.z,
        "z_prime": co.z_prime,
        "z_bulk": co.z_bulk,
        "n_bulk": co.n_bulk,
        "z_active": co.z_active,
        "rattlers": co.rattlers.len(),
        "rattler_ids": co.rattlers,
        "dofs_per_disk": g.dofs.per_disk(),
        "n_dof": g.n_dof,
        "n_con": g.n_con,
        "rank": g.rank,
        "floppy_modes": g.floppy_modes,
        "self_stress_states": g.self_stress_states,
        "verdict": g.verdict().as_str(),
        "rank_method": g.method.as_str(),
        "numeric_rank": nr.map(|n| n.rank),
        "numeric_tolerance": opt(nr.map(|n| n.tolerance)),
        "sigma_max": opt(nr.map(|n| n.sigma_max)),
        "smallest_kept_singular_value": opt(nr.and_then(|n| n.smallest_kept)),
        "largest_dropped_singular_value": opt(nr.and_then(|n| n.largest_dropped)),
        "pebble_rank": g.pebble_rank,
        "pebble_agrees": g.pebble_agrees(),
        "pebble_exact_on_strip": cl.pebble_exact_on_strip(),
        "clusters": cl.count(),
        "largest_cluster": cl.largest(),
        "grounded_cluster": cl.members.iter().zip(&cl.grounded).filter(|(_, gr)| **gr).map(|(m, _)| m.len()).max().unwrap_or(0),
        "zeta": c.report.zeta.as_ref().map(|z| json!({
            "edges": z.edges, "counts": z.counts, "below": z.below, "above": z.above, "max": z.max,
        })),
    });
    let eq = &c.loaded.report.equilibrium;
    v["max_force_imbalance"] = json!(eq.max_force);
    v["max_torque_imbalance"] = json!(eq.max_torque);
    v
}

fn group_json(g: &Group) -> Value {
    let mut m = serde_json::Map::new();
    m.insert("procedure".into(), json!(g.procedure));
    m.insert("k_n".into(), json!(g.k_n));
    m.insert("piles".into(), json!(g.piles));
    for (k, s) in &g.stats {
        m.insert(
            (*k).into(),
            json!({"mean": s.mean, "stderr": s.stderr, "piles": s.piles}),
        );
    }
    Value::Object(m)
}

/// The JSON document of `isopile count --format json`: `piles` (one object
/// per pile) and `groups` (mean and standard error by scene).
pub fn count_json(w: &mut impl Write, counted: &[Counted], groups: &[Group]) -> Result<()> {
    let doc = json!({
        "piles": counted.iter().map(pile_json).collect::<Vec<_>>(),
        "groups": groups.iter().map(group_json).collect::<Vec<_>>(),
    });
    writeln!(w, "{}", serde_json::to_string_pretty(&doc)?)?;
    Ok(())
}

/// The table of `isopile count`: one row per pile, the zeta histograms of
/// frictional piles, and for several piles the means by scene.
pub fn count_table(w: &mut impl Write, counted: &[Counted], groups: &[Group]) -> Result<()> {
    writeln!(
        w,
        "{:<28} {:>6} {:>6} {:>5} {:>7} {:>7} {:>7} {:>5} {:>6} {:>6} {:>6} {:>5} {:>5}  {:<12} {:<14} {:>8} {:>7} {:>9}",
        "pile",
        "N",
        "N_mm",
        "N_mf",
        "z",
        "z'",
        "z_bulk",
        "ratt",
        "N_dof",
        "N_con",
        "rank",
        "N_f",
        "N_s",
        "verdict",
        "rank by",
        "clusters",
        "largest",
        "imbalance"
    )?;
    for c in counted {
        let (co, g, cl) = (
            &c.report.coordination,
            &c.report.rigidity,
            &c.report.clusters,
        );
        let by = match (g.method, g.pebble_agrees()) {
            (RankMethod::Numeric, Some(true)) => "svd = pebble".to_string(),
            (RankMethod::Numeric, _) => format!("svd (pebble {})", g.pebble_rank),
            (RankMethod::Pebble, _) => "pebble".to_string(),
        };
        writeln!(
            w,
            "{:<28} {:>6} {:>6} {:>5} {:>7.4} {:>7.4} {:>7} {:>5} {:>6} {:>6} {:>6} {:>5} {:>5}  {:<12} {:<14} {:>8} {:>7} {:>9.1e}",
            name(&c.path),
            co.n,
            co.n_mm,
            co.n_mf,
            co.z,
            co.z_prime,
            if co.z_bulk.is_finite() {
                format!("{:.4}", co.z_bulk)
            } else {
                "n/a".to_string()
            },
            co.rattlers.len(),
            g.n_dof,
            g.n_con,
            g.rank,
            g.floppy_modes,
            g.self_stress_states,
            g.verdict().as_str(),
            by,
            cl.count(),
            cl.largest(),
            {
                let e = &c.loaded.report.equilibrium;
                e.max_force.max(e.max_torque)
            }
        )?;
    }
    writeln!(
        w,
        "(imbalance: largest net force or torque on a mobile disk from the static contact law and gravity, m0 g)"
    )?;
    for c in counted {
        if let Some(z) = &c.report.zeta {
            writeln!(
                w,
                "\nzeta = |f_t|/f_n, {} ({} contacts, max {:.3e})",
                name(&c.path),
                z.counts.iter().sum::<u64>() + z.below + z.above,
                z.max
            )?;
            writeln!(w, "  {:>21}  {:>6}", "< 1e-4", z.below)?;
            for (k, &n) in z.counts.iter().enumerate() {
                if n > 0 {
                    writeln!(
                        w,
                        "  [{:>8.2e}, {:>8.2e})  {:>6}",
                        z.edges[k],
                        z.edges[k + 1],
                        n
                    )?;
                }
            }
            writeln!(w, "  {:>21}  {:>6}", ">= 1e4", z.above)?;
        }
    }
    if counted.len() > 1 {
        writeln!(w, "\nmean +- standard error by scene")?;
        for g in groups {
            writeln!(w, "{} k_n = {:e} ({} piles)", g.procedure, g.k_n, g.piles)?;
            for (k, s) in &g.stats {
                // no pile, or one pile, with the figure: no standard error
                if s.piles == 0 {
                    writeln!(w, "  {:<20} {:>12} (no pile has it)", k, "n/a")?;
                    continue;
                }
                let se = if s.stderr.is_finite() {
                    format!("{:.4}", s.stderr)
                } else {
                    format!("n/a ({} pile)", s.piles)
                };
                writeln!(w, "  {:<20} {:>12.4} +- {se}", k, s.mean)?;
            }
        }
    }
    Ok(())
}

/// One row of `isopile count --format csv` and `summary.csv`: the columns
/// are the field names. Numbers are written as Rust prints them
/// ([`shown`]); an empty field is a value that is not defined.
#[derive(serde::Serialize)]
struct SummaryRow {
    file: String,
    procedure: String,
    #[serde(serialize_with = "shown")]
    k_n: Real,
    seed: u64,
    n: usize,
    n_mm: usize,
    n_mf: usize,
    #[serde(serialize_with = "shown")]
    z: Real,
    #[serde(serialize_with = "shown")]
    z_prime: Real,
    #[serde(serialize_with = "shown_finite")]
    z_bulk: Real,
    #[serde(serialize_with = "shown")]
    z_active: Real,
    rattlers: usize,
    n_dof: usize,
    n_con: usize,
    rank: usize,
    floppy_modes: usize,
    self_stress_states: usize,
    verdict: &'static str,
    pebble_rank: usize,
    numeric_rank: Option<usize>,
    clusters: usize,
    largest_cluster: usize,
    #[serde(serialize_with = "shown")]
    max_force_imbalance: Real,
    #[serde(serialize_with = "shown")]
    max_torque_imbalance: Real,
}

/// A number as `Display` writes it (`0.00001`, `3`), the format of the
/// tables before they were rows.
fn shown<S: serde::Serializer>(v: &Real, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// [`shown`], empty when not finite.
fn shown_finite<S: serde::Serializer>(v: &Real, s: S) -> std::result::Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.collect_str(v)
    } else {
        s.serialize_str("")
    }
}

/// `isopile count --format csv` and `summary.csv`: one row per pile.
pub fn write_count_csv(w: &mut dyn Write, counted: &[Counted]) -> Result<()> {
    let mut cw = csv::Writer::from_writer(w);
    for c in counted {
        let (co, g, cl) = (
            &c.report.coordination,
            &c.report.rigidity,
            &c.report.clusters,
        );
        let (pile, eq) = (&c.loaded.pile, &c.loaded.report.equilibrium);
        cw.serialize(SummaryRow {
            file: c.path.display().to_string(),
            procedure: pile.procedure(),
            k_n: pile.law.k_n,
            seed: pile.seed(),
            n: co.n,
            n_mm: co.n_mm,
            n_mf: co.n_mf,
            z: co.z,
            z_prime: co.z_prime,
            z_bulk: co.z_bulk,
            z_active: co.z_active,
            rattlers: co.rattlers.len(),
            n_dof: g.n_dof,
            n_con: g.n_con,
            rank: g.rank,
            floppy_modes: g.floppy_modes,
            self_stress_states: g.self_stress_states,
            verdict: g.verdict().as_str(),
            pebble_rank: g.pebble_rank,
            numeric_rank: g.numeric.map(|n| n.rank),
            clusters: cl.count(),
            largest_cluster: cl.largest(),
            max_force_imbalance: eq.max_force,
            max_torque_imbalance: eq.max_torque,
        })?;
    }
    cw.flush()?;
    Ok(())
}

/// File prefixes of the piles' per-disk files: the file stem, or, for
/// stems shared by several piles, the stem numbered in the order given
/// (`pile.1`, `pile.2`), so no pile's files overwrite another's.
fn prefixes(counted: &[Counted]) -> Vec<String> {
    let stems: Vec<String> = counted
        .iter()
        .map(|c| {
            c.path
                .file_stem()
                .map_or_else(|| "pile".into(), |s| s.to_string_lossy().into_owned())
        })
        .collect();
    // unique stems keep their name; shared ones are numbered, skipping any
    // number that would make another pile's name
    let mut used: std::collections::HashSet<String> = stems
        .iter()
        .filter(|s| stems.iter().filter(|t| t == s).count() == 1)
        .cloned()
        .collect();
    stems
        .iter()
        .map(|s| {
            if stems.iter().filter(|t| *t == s).count() == 1 {
                return s.clone();
            }
            let mut k = 1;
            loop {
                let name = format!("{s}.{k}");
                if used.insert(name.clone()) {
                    return name;
                }
                k += 1;
            }
        })
        .collect()
}

/// Every file of `isopile count --out DIR`, or none: per pile
/// `<stem>-disks.csv` (and `<stem>-zeta.csv` when frictional), then
/// `summary.csv` and `groups.csv`. A pile whose file stem another pile
/// shares gets a numbered prefix, said through `on_note`.
pub fn write_count_files(
    dir: &Path,
    counted: &[Counted],
    groups: &[Group],
    on_note: &mut dyn FnMut(String),
) -> Result<()> {
    let mut set = OutputSet::new();
    set.dir(dir)?;
    let prefixes = prefixes(counted);
    for (c, stem) in counted.iter().zip(&prefixes) {
        let own = c.path.file_stem().map(|s| s.to_string_lossy().into_owned());
        if own.as_deref() != Some(stem.as_str()) {
            on_note(format!(
                "{} shares its file stem with another pile: its files in {} start with {stem}-",
                c.path.display(),
                dir.display()
            ));
        }
        let (co, cl) = (&c.report.coordination, &c.report.clusters);
        set.file(&dir.join(format!("{stem}-disks.csv")), |w| {
            let mut cw = csv::Writer::from_writer(w);
            cw.write_record([
                "i",
                "x",
                "y",
                "radius",
                "contacts",
                "rattler",
                "bulk",
                "cluster",
                "cluster_size",
                "grounded",
            ])?;
            let rattler: std::collections::HashSet<u32> = co.rattlers.iter().copied().collect();
            for (i, d) in c.loaded.pile.mobile.iter().enumerate() {
                let cid = cl.cluster_of[i];
                cw.write_record([
                    i.to_string(),
                    d.x.to_string(),
                    d.y.to_string(),
                    d.radius.to_string(),
                    co.degree[i].to_string(),
                    (rattler.contains(&(i as u32)) as u8).to_string(),
                    (co.bulk[i] as u8).to_string(),
                    cid.map_or(String::new(), |k| k.to_string()),
                    cid.map_or(String::new(), |k| cl.members[k as usize].len().to_string()),
                    cid.map_or(String::new(), |k| {
                        (cl.grounded[k as usize] as u8).to_string()
                    }),
                ])?;
            }
            cw.flush()?;
            Ok(())
        })?;
        if let Some(z) = &c.report.zeta {
            set.file(&dir.join(format!("{stem}-zeta.csv")), |w| {
                let mut cw = csv::Writer::from_writer(w);
                cw.write_record(["zeta_lo", "zeta_hi", "contacts"])?;
                cw.write_record(["0".to_string(), z.edges[0].to_string(), z.below.to_string()])?;
                for (k, n) in z.counts.iter().enumerate() {
                    cw.write_record([
                        z.edges[k].to_string(),
                        z.edges[k + 1].to_string(),
                        n.to_string(),
                    ])?;
                }
                cw.write_record([
                    z.edges[z.counts.len()].to_string(),
                    "inf".to_string(),
                    z.above.to_string(),
                ])?;
                cw.flush()?;
                Ok(())
            })?;
        }
    }
    set.file(&dir.join("summary.csv"), |w| write_count_csv(w, counted))?;
    set.file(&dir.join("groups.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        cw.write_record(["procedure", "k_n", "piles", "figure", "mean", "stderr"])?;
        for g in groups {
            for (k, s) in &g.stats {
                cw.write_record([
                    g.procedure.clone(),
                    g.k_n.to_string(),
                    g.piles.to_string(),
                    (*k).to_string(),
                    if s.mean.is_finite() {
                        s.mean.to_string()
                    } else {
                        String::new()
                    },
                    if s.stderr.is_finite() {
                        s.stderr.to_string()
                    } else {
                        String::new()
                    },
                ])?;
            }
        }
        cw.flush()?;
        Ok(())
    })?;
    set.commit()?;
    Ok(())
}
