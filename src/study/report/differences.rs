//! "Differences from the paper": this study's numbers against the paper's.
//!
//! Every sentence that states a finding of the study is derived from its
//! records: its numbers are computed from them, and a conclusion ("z'
//! agrees with the paper", "our piles are looser", "the upper part moves
//! sideways") is printed only when the computed numbers say it. Where the
//! records lack the data, the paragraph says "no data for this in this
//! study" (and why, when realizations failed). Measurements made apart
//! from the study (the protocol variants of `docs/protocol-variants.md`,
//! the $|\psi_6|$ order of `docs/psi6.py`, the soft mode of a bundled pile)
//! are cited as such, and only where this study's own records show the
//! effect they explain.

use std::fmt::Write as _;

use super::arrows::ArrowPanel;
use super::data::{Coordination, Group, ResponseSeries, same_k_n};
use super::failures::Failures;
use super::fit::{mean, standard_error};
use super::{ReportOptions, figures, table};
use crate::math::Real;
use crate::study::{SiteSpec, StudyError};

type Result<T, E = StudyError> = std::result::Result<T, E>;

/// How close the mean $z'$ of a point must come to the paper's $z$ for the
/// report to say it agrees: the paper quotes two decimals, and our stiff
/// piles' means spread by this much over ensembles and sizes.
pub const AGREE: Real = 0.03;

/// The paper's $z$ of its response piles (Sec. 4; Newtonian, random start,
/// N = 1200, L = 60): procedure, $k_n$, $z$.
pub const PAPER_RESPONSE_Z: [(&str, Real, Real); 4] = [
    ("newtonian-random-frictionless", 1e3, 4.86),
    ("newtonian-random-frictionless", 1e6, 3.98),
    ("newtonian-random-frictional", 1e3, 3.75),
    ("newtonian-random-frictional", 1e6, 3.12),
];

/// What stands where a finding would be when the records lack its data.
pub const NO_DATA: &str = "no data for this in this study";

/// The smallest $|d_i|$ Fig. 5 draws an arrow for: below it a disk counts
/// as still.
const ARROW: Real = 0.1;

/// A mean horizontal displacement of the upper part, per unit push, from
/// which the report calls its motion a sideways drift: half the smallest
/// arrow.
const SIDEWAYS: Real = 0.05;

/// Mean and standard error as `m ± se` (3 decimals), or `—`.
pub fn mean_se(v: &[Real]) -> String {
    match v.len() {
        0 => "—".into(),
        1 => format!("{:.3}", v[0]),
        _ => format!("{:.3} ± {:.3}", mean(v), standard_error(v)),
    }
}

/// What Fig. 5 drew of a frictional pile, for the paragraph on its drift.
#[derive(Clone, Debug, PartialEq)]
pub enum FrictionalPanel {
    /// The spec keeps no frictional pile (`save_piles`).
    NotKept,
    /// It keeps them, but none was drawn: why.
    Missing(String),
    /// Drawn: what the upper part of the pile does.
    Drawn(Drift),
}

/// The motion of the upper part of a Fig. 5 pile (its mobile disks above
/// half the height of the highest centre), per unit push.
#[derive(Clone, Debug, PartialEq)]
pub struct Drift {
    /// Disks in the upper part.
    pub disks: usize,
    /// Of them, the ones that move by less than `ARROW` (no arrow).
    pub still: usize,
    /// 10th and 90th percentile of $|d_i|$ over them.
    pub p10: Real,
    /// See `p10`.
    pub p90: Real,
    /// Mean $d_{ix}$ over them.
    pub mean_dx: Real,
}

