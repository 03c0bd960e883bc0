use serde::{Deserialize, Serialize};

use super::check::{K_N_RANGE, MAX_COORDINATE, MAX_DISKS};
use crate::law::{ContactLaw, Friction};
use crate::math::Real;

/// Equation of motion used to form the pile (paper eqs. 1-2).
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    PartialOrd,
    Ord,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Dynamics {
    /// $m \ddot x = F$ with damped contacts.
    #[value(help = None::<&str>)]
    Newtonian,
    /// $\gamma \dot x = F$ with undamped contacts.
    #[value(help = None::<&str>)]
    Viscous,
}

/// Initial configuration (paper Sec. 3, Fig. 1).
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    PartialOrd,
    Ord,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Init {
    /// Random non-overlapping positions at area fraction about 0.6.
    #[value(help = None::<&str>)]
    Random,
    /// Triangular lattice of lattice constant sigma0, random diameters.
    #[value(help = None::<&str>)]
    Lattice,
}

impl Dynamics {
    /// Scene-file spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Dynamics::Newtonian => "newtonian",
            Dynamics::Viscous => "viscous",
        }
    }
}

impl Init {
    /// Scene-file spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Init::Random => "random",
            Init::Lattice => "lattice",
        }
    }
}

/// How a settle ends once the pile is nearly at rest.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Finish {
    /// The quasi-static finish: once every disk's kinetic energy stays
    /// below `finish_from`, solve the static equilibrium of the contact
    /// network by Newton's method (the analytic stiffness), and check that
    /// the network did not change; the DEM goes on if it did.
    #[default]
    #[value(
        help = "Newton on the static equilibrium of the contact network once the DEM's kinetic energy stays below --finish-from"
    )]
    Newton,
    /// The DEM alone, to `stop_ke` (the paper's procedure).
    #[value(help = "The DEM alone, to --stop-ke")]
    None,
}

impl Finish {
    /// Scene-file spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Finish::Newton => "newton",
            Finish::None => "none",
        }
    }
}

/// Smallest k_n (m0 g/sigma0) at which [`Integration::Auto`] steps
/// frictionless viscous scenes implicitly.
pub const IMPLICIT_MIN_K_N: Real = 1e4;

/// How the viscous equation is integrated (Newtonian scenes always use
/// velocity Verlet).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Integration {
    /// Implicit for frictionless viscous scenes with $k_n \ge$
    /// [`IMPLICIT_MIN_K_N`], explicit otherwise. Below it the explicit
    /// step ($0.08\,\gamma/k_n$) is long enough that the implicit one does
    /// not pay (N = 400: at k_n = 1e3 about 1.3 s explicit against 3.2 s
    /// implicit; at 1e4 the implicit step is 2x faster, at 1e5 10x). For
    /// frictional scenes an infinite-friction contact's tangential force
    /// jumps to zero as it opens, so the implicit step's Newton solve has no
    /// continuous residual to converge on and falls back to explicit steps
    /// anyway.
    #[default]
    #[value(help = "Implicit for frictionless viscous scenes with k_n >= 1e4, else explicit")]
    Auto,
    /// Backward Euler with an adaptive step, a Newton solve of
    /// $(\gamma/dt) I + K$ per step.
    #[value(help = "Backward Euler with an adaptive step (viscous scenes)")]
    Implicit,
    /// Explicit Euler at the fixed step `dt` (for checks; it needs
    /// $dt \lesssim \gamma/(z k_n)$).
    #[value(help = "Explicit Euler at the fixed --dt (for checks)")]
    Explicit,
}

impl Integration {
    /// Whether a scene of this dynamics, friction and stiffness steps
    /// implicitly.
    pub fn is_implicit(self, dynamics: Dynamics, friction: Friction, k_n: Real) -> bool {
        dynamics == Dynamics::Viscous
            && match self {
                Integration::Auto => friction == Friction::Frictionless && k_n >= IMPLICIT_MIN_K_N,
                Integration::Implicit => true,
                Integration::Explicit => false,
            }
    }

