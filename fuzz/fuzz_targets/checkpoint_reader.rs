//! Any bytes given as a checkpoint must decode or give a CheckpointError,
//! never a panic or an allocation bomb.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = granconv::io::checkpoint::decode(data, "fuzz");
    let mut framed = b"GRANCKPT".to_vec();
    framed.extend_from_slice(data);
    let _ = granconv::io::checkpoint::decode(&framed, "fuzz");
});
