//! Checksums of a checkpoint directory, so that a damaged checkpoint is
//! refused instead of loaded.
//!
//! `DIR/manifest.json` lists every regular file under `DIR` (recursively,
//! relative paths with `/`, sorted, the manifest itself excluded) with its
//! length in bytes and its SHA-256 digest:
//!
//! ```json
//! {
//!   "format_version": 1,
//!   "files": [
//!     { "path": "agent/random_agent.json", "bytes": 193, "sha256": "5f2c…" },
//!     { "path": "state.json", "bytes": 402, "sha256": "a01b…" }
//!   ]
//! }
//! ```
//!
//! [`write_manifest`] writes it last, when the checkpoint is complete;
//! [`verify_manifest`] recomputes it and names the first file that differs.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use waymaker::{Error, Result};

/// File name of the manifest inside a checkpoint directory.
pub const MANIFEST_FILE: &str = "manifest.json";
const FORMAT_VERSION: u32 = 1;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format_version: u32,
    files: Vec<Entry>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    /// Relative to the checkpoint directory, components joined by `/`.
    path: String,
    /// Length in bytes.
    bytes: u64,
    /// Lower-case hex SHA-256 digest.
    sha256: String,
}

fn ckpt_err(path: impl Into<PathBuf>, message: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.into(),
        message: message.into(),
    }
}

/// Replaces the checkpoint-like directory `dir`: `fill` writes the files
/// into a fresh `staged` directory, which gets its manifest and is then
/// moved over `dir` ([`replace_dir`](waymaker::io::replace_dir)), so that a
/// reader sees the old directory or the new one, never a partial one.
pub(crate) fn replace_with_manifest(
    staged: &Path,
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    if staged.exists() {
        std::fs::remove_dir_all(staged).map_err(|e| Error::io(staged, e))?;
    }
    std::fs::create_dir_all(staged).map_err(|e| Error::io(staged, e))?;
    fill(staged)?;
    write_manifest(staged)?;
    waymaker::io::replace_dir(staged, dir)
}

/// Writes `dir/manifest.json` (atomically) listing every regular file under
/// `dir` with its length and SHA-256 digest. Call it when the checkpoint is
/// complete: files added or changed afterwards fail [`verify_manifest`].
///
/// Fails when `dir` cannot be read, or holds something other than regular
/// files and directories (a symbolic link, a socket), or a file name that is
/// not UTF-8.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// std::fs::write(dir.path().join("state.json"), b"{}").unwrap();
/// waymaker_experiment::write_manifest(dir.path()).unwrap();
/// waymaker_experiment::verify_manifest(dir.path()).unwrap();
/// std::fs::write(dir.path().join("state.json"), b"{ }").unwrap();
/// let err = waymaker_experiment::verify_manifest(dir.path()).unwrap_err();
/// assert!(err.to_string().contains("state.json"));
/// ```
pub fn write_manifest(dir: &Path) -> Result<()> {
    let mut files = Vec::new();
    for rel in list_files(dir)? {
        let (bytes, sha256) = hash_file(&dir.join(&rel))?;
        files.push(Entry {
            path: rel,
            bytes,
            sha256,
        });
    }
    let manifest = Manifest {
        format_version: FORMAT_VERSION,
        files,
    };
    let text = serde_json::to_vec_pretty(&manifest)
        .map_err(|e| Error::InvalidInput(format!("checkpoint manifest: {e}")))?;
    waymaker::io::write_atomic(&dir.join(MANIFEST_FILE), &text)
}