    /// Scene-file spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Integration::Auto => "auto",
            Integration::Implicit => "implicit",
            Integration::Explicit => "explicit",
        }
    }
}

/// Default [`Scene::finish_from`]: the finish is tried once every disk's
/// kinetic energy stays below 1e-9 m0 g sigma0. At k_n = 1e6 the contact
/// network has frozen by then (issue 12: the same 800 contacts from 1e-9
/// down to 1e-15), and the DEM would spend three quarters of its steps
/// creeping from there to 1e-15.
pub const DEFAULT_FINISH_FROM: Real = 1e-9;

/// How to make a pile: the procedure, the parameters and the seed.
///
/// Every field has the paper's default ([`Scene::default`]); the optional
/// ones are resolved by [`Scene::contact_law`], [`Scene::drag`] and
/// [`Scene::time_step`]. In TOML scene files, keys are these field names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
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
    /// Time step in sqrt(sigma0/g); `None` = the rule of [`Scene::time_step`].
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
    /// m0 sqrt(g/sigma0); default 5 (paper Sec. 2).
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

/// Default [`Scene::implicit_tol`]: 3e-4 sigma0 per step. Measured on
/// N = 400 frictionless viscous piles at k_n = 1e4, 10 seeds: mean z 4.0198
/// +- 0.0055 at 1e-3 against 4.0020 +- 0.0033 explicit (2.8 standard errors
/// of the difference apart), 4.0098 +- 0.0043 at 3e-4 (1.4), for about
/// the same time.
pub const DEFAULT_IMPLICIT_TOLERANCE: Real = 3e-4;

impl Default for Scene {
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

/// A scene whose parameters cannot make a pile.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A parameter outside its range.
    #[error("scene field `{field}` {reason}, got {value}")]
    Invalid {
        /// Field name, as in the scene file.
        field: &'static str,
        /// The offending value.
        value: String,
        /// What it must be.
        reason: String,
    },
}

/// Smallest mass of a mobile disk, $m_0 (0.9)^2$.
pub(crate) const MIN_MASS: Real = 0.81;

/// Most integration steps a scene may ask for, `max_time / dt`: $10^{11}$,
/// about a week of one core for N = 400. The default guard of the paper's
/// stiffest scene (viscous, $k_n = 10^6$: `max_time` 5000 at
/// $dt = 4 \times 10^{-7}$) is $1.25 \times 10^{10}$; a step count beyond the
/// limit is a mistake in `dt` or `max_time`, refused before any work starts.
pub const MAX_STEPS: Real = 1e11;

impl Scene {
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
                    "is too soft for {layers:.0} layers of disks (n / width): the bottom contacts \
                     would overlap by about a radius; use k_n >= {:.0} m0 g/sigma0",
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
            if !(pos(t) && t <= 0.1) {
                return bad(
                    "implicit_tol",
                    t,
                    "must be positive and at most 0.1 sigma0 (a tenth of a disk per step)",
                );
            }
        }
        let steps = self.max_time / dt;
        if steps.is_nan() || steps > MAX_STEPS {
            return bad(
                "max_time",
                self.max_time,
                format!(
                    "over dt = {dt:e} (at k_n = {:e}) asks for {steps:.1e} integration steps, more \
                     than the 1e11 isopile runs; lower max_time (a pile settles in 100 to 1000 \
                     time units) or raise dt",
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
            k_n: self.k_n,
            k_t: self.k_t.unwrap_or(base.k_t),
            gamma_n: self.gamma_n.unwrap_or(base.gamma_n),
            gamma_t: self.gamma_t.unwrap_or(base.gamma_t),
        }
    }

    /// Drag $\gamma$ of the viscous equation (default 5 m0 sqrt(g/sigma0)).
    pub fn drag(&self) -> Real {
        self.gamma.unwrap_or(5.0)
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
        let f = match self.friction {
            Friction::Frictionless => "frictionless",
            Friction::Frictional => "frictional",
        };
        format!("{}-{}-{}", self.dynamics.as_str(), self.init.as_str(), f)
    }
}
