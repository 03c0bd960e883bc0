//! The data model of a pile, its file format, and the one validation every
//! reader runs.
//!
//! A pile to make is a [`Scene`] (how many disks, how wide, where they
//! start, the seed), a [`ContactLaw`](crate::law::ContactLaw) (friction and
//! spring constants) and [`SettleParams`] (equation of motion, step, when
//! to stop); a [`Recipe`] is the three as one flat table, the format of
//! scene files, and resolves into them. [`Pile`] is a frozen pile: floor,
//! mobile disks, contacts with their tangential springs, its contact law,
//! and its [`Origin`]: settled (scene, settle parameters, run) or imported
//! (format, file, warnings). [`read_pile`] / [`write_pile`] are the
//! versioned JSON format (`"format": "isopile-pile"`, `"version": 2`;
//! version 1 still reads); [`write_csv`] writes the same
//! pile as two CSV tables; [`import_pile`] reads LAMMPS dumps and data files
//! and CSV; [`load`] reads any of them from a path. Every reader ends with
//! [`check`], so a pile in memory that came from a file is one isopile can
//! trust. Produced by [`crate::dem::settle`]; read by [`crate::network`].

mod check;
mod import;
mod io;
mod load;
mod recipe;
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
pub use io::{
    FORMAT, VERSION, read_pile, read_pile_with, write_csv, write_pile, write_pile_unchecked,
};
pub use load::{
    BundledError, LoadError, Loaded, MAX_FILE_BYTES, MAX_SPEC_BYTES, SceneFileError, bundled_dir,
    default_pile, load, load_as, piles_or_bundled, read_scene, read_text,
};
pub use recipe::Recipe;
pub(crate) use scene::MIN_MASS;
pub use scene::{
    DEFAULT_DRAG, DEFAULT_FINISH_FROM, DEFAULT_IMPLICIT_TOLERANCE, Dynamics, Finish,
    IMPLICIT_MIN_K_N, Init, Integration, MAX_STEPS, MIN_IMPLICIT_TOLERANCE, Scene, SceneError,
    SettleParams, StopRule, procedure_name,
};
pub use types::{Body, Contact, Disk, FinishInfo, Origin, Pile, RunInfo};

/// The friction a pile is made with (the contact law's, named here for the
/// callers of the pile stage).
pub use crate::law::Friction;
