//! The one validation of a pile, run by every reader (pile file, CSV,
//! LAMMPS dump and data file) before any command uses the pile.
//!
//! [`check`] refuses, naming the disks (or fields) and the values:
//! - numbers that are not finite, or outside the documented limits
//!   ([`MAX_DISKS`], [`MAX_COORDINATE`], [`RADIUS_RANGE`], [`K_N_RANGE`]);
//! - settle parameters a scene file could not give (the limits of
//!   [`Recipe::validate`](super::Recipe::validate)), a scene whose n or
//!   width is not the pile's; in a version-1 file, a contact law that
//!   disagrees with the scene that made the pile;
//! - a floor that does not tile the strip: floor disks are sorted by x and
//!   every neighbour, across the periodic boundary too, must touch
//!   (a gap or an overlap beyond [`FLOOR_TOLERANCE`] of the pair's radii,
//!   a disk listed twice, a width the floor does not cover);
//! - a strip narrower than twice the largest diameter (the minimum image
//!   would miss contacts), a mobile disk below the floor line, two disks
//!   with the same centre, an overlap beyond the overlap limit
//!   ([`CheckOptions::max_overlap`], at most [`MAX_OVERLAP_FRACTION`] of
//!   the smaller radius);
//! - stored contacts that disagree with the geometry: a stored pair that
//!   does not overlap, an overlap or periodic image that differs from the
//!   one recomputed from the positions beyond round-off
//!   ([`DELTA_TOLERANCE`]), a pair stored twice, a spring on a
//!   frictionless pile.
//!
//! It warns (and goes on) where a user can reasonably mean what the file
//! says: overlapping pairs of a frictional pile with no stored spring start
//! at $s = 0$, as a contact that has just formed does. And it measures
//! what every command that analyses a pile reports: the coordination from
//! the geometry and the largest force and torque imbalance
//! ([`Equilibrium`]).

use std::collections::HashMap;

use super::recipe::Recipe;
use super::types::{Body, Contact, Origin, Pile, RunInfo};
use crate::geometry::{CellList, ContactGeometry, contact_geometry};
use crate::law::Friction;
use crate::math::{Real, Vec2};

/// Most disks (mobile and floor) a pile may hold: 2 million, a pile of
/// about 1400 x 1400 sigma0. Readers check a declared count against it
/// before allocating anything.
pub const MAX_DISKS: usize = 2_000_000;

/// Largest coordinate magnitude and strip width, sigma0. Beyond it the
/// round-off of a coordinate (about $10^{-16}$ of it) exceeds the overlaps
/// of stiff piles ($10^{-6}$ sigma0 at $k_n = 10^6$) by more than 1 %.
pub const MAX_COORDINATE: Real = 1e6;

/// Accepted radii, sigma0 (isopile's length unit is the largest diameter,
/// so the paper's disks have radii 0.45 to 0.5).
pub const RADIUS_RANGE: (Real, Real) = (1e-6, 1e6);

/// Largest disk mass accepted, m0.
pub const MAX_MASS: Real = 1e12;

pub use crate::law::K_N_RANGE;

/// Largest overlap any reader accepts, as a fraction of the smaller
/// radius. Beyond it the smaller disk's centre lies inside the other disk.
/// Soft piles are legitimately far into this range: at $k_n = 10^2$ the
/// bottom of a 20-layer pile carries about 20 m0 g per contact, an
/// overlap near $0.25\,\sigma_0$, half the radius.
pub const MAX_OVERLAP_FRACTION: Real = 1.0;

/// Floor neighbours must touch to within this fraction of their radii sum.
pub const FLOOR_TOLERANCE: Real = 1e-6;

/// A stored overlap may differ from the recomputed one by this much times
/// $(1 + X)$, X the largest coordinate: a few thousand units in the last
/// place of the coordinates, far above the round-off of recomputing it and
/// far below any real change of the positions.
pub const DELTA_TOLERANCE: Real = 1e-12;

/// Force imbalance above which `respond` and `count` warn, in m0 g: the
/// prestress part of K and the rattler rule assume a static pile. A pile
/// settled to the paper's threshold (every disk's kinetic energy below
/// $10^{-15}$ m0 g sigma0) is balanced to $10^{-5}$ m0 g or better; an
/// imported pile whose positions were written with 6 digits is not.
pub const IMBALANCE_WARNING: Real = 1e-3;

