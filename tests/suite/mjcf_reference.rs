//! MJCF models against MuJoCo 4.2 (reference vectors generated once by
//! tools/gen_mjcf_reference.py): torques (`mj_inverse`, constraints off: rigid bodies,
//! armature, damping), the inertia matrix (`mj_fullM`) and the regressor times the parameters
//! read, at 9 states, on four arms: Menagerie's iiwa14 (the shared copy: default classes,
//! quaternions, `diaginertia` with `quat`), a Franka-style arm (`fullinertia`, slide fingers,
//! a welded hand), a UR-style arm (axes along y, nested classes) and an arm whose inertias all
//! come from geoms (degrees, fixed-axis Euler angles, every orientation form, `<include>`,
//! `<frame>`, two joints in one body, `ref`, a slide joint).

use crate::common::*;
use idim::dynamics::{mass_matrix, regressor_into, rnea, Coulomb, Data};
use idim::model::{load_model, Model, N_STD};
use std::path::PathBuf;

fn arm_path(name: &str, reference: &serde_json::Value) -> PathBuf {
    let source = reference[name]["source"].as_str().unwrap();
    repo().parent().unwrap().join(source)
}

/// What `mj_inverse` computes with its constraints off: no Coulomb friction (MuJoCo's
/// frictionloss is a constraint) and no offset.
fn without_dry_friction(m: &Model) -> Model {
    let mut chi = m.standard_parameters();
    for j in 0..m.dof() {
        chi[N_STD * j + 12] = 0.0;
        chi[N_STD * j + 13] = 0.0;
    }
    m.with_standard_parameters(&chi).unwrap()
}

fn check(name: &str) {
    let reference = json(data("mjcf/mujoco_reference.json"));
    let r = &reference[name];
    let read = load_model(arm_path(name, &reference)).unwrap();
    let names: Vec<&str> = r["joints"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(read.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), names, "joints in MuJoCo's order");
    for (j, joint) in read.joints().iter().enumerate() {
        let p = &joint.params.0;
        let drive = [p[10], p[11], p[12]];
        let mujoco = [r["armature"][j].as_f64().unwrap(), r["damping"][j].as_f64().unwrap(), r["frictionloss"][j].as_f64().unwrap()];
        assert_eq!(drive, mujoco, "{name} {}: Ia, Fv, Fc from armature, damping, frictionloss", joint.name);
    }
    let model = without_dry_friction(&read);
    let n = model.dof();
    let mut d = Data::new(&model);
    let mut reg = vec![0.0; n * model.n_std()];
    let mut tau = vec![0.0; n];
    let chi = model.standard_parameters();
    let (mut worst_tau, mut worst_m, mut worst_w) = (0.0f64, 0.0f64, 0.0f64);
    for s in r["samples"].as_array().unwrap() {
        let (q, qd, qdd) = (vec_of(&s["q"]), vec_of(&s["qd"]), vec_of(&s["qdd"]));
        let tau_ref = vec_of(&s["tau"]);
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        worst_tau = worst_tau.max(rel_err(&tau, &tau_ref));
        let m = mass_matrix(&model, &mut d, &q).clone();
        let flat: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |k| (i, k))).map(|(i, k)| m[(i, k)]).collect();
        worst_m = worst_m.max(rel_err(&flat, &mat_of(&s["M"]).concat()));
        regressor_into(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut reg);
        let w_chi: Vec<f64> = (0..n).map(|i| (0..chi.len()).map(|c| reg[i * chi.len() + c] * chi[c]).sum()).collect();
        worst_w = worst_w.max(rel_err(&w_chi, &tau_ref));
    }
    eprintln!("{name}: torque {worst_tau:.1e}, inertia matrix {worst_m:.1e}, W chi {worst_w:.1e} (relative to the largest entry)");
    assert!(worst_tau < 1e-10 && worst_m < 1e-10 && worst_w < 1e-10, "{name}: {worst_tau:e} {worst_m:e} {worst_w:e}");
}

#[test]
fn menagerie_iiwa14_agrees_with_mujoco() {
    check("iiwa14");
}

#[test]
fn a_franka_style_arm_with_fullinertia_slide_fingers_and_a_welded_hand_agrees_with_mujoco() {
    check("panda_style");
}

#[test]
fn a_ur_style_arm_with_y_axes_and_nested_classes_agrees_with_mujoco() {
    check("ur_style");
}

#[test]
fn an_arm_whose_inertias_come_from_geoms_agrees_with_mujoco() {
    check("geom_arm");
}
