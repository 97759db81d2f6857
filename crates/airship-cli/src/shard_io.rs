//! Shard files on disk: the format (`airship_scenario::shard`) written atomically and read
//! back with the file named in every error.

use airship_scenario::shard::{self, Manifest, Shard};
use airship_scenario::study::StudyResult;
use std::path::Path;

/// Writes a shard (or checkpoint) file atomically, streamed (never held whole in memory).
pub fn write(path: &Path, manifest: &Manifest, res: &StudyResult, wall_time_s: f64) -> Result<(), String> {
    crate::atomic::write_file_with(path, |f| {
        let mut out = std::io::BufWriter::with_capacity(1 << 20, f);
        shard::encode_to(manifest, res, wall_time_s, &mut out)?;
        std::io::Write::flush(&mut out)
    })
    .map_err(|e| e.to_string())
}

/// Reads and verifies a shard (or checkpoint) file.
pub fn read(path: &Path) -> Result<Shard, String> {
    let bytes = crate::output::read_input(path)?;
    shard::decode(&bytes).map_err(|m| format!("{}: not a valid shard file: {m}", path.display()))
}
