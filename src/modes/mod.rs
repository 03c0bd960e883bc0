//! Soft modes of a pile: the lowest eigenpairs of its stiffness.
//!
//! Reads a [`Pile`]; builds its network and $K_{ff}$ exactly as
//! [`crate::response`] does (same rattler rule, same tangential and
//! prestress choices), and produces [`Modes`]: the lowest eigenpairs of
//!
//! - $K_{ff}\, v = \lambda\, v$ (`Mass::Off`; $\lambda$ in m0 g / sigma0),
//! - or $K_{ff}\, v = \omega^2 M v$ (`Mass::On`, the default), with $M$ the
//!   diagonal of the disks' masses $m_i$ (on $u_x$, $u_y$) and moments of
//!   inertia $I_i = m_i R_i^2 / 2$ (on $\theta$), so $\omega$ is an angular
//!   frequency in $\sqrt{g/\sigma_0}$ and $\lambda = \omega^2$,
//!
//! both solved as the standard problem of $A = M^{-1/2} K M^{-1/2}$. Entry
//! point: [`soft_modes`]. Next stage: the reports ([`crate::report`] writes
//! `modes.csv`, the shapes as VTK and the density of states).
//!
//! Two solvers, cross-checked in the tests: a dense self-adjoint
//! eigendecomposition of $A$ (faer; every eigenvalue, so the density of
//! states too) up to [`DENSE_MAX_DOFS`], and above it shift-invert
//! Lanczos ([`lanczos`]) on the sparse $LDL^\top$ of $K - \sigma M$, whose
//! largest eigenvalues $\theta = 1/(\lambda - \sigma)$ are the lowest
//! $\lambda$. The shift $\sigma < 0$ is lowered until the factorization has
//! no negative pivot, so by Sylvester's law of inertia no eigenvalue lies
//! below it, and the count of negative pivots of $K - \tau M$ just above
//! the highest mode found checks that none was skipped.
//!
//! For each mode $v$ (normalized $v^\top M v = 1$; mass off: $M = 1$):
//! - the participation ratio $P = (\sum_i w_i)^2 / (N \sum_i w_i^2)$ with
//!   $w_i$ the share of disk i in $v^\top M v$ and $N$ the non-rattler
//!   disks: 1 for a mode that moves every disk alike, $1/N$ for one disk;
//! - the shares of $u_x$, $u_y$ and $\theta$ in $v^\top M v$ (they add to 1);
//! - its overlap with the push response $d$ of the chosen site
//!   ($K d = f$, [`crate::response::push_floor_disk`]): in the
//!   $M$-orthonormal basis of all modes $d = \sum_k c_k v_k$ with
//!   $c_k = v_k^\top M d$, and the mode carries the fraction
//!   $c_k^2 / (d^\top M d)$ of $d$ (all modes together carry 1). For a
//!   symmetric $K$, $c_k = v_k^\top f / \lambda_k$, so soft modes dominate
//!   (for an unsymmetric $K$, frictional with prestress, the modes are
//!   those of $(K + K^\top)/2$ and only $c_k = v_k^\top M d$ holds).
//!
//! Each eigenvalue is the Rayleigh quotient $\lambda = v^\top K v / v^\top
//! M v$ of its computed vector (both solvers), and its `residual`
//! $\|A y - \lambda y\| / \max(|\lambda|, \lambda_0)$ of the unit vector
//! $y = M^{1/2} v$ bounds its relative error: $A$ is symmetric, so some
//! eigenvalue of $A$ lies within $\|A y - \lambda y\|$ of $\lambda$
//! ($\lambda_0$ is the zero threshold below, in $\lambda$ units).
//!
//! Zero and negative eigenvalues are reported, never dropped: a zero
//! eigenvalue is a floppy mode left in the system, a negative one an
//! instability of the prestressed pile. A floppy mode is a null vector of
//! $K$ whatever the masses, so the sign is read off $K$ alone, by the
//! Euclidean Rayleigh quotient of the displacement field,
//! $\kappa = v^\top K v / v^\top v$ (same sign as $\lambda$): the mode is
//! zero when $|\kappa| \le \kappa_0 = $ `zero_tol` $\max_q K_{qq}$, negative
//! when $\kappa < -\kappa_0$. In $\lambda$ units the threshold of a mode
//! is $\lambda_0 = \kappa_0\, v^\top v / v^\top M v$ (with equal masses
//! $m$: $\kappa_0 / m \approx$ `zero_tol` $\lambda_{scale}$, with
//! $\lambda_{scale} = \max_q K_{qq} / M_{qq}$). The dense solver classifies
//! every eigenvector so (spectrum counts, density of states); Lanczos
//! classifies the modes it finds, and counts the negative eigenvalues of
//! the whole spectrum by Sylvester from the pivots of $K$ (also free of
//! $M$: $A$ and $K$ are congruent), not the zero ones.
//!
//! Masses far apart make $A$ badly scaled: a dense solve resolves its
//! eigenvalues to about $10^{-16} \lambda_{scale}$ absolute, so one very
//! light disk costs the low modes digits. [`Modes::scaling`] says so when
//! the lowest non-zero eigenvalue found is below [`SCALING_WARN`]
//! $\lambda_{scale}$; a mass or moment of inertia below the round-off of
//! the largest ($M$ singular in double precision) is refused
//! ([`ModesError::MassRange`]), and a non-finite eigenpair is an error
//! ([`ModesError::NonFinite`]), never a result.
//!
//! An unsymmetric $K$ (tangential prestress) has the
//! modes of its symmetric part $(K + K^\top)/2$, which governs the elastic
//! energy $\frac12 q^\top K q$; [`Modes::asymmetry`] says how large the
//! neglected part is.

pub mod lanczos;

use std::sync::Arc;
use std::time::{Duration, Instant};

use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

