//! The static linear response of a pile to the push of a floor disk.
//!
//! Reads a [`Pile`]; builds its [`ContactNetwork`], assembles the
//! [`Stiffness`](crate::stiffness::Stiffness), factorizes $K_{ff}$ once and
//! solves $K_{ff}\,d = -K_{fb}\,e_y$ for every requested push site at once
//! (PHYSICS.md § Static linear response), so $d_i = \delta r_i / |\delta r_0|$.
//! Produces a [`Response`]: the displacements, $D_y = \sum_i |d_{iy}|$ per
//! site, the linear-regime limit and the diagnostics; [`maps`] bins
//! $\hat d_y(r)$ and $\Delta(r)$ on a sigma0 grid. Entry point:
//! [`push_floor_disk`]. Next stage: the reports of the CLI.
//!
//! One disk resting in the pocket of floor disks 1 and 2, pushed from
//! floor disk 1 (frictionless, material part only: the isostatic answer is
//! pure kinematics, $n_c \cdot (d - d_{floor}) = 0$ at both contacts):
//!
//! ```
//! use isopile::law::ContactLaw;
//! use isopile::pile::{Disk, ImportFormat, Origin, Pile};
//! use isopile::response::{push_floor_disk, ResponseParams, Site};
//! use isopile::stiffness::{Prestress, StiffnessParams};
//!
//! let disk = |x: f64, y: f64| Disk { x, y, radius: 0.5, mass: 1.0 };
//! let l: f64 = 1.0 - 1e-3; // centre distance to each floor disk
//! let h = (l * l - 0.25).sqrt();
//! let law = ContactLaw::frictionless(1e3);
//! let pile = Pile {
//!     width: 4.0,
//!     floor: (0..4).map(|k| disk(k as f64 + 0.5, 0.0)).collect(),
//!     mobile: vec![disk(2.0, h)],
//!     contacts: vec![],
//!     law,
//!     // built by hand: as if read from a CSV file
//!     origin: Origin::Imported { format: ImportFormat::Csv, source: None, warnings: vec![] },
//!     isopile_version: String::new(),
//! };
//! let params = ResponseParams {
//!     stiffness: StiffnessParams { prestress: Prestress::Off, ..Default::default() },
//!     site: Site::Index(1),
//!     ..Default::default()
//! };
//! let r = push_floor_disk(&pile, &params)?;
//! // by symmetry the disk rises by half the push
//! assert!((r.d_y_sum() - 0.5).abs() < 1e-12);
//! assert!(r.diagnostics.relative_residual <= 1e-14);
//! # Ok::<(), isopile::response::ResponseError>(())
//! ```

use std::time::{Duration, Instant};

mod compare;
mod md_check;
mod tradeoff;

pub use compare::{Comparison, compare, translational};
pub use md_check::{MIN_PUSH_FORCE, MdCheck, MdCheckError, md_check};
pub use tradeoff::{
    CG_TOLERANCES, SETTLE_STOPS, SettleRow, TradeoffError, TradeoffParams, TradeoffRow, resettle,
    settle_ends, tradeoff,
};

/// The model knobs of a response (the stiffness stage's, named here so a
/// caller of the response needs no other stage).
pub use crate::stiffness::{Prestress, StiffnessParams, Tangential};

/// The types of a [`Response`]'s fields from the earlier stages.
pub use crate::{network::Body, solve::Method};

/// The same direct solver on a system a user brings as Matrix Market files
/// (`isopile solve`): $A x = b$ with the ordering, factorization and
/// refinement a pile's $K_{ff}$ gets, named here so a caller needs no
/// inner stage.
pub use crate::solve::{
    MtxSolve, MtxSolveError, MtxSolveParams, Ordering, SolveParams, solve_matrix_market,
};

use faer::sparse::SparseColMat;

use crate::math::{Real, min_image};
use crate::network::{ContactNetwork, NetworkError};
use crate::pile::{Disk, Pile};
use crate::solve::{self, OnZeroPivot, PivotReport, SolveError};
use crate::stiffness::{self, Component, DofMap, StiffnessError};

/// Which floor disks are pushed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Site {
    /// The floor disk nearest $x = L/2$, ties to the lower k
    /// ($k = L/2 - 1$ for even L): [`center_site`].
    #[default]
    Center,
    /// Floor disk k.
    Index(u32),
    /// Every floor disk in turn (one factorization, all right-hand sides
    /// in one solve).
    All,
}

