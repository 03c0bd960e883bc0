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
mod count;
mod font;
mod modes;
mod mtx;
mod response;
mod tradeoff;
mod vtk;

pub use atomic::{OutputSet, write_atomic, write_atomic_path};
pub use count::{Counted, count_json, count_table, write_count_csv, write_count_files};
pub use font::register_font;
pub use modes::write_modes;
pub use mtx::{write_mtx, write_mtx_dense, write_mtx_vector};
pub use response::{response_json, response_table, write_response_files};
pub use tradeoff::plot_tradeoff;
pub use vtk::{VtkField, write_vtp};
