//! The records of a study sorted onto its grid: ensemble x procedure x
//! k_n, in the spec's order, seeds ascending.

use crate::law::Friction;
use crate::math::Real;
use crate::study::{
    EnsembleSpec, Measure, Procedure, Record, ResponseModel, ResponseRecord, StudySpec,
};

/// The records of one grid point (ensemble, procedure, $k_n$).
#[derive(Clone, Debug)]
pub struct Point<'a> {
    /// $k_n$.
    pub k_n: Real,
    /// Every record of the point, failed ones included, seeds ascending.
    pub records: Vec<&'a Record>,
}

impl<'a> Point<'a> {
    /// Records with a pile (no settling error).
    pub fn ok(&self) -> impl Iterator<Item = &'a Record> + '_ {
        self.records.iter().copied().filter(|r| r.error.is_none())
    }

    /// Realizations whose settling failed.
    pub fn failed(&self) -> usize {
        self.records.iter().filter(|r| r.error.is_some()).count()
    }

    /// $z$ of every counted pile.
    pub fn z(&self) -> Vec<Real> {
        self.coordination(Coordination::Z)
    }

    /// $z$ or $z'$ of every counted pile.
    pub fn coordination(&self, which: Coordination) -> Vec<Real> {
        self.ok()
            .filter_map(|r| r.count.as_ref())
            .map(|c| which.of(c))
            .collect()
    }

    /// Mean $N_{mf}/N$ of the counted piles (`None` if none): the floor's
    /// share, which puts the isostatic $z$ at $4 - N_{mf}/N$ (frictionless)
    /// or $3 - N_{mf}/N$ (frictional) while $z'$ stays at 4 or 3.
    pub fn floor_share(&self) -> Option<Real> {
        let v: Vec<Real> = self
            .ok()
            .filter_map(|r| r.count.as_ref())
            .map(|c| c.n_mf as Real / c.n as Real)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<Real>() / v.len() as Real)
    }
}

/// Which coordination number a table fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coordination {
    /// $z = (2N_{mm} + N_{mf})/N$: a floor contact counts once (the
    /// paper's definition, PHYSICS.md).
    Z,
    /// $z' = 2(N_{mm} + N_{mf})/N$: a floor contact counts twice, as a
    /// constraint on one disk; isostatic at exactly 4 (3 frictional).
    ZPrime,
}

impl Coordination {
    /// The value of one pile.
    pub fn of(self, c: &crate::study::CountRecord) -> Real {
        match self {
            Coordination::Z => c.z,
            Coordination::ZPrime => c.z_prime,
        }
    }
}

/// One procedure of one ensemble, with its points in the spec's $k_n$ order.
#[derive(Clone, Debug)]
pub struct Group<'a> {
    /// The ensemble.
    pub ensemble: &'a EnsembleSpec,
    /// The procedure.
    pub procedure: Procedure,
    /// Its name, `dynamics-init-friction`.
    pub name: String,
    /// One point per $k_n$ of the ensemble.
    pub points: Vec<Point<'a>>,
}

impl Group<'_> {
    /// Whether the piles are frictional.
    pub fn frictional(&self) -> bool {
        self.procedure.friction == Friction::Frictional
    }

    /// `dynamics-init` (the procedure without the friction).
    pub fn preparation(&self) -> String {
        let n = &self.name;
        n.rsplit_once('-')
            .map(|(a, _)| a.to_string())
            .unwrap_or_else(|| n.clone())
    }
}

/// Whether two $k_n$ agree (they come from the same spec, so up to
/// round-off of a text round trip).
pub fn same_k_n(a: Real, b: Real) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// Sort `records` onto the grid of `spec`. Also returns the number of
/// records that match no grid point (another spec's results).
pub fn groups<'a>(spec: &'a StudySpec, records: &'a [Record]) -> (Vec<Group<'a>>, usize) {
    let mut out = Vec::new();
    let mut matched = 0;
    for e in &spec.ensembles {
        for p in e.resolved_procedures().unwrap_or_default() {
            let name = p.name();
            let mut points = Vec::new();
            for &k_n in &e.k_n {
                let mut rs: Vec<&Record> = records
                    .iter()
                    .filter(|r| r.ensemble == e.name && r.procedure == name && same_k_n(r.k_n, k_n))
                    .collect();
                rs.sort_by_key(|r| r.seed);
                rs.dedup_by_key(|r| r.seed);
                matched += rs.len();
                points.push(Point { k_n, records: rs });
            }
            out.push(Group {
                ensemble: e,
                procedure: p,
                name: name.clone(),
                points,
            });
        }
    }
    (out, records.len().saturating_sub(matched))
}

