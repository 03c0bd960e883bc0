//! `isopile settle`: make a pile from a scene.

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use isopile::dem::Progress;
use isopile::form::settle;
use isopile::pile::{Dynamics, Finish, Friction, Init, Integration, Recipe, read_scene};
use isopile::report::{settle_preflight, settle_progress, settle_summary, write_settled};

use super::util::stdout;

/// Settle a pile: a scene file (TOML) and/or flags; flags override the file.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene file (TOML, keys as the flags: n, width, k_n, friction, ...).
    scene: Option<PathBuf>,
    /// Number of mobile disks N [default: 400].
    #[arg(long)]
    n: Option<usize>,
    /// Strip width L in sigma0, also the number of floor disks [default: 20].
    #[arg(long)]
    width: Option<u32>,
    /// Normal stiffness k_n in m0 g/sigma0 [default: 1e4].
    #[arg(long)]
    kn: Option<f64>,
    /// Friction: none, or infinite (tangential spring, no slip) [default: none].
    #[arg(long, value_enum)]
    friction: Option<Friction>,
    /// Equation of motion [default: newtonian].
    #[arg(long, value_enum)]
    dynamics: Option<Dynamics>,
    /// Initial configuration [default: random].
    #[arg(long, value_enum)]
    init: Option<Init>,
    /// Random seed [default: 1].
    #[arg(long)]
    seed: Option<u64>,
    /// Stop when every disk's kinetic energy stays below this, m0 g sigma0 [default: 1e-15].
    #[arg(long)]
    stop_ke: Option<f64>,
    /// Time step in sqrt(sigma0/g) [default: 0.05 sqrt(0.81/k_n) Newtonian, 0.08 gamma/k_n viscous].
    #[arg(long)]
    dt: Option<f64>,
    /// Give up with an error (and no pile file) after this simulated time [default: 5000].
    #[arg(long)]
    max_time: Option<f64>,
    /// How settling ends: the quasi-static finish (`newton`) or the DEM
    /// alone (`none`) [default: newton].
    #[arg(long, value_enum)]
    finish: Option<Finish>,
    /// Kinetic energy (m0 g sigma0) below which the finish is tried [default: 1e-9].
    #[arg(long)]
    finish_from: Option<f64>,
    /// Viscous scenes: implicit (backward Euler, adaptive step) or explicit
    /// steps [default: auto = implicit when frictionless with k_n >= 1e4,
    /// else explicit]. Newtonian scenes use velocity Verlet.
    #[arg(long, value_enum)]
    integrator: Option<Integration>,
    /// Local position error allowed per implicit step, sigma0, in [1e-8, 0.1]
    /// [default: 3e-4].
    #[arg(long)]
    implicit_tol: Option<f64>,
    /// Output pile file.
    #[arg(short = 'o', long, default_value = "pile.json")]
    output: PathBuf,
    /// Also write disks.csv and contacts.csv into this directory.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

impl Args {
    fn scene(&self) -> Result<Recipe> {
        let mut scene = match &self.scene {
            Some(path) => read_scene(path)?,
            None => Recipe::default(),
        };
        if let Some(v) = self.n {
            scene.n = v;
        }
        if let Some(v) = self.width {
            scene.width = v;
        }
        if let Some(v) = self.kn {
            scene.k_n = v;
        }
        if let Some(v) = self.friction {
            scene.friction = v;
        }
        if let Some(v) = self.dynamics {
            scene.dynamics = v;
        }
        if let Some(v) = self.init {
            scene.init = v;
        }
        if let Some(v) = self.seed {
            scene.seed = v;
        }
        if let Some(v) = self.stop_ke {
            scene.stop_ke = v;
        }
        if self.dt.is_some() {
            scene.dt = self.dt;
        }
        if let Some(v) = self.max_time {
            scene.max_time = v;
        }
        if let Some(v) = self.finish {
            scene.finish = v;
        }
        if self.finish_from.is_some() {
            scene.finish_from = self.finish_from;
        }
        if self.implicit_tol.is_some() {
            scene.implicit_tol = self.implicit_tol;
        }
        if let Some(v) = self.integrator {
            scene.integrator = v;
        }
        if self.implicit_tol.is_some()
            && !scene
                .integrator
                .is_implicit(scene.dynamics, scene.friction, scene.k_n)
        {
            say!(
                "note: --implicit-tol is not used: this scene takes explicit steps (implicit \
                 steps are for viscous scenes, `--integrator implicit`, or `auto` when \
                 frictionless with k_n >= 1e4)"
            );
        }
        if self.finish_from.is_some() && scene.finish == Finish::None {
            say!(
                "note: --finish-from is not used: with --finish none the DEM alone settles the \
                 pile, to --stop-ke"
            );
        }
        match &self.scene {
            Some(path) => scene
                .validate()
                .with_context(|| format!("scene file {} with flags", path.display()))?,
            None => scene.validate()?,
        }
        Ok(scene)
    }
}

pub fn run(args: Args) -> Result<()> {
    let scene = args.scene()?;
    settle_preflight(&args.output, args.csv.as_deref())?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr_with_hz(5));
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
                .expect("valid template"),
        );
        b.enable_steady_tick(Duration::from_millis(200));
        b
    };
    let n = scene.n as f64;
    let start = Instant::now();
    let mut callback = |p: &Progress| {
        let rate = p.steps as f64 * n / start.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(settle_progress(p, rate));
    };
    let (what, law, params) = scene.resolve()?;
    let settled = settle(&what, &law, &params, &mut callback);
    bar.finish_and_clear();
    let settled =
        settled.with_context(|| format!("settling {} (seed {})", scene.procedure(), scene.seed))?;
    let wall = start.elapsed().as_secs_f64();
    let pile = &settled.pile;
    write_settled(&args.output, args.csv.as_deref(), pile)?;
    let mut out = stdout();
    settle_summary(&mut out, &args.output, pile, wall)?;
    out.flush()?;
    Ok(())
}
