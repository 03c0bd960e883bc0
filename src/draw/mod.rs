//! Pictures of a pile: force chains, the response arrows of the paper's
//! Fig. 5, rattlers, rigid clusters, $\zeta$ and soft modes, as PNG or SVG.
//!
//! Reads a [`Pile`] and what the earlier stages make of it: the
//! [`ContactNetwork`], the [`Response`](crate::response::Response) to a
//! push ([`push_floor_disk`]), the [`CountReport`](crate::count::CountReport)
//! ([`count`]) and the [`Modes`](crate::modes::Modes) ([`soft_modes`]).
//! Produces a [`Picture`] (panels and a legend) and draws it with plotters
//! in the embedded DejaVu Sans ([`crate::report::register_font`]): one
//! drawing routine ([`Figure`]) for both formats, every file written
//! atomically. It reads no file. Entry points: [`draw`] (the picture and
//! what it shows), [`draw_to_file`] (the same, written); the parts
//! ([`kinds`], [`Picture`], [`save_figure`]) draw the study report's
//! figures too (Fig. 5 is [`kinds::response_panel`]). Next stage:
//! [`crate::study`]'s report, and `isopile draw`.
//!
//! Every picture has a title line (file, N, L, $k_n$, procedure, $z$), a
//! line saying what is drawn, and a legend. The pile is drawn in its
//! periodic strip; a disk or a contact across the boundary is drawn on
//! both sides.
//!
//! ```
//! use isopile::dem::settle;
//! use isopile::draw::{DrawParams, What, draw, render_svg};
//! use isopile::pile::Recipe;
//!
//! let recipe = Recipe { n: 12, width: 4, k_n: 1e3, seed: 3, ..Recipe::default() };
//! let (scene, law, params) = recipe.resolve()?;
//! let pile = settle(&scene, &law, &params, &mut |_| {})?.pile;
//! let params = DrawParams { what: What::Response, width_px: 400, ..DrawParams::default() };
//! let drawing = draw(&pile, &params)?;
//! let svg = render_svg(&drawing.picture)?;
//! // one polyline per arrow (and none for the legend)
//! assert_eq!(svg.matches("<polyline").count(), drawing.summary.arrows);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod color;
mod figure;
pub mod kinds;
mod picture;
pub mod text;

pub use color::LogScale;
pub use figure::{
    Figure, PictureFormat, encode_png, render_png, render_svg, save_figure, write_figure,
};
pub use kinds::{Scale, class};
pub use picture::{Arrow, DiskMark, LegendItem, Panel, Picture, Segment};

use std::path::{Path, PathBuf};

use crate::report::WriteError;

use crate::count::{CountError, CountParams, NumericPolicy, Tangential, count};
use crate::math::Real;
use crate::modes::{ModesError, ModesParams, soft_modes};
use crate::network::{ContactNetwork, NetworkError};
use crate::pile::Pile;
use crate::response::{ResponseError, ResponseParams, Site, center_site, push_floor_disk, sites};
use crate::stiffness::StiffnessParams;

/// What a picture shows. As a flag (`isopile draw --what`), each value's
/// help is its `value(help)`: plain text, no math.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum What {
    /// Force chains: every contact a segment of width in proportion to
    /// $f_n = k_n \delta$, coloured by $\zeta$ on frictional piles.
    #[default]
    #[value(
        help = "Force chains: a segment per contact, width in proportion to f_n (colour zeta if frictional)"
    )]
    Forces,
    /// The arrows of $d_i$ for one push site (paper Fig. 5).
    #[value(help = "Arrows of d_i for the push of --site (paper Fig. 5)")]
    Response,
    /// Rattlers hatched over the contact network.
    Rattlers,
    /// Rigid clusters of the pebble game coloured, rattlers hatched.
    Clusters,
    /// $\zeta = |f_t| / f_n$ on every contact (frictional piles).
    #[value(help = "zeta = |f_t|/f_n on every contact (frictional piles)")]
    Zeta,
    /// The displacement field of one soft mode.
    #[value(help = "The displacement field of soft mode --mode")]
    Mode,
}

impl What {
    /// The name of the kind (`forces`, `response`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            What::Forces => "forces",
            What::Response => "response",
            What::Rattlers => "rattlers",
            What::Clusters => "clusters",
            What::Zeta => "zeta",
            What::Mode => "mode",
        }
    }
}