impl Drift {
    /// The drift of a drawn panel; `None` if it has no mobile disk.
    pub fn of(panel: &ArrowPanel) -> Option<Drift> {
        let top = panel
            .pile
            .mobile
            .iter()
            .map(|d| d.y)
            .fold(Real::NEG_INFINITY, Real::max);
        let upper: Vec<[Real; 2]> = panel
            .pile
            .mobile
            .iter()
            .zip(&panel.d)
            .filter(|(disk, _)| disk.y > 0.5 * top)
            .map(|(_, d)| *d)
            .collect();
        if upper.is_empty() {
            return None;
        }
        let mut m: Vec<Real> = upper.iter().map(|d| d[0].hypot(d[1])).collect();
        m.sort_by(Real::total_cmp);
        let n = m.len();
        Some(Drift {
            disks: n,
            still: m.iter().filter(|&&x| x < ARROW).count(),
            p10: m[n / 10],
            p90: m[(9 * n / 10).min(n - 1)],
            mean_dx: upper.iter().map(|d| d[0]).sum::<Real>() / n as Real,
        })
    }

    /// The range of Fig. 5's arrow classes (0.1, 0.5, 1) that holds 80 %
    /// of the upper part's $|d_i|$ (10th to 90th percentile): "0.1-0.5",
    /// "0.5-1", "1 or more"; `None` if a tenth of it or more is still.
    fn classes(&self) -> Option<String> {
        if self.p10 < ARROW {
            return None;
        }
        let lo = [1.0, 0.5, ARROW]
            .into_iter()
            .find(|&e| self.p10 >= e)
            .unwrap_or(ARROW);
        Some(match [0.5, 1.0].into_iter().find(|&e| self.p90 < e) {
            Some(hi) => format!("{lo}-{hi}"),
            None => format!("{lo} or more"),
        })
    }
}

/// One row of the $k_n = 10^3$ table: a point of the paper's response
/// procedures at one of its two $k_n$.
struct KnRow {
    /// `ensemble (N = .., L = ..)`.
    piles: String,
    procedure: String,
    k_n: Real,
    z: Vec<Real>,
    z_prime: Vec<Real>,
    paper: Real,
}

impl KnRow {
    /// Mean $z'$ minus the paper's $z$.
    fn diff(&self) -> Real {
        mean(&self.z_prime) - self.paper
    }
}

/// The points of the structure groups and the native response series at
/// the paper's two $k_n$ of its response procedures, each group once.
fn kn_rows(structure: &[&Group], series: &[ResponseSeries]) -> Vec<KnRow> {
    let mut rows = Vec::new();
    let mut seen: Vec<(String, String)> = Vec::new();
    let groups = structure
        .iter()
        .copied()
        .chain(series.iter().filter(|s| s.native()).map(|s| s.group));
    for g in groups {
        let key = (g.ensemble.name.clone(), g.name.clone());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        for p in &g.points {
            let Some((_, _, paper)) = PAPER_RESPONSE_Z
                .iter()
                .find(|(n, k, _)| *n == g.name && same_k_n(*k, p.k_n))
            else {
                continue;
            };
            let z = p.z();
            if z.is_empty() {
                continue;
            }
            rows.push(KnRow {
                piles: format!(
                    "{} (N = {}, L = {})",
                    g.ensemble.name, g.ensemble.n, g.ensemble.width
                ),
                procedure: g.name.clone(),
                k_n: p.k_n,
                z,
                z_prime: p.coordination(Coordination::ZPrime),
                paper: *paper,
            });
        }
    }
    rows
}

/// What the rows of one $k_n$ say against the paper.
#[derive(Clone, Debug, PartialEq)]
enum Verdict {
    /// No row.
    NoData,
    /// Every mean $z'$ within [`AGREE`] of the paper's $z$.
    Agrees,
    /// Every one below it by more.
    Looser,
    /// Every one above it by more.
    Denser,
    /// Some of each: the range of $z'$ − paper.
    Mixed(Real, Real),
}

impl Verdict {
    fn of(rows: &[&KnRow]) -> Verdict {
        if rows.is_empty() {
            return Verdict::NoData;
        }
        let d: Vec<Real> = rows.iter().map(|r| r.diff()).collect();
        if d.iter().all(|x| x.abs() <= AGREE) {
            Verdict::Agrees
        } else if d.iter().all(|&x| x < -AGREE) {
            Verdict::Looser
        } else if d.iter().all(|&x| x > AGREE) {
            Verdict::Denser
        } else {
            let lo = d.iter().copied().fold(Real::INFINITY, Real::min);
            let hi = d.iter().copied().fold(Real::NEG_INFINITY, Real::max);
            Verdict::Mixed(lo, hi)
        }
    }

