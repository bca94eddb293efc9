//! Small file utilities: atomic writes, so that nothing is lost when a run
//! is interrupted.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// directory is written, flushed to disk and renamed over `path`. A reader
/// sees either the old or the new contents, never a partial file.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let p = dir.path().join("state.json");
/// waymaker::io::write_atomic(&p, b"{}").unwrap();
/// assert_eq!(std::fs::read(&p).unwrap(), b"{}");
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = temporary_sibling(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// A sibling path `.<name>.tmp` next to `path`.
pub fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Where [`replace_dir`] keeps the previous copy of `dir`: `<dir>.old`,
/// the suffix appended so that `a.b` and `a.c` keep apart.
fn old_copy(dir: &Path) -> PathBuf {
    let mut name = dir.as_os_str().to_owned();
    name.push(".old");
    PathBuf::from(name)
}

/// Replaces the directory `dir` by a fully written `staged` directory:
/// `dir` is moved aside, `staged` renamed into place, and the old copy
/// removed. If the process dies in between, [`recover_dir`] finds the
/// intact old copy.
pub fn replace_dir(staged: &Path, dir: &Path) -> Result<()> {
    let old = old_copy(dir);
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| Error::io(&old, e))?;
    }
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(|e| Error::io(dir, e))?;
    }
    std::fs::rename(staged, dir).map_err(|e| Error::io(dir, e))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| Error::io(&old, e))?;
    }
    Ok(())
}

/// The directory written by [`replace_dir`]: `dir` itself, or the old copy
/// left behind by an interrupted replacement.
pub fn recover_dir(dir: &Path) -> Option<PathBuf> {
    if dir.is_dir() {
        Some(dir.to_path_buf())
    } else {
        let old = old_copy(dir);
        old.is_dir().then_some(old)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replacing_a_dotted_directory_leaves_its_namesakes_alone() {
        let root = tempfile::tempdir().unwrap();
        let (dir, sibling) = (root.path().join("run.v1"), root.path().join("run.v2"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("f"), "old").unwrap();
        std::fs::create_dir(&sibling).unwrap();
        std::fs::write(sibling.join("f"), "sibling").unwrap();
        let staged = root.path().join("staged");
        std::fs::create_dir(&staged).unwrap();
        std::fs::write(staged.join("f"), "new").unwrap();
        replace_dir(&staged, &dir).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("f")).unwrap(), "new");
        assert_eq!(
            std::fs::read_to_string(sibling.join("f")).unwrap(),
            "sibling"
        );
        assert!(!old_copy(&dir).exists() && !staged.exists());
        assert_eq!(old_copy(&dir), root.path().join("run.v1.old"));
    }
}
