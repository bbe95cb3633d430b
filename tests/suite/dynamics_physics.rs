//! Physics properties over random robots and states (no reference numbers involved).

use crate::common::*;
use idim::base::{BaseOptions, BaseParameters};
use idim::dynamics::*;
use idim::model::N_STD;
use proptest::prelude::*;

proptest! {
    // A fixed seed keeps CI repeatable; change it locally to explore new robots.
    #![proptest_config(ProptestConfig {
        cases: 96,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261213),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// IDM_st(q, qd, qdd) chi_st = IDM(q, qd, qdd), for both Coulomb forms.
    #[test]
    fn regressor_times_parameters_is_newton_euler(seed in any::<u64>()) {
        let model = random_model(seed, true);
        let n = model.dof();
        let (q, qd, qdd) = random_state(seed, n);
        let chi = model.standard_parameters();
        let mut d = Data::new(&model);
        for coulomb in [Coulomb::Sign, Coulomb::Smooth { alpha: 3.0 }] {
            let w = regressor(&model, &mut d, &q, &qd, &qdd, coulomb);
            let mut tau = vec![0.0; n];
            rnea(&model, &mut d, &q, &qd, &qdd, coulomb, &mut tau);
            let y = &w * nalgebra::DVector::from_column_slice(&chi);
            let e = rel_err(y.as_slice(), &tau);
            prop_assert!(e < 1e-12, "relative error {:e}", e);
        }
    }

    /// M(q) v by the zero-velocity recursion is the CRBA's M(q) times v, and the difference
    /// IDM(q, 0, v) - IDM(q, 0, 0) (friction and offsets cancel at rest).
    #[test]
    fn mass_times_is_the_mass_matrix_product(seed in any::<u64>()) {
        let model = random_model(seed, true);
        let n = model.dof();
        let (q, _, v) = random_state(seed, n);
        let mut d = Data::new(&model);
        let mut mv = vec![0.0; n];
        mass_times(&model, &mut d, &q, &v, &mut mv);
        let crba = crba_times(&model, &mut d, &q, &v);
        prop_assert!(rel_err(&mv, &crba) < 1e-12, "against the CRBA: {:e}", rel_err(&mv, &crba));
        let zeros = vec![0.0; n];
        let (mut with, mut rest) = (vec![0.0; n], vec![0.0; n]);
        rnea(&model, &mut d, &q, &zeros, &v, Coulomb::Sign, &mut with);
        rnea(&model, &mut d, &q, &zeros, &zeros, Coulomb::Sign, &mut rest);
        let diff: Vec<f64> = with.iter().zip(&rest).map(|(a, b)| a - b).collect();
        prop_assert!(rel_err(&mv, &diff) < 1e-10, "against the IDM: {:e}", rel_err(&mv, &diff));
    }

    /// W_b chi_b = W_st chi_st at states not used to find the base parameters.
    #[test]
    fn base_regressor_reproduces_standard_torque(seed in any::<u64>()) {
        check_base_regressor(seed)?;
    }
}

/// The CRBA's `M(q)` times `v`.
fn crba_times(model: &idim::model::Model, d: &mut Data, q: &[f64], v: &[f64]) -> Vec<f64> {
    let n = model.dof();
    let m = mass_matrix(model, d, q);
    (0..n).map(|i| (0..n).map(|j| m[(i, j)] * v[j]).sum()).collect()
}

/// `mass_times` with a coupled motor (the motor-side TX40's wrist): its `Iam c c'` too.
#[test]
fn mass_times_with_a_coupled_wrist() {
    let cfg = idim::identification::IdentifyConfig::load(repo().join("examples/tx40/identify-real.toml")).unwrap();
    let model = cfg.load_model().unwrap();
    assert_eq!(model.coupled_motors().len(), 1);
    let n = model.dof();
    let mut d = Data::new(&model);
    for seed in 0..10 {
        let (q, _, v) = random_state(900 + seed, n);
        let mut mv = vec![0.0; n];
        mass_times(&model, &mut d, &q, &v, &mut mv);
        let crba = crba_times(&model, &mut d, &q, &v);
        assert!(rel_err(&mv, &crba) < 1e-12, "seed {seed}: {:e}", rel_err(&mv, &crba));
    }
}

/// A robot on which dropping regrouping coefficients below 1e-9 (relative) broke
/// `W_b chi_b = W_st chi_st` by 1.3e-9; found by a random proptest run.
#[test]
fn base_regressor_regression_seed() {
    check_base_regressor(17591175093342783502).unwrap();
}

