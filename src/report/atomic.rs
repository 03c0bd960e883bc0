//! Safe output files: a temporary file beside the target, then a rename, so
//! a failure never leaves a half-written output; several files as one set
//! that lands whole or not at all ([`OutputSet`]).
//!
//! What a target path may be:
//! - a regular file, or a path not there yet (in a directory that exists):
//!   written to `.<name>.tmp-<pid>-<k>` in the same directory, then renamed
//!   over it, keeping the old file's permissions (a hard link to the old
//!   file keeps the old content, as with any atomic replace);
//! - a symbolic link: followed, so the file it points to is replaced and the
//!   link stays a link;
//! - `-` (standard output, as for most Unix tools), `/dev/stdout`,
//!   `/dev/stderr` (and `/dev/fd/1`, `/proc/self/fd/1`, ...):
//!   the process's own stream, whatever it is (a pipe, a file opened for
//!   appending);
//! - a character device (`/dev/null`) or a FIFO with a reader: written
//!   directly (there is nothing to rename over, and a device must never be
//!   turned into a regular file); a FIFO without a reader is an error, not
//!   a hang;
//! - a directory, a socket or a block device: refused.
//!
//! An interrupted run (SIGINT, SIGTERM, SIGHUP) removes the temporary files
//! and new directories of the sets in flight before it ends.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::error::{IoAt, WriteError};

type Result<T, E = WriteError> = std::result::Result<T, E>;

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

/// Set once an output of this process names standard output (`-o -`).
static STDOUT_IS_OUTPUT: AtomicBool = AtomicBool::new(false);

/// Whether an output file of this process is its standard output (`-o -`,
/// `-o /dev/stdout`): a command's printed report then belongs on standard
/// error, so the output stays what a pipe expects.
pub fn stdout_is_output() -> bool {
    STDOUT_IS_OUTPUT.load(Ordering::Relaxed)
}

/// Where an output lands.
#[derive(Clone, Debug, PartialEq)]
enum Target {
    /// A regular file or a new path (symbolic links resolved): temporary
    /// file beside it, then a rename.
    Regular(PathBuf),
    /// A character device or a FIFO: written directly at commit.
    Special(PathBuf),
    /// The process's standard output (1) or error (2).
    Stream(i32),
}