    fn text(&self) -> String {
        match self {
            Verdict::NoData => format!("there is {NO_DATA}"),
            Verdict::Agrees => "z' agrees with the paper".into(),
            Verdict::Looser => "our piles are looser".into(),
            Verdict::Denser => "our piles have more contacts than the paper's (higher z')".into(),
            Verdict::Mixed(lo, hi) => format!("z' − paper ranges from {lo:+.3} to {hi:+.3}"),
        }
    }
}

/// The rows of `rows` at $k_n$ = `k`.
fn at(rows: &[KnRow], k: Real) -> Vec<&KnRow> {
    rows.iter().filter(|r| same_k_n(r.k_n, k)).collect()
}

/// "Differences from the paper". `structure`: the structure groups with
/// counted piles; `structure_all`: every group of the structure ensembles;
/// `series`: the response series; `pushed`: every group the spec pushes;
/// `fig5`: what Fig. 5 drew of a frictional pile.
pub fn differences(
    md: &mut String,
    structure: &[&Group],
    structure_all: &[&Group],
    series: &[ResponseSeries],
    pushed: &[&Group],
    fig5: &FrictionalPanel,
    opts: &ReportOptions,
) -> Result<()> {
    writeln!(md, "## Differences from the paper\n")?;
    let kn = kn_rows(structure, series);
    let rows_z = table::rows(structure, opts.bootstrap_replicates, opts.seed);
    floor(md, structure, structure_all, &kn, &rows_z, opts)?;
    k_n_1e3(md, &kn, structure_all, pushed)?;
    let plateau = lattice(md, structure, structure_all)?;
    alpha(md, &rows_z, plateau)?;
    drift(md, fig5)?;
    fig6(md, series, pushed)
}

/// Why there is no Table 1: the spec counts nothing, or what failed.
fn why_no_table(structure_all: &[&Group]) -> String {
    if structure_all.is_empty() {
        "no ensemble counts z".into()
    } else {
        Failures::of(structure_all.iter().copied()).no_data()
    }
}

/// The floor: the paper's $z_\infty$ against our $z'_\infty$ (and
/// $z_\infty$), with the exponents; which count the paper's stiff piles
/// match, from the $k_n = 10^6$ rows.
fn floor(
    md: &mut String,
    structure: &[&Group],
    structure_all: &[&Group],
    kn: &[KnRow],
    rows_z: &[table::Row],
    opts: &ReportOptions,
) -> Result<()> {
    let stiff = at(kn, 1e6);
    let closer = stiff
        .iter()
        .filter(|r| r.diff().abs() < (mean(&r.z) - r.paper).abs())
        .count();
    let clause = if stiff.is_empty() {
        format!(
            "; which of the two the paper's stiff (k_n = 1e6) piles match: {NO_DATA} (no \
             counted k_n = 1e6 piles of its response procedures)"
        )
    } else if closer == stiff.len() {
        ", and the paper's stiff piles match z' (below)".into()
    } else if closer == 0 {
        ", but the paper's stiff piles are closer to our z than to z' (below)".into()
    } else {
        format!(
            ", and the paper's stiff piles are closer to z' than to z at {closer} of the {} \
             k_n = 1e6 points (below)",
            stiff.len()
        )
    };
    let intro = "**The floor (z against z').** PHYSICS.md's z = (2 N_mm + N_mf)/N counts a floor \
                 contact once; the paper's counting argument (zN/2 force components) counts every \
                 contact, z' = 2 (N_mm + N_mf)/N";
    if rows_z.is_empty() {
        writeln!(
            md,
            "{intro}{clause}. Table 1 in both: {NO_DATA}: {}.\n",
            why_no_table(structure_all)
        )?;
        return Ok(());
    }
    writeln!(
        md,
        "{intro}{clause}. Table 1 is fitted in both; the paper's z_inf against our z'_inf:\n"
    )?;
    let rows_p = table::rows_of(
        structure,
        Coordination::ZPrime,
        opts.bootstrap_replicates,
        opts.seed,
    );
    writeln!(
        md,
        "| procedure | z_inf (z) | z'_inf (z') | paper z_inf | z'_inf − paper | alpha (z) | alpha (z') | paper alpha |\n\
         |---|---|---|---|---|---|---|---|"
    )?;
    for (rz, rp) in rows_z.iter().zip(&rows_p) {
        let f = |r: &table::Row, z: bool| match (r.fit, r.bootstrap) {
            (Some(f), Some(b)) if z => format!("{:.3} ± {:.3}", f.z_inf, b.z_inf_sd),
            (Some(f), Some(b)) => format!("{:.3} ± {:.3}", f.alpha, b.alpha_sd),
            (Some(f), None) if z => format!("{:.3}", f.z_inf),
            (Some(f), None) => format!("{:.3}", f.alpha),
            _ => "—".into(),
        };
        let (pz, pa) = rp
            .paper
            .map(|p| (format!("{:.2}", p.0), format!("{:.2}", p.1)))
            .unwrap_or(("—".into(), "—".into()));
        let diff = match (rp.fit, rp.paper) {
            (Some(f), Some(p)) => format!("{:+.3}", f.z_inf - p.0),
            _ => "—".into(),
        };
        writeln!(
            md,
            "| {} | {} | {} | {pz} | {diff} | {} | {} | {pa} |",
            rz.procedure,
            f(rz, true),
            f(rp, true),
            f(rz, false),
            f(rp, false)
        )?;
    }
    writeln!(md)?;
    left_out(md, structure_all, false)
}

