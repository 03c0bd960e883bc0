//! Stiffness matrix of a frozen contact network.
//!
//! Reads a [`ContactNetwork`](crate::network::ContactNetwork) and the
//! contact law; produces a [`Stiffness`]: the free-free block $K_{ff}$ and the
//! free-boundary block $K_{fb}$ in compressed sparse columns, assembled from
//! one element block per contact, and the [`DofMap`] that numbers the degrees
//! of freedom. Entry point: [`assemble`]. Next stage: [`crate::solve`].
//!
//! PHYSICS.md § Static linear response: $K$ is the tangent of the static
//! force, so the change of force and torque on the mobile disks is
//! $-K_{ff}\,dq - K_{fb}\,dq_b$. Per contact, with
//! $b_n = (n, 0, -n, 0)$ and $b_t = (t, -a_i, -t, -a_j)$ acting on
//! $(u_i, \theta_i, u_j, \theta_j)$, the element block is the material part
//! $k_n b_n b_n^\top + k_t b_t b_t^\top$ plus the geometric (prestress) part
//! of [`geometric_block`].

mod assemble;
mod block;
mod dof;
mod pattern;

pub use assemble::{Stiffness, StiffnessError, assemble, assemble_with_material};
pub use block::{ElementBlock, add_geometric, contact_block, geometric_block, material_block};
pub use dof::{Component, DofMap};
pub use pattern::FixedPattern;

use crate::law::{ContactLaw, Friction};
use crate::math::Real;
use crate::network::RattlerRule;

/// Whether the response carries tangential springs (and rotations); the
/// `--tangential` flag of the commands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Tangential {
    /// As the pile was made: springs if and only if the pile is frictional.
    #[default]
    #[value(help = "As the pile was made")]
    Auto,
    /// Tangential springs at every contact. On a frictionless pile the
    /// springs start at $s = 0$ with $k_t = 0.2 k_n$: the paper's
    /// "frictional response of frictionless piles" (Fig. 6, open squares).
    #[value(help = "Tangential springs everywhere (s = 0 on a frictionless pile)")]
    On,
    /// No tangential springs, no rotations (frictionless response).
    #[value(help = "No tangential springs")]
    Off,
}

/// The resolved model: which degrees of freedom a disk has and which
/// constraints a contact makes, and so which rattler rule and stiffness
/// terms go with them. Built once from the pile's friction and the user's
/// [`Tangential`] ([`Tangential::dofs`]); the stiffness, the response and
/// the count all read their choice from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dofs {
    /// $(u_x, u_y)$ per disk, one constraint per contact.
    Frictionless,
    /// $(u_x, u_y, \theta)$ per disk, two constraints per contact.
    Frictional,
}

impl Dofs {
    /// Degrees of freedom per disk.
    pub fn per_disk(self) -> usize {
        match self {
            Dofs::Frictionless => 2,
            Dofs::Frictional => 3,
        }
    }

    /// Constraints per contact.
    pub fn per_contact(self) -> usize {
        match self {
            Dofs::Frictionless => 1,
            Dofs::Frictional => 2,
        }
    }

    /// The rattler rule of these degrees of freedom: a disk is a rattler
    /// when its contacts cannot hold it with 2 (or 3) degrees of freedom.
    pub fn rattler_rule(self) -> RattlerRule {
        match self {
            Dofs::Frictionless => RattlerRule::Frictionless,
            Dofs::Frictional => RattlerRule::Frictional,
        }
    }
}

impl Tangential {
    /// The degrees of freedom of this choice on a pile made with
    /// `friction`: `Auto` follows the pile, `On` and `Off` override it.
    pub fn dofs(self, friction: Friction) -> Dofs {
        match (self, friction) {
            (Tangential::On, _) | (Tangential::Auto, Friction::Frictional) => Dofs::Frictional,
            (Tangential::Off, _) | (Tangential::Auto, Friction::Frictionless) => Dofs::Frictionless,
        }
    }
}

/// Whether the geometric (prestress) part of $K$ is included; the
/// `--prestress` flag (its values listed without help).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Prestress {
    /// Material plus geometric part: the exact tangent of the DEM's law.
    #[default]
    #[value(help = None::<&str>)]
    On,
    /// Material part only, $k_n b_n b_n^\top + k_t b_t b_t^\top$.
    #[value(help = None::<&str>)]
    Off,
}

/// Knobs of the assembly. The default is the exact tangent of the law the
/// pile was made with.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffnessParams {
    /// Tangential springs: as the pile (default), on or off.
    pub tangential: Tangential,
    /// Prestress part: on (default) or off.
    pub prestress: Prestress,
}

impl StiffnessParams {
    /// Whether the response has tangential springs, for a pile made with
    /// `friction`.
    pub fn frictional(&self, friction: Friction) -> bool {
        self.tangential.dofs(friction) == Dofs::Frictional
    }

    /// The rattler rule that goes with the degrees of freedom of this
    /// model on a pile made with `friction`: the frictional rule (3 dof per
    /// disk) with tangential springs, else the frictionless one.
    pub fn rattler_rule(&self, friction: Friction) -> RattlerRule {
        self.tangential.dofs(friction).rattler_rule()
    }

    /// The contact law, and with its friction the friction model, a
    /// dynamic simulation of this model integrates on a pile made with
    /// `friction` and `law` (the MD push that checks the response):
    /// frictional with the $k_t$ of [`k_t`](Self::k_t) when the model has
    /// tangential springs, and on a frictionless pile the paper's
    /// frictional law ([`ContactLaw::frictional_response`]); frictionless
    /// otherwise. The MD always has the geometric part, whatever
    /// `prestress` says.
    pub fn dynamic_law(&self, friction: Friction, law: &ContactLaw) -> ContactLaw {
        let frictional = self.frictional(friction);
        let k_t = self.k_t(friction, law.k_n, law.k_t);
        if frictional && friction == Friction::Frictionless {
            law.frictional_response(k_t)
        } else if frictional {
            ContactLaw {
                friction: Friction::Frictional,
                k_t,
                ..*law
            }
        } else {
            ContactLaw {
                friction: Friction::Frictionless,
                k_t,
                ..*law
            }
        }
    }

    /// The tangential stiffness used: the pile's $k_t$ when the pile is
    /// frictional and it is positive, else $0.2 k_n$ (paper Sec. 2), or 0
    /// without springs.
    pub fn k_t(&self, friction: Friction, k_n: Real, pile_k_t: Real) -> Real {
        if !self.frictional(friction) {
            0.0
        } else if friction == Friction::Frictional && pile_k_t > 0.0 {
            pile_k_t
        } else {
            0.2 * k_n
        }
    }
}
