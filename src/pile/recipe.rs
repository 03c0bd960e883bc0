//! The flat description of a pile to make, as scene files, `isopile
//! settle` flags, study records and version-1 pile files spell it.

use serde::{Deserialize, Serialize};

use super::check::{K_N_RANGE, MAX_COORDINATE, MAX_DISKS};
use super::scene::{
    DEFAULT_DRAG, DEFAULT_FINISH_FROM, DEFAULT_IMPLICIT_TOLERANCE, Dynamics, Finish, Init,
    Integration, MAX_STEPS, MIN_IMPLICIT_TOLERANCE, MIN_MASS, Scene, SceneError, SettleParams,
    StopRule, procedure_name,
};
use crate::law::{ContactLaw, Friction};
use crate::math::Real;

/// How to make a pile, in one flat table: the scene (n, width, init,
/// seed), the contact law (k_n, friction and the optional overrides) and
/// the settle knobs, with the optional values left to their defaults.
///
/// This is the file format of a scene: in TOML scene files the keys are
/// these field names, and study records (`records.jsonl`, the `scene` of a
/// record) and version-1 pile files store it as it is. Every field has the
/// paper's default ([`Recipe::default`]). [`Recipe::resolve`] checks it and
/// splits it into the typed parts a settle takes: the [`Scene`], the
/// [`ContactLaw`] ([`Recipe::contact_law`]) and the [`SettleParams`]
/// ([`Recipe::settle_params`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Recipe {
    /// Number of mobile disks N (paper: 400 for structure, 1200 for response).
    pub n: usize,
    /// Width L of the periodic strip in sigma0; also the number of floor
    /// disks (paper: 20 or 60).
    pub width: u32,
    /// Normal stiffness $k_n$ in m0 g / sigma0 (paper: 1e2 .. 1e6).
    pub k_n: Real,
    /// Frictionless or infinite friction.
    pub friction: Friction,
    /// Newtonian or viscous equation of motion.
    pub dynamics: Dynamics,
    /// Initial configuration.
    pub init: Init,
    /// Seed of the random numbers (diameters and random positions).
    pub seed: u64,
    /// Stop when every disk's kinetic energy stays below this, in
    /// m0 g sigma0 (paper: 1e-15).
    pub stop_ke: Real,
    /// Time step in sqrt(sigma0/g); `None` = the rule of [`Recipe::time_step`].
    pub dt: Option<Real>,
    /// Give up (with an error, and no pile) after this simulated time.
    pub max_time: Real,
    /// Tangential stiffness override; default $0.2 k_n$ when frictional.
    pub k_t: Option<Real>,
    /// Normal damping override; default $2\sqrt{k_n}$ Newtonian, 0 viscous.
    pub gamma_n: Option<Real>,
    /// Tangential damping override; default $2\sqrt{k_n}$ Newtonian
    /// frictional, 0 otherwise.
    pub gamma_t: Option<Real>,
    /// Drag coefficient $\gamma$ of the viscous equation in
    /// m0 sqrt(g/sigma0); default [`DEFAULT_DRAG`] (paper Sec. 2).
    pub gamma: Option<Real>,
    /// How settling ends: the quasi-static finish (default) or the DEM
    /// alone.
    pub finish: Finish,
    /// Kinetic energy (m0 g sigma0) below which the finish is tried
    /// (default [`DEFAULT_FINISH_FROM`]).
    pub finish_from: Option<Real>,
    /// Viscous scenes: implicit or explicit steps (default: by friction,
    /// [`Integration::Auto`]).
    pub integrator: Integration,
    /// Local position error per implicit step, sigma0 (default
    /// [`DEFAULT_IMPLICIT_TOLERANCE`]).
    pub implicit_tol: Option<Real>,
}

impl Default for Recipe {
    fn default() -> Self {
        Self {
            n: 400,
            width: 20,
            k_n: 1e4,
            friction: Friction::Frictionless,
            dynamics: Dynamics::Newtonian,
            init: Init::Random,
            seed: 1,
            stop_ke: 1e-15,
            dt: None,
            max_time: 5000.0,
            k_t: None,
            gamma_n: None,
            gamma_t: None,
            gamma: None,
            finish: Finish::Newton,
            finish_from: None,
            integrator: Integration::Auto,
            implicit_tol: None,
        }
    }
}