/// Knobs of [`check`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckOptions {
    /// Largest overlap accepted, as a fraction of the smaller radius, in
    /// $(0, $ [`MAX_OVERLAP_FRACTION`]$]$.
    pub max_overlap: Real,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            max_overlap: MAX_OVERLAP_FRACTION,
        }
    }
}

impl CheckOptions {
    /// Check the options themselves.
    pub fn validate(&self) -> Result<(), PileError> {
        let m = self.max_overlap;
        if !(m.is_finite() && m > 0.0 && m <= MAX_OVERLAP_FRACTION) {
            return Err(PileError::Invalid {
                field: "max_overlap".into(),
                value: format!("{m:?}"),
                reason: format!(
                    "must be a fraction of the smaller radius in (0, {MAX_OVERLAP_FRACTION}] \
                     (beyond one radius a disk's centre lies inside its neighbour)"
                ),
            });
        }
        Ok(())
    }
}

/// Why a pile is refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PileError {
    /// I/O failure while reading or writing.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Not JSON, truncated, or a field of the wrong type.
    #[error("not a valid pile document")]
    Parse(#[from] serde_json::Error),
    /// A field that does not parse: its path in the document
    /// (`contacts[0].i`), and what is wrong.
    #[error("not a valid pile document: field `{path}`{hint}")]
    Field {
        /// Path of the field, `.`-separated, `[k]` for list entries.
        path: String,
        /// What is wrong.
        #[source]
        source: serde_json::Error,
        /// A word on the likely cause, or nothing.
        hint: &'static str,
    },
    /// The `format` tag is missing or different.
    #[error("field `format` must be \"{}\", got {found}", super::FORMAT)]
    Format {
        /// What the file holds.
        found: String,
    },
    /// A version this build does not know.
    #[error(
        "field `version`: unknown pile version {found} (this isopile reads versions 1 to {})",
        super::VERSION
    )]
    Version {
        /// What the file holds.
        found: String,
    },
    /// A field with an impossible value.
    #[error("field `{field}` {reason}, got {value}")]
    Invalid {
        /// Path of the field, e.g. `mobile[17].radius`.
        field: String,
        /// The offending value.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// Disks whose positions, or whose stored contacts, do not make a
    /// pile; the message names them and the values.
    #[error("{0}")]
    Geometry(String),
}

/// A warning of [`check`]: the pile is used, with what the warning says.
#[derive(Clone, Debug, PartialEq)]
pub enum PileWarning {
    /// Overlapping pairs of a frictional pile with no stored spring: they
    /// start at $s = 0$.
    MissingSprings {
        /// How many.
        count: usize,
        /// The first one (mobile disk, other disk).
        first: (u32, Body),
    },
    /// Overlapping pairs of a frictionless pile missing from its (not
    /// empty) stored contacts: the contacts of the geometry are used.
    UnlistedContacts {
        /// How many.
        count: usize,
        /// The first one (mobile disk, other disk).
        first: (u32, Body),
    },
}

/// Net force and torque on the mobile disks from the static contact law
/// ($f_n = k_n \delta$, $f_t = -k_t s$) and gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    /// Largest $|\sum_c F_c - m g \hat y|$ over the mobile disks, m0 g.
    pub max_force: Real,
    /// The disk where it is.
    pub force_disk: u32,
    /// Largest $|\sum_c \tau_c|$, m0 g sigma0 (0 without springs).
    pub max_torque: Real,
    /// The disk where it is.
    pub torque_disk: u32,
}

impl Equilibrium {
    /// Whether the imbalance is above [`IMBALANCE_WARNING`].
    pub fn is_static(&self) -> bool {
        self.max_force <= IMBALANCE_WARNING && self.max_torque <= IMBALANCE_WARNING
    }

    /// The warning `respond` and `count` print for a pile that is not
    /// static, or `None`.
    pub fn warning(&self) -> Option<String> {
        (!self.is_static()).then(|| {
            format!(
                "the pile is not in static equilibrium: the largest force imbalance is {:.2e} m0 g \
                 (mobile disk {}) and the largest torque imbalance {:.2e} m0 g sigma0 (mobile disk {}), \
                 above {IMBALANCE_WARNING:e}; the prestress part of K and the rattler rule assume a \
                 static pile (settle it further, or write positions with all 17 digits)",
                self.max_force, self.force_disk, self.max_torque, self.torque_disk
            )
        })
    }
}

