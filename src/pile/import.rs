//! Piles made elsewhere: LAMMPS text dumps, LAMMPS data files (atom style
//! sphere) and plain CSV, turned into a [`Pile`].
//!
//! Contacts are recomputed from the geometry (overlap > 0) and tangential
//! springs start at zero, since none of these formats carries them. Every
//! imported pile then passes the same [`check`](super::check) as a pile file, with its
//! messages naming the lines of the file.
//!
//! What is refused, with the line and the value: a row count that differs
//! from the declared atom count (before anything is allocated for it),
//! duplicate atom ids, non-integer types, z coordinates that vary (a 2D
//! pile has one z), a box that is not periodic in x, atom styles other
//! than sphere, and everything [`check`](super::check) refuses. A dump with several
//! frames is read at the last frame by default ([`Frame`]), and the
//! importer says so.

use serde::{Deserialize, Serialize};

use super::check::check_versioned;
use super::check::{
    CheckOptions, DiskNames, K_N_RANGE, MAX_COORDINATE, MAX_DISKS, PileReport, RADIUS_RANGE,
    touching_pairs,
};
use super::recipe::Recipe;
use super::types::{Body, Contact, Disk, Origin, Pile};
use crate::law::{ContactLaw, Friction};
use crate::math::{Real, wrap_x};

/// A file format [`import_pile`] reads (`lammps-dump`, `lammps-data` or
/// `csv` in the `origin` of a pile file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImportFormat {
    /// LAMMPS text dump (`ITEM: TIMESTEP`, `ITEM: BOX BOUNDS`, `ITEM: ATOMS ...`).
    LammpsDump,
    /// LAMMPS data file, atom style sphere (`Atoms # sphere`).
    LammpsData,
    /// CSV with a header naming x, y, radius or diameter, optional fixed, mass.
    Csv,
}

impl ImportFormat {
    /// Guess the format from the first lines of a file: `ITEM:` is a dump,
    /// an `atoms` count line is a data file, a header with `x` is CSV.
    pub fn detect(text: &str) -> Option<Self> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))?;
        if first.starts_with("ITEM:") {
            return Some(Self::LammpsDump);
        }
        if text
            .lines()
            .take(40)
            .filter(|l| !l.trim_start().starts_with('#'))
            .any(|l| l.split_whitespace().nth(1) == Some("atoms"))
        {
            return Some(Self::LammpsData);
        }
        if first
            .split([',', ';', '\t'])
            .any(|c| c.trim().trim_matches('"').eq_ignore_ascii_case("x"))
        {
            return Some(Self::Csv);
        }
        None
    }

    /// Name for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::LammpsDump => "LAMMPS dump",
            Self::LammpsData => "LAMMPS data file",
            Self::Csv => "CSV",
        }
    }
}

/// Which disks are the fixed floor.
#[derive(Clone, Debug, PartialEq)]
pub enum FloorSelect {
    /// Atoms of this LAMMPS type (or CSV rows of this `type`).
    Type(i64),
    /// Atoms of this LAMMPS type label (a data file's `Atom Type Labels`,
    /// a dump's `typelabel` column).
    TypeLabel(String),
    /// Disks whose centre lies below this height.
    Below(Real),
    /// The CSV `fixed` column (1/0, true/false).
    FixedColumn,
}

/// Which frame of a LAMMPS dump to read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Frame {
    /// The first frame.
    First,
    /// The last frame (the default: a dump written during a run ends with
    /// the settled state).
    #[default]
    Last,
    /// Frame number k, counted from 1.
    Index(usize),
}

impl Frame {
    /// Parse `first`, `last` or a frame number counted from 1.
    pub fn parse(s: &str) -> Result<Frame, BadFrame> {
        match s {
            "first" => Ok(Frame::First),
            "last" => Ok(Frame::Last),
            _ => match s.parse::<usize>() {
                Ok(k) if k >= 1 => Ok(Frame::Index(k)),
                _ => Err(BadFrame(s.to_string())),
            },
        }
    }
}

/// A `--frame` value that is not `first`, `last` or a frame number counted
/// from 1.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("expected `first`, `last` or a frame number counted from 1, got {0:?}")]
pub struct BadFrame(pub String);

/// How to import.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportOptions {
    /// The floor; `None`: the CSV `fixed` column, an error for LAMMPS files.
    pub floor: Option<FloorSelect>,
    /// Width of the periodic strip; LAMMPS files give it (x bounds), CSV
    /// files by this or a `# width=W` comment line.
    pub width: Option<Real>,
    /// Normal stiffness stored with the pile ($k_t = 0.2 k_n$ if frictional).
    /// The linear response d does not depend on it, MD does.
    pub k_n: Real,
    /// Friction of the contacts.
    pub friction: Friction,
    /// Largest overlap accepted, as a fraction of the smaller radius (the
    /// same limit as for pile files, [`CheckOptions::max_overlap`]).
    pub max_overlap: Real,
    /// Frame of a LAMMPS dump.
    pub frame: Frame,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            floor: None,
            width: None,
            k_n: 1e4,
            friction: Friction::Frictionless,
            max_overlap: CheckOptions::default().max_overlap,
            frame: Frame::Last,
        }
    }
}

/// Why a file could not be imported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// A line that could not be read.
    #[error("line {line}: {reason}")]
    Line {
        /// 1-based line number.
        line: usize,
        /// What is wrong, naming the column.
        reason: String,
    },
    /// Something the file lacks or the geometry gets wrong.
    #[error("{0}")]
    Content(String),
    /// An import option out of range.
    #[error("option {option} {reason}, got {value}")]
    Option {
        /// The flag, e.g. `--max-overlap`.
        option: &'static str,
        /// The offending value.
        value: String,
        /// What it must be.
        reason: String,
    },
}

/// An imported pile and what the importer has to say about it.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The pile.
    pub pile: Pile,
    /// What [`check`](super::check) measured.
    pub report: PileReport,
    /// Notes (which frame was read).
    pub notes: Vec<String>,
    /// Warnings (coarse positions, large overlaps, missing springs).
    pub warnings: Vec<String>,
}

#[derive(Clone, Copy, Debug)]
struct Raw {
    x: Real,
    y: Real,
    radius: Real,
    mass: Option<Real>,
    fixed: bool,
    line: usize,
    /// Significant digits of x and y as written (the larger of the two).
    digits: usize,
    /// The larger of |x| and |y| as written (before any shift of the
    /// box): with the digits, the resolution of the position.
    written: Real,
}

fn line_err(line: usize, reason: impl Into<String>) -> ImportError {
    ImportError::Line {
        line,
        reason: reason.into(),
    }
}

