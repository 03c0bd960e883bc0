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
//! use isopile::law::{ContactLaw, Friction};
//! use isopile::pile::{Disk, Pile, RunInfo, Scene};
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
//!     scene: Scene { n: 1, width: 4, k_n: 1e3, friction: Friction::Frictionless, ..Scene::default() },
//!     law,
//!     run: RunInfo { steps: 0, time: 0.0, dt: 0.0, max_kinetic_energy: 0.0, stop_rule: String::new() },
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

use crate::math::{Real, min_image};
use crate::network::{Body, ContactNetwork, NetworkError, RattlerRule};
use crate::pile::Pile;
use crate::solve::{self, Method, PivotReport, SolveError, SolveParams};
use crate::stiffness::{self, Component, DofMap, Prestress, StiffnessError, StiffnessParams};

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
    #[error("push site {site} is out of range: the pile has {n_floor} floor disks (sites 0 to {})", n_floor - 1)]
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
    /// Floppy modes: $K$ is singular.
    #[error(
        "the stiffness matrix is singular: {count} zero pivot(s) among {n_dof} degrees of freedom; \
         the first is {component} of mobile disk {disk} at (x, y) = ({x:.3}, {y:.3}); the network \
         has floppy modes that the rattler rule does not remove (run `isopile count` on the pile)"
    )]
    Singular {
        /// Number of zero pivots.
        count: usize,
        /// Number of dofs.
        n_dof: usize,
        /// Mobile disk of the first zero pivot.
        disk: u32,
        /// Its component.
        component: &'static str,
        /// Position of that disk.
        x: Real,
        /// Position of that disk.
        y: Real,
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
}

/// The centre push site: the floor disk nearest $x = L/2$, ties to the
/// lower k (PHYSICS.md § Static linear response).
pub fn center_site(pile: &Pile) -> u32 {
    let mid = 0.5 * pile.width;
    let mut best = (Real::INFINITY, 0u32);
    for (k, f) in pile.floor.iter().enumerate() {
        let d = min_image(f.x - mid, pile.width).0.abs();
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
    let sites = sites(pile, params.site)?;
    let friction = pile.scene.friction;
    let frictional = params.stiffness.frictional(friction);
    let mut timings = Timings::default();

    let t = Instant::now();
    let rule = if frictional {
        RattlerRule::Frictional
    } else {
        RattlerRule::Frictionless
    };
    let network = ContactNetwork::from_pile(pile, rule)?;
    timings.network = t.elapsed();

    let t = Instant::now();
    let k = stiffness::assemble(&network, &pile.law, friction, &params.stiffness)?;
    timings.assembly = t.elapsed();

    let singular = |count: usize, dof: usize, dofs: &DofMap| {
        let (disk, c) = dofs.owner(dof);
        let d = &pile.mobile[disk as usize];
        ResponseError::Singular {
            count,
            n_dof: dofs.n_dof(),
            disk,
            component: c.as_str(),
            x: d.x,
            y: d.y,
        }
    };
    let map_solve = |e: SolveError, dofs: &DofMap| match e {
        SolveError::Singular { count, first, .. } => singular(count, first, dofs),
        e => ResponseError::Solve(e),
    };

    // Floppy modes are the null space of the material part (the rigidity
    // matrix), whatever the prestress does to them: a compressive prestress
    // turns a floppy mode into a negative pivot, and an unsymmetric K is
    // solved by LU, whose pivots we do not read. So with prestress on, the
    // material part is factorized by LDL^T too, and its zero pivots are the
    // error; without prestress K is the material part.
    let mut material_pivots = None;
    if k.prestress {
        let t = Instant::now();
        let sp = StiffnessParams {
            prestress: Prestress::Off,
            ..params.stiffness
        };
        let km = stiffness::assemble(&network, &pile.law, friction, &sp)?;
        let a = solve::analyze(km.ff.as_ref(), true).map_err(|e| map_solve(e, &km.dofs))?;
        let f = solve::factorize(&a, km.ff.as_ref(), &params.solve)
            .map_err(|e| map_solve(e, &km.dofs))?;
        material_pivots = Some(f.pivots.clone());
        timings.floppy_check = t.elapsed();
    }

    let analysis = solve::analyze_with(k.ff.as_ref(), k.symmetric, params.solve.supernodal)
        .map_err(|e| map_solve(e, &k.dofs))?;
    timings.analysis = analysis.time;
    let factor = solve::factorize(&analysis, k.ff.as_ref(), &params.solve)
        .map_err(|e| map_solve(e, &k.dofs))?;
    timings.factorization = factor.time;

    let n = k.dofs.n_dof();
    let rhs: Vec<Vec<Real>> = sites.iter().map(|&s| k.push_rhs(s)).collect();
    let b = solve::columns(n, &rhs);
    let sol = solve::solve_refined(&factor, k.ff.as_ref(), &b, &params.solve)
        .map_err(|e| map_solve(e, &k.dofs))?;
    timings.solve = sol.time;

    let nm = pile.mobile.len();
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
                if let Some(q) = k.dofs.dof(i as u32, comp) {
                    di[slot] = sol.x[(q, c)];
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

    let pivots = match (analysis.method(), material_pivots) {
        (Method::Lu, Some(m)) => PivotReport {
            n_negative: 0,
            first_negative: None,
            ..m
        },
        _ => factor.pivots.clone(),
    };
    let diagnostics = Diagnostics {
        n_dof: n,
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
        pivots,
        timings,
    };
    Ok(Response {
        sites,
        d: d_all,
        d_y,
        linear_limit: limits,
        first_opening: first,
        rattlers: network.rattler_ids(),
        dofs: k.dofs,
        diagnostics,
    })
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
pub fn maps(pile: &Pile, r: &Response) -> Maps {
    let l = pile.width;
    let nx = l.ceil() as usize;
    let y_max = pile.mobile.iter().map(|d| d.y).fold(0.0, Real::max);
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
            let iy = (disk.y.floor().max(0.0) as usize).min(ny - 1);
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