use crate::math::Real;
use crate::network::{ContactNetwork, NetworkError};
use crate::pile::Pile;
use crate::response::{ResponseError, ResponseParams, Site, push_floor_disk, sites};
use crate::solve::{self, SolveError, SolveParams};
use crate::stiffness::{self, Component, DofMap, StiffnessError, StiffnessParams};

/// Whether the disks' inertia enters the eigenproblem (`isopile modes
/// --mass`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Mass {
    /// $K v = \omega^2 M v$ (vibration modes).
    #[default]
    #[value(help = "K v = omega^2 M v (masses and moments of inertia)")]
    On,
    /// $K v = \lambda v$ (stiffness modes).
    #[value(help = "K v = lambda v")]
    Off,
}

/// Which eigensolver (`isopile modes --solver`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum EigenSolver {
    /// Dense up to [`DENSE_MAX_DOFS`] dofs (and up to
    /// [`DENSE_MANY_MODES_MAX_DOFS`] when a tenth of the modes or more are
    /// asked for), Lanczos above.
    #[default]
    #[value(
        help = "Dense up to 2500 dofs (10000 for a tenth of the modes or more), shift-invert Lanczos above"
    )]
    Auto,
    /// Dense self-adjoint eigendecomposition (all eigenpairs).
    Dense,
    /// Shift-invert Lanczos on the sparse factorization.
    Lanczos,
}

/// [`EigenSolver::Auto`] is dense up to this many dofs, so the bundled
/// frictionless N = 1200 piles (2400 dofs, about 5 s dense on one core)
/// get their density of states; the frictional ones (3600 dofs, about 15
/// s dense, 0.1 s by Lanczos) go to Lanczos unless asked.
pub const DENSE_MAX_DOFS: usize = 2500;

/// [`EigenSolver::Auto`] is dense also up to this many dofs when at least a
/// tenth of the modes are asked for, where shift-invert Lanczos, whose cost
/// grows with the square of the count, is slower than the dense solver
/// (frictional N = 1200, 3600 dofs, `--count 10000`: 155 s against 10 s).
pub const DENSE_MANY_MODES_MAX_DOFS: usize = 10_000;

/// [`Modes::scaling`] warns when the lowest non-zero $|\lambda|$ found is
/// below this fraction of $\lambda_{scale} = \max_q K_{qq} / M_{qq}$: the
/// round-off of the dense solve ($\sim 10^{-16} \lambda_{scale}$) is then
/// more than $10^{-8}$ of it (the bundled piles sit at $3 \cdot 10^{-6}$ to
/// $2 \cdot 10^{-4}$).
pub const SCALING_WARN: Real = 1e-8;

/// Knobs of [`soft_modes`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModesParams {
    /// Number of lowest eigenpairs (default 10).
    pub count: usize,
    /// Mass matrix on (default) or off.
    pub mass: Mass,
    /// Tangential springs and prestress, as for `respond`.
    pub stiffness: StiffnessParams,
    /// Dense, Lanczos, or by size (default).
    pub solver: EigenSolver,
    /// Push site of the response $d$ the modes are compared with (one site).
    pub site: Site,
    /// Ordering and pivot checks of the sparse factorizations.
    pub solve: SolveParams,
    /// A mode is zero when $|\kappa| \le$ `zero_tol` $\max_q K_{qq}$, with
    /// $\kappa = v^\top K v / v^\top v$ its Euclidean Rayleigh quotient
    /// (independent of $M$). Default 1e-10, a little above the round-off of
    /// a dense solve ($\sim 10^{-13}$ of the largest eigenvalue).
    pub zero_tol: Real,
    /// Lanczos: a Ritz pair is converged at relative residual `tol`
    /// (default 1e-10; the Rayleigh quotient that gives $\lambda$ is then
    /// accurate to about its square).
    pub tol: Real,
    /// Bins of the density of states (default 40).
    pub dos_bins: usize,
}

impl Modes {
    /// The warning `modes` and `draw --what mode` print when $K$ is
    /// indefinite (negative eigenvalues, in the whole spectrum where it was
    /// counted, else among the modes found): the pile is unstable under its
    /// prestress, so its soft modes are not those of a static pile.
    pub fn indefinite_warning(&self) -> Option<String> {
        let found = self
            .modes
            .iter()
            .filter(|m| m.kind == ModeKind::Negative)
            .count();
        let (n, where_) = match self.spectrum_negative {
            Some(n) if n >= found => (n, "in the whole spectrum"),
            _ => (found, "among the modes found"),
        };
        (n > 0).then(|| {
            format!(
                "the stiffness matrix is indefinite: {n} negative eigenvalue(s) {where_}; the \
                 pile is unstable under {}, so these are not the modes of a static pile \
                 (compare with --prestress off)",
                if self.prestress {
                    "its prestress"
                } else {
                    "its load"
                }
            )
        })
    }
}

impl ModesParams {
    /// Refuse knobs that would hide what the modes say: no mode asked for,
    /// no bin, a zero or convergence tolerance that is NaN, negative or
    /// not finite (a NaN `zero_tol` called every floppy mode positive).
    pub fn validate(&self) -> Result<(), ModesError> {
        let bad = |field: &'static str, value: String, reason: &'static str| {
            Err(ModesError::Param {
                field,
                value,
                reason,
            })
        };
        if self.count == 0 {
            return bad("count", "0".into(), "must be at least 1");
        }
        if self.dos_bins == 0 {
            return bad("dos_bins", "0".into(), "must be at least 1");
        }
        if !(self.zero_tol.is_finite() && self.zero_tol >= 0.0) {
            return bad(
                "zero_tol",
                format!("{:?}", self.zero_tol),
                "must be finite and non-negative",
            );
        }
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return bad(
                "tol",
                format!("{:?}", self.tol),
                "must be finite and positive",
            );
        }
        self.solve.validate().map_err(ModesError::Solve)
    }
}

