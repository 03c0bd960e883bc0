use serde::{Deserialize, Serialize};

use super::scene::Scene;
use crate::geometry::{ContactGeometry, contact_geometry};
use crate::law::ContactLaw;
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

/// How the pile was settled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// Integration steps taken.
    pub steps: u64,
    /// Simulated time (sqrt(sigma0/g)).
    pub time: Real,
    /// Time step used.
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

/// What the quasi-static finish did (`run.finish` of a pile file).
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
    /// end, m0 g (and m0 g sigma0), in the frame the forces were solved in
    /// (`null` for `dem`).
    pub residual: Option<Real>,
    /// Attempts that failed and sent the pile back to the DEM.
    pub retries: u32,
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
    /// The scene that made the pile.
    pub scene: Scene,
    /// The contact law that was integrated (scene defaults resolved).
    pub law: ContactLaw,
    /// How the pile was settled.
    pub run: RunInfo,
    /// Version of isopile that wrote the pile.
    pub isopile_version: String,
}

impl Pile {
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
    /// (rattlers included).
    pub fn coordination(&self) -> Real {
        let n_mf = self.contacts.iter().filter(|c| c.floor).count();
        let n_mm = self.contacts.len() - n_mf;
        (2 * n_mm + n_mf) as Real / self.mobile.len() as Real
    }
}
