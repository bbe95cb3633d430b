//! The MAT-file reader on arbitrary bytes: errors, never a panic.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::mat(data);
});
