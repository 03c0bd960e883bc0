//! The data model of a pile and its file format.
//!
//! [`Scene`] says how a pile is to be made (the paper's procedure and
//! parameters); [`Pile`] is a frozen pile: floor, mobile disks, contacts with
//! their tangential springs, and the scene and run that made it.
//! [`read_pile`] / [`write_pile`] are the versioned JSON format
//! (`"format": "isopile-pile"`, `"version": 1`); [`write_csv`] writes the same
//! pile as two CSV tables. Produced by [`crate::dem::settle`]; read by
//! [`crate::network`].

mod import;
mod io;
mod scene;
mod types;

pub use import::{FloorSelect, ImportError, ImportFormat, ImportOptions, import_pile};
pub use io::{FORMAT, PileError, VERSION, read_pile, write_csv, write_pile};
pub use scene::{Dynamics, Init, Scene, SceneError};
pub use types::{Contact, Disk, Pile, RunInfo};
