//! isopile: settle two-dimensional piles of polydisperse disks, count how
//! close their contact networks are to isostatic, and compute their
//! quasi-static response to the push of a floor disk by a direct sparse
//! solve (Kasahara & Nakanishi, "Isostaticity and Mechanical Response of
//! Two-Dimensional Granular Piles").
//!
//! The pipeline, one way:
//! [`pile::Scene`] → [`dem::settle`] → [`pile::Pile`] (⇄ pile file)
//! → [`network`] → stiffness → solve → response.
//!
//! Module map: [`math`] (aliases, minimum image), [`geometry`] (contact
//! frames, cell list), [`law`] (the contact law, shared by the DEM and the
//! stiffness), [`pile`] (data model and file format), [`dem`] (settling).
//! [`count`] (the isostaticity counting report: coordination, rattlers,
//! Maxwell-Calladine count with the exact rank, pebble game, rigid clusters).
#![warn(missing_docs)]

pub mod dem;
pub mod geometry;
pub mod law;
pub mod math;
pub mod pile;
pub mod network;
pub mod count;
