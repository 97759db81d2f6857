//! Two byte strings as two shards (split at byte 0's share of the rest), each given a valid
//! SHA-256 trailer so the decoder reads them: merged only if both decode, come from one study
//! and tile it exactly once. Never a panic.
#![no_main]

use airship_scenario::shard;
use libfuzzer_sys::fuzz_target;
use sha2::Digest;

fuzz_target!(|data: &[u8]| {
    let Some((&k, rest)) = data.split_first() else { return };
    let cut = (k as usize * rest.len()) / 255;
    let (a, b) = rest.split_at(cut.min(rest.len()));
    let seal = |x: &[u8]| {
        let mut v = x.to_vec();
        v.extend_from_slice(&sha2::Sha256::digest(x));
        v
    };
    let shards: Vec<(String, shard::Shard)> =
        [("a", a), ("b", b)].iter().filter_map(|(n, bytes)| shard::decode(&seal(bytes)).ok().map(|s| (n.to_string(), s))).collect();
    if let Ok((res, manifest, _)) = shard::merge(shards) {
        assert_eq!(res.start + res.completed, manifest.n_total);
    }
});