/// What [`check`] measured on an accepted pile.
#[derive(Clone, Debug, PartialEq)]
pub struct PileReport {
    /// Mobile-mobile contacts recomputed from the positions.
    pub n_mm: usize,
    /// Mobile-floor contacts recomputed from the positions.
    pub n_mf: usize,
    /// $z = (2 N_{mm} + N_{mf}) / N$ from the positions.
    pub z: Real,
    /// Largest overlap as a fraction of the smaller radius of its pair.
    pub max_overlap_fraction: Real,
    /// Force and torque balance.
    pub equilibrium: Equilibrium,
    /// What was accepted with a warning.
    pub warnings: Vec<PileWarning>,
    /// The contacts of the geometry, sorted by (i, j): the stored entry
    /// where the file has the pair, else one with $s = 0$. The readers put
    /// these in the pile, so every command sees the same contacts.
    pub contacts: Vec<Contact>,
}

impl PileWarning {
    /// The warning in words, naming disks with `name`.
    pub fn describe(&self, name: &dyn DiskNames) -> String {
        match self {
            PileWarning::MissingSprings { count, first } => format!(
                "{count} overlapping pair(s) of this frictional pile have no stored tangential \
                 spring (the first: {} and {}); they start at s = 0, as a contact that has just \
                 formed does",
                name.one(Body::Mobile(first.0)),
                name.one(first.1)
            ),
            PileWarning::UnlistedContacts { count, first } => format!(
                "{count} overlapping pair(s) are missing from the stored contacts (the first: {} \
                 and {}); isopile uses the contacts of the geometry",
                name.one(Body::Mobile(first.0)),
                name.one(first.1)
            ),
        }
    }
}

/// A touching pair found from the positions: mobile disk `i` and `j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touching {
    /// Mobile disk (for mobile pairs, `i < j`).
    pub i: u32,
    /// The other disk.
    pub j: Body,
    /// The contact frame, $n$ from j to i.
    pub geom: ContactGeometry,
}

/// Every pair with overlap $\delta > 0$, from the positions (cell list,
/// minimum image), sorted by (i, j). Two disks with the same centre are
/// an error (no normal is defined): `Err((a, b))`.
pub fn touching_pairs(pile: &Pile) -> Result<Vec<Touching>, (Body, Body)> {
    let n = pile.mobile.len();
    let pos: Vec<Vec2> = pile
        .mobile
        .iter()
        .chain(&pile.floor)
        .map(|d| d.center())
        .collect();
    let radius: Vec<Real> = pile
        .mobile
        .iter()
        .chain(&pile.floor)
        .map(|d| d.radius)
        .collect();
    let body = |k: usize| {
        if k < n {
            Body::Mobile(k as u32)
        } else {
            Body::Floor((k - n) as u32)
        }
    };
    let mut pairs = Vec::new();
    CellList::new().pairs(&pos, &radius, pile.width, 0.0, n, &mut pairs);
    let mut out = Vec::with_capacity(pairs.len());
    for (a, b) in pairs {
        let (a, b) = (a as usize, b as usize);
        let geom = contact_geometry(pos[a], radius[a], pos[b], radius[b], pile.width)
            .ok_or((body(a), body(b)))?;
        if geom.delta > 0.0 {
            out.push(Touching {
                i: a as u32,
                j: body(b),
                geom,
            });
        }
    }
    Ok(out)
}

/// How messages name disks: the JSON reader by field (`mobile[17]`), an
/// importer by the line of its file.
pub trait DiskNames {
    /// One disk.
    fn one(&self, b: Body) -> String;
    /// Two disks, e.g. `the disks of lines 3 and 12`.
    fn pair(&self, a: Body, b: Body) -> String {
        format!("{} and {}", self.one(a), self.one(b))
    }
}

/// The names of the pile file's fields: `mobile[17]`, `floor[3]`.
#[derive(Clone, Copy, Debug, Default)]
pub struct FieldNames;

impl DiskNames for FieldNames {
    fn one(&self, b: Body) -> String {
        match b {
            Body::Mobile(i) => format!("mobile[{i}]"),
            Body::Floor(k) => format!("floor[{k}]"),
        }
    }
}

fn invalid(field: String, value: impl Value, reason: impl Into<String>) -> PileError {
    PileError::Invalid {
        field,
        value: value.show(),
        reason: reason.into(),
    }
}

/// A value as an error message shows it: floats short (`1e-300`, not
/// `0.000...1`), everything else as displayed.
trait Value {
    fn show(&self) -> String;
}

impl Value for Real {
    fn show(&self) -> String {
        format!("{self:?}")
    }
}