impl Default for ModesParams {
    fn default() -> Self {
        Self {
            count: 10,
            mass: Mass::On,
            stiffness: StiffnessParams::default(),
            solver: EigenSolver::Auto,
            site: Site::Center,
            solve: SolveParams::default(),
            zero_tol: 1e-10,
            tol: 1e-10,
            dos_bins: 40,
        }
    }
}

/// The sign of an eigenvalue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    /// $\kappa < -$ `zero_tol` $\max_q K_{qq}$: unstable under the prestress.
    Negative,
    /// $|\kappa| \le$ `zero_tol` $\max_q K_{qq}$: a floppy mode.
    Zero,
    /// A stable mode.
    Positive,
}

impl ModeKind {
    /// The kind of a mode of Euclidean Rayleigh quotient `kappa`
    /// ($v^\top K v / v^\top v$) at threshold `zero` ($\kappa_0$).
    pub fn of(kappa: Real, zero: Real) -> Self {
        if kappa < -zero {
            ModeKind::Negative
        } else if kappa <= zero {
            ModeKind::Zero
        } else {
            ModeKind::Positive
        }
    }

    /// `negative`, `zero` or `positive`.
    pub fn as_str(self) -> &'static str {
        match self {
            ModeKind::Negative => "negative",
            ModeKind::Zero => "zero",
            ModeKind::Positive => "positive",
        }
    }
}

/// One eigenpair.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// $\lambda$ ($= \omega^2$ with mass on): the Rayleigh quotient
    /// $v^\top K v / v^\top M v$.
    pub eigenvalue: Real,
    /// $\kappa = v^\top K v / v^\top v$, free of $M$ (= $\lambda$ with mass
    /// off).
    pub stiffness_quotient: Real,
    /// Its sign, from $\kappa$.
    pub kind: ModeKind,
    /// Participation ratio $P \in [1/N, 1]$.
    pub participation: Real,
    /// Shares of $u_x$, $u_y$, $\theta$ in $v^\top M v$.
    pub share: [Real; 3],
    /// $c = v^\top M d$ (`None` without a push response).
    pub push_coefficient: Option<Real>,
    /// $c^2 / (d^\top M d)$: the fraction of $d$ this mode carries.
    pub push_overlap: Option<Real>,
    /// Relative error bound $\|A y - \lambda y\| / \max(|\lambda|,
    /// \lambda_0)$ of the unit vector $y = M^{1/2} v$: some eigenvalue of
    /// $A$ lies within `residual` $\max(|\lambda|, \lambda_0)$ of
    /// $\lambda$, with $\lambda_0 =$ `zero_tol` $\max_q K_{qq}\, v^\top v /
    /// v^\top M v$ the zero threshold of this shape.
    pub residual: Real,
    /// $(v_x, v_y, v_\theta)$ per mobile disk (0 for rattlers),
    /// normalized $v^\top M v = 1$.
    pub shape: Vec<[Real; 3]>,
}

/// How the eigenpairs were found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolverUsed {
    /// Dense eigendecomposition.
    Dense,
    /// Shift-invert Lanczos.
    Lanczos {
        /// The shift $\sigma$ (below every eigenvalue).
        shift: Real,
        /// Restarts.
        restarts: usize,
        /// Solves with the factorization.
        matvecs: usize,
        /// Sylvester count: eigenvalues below the check point just above
        /// the highest mode found (equal to the mode count when none was
        /// skipped).
        below_check: usize,
    },
}

/// The push response the modes are compared with.
#[derive(Clone, Debug, PartialEq)]
pub struct PushOverlap {
    /// The pushed floor disk.
    pub site: u32,
    /// $\sqrt{d^\top M d}$.
    pub norm: Real,
    /// Fraction of $d$ carried by the computed modes together.
    pub captured: Real,
}

/// Why the modes have no push overlap ([`Modes::push`]).
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NoPush {
    /// The push response failed (shared: [`Modes`] is `Clone`).
    #[error(transparent)]
    Response(Arc<ResponseError>),
    /// The pushed floor disk moves nothing.
    #[error(
        "the push of floor disk {site} moves nothing: it touches no mobile disk, or only rattlers"
    )]
    MovesNothing {
        /// The floor disk.
        site: u32,
    },
    /// The response has no field for the site.
    #[error("no push response")]
    NoResponse,
}

/// A histogram of the density of states in $\omega = \sqrt\lambda$.
#[derive(Clone, Debug, PartialEq)]
pub struct Dos {
    /// Bin edges in $\omega$ (`counts.len() + 1` of them, from 0).
    pub edges: Vec<Real>,
    /// Eigenvalues per bin (positive ones only).
    pub counts: Vec<usize>,
    /// Zero eigenvalues (not binned).
    pub n_zero: usize,
    /// Negative eigenvalues (not binned).
    pub n_negative: usize,
}

/// Wall times of the stages.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModesTimings {
    /// Network and assembly.
    pub assembly: Duration,
    /// Eigensolver (factorizations included).
    pub eigen: Duration,
    /// The push response.
    pub push: Duration,
}

