//! The data model of a pile, its file format, and the one validation every
//! reader runs.
//!
//! [`Scene`] says how a pile is to be made (the paper's procedure and
//! parameters); [`Pile`] is a frozen pile: floor, mobile disks, contacts with
//! their tangential springs, and the scene and run that made it.
//! [`read_pile`] / [`write_pile`] are the versioned JSON format
//! (`"format": "isopile-pile"`, `"version": 1`); [`write_csv`] writes the same
//! pile as two CSV tables; [`import_pile`] reads LAMMPS dumps and data files
//! and CSV; [`load`] reads any of them from a path. Every reader ends with
//! [`check`], so a pile in memory that came from a file is one isopile can
//! trust. Produced by [`crate::dem::settle`]; read by [`crate::network`].

mod check;
mod import;
mod io;
mod load;
mod scene;
mod types;

pub use check::{
    CheckOptions, DELTA_TOLERANCE, DiskNames, Equilibrium, FLOOR_TOLERANCE, FieldNames,
    IMBALANCE_WARNING, K_N_RANGE, MAX_COORDINATE, MAX_DISKS, MAX_OVERLAP_FRACTION, PileError,
    PileReport, PileWarning, RADIUS_RANGE, Touching, check, touching_pairs,
};
pub use import::{
    BadFrame, FloorSelect, Frame, ImportError, ImportFormat, ImportOptions, Imported, import_pile,
};
pub use io::{FORMAT, VERSION, read_pile, read_pile_with, write_csv, write_pile};
pub use load::{
    BundledError, LoadError, Loaded, MAX_FILE_BYTES, MAX_SPEC_BYTES, SceneFileError, bundled_dir,
    default_pile, load, load_as, piles_or_bundled, read_scene, read_text,
};
pub use scene::{
    DEFAULT_FINISH_FROM, DEFAULT_IMPLICIT_TOLERANCE, Dynamics, Finish, IMPLICIT_MIN_K_N, Init,
    Integration, MAX_STEPS, Scene, SceneError,
};
pub use types::{Body, Contact, Disk, FinishInfo, Pile, RunInfo};

/// The friction a pile is made with (the contact law's, named here for the
/// callers of the pile stage).
pub use crate::law::Friction;
