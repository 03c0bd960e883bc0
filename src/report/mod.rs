//! Formatting only: piles and results to files other tools read. No physics.
//!
//! [`write_vtp`] writes a pile, its contact network with forces, and
//! optionally a displacement field, as VTK XML PolyData for ParaView.

mod vtk;

pub use vtk::{VtkField, write_vtp};
