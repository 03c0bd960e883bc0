//! Test harness: a fresh directory per test and a runner for the binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A fresh, empty directory under the system temp dir, removed on drop.
pub struct Dir {
    pub path: PathBuf,
}

impl Dir {
    pub fn new(name: &str) -> Dir {
        let k = COUNTER.fetch_add(1, Ordering::SeqCst);
        let path =
            std::env::temp_dir().join(format!("isopile-test-{}-{name}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap();
        Dir { path }
    }

    pub fn join(&self, p: &str) -> PathBuf {
        self.path.join(p)
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Run `isopile ARGS...` in this directory.
    pub fn run(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_isopile"))
            .args(args)
            .current_dir(&self.path)
            .output()
            .unwrap()
    }

    /// Names of the files in the directory.
    pub fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.path)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert a failed run: exit code 1, a message on stderr containing every
/// `needle`, no panic.
#[track_caller]
pub fn assert_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "expected exit 1, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

/// Path of a bundled data file.
#[allow(dead_code)]
pub fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(p)
}

/// Small settled piles, made once per test binary (shared by the respond
/// and draw tests): (frictionless,
/// frictional), N = 60, L = 8, k_n = 1e3.
pub fn settled() -> &'static (isopile::pile::Pile, isopile::pile::Pile) {
    static PILES: std::sync::OnceLock<(isopile::pile::Pile, isopile::pile::Pile)> =
        std::sync::OnceLock::new();
    PILES.get_or_init(|| {
        let make = |friction| {
            let scene = isopile::pile::Recipe {
                n: 60,
                width: 8,
                k_n: 1e3,
                friction,
                seed: 2,
                ..isopile::pile::Recipe::default()
            };
            crate::util::dem_settle(&scene).expect("settles").pile
        };
        (
            make(isopile::pile::Friction::Frictionless),
            make(isopile::pile::Friction::Frictional),
        )
    })
}

/// Resolve `recipe` and settle it by the DEM alone ([`isopile::dem::settle`]).
#[allow(dead_code)]
pub fn dem_settle(
    recipe: &isopile::pile::Recipe,
) -> Result<isopile::dem::Settled, isopile::dem::SettleError> {
    let (scene, law, params) = recipe.resolve()?;
    isopile::dem::settle(&scene, &law, &params, &mut |_| {})
}

/// Resolve `recipe` and settle it with the finish it asks for
/// ([`isopile::form::settle`]).
#[allow(dead_code)]
pub fn form_settle(
    recipe: &isopile::pile::Recipe,
) -> Result<isopile::dem::Settled, isopile::dem::SettleError> {
    let (scene, law, params) = recipe.resolve()?;
    isopile::form::settle(&scene, &law, &params, &mut |_| {})
}

/// The origin of a pile built by hand in a test: settled from `recipe`,
/// with an empty run record of time step `dt`.
#[allow(dead_code)]
pub fn hand_origin(recipe: &isopile::pile::Recipe, dt: f64) -> isopile::pile::Origin {
    isopile::pile::Origin::Settled {
        scene: recipe.scene(),
        settle: recipe.settle_params(),
        run: isopile::pile::RunInfo {
            steps: 0,
            time: 0.0,
            dt,
            max_kinetic_energy: 0.0,
            stop_rule: "built by hand".into(),
            finish: None,
        },
    }
}
