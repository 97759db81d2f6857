//! Inputs the fuzzer (`cargo xtask fuzz`, targets in `fuzz/fuzz_targets/`) found to crash,
//! replayed through the same entry points by the ordinary test run, each with the verdict it
//! must now get. `fuzz/regressions/<target>/<what it broke>`.

use airship_scenario::shard;
use sha2::Digest;
use std::path::Path;

fn regressions(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions").join(target);
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

/// The `shard_merge` target's input: byte 0 says where to cut the rest into two shards, each
/// given a valid SHA-256 trailer.
fn split_and_seal(data: &[u8]) -> [Vec<u8>; 2] {
    let (&k, rest) = data.split_first().unwrap();
    let cut = (k as usize * rest.len()) / 255;
    let (a, b) = rest.split_at(cut.min(rest.len()));
    let seal = |x: &[u8]| {
        let mut v = x.to_vec();
        v.extend_from_slice(&sha2::Sha256::digest(x));
        v
    };
    [seal(a), seal(b)]
}

/// `stats-shape-capacity-overflow`: a shard whose statistics header claimed more cells than
/// `usize` can count (and than the bytes could hold) made the decoder reserve them: "capacity
/// overflow" panic. Now refused as corrupt, before any allocation.
#[test]
fn regress_shard_merge_inputs_are_refused_without_a_panic() {
    let cases = regressions("shard_merge");
    assert!(!cases.is_empty());
    for (name, data) in cases {
        let parts = split_and_seal(&data);
        let decoded: Vec<Result<shard::Shard, String>> = parts.iter().map(|p| shard::decode(p)).collect();
        assert!(decoded.iter().any(Result::is_err), "{name}: a damaged shard was accepted");
        for e in decoded.iter().filter_map(|d| d.as_ref().err()) {
            assert!(!e.is_empty(), "{name}");
        }
    }
}

/// `noncanonical-header-json`: a sealed shard whose header JSON is valid but not in the form the
/// writer produces (the fuzzer's first round-trip property, equal lengths, was too strict). It
/// is a shard: it decodes, and its canonical re-encoding decodes to the same manifest and range
/// and re-encodes to itself. (Re-encoded when the formats changed: its statistics from the first format,
/// `TSS1`, to `TSS2`, which states the realizations covered, and its realization statuses from
/// text to tags, in shard format 3; and each realization given its (here empty) uncertain inputs and requirements, in format 4.)
#[test]
fn regress_shard_decode_inputs_round_trip_through_the_canonical_form() {
    let cases = regressions("shard_decode");
    assert!(!cases.is_empty());
    for (name, data) in cases {
        let mut sealed = data.clone();
        sealed.extend_from_slice(&sha2::Sha256::digest(&data));
        let s = shard::decode(&sealed).unwrap_or_else(|e| panic!("{name}: {e}"));
        let canonical = shard::encode(&s.manifest, &s.result, s.wall_time_s).unwrap();
        assert_ne!(canonical.len(), sealed.len(), "{name}: the input is not the canonical form");
        let t = shard::decode(&canonical).unwrap();
        assert_eq!(t.manifest, s.manifest, "{name}");
        assert_eq!((t.result.start, t.result.completed), (s.result.start, s.result.completed), "{name}");
        assert!(shard::encode(&t.manifest, &t.result, t.wall_time_s).unwrap() == canonical, "{name}");
        // and without the trailer it is refused
        assert!(shard::decode(&data).is_err(), "{name}");
    }
}