impl Value for u32 {
    fn show(&self) -> String {
        self.to_string()
    }
}

impl Value for usize {
    fn show(&self) -> String {
        self.to_string()
    }
}

impl Value for &str {
    fn show(&self) -> String {
        self.to_string()
    }
}

impl Value for String {
    fn show(&self) -> String {
        self.clone()
    }
}

/// Validate `pile`; `name` names a disk in messages (the JSON reader's
/// [`FieldNames`], or the line of an imported file). See the module doc
/// for what is refused and what is only reported.
pub fn check(
    pile: &Pile,
    opts: &CheckOptions,
    name: &dyn DiskNames,
) -> Result<PileReport, PileError> {
    check_versioned(pile, opts, name, None)
}

/// [`check`], with the checks of the origin made against `recipe` when
/// there is one: the flat scene of a version-1 file, or the recipe
/// version 1 stood in for a pile being imported. Its fields are named
/// `scene.<key>` and the law must be its [`Recipe::contact_law`], as
/// version 1 checked them.
pub(crate) fn check_versioned(
    pile: &Pile,
    opts: &CheckOptions,
    name: &dyn DiskNames,
    recipe: Option<&Recipe>,
) -> Result<PileReport, PileError> {
    opts.validate()?;
    check_fields(pile, name)?;
    check_law(pile, recipe)?;
    check_floor(pile, name)?;
    let touching = touching_pairs(pile).map_err(|(a, b)| {
        PileError::Geometry(format!(
            "{} have the same centre; no contact normal is defined (a disk listed twice?)",
            name.pair(a, b)
        ))
    })?;
    let mut max_fraction: Real = 0.0;
    for t in &touching {
        let ri = pile.mobile[t.i as usize].radius;
        let rj = pile.disk(t.j).radius;
        let fraction = t.geom.delta / ri.min(rj);
        if fraction > opts.max_overlap {
            return Err(PileError::Geometry(format!(
                "{} overlap by {:.6} sigma0, {:.1} % of the smaller radius, more than the \
                 {:?} % accepted: not a pile of these disks (check the units of the radii and of \
                 the width, or raise --max-overlap up to {MAX_OVERLAP_FRACTION})",
                name.pair(Body::Mobile(t.i), t.j),
                t.geom.delta,
                100.0 * fraction,
                100.0 * opts.max_overlap
            )));
        }
        max_fraction = max_fraction.max(fraction);
    }
    // version 1 named the friction in the scene, version 2 in the law
    let friction_field = if recipe.is_some() {
        "scene.friction"
    } else {
        "law.friction"
    };
    let (springs, contacts, warnings) =
        check_stored_contacts(pile, &touching, name, friction_field)?;
    let n_mf = touching
        .iter()
        .filter(|t| matches!(t.j, Body::Floor(_)))
        .count();
    let n_mm = touching.len() - n_mf;
    let equilibrium = equilibrium(pile, &touching, &springs);
    Ok(PileReport {
        n_mm,
        n_mf,
        z: (2 * n_mm + n_mf) as Real / pile.mobile.len() as Real,
        max_overlap_fraction: max_fraction,
        equilibrium,
        warnings,
        contacts,
    })
}

