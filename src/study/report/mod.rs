//! Reports of a study: Table 1 (fits with bootstrap errors), Figs. 2-10 as
//! PNG and SVG, each with the CSV behind it, and `report.md` indexing them.
//!
//! Reads the [`Record`]s of a results directory (and its kept piles and
//! `costs.jsonl`); produces files only. Entry point: [`write_report`] (or
//! [`write_report_with`] for the knobs of [`ReportOptions`]).
//!
//! | output | paper | data |
//! |---|---|---|
//! | `table1.md`, `table1.csv` | Table 1 | $z$ of the structure ensembles, [`fit`] |
//! | `fig2` | Fig. 2 | mean $z$ against $k_n$ |
//! | `fig3` | Fig. 3 | $z - z_\infty$ against $k_n$, log-log, with the fits |
//! | `fig4` | Fig. 4 | $\zeta$ histograms at the largest $k_n$ |
//! | `fig5` | Fig. 5 | arrows of one kept pile, solved again |
//! | `fig6` | Fig. 6 | $D_y$ against $k_n$ and $z$ |
//! | `fig7` .. `fig10` | Figs. 7-10 | maps $\hat d_y$, $\Delta$, contours of $\Delta_y$ ([`maps`]) |
//!
//! Every file of a report is staged in one
//! [`OutputSet`] and lands with the others when
//! the report is complete: a report that fails partway (an output in the
//! way, a full disk, a pile that will not read) leaves no new file and the
//! previous report, if any, as it was.
//!
//! Structure ensembles (Table 1, Figs. 2-4) are those that count and push
//! nothing, or every counting ensemble if none is pure. A figure whose data
//! the spec did not measure is not drawn; `report.md` lists it as not
//! measured.

pub mod arrows;
pub mod data;
pub mod differences;
pub mod failures;
pub mod figures;
pub mod fit;
pub mod io;
pub mod maps;
pub mod plot;
pub mod table;

use std::fmt::Write as _;
use std::path::Path;

use crate::study::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;

use self::data::{
    Coordination, Group, ResponseSeries, groups, is_structure, response_series, same_k_n,
};
use self::differences::{Drift, FrictionalPanel};
use self::failures::Failures;
use self::fit::{mean, standard_error};
use self::io::Csv;
use super::record::pile_file_name;
use super::store::{TornLine, load_costs, piles_dir};
use super::{CostRecord, EnsembleSpec, Measure, Record, SavePiles, SiteSpec, StudySpec};
use crate::draw::{Figure, render_png, render_svg};
use crate::law::Friction;
use crate::math::Real;
use crate::report::{OutputSet, register_font};

/// What [`write_report`] wrote.
#[derive(Clone, Debug, Default)]
pub struct ReportSummary {
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
    /// Figures and tables not drawn, with the reason: the spec did not
    /// measure (or keep) their data, or it did and the records hold none
    /// ("no data: k of n realization(s) failed (first error: ...)").
    pub not_measured: Vec<String>,
    /// Problems met on the way (failed realizations, fits at a bound, a
    /// pile that could not be solved again).
    pub notes: Vec<String>,
}

/// Knobs of the report.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Bootstrap replicates per Table 1 row (default 400).
    pub bootstrap_replicates: usize,
    /// Seed of the bootstrap generators (row r uses `seed + r`).
    pub seed: u64,
    /// Wall times; `None` reads `costs.jsonl` of the results directory if
    /// there is one.
    pub costs: Option<Vec<CostRecord>>,
    /// Torn last lines dropped when the records were read
    /// ([`load_records_torn`](super::store::load_records_torn)): the report
    /// says so.
    pub torn: Vec<TornLine>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            bootstrap_replicates: 400,
            seed: 2006,
            costs: None,
            torn: Vec::new(),
        }
    }
}

/// Write the report of `records` (of the study `spec`, whose results
/// directory is `results_dir`, for kept piles and costs) into `out_dir`,
/// with the default [`ReportOptions`].
pub fn write_report(
    spec: &StudySpec,
    records: &[Record],
    results_dir: &Path,
    out_dir: &Path,
) -> Result<ReportSummary> {
    write_report_with(
        spec,
        records,
        results_dir,
        out_dir,
        &ReportOptions::default(),
    )
}

/// What [`report_results`] did.
#[derive(Clone, Debug)]
pub struct Reported {
    /// Records the report was made of.
    pub records: usize,
    /// Where it went.
    pub dir: std::path::PathBuf,
    /// What it wrote.
    pub summary: ReportSummary,
    /// Torn last lines of records files, dropped (the report says so too).
    pub torn: Vec<TornLine>,
    /// Records of failed realizations (no pile or no count): the report
    /// says how many of each table's and figure's failed.
    pub failed: usize,
}

