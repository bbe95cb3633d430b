//! The TOML model reader (with the base parameters of what it accepts).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::model_toml(data);
});