/// Checks `dir` against its `manifest.json`: every listed file is present
/// with the listed length and SHA-256 digest, and no other file is there.
///
/// Returns [`Error::Checkpoint`] naming the first file that is missing,
/// extra, of the wrong length or with the wrong digest, and what was
/// expected; or naming `manifest.json` when it is missing (the checkpoint
/// predates checksums, or is damaged) or unparsable.
pub fn verify_manifest(dir: &Path) -> Result<()> {
    let manifest_path = dir.join(MANIFEST_FILE);
    let text = match std::fs::read(&manifest_path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ckpt_err(
                manifest_path,
                "missing: the checkpoint has no checksums, so it cannot be verified \
                 (it predates checkpoint manifests, or it is damaged); \
                 expected a manifest.json listing every checkpoint file",
            ));
        }
        Err(e) => return Err(Error::io(manifest_path, e)),
    };
    let manifest: Manifest = serde_json::from_slice(&text).map_err(|e| {
        ckpt_err(
            &manifest_path,
            format!("not a checkpoint manifest ({e}); the checkpoint is damaged"),
        )
    })?;
    if manifest.format_version != FORMAT_VERSION {
        return Err(ckpt_err(
            &manifest_path,
            format!(
                "format_version {}, expected {FORMAT_VERSION}; the checkpoint was written \
                 by another version of waymaker or is damaged",
                manifest.format_version
            ),
        ));
    }
    let mut expected: BTreeMap<&str, &Entry> = BTreeMap::new();
    for entry in &manifest.files {
        check_entry(&manifest_path, entry)?;
        if expected.insert(entry.path.as_str(), entry).is_some() {
            return Err(ckpt_err(
                &manifest_path,
                format!(
                    "lists {} twice; expected each file once (the manifest is damaged)",
                    entry.path
                ),
            ));
        }
    }
    let actual = list_files(dir)?;
    for (rel, entry) in &expected {
        if actual.binary_search_by(|a| a.as_str().cmp(rel)).is_err() {
            return Err(ckpt_err(
                dir.join(rel),
                format!(
                    "missing; the manifest expects a file of {} bytes with SHA-256 {}",
                    entry.bytes, entry.sha256
                ),
            ));
        }
    }
    if let Some(extra) = actual.iter().find(|a| !expected.contains_key(a.as_str())) {
        return Err(ckpt_err(
            dir.join(extra),
            "not listed in the checkpoint's manifest.json; expected only the files \
             written with the checkpoint",
        ));
    }
    for (rel, entry) in &expected {
        let path = dir.join(rel);
        let len = std::fs::metadata(&path)
            .map_err(|e| Error::io(&path, e))?
            .len();
        if len != entry.bytes {
            return Err(ckpt_err(
                path,
                format!(
                    "{len} bytes, expected {} (the file was truncated or changed)",
                    entry.bytes
                ),
            ));
        }
    }
    for (rel, entry) in &expected {
        let path = dir.join(rel);
        let (bytes, sha256) = hash_file(&path)?;
        if bytes != entry.bytes {
            return Err(ckpt_err(
                path,
                format!(
                    "{bytes} bytes, expected {} (the file changed while it was read)",
                    entry.bytes
                ),
            ));
        }
        if sha256 != entry.sha256 {
            return Err(ckpt_err(
                path,
                format!(
                    "SHA-256 {sha256}, expected {} (the file's contents were changed)",
                    entry.sha256
                ),
            ));
        }
    }
    Ok(())
}

/// Rejects entries that could not have been written by [`write_manifest`].
fn check_entry(manifest_path: &Path, entry: &Entry) -> Result<()> {
    let safe = !entry.path.is_empty()
        && entry.path != MANIFEST_FILE
        && !entry.path.starts_with('/')
        && !entry.path.contains('\\')
        && entry
            .path
            .split('/')
            .all(|c| !c.is_empty() && c != "." && c != "..");
    if !safe {
        return Err(ckpt_err(
            manifest_path,
            format!(
                "lists the path {:?}; expected a relative path inside the checkpoint \
                 (the manifest is damaged)",
                entry.path
            ),
        ));
    }
    let hex = entry.sha256.len() == 64
        && entry
            .sha256
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
    if !hex {
        return Err(ckpt_err(
            manifest_path,
            format!(
                "{}: sha256 {:?}, expected 64 lower-case hex digits (the manifest is damaged)",
                entry.path, entry.sha256
            ),
        ));
    }
    Ok(())
}

