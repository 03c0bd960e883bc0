//! isopile: settle two-dimensional piles of polydisperse disks, count how
//! close their contact networks are to isostatic, and compute their
//! quasi-static response to the push of a floor disk by a direct sparse
//! solve (Kasahara & Nakanishi, "Isostaticity and Mechanical Response of
//! Two-Dimensional Granular Piles").
//!
//! The pipeline, one way:
//! [`pile::Scene`] + [`law::ContactLaw`] + [`pile::SettleParams`] (or a
//! scene file's [`pile::Recipe`] of the three) → [`dem::settle`] →
//! [`pile::Pile`] (⇄ pile file)
//! → [`network`] → [`stiffness`] → [`solve`] → [`response`], with
//! [`count`] reading the network and [`report`] writing files for other tools.
//!
//! Module map: [`math`] (aliases, minimum image), [`geometry`] (contact
//! frames, cell list), [`law`] (the contact law, shared by the DEM and the
//! stiffness), [`pile`] (data model, file format, import), [`dem`] (the DEM
//! alone: settling and the slow-push MD), [`form`] (what `isopile settle`
//! runs: the DEM with the quasi-static Newton finish and the implicit
//! viscous step, [`form::settle`]; [`dem::settle`] ignores
//! `finish` and `integrator`).
//! Every analysis validates its pile as the file readers do
//! ([`pile::check`]); a geometry they refuse on purpose (walls in the floor
//! list) goes through the `_unchecked` entry points.
//! [`faer`] is re-exported, for the matrices of the [`solve`] API.
//! The response: [`stiffness`] (sparse $K_{ff}$, $K_{fb}$ from per-contact
//! blocks, [`stiffness::assemble`]), [`solve`] (faer $LDL^\top$ / $LU$ with
//! iterative refinement and pivot checks), [`response`] (the floor push,
//! [`response::push_floor_disk`], and the maps). [`count`]: the isostaticity
//! counting report (coordination, rattlers, Maxwell-Calladine count with the
//! exact rank, pebble game, rigid clusters). [`report`]: VTK and Matrix Market.
//! [`study`]: ensembles of realizations from a TOML spec, run in parallel,
//! resumable and sharded, and their report (Table 1, Figs. 2-10).
//! [`modes`]: the soft modes of a pile, the lowest eigenpairs of $K$ or of
//! $K v = \omega^2 M v$ (dense or shift-invert Lanczos), and which of them
//! carry the push response. [`matrix_market`]: the Matrix Market reader
//! behind [`solve::solve_matrix_market`] (`isopile solve`); orderings for
//! large systems (METIS nested dissection) are in [`solve::ordering`].
//! [`draw`]: pictures of a pile (force chains, response arrows, rattlers,
//! rigid clusters, $\zeta$, soft modes) as PNG or SVG, shared by
//! `isopile draw` and the study report.
//!
//! The whole pipeline on 12 disks:
//!
//! ```
//! use isopile::form::settle;
//! use isopile::law::ContactLaw;
//! use isopile::pile::{Recipe, Scene};
//! use isopile::response::{ResponseParams, push_floor_disk};
//!
//! // what to make: 12 disks on a floor of 4, seed 3
//! let scene = Scene { n: 12, width: 4, seed: 3, ..Scene::default() };
//! // the paper's frictionless Newtonian law, k_n = 1e3 m0 g/sigma0
//! let law = ContactLaw::frictionless(1e3);
//! // the settle knobs a scene file with this k_n gets (step, stop rule, ...)
//! let params = Recipe { k_n: 1e3, ..Recipe::default() }.settle_params();
//! let pile = settle(&scene, &law, &params, &mut |_| {})?.pile;
//! assert!(pile.max_kinetic_energy().is_some_and(|ke| ke < 1e-15));
//! // contact network, K_ff and K_fb, one factorization, solve, refinement
//! let r = push_floor_disk(&pile, &ResponseParams::default())?;
//! assert!(r.diagnostics.relative_residual < 1e-12);
//! assert!(r.d_y_sum().is_finite() && r.d_y_sum() > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Each stage is a library call; the `isopile` commands only parse, call
//! and print. Counting the same pile (`isopile count`): coordination
//! $z = (2N_{mm} + N_{mf})/N$, rattlers removed, and the Maxwell-Calladine
//! count $N_{dof} - N_{con} = F - S$ with the exact rank:
//!
//! ```
//! use isopile::count::{CountParams, count};
//! use isopile::dem::settle;
//! use isopile::pile::Recipe;
//!
//! let recipe = Recipe { n: 12, width: 4, k_n: 1e3, seed: 3, ..Recipe::default() };
//! let (scene, law, params) = recipe.resolve()?;
//! let pile = settle(&scene, &law, &params, &mut |_| {})?.pile;
//! let c = count(&pile, &CountParams::default())?;
//! let (co, rg) = (&c.coordination, &c.rigidity);
//! assert_eq!(co.z, (2 * co.n_mm + co.n_mf) as f64 / co.n as f64);
//! // rank-nullity: floppy modes minus states of self-stress
//! assert_eq!(
//!     rg.n_dof as i64 - rg.n_con as i64,
//!     rg.floppy_modes as i64 - rg.self_stress_states as i64
//! );
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The independent check of the linear solve (`isopile push`): the same push
//! in molecular dynamics, $|\delta r_0| = m_0/k_n$, relaxed, against $d$ of
//! [`response::push_floor_disk`]:
//!
//! ```
//! use isopile::dem::{PushParams, settle, slow_push};
//! use isopile::pile::Recipe;
//! use isopile::response::{ResponseParams, Site, push_floor_disk};
//!
//! let recipe = Recipe { n: 12, width: 4, k_n: 1e3, seed: 3, ..Recipe::default() };
//! let (scene, law, params) = recipe.resolve()?;
//! let pile = settle(&scene, &law, &params, &mut |_| {})?.pile;
//! let site = 1;
//! let md = slow_push(&pile, &PushParams::for_pile(&pile, site))?;
//! let params = ResponseParams { site: Site::Index(site as u32), ..ResponseParams::default() };
//! let linear = push_floor_disk(&pile, &params)?;
//! // D_y = sum_i |d_iy| of the MD push against the linear solve
//! let d_y_md: f64 = md.d.iter().map(|d| d.y.abs()).sum();
//! assert!((d_y_md - linear.d_y_sum()).abs() < 1e-2 * linear.d_y_sum());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod count;
pub mod dem;
pub mod draw;
pub mod form;
pub mod geometry;
pub mod inputs;
pub mod law;
pub mod math;
pub mod matrix_market;
pub mod modes;
pub mod network;
pub mod pile;
pub mod report;
pub mod response;
pub mod solve;
pub mod stiffness;
pub mod study;

