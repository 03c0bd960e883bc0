//! Write the stiffness matrix $K_{ff}$ of a large synthetic 2D disk network
//! as a Matrix Market file (lower triangle, `symmetric`), for
//! `benches/sparse_vs_cholmod.sh`.
//!
//! The network is built, not settled (as in `benches/count.rs`): a
//! jittered, vertically squeezed triangular packing of `side` rows of
//! `side` disks on the floor of a periodic strip of width `side`; every
//! disk overlaps its two lower and two upper neighbours, and with radii in
//! [0.47, 0.52] about a third of the horizontal neighbours too (z near
//! 4.6). K is the material part (prestress off), with tangential springs
//! and rotations for `frictional` (3 dofs per disk) or without
//! (`frictionless`, 2 dofs per disk). Rattlers are removed as `respond`
//! removes them.
//!
//! ```text
//! cargo run --release --example disk_network -- DOFS frictional|frictionless OUT.mtx
//! ```

use std::io::Write;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use isopile::law::{ContactLaw, Friction};
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::pile::{Disk, ImportFormat, Origin, Pile};
use isopile::stiffness::{Prestress, StiffnessParams, Tangential, assemble};

fn lattice_pile(side: usize, friction: Friction) -> Pile {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let width = side as u32;
    let mut mobile = Vec::with_capacity(side * side);
    for r in 0..side {
        for c in 0..side {
            let x = c as f64 + if r % 2 == 1 { 0.5 } else { 0.0 };
            let y = 0.78 + r as f64 * 0.724;
            let radius = rng.random_range(0.47..0.52);
            let jx = rng.random_range(-0.01..0.01);
            let jy = rng.random_range(-0.01..0.01);
            mobile.push(Disk {
                x: (x + jx).rem_euclid(width as f64),
                y: y + jy,
                radius,
                mass: 4.0 * radius * radius,
            });
        }
    }
    // Stiff enough for the layers of the largest lattices (a pile refuses
    // k_n < 2 n / width, see `Recipe::validate`); K scales with k_n, so
    // its value moves neither the ordering nor the timings.
    let k_n = 1e4;
    let law = match friction {
        Friction::Frictionless => ContactLaw::frictionless(k_n),
        Friction::Frictional => ContactLaw::frictional(k_n),
    };
    Pile {
        width: width as f64,
        floor: (0..width)
            .map(|k| Disk {
                x: k as f64 + 0.5,
                y: 0.0,
                radius: 0.5,
                mass: 1.0,
            })
            .collect(),
        mobile,
        contacts: Vec::new(),
        law,
        origin: Origin::Imported {
            format: ImportFormat::Csv,
            source: Some("built".into()),
            warnings: Vec::new(),
        },
        isopile_version: "bench".into(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dofs, friction, out] = &args[..] else {
        return Err("usage: disk_network DOFS frictional|frictionless OUT.mtx".into());
    };
    let dofs: f64 = dofs.parse()?;
    let (friction, per_disk, tangential) = match friction.as_str() {
        "frictional" => (Friction::Frictional, 3.0, Tangential::On),
        "frictionless" => (Friction::Frictionless, 2.0, Tangential::Off),
        f => return Err(format!("unknown friction {f:?}").into()),
    };
    let side = (dofs / per_disk).sqrt().round() as usize;
    let pile = lattice_pile(side, friction);
    let rule = if per_disk == 3.0 {
        RattlerRule::Frictional
    } else {
        RattlerRule::Frictionless
    };
    let net = ContactNetwork::from_pile(&pile, rule)?;
    let sp = StiffnessParams {
        tangential,
        prestress: Prestress::Off,
    };
    let k = assemble(&net, &pile.law, friction, &sp)?;
    let kr = k.ff.as_ref();
    let n = kr.nrows();
    let mut lower = 0;
    for j in 0..n {
        lower += kr.row_idx_of_col_raw(j).iter().filter(|&&i| i >= j).count();
    }
    let mut w = std::io::BufWriter::new(std::fs::File::create(out)?);
    writeln!(w, "%%MatrixMarket matrix coordinate real symmetric")?;
    writeln!(
        w,
        "% isopile disk_network: K_ff of a {side} x {side} {friction:?} lattice pile, material part"
    )?;
    writeln!(w, "{n} {n} {lower}")?;
    for j in 0..n {
        for (&i, &v) in kr.row_idx_of_col_raw(j).iter().zip(kr.val_of_col(j)) {
            if i >= j {
                writeln!(w, "{} {} {v:?}", i + 1, j + 1)?;
            }
        }
    }
    w.flush()?;
    eprintln!(
        "{out}: n = {n}, nnz(lower) = {lower}, disks {} ({} rattlers), contacts {}",
        pile.mobile.len(),
        net.rattler_ids().len(),
        k.n_contacts
    );
    Ok(())
}