/// Relative paths (with `/`) of the regular files under `dir`, sorted, the
/// top-level manifest excluded.
fn list_files(dir: &Path) -> Result<Vec<String>> {
    let meta = std::fs::metadata(dir).map_err(|e| Error::io(dir, e))?;
    if !meta.is_dir() {
        return Err(ckpt_err(dir, "expected a checkpoint directory"));
    }
    let mut out = Vec::new();
    let mut pending: Vec<(PathBuf, String)> = vec![(dir.to_path_buf(), String::new())];
    while let Some((abs, rel)) = pending.pop() {
        let entries = std::fs::read_dir(&abs).map_err(|e| Error::io(&abs, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&abs, e))?;
            let path = entry.path();
            let Some(name) = entry.file_name().to_str().map(str::to_string) else {
                return Err(ckpt_err(
                    path,
                    "file name is not UTF-8; expected only files written by waymaker",
                ));
            };
            let child = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            let kind = entry.file_type().map_err(|e| Error::io(&path, e))?;
            if kind.is_dir() {
                pending.push((path, child));
            } else if kind.is_file() {
                if child != MANIFEST_FILE {
                    out.push(child);
                }
            } else {
                return Err(ckpt_err(
                    path,
                    "not a regular file or directory (a symbolic link?); expected only \
                     files written by waymaker",
                ));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// The length and lower-case hex SHA-256 digest of the file at `path`.
fn hash_file(path: &Path) -> Result<(u64, String)> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut len = 0u64;
    loop {
        let n = match file.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io(path, e)),
        };
        hasher.update(&buf[..n]);
        len += n as u64;
    }
    let mut hex = String::with_capacity(64);
    for b in hasher.finalize().iter() {
        let _ = write!(hex, "{b:02x}");
    }
    Ok((len, hex))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A checkpoint-like directory with a manifest.
    fn checkpoint() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("agent/nested")).unwrap();
        std::fs::write(dir.path().join("state.json"), br#"{"seed": 3}"#).unwrap();
        std::fs::write(dir.path().join("agent/weights.bin"), [7u8; 5000]).unwrap();
        std::fs::write(dir.path().join("agent/nested/empty"), b"").unwrap();
        write_manifest(dir.path()).unwrap();
        dir
    }

    fn message(err: Error) -> (PathBuf, String) {
        match err {
            Error::Checkpoint { path, message } => (path, message),
            other => panic!("expected a checkpoint error, got {other}"),
        }
    }

    #[test]
    fn an_intact_directory_verifies() {
        let dir = checkpoint();
        verify_manifest(dir.path()).unwrap();
    }

    #[test]
    fn the_manifest_lists_every_file_sorted_with_slashes() {
        let dir = checkpoint();
        let text = std::fs::read(dir.path().join(MANIFEST_FILE)).unwrap();
        let manifest: Manifest = serde_json::from_slice(&text).unwrap();
        let paths: Vec<&str> = manifest.files.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(
            paths,
            ["agent/nested/empty", "agent/weights.bin", "state.json"]
        );
        assert_eq!(manifest.files[1].bytes, 5000);
        // SHA-256 of the empty string.
        assert_eq!(
            manifest.files[0].sha256,
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn writing_twice_gives_the_same_manifest() {
        let dir = checkpoint();
        let first = std::fs::read(dir.path().join(MANIFEST_FILE)).unwrap();
        write_manifest(dir.path()).unwrap();
        assert_eq!(
            std::fs::read(dir.path().join(MANIFEST_FILE)).unwrap(),
            first
        );
        verify_manifest(dir.path()).unwrap();
    }

    #[test]
    fn one_flipped_byte_names_the_file_and_the_expected_digest() {
        let dir = checkpoint();
        let p = dir.path().join("agent/weights.bin");
        let mut bytes = std::fs::read(&p).unwrap();
        bytes[1234] ^= 0x01;
        std::fs::write(&p, &bytes).unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("SHA-256") && msg.contains("expected"), "{msg}");
    }

    #[test]
    fn a_truncated_file_names_the_file_and_the_expected_length() {
        let dir = checkpoint();
        let p = dir.path().join("agent/weights.bin");
        std::fs::write(&p, [7u8; 4999]).unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("4999 bytes, expected 5000"), "{msg}");
    }

    #[test]
    fn a_deleted_file_is_reported_missing() {
        let dir = checkpoint();
        let p = dir.path().join("state.json");
        std::fs::remove_file(&p).unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("missing") && msg.contains("11 bytes"), "{msg}");
    }

    #[test]
    fn an_extra_file_is_reported() {
        let dir = checkpoint();
        let p = dir.path().join("agent/nested/stray.tmp");
        std::fs::write(&p, b"x").unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("not listed"), "{msg}");
    }

    #[test]
    fn a_missing_manifest_says_the_checkpoint_predates_checksums() {
        let dir = checkpoint();
        let p = dir.path().join(MANIFEST_FILE);
        std::fs::remove_file(&p).unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("predates") && msg.contains("damaged"), "{msg}");
    }

    #[test]
    fn a_damaged_manifest_is_refused() {
        let dir = checkpoint();
        let p = dir.path().join(MANIFEST_FILE);
        let mut bytes = std::fs::read(&p).unwrap();
        let cut = bytes.len() / 2;
        bytes.truncate(cut);
        std::fs::write(&p, &bytes).unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("damaged"), "{msg}");
    }

    #[test]
    fn a_flipped_byte_in_the_manifest_never_passes() {
        let dir = checkpoint();
        let p = dir.path().join(MANIFEST_FILE);
        let original = std::fs::read(&p).unwrap();
        for i in 0..original.len() {
            let mut bytes = original.clone();
            bytes[i] ^= 0x20;
            std::fs::write(&p, &bytes).unwrap();
            let ok = verify_manifest(dir.path()).is_ok();
            // Flipping the case of a JSON key or of whitespace may still
            // parse; it must then describe the same files, or fail.
            if ok {
                let m: Manifest = serde_json::from_slice(&bytes).unwrap();
                let o: Manifest = serde_json::from_slice(&original).unwrap();
                assert_eq!(m.files, o.files, "byte {i}");
            }
        }
    }

    #[test]
    fn unsafe_paths_in_the_manifest_are_refused() {
        let dir = checkpoint();
        let p = dir.path().join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&p)
            .unwrap()
            .replace("\"state.json\"", "\"../state.json\"");
        std::fs::write(&p, text).unwrap();
        let (path, msg) = message(verify_manifest(dir.path()).unwrap_err());
        assert_eq!(path, p);
        assert!(msg.contains("../state.json"), "{msg}");
    }

    #[test]
    fn a_missing_directory_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        assert!(verify_manifest(&dir.path().join("nope")).is_err());
        assert!(write_manifest(&dir.path().join("nope")).is_err());
    }
}