/// The sentence of [`Failures::left_out`] under a table, if anything
/// failed.
fn left_out(md: &mut String, groups: &[&Group], responses: bool) -> Result<()> {
    if let Some(l) = Failures::of(groups.iter().copied()).left_out(responses) {
        writeln!(md, "{l}.\n")?;
    }
    Ok(())
}

/// $k_n = 10^3$: the paper's $z$ of its response piles against ours, what
/// the rows say at $10^3$ and $10^6$, and (where ours are looser at $10^3$)
/// what the protocol study found.
fn k_n_1e3(
    md: &mut String,
    kn: &[KnRow],
    structure_all: &[&Group],
    pushed: &[&Group],
) -> Result<()> {
    let paper = "**k_n = 1e3.** The paper quotes z for its response piles (Newtonian, random start, \
                 N = 1200, L = 60): 4.86 and 3.98 frictionless, 3.75 and 3.12 frictional at k_n = 1e3 \
                 and 1e6.";
    if kn.is_empty() {
        writeln!(
            md,
            "{paper} Ours: {NO_DATA} (no counted Newtonian random-start piles at k_n = 1e3 or 1e6).\n"
        )?;
        return Ok(());
    }
    writeln!(
        md,
        "{paper} Ours, as z and z':\n\n\
         | piles | procedure | k_n | piles | z | z' | paper |\n|---|---|---|---|---|---|---|"
    )?;
    for r in kn {
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.2} |",
            r.piles,
            r.procedure,
            figures::k_label(r.k_n),
            r.z.len(),
            mean_se(&r.z),
            mean_se(&r.z_prime),
            r.paper,
        )?;
    }
    let behind: Vec<&Group> = structure_all
        .iter()
        .chain(pushed)
        .copied()
        .filter(|g| PAPER_RESPONSE_Z.iter().any(|(n, _, _)| *n == g.name))
        .collect();
    writeln!(md)?;
    left_out(md, &behind, false)?;
    let (v6, v3) = (Verdict::of(&at(kn, 1e6)), Verdict::of(&at(kn, 1e3)));
    write!(md, "At k_n = 1e6 {}; at 1e3 {}.", v6.text(), v3.text())?;
    if v3 == Verdict::Looser {
        // the protocol study explains a gap at 1e3; cited only where there is one
        write!(
            md,
            " Which protocol choice the \
             paper leaves open moves z' at 1e3 without moving it at 1e6 was measured apart \
             (`cargo run --release --example protocol_variants`, N = 400, L = 20, 10 seeds at 1e3 and 6 at 1e6; \
             [docs/protocol-variants.md](../../../../docs/protocol-variants.md)): counting within a distance \
             tolerance (2e-2 σ0 reaches 4.80 at 1e3 but lifts 1e6 to 4.44 frictionless, 3.71 frictional), a taller \
             start, half the time step, the DEM alone to KE < 1e-15, floor disks of diameter 0.9, masses in \
             proportion to d^3 and mass-scaled damping each move z' at 1e3 by 0.04 or less, a tenth of the gap. \
             What closes it is the load per stiffness: k_n and the damping per unit reduced mass (0.45 m0, i.e. \
             half our stiffness per load) gives z' = 4.850 ± 0.020 and 3.730 ± 0.011 at 1e3 and 4.008 ± 0.003, \
             3.152 ± 0.010 at 1e6 (paper 4.86 / 3.75 and 3.98 / 3.12); twice the load (k_n/2) gives 4.804 / 3.701, \
             π times 4.996 / 3.890. So the paper's k_n most likely carries a factor of about 2 against ours \
             (a spring per unit reduced mass, or two disk springs in series); the data do not decide which."
        )?;
    }
    writeln!(md, "\n")?;
    Ok(())
}

