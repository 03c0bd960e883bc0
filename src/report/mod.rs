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
mod error;
mod font;
mod modes;
mod mtx;
mod pile;
mod png;
mod push;
mod response;
mod settle;
mod solve;
mod tradeoff;
mod vtk;

pub use atomic::{
    OutputSet, check_output_path, names_stdout, remove_stale_temps, stdout_is_output, write_atomic,
    write_atomic_path,
};
pub use count::{Counted, count_json, count_table, write_count_csv, write_count_files};
pub use error::{BoxError, WriteError};
pub use font::register_font;
pub use modes::{modes_json, modes_table, write_modes};
pub use mtx::{write_mtx, write_mtx_dense, write_mtx_vector, write_system};
pub use pile::{PILE_TABLES, import_summary, info_table, stage_pile_csv, stage_response_vtp};
pub use png::encode_png;
pub use push::{PushReport, push_json, push_table};
pub use response::{response_json, response_notes, response_table, write_response_files};
pub use settle::{settle_preflight, settle_progress, settle_summary, write_settled};
pub use solve::{solve_json, solve_table};
pub use tradeoff::{
    check_plot_path, plot_tradeoff, tradeoff_settle_header, tradeoff_settle_row, tradeoff_table,
};
pub use vtk::{VtkField, write_vtp};
