//! The inverse dynamic model, regressor, inertia matrix and direct dynamics against
//! Pinocchio 4.1 (shared/reference/pinocchio, copied to tests/data/pinocchio) and the TX40
//! cross-check of shared/reference/tx40.md.

use crate::common::*;
use idim::base::{BaseOptions, BaseParameters, ParameterSet};
use idim::dynamics::*;
use idim::io::{JointTrajectory, Table};
use idim::model::{load_model, Model, N_STD};

const SEEDS: [&str; 3] = ["seed1_dof6", "seed2_dof3", "seed3_dof6"];

fn frictionless(m: &Model) -> Model {
    let mut chi = m.standard_parameters();
    for (c, v) in chi.iter_mut().enumerate() {
        if c % N_STD >= 11 {
            *v = 0.0;
        }
    }
    m.with_standard_parameters(&chi).unwrap()
}

#[test]
fn regressor_torque_mass_matrix_gravity_match_pinocchio() {
    for seed in SEEDS {
        let model = load_model(data(&format!("pinocchio/{seed}/model.toml"))).unwrap();
        let rigid = frictionless(&model);
        let n = model.dof();
        let checks = json(data(&format!("pinocchio/{seed}/checks.json")));
        let mut d = Data::new(&rigid);
        let mut buf = vec![0.0; n * N_STD * n];
        let mut tau = vec![0.0; n];
        for s in checks["samples"].as_array().unwrap() {
            let (q, qd, qdd) = (vec_of(&s["q"]), vec_of(&s["qd"]), vec_of(&s["qdd"]));
            regressor_into(&rigid, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut buf);
            let yref = mat_of(&s["Y_khalil_order"]);
            let mut ours = Vec::new();
            let mut theirs = Vec::new();
            for i in 0..n {
                for j in 0..n {
                    for k in 0..10 {
                        ours.push(buf[i * N_STD * n + N_STD * j + k]);
                        theirs.push(yref[i][10 * j + k]);
                    }
                }
            }
            let e = rel_err(&ours, &theirs);
            assert!(e < 1e-10, "{seed}: regressor relative error {e:e}");

            rnea(&rigid, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
            let e = rel_err(&tau, &vec_of(&s["tau_rnea"]));
            assert!(e < 1e-10, "{seed}: rnea relative error {e:e}");

            gravity_torque(&rigid, &mut d, &q, &mut tau);
            let e = rel_err(&tau, &vec_of(&s["g"]));
            assert!(e < 1e-10, "{seed}: gravity relative error {e:e}");

            nonlinear_effects(&rigid, &mut d, &q, &qd, Coulomb::Sign, &mut tau);
            let e = rel_err(&tau, &vec_of(&s["nle"]));
            assert!(e < 1e-10, "{seed}: nle relative error {e:e}");

            let m = mass_matrix(&rigid, &mut d, &q).clone();
            let mref: Vec<f64> = mat_of(&s["M"]).concat();
            let ours: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| m[(i, j)]).collect();
            let e = rel_err(&ours, &mref);
            assert!(e < 1e-10, "{seed}: mass matrix relative error {e:e}");

            let tau_ref = vec_of(&s["tau_rnea"]);
            let mut acc = vec![0.0; n];
            forward_dynamics(&rigid, &mut d, &q, &qd, &tau_ref, Coulomb::Sign, &mut acc).unwrap();
            let e = rel_err(&acc, &vec_of(&s["aba_of_tau_rnea"]));
            assert!(e < 1e-9, "{seed}: forward dynamics relative error {e:e}");
        }
    }
}

#[test]
fn predicted_torque_matches_trajectory_with_friction() {
    for seed in SEEDS {
        let model = load_model(data(&format!("pinocchio/{seed}/model.toml"))).unwrap();
        let n = model.dof();
        let table = Table::read_csv(data(&format!("pinocchio/{seed}/trajectory.csv"))).unwrap();
        let traj = JointTrajectory::from_table(&table, n).unwrap();
        let tau_ref = traj.tau.as_ref().unwrap();
        let mut d = Data::new(&model);
        let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut pred = vec![Vec::new(); n];
        for k in 0..traj.len() {
            traj.state(k, &mut q, &mut qd, &mut qdd);
            rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
            for j in 0..n {
                pred[j].push(tau[j]);
            }
        }
        for j in 0..n {
            let e = rel_norm_err(&pred[j], &tau_ref[j]);
            assert!(e < 1e-9, "{seed} joint {}: torque relative error {e:e}", j + 1);
        }
    }
}

#[test]
fn base_parameter_ranks_match_reference() {
    let inertial = BaseOptions {
        set: ParameterSet::Inertial,
        ..Default::default()
    };
    for (seed, r10, r14) in [("seed1_dof6", 36, Some(58)), ("seed2_dof3", 15, Some(25)), ("seed3_dof6", 36, None)] {
        let model = load_model(data(&format!("pinocchio/{seed}/model.toml"))).unwrap();
        let checks = json(data(&format!("pinocchio/{seed}/checks.json")));
        assert_eq!(checks["base_parameters_numeric"]["rank"].as_u64().unwrap() as usize, r10);
        let b = BaseParameters::compute(&model, &inertial).unwrap();
        assert_eq!(b.rank(), r10, "{seed}: inertial base rank");
        if let Some(r14) = r14 {
            let b = BaseParameters::compute(&model, &BaseOptions::default()).unwrap();
            assert_eq!(b.rank(), r14, "{seed}: full base rank");
        }
    }
}

#[test]
fn tx40_matches_pinocchio_cross_check() {
    // shared/reference/tx40.md: Ia included, friction left out.
    let model = frictionless(&load_model(example("tx40/model.toml")).unwrap());
    let mut d = Data::new(&model);
    let q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
    let qd = [0.6, 0.5, 0.4, 0.3, 0.2, 0.1];
    let qdd = [0.5, -1.0, 1.5, -2.0, 2.5, -3.0];
    let tau_ref = [
        0.72922525085263756, -8.5733365236547758, -2.6920323002384436,
        -0.071108738868117624, 0.015263643101460462, -0.035876028888077456,
    ];
    let g_ref = [0.0, -7.3670394109277924, -2.7651268241540281, 0.00083787300329369371, -0.090866526904357453, 0.0];
    let nle_ref = [
        0.17795586982565889, -7.4773558425096418, -2.7777610603757248,
        0.006599524201480452, -0.088465638793226511, -0.00012897341722922193,
    ];
    let mut tau = [0.0; 6];
    rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
    assert!(rel_err(&tau, &tau_ref) < 1e-12, "tau {tau:?}");
    gravity_torque(&model, &mut d, &q, &mut tau);
    assert!(rel_err(&tau, &g_ref) < 1e-12, "g {tau:?}");
    nonlinear_effects(&model, &mut d, &q, &qd, Coulomb::Sign, &mut tau);
    assert!(rel_err(&tau, &nle_ref) < 1e-12, "nle {tau:?}");
}

#[test]
fn emps_has_the_four_base_parameters() {
    let model = load_model(example("emps/model.toml")).unwrap();
    let b = BaseParameters::compute(&model, &BaseOptions::default()).unwrap();
    assert_eq!(b.names, vec!["M1R", "Fv1", "Fc1", "OFF1"]);
    assert_eq!(b.expressions[0], "M1R = M1 + Ia1");
    let v = b.base_values(&model.standard_parameters());
    assert_eq!(v, vec![95.1089, 203.5034, 20.3935, -3.1648]);
}
