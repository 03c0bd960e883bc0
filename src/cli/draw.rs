//! `isopile draw`: a picture of a pile (force chains, response, rattlers,
//! rigid clusters, zeta, a soft mode) as PNG or SVG.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use isopile::draw::{DrawParams, MAX_MODE, MAX_WIDTH_PX, MIN_WIDTH_PX, Scale, What, draw_to_file};
use isopile::response::Site;

use super::args::{
    ImportArgs, ModelArgs, load_pile_with, parse_site, pile_or_default, warn_if_not_static,
};
use super::util::stdout;

/// Draw a pile: force chains, its response, rattlers, rigid clusters, zeta or a soft mode.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Pile file, in any format isopile reads [default: the bundled
    /// frictionless k_n = 1e6 response pile].
    pile: Option<PathBuf>,
    /// What to draw.
    #[arg(long, value_enum, default_value = "forces")]
    what: What,
    /// Push site of `--what response` (and of a mode's push overlap):
    /// `center` (the centre floor disk, or for a response the nearest one a
    /// mobile disk carrying load touches, not only rattlers) or a floor
    /// disk index [default: center].
    #[arg(long, value_parser = parse_site)]
    site: Option<Site>,
    /// The soft mode of `--what mode`, from 0 (the lowest; as `isopile modes`
    /// numbers them) [default: 0].
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=MAX_MODE as i64))]
    mode: Option<u32>,
    #[command(flatten)]
    model: ModelArgs,
    /// Colours of the response arrows [default: classes].
    #[arg(long, value_enum)]
    scale: Option<Scale>,
    /// Output picture, .png or .svg [default: PILE-WHAT.png in the current directory].
    #[arg(short = 'o', long)]
    output: Option<PathBuf>,
    /// Width of the picture in pixels; its height follows from the pile.
    #[arg(long, default_value_t = 1200,
          value_parser = clap::value_parser!(u32).range(MIN_WIDTH_PX as i64..=MAX_WIDTH_PX as i64))]
    width_px: u32,
    #[command(flatten)]
    import: ImportArgs,
}

/// Load the pile, draw it ([`draw_to_file`]), print what was drawn.
pub fn run(args: Args) -> Result<()> {
    let path = pile_or_default(&args.pile);
    let loaded = load_pile_with(&path, &args.import).context("loading the pile")?;
    warn_if_not_static(&path, &loaded);
    let what = args.what;
    // a flag the kind drawn does not read is named, not silently dropped
    let unused: Vec<&str> = [
        (
            args.site.is_some(),
            "--site",
            matches!(what, What::Response | What::Mode),
        ),
        (args.mode.is_some(), "--mode", what == What::Mode),
        (args.scale.is_some(), "--scale", what == What::Response),
    ]
    .into_iter()
    .filter(|&(given, _, used)| given && !used)
    .map(|(_, flag, _)| flag)
    .collect();
    if !unused.is_empty() {
        say!(
            "note: {} not used by --what {}",
            unused.join(", "),
            what.as_str()
        );
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&path, what));
    let params = DrawParams {
        what,
        site: args.site.unwrap_or(Site::Center),
        mode: args.mode.unwrap_or(0) as usize,
        stiffness: args.model.stiffness(),
        scale: args.scale.unwrap_or_default(),
        width_px: args.width_px,
        label: path.display().to_string(),
    };
    let drawn = draw_to_file(&loaded.pile, &params, &out)
        .with_context(|| format!("drawing {} of pile {}", what.as_str(), path.display()))?;
    for w in &drawn.summary.warnings {
        say!("warning: {}: {w}", path.display());
    }
    let mut w = stdout();
    drawn.write_summary(&mut w, &path)?;
    w.flush()?;
    Ok(())
}

/// `STEM-WHAT.png` in the current directory.
fn default_output(pile: &Path, what: What) -> PathBuf {
    let stem = pile
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "pile".into());
    PathBuf::from(format!("{stem}-{}.png", what.as_str()))
}