impl Recipe {
    /// Check every parameter; the first problem is returned.
    pub fn validate(&self) -> Result<(), SceneError> {
        fn bad(
            field: &'static str,
            value: impl std::fmt::Debug,
            reason: impl Into<String>,
        ) -> Result<(), SceneError> {
            // Debug keeps floats short (1e-300, not 0.000...1)
            Err(SceneError::Invalid {
                field,
                value: format!("{value:?}"),
                reason: reason.into(),
            })
        }
        let pos = |x: Real| x.is_finite() && x > 0.0;
        let nonneg = |x: Real| x.is_finite() && x >= 0.0;
        if self.n == 0 {
            return bad(
                "n",
                self.n,
                "must be at least 1 (an empty pile has nothing to settle)",
            );
        }
        if self.width < 3 {
            return bad("width", self.width, "must be at least 3 sigma0");
        }
        if self.width as Real > MAX_COORDINATE {
            return bad("width", self.width, "must be at most 1e6 sigma0");
        }
        if self.n.saturating_add(self.width as usize) > MAX_DISKS {
            return bad(
                "n",
                self.n,
                "must be at most 2e6 minus the width (the most disks isopile handles)",
            );
        }
        let (k_lo, k_hi) = K_N_RANGE;
        if !(self.k_n.is_finite() && (k_lo..=k_hi).contains(&self.k_n)) {
            return bad(
                "k_n",
                self.k_n,
                "must lie in [1e-2, 1e12] m0 g/sigma0 (softer piles overlap by more than a radius, \
                 stiffer ones by less than the round-off of the coordinates)",
            );
        }
        if !(pos(self.stop_ke) && self.stop_ke <= 1.0) {
            return bad(
                "stop_ke",
                self.stop_ke,
                "must be positive and at most 1 m0 g sigma0",
            );
        }
        if !pos(self.max_time) {
            return bad("max_time", self.max_time, "must be positive and finite");
        }
        if let Some(dt) = self.dt {
            if !pos(dt) {
                return bad("dt", dt, "must be positive and finite");
            }
        }
        for (f, v) in [
            ("k_t", self.k_t),
            ("gamma_n", self.gamma_n),
            ("gamma_t", self.gamma_t),
        ] {
            if let Some(v) = v {
                if !(nonneg(v) && v <= k_hi) {
                    return bad(f, v, "must be non-negative and at most 1e12");
                }
            }
        }
        if self.dynamics == Dynamics::Newtonian && self.integrator != Integration::Auto {
            return bad(
                "integrator",
                self.integrator.as_str(),
                "applies to dynamics = \"viscous\" only: the Newtonian step is velocity Verlet",
            );
        }
        if self.dynamics == Dynamics::Viscous {
            // NOTE: with contact dashpots the viscous velocity v = F(v)/gamma
            // is an implicit equation in v, which the explicit step iterates;
            // it diverges whatever dt once the dashpots of a disk add up to
            // its drag gamma. The drag is the viscous scene's damping.
            for (f, v) in [("gamma_n", self.gamma_n), ("gamma_t", self.gamma_t)] {
                if let Some(v) = v.filter(|&v| v != 0.0) {
                    return bad(
                        f,
                        v,
                        "applies to dynamics = \"newtonian\" only: viscous contacts are \
                         undamped, the drag gamma damps the motion (set gamma instead)",
                    );
                }
            }
        }
        match (self.friction, self.k_t) {
            (Friction::Frictional, Some(v)) if v <= 0.0 => {
                return bad(
                    "k_t",
                    v,
                    "must be positive with friction = \"infinite\" (the tangential springs carry \
                     the friction); leave it out for the paper's 0.2 k_n",
                );
            }
            (Friction::Frictionless, Some(v)) if v != 0.0 => {
                return bad(
                    "k_t",
                    v,
                    "applies to frictional scenes only (friction = \"none\" has no tangential \
                     springs)",
                );
            }
            _ => {}
        }
        if let Some(g) = self.gamma {
            if !(pos(g) && g <= 1e6) {
                return bad(
                    "gamma",
                    g,
                    "must be positive and at most 1e6 m0 sqrt(g/sigma0)",
                );
            }
        }
        // A pile of n / width layers loads its bottom contacts with about
        // that many weights: softer than this, they overlap by a radius.
        let layers = self.n as Real / self.width as Real;
        if self.k_n < 2.0 * layers {
            return bad(
                "k_n",
                self.k_n,
                format!(
                    "is too soft for {} layers of disks (n / width): the bottom contacts \
                     would overlap by about a radius; use k_n >= {:.0} m0 g/sigma0",
                    (100.0 * layers).round() / 100.0,
                    (2.0 * layers).ceil()
                ),
            );
        }
        let dt = self.time_step();
        if dt.is_nan() || dt > 1.0 {
            return bad(
                "dt",
                dt,
                "must be at most 1 sqrt(sigma0/g): the step would jump disks through each other",
            );
        }
        if let Some(f) = self.finish_from {
            if !(pos(f) && f <= 1.0) {
                return bad(
                    "finish_from",
                    f,
                    "must be positive and at most 1 m0 g sigma0",
                );
            }
        }
        if let Some(t) = self.implicit_tol {
            if !(MIN_IMPLICIT_TOLERANCE..=0.1).contains(&t) {
                return bad(
                    "implicit_tol",
                    t,
                    format!(
                        "must lie in [{MIN_IMPLICIT_TOLERANCE:e}, 0.1] sigma0 per step (below, \
                         the adaptive step shrinks toward round-off where a disk lands and the \
                         settle crawls; above, a tenth of a disk per step)"
                    ),
                );
            }
        }
        // The implicit step of a frictionless viscous scene adapts (N = 20
        // at k_n = 1e7: about 1200 steps where dt would ask 1e11), so only
        // the fixed explicit step is bounded here; a frictional scene's
        // implicit step falls back to explicit steps at dt.
        let adaptive = self.friction == Friction::Frictionless
            && self
                .integrator
                .is_implicit(self.dynamics, self.friction, self.k_n);
        let steps = self.max_time / dt;
        if steps.is_nan() || (!adaptive && steps > MAX_STEPS) {
            return bad(
                "max_time",
                self.max_time,
                format!(
                    "over dt = {dt:e} (at k_n = {:e}) asks for {steps:.1e} integration steps, more \
                     than the 1e11 isopile runs; lower max_time (a pile settles in 100 to 1000 \
                     time units), or raise dt where it can be set (a scene's `dt`, `--dt`; a \
                     study takes the step of its k_n)",
                    self.k_n
                ),
            );
        }
        Ok(())
    }