/// Narrowest picture drawn (px).
pub const MIN_WIDTH_PX: u32 = 16;
/// Widest picture drawn (px).
pub const MAX_WIDTH_PX: u32 = 20_000;
/// Tallest picture drawn (px).
pub const MAX_HEIGHT_PX: u32 = 20_000;
/// Most pixels of a PNG (its RGB buffer is 3 bytes a pixel: 300 MB).
pub const MAX_PNG_PIXELS: u64 = 100_000_000;
/// Highest mode index drawn (the modes below it are computed too).
pub const MAX_MODE: usize = 9_999;

/// Knobs of [`draw`].
#[derive(Clone, Debug, PartialEq)]
pub struct DrawParams {
    /// What to draw (default: force chains).
    pub what: What,
    /// The push site of a response, and the site a mode's push overlap is
    /// measured at (one site; default the centre). A response at
    /// [`Site::Center`] pushes [`push_site_in`]: the centre floor disk, or
    /// the nearest one a mobile disk carrying load touches (a push of a
    /// floor disk that touches none, or only rattlers, moves nothing). An index beyond the floor is an error whatever is
    /// drawn.
    pub site: Site,
    /// Index of the mode drawn, from 0 (the lowest).
    pub mode: usize,
    /// Tangential springs and prestress of the response and the modes, and
    /// the degrees of freedom of the rattlers and clusters.
    pub stiffness: StiffnessParams,
    /// Colours of the response arrows.
    pub scale: Scale,
    /// Width in pixels, [`MIN_WIDTH_PX`] to [`MAX_WIDTH_PX`] (default
    /// 1200); the height follows from the pile.
    pub width_px: u32,
    /// The name of the pile in the title (its file), or empty.
    pub label: String,
}

impl Default for DrawParams {
    fn default() -> Self {
        DrawParams {
            what: What::Forces,
            site: Site::Center,
            mode: 0,
            stiffness: StiffnessParams::default(),
            scale: Scale::Classes,
            width_px: 1200,
            label: String::new(),
        }
    }
}

/// Why a picture could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DrawError {
    /// The width asked for is out of range.
    #[error(
        "picture width {width} px (--width-px) is out of range: isopile draws pictures \
         {MIN_WIDTH_PX} to {MAX_WIDTH_PX} px wide"
    )]
    Width {
        /// The width asked for.
        width: u32,
    },
    /// The picture would be too large.
    #[error(
        "a {width} x {height} px picture is too large: isopile draws at most {MAX_HEIGHT_PX} px \
         high and, as PNG, {MAX_PNG_PIXELS} pixels; ask for a smaller --width-px{}",
        if *png { " or an SVG" } else { "" }
    )]
    TooLarge {
        /// Width (px).
        width: u32,
        /// Height it would have (px).
        height: u64,
        /// Whether it was to be a PNG.
        png: bool,
    },
    /// The output file's name is not `.png` or `.svg`.
    #[error("output {} (-o): unknown picture format {ext:?}; name the file .png or .svg", path.display())]
    Format {
        /// The output path.
        path: PathBuf,
        /// Its extension (empty if none).
        ext: String,
    },
    /// The output is a directory.
    #[error("output {} (-o) is a directory: name a .png or .svg file", .0.display())]
    IsDirectory(PathBuf),
    /// The output file's directory does not exist.
    #[error("output {} (-o): the directory {} does not exist", path.display(), dir.display())]
    Directory {
        /// The output path.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
    },
    /// A picture shows one push, not all.
    #[error(
        "--site all: a picture shows the response to one push site; name a floor disk index or `center`"
    )]
    AllSites,
    /// The push site does not exist.
    #[error("--site: {0}")]
    Site(ResponseError),
    /// $\zeta$ of a pile without tangential forces.
    #[error(
        "--what zeta needs a frictional pile: this pile is frictionless (no tangential springs, \
         so zeta = |f_t|/f_n = 0 at every contact); draw --what forces instead"
    )]
    Frictionless,
    /// The mode asked for was not computed.
    #[error(
        "--mode {mode}: the pile has {available} mode(s) (0 to {}), one per degree of freedom",
        available.saturating_sub(1)
    )]
    NoSuchMode {
        /// The mode asked for.
        mode: usize,
        /// Modes there are.
        available: usize,
    },
    /// The mode index is beyond what isopile computes.
    #[error(
        "--mode {mode}: isopile draws modes 0 to {MAX_MODE} (all lower modes are computed too)"
    )]
    ModeTooHigh {
        /// The mode asked for.
        mode: usize,
    },
    /// The contact network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The response could not be solved.
    #[error("the response: {0}")]
    Response(ResponseError),
    /// The pile could not be counted (the message is the count's own, not
    /// its source too, so that a chain prints it once).
    #[error("the count: {0}")]
    Count(CountError),
    /// The modes could not be computed (message as for `Count`).
    #[error("the modes: {0}")]
    Modes(ModesError),
    /// A plotters backend failed (its message: plotters' error types are
    /// generic over the backend).
    #[error("{0}")]
    Plot(String),
    /// A buffer handed to [`encode_png`] does not hold `3 w h` bytes.
    #[error("an RGB buffer of {len} bytes is not {w} x {h} px")]
    Buffer {
        /// Its length (bytes).
        len: usize,
        /// Width (px).
        w: u32,
        /// Height (px).
        h: u32,
    },
    /// The PNG encoder failed.
    #[error(transparent)]
    Png(#[from] png::EncodingError),
    /// Writing a picture file failed (the output's checks, the font, the
    /// file itself).
    #[error(transparent)]
    Write(#[from] WriteError),
    /// Drawing or writing the picture file `path` failed; `source` says why.
    #[error("writing the picture {}", path.display())]
    Picture {
        /// The picture file.
        path: PathBuf,
        /// Why.
        #[source]
        source: Box<DrawError>,
    },
}

impl DrawError {
    /// The kind of the I/O error behind this one, if there is one
    /// ([`WriteError::io_kind`]).
    pub fn io_kind(&self) -> Option<std::io::ErrorKind> {
        match self {
            DrawError::Write(e) => e.io_kind(),
            DrawError::Picture { source, .. } => source.io_kind(),
            _ => None,
        }
    }
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for DrawError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        DrawError::Plot(e.to_string())
    }
}