/// The soft modes of a pile.
#[derive(Clone, Debug)]
pub struct Modes {
    /// The lowest eigenpairs, ascending.
    pub modes: Vec<Mode>,
    /// $N_{dof}$.
    pub n_dof: usize,
    /// Mass on or off.
    pub mass: Mass,
    /// Dense or Lanczos, and how Lanczos went.
    pub solver: SolverUsed,
    /// Tangential springs on.
    pub frictional: bool,
    /// Geometric part on.
    pub prestress: bool,
    /// Whether $K_{ff}$ is symmetric.
    pub symmetric: bool,
    /// $\|K - K^\top\|_F / \|K + K^\top\|_F$ (0 when symmetric).
    pub asymmetry: Real,
    /// $\lambda_{scale} = \max_q K_{qq} / M_{qq}$.
    pub lambda_scale: Real,
    /// The zero threshold $\kappa_0 =$ `zero_tol` $\max_q K_{qq}$ of
    /// [`Mode::stiffness_quotient`].
    pub zero_threshold: Real,
    /// Negative eigenvalues in the whole spectrum (dense: $\kappa <
    /// -\kappa_0$ counted over all eigenvectors; Lanczos: Sylvester's count
    /// from the pivots of $K$), `None` when $K$ is singular and the count
    /// is not defined by the pivots.
    pub spectrum_negative: Option<usize>,
    /// Zero eigenvalues ($|\kappa| \le \kappa_0$) in the whole spectrum
    /// (dense only).
    pub spectrum_zero: Option<usize>,
    /// Set when the mass-weighted problem is badly scaled (see
    /// [`SCALING_WARN`]).
    pub scaling: Option<MassScaling>,
    /// The push response, or why there is none.
    pub push: Result<PushOverlap, NoPush>,
    /// Density of states (dense only).
    pub dos: Option<Dos>,
    /// Rattlers (not in the system).
    pub rattlers: Vec<u32>,
    /// Numbering of the dofs.
    pub dofs: DofMap,
    /// Stage times.
    pub timings: ModesTimings,
}

/// The warning of a badly scaled mass-weighted problem: the lowest non-zero
/// eigenvalue found is below [`SCALING_WARN`] $\lambda_{scale}$.
#[derive(Clone, Debug, PartialEq)]
pub struct MassScaling {
    /// The mobile disk of the largest $K_{qq} / M_{qq}$.
    pub disk: u32,
    /// Its mass.
    pub mass: Real,
    /// Its radius.
    pub radius: Real,
    /// The median mass of the disks in the system.
    pub median_mass: Real,
    /// $\lambda_{scale} = \max_q K_{qq} / M_{qq}$ (reached at `disk`).
    pub lambda_scale: Real,
    /// The lowest non-zero $|\lambda|$ found.
    pub lowest: Real,
}

impl std::fmt::Display for MassScaling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "K v = omega^2 M v is badly scaled: lambda_scale = max K_qq / M_qq = {:.3e} at mobile disk {} \
             (mass {:.3e}, radius {:.3e}; median mass {:.3e}) is {:.1e} times the lowest non-zero eigenvalue \
             found ({:.6e}): the round-off of the solve, of order 1e-16 lambda_scale, is {:.1e} of it, so the \
             low eigenvalues may keep only a few digits (each mode's residual bounds its relative error); \
             check the masses' units, or use --mass off",
            self.lambda_scale,
            self.disk,
            self.mass,
            self.radius,
            self.median_mass,
            self.lambda_scale / self.lowest,
            self.lowest,
            Real::EPSILON * self.lambda_scale / self.lowest,
        )
    }
}

/// Why the modes could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModesError {
    /// A knob of [`ModesParams`] outside its range.
    #[error("modes parameter {field} = {value} {reason}")]
    Param {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The stiffness could not be assembled.
    #[error(transparent)]
    Stiffness(#[from] StiffnessError),
    /// A shifted factorization failed.
    #[error("shift-invert factorization of K - sigma M: {0}")]
    Solve(#[from] SolveError),
    /// The push site is `all`: the overlap needs one site.
    #[error("the push overlap needs one site, not all: name a floor disk or `center`")]
    AllSites,
    /// The push site is not a floor disk.
    #[error(transparent)]
    Site(ResponseError),
    /// The dense eigensolver failed.
    #[error("dense eigendecomposition did not converge")]
    Dense,
    /// A mass or moment of inertia of the system is at or below the
    /// round-off of the largest one: $M$ is singular in double precision.
    #[error(
        "mobile disk {disk} (mass {mass:e}, radius {radius:e}) has a mass or moment of inertia {ratio:.1e} times \
         the largest in the system, below double-precision round-off: K v = omega^2 M v cannot be resolved; \
         check the masses' units, or use --mass off"
    )]
    MassRange {
        /// The mobile disk of the smallest mass or moment of inertia.
        disk: u32,
        /// Its mass.
        mass: Real,
        /// Its radius.
        radius: Real,
        /// Its smallest $M_{qq}$ over the largest.
        ratio: Real,
    },
    /// A number of the eigenproblem over- or underflowed.
    #[error(
        "{what} is not finite in double precision: check the units of the masses and stiffnesses, or use --mass off"
    )]
    NonFinite {
        /// Which number.
        what: String,
    },
    /// Lanczos did not converge.
    #[error(
        "shift-invert Lanczos did not converge: {converged} of {wanted} eigenpairs after {restarts} restarts; \
         ask for fewer modes or use the dense solver"
    )]
    Lanczos {
        /// Converged pairs.
        converged: usize,
        /// Wanted pairs.
        wanted: usize,
        /// Restarts done.
        restarts: usize,
    },
}