/// Knobs of the response.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResponseParams {
    /// Tangential springs and prestress.
    pub stiffness: StiffnessParams,
    /// Pivot tolerance and refinement.
    pub solve: SolveParams,
    /// Push site(s).
    pub site: Site,
}

/// Why the response could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResponseError {
    /// The site does not name a floor disk.
    #[error(
        "push site {site} is out of range: the pile has {n_floor} floor disks{}",
        if *n_floor > 0 { format!(" (sites 0 to {})", n_floor - 1) } else { String::new() }
    )]
    SiteOutOfRange {
        /// Requested site.
        site: u32,
        /// Number of floor disks.
        n_floor: usize,
    },
    /// The network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The stiffness could not be assembled.
    #[error(transparent)]
    Stiffness(#[from] StiffnessError),
    /// Floppy modes: the material part of $K$ (the rigidity matrix) is
    /// singular. The disk named carries the largest share of the zero mode.
    #[error(
        "the stiffness matrix is singular: its material part (of {n_dof} degrees of freedom) \
         has a floppy mode that moves mobile disk {disk} at (x, y) = \
         ({x:.3}, {y:.3}) most (its {component}){others}; the network has floppy modes that the \
         rattler rule does not remove (run `isopile count` on the pile)"
    )]
    Singular {
        /// Number of zero pivots of the material part's $LDL^\top$ (at
        /// least 1). Not the number of floppy modes: an elimination
        /// without pivoting can meet fewer zero pivots than the null space
        /// has dimensions; `isopile count` gives that number. Not printed.
        count: usize,
        /// Number of dofs.
        n_dof: usize,
        /// Mobile disk that moves most in the zero mode.
        disk: u32,
        /// Its component that moves most.
        component: &'static str,
        /// Position of that disk.
        x: Real,
        /// Position of that disk.
        y: Real,
        /// The other disks the mode moves, in words (may be empty).
        others: String,
    },
    /// The prestressed $K$ cannot be solved although its material part is
    /// rigid: with prestress on, $K$ is indefinite or singular, the pile is
    /// at a prestress (buckling) instability, not floppy.
    #[error(
        "the stiffness matrix with prestress is indefinite{negative} and cannot be solved \
         (relative residual {residual:e}), although its material part is rigid: the pile is at a \
         prestress instability, not floppy (compare with --prestress off)"
    )]
    Indefinite {
        /// Negative pivots, in words (`, with 3 negative pivots (the first at u_x of disk 7)`).
        negative: String,
        /// Residual reached.
        residual: Real,
    },
    /// The solution has no correct digit although its residual is small:
    /// a badly conditioned part of $K$ hides behind the rest.
    #[error(
        "the response has no correct digit: its forward error bound is {bound:.1e} of the largest \
         displacement (LAPACK's FERR), although the relative residual is {residual:.1e}; K is \
         singular to working precision in some part (a nearly floppy region or a soft prestress \
         mode): try --prestress off, or `isopile modes` to see the soft modes"
    )]
    NoCorrectDigits {
        /// The forward error bound.
        bound: Real,
        /// The relative residual reached.
        residual: Real,
    },
    /// [`maps`] was given a response of another pile.
    #[error(
        "the response is not of this pile (the pile has {n_mobile} mobile disks, the response \
         {response_n_mobile}, or the disks differ): compute the maps from the pile it was solved on"
    )]
    NotThisPile {
        /// Mobile disks of the pile given.
        n_mobile: usize,
        /// Mobile disks of the response.
        response_n_mobile: usize,
    },
    /// Any other failure of the solve.
    #[error(transparent)]
    Solve(SolveError),
}

/// Wall times of the stages.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Contact network and rattlers.
    pub network: Duration,
    /// Assembly of $K_{ff}$, $K_{fb}$.
    pub assembly: Duration,
    /// Ordering and symbolic factorization.
    pub analysis: Duration,
    /// Numeric factorization.
    pub factorization: Duration,
    /// Solves and refinement, all sites.
    pub solve: Duration,
    /// The extra material-part $LDL^\top$ that checks for floppy modes
    /// when the prestress is on (zero without prestress).
    pub floppy_check: Duration,
}

