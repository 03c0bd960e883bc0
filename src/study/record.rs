//! The results of one realization, as one line of `records.jsonl`.
//!
//! A record holds only what is deterministic for its realization (the same
//! spec and isopile source give the same bytes), so a resumed or sharded
//! study produces the same file as an uninterrupted one. Wall times go to
//! the sidecar `costs.jsonl` ([`CostRecord`]).

use serde::{Deserialize, Serialize};

use super::spec::ResponseModel;
use crate::count::RankMethod;
use crate::math::Real;
use crate::pile::Recipe;

/// Everything measured on one pile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    /// Position in the study's enumeration ([`super::StudySpec::realizations`]).
    pub index: usize,
    /// `ensemble/procedure/kn=<k_n>/seed=<seed>`.
    pub key: String,
    /// Ensemble name.
    pub ensemble: String,
    /// `dynamics-init-friction`.
    pub procedure: String,
    /// Normal stiffness, m0 g / sigma0.
    pub k_n: Real,
    /// Seed.
    pub seed: u64,
    /// The recipe settled (scene, law and settle knobs, as the keys of a
    /// scene file).
    pub scene: Recipe,
    /// What settling took; `None` if it failed (see `error`).
    pub settle: Option<SettleRecord>,
    /// Coordination and the Maxwell-Calladine count, if measured.
    pub count: Option<CountRecord>,
    /// $\zeta$ histogram, if measured and the pile is frictional.
    pub zeta: Option<ZetaRecord>,
    /// One entry per distinct response model, if `d_y` or `maps` was asked.
    pub responses: Vec<ResponseRecord>,
    /// Why the realization produced no pile (settling failed); measurements
    /// that failed on a pile say so in their own record.
    pub error: Option<String>,
}

/// What settling took (deterministic part; wall time is in [`CostRecord`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleRecord {
    /// Steps integrated.
    pub steps: u64,
    /// Simulated time, sqrt(sigma0/g).
    pub time: Real,
    /// Largest per-disk kinetic energy at the stop, m0 g sigma0.
    pub max_kinetic_energy: Real,
    /// The quasi-static finish, as in the pile file's `run.finish` (`null`
    /// for `finish = "none"`, and in records written before it existed).
    #[serde(default)]
    pub finish: Option<crate::pile::FinishInfo>,
}

/// The counting report of one pile (PHYSICS.md § Reports).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CountRecord {
    /// Mobile disks N.
    pub n: usize,
    /// Mobile-mobile contacts.
    pub n_mm: usize,
    /// Mobile-floor contacts.
    pub n_mf: usize,
    /// $z = (2N_{mm} + N_{mf})/N$, rattlers included (the paper's z).
    pub z: Real,
    /// $z' = 2(N_{mm} + N_{mf})/N$.
    pub z_prime: Real,
    /// Mean contacts of a bulk disk (`None` if no bulk).
    pub z_bulk: Option<Real>,
    /// $z$ of the non-rattlers.
    pub z_active: Real,
    /// Rattlers.
    pub rattlers: usize,
    /// Degrees of freedom of the count.
    pub n_dof: usize,
    /// Constraints of the count.
    pub n_con: usize,
    /// Rank of the compatibility matrix.
    pub rank: usize,
    /// Floppy modes $N_f$.
    pub floppy_modes: usize,
    /// States of self-stress $N_s$.
    pub self_stress_states: usize,
    /// `numeric` or `pebble`.
    pub rank_method: RankMethod,
}

/// $\zeta$ histogram (paper Fig. 4): the library's
/// [`ZetaHistogram`](crate::count::ZetaHistogram), stored as is (the same
/// keys as the record struct it replaces).
pub type ZetaRecord = crate::count::ZetaHistogram;

/// The response of one pile under one contact model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseRecord {
    /// The model asked for.
    pub model: ResponseModel,
    /// Tangential springs in $K$ (prestress is always on: the setting the
    /// MD slow push confirms, docs/convergence.md).
    pub tangential: bool,
    /// Push sites (floor disk indices).
    pub sites: Vec<u32>,
    /// The pile's centre site ([`crate::response::center_site`]), the one
    /// the paper pushes: Fig. 6 averages its $D_y$ beside the all-site mean
    /// (`None` in records written before it was kept).
    #[serde(default)]
    pub center_site: Option<u32>,
    /// $D_y = \sum_i |d_{iy}|$ per site, in the order of `sites`.
    pub d_y: Vec<Real>,
    /// Largest relative residual of the solves (`None` if the solve failed).
    pub relative_residual: Option<Real>,
    /// Maps averaged over `sites`, if asked.
    pub maps: Option<MapsRecord>,
    /// Why the response failed (e.g. a singular $K$); then `sites` and
    /// `d_y` are empty.
    pub error: Option<String>,
}

/// $\hat d_y$, $\Delta_x$, $\Delta_y$ and disk counts on the sigma0 grid
/// relative to the push site, averaged over the sites: the response's own
/// [`crate::response::Maps`].
pub type MapsRecord = crate::response::Maps;

/// Wall times of one realization (`costs.jsonl`; not deterministic).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostRecord {
    /// Key of the realization.
    pub key: String,
    /// Settling, seconds.
    pub settle_seconds: Real,
    /// Counting (and zeta), seconds.
    pub count_seconds: Real,
    /// Responses and maps, seconds.
    pub response_seconds: Real,
    /// CPU time of the realization's thread, seconds (`None` where the
    /// platform has no per-thread clock): unlike the wall times it does not
    /// grow when other jobs share the machine.
    #[serde(default)]
    pub cpu_seconds: Option<Real>,
    /// Rayon threads the study ran with.
    pub threads: usize,
}

/// File name of a kept pile in the results directory's `piles/`:
/// the key with `/` replaced by `__`, plus `.json`.
pub fn pile_file_name(key: &str) -> String {
    format!("{}.json", key.replace('/', "__"))
}
