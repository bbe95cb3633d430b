//! The URDF reader's graph checks (cycles, self-joints, several parents or roots, fixed
//! chains) on link graphs built from the bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    idim::fuzzing::urdf_graph(data);
});