/// Remove from `dir` the temporary files (`.<name>.tmp-<pid>-<k>`) of
/// writes whose process no longer runs: what a SIGKILL (which no handler
/// sees) leaves behind. Only where `/proc` tells which processes run
/// (Linux); elsewhere nothing is removed. Returns the files removed.
pub fn remove_stale_temps(dir: &Path) -> usize {
    let proc_ = Path::new("/proc");
    if !proc_.join("self").exists() {
        return 0;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let own = std::process::id();
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(at) = name.rfind(".tmp-").filter(|_| name.starts_with('.')) else {
            continue;
        };
        let pid: String = name[at + 5..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        let dead = pid != own && !proc_.join(pid.to_string()).exists();
        if dead
            && e.file_type().is_ok_and(|t| t.is_file())
            && std::fs::remove_file(e.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

/// Whether `p` names the process's standard output (`-`,
/// `/dev/stdout`, ...), which [`write_atomic`] writes directly.
pub fn names_stdout(p: &Path) -> bool {
    stream_of(p) == Some(1)
}

/// The stream a path names, if it is one of the process's own.
fn stream_of(p: &Path) -> Option<i32> {
    match p.to_str()? {
        "-" | "/dev/stdout" | "/dev/fd/1" | "/proc/self/fd/1" => Some(1),
        "/dev/stderr" | "/dev/fd/2" | "/proc/self/fd/2" => Some(2),
        _ => None,
    }
}

/// Check now, before the work that makes it, that `path` can be written
/// as an output: what [`write_atomic`] refuses (a directory, a missing
/// directory, a socket, a file this process has read) is refused here.
pub fn check_output_path(path: &Path) -> Result<()> {
    if let Target::Regular(p) = resolve(path)? {
        // a directory that cannot take the temporary file (permissions, a
        // read-only file system, a name too long) fails now, not after the
        // work: a probe is created and removed
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| WriteError::NoFileName(path.to_path_buf()))?;
        let probe = temp_name(dir, &name, "probe", "");
        OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&probe)
            .map_err(|e| WriteError::path("creating a file beside", path, e))?;
        let _ = std::fs::remove_file(&probe);
    }
    Ok(())
}

/// Resolve `path` to what it names, following symbolic links (at most 40,
/// as the kernel does).
fn resolve(path: &Path) -> Result<Target> {
    // `out/` names a directory, existing or not: never a file `out`
    if path.as_os_str().to_string_lossy().ends_with('/') {
        return Err(WriteError::IsDirectory(path.to_path_buf()));
    }
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        if let Some(fd) = stream_of(&p) {
            if fd == 1 {
                STDOUT_IS_OUTPUT.store(true, Ordering::Relaxed);
            }
            return Ok(Target::Stream(fd));
        }
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let dir = p
                    .parent()
                    .filter(|d| !d.as_os_str().is_empty())
                    .unwrap_or(Path::new("."));
                if !dir.is_dir() {
                    return Err(WriteError::NoDirectory {
                        path: path.to_path_buf(),
                        dir: dir.to_path_buf(),
                    });
                }
                return Ok(Target::Regular(normalized(&p)));
            }
            Err(e) => {
                return Err(WriteError::path("output", path, e));
            }
        };
        let ft = meta.file_type();
        if ft.is_symlink() {
            let to = std::fs::read_link(&p).io_at("reading the link", &p)?;
            p = if to.is_absolute() {
                to
            } else {
                p.parent().unwrap_or(Path::new(".")).join(to)
            };
            continue;
        }
        if ft.is_file() {
            if let Some(input) = crate::inputs::is_input(&p) {
                return Err(WriteError::IsInput {
                    path: path.to_path_buf(),
                    input,
                });
            }
            return Ok(Target::Regular(normalized(&p)));
        }
        if ft.is_dir() {
            return Err(WriteError::IsDirectory(path.to_path_buf()));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if ft.is_socket() {
                return Err(WriteError::Socket(path.to_path_buf()));
            }
            if ft.is_block_device() {
                return Err(WriteError::BlockDevice(path.to_path_buf()));
            }
        }
        return Ok(Target::Special(p));
    }
    Err(WriteError::LinkLoop(path.to_path_buf()))
}

/// A regular target as one path per file: its directory canonical, so two
/// spellings of one file (`a.txt`, `./a.txt`) compare equal.
fn normalized(p: &Path) -> PathBuf {
    let dir = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    match (dir.canonicalize(), p.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => p.to_path_buf(),
    }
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
                    WriteError::NoReader(p.to_path_buf())
                } else {
                    WriteError::path("opening", p, e)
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
        OpenOptions::new().write(true).open(p).io_at("opening", p)
    }
}

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// Bytes in one path component on the common file systems (ext4, xfs,
/// btrfs, tmpfs): `NAME_MAX`.
const NAME_MAX: usize = 255;

/// `.<name>.<what>-<pid>-<k><suffix>` in `dir`, unique in this process;
/// `name` is shortened (at a character boundary) when the whole would not
/// fit in [`NAME_MAX`] bytes, so a target whose own name fits always gets
/// a temporary file.
fn temp_name(dir: &Path, name: &str, what: &str, suffix: &str) -> PathBuf {
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tail = format!(".{what}-{}-{k}{suffix}", std::process::id());
    let mut cut = name.len().min(NAME_MAX.saturating_sub(1 + tail.len()));
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    dir.join(format!(".{}{tail}", &name[..cut]))
}

/// The content of a staged output.
enum Content {
    /// In a temporary file (removed or renamed at the end).
    File(PathBuf),
    /// In memory, for a device, FIFO or stream.
    Bytes(Vec<u8>),
}

struct Staged {
    /// The path the caller named (for messages).
    named: PathBuf,
    target: Target,
    content: Content,
}