fn number(line: usize, col: &str, s: &str) -> Result<Real, ImportError> {
    let v: Real = s
        .trim()
        .parse()
        .map_err(|_| line_err(line, format!("column {col}: not a number: {s:?}")))?;
    if !v.is_finite() {
        return Err(line_err(
            line,
            format!("column {col}: must be finite, got {}", s.trim()),
        ));
    }
    Ok(v)
}

fn integer(line: usize, col: &str, s: &str) -> Result<i64, ImportError> {
    s.trim().parse::<i64>().map_err(|_| {
        line_err(
            line,
            format!("column {col}: must be a whole number, got {s:?}"),
        )
    })
}

fn opt_err(option: &'static str, value: Real, reason: impl Into<String>) -> ImportError {
    ImportError::Option {
        option,
        value: format!("{value:?}"),
        reason: reason.into(),
    }
}

impl ImportOptions {
    /// Check the options themselves.
    pub fn validate(&self) -> Result<(), ImportError> {
        let m = self.max_overlap;
        let lim = super::check::MAX_OVERLAP_FRACTION;
        if !(m.is_finite() && m > 0.0 && m <= lim) {
            return Err(opt_err(
                "--max-overlap",
                m,
                format!(
                    "must be a fraction of the smaller radius in (0, {lim}] (beyond one radius a \
                     disk's centre lies inside its neighbour, which no command accepts)"
                ),
            ));
        }
        if let Some(w) = self.width {
            if !(w.is_finite() && w > 0.0 && w <= MAX_COORDINATE) {
                return Err(opt_err(
                    "--import-width",
                    w,
                    format!("must be positive and at most {MAX_COORDINATE:e} sigma0"),
                ));
            }
        }
        let (lo, hi) = K_N_RANGE;
        if !(self.k_n.is_finite() && (lo..=hi).contains(&self.k_n)) {
            return Err(opt_err(
                "--import-kn",
                self.k_n,
                format!("must lie in [{lo:e}, {hi:e}] m0 g/sigma0"),
            ));
        }
        if let Some(FloorSelect::Below(y)) = self.floor {
            if !y.is_finite() {
                return Err(opt_err("--floor-below", y, "must be finite"));
            }
        }
        Ok(())
    }
}

/// Read a pile from `text` in `format`, then [`check`](super::check) it.
pub fn import_pile(
    text: &str,
    format: ImportFormat,
    opts: &ImportOptions,
) -> Result<Imported, ImportError> {
    opts.validate()?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // NOTE: LAMMPS ends every line it writes; a last line without its end
    // is a file cut off (a dump still being written, a killed run), and
    // its last number may be cut too (0.4384 of 0.43842444862829066)
    if format != ImportFormat::Csv && !text.is_empty() && !text.ends_with('\n') {
        let last = text.lines().count();
        if !text.lines().last().unwrap_or("").trim().is_empty() {
            return Err(line_err(
                last,
                "the file ends inside this line (no line break after it): it was cut off, as a \
                 dump still being written or a killed run leaves it, and its last number may be \
                 cut too; read it once LAMMPS has finished writing it",
            ));
        }
    }
    let mut notes = Vec::new();
    let (raw, width) = match format {
        ImportFormat::LammpsDump => read_dump(text, opts, &mut notes)?,
        ImportFormat::LammpsData => read_data(text, opts)?,
        ImportFormat::Csv => read_csv(text, opts)?,
    };
    build(raw, width, opts, format, notes)
}

/// Mark the floor by type or height; `types` is empty for formats with no
/// type column, `labels` for those with no type labels per atom (a dump's
/// `typelabel`), `label_map` for those with no `Atom Type Labels` (a data
/// file's label -> type).
fn mark_floor(
    raw: &mut [Raw],
    types: &[i64],
    labels: &[String],
    label_map: &[(String, i64)],
    opts: &ImportOptions,
    what: &str,
) -> Result<(), ImportError> {
    let list = |mut v: Vec<String>| {
        v.sort_unstable();
        v.dedup();
        v.into_iter().take(10).collect::<Vec<_>>().join(", ")
    };
    match &opts.floor {
        Some(FloorSelect::TypeLabel(l)) => {
            if !labels.is_empty() {
                raw.iter_mut()
                    .zip(labels)
                    .for_each(|(r, ty)| r.fixed = ty == l);
                if !raw.iter().any(|r| r.fixed) {
                    return Err(ImportError::Content(format!(
                        "--floor-type {l}: no atom of {what} has type label {l:?} (labels \
                         present: {})",
                        list(labels.to_vec())
                    )));
                }
                return Ok(());
            }
            let Some(&(_, t)) = label_map.iter().find(|(name, _)| name == l) else {
                return Err(ImportError::Content(if label_map.is_empty() {
                    format!(
                        "--floor-type {l}: {what} names no type labels (its types are numbers): \
                         pass the number, or --floor-below Y"
                    )
                } else {
                    format!(
                        "--floor-type {l}: {what} has no type label {l:?} (labels: {})",
                        list(label_map.iter().map(|(n, _)| n.clone()).collect())
                    )
                }));
            };
            let numbered = ImportOptions {
                floor: Some(FloorSelect::Type(t)),
                ..opts.clone()
            };
            return mark_floor(raw, types, &[], &[], &numbered, what);
        }
        Some(FloorSelect::Type(t)) => {
            let t = *t;
            if types.is_empty() && !labels.is_empty() {
                return Err(ImportError::Content(format!(
                    "--floor-type {t}: {what} names its types by label (typelabel: {}), not by \
                     number: pass --floor-type LABEL",
                    list(labels.to_vec())
                )));
            }
            if types.is_empty() {
                return Err(ImportError::Content(format!(
                    "--floor-type needs a type column, and {what} has none: mark the floor with \
                     --floor-below Y or a column fixed"
                )));
            }
            raw.iter_mut()
                .zip(types)
                .for_each(|(r, &ty)| r.fixed = ty == t);
            if !raw.iter().any(|r| r.fixed) {
                return Err(ImportError::Content(format!(
                    "--floor-type {t}: no atom of {what} has type {t} (types present: {})",
                    list(types.iter().map(|t| t.to_string()).collect())
                )));
            }
        }
        Some(FloorSelect::Below(y)) => {
            let y = *y;
            raw.iter_mut().for_each(|r| r.fixed = r.y < y)
        }
        Some(FloorSelect::FixedColumn) | None => {
            if types.is_empty() && labels.is_empty() {
                return Ok(());
            }
            return Err(ImportError::Content(format!(
                "{what} has no floor selection: pass --floor-type T (the type, or type label, of \
                 the frozen floor atoms) or --floor-below Y"
            )));
        }
    }
    Ok(())
}

