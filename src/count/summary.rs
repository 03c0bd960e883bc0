//! Mean and standard error of the report figures over piles of the same
//! scene parameters (procedure, friction, k_n).

use std::collections::BTreeMap;

use super::CountReport;
use crate::math::Real;
use crate::pile::Pile;

/// Mean and standard error of one figure over a group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// Mean.
    pub mean: Real,
    /// Standard error of the mean, $s / \sqrt{m}$ with the $m - 1$ sample
    /// standard deviation (`NaN` for a single pile).
    pub stderr: Real,
    /// Piles that have the figure (`z_bulk` is not defined for a pile
    /// without a bulk); mean and standard error are `NaN` for none.
    pub piles: usize,
}

impl Stat {
    fn of(values: &[Real]) -> Stat {
        let v: Vec<Real> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let m = v.len() as Real;
        if v.is_empty() {
            return Stat {
                mean: Real::NAN,
                stderr: Real::NAN,
                piles: 0,
            };
        }
        let mean = v.iter().sum::<Real>() / m;
        let var = if v.len() > 1 {
            v.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (m - 1.0)
        } else {
            Real::NAN
        };
        Stat {
            mean,
            stderr: (var / m).sqrt(),
            piles: v.len(),
        }
    }
}

/// One group of piles and the statistics of each figure, in the order of
/// [`Group::FIGURES`].
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// `Pile::procedure()`, e.g. `newtonian-random-frictionless`.
    pub procedure: String,
    /// Normal stiffness of the group.
    pub k_n: Real,
    /// Number of piles.
    pub piles: usize,
    /// `(figure, stat)` pairs.
    pub stats: Vec<(&'static str, Stat)>,
}

impl Group {
    /// The figures averaged, by their JSON key.
    pub const FIGURES: [&'static str; 15] = [
        "n",
        "n_mm",
        "n_mf",
        "z",
        "z_prime",
        "z_bulk",
        "z_active",
        "rattlers",
        "n_dof",
        "n_con",
        "rank",
        "floppy_modes",
        "self_stress_states",
        "clusters",
        "largest_cluster",
    ];
}

/// The figures of one report, in the order of [`Group::FIGURES`].
pub fn figures(r: &CountReport) -> [Real; 15] {
    let c = &r.coordination;
    let g = &r.rigidity;
    [
        c.n as Real,
        c.n_mm as Real,
        c.n_mf as Real,
        c.z,
        c.z_prime,
        c.z_bulk,
        c.z_active,
        c.rattlers.len() as Real,
        g.n_dof as Real,
        g.n_con as Real,
        g.rank as Real,
        g.floppy_modes as Real,
        g.self_stress_states as Real,
        r.clusters.count() as Real,
        r.clusters.largest() as Real,
    ]
}

/// Group reports by (procedure, k_n) and average every figure.
pub fn summarize<'a>(items: impl IntoIterator<Item = (&'a Pile, &'a CountReport)>) -> Vec<Group> {
    let mut groups: BTreeMap<(String, u64), Vec<[Real; 15]>> = BTreeMap::new();
    for (pile, r) in items {
        groups
            .entry((pile.procedure(), pile.law.k_n.to_bits()))
            .or_default()
            .push(figures(r));
    }
    groups
        .into_iter()
        .map(|((procedure, k), rows)| {
            let stats = Group::FIGURES
                .iter()
                .enumerate()
                .map(|(f, &name)| {
                    (
                        name,
                        Stat::of(&rows.iter().map(|r| r[f]).collect::<Vec<_>>()),
                    )
                })
                .collect();
            Group {
                procedure,
                k_n: Real::from_bits(k),
                piles: rows.len(),
                stats,
            }
        })
        .collect()
}
