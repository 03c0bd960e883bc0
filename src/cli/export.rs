//! `isopile export`: hand piles, stiffness matrices and responses to the
//! tools users already have (scipy/Julia/MATLAB, ParaView, pandas).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;

use isopile::report::{response_notes, stage_pile_csv, stage_response_vtp, write_system};
use isopile::response::{ResponseError, ResponseParams, Site, push_floor_disk, stiffness_system};

use super::args::{
    ImportArgs, ModelArgs, load_pile_with, one_site, parse_site, pile_or_default,
    warn_if_not_static,
};
use super::util::{OutputSet, stdout};

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
enum To {
    /// K_ff.mtx, K_fb.mtx, rhs.mtx (Matrix Market) and dofs.csv.
    Mtx,
    /// pile.vtp: disks, contacts with forces, and the response d (VTK PolyData).
    Vtk,
    /// disks.csv and contacts.csv.
    Csv,
}

/// Export a pile, its stiffness system or its response.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file [default: the bundled frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// What to write.
    #[arg(long, value_enum)]
    to: To,
    /// Output directory.
    #[arg(short = 'o', long, default_value = "export")]
    out: PathBuf,
    /// Push site for the right-hand side (mtx) and the response (vtk)
    /// [default: center].
    #[arg(long, value_parser = parse_site)]
    site: Option<Site>,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import)?;
    let pile = &loaded.pile;
    if args.to != To::Csv {
        // K, and the response, assume a static pile
        warn_if_not_static(&path, &loaded);
    }
    let stiffness = args.model.stiffness();
    if args.to == To::Csv && (args.site.is_some() || !args.model.is_default()) {
        say!(
            "note: --site and the model flags (--tangential, --prestress) are not used by --to \
             csv, which writes the pile's disks and stored contacts"
        );
    }
    let site = one_site(
        pile,
        args.site.unwrap_or(Site::Center),
        &path,
        "--site all is not available for export: name one site",
    )?;
    // every file of the export, or none
    let mut set = OutputSet::new();
    set.dir(&args.out)?;
    match args.to {
        To::Mtx => {
            let k = stiffness_system(pile, &stiffness).map_err(|e| match e {
                ResponseError::Network(_) => {
                    anyhow::Error::new(e).context(format!("contact network of {}", path.display()))
                }
                e => anyhow::Error::new(e).context(format!("stiffness of {}", path.display())),
            })?;
            write_system(&mut set, &args.out, &k, &path.display().to_string(), site)?;
        }
        To::Vtk => {
            let r = push_floor_disk(
                pile,
                &ResponseParams {
                    stiffness,
                    site: Site::Index(site),
                    ..Default::default()
                },
            )
            .with_context(|| format!("response of pile {}", path.display()))?;
            for line in response_notes(&r) {
                say!("{line}");
            }
            stage_response_vtp(&mut set, &args.out, pile, &r)?;
        }
        To::Csv => stage_pile_csv(&mut set, &args.out, pile)?,
    }
    let written = set.commit()?;
    let mut out = stdout();
    for p in written {
        writeln!(out, "wrote {}", p.display())?;
    }
    out.flush()?;
    Ok(())
}