/// Width and offset of a periodic x range `xlo xhi` with its flags.
fn x_bounds(line: usize, lo: &str, hi: &str) -> Result<(Real, Real), ImportError> {
    let (lo, hi) = (number(line, "xlo", lo)?, number(line, "xhi", hi)?);
    if hi <= lo {
        return Err(line_err(
            line,
            format!("x bounds must have xhi > xlo, got {lo} {hi}"),
        ));
    }
    if hi - lo > MAX_COORDINATE || lo.abs() > MAX_COORDINATE {
        return Err(line_err(
            line,
            format!(
                "x bounds {lo} {hi}: the strip may be at most {MAX_COORDINATE:e} sigma0 wide \
                 (isopile's unit of length is the largest diameter)"
            ),
        ));
    }
    Ok((lo, hi - lo))
}

/// A declared atom count, checked against the limit and the lines present
/// before anything is allocated for it.
fn atom_count(line: usize, s: &str, lines_left: usize) -> Result<usize, ImportError> {
    let n: u64 = s.trim().parse().map_err(|_| {
        line_err(
            line,
            format!("expected the number of atoms, got {:?}", s.trim()),
        )
    })?;
    if n > MAX_DISKS as u64 {
        return Err(line_err(
            line,
            format!("{n} atoms is more than isopile reads ({MAX_DISKS})"),
        ));
    }
    if n as usize > lines_left {
        return Err(line_err(
            line,
            format!(
                "declares {n} atoms, but only {lines_left} lines follow: the file is truncated"
            ),
        ));
    }
    Ok(n as usize)
}

/// Per-row checks shared by dumps and data files: unique ids, one z.
#[derive(Default)]
struct RowChecks {
    ids: std::collections::HashMap<i64, usize>,
    z0: Option<(Real, usize)>,
}

impl RowChecks {
    fn id(&mut self, line: usize, id: i64) -> Result<(), ImportError> {
        if let Some(first) = self.ids.insert(id, line) {
            return Err(line_err(
                line,
                format!("atom id {id} appears twice (lines {first} and {line})"),
            ));
        }
        Ok(())
    }

