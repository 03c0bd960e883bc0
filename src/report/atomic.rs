//! Atomic file writes: a temporary file beside the target, then a rename.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Write a file atomically: into a temporary file beside it, then rename,
/// so a failure never leaves a half-written output.
pub fn write_atomic(path: &Path, body: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    write_atomic_path(path, "", |tmp| {
        let f = File::create(tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut w = BufWriter::new(f);
        body(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        Ok(())
    })
}

/// [`write_atomic`] for writers that want a path (e.g. an image encoder
/// that picks its format from the extension): `body` writes the file at
/// the temporary path it is given, `.<name>.tmp-<pid><suffix>` beside
/// `path`, which is then renamed to `path` (or removed on failure).
pub fn write_atomic_path(
    path: &Path,
    suffix: &str,
    body: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .with_context(|| format!("output path {} has no file name", path.display()))?;
    let tmp: PathBuf = dir.join(format!(
        ".{}.tmp-{}{suffix}",
        name.to_string_lossy(),
        std::process::id()
    ));
    match body(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display())),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e).with_context(|| format!("writing {}", path.display()))
        }
    }
}
