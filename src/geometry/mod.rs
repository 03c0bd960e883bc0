//! Pure geometry of disks in a strip periodic in x: no forces, no state.
//!
//! [`contact_geometry`] turns two disks into the frame of a contact (paper
//! eq. 3, PHYSICS.md § Contact law); [`CellList`] is the broad phase that
//! proposes candidate pairs. Next stage: [`crate::law`].

mod cell_list;
mod contact;

pub use cell_list::{CellList, brute_force_pairs};
pub use contact::{ContactGeometry, contact_geometry};
