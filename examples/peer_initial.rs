//! Write isopile's initial configuration of a scene as a LAMMPS data file,
//! so the peer benchmark (`benches/peer/run.sh`) starts LAMMPS from exactly
//! the disks isopile starts from.
//!
//! ```text
//! cargo run --release --example peer_initial -- N L SEED OUT.data
//! ```
//!
//! Mobile disks are atom type 1, the L floor disks type 2 (held fixed by
//! the input script). `atom_style sphere` columns: id type diameter
//! density x y z. LAMMPS (20220106, also in 2D) makes the mass of a sphere
//! $m = \rho \pi d^3 / 6$, so each disk gets $\rho = 6 / (\pi d)$ for
//! isopile's $m = m_0 d^2$; the input script checks the masses it read.
//! The time `initial_disks` took goes to stderr.

use std::io::Write;

use isopile::dem::{floor_disks, initial_disks};
use isopile::pile::Scene;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 4 {
        eprintln!("usage: peer_initial N L SEED OUT.data");
        std::process::exit(2);
    }
    let parse = |k: usize| -> u64 {
        args[k].parse().unwrap_or_else(|_| {
            eprintln!(
                "error: argument {} must be a whole number, got {}",
                k + 1,
                args[k]
            );
            std::process::exit(2)
        })
    };
    let scene = Scene {
        n: parse(0) as usize,
        width: parse(1) as u32,
        seed: parse(2),
        ..Scene::default()
    };
    let start = std::time::Instant::now();
    let mobile = initial_disks(&scene);
    let secs = start.elapsed().as_secs_f64();
    eprintln!(
        "initial configuration: N = {} L = {} seed {} in {secs:.4} s",
        scene.n, scene.width, scene.seed
    );
    let floor = floor_disks(scene.width);
    let top = mobile.iter().map(|d| d.y + d.radius).fold(0.0, f64::max);
    let rho = |d: f64| 6.0 / (std::f64::consts::PI * d);
    let mut out = std::io::BufWriter::new(std::fs::File::create(&args[3])?);
    writeln!(
        out,
        "isopile initial configuration: N = {} L = {} seed {}\n",
        scene.n, scene.width, scene.seed
    )?;
    writeln!(out, "{} atoms\n2 atom types\n", mobile.len() + floor.len())?;
    writeln!(out, "0 {} xlo xhi", scene.width)?;
    // room above the start for nothing to leave the box (fixed boundary in y)
    writeln!(out, "-1 {} ylo yhi", (2.0 * top).max(top + 10.0))?;
    writeln!(out, "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n")?;
    for (k, d) in mobile.iter().enumerate() {
        writeln!(
            out,
            "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} 0",
            k + 1,
            2.0 * d.radius,
            rho(2.0 * d.radius),
            d.x,
            d.y
        )?;
    }
    for (k, d) in floor.iter().enumerate() {
        writeln!(
            out,
            "{} 2 {:.17e} {:.17e} {:.17e} {:.17e} 0",
            mobile.len() + k + 1,
            2.0 * d.radius,
            rho(2.0 * d.radius),
            d.x,
            d.y
        )?;
    }
    Ok(())
}
