//! `--write-model` writes what was identified: the written robot's full inverse dynamics
//! (every standard parameter, drive terms included) equals the identified torque model
//! (`W chi` plus the known parameters' torque) for every drive choice and with known
//! parameters. The drive terms a parameter set leaves out are zero in the written file: the
//! identified torques hold none of them.

use crate::common::*;
use idim::dynamics::{rnea, Coulomb, Data};
use idim::identification::model_out::{identified_model, write_model};
use idim::identification::{run, IdentifyConfig};
use idim::parameters::RowsWorkspace;

/// The 6-joint arm's model file with every drive term non-zero (rotor inertia 0.02, friction,
/// offset): a written model that kept a left-out term at the prior's value is then wrong.
fn prior_with_drive_terms() -> std::path::PathBuf {
    use idim::model::{params::idx, N_STD};
    let m = idim::model::load_model(data("pinocchio/seed3_dof6/model.toml")).unwrap();
    let mut chi = m.standard_parameters();
    for j in 0..m.dof() {
        chi[j * N_STD + idx::IA] = 0.02;
        chi[j * N_STD + idx::FV] = 0.3 + 0.1 * j as f64;
        chi[j * N_STD + idx::FC] = 0.2;
        chi[j * N_STD + idx::OFF] = 0.05;
    }
    let path = std::env::temp_dir().join(format!("idim-model-out-prior-{}.toml", std::process::id()));
    std::fs::write(&path, idim::model::model_to_toml_string(&m.with_standard_parameters(&chi).unwrap()).unwrap()).unwrap();
    path
}

/// The largest difference between the written model's torque and the identified torque
/// model over the log's states, relative to the largest torque.
fn written_against_identified(tweak: &str) -> f64 {
    let base = std::fs::read_to_string(example("seed3_dof6/identify-logged.toml")).unwrap();
    let dir = example("seed3_dof6");
    let mut cfg = IdentifyConfig::parse(&format!("{base}\n{tweak}"), &dir).unwrap();
    cfg.model = idim::model::ModelSource::File(prior_with_drive_terms());
    let r = run(&cfg).unwrap();
    let m = identified_model(&r).unwrap();
    let path = std::env::temp_dir().join(format!("idim-model-out-{}-{}.toml", std::process::id(), tweak.len()));
    write_model(&path, &m).unwrap();
    let back = idim::model::load_model(&path).unwrap();
    let log = idim::identification::read_experiments(&cfg, &r.model, &cfg.data).unwrap().remove(0);
    let (n, pm, values) = (r.model.dof(), &r.parameters, r.identification.values());
    let (mut ws, mut data) = (RowsWorkspace::new(&r.model), Data::new(&back));
    let (mut rows, mut tau) = (vec![0.0; n * pm.len()], vec![0.0; n]);
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let (qd, qdd) = (log.qd.as_ref().unwrap(), log.qdd.as_ref().unwrap());
    for k in (0..log.len()).step_by(7) {
        let at = |x: &Vec<Vec<f64>>| (0..n).map(|j| x[j][k]).collect::<Vec<_>>();
        let (q, v, a) = (at(&log.q), at(qd), at(qdd));
        pm.rows_into(&r.model, &mut ws, &q, &v, &a, Coulomb::Sign, &mut rows);
        rnea(&back, &mut data, &q, &v, &a, Coulomb::Sign, &mut tau);
        for j in 0..n {
            let identified: f64 = (0..pm.len()).map(|c| rows[j * pm.len() + c] * values[c]).sum::<f64>() + ws.known_torque()[j];
            worst = worst.max((tau[j] - identified).abs());
            scale = scale.max(identified.abs());
        }
    }
    worst / scale
}

#[test]
fn the_written_model_reproduces_the_identified_torques_for_every_drive_choice() {
    for tweak in [
        "",
        "drive = { Ia = false }",
        "drive = { Fv = false }",
        "drive = { Fc = false }",
        "drive = { OFF = false }",
        "drive = { Ia = false, Fv = false, Fc = false, OFF = false }",
        "[[estimation.joint]]\njoint = 2\nIa = false\nFc = false",
        "[known]\nM6 = 0.3\nFv1 = 0.5",
    ] {
        let e = written_against_identified(tweak);
        assert!(e < 1e-9, "{tweak:?}: the written model's torque is {e:e} off the identified one");
    }
}
