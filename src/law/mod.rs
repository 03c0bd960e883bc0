//! The contact law, shared by the DEM and the stiffness assembly.
//!
//! Reads a [`ContactGeometry`](crate::geometry::ContactGeometry) and the
//! relative motion of the pair; produces the force and torques of paper
//! eqs. (3)-(6) in the conventions of PHYSICS.md § Contact law. Entry point:
//! [`pair_force`]. The DEM ([`crate::dem`]) integrates exactly this function,
//! and the stiffness matrix is its tangent, checked by finite differences.
//!
//! The physics set is a type: [`Frictionless`] and [`Frictional`] implement
//! [`FrictionModel`], whose associated types carry the per-disk spin and the
//! per-contact spring history. For [`Frictionless`] both are `()`, so a
//! frictionless simulation stores no rotations and no springs, and its inner
//! loop has no friction branch.

mod force;
mod model;

pub use force::{
    ContactLaw, K_N_RANGE, LawError, PairForce, RelativeMotion, normal_force, pair_force, slip_rate,
};
pub use model::{Friction, FrictionModel, Frictional, Frictionless};
