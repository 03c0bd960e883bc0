use serde::{Deserialize, Serialize};

use super::import::ImportFormat;
use super::recipe::Recipe;
use super::scene::{Dynamics, Scene, SettleParams, procedure_name};
use crate::geometry::{ContactGeometry, contact_geometry};
use crate::law::{ContactLaw, Friction};
use crate::math::{Real, Vec2};

/// A disk of a pile by index: a mobile disk or a floor disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Body {
    /// Index into `pile.mobile`.
    Mobile(u32),
    /// Index into `pile.floor`.
    Floor(u32),
}

/// A disk: centre (sigma0), radius (sigma0) and mass (m0).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disk {
    /// Centre x, in $[0, L)$ for mobile disks.
    pub x: Real,
    /// Centre y; the floor line is y = 0.
    pub y: Real,
    /// Radius.
    pub radius: Real,
    /// Mass, $m_0 (2R/\sigma_0)^2$ for the paper's disks.
    pub mass: Real,
}

impl Disk {
    /// The centre as a vector.
    pub fn center(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

/// A contact stored in a pile file: mobile disk `i` touches disk `j`, a
/// mobile disk or (`floor = true`) a floor disk, through periodic image
/// `image` ($r = x_i - (x_j + \mathrm{image}\,L\,\hat x)$).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Mobile disk index.
    pub i: u32,
    /// Index of the other disk, in `mobile` (i < j) or, if `floor`, in `floor`.
    pub j: u32,
    /// Whether j is a floor disk.
    pub floor: bool,
    /// Periodic image of j touching i.
    pub image: i32,
    /// Overlap $\delta$ at the time of saving (sigma0).
    pub delta: Real,
    /// Tangential spring $s$ (sigma0); 0 for frictionless piles. The
    /// tangential force is $f_t = -k_t s$ along $t$.
    pub s: Real,
}

/// What a settle did: steps, time and how it stopped (`run` of a settled
/// pile's origin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// Integration steps taken.
    pub steps: u64,
    /// Simulated time (sqrt(sigma0/g)).
    pub time: Real,
    /// Time step used, sqrt(sigma0/g) (the mean step of an implicit
    /// settle).
    pub dt: Real,
    /// Largest per-disk kinetic energy at the end (m0 g sigma0).
    pub max_kinetic_energy: Real,
    /// The stop rule, in words.
    pub stop_rule: String,
    /// The quasi-static finish, if settling ended with one (`null` for
    /// `--finish none`, and in files written before it existed).
    #[serde(default)]
    pub finish: Option<FinishInfo>,
}

/// What the quasi-static finish did (`run.finish` of a settled pile's
/// origin; `run.finish` of a version-1 pile file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinishInfo {
    /// `newton`: the pile is the static equilibrium Newton found; `dem`:
    /// every attempt changed the network or did not converge, and the
    /// DEM's own stop rule ended the run.
    pub method: String,
    /// Kinetic-energy threshold at the attempt that was accepted (the last
    /// one tried for `dem`), m0 g sigma0.
    pub from_ke: Real,
    /// Newton iterations of the accepted attempt.
    pub iterations: u32,
    /// Largest force or torque imbalance on a disk of the network at the
    /// end, m0 g (and m0 g sigma0), in the frame the forces were solved in:
    /// displacements from the DEM's last positions (`null` for `dem`).
    pub residual: Option<Real>,
    /// Largest force or torque imbalance of the pile as written, m0 g (and
    /// m0 g sigma0): forces from the stored absolute coordinates, what
    /// `info`, `count` and `respond` report. Coordinates rounded to doubles
    /// hold a balance only to about k_n ulp(x) (1e-11 at k_n = 1e4 and
    /// x ~ 20, 1e-6 at k_n = 1e9), so this exceeds `residual` on stiff
    /// piles. `null` for `dem`, and in files written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stored_imbalance: Option<Real>,
    /// Attempts that failed and sent the pile back to the DEM.
    pub retries: u32,
}

/// Where a pile came from (`origin` of a version-2 pile file).
///
/// In files it is a JSON object tagged by `kind`: `"settled"` or
/// `"imported"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Origin {
    /// Settled by isopile ([`crate::dem::settle`], `form::settle`).
    Settled {
        /// What was made.
        scene: Scene,
        /// How it was settled.
        settle: SettleParams,
        /// What the settle did.
        run: RunInfo,
    },
    /// Read from a file made elsewhere ([`import_pile`](super::import_pile)):
    /// contacts recomputed from the geometry, tangential springs from 0.
    Imported {
        /// The format it was read from.
        format: ImportFormat,
        /// The name of the file (without its directory), when read from
        /// one ([`load`](super::load)); `None` for text imported directly.
        source: Option<String>,
        /// What the importer warned about (coarse positions, large
        /// overlaps, missing springs), in words.
        warnings: Vec<String>,
    },
}