/// What the solve did, for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics {
    /// $N_{dof}$.
    pub n_dof: usize,
    /// Stored entries of $K_{ff}$ (both triangles).
    pub nnz_k: usize,
    /// Storage of $L$ ($LDL^\top$ only).
    pub nnz_l: Option<usize>,
    /// Factorization used.
    pub method: Method,
    /// Fill-reducing ordering.
    pub ordering: &'static str,
    /// Simplicial or supernodal.
    pub kind: &'static str,
    /// Whether $K_{ff}$ is symmetric.
    pub symmetric: bool,
    /// Tangential springs on.
    pub frictional: bool,
    /// Geometric part on.
    pub prestress: bool,
    /// $k_n$ and $k_t$ used.
    pub k_n: Real,
    /// Tangential stiffness used.
    pub k_t: Real,
    /// Contacts in the system.
    pub n_contacts: usize,
    /// Largest relative residual over the sites after refinement.
    pub relative_residual: Real,
    /// The same before refinement.
    pub initial_residual: Real,
    /// Refinement steps.
    pub refinement_steps: usize,
    /// LAPACK's forward error bound of the solution, largest over the
    /// sites: $\|d - d_\text{true}\|_\infty / \|d\|_\infty$ is at most
    /// about this ([`solve::forward_error_bound`]). Unlike the residual it
    /// sees an error that a badly conditioned part of $K$ (a nearly floppy
    /// region, a soft prestress mode) hides behind the stiff rest.
    pub forward_error_bound: Real,
    /// Pivot report of $K$ ($LDL^\top$); for LU, the zero-pivot part of the
    /// material check, and no sign information.
    pub pivots: PivotReport,
    /// Stage times.
    pub timings: Timings,
}

/// The response of a pile.
#[derive(Clone, Debug)]
pub struct Response {
    /// Pushed floor disks, in the order of the other per-site fields.
    pub sites: Vec<u32>,
    /// `d[s][i]`: $(d_x, d_y, d_\theta)$ of mobile disk i for site s;
    /// zero for rattlers (they are not part of the system).
    pub d: Vec<Vec<[Real; 3]>>,
    /// $D_y = \sum_i |d_{iy}|$ per site.
    pub d_y: Vec<Real>,
    /// Largest push (sigma0) before the first contact would open, from
    /// the solved overlap changes $\delta + |\delta r_0|\,d\delta$; `None`
    /// if no contact opens.
    pub linear_limit: Vec<Option<Real>>,
    /// The contact that opens first (mobile disk i, other disk), per site.
    pub first_opening: Vec<Option<(u32, Body)>>,
    /// Rattlers (left out of the system), ascending.
    pub rattlers: Vec<u32>,
    /// Numbering of the dofs.
    pub dofs: DofMap,
    /// How the solve went.
    pub diagnostics: Diagnostics,
    /// [`pile_digest`] of the pile solved, so that [`maps`] refuses a
    /// response of another pile.
    pub pile_digest: u64,
}

impl Response {
    /// $D_y$ of the first (or only) site.
    pub fn d_y_sum(&self) -> Real {
        self.d_y[0]
    }

    /// $D_y$ averaged over the sites.
    pub fn d_y_mean(&self) -> Real {
        self.d_y.iter().sum::<Real>() / self.d_y.len() as Real
    }

    /// The smallest linear limit over the sites (sigma0), infinite when no
    /// contact opens at any site.
    pub fn smallest_linear_limit(&self) -> Real {
        self.linear_limit
            .iter()
            .flatten()
            .copied()
            .fold(Real::INFINITY, Real::min)
    }
}

/// The stiffness system of `pile` under the model `params`: the contact
/// network with the rattler rule of the model's degrees of freedom, and
/// $K_{ff}$, $K_{fb}$ assembled from it ([`stiffness::assemble`]), as
/// [`push_floor_disk`] solves it (for `isopile export` and the CG rows of
/// [`tradeoff`]).
pub fn stiffness_system(
    pile: &Pile,
    params: &StiffnessParams,
) -> Result<stiffness::Stiffness, ResponseError> {
    let friction = pile.law.friction;
    let network = ContactNetwork::from_pile(pile, params.rattler_rule(friction))?;
    Ok(stiffness::assemble(&network, &pile.law, friction, params)?)
}

/// The centre push site: the floor disk nearest $x = L/2$, ties to the
/// lower k (PHYSICS.md § Static linear response).
pub fn center_site(pile: &Pile) -> u32 {
    center_site_of(&pile.floor, pile.width)
}

/// [`center_site`] of a floor `floor` on a strip of width `width` (sigma0);
/// 0 for an empty floor, which has no site ([`sites`] refuses it, and no
/// reader accepts a pile without a floor).
pub fn center_site_of(floor: &[Disk], width: Real) -> u32 {
    let mid = 0.5 * width;
    let mut best = (Real::INFINITY, 0u32);
    for (k, f) in floor.iter().enumerate() {
        let d = min_image(f.x - mid, width).0.abs();
        if d < best.0 - 1e-9 {
            best = (d, k as u32);
        }
    }
    best.1
}