fn check_base_regressor(seed: u64) -> Result<(), TestCaseError> {
    {
        let model = random_model(seed, true);
        let n = model.dof();
        let base = BaseParameters::compute(&model, &BaseOptions::default()).unwrap();
        let chi = model.standard_parameters();
        let chi_b = base.base_values(&chi);
        let mut d = Data::new(&model);
        let mut std_rows = vec![0.0; n * N_STD * n];
        let mut b_rows = vec![0.0; n * base.rank()];
        for s in 0..5 {
            let (q, qd, qdd) = random_state(seed.wrapping_add(1000 + s), n);
            regressor_into(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut std_rows);
            base.select_columns(&std_rows, n, &mut b_rows);
            for i in 0..n {
                let full: f64 = (0..N_STD * n).map(|c| std_rows[i * N_STD * n + c] * chi[c]).sum();
                let reduced: f64 = (0..base.rank()).map(|c| b_rows[i * base.rank() + c] * chi_b[c]).sum();
                prop_assert!((full - reduced).abs() <= 1e-9 * (1.0 + full.abs()), "{} vs {}", full, reduced);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 96,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261214),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// M(q) is symmetric positive definite and tau(qdd) - tau(0) = M qdd.
    #[test]
    fn mass_matrix_is_spd_and_consistent(seed in any::<u64>()) {
        let model = random_model(seed, true);
        let n = model.dof();
        let (q, qd, qdd) = random_state(seed, n);
        let mut d = Data::new(&model);
        let m = mass_matrix(&model, &mut d, &q).clone();
        prop_assert!((&m - m.transpose()).amax() < 1e-12 * m.amax());
        let eig = nalgebra::SymmetricEigen::new(m.clone());
        prop_assert!(eig.eigenvalues.min() > 0.0);
        let (mut t1, mut t0) = (vec![0.0; n], vec![0.0; n]);
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut t1);
        nonlinear_effects(&model, &mut d, &q, &qd, Coulomb::Sign, &mut t0);
        let mq = &m * nalgebra::DVector::from_column_slice(&qdd);
        for j in 0..n {
            prop_assert!((t1[j] - t0[j] - mq[j]).abs() < 1e-10 * (1.0 + t1[j].abs()));
        }
    }

    /// Forward dynamics inverts inverse dynamics.
    #[test]
    fn forward_dynamics_inverts_inverse_dynamics(seed in any::<u64>()) {
        let model = random_model(seed, true);
        let n = model.dof();
        let (q, qd, qdd) = random_state(seed, n);
        let mut d = Data::new(&model);
        let mut tau = vec![0.0; n];
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        let mut acc = vec![0.0; n];
        forward_dynamics(&model, &mut d, &q, &qd, &tau, Coulomb::Sign, &mut acc).unwrap();
        prop_assert!(rel_err(&acc, &qdd) < 1e-9, "{:?} vs {:?}", acc, qdd);
    }

    /// Without friction, the power qd' tau equals d/dt (kinetic + potential energy).
    #[test]
    fn power_balance_without_friction(seed in any::<u64>()) {
        let model = random_model(seed, false);
        let n = model.dof();
        let (q, qd, qdd) = random_state(seed, n);
        let mut d = Data::new(&model);
        let mut tau = vec![0.0; n];
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        let power: f64 = qd.iter().zip(&tau).map(|(a, b)| a * b).sum();
        // Energy along q(t) = q + qd t + qdd t^2 / 2, differentiated by a 4th-order stencil.
        let h = 1e-3;
        let mut e_at = |t: f64| {
            let qt: Vec<f64> = (0..n).map(|j| q[j] + qd[j] * t + 0.5 * qdd[j] * t * t).collect();
            let vt: Vec<f64> = (0..n).map(|j| qd[j] + qdd[j] * t).collect();
            let (k, u) = energy(&model, &mut d, &qt, &vt);
            k + u
        };
        let de = (-e_at(2.0 * h) + 8.0 * e_at(h) - 8.0 * e_at(-h) + e_at(-2.0 * h)) / (12.0 * h);
        let scale = tau.iter().zip(&qd).map(|(a, b)| (a * b).abs()).sum::<f64>() + 1.0;
        prop_assert!((power - de).abs() < 1e-6 * scale, "power {} vs dE/dt {}", power, de);
    }
}
