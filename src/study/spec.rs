//! Study specifications: which piles to make and what to measure on them.
//!
//! A study is a list of ensembles; an ensemble is a grid of procedures x
//! k_n values x seeds at one size (N, L), with the measurements it asks for.
//! Every point of the grid is a realization ([`Realization`]), enumerated in
//! a fixed order so that shards, resumes and merges agree on its index.

use std::collections::BTreeSet;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::StudyError;
use crate::law::Friction;
use crate::math::Real;
use crate::pile::{Dynamics, Finish, Init, Integration, Recipe, procedure_name};
use crate::stiffness::Tangential;

/// What a study measures on each pile. Only what is asked is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Coordination, rattlers and the Maxwell-Calladine count (`isopile count`).
    Count,
    /// The $\zeta = |f_t|/f_n$ histogram (frictional piles only).
    Zeta,
    /// $D_y$ of the push of the floor disks in `sites`.
    DY,
    /// The maps $\hat d_y$, $\Delta_x$, $\Delta_y$ on the sigma0 grid,
    /// averaged over the sites of the realization.
    Maps,
}

/// Which floor disks of each pile are pushed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SiteSpec {
    /// The centre site only (the paper's push).
    Center,
    /// Every floor disk in turn (one factorization serves them all).
    #[default]
    All,
}

/// Which contact law the response uses on a pile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseModel {
    /// The pile's own law: tangential springs if and only if it was settled
    /// with friction.
    Native,
    /// Tangential springs at every contact (with $s = 0$ in frictionless
    /// piles): the frictional response of frictionless piles, paper Fig. 6
    /// open squares.
    Frictional,
}

impl ResponseModel {
    /// The tangential springs of this model, as the response's choice:
    /// `Native` follows the pile, `Frictional` turns them on.
    pub fn tangential(self) -> Tangential {
        match self {
            ResponseModel::Native => Tangential::Auto,
            ResponseModel::Frictional => Tangential::On,
        }
    }
}

/// Which settled piles a study keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SavePiles {
    /// None.
    #[default]
    None,
    /// The first seed of every (procedure, k_n).
    First,
    /// Every one.
    All,
}

/// A pile-forming procedure (paper Table 1): equation of motion, initial
/// configuration and friction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Procedure {
    /// Equation of motion.
    pub dynamics: Dynamics,
    /// Initial configuration.
    pub init: Init,
    /// Frictionless or infinite friction.
    pub friction: Friction,
}

impl Procedure {
    /// All eight procedures of the paper, in Table 1's order (Newtonian
    /// before viscous, lattice before random, frictionless before
    /// frictional).
    pub fn all() -> Vec<Procedure> {
        let mut v = Vec::new();
        for friction in [Friction::Frictionless, Friction::Frictional] {
            for dynamics in [Dynamics::Newtonian, Dynamics::Viscous] {
                for init in [Init::Lattice, Init::Random] {
                    v.push(Procedure {
                        dynamics,
                        init,
                        friction,
                    });
                }
            }
        }
        v
    }

    /// The name `dynamics-init-friction`, as [`Recipe::procedure`].
    pub fn name(&self) -> String {
        procedure_name(self.dynamics, self.init, self.friction)
    }

    /// Parse a name made by [`Procedure::name`].
    pub fn parse(name: &str) -> Option<Procedure> {
        Procedure::all().into_iter().find(|p| p.name() == name)
    }
}