/// One lattice-start frictional group against the random-start one of the
/// same ensemble and dynamics: the fall of the mean $z$ between the first
/// and the last $k_n$ where both have counted piles.
struct Fall {
    /// `dynamics` (`newtonian`, `viscous`).
    dynamics: String,
    k0: Real,
    k1: Real,
    lattice: Real,
    random: Real,
}

fn falls(structure: &[&Group]) -> Vec<Fall> {
    let mut v = Vec::new();
    for l in structure
        .iter()
        .filter(|g| g.frictional() && g.preparation().ends_with("lattice"))
    {
        let dynamics = l.preparation().trim_end_matches("-lattice").to_string();
        let Some(r) = structure.iter().find(|g| {
            std::ptr::eq(g.ensemble, l.ensemble)
                && g.frictional()
                && g.preparation() == format!("{dynamics}-random")
        }) else {
            continue;
        };
        let common: Vec<(Real, Real, Real)> = l
            .points
            .iter()
            .filter_map(|p| {
                let q = r.points.iter().find(|q| same_k_n(q.k_n, p.k_n))?;
                let (zl, zr) = (p.z(), q.z());
                (!zl.is_empty() && !zr.is_empty()).then(|| (p.k_n, mean(&zl), mean(&zr)))
            })
            .collect();
        if common.len() >= 2 {
            let (a, b) = (common[0], common[common.len() - 1]);
            v.push(Fall {
                dynamics,
                k0: a.0,
                k1: b.0,
                lattice: a.1 - b.1,
                random: a.2 - b.2,
            });
        }
    }
    v
}

