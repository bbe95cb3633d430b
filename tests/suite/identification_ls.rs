//! IDIM-LS against the EMPS benchmark's published MATLAB results, on a 6-joint arm with
//! exact and with filtered derivatives, and on bad input.

use crate::common::*;
use idim::dynamics::Coulomb;
use idim::identification::*;
use idim::parameters::{FrictionModel, ParameterModel};
use idim::model::load_model;

fn run(config: &str) -> (Identification, Option<Fit>, ParameterModel, idim::model::Model) {
    let cfg = IdentifyConfig::load(example(config)).unwrap();
    let model = cfg.model.load().unwrap();
    let logged = cfg.options.processing.derivatives == Derivatives::Logged;
    let pm = ParameterModel::with_spec(&model, &cfg.parameters, &cfg.base).unwrap();
    let log = Log::read(&cfg.data[0].positions, &cfg.columns, &cfg.gains, model.dof(), logged).unwrap();
    let id = identify(&model, &pm, &log, &cfg.options).unwrap();
    let val = cfg.validate.first().map(|v| {
        let v = &v.positions;
        let vlog = Log::read(v, &cfg.columns, &cfg.gains, model.dof(), logged).unwrap();
        cross_validate(&model, &pm, &id.solution.values, &vlog, &cfg.options.processing).unwrap()
    });
    (id, val, pm, model)
}

fn within_pct(x: f64, truth: f64, pct: f64) -> bool {
    (x - truth).abs() <= pct / 100.0 * truth.abs()
}

#[test]
fn emps_matches_the_published_matlab_results() {
    let (id, val, _, _) = run("emps/identify.toml");
    let s = &id.solution;
    assert_eq!(id.names, ["M1R", "Fv1", "Fc1", "OFF1"]);
    let published = [(95.1089, 0.1085, 0.01), (203.5034, 1.1460, 0.01), (20.3935, 0.1012, 0.01), (-3.1648, 0.0444, 0.05)];
    for (i, (value, std, tol)) in published.iter().enumerate() {
        assert!(within_pct(s.values[i], *value, *tol), "{}: {} vs {}", id.names[i], s.values[i], value);
        assert!(within_pct(s.std[i], *std, 0.5), "{} sigma: {} vs {}", id.names[i], s.std[i], std);
    }
    assert!((s.condition_number - 25.9883).abs() < 0.01, "cond {}", s.condition_number);
    assert!((id.fit.relative_error_pct - 4.0834).abs() < 0.01, "{}", id.fit.relative_error_pct);
    assert_eq!(id.fit.rows, 2480);
    let val = val.unwrap();
    assert!((val.relative_error_pct - 5.9824).abs() < 0.01, "validation {}", val.relative_error_pct);
    assert!((val.condition_number - 26.0217).abs() < 0.01);
}

#[test]
fn emps_asymmetric_friction_matches_the_published_results() {
    let (id, _, _, _) = run("emps/identify-asymmetric.toml");
    let published = [95.1540, 166.7061, 20.1440, 240.4236, 20.6277];
    for (i, v) in published.iter().enumerate() {
        assert!(within_pct(id.solution.values[i], *v, 0.01), "{}: {} vs {}", id.names[i], id.solution.values[i], v);
    }
    assert!((id.fit.relative_error_pct - 3.1117).abs() < 0.01);
    assert!((id.solution.condition_number - 26.0197).abs() < 0.01);
}

/// Torque predicted by identified values at every logged state (exact q, qd, qdd).
fn predicted_torque_error(pm: &ParameterModel, model: &idim::model::Model, values: &[f64]) -> f64 {
    let table = idim::io::Table::read_csv(data("pinocchio/seed3_dof6/trajectory.csv")).unwrap();
    let traj = idim::io::JointTrajectory::from_table(&table, model.dof()).unwrap();
    let n = model.dof();
    let tau = traj.tau.as_ref().unwrap();
    let mut ws = pm.workspace(model);
    let mut rows = vec![0.0; n * pm.len()];
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..traj.len() {
        traj.state(k, &mut q, &mut qd, &mut qdd);
        pm.rows_into(model, &mut ws, &q, &qd, &qdd, Coulomb::Sign, &mut rows);
        for i in 0..n {
            let p: f64 = (0..pm.len()).map(|c| rows[i * pm.len() + c] * values[c]).sum();
            num += (p - tau[i][k]).powi(2);
            den += tau[i][k].powi(2);
        }
    }
    (num / den).sqrt()
}