/// The sites `site` names, checked against the floor.
pub fn sites(pile: &Pile, site: Site) -> Result<Vec<u32>, ResponseError> {
    let n_floor = pile.floor.len();
    Ok(match site {
        Site::Center => vec![center_site(pile)],
        Site::Index(k) if (k as usize) < n_floor => vec![k],
        Site::Index(k) => return Err(ResponseError::SiteOutOfRange { site: k, n_floor }),
        Site::All => (0..n_floor as u32).collect(),
    })
}

/// Solve the response of `pile` to a unit upward push of the floor disk(s)
/// of `params.site`: network, assembly, analysis, one numeric
/// factorization, one solve with every site as a right-hand side, refined.
pub fn push_floor_disk(pile: &Pile, params: &ResponseParams) -> Result<Response, ResponseError> {
    let t = Instant::now();
    let rule = params.stiffness.rattler_rule(pile.law.friction);
    let network = ContactNetwork::from_pile(pile, rule)?;
    push_on_network(pile, network, t.elapsed(), params)
}

/// [`push_floor_disk`] without the validation of the pile
/// ([`ContactNetwork::from_pile_unchecked`]): for geometries the readers
/// refuse on purpose (fixed walls appended to the floor list); the caller
/// answers for the pile.
pub fn push_floor_disk_unchecked(
    pile: &Pile,
    params: &ResponseParams,
) -> Result<Response, ResponseError> {
    let t = Instant::now();
    let rule = params.stiffness.rattler_rule(pile.law.friction);
    let network = ContactNetwork::from_pile_unchecked(pile, rule)?;
    push_on_network(pile, network, t.elapsed(), params)
}

/// The response of `pile` on its network `network` (built in `network_time`).
fn push_on_network(
    pile: &Pile,
    network: ContactNetwork,
    network_time: std::time::Duration,
    params: &ResponseParams,
) -> Result<Response, ResponseError> {
    let sites = sites(pile, params.site)?;
    let friction = pile.law.friction;
    let mut timings = Timings {
        network: network_time,
        ..Timings::default()
    };

    // K and, with prestress, its material part, from one pass over the
    // contacts
    let t = Instant::now();
    let (k, km) =
        stiffness::assemble_with_material(&network, &pile.law, friction, &params.stiffness)?;
    timings.assembly = t.elapsed();
    let analysis = solve::analyze_with(
        k.ff.as_ref(),
        solve::Kind::for_symmetric(k.symmetric),
        params.solve.supernodal,
    )
    .map_err(ResponseError::Solve)?;
    timings.analysis = analysis.time();

    // Floppy modes are the null space of the material part (the rigidity
    // matrix), whatever the prestress does to them: a compressive prestress
    // turns a floppy mode into a negative pivot, and an unsymmetric K is
    // solved by LU, whose pivots we do not read. So the material part is
    // factorized by LDL^T first (it is K itself without prestress), on K's
    // symbolic analysis when that is an LDL^T of the same pattern, and its
    // zero pivots are the error, naming the disk the zero mode moves most.
    // The prestressed K may then be indefinite: its small or negative
    // pivots are reported, and the refined residual decides.
    let material = match &km {
        Some(km) => {
            let t = Instant::now();
            let a = ldlt_analysis_of(km, &k.ff, &analysis).map_err(ResponseError::Solve)?;
            let pivots = material_pivots(pile, km, &k.dofs, a.as_ref(), &params.solve)?;
            timings.floppy_check = t.elapsed();
            Some((a, pivots))
        }
        None => None,
    };
    let prestressed = k.prestress;
    let solve_params = SolveParams {
        on_zero_pivot: if prestressed {
            OnZeroPivot::Report
        } else {
            OnZeroPivot::Fail
        },
        ..params.solve
    };
    let indefinite = |e: SolveError, pivots: &PivotReport, dofs: &DofMap| match e {
        SolveError::Inaccurate { residual, .. } if prestressed => ResponseError::Indefinite {
            negative: negative_words(pivots, dofs),
            residual,
        },
        SolveError::Singular { .. } if prestressed => ResponseError::Indefinite {
            negative: negative_words(pivots, dofs),
            residual: Real::INFINITY,
        },
        e => ResponseError::Solve(e),
    };
    let factor = match solve::factorize(&analysis, k.ff.as_ref(), &solve_params) {
        Ok(f) => f,
        Err(SolveError::Singular { .. }) if !prestressed => {
            return Err(floppy(pile, &k.ff, &k.dofs, &analysis, &params.solve));
        }
        Err(e) => return Err(indefinite(e, &PivotReport::default(), &k.dofs)),
    };
    timings.factorization = factor.time;
    // LU reads no signs: the inertia of the symmetric part (K + K^T)/2,
    // on the material part's pattern, says whether K is indefinite.
    let sign_pivots = match analysis.method() {
        Method::Ldlt => factor.pivots.clone(),
        Method::Lu => {
            let reuse = km.as_ref().zip(material.as_ref().map(|(a, _)| a.as_ref()));
            symmetric_part_pivots(&k.ff, reuse, &params.solve).unwrap_or_default()
        }
    };

    let n = k.dofs.n_dof();
    let rhs = sites
        .iter()
        .map(|&s| k.push_rhs(s))
        .collect::<Result<Vec<_>, _>>()?;
    let b = solve::columns(n, &rhs);
    let sol = solve::solve_refined(&factor, k.ff.as_ref(), &b, &params.solve)
        .map_err(|e| indefinite(e, &sign_pivots, &k.dofs))?;
    let t = Instant::now();
    let forward_error_bound = error_bound(&factor, &k.ff, &sol.x, &b)?;
    timings.solve = sol.time + t.elapsed();
    if forward_error_bound.is_nan() || forward_error_bound >= solve::MAX_FORWARD_ERROR {
        return Err(ResponseError::NoCorrectDigits {
            bound: forward_error_bound,
            residual: sol.relative_residual,
        });
    }

    let fields = SiteFields::of(&sites, &sol.x, &k.dofs, &network, pile.mobile.len());
    let material_pivots = material.as_ref().map(|(_, m)| m);
    let mut diagnostics =
        Diagnostics::of(&k, &analysis, &sol, sign_pivots, material_pivots, timings);
    diagnostics.forward_error_bound = forward_error_bound;
    Ok(Response {
        sites,
        d: fields.d,
        d_y: fields.d_y,
        linear_limit: fields.limits,
        first_opening: fields.first,
        rattlers: network.rattler_ids(),
        dofs: k.dofs,
        diagnostics,
        pile_digest: pile_digest(pile),
    })
}

