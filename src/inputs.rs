//! The files this process has read, so that no output replaces one of
//! them: `isopile settle scene.toml -o scene.toml` or `import data.csv -o
//! data.csv` would otherwise turn the user's input into the pile it made.
//!
//! Every reader of a user's file calls [`note`]; the atomic writer
//! (`report::atomic`) asks [`is_input`] before it replaces a regular file.
//! Files are identified by device and inode (Unix), so a second name of
//! the same file (a hard link, `./a` against `a`, a symbolic link) is the
//! same input; elsewhere by their canonical path.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// How a file is identified.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Id {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg_attr(unix, allow(dead_code))]
    Path(PathBuf),
}

/// The inputs noted so far, with the path each was read as.
static INPUTS: Mutex<Vec<(Id, PathBuf)>> = Mutex::new(Vec::new());

fn id_of(path: &Path) -> Option<Id> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(path).ok()?;
        m.is_file().then(|| Id::Inode(m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let m = std::fs::metadata(path).ok()?;
        if !m.is_file() {
            return None;
        }
        std::fs::canonicalize(path).ok().map(Id::Path)
    }
}

/// Note that this process reads the regular file at `path` (devices,
/// FIFOs and missing paths are not noted: nothing replaces them).
pub fn note(path: &Path) {
    if let Some(id) = id_of(path) {
        let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
        if !inputs.iter().any(|(i, _)| *i == id) {
            inputs.push((id, path.to_path_buf()));
        }
    }
}

/// The path an input was read as, if `path` names a file this process
/// has read (by [`note`]).
pub fn is_input(path: &Path) -> Option<PathBuf> {
    let id = id_of(path)?;
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    // an input since deleted may have left its inode to a new file: an
    // input is one only while its own name still leads to it
    inputs
        .iter()
        .find(|(i, p)| *i == id && id_of(p).as_ref() == Some(i))
        .map(|(_, p)| p.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_noted_file_is_an_input_under_any_of_its_names() {
        let dir = std::env::temp_dir().join(format!("isopile-inputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = dir.join("a.txt");
        let b = dir.join("b.txt");
        std::fs::write(&a, "a").unwrap();
        std::fs::write(&b, "b").unwrap();
        assert_eq!(is_input(&a), None);
        note(&a);
        assert_eq!(is_input(&a), Some(a.clone()));
        assert_eq!(is_input(&dir.join(".").join("a.txt")), Some(a.clone()));
        assert_eq!(is_input(&b), None, "another file is not an input");
        assert_eq!(is_input(&dir.join("missing")), None);
        #[cfg(unix)]
        {
            let l = dir.join("l.txt");
            std::os::unix::fs::symlink(&a, &l).unwrap();
            assert_eq!(is_input(&l), Some(a.clone()), "a link to an input");
            let h = dir.join("h.txt");
            std::fs::hard_link(&a, &h).unwrap();
            assert_eq!(is_input(&h), Some(a.clone()), "a hard link to an input");
            std::fs::remove_file(&l).unwrap();
            std::fs::remove_file(&h).unwrap();
        }
        std::fs::remove_file(&a).unwrap();
        let c = dir.join("c.txt");
        std::fs::write(&c, "c").unwrap();
        assert_eq!(
            is_input(&c),
            None,
            "a new file is no input, whatever inode it got"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
