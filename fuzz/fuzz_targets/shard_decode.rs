//! Any bytes as a shard or checkpoint file, twice: as they are (decoded only if the SHA-256
//! trailer matches, which random bytes never do) and with a valid trailer appended, so that
//! the header and body decoders behind the checksum are explored too (the indices must still
//! agree with the header). A decoded shard re-encodes to the same length. Never a panic or an
//! unbounded allocation.
#![no_main]

use airship_scenario::shard;
use libfuzzer_sys::fuzz_target;
use sha2::Digest;

fn check(bytes: &[u8]) {
    if let Ok(s) = shard::decode(bytes) {
        let again = shard::encode(&s.manifest, &s.result, s.wall_time_s).expect("a decoded shard encodes");
        assert_eq!(again.len(), bytes.len());
    }
}

fuzz_target!(|data: &[u8]| {
    check(data);
    let mut sealed = data.to_vec();
    sealed.extend_from_slice(&sha2::Sha256::digest(data));
    check(&sealed);
});