impl Diagnostics {
    /// How the solve of `k` went: its analysis, its solution, its pivots
    /// (`signs`, and `material`'s where the material part was checked
    /// apart) and the timings.
    fn of(
        k: &stiffness::Stiffness,
        analysis: &solve::Analysis,
        sol: &solve::Solution,
        signs: PivotReport,
        material: Option<&PivotReport>,
        timings: Timings,
    ) -> Diagnostics {
        // signs from K (or its symmetric part), the smallest ratio from the
        // material part where it was checked apart
        let pivots = match material {
            Some(m) if analysis.method() == Method::Lu => PivotReport {
                n_negative: signs.n_negative,
                first_negative: signs.first_negative,
                ..m.clone()
            },
            _ => signs,
        };
        Diagnostics {
            n_dof: k.dofs.n_dof(),
            nnz_k: k.nnz(),
            nnz_l: analysis.nnz_l(),
            method: analysis.method(),
            ordering: analysis.ordering(),
            kind: analysis.kind(),
            symmetric: k.symmetric,
            frictional: k.frictional,
            prestress: k.prestress,
            k_n: k.k_n,
            k_t: k.k_t,
            n_contacts: k.n_contacts,
            relative_residual: sol.relative_residual,
            initial_residual: sol.initial_residual,
            refinement_steps: sol.refinement_steps,
            forward_error_bound: 0.0,
            pivots,
            timings,
        }
    }
}

/// The largest [`solve::forward_error_bound`] over the columns of `x`
/// (NaN if any is).
fn error_bound(
    factor: &solve::Factor<'_>,
    k: &faer::sparse::SparseColMat<usize, Real>,
    x: &faer::Mat<Real>,
    b: &faer::Mat<Real>,
) -> Result<Real, ResponseError> {
    let rows = k
        .to_row_major()
        .map_err(|e| ResponseError::Solve(SolveError::Faer(format!("{e:?}"))))?;
    Ok(solve::forward_error_bound(factor, rows.as_ref(), x, b)
        .into_iter()
        .fold(0.0, |a: Real, v| {
            if v.is_nan() || a.is_nan() {
                Real::NAN
            } else {
                a.max(v)
            }
        }))
}

