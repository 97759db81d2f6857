//! Any bytes as a shard or checkpoint file, twice: as they are (decoded only if the SHA-256
//! trailer matches, which random bytes never do) and with a valid trailer appended, so that
//! the header and body decoders behind the checksum are explored too (the indices must still
//! agree with the header). A decoded shard re-encodes to a canonical form that decodes to the
//! same shard and re-encodes to itself. Never a panic or an unbounded allocation.
#![no_main]

use airship_scenario::shard;
use libfuzzer_sys::fuzz_target;
use sha2::Digest;

fn check(bytes: &[u8]) {
    if let Ok(s) = shard::decode(bytes) {
        let canonical = shard::encode(&s.manifest, &s.result, s.wall_time_s).expect("a decoded shard encodes");
        let t = shard::decode(&canonical).expect("the canonical form decodes");
        assert_eq!(t.manifest, s.manifest);
        assert_eq!((t.result.start, t.result.completed, t.result.n_total), (s.result.start, s.result.completed, s.result.n_total));
        let again = shard::encode(&t.manifest, &t.result, t.wall_time_s).expect("encodes");
        assert!(again == canonical, "encode(decode(canonical)) differs from canonical");
    }
}

fuzz_target!(|data: &[u8]| {
    check(data);
    let mut sealed = data.to_vec();
    sealed.extend_from_slice(&sha2::Sha256::digest(data));
    check(&sealed);
});
