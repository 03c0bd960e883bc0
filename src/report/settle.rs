//! The summary `isopile settle` prints for the pile it made.

use std::io::Write;
use std::path::Path;

use super::WriteError;

type Result<T, E = WriteError> = std::result::Result<T, E>;

use crate::pile::{Pile, Scene};

/// The lines `isopile settle` prints: the pile file `output`, the scene,
/// the contacts and z, how the settle ran and ended, and its wall time
/// `wall` (s).
pub fn settle_summary(
    w: &mut impl Write,
    output: &Path,
    scene: &Scene,
    pile: &Pile,
    wall: f64,
) -> Result<()> {
    let n = scene.n as f64;
    let n_mf = pile.contacts.iter().filter(|c| c.floor).count();
    let n_mm = pile.contacts.len() - n_mf;
    writeln!(w, "pile        {}", output.display())?;
    writeln!(
        w,
        "procedure   {} (seed {}, k_n = {:e})",
        scene.procedure(),
        scene.seed,
        scene.k_n
    )?;
    writeln!(
        w,
        "N           {}  (L = {})",
        pile.mobile.len(),
        scene.width
    )?;
    writeln!(w, "contacts    N_mm = {n_mm}, N_mf = {n_mf}")?;
    writeln!(
        w,
        "z           {:.4}  = (2 N_mm + N_mf) / N",
        pile.coordination()
    )?;
    writeln!(
        w,
        "settled     t = {:.2} in {} steps (dt = {:.3e}), max KE = {:.2e}",
        pile.run.time, pile.run.steps, pile.run.dt, pile.run.max_kinetic_energy
    )?;
    match &pile.run.finish {
        Some(f) if f.method == "newton" => writeln!(
            w,
            "finish      Newton from KE < {:.0e}: {} iteration(s), residual {:.1e} m0 g{}",
            f.from_ke,
            f.iterations,
            f.residual.unwrap_or(f64::NAN),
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
        pile.run.steps as f64 * n / wall
    )?;
    Ok(())
}