/// The symmetric part of $K$ as a sparse matrix, and the asymmetry.
fn symmetric_part(
    k: &SparseColMat<usize, Real>,
    symmetric: bool,
) -> Result<(SparseColMat<usize, Real>, Real), ModesError> {
    if symmetric {
        return Ok((k.clone(), 0.0));
    }
    let kr = k.as_ref();
    let n = kr.nrows();
    let mut t = Vec::with_capacity(2 * kr.compute_nnz());
    let (mut anti, mut sym) = (0.0, 0.0);
    let kt = kr
        .transpose()
        .to_col_major()
        .map_err(|e| ModesError::Solve(SolveError::Faer(format!("{e:?}"))))?;
    for j in 0..n {
        for (&i, &v) in kr.row_idx_of_col_raw(j).iter().zip(kr.val_of_col(j)) {
            t.push(Triplet::new(i, j, 0.5 * v));
        }
        for (&i, &v) in kt
            .as_ref()
            .row_idx_of_col_raw(j)
            .iter()
            .zip(kt.as_ref().val_of_col(j))
        {
            t.push(Triplet::new(i, j, 0.5 * v));
        }
    }
    let s = SparseColMat::try_new_from_triplets(n, n, &t)
        .map_err(|e| ModesError::Solve(SolveError::Faer(format!("{e:?}"))))?;
    // ||K - K^T||^2 = sum over entries of (k_ij - k_ji)^2
    let ks = s.as_ref();
    for j in 0..n {
        for (&i, &v) in ks.row_idx_of_col_raw(j).iter().zip(ks.val_of_col(j)) {
            sym += 4.0 * v * v;
            let kij = get(kr, i, j);
            anti += (2.0 * (kij - v)).powi(2);
        }
    }
    Ok((s, if sym > 0.0 { (anti / sym).sqrt() } else { 0.0 }))
}

/// Entry (i, j) of a sparse matrix (0 if not stored).
fn get(k: faer::sparse::SparseColMatRef<'_, usize, Real>, i: usize, j: usize) -> Real {
    let rows = k.row_idx_of_col_raw(j);
    match rows.binary_search(&i) {
        Ok(p) => k.val_of_col(j)[p],
        Err(_) => 0.0,
    }
}

/// $K - \sigma M$ (same pattern as $K$: the diagonal is always stored).
fn shifted(k: &SparseColMat<usize, Real>, m: &[Real], sigma: Real) -> SparseColMat<usize, Real> {
    let mut s = k.clone();
    let n = m.len();
    let (sym, vals) = s.parts_mut();
    for (j, mj) in m.iter().enumerate().take(n) {
        let range = sym.col_range(j);
        let rows = &sym.row_idx()[range.clone()];
        if let Ok(p) = rows.binary_search(&j) {
            vals[range.start + p] -= sigma * mj;
        }
    }
    s
}

/// The lowest eigenpairs of the pile's stiffness, their statistics, their
/// overlap with the push response, and (dense) the density of states.
///
/// With [`EigenSolver::Auto`], a dense solve whose mass-weighted problem
/// is badly scaled ([`Modes::scaling`]) is done again by shift-invert
/// Lanczos: the dense solve resolves eigenvalues only to about
/// $10^{-16} \lambda_{scale}$ absolute, Lanczos on $K - \sigma M$ each low
/// eigenvalue to its own size (the spectrum counts and the density of
/// states, dense only, are then not given).
pub fn soft_modes(pile: &Pile, params: &ModesParams) -> Result<Modes, ModesError> {
    params.validate()?;
    let m = soft_modes_by(pile, params)?;
    if params.solver == EigenSolver::Auto
        && matches!(m.solver, SolverUsed::Dense)
        && m.scaling.is_some()
    {
        let lanczos = ModesParams {
            solver: EigenSolver::Lanczos,
            ..*params
        };
        return soft_modes_by(pile, &lanczos);
    }
    Ok(m)
}

