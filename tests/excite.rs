//! Optimal exciting trajectories (`idim excite`) and the regressor's tangent they rely on.

mod common;

use common::{random_model, random_state};
use idim::dynamics::{regressor_into, regressor_tangent_into, Coulomb, Data, TangentData};
use idim::model::{ModelSource, Transmission};

/// Central differences of the regressor along a direction, step `h`.
fn central(model: &idim::model::Model, s: [&[f64]; 3], d: [&[f64]; 3], coulomb: Coulomb, h: f64) -> Vec<f64> {
    let n = model.dof();
    let mut data = Data::new(model);
    let shift = |x: &[f64], dx: &[f64], e: f64| x.iter().zip(dx).map(|(a, b)| a + e * b).collect::<Vec<_>>();
    let (mut p, mut m) = (vec![0.0; n * model.n_std()], vec![0.0; n * model.n_std()]);
    regressor_into(model, &mut data, &shift(s[0], d[0], h), &shift(s[1], d[1], h), &shift(s[2], d[2], h), coulomb, &mut p);
    regressor_into(model, &mut data, &shift(s[0], d[0], -h), &shift(s[1], d[1], -h), &shift(s[2], d[2], -h), coulomb, &mut m);
    p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

fn check_tangent(model: &idim::model::Model, seed: u64) {
    let n = model.dof();
    let (q, qd, qdd) = random_state(seed, n);
    let (dq, dqd, dqdd) = random_state(seed + 1000, n);
    let coulomb = Coulomb::Smooth { alpha: 3.0 };
    let mut data = Data::new(model);
    let mut tan = TangentData::new(model);
    let mut out = vec![0.0; n * model.n_std()];
    regressor_tangent_into(model, &mut data, &mut tan, [&q, &qd, &qdd], [&dq, &dqd, &dqdd], coulomb, &mut out);
    let fd = central(model, [&q, &qd, &qdd], [&dq, &dqd, &dqdd], coulomb, 1e-5);
    let scale = fd.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = out.iter().zip(&fd).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
    assert!(err < 1e-7, "model {} seed {seed}: tangent off by {err:.2e} (relative)", model.name);
}

#[test]
fn regressor_tangent_matches_central_differences_on_random_robots() {
    for seed in 0..60 {
        check_tangent(&random_model(seed, true), seed);
    }
}

#[test]
fn regressor_tangent_matches_central_differences_with_a_coupled_wrist() {
    let tx40 = ModelSource::Example("tx40".into()).load().unwrap();
    let t = Transmission::new(&[32.0, 32.0, 45.0, -48.0, 45.0, 32.0], &[[6.0, 5.0, 32.0]], None, "transmission").unwrap();
    let coupled = tx40.with_transmission(Some(t)).unwrap();
    assert!(!coupled.coupled_motors().is_empty());
    for seed in 0..10 {
        check_tangent(&coupled, seed);
    }
}