/// A frozen pile.
#[derive(Clone, Debug, PartialEq)]
pub struct Pile {
    /// Width L of the periodic strip (sigma0).
    pub width: Real,
    /// Fixed floor disks.
    pub floor: Vec<Disk>,
    /// Mobile disks.
    pub mobile: Vec<Disk>,
    /// Contacts with overlap > 0 at the time of saving.
    pub contacts: Vec<Contact>,
    /// The contact law of the pile, friction included: the one it was
    /// settled with (defaults resolved), or the one given on import.
    pub law: ContactLaw,
    /// Where the pile came from: settled (scene, settle parameters and run)
    /// or imported (format, file, warnings).
    pub origin: Origin,
    /// Version of isopile that wrote the pile.
    pub isopile_version: String,
}

impl Pile {
    /// The scene of a settled pile.
    pub fn scene(&self) -> Option<&Scene> {
        match &self.origin {
            Origin::Settled { scene, .. } => Some(scene),
            Origin::Imported { .. } => None,
        }
    }

    /// The settle parameters of a settled pile.
    pub fn settle_params(&self) -> Option<&SettleParams> {
        match &self.origin {
            Origin::Settled { settle, .. } => Some(settle),
            Origin::Imported { .. } => None,
        }
    }

    /// What the settle of a settled pile did.
    pub fn run(&self) -> Option<&RunInfo> {
        match &self.origin {
            Origin::Settled { run, .. } => Some(run),
            Origin::Imported { .. } => None,
        }
    }

    /// The recipe version 1 stood in for an imported pile
    /// ([`Recipe::for_import`]); `None` for a settled pile.
    pub fn import_recipe(&self) -> Option<Recipe> {
        match &self.origin {
            Origin::Settled { .. } => None,
            Origin::Imported { .. } => {
                Some(Recipe::for_import(self.mobile.len(), self.width, &self.law))
            }
        }
    }

    /// The paper's procedure name `dynamics-init-friction` of a settled
    /// pile; `imported-<format>-<friction>` for an imported one (`imported-
    /// csv-frictionless`): its dynamics and start are not known, and a
    /// label of a procedure it never went through would read as
    /// provenance.
    pub fn procedure(&self) -> String {
        match &self.origin {
            Origin::Settled { scene, settle, .. } => {
                procedure_name(settle.dynamics, scene.init, self.law.friction)
            }
            Origin::Imported { format, .. } => {
                let f = match format {
                    ImportFormat::LammpsDump => "lammps-dump",
                    ImportFormat::LammpsData => "lammps-data",
                    ImportFormat::Csv => "csv",
                };
                let friction = match self.law.friction {
                    Friction::Frictionless => "frictionless",
                    Friction::Frictional => "frictional",
                };
                format!("imported-{f}-{friction}")
            }
        }
    }

    /// The seed of a settled pile; 1 for an imported one, as version 1
    /// printed it ([`Recipe::for_import`]).
    pub fn seed(&self) -> u64 {
        match &self.origin {
            Origin::Settled { scene, .. } => scene.seed,
            Origin::Imported { .. } => {
                Recipe::for_import(self.mobile.len(), self.width, &self.law).seed
            }
        }
    }

    /// The equation of motion a slow push of the pile integrates: the one
    /// it was settled with; Newtonian for an imported pile.
    pub fn dynamics(&self) -> Dynamics {
        self.settle_params()
            .map_or(Dynamics::Newtonian, |p| p.dynamics)
    }

    /// The drag of that equation (m0 sqrt(g/sigma0)): the settle's;
    /// [`DEFAULT_DRAG`](super::DEFAULT_DRAG) for an imported pile.
    pub fn drag(&self) -> Real {
        self.settle_params()
            .map_or(super::scene::DEFAULT_DRAG, |p| p.gamma)
    }

    /// Largest per-disk kinetic energy at the end of the settle, m0 g
    /// sigma0; `None` for an imported pile (its file's velocities, if it
    /// has any, are not read: only its force imbalance says whether it is
    /// at rest).
    pub fn max_kinetic_energy(&self) -> Option<Real> {
        self.run().map(|r| r.max_kinetic_energy)
    }

    /// The disk `b` names.
    ///
    /// # Panics
    /// If the index is out of range (a programmer error: indices come from
    /// the pile itself).
    #[track_caller]
    pub fn disk(&self, b: Body) -> &Disk {
        match b {
            Body::Mobile(i) => &self.mobile[i as usize],
            Body::Floor(k) => &self.floor[k as usize],
        }
    }

    /// The other disk of a contact.
    pub fn other(&self, c: &Contact) -> &Disk {
        if c.floor {
            &self.floor[c.j as usize]
        } else {
            &self.mobile[c.j as usize]
        }
    }

    /// Geometry of a stored contact, recomputed from the disk positions.
    pub fn geometry(&self, c: &Contact) -> Option<ContactGeometry> {
        let a = &self.mobile[c.i as usize];
        let b = self.other(c);
        contact_geometry(a.center(), a.radius, b.center(), b.radius, self.width)
    }

    /// Coordination number $z = (2 N_{mm} + N_{mf}) / N$ of the stored contacts
    /// (rattlers included); NaN for a pile with no mobile disk (which no
    /// reader accepts: [`crate::pile::check`]).
    pub fn coordination(&self) -> Real {
        let n_mf = self.contacts.iter().filter(|c| c.floor).count();
        let n_mm = self.contacts.len() - n_mf;
        (2 * n_mm + n_mf) as Real / self.mobile.len() as Real
    }
}
