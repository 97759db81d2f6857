//! Outputs that appear complete or not at all.
//!
//! A single file is written to a temporary sibling, flushed to disk (`fsync`) and renamed over
//! its final name ([`write_file_with`]). A run's set of outputs ([`OutputSet`]) is first written in
//! full into a staging directory inside `--out`; only when every file is on disk are they
//! renamed into place, followed by `outputs.sha256` (the `sha256sum -c` listing of the set).
//! A run that fails while writing (a full disk, a signal) removes its staging directory and
//! leaves whatever `--out` held before untouched. Renames within one file system do not need
//! free space, so once staging has succeeded the commit does not fail for lack of disk.

use sha2::Digest;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A write that failed, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot write: {source}", path.display())]
pub struct WriteError {
    /// The file (or directory) that could not be written.
    pub path: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

fn err(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |source| WriteError { path: path.to_path_buf(), source }
}

/// Writes `bytes` to `path` and flushes them to disk (no rename).
fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_unsynced(path, &[bytes])?;
    sync_file(path)
}

/// Writes `bytes` to `path`, leaving them to the page cache.
fn write_unsynced(path: &Path, parts: &[impl AsRef<[u8]>]) -> Result<(), WriteError> {
    let mut f = std::fs::File::create(path).map_err(err(path))?;
    parts.iter().try_for_each(|p| f.write_all(p.as_ref())).map_err(err(path))
}

/// Flushes a written file's data to disk.
fn sync_file(path: &Path) -> Result<(), WriteError> {
    std::fs::File::options().write(true).open(path).and_then(|f| f.sync_all()).map_err(err(path))
}

/// Flushes a directory's entries (renames into it) to disk; best effort where unsupported.
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Writes a file atomically: `fill` writes the contents into a temporary sibling, which is
/// flushed to disk (fsync) and renamed over `path`.
pub fn write_file_with(path: &Path, fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>) -> Result<(), WriteError> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        fill(&mut f)?;
        f.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(WriteError { path: path.to_path_buf(), source: e });
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        WriteError { path: path.to_path_buf(), source: e }
    })?;
    if let Some(dir) = path.parent() {
        sync_dir(dir);
    }
    Ok(())
}

/// SHA-256 of `bytes`, lower-case hex (the form `sha256sum` prints).
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&sha2::Sha256::digest(bytes))
}

/// Lower-case hex of a digest.
fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The name of the checksum listing a committed [`OutputSet`] leaves in its directory.
pub const LISTING: &str = "outputs.sha256";

/// A set of output files staged together and committed all at once.
pub struct OutputSet {
    out: PathBuf,
    staging: PathBuf,
    files: Vec<(PathBuf, String)>,
    committed: bool,
}

impl OutputSet {
    /// Starts a set of outputs for directory `out` (created if needed).
    pub fn new(out: &Path) -> Result<OutputSet, WriteError> {
        std::fs::create_dir_all(out).map_err(err(out))?;
        let staging = out.join(format!(".airship-staging-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&staging);
        std::fs::create_dir_all(&staging).map_err(err(&staging))?;
        Ok(OutputSet { out: out.to_path_buf(), staging, files: Vec::new(), committed: false })
    }

    /// Stages `rel` (a path relative to `out`, e.g. `stats.csv` or `hua/stats.csv`); it is
    /// flushed to disk with the others at [`OutputSet::commit`], before anything is moved.
    pub fn add(&mut self, rel: &str, bytes: &[u8]) -> Result<(), WriteError> {
        self.add_pieces(rel, &[bytes])
    }

    /// [`OutputSet::add`] for a file given in pieces (written, and hashed, one after the other).
    pub fn add_pieces(&mut self, rel: &str, parts: &[impl AsRef<[u8]>]) -> Result<(), WriteError> {
        let staged = self.staging.join(rel);
        if let Some(dir) = staged.parent() {
            std::fs::create_dir_all(dir).map_err(err(dir))?;
        }
        write_unsynced(&staged, parts).map_err(|e| WriteError { path: self.out.join(rel), source: e.source })?;
        let mut hash = sha2::Sha256::new();
        parts.iter().for_each(|p| hash.update(p.as_ref()));
        self.files.push((PathBuf::from(rel), hex(&hash.finalize())));
        Ok(())
    }

    /// Moves every staged file into place, then writes the checksum listing.
    pub fn commit(mut self) -> Result<(), WriteError> {
        let mut listing = String::new();
        for (rel, digest) in &self.files {
            listing.push_str(&format!("{digest}  {}\n", rel.display()));
        }
        let staged_listing = self.staging.join(LISTING);
        write_synced(&staged_listing, listing.as_bytes())?;
        // every staged file on disk before the first rename (a full disk or an I/O error shows
        // here, while the previous outputs are still whole)
        // side by side: the file system can then commit them in one journal transaction
        std::thread::scope(|scope| {
            let pending: Vec<_> = self
                .files
                .iter()
                .map(|(rel, _)| {
                    let (staged, out) = (self.staging.join(rel), self.out.join(rel));
                    scope.spawn(move || sync_file(&staged).map_err(|e| WriteError { path: out, source: e.source }))
                })
                .collect();
            pending.into_iter().try_for_each(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(WriteError { path: self.out.clone(), source: std::io::Error::other("fsync thread panicked") }))
            })
        })?;
        // the old listing goes first: a crash during the renames leaves no listing that vouches
        // for a mixture
        let _ = std::fs::remove_file(self.out.join(LISTING));
        for (rel, _) in &self.files {
            let to = self.out.join(rel);
            if let Some(dir) = to.parent() {
                std::fs::create_dir_all(dir).map_err(err(dir))?;
            }
            std::fs::rename(self.staging.join(rel), &to).map_err(err(&to))?;
        }
        let to = self.out.join(LISTING);
        std::fs::rename(&staged_listing, &to).map_err(err(&to))?;
        sync_dir(&self.out);
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.staging);
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file added in pieces is the pieces one after the other, and its listed checksum is the
    /// SHA-256 of that whole text (the digest of "abc" is the standard's test vector, FIPS 180-2).
    #[test]
    fn a_file_added_in_pieces_is_written_and_listed_whole() {
        let dir = std::env::temp_dir().join(format!("airship-pieces-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut set = OutputSet::new(&dir).unwrap();
        set.add_pieces("t.csv", &["a", "", "bc"]).unwrap();
        set.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("t.csv")).unwrap(), "abc");
        let listing = std::fs::read_to_string(dir.join(LISTING)).unwrap();
        assert_eq!(listing, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad  t.csv\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