    fn z(&mut self, line: usize, z: Real) -> Result<(), ImportError> {
        match self.z0 {
            None => self.z0 = Some((z, line)),
            Some((z0, l0)) => {
                if (z - z0).abs() > 1e-9 * (1.0 + z0.abs()) {
                    return Err(line_err(
                        line,
                        format!(
                            "column z: a 2D pile has one z, but z = {z} here and z = {z0} on line \
                             {l0} (isopile reads 2D piles: run LAMMPS with `dimension 2`)"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Lines of a dump frame: `[start, end)` of the frame and its timestep.
struct DumpFrame {
    start: usize,
    end: usize,
    timestep: String,
}

/// Whether a dump line starts with `tag`, whatever the spacing
/// (`ITEM:  NUMBER OF  ATOMS`).
fn is_tag(line: &str, tag: &str) -> bool {
    let mut words = line.split_whitespace();
    tag.split_whitespace().all(|t| words.next() == Some(t))
}

fn dump_frames(lines: &[&str]) -> Vec<DumpFrame> {
    let starts: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| is_tag(l, "ITEM: TIMESTEP"))
        .map(|(k, _)| k)
        .collect();
    if starts.is_empty() {
        return vec![DumpFrame {
            start: 0,
            end: lines.len(),
            timestep: "?".into(),
        }];
    }
    starts
        .iter()
        .enumerate()
        .map(|(f, &s)| DumpFrame {
            start: s,
            end: starts.get(f + 1).copied().unwrap_or(lines.len()),
            timestep: lines.get(s + 1).map_or("?", |l| l.trim()).to_string(),
        })
        .collect()
}

fn read_dump(
    text: &str,
    opts: &ImportOptions,
    notes: &mut Vec<String>,
) -> Result<(Vec<Raw>, Real), ImportError> {
    let all: Vec<&str> = text.lines().collect();
    let frames = dump_frames(&all);
    let nf = frames.len();
    let k = match opts.frame {
        Frame::First => 0,
        Frame::Last => nf - 1,
        Frame::Index(k) if k <= nf => k - 1,
        Frame::Index(k) => {
            return Err(ImportError::Content(format!(
                "--frame {k}: the dump has {nf} frame(s)"
            )));
        }
    };
    let fr = &frames[k];
    if nf > 1 {
        notes.push(format!(
            "the dump holds {nf} frames; using {} (frame {} of {nf}, timestep {}, from line {}); \
             choose another with --frame first|last|N",
            match opts.frame {
                Frame::First => "the first",
                Frame::Last => "the last",
                Frame::Index(_) => "the one asked for",
            },
            k + 1,
            fr.timestep,
            fr.start + 1
        ));
    }
    let lines = &all[..fr.end];
    let find = |tag: &str| {
        (fr.start..fr.end).find(|&i| {
            lines
                .get(i)
                .is_some_and(|l| l.trim_start().starts_with(tag))
        })
    };
    // a frame of a dump of several that lacks a section was cut short (a
    // run stopped while writing it), not a file of another kind
    let cut = |tag: &str| {
        ImportError::Content(format!(
            "frame {} of {nf} (timestep {}, from line {}) has no `{tag}` line: it was cut short; \
             choose a whole frame with --frame N",
            k + 1,
            fr.timestep,
            fr.start + 1
        ))
    };
    let n_at = find("ITEM: NUMBER OF ATOMS").ok_or_else(|| {
        if nf > 1 {
            cut("ITEM: NUMBER OF ATOMS")
        } else {
            ImportError::Content("no `ITEM: NUMBER OF ATOMS` line: not a LAMMPS text dump".into())
        }
    })?;
    let n = atom_count(
        n_at + 2,
        lines.get(n_at + 1).copied().unwrap_or(""),
        fr.end.saturating_sub(n_at + 1),
    )?;
    if n == 0 {
        return Err(line_err(
            n_at + 2,
            "the frame declares 0 atoms: an empty pile",
        ));
    }
    let b_at = find("ITEM: BOX BOUNDS").ok_or_else(|| {
        if nf > 1 {
            cut("ITEM: BOX BOUNDS")
        } else {
            ImportError::Content("no `ITEM: BOX BOUNDS` line".into())
        }
    })?;
    let all_flags: Vec<&str> = lines[b_at].split_whitespace().skip(3).collect();
    let triclinic = all_flags
        .iter()
        .any(|f| *f == "xy" || *f == "xz" || *f == "yz");
    let flags: Vec<&str> = all_flags
        .iter()
        .copied()
        .filter(|f| !matches!(*f, "xy" | "xz" | "yz"))
        .collect();
    if flags.is_empty() {
        notes.push(format!(
            "line {}: the box bounds name no boundary flags; x is taken as periodic",
            b_at + 1
        ));
    }
    // a triclinic box with zero tilts (`change_box all triclinic`) is the
    // same orthogonal strip: its bound lines end with the tilt factors
    if triclinic {
        for k in 1..=3 {
            let tilt = lines
                .get(b_at + k)
                .and_then(|l| l.split_whitespace().nth(2))
                .map(|v| v.parse::<Real>());
            match tilt {
                Some(Ok(0.0)) => {}
                Some(Ok(t)) => {
                    return Err(line_err(
                        b_at + 1 + k,
                        format!(
                            "triclinic boxes with a tilt are not supported (tilt factor {t:?})"
                        ),
                    ));
                }
                _ => {
                    return Err(line_err(
                        b_at + 1 + k,
                        "expected `lo hi tilt` of a triclinic box",
                    ));
                }
            }
        }
    }
    let xb: Vec<&str> = lines
        .get(b_at + 1)
        .map(|l| l.split_whitespace().collect())
        .unwrap_or_default();
    if xb.len() < 2 {
        return Err(line_err(b_at + 2, "expected `xlo xhi`"));
    }
    if let Some(f) = flags.first().filter(|f| **f != "pp") {
        return Err(line_err(
            b_at + 1,
            format!(
                "the box is {f} in x, not periodic (pp); isopile needs a strip periodic in x (use a CSV file with --import-width for other geometries)"
            ),
        ));
    }
    let (xlo, width) = x_bounds(b_at + 2, xb[0], xb[1])?;
    let yb: Vec<Real> = lines
        .get(b_at + 2)
        .map(|l| {
            l.split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    // the y bounds: only scaled coordinates use them, but bounds that are
    // not `ylo < yhi` are a damaged header
    let y_bounds = match yb[..] {
        [lo, hi, ..] if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
        [lo, hi, ..] => {
            return Err(line_err(
                b_at + 3,
                format!("the y bounds must be finite with ylo < yhi, got {lo:e} {hi:e}"),
            ));
        }
        _ => return Err(line_err(b_at + 3, "expected `ylo yhi`")),
    };
    let a_at = find("ITEM: ATOMS").ok_or_else(|| {
        if nf > 1 {
            cut("ITEM: ATOMS")
        } else {
            ImportError::Content("no `ITEM: ATOMS` line".into())
        }
    })?;
    let cols: Vec<&str> = lines[a_at].split_whitespace().skip(2).collect();
    let col = |names: &[&str]| cols.iter().position(|c| names.contains(c));
    let need = |names: &[&str]| {
        col(names).ok_or_else(|| {
            line_err(
                a_at + 1,
                format!("the ATOMS header lacks a column {}", names.join(" or ")),
            )
        })
    };
    let (cx, cy) = (
        need(&["x", "xu", "xs", "xsu"])?,
        need(&["y", "yu", "ys", "ysu"])?,
    );
    let scaled = (cols[cx].starts_with("xs"), cols[cy].starts_with("ys"));
    let (cr, cd) = (col(&["radius"]), col(&["diameter"]));
    let radius_col = match (cr, cd) {
        (Some(c), _) => (c, "radius", 1.0),
        (None, Some(c)) => (c, "diameter", 0.5),
        (None, None) => {
            return Err(line_err(
                a_at + 1,
                "the ATOMS header lacks a column radius or diameter",
            ));
        }
    };
    let (ct, cm, cid) = (col(&["type"]), col(&["mass"]), col(&["id"]));
    let ctl = col(&["typelabel"]);
    let cz = col(&["z", "zu", "zs", "zsu"]);
    if cz.is_none() {
        notes.push(
            "the dump has no z column: read as a 2D pile (a 3D run dumped without z would look \
             like a pile of overlapping disks)"
                .into(),
        );
    }
    // The rows of the frame: every non-blank line after the header.
    let rows: Vec<usize> = (a_at + 1..fr.end)
        .filter(|&i| !lines[i].trim().is_empty())
        .collect();
    if rows.len() > n {
        let extra = rows[n] + 1;
        return Err(line_err(
            extra,
            format!(
                "the frame declares {n} atoms (line {}) but has more rows: this is row {}",
                n_at + 2,
                n + 1
            ),
        ));
    }
    if rows.len() < n {
        return Err(line_err(
            fr.end.max(a_at + 1),
            format!(
                "the frame declares {n} atoms (line {}) but holds only {} rows: the file is \
                 truncated",
                n_at + 2,
                rows.len()
            ),
        ));
    }
    let mut raw = Vec::with_capacity(n);
    let mut types = Vec::new();
    let mut labels = Vec::new();
    let mut checks = RowChecks::default();
    let mut outside_y = OutsideY::default();
    for &i in &rows {
        let ln = i + 1;
        let f: Vec<&str> = lines[i].split_whitespace().collect();
        if f.len() != cols.len() {
            return Err(line_err(
                ln,
                format!(
                    "expected {} columns ({}), got {}",
                    cols.len(),
                    cols.join(" "),
                    f.len()
                ),
            ));
        }
        if let Some(c) = cid {
            checks.id(ln, integer(ln, "id", f[c])?)?;
        }
        if let Some(c) = cz {
            checks.z(ln, number(ln, cols[c], f[c])?)?;
        }
        let mut x = number(ln, cols[cx], f[cx])?;
        let mut y = number(ln, cols[cy], f[cy])?;
        if scaled.0 {
            x *= width;
        } else {
            x -= xlo;
        }
        if scaled.1 {
            let (lo, hi) = y_bounds;
            y = lo + y * (hi - lo);
        }
        outside_y.note(ln, y, y_bounds);
        let (c, cname, factor) = radius_col;
        let radius = factor * number(ln, cname, f[c])?;
        let mass = cm.map(|c| number(ln, "mass", f[c])).transpose()?;
        if let Some(c) = ct {
            types.push(integer(ln, "type", f[c])?);
        }
        if let Some(c) = ctl {
            labels.push(f[c].to_string());
        }
        raw.push(Raw {
            x,
            y,
            radius,
            mass,
            fixed: false,
            line: ln,
            digits: significant_digits(f[cx]).max(significant_digits(f[cy])),
            // scaled coordinates (xs, ys) are written in units of the box
            written: (written_magnitude(f[cx]) * if scaled.0 { width } else { 1.0 }).max(
                written_magnitude(f[cy])
                    * if scaled.1 {
                        y_bounds.1 - y_bounds.0
                    } else {
                        1.0
                    },
            ),
        });
    }
    if ct.is_none()
        && ctl.is_none()
        && !matches!(
            opts.floor,
            Some(FloorSelect::Type(_) | FloorSelect::TypeLabel(_))
        )
    {
        // no type column: only --floor-below can mark the floor
        types = vec![1; raw.len()];
    }
    if !types.is_empty() && !labels.is_empty() && matches!(opts.floor, Some(FloorSelect::Type(_))) {
        // both columns: the numbers select
        labels.clear();
    }
    if let Some(w) = outside_y.warning(b_at + 3) {
        notes.push(w);
    }
    mark_floor(&mut raw, &types, &labels, &[], opts, "the LAMMPS dump")?;
    Ok((raw, width))
}

/// Atoms of a dump whose y lies outside the box's y bounds (beyond
/// round-off): LAMMPS keeps every atom inside a fixed or shrink-wrapped
/// box, so such rows are not what the box says.
#[derive(Default)]
struct OutsideY {
    count: usize,
    first: Option<(usize, Real)>,
}

impl OutsideY {
    fn note(&mut self, line: usize, y: Real, (lo, hi): (Real, Real)) {
        let slack = 1e-9 * (hi - lo).max(lo.abs()).max(hi.abs());
        if y < lo - slack || y > hi + slack {
            self.count += 1;
            self.first.get_or_insert((line, y));
        }
    }

    fn warning(&self, bounds_line: usize) -> Option<String> {
        let (line, y) = self.first?;
        Some(format!(
            "{} atom(s) lie outside the box's y bounds (line {bounds_line}), the first on line \
             {line} at y = {y}: the box is not the one the atoms were written in",
            self.count
        ))
    }
}

/// Significant digits of a decimal number as written.
fn significant_digits(v: &str) -> usize {
    let mantissa = v.split(['e', 'E']).next().unwrap_or("");
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits.trim_start_matches('0').trim_end_matches('0').len()
}

/// The magnitude of a decimal number as written (before any shift of the
/// box), 0 if it does not parse.
fn written_magnitude(v: &str) -> Real {
    v.parse::<Real>().map_or(0.0, Real::abs)
}

/// The fields of a data-file line, its `#` comment removed.
fn strip(l: &str) -> Vec<&str> {
    l.split('#')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect()
}

/// Whether a data-file line opens a section (`Atoms`, `Velocities`, ...).
fn is_section(l: &str) -> bool {
    let w = l.split('#').next().unwrap_or("").trim();
    w.chars().next().is_some_and(|c| c.is_ascii_uppercase())
        && w.chars().all(|c| c.is_ascii_alphabetic() || c == ' ')
}

fn read_data(text: &str, opts: &ImportOptions) -> Result<(Vec<Raw>, Real), ImportError> {
    let lines: Vec<&str> = text.lines().collect();
    let mut n_line = None;
    let mut types_line = None;
    let mut xb = None;
    // The header ends at the first section; the first line is a title.
    for (k, l) in lines.iter().enumerate().skip(1) {
        if is_section(l) {
            break;
        }
        let f = strip(l);
        if f.len() == 2 && f[1] == "atoms" {
            n_line = Some((k + 1, f[0]));
        }
        if f.len() == 3 && f[1] == "atom" && f[2] == "types" {
            types_line = Some((k + 1, integer(k + 1, "atom types", f[0])?));
        }
        if f.len() == 4 && f[2] == "xlo" && f[3] == "xhi" {
            xb = Some((k + 1, f[0], f[1]));
        }
        if f.len() == 6
            && f[3] == "xy"
            && f[4] == "xz"
            && f[5] == "yz"
            && !f[..3].iter().all(|t| t.parse::<Real>() == Ok(0.0))
        {
            return Err(line_err(
                k + 1,
                "triclinic boxes with a tilt (`xy xz yz` tilt factors not zero) are not supported",
            ));
        }
    }
    let (nl, ns) = n_line
        .ok_or_else(|| ImportError::Content("no `N atoms` line: not a LAMMPS data file".into()))?;
    let (bl, lo, hi) = xb.ok_or_else(|| ImportError::Content("no `xlo xhi` line".into()))?;
    // NOTE: data files do not say which boundaries are periodic; the x
    // bounds are taken as the period, as the pile format needs.
    let (xlo, width) = x_bounds(bl, lo, hi)?;
    // the first line is a title, whatever it says
    let a_at = (1..lines.len())
        .find(|&k| lines[k].split('#').next().unwrap_or("").trim() == "Atoms")
        .ok_or_else(|| ImportError::Content("no `Atoms` section".into()))?;
    let n = atom_count(nl, ns, lines.len() - a_at)?;
    // LAMMPS type labels (`write_data ... types labels`): `N label` lines
    let mut label_map: Vec<(String, i64, usize)> = Vec::new();
    if let Some(l_at) = (1..lines.len())
        .find(|&k| lines[k].split('#').next().unwrap_or("").trim() == "Atom Type Labels")
    {
        for (k, line) in lines.iter().enumerate().skip(l_at + 1) {
            if is_section(line) {
                break;
            }
            let f = strip(line);
            match f[..] {
                [] => {}
                [t, label] => {
                    let t = integer(k + 1, "type", t)?;
                    if let Some((_, _, l0)) = label_map.iter().find(|(name, _, _)| name == label) {
                        return Err(line_err(
                            k + 1,
                            format!(
                                "type label {label:?} is given twice (line {l0} and here): \
                                 which type it names is ambiguous"
                            ),
                        ));
                    }
                    if let Some((other, _, l0)) = label_map.iter().find(|(_, t0, _)| *t0 == t) {
                        return Err(line_err(
                            k + 1,
                            format!("type {t} has two labels, {other:?} (line {l0}) and {label:?}"),
                        ));
                    }
                    label_map.push((label.to_string(), t, k + 1));
                }
                _ => {
                    return Err(line_err(
                        k + 1,
                        "expected `type label` in the Atom Type Labels section",
                    ));
                }
            }
        }
    }
    let style = lines[a_at].split('#').nth(1).map(str::trim);
    if let Some(style) = style.filter(|s| *s != "sphere") {
        return Err(line_err(
            a_at + 1,
            format!(
                "atom style {style:?} is not supported: isopile reads atom style sphere \
                 (id type diameter density x y z); write the data file with atom_style sphere"
            ),
        ));
    }
    let end = (a_at + 1..lines.len())
        .find(|&i| is_section(lines[i]))
        .unwrap_or(lines.len());
    let rows: Vec<usize> = (a_at + 1..end)
        .filter(|&i| !strip(lines[i]).is_empty())
        .collect();
    if rows.len() > n {
        return Err(line_err(
            rows[n] + 1,
            format!(
                "the file declares {n} atoms (line {nl}) but the Atoms section has more rows: \
                 this is row {}",
                n + 1
            ),
        ));
    }
    if rows.len() < n {
        return Err(line_err(
            end,
            format!(
                "the file declares {n} atoms (line {nl}) but the Atoms section holds only {} rows",
                rows.len()
            ),
        ));
    }
    let mut raw = Vec::with_capacity(n);
    let mut types = Vec::with_capacity(n);
    let mut checks = RowChecks::default();
    for &i in &rows {
        let ln = i + 1;
        // atom style sphere: atom-ID atom-type diameter density x y z [ix iy iz]
        let f = strip(lines[i]);
        if f.len() != 7 && f.len() != 10 {
            return Err(line_err(
                ln,
                format!(
                    "expected atom style sphere, `id type diameter density x y z` with optional \
                     image flags `ix iy iz`, got {} columns{}",
                    f.len(),
                    if style.is_none() {
                        " (the Atoms line names no style; isopile reads only sphere)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        checks.id(ln, integer(ln, "id", f[0])?)?;
        // a type label stands for the number its section gives it
        let ty = match label_map.iter().find(|(name, _, _)| name == f[1]) {
            Some(&(_, t, _)) => t,
            None => integer(ln, "type", f[1])?,
        };
        if let Some((tl, nt)) = types_line.filter(|&(_, nt)| !(1..=nt).contains(&ty)) {
            return Err(line_err(
                ln,
                format!(
                    "atom type {ty} lies outside the 1..={nt} atom types the header declares \
                     (line {tl})"
                ),
            ));
        }
        types.push(ty);
        let d = number(ln, "diameter", f[2])?;
        let rho = number(ln, "density", f[3])?;
        let mut x = number(ln, "x", f[4])? - xlo;
        let y = number(ln, "y", f[5])?;
        checks.z(ln, number(ln, "z", f[6])?)?;
        if f.len() == 10 {
            x += integer(ln, "ix", f[7])? as Real * width;
        }
        let radius = 0.5 * d;
        // NOTE: LAMMPS's read_data sets mass = density * (4/3) pi r^3 for atom
        // style sphere, in 2d too (unless `set density/disc` comes later).
        raw.push(Raw {
            x,
            y,
            radius,
            mass: Some(rho * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)),
            fixed: false,
            line: ln,
            digits: significant_digits(f[4]).max(significant_digits(f[5])),
            written: written_magnitude(f[4]).max(written_magnitude(f[5])),
        });
    }
    let label_map: Vec<(String, i64)> = label_map.into_iter().map(|(l, t, _)| (l, t)).collect();
    mark_floor(
        &mut raw,
        &types,
        &[],
        &label_map,
        opts,
        "the LAMMPS data file",
    )?;
    Ok((raw, width))
}

/// The delimiter of a CSV header line: the most frequent of `,`, `;` and
/// tab (comma when none).
fn csv_delimiter(header: &str) -> u8 {
    [b',', b';', b'\t']
        .into_iter()
        .max_by_key(|&d| header.bytes().filter(|&b| b == d).count())
        .filter(|&d| header.bytes().any(|b| b == d))
        .unwrap_or(b',')
}

/// The width given by `# width=W` comment lines (any case and spacing);
/// two lines that disagree are an error.
fn csv_width(text: &str) -> Result<Option<(Real, usize)>, ImportError> {
    let mut width: Option<(Real, usize)> = None;
    for (k, l) in text.lines().enumerate() {
        let Some(c) = l.trim().strip_prefix('#') else {
            continue;
        };
        let c = c.trim();
        let Some(rest) = c
            .get(..5)
            .filter(|h| h.eq_ignore_ascii_case("width"))
            .map(|_| c[5..].trim_start())
        else {
            continue;
        };
        let Some(v) = rest.strip_prefix(['=', ':']) else {
            continue;
        };
        let w = number(k + 1, "width", v)?;
        match width {
            Some((w0, l0)) if w0 != w => {
                return Err(line_err(
                    k + 1,
                    format!("width {w:?} disagrees with width {w0:?} on line {l0}"),
                ));
            }
            Some(_) => {}
            None => width = Some((w, k + 1)),
        }
    }
    Ok(width)
}

fn read_csv(text: &str, opts: &ImportOptions) -> Result<(Vec<Raw>, Real), ImportError> {
    let header_line = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .ok_or_else(|| {
            ImportError::Content(
                "no header line naming the columns x, y, radius (or diameter)".into(),
            )
        })?;
    // One record per line, parsed by the csv reader (quotes, the
    // delimiter), numbered by the line it is on: the reader's own line
    // numbers skip blank lines. Comment lines (`#`) hold the width.
    let delimiter = csv_delimiter(header_line);
    let parse = |line: &str| -> Result<Vec<String>, csv::Error> {
        // NOTE: a line without quotes is its fields between delimiters,
        // trimmed, as the csv reader reads it; a reader per line costs
        // ~25 us, which a file of millions of rows feels
        if !line.contains('"') {
            return Ok(line
                .split(delimiter as char)
                .map(|f| f.trim().to_string())
                .collect());
        }
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .delimiter(delimiter)
            .from_reader(line.as_bytes());
        match rdr.records().next() {
            Some(r) => Ok(r?.iter().map(str::to_string).collect()),
            None => Ok(Vec::new()),
        }
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hl, cols): (usize, Vec<String>) = match lines.next() {
        None => {
            return Err(ImportError::Content(
                "no header line naming the columns x, y, radius (or diameter)".into(),
            ));
        }
        Some((k, l)) => (
            k + 1,
            parse(l)
                .map_err(|e| line_err(k + 1, format!("{e}")))?
                .iter()
                .map(|c| c.to_ascii_lowercase())
                .collect(),
        ),
    };
    for (k, c) in cols.iter().enumerate() {
        if !c.is_empty() && cols[..k].contains(c) {
            return Err(line_err(hl, format!("the header names column {c:?} twice")));
        }
    }
    let col = |name: &str| cols.iter().position(|c| c == name);
    let (Some(cx), Some(cy)) = (col("x"), col("y")) else {
        return Err(line_err(hl, "the header must name columns x and y"));
    };
    let radius_col = match (col("radius"), col("diameter")) {
        (Some(_), Some(_)) => {
            return Err(line_err(
                hl,
                "the header names both radius and diameter: give one of them",
            ));
        }
        (Some(c), None) => (c, "radius", 1.0),
        (None, Some(c)) => (c, "diameter", 0.5),
        (None, None) => {
            return Err(line_err(
                hl,
                "the header must name a column radius or diameter",
            ));
        }
    };
    let (c_fixed, c_type, c_mass) = (col("fixed"), col("type"), col("mass"));
    // the `kind` column (mobile/floor) of isopile's own disks.csv marks
    // the floor as `fixed` does
    let c_kind = col("kind").filter(|_| c_fixed.is_none());
    if (c_fixed.is_some() || c_kind.is_some())
        && matches!(
            opts.floor,
            Some(FloorSelect::Below(_) | FloorSelect::Type(_) | FloorSelect::TypeLabel(_))
        )
    {
        return Err(line_err(
            hl,
            "the file marks its floor with a column fixed and the command line with \
             --floor-below or --floor-type: use one of them",
        ));
    }
    let mut raw = Vec::new();
    let mut types = Vec::new();
    for (k, line) in lines {
        let ln = k + 1;
        let r = parse(line).map_err(|e| line_err(ln, format!("{e}")))?;
        if r.iter().all(|f| f.is_empty()) {
            continue;
        }
        if r.len() != cols.len() {
            return Err(line_err(
                ln,
                format!(
                    "expected {} columns ({}), got {}",
                    cols.len(),
                    cols.join(","),
                    r.len()
                ),
            ));
        }
        let f = |c: usize| r.get(c).map_or("", String::as_str);
        let (c, cname, factor) = radius_col;
        let radius = factor * number(ln, cname, f(c))?;
        let fixed = match c_fixed {
            Some(c) => match f(c).to_ascii_lowercase().as_str() {
                "1" | "true" | "yes" | "t" => true,
                "0" | "false" | "no" | "f" => false,
                // NOTE: an empty cell is refused, not read as 0: a floor
                // disk whose mark was lost would silently become mobile
                "" => {
                    return Err(line_err(
                        ln,
                        "column fixed is empty: expected 1/0 or true/false",
                    ));
                }
                other => {
                    return Err(line_err(
                        ln,
                        format!("column fixed: expected 1/0 or true/false, got {other:?}"),
                    ));
                }
            },
            None => match c_kind {
                Some(c) => match f(c).to_ascii_lowercase().as_str() {
                    "floor" => true,
                    "mobile" => false,
                    other => {
                        return Err(line_err(
                            ln,
                            format!("column kind: expected mobile or floor, got {other:?}"),
                        ));
                    }
                },
                None => false,
            },
        };
        if let Some(c) = c_type {
            types.push(integer(ln, "type", f(c))?);
        }
        let mass = c_mass.map(|c| number(ln, "mass", f(c))).transpose()?;
        raw.push(Raw {
            x: number(ln, "x", f(cx))?,
            y: number(ln, "y", f(cy))?,
            radius,
            mass,
            fixed,
            line: ln,
            digits: significant_digits(f(cx)).max(significant_digits(f(cy))),
            written: written_magnitude(f(cx)).max(written_magnitude(f(cy))),
        });
        if raw.len() > MAX_DISKS {
            return Err(line_err(
                ln,
                format!("more than {MAX_DISKS} disks, the most isopile reads"),
            ));
        }
    }
    let (width, wl) = match (opts.width, csv_width(text)?) {
        (Some(w), _) => (w, None),
        (None, Some((w, l))) => (w, Some(l)),
        (None, None) => {
            return Err(ImportError::Content(
                "the CSV file gives no width: pass --import-width W or add a line `# width=W`"
                    .into(),
            ));
        }
    };
    if !(width.is_finite() && width > 0.0 && width <= MAX_COORDINATE) {
        let reason =
            format!("width must be positive and at most {MAX_COORDINATE:e} sigma0, got {width:?}");
        return Err(match wl {
            Some(l) => line_err(l, reason),
            None => ImportError::Content(reason),
        });
    }
    match opts.floor {
        Some(FloorSelect::Below(y)) => raw.iter_mut().for_each(|r| r.fixed = r.y < y),
        Some(FloorSelect::Type(_) | FloorSelect::TypeLabel(_)) => {
            mark_floor(&mut raw, &types, &[], &[], opts, "the CSV file")?
        }
        Some(FloorSelect::FixedColumn) | None => {}
    }
    let tol = 1e-9 * width;
    if let Some(r) = raw.iter().find(|r| r.x < -tol || r.x > width + tol) {
        return Err(line_err(
            r.line,
            format!(
                "x = {:?} does not fit the periodic width {width:?} (x must lie in [0, {width:?}))",
                r.x
            ),
        ));
    }
    Ok((raw, width))
}

/// Names disks of an imported file by their line.
struct LineNames<'a> {
    mobile: &'a [usize],
    floor: &'a [usize],
}

impl LineNames<'_> {
    fn line(&self, b: Body) -> usize {
        match b {
            Body::Mobile(i) => self.mobile.get(i as usize).copied().unwrap_or(0),
            Body::Floor(k) => self.floor.get(k as usize).copied().unwrap_or(0),
        }
    }
}

impl DiskNames for LineNames<'_> {
    fn one(&self, b: Body) -> String {
        let kind = match b {
            Body::Mobile(_) => "disk",
            Body::Floor(_) => "floor disk",
        };
        format!("the {kind} of line {}", self.line(b))
    }

    fn pair(&self, a: Body, b: Body) -> String {
        let (la, lb) = (self.line(a), self.line(b));
        format!("the disks of lines {} and {}", la.min(lb), la.max(lb))
    }
}

fn build(
    raw: Vec<Raw>,
    width: Real,
    opts: &ImportOptions,
    format: ImportFormat,
    notes: Vec<String>,
) -> Result<Imported, ImportError> {
    let mut warnings = Vec::new();
    let (r_lo, r_hi) = RADIUS_RANGE;
    for r in &raw {
        if r.radius.is_nan() || r.radius <= 0.0 {
            return Err(line_err(
                r.line,
                format!("radius must be positive, got {:?}", r.radius),
            ));
        }
        if !(r_lo..=r_hi).contains(&r.radius) {
            return Err(line_err(
                r.line,
                format!(
                    "radius {:?} is outside [{r_lo:e}, {r_hi:e}] sigma0: isopile's unit of length \
                     is the largest diameter (check the units, or radius against diameter)",
                    r.radius
                ),
            ));
        }
        if let Some(m) = r.mass.filter(|&m| m <= 0.0) {
            return Err(line_err(
                r.line,
                format!("mass must be positive, got {m:?}"),
            ));
        }
        if r.y.abs() > MAX_COORDINATE || r.x.abs() > MAX_COORDINATE {
            return Err(line_err(
                r.line,
                format!(
                    "position ({:?}, {:?}) is beyond {MAX_COORDINATE:e} sigma0 (isopile's unit of \
                     length is the largest diameter)",
                    r.x, r.y
                ),
            ));
        }
    }
    let disk = |r: &Raw| Disk {
        x: wrap_x(r.x, width),
        y: r.y,
        radius: r.radius,
        // the paper's convention, m0 (d / sigma0)^2
        mass: r.mass.unwrap_or(4.0 * r.radius * r.radius),
    };
    let mobile_raw: Vec<&Raw> = raw.iter().filter(|r| !r.fixed).collect();
    let floor_raw: Vec<&Raw> = raw.iter().filter(|r| r.fixed).collect();
    if raw.is_empty() {
        return Err(ImportError::Content(
            "no disks: the file has a header but no rows".into(),
        ));
    }
    if floor_raw.is_empty() {
        return Err(ImportError::Content(
            "no floor: no disk is fixed (select the floor with --floor-type T, --floor-below Y, or a CSV column fixed)".into(),
        ));
    }
    if mobile_raw.is_empty() {
        return Err(ImportError::Content(
            "no mobile disks: every disk is in the floor".into(),
        ));
    }
    let mobile_lines: Vec<usize> = mobile_raw.iter().map(|r| r.line).collect();
    let floor_lines: Vec<usize> = floor_raw.iter().map(|r| r.line).collect();
    let names = LineNames {
        mobile: &mobile_lines,
        floor: &floor_lines,
    };
    let n = mobile_raw.len();
    if width.is_nan() || width < 2.5 {
        return Err(ImportError::Content(format!(
            "the strip width is {width} sigma0: isopile reads strips at least 2.5 sigma0 wide (its \
             scenes are at least 3 floor disks wide)"
        )));
    }
    let law = match opts.friction {
        Friction::Frictionless => ContactLaw::frictionless(opts.k_n),
        Friction::Frictional => ContactLaw::frictional(opts.k_n),
    };
    let mut pile = Pile {
        width,
        floor: floor_raw.iter().map(|r| disk(r)).collect(),
        mobile: mobile_raw.iter().map(|r| disk(r)).collect(),
        contacts: Vec::new(),
        law,
        origin: Origin::Imported {
            format,
            source: None,
            warnings: Vec::new(),
        },
        isopile_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    // The contacts from the geometry (coincident centres and overlaps are
    // refused by `check` below, which names the lines).
    if let Ok(touching) = touching_pairs(&pile) {
        pile.contacts = touching
            .iter()
            .map(|t| {
                let (j, floor) = match t.j {
                    Body::Mobile(j) => (j, false),
                    Body::Floor(k) => (k, true),
                };
                Contact {
                    i: t.i,
                    j,
                    floor,
                    image: t.geom.image,
                    delta: t.geom.delta,
                    s: 0.0,
                }
            })
            .collect();
    }
    let check_opts = CheckOptions {
        max_overlap: opts.max_overlap,
    };
    // held to the checks version 1 made of its stand-in scene, with the
    // same messages
    let stand_in = Recipe::for_import(n, width, &pile.law);
    let report =
        check_versioned(&pile, &check_opts, &names, Some(&stand_in)).map_err(|e| match e {
            super::check::PileError::Invalid {
                field,
                value,
                reason,
            } if field.starts_with("width") => {
                ImportError::Content(format!("the width {value} {reason}"))
            }
            e => ImportError::Content(e.to_string()),
        })?;
    // NOTE: a LAMMPS dump without a mass column leaves isopile's masses,
    // m0 (d / sigma0)^2, while LAMMPS's atom style sphere has rho pi d^3 / 6:
    // gravity, so the force balance, and `modes --mass on` change with them
    if format == ImportFormat::LammpsDump && raw.iter().any(|r| r.mass.is_none()) {
        warnings.push(
            "the dump has no mass column: masses are taken as m0 (d / sigma0)^2 (isopile's \
             convention), not the rho pi d^3 / 6 of LAMMPS's atom style sphere, so the weights, \
             the force imbalance against them and `modes --mass on` are not the run's; add \
             `mass` to the dump's columns (the response d does not depend on the masses)"
                .into(),
        );
    }
    // NOTE: data files do not say whether x was periodic; contacts across
    // the x bounds exist only if it was
    if format == ImportFormat::LammpsData {
        let across = pile.contacts.iter().filter(|c| c.image != 0).count();
        if across > 0 {
            warnings.push(format!(
                "a LAMMPS data file does not record its boundaries: x is read as periodic \
                 (isopile's strip), and {across} contact(s) cross the x bounds; if the run had \
                 walls in x (boundary f), this is not the pile it simulated"
            ));
        }
    }
    // NOTE: a pile of stiff disks overlaps by ~1e-6 sigma0; positions
    // written with 6 or 7 digits (%g, LAMMPS's default) round that away.
    // Every row at 7 digits or fewer is taken for such a file.
    if raw.iter().all(|r| r.digits <= 7) {
        let how = match format {
            ImportFormat::LammpsDump => {
                "write the dump with `dump_modify ID format float %.17g` or use `write_data`"
            }
            ImportFormat::LammpsData => "write the data file with `write_data` of LAMMPS itself",
            ImportFormat::Csv => "write x and y with all 17 significant digits (%.17g, repr)",
        };
        // the resolution: a unit in the last of `digits` significant
        // digits (%g drops trailing zeros, so the most any row has) of the
        // largest coordinate as written
        let digits = raw.iter().map(|r| r.digits).max().unwrap_or(1).max(1) as i32;
        let top = raw.iter().map(|r| r.written).fold(0.0 as Real, Real::max);
        let resolution = if top > 0.0 {
            (10.0 as Real).powi(top.log10().floor() as i32 + 1 - digits)
        } else {
            0.0
        };
        warnings.push(format!(
            "positions carry at most {digits} significant digits (as %g writes them): a \
             resolution of {resolution:.0e} sigma0, so overlaps below it are lost and contacts \
             may be missed or made up; {how}"
        ));
    }
    if report.max_overlap_fraction > 0.1 {
        warnings.push(format!(
            "the largest overlap is {:.0} % of the smaller radius of its pair: right for a very \
             soft pile, but check the units of radius or diameter if this pile is not soft",
            100.0 * report.max_overlap_fraction
        ));
    }
    warnings.extend(report.warnings.iter().map(|w| w.describe(&names)));
    if let Origin::Imported { warnings: w, .. } = &mut pile.origin {
        w.clone_from(&warnings);
    }
    Ok(Imported {
        pile,
        report,
        notes,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_pile_of_one_disk_on_two_floor_disks() {
        let text =
            "# width=3\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n1.0,0.8,0.45,0\n";
        assert_eq!(ImportFormat::detect(text), Some(ImportFormat::Csv));
        let p = import_pile(text, ImportFormat::Csv, &ImportOptions::default())
            .unwrap()
            .pile;
        assert_eq!((p.mobile.len(), p.floor.len(), p.contacts.len()), (1, 3, 2));
        assert!(p.contacts.iter().all(|c| c.floor && c.s == 0.0));
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_header() {
        let text =
            "\u{feff}x,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n2.5,0,0.5,1\n1.0,0.8,0.45,0\n";
        assert_eq!(ImportFormat::detect(text), Some(ImportFormat::Csv));
        let opts = ImportOptions {
            width: Some(3.0),
            ..Default::default()
        };
        let p = import_pile(text, ImportFormat::Csv, &opts).unwrap().pile;
        assert_eq!(p.mobile.len(), 1);
    }
}