/// [`soft_modes`] by the solver `params.solver` chooses, as it is.
fn soft_modes_by(pile: &Pile, params: &ModesParams) -> Result<Modes, ModesError> {
    let site = match params.site {
        Site::All => {
            return Err(ModesError::AllSites);
        }
        s => sites(pile, s).map_err(ModesError::Site)?[0],
    };
    let t = Instant::now();
    let friction = pile.law.friction;
    let network = ContactNetwork::from_pile(pile, params.stiffness.rattler_rule(friction))?;
    let k = stiffness::assemble(&network, &pile.law, friction, &params.stiffness)?;
    let (ks, asymmetry) = symmetric_part(&k.ff, k.symmetric)?;
    let n = k.dofs.n_dof();
    // the diagonal mass matrix
    let mass: Vec<Real> = (0..n)
        .map(|q| {
            if params.mass == Mass::Off {
                return 1.0;
            }
            let (i, c) = k.dofs.owner(q);
            let d = &pile.mobile[i as usize];
            match c {
                Component::Theta => 0.5 * d.mass * d.radius * d.radius,
                _ => d.mass,
            }
        })
        .collect();
    let disk_of = |q: usize| k.dofs.owner(q).0;
    let heaviest = mass.iter().fold(0.0, |a: Real, &m| a.max(m));
    if params.mass == Mass::On {
        // a NaN mass is refused like a vanishing one (it compares false)
        let lightest = (0..n).min_by(|&a, &b| mass[a].total_cmp(&mass[b]));
        let bad = (0..n)
            .find(|&q| mass[q].is_nan())
            .or(lightest.filter(|&q| mass[q] <= Real::EPSILON * heaviest));
        if let Some(q) = bad {
            let d = &pile.mobile[disk_of(q) as usize];
            return Err(ModesError::MassRange {
                disk: disk_of(q),
                mass: d.mass,
                radius: d.radius,
                ratio: mass[q] / heaviest,
            });
        }
    }
    let diag = solve::diagonal(ks.as_ref());
    // lambda_scale = max K_qq / M_qq, and the dof where it is reached
    let (scale_dof, lambda_scale) = (0..n)
        .map(|q| (q, diag[q] / mass[q]))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if !lambda_scale.is_finite() {
        return Err(ModesError::NonFinite {
            what: "lambda_scale = max K_qq / M_qq".into(),
        });
    }
    let k_max = diag.iter().fold(0.0, |a: Real, &d| a.max(d));
    let zero = params.zero_tol * k_max;
    let assembly = t.elapsed();

    let t = Instant::now();
    let count = params.count.min(n);
    let use_dense = match params.solver {
        EigenSolver::Dense => true,
        EigenSolver::Lanczos => false,
        // many modes of a mid-sized K: Lanczos's cost grows with the
        // square of the count (3600 dofs, every mode: 155 s, dense 10 s)
        EigenSolver::Auto => {
            n <= DENSE_MAX_DOFS || (count.saturating_mul(10) >= n && n <= DENSE_MANY_MODES_MAX_DOFS)
        }
    };
    let inv_sqrt_m: Vec<Real> = mass.iter().map(|m| 1.0 / m.sqrt()).collect();
    // (eigenvalue, unit vector y = M^{1/2} v) pairs, ascending
    let (pairs, solver, spectrum_negative, spectrum_zero, dos) = if use_dense {
        let kr = ks.as_ref();
        let mut a = Mat::<Real>::zeros(n, n);
        for j in 0..n {
            for (&i, &v) in kr.row_idx_of_col_raw(j).iter().zip(kr.val_of_col(j)) {
                a[(i, j)] += v * inv_sqrt_m[i] * inv_sqrt_m[j];
            }
        }
        let evd = a
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| ModesError::Dense)?;
        let u = evd.U();
        let column = |c: usize| -> Vec<Real> { (0..n).map(|i| u[(i, c)]).collect() };
        // the Rayleigh quotients and kinds of every eigenvector, ascending
        let mut all: Vec<(Real, ModeKind, usize)> = (0..n)
            .map(|c| {
                let q = quotients(&ks, &inv_sqrt_m, &column(c));
                (q.lambda, ModeKind::of(q.kappa, zero), c)
            })
            .collect();
        if all.iter().any(|a| !a.0.is_finite()) {
            return Err(ModesError::NonFinite {
                what: "an eigenvalue of the dense solve".into(),
            });
        }
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let pairs: Vec<EigenPair> = all[..count]
            .iter()
            .map(|&(l, _, c)| (l, column(c)))
            .collect();
        let values: Vec<Real> = all.iter().map(|a| a.0).collect();
        let kinds: Vec<ModeKind> = all.iter().map(|a| a.1).collect();
        let n_neg = kinds.iter().filter(|&&k| k == ModeKind::Negative).count();
        let n_zero = kinds.iter().filter(|&&k| k == ModeKind::Zero).count();
        let dos = density_of_states(&values, &kinds, params.dos_bins);
        (
            pairs,
            SolverUsed::Dense,
            Some(n_neg),
            Some(n_zero),
            Some(dos),
        )
    } else {
        // NOTE: the shift's scale is the stiffness over the largest mass,
        // not lambda_scale: one very light disk makes lambda_scale huge, and
        // a shift of 1e-8 of it would swamp the low modes (all 1/(lambda -
        // sigma) alike); with equal masses the two are the same
        let (pairs, solver) = lanczos_lowest(&ks, &mass, count, k_max / heaviest, params)?;
        // Sylvester: negative pivots of K = negative eigenvalues of A
        let spectrum_negative = solve::analyze_ordered(
            ks.as_ref(),
            solve::Kind::Ldlt,
            params.solve.supernodal,
            params.solve.ordering,
        )
        .ok()
        .and_then(|a| {
            solve::factorize(&a, ks.as_ref(), &params.solve)
                .ok()
                .map(|f| f.pivots.n_negative)
        });
        (pairs, solver, spectrum_negative, None, None)
    };
    let eigen = t.elapsed();

    // the push response, in the dofs of this system
    let t = Instant::now();
    let push = push_floor_disk(
        pile,
        &ResponseParams {
            stiffness: params.stiffness,
            solve: params.solve,
            site: Site::Index(site),
        },
    )
    .map_err(|e| NoPush::Response(Arc::new(e)))
    .map(|r| {
        let comp = |c: Component| match c {
            Component::Ux => 0,
            Component::Uy => 1,
            Component::Theta => 2,
        };
        (0..n)
            .map(|q| {
                let (i, c) = k.dofs.owner(q);
                r.d[0][i as usize][comp(c)]
            })
            .collect::<Vec<Real>>()
    });
    let push_time = t.elapsed();

    // statistics of each mode
    let n_active = (0..pile.mobile.len())
        .filter(|&i| k.dofs.dof(i as u32, Component::Ux).is_some())
        .count()
        .max(1);
    let d_norm2 = push
        .as_ref()
        .ok()
        .map(|d| d.iter().zip(&mass).map(|(x, m)| m * x * x).sum::<Real>());
    let mut modes = Vec::with_capacity(pairs.len());
    for (index, (_, y)) in pairs.iter().enumerate() {
        let q = quotients(&ks, &inv_sqrt_m, y);
        let v = &q.v;
        // per-disk and per-component shares of y.y = v^T M v = 1
        let mut w = vec![0.0; pile.mobile.len()];
        let mut share = [0.0; 3];
        let mut shape = vec![[0.0; 3]; pile.mobile.len()];
        for q in 0..n {
            let (i, c) = k.dofs.owner(q);
            let slot = match c {
                Component::Ux => 0,
                Component::Uy => 1,
                Component::Theta => 2,
            };
            let e = y[q] * y[q];
            w[i as usize] += e;
            share[slot] += e;
            shape[i as usize][slot] = v[q];
        }
        let total: Real = w.iter().sum();
        let sum_sq: Real = w.iter().map(|x| x * x).sum();
        let participation = if sum_sq > 0.0 {
            total * total / (n_active as Real * sum_sq)
        } else {
            0.0
        };
        share.iter_mut().for_each(|s| *s /= total);
        // relative to |lambda|, or to the zero threshold in lambda units
        let lambda0 = zero * q.vv / q.yy;
        let residual = q.residual / q.lambda.abs().max(lambda0);
        if !(q.lambda.is_finite() && residual.is_finite()) {
            return Err(ModesError::NonFinite {
                what: format!("eigenpair {index} (eigenvalue or residual)"),
            });
        }
        let (c, f) = match (&push, d_norm2) {
            (Ok(d), Some(dn)) => {
                let c: Real = (0..n).map(|q| v[q] * mass[q] * d[q]).sum();
                (Some(c), (dn > 0.0).then(|| c * c / dn))
            }
            _ => (None, None),
        };
        modes.push(Mode {
            eigenvalue: q.lambda,
            stiffness_quotient: q.kappa,
            kind: ModeKind::of(q.kappa, zero),
            participation,
            share,
            push_coefficient: c,
            push_overlap: f,
            residual,
            shape,
        });
    }
    let lowest = modes
        .iter()
        .filter(|m| m.kind != ModeKind::Zero)
        .fold(Real::INFINITY, |a, m| a.min(m.eigenvalue.abs()));
    let scaling = (params.mass == Mass::On && lowest < SCALING_WARN * lambda_scale).then(|| {
        let disk = disk_of(scale_dof);
        let mut masses: Vec<Real> = (0..pile.mobile.len())
            .filter(|&i| k.dofs.dof(i as u32, Component::Ux).is_some())
            .map(|i| pile.mobile[i].mass)
            .collect();
        masses.sort_by(Real::total_cmp);
        let d = &pile.mobile[disk as usize];
        MassScaling {
            disk,
            mass: d.mass,
            radius: d.radius,
            median_mass: masses[masses.len() / 2],
            lambda_scale,
            lowest,
        }
    });
    let push = match (push, d_norm2) {
        (Ok(_), Some(0.0)) => Err(NoPush::MovesNothing { site }),
        (Ok(_), Some(dn)) => Ok(PushOverlap {
            site,
            norm: dn.sqrt(),
            captured: modes.iter().filter_map(|m| m.push_overlap).sum(),
        }),
        (Err(e), _) => Err(e),
        (Ok(_), None) => Err(NoPush::NoResponse),
    };
    Ok(Modes {
        modes,
        n_dof: n,
        mass: params.mass,
        solver,
        frictional: k.frictional,
        prestress: k.prestress,
        symmetric: k.symmetric,
        asymmetry,
        lambda_scale,
        zero_threshold: zero,
        spectrum_negative,
        spectrum_zero,
        scaling,
        push,
        dos,
        rattlers: network.rattler_ids(),
        dofs: k.dofs,
        timings: ModesTimings {
            assembly,
            eigen,
            push: push_time,
        },
    })
}