/// One ensemble of a study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleSpec {
    /// Name, used in realization keys and reports (e.g. `structure`,
    /// `response`).
    pub name: String,
    /// Procedure names (`newtonian-random-frictionless`, ...), or `["all"]`.
    pub procedures: Vec<String>,
    /// Normal stiffnesses $k_n$ in m0 g / sigma0.
    pub k_n: Vec<Real>,
    /// Seeds per (procedure, k_n): `first_seed .. first_seed + seeds`.
    pub seeds: u32,
    /// First seed (default 1).
    #[serde(default = "one")]
    pub first_seed: u64,
    /// Mobile disks N.
    pub n: usize,
    /// Strip width L (sigma0).
    pub width: u32,
    /// Settling threshold (default the paper's 1e-15 m0 g sigma0).
    #[serde(default)]
    pub stop_ke: Option<Real>,
    /// Give up on a pile after this simulated time (default 5000).
    #[serde(default)]
    pub max_time: Option<Real>,
    /// How settling ends: `"newton"` (the quasi-static finish, default) or
    /// `"none"` (the DEM alone).
    #[serde(default)]
    pub finish: Option<Finish>,
    /// Kinetic energy below which the finish is tried (default 1e-9).
    #[serde(default)]
    pub finish_from: Option<Real>,
    /// Viscous procedures: `"implicit"` (default) or `"explicit"` steps.
    #[serde(default)]
    pub integrator: Option<Integration>,
    /// What to measure.
    pub measure: Vec<Measure>,
    /// Push sites for `d_y` and `maps` (default all).
    #[serde(default)]
    pub sites: SiteSpec,
    /// Response models for `d_y` and `maps` (default `["native"]`).
    #[serde(default = "native")]
    pub responses: Vec<ResponseModel>,
    /// Which settled piles to keep as `piles/<key>.json` in the results
    /// directory: `"none"` (default), `"first"` (the first seed of every
    /// procedure and k_n) or `"all"`. The report draws paper Fig. 5 from a
    /// kept pile.
    #[serde(default)]
    pub save_piles: SavePiles,
}

fn one() -> u64 {
    1
}

fn native() -> Vec<ResponseModel> {
    vec![ResponseModel::Native]
}

/// A study: named ensembles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Name of the study (default results directory `results/<name>`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The ensembles, `[[ensemble]]` tables in TOML.
    #[serde(rename = "ensemble")]
    pub ensembles: Vec<EnsembleSpec>,
}

/// A problem with a study spec.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpecError {
    /// TOML syntax or an unknown key.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A scene of the study that cannot make a pile.
    #[error("ensemble `{ensemble}`, procedure {procedure} at k_n = {k_n:?}")]
    Scene {
        /// Ensemble name.
        ensemble: String,
        /// Procedure name.
        procedure: String,
        /// The k_n of the scene.
        k_n: Real,
        /// What is wrong with it.
        #[source]
        source: crate::pile::SceneError,
    },
    /// A field of the study itself (not of an ensemble) outside its
    /// range.
    #[error("study field `{field}` {reason}, got {value}")]
    Study {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// A value outside its range.
    #[error("ensemble `{ensemble}`: field `{field}` {reason}, got {value}")]
    Invalid {
        /// Ensemble name.
        ensemble: String,
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: String,
        /// What it must be.
        reason: String,
    },
}

/// The first value of `list` that an earlier one repeats.
fn twice<T: Ord>(list: &[T]) -> Option<&T> {
    let mut seen = BTreeSet::new();
    list.iter().find(|v| !seen.insert(*v))
}

/// A spec value as the spec file spells it (its serde name: `native`,
/// `zeta`), for messages.
fn spelt<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(v) => v.to_string(),
        Err(_) => "?".into(),
    }
}

/// A name that can name a directory or a file: not empty or blank, not
/// `.` or `..`, no path separator, no control character, at most
/// [`MAX_NAME_BYTES`] (a pile file's name holds the ensemble's name, its
/// procedure, k_n and seed, and a file system allows 255 bytes).
fn plain_name(s: &str) -> bool {
    s.len() <= MAX_NAME_BYTES
        && !s.trim().is_empty()
        && s != "."
        && s != ".."
        && !s.contains(['/', '\\'])
        && !s.chars().any(|c| c.is_control())
}

/// Longest study or ensemble name, bytes.
pub const MAX_NAME_BYTES: usize = 100;

/// Most realizations a study may have: a million (the paper's study has
/// 3200). Checked before the realizations are enumerated.
pub const MAX_REALIZATIONS: u64 = 1_000_000;

/// One pile of a study and what to measure on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Realization {
    /// Position in the study's enumeration (ensemble, procedure, k_n, seed).
    pub index: usize,
    /// Unique key `ensemble/procedure/kn=<k_n>/seed=<seed>`.
    pub key: String,
    /// Ensemble name.
    pub ensemble: String,
    /// The recipe to settle.
    pub scene: Recipe,
    /// Measurements.
    pub measure: BTreeSet<Measure>,
    /// Push sites.
    pub sites: SiteSpec,
    /// Response models.
    pub responses: Vec<ResponseModel>,
    /// Keep the pile file.
    pub save_pile: bool,
}