    /// The contact law of this scene (paper Sec. 2 defaults, overrides applied).
    ///
    /// Newtonian: $\gamma_n = 2\sqrt{k_n}$, and when frictional $k_t = 0.2 k_n$,
    /// $\gamma_t = 2\sqrt{k_n}$. Viscous: the same springs, $\gamma_n = \gamma_t = 0$.
    /// The law's friction is the recipe's.
    pub fn contact_law(&self) -> ContactLaw {
        let base = match self.friction {
            Friction::Frictionless => ContactLaw::frictionless(self.k_n),
            Friction::Frictional => ContactLaw::frictional(self.k_n),
        };
        let base = match self.dynamics {
            Dynamics::Newtonian => base,
            Dynamics::Viscous => base.undamped(),
        };
        ContactLaw {
            friction: self.friction,
            k_n: self.k_n,
            k_t: self.k_t.unwrap_or(base.k_t),
            gamma_n: self.gamma_n.unwrap_or(base.gamma_n),
            gamma_t: self.gamma_t.unwrap_or(base.gamma_t),
        }
    }

    /// Drag $\gamma$ of the viscous equation (default [`DEFAULT_DRAG`]).
    pub fn drag(&self) -> Real {
        self.gamma.unwrap_or(DEFAULT_DRAG)
    }