fn check_fields(p: &Pile, name: &dyn DiskNames) -> Result<(), PileError> {
    if !(p.width.is_finite() && p.width > 0.0 && p.width <= MAX_COORDINATE) {
        return Err(invalid(
            "width".into(),
            p.width,
            format!("must be positive and at most {MAX_COORDINATE:e} sigma0"),
        ));
    }
    if p.mobile.is_empty() {
        return Err(invalid(
            "mobile".into(),
            "[]",
            "must hold at least one disk (the pile is empty)",
        ));
    }
    if p.floor.is_empty() {
        return Err(invalid(
            "floor".into(),
            "[]",
            "must hold at least one disk (a pile rests on a fixed floor)",
        ));
    }
    let total = p.mobile.len() + p.floor.len();
    if total > MAX_DISKS {
        return Err(invalid(
            "mobile".into(),
            format!("{total} disks"),
            format!("must hold at most {MAX_DISKS} disks with the floor"),
        ));
    }
    let (r_lo, r_hi) = RADIUS_RANGE;
    let tol = 1e-9 * p.width;
    let mut d_max: (Real, Body) = (0.0, Body::Mobile(0));
    let bodies = (0..p.mobile.len() as u32)
        .map(Body::Mobile)
        .chain((0..p.floor.len() as u32).map(Body::Floor));
    for (d, b) in p.mobile.iter().chain(&p.floor).zip(bodies) {
        let n = name.one(b);
        for (f, v) in [("x", d.x), ("y", d.y)] {
            if !v.is_finite() {
                return Err(invalid(format!("{n}.{f}"), v, "must be finite"));
            }
            if v.abs() > MAX_COORDINATE {
                return Err(invalid(
                    format!("{n}.{f}"),
                    v,
                    format!(
                        "must be at most {MAX_COORDINATE:e} sigma0 in magnitude (isopile's unit \
                         of length is the largest diameter)"
                    ),
                ));
            }
        }
        if !(d.radius.is_finite() && d.radius > 0.0) {
            return Err(invalid(
                format!("{n}.radius"),
                d.radius,
                "must be positive and finite",
            ));
        }
        if !(r_lo..=r_hi).contains(&d.radius) {
            return Err(invalid(
                format!("{n}.radius"),
                d.radius,
                format!(
                    "must lie in [{r_lo:e}, {r_hi:e}] sigma0 (isopile's unit of length is the \
                     largest diameter; check the units)"
                ),
            ));
        }
        if !(d.mass.is_finite() && d.mass > 0.0) {
            return Err(invalid(
                format!("{n}.mass"),
                d.mass,
                "must be positive and finite",
            ));
        }
        if d.mass > MAX_MASS {
            return Err(invalid(
                format!("{n}.mass"),
                d.mass,
                format!("must be at most {MAX_MASS:e} m0 (the mass of a disk of diameter sigma0)"),
            ));
        }
        if 2.0 * d.radius > d_max.0 {
            d_max = (2.0 * d.radius, b);
        }
    }
    if p.width < 2.0 * d_max.0 {
        return Err(invalid(
            "width".into(),
            p.width,
            format!(
                "must be at least twice the largest diameter ({} has diameter {}): on a narrower \
                 periodic strip a disk touches its own image and the minimum image misses contacts",
                name.one(d_max.1),
                d_max.0
            ),
        ));
    }
    let bodies = (0..p.mobile.len() as u32)
        .map(Body::Mobile)
        .chain((0..p.floor.len() as u32).map(Body::Floor));
    for (d, b) in p.mobile.iter().chain(&p.floor).zip(bodies) {
        if d.x < -tol || d.x > p.width + tol {
            return Err(invalid(
                format!("{}.x", name.one(b)),
                d.x,
                format!("must lie in the periodic strip [0, {:?})", p.width),
            ));
        }
    }
    let (nm, nf) = (p.mobile.len(), p.floor.len());
    for (k, c) in p.contacts.iter().enumerate() {
        if c.i as usize >= nm {
            return Err(invalid(
                format!("contacts[{k}].i"),
                c.i,
                format!("must index a mobile disk (0 to {})", nm - 1),
            ));
        }
        let bound = if c.floor { nf } else { nm };
        if c.j as usize >= bound {
            return Err(invalid(
                format!("contacts[{k}].j"),
                c.j,
                format!(
                    "must index a {} disk (0 to {})",
                    if c.floor { "floor" } else { "mobile" },
                    bound - 1
                ),
            ));
        }
        if !c.floor && c.j == c.i {
            return Err(invalid(
                format!("contacts[{k}].j"),
                c.j,
                "must differ from i",
            ));
        }
        for (f, v) in [("delta", c.delta), ("s", c.s)] {
            if !v.is_finite() {
                return Err(invalid(format!("contacts[{k}].{f}"), v, "must be finite"));
            }
            if v.abs() > MAX_COORDINATE {
                return Err(invalid(
                    format!("contacts[{k}].{f}"),
                    v,
                    format!(
                        "must be at most {MAX_COORDINATE:e} sigma0 in magnitude, as a coordinate \
                         (a length of a million disk diameters is a unit mistake)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The contact law in range, the run record finite, and the origin
/// consistent with the pile: a settled pile's scene and settle parameters
/// within a scene file's limits, its n and width the pile's (against
/// `recipe` when given, see [`check_versioned`]).
fn check_law(p: &Pile, recipe: Option<&Recipe>) -> Result<(), PileError> {
    if let Some(r) = p.run() {
        check_run(
            r,
            if recipe.is_some() {
                "run"
            } else {
                "origin.run"
            },
        )?;
    }
    let scene_width = match recipe {
        Some(r) => Some(("scene.width", r.width)),
        None => p.scene().map(|s| ("origin.scene.width", s.width)),
    };
    if let Some((field, width)) = scene_width {
        if (width as Real - p.width).abs() > 0.5 {
            return Err(invalid(
                field.into(),
                width,
                format!(
                    "must be the strip width {:?} rounded (the scene says how the pile was made)",
                    p.width
                ),
            ));
        }
    }
    p.law
        .validate()
        .map_err(|e| invalid(format!("law.{}", e.field), e.value, e.reason))?;
    match recipe {
        Some(r) => check_recipe(p, r),
        None => check_origin(p),
    }
}

/// A run record's numbers are non-negative and finite (fields named
/// `<at>.dt`, ...).
fn check_run(r: &RunInfo, at: &str) -> Result<(), PileError> {
    for (f, v) in [
        ("dt", r.dt),
        ("time", r.time),
        ("max_kinetic_energy", r.max_kinetic_energy),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                format!("{at}.{f}"),
                v,
                "must be non-negative and finite",
            ));
        }
    }
    if let Some(fi) = &r.finish {
        for (f, v) in [("from_ke", Some(fi.from_ke)), ("residual", fi.residual)] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(invalid(
                    format!("{at}.finish.{f}"),
                    v,
                    "must be non-negative and finite",
                ));
            }
        }
    }
    Ok(())
}

/// Version 1's checks of a pile against its flat scene: the scene within
/// its limits, its n the pile's, the law the scene's.
fn check_recipe(p: &Pile, r: &Recipe) -> Result<(), PileError> {
    r.validate().map_err(|e| match e {
        super::SceneError::Invalid {
            field,
            value,
            reason,
        } => invalid(format!("scene.{field}"), value, reason),
    })?;
    if r.n != p.mobile.len() {
        return Err(invalid(
            "scene.n".into(),
            r.n,
            format!(
                "must be the number of mobile disks, {} (the scene says how the pile was made)",
                p.mobile.len()
            ),
        ));
    }
    let want = r.contact_law();
    for (f, have, want) in [
        ("k_n", p.law.k_n, want.k_n),
        ("k_t", p.law.k_t, want.k_t),
        ("gamma_n", p.law.gamma_n, want.gamma_n),
        ("gamma_t", p.law.gamma_t, want.gamma_t),
    ] {
        if have != want {
            return Err(invalid(
                format!("law.{f}"),
                have,
                format!(
                    "must agree with the scene, which gives {f} = {want} (scene.k_n = {}, \
                     friction {}); a pile is settled with its scene's contact law, so edit both \
                     or neither",
                    r.k_n,
                    r.friction.as_str()
                ),
            ));
        }
    }
    Ok(())
}

/// The typed origin: a settled pile's scene and settle parameters within
/// a scene file's limits (checked as the [`Recipe::from_parts`] they make)
/// and its n the pile's; an imported pile within the limits of the recipe
/// version 1 stood in for it ([`Recipe::for_import`]). Fields are named
/// as in a version-2 file.
fn check_origin(p: &Pile) -> Result<(), PileError> {
    let (recipe, settled) = match &p.origin {
        Origin::Settled { scene, settle, .. } => {
            let s = &settle.stop;
            if !(s.check_interval.is_finite() && s.check_interval > 0.0) {
                return Err(invalid(
                    "origin.settle.stop.check_interval".into(),
                    s.check_interval,
                    "must be positive and finite",
                ));
            }
            if s.checks_in_a_row == 0 {
                return Err(invalid(
                    "origin.settle.stop.checks_in_a_row".into(),
                    s.checks_in_a_row,
                    "must be at least 1",
                ));
            }
            (Recipe::from_parts(scene, &p.law, settle), true)
        }
        Origin::Imported { .. } => (Recipe::for_import(p.mobile.len(), p.width, &p.law), false),
    };
    recipe.validate().map_err(|e| match e {
        super::SceneError::Invalid {
            field,
            value,
            reason,
        } => {
            let name = match field {
                "k_n" | "k_t" | "gamma_n" | "gamma_t" | "friction" => format!("law.{field}"),
                "n" if !settled => "mobile".into(),
                "width" if !settled => "width".into(),
                "n" | "width" | "init" | "seed" => format!("origin.scene.{field}"),
                _ if !settled => "law.k_n".into(),
                _ => format!("origin.settle.{field}"),
            };
            invalid(name, value, reason)
        }
    })?;
    if let Some(scene) = p.scene().filter(|s| s.n != p.mobile.len()) {
        return Err(invalid(
            "origin.scene.n".into(),
            scene.n,
            format!(
                "must be the number of mobile disks, {} (the scene says how the pile was made)",
                p.mobile.len()
            ),
        ));
    }
    Ok(())
}

/// The floor tiles the strip: sorted by x, every neighbour (the last and
/// the first across the periodic boundary too) touches.
fn check_floor(p: &Pile, name: &dyn DiskNames) -> Result<(), PileError> {
    let mut order: Vec<usize> = (0..p.floor.len()).collect();
    order.sort_by(|&a, &b| p.floor[a].x.total_cmp(&p.floor[b].x).then(a.cmp(&b)));
    let nf = order.len();
    for w in 0..nf {
        let (a, b) = (order[w], order[(w + 1) % nf]);
        let (da, db) = (&p.floor[a], &p.floor[b]);
        let wraps = w + 1 == nf;
        let dx = db.x - da.x + if wraps { p.width } else { 0.0 };
        let dy = db.y - da.y;
        let dist = (dx * dx + dy * dy).sqrt();
        let reach = da.radius + db.radius;
        let gap = dist - reach;
        let (fa, fb) = (
            name.one(Body::Floor(a as u32)),
            name.one(Body::Floor(b as u32)),
        );
        if a != b && dist <= 1e-12 * reach {
            return Err(PileError::Geometry(format!(
                "{fa} and {fb} are the same floor disk (x = {}, y = {}): listed twice",
                da.x, da.y
            )));
        }
        if gap < -FLOOR_TOLERANCE * reach {
            return Err(PileError::Geometry(format!(
                "{fa} (x = {}) and {fb} (x = {}) overlap by {:.6} sigma0: the floor must tile \
                 the strip, each floor disk touching its neighbours without overlap",
                da.x, db.x, -gap
            )));
        }
        if gap > FLOOR_TOLERANCE * reach {
            let what = if wraps {
                format!(
                    "the floor does not cover the width {}: its disks span {:.6} sigma0, leaving \
                     a gap of {gap:.6} between {fa} (x = {}) and {fb} (x = {}) across the periodic \
                     boundary",
                    p.width,
                    p.width - gap,
                    da.x,
                    db.x
                )
            } else {
                format!(
                    "gap of {gap:.6} sigma0 between {fa} (x = {}) and {fb} (x = {}): the floor \
                     must tile the strip, each floor disk touching its neighbours",
                    da.x, db.x
                )
            };
            return Err(PileError::Geometry(what));
        }
    }
    let line = p.floor.iter().map(|f| f.y).fold(Real::INFINITY, Real::min);
    if let Some((i, d)) = p.mobile.iter().enumerate().find(|(_, d)| d.y < line) {
        return Err(PileError::Geometry(format!(
            "{} is below the floor: its centre is at y = {}, the floor line at y = {line}",
            name.one(Body::Mobile(i as u32)),
            d.y
        )));
    }
    Ok(())
}

/// Normalized key of a pair: (mobile i, other) with i < j for mobile
/// pairs, and the sign that takes the spring to that orientation (t flips
/// with n, so a spring measured along t flips too).
fn pair_key(i: u32, j: Body) -> ((u32, Body), Real) {
    match j {
        Body::Mobile(j) if j < i => ((j, Body::Mobile(i)), -1.0),
        j => ((i, j), 1.0),
    }
}

/// Compare the stored contacts with the recomputed ones; returns the
/// spring of every touching pair (0 where none is stored) and warnings.
#[allow(clippy::type_complexity)]
fn check_stored_contacts(
    p: &Pile,
    touching: &[Touching],
    name: &dyn DiskNames,
    friction_field: &str,
) -> Result<(Vec<Real>, Vec<Contact>, Vec<PileWarning>), PileError> {
    let scale = 1.0
        + p.mobile
            .iter()
            .chain(&p.floor)
            .map(|d| d.x.abs().max(d.y.abs()))
            .fold(p.width, Real::max);
    let tol = DELTA_TOLERANCE * scale;
    let frictional = p.law.friction == Friction::Frictional;
    let mut stored: HashMap<(u32, Body), (usize, Real)> = HashMap::with_capacity(p.contacts.len());
    for (k, c) in p.contacts.iter().enumerate() {
        let j = if c.floor {
            Body::Floor(c.j)
        } else {
            Body::Mobile(c.j)
        };
        let (ni, nj) = (name.one(Body::Mobile(c.i)), name.one(j));
        if !frictional && c.s != 0.0 {
            return Err(PileError::Geometry(format!(
                "contacts[{k}] ({ni} and {nj}) stores a tangential spring s = {}, but the pile is \
                 frictionless ({friction_field} = none): a frictionless pile has no springs",
                c.s
            )));
        }
        let (key, sign) = pair_key(c.i, j);
        if let Some((k0, _)) = stored.insert(key, (k, sign * c.s)) {
            return Err(PileError::Geometry(format!(
                "contacts[{k0}] and contacts[{k}] are the same pair ({ni} and {nj}): a contact \
                 is stored once"
            )));
        }
        let Some(g) = p.geometry(c) else {
            return Err(PileError::Geometry(format!(
                "contacts[{k}]: {ni} and {nj} have the same centre"
            )));
        };
        if g.delta < -tol {
            return Err(PileError::Geometry(format!(
                "contacts[{k}]: {ni} and {nj} do not touch: the overlap recomputed from their \
                 positions is {:e} sigma0 (stored: {:e}); the positions and the contacts of the \
                 file disagree",
                g.delta, c.delta
            )));
        }
        if (g.delta - c.delta).abs() > tol + 1e-9 * c.delta.abs() {
            return Err(PileError::Geometry(format!(
                "contacts[{k}].delta = {:e} disagrees with the overlap of {ni} and {nj} \
                 recomputed from their positions, {:e} (difference {:.2e}, beyond round-off); \
                 were the positions rounded or edited?",
                c.delta,
                g.delta,
                (g.delta - c.delta).abs()
            )));
        }
        if g.image != c.image {
            return Err(PileError::Geometry(format!(
                "contacts[{k}].image = {} disagrees with the periodic image through which {ni} \
                 and {nj} touch, {}",
                c.image, g.image
            )));
        }
    }
    let mut springs = Vec::with_capacity(touching.len());
    let mut contacts = Vec::with_capacity(touching.len());
    let mut missing = 0usize;
    let mut first = None;
    for t in touching {
        let (key, _) = pair_key(t.i, t.j);
        match stored.get(&key) {
            Some(&(k, s)) => {
                springs.push(s);
                contacts.push(p.contacts[k]);
            }
            None => {
                springs.push(0.0);
                missing += 1;
                first.get_or_insert((t.i, t.j));
                let (j, floor) = match t.j {
                    Body::Mobile(j) => (j, false),
                    Body::Floor(k) => (k, true),
                };
                contacts.push(Contact {
                    i: t.i,
                    j,
                    floor,
                    image: t.geom.image,
                    delta: t.geom.delta,
                    s: 0.0,
                });
            }
        }
    }
    let mut warnings = Vec::new();
    if let (true, Some(first)) = (missing > 0, first) {
        if frictional {
            warnings.push(PileWarning::MissingSprings {
                count: missing,
                first,
            });
        } else if !p.contacts.is_empty() {
            warnings.push(PileWarning::UnlistedContacts {
                count: missing,
                first,
            });
        }
    }
    Ok((springs, contacts, warnings))
}

/// Net force and torque on every mobile disk: the static law
/// $f_n = k_n \delta$ along $n$, $f_t = -k_t s$ along $t$, torques
/// $-a f_t$, and gravity $-m g \hat y$ (units m0 g, m0 g sigma0).
fn equilibrium(p: &Pile, touching: &[Touching], springs: &[Real]) -> Equilibrium {
    let n = p.mobile.len();
    let mut force: Vec<Vec2> = p.mobile.iter().map(|d| Vec2::new(0.0, -d.mass)).collect();
    let mut torque = vec![0.0; n];
    for (t, &s) in touching.iter().zip(springs) {
        let g = &t.geom;
        let f_n = p.law.k_n * g.delta;
        let f_t = -p.law.k_t * s;
        let f = f_n * g.n + f_t * g.t;
        force[t.i as usize] += f;
        torque[t.i as usize] -= g.arm_i * f_t;
        if let Body::Mobile(j) = t.j {
            force[j as usize] -= f;
            torque[j as usize] -= g.arm_j * f_t;
        }
    }
    let mut e = Equilibrium {
        max_force: 0.0,
        force_disk: 0,
        max_torque: 0.0,
        torque_disk: 0,
    };
    for i in 0..n {
        let f = force[i].norm();
        if f > e.max_force {
            e.max_force = f;
            e.force_disk = i as u32;
        }
        let t = torque[i].abs();
        if t > e.max_torque {
            e.max_torque = t;
            e.torque_disk = i as u32;
        }
    }
    e
}
