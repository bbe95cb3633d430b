//! The MJCF reader on body trees built from the bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::mjcf_tree(data);
});