    /// Time step: the scene's `dt`, or the default rule
    ///
    /// - Newtonian: $dt = 0.05 \sqrt{m_{min} / k_n}$ with $m_{min} = 0.81 m_0$,
    ///   about 1/60 of the shortest contact period $\pi\sqrt{m_{min}/(2k_n)}$ and
    ///   well inside the stability limit of velocity Verlet with the paper's
    ///   heavy contact damping (overdamped for small disk pairs);
    /// - viscous: $dt = 0.08\,\gamma / k_n$, inside the explicit-Euler limit
    ///   $dt < 2\gamma/\lambda_{max}$ with $\lambda_{max} \lesssim 2 z k_n$
    ///   for the contact stiffness of a disk with z contacts.
    pub fn time_step(&self) -> Real {
        if let Some(dt) = self.dt {
            return dt;
        }
        match self.dynamics {
            Dynamics::Newtonian => 0.05 * (MIN_MASS / self.k_n).sqrt(),
            Dynamics::Viscous => 0.08 * self.drag() / self.k_n,
        }
    }

    /// The paper's procedure name, e.g. `newtonian-random-frictionless`.
    pub fn procedure(&self) -> String {
        procedure_name(self.dynamics, self.init, self.friction)
    }

    /// What to make: n, width, init and seed.
    pub fn scene(&self) -> Scene {
        Scene {
            n: self.n,
            width: self.width,
            init: self.init,
            seed: self.seed,
        }
    }

    /// The settle parameters, defaults resolved: [`Recipe::drag`],
    /// [`Recipe::time_step`], [`DEFAULT_FINISH_FROM`],
    /// [`DEFAULT_IMPLICIT_TOLERANCE`], and the default [`StopRule`] (a
    /// recipe has no key for it).
    pub fn settle_params(&self) -> SettleParams {
        SettleParams {
            dynamics: self.dynamics,
            gamma: self.drag(),
            dt: self.time_step(),
            stop_ke: self.stop_ke,
            max_time: self.max_time,
            stop: StopRule::default(),
            finish: self.finish,
            finish_from: self.finish_from.unwrap_or(DEFAULT_FINISH_FROM),
            integrator: self.integrator,
            implicit_tol: self.implicit_tol.unwrap_or(DEFAULT_IMPLICIT_TOLERANCE),
        }
    }

    /// Check the recipe ([`Recipe::validate`]) and split it into the three
    /// parts a settle takes ([`crate::pile`] names them; `form::settle`
    /// and `dem::settle` take them).
    pub fn resolve(&self) -> Result<(Scene, ContactLaw, SettleParams), SceneError> {
        self.validate()?;
        Ok((self.scene(), self.contact_law(), self.settle_params()))
    }

    /// The recipe that resolves to these parts (every optional value
    /// given; the stop rule is not part of a recipe). Its
    /// [`validate`](Recipe::validate) checks the parts with the limits and
    /// messages of a scene file.
    pub fn from_parts(scene: &Scene, law: &ContactLaw, params: &SettleParams) -> Recipe {
        Recipe {
            n: scene.n,
            width: scene.width,
            k_n: law.k_n,
            friction: law.friction,
            dynamics: params.dynamics,
            init: scene.init,
            seed: scene.seed,
            stop_ke: params.stop_ke,
            dt: Some(params.dt),
            max_time: params.max_time,
            k_t: Some(law.k_t),
            gamma_n: Some(law.gamma_n),
            gamma_t: Some(law.gamma_t),
            gamma: Some(params.gamma),
            finish: params.finish,
            finish_from: Some(params.finish_from),
            integrator: params.integrator,
            implicit_tol: Some(params.implicit_tol),
        }
    }

    /// The recipe version 1 of the pile file stood in for an imported pile
    /// of `n` mobile disks on a strip of width `width` (sigma0) with contact
    /// law `law`: the default recipe with the width rounded to a whole
    /// number (at least 3), the law's k_n and friction.
    ///
    /// Imported piles have no recipe (their origin says where they came
    /// from), but what isopile prints and refuses for them is kept as it
    /// was: the tables give them this recipe's seed (1; their procedure is
    /// `imported-<format>-<friction>`, [`Pile::procedure`](super::Pile::procedure)), the slow push takes
    /// its dynamics and time step, and the pile check holds them to its
    /// limits (a k_n too soft for the pile's layers is refused).
    pub fn for_import(n: usize, width: Real, law: &ContactLaw) -> Recipe {
        Recipe {
            n,
            width: width.round().clamp(3.0, MAX_COORDINATE) as u32,
            k_n: law.k_n,
            friction: law.friction,
            ..Recipe::default()
        }
    }
}