/// Several output files that land together or not at all.
///
/// Each [`OutputSet::file`] writes its content at once, to a temporary
/// file (or, for a device or stream, to memory), so a full disk or a bad
/// body fails before anything is replaced; [`OutputSet::commit`] then
/// writes the devices and streams and moves every file into place, putting
/// back the files it replaced if a rename fails. A set dropped without a
/// commit removes its temporary files and the directories it created. The
/// same file may not be staged twice.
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
        if dir.as_os_str() == "-" {
            return Err(WriteError::StdoutDirectory);
        }
        if dir.exists() && !dir.is_dir() {
            return Err(WriteError::DirIsFile(dir.to_path_buf()));
        }
        let mut missing = Vec::new();
        let mut d = dir.to_path_buf();
        while !d.as_os_str().is_empty() && !d.exists() {
            // a link to nothing: `exists` follows it, `create_dir` does not
            if let Ok(to) = std::fs::read_link(&d) {
                return Err(WriteError::path(
                    "creating output directory",
                    &d,
                    std::io::Error::other(format!(
                        "it is a symbolic link to {}, which does not exist",
                        to.display()
                    )),
                ));
            }
            missing.push(d.clone());
            match d.parent() {
                Some(p) => d = p.to_path_buf(),
                None => break,
            }
        }
        for m in missing.iter().rev() {
            std::fs::create_dir(m).io_at("creating output directory", m)?;
            cleanup::register(m, true);
            self.created_dirs.push(m.clone());
        }
        Ok(())
    }

    fn check_new(&self, path: &Path, target: &Target) -> Result<()> {
        if let Some(s) = self.staged.iter().find(|s| &s.target == target) {
            return Err(WriteError::Twice {
                path: path.to_path_buf(),
                also: s.named.clone(),
            });
        }
        Ok(())
    }

    /// Stage `path` with the content `body` writes.
    pub fn file(
        &mut self,
        path: &Path,
        body: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        let target = resolve(path)?;
        self.check_new(path, &target)?;
        if !matches!(target, Target::Regular(_)) {
            let mut bytes = Vec::new();
            body(&mut bytes).map_err(|e| e.writing(path))?;
            self.staged.push(Staged {
                named: path.to_path_buf(),
                target,
                content: Content::Bytes(bytes),
            });
            return Ok(());
        }
        self.stage_file(path, target, "", |tmp| {
            let f = File::create(tmp).io_at("creating", tmp)?;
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
        self.check_new(path, &target)?;
        self.stage_file(path, target, suffix, body)
    }

    fn stage_file(
        &mut self,
        path: &Path,
        target: Target,
        suffix: &str,
        body: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<()> {
        let name = path
            .file_name()
            .ok_or_else(|| WriteError::NoFileName(path.to_path_buf()))?
            .to_string_lossy()
            .into_owned();
        let dir = match &target {
            Target::Regular(p) => p
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."))
                .to_path_buf(),
            // an encoder that wants a path, for a device: stage beside us
            _ => {
                let t = std::env::temp_dir();
                if t.is_dir() { t } else { PathBuf::from(".") }
            }
        };
        let tmp = temp_name(&dir, &name, "tmp", suffix);
        cleanup::register(&tmp, false);
        match body(&tmp) {
            Ok(()) => {
                self.staged.push(Staged {
                    named: path.to_path_buf(),
                    target,
                    content: Content::File(tmp),
                });
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                cleanup::unregister(&tmp);
                Err(e.writing(path))
            }
        }
    }

    /// Write every staged output. Devices, FIFOs and streams first (they
    /// cannot be rolled back, and a full device must stop the set before a
    /// file is replaced); then the renames, and on a failure nothing of the
    /// set is left: replaced files are restored, new ones and temporary
    /// files removed, created directories removed.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        for s in &self.staged {
            if matches!(s.target, Target::Regular(_)) {
                continue;
            }
            let written = (|| -> Result<()> {
                let bytes = match &s.content {
                    Content::Bytes(b) => b.clone(),
                    Content::File(p) => std::fs::read(p)?,
                };
                match &s.target {
                    Target::Stream(1) => {
                        let mut o = std::io::stdout().lock();
                        o.write_all(&bytes)?;
                        o.flush()?;
                    }
                    Target::Stream(_) => {
                        let mut o = std::io::stderr().lock();
                        o.write_all(&bytes)?;
                        o.flush()?;
                    }
                    Target::Special(p) => {
                        let mut dst = open_special(p)?;
                        dst.write_all(&bytes)?;
                        dst.flush()?;
                    }
                    Target::Regular(_) => {}
                }
                Ok(())
            })();
            written.map_err(|e| e.writing(&s.named))?;
        }
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        let mut result = Ok(());
        // NOTE: a rename replaces its target atomically, so every target
        // exists, old or new, at every moment. A set of several files keeps
        // a second name (a hard link) of each old file until all are in
        // place, to put them back if a later rename fails; one file needs
        // none. Signals wait until the set is in place or rolled back.
        let regular = self
            .staged
            .iter()
            .filter(|s| matches!(s.target, Target::Regular(_)))
            .count();
        let _hold = cleanup::Hold::new();
        for s in &self.staged {
            let (Target::Regular(target), Content::File(tmp)) = (&s.target, &s.content) else {
                continue;
            };
            let backup = match std::fs::metadata(target) {
                Ok(old) => {
                    // keep the old file's permissions
                    let _ = std::fs::set_permissions(tmp, old.permissions());
                    if regular > 1 {
                        let dir = target.parent().unwrap_or(Path::new("."));
                        let name = target.file_name().unwrap_or_default().to_string_lossy();
                        let b = temp_name(dir, &name, "bak", "");
                        let kept = std::fs::hard_link(target, &b)
                            .or_else(|_| std::fs::copy(target, &b).map(|_| ()));
                        if let Err(e) = kept {
                            let _ = std::fs::remove_file(&b);
                            result = Err(WriteError::path("keeping the old", &s.named, e));
                            break;
                        }
                        Some(b)
                    } else {
                        None
                    }
                }
                Err(_) => None,
            };
            if let Err(e) = std::fs::rename(tmp, target) {
                if let Some(b) = &backup {
                    let _ = std::fs::rename(b, target);
                }
                result = Err(WriteError::Rename {
                    from: tmp.clone(),
                    to: s.named.clone(),
                    source: e,
                });
                break;
            }
            cleanup::unregister(tmp);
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
        self.committed = true;
        for s in &self.staged {
            if let (Target::Special(_) | Target::Stream(_), Content::File(p)) =
                (&s.target, &s.content)
            {
                let _ = std::fs::remove_file(p);
                cleanup::unregister(p);
            }
        }
        for d in &self.created_dirs {
            cleanup::unregister(d);
        }
        Ok(self.staged.iter().map(|s| s.named.clone()).collect())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for s in &self.staged {
            if let Content::File(p) = &s.content {
                let _ = std::fs::remove_file(p);
                cleanup::unregister(p);
            }
        }
        for d in self.created_dirs.iter().rev() {
            let _ = std::fs::remove_dir(d);
            cleanup::unregister(d);
        }
    }
}

/// Removal of in-flight temporary files and new directories when the
/// process is interrupted. A fixed table of paths that a signal handler can
/// walk without locks or allocation (`unlink` and `rmdir` are
/// async-signal-safe).
mod cleanup {
    use std::path::Path;

    #[cfg(unix)]
    mod imp {
        use std::ffi::CString;
        use std::os::unix::ffi::OsStrExt;
        use std::path::Path;
        use std::sync::Once;
        use std::sync::atomic::{AtomicBool, AtomicI32, AtomicPtr, Ordering};

        const SLOTS: usize = 256;
        static PATHS: [AtomicPtr<libc::c_char>; SLOTS] =
            [const { AtomicPtr::new(std::ptr::null_mut()) }; SLOTS];
        static IS_DIR: [AtomicBool; SLOTS] = [const { AtomicBool::new(false) }; SLOTS];
        static INSTALL: Once = Once::new();

        extern "C" fn on_signal(sig: libc::c_int) {
            if HOLDING.load(Ordering::Acquire) {
                PENDING.store(sig, Ordering::Release);
                return;
            }
            // files first, then directories (deepest were registered last)
            for pass in [false, true] {
                for k in (0..SLOTS).rev() {
                    let p = PATHS[k].load(Ordering::Acquire);
                    if !p.is_null() && IS_DIR[k].load(Ordering::Acquire) == pass {
                        // SAFETY: `p` points to a live NUL-terminated path
                        // registered below and never freed while stored.
                        unsafe {
                            if pass {
                                libc::rmdir(p);
                            } else {
                                libc::unlink(p);
                            }
                        }
                    }
                }
            }
            // SAFETY: restoring the default action and re-raising the
            // signal ends the process as it would have ended.
            unsafe {
                libc::signal(sig, libc::SIG_DFL);
                libc::raise(sig);
            }
        }

        /// Set while a set of outputs is renamed into place: a signal then
        /// waits ([`PENDING`]) until the set is whole.
        static HOLDING: AtomicBool = AtomicBool::new(false);
        static PENDING: AtomicI32 = AtomicI32::new(0);

        /// Hold signals until [`release`]; returns whether this call took
        /// the hold (a nested hold leaves it to the outer one).
        pub fn hold() -> bool {
            !HOLDING.swap(true, Ordering::AcqRel)
        }

        /// End the hold, and act on a signal that came during it.
        pub fn release() {
            HOLDING.store(false, Ordering::Release);
            let sig = PENDING.swap(0, Ordering::AcqRel);
            if sig != 0 {
                on_signal(sig);
            }
        }

        pub fn register(p: &Path, dir: bool) {
            INSTALL.call_once(|| {
                for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                    // SAFETY: installing a handler that only calls
                    // async-signal-safe functions.
                    unsafe {
                        libc::signal(sig, on_signal as *const () as libc::sighandler_t);
                    }
                }
            });
            let Ok(c) = CString::new(p.as_os_str().as_bytes()) else {
                return;
            };
            let raw = c.into_raw();
            for k in 0..SLOTS {
                if PATHS[k]
                    .compare_exchange(
                        std::ptr::null_mut(),
                        raw,
                        Ordering::AcqRel,
                        Ordering::Acquire,
                    )
                    .is_ok()
                {
                    IS_DIR[k].store(dir, Ordering::Release);
                    return;
                }
            }
            // table full: this path is not cleaned up on a signal
            // SAFETY: `raw` came from CString::into_raw and was not stored.
            drop(unsafe { CString::from_raw(raw) });
        }

        pub fn unregister(p: &Path) {
            let bytes = p.as_os_str().as_bytes();
            for slot in &PATHS {
                let cur = slot.load(Ordering::Acquire);
                if cur.is_null() {
                    continue;
                }
                // SAFETY: a stored pointer is a live CString.
                let same = unsafe { std::ffi::CStr::from_ptr(cur) }.to_bytes() == bytes;
                if same
                    && slot
                        .compare_exchange(
                            cur,
                            std::ptr::null_mut(),
                            Ordering::AcqRel,
                            Ordering::Acquire,
                        )
                        .is_ok()
                {
                    // SAFETY: taken out of the table, so no one else frees it
                    // (a handler running now may still read it: we leak
                    // rather than free while signals could be in flight).
                    let _ = cur;
                    return;
                }
            }
        }
    }

    /// Signals (SIGINT, SIGTERM, SIGHUP) wait while a `Hold` lives, and
    /// take effect when it drops: a set of outputs is renamed into place
    /// whole.
    pub struct Hold {
        #[cfg(unix)]
        took: bool,
    }

    impl Hold {
        pub fn new() -> Self {
            Hold {
                #[cfg(unix)]
                took: imp::hold(),
            }
        }
    }

    impl Drop for Hold {
        fn drop(&mut self) {
            #[cfg(unix)]
            if self.took {
                imp::release();
            }
        }
    }

    #[cfg(unix)]
    pub fn register(p: &Path, dir: bool) {
        imp::register(p, dir)
    }

    #[cfg(unix)]
    pub fn unregister(p: &Path) {
        imp::unregister(p)
    }

    #[cfg(not(unix))]
    pub fn register(_: &Path, _: bool) {}

    #[cfg(not(unix))]
    pub fn unregister(_: &Path) {}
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

    /// A SIGKILLed write leaves `.<name>.tmp-<pid>-<k>`: removed once its
    /// process is gone; a live process's (this one's), a backup and the
    /// files themselves are kept.
    #[test]
    fn stale_temporary_files_of_dead_processes_are_removed() {
        if !Path::new("/proc/self").exists() {
            return;
        }
        let d = tmpdir("stale");
        let dead = (1_000_000..4_194_304u32)
            .rev()
            .find(|p| !Path::new("/proc").join(p.to_string()).exists())
            .unwrap();
        let own = std::process::id();
        for name in [
            format!(".fig2.png.tmp-{dead}-4"),
            format!(".table1.md.tmp-{dead}-1"),
            format!(".fig2.png.tmp-{own}-7"),
            format!(".fig2.png.bak-{dead}-2"),
            "fig2.png".to_string(),
        ] {
            std::fs::write(d.join(name), b"x").unwrap();
        }
        assert_eq!(remove_stale_temps(&d), 2);
        assert_eq!(
            listing(&d),
            [
                format!(".fig2.png.bak-{dead}-2"),
                format!(".fig2.png.tmp-{own}-7"),
                "fig2.png".to_string()
            ]
        );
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
        let e = set.file(&d.join("sub/deeper/b.txt"), |_| {
            Err(std::io::Error::other("disk full").into())
        });
        assert!(e.is_err());
        drop(set);
        assert_eq!(listing(&d), vec!["a.txt"]);
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "old a");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_name_as_long_as_the_file_system_allows_is_written_and_replaced() {
        let d = tmpdir("long");
        // 255 bytes with a two-byte character at the cut of the temporary
        // name; written twice: once new, once replacing (with a backup)
        let name = format!("{}é{}.json", "a".repeat(200), "b".repeat(48));
        assert_eq!(name.len(), NAME_MAX);
        for body in ["first", "second"] {
            write_atomic(&d.join(&name), |w| Ok(w.write_all(body.as_bytes())?)).unwrap();
            assert_eq!(std::fs::read_to_string(d.join(&name)).unwrap(), body);
            assert_eq!(listing(&d), vec![name.clone()]);
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_file_staged_twice_is_refused() {
        let d = tmpdir("twice");
        let mut set = OutputSet::new();
        set.file(&d.join("a.txt"), |w| Ok(w.write_all(b"1")?))
            .unwrap();
        let e = set
            .file(&d.join("./a.txt"), |w| Ok(w.write_all(b"2")?))
            .unwrap_err();
        assert!(format!("{e:#}").contains("written twice"), "{e:#}");
        drop(set);
        assert!(listing(&d).is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let d = tmpdir("mode");
        let p = d.join("a.txt");
        std::fs::write(&p, "old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&p, |w| Ok(w.write_all(b"new")?)).unwrap();
        let m = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(m, 0o600);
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

    #[cfg(unix)]
    #[test]
    fn a_full_device_in_a_set_stops_it_before_any_file_is_replaced() {
        if !Path::new("/dev/full").exists() {
            return;
        }
        let d = tmpdir("fullset");
        std::fs::write(d.join("a.txt"), "old").unwrap();
        let mut set = OutputSet::new();
        set.file(&d.join("a.txt"), |w| Ok(w.write_all(b"new")?))
            .unwrap();
        set.file(Path::new("/dev/full"), |w| Ok(w.write_all(b"x")?))
            .unwrap();
        assert!(set.commit().is_err());
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "old");
        assert_eq!(listing(&d), vec!["a.txt"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_directory_is_refused() {
        let d = tmpdir("dir");
        let e = write_atomic(&d, |w| Ok(w.write_all(b"x")?)).unwrap_err();
        assert!(format!("{e:#}").contains("is a directory"), "{e:#}");
        assert!(d.is_dir());
        let e = write_atomic(&d.join("missing/x.json"), |w| Ok(w.write_all(b"x")?)).unwrap_err();
        assert!(format!("{e:#}").contains("does not exist"), "{e:#}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