/// faer, at the version the [`solve`] API is written in (its sparse and
/// dense matrix types).
pub use faer;

/// Whether `e` is a closed pipe (`isopile respond | head`): an io error of
/// kind broken pipe, also inside the serde_json and csv errors that wrap
/// the writes of JSON and CSV reports, and inside the library's typed
/// errors (which show an inner error as their own). Test every error of a
/// chain: a report written to a pipe the reader closed is not a failure.
pub fn is_broken_pipe(e: &(dyn std::error::Error + 'static)) -> bool {
    use std::io::ErrorKind::BrokenPipe;
    e.downcast_ref::<std::io::Error>()
        .is_some_and(|io| io.kind() == BrokenPipe)
        || e.downcast_ref::<serde_json::Error>()
            .is_some_and(|j| j.io_error_kind() == Some(BrokenPipe))
        || e.downcast_ref::<csv::Error>()
            .is_some_and(|x| match x.kind() {
                csv::ErrorKind::Io(io) => io.kind() == BrokenPipe,
                _ => false,
            })
        || e.downcast_ref::<report::WriteError>()
            .is_some_and(|x| x.io_kind() == Some(BrokenPipe))
        || e.downcast_ref::<draw::DrawError>()
            .is_some_and(|x| x.io_kind() == Some(BrokenPipe))
        || e.downcast_ref::<study::StudyError>()
            .is_some_and(|x| x.io_kind() == Some(BrokenPipe))
}
