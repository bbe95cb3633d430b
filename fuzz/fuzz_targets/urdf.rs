//! The URDF model reader.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::urdf(data);
});