/// The density of states of `values` (eigenvalues $\lambda$, of kinds
/// `kinds`) in $\omega = \sqrt\lambda$: `bins` equal bins from 0 to the
/// largest $\omega$ of the positive ones; zero and negative eigenvalues are
/// counted apart.
pub fn density_of_states(values: &[Real], kinds: &[ModeKind], bins: usize) -> Dos {
    let bins = bins.max(1);
    let omega: Vec<Real> = values
        .iter()
        .zip(kinds)
        .filter(|(_, k)| **k == ModeKind::Positive)
        .map(|(v, _)| v.sqrt())
        .collect();
    let top = omega.iter().fold(0.0, |a: Real, &w| a.max(w));
    let width = if top > 0.0 { top / bins as Real } else { 1.0 };
    let edges = (0..=bins).map(|b| b as Real * width).collect();
    let mut counts = vec![0; bins];
    for w in &omega {
        let b = ((w / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    Dos {
        edges,
        counts,
        n_zero: kinds.iter().filter(|&&k| k == ModeKind::Zero).count(),
        n_negative: kinds.iter().filter(|&&k| k == ModeKind::Negative).count(),
    }
}

/// The quadratic forms of a unit vector $y = M^{1/2} v$.
struct Quotients {
    /// $v = M^{-1/2} y$.
    v: Vec<Real>,
    /// $v^\top v$.
    vv: Real,
    /// $y^\top y$ (1 up to round-off).
    yy: Real,
    /// $\lambda = v^\top K v / y^\top y$ (the Rayleigh quotient of $A$).
    lambda: Real,
    /// $\kappa = v^\top K v / v^\top v$ (that of $K$).
    kappa: Real,
    /// $\|A y - \lambda y\|$.
    residual: Real,
}

fn quotients(k: &SparseColMat<usize, Real>, inv_sqrt_m: &[Real], y: &[Real]) -> Quotients {
    let v: Vec<Real> = y.iter().zip(inv_sqrt_m).map(|(y, s)| y * s).collect();
    let kv = solve::mul(k, &v);
    let dot = |a: &[Real], b: &[Real]| -> Real { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let (vkv, vv, yy) = (dot(&v, &kv), dot(&v, &v), dot(y, y));
    let lambda = vkv / yy;
    let residual = kv
        .iter()
        .zip(inv_sqrt_m)
        .zip(y)
        .map(|((kv, s), y)| (s * kv - lambda * y).powi(2))
        .sum::<Real>()
        .sqrt();
    Quotients {
        v,
        vv,
        yy,
        lambda,
        kappa: vkv / vv,
        residual,
    }
}

/// An eigenvalue and its unit vector $y = M^{1/2} v$.
type EigenPair = (Real, Vec<Real>);

/// Shift-invert Lanczos for the `count` lowest eigenpairs of
/// $K v = \lambda M v$: unit vectors $y = M^{1/2} v$, ascending. The first
/// shift is $\sigma = -10^{-8}$ `scale`, `scale` the size of the upper
/// spectrum of the heavy disks ($\max_q K_{qq} / \max_q M_{qq}$).
fn lanczos_lowest(
    k: &SparseColMat<usize, Real>,
    mass: &[Real],
    count: usize,
    scale: Real,
    params: &ModesParams,
) -> Result<(Vec<EigenPair>, SolverUsed), ModesError> {
    let n = mass.len();
    let analysis = solve::analyze_ordered(
        k.as_ref(),
        solve::Kind::Ldlt,
        params.solve.supernodal,
        params.solve.ordering,
    )?;
    // a pivot counts as zero only when it is exactly zero or not finite:
    // the shifted matrix is nonsingular by construction, its tiny pivots
    // are real
    let sp = SolveParams {
        pivot_tol: 0.0,
        ..params.solve
    };
    // lower the shift until no eigenvalue lies below it
    let mut sigma = -1e-8 * scale;
    let mut tries = 0;
    let (factor, ksig) = loop {
        let ksig = shifted(k, mass, sigma);
        match solve::factorize(&analysis, ksig.as_ref(), &sp) {
            Ok(f) if f.pivots.n_negative == 0 => break (f, ksig),
            Ok(_) | Err(SolveError::Singular { .. }) if tries < 30 => {
                sigma *= 10.0;
                tries += 1;
            }
            Ok(f) => {
                return Err(ModesError::Solve(SolveError::Faer(format!(
                    "no shift below the spectrum found: K - sigma M keeps {} negative pivot(s) at sigma = {sigma:e}",
                    f.pivots.n_negative
                ))));
            }
            Err(e) => return Err(e.into()),
        }
    };
    drop(ksig);
    let sqrt_m: Vec<Real> = mass.iter().map(|m| m.sqrt()).collect();
    let mut rhs = Mat::<Real>::zeros(n, 1);
    let apply = |x: &[Real], y: &mut [Real]| {
        for i in 0..n {
            rhs[(i, 0)] = sqrt_m[i] * x[i];
        }
        factor.solve_in_place(rhs.as_mut());
        for i in 0..n {
            y[i] = sqrt_m[i] * rhs[(i, 0)];
        }
    };
    let lp = lanczos::LanczosParams {
        nev: count,
        ncv: (2 * count + 20).min(n),
        tol: params.tol,
        max_restarts: 300,
        seed: 11,
    };
    let out = lanczos::largest(n, apply, &lp);
    if !out.converged {
        let converged = out
            .values
            .iter()
            .zip(&out.residuals)
            .filter(|(t, r)| **r <= params.tol * t.abs())
            .count();
        return Err(ModesError::Lanczos {
            converged,
            wanted: count,
            restarts: out.restarts,
        });
    }
    // Rayleigh quotients with K itself: lambda = y^T A y
    let inv_sqrt_m: Vec<Real> = sqrt_m.iter().map(|s| 1.0 / s).collect();
    let mut pairs: Vec<EigenPair> = out
        .vectors
        .into_iter()
        .map(|y| (quotients(k, &inv_sqrt_m, &y).lambda, y))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Sylvester check just above the highest mode found
    let below_check = match pairs.last() {
        Some(&(top, _)) => {
            let gap = (top - sigma).abs();
            let tau = top + 1e-6 * gap.max(1e-12 * scale);
            let kt = shifted(k, mass, tau);
            solve::factorize(&analysis, kt.as_ref(), &sp)
                .map(|f| f.pivots.n_negative)
                .unwrap_or(usize::MAX)
        }
        None => 0,
    };
    Ok((
        pairs,
        SolverUsed::Lanczos {
            shift: sigma,
            restarts: out.restarts,
            matvecs: out.matvecs,
            below_check,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D chain of n unit masses and springs k, fixed at both ends:
    /// $\lambda_j = 4 k \sin^2(j \pi / (2 (n + 1)))$.
    fn chain(n: usize, k: Real) -> SparseColMat<usize, Real> {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0 * k));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -k));
                t.push(Triplet::new(i + 1, i, -k));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn lanczos_finds_the_spectrum_of_a_spring_chain() {
        let n = 500;
        let k = chain(n, 1e3);
        let params = ModesParams {
            count: 8,
            ..Default::default()
        };
        let (pairs, used) = lanczos_lowest(&k, &vec![1.0; n], 8, 2e3, &params).unwrap();
        for (j, (l, _)) in pairs.iter().enumerate() {
            let s = ((j + 1) as Real * std::f64::consts::PI / (2.0 * (n + 1) as Real)).sin();
            let exact = 4.0 * 1e3 * s * s;
            assert!(
                (l - exact).abs() <= 1e-9 * exact,
                "mode {j}: {l} vs {exact}"
            );
        }
        let SolverUsed::Lanczos { below_check, .. } = used else {
            panic!()
        };
        assert_eq!(below_check, 8, "Sylvester count above the 8th mode");
    }

    #[test]
    fn lanczos_reports_a_zero_mode_of_a_free_chain() {
        // free-free chain: lambda_0 = 0 (rigid translation), then
        // 4 k sin^2(j pi / (2 n))
        let n = 200;
        let mut t = Vec::new();
        for i in 0..n - 1 {
            for (a, b, v) in [
                (i, i, 1.0),
                (i + 1, i + 1, 1.0),
                (i, i + 1, -1.0),
                (i + 1, i, -1.0),
            ] {
                t.push(Triplet::new(a, b, v));
            }
        }
        let k = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        let (pairs, _) =
            lanczos_lowest(&k, &vec![1.0; n], 3, 2.0, &ModesParams::default()).unwrap();
        assert!(pairs[0].0.abs() < 1e-12, "{}", pairs[0].0);
        let s = (std::f64::consts::PI / (2.0 * n as Real)).sin();
        assert!((pairs[1].0 - 4.0 * s * s).abs() < 1e-12);
    }

    #[test]
    fn density_of_states_counts_zero_and_negative_apart() {
        use ModeKind::*;
        let d = density_of_states(
            &[-1.0, 0.0, 1e-14, 0.25, 4.0, 4.0],
            &[Negative, Zero, Zero, Positive, Positive, Positive],
            2,
        );
        assert_eq!((d.n_negative, d.n_zero), (1, 2));
        assert_eq!(d.counts, vec![1, 2]);
        assert_eq!(d.edges, vec![0.0, 1.0, 2.0]);
    }
}