impl Realization {
    /// Rough relative cost, for scheduling the expensive ones first:
    /// simulated steps per unit time times disks ($\propto N\sqrt{k_n}$
    /// Newtonian, $N k_n$ viscous).
    pub fn cost_estimate(&self) -> Real {
        let n = self.scene.n as Real;
        n / self.scene.time_step()
    }
}

impl StudySpec {
    /// Read and check the spec file at `path`; returns the spec and the
    /// file's text (a run stores it as `spec.toml`).
    pub fn read(path: &Path) -> Result<(StudySpec, String), StudyError> {
        let text = crate::pile::read_text(path, crate::pile::MAX_SPEC_BYTES).map_err(|source| {
            StudyError::ReadSpec {
                path: path.to_path_buf(),
                source,
            }
        })?;
        let spec = StudySpec::from_toml(&text).map_err(|e| StudyError::InSpec {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok((spec, text))
    }

    /// Parse and validate a TOML spec.
    pub fn from_toml(text: &str) -> Result<StudySpec, SpecError> {
        let spec: StudySpec = toml::from_str(text)?;
        spec.validate()?;
        Ok(spec)
    }

    /// Check every ensemble and every scene it makes.
    pub fn validate(&self) -> Result<(), SpecError> {
        let study = |field: &'static str, value: String, reason: &str| SpecError::Study {
            field,
            value,
            reason: reason.to_string(),
        };
        if !plain_name(&self.name) {
            return Err(study(
                "name",
                format!("{:?}", self.name),
                "must be a plain, non-empty name of at most 100 bytes without a path \
                 separator (it names the results directory results/<name>)",
            ));
        }
        let mut names = BTreeSet::new();
        let mut total: u64 = 0;
        for e in &self.ensembles {
            let bad = |field: &'static str, value: String, reason: &str| SpecError::Invalid {
                ensemble: e.name.clone(),
                field,
                value,
                reason: reason.to_string(),
            };
            if !plain_name(&e.name) {
                return Err(bad(
                    "name",
                    format!("{:?}", e.name),
                    "must be a plain, non-empty name of at most 100 bytes without a path \
                     separator or a control character (it names realizations and files)",
                ));
            }
            if !names.insert(e.name.clone()) {
                return Err(bad("name", e.name.clone(), "must be unique in the study"));
            }
            if e.seeds == 0 {
                return Err(bad("seeds", "0".into(), "must be at least 1"));
            }
            if e.k_n.is_empty() {
                return Err(bad("k_n", "[]".into(), "must list at least one value"));
            }
            for (a, &k) in e.k_n.iter().enumerate() {
                if e.k_n[..a].contains(&k) {
                    return Err(bad(
                        "k_n",
                        format!("{k} (listed twice)"),
                        "must list each value once",
                    ));
                }
            }
            if e.first_seed
                .checked_add((e.seeds as u64).saturating_sub(1))
                .is_none()
            {
                return Err(bad(
                    "seeds",
                    format!("{} from first_seed {}", e.seeds, e.first_seed),
                    "overflow: first_seed + seeds must fit in 64 bits",
                ));
            }
            if e.measure.is_empty() {
                return Err(bad(
                    "measure",
                    "[]".into(),
                    "must list at least one measurement",
                ));
            }
            if e.responses.is_empty() {
                return Err(bad(
                    "responses",
                    "[]".into(),
                    "must list at least one model",
                ));
            }
            let procs = e.resolved_procedures().map_err(|p| {
                bad(
                    "procedures",
                    format!("{:?}", p.0),
                    "must be `all` or names like newtonian-random-frictionless",
                )
            })?;
            if procs.is_empty() {
                return Err(bad(
                    "procedures",
                    "[]".into(),
                    "must list at least one procedure",
                ));
            }
            for (a, p) in procs.iter().enumerate() {
                if procs[..a].contains(p) {
                    return Err(bad(
                        "procedures",
                        format!("{} (listed twice, or in `all` too)", p.name()),
                        "must list each procedure once",
                    ));
                }
            }
            if let Some(m) = twice(&e.responses) {
                return Err(bad(
                    "responses",
                    format!("{} (listed twice)", spelt(m)),
                    "must list each model once",
                ));
            }
            if let Some(m) = twice(&e.measure) {
                return Err(bad(
                    "measure",
                    format!("{} (listed twice)", spelt(m)),
                    "must list each measurement once",
                ));
            }
            // NOTE: zeta = |f_t| / f_n needs tangential forces: on an
            // ensemble of frictionless procedures it would measure nothing
            if e.measure.contains(&Measure::Zeta)
                && procs.iter().all(|p| p.friction == Friction::Frictionless)
            {
                return Err(bad(
                    "measure",
                    "zeta".into(),
                    "needs a frictional procedure (zeta = |f_t| / f_n), and every procedure of \
                     this ensemble is frictionless",
                ));
            }
            total = total.saturating_add(
                (procs.len() as u64)
                    .saturating_mul(e.k_n.len() as u64)
                    .saturating_mul(e.seeds as u64),
            );
            if total > MAX_REALIZATIONS {
                return Err(bad(
                    "seeds",
                    e.seeds.to_string(),
                    &format!(
                        "make the study more than {MAX_REALIZATIONS} realizations (procedures x \
                         k_n x seeds, summed over the ensembles); split it into several studies"
                    ),
                ));
            }
            for p in &procs {
                for &k_n in &e.k_n {
                    let scene = e.scene(*p, k_n, e.first_seed);
                    scene.validate().map_err(|source| SpecError::Scene {
                        ensemble: e.name.clone(),
                        procedure: p.name(),
                        k_n,
                        source,
                    })?;
                }
            }
        }
        if self.ensembles.is_empty() {
            return Err(SpecError::Invalid {
                ensemble: String::new(),
                field: "ensemble",
                value: "none".into(),
                reason: "must have at least one [[ensemble]]".into(),
            });
        }
        Ok(())
    }

