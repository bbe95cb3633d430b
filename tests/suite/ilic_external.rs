//! IDIM-ILIC built for an external plant (no scenario): from a model, any trajectory and the
//! loop's settings; it starts from the model's parameters and keeps those no window updates.

use idim::ilic::{IlicController, IlicSettings, PlantLoop};
use idim::model::load_model;
use idim::parameters::{FrictionModel, ParameterModel};
use idim::trajectory::{Fourier, Trajectory};

fn setup(ilic: IlicSettings) -> PlantLoop {
    PlantLoop { rate: 1000.0, omega: 20.0, xi: 1.0, alpha: 1000.0, torque_limit: Vec::new(), ilic }
}

#[test]
fn the_controller_starts_from_the_model_and_keeps_what_no_window_updates() {
    let model = load_model(crate::common::example("tx40/model.toml")).unwrap();
    let reference = Fourier::exciting(&model, 2.0 * std::f64::consts::PI / 4.0, 3, 2, 0.5).unwrap();
    let ilic = IlicSettings { t_obs: Some(2.0), keep_every: 0.005, ..IlicSettings::default() };
    let mut c = IlicController::for_plant(&model, Box::new(reference.clone()), &setup(ilic)).unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, false).unwrap();
    let chi0 = pm.values_of(&model);
    assert_eq!(c.estimates().1, chi0.as_slice(), "chi_hat^0 is the model's own");
    assert!(chi0.iter().filter(|v| **v != 0.0).count() > chi0.len() / 2);
    let n = model.dof();
    let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut updated = vec![false; chi0.len()];
    for k in 0..4000 {
        let t = k as f64 * 1e-3;
        reference.eval(t, &mut q, &mut qd, &mut qdd);
        if c.step(t, &q, &mut tau) {
            let w = c.update().unwrap();
            assert!(w.error.is_none(), "{:?}", w.error);
            updated.iter_mut().zip(&w.updated).for_each(|(a, b)| *a |= b);
        }
    }
    let chi = c.estimates().1;
    let kept: Vec<usize> = (0..chi.len()).filter(|&i| !updated[i]).collect();
    assert!(!kept.is_empty() && kept.len() < chi.len(), "{} kept of {}", kept.len(), chi.len());
    for i in kept {
        assert_eq!(chi[i], chi0[i], "{} was not updated", c.estimates().0[i]);
    }
}

#[test]
fn a_loop_that_cannot_run_is_refused_by_setting() {
    let model = load_model(crate::common::example("tx40/model.toml")).unwrap();
    let reference = || Box::new(Fourier::exciting(&model, 1.0, 3, 2, 0.5).unwrap()) as Box<dyn Trajectory>;
    let cases: Vec<(PlantLoop, &str)> = vec![
        (PlantLoop { rate: 0.0, ..setup(IlicSettings::default()) }, "rate"),
        (PlantLoop { omega: f64::NAN, ..setup(IlicSettings::default()) }, "omega"),
        (PlantLoop { torque_limit: vec![10.0; 2], ..setup(IlicSettings::default()) }, "`torque_limit`: 2 values"),
        (setup(IlicSettings { sigma_max: -1.0, ..IlicSettings::default() }), "ilic.sigma_max"),
        (setup(IlicSettings { swap_delay: -0.01, ..IlicSettings::default() }), "ilic.swap_delay"),
        (setup(IlicSettings { swap_delay: f64::NAN, ..IlicSettings::default() }), "ilic.swap_delay"),
        (setup(IlicSettings { swap_delay: f64::INFINITY, ..IlicSettings::default() }), "ilic.swap_delay"),
    ];
    for (s, key) in cases {
        let e = IlicController::for_plant(&model, reference(), &s).err().expect("refused").to_string();
        assert!(e.contains(key), "{key}: {e}");
    }
    let planar = idim::model::example_model("planar2").unwrap().unwrap();
    let e = IlicController::for_plant(&planar, reference(), &setup(IlicSettings::default())).err().expect("refused").to_string();
    assert!(e.contains("`reference`: 6 joints, the model has 2"), "{e}");
}
