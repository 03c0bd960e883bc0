//! Table 1: $z_\infty$ and $\alpha$ of $z - z_\infty = A k_n^{-\alpha}$
//! per procedure, with bootstrap errors, beside the paper's values.

use super::data::{Coordination, Group};
use super::fit::{Bootstrap, PowerLawFit, Sample, bootstrap_fit, fit_samples, weights};
use super::io::{Csv, num};
use crate::math::Real;

/// The paper's Table 1: $(z_\infty, \alpha)$ of a procedure name
/// `dynamics-init-friction`.
pub fn paper_table1(procedure: &str) -> Option<(Real, Real)> {
    Some(match procedure {
        "newtonian-lattice-frictionless" => (3.97, 0.68),
        "newtonian-lattice-frictional" => (3.15, 0.49),
        "newtonian-random-frictionless" => (3.98, 0.65),
        "newtonian-random-frictional" => (3.09, 0.47),
        "viscous-lattice-frictionless" => (3.97, 0.63),
        "viscous-lattice-frictional" => (3.06, 0.60),
        "viscous-random-frictionless" => (3.97, 0.64),
        "viscous-random-frictional" => (3.04, 0.46),
        _ => return None,
    })
}

/// One row of Table 1.
#[derive(Clone, Debug)]
pub struct Row {
    /// Ensemble name.
    pub ensemble: String,
    /// Procedure name.
    pub procedure: String,
    /// Frictional piles.
    pub frictional: bool,
    /// Per-$k_n$ values of $z$ (points without counted piles left out).
    pub samples: Vec<Sample>,
    /// Failed realizations over all $k_n$.
    pub failed: usize,
    /// The fit of the means, if there are at least three $k_n$.
    pub fit: Option<PowerLawFit>,
    /// Its bootstrap over seeds.
    pub bootstrap: Option<Bootstrap>,
    /// Whether the fit is weighted by the standard errors.
    pub weighted: bool,
    /// The paper's $(z_\infty, \alpha)$.
    pub paper: Option<(Real, Real)>,
    /// Why there is no fit, or what is wrong with it.
    pub note: String,
}

/// Fit every group; `replicates` bootstrap replicates, the generator of
/// row r seeded with `seed + r`.
pub fn rows(groups: &[&Group], replicates: usize, seed: u64) -> Vec<Row> {
    rows_of(groups, Coordination::Z, replicates, seed)
}

/// [`rows`] for $z$ or $z'$.
pub fn rows_of(groups: &[&Group], which: Coordination, replicates: usize, seed: u64) -> Vec<Row> {
    groups
        .iter()
        .enumerate()
        .map(|(r, g)| {
            let samples: Vec<Sample> = g
                .points
                .iter()
                .map(|p| Sample {
                    k_n: p.k_n,
                    values: p.coordination(which),
                })
                .filter(|s| !s.values.is_empty())
                .collect();
            let failed = g.points.iter().map(|p| p.failed()).sum();
            let (_, weighted) = weights(&samples);
            let fit = fit_samples(&samples);
            let bootstrap = fit.map(|_| bootstrap_fit(&samples, replicates, seed + r as u64));
            let mut notes = Vec::new();
            match &fit {
                None if samples.len() < 3 => notes.push(format!(
                    "no fit: {} k_n value(s) with counted piles, 3 needed",
                    samples.len()
                )),
                None => notes.push("no fit: the least-squares problem is degenerate".into()),
                Some(f) if f.at_bound => notes.push(format!(
                    "alpha at the search bound ({:.2}): not determined",
                    f.alpha
                )),
                Some(_) => {}
            }
            if let Some(b) = &bootstrap {
                if b.failed + b.at_bound > 0 {
                    notes.push(format!(
                        "{} of {} bootstrap fits failed or hit the alpha bound",
                        b.failed + b.at_bound,
                        b.replicates
                    ));
                }
            }
            if fit.is_some() && !weighted {
                notes.push("unweighted (one seed per k_n)".into());
            }
            if failed > 0 {
                notes.push(format!("{failed} failed realization(s)"));
            }
            Row {
                ensemble: g.ensemble.name.clone(),
                procedure: g.name.clone(),
                frictional: g.frictional(),
                samples,
                failed,
                fit,
                bootstrap,
                weighted,
                paper: paper_table1(&g.name),
                note: notes.join("; "),
            }
        })
        .collect()
}

