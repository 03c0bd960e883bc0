//! Settling: the only module that advances time.
//!
//! Reads a [`Scene`](crate::pile::Scene), its
//! [`ContactLaw`](crate::law::ContactLaw) and
//! [`SettleParams`](crate::pile::SettleParams); produces a settled
//! [`Pile`](crate::pile::Pile). Entry point: [`settle`]. Next stage:
//! [`crate::network`].
//!
//! One step, in order (see [`System`]): one pass over the disks that kicks
//! and drifts them (Newtonian, velocity Verlet) or drifts them with
//! $\dot x = F/\gamma$ (viscous, explicit Euler) and resets each force to
//! gravity $-m g \hat y$; rebuild the Verlet neighbour list from the
//! [`CellList`](crate::geometry::CellList) when a disk has moved half the
//! skin; advance every tangential spring by $ds = v_t\,dt$ and evaluate
//! [`law`](crate::law) for each touching pair, mobile-mobile pairs then
//! mobile-floor pairs; kick again (Newtonian; within a run of steps this kick
//! and the next step's first are one).
//!
//! The physics set is two types, resolved once in [`settle`]: a
//! [`FrictionModel`](crate::law::FrictionModel) ([`Frictionless`](crate::law::Frictionless)
//! stores no spin and no spring) and an [`Integrator`] ([`Newtonian`] or
//! [`Viscous`], which has no inertia).

mod init;
mod push;
mod settle;
mod system;

pub use init::{floor_disks, initial_disks};
pub use push::{
    MAX_PUSH, PushError, PushOutcome, PushParams, RampShape, Reference, StopReason, slow_push,
};
pub use settle::{
    Progress, RunSummary, SKIN, SettleError, Settled, StopCheck, checked_max_kinetic_energy,
    freeze, settle, settle_system, settle_system_from,
};

/// When a pile counts as settled (a settle parameter, so it lives with
/// them in [`crate::pile`]).
pub use crate::pile::StopRule;
pub use system::{Integrator, Newtonian, System, Viscous};