#[test]
fn six_joint_arm_from_logged_derivatives_recovers_the_base_parameters() {
    let (id, _, pm, model) = run("seed3_dof6/identify-logged.toml");
    let truth = pm.values_of(&model);
    assert_eq!(id.solution.rank, pm.len(), "every base parameter is excited");
    for (i, (v, t)) in id.solution.values.iter().zip(&truth).enumerate() {
        let err = if *t == 0.0 { v.abs() } else { ((v - t) / t).abs() };
        assert!(err < 1e-6, "{}: {v} vs {t}", pm.names[i]);
    }
    let e = predicted_torque_error(&pm, &model, &id.solution.values);
    assert!(e < 1e-9, "torque relative error {e:e}");
}

#[test]
fn six_joint_arm_from_positions_predicts_the_torque_within_one_percent() {
    let (id, _, pm, model) = run("seed3_dof6/identify.toml");
    let e = predicted_torque_error(&pm, &model, &id.solution.values);
    eprintln!("filtered-derivative IDIM-WLS: torque relative error on the whole run {:.4} %", 100.0 * e);
    assert!(e < 0.01, "torque relative error {e}");
}

fn emps_cfg() -> IdentifyConfig {
    IdentifyConfig::load(example("emps/identify.toml")).unwrap()
}

fn write_csv(name: &str, t: &[f64], q: &[f64], tau: &[f64]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("idim-id-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let mut s = String::from("t,q1,tau1\n");
    for k in 0..t.len() {
        s.push_str(&format!("{},{},{}\n", t[k], q[k], tau[k]));
    }
    std::fs::write(&p, s).unwrap();
    p
}

fn csv_log(path: &std::path::Path) -> idim::Result<Log> {
    Log::read(path, &Default::default(), &Default::default(), 1, false)
}

#[test]
fn bad_logs_are_reported_clearly() {
    let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
    let q: Vec<f64> = t.iter().map(|t| (3.0 * t).sin() * 0.1).collect();
    let tau: Vec<f64> = t.iter().map(|t| (3.0 * t).cos()).collect();
    let mut bad = q.clone();
    bad[700] = f64::NAN;
    let e = csv_log(&write_csv("nan.csv", &t, &bad, &tau)).unwrap_err().to_string();
    assert!(e.contains("`q1`") && e.contains("row 701"), "{e}");
    let mut tb = t.clone();
    tb.swap(10, 11);
    let e = csv_log(&write_csv("order.csv", &tb, &q, &tau)).unwrap_err().to_string();
    assert!(e.contains("not increasing"), "{e}");
    let mut ti = t.clone();
    for v in ti.iter_mut().skip(1000) {
        *v += 0.0005;
    }
    let e = csv_log(&write_csv("irregular.csv", &ti, &q, &tau)).unwrap_err().to_string();
    assert!(e.contains("irregular time stamps at row 1001"), "{e}");
    // A missing MAT variable.
    let mut cfg = emps_cfg();
    cfg.columns.q = Some(vec!["qx".into()]);
    let e = Log::read(&example("emps/DATA_EMPS.mat"), &cfg.columns, &cfg.gains, 1, false).unwrap_err().to_string();
    assert!(e.contains("missing variable `qx`") && e.contains("qm"), "{e}");
    let mut cfg = emps_cfg();
    cfg.gains.tau = Some(vec![config::Gain::Variable("gain".into())]);
    let e = Log::read(&example("emps/DATA_EMPS.mat"), &cfg.columns, &cfg.gains, 1, false).unwrap_err().to_string();
    assert!(e.contains("missing variable `gain`"), "{e}");
}

#[test]
fn too_few_rows_and_unexcited_parameters_are_reported() {
    let model = load_model(example("emps/model.toml")).unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, true).unwrap();
    // 80 samples decimated by 10 and 49 dropped: 4 rows for 4 parameters.
    let t: Vec<f64> = (0..80).map(|k| k as f64 * 1e-3).collect();
    let q: Vec<f64> = t.iter().map(|t| (30.0 * t).sin() * 0.01).collect();
    let tau: Vec<f64> = t.iter().map(|t| (30.0 * t).cos()).collect();
    let log = csv_log(&write_csv("short.csv", &t, &q, &tau)).unwrap();
    let mut cfg = emps_cfg();
    let e = identify(&model, &pm, &log, &cfg.options).unwrap_err().to_string();
    assert!(e.contains("rows after decimation") && e.contains("4 parameters"), "{e}");
    // Constant velocity in one direction: M (no acceleration) is not excited, nor is the
    // Coulomb column distinguishable from the offset.
    let t: Vec<f64> = (0..3000).map(|k| k as f64 * 1e-3).collect();
    let q: Vec<f64> = t.iter().map(|t| 0.05 * t).collect();
    let tau: Vec<f64> = t.iter().map(|_| 30.0).collect();
    let log = csv_log(&write_csv("ramp.csv", &t, &q, &tau)).unwrap();
    cfg.options.processing.drop_end = Some(49);
    let id = identify(&model, &pm, &log, &cfg.options).unwrap();
    let s = &id.solution;
    assert!(s.rank < 4, "rank {}", s.rank);
    let unexcited: Vec<&str> = (0..4).filter(|&i| !s.excited[i]).map(|i| id.names[i].as_str()).collect();
    assert!(unexcited.contains(&"M1R"), "{unexcited:?}");
    assert!(s.values.iter().chain(&s.std).all(|v| v.is_finite()));
    for i in 0..4 {
        if !s.excited[i] {
            assert!(s.std_pct(i).is_none(), "no %sigma for an unexcited parameter");
        }
    }
}

