//! A log whose decimated observation matrix `W` exceeds `processing.observation_memory_mib`
//! is identified without `W`: its rows go through the QR block by block, each joint's
//! triangular factor is kept, and the estimate `W chi` comes from one more pass. Everything
//! the identification reports must agree with the run that holds `W` to round-off: the
//! values and their `%sigma`, the fit (per joint, per experiment), the estimate and
//! residual the report plots, the cross-validation, the consistent (LMI) estimate. On the
//! real TX40 log (coupled wrist, dead band, LMI, validation), on EMPS (MATLAB's std), and on
//! a simulated 6-joint log with a known parameter, a torque delay, IDIM-WLS and the
//! section filter.

use idim::identification::{run, Fit, IdentifyConfig, IdentifyRun};
use std::path::Path;

fn config(example: &str, edit: impl Fn(&str) -> String) -> IdentifyConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(example);
    let text = edit(&std::fs::read_to_string(&path).unwrap());
    IdentifyConfig::parse(&text, path.parent().unwrap()).unwrap()
}

/// The run with `W` whole, and the one with `W` factored (series in blocks too).
fn both(example: &str, edit: impl Fn(&str) -> String) -> (IdentifyRun, IdentifyRun) {
    let cfg = config(example, edit);
    let dense = run(&cfg).unwrap();
    let mut f = cfg.clone();
    // W never held, the series in blocks too.
    f.options.processing.observation_memory_mib = 0;
    f.options.processing.series_memory_mib = 1;
    let factored = run(&f).unwrap();
    assert!(dense.identification.observation.w.dense().is_some(), "{example}: W held");
    assert!(factored.identification.observation.w.dense().is_none(), "{example}: W factored");
    (dense, factored)
}

fn close(a: f64, b: f64, scale: f64, tol: f64, what: &str) {
    // Equal values agree, infinities included (a validation W with a column the dead band
    // zeroes has an infinite condition number either way).
    assert!(a == b || (a - b).abs() <= tol * scale.max(f64::MIN_POSITIVE), "{what}: {a} vs {b} (tolerance {tol} of {scale})");
}

fn vectors(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        close(*x, *y, scale, tol, &format!("{what}[{i}]"));
    }
}

fn fits(a: &Fit, b: &Fit, tol: f64, what: &str) {
    close(a.relative_error_pct, b.relative_error_pct, a.relative_error_pct, tol, &format!("{what} relative error"));
    close(a.error_norm, b.error_norm, a.error_norm, tol, &format!("{what} error norm"));
    close(a.residual_std, b.residual_std, a.residual_std, tol, &format!("{what} residual std"));
    close(a.condition_number, b.condition_number, a.condition_number, 1e-6, &format!("{what} condition number"));
    assert_eq!(a.rows, b.rows, "{what} rows");
    for (x, y) in a.per_joint.iter().zip(&b.per_joint) {
        close(x.relative_error_pct, y.relative_error_pct, x.relative_error_pct, tol, &format!("{what} joint {}", x.joint));
        close(x.rms, y.rms, x.rms, tol, &format!("{what} joint {} rms", x.joint));
    }
    assert_eq!(a.per_experiment.len(), b.per_experiment.len());
    for (x, y) in a.per_experiment.iter().zip(&b.per_experiment) {
        close(x.relative_error_pct, y.relative_error_pct, x.relative_error_pct, tol, &format!("{what} {}", x.name));
        assert_eq!(x.rows, y.rows);
    }
}

/// Every figure of the two runs, the LS ones to `tol`, the consistent ones to `tol_lmi`.
fn agree(a: &IdentifyRun, b: &IdentifyRun, tol: f64, tol_lmi: f64, what: &str) {
    let (ia, ib) = (&a.identification, &b.identification);
    let (oa, ob) = (&ia.observation, &ib.observation);
    assert_eq!(oa.used, ob.used, "{what}: dead band");
    vectors(oa.y.as_slice(), ob.y.as_slice(), 1e-12, &format!("{what} Y"));
    assert_eq!(ia.solution.excited, ib.solution.excited, "{what}: excited");
    assert_eq!(ia.solution.rank, ib.solution.rank);
    vectors(&ia.solution.values, &ib.solution.values, tol, &format!("{what} LS values"));
    vectors(&ia.solution.std, &ib.solution.std, tol, &format!("{what} LS std"));
    close(ia.solution.sigma_rho, ib.solution.sigma_rho, ia.solution.sigma_rho, tol, &format!("{what} sigma_rho"));
    vectors(&ia.solution.residual, &ib.solution.residual, tol, &format!("{what} residual"));
    let t = if ia.consistent.is_some() { tol_lmi } else { tol };
    vectors(ia.values(), ib.values(), t, &format!("{what} values"));
    vectors(&ia.estimate, &ib.estimate, t, &format!("{what} estimate"));
    fits(&ia.fit, &ib.fit, t, &format!("{what} fit"));
    if let (Some(x), Some(y)) = (&ia.unconstrained_fit, &ib.unconstrained_fit) {
        fits(x, y, tol, &format!("{what} LS fit"));
    }
    match (&a.validation, &b.validation) {
        (Some(x), Some(y)) => fits(x, y, t, &format!("{what} validation")),
        (None, None) => {}
        _ => panic!("{what}: validation in one run only"),
    }
}