/// The lattice-start frictional piles: $z$ per $k_n$ beside the random
/// start, and (where the records show it falls more slowly) why. Returns
/// whether they show it.
fn lattice(md: &mut String, structure: &[&Group], structure_all: &[&Group]) -> Result<bool> {
    let lattice: Vec<&&Group> = structure
        .iter()
        .filter(|g| g.frictional() && g.preparation().ends_with("lattice"))
        .collect();
    if lattice.is_empty() {
        return Ok(false);
    }
    let falls = falls(structure);
    let slower = !falls.is_empty() && falls.iter().all(|f| f.lattice < f.random);
    if slower {
        writeln!(
            md,
            "**The lattice-start frictional plateau.** From a lattice start frictional z falls more slowly with \
             k_n than from a random start (mean z per k_n below, one standard error), so a power law toward an \
             isostatic z_inf is poorly determined; a fitted z_inf can fall below the isostatic value, which the \
             isostatic reference flags. Looking at the piles explains it: a lattice start settles into a \
             polydisperse crystal. The bond-orientational order |psi_6| over geometric neighbours (centre \
             distance below r_i + r_j + 0.2 σ0, disks above y = 2; `python3 docs/psi6.py PILE.json`) is \
             0.95-0.96 on N = 400, k_n = 1e5 frictional lattice-start piles (seeds 1-3; 89-93 % of the disks have \
             six neighbours) against 0.65-0.67 from a random start (18-23 %); frictionless piles order from \
             either start (0.95 lattice, 0.90 random, seed 1), because without friction they can rearrange. \
             With infinite friction the crystal cannot rearrange, so its z is set by which of its six \
             near-neighbour gaps the load closes, a property of the start as much as of k_n.\n"
        )?;
    } else if falls.is_empty() {
        writeln!(
            md,
            "**The lattice-start frictional plateau.** Whether frictional z falls more slowly with k_n from a \
             lattice start than from a random start: {NO_DATA} (no random-start frictional piles of the same \
             dynamics counted at two k_n or more). Mean z per k_n, one standard error:\n"
        )?;
    } else {
        let each: Vec<String> = falls
            .iter()
            .map(|f| {
                format!(
                    "{} by {:.3} from a lattice start and {:.3} from a random start between k_n = {} and {}",
                    f.dynamics,
                    f.lattice,
                    f.random,
                    figures::k_label(f.k0),
                    figures::k_label(f.k1)
                )
            })
            .collect();
        writeln!(
            md,
            "**The lattice-start frictional plateau.** Frictional z falls ({}), so these records do not show \
             it falling more slowly from a lattice start in every pair (mean z per k_n below, one standard \
             error).\n",
            each.join("; ")
        )?;
    }
    writeln!(md, "| procedure | {} |", {
        let ks: Vec<String> = lattice[0]
            .points
            .iter()
            .map(|p| figures::k_label(p.k_n))
            .collect();
        ks.join(" | ")
    })?;
    writeln!(md, "|---|{}", "---|".repeat(lattice[0].points.len()))?;
    for g in structure.iter().filter(|g| g.frictional()) {
        let cells: Vec<String> = g.points.iter().map(|p| mean_se(&p.z())).collect();
        writeln!(md, "| {} | {} |", g.name, cells.join(" | "))?;
    }
    writeln!(md)?;
    let frictional: Vec<&Group> = structure_all
        .iter()
        .copied()
        .filter(|g| g.frictional())
        .collect();
    left_out(md, &frictional, false)?;
    Ok(slower)
}

/// The exponents: where they are, and what they depend on.
fn alpha(md: &mut String, rows_z: &[table::Row], plateau: bool) -> Result<()> {
    if !rows_z.iter().any(|r| r.fit.is_some()) {
        writeln!(
            md,
            "**alpha.** No exponent is fitted in this study (a fit needs 3 k_n values with counted \
             piles): {NO_DATA}.\n"
        )?;
        return Ok(());
    }
    writeln!(
        md,
        "**alpha.** The exponents are in the table above against the paper's; they depend on the k_n range \
         and the seeds (the bootstrap spread is the error quoted){}.\n",
        if plateau {
            ", and frictional lattice-start ones on the plateau"
        } else {
            ""
        }
    )?;
    Ok(())
}

