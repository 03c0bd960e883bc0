//! `isopile respond`: the floor-push response by a direct sparse solve.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use isopile::report::{response_json, response_notes, response_table, write_response_files};
use isopile::response::{ResponseParams, Site, maps, push_floor_disk};

use super::args::{
    Format, ImportArgs, ModelArgs, load_pile_with, parse_site, pile_or_default, warn_if_not_static,
};
use super::util::stdout;

/// Solve the static response to a unit upward push of a floor disk.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file [default: the bundled frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// Push site: `center` (floor disk nearest x = L/2, ties to the lower
    /// k), a floor disk index k, or `all` (every floor disk, one factorization).
    #[arg(long, default_value = "center", value_parser = parse_site)]
    site: Site,
    #[command(flatten)]
    model: ModelArgs,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Write d.csv (per-disk displacements) and maps.csv (hat d_y and Delta
    /// on a sigma0 grid) into this directory. Maps are computed only then.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    import: ImportArgs,
}

impl Args {
    /// Whether the output asked for is JSON (an error is then printed as
    /// JSON on stdout too).
    pub fn json(&self) -> bool {
        matches!(self.format, Format::Json)
    }
}

pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import).with_context(|| {
        if args.pile.is_none() {
            "the bundled response pile is missing; pass a pile file".to_string()
        } else {
            "loading the pile".to_string()
        }
    })?;
    warn_if_not_static(&path, &loaded);
    let pile = &loaded.pile;
    let params = ResponseParams {
        stiffness: args.model.stiffness(),
        site: args.site,
        ..Default::default()
    };
    let r = push_floor_disk(pile, &params)
        .with_context(|| format!("response of pile {}", path.display()))?;
    if !r.d_y.iter().all(|v| v.is_finite()) {
        bail!("response of pile {}: D_y is not finite", path.display());
    }
    for line in response_notes(&r) {
        say!("{line}");
    }
    if let Some(dir) = &args.out {
        let m = maps(pile, &r)?;
        write_response_files(dir, pile, &r, &m)?;
    }
    let mut out = stdout();
    match args.format {
        Format::Table => response_table(&mut out, &path, &loaded, &r)?,
        Format::Json => response_json(&mut out, &path, &loaded, &r)?,
    }
    out.flush()?;
    Ok(())
}
