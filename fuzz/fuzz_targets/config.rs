//! The identify config and scenario readers with their validation.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::config(data);
});
