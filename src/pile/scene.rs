use serde::{Deserialize, Serialize};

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

/// Default [`SettleParams::finish_from`] (and [`Recipe::finish_from`]):
/// the finish is tried once every disk's kinetic energy stays below 1e-9
/// m0 g sigma0. At k_n = 1e6 the contact network has frozen by then
/// (issue 12: the same 800 contacts from 1e-9 down to 1e-15), and the DEM
/// would spend three quarters of its steps creeping from there to 1e-15.
///
/// [`Recipe::finish_from`]: super::Recipe::finish_from
pub const DEFAULT_FINISH_FROM: Real = 1e-9;

/// Default [`SettleParams::implicit_tol`]: 3e-4 sigma0 per step. Measured
/// on N = 400 frictionless viscous piles at k_n = 1e4, 10 seeds: mean z
/// 4.0198 +- 0.0055 at 1e-3 against 4.0020 +- 0.0033 explicit (2.8 standard
/// errors of the difference apart), 4.0098 +- 0.0043 at 3e-4 (1.4), for
/// about the same time.
pub const DEFAULT_IMPLICIT_TOLERANCE: Real = 3e-4;

/// Smallest [`SettleParams::implicit_tol`] a scene may ask for, sigma0 per
/// step. The step follows a landing disk with a length in proportion to
/// the tolerance, so the cost grows without bound as it falls: N = 10,
/// L = 4, k_n = 1e5 settled in 0.3 s at 1e-8, 1.8 s at 1e-10, 21 s at
/// 1e-12, and did not end at 1e-20.
pub const MIN_IMPLICIT_TOLERANCE: Real = 1e-8;

/// Default drag [`SettleParams::gamma`] of the viscous equation, 5
/// m0 sqrt(g/sigma0) (paper Sec. 2).
pub const DEFAULT_DRAG: Real = 5.0;

/// What pile to make: how many disks, how wide a strip, where they start
/// and the seed of the random numbers. The contact law
/// ([`ContactLaw`]) and the settle knobs ([`SettleParams`]) are apart;
/// the three come together from a scene file as a
/// [`Recipe`](super::Recipe).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Number of mobile disks N (paper: 400 for structure, 1200 for response).
    pub n: usize,
    /// Width L of the periodic strip in sigma0; also the number of floor
    /// disks (paper: 20 or 60).
    pub width: u32,
    /// Initial configuration.
    pub init: Init,
    /// Seed of the random numbers (diameters and random positions).
    pub seed: u64,
}

impl Default for Scene {
    /// The paper's structure scene: N = 400 on a strip of width 20, random
    /// start, seed 1.
    fn default() -> Self {
        Self {
            n: 400,
            width: 20,
            init: Init::Random,
            seed: 1,
        }
    }
}

/// When a pile counts as settled.
///
/// Every disk's kinetic energy must stay below the threshold at
/// `checks_in_a_row` consecutive checks spaced by `check_interval` of
/// simulated time, so a slow collective oscillation that passes the test
/// for an instant does not stop the run (PHYSICS.md § The pile).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopRule {
    /// Simulated time between checks (sqrt(sigma0/g)).
    pub check_interval: Real,
    /// Consecutive checks that must pass.
    pub checks_in_a_row: u32,
}

impl Default for StopRule {
    /// Checks every 0.5 time units, 8 in a row: 4 time units below the
    /// threshold, longer than the period of the slowest vertical mode of a
    /// 20-layer pile at k_n >= 1e3 (about $2\pi \cdot 20/\sqrt{k_n}$).
    fn default() -> Self {
        Self {
            check_interval: 0.5,
            checks_in_a_row: 8,
        }
    }
}

impl StopRule {
    /// Refuse a rule that cannot tell a settled pile: a check interval that
    /// is not positive and finite, or no check at all (`checks_in_a_row`
    /// 0 would stop at once, with the disks still falling).
    pub fn validate(&self) -> Result<(), SceneError> {
        if !(self.check_interval.is_finite() && self.check_interval > 0.0) {
            return Err(SceneError::Invalid {
                field: "stop.check_interval",
                value: format!("{:?}", self.check_interval),
                reason: "must be positive and finite".into(),
            });
        }
        if self.checks_in_a_row == 0 {
            return Err(SceneError::Invalid {
                field: "stop.checks_in_a_row",
                value: "0".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }

    /// The rule in words, as recorded in the pile file.
    pub fn describe(&self, stop_ke: Real) -> String {
        format!(
            "max per-disk kinetic energy (translational + rotational) < {stop_ke:e} m0 g sigma0 \
             at {} consecutive checks spaced {} sqrt(sigma0/g)",
            self.checks_in_a_row, self.check_interval
        )
    }
}

/// How a pile is settled: the equation of motion, the step, when to stop
/// and how to end. Every value is resolved (no "default" left to look up):
/// [`Recipe::resolve`](super::Recipe::resolve) fills in the paper's
/// defaults from a scene file, and a pile file records these values as
/// they were used.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleParams {
    /// Newtonian or viscous equation of motion.
    pub dynamics: Dynamics,
    /// Drag coefficient $\gamma$ of the viscous equation, m0
    /// sqrt(g/sigma0) (paper: [`DEFAULT_DRAG`]; not read by Newtonian
    /// settles).
    pub gamma: Real,
    /// Time step, sqrt(sigma0/g): the fixed step of the explicit
    /// integrators, the first step of the implicit one (the rule of
    /// [`Recipe::time_step`](super::Recipe::time_step) by default).
    pub dt: Real,
    /// Stop when every disk's kinetic energy stays below this, m0 g sigma0
    /// (paper: 1e-15), by the rule `stop`.
    pub stop_ke: Real,
    /// Give up (with an error, and no pile) after this simulated time,
    /// sqrt(sigma0/g).
    pub max_time: Real,
    /// How the kinetic-energy thresholds must hold: checks spaced in time,
    /// so many in a row.
    pub stop: StopRule,
    /// How settling ends: the quasi-static finish or the DEM alone.
    pub finish: Finish,
    /// Kinetic energy (m0 g sigma0) below which the finish is tried
    /// (default [`DEFAULT_FINISH_FROM`]; not read by [`Finish::None`]).
    pub finish_from: Real,
    /// Viscous settles: implicit or explicit steps ([`Integration::Auto`]:
    /// by friction and stiffness).
    pub integrator: Integration,
    /// Local position error per implicit step, sigma0 (default
    /// [`DEFAULT_IMPLICIT_TOLERANCE`]; read by implicit settles only).
    pub implicit_tol: Real,
}

impl SettleParams {
    /// Whether a settle of these parameters with contact law `law` steps
    /// the viscous equation implicitly ([`Integration::is_implicit`]).
    pub fn is_implicit(&self, law: &ContactLaw) -> bool {
        self.integrator
            .is_implicit(self.dynamics, law.friction, law.k_n)
    }
}

/// The paper's procedure name `dynamics-init-friction`, e.g.
/// `newtonian-random-frictionless`.
pub fn procedure_name(dynamics: Dynamics, init: Init, friction: Friction) -> String {
    let f = match friction {
        Friction::Frictionless => "frictionless",
        Friction::Frictional => "frictional",
    };
    format!("{}-{}-{}", dynamics.as_str(), init.as_str(), f)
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
