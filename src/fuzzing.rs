//! Entry points of the fuzz targets (`fuzz/`, cargo-fuzz on nightly) and of their regression
//! corpus (`tests/suite/fuzz_regressions.rs`, on stable): each reader on arbitrary bytes, and on
//! what it accepts the next stage, so that a crash anywhere in the path is found. They return
//! nothing: an error is the expected outcome, a panic the bug.

use std::path::Path;

/// The MAT-file reader, then its table.
pub fn mat(data: &[u8]) {
    if let Ok(m) = crate::io::MatFile::parse(data, "fuzz.mat") {
        let _ = m.to_table();
        for v in &m.vars {
            let _ = m.scalar(&v.name);
            let _ = m.shape_problem(&v.name);
        }
    }
}

/// The TOML model reader, then the model's base parameters and dynamics at one state.
pub fn model_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(m) = crate::model::model_from_toml_str(text) {
        exercise(&m);
    }
}

/// The URDF reader, then as [`model_toml`].
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(m) = crate::model::urdf::model_from_urdf_str(text) {
        exercise(&m);
        let _ = crate::model::urdf::urdf_with_parameters(&m, &[]);
    }
}

fn exercise(m: &crate::model::Model) {
    if m.dof() > 20 {
        return;
    }
    let _ = crate::base::BaseParameters::compute(m, &crate::base::BaseOptions { states: 30, ..Default::default() });
    let n = m.dof();
    let mut d = crate::dynamics::Data::new(m);
    let (q, mut tau) = (vec![0.3; n], vec![0.0; n]);
    crate::dynamics::rnea(m, &mut d, &q, &q, &q, crate::dynamics::Coulomb::Sign, &mut tau);
    let _ = crate::dynamics::forward_dynamics(m, &mut d, &q, &q, &q, crate::dynamics::Coulomb::Sign, &mut tau);
    let _ = crate::model::model_to_toml_string(m);
}

/// The CSV reader, then a one-joint log read from it.
pub fn csv(data: &[u8]) {
    if let Ok(t) = crate::io::Table::from_reader(data, "fuzz.csv") {
        let _ = crate::io::JointTrajectory::from_table(&t, 1);
        if let Ok(tt) = t.column("t") {
            let _ = crate::identification::check_time(tt, "fuzz.csv");
            let _ = crate::signal::jitter(tt, "fuzz.csv");
        }
    }
}

/// The identify config reader (and its experiments' resolution), the scenario reader.
pub fn config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let dir = Path::new("/nonexistent-fuzz-dir");
    let _ = crate::identification::IdentifyConfig::parse(text, dir);
    if let Ok(s) = crate::simulation::Scenario::parse(text, dir) {
        let _ = s.ilic.as_ref().map(|i| i.check(s.rate));
    }
}