/// What a picture shows, in numbers (for the caller's report and tests).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The kind.
    pub what: What,
    /// The line under the title: what is drawn.
    pub description: String,
    /// Mobile disks.
    pub disks: usize,
    /// Contact segments (one per contact drawn).
    pub segments: usize,
    /// Segments drawn a second time across the periodic boundary.
    pub segment_copies: usize,
    /// Arrows.
    pub arrows: usize,
    /// Hatched disks (rattlers), and their copies across the boundary.
    pub hatched: (usize, usize),
    /// The pushed floor disk (response).
    pub site: Option<u32>,
    /// What the caller should tell the user (a picture that shows nothing,
    /// an indefinite stiffness).
    pub warnings: Vec<String>,
}

/// A picture and what it shows.
#[derive(Clone, Debug)]
pub struct Drawing {
    /// The picture, to render ([`write_figure`], [`render_svg`]).
    pub picture: Picture,
    /// What it shows.
    pub summary: Summary,
}

/// The one push site of `site`, checked.
fn one_site(pile: &Pile, site: Site) -> Result<u32, DrawError> {
    match site {
        Site::All => Err(DrawError::AllSites),
        s => Ok(sites(pile, s).map_err(DrawError::Site)?[0]),
    }
}

/// The site a response picture pushes for `--site center` (and the study
/// report's Fig. 5 pushes): the centre site ([`center_site`]) if a mobile
/// disk that carries load touches it, else the nearest site (in floor
/// index, periodically; lower first) that one touches. A push of a site
/// that touches no mobile disk, or only rattlers, moves nothing. Rattlers
/// by the rule of the native response (tangential springs as the pile was
/// made). `None` if no such disk touches the floor.
pub fn push_site(pile: &Pile) -> Option<u32> {
    let rule = StiffnessParams::default().rattler_rule(pile.law.friction);
    match ContactNetwork::from_pile(pile, rule) {
        Ok(net) => push_site_in(pile, &net),
        // a pile whose network does not build fails in its response
        // anyway: the centre, by the stored contacts
        Err(_) => nearest_site(pile, |k| pile.contacts.iter().any(|c| c.floor && c.j == k)),
    }
}

/// [`push_site`] with the rattlers of `net` (the model a picture draws).
pub fn push_site_in(pile: &Pile, net: &ContactNetwork) -> Option<u32> {
    use crate::pile::Body;
    nearest_site(pile, |k| {
        net.active_contacts().any(|c| c.j == Body::Floor(k))
    })
}

/// The floor site nearest the centre (lower first) for which `touched`
/// holds.
fn nearest_site(pile: &Pile, touched: impl Fn(u32) -> bool) -> Option<u32> {
    let n = pile.floor.len() as i64;
    if n == 0 {
        return None;
    }
    let at = |k: i64| {
        let k = k.rem_euclid(n) as u32;
        touched(k).then_some(k)
    };
    let c = center_site(pile) as i64;
    (0..=n / 2).find_map(|d| at(c - d).or_else(|| at(c + d)))
}