fn seeds_range(row: &Row) -> String {
    let n: Vec<usize> = row.samples.iter().map(|s| s.values.len()).collect();
    match (n.iter().min(), n.iter().max()) {
        (Some(a), Some(b)) if a == b => format!("{a}"),
        (Some(a), Some(b)) => format!("{a}-{b}"),
        _ => "0".into(),
    }
}

/// Table 1 as CSV.
pub fn csv(rows: &[Row]) -> Csv {
    let mut c = Csv::new(&[
        "ensemble",
        "procedure",
        "n_k_n",
        "seeds_per_k_n",
        "failed",
        "z_inf",
        "z_inf_err",
        "alpha",
        "alpha_err",
        "a",
        "a_err",
        "chi2",
        "at_bound",
        "paper_z_inf",
        "paper_alpha",
        "diff_z_inf",
        "diff_alpha",
        "note",
    ]);
    for r in rows {
        let f = r.fit;
        let b = r.bootstrap;
        let g = |x: Option<Real>| x.map(num).unwrap_or_default();
        c.push(vec![
            r.ensemble.clone(),
            r.procedure.clone(),
            r.samples.len().to_string(),
            seeds_range(r),
            r.failed.to_string(),
            g(f.map(|f| f.z_inf)),
            g(b.map(|b| b.z_inf_sd)),
            g(f.map(|f| f.alpha)),
            g(b.map(|b| b.alpha_sd)),
            g(f.map(|f| f.a)),
            g(b.map(|b| b.a_sd)),
            g(f.map(|f| f.chi2)),
            f.map(|f| f.at_bound.to_string()).unwrap_or_default(),
            g(r.paper.map(|p| p.0)),
            g(r.paper.map(|p| p.1)),
            g(f.zip(r.paper).map(|(f, p)| f.z_inf - p.0)),
            g(f.zip(r.paper).map(|(f, p)| f.alpha - p.1)),
            r.note.clone(),
        ]);
    }
    c
}

/// Table 1 as a markdown table.
pub fn markdown(rows: &[Row], replicates: usize) -> String {
    let mut s = String::new();
    s.push_str(
        "| ensemble | procedure | k_n values | seeds | z_inf | paper | diff | alpha | paper | diff | note |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (z, za, dz, al, pa, da) = match (r.fit, r.bootstrap) {
            (Some(f), Some(b)) => (
                format!("{:.3} ± {:.3}", f.z_inf, b.z_inf_sd),
                r.paper.map(|p| format!("{:.2}", p.0)).unwrap_or_default(),
                r.paper
                    .map(|p| format!("{:+.3}", f.z_inf - p.0))
                    .unwrap_or_default(),
                format!("{:.3} ± {:.3}", f.alpha, b.alpha_sd),
                r.paper.map(|p| format!("{:.2}", p.1)).unwrap_or_default(),
                r.paper
                    .map(|p| format!("{:+.3}", f.alpha - p.1))
                    .unwrap_or_default(),
            ),
            _ => (
                "—".into(),
                r.paper.map(|p| format!("{:.2}", p.0)).unwrap_or_default(),
                String::new(),
                "—".into(),
                r.paper.map(|p| format!("{:.2}", p.1)).unwrap_or_default(),
                String::new(),
            ),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {z} | {za} | {dz} | {al} | {pa} | {da} | {} |\n",
            r.ensemble,
            r.procedure,
            r.samples.len(),
            seeds_range(r),
            r.note
        ));
    }
    s.push_str(&format!(
        "\nFit of the per-k_n mean z to z - z_inf = A k_n^-alpha, weighted by 1/se^2 \
         (se: standard error over seeds), alpha searched in [0.01, 3]; errors are the \
         standard deviations over {replicates} bootstrap replicates (seeds resampled \
         within each k_n).\n"
    ));
    s
}