/// Fig. 5's frictional pile: whether its upper part moves, by how much and
/// sideways; the soft mode of the bundled pile, where it does drift.
fn drift(md: &mut String, fig5: &FrictionalPanel) -> Result<()> {
    let d = match fig5 {
        FrictionalPanel::Drawn(d) => d,
        FrictionalPanel::NotKept => {
            writeln!(
                md,
                "**Fig. 5's drift.** This study keeps no frictional pile for Fig. 5 (save_piles): {NO_DATA}.\n"
            )?;
            return Ok(());
        }
        FrictionalPanel::Missing(why) => {
            writeln!(
                md,
                "**Fig. 5's drift.** No frictional pile is drawn in Fig. 5: {NO_DATA}: {why}.\n"
            )?;
            return Ok(());
        }
    };
    match d.classes() {
        Some(range) if d.mean_dx.abs() >= SIDEWAYS => writeln!(
            md,
            "**Fig. 5's drift.** The frictional pile's upper part moves sideways by {range} of the push. \
             `isopile modes` on the bundled frictional k_n = 1e6 pile (README § Which modes carry the response) \
             puts it in one soft extended mode, mostly horizontal translation, which carries 130 % of the drift \
             (the rotational modes around it take 30 % back) and 2 % of |d|^2: physics of the packing, invisible \
             in D_y.\n"
        )?,
        Some(range) => writeln!(
            md,
            "**Fig. 5's drift.** The frictional pile's upper part moves by {range} of the push, without a \
             sideways drift (mean d_x {:+.3} of the push).\n",
            d.mean_dx
        )?,
        None => writeln!(
            md,
            "**Fig. 5's drift.** The frictional pile of Fig. 5 shows no drift of its upper part: {} of its {} \
             disks above half the pile's height move by less than {ARROW} of the push (no arrow).\n",
            d.still, d.disks
        )?,
    }
    Ok(())
}