#[test]
fn velocity_dead_band_leaves_out_rows_near_rest_and_is_checked() {
    let cfg0 = emps_cfg();
    let model = cfg0.model.load().unwrap();
    let pm = ParameterModel::with_spec(&model, &cfg0.parameters, &cfg0.base).unwrap();
    let log = Log::read(&cfg0.data[0].positions, &cfg0.columns, &cfg0.gains, 1, false).unwrap();
    let all = identify(&model, &pm, &log, &cfg0.options).unwrap();
    let mut cfg = emps_cfg();
    cfg.options.processing.min_velocity = Some(0.01.into());
    let band = identify(&model, &pm, &log, &cfg.options).unwrap();
    let obs = &band.observation;
    let used = obs.used.iter().filter(|u| **u).count();
    assert!(used < obs.used.len() && used > obs.used.len() / 2, "{used} of {}", obs.used.len());
    assert_eq!(band.fit.rows, used);
    // Rows left out are zero, and are not counted in the degrees of freedom.
    for (r, u) in obs.used.iter().enumerate() {
        if !u {
            assert!(obs.y[r] == 0.0 && obs.w.dense().unwrap().row(r).iter().all(|v| *v == 0.0));
        }
    }
    // The mass hardly moves (its information is in the motion); the friction pair changes,
    // as the rest rows carried sign(qd) of a velocity that is only noise.
    assert!(within_pct(band.solution.values[0], all.solution.values[0], 1.0), "{} vs {}", band.solution.values[0], all.solution.values[0]);
    for (v, word) in [(-1.0, "min_velocity"), (f64::NAN, "min_velocity"), (10.0, "dead band")] {
        cfg.options.processing.min_velocity = Some(v.into());
        let e = identify(&model, &pm, &log, &cfg.options).unwrap_err().to_string();
        assert!(e.contains(word), "{v}: {e}");
    }
}

#[test]
fn hold_midpoint_removes_the_half_period_bias_of_a_digital_controllers_log() {
    // A closed-loop EMPS log (CTC with the true parameters, sticking plant, no noise): the
    // logged torque is held over each period, and pairing it with the state at t_k biases M
    // by about Fv T / 2 = 0.1 kg.
    use idim::simulation::{simulate, Scenario};
    let text = std::fs::read_to_string(example("emps/ilic.toml")).unwrap()
        .replace("\"paper-plant.toml\"", &format!("\"{}\"", example("emps/paper-plant.toml").display()))
        .replace("initial = { M1R = 100.0 }", "initial = \"true\"\nedot = \"error-difference\"")
        .replace("duration = 105.4", "duration = 24.8")
        .replace("plant_friction = { kind = \"smooth\", alpha = 1000.0 }", "plant_friction = { kind = \"sign\" }")
        .replace("substeps = 2", "substeps = 20");
    let text = text.split("[ilic]").next().unwrap().to_string();
    let s = Scenario::from_toml_str(&text).unwrap();
    let log = simulate(&s).unwrap();
    let model = load_model(example("emps/paper-plant.toml")).unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, false).unwrap();
    let w = Log { source: "closed loop".into(), t: log.t.clone(), dt: 1e-3, q: log.q.clone(), qd: None, qdd: None, tau: log.tau.clone(), jitter: None };
    let mut cfg = emps_cfg();
    cfg.parameters.drive.off = false;
    cfg.options.processing.min_velocity = Some(0.02.into());
    let m_err = |cfg: &IdentifyConfig| (identify(&model, &pm, &w, &cfg.options).unwrap().solution.values[0] - 95.0) / 95.0;
    let plain = m_err(&cfg);
    cfg.options.processing.hold_midpoint = true;
    let mid = m_err(&cfg);
    // Measured: 1.53e-3 at t_k, 8.6e-4 at t_k + T/2 (the rest is the derivative estimation at
    // the acceleration steps, and does not depend on the position cut-off between 100 and
    // 300 Hz). The shift removes at least half of the predicted Fv T / (2 M) = 1.05e-3.
    let predicted = 200.0 * 1e-3 / (2.0 * 95.0);
    assert!(plain > predicted && plain - mid > 0.5 * predicted && mid > 0.0, "M bias: {plain:.2e} at t_k, {mid:.2e} at t_k + T/2");
}

