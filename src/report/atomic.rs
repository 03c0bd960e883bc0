//! Safe output files: a temporary file beside the target, then a rename, so
//! a failure never leaves a half-written output; several files as one set
//! that lands whole or not at all ([`OutputSet`]).
//!
//! What a target path may be:
//! - a regular file, or a path not there yet: written to
//!   `.<name>.tmp-<pid>-<k>` in the same directory, then renamed over it;
//! - a symbolic link: followed, so the file it points to is replaced and the
//!   link stays a link;
//! - a character device (`/dev/null`, `/dev/stdout`) or a FIFO with a
//!   reader: written directly (there is nothing to rename over, and a
//!   device must never be turned into a regular file); a FIFO without a
//!   reader is an error, not a hang;
//! - a directory, a socket or a block device: refused.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};

/// Write a file atomically: into a temporary file beside it, then rename,
/// so a failure never leaves a half-written output (see the module doc for
/// links, devices and FIFOs).
pub fn write_atomic(path: &Path, body: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let mut set = OutputSet::new();
    set.file(path, body)?;
    set.commit()?;
    Ok(())
}

/// [`write_atomic`] for writers that want a path (e.g. an image encoder
/// that picks its format from the extension): `body` writes the file at
/// the temporary path it is given, which ends in `suffix`.
pub fn write_atomic_path(
    path: &Path,
    suffix: &str,
    body: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let mut set = OutputSet::new();
    set.file_path(path, suffix, body)?;
    set.commit()?;
    Ok(())
}

/// Where an output lands.
#[derive(Clone, Debug)]
enum Target {
    /// A regular file or a new path (symbolic links resolved): temporary
    /// file beside it, then a rename.
    Regular(PathBuf),
    /// A character device or a FIFO: written directly at commit.
    Special(PathBuf),
}

/// Resolve `path` to what it names, following symbolic links (at most 40,
/// as the kernel does).
fn resolve(path: &Path) -> Result<Target> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Target::Regular(p)),
            Err(e) => {
                return Err(e).with_context(|| format!("output {}", path.display()));
            }
        };
        let ft = meta.file_type();
        if ft.is_symlink() {
            let to = std::fs::read_link(&p)
                .with_context(|| format!("reading the link {}", p.display()))?;
            p = if to.is_absolute() {
                to
            } else {
                p.parent().unwrap_or(Path::new(".")).join(to)
            };
            continue;
        }
        if ft.is_file() {
            return Ok(Target::Regular(p));
        }
        if ft.is_dir() {
            bail!("output {} is a directory; give a file name", path.display());
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if ft.is_socket() {
                bail!(
                    "output {} is a socket; isopile cannot write to it",
                    path.display()
                );
            }
            if ft.is_block_device() {
                bail!(
                    "output {} is a block device; isopile refuses to write to it",
                    path.display()
                );
            }
        }
        return Ok(Target::Special(p));
    }
    bail!(
        "output {}: too many levels of symbolic links",
        path.display()
    )
}

/// Open a device or FIFO for writing without blocking on a FIFO that has
/// no reader.
fn open_special(p: &Path) -> Result<File> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        let f = OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(p)
            .map_err(|e| {
                if e.raw_os_error() == Some(libc::ENXIO) {
                    anyhow::anyhow!("no process is reading the FIFO {}", p.display())
                } else {
                    anyhow::Error::new(e).context(format!("opening {}", p.display()))
                }
            })?;
        // Back to blocking writes now that the reader is known to exist.
        use std::os::fd::AsRawFd;
        let fd = f.as_raw_fd();
        // SAFETY: `fd` is the open descriptor owned by `f`; F_GETFL/F_SETFL
        // only read and set its status flags.
        unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            if flags >= 0 {
                libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK);
            }
        }
        Ok(f)
    }
    #[cfg(not(unix))]
    {
        OpenOptions::new()
            .write(true)
            .open(p)
            .with_context(|| format!("opening {}", p.display()))
    }
}

static COUNTER: AtomicUsize = AtomicUsize::new(0);

fn temp_name(dir: &Path, name: &str, what: &str, suffix: &str) -> PathBuf {
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.{what}-{}-{k}{suffix}", std::process::id()))
}

struct Staged {
    /// The path the caller named (for messages).
    named: PathBuf,
    target: Target,
    /// The written content, not yet in place.
    tmp: PathBuf,
}

/// Several output files that land together or not at all.
///
/// Each [`OutputSet::file`] writes its content to a temporary file at
/// once (so a full disk or a bad body fails before anything is replaced);
/// [`OutputSet::commit`] then moves every file into place, putting back
/// the files it replaced if a rename fails. A set dropped without a commit
/// removes its temporary files and the directories it created.
#[derive(Default)]
pub struct OutputSet {
    staged: Vec<Staged>,
    created_dirs: Vec<PathBuf>,
    committed: bool,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Create `dir` (and its missing parents) for the outputs; the ones this
    /// call creates are removed again if the set does not commit.
    pub fn dir(&mut self, dir: &Path) -> Result<()> {
        let mut missing = Vec::new();
        let mut d = dir.to_path_buf();
        while !d.as_os_str().is_empty() && !d.exists() {
            missing.push(d.clone());
            match d.parent() {
                Some(p) => d = p.to_path_buf(),
                None => break,
            }
        }
        if dir.exists() && !dir.is_dir() {
            bail!(
                "output directory {} is a file, not a directory",
                dir.display()
            );
        }
        for m in missing.iter().rev() {
            std::fs::create_dir(m)
                .with_context(|| format!("creating output directory {}", m.display()))?;
            self.created_dirs.push(m.clone());
        }
        Ok(())
    }

