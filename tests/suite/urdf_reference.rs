//! URDF models against Pinocchio 4.1 (reference vectors generated once by
//! tools/gen_urdf_reference.py): torques, mass matrix and regressor at 9 states, on the TX40
//! URDF and on a 7-joint tree whose axes are along y, -y, x, -z and unaligned, with a
//! prismatic and a continuous joint and fixed links merged into their parents.

use crate::common::*;
use idim::dynamics::{mass_matrix, regressor_into, rnea, Coulomb, Data};
use idim::model::{load_model, Model, N_STD};
use idim::spatial::{BodyInertia, Placement};
use nalgebra::{Matrix3, Vector3};

/// The rigid bodies only (what Pinocchio reads of a URDF): no friction, rotor inertia,
/// offset or coupled motors.
fn frictionless(m: &Model) -> Model {
    let m = m.with_transmission(None).unwrap();
    let mut chi = m.standard_parameters();
    for j in 0..m.dof() {
        for k in 10..N_STD {
            chi[N_STD * j + k] = 0.0;
        }
    }
    m.with_standard_parameters(&chi).unwrap()
}

/// Pinocchio's body parameters `(m, mc, I_xx I_xy I_yy I_xz I_yz I_zz)` in link axes as
/// idim's 10 Khalil parameters in the joint frame (link axes rotated by `r`).
fn pinocchio_to_khalil(pi: &[f64], r: &Matrix3<f64>) -> [f64; 10] {
    let i = Matrix3::new(pi[4], pi[5], pi[7], pi[5], pi[6], pi[8], pi[7], pi[8], pi[9]);
    let body = BodyInertia { inertia: i, first_moment: Vector3::new(pi[1], pi[2], pi[3]), mass: pi[0] };
    Placement { rot: r.transpose(), pos: Vector3::zeros() }.act_body(&body).to_khalil()
}

fn check(name: &str) {
    let model = frictionless(&load_model(data(&format!("urdf/{name}.urdf"))).unwrap());
    let reference = json(data(&format!("urdf/{name}.pinocchio.json")));
    let names: Vec<&str> = reference["joints"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let ours: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(ours, names, "joints in file order");
    let n = model.dof();
    let mut d = Data::new(&model);
    let mut reg = vec![0.0; n * model.n_std()];
    let mut tau = vec![0.0; n];
    let (mut worst_tau, mut worst_m, mut worst_w) = (0.0f64, 0.0f64, 0.0f64);
    for s in reference["samples"].as_array().unwrap() {
        let (q, qd, qdd) = (vec_of(&s["q"]), vec_of(&s["qd"]), vec_of(&s["qdd"]));
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        worst_tau = worst_tau.max(rel_err(&tau, &vec_of(&s["tau"])));
        let m = mass_matrix(&model, &mut d, &q).clone();
        let mref = mat_of(&s["M"]);
        let flat: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |k| (i, k))).map(|(i, k)| m[(i, k)]).collect();
        worst_m = worst_m.max(rel_err(&flat, &mref.concat()));
        // The regressor: ours times the map from Pinocchio's body parameters to ours.
        regressor_into(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut reg);
        let wref = mat_of(&s["regressor"]);
        let mut mapped = Vec::new();
        for i in 0..n {
            for (j, joint) in model.joints().iter().enumerate() {
                let r = joint.urdf.as_ref().unwrap().axis_rotation;
                for k in 0..10 {
                    let mut e = [0.0; 10];
                    e[k] = 1.0;
                    let chi = pinocchio_to_khalil(&e, &r);
                    mapped.push((0..10).map(|c| reg[i * model.n_std() + N_STD * j + c] * chi[c]).sum::<f64>());
                }
            }
        }
        worst_w = worst_w.max(rel_err(&mapped, &wref.concat()));
    }
    eprintln!("{name}: torque {worst_tau:.1e}, mass matrix {worst_m:.1e}, regressor {worst_w:.1e} (relative to the largest entry)");
    assert!(worst_tau < 1e-10 && worst_m < 1e-10 && worst_w < 1e-10, "{name}: {worst_tau:e} {worst_m:e} {worst_w:e}");
}

#[test]
fn tx40_urdf_agrees_with_pinocchio() {
    check("tx40");
}

#[test]
fn the_consistent_tx40_written_by_identify_loads_in_pinocchio_with_the_same_dynamics() {
    // tests/data/urdf/tx40_consistent.urdf is `idim identify
    // examples/tx40/identify-real-consistent.toml --write-model` (the consistency test checks
    // that the same run still writes it).
    check("tx40_consistent");
}

#[test]
fn a_tree_with_y_x_and_unaligned_axes_a_prismatic_and_merged_fixed_links_agrees_with_pinocchio() {
    check("yarm");
}

#[test]
fn urdf_details_are_read_as_written() {
    let m = load_model(data("urdf/yarm.urdf")).unwrap();
    assert_eq!(m.dof(), 7);
    // The branch: j7 hangs from link_2 (joint 2).
    assert_eq!(m.joint(6).parent, Some(1));
    let u = m.joint(2).urdf.as_ref().unwrap();
    assert_eq!((u.link.as_str(), u.merged_links.clone()), ("link_3", vec!["cover_3".to_string()]));
    assert!((m.joint(2).params.0[9] - 2.6).abs() < 1e-12, "link_3 and its cover: 2.2 + 0.4 kg");
    // <dynamics>, <limit>; a continuous joint has no position limits.
    assert_eq!((m.joint(0).params.0[11], m.joint(0).params.0[12]), (4.0, 2.5));
    assert_eq!((m.joint(0).limits.q_min, m.joint(0).limits.qd_max, m.joint(0).limits.tau_max), (-3.0, 2.5, 150.0));
    assert!(m.joint(3).limits.q_min.is_infinite());
    assert_eq!(m.joint(4).kind, idim::model::JointType::Prismatic);
}

#[test]
fn the_tx40_urdf_and_mdh_models_have_the_same_base_parameters() {
    use idim::base::{BaseOptions, BaseParameters};
    let urdf = load_model(data("urdf/tx40.urdf")).unwrap();
    let mdh = load_model(example("tx40/model.toml")).unwrap();
    let (a, b) = (BaseParameters::compute(&urdf, &BaseOptions::default()).unwrap(), BaseParameters::compute(&mdh, &BaseOptions::default()).unwrap());
    assert_eq!(a.rank(), 58);
    assert_eq!(a.names, b.names);
}

#[test]
fn a_urdf_model_written_as_toml_reads_back_with_the_same_dynamics() {
    let m = load_model(data("urdf/yarm.urdf")).unwrap();
    let text = idim::model::model_to_toml_string(&m).unwrap();
    let back = idim::model::model_from_toml_str(&text).unwrap();
    let n = m.dof();
    let (q, qd, qdd) = (vec![0.3; n], vec![-0.4; n], vec![0.9; n]);
    let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
    rnea(&m, &mut Data::new(&m), &q, &qd, &qdd, Coulomb::Sign, &mut t1);
    rnea(&back, &mut Data::new(&back), &q, &qd, &qdd, Coulomb::Sign, &mut t2);
    assert!(rel_err(&t2, &t1) < 1e-12, "{t1:?} vs {t2:?}");
}