    /// Every realization, in the fixed order ensemble, procedure (as
    /// listed), k_n (as listed), seed.
    pub fn realizations(&self) -> Vec<Realization> {
        let mut out = Vec::new();
        for e in &self.ensembles {
            let procs = e.resolved_procedures().unwrap_or_default();
            for p in procs {
                for &k_n in &e.k_n {
                    for s in 0..e.seeds as u64 {
                        let seed = e.first_seed + s;
                        let scene = e.scene(p, k_n, seed);
                        out.push(Realization {
                            index: out.len(),
                            key: format!("{}/{}/kn={}/seed={}", e.name, p.name(), k_n, seed),
                            ensemble: e.name.clone(),
                            scene,
                            measure: e.measure.iter().copied().collect(),
                            sites: e.sites,
                            responses: e.responses.clone(),
                            save_pile: match e.save_piles {
                                SavePiles::None => false,
                                SavePiles::First => s == 0,
                                SavePiles::All => true,
                            },
                        });
                    }
                }
            }
        }
        out
    }
}

/// A procedure name of a spec that names no [`Procedure`] (nor `all`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown procedure {0:?}")]
pub struct UnknownProcedure(pub String);

impl EnsembleSpec {
    /// The procedures, `all` expanded; an error naming the first unknown
    /// name.
    pub fn resolved_procedures(&self) -> Result<Vec<Procedure>, UnknownProcedure> {
        let mut v = Vec::new();
        for name in &self.procedures {
            if name == "all" {
                v.extend(Procedure::all());
            } else {
                v.push(Procedure::parse(name).ok_or_else(|| UnknownProcedure(name.clone()))?);
            }
        }
        Ok(v)
    }

    /// The recipe of one grid point.
    pub fn scene(&self, p: Procedure, k_n: Real, seed: u64) -> Recipe {
        let d = Recipe::default();
        Recipe {
            n: self.n,
            width: self.width,
            k_n,
            friction: p.friction,
            dynamics: p.dynamics,
            init: p.init,
            seed,
            stop_ke: self.stop_ke.unwrap_or(d.stop_ke),
            max_time: self.max_time.unwrap_or(d.max_time),
            finish: self.finish.unwrap_or(d.finish),
            finish_from: self.finish_from,
            // the key is of the viscous procedures; the Newtonian step is
            // velocity Verlet
            integrator: match p.dynamics {
                Dynamics::Viscous => self.integrator.unwrap_or(d.integrator),
                Dynamics::Newtonian => d.integrator,
            },
            ..d
        }
    }
}
