//! Formatting only: piles and results to files other tools read. No physics.
//!
//! [`write_vtp`] writes a pile, its contact network with forces, and
//! optionally a displacement field, as VTK XML PolyData for ParaView;
//! [`write_mtx`] writes sparse matrices as Matrix Market files;
//! [`write_modes`] the soft modes of [`crate::modes`] (CSV, VTK, density of
//! states); [`write_atomic`] and [`OutputSet`] make every output land whole
//! or not at all; [`register_font`] gives every picture its one embedded
//! font.

mod atomic;
mod font;
mod modes;
mod mtx;
mod vtk;

pub use atomic::{OutputSet, write_atomic, write_atomic_path};
pub use font::register_font;
pub use modes::write_modes;
pub use mtx::{write_mtx, write_mtx_dense, write_mtx_vector};
pub use vtk::{VtkField, write_vtp};