#[test]
fn known_parameters_are_subtracted_and_the_rest_still_identified_exactly() {
    // The 6-joint arm from exact derivatives, with Fv1 and the mass of link 6 given: their
    // torque leaves Y, their columns leave W, and the other parameters come out exact.
    let mut cfg = IdentifyConfig::load(example("seed3_dof6/identify-logged.toml")).unwrap();
    let model = cfg.model.load().unwrap();
    let (fv1, m6) = (model.joint(0).params.0[11], model.joint(5).params.0[9]);
    cfg.parameters.known = vec![("Fv1".into(), fv1), ("M6".into(), m6)];
    let r = idim::identification::run(&cfg).unwrap();
    let truth = r.parameters.values_of(&model);
    assert!(!r.parameters.names.iter().any(|n| n == "Fv1"));
    for (i, (v, t)) in r.identification.solution.values.iter().zip(&truth).enumerate() {
        let err = if *t == 0.0 { v.abs() } else { ((v - t) / t).abs() };
        assert!(err < 1e-6, "{}: {v} vs {t}", r.parameters.names[i]);
    }
    // A wrong known value is not absorbed silently: the fit degrades.
    cfg.parameters.known = vec![("Fv1".into(), fv1 + 1.0)];
    assert!(idim::identification::run(&cfg).unwrap().identification.fit.relative_error_pct > 1e-3);
}

#[test]
fn collinear_columns_on_this_log_are_reported_with_the_combination_they_are_confounded_with() {
    // An exponential motion: qdd = a qd, so the mass and viscous columns are collinear; the
    // velocity never changes sign, so the Coulomb and offset columns are too. Before, M1R came
    // out at -0.21 with %σ 11.6 from the differentiation's round-off.
    let model = load_model(example("emps/model.toml")).unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, true).unwrap();
    let a = 0.5;
    let t: Vec<f64> = (0..4000).map(|k| k as f64 * 1e-3).collect();
    let q: Vec<f64> = t.iter().map(|t| 0.01 * (a * t).exp()).collect();
    let tau: Vec<f64> = t.iter().map(|t| 95.0 * 0.01 * a * a * (a * t).exp() + 200.0 * 0.01 * a * (a * t).exp() + 20.0 - 3.0).collect();
    let log = csv_log(&write_csv("exp.csv", &t, &q, &tau)).unwrap();
    let mut cfg = emps_cfg();
    cfg.options.processing.drop_end = Some(49);
    let id = identify(&model, &pm, &log, &cfg.options).unwrap();
    let s = &id.solution;
    assert_eq!(s.rank, 2, "two combinations are identifiable");
    assert_eq!(s.confounded.len(), 2, "{:?}", s.confounded);
    for (d, with) in &s.confounded {
        assert_eq!(with.len(), 1, "{}: {with:?}", id.names[*d]);
        let (k, c) = with[0];
        // The kept parameter estimates its own value plus c times the confounded one.
        let truth = [95.0, 200.0, 20.0, -3.0];
        let expected = truth[k] + c * truth[*d];
        assert!((s.values[k] - expected).abs() < 1e-2 * expected.abs(), "{}: {} vs {expected} ({} + {c} {})", id.names[k], s.values[k], id.names[k], id.names[*d]);
    }
    let (code, out, err) = idim_cli(&["identify", &{
        let p = std::env::temp_dir().join(format!("idim-exp-{}.toml", std::process::id()));
        std::fs::write(&p, format!("model = \"{}\"\ndata = \"{}\"\n[columns]\nq = [\"q1\"]\ntau = [\"tau1\"]\n[processing]\nlowpass_cutoff = 100.0\ndrop_start = 49\ndrop_end = 49\ndecimate = 10\nmin_velocity = 0.0\n", example("emps/model.toml").display(), std::env::temp_dir().join(format!("idim-id-{}", std::process::id())).join("exp.csv").display())).unwrap();
        p.display().to_string()
    }]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("is confounded with other parameters on this log") && out.contains("estimates"), "{out}");
}

