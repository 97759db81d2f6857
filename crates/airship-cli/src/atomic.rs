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
    stage(path, &[bytes]).map(drop).map_err(err(path))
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

/// An output directory that cannot be used, found before the run spends any time: the user's
/// `--out` is bad input (exit 2), where a write failing later is a run failure (exit 1).
#[derive(Debug, thiserror::Error)]
#[error("--out {0}")]
pub struct OutDirError(pub WriteError);

/// Makes `out` (a run's `--out`) a directory that files can be created in, before the run
/// spends any time: refuses a path that is a file, creates the directory if needed, and
/// creates and removes a probe file in it (a read-only file system shows here).
pub fn ensure_out_dir(out: &Path) -> Result<OutDir, OutDirError> {
    if out.exists() && !out.is_dir() {
        let why = std::io::Error::other("exists and is not a directory (--out names the directory of the outputs)");
        return Err(OutDirError(WriteError { path: out.to_path_buf(), source: why }));
    }
    // the directories this call makes: `out` and each missing parent, deepest first
    let made: Vec<PathBuf> = out.ancestors().take_while(|d| !d.as_os_str().is_empty() && !d.exists()).map(Path::to_path_buf).collect();
    std::fs::create_dir_all(out).map_err(err(out)).map_err(OutDirError)?;
    // from here a directory made for the run goes again if the run writes nothing into it
    let dir = OutDir { made };
    let probe = out.join(format!(".airship-probe-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(err(out)).map_err(OutDirError)?;
    let _ = std::fs::remove_file(&probe);
    Ok(dir)
}

/// The `--out` directory of a run, as [`ensure_out_dir`] left it: the directories it made
/// (`out` and its missing parents) are removed again when this is dropped while they are still
/// empty (a run refused or failed before it wrote anything leaves no directory behind); one
/// that existed stays as it was.
#[must_use = "a directory made for the run is removed again when this is dropped while empty"]
pub struct OutDir {
    /// Deepest first.
    made: Vec<PathBuf>,
}

impl OutDir {
    /// Keeps the directories whatever happens.
    pub fn keep(mut self) {
        self.made.clear();
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        // an empty directory only; the first that is not empty keeps its parents too
        for dir in self.made.drain(..) {
            if std::fs::remove_dir(dir).is_err() {
                break;
            }
        }
    }
}

/// The name of the checksum listing a committed [`OutputSet`] leaves in its directory.
pub const LISTING: &str = "outputs.sha256";

/// Runs `work(payload)` on a new thread named `name`; when the OS refuses the thread, gives
/// `payload` back, so the caller can do the work itself. The payload is handed to the thread
/// after it started (a thread that cannot be spawned would otherwise take it down with it); the
/// handle gives `None` only if the thread got no payload.
pub fn spawn_with<P: Send + 'static, R: Send + 'static>(
    name: &str,
    payload: P,
    work: impl FnOnce(P) -> R + Send + 'static,
) -> Result<std::thread::JoinHandle<Option<R>>, P> {
    let (tx, rx) = std::sync::mpsc::channel::<P>();
    match std::thread::Builder::new().name(name.into()).spawn(move || rx.recv().ok().map(work)) {
        Ok(h) => tx.send(payload).map(|()| h).map_err(|e| e.0),
        Err(_) => Err(payload),
    }
}

/// What staging a file gives: its SHA-256, once it is written and flushed to disk.
type Staging = std::thread::JoinHandle<Option<Result<String, WriteError>>>;

/// A staged file's digest, or the work that will give it.
enum Staged {
    Done(Result<String, WriteError>),
    Pending(Staging),
    /// A [`StreamedFile`] (on whichever thread holds it) sends its digest when finished.
    Streamed(std::sync::mpsc::Receiver<Result<String, WriteError>>),
}

impl Staged {
    fn wait(self, out: &Path) -> Result<String, WriteError> {
        let lost = |why: &str| Err(WriteError { path: out.to_path_buf(), source: std::io::Error::other(why.to_string()) });
        match self {
            Staged::Done(r) => r,
            Staged::Pending(h) => match h.join() {
                Ok(Some(r)) => r,
                Ok(None) => lost("a staging thread got no work"),
                Err(_) => lost("a staging thread panicked"),
            },
            Staged::Streamed(rx) => rx.recv().unwrap_or_else(|_| lost("the file was left unfinished")),
        }
    }
}

/// A file of an [`OutputSet`] written piece by piece while it is made, from any thread (a
/// flight's table as the flight goes on): each piece is written and hashed as it comes, so no
/// copy of the whole is ever held; [`StreamedFile::finish`] flushes it to disk and hands its
/// digest to the set. Dropped unfinished, it fails the set's commit with its name.
pub struct StreamedFile {
    file: HashedFile,
    /// The file's final path, for the error.
    out: PathBuf,
    /// The first write that failed (reported at the end).
    failed: Option<std::io::Error>,
    /// Where the digest goes; `None` once finished.
    done: Option<std::sync::mpsc::Sender<Result<String, WriteError>>>,
}

impl StreamedFile {
    /// Appends `bytes` (after a failed write, or once finished, nothing more is written).
    pub fn write(&mut self, bytes: &[u8]) {
        if self.failed.is_none()
            && self.done.is_some()
            && let Err(e) = self.file.write(bytes)
        {
            self.failed = Some(e);
        }
    }

    /// Flushes the file to disk and gives its digest (or the first failure) to the set; a
    /// second call does nothing.
    pub fn finish(&mut self) {
        let Some(done) = self.done.take() else { return };
        let synced = match self.failed.take() {
            Some(e) => Err(e),
            None => self.file.sync(),
        };
        // the set is gone only if it was dropped uncommitted: nothing to report to
        let _ = done.send(synced.map_err(|source| WriteError { path: self.out.clone(), source }));
    }
}

/// A staging directory is this followed by the process id of the run that made it.
const STAGING_PREFIX: &str = ".airship-staging-";

/// How long a staging directory of a process that no longer runs is kept.
const ABANDONED_AFTER: std::time::Duration = std::time::Duration::from_secs(3600);

/// Removes the staging directories that killed runs left in `out` (a `SIGKILL` during a
/// flight, whose table is staged as it is flown): those of a process that no longer runs (on
/// Linux: no `/proc/<pid>`; elsewhere none is removed) and untouched for `min_age`. A run of
/// another machine or container writing into the same directory is protected by the age.
fn remove_abandoned_staging(out: &Path, min_age: std::time::Duration) {
    if !cfg!(target_os = "linux") {
        return;
    }
    let Ok(entries) = std::fs::read_dir(out) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(STAGING_PREFIX)).and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        let age = e.metadata().and_then(|m| m.modified()).ok().and_then(|t| t.elapsed().ok());
        if age.is_some_and(|a| a >= min_age) && pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// A set of output files staged together and committed all at once.
///
/// Each file is written, hashed and flushed to disk on a thread of its own as soon as it is
/// added, so that the caller goes on making the next file meanwhile (a table of megabytes
/// takes as long to hash and flush as a figure takes to draw); [`OutputSet::commit`] waits for
/// every one before it moves anything, and reports the first failure in the order added.
pub struct OutputSet {
    out: PathBuf,
    staging: PathBuf,
    files: Vec<(PathBuf, Staged)>,
    committed: bool,
}

impl OutputSet {
    /// Starts a set of outputs for directory `out` (created if needed).
    pub fn new(out: &Path) -> Result<OutputSet, WriteError> {
        ensure_out_dir(out).map_err(|e| e.0)?.keep();
        remove_abandoned_staging(out, ABANDONED_AFTER);
        let staging = out.join(format!("{STAGING_PREFIX}{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&staging);
        std::fs::create_dir_all(&staging).map_err(err(&staging))?;
        Ok(OutputSet { out: out.to_path_buf(), staging, files: Vec::new(), committed: false })
    }

    /// Stages `rel` (a path relative to `out`, e.g. `stats.csv` or `hua/stats.csv`), a copy of
    /// `bytes`; it is on disk before [`OutputSet::commit`] moves anything.
    pub fn add(&mut self, rel: &str, bytes: &[u8]) -> Result<(), WriteError> {
        self.add_pieces(rel, vec![bytes.to_vec()])
    }

    /// [`OutputSet::add`] for a file given in pieces, taken as they are (written, and hashed,
    /// one after the other).
    pub fn add_pieces<P: AsRef<[u8]> + Send + 'static>(&mut self, rel: &str, parts: Vec<P>) -> Result<(), WriteError> {
        let (staged, out) = self.place(rel)?;
        let job = move || stage(&staged, &parts).map_err(|source| WriteError { path: out, source });
        // a thread the OS refuses: the caller does the work itself
        let state = match spawn_with("stage", job, |job| job()) {
            Ok(h) => Staged::Pending(h),
            Err(job) => Staged::Done(job()),
        };
        self.files.push((PathBuf::from(rel), state));
        Ok(())
    }

    /// Where `rel` is staged (its directory made) and where it goes. A name already in the set
    /// is refused: its second copy would replace the first in staging, and the commit would
    /// then fail half-way through its renames.
    fn place(&self, rel: &str) -> Result<(PathBuf, PathBuf), WriteError> {
        if self.files.iter().any(|(r, _)| r == Path::new(rel)) {
            let why = std::io::Error::other("two outputs of this run have this name (none of them is written)");
            return Err(WriteError { path: self.out.join(rel), source: why });
        }
        let staged = self.staging.join(rel);
        if let Some(dir) = staged.parent() {
            std::fs::create_dir_all(dir).map_err(err(dir))?;
        }
        Ok((staged, self.out.join(rel)))
    }

    /// Opens `rel` (as in [`OutputSet::add`]) to be written piece by piece: it takes its place
    /// in the set's order now, and is on disk once its [`StreamedFile::finish`] has run.
    pub fn stream(&mut self, rel: &str) -> Result<StreamedFile, WriteError> {
        let (staged, out) = self.place(rel)?;
        let file = HashedFile::create(&staged).map_err(err(&out))?;
        let (done, rx) = std::sync::mpsc::channel();
        self.files.push((PathBuf::from(rel), Staged::Streamed(rx)));
        Ok(StreamedFile { file, out, failed: None, done: Some(done) })
    }

    /// Waits for every staged file to be on disk, then moves them into place and writes the
    /// checksum listing.
    pub fn commit(mut self) -> Result<(), WriteError> {
        // every staged file on disk before the first rename (a full disk or an I/O error shows
        // here, while the previous outputs are still whole)
        let mut listing = String::new();
        let mut failure = None;
        let mut moved = Vec::with_capacity(self.files.len());
        for (rel, state) in std::mem::take(&mut self.files) {
            match state.wait(&self.out.join(&rel)) {
                Ok(digest) => listing.push_str(&format!("{digest}  {}\n", rel.display())),
                Err(e) => failure = failure.or(Some(e)),
            }
            moved.push(rel);
        }
        if let Some(e) = failure {
            return Err(e);
        }
        let staged_listing = self.staging.join(LISTING);
        write_synced(&staged_listing, listing.as_bytes())?;
        // the old listing goes first: a crash during the renames leaves no listing that vouches
        // for a mixture
        let _ = std::fs::remove_file(self.out.join(LISTING));
        for rel in &moved {
            let to = self.out.join(rel);
            if let Some(dir) = to.parent().filter(|d| *d != self.out) {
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

/// Writes `parts` one after the other to a new file `path`, flushes it to disk, and gives the
/// SHA-256 of the whole (lower-case hex).
fn stage(path: &Path, parts: &[impl AsRef<[u8]>]) -> std::io::Result<String> {
    let mut f = HashedFile::create(path)?;
    parts.iter().try_for_each(|p| f.write(p.as_ref()))?;
    f.sync()
}

/// A new file whose SHA-256 is taken as it is written.
struct HashedFile {
    file: std::fs::File,
    hash: sha2::Sha256,
}

impl HashedFile {
    fn create(path: &Path) -> std::io::Result<HashedFile> {
        Ok(HashedFile { file: std::fs::File::create(path)?, hash: sha2::Sha256::new() })
    }

    fn write(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.file.write_all(bytes)?;
        self.hash.update(bytes);
        Ok(())
    }

    /// Flushes the file to disk and gives the SHA-256 of what was written (lower-case hex).
    fn sync(&mut self) -> std::io::Result<String> {
        self.file.sync_all()?;
        Ok(hex(&self.hash.finalize_reset()))
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            // no staging thread may still be writing into the directory removed
            for (rel, state) in self.files.drain(..) {
                let _ = state.wait(&rel);
            }
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `--out` made for a run goes again when the run writes nothing into it (a refusal
    /// after it was made left an empty directory behind); one with outputs, or one that
    /// existed before, stays.
    #[test]
    fn an_out_dir_made_for_a_run_that_wrote_nothing_is_removed() {
        let base = std::env::temp_dir().join(format!("airship-outdir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        let made = base.join("made");
        drop(ensure_out_dir(&made).unwrap());
        assert!(!made.exists(), "an empty directory made for the run is removed");
        // with the parents it made, and no further
        let nested = base.join("a/b/c");
        drop(ensure_out_dir(&nested).unwrap());
        assert!(!base.join("a").exists() && base.is_dir(), "its missing parents go too, the existing one stays");
        let with_outputs = base.join("outputs");
        let dir = ensure_out_dir(&with_outputs).unwrap();
        std::fs::write(with_outputs.join("summary.json"), b"{}").unwrap();
        drop(dir);
        assert!(with_outputs.join("summary.json").is_file(), "a directory with outputs stays");
        let existing = base.join("existing");
        std::fs::create_dir_all(&existing).unwrap();
        drop(ensure_out_dir(&existing).unwrap());
        assert!(existing.is_dir(), "a directory that was there stays, empty or not");
        let kept = base.join("kept");
        ensure_out_dir(&kept).unwrap().keep();
        assert!(kept.is_dir());
        let _ = std::fs::remove_dir_all(&base);
    }

    /// A file added in pieces is the pieces one after the other, and its listed checksum is the
    /// SHA-256 of that whole text (the digest of "abc" is the standard's test vector, FIPS 180-2).
    #[test]
    fn a_file_added_in_pieces_is_written_and_listed_whole() {
        let dir = std::env::temp_dir().join(format!("airship-pieces-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut set = OutputSet::new(&dir).unwrap();
        set.add_pieces("t.csv", vec!["a", "", "bc"]).unwrap();
        set.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("t.csv")).unwrap(), "abc");
        let listing = std::fs::read_to_string(dir.join(LISTING)).unwrap();
        assert_eq!(listing, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad  t.csv\n");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A streamed file is its pieces one after the other, listed in the order it was opened
    /// (before a file added later), with the SHA-256 of its whole text; one left unfinished
    /// fails the commit with its name and moves nothing.
    #[test]
    fn a_streamed_file_is_listed_in_its_place_and_an_unfinished_one_fails_the_commit() {
        let dir = std::env::temp_dir().join(format!("airship-streamed-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut set = OutputSet::new(&dir).unwrap();
        let mut f = set.stream("t.csv").unwrap();
        set.add("z.txt", b"z").unwrap();
        let writer = std::thread::spawn(move || {
            for piece in ["a", "", "bc"] {
                f.write(piece.as_bytes());
            }
            f.finish();
        });
        writer.join().unwrap();
        set.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("t.csv")).unwrap(), "abc");
        let listing = std::fs::read_to_string(dir.join(LISTING)).unwrap();
        let z = sha256_hex(b"z");
        assert_eq!(listing, format!("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad  t.csv\n{z}  z.txt\n"));
        let mut set = OutputSet::new(&dir).unwrap();
        set.add("z.txt", b"new").unwrap();
        let mut f = set.stream("t.csv").unwrap();
        f.write(b"half");
        drop(f);
        let e = set.commit().unwrap_err();
        assert_eq!(e.path, dir.join("t.csv"), "{e}");
        assert_eq!(std::fs::read_to_string(dir.join("t.csv")).unwrap(), "abc");
        assert_eq!(std::fs::read_to_string(dir.join("z.txt")).unwrap(), "z");
        assert_eq!(std::fs::read_to_string(dir.join(LISTING)).unwrap(), listing);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// `--out` naming a file is refused in words, and the file is left as it was.
    #[test]
    fn an_output_directory_that_is_a_file_is_refused() {
        let file = std::env::temp_dir().join(format!("airship-out-file-{}", std::process::id()));
        std::fs::write(&file, "mine").unwrap();
        let e = OutputSet::new(&file).err().expect("a file is not an output directory");
        assert!(e.path == file && e.to_string().contains("is not a directory"), "{e}");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
        let _ = std::fs::remove_file(&file);
    }

    /// A staging directory left by a process that no longer runs is removed once it is old
    /// enough; a young one, one of a running process, and anything not named as staging are not.
    #[test]
    fn only_old_staging_of_a_dead_process_is_removed() {
        let dir = std::env::temp_dir().join(format!("airship-abandoned-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // 4 000 000 000 exceeds any Linux pid_max; pid 1 always runs
        let names = [".airship-staging-4000000000", ".airship-staging-1", ".airship-staging-x", "kept.csv"];
        for n in names {
            std::fs::create_dir_all(dir.join(n)).unwrap();
            std::fs::write(dir.join(n).join("t.csv"), "a").unwrap();
        }
        let hour = std::time::Duration::from_secs(3600);
        remove_abandoned_staging(&dir, hour);
        assert!(names.iter().all(|n| dir.join(n).join("t.csv").exists()), "a young directory was removed");
        remove_abandoned_staging(&dir, std::time::Duration::ZERO);
        let left: Vec<bool> = names.iter().map(|n| dir.join(n).exists()).collect();
        assert_eq!(left, [!cfg!(target_os = "linux"), true, true, true]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A file whose staging fails on its own thread (here: its name is taken by a directory)
    /// fails the commit with that file's name; nothing of the set is moved, the outputs
    /// committed before stay whole with their listing, and the staging directory is gone.
    #[test]
    fn a_file_that_cannot_be_staged_fails_the_commit_and_moves_nothing() {
        let dir = std::env::temp_dir().join(format!("airship-stage-fail-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut first = OutputSet::new(&dir).unwrap();
        first.add("a.csv", b"old").unwrap();
        first.commit().unwrap();
        let listing = std::fs::read_to_string(dir.join(LISTING)).unwrap();
        let mut set = OutputSet::new(&dir).unwrap();
        set.add("a.csv", b"new").unwrap();
        set.add("d/x.svg", b"<svg/>").unwrap();
        set.add_pieces("d", vec!["a file where a directory is"]).unwrap();
        let e = set.commit().unwrap_err();
        assert_eq!(e.path, dir.join("d"), "{e}");
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "old");
        assert_eq!(std::fs::read_to_string(dir.join(LISTING)).unwrap(), listing);
        assert!(!dir.join("d").exists());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left.len(), 2, "{left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Issue (stop 44): two requirements whose names gave the same figure file ("x y" and "x_y")
    /// staged it twice; the commit's second rename of it failed half-way, leaving eleven of the
    /// twenty outputs moved and no listing. The second name is now refused when it is added,
    /// and the outputs committed before stay as they were.
    #[test]
    fn a_name_added_twice_is_refused_and_nothing_is_moved() {
        let dir = std::env::temp_dir().join(format!("airship-twice-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut first = OutputSet::new(&dir).unwrap();
        first.add("a.csv", b"old").unwrap();
        first.commit().unwrap();
        let mut set = OutputSet::new(&dir).unwrap();
        set.add("a.csv", b"new").unwrap();
        set.add("fig.svg", b"<svg/>").unwrap();
        let e = set.add("fig.svg", b"<svg>other</svg>").unwrap_err();
        assert_eq!(e.path, dir.join("fig.svg"), "{e}");
        assert!(set.stream("a.csv").is_err(), "a streamed file is a name in the set too");
        drop(set);
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "old");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left.len(), 2, "{left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