/// Draw `pile` as `params` say: compute what the kind needs (network,
/// response, count or modes) and lay it out.
pub fn draw(pile: &Pile, params: &DrawParams) -> Result<Drawing, DrawError> {
    if !(MIN_WIDTH_PX..=MAX_WIDTH_PX).contains(&params.width_px) {
        return Err(DrawError::Width {
            width: params.width_px,
        });
    }
    // a floor disk that does not exist is an error whatever is drawn
    if let Site::Index(_) = params.site {
        sites(pile, params.site).map_err(DrawError::Site)?;
    }
    let frictional = params.stiffness.frictional(pile.law.friction);
    let net = ContactNetwork::from_pile(pile, params.stiffness.rattler_rule(pile.law.friction))?;
    let title = kinds::title(pile, &net, &params.label);
    let mut warnings = Vec::new();
    let mut site = None;
    let (panel, legend, description) = match params.what {
        What::Forces => kinds::forces_panel(pile, &net, title),
        What::Zeta => {
            if !kinds::has_friction(pile) {
                return Err(DrawError::Frictionless);
            }
            kinds::zeta_panel(pile, &net, title)
        }
        What::Rattlers => kinds::rattlers_panel(pile, &net, title),
        What::Clusters => {
            let cp = CountParams {
                tangential: if frictional {
                    Tangential::On
                } else {
                    Tangential::Off
                },
                numeric: NumericPolicy::Never,
                ..CountParams::default()
            };
            let report = count(pile, &cp).map_err(DrawError::Count)?;
            let r = &report.rigidity;
            warnings.extend(r.generic_warning());
            warnings.extend(r.clusters_warning());
            kinds::clusters_panel(pile, &net, &report, title)
        }
        What::Response => {
            let centre = center_site(pile);
            let k = match params.site {
                Site::Center => push_site_in(pile, &net).unwrap_or(centre),
                s => one_site(pile, s)?,
            };
            if params.site == Site::Center && k != centre {
                warnings.push(format!(
                    "the centre floor disk {centre} touches no mobile disk (or only rattlers); \
                     pushing the nearest one that touches a disk carrying load, {k} (as the \
                     study report's Fig. 5 does); name another with --site"
                ));
            }
            site = Some(k);
            let rp = ResponseParams {
                stiffness: params.stiffness,
                site: Site::Index(k),
                ..Default::default()
            };
            let r = push_floor_disk(pile, &rp).map_err(DrawError::Response)?;
            let d: Vec<[Real; 2]> = r.d[0].iter().map(|v| [v[0], v[1]]).collect();
            let dg = &r.diagnostics;
            if r.d_y[0] == 0.0 {
                warnings.push(format!(
                    "floor disk {k} touches no mobile disk (or only rattlers), so its push moves \
                     nothing: no arrows; try another --site"
                ));
            }
            if dg.pivots.n_negative > 0 {
                warnings.push(format!(
                    "the stiffness matrix is indefinite ({} negative pivot(s)): the pile is \
                     unstable under its prestress, so the arrows are not a static response \
                     (compare with --prestress off)",
                    dg.pivots.n_negative
                ));
            }
            let description = format!(
                "response to a unit push of floor disk {k} (x = {}): D_y = {:.4}; tangential {}, \
                 prestress {}",
                pile.floor[k as usize].x,
                r.d_y[0],
                if dg.frictional { "on" } else { "off" },
                if dg.prestress { "on" } else { "off" },
            );
            let panel =
                kinds::response_panel(pile, k, &d, params.scale, vec![title, description.clone()]);
            (
                panel,
                kinds::response_legend(&d, params.scale, Some(k)),
                description,
            )
        }
        What::Mode => {
            let k = params.mode;
            if k > MAX_MODE {
                return Err(DrawError::ModeTooHigh { mode: k });
            }
            one_site(pile, params.site)?;
            let mp = ModesParams {
                count: k + 1,
                stiffness: params.stiffness,
                site: params.site,
                ..Default::default()
            };
            let m = soft_modes(pile, &mp).map_err(DrawError::Modes)?;
            let Some(mode) = m.modes.get(k) else {
                return Err(DrawError::NoSuchMode {
                    mode: k,
                    available: m.n_dof,
                });
            };
            let push = match (mode.push_overlap, &m.push) {
                (Some(o), Ok(p)) => format!(", carries {o:.3e} of the push at site {}", p.site),
                _ => String::new(),
            };
            let description = format!(
                "soft mode {k} of K v = omega^2 M v: omega^2 = {:.4e} ({}), participation {:.3}, \
                 shares x {:.2}, y {:.2}, theta {:.2}{push}",
                mode.eigenvalue,
                mode.kind.as_str(),
                mode.participation,
                mode.share[0],
                mode.share[1],
                mode.share[2],
            );
            warnings.extend(m.indefinite_warning());
            let (panel, legend) = kinds::mode_panel(pile, mode, vec![title, description.clone()]);
            if panel.arrows.is_empty() {
                warnings.push(format!(
                    "mode {k} moves no disk's centre (it only rotates them): no arrows"
                ));
            }
            (panel, legend, description)
        }
    };
    if net.contacts.is_empty() && matches!(params.what, What::Forces | What::Zeta) {
        warnings.push("the pile has no contacts: no segments".into());
    }
    let summary = Summary {
        what: params.what,
        description,
        disks: pile.mobile.len(),
        segments: panel.segments.len(),
        segment_copies: panel.segment_copies(),
        arrows: panel.arrows.len(),
        hatched: (
            panel.mobile.iter().filter(|d| d.hatch).count(),
            panel.disk_copies().1,
        ),
        site,
        warnings,
    };
    let picture = Picture {
        width_px: params.width_px,
        panels: vec![panel],
        legend,
    };
    Ok(Drawing { picture, summary })
}

