//! Piles made elsewhere: LAMMPS text dumps, LAMMPS data files (atom style
//! sphere) and plain CSV, turned into a [`Pile`].
//!
//! Contacts are recomputed from the geometry (overlap > 0) and tangential
//! springs start at zero, since none of these formats carries them.

use super::io::validate;
use super::scene::Scene;
use super::types::{Contact, Disk, Pile, RunInfo};
use crate::geometry::{CellList, contact_geometry};
use crate::law::Friction;
use crate::math::{Real, Vec2, wrap_x};

/// A file format [`import_pile`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
            .any(|l| l.split_whitespace().collect::<Vec<_>>().get(1) == Some(&"atoms"))
        {
            return Some(Self::LammpsData);
        }
        if first.split(',').any(|c| c.trim().eq_ignore_ascii_case("x")) {
            return Some(Self::Csv);
        }
        None
    }
}

/// Which disks are the fixed floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FloorSelect {
    /// Atoms of this LAMMPS type.
    Type(i64),
    /// Disks whose centre lies below this height.
    Below(Real),
    /// The CSV `fixed` column (1/0, true/false).
    FixedColumn,
}

/// How to import.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// Largest overlap accepted, as a fraction of the smaller radius.
    pub max_overlap: Real,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            floor: None,
            width: None,
            k_n: 1e4,
            friction: Friction::Frictionless,
            max_overlap: 0.1,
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
}

#[derive(Clone, Copy, Debug)]
struct Raw {
    x: Real,
    y: Real,
    radius: Real,
    mass: Option<Real>,
    fixed: bool,
    line: usize,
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
            format!("column {col}: must be finite, got {s}"),
        ));
    }
    Ok(v)
}

/// Read a pile from `text` in `format`.
pub fn import_pile(
    text: &str,
    format: ImportFormat,
    opts: &ImportOptions,
) -> Result<Pile, ImportError> {
    let (raw, width, origin) = match format {
        ImportFormat::LammpsDump => read_dump(text, opts)?,
        ImportFormat::LammpsData => read_data(text, opts)?,
        ImportFormat::Csv => read_csv(text, opts)?,
    };
    build(raw, width, opts, origin)
}

fn mark_floor(
    raw: &mut [Raw],
    types: &[i64],
    opts: &ImportOptions,
    what: &str,
) -> Result<(), ImportError> {
    match opts.floor {
        Some(FloorSelect::Type(t)) => raw
            .iter_mut()
            .zip(types)
            .for_each(|(r, &ty)| r.fixed = ty == t),
        Some(FloorSelect::Below(y)) => raw.iter_mut().for_each(|r| r.fixed = r.y < y),
        Some(FloorSelect::FixedColumn) | None => {
            if types.is_empty() {
                return Ok(());
            }
            return Err(ImportError::Content(format!(
                "{what} has no floor selection: pass --floor-type T (the type of the frozen floor atoms) or --floor-below Y"
            )));
        }
    }
    Ok(())
}

/// Width and offset of a periodic x range `xlo xhi` with its flags.
fn x_bounds(line: usize, lo: &str, hi: &str, periodic: bool) -> Result<(Real, Real), ImportError> {
    let (lo, hi) = (number(line, "xlo", lo)?, number(line, "xhi", hi)?);
    if hi <= lo {
        return Err(line_err(
            line,
            format!("x bounds must have xhi > xlo, got {lo} {hi}"),
        ));
    }
    if !periodic {
        return Err(line_err(
            line,
            "the box is not periodic in x; isopile needs a strip periodic in x (use a CSV file with --import-width for other geometries)",
        ));
    }
    Ok((lo, hi - lo))
}

