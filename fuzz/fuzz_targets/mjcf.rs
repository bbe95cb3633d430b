//! The MJCF model reader and writer.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::mjcf(data);
});