/// The per-site fields of a response: $d$ of every mobile disk from the
/// solution columns, $D_y$, and the linear limit with the contact that
/// opens first.
struct SiteFields {
    d: Vec<Vec<[Real; 3]>>,
    d_y: Vec<Real>,
    limits: Vec<Option<Real>>,
    first: Vec<Option<(u32, Body)>>,
}

impl SiteFields {
    /// The fields of `sites` from the solution `x` (a column per site) in
    /// the numbering `dofs`, for `nm` mobile disks on `network`.
    fn of(
        sites: &[u32],
        x: &faer::Mat<Real>,
        dofs: &DofMap,
        network: &ContactNetwork,
        nm: usize,
    ) -> SiteFields {
        let mut d_all = Vec::with_capacity(sites.len());
        let mut d_y = Vec::with_capacity(sites.len());
        let mut limits = Vec::with_capacity(sites.len());
        let mut first = Vec::with_capacity(sites.len());
        for (c, &site) in sites.iter().enumerate() {
            let mut d = vec![[0.0; 3]; nm];
            for (i, di) in d.iter_mut().enumerate() {
                for (slot, comp) in [Component::Ux, Component::Uy, Component::Theta]
                    .into_iter()
                    .enumerate()
                {
                    if let Some(q) = dofs.dof(i as u32, comp) {
                        di[slot] = x[(q, c)];
                    }
                }
            }
            d_y.push(d.iter().map(|v| v[1].abs()).sum());
            let mut best: (Option<Real>, Option<(u32, Body)>) = (None, None);
            for nc in network.active_contacts() {
                let di = d[nc.i as usize];
                let dj = match nc.j {
                    Body::Mobile(j) => d[j as usize],
                    Body::Floor(f) if f == site => [0.0, 1.0, 0.0],
                    Body::Floor(_) => [0.0; 3],
                };
                // d delta = -n . (d_i - d_j) per unit push
                let dd = -(nc.geom.n.x * (di[0] - dj[0]) + nc.geom.n.y * (di[1] - dj[1]));
                if dd < 0.0 {
                    let lim = nc.geom.delta / -dd;
                    if best.0.is_none_or(|b| lim < b) {
                        best = (Some(lim), Some((nc.i, nc.j)));
                    }
                }
            }
            limits.push(best.0);
            first.push(best.1);
            d_all.push(d);
        }
        SiteFields {
            d: d_all,
            d_y,
            limits,
            first,
        }
    }
}

/// An analysis, owned or borrowed.
enum AnalysisRef<'a> {
    /// The analysis of $K$, reused.
    Shared(&'a solve::Analysis),
    /// One made for this matrix.
    Own(Box<solve::Analysis>),
}

impl AsRef<solve::Analysis> for AnalysisRef<'_> {
    fn as_ref(&self) -> &solve::Analysis {
        match self {
            AnalysisRef::Shared(a) => a,
            AnalysisRef::Own(a) => a,
        }
    }
}

/// Whether two sparse matrices store entries at the same places.
fn same_pattern(a: &SparseColMat<usize, Real>, b: &SparseColMat<usize, Real>) -> bool {
    let (a, b) = (a.symbolic(), b.symbolic());
    a.nrows() == b.nrows()
        && a.col_ptr() == b.col_ptr()
        && a.col_nnz() == b.col_nnz()
        && a.row_idx() == b.row_idx()
}

/// An $LDL^\top$ analysis of the symmetric `m`: `shared`, the analysis of
/// `of`, when it is an $LDL^\top$ and `of` has the pattern of `m`; a new one
/// otherwise.
fn ldlt_analysis_of<'a>(
    m: &SparseColMat<usize, Real>,
    of: &SparseColMat<usize, Real>,
    shared: &'a solve::Analysis,
) -> Result<AnalysisRef<'a>, SolveError> {
    if shared.method() == Method::Ldlt && same_pattern(m, of) {
        return Ok(AnalysisRef::Shared(shared));
    }
    Ok(AnalysisRef::Own(Box::new(solve::analyze(
        m.as_ref(),
        solve::Kind::Ldlt,
    )?)))
}