#[test]
fn wls_weights_every_row_outside_the_dead_band() {
    // Rows left out by the dead band used to shift the weighting loop, leaving the last rows of
    // the stacked system (joint 6's) unweighted.
    let mut cfg = IdentifyConfig::load(example("seed3_dof6/identify.toml")).unwrap();
    cfg.options.processing.min_velocity = Some(0.05.into());
    let r = idim::identification::run(&cfg).unwrap();
    let truth = r.parameters.values_of(&r.model);
    for (i, n) in r.parameters.names.iter().enumerate() {
        if n.starts_with("Fv") || n.starts_with("Fc") {
            let (v, t) = (r.identification.solution.values[i], truth[i]);
            assert!(((v - t) / t).abs() < 0.02, "{n}: {v} vs {t}");
        }
    }
    let obs = &r.identification.observation;
    assert!(obs.used.iter().filter(|u| !**u).count() > 0, "the dead band leaves rows out");
}

#[test]
fn decimation_by_100_and_more_stays_stable() {
    // In transfer-function form the order-8 Chebyshev filter's poles left the unit circle near
    // r = 100: M 86.5 at r = 100, M1R -1423 (error norm 6.5e122) at r = 150.
    let model = load_model(example("emps/model.toml")).unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, true).unwrap();
    let cfg0 = emps_cfg();
    let log = Log::read(&cfg0.data[0].positions, &cfg0.columns, &cfg0.gains, 1, false).unwrap();
    for r in [100, 150] {
        let mut cfg = emps_cfg();
        cfg.options.processing.decimate = Some(r);
        let id = identify(&model, &pm, &log, &cfg.options).unwrap();
        let m = id.solution.values[0];
        eprintln!("decimate {r}: M1R {m:.3}, relative error {:.3} %", id.fit.relative_error_pct);
        assert!((m - 95.1).abs() < 0.02 * 95.1 && id.fit.relative_error_pct < 6.0 && id.fit.error_norm.is_finite(), "r = {r}: M1R {m}");
    }
}

#[test]
fn the_filters_end_transient_is_dropped_by_default() {
    // A simulated planar2 log with a 20 Hz cut-off: with drop_end = 0 (the old default) the
    // end transient of filtfilt gave ZZ1R = 0.155 (truth 0.594) at %σ 3.6.
    use idim::simulation::{simulate, Scenario};
    let log = simulate(&Scenario::load(example("planar2/scenario.toml")).unwrap()).unwrap();
    let dir = std::env::temp_dir().join(format!("idim-p2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    log.to_table("planar2").write_csv(dir.join("p2.csv")).unwrap();
    let text = format!("model = \"{}\"\ndata = \"p2.csv\"\n[processing]\nlowpass_cutoff = 20.0\n", example("planar2/model.toml").display());
    let r = idim::identification::run(&IdentifyConfig::parse(&text, &dir).unwrap()).unwrap();
    let i = r.parameters.names.iter().position(|n| n == "ZZ1R").unwrap();
    let (v, t) = (r.identification.solution.values[i], r.parameters.values_of(&r.model)[i]);
    assert!(((v - t) / t).abs() < 0.01, "ZZ1R {v} vs {t}");
    let mut old = IdentifyConfig::parse(&text, &dir).unwrap();
    old.options.processing.drop_start = Some(49);
    old.options.processing.drop_end = Some(0);
    old.options.processing.decimate = Some(10);
    let v_old = idim::identification::run(&old).unwrap().identification.solution.values[i];
    assert!(((v_old - t) / t).abs() > 0.3, "the old settings are what failed: {v_old}");
}
