//! The fuzz targets' regression corpus (`fuzz/regressions/<target>/`: the inputs of the
//! hostile-input campaign and every crash a fuzzer found) run on stable as ordinary tests:
//! each must come back (an error is fine), never panic.

use std::path::Path;

fn run(target: &str, f: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions").join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let outcome = std::panic::catch_unwind(|| f(&bytes));
        assert!(outcome.is_ok(), "{}: panicked", path.display());
        n += 1;
    }
    assert!(n > 0, "{target}: an empty corpus");
}

#[test]
fn mat_reader_regressions() {
    run("mat", idim::fuzzing::mat);
}

#[test]
fn model_toml_reader_regressions() {
    run("model_toml", idim::fuzzing::model_toml);
}

#[test]
fn urdf_reader_regressions() {
    run("urdf", idim::fuzzing::urdf);
}

#[test]
fn csv_reader_regressions() {
    run("csv", idim::fuzzing::csv);
}

#[test]
fn config_and_scenario_regressions() {
    run("config", idim::fuzzing::config);
}

#[test]
fn urdf_graph_regressions() {
    run("urdf_graph", idim::fuzzing::urdf_graph);
}

/// The graph target on random graphs, on stable: every one comes back, quickly.
#[test]
fn urdf_graphs_at_random_come_back() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(29);
    let start = std::time::Instant::now();
    for _ in 0..3000 {
        let len = rng.random_range(1..64);
        let bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        let outcome = std::panic::catch_unwind(|| idim::fuzzing::urdf_graph(&bytes));
        assert!(outcome.is_ok(), "panicked on {bytes:?}");
    }
    assert!(start.elapsed().as_secs_f64() < 60.0, "{:.1} s", start.elapsed().as_secs_f64());
}

#[test]
fn mjcf_reader_regressions() {
    run("mjcf", idim::fuzzing::mjcf);
    run("mjcf_tree", idim::fuzzing::mjcf_tree);
}

#[test]
fn mjcf_trees_at_random_come_back() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..3000 {
        let len = rng.random_range(1..120);
        let bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        let outcome = std::panic::catch_unwind(|| idim::fuzzing::mjcf_tree(&bytes));
        assert!(outcome.is_ok(), "{bytes:?}: panicked");
    }
}