/// The pivots of the material part's $LDL^\top$ (on `analysis`, of its
/// pattern); a zero pivot is the floppy-mode error.
fn material_pivots(
    pile: &Pile,
    km: &SparseColMat<usize, Real>,
    dofs: &DofMap,
    analysis: &solve::Analysis,
    params: &SolveParams,
) -> Result<PivotReport, ResponseError> {
    let strict = SolveParams {
        on_zero_pivot: OnZeroPivot::Fail,
        ..*params
    };
    match solve::factorize(analysis, km.as_ref(), &strict) {
        Ok(f) => Ok(f.pivots),
        Err(SolveError::Singular { .. }) => Err(floppy(pile, km, dofs, analysis, params)),
        Err(e) => Err(ResponseError::Solve(e)),
    }
}

/// The floppy-mode error for a singular material part: the zero mode
/// behind the first zero pivot ([`solve::null_vector`]), and the disk it
/// moves most (rotations weighed by the radius, as a length).
fn floppy(
    pile: &Pile,
    k: &SparseColMat<usize, Real>,
    dofs: &DofMap,
    analysis: &solve::Analysis,
    params: &SolveParams,
) -> ResponseError {
    let report = SolveParams {
        on_zero_pivot: OnZeroPivot::Report,
        ..*params
    };
    let count = solve::factorize(analysis, k.as_ref(), &report).map_or(0, |f| f.pivots.n_zero);
    let nv = solve::null_vector(k.as_ref(), params.pivot_tol);
    let weight = |q: usize| -> Real {
        let (i, c) = dofs.owner(q);
        match c {
            Component::Theta => pile.mobile.get(i as usize).map_or(1.0, |d| d.radius),
            _ => 1.0,
        }
    };
    let (dof, moving) = match &nv {
        Some(nv) => {
            let mut best = (0usize, 0.0);
            for (q, &v) in nv.v.iter().enumerate() {
                let a = (v * weight(q)).abs();
                if a > best.1 {
                    best = (q, a);
                }
            }
            // the disks moving at least a tenth as much
            let mut disks: Vec<u32> =
                nv.v.iter()
                    .enumerate()
                    .filter(|&(q, &v)| (v * weight(q)).abs() >= 0.1 * best.1)
                    .map(|(q, _)| dofs.owner(q).0)
                    .collect();
            disks.sort_unstable();
            disks.dedup();
            (best.0, disks)
        }
        None => (0, Vec::new()),
    };
    let (disk, c) = dofs.owner(dof);
    let d = pile.mobile.get(disk as usize);
    let others: Vec<String> = moving
        .iter()
        .filter(|&&i| i != disk)
        .take(10)
        .map(|i| i.to_string())
        .collect();
    ResponseError::Singular {
        count: count.max(1),
        n_dof: dofs.n_dof(),
        disk,
        component: c.as_str(),
        x: d.map_or(Real::NAN, |d| d.x),
        y: d.map_or(Real::NAN, |d| d.y),
        others: if others.is_empty() {
            " and no other disk".to_string()
        } else {
            format!(
                ", with mobile disk(s) {}{}",
                others.join(" "),
                if moving.len() > 11 { " ..." } else { "" }
            )
        },
    }
}

/// The negative pivots, in words, for the indefinite error.
fn negative_words(p: &PivotReport, dofs: &DofMap) -> String {
    if p.n_negative == 0 {
        return String::new();
    }
    let first = p.first_negative.map(|q| {
        let (i, c) = dofs.owner(q);
        format!(" (the first at {} of mobile disk {i})", c.as_str())
    });
    format!(
        ", with {} negative pivot(s){}",
        p.n_negative,
        first.unwrap_or_default()
    )
}

/// Pivot signs of the symmetric part $(K + K^\top)/2$ of an unsymmetric
/// $K$, on the $LDL^\top$ analysis of `reuse` (the material part) when its
/// pattern is that of the symmetric part.
fn symmetric_part_pivots(
    k: &SparseColMat<usize, Real>,
    reuse: Option<(&SparseColMat<usize, Real>, &solve::Analysis)>,
    params: &SolveParams,
) -> Option<PivotReport> {
    use faer::sparse::Triplet;
    let kr = k.as_ref();
    let n = kr.nrows();
    let mut t = Vec::with_capacity(2 * kr.compute_nnz());
    for j in 0..kr.ncols() {
        for (&i, &v) in kr.row_idx_of_col_raw(j).iter().zip(kr.val_of_col(j)) {
            t.push(Triplet::new(i, j, 0.5 * v));
            t.push(Triplet::new(j, i, 0.5 * v));
        }
    }
    let s = SparseColMat::try_new_from_triplets(n, n, &t).ok()?;
    let a = match reuse {
        Some((m, a)) => ldlt_analysis_of(&s, m, a).ok()?,
        None => AnalysisRef::Own(Box::new(
            solve::analyze(s.as_ref(), solve::Kind::Ldlt).ok()?,
        )),
    };
    let report = SolveParams {
        on_zero_pivot: OnZeroPivot::Report,
        ..*params
    };
    solve::factorize(a.as_ref(), s.as_ref(), &report)
        .ok()
        .map(|f| f.pivots)
}

