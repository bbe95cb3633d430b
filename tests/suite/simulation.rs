//! Closed-loop simulation: CTC tracking, the eq. 19 bound under mismatch, integrator
//! convergence, energy balance, divergence errors, and the digital twin of the real EMPS run.

use crate::common::*;
use idim::dynamics::{energy, Data};
use idim::simulation::*;

fn emps_scenario(edits: &[(&str, &str)]) -> Scenario {
    let mut text = std::fs::read_to_string(example("emps/scenario.toml")).unwrap();
    text = text.replace("\"paper-plant.toml\"", &format!("\"{}\"", example("emps/paper-plant.toml").display()));
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    Scenario::from_toml_str(&text).unwrap()
}

fn max_error(log: &SimLog) -> f64 {
    log.q[0].iter().zip(&log.qr[0]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

#[test]
fn ctc_with_true_parameters_tracks_at_the_discretization_level() {
    // Backward-difference e_dot lags by T/2: a steady error ~ Kv T qdd_r / (2 Kp) = 14 µm at
    // 2.5 m/s^2; with e_dot from the error difference the lag cancels and what remains comes
    // from the zero-order hold (torque from qdd_r(t_k) held while the bang-bang acceleration
    // switches inside the period): measured 1.8e-5 m and 7.8e-6 m.
    let base = [("duration = 62.0", "duration = 12.4"), ("initial = { M1R = 100.0 }", "initial = \"true\"")];
    let backward = max_error(&simulate(&emps_scenario(&base)).unwrap());
    let mut edits = base.to_vec();
    edits.push(("edot = \"backward\"", "edot = \"error-difference\""));
    let errdiff = max_error(&simulate(&emps_scenario(&edits)).unwrap());
    eprintln!("true parameters: max |e| backward {backward:.3e} m, error-difference {errdiff:.3e} m");
    assert!(backward < 3e-5, "{backward}");
    assert!(errdiff < 1e-5 && errdiff < 0.5 * backward, "{errdiff}");
}

#[test]
fn mismatch_keeps_the_error_bounded_and_growing_with_the_mismatch() {
    let errs: Vec<f64> = ["100.0", "110.0", "130.0"]
        .iter()
        .map(|m| max_error(&simulate(&emps_scenario(&[("duration = 62.0", "duration = 12.4"), ("M1R = 100.0", &format!("M1R = {m}"))])).unwrap()))
        .collect();
    eprintln!("M_hat 100/110/130, no friction estimates: max |e| {errs:?}");
    assert!(errs[0] < errs[1] && errs[1] < errs[2], "{errs:?}");
    assert!(errs[2] < 2e-4, "bounded: {errs:?}");
}

#[test]
fn halving_the_plant_step_changes_a_10s_emps_run_little() {
    let run = |friction: &str, subs: usize| {
        let s = emps_scenario(&[
            ("duration = 62.0", "duration = 10.0"),
            ("substeps = 10", &format!("substeps = {subs}")),
            ("plant_friction = { kind = \"smooth\", alpha = 1000.0 }", friction),
        ]);
        simulate(&s).unwrap().q_true[0].clone()
    };
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let smooth = "plant_friction = { kind = \"smooth\", alpha = 1000.0 }";
    let d_smooth = diff(&run(smooth, 2), &run(smooth, 4));
    let sign = "plant_friction = { kind = \"sign\" }";
    let d_sign = diff(&run(sign, 10), &run(sign, 20));
    eprintln!("halving the step: smooth (2 -> 4 sub-steps) {d_smooth:.2e} m, sticking (10 -> 20) {d_sign:.2e} m");
    assert!(d_smooth < 1e-9, "{d_smooth}");
    assert!(d_sign < 1e-6, "{d_sign}");
}

#[test]
fn frictionless_free_motion_conserves_energy() {
    let model = idim::model::load_model(example("planar2/model.toml")).unwrap();
    let mut chi = model.standard_parameters();
    for (c, v) in chi.iter_mut().enumerate() {
        if c % 14 >= 11 {
            *v = 0.0;
        }
    }
    let model = model.with_standard_parameters(&chi).unwrap();
    let mut plant = Plant::new(&model, PlantFriction::Smooth { alpha: 1.0 }, 4, &[0.3, -0.5]).unwrap();
    plant.qd.copy_from_slice(&[1.0, -2.0]);
    let mut d = Data::new(&model);
    let e0 = { let (k, u) = energy(&model, &mut d, &plant.q, &plant.qd); k + u };
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        plant.step(&[0.0, 0.0], 1e-3).unwrap();
        let (k, u) = energy(&model, &mut d, &plant.q, &plant.qd);
        worst = worst.max((k + u - e0).abs());
    }
    eprintln!("energy drift over 2 s (RK4, 0.25 ms): {worst:.2e} J of {e0:.3} J");
    assert!(worst < 1e-6 * e0.abs().max(1.0), "{worst}");
}

#[test]
fn a_diverging_robot_stops_with_an_error_naming_time_and_joint() {
    // omega = 2 pi 400 rad/s at 1 kHz is far beyond what the sampled loop can hold.
    let s = emps_scenario(&[("omega = 125.66370614359172", "omega = 2513.0")]);
    let e = simulate(&s).unwrap_err().to_string();
    assert!(e.contains("t = ") && e.contains("joint 1") && e.contains("diverged"), "{e}");
}

fn rel_pct(a: &[f64], b: &[f64]) -> f64 {
    100.0 * rel_norm_err(a, b)
}

#[test]
fn digital_twin_reproduces_the_measured_emps_run() {
    let s = Scenario::load(example("emps/twin.toml")).unwrap();
    let log = simulate(&s).unwrap();
    let mat = idim::io::MatFile::read(example("emps/DATA_EMPS.mat")).unwrap();
    let n = log.t.len();
    let qm = &mat.var("qm").unwrap().data[..n];
    let g = mat.scalar("gtau").unwrap();
    let force: Vec<f64> = mat.var("vir").unwrap().data[..n].iter().map(|v| g * v).collect();
    let vel = |q: &[f64]| idim::signal::central_difference(q, 1e-3);
    let (pe, ve, fe) = (rel_pct(&log.q[0], qm), rel_pct(&vel(&log.q[0]), &vel(qm)), rel_pct(&log.tau[0], &force));
    eprintln!("digital twin: position {pe:.4} %, velocity {ve:.4} %, force {fe:.3} % (published 0.0138, 0.229, 5.85)");
    // Within a factor of two of the published figures, or better.
    assert!(pe < 2.0 * 0.0138 && ve < 2.0 * 0.229 && fe < 2.0 * 5.85, "{pe} {ve} {fe}");
    assert!(fe > 0.5 * 5.85, "the force error reflects unmodelled effects, it cannot vanish: {fe}");
}

#[test]
fn the_log_is_readable_by_identify_and_payload_events_change_the_plant() {
    let s = emps_scenario(&[
        ("duration = 62.0", "duration = 12.4"),
        ("initial = { M1R = 100.0 }", "initial = \"true\"\n\n[[event]]\nt = 6.2\njoint = 1\nmass = 10.0"),
    ]);
    let plant = s.plant.load().unwrap();
    let mut sim = Simulation::new(&s, &plant, s.controller.build(&plant, 1.0 / s.rate).unwrap()).unwrap();
    sim.run(|_, _| {}).unwrap();
    assert!((sim.robot.plant_model.joint(0).params.0[9] - 105.0).abs() < 1e-12);
    let dir = std::env::temp_dir().join(format!("idim-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("log.csv");
    sim.log.to_table("log").write_csv(&csv).unwrap();
    let t = idim::io::Table::read_csv(&csv).unwrap();
    for c in ["t", "qr1", "qdr1", "qddr1", "q1", "tau1", "u1"] {
        assert!(t.has(c), "{c}");
    }
    assert_eq!(t.rows(), 12400);
}
