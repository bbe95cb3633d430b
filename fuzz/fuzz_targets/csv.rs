//! The CSV reader and the log checks.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::csv(data);
});
