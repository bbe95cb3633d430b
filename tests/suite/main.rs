//! The integration tests as one binary: each file below was its own test binary, and
//! building thirty binaries against idim with thin LTO took most of a build (27 binaries,
//! 14-49 s each on two cores); one binary is optimised and linked once. `tests/no_alloc.rs` stays apart: it installs a counting global
//! allocator. Run one file's tests with `cargo test --release --test suite <file>::`.

mod common;

mod batch;
mod cli_identify;
mod cli_model;
mod cli_simulate;
mod closed_loop_methods;
mod consistency;
mod defaults;
mod dynamics_physics;
mod dynamics_reference;
mod excite;
mod fuzz_regressions;
mod hold_quadrature;
mod hostile_inputs;
mod identification_ls;
mod ilic;
mod ilic_external;
mod ilic_montecarlo;
mod mjcf_out;
mod mjcf_reference;
mod mjcf_refusals;
mod model_out;
mod observation_blocks;
mod observation_factored;
mod real_logs;
mod real_robot_errors;
mod real_tx40;
mod report_browser;
mod signal_reference;
mod simulation;
mod trajectory;
mod urdf_reference;