/// A picture written by [`draw_to_file`].
#[derive(Clone, Debug)]
pub struct Drawn {
    /// The file.
    pub path: PathBuf,
    /// Its format.
    pub format: PictureFormat,
    /// Its size (px).
    pub size: (u32, u32),
    /// What it shows.
    pub summary: Summary,
}

impl Drawn {
    /// The lines `isopile draw` prints for the picture of the pile file
    /// `pile`: where it went, its size, what it shows and how much was
    /// drawn.
    pub fn write_summary(&self, w: &mut impl std::io::Write, pile: &Path) -> std::io::Result<()> {
        let s = &self.summary;
        writeln!(
            w,
            "picture     {} ({}, {} x {} px)",
            self.path.display(),
            self.format.as_str(),
            self.size.0,
            self.size.1
        )?;
        writeln!(w, "pile        {}", pile.display())?;
        writeln!(w, "what        {}", s.description)?;
        writeln!(
            w,
            "drawn       {} disks, {} contact segments (+{} copies across the periodic boundary), \
             {} arrows, {} hatched disks",
            s.disks, s.segments, s.segment_copies, s.arrows, s.hatched.0
        )
    }
}

/// Check that `path` can take a picture: a `.png` or `.svg` name in a
/// directory that exists, or standard output (`-`), which takes a PNG.
/// Returns the format.
pub fn check_output(path: &Path) -> Result<PictureFormat, DrawError> {
    if crate::report::names_stdout(path) {
        return Ok(PictureFormat::Png);
    }
    if path.is_dir() {
        return Err(DrawError::IsDirectory(path.to_path_buf()));
    }
    let format = PictureFormat::from_path(path).ok_or_else(|| DrawError::Format {
        path: path.to_path_buf(),
        ext: path
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default(),
    })?;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(DrawError::Directory {
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
        });
    }
    Ok(format)
}

/// Check the size of a picture before it is drawn.
pub fn check_size(picture: &Picture, format: PictureFormat) -> Result<(u32, u32), DrawError> {
    let (w, h) = picture.size();
    let png = format == PictureFormat::Png;
    if h > MAX_HEIGHT_PX || (png && w as u64 * h as u64 > MAX_PNG_PIXELS) {
        return Err(DrawError::TooLarge {
            width: w,
            height: h as u64,
            png,
        });
    }
    Ok((w, h))
}

/// [`draw`] `pile` and write the picture to `path` (PNG or SVG by its
/// extension), atomically: the output is checked first (format, directory,
/// size), then drawn, then renamed into place.
pub fn draw_to_file(pile: &Pile, params: &DrawParams, path: &Path) -> Result<Drawn, DrawError> {
    let format = check_output(path)?;
    if !(MIN_WIDTH_PX..=MAX_WIDTH_PX).contains(&params.width_px) {
        return Err(DrawError::Width {
            width: params.width_px,
        });
    }
    let drawing = draw(pile, params)?;
    let size = check_size(&drawing.picture, format)?;
    write_figure(&drawing.picture, path, format).map_err(|e| DrawError::Picture {
        path: path.to_path_buf(),
        source: Box::new(e),
    })?;
    Ok(Drawn {
        path: path.to_path_buf(),
        format,
        size,
        summary: drawing.summary,
    })
}
