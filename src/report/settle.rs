//! The summary `isopile settle` prints for the pile it made.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;

use super::OutputSet;
use super::pile::{PILE_TABLES, stage_pile_csv};
use crate::dem::Progress;
use crate::pile::{Pile, write_pile};

/// Before minutes of settling: refuse a pile file `output` and a `--csv`
/// directory that cannot be written, and an `output` that is one of the
/// CSV tables.
pub fn settle_preflight(output: &Path, csv: Option<&Path>) -> Result<()> {
    let parent = output
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(WriteError::NoDirectory {
            path: output.to_path_buf(),
            dir: parent.to_path_buf(),
        });
    }
    if output.is_dir() {
        return Err(WriteError::IsDirectory(output.to_path_buf()));
    }
    super::check_output_path(output)?;
    if let Some(dir) = csv {
        if dir.exists() && !dir.is_dir() {
            return Err(WriteError::FlagDirIsFile {
                flag: "--csv",
                path: dir.to_path_buf(),
            });
        }
        // the same file as a table: refused now, not after the settle
        let place = |p: &Path| {
            let parent = p
                .parent()
                .filter(|q| !q.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            (
                parent.canonicalize().ok(),
                p.file_name().map(|f| f.to_owned()),
            )
        };
        // the pile file and the table directory under one name (a new
        // name too: `-o D --csv D`)
        if place(output) == place(dir) && place(output).0.is_some() {
            return Err(WriteError::Twice {
                path: output.to_path_buf(),
                also: dir.to_path_buf(),
            });
        }
        for table in PILE_TABLES {
            let t = dir.join(table);
            if place(output) == place(&t) && place(output).0.is_some() {
                return Err(WriteError::Twice {
                    path: output.to_path_buf(),
                    also: t,
                });
            }
        }
    }
    Ok(())
}

/// The progress line of `isopile settle` at `p`, `rate` particle-steps per
/// second.
pub fn settle_progress(p: &Progress, rate: f64) -> String {
    format!(
        "t = {:.1} / {}  max KE = {:.2e} (stop < {:.0e}, {}/{} checks)  {:.2e} particle-steps/s",
        p.time,
        p.max_time,
        p.max_kinetic_energy,
        p.stop_ke,
        p.checks_passed.0,
        p.checks_passed.1,
        rate
    )
}

/// The pile file `output` of a settled `pile` and, with a `csv`
/// directory, its CSV tables there: all of them or none.
pub fn write_settled(output: &Path, csv: Option<&Path>, pile: &Pile) -> Result<Vec<PathBuf>> {
    let mut set = OutputSet::new();
    set.file(output, |w| Ok(write_pile(pile, w)?))?;
    if let Some(dir) = csv {
        set.dir(dir)?;
        stage_pile_csv(&mut set, dir, pile)?;
    }
    set.commit()
}

/// The lines `isopile settle` prints: the pile file `output`, the
/// settled `pile`'s procedure, seed and k_n, the contacts and z, how the
/// settle ran and ended, and its wall time `wall` (s).
pub fn settle_summary(w: &mut impl Write, output: &Path, pile: &Pile, wall: f64) -> Result<()> {
    let n = pile.mobile.len() as f64;
    let n_mf = pile.contacts.iter().filter(|c| c.floor).count();
    let n_mm = pile.contacts.len() - n_mf;
    writeln!(w, "pile        {}", output.display())?;
    writeln!(
        w,
        "procedure   {} (seed {}, k_n = {:e})",
        pile.procedure(),
        pile.seed(),
        pile.law.k_n
    )?;
    let width = pile.scene().map_or(pile.width, |s| s.width as f64);
    writeln!(w, "N           {}  (L = {width})", pile.mobile.len())?;
    writeln!(w, "contacts    N_mm = {n_mm}, N_mf = {n_mf}")?;
    writeln!(
        w,
        "z           {:.4}  = (2 N_mm + N_mf) / N",
        pile.coordination()
    )?;
    let Some(run) = pile.run() else {
        return Ok(());
    };
    writeln!(
        w,
        "settled     t = {:.2} in {} steps (dt = {:.3e}), max KE = {:.2e}",
        run.time, run.steps, run.dt, run.max_kinetic_energy
    )?;
    match &run.finish {
        Some(f) if f.method == "newton" => writeln!(
            w,
            "finish      Newton from KE < {:.0e}: {} iteration(s), residual {:.1e} m0 g{}{}",
            f.from_ke,
            f.iterations,
            f.residual.unwrap_or(f64::NAN),
            f.stored_imbalance.map_or(String::new(), |e| format!(
                " (as written, in coordinates rounded to doubles: {e:.1e})"
            )),
            if f.retries > 0 {
                format!(
                    " ({} earlier attempt(s) did not hold; the DEM went on)",
                    f.retries
                )
            } else {
                String::new()
            }
        )?,
        Some(f) => writeln!(
            w,
            "finish      none held ({} attempt(s) down to KE < {:.0e}); the DEM settled alone",
            f.retries, f.from_ke
        )?,
        None => writeln!(w, "finish      none (the DEM alone)")?,
    }
    writeln!(
        w,
        "wall time   {:.2} s  ({:.3e} particle-steps/s)",
        wall,
        run.steps as f64 * n / wall
    )?;
    Ok(())
}