/// Fig. 6: the centre site against the all-site mean, and where the
/// frictional response of frictionless piles sits against the sum rule.
fn fig6(md: &mut String, series: &[ResponseSeries], pushed: &[&Group]) -> Result<()> {
    let mut lines = Vec::new();
    let mut sites: Vec<SiteSpec> = Vec::new();
    // all-site means of the frictional response of frictionless piles,
    // with N/L of their ensemble
    let mut pinned: Vec<(Real, Real)> = Vec::new();
    for s in series {
        for p in &s.points {
            let (d, c) = (p.d_y(), p.d_y_center());
            if d.is_empty() {
                continue;
            }
            let e = s.group.ensemble;
            if !sites.contains(&e.sites) {
                sites.push(e.sites);
            }
            if s.tangential && !s.group.frictional() && e.sites == SiteSpec::All {
                pinned.push((mean(&d), e.n as Real / e.width as Real));
            }
            lines.push(format!(
                "| {} | {} | {} | {} | {} |",
                s.label(),
                figures::k_label(p.k_n),
                d.len(),
                mean_se(&d),
                mean_se(&c)
            ));
        }
    }
    if lines.is_empty() {
        if !pushed.is_empty() {
            writeln!(
                md,
                "**Fig. 6's averaging.** The centre site against the all-site mean: {NO_DATA}: {}.\n",
                Failures::of(pushed.iter().copied()).no_data()
            )?;
        }
        return Ok(());
    }
    let how = if sites == [SiteSpec::Center] {
        "; so do these piles (sites = \"center\"), so the two D_y columns below agree:".to_string()
    } else {
        let mixed = if sites.len() > 1 {
            " (in the ensembles with sites = \"all\"; the others push the centre disk only)"
        } else {
            ""
        };
        let at = if pinned.is_empty() {
            String::new()
        } else {
            let lo = pinned.iter().map(|p| p.0).fold(Real::INFINITY, Real::min);
            let hi = pinned
                .iter()
                .map(|p| p.0)
                .fold(Real::NEG_INFINITY, Real::max);
            let (lo, hi) = (format!("{lo:.3}"), format!("{hi:.3}"));
            let means = if lo == hi {
                format!("its all-site mean is {lo}")
            } else {
                format!("its all-site means are {lo}-{hi}")
            };
            let mut nl: Vec<String> = Vec::new();
            for (_, v) in &pinned {
                let t = format!("{v}");
                if !nl.contains(&t) {
                    nl.push(t);
                }
            }
            // "exactly" where every mean rounds to N/L at the precision shown
            if pinned.iter().all(|(m, v)| (m - v).abs() < 5e-4) {
                ", so the frictional response of frictionless piles sits at N/L exactly".into()
            } else {
                format!(
                    ", so the frictional response of frictionless piles sits at N/L or above it: \
                     {means} here, N/L = {}",
                    nl.join(" or ")
                )
            }
        };
        format!(
            "; we push every floor disk in turn and average{mixed}, which meets the sum rule (the all-site \
             mean D_y is N/L when no disk moves down){at}. The centre site alone, as the paper measures it, \
             beside the all-site mean:"
        )
    };
    writeln!(
        md,
        "**Fig. 6's averaging.** The paper pushes the centre disk{how}\n\n\
         | series | k_n | piles | D_y, all sites | D_y, centre site |\n|---|---|---|---|---|"
    )?;
    for l in lines {
        writeln!(md, "{l}")?;
    }
    writeln!(md)?;
    left_out(md, pushed, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(k_n: Real, z: Real, z_prime: Real, paper: Real) -> KnRow {
        KnRow {
            piles: "s (N = 1, L = 1)".into(),
            procedure: "newtonian-random-frictionless".into(),
            k_n,
            z: vec![z],
            z_prime: vec![z_prime],
            paper,
        }
    }

    #[test]
    fn a_verdict_is_what_the_rows_say_within_the_tolerance() {
        let v = |rows: &[KnRow]| Verdict::of(&rows.iter().collect::<Vec<_>>());
        assert_eq!(v(&[]), Verdict::NoData);
        assert_eq!(v(&[row(1e6, 3.9, 4.005, 3.98)]), Verdict::Agrees);
        assert_eq!(
            v(&[row(1e3, 4.4, 4.5, 4.86), row(1e3, 3.4, 3.5, 3.75)]),
            Verdict::Looser
        );
        assert_eq!(v(&[row(1e3, 5.0, 5.0, 4.86)]), Verdict::Denser);
        let Verdict::Mixed(lo, hi) = v(&[row(1e3, 4.4, 4.5, 4.86), row(1e3, 3.7, 3.76, 3.75)])
        else {
            panic!("mixed rows");
        };
        assert!(
            (lo + 0.36).abs() < 1e-9 && (hi - 0.01).abs() < 1e-9,
            "{lo} {hi}"
        );
        assert_eq!(
            Verdict::NoData.text(),
            "there is no data for this in this study"
        );
    }

    fn paragraph(fig5: &FrictionalPanel) -> String {
        let mut md = String::new();
        drift(&mut md, fig5).unwrap();
        md
    }

    fn moving(p10: Real, p90: Real, mean_dx: Real) -> FrictionalPanel {
        FrictionalPanel::Drawn(Drift {
            disks: 200,
            still: 0,
            p10,
            p90,
            mean_dx,
        })
    }

    #[test]
    fn the_drift_paragraph_is_what_the_drawn_pile_does() {
        // the quick study's frictional Fig. 5 pile: |d| 0.136-0.272 above
        // half its height, mean d_x -0.079
        let md = paragraph(&moving(0.136, 0.272, -0.079));
        assert!(
            md.contains("upper part moves sideways by 0.1-0.5 of the push") && md.contains("130 %"),
            "{md}"
        );
        let md = paragraph(&moving(0.6, 1.4, 0.2));
        assert!(
            md.contains("moves sideways by 0.5 or more of the push"),
            "{md}"
        );
        let md = paragraph(&moving(0.2, 0.3, 0.01));
        assert!(
            md.contains("moves by 0.1-0.5 of the push, without a sideways drift (mean d_x +0.010")
                && !md.contains("130 %"),
            "{md}"
        );
        // paper-lite's: nothing above half the height moves
        let still = FrictionalPanel::Drawn(Drift {
            disks: 593,
            still: 593,
            p10: 0.0,
            p90: 0.0,
            mean_dx: 0.0,
        });
        let md = paragraph(&still);
        assert!(
            md.contains("shows no drift of its upper part: 593 of its 593 disks")
                && !md.contains("sideways")
                && !md.contains("130 %"),
            "{md}"
        );
        for p in [
            FrictionalPanel::NotKept,
            FrictionalPanel::Missing("2 of 2 realization(s) failed".into()),
        ] {
            let md = paragraph(&p);
            assert!(md.contains(NO_DATA) && !md.contains("130 %"), "{md}");
        }
    }
}