/// The ensembles that make Table 1 and Figs. 2-4: those that count and
/// push nothing; if there are none, every ensemble that counts.
pub fn is_structure(e: &EnsembleSpec, spec: &StudySpec) -> bool {
    let counts = |e: &EnsembleSpec| e.measure.contains(&Measure::Count);
    let pushes =
        |e: &EnsembleSpec| e.measure.contains(&Measure::DY) || e.measure.contains(&Measure::Maps);
    let any_pure = spec.ensembles.iter().any(|e| counts(e) && !pushes(e));
    counts(e) && (!any_pure || !pushes(e))
}

/// One response series: the piles of a group under one response law
/// (tangential springs on or off), paper Fig. 6's three kinds of marks.
#[derive(Clone, Debug)]
pub struct ResponseSeries<'g, 'a> {
    /// The piles.
    pub group: &'g Group<'a>,
    /// Tangential springs in the response.
    pub tangential: bool,
    /// The model that asked for it (the first one, if two coincide).
    pub model: ResponseModel,
    /// One point per $k_n$ of the group.
    pub points: Vec<ResponsePoint<'a>>,
}

/// The responses of one $k_n$ of a [`ResponseSeries`].
#[derive(Clone, Debug)]
pub struct ResponsePoint<'a> {
    /// $k_n$.
    pub k_n: Real,
    /// Successful responses with the record of their pile.
    pub responses: Vec<(&'a Record, &'a ResponseRecord)>,
    /// Responses that failed (singular K, ...).
    pub failed: usize,
    /// $z$ of the piles of this point (every counted pile of the point).
    pub z: Vec<Real>,
}

impl ResponsePoint<'_> {
    /// $D_y$ per realization: the mean over its sites,
    /// $\frac{1}{n_s}\sum_s D_y(s)$.
    pub fn d_y(&self) -> Vec<Real> {
        self.responses
            .iter()
            .filter(|(_, r)| !r.d_y.is_empty())
            .map(|(_, r)| r.d_y.iter().sum::<Real>() / r.d_y.len() as Real)
            .collect()
    }
}

impl ResponsePoint<'_> {
    /// $D_y$ per realization at the pile's centre site alone (the paper's
    /// push), for the records that name it among their sites. Records
    /// written before the centre site was kept get the one of the floor
    /// every study pile is settled on ([`crate::dem::floor_disks`] of the
    /// scene's width; the same rule, [`crate::response::center_site_of`]).
    pub fn d_y_center(&self) -> Vec<Real> {
        self.responses
            .iter()
            .filter_map(|(rec, r)| {
                let c = r.center_site.unwrap_or_else(|| {
                    let w = rec.scene.width;
                    crate::response::center_site_of(&crate::dem::floor_disks(w), w as Real)
                });
                let k = r.sites.iter().position(|&s| s == c)?;
                r.d_y.get(k).copied()
            })
            .collect()
    }
}

impl ResponseSeries<'_, '_> {
    /// Legend text, after the paper's Fig. 6 caption; the preparation is
    /// named when it is not the paper's (Newtonian, random).
    pub fn label(&self) -> String {
        let kind = match (self.group.frictional(), self.tangential) {
            (false, false) => "frictionless piles",
            (true, true) => "frictional piles",
            (false, true) => "frictional response, frictionless piles",
            (true, false) => "frictionless response, frictional piles",
        };
        let prep = self.group.preparation();
        if prep == "newtonian-random" {
            kind.to_string()
        } else {
            format!("{prep}: {kind}")
        }
    }

    /// `native` or `frictional` (the model of the CSV files).
    pub fn model_name(&self) -> &'static str {
        match self.model {
            ResponseModel::Native => "native",
            ResponseModel::Frictional => "frictional",
        }
    }

    /// Whether this is the pile's own law.
    pub fn native(&self) -> bool {
        self.tangential == self.group.frictional()
    }
}

/// Every response series of `groups`, in group order, native first.
pub fn response_series<'g, 'a>(groups: &'g [Group<'a>]) -> Vec<ResponseSeries<'g, 'a>> {
    let mut out = Vec::new();
    for g in groups {
        let mut kinds: Vec<(bool, ResponseModel)> = Vec::new();
        for p in &g.points {
            for r in p.ok() {
                for rr in &r.responses {
                    if !kinds.iter().any(|k| k.0 == rr.tangential) {
                        kinds.push((rr.tangential, rr.model));
                    }
                }
            }
        }
        kinds.sort_by_key(|k| k.0 != g.frictional());
        for (tangential, model) in kinds {
            let points = g
                .points
                .iter()
                .map(|p| {
                    let mut responses = Vec::new();
                    let mut failed = 0;
                    for r in p.ok() {
                        if let Some(rr) = r.responses.iter().find(|rr| rr.tangential == tangential)
                        {
                            if rr.error.is_some() || rr.d_y.is_empty() {
                                failed += 1;
                            } else {
                                responses.push((r, rr));
                            }
                        }
                    }
                    ResponsePoint {
                        k_n: p.k_n,
                        responses,
                        failed,
                        z: p.z(),
                    }
                })
                .collect();
            out.push(ResponseSeries {
                group: g,
                tangential,
                model,
                points,
            });
        }
    }
    out
}