/// `isopile study report`: the report of the results directory `dir` (its
/// spec and records) into `out`, by default `dir/report`. A directory that
/// holds no finished realization yet is refused. A torn last line of a
/// records file is dropped, as `--resume` drops it, and named in the
/// report and in [`Reported::torn`].
pub fn report_results(dir: &Path, out: Option<&Path>) -> Result<Reported> {
    let spec = super::store::load_spec(dir)?;
    let (records, torn) = super::store::load_records_torn(dir)?;
    if records.is_empty() {
        return Err(StudyError::NoRecords {
            dir: dir.to_path_buf(),
            torn,
        });
    }
    let out = out.map_or_else(|| dir.join("report"), Path::to_path_buf);
    let opts = ReportOptions {
        torn: torn.clone(),
        ..ReportOptions::default()
    };
    let summary = write_report_with(&spec, &records, dir, &out, &opts)?;
    Ok(Reported {
        records: records.len(),
        dir: out,
        summary,
        torn,
        failed: records.iter().filter(|r| r.error.is_some()).count(),
    })
}

/// [`write_report`] with options.
pub fn write_report_with(
    spec: &StudySpec,
    records: &[Record],
    results_dir: &Path,
    out_dir: &Path,
    opts: &ReportOptions,
) -> Result<ReportSummary> {
    register_font()?;
    // what an earlier report killed by SIGKILL left half-written
    crate::report::remove_stale_temps(out_dir);
    // every file of the report lands together at the end, or none does
    let mut set = OutputSet::new();
    set.dir(out_dir)?;
    let mut sum = ReportSummary::default();
    let (all, unmatched) = groups(spec, records);
    if unmatched > 0 {
        sum.notes.push(format!(
            "{unmatched} record(s) match no point of the spec and are left out"
        ));
    }
    let mut md = String::new();
    writeln!(md, "# Study `{}`\n", spec.name)?;
    if !spec.description.is_empty() {
        writeln!(md, "{}\n", spec.description)?;
    }
    let done: std::collections::HashSet<&str> = records.iter().map(|r| r.key.as_str()).collect();
    let pending = spec
        .realizations()
        .iter()
        .filter(|r| !done.contains(r.key.as_str()))
        .count();
    writeln!(
        md,
        "{} record(s), {} failed realization(s){}. Paper: Kasahara & Nakanishi, \
         \"Isostaticity and Mechanical Response of Two-Dimensional Granular Piles\".\n",
        records.len(),
        records.iter().filter(|r| r.error.is_some()).count(),
        if pending > 0 {
            format!(
                ", {pending} realization(s) of the spec not run yet (`--resume` runs them): \
                 the tables and figures are of the records there are"
            )
        } else {
            String::new()
        }
    )?;
    for t in &opts.torn {
        writeln!(
            md,
            "**Torn records file.** {t}: its realization is left out of this report \
             (`isopile study SPEC --out DIR --resume` repairs the file and runs it again).\n"
        )?;
        sum.notes.push(t.to_string());
    }

    // ---- Table 1, Figs. 2-4: the structure ensembles (all of their
    // groups, for what failed; those with counted piles, for the tables)
    let structure_all: Vec<&Group> = all
        .iter()
        .filter(|g| is_structure(g.ensemble, spec))
        .collect();
    let structure: Vec<&Group> = structure_all
        .iter()
        .copied()
        .filter(|g| g.points.iter().any(|p| !p.z().is_empty()))
        .collect();
    let mut o = Out {
        dir: out_dir,
        set,
        sum,
        md,
        figs: String::new(),
        fig5: FrictionalPanel::NotKept,
    };
    let rows = table1(&mut o, &structure, &structure_all, opts)?;
    fig2_fig3(&mut o, &structure, &rows)?;
    fig4(&mut o, &all, &structure)?;
    let series = response_series(&all);
    let response_groups = series_groups(&series);
    // the groups the spec pushes, whether or not their records hold data
    let pushed: Vec<&Group> = all.iter().filter(|g| pushes(g.ensemble)).collect();
    fig6(&mut o, &series, &response_groups, &pushed)?;
    fig5(&mut o, results_dir, &all)?;
    map_figures(&mut o, &series, &response_groups, &all)?;
    let Out {
        mut set,
        mut sum,
        mut md,
        figs,
        fig5,
        ..
    } = o;
    response_z(&mut md, &series, &pushed)?;
    differences::differences(
        &mut md,
        &structure,
        &structure_all,
        &series,
        &pushed,
        &fig5,
        opts,
    )?;
    writeln!(md, "## Figures\n\n{figs}")?;
    if !sum.not_measured.is_empty() {
        writeln!(md, "## Not drawn\n")?;
        for n in &sum.not_measured {
            writeln!(md, "- {n}")?;
        }
        writeln!(md)?;
    }
    if !sum.notes.is_empty() {
        writeln!(md, "## Notes\n")?;
        for n in &sum.notes {
            writeln!(md, "- {n}")?;
        }
        writeln!(md)?;
    }
    realizations(&mut md, &all, &series)?;
    let costs = match &opts.costs {
        Some(c) => c.clone(),
        // no costs file is no costs; a damaged one is an error
        None => load_costs(results_dir)?,
    };
    cost(&mut md, &costs)?;
    set.file(&out_dir.join("report.md"), |w| {
        w.write_all(md.as_bytes())?;
        Ok(())
    })?;
    sum.files.push("report.md".into());
    set.commit()?;
    Ok(sum)
}

