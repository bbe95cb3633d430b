//! MJCF out: the written file holds the identified robot (read back, its torques are the
//! identified ones), keeps every element it did not identify, and is refused where MuJoCo
//! could not load it or could not hold the identified values.

use crate::common::*;
use idim::dynamics::{rnea, Coulomb, Data};
use idim::model::mjcf::mjcf_with_parameters;
use idim::model::{load_model, Model, N_STD};
use idim::spatial::BodyInertia;
use std::path::{Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("idim-mjcf-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The largest torque difference of two models over random states, relative to the largest.
fn torque_gap(a: &Model, b: &Model) -> f64 {
    let n = a.dof();
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let (mut ta, mut tb) = (vec![0.0; n], vec![0.0; n]);
    let mut worst = 0.0f64;
    for seed in 0..20 {
        let (q, qd, qdd) = random_state(seed, n);
        rnea(a, &mut da, &q, &qd, &qdd, Coulomb::Sign, &mut ta);
        rnea(b, &mut db, &q, &qd, &qdd, Coulomb::Sign, &mut tb);
        worst = worst.max(rel_err(&tb, &ta));
    }
    worst
}

/// Every body heavier by a factor per joint and every drive term changed: values a written
/// file must carry, all physical.
fn changed(m: &Model) -> Model {
    let mut chi = m.standard_parameters();
    for j in 0..m.dof() {
        let p = &mut chi[N_STD * j..N_STD * (j + 1)];
        let f = 1.05 + 0.03 * j as f64;
        let scaled: Vec<f64> = BodyInertia::from_khalil(&p[..10]).to_khalil().iter().map(|v| v * f).collect();
        p[..10].copy_from_slice(&scaled);
        p[10] += 0.01;
        p[11] *= 1.5;
        p[12] += 0.2;
    }
    m.with_standard_parameters(&chi).unwrap()
}

fn write_and_read(m: &Model, path: &Path) -> (String, Model) {
    let text = mjcf_with_parameters(m, &["a note -- with a double dash".to_string()]).unwrap();
    std::fs::write(path, &text).unwrap();
    let back = load_model(path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    (text, back)
}

#[test]
fn an_mjcf_written_back_holds_the_new_values_and_keeps_every_other_element() {
    let source = data("mjcf/geom_arm.xml");
    let m = changed(&load_model(&source).unwrap());
    std::fs::copy(data("mjcf/geom_arm_defaults.xml"), temp("geom_arm_defaults.xml")).unwrap();
    let (text, back) = write_and_read(&m, &temp("geom_arm.xml"));
    let gap = torque_gap(&m, &back);
    assert!(gap < 1e-12, "written and read back: {gap:e}");
    assert_eq!(back.standard_names(), m.standard_names());
    let original = std::fs::read_to_string(&source).unwrap();
    for tag in ["<geom", "<frame", "<include", "<joint", "<body", "<option", "<compiler"] {
        assert_eq!(text.matches(tag).count(), original.matches(tag).count(), "{tag} kept");
    }
    // The inertias came from geoms: each moved body gets an <inertial>, the welded flange a
    // massless one (the wrist's body carries it); the body with two joints gets one.
    assert_eq!(text.matches("<inertial").count(), 7, "{text}");
    assert!(text.contains("<inertial pos=\"0 0 0\" mass=\"0\" diaginertia=\"0 0 0\"/>"));
    assert!(text.contains("a note - - with a double dash"), "a comment cannot hold --");
}

#[test]
fn a_toml_or_urdf_model_is_written_as_a_self_contained_mjcf_with_the_same_dynamics() {
    for source in [example("tx40/model.toml"), data("urdf/yarm.urdf")] {
        let m = load_model(&source).unwrap();
        let (text, back) = write_and_read(&m, &temp("self.xml"));
        let gap = torque_gap(&m, &back);
        assert!(gap < 1e-12, "{}: {gap:e}\n{text}", source.display());
        assert_eq!(back.joints().iter().map(|j| &j.name).collect::<Vec<_>>(), m.joints().iter().map(|j| &j.name).collect::<Vec<_>>());
        for (a, b) in m.joints().iter().zip(back.joints()) {
            assert_eq!((a.limits.q_min, a.limits.q_max, a.limits.tau_max), (b.limits.q_min, b.limits.q_max, b.limits.tau_max), "{}", a.name);
        }
    }
}

#[test]
fn what_mujoco_could_not_load_or_hold_is_refused() {
    // A body the least squares left non-physical: MuJoCo refuses inertias breaking A + B >= C.
    let m = load_model(data("mjcf/ur_style.xml")).unwrap();
    let mut chi = m.standard_parameters();
    chi[N_STD * 2 + 5] = 50.0; // ZZ3 far above XX3 + YY3
    let e = mjcf_with_parameters(&m.with_standard_parameters(&chi).unwrap(), &[]).unwrap_err().to_string();
    assert!(e.contains("body `forearm_link` (joint `elbow_joint`)") && e.contains("consistency = \"lmi\""), "{e}");
    let mut chi = m.standard_parameters();
    chi[N_STD * 4 + 11] = -0.1;
    let e = mjcf_with_parameters(&m.with_standard_parameters(&chi).unwrap(), &[]).unwrap_err().to_string();
    assert!(e.contains("damping -0.1"), "{e}");
    // Inertia given to the first of a body's two joints has no place in the file.
    let m = load_model(data("mjcf/geom_arm.xml")).unwrap();
    let first = m.joints().iter().position(|j| j.name == "wrist_pitch").unwrap();
    let mut chi = m.standard_parameters();
    chi[N_STD * first + 5] = 0.01;
    let e = mjcf_with_parameters(&m.with_standard_parameters(&chi).unwrap(), &[]).unwrap_err().to_string();
    assert!(e.contains("joint `wrist_pitch` is not the last joint of body `wrist`"), "{e}");
}