/// $\hat d_y(r)$ and $\Delta(r)$ on a sigma0 x sigma0 grid, relative to the
/// push site: x wrapped to $[-L/2, L/2)$, y from the floor line
/// (PHYSICS.md § Reports), averaged over the sites of the response.
/// Serialized as is in a study's records.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Maps {
    /// Bins in x; bin ix covers $[-L/2 + ix, -L/2 + ix + 1)$.
    pub nx: usize,
    /// Bins in y; bin iy covers $[iy, iy + 1)$.
    pub ny: usize,
    /// Left edge of the first x bin, $-L/2$.
    pub x0: Real,
    /// $\hat d_y$ per bin (row-major, `iy * nx + ix`): $\sum |d_{iy}|$.
    pub d_y_hat: Vec<Real>,
    /// $\Delta_x$ per bin: $\sum d_{ix}$.
    pub delta_x: Vec<Real>,
    /// $\Delta_y$ per bin: $\sum d_{iy}$.
    pub delta_y: Vec<Real>,
    /// Mean number of (non-rattler) disks per bin.
    pub count: Vec<Real>,
}

/// Bin the response of every site on the sigma0 grid and average.
///
/// `r` must be the response of `pile` itself: a response of another pile
/// is [`ResponseError::NotThisPile`] (the disks are compared by their
/// digest, [`pile_digest`]).
pub fn maps(pile: &Pile, r: &Response) -> Result<Maps, ResponseError> {
    let digest = pile_digest(pile);
    if digest != r.pile_digest {
        return Err(ResponseError::NotThisPile {
            n_mobile: pile.mobile.len(),
            response_n_mobile: r.d.first().map_or(0, |d| d.len()),
        });
    }
    Ok(bin_maps(pile, r))
}

/// A digest of what a response depends on in a pile: the width, every
/// disk's position and radius, the contact law (the bits of each number).
/// Compared within one process only (std's hasher).
pub fn pile_digest(pile: &Pile) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    (pile.mobile.len(), pile.floor.len()).hash(&mut h);
    let disks = pile.mobile.iter().chain(&pile.floor);
    let numbers = disks.flat_map(|d| [d.x, d.y, d.radius]);
    for v in [pile.width, pile.law.k_n, pile.law.k_t]
        .into_iter()
        .chain(numbers)
    {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

/// [`maps`] of a response known to be `pile`'s.
fn bin_maps(pile: &Pile, r: &Response) -> Maps {
    let l = pile.width;
    let nx = l.ceil() as usize;
    // y from the floor line (the pushed floor disk's centre; y = 0 for the
    // paper's floor)
    let y0 = r
        .sites
        .first()
        .and_then(|&s| pile.floor.get(s as usize))
        .map_or(0.0, |f| f.y);
    let y_max = pile.mobile.iter().map(|d| d.y - y0).fold(0.0, Real::max);
    let ny = y_max.floor().max(0.0) as usize + 1;
    let mut m = Maps {
        nx,
        ny,
        x0: -0.5 * l,
        d_y_hat: vec![0.0; nx * ny],
        delta_x: vec![0.0; nx * ny],
        delta_y: vec![0.0; nx * ny],
        count: vec![0.0; nx * ny],
    };
    let w = 1.0 / r.sites.len() as Real;
    for (s, &site) in r.sites.iter().enumerate() {
        let xs = pile.floor[site as usize].x;
        for (i, disk) in pile.mobile.iter().enumerate() {
            if r.dofs.dof(i as u32, Component::Ux).is_none() {
                continue;
            }
            let dx = min_image(disk.x - xs, l).0;
            let ix = ((dx - m.x0).floor().max(0.0) as usize).min(nx - 1);
            let iy = ((disk.y - y0).floor().max(0.0) as usize).min(ny - 1);
            let b = iy * nx + ix;
            let d = r.d[s][i];
            m.d_y_hat[b] += w * d[1].abs();
            m.delta_x[b] += w * d[0];
            m.delta_y[b] += w * d[1];
            m.count[b] += w;
        }
    }
    m
}