/// N/L of the response ensembles, as the sum rule's value of the all-site
/// mean $D_y$ (one value, or each ensemble's).
fn sum_rule(series: &[ResponseSeries]) -> String {
    let mut v: Vec<String> = Vec::new();
    for s in series {
        let e = s.group.ensemble;
        let t = format!("{}", e.n as Real / e.width as Real);
        if !v.contains(&t) {
            v.push(t);
        }
    }
    v.join(" or ")
}

fn dedup<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for s in it {
        if !v.contains(&s) {
            v.push(s);
        }
    }
    v
}

/// What a figure page states about its data: per ensemble among `groups`,
/// N, L, the seeds per point (as specified, and the piles the records
/// hold, for a study still running) and, for one that pushes, the sites;
/// then how many realizations failed and are left out, if any did.
fn sizes(groups: &[&Group]) -> String {
    let mut seen: Vec<&EnsembleSpec> = Vec::new();
    for g in groups {
        if !seen.iter().any(|e| std::ptr::eq(*e, g.ensemble)) {
            seen.push(g.ensemble);
        }
    }
    let text = seen
        .iter()
        .map(|e| {
            let piles: Vec<usize> = groups
                .iter()
                .filter(|g| std::ptr::eq(g.ensemble, *e))
                .flat_map(|g| g.points.iter().map(|p| p.ok().count()))
                .collect();
            let (lo, hi) = (
                piles.iter().copied().min().unwrap_or(0),
                piles.iter().copied().max().unwrap_or(0),
            );
            let have = if lo == hi {
                format!("{lo}")
            } else {
                format!("{lo}-{hi}")
            };
            let sites = match (pushes(e), e.sites) {
                (false, _) => String::new(),
                (true, SiteSpec::All) => {
                    format!(", every floor disk pushed in turn ({} sites per pile)", e.width)
                }
                (true, SiteSpec::Center) => ", the centre floor disk pushed".into(),
            };
            format!(
                "{}: N = {}, L = {}, {} seed(s) per point ({have} settled pile(s) per point in these records){sites}",
                e.name, e.n, e.width, e.seeds
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let responses = groups.iter().any(|g| pushes(g.ensemble));
    match Failures::of(groups.iter().copied()).left_out(responses) {
        Some(l) => format!("{text}. {l}"),
        None => text,
    }
}

/// Whether an ensemble pushes its piles (measures $D_y$ or maps).
fn pushes(e: &EnsembleSpec) -> bool {
    e.measure.contains(&Measure::DY) || e.measure.contains(&Measure::Maps)
}

/// A figure the spec measures whose data the records do not hold: listed
/// as not drawn, and in the figure index where it would be, with why
/// ("k of n realization(s) failed (first error: ...)").
fn no_data(o: &mut Out, names: &str, label: &str, groups: &[&Group]) -> Result<()> {
    let why = Failures::of(groups.iter().copied()).no_data();
    o.sum.not_measured.push(format!("{label}: no data: {why}"));
    writeln!(
        o.figs,
        "### {names}\n\n{label}: no data in this study: {why}.\n"
    )?;
    Ok(())
}

/// Table 1 (and its z' twin) with the per-row comparison and the
/// isostatic reference; the rows, for Fig. 3. `structure` are the groups
/// with counted piles, `structure_all` every group of the structure
/// ensembles (for what failed).
fn table1(
    o: &mut Out,
    structure: &[&Group],
    structure_all: &[&Group],
    opts: &ReportOptions,
) -> Result<Vec<table::Row>> {
    writeln!(o.md, "## Table 1\n")?;
    let rows = table::rows(structure, opts.bootstrap_replicates, opts.seed);
    if rows.is_empty() {
        if structure_all.is_empty() {
            o.sum.not_measured.push(
                "Table 1, Figs. 2 and 3: not measured by this spec (no ensemble counts z)".into(),
            );
            writeln!(o.md, "Not measured by this spec (no ensemble counts z).\n")?;
        } else {
            // the spec counts z: the records hold none
            let why = Failures::of(structure_all.iter().copied()).no_data();
            writeln!(o.md, "No data in this study: {why}.\n")?;
            o.sum.not_measured.push(format!("Table 1: no data: {why}"));
            no_data(o, "fig2, fig3", "Figs. 2 and 3", structure_all)?;
        }
        return Ok(rows);
    }
    // what every table of the structure piles leaves out
    let left = Failures::of(structure_all.iter().copied()).left_out(false);
    let note = left
        .as_ref()
        .map(|l| format!("{l}.\n\n"))
        .unwrap_or_default();
    let t = table::markdown(&rows, opts.bootstrap_replicates);
    o.sum
        .files
        .push(table::csv(&rows).stage(&mut o.set, o.dir, "table1.csv")?);
    o.set.file(&o.dir.join("table1.md"), |w| {
        w.write_all(format!("# Table 1: z - z_inf = A k_n^-alpha\n\n{t}").as_bytes())?;
        if !note.is_empty() {
            w.write_all(format!("\n{note}").trim_end().as_bytes())?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })?;
    o.sum.files.push("table1.md".into());
    writeln!(
        o.md,
        "{t}\n{note}[table1.csv](table1.csv), [table1.md](table1.md)\n"
    )?;
    writeln!(o.md, "### Table 1 against the paper\n")?;
    for r in &rows {
        if !r.note.is_empty() {
            o.sum.notes.push(format!(
                "Table 1, {} {}: {}",
                r.ensemble, r.procedure, r.note
            ));
        }
        let (Some(f), Some(b), Some(p)) = (r.fit, r.bootstrap, r.paper) else {
            continue;
        };
        let sig = |d: Real, s: Real| {
            if s > 1e-6 {
                format!(", {:.1} σ", d.abs() / s)
            } else {
                String::new()
            }
        };
        writeln!(
            o.md,
            "- {} ({}): z_inf {:.3} vs {:.2} ({:+.3}, {:+.1} %{}); alpha {:.3} vs {:.2} ({:+.3}{})",
            r.procedure,
            r.ensemble,
            f.z_inf,
            p.0,
            f.z_inf - p.0,
            100.0 * (f.z_inf - p.0) / p.0,
            sig(f.z_inf - p.0, b.z_inf_sd),
            f.alpha,
            p.1,
            f.alpha - p.1,
            sig(f.alpha - p.1, b.alpha_sd),
        )?;
    }
    writeln!(o.md)?;
    write_isostatic_reference(&mut o.md, structure, &rows, &note)?;
    let rows_p = table::rows_of(
        structure,
        Coordination::ZPrime,
        opts.bootstrap_replicates,
        opts.seed,
    );
    let tp = table::markdown(&rows_p, opts.bootstrap_replicates);
    o.sum
        .files
        .push(table::csv(&rows_p).stage(&mut o.set, o.dir, "table1_zprime.csv")?);
    o.set.file(&o.dir.join("table1_zprime.md"), |w| {
        w.write_all(
            format!("# Table 1 with z' = 2 (N_mm + N_mf) / N: z' - z'_inf = A k_n^-alpha\n\n{tp}")
                .as_bytes(),
        )?;
        if !note.is_empty() {
            w.write_all(format!("\n{note}").trim_end().as_bytes())?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })?;
    o.sum.files.push("table1_zprime.md".into());
    writeln!(
        o.md,
        "### Table 1 with z' = 2 (N_mm + N_mf) / N\n\n\
         The same fit for z', which counts a floor contact twice (as a constraint on one \
         disk), so that an isostatic pile has z' = 4 (frictionless) or 3 (frictional) \
         whatever its floor; the z_inf column is z'_inf here. The paper's values are \
         repeated for reference; which count the paper used is not stated.\n\n{tp}\n{note}\
         [table1_zprime.csv](table1_zprime.csv), [table1_zprime.md](table1_zprime.md)\n"
    )?;
    Ok(rows)
}

/// Figs. 2 and 3, one pair per structure ensemble.
fn fig2_fig3(o: &mut Out, structure: &[&Group], rows: &[table::Row]) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let ensembles: Vec<&str> = dedup(structure.iter().map(|g| g.ensemble.name.as_str()));
    for e in &ensembles {
        let suffix = if ensembles.len() > 1 {
            format!("_{e}")
        } else {
            String::new()
        };
        let gs: Vec<&Group> = structure
            .iter()
            .copied()
            .filter(|g| g.ensemble.name == *e)
            .collect();
        let (fig, csv) = figures::fig2(&gs);
        let name = format!("fig2{suffix}");
        figure(
            o,
            &name,
            &fig,
            &csv,
            &format!(
                "Fig. 2 ({e}): mean z against k_n, frictionless (a) and frictional (b); \
             marks + Newtonian lattice, × Newtonian random, * viscous lattice, □ viscous random; \
             error bars one standard error over seeds. {}",
                sizes(&gs)
            ),
        )?;
        let rs: Vec<&table::Row> = rows
            .iter()
            .filter(|r| r.ensemble == *e && r.fit.is_some())
            .collect();
        if rs.is_empty() {
            o.sum.not_measured.push(format!(
                "Fig. 3 ({e}): no procedure has a fit (3 k_n values needed)"
            ));
        } else {
            let (fig, csv) = figures::fig3(&rs);
            let name = format!("fig3{suffix}");
            figure(
                o,
                &name,
                &fig,
                &csv,
                &format!(
                    "Fig. 3 ({e}): z − z_inf against k_n in log-log with each procedure's fitted \
                 z_inf, and the fit A k_n^−alpha as a line (points with z ≤ z_inf are only in the CSV). {}",
                    sizes(&gs)
                ),
            )?;
        }
    }
    Ok(())
}

/// Fig. 4: the zeta histograms of the frictional structure piles (of any
/// ensemble that has them, if no structure ensemble does).
fn fig4(o: &mut Out, all: &[Group], structure: &[&Group]) -> Result<()> {
    let zeta_groups: Vec<&Group> = {
        let has = |g: &&Group| g.points.iter().any(|p| p.ok().any(|r| r.zeta.is_some()));
        let s: Vec<&Group> = structure.iter().copied().filter(has).collect();
        if s.is_empty() {
            all.iter().filter(has).collect()
        } else {
            s
        }
    };
    let (fig, csv) = figures::fig4(&zeta_groups);
    let measured: Vec<&Group> = all
        .iter()
        .filter(|g| g.frictional() && g.ensemble.measure.contains(&Measure::Zeta))
        .collect();
    if fig.panels.is_empty() && !measured.is_empty() {
        no_data(o, "fig4", "Fig. 4", &measured)?;
    } else if fig.panels.is_empty() {
        o.sum.not_measured.push(
            "Fig. 4: not measured by this spec (no zeta histograms of frictional piles)".into(),
        );
    } else {
        figure(
            o,
            "fig4",
            &fig,
            &csv,
            &format!(
                "Fig. 4: distribution of zeta = |f_t|/f_n at the largest k_n with zeta data, per frictional \
             procedure: fraction of contacts per bin (4 per decade), averaged over piles; \
             + viscous random, □ Newtonian random (the paper's pair), * viscous lattice, × Newtonian lattice. {}",
                sizes(&zeta_groups)
            ),
        )?;
    }

    Ok(())
}

/// Fig. 6: $D_y$ against $k_n$ and $z$, all sites and the centre site.
/// `pushed`: the groups the spec pushes.
fn fig6(
    o: &mut Out,
    series: &[ResponseSeries],
    response_groups: &[&Group],
    pushed: &[&Group],
) -> Result<()> {
    let (fig, csv) = figures::fig6(&series.iter().collect::<Vec<_>>());
    if series
        .iter()
        .all(|s| s.points.iter().all(|p| p.d_y().is_empty()))
    {
        if pushed.is_empty() {
            o.sum
                .not_measured
                .push("Fig. 6: not measured by this spec (no responses)".into());
        } else {
            no_data(o, "fig6", "Fig. 6", pushed)?;
        }
    } else {
        figure(
            o,
            "fig6",
            &fig,
            &csv,
            &format!(
                "Fig. 6: D_y against k_n (a) and against the piles' mean z (b): ⊙ frictionless piles, \
             ■ frictional piles, □ frictional response of frictionless piles, each the mean over the push \
             sites of a pile, then over piles; the open marks beside them (○, △, ×, +; set 15 % to the \
             right in k_n and 0.01 in z) are the centre site alone, the one the paper pushes, averaged \
             over piles; error bars one standard error over piles. Sum rule: pushing every floor disk at \
             once lifts the whole pile rigidly, so the sum over sites of d_iy is 1 for every disk and the \
             all-site mean D_y is exactly N/L = {} whenever no disk moves down (and above N/L otherwise); \
             the frictional response of frictionless piles sits there, so only the centre site tells its \
             k_n dependence. {}",
                sum_rule(series),
                sizes(response_groups)
            ),
        )?;
    }
    Ok(())
}

/// Figs. 7-10: the maps of the response series that have them.
fn map_figures(
    o: &mut Out,
    series: &[ResponseSeries],
    response_groups: &[&Group],
    all: &[Group],
) -> Result<()> {
    let sm = maps::series_maps(series);
    // the groups the spec maps (of one friction, or both)
    let mapped = |friction: Option<bool>| -> Vec<&Group> {
        all.iter()
            .filter(|g| g.ensemble.measure.contains(&Measure::Maps))
            .filter(|g| friction.is_none_or(|f| g.frictional() == f))
            .collect()
    };
    if sm.is_empty() && !mapped(None).is_empty() {
        no_data(
            o,
            "fig7, fig8, fig9, fig10",
            "Figs. 7, 8, 9, 10",
            &mapped(None),
        )?;
    } else if sm.is_empty() {
        o.sum
            .not_measured
            .push("Figs. 7, 8, 9, 10: not measured by this spec (no maps)".into());
    } else {
        let every: Vec<&maps::SeriesMaps> = sm.iter().collect();
        let fig = maps::fig7(&every);
        let csv = maps::maps_csv(&every, maps::Fields::DyHat);
        figure(
            o,
            "fig7",
            &fig,
            &csv,
            &format!(
                "Fig. 7: hat d_y(r) averaged over piles (and push sites), x relative to the push site, \
             y from the floor, σ0 bins; one log colour scale (3 decades) for the whole figure; \
             white bins hold no disk. {}",
                sizes(response_groups)
            ),
        )?;
        let native = |frictional: bool| -> Vec<&maps::SeriesMaps> {
            sm.iter()
                .filter(|s| s.series.native() && s.series.group.frictional() == frictional)
                .collect()
        };
        for (name, frictional, what) in [
            ("fig8", false, "frictionless"),
            ("fig9", true, "frictional"),
        ] {
            let s = native(frictional);
            if s.is_empty() && !mapped(Some(frictional)).is_empty() {
                no_data(
                    o,
                    name,
                    &format!("Fig. {}", &name[3..]),
                    &mapped(Some(frictional)),
                )?;
                continue;
            }
            if s.is_empty() {
                o.sum.not_measured.push(format!(
                    "Fig. {}: not measured by this spec (no maps of {what} piles)",
                    &name[3..]
                ));
                continue;
            }
            let fig = maps::fig_delta(&s);
            let csv = maps::maps_csv(&s, maps::Fields::Delta);
            figure(
                o,
                name,
                &fig,
                &csv,
                &format!(
                    "Fig. {}: Delta(r) in {what} piles as two heat maps per k_n, Delta_x (upper row) and \
                 Delta_y (lower row), on diverging signed-log colour scales (red positive, blue negative, \
                 3 decades). {}",
                    &name[3..],
                    sizes(response_groups)
                ),
            )?;
        }
        let s: Vec<&maps::SeriesMaps> = sm.iter().filter(|s| s.series.native()).collect();
        if s.is_empty() && !mapped(None).is_empty() {
            no_data(o, "fig10", "Fig. 10", &mapped(None))?;
        } else if s.is_empty() {
            o.sum
                .not_measured
                .push("Fig. 10: not measured by this spec (no native maps)".into());
        } else {
            let fig = maps::fig10(&s);
            let csv = maps::maps_csv(&s, maps::Fields::DeltaY);
            figure(
                o,
                "fig10",
                &fig,
                &csv,
                &format!(
                    "Fig. 10: contour lines of Delta_y at {:?} (marching squares on the bin centres, \
                 wrapped across the periodic boundary), frictionless (upper) and frictional (lower) piles; \
                 grey: bins that hold disks. {}",
                    maps::CONTOUR_LEVELS,
                    sizes(response_groups)
                ),
            )?;
        }
    }
    Ok(())
}

/// The groups of the response series, each once, in order.
fn series_groups<'g, 'a>(series: &[ResponseSeries<'g, 'a>]) -> Vec<&'g Group<'a>> {
    let mut v: Vec<&Group> = Vec::new();
    for s in series {
        if !v.iter().any(|g| std::ptr::eq(*g, s.group)) {
            v.push(s.group);
        }
    }
    v
}

/// Where the report goes while it is written: the directory, the set of
/// its files (staged, landing together), the summary, `report.md` and its
/// figure index.
struct Out<'p> {
    dir: &'p Path,
    set: OutputSet,
    sum: ReportSummary,
    md: String,
    figs: String,
    /// What Fig. 5 drew of a frictional pile (for "Differences").
    fig5: FrictionalPanel,
}

/// Stage a figure (PNG, SVG, drawn as [`crate::draw::save_figure`] draws
/// them) and its CSV, and index them.
fn figure(o: &mut Out, name: &str, fig: &impl Figure, csv: &Csv, caption: &str) -> Result<()> {
    let png = render_png(fig)?;
    let file = format!("{name}.png");
    o.set.file(&o.dir.join(&file), |w| Ok(w.write_all(&png)?))?;
    o.sum.files.push(file);
    let svg = render_svg(fig)?;
    let file = format!("{name}.svg");
    o.set
        .file(&o.dir.join(&file), |w| Ok(w.write_all(svg.as_bytes())?))?;
    o.sum.files.push(file);
    o.sum
        .files
        .push(csv.stage(&mut o.set, o.dir, &format!("{name}.csv"))?);
    writeln!(
        o.figs,
        "### {name}\n\n![{name}]({name}.png)\n\n{caption}. [PNG]({name}.png) · [SVG]({name}.svg) · [CSV]({name}.csv)\n"
    )?;
    Ok(())
}

/// Fig. 5 from the kept piles: per friction, the native series of a
/// keeping ensemble (Newtonian random first), its largest $k_n$ with a
/// pile file, lowest seed.
fn fig5(o: &mut Out, results: &Path, all: &[Group]) -> Result<()> {
    let mut panels = Vec::new();
    let mut which = Vec::new();
    let mut csv = arrows::csv();
    let mut no_data = Vec::new();
    for friction in [Friction::Frictionless, Friction::Frictional] {
        let mut gs: Vec<&Group> = all
            .iter()
            .filter(|g| {
                g.ensemble.save_piles != SavePiles::None && g.procedure.friction == friction
            })
            .collect();
        gs.sort_by_key(|g| g.preparation() != "newtonian-random");
        let found = gs.iter().find_map(|g| {
            g.points.iter().rev().find_map(|p| {
                p.ok().find_map(|r| {
                    let path = piles_dir(results).join(pile_file_name(&r.key));
                    path.is_file().then_some((g, p.k_n, r, path))
                })
            })
        });
        let what = match friction {
            Friction::Frictionless => "frictionless",
            Friction::Frictional => "frictional",
        };
        let frictional = friction == Friction::Frictional;
        let Some((g, k_n, r, path)) = found else {
            let f = Failures::of(gs.iter().copied());
            let why = if !gs.is_empty() && (f.failed > 0 || f.records < f.expected) {
                // the spec keeps such piles: none was settled (yet)
                let why = f.no_data();
                o.sum
                    .not_measured
                    .push(format!("Fig. 5 ({what}): no data: {why}"));
                no_data.push(format!("{what}: {why}"));
                why
            } else {
                o.sum
                    .not_measured
                    .push(format!("Fig. 5 ({what}): no kept {what} pile (save_piles)"));
                format!(
                    "no kept {what} pile file in {}",
                    piles_dir(results).display()
                )
            };
            if frictional && !gs.is_empty() {
                o.fig5 = FrictionalPanel::Missing(why);
            }
            continue;
        };
        let title = format!(
            "{} pile ({}), k_n = {}, seed {}, z = {}",
            what,
            g.preparation(),
            figures::k_label(k_n),
            r.seed,
            r.count
                .as_ref()
                .map(|c| format!("{:.2}", c.z))
                .unwrap_or("?".into())
        );
        which.push(format!(
            "{what}: N = {}, L = {}, seed {}",
            g.ensemble.n, g.ensemble.width, r.seed
        ));
        match arrows::ArrowPanel::from_file(&path, title) {
            Ok((p, solved)) => {
                if solved {
                    o.sum.notes.push(format!(
                        "Fig. 5 ({what}): no field recorded beside {} (results made before the \
                         study kept it), solved again from the pile file",
                        path.file_name().unwrap_or_default().to_string_lossy()
                    ));
                }
                p.csv_rows(what, &mut csv);
                if frictional {
                    o.fig5 = match Drift::of(&p) {
                        Some(d) => FrictionalPanel::Drawn(d),
                        None => FrictionalPanel::Missing("its pile has no mobile disk".into()),
                    };
                }
                panels.push(p);
            }
            Err(e) => {
                let why = crate::study::chain(&e);
                if frictional {
                    o.fig5 = FrictionalPanel::Missing(why.clone());
                }
                o.sum.notes.push(format!("Fig. 5 ({what}): {why}"));
            }
        }
    }
    if !panels.is_empty() {
        let fig = arrows::ArrowFigure { panels };
        figure(
            o,
            "fig5",
            &fig,
            &csv,
            &format!(
                "Fig. 5: response of one kept pile per friction (largest k_n kept) to the push of the centre \
             floor disk (or the nearest one a mobile disk touches; red circle and arrow); fixed-length \
             arrows along d_i, red |d_i| ≥ 1, green 0.5-1, black 0.1-0.5; disks below 0.1 unmarked. \
             One site of one pile each ({})",
                which.join("; ")
            ),
        )?;
    } else if !no_data.is_empty() {
        writeln!(
            o.figs,
            "### fig5\n\nFig. 5: no data in this study: {}.\n",
            no_data.join("; ")
        )?;
    }
    Ok(())
}

/// The response piles' $z$ against the paper's (Sec. 4: Newtonian random,
/// $z = 4.86$ and 3.98 frictionless, 3.75 and 3.12 frictional at
/// $k_n = 10^3$ and $10^6$).
/// `pushed`: the groups the spec pushes (their failures are stated).
fn response_z(md: &mut String, series: &[ResponseSeries], pushed: &[&Group]) -> Result<()> {
    let paper = [
        ("newtonian-random-frictionless", 1e3, 4.86),
        ("newtonian-random-frictionless", 1e6, 3.98),
        ("newtonian-random-frictional", 1e3, 3.75),
        ("newtonian-random-frictional", 1e6, 3.12),
    ];
    let mut lines = Vec::new();
    for s in series.iter().filter(|s| s.native()) {
        for p in &s.points {
            if p.z.is_empty() {
                continue;
            }
            let e = s.group.ensemble;
            let cmp = paper
                .iter()
                .find(|(n, k, _)| *n == s.group.name && same_k_n(*k, p.k_n))
                .map(|(_, _, z)| {
                    format!(
                        "{z:.2} | {:+.3} ({:+.1} %)",
                        mean(&p.z) - z,
                        100.0 * (mean(&p.z) - z) / z
                    )
                })
                .unwrap_or_else(|| "— | —".into());
            lines.push(format!(
                "| {} | {} | {} | {}/{} | {} | {:.3} ± {:.3} | {cmp} |",
                e.name,
                s.group.name,
                figures::k_label(p.k_n),
                e.n,
                e.width,
                p.z.len(),
                mean(&p.z),
                standard_error(&p.z)
            ));
        }
    }
    let counted: Vec<&Group> = pushed
        .iter()
        .copied()
        .filter(|g| g.ensemble.measure.contains(&Measure::Count))
        .collect();
    let f = Failures::of(counted.iter().copied());
    if lines.is_empty() {
        if !counted.is_empty() {
            writeln!(
                md,
                "## z of the response piles\n\nNo data in this study: {}.\n",
                f.no_data()
            )?;
        }
        return Ok(());
    }
    writeln!(
        md,
        "## z of the response piles\n\nThe paper's response piles are N = 1200, L = 60, Newtonian from a \
         random start; it gives z at k_n = 1e3 and 1e6 only.\n\n\
         | ensemble | procedure | k_n | N/L | piles | z | paper | diff |\n|---|---|---|---|---|---|---|---|"
    )?;
    for l in lines {
        writeln!(md, "{l}")?;
    }
    writeln!(md)?;
    if let Some(l) = f.left_out(false) {
        writeln!(md, "{l}.\n")?;
    }
    Ok(())
}

/// Realization counts and failures per grid point.
fn realizations(md: &mut String, all: &[Group], series: &[ResponseSeries]) -> Result<()> {
    writeln!(
        md,
        "## Realizations\n\n| ensemble | procedure | k_n | seeds | records | failed | failed responses | first error |\n\
         |---|---|---|---|---|---|---|---|"
    )?;
    for g in all {
        for (i, p) in g.points.iter().enumerate() {
            let failed_resp: usize = series
                .iter()
                .filter(|s| std::ptr::eq(s.group, g))
                .map(|s| s.points[i].failed)
                .sum();
            let first = p
                .records
                .iter()
                .filter_map(|r| r.error.clone())
                .chain(
                    p.ok()
                        .flat_map(|r| r.responses.iter().filter_map(|x| x.error.clone())),
                )
                .next()
                .unwrap_or_default();
            let first: String = first.chars().take(120).collect();
            writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                g.ensemble.name,
                g.name,
                figures::k_label(p.k_n),
                g.ensemble.seeds,
                p.records.len(),
                p.failed(),
                failed_resp,
                first.replace('|', "/")
            )?;
        }
    }
    writeln!(md)?;
    Ok(())
}

/// Total wall time from the cost records.
fn cost(md: &mut String, costs: &[CostRecord]) -> Result<()> {
    writeln!(md, "## Cost\n")?;
    if costs.is_empty() {
        writeln!(md, "No cost records (costs.jsonl) were found.")?;
        return Ok(());
    }
    let (s, c, r) = costs.iter().fold((0.0, 0.0, 0.0), |a, x| {
        (
            a.0 + x.settle_seconds,
            a.1 + x.count_seconds,
            a.2 + x.response_seconds,
        )
    });
    let threads = costs.iter().map(|c| c.threads).max().unwrap_or(1);
    let cpu: Vec<Real> = costs.iter().filter_map(|c| c.cpu_seconds).collect();
    writeln!(
        md,
        "{} realization(s), summed over realizations: {:.1} s settling, {:.1} s counting, \
         {:.1} s responses, {:.1} s wall time in all (rayon threads: {threads}; realizations \
         run in parallel, so the study took less).",
        costs.len(),
        s,
        c,
        r,
        s + c + r
    )?;
    if !cpu.is_empty() {
        writeln!(
            md,
            "Thread CPU time of {} realization(s): {:.1} s (does not grow when other jobs share the machine).",
            cpu.len(),
            cpu.iter().sum::<Real>()
        )?;
    }
    Ok(())
}

/// How far below the isostatic $z$ a fitted $z_\infty$ may fall before the
/// report calls the fit unphysical.
const HYPOSTATIC_MARGIN: Real = 0.05;

/// The isostatic $z$ of each structure group: with $N_{mf}$ floor contacts
/// among $N$ disks, $N_{con} = N_{dof}$ means $z = 4 - N_{mf}/N$
/// (frictionless) or $3 - N_{mf}/N$ (frictional), below the bulk values 4
/// and 3 by the floor's share, taken at the group's largest $k_n$.
fn write_isostatic_reference(
    md: &mut String,
    groups: &[&Group],
    rows: &[table::Row],
    left_out: &str,
) -> Result<()> {
    writeln!(
        md,
        "### Isostatic reference\n\n\
         A floor contact is one constraint on one disk, so an isostatic pile with N_mf floor \
         contacts has z = 4 - N_mf/N (frictionless) or 3 - N_mf/N (frictional), not 4 or 3. \
         The floor's share N_mf/N at the largest k_n, and the fitted z_inf against that value:\n\n\
         | ensemble | procedure | N_mf/N | isostatic z | fitted z_inf | z_inf - isostatic | note |\n\
         |---|---|---|---|---|---|---|"
    )?;
    for (g, r) in groups.iter().zip(rows) {
        let Some(share) = g.points.last().and_then(|p| p.floor_share()) else {
            continue;
        };
        let iso = if g.frictional() { 3.0 } else { 4.0 } - share;
        let (fit, diff, note) = match r.fit {
            Some(f) => (
                format!("{:.3}", f.z_inf),
                format!("{:+.3}", f.z_inf - iso),
                if f.z_inf < iso - HYPOSTATIC_MARGIN {
                    "below isostatic: a rigid pile has at least as many constraints as degrees \
                     of freedom, so the power law does not describe these points (z levels off \
                     or too few k_n)"
                } else {
                    ""
                },
            ),
            None => ("—".into(), "—".into(), ""),
        };
        writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {} | {} | {} |",
            g.ensemble.name, g.name, share, iso, fit, diff, note
        )?;
    }
    writeln!(md)?;
    md.push_str(left_out);
    Ok(())
}
