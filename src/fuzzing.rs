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

/// The MJCF model reader (includes resolved against a folder that does not exist), and the
/// writer on what it read.
pub fn mjcf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(m) = crate::model::mjcf::model_from_mjcf_str(text, std::path::Path::new("/nonexistent-idim-fuzz")) {
        exercise(&m);
        let _ = crate::model::mjcf::mjcf_with_parameters(&m, &[]);
    }
}

/// MJCF body trees built from the bytes: nesting, joint types and counts per body, every
/// orientation form with degenerate values (zero quaternions, parallel axes, huge angles),
/// geoms of every type and size (zero, negative, `fromto` points that coincide), default
/// classes and frames, then [`mjcf`] on the text.
pub fn mjcf_tree(data: &[u8]) {
    let Some((&first, rest)) = data.split_first() else { return };
    let orient = ["", " quat=\"0 0 0 0\"", " quat=\"1 2 3 4\"", " euler=\"90 0 1e300\"", " axisangle=\"0 0 0 1\"", " xyaxes=\"1 0 0 2 0 0\"", " zaxis=\"0 0 -1\"", " quat=\"1 0 0 0\" euler=\"0 0 1\""];
    let joints = ["", "<joint type=\"hinge\" axis=\"0 1 0\"/>", "<joint type=\"slide\" axis=\"1 1 0\" range=\"-1 1\"/>", "<joint type=\"ball\"/>", "<joint axis=\"0 0 0\"/>", "<joint class=\"c\" pos=\"0.1 0 0\"/><joint armature=\"-1\"/>", "<joint stiffness=\"1\"/>", "<freejoint/>"];
    let geoms = ["", "<geom size=\"0.1\"/>", "<geom type=\"box\" size=\"0.1 0 0.1\"/>", "<geom type=\"capsule\" fromto=\"0 0 0 0 0 0\" size=\"0.1\"/>", "<geom type=\"cylinder\" size=\"0.1 0.2\" mass=\"-1\"/>", "<geom type=\"ellipsoid\" size=\"1e200 1e200 1e200\"/>", "<geom type=\"mesh\" mesh=\"m\"/>", "<inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"1 1 3\"/>", "<inertial pos=\"0 0 0\" mass=\"1\" fullinertia=\"1 1 1 0 0 0\"/>", "<frame euler=\"0 90 0\"><geom type=\"box\" size=\"0.1 0.2 0.3\"/></frame>"];
    let mut text = format!("<mujoco><compiler angle=\"{}\"/><default><default class=\"c\"><joint damping=\"1\"/></default></default><worldbody>", if first % 2 == 0 { "degree" } else { "radian" });
    let mut open = 0;
    for b in rest.chunks_exact(4).take(40) {
        let closes = (b[0] % 3) as usize;
        for _ in 0..closes.min(open) {
            text.push_str("</body>");
            open -= 1;
        }
        text.push_str(&format!("<body pos=\"0 0 0.1\"{}>{}{}", orient[b[1] as usize % orient.len()], joints[b[2] as usize % joints.len()], geoms[b[3] as usize % geoms.len()]));
        open += 1;
    }
    text.push_str(&"</body>".repeat(open));
    text.push_str("</worldbody></mujoco>");
    mjcf(text.as_bytes());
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

/// The URDF reader's graph checks on link graphs built from the bytes, which random bytes
/// would seldom make well-formed enough to reach: byte 0 gives the number of links (1-16),
/// then each 4 bytes a joint (parent link, child link, type, axis). Self-joints, cycles,
/// links with two parents, several roots, fixed chains and merges all arise.
pub fn urdf_graph(data: &[u8]) {
    let Some((&first, rest)) = data.split_first() else { return };
    let links = 1 + (first as usize % 16);
    let types = ["fixed", "revolute", "continuous", "prismatic", "floating", "planar"];
    let axes = ["0 0 1", "0 1 0", "1 0 0", "0 0 0", "0 1e200 0", "1 1 0"];
    let mut text = String::from("<robot name=\"g\">\n");
    for l in 0..links {
        let mass = if l % 3 == 2 { String::new() } else { format!("<inertial><mass value=\"{}\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>", 1 + l) };
        text.push_str(&format!("<link name=\"l{l}\">{mass}</link>\n"));
    }
    for (k, j) in rest.chunks_exact(4).take(32).enumerate() {
        let (parent, child) = (j[0] as usize % links, j[1] as usize % links);
        let kind = types[j[2] as usize % types.len()];
        text.push_str(&format!(
            "<joint name=\"j{k}\" type=\"{kind}\"><parent link=\"l{parent}\"/><child link=\"l{child}\"/><origin xyz=\"0 0.1 0.2\" rpy=\"0.1 0 0\"/><axis xyz=\"{}\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"2\"/></joint>\n",
            axes[j[3] as usize % axes.len()]
        ));
    }
    text.push_str("</robot>\n");
    urdf(text.as_bytes());
}
