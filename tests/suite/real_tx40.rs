//! The real TX40 log (FIGAROH examples, copied in examples/tx40/real/): motor-side positions
//! and torques in two files, no time column, 5 kHz, a coupled wrist; identified from the URDF
//! with the transmission given in the config.

use crate::common::*;
use idim::dynamics::{rnea, Coulomb, Data};
use idim::identification::model_out::{identified_model, write_model};
use idim::identification::{joint_states, read_experiments, run, IdentifyConfig};
use idim::model::load_model;
use idim::parameters::ParameterModel;

fn tx40() -> (IdentifyConfig, idim::identification::IdentifyRun) {
    let cfg = IdentifyConfig::load(example("tx40/identify-real.toml")).unwrap();
    let r = run(&cfg).unwrap();
    (cfg, r)
}

#[test]
fn the_real_tx40_log_identifies_with_its_coupled_wrist() {
    let (_, r) = tx40();
    let id = &r.identification;
    assert_eq!(id.names.len(), 61, "58 base parameters and motor 6's Iam6, Fvm6, Fcm6");
    let err = |j: usize| id.fit.per_joint[j].relative_error_pct;
    eprintln!("TX40: {:.2} % overall, joints 5 and 6 {:.2} % and {:.2} %", id.fit.relative_error_pct, err(4), err(5));
    // Without the coupling the same processing gives 12 % and 50 % / 32 % on joints 5 / 6.
    assert!(id.fit.relative_error_pct <= 8.5 && err(4) <= 15.0 && err(5) <= 15.0);
    // Motor 6's rotor inertia and friction against FIGAROH's values for this log.
    let value = |name: &str| id.solution.values[id.names.iter().position(|n| n == name).unwrap()];
    for (name, figaroh) in [("Iam6", 0.00964), ("Fvm6", 0.616), ("Fcm6", 1.95)] {
        let v = value(name);
        eprintln!("{name}: {v:.5} (FIGAROH {figaroh})");
        assert!((v - figaroh).abs() <= 0.25 * figaroh, "{name} = {v} against {figaroh}");
    }
}

#[test]
fn the_written_tx40_model_reproduces_the_identified_torques() {
    let (cfg, r) = tx40();
    let m = identified_model(&r).unwrap();
    // W_st chi_st = W_b chi_b: the written standard set has the identified base values...
    let s = &r.identification.solution;
    let back = r.parameters.values_of(&m.model);
    for (i, (a, b)) in back.iter().zip(&s.values).enumerate() {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-6), "{}: {a} vs {b}", r.parameters.names[i]);
    }
    // ... and its inverse dynamics equals W_b chi_b at the log's states, as TOML and as URDF.
    let dir = std::env::temp_dir().join(format!("idim-tx40-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let logs = read_experiments(&cfg, &r.model, &cfg.data).unwrap();
    let (q, qd, qdd) = joint_states(&logs[0], &cfg.options.processing).unwrap();
    let pm: &ParameterModel = &r.parameters;
    let mut ws = pm.workspace(&r.model);
    let n = 6;
    let mut rows = vec![0.0; n * pm.len()];
    for ext in ["toml", "urdf"] {
        let path = dir.join(format!("tx40-identified.{ext}"));
        write_model(&path, &m).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("carried by") && text.contains("NOT PHYSICALLY CONSISTENT"), "{ext}: the notes say which parameters carry the values and what is not consistent");
        let written = load_model(&path).unwrap();
        let mut d = Data::new(&written);
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for k in (1000..40000).step_by(997) {
            let (a, b, c): (Vec<f64>, Vec<f64>, Vec<f64>) = ((0..n).map(|j| q[j][k]).collect(), (0..n).map(|j| qd[j][k]).collect(), (0..n).map(|j| qdd[j][k]).collect());
            let mut tau = vec![0.0; n];
            rnea(&written, &mut d, &a, &b, &c, Coulomb::Sign, &mut tau);
            pm.rows_into(&r.model, &mut ws, &a, &b, &c, Coulomb::Sign, &mut rows);
            for i in 0..n {
                let wchi: f64 = (0..pm.len()).map(|c| rows[i * pm.len() + c] * s.values[c]).sum();
                worst = worst.max((tau[i] - wchi).abs());
                scale = scale.max(wchi.abs());
            }
        }
        assert!(worst <= 1e-9 * scale, "{ext}: |IDM - W chi| {worst:e} of {scale}");
    }
}