    /// Stage `path` with the content `body` writes.
    pub fn file(
        &mut self,
        path: &Path,
        body: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        self.file_path(path, "", |tmp| {
            let f = File::create(tmp).with_context(|| format!("creating {}", tmp.display()))?;
            let mut w = BufWriter::new(f);
            body(&mut w)?;
            w.flush()?;
            w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
            Ok(())
        })
    }

    /// Stage `path` with a body that writes the file at the path it is
    /// given (a temporary path ending in `suffix`).
    pub fn file_path(
        &mut self,
        path: &Path,
        suffix: &str,
        body: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<()> {
        let target = resolve(path)?;
        let name = path
            .file_name()
            .with_context(|| format!("output path {} has no file name", path.display()))?
            .to_string_lossy()
            .into_owned();
        let tmp = match &target {
            Target::Regular(p) => {
                let dir = p
                    .parent()
                    .filter(|d| !d.as_os_str().is_empty())
                    .unwrap_or(Path::new("."));
                temp_name(dir, &name, "tmp", suffix)
            }
            Target::Special(_) => temp_name(&std::env::temp_dir(), &name, "tmp", suffix),
        };
        match body(&tmp) {
            Ok(()) => {
                self.staged.push(Staged {
                    named: path.to_path_buf(),
                    target,
                    tmp,
                });
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e).with_context(|| format!("writing {}", path.display()))
            }
        }
    }

    /// Move every staged file into place. On failure nothing of the set is
    /// left: replaced files are restored, new ones and temporary files
    /// removed, created directories removed.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        let mut result = Ok(());
        for s in &self.staged {
            let Target::Regular(target) = &s.target else {
                continue;
            };
            let backup = if target.exists() {
                let dir = target.parent().unwrap_or(Path::new("."));
                let name = target.file_name().unwrap_or_default().to_string_lossy();
                let b = temp_name(dir, &name, "bak", "");
                if let Err(e) = std::fs::rename(target, &b) {
                    result =
                        Err(anyhow::Error::new(e)
                            .context(format!("replacing {}", s.named.display())));
                    break;
                }
                Some(b)
            } else {
                None
            };
            if let Err(e) = std::fs::rename(&s.tmp, target) {
                if let Some(b) = &backup {
                    let _ = std::fs::rename(b, target);
                }
                result = Err(anyhow::Error::new(e).context(format!(
                    "renaming {} to {}",
                    s.tmp.display(),
                    s.named.display()
                )));
                break;
            }
            done.push((target.clone(), backup));
        }
        if let Err(e) = result {
            for (target, backup) in done.into_iter().rev() {
                match backup {
                    Some(b) => {
                        let _ = std::fs::rename(&b, &target);
                    }
                    None => {
                        let _ = std::fs::remove_file(&target);
                    }
                }
            }
            return Err(e); // Drop removes the temporaries and directories
        }
        for (_, backup) in &done {
            if let Some(b) = backup {
                let _ = std::fs::remove_file(b);
            }
        }
        // Devices and FIFOs last: they cannot be rolled back.
        for s in &self.staged {
            if let Target::Special(p) = &s.target {
                let copied = (|| -> Result<()> {
                    let mut src = File::open(&s.tmp)?;
                    let mut dst = open_special(p)?;
                    std::io::copy(&mut src, &mut dst)?;
                    dst.flush()?;
                    Ok(())
                })();
                copied.with_context(|| format!("writing {}", s.named.display()))?;
            }
        }
        self.committed = true;
        let named = self.staged.iter().map(|s| s.named.clone()).collect();
        for s in &self.staged {
            if matches!(s.target, Target::Special(_)) {
                let _ = std::fs::remove_file(&s.tmp);
            }
        }
        Ok(named)
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for s in &self.staged {
            let _ = std::fs::remove_file(&s.tmp);
        }
        for d in self.created_dirs.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("isopile-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn listing(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failing_set_leaves_the_old_files_and_nothing_else() {
        let d = tmpdir("fail");
        std::fs::write(d.join("a.txt"), "old a").unwrap();
        let mut set = OutputSet::new();
        set.dir(&d.join("sub/deeper")).unwrap();
        set.file(&d.join("a.txt"), |w| Ok(w.write_all(b"new a")?))
            .unwrap();
        let e = set.file(&d.join("sub/deeper/b.txt"), |_| bail!("disk full"));
        assert!(e.is_err());
        drop(set);
        assert_eq!(listing(&d), vec!["a.txt"]);
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "old a");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_link_is_written_through_and_stays_a_link() {
        let d = tmpdir("link");
        std::fs::write(d.join("real.json"), "old").unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("real.json", d.join("link.json")).unwrap();
            write_atomic(&d.join("link.json"), |w| Ok(w.write_all(b"new")?)).unwrap();
            let m = std::fs::symlink_metadata(d.join("link.json")).unwrap();
            assert!(m.file_type().is_symlink());
            assert_eq!(std::fs::read_to_string(d.join("real.json")).unwrap(), "new");
            assert_eq!(listing(&d), vec!["link.json", "real.json"]);
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_device_stays_a_device() {
        write_atomic(Path::new("/dev/null"), |w| Ok(w.write_all(b"x")?)).unwrap();
        let m = std::fs::metadata("/dev/null").unwrap();
        assert!(!m.is_file());
        if Path::new("/dev/full").exists() {
            let e = write_atomic(Path::new("/dev/full"), |w| Ok(w.write_all(b"x")?));
            assert!(e.is_err());
            assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
        }
    }

    #[test]
    fn a_directory_is_refused() {
        let d = tmpdir("dir");
        let e = write_atomic(&d, |w| Ok(w.write_all(b"x")?)).unwrap_err();
        assert!(format!("{e:#}").contains("is a directory"), "{e:#}");
        assert!(d.is_dir());
        let _ = std::fs::remove_dir_all(&d);
    }
}