#[test]
fn the_real_tx40_log_with_lmi_and_validation_agrees_without_w() {
    let (d, f) = both("examples/tx40/identify-real-consistent.toml", |t| t.to_string());
    assert!(d.identification.consistent.is_some() && d.validation.is_some());
    assert!(d.identification.observation.used.iter().any(|u| !u), "a dead band");
    agree(&d, &f, 1e-9, 1e-5, "tx40");
}

#[test]
fn emps_with_matlab_std_agrees_without_w() {
    let (d, f) = both("examples/emps/identify.toml", |t| t.to_string());
    agree(&d, &f, 1e-9, 1e-9, "emps");
}

#[test]
fn a_known_parameter_a_delay_wls_and_sections_agree_without_w() {
    let edit = |t: &str| t.replace("decimate = 20 ", "decimate = 25 ").replace("[processing]\n", "[processing]\ntorque_delay = 0.003\nmin_velocity = 0.05\n") + "\n[known]\nM6 = 0.9\n";
    let (d, f) = both("examples/seed3_dof6/identify.toml", edit);
    assert!(d.identification.delay.as_ref().is_some_and(|x| x.delay_s == 0.003));
    assert!(d.identification.observation.used.iter().any(|u| !u), "a dead band");
    assert!(d.identification.names.iter().all(|n| n != "M6"));
    agree(&d, &f, 1e-9, 1e-9, "seed3 dof6");
}

/// Two experiments, the longer one's `W` above the budget and the shorter one's below it,
/// with a torque delay: the stack is factored (the held part, delayed, factored on the way),
/// and agrees with both held.
#[test]
fn a_held_and_a_factored_experiment_stack() {
    let split = |t: &str| t.replace("name = \"tx40 (0-6.5 s)\"", "name = \"tx40 (0-6 s)\"").replace("span = [0.0, 6.5]", "span = [0.0, 6.0]\n\n[[data]]\nname = \"tx40 (6-6.5 s)\"\npositions = \"real/pos_read_data.csv\"\ntorques = \"real/curr_data.csv\"\nrate = 5000.0\nspan = [6.0, 6.5]").replace("[processing]\n", "[processing]\ntorque_delay = 0.002\n");
    let cfg = config("examples/tx40/identify-real-consistent.toml", split);
    assert_eq!(cfg.data.len(), 2);
    let dense = run(&cfg).unwrap();
    let mut f = cfg.clone();
    f.options.processing.observation_memory_mib = 1;
    let mixed = run(&f).unwrap();
    assert!(mixed.identification.observation.w.dense().is_none());
    assert_eq!(mixed.identification.fit.per_experiment.len(), 2);
    assert!(dense.identification.delay.as_ref().is_some_and(|d| d.delay_s == 0.002));
    agree(&dense, &mixed, 1e-9, 1e-5, "tx40 split");
}

#[test]
fn an_auto_delay_without_w_is_refused_by_name() {
    let mut cfg = config("examples/seed3_dof6/identify.toml", |t| t.replace("[processing]\n", "[processing]\ntorque_delay = \"auto\"\n"));
    cfg.options.processing.observation_memory_mib = 0;
    let e = run(&cfg).unwrap_err().to_string();
    assert!(e.contains("processing.torque_delay") && e.contains("processing.observation_memory_mib"), "{e}");
}

#[test]
fn an_observation_budget_out_of_range_is_refused_with_its_key() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/seed3_dof6/identify.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("[processing]\n", "[processing]\nobservation_memory_mib = 2000000000\n");
    let e = IdentifyConfig::parse(&text, path.parent().unwrap()).unwrap_err().to_string();
    assert!(e.contains("processing.observation_memory_mib") && e.contains("expected 0"), "{e}");
}
