//! The summaries `isopile info` and `isopile import` print for piles read.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;

use super::{OutputSet, VtkField, write_vtp};
use crate::pile::{Loaded, Pile, write_csv};
use crate::response::{Response, translational};

/// The file names of a pile's CSV tables ([`stage_pile_csv`]).
pub const PILE_TABLES: [&str; 2] = ["disks.csv", "contacts.csv"];

/// Stage `dir/disks.csv` and `dir/contacts.csv` ([`write_csv`]) in `set`
/// (`isopile settle --csv`, `isopile export --to csv`).
pub fn stage_pile_csv(set: &mut OutputSet, dir: &Path, pile: &Pile) -> Result<()> {
    let mut contacts = Vec::new();
    set.file(&dir.join(PILE_TABLES[0]), |w| {
        Ok(write_csv(pile, w, &mut contacts)?)
    })?;
    set.file(&dir.join(PILE_TABLES[1]), |w| Ok(w.write_all(&contacts)?))
}

/// Stage `dir/pile.vtp` in `set`: the pile, its contacts with forces, and
/// the response `d` of its first site as the point field `d` ([`write_vtp`];
/// `isopile export --to vtk`).
pub fn stage_response_vtp(
    set: &mut OutputSet,
    dir: &Path,
    pile: &Pile,
    r: &Response,
) -> Result<()> {
    let d = translational(&r.d[0]);
    set.file(&dir.join("pile.vtp"), |w| {
        Ok(write_vtp(
            pile,
            &[VtkField {
                name: "d",
                values: &d,
            }],
            w,
        )?)
    })
}

/// The table of `isopile info`: one row per pile (N, L, k_n, procedure,
/// contacts and z from the positions, max KE, imbalance, and what the file
/// is: `pile v1`, `pile v2`, or the format it was imported from).
pub fn info_table(w: &mut impl Write, paths: &[PathBuf], piles: &[Loaded]) -> Result<()> {
    writeln!(
        w,
        "{:<48} {:>5} {:>4} {:>8} {:<32} {:>6} {:>6} {:>7} {:>10} {:>10}  file",
        "pile", "N", "L", "k_n", "procedure", "N_mm", "N_mf", "z", "max KE", "imbalance"
    )?;
    for (path, l) in paths.iter().zip(piles) {
        let (p, r) = (&l.pile, &l.report);
        let file = match (l.version, l.imported) {
            (Some(v), _) => format!("pile v{v}"),
            (None, Some(f)) => f.as_str().to_string(),
            (None, None) => String::new(),
        };
        writeln!(
            w,
            "{:<48} {:>5} {:>4} {:>8.0e} {:<32} {:>6} {:>6} {:>7.4} {:>10} {:>10.2e}  {file}",
            path.display(),
            p.mobile.len(),
            p.width,
            p.law.k_n,
            p.procedure(),
            r.n_mm,
            r.n_mf,
            r.z,
            // an imported pile's velocities are not read
            p.max_kinetic_energy()
                .map_or("n/a".to_string(), |ke| format!("{ke:.2e}")),
            r.equilibrium.max_force.max(r.equilibrium.max_torque)
        )?;
    }
    writeln!(
        w,
        "(contacts and z from the positions; max KE: at the end of the settle, n/a for an imported \
         pile, whose velocities are not read; imbalance: largest net force or torque on a mobile \
         disk, m0 g)"
    )?;
    Ok(())
}

/// What `isopile import` prints for the pile `loaded` read from `file` and
/// written to `output`.
pub fn import_summary(
    w: &mut impl Write,
    output: &Path,
    file: &Path,
    loaded: &Loaded,
) -> Result<()> {
    let pile = &loaded.pile;
    let r = &loaded.report;
    writeln!(w, "pile        {}", output.display())?;
    writeln!(w, "from        {}", file.display())?;
    writeln!(
        w,
        "N           {} mobile, {} floor disks, width {}",
        pile.mobile.len(),
        pile.floor.len(),
        pile.width
    )?;
    writeln!(
        w,
        "contacts    N_mm = {}, N_mf = {} (recomputed from geometry)",
        r.n_mm, r.n_mf
    )?;
    writeln!(w, "z           {:.4}", r.z)?;
    writeln!(
        w,
        "balance     largest force imbalance {:.2e} m0 g, torque {:.2e} m0 g sigma0",
        r.equilibrium.max_force, r.equilibrium.max_torque
    )?;
    if loaded.imported.is_some() {
        writeln!(
            w,
            "note        tangential springs start at zero: the file carries no contact history"
        )?;
    } else {
        writeln!(
            w,
            "note        a pile file: checked, and written with its contacts and springs"
        )?;
    }
    Ok(())
}