fn read_dump(text: &str, opts: &ImportOptions) -> Result<(Vec<Raw>, Real, String), ImportError> {
    let lines: Vec<&str> = text.lines().collect();
    let find = |tag: &str| lines.iter().position(|l| l.trim_start().starts_with(tag));
    let n_at = find("ITEM: NUMBER OF ATOMS").ok_or_else(|| {
        ImportError::Content("no `ITEM: NUMBER OF ATOMS` line: not a LAMMPS text dump".into())
    })?;
    let n: usize = lines
        .get(n_at + 1)
        .and_then(|l| l.trim().parse().ok())
        .ok_or_else(|| line_err(n_at + 2, "expected the number of atoms"))?;
    let b_at = find("ITEM: BOX BOUNDS")
        .ok_or_else(|| ImportError::Content("no `ITEM: BOX BOUNDS` line".into()))?;
    let flags: Vec<&str> = lines[b_at].split_whitespace().skip(3).collect();
    if flags.contains(&"xy") {
        return Err(line_err(b_at + 1, "triclinic boxes are not supported"));
    }
    let xb: Vec<&str> = lines
        .get(b_at + 1)
        .map(|l| l.split_whitespace().collect())
        .unwrap_or_default();
    if xb.len() < 2 {
        return Err(line_err(b_at + 2, "expected `xlo xhi`"));
    }
    if flags.first().is_some_and(|f| *f != "pp") {
        return Err(line_err(
            b_at + 1,
            format!(
                "the box is {} in x, not periodic (pp); isopile needs a strip periodic in x (use a CSV file with --import-width for other geometries)",
                flags[0]
            ),
        ));
    }
    let (xlo, width) = x_bounds(b_at + 2, xb[0], xb[1], true)?;
    let a_at =
        find("ITEM: ATOMS").ok_or_else(|| ImportError::Content("no `ITEM: ATOMS` line".into()))?;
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
    let (cx, cy) = (need(&["x", "xu", "xs"])?, need(&["y", "yu", "ys"])?);
    let scaled = (cols[cx] == "xs", cols[cy] == "ys");
    let (cr, cd) = (col(&["radius"]), col(&["diameter"]));
    if cr.is_none() && cd.is_none() {
        return Err(line_err(
            a_at + 1,
            "the ATOMS header lacks a column radius or diameter",
        ));
    }
    let ct = col(&["type"]);
    let cm = col(&["mass"]);
    let yb: Vec<Real> = lines
        .get(b_at + 2)
        .map(|l| {
            l.split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    let mut raw = Vec::with_capacity(n);
    let mut types = Vec::with_capacity(n);
    for k in 0..n {
        let ln = a_at + 2 + k;
        let l = lines
            .get(ln - 1)
            .ok_or_else(|| line_err(ln, format!("file ends after {k} of {n} atoms")))?;
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() < cols.len() {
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
        let mut x = number(ln, cols[cx], f[cx])?;
        let mut y = number(ln, cols[cy], f[cy])?;
        if scaled.0 {
            x *= width;
        } else {
            x -= xlo;
        }
        if scaled.1 {
            let (lo, hi) = (
                yb.first().copied().unwrap_or(0.0),
                yb.get(1).copied().unwrap_or(1.0),
            );
            y = lo + y * (hi - lo);
        }
        let radius = match (cr, cd) {
            (Some(c), _) => number(ln, "radius", f[c])?,
            (None, Some(c)) => 0.5 * number(ln, "diameter", f[c])?,
            _ => unreachable!(),
        };
        let mass = cm.map(|c| number(ln, "mass", f[c])).transpose()?;
        types.push(
            ct.map(|c| number(ln, "type", f[c]).map(|t| t as i64))
                .transpose()?
                .unwrap_or(1),
        );
        raw.push(Raw {
            x,
            y,
            radius,
            mass,
            fixed: false,
            line: ln,
        });
    }
    mark_floor(&mut raw, &types, opts, "a LAMMPS dump")?;
    let coarse = lines[a_at + 1..(a_at + 1 + n).min(lines.len())]
        .iter()
        .filter_map(|l| l.split_whitespace().nth(cx))
        .all(|v| significant_digits(v) <= 7);
    let origin = if coarse {
        "LAMMPS text dump (WARNING: positions carry at most 7 significant digits, LAMMPS's default %g: \
         overlaps below ~1e-5 sigma0 are lost and contacts may be missed; write the dump with \
         `dump_modify ID format float %.17g` or use `write_data`)"
    } else {
        "LAMMPS text dump"
    };
    Ok((raw, width, origin.into()))
}

/// Significant digits of a decimal number as written.
fn significant_digits(v: &str) -> usize {
    let mantissa = v.split(['e', 'E']).next().unwrap_or("");
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits.trim_start_matches('0').trim_end_matches('0').len()
}

fn read_data(text: &str, opts: &ImportOptions) -> Result<(Vec<Raw>, Real, String), ImportError> {
    let lines: Vec<&str> = text.lines().collect();
    let mut n = None;
    let mut xb = None;
    for (k, l) in lines.iter().enumerate() {
        let f: Vec<&str> = l
            .split('#')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .collect();
        if f.len() == 2 && f[1] == "atoms" {
            n = Some(
                f[0].parse::<usize>()
                    .map_err(|_| line_err(k + 1, format!("bad atom count {:?}", f[0])))?,
            );
        }
        if f.len() == 4 && f[2] == "xlo" && f[3] == "xhi" {
            xb = Some((k + 1, f[0], f[1]));
        }
        if f.first() == Some(&"Atoms") {
            break;
        }
    }
    let n =
        n.ok_or_else(|| ImportError::Content("no `N atoms` line: not a LAMMPS data file".into()))?;
    let (bl, lo, hi) = xb.ok_or_else(|| ImportError::Content("no `xlo xhi` line".into()))?;
    // NOTE: data files do not say which boundaries are periodic; the x
    // bounds are taken as the period, as the pile format needs.
    let (xlo, width) = x_bounds(bl, lo, hi, true)?;
    let a_at = lines
        .iter()
        .position(|l| l.trim_start().starts_with("Atoms"))
        .ok_or_else(|| ImportError::Content("no `Atoms` section".into()))?;
    let style = lines[a_at]
        .split('#')
        .nth(1)
        .map(str::trim)
        .unwrap_or("sphere");
    if style != "sphere" {
        return Err(line_err(
            a_at + 1,
            format!(
                "atom style {style:?} is not supported; write the data file with atom style sphere"
            ),
        ));
    }
    let mut raw = Vec::with_capacity(n);
    let mut types = Vec::with_capacity(n);
    let mut k = a_at + 1;
    while raw.len() < n {
        let ln = k + 1;
        let l = lines
            .get(k)
            .ok_or_else(|| line_err(ln, format!("file ends after {} of {n} atoms", raw.len())))?;
        k += 1;
        let l = l.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        // atom style sphere: atom-ID atom-type diameter density x y z [ix iy iz]
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() < 7 {
            return Err(line_err(
                ln,
                format!(
                    "expected `id type diameter density x y z`, got {} columns",
                    f.len()
                ),
            ));
        }
        let d = number(ln, "diameter", f[2])?;
        let rho = number(ln, "density", f[3])?;
        let x = number(ln, "x", f[4])? - xlo;
        let y = number(ln, "y", f[5])?;
        let radius = 0.5 * d;
        types.push(number(ln, "type", f[1])? as i64);
        // NOTE: LAMMPS's read_data sets mass = density * (4/3) pi r^3 for atom
        // style sphere, in 2d too (unless `set density/disc` comes later).
        raw.push(Raw {
            x,
            y,
            radius,
            mass: Some(rho * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)),
            fixed: false,
            line: ln,
        });
    }
    mark_floor(&mut raw, &types, opts, "a LAMMPS data file")?;
    Ok((raw, width, "LAMMPS data file (atom style sphere)".into()))
}

fn read_csv(text: &str, opts: &ImportOptions) -> Result<(Vec<Raw>, Real, String), ImportError> {
    let mut width = opts.width;
    let mut header: Option<(usize, Vec<String>)> = None;
    let mut raw = Vec::new();
    for (k, l) in text.lines().enumerate() {
        let ln = k + 1;
        let t = l.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(c) = t.strip_prefix('#') {
            if let Some(w) = c.trim().strip_prefix("width=") {
                if width.is_none() {
                    width = Some(number(ln, "width", w)?);
                }
            }
            continue;
        }
        let f: Vec<&str> = t.split(',').map(str::trim).collect();
        let Some((_, cols)) = &header else {
            header = Some((ln, f.iter().map(|c| c.to_ascii_lowercase()).collect()));
            continue;
        };
        let col = |name: &str| cols.iter().position(|c| c == name);
        let (cx, cy) = (col("x"), col("y"));
        let (Some(cx), Some(cy)) = (cx, cy) else {
            return Err(line_err(
                header.as_ref().unwrap().0,
                "the header must name columns x and y",
            ));
        };
        let (cr, cd) = (col("radius"), col("diameter"));
        if cr.is_none() && cd.is_none() {
            return Err(line_err(
                header.as_ref().unwrap().0,
                "the header must name a column radius or diameter",
            ));
        }
        if f.len() != cols.len() {
            return Err(line_err(
                ln,
                format!(
                    "expected {} columns ({}), got {}",
                    cols.len(),
                    cols.join(","),
                    f.len()
                ),
            ));
        }
        let radius = match (cr, cd) {
            (Some(c), _) => number(ln, "radius", f[c])?,
            (None, Some(c)) => 0.5 * number(ln, "diameter", f[c])?,
            _ => unreachable!(),
        };
        let fixed = match col("fixed") {
            Some(c) => match f[c].to_ascii_lowercase().as_str() {
                "1" | "true" | "yes" => true,
                "0" | "false" | "no" | "" => false,
                other => {
                    return Err(line_err(
                        ln,
                        format!("column fixed: expected 1/0 or true/false, got {other:?}"),
                    ));
                }
            },
            None => false,
        };
        let mass = col("mass").map(|c| number(ln, "mass", f[c])).transpose()?;
        raw.push(Raw {
            x: number(ln, "x", f[cx])?,
            y: number(ln, "y", f[cy])?,
            radius,
            mass,
            fixed,
            line: ln,
        });
    }
    if header.is_none() {
        return Err(ImportError::Content(
            "no header line naming the columns x, y, radius (or diameter)".into(),
        ));
    }
    let width = width.ok_or_else(|| {
        ImportError::Content(
            "the CSV file gives no width: pass --import-width W or add a line `# width=W`".into(),
        )
    })?;
    if let Some(FloorSelect::Below(y)) = opts.floor {
        raw.iter_mut().for_each(|r| r.fixed = r.y < y);
    }
    if !(width.is_finite() && width > 0.0) {
        return Err(ImportError::Content(format!(
            "width must be positive, got {width}"
        )));
    }
    let tol = 1e-9 * width;
    if let Some(r) = raw.iter().find(|r| r.x < -tol || r.x > width + tol) {
        return Err(line_err(
            r.line,
            format!(
                "x = {} does not fit the periodic width {width} (x must lie in [0, {width}))",
                r.x
            ),
        ));
    }
    Ok((raw, width, "CSV".into()))
}

fn build(
    raw: Vec<Raw>,
    width: Real,
    opts: &ImportOptions,
    origin: String,
) -> Result<Pile, ImportError> {
    if let Some(r) = raw.iter().find(|r| r.radius <= 0.0) {
        return Err(line_err(
            r.line,
            format!("radius must be positive, got {}", r.radius),
        ));
    }
    if let Some(r) = raw.iter().find(|r| r.mass.is_some_and(|m| m <= 0.0)) {
        return Err(line_err(
            r.line,
            format!("mass must be positive, got {}", r.mass.unwrap()),
        ));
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
    let mobile: Vec<Disk> = mobile_raw.iter().map(|r| disk(r)).collect();
    let floor: Vec<Disk> = floor_raw.iter().map(|r| disk(r)).collect();
    let n = mobile.len();
    let pos: Vec<Vec2> = mobile.iter().chain(&floor).map(|d| d.center()).collect();
    let radius: Vec<Real> = mobile.iter().chain(&floor).map(|d| d.radius).collect();
    let line_of = |k: usize| {
        if k < n {
            mobile_raw[k].line
        } else {
            floor_raw[k - n].line
        }
    };
    let mut pairs = Vec::new();
    CellList::new().pairs(&pos, &radius, width, 0.0, n, &mut pairs);
    let mut contacts = Vec::new();
    for (a, b) in pairs {
        let (a, b) = (a as usize, b as usize);
        let g = contact_geometry(pos[a], radius[a], pos[b], radius[b], width).ok_or_else(|| {
            ImportError::Content(format!(
                "the disks of lines {} and {} have the same centre",
                line_of(a),
                line_of(b)
            ))
        })?;
        if g.delta <= 0.0 {
            continue;
        }
        if g.delta > opts.max_overlap * radius[a].min(radius[b]) {
            return Err(ImportError::Content(format!(
                "the disks of lines {} and {} overlap by {:.4} ({:.1}% of the smaller radius, more than the {}% allowed): \
                 check the units of radius/diameter and the box width, or raise --max-overlap",
                line_of(a),
                line_of(b),
                g.delta,
                100.0 * g.delta / radius[a].min(radius[b]),
                100.0 * opts.max_overlap
            )));
        }
        let (j, on_floor) = if b < n {
            (b as u32, false)
        } else {
            ((b - n) as u32, true)
        };
        contacts.push(Contact {
            i: a as u32,
            j,
            floor: on_floor,
            image: g.image,
            delta: g.delta,
            s: 0.0,
        });
    }
    let scene = Scene {
        n,
        width: width.round().max(3.0) as u32,
        k_n: opts.k_n,
        friction: opts.friction,
        ..Scene::default()
    };
    let law = scene.contact_law();
    let run = RunInfo {
        steps: 0,
        time: 0.0,
        dt: scene.time_step(),
        max_kinetic_energy: 0.0,
        stop_rule: format!(
            "imported from a {origin}: not settled by isopile; contacts recomputed from geometry, tangential springs start at 0"
        ),
    };
    let pile = Pile {
        width,
        floor,
        mobile,
        contacts,
        scene,
        law,
        run,
        isopile_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    validate(&pile).map_err(|e| ImportError::Content(e.to_string()))?;
    Ok(pile)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_pile_of_one_disk_on_two_floor_disks() {
        let text = "# width=20\nx,y,radius,fixed\n0.5,0,0.5,1\n1.5,0,0.5,1\n1.0,0.8,0.45,0\n";
        assert_eq!(ImportFormat::detect(text), Some(ImportFormat::Csv));
        let p = import_pile(text, ImportFormat::Csv, &ImportOptions::default()).unwrap();
        assert_eq!((p.mobile.len(), p.floor.len(), p.contacts.len()), (1, 2, 2));
        assert!(p.contacts.iter().all(|c| c.floor && c.s == 0.0));
    }
}
