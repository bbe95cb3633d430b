//! The command line on models and trajectories, including bad input: a clear message
//! naming the file, field or column, a non-zero exit code, and no panic.

use crate::common::*;


fn tmp(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("idim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn model_show_json_reports_rank_and_regrouping() {
    let (code, out, err) = idim_cli(&["model", "show", &example("emps/model.toml").display().to_string(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints"], 1);
    assert_eq!(v["rank"], 4);
    let names: Vec<&str> = v["base"].as_array().unwrap().iter().map(|b| b["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["M1R", "Fv1", "Fc1", "OFF1"]);
    assert_eq!(v["base"][0]["expression"], "M1R = M1 + Ia1");
    assert_eq!(v["base"][0]["value"], 95.1089);
}

#[test]
fn model_show_default_runs_on_builtin_example() {
    let (code, out, _) = idim_cli(&["model", "show"]);
    assert_eq!(code, 0);
    assert!(out.contains("ZZ1R = ZZ1 + Ia1"), "{out}");
    assert!(out.contains("rank b = 58"), "{out}");
}

#[test]
fn predict_reports_relative_error_against_logged_torque() {
    let model = data("pinocchio/seed3_dof6/model.toml").display().to_string();
    let traj = data("pinocchio/seed3_dof6/trajectory.csv").display().to_string();
    let out_csv = std::env::temp_dir().join(format!("idim-pred-{}.csv", std::process::id()));
    let (code, out, err) = idim_cli(&["predict", &model, &traj, "--json", "-o", &out_csv.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["rows"], 10001);
    let overall = v["relative_error"]["overall"].as_f64().unwrap();
    assert!(overall < 1e-9, "overall {overall}");
    let written = idim::io::Table::read_csv(&out_csv).unwrap();
    assert_eq!(written.names, ["t", "tau_pred1", "tau_pred2", "tau_pred3", "tau_pred4", "tau_pred5", "tau_pred6"]);
    assert_eq!(written.rows(), 10001);
}

#[test]
fn bench_json_has_the_four_timings() {
    let (code, out, err) = idim_cli(&["bench", "planar2", "--json", "--states", "50", "--repeats", "3"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["idm_ns", "regressor_ns", "mass_matrix_ns", "forward_dynamics_ns"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
}

const GOOD: &str = "name = \"x\"\n[[joint]]\ntype = \"revolute\"\n[joint.params]\nZZ = 1.0\n";

#[test]
fn bad_models_give_clear_errors() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("unknown_type.toml", "name = \"x\"\n[[joint]]\ntype = \"spherical\"\n", &["unknown_type.toml", "spherical", "line 3"]),
        ("missing_type.toml", "name = \"x\"\n[[joint]]\nalpha = 0.0\n", &["missing_type.toml", "type"]),
        ("non_numeric.toml", "name = \"x\"\n[[joint]]\ntype = \"revolute\"\nd = \"far\"\n", &["non_numeric.toml", "line 4"]),
        ("nan.toml", "name = \"x\"\n[[joint]]\ntype = \"revolute\"\n[joint.params]\nM = nan\n", &["nan.toml", "params.M", "NaN"]),
        ("parent.toml", "name = \"x\"\n[[joint]]\ntype = \"revolute\"\n[[joint]]\ntype = \"revolute\"\nparent = 5\n", &["parent.toml", "parent 5 out of range"]),
        ("zero.toml", "name = \"x\"\n", &["zero.toml", "zero joints"]),
        ("typo.toml", "name = \"x\"\n[[joint]]\ntype = \"revolute\"\n[joint.params]\nMx = 1.0\n", &["typo.toml", "Mx"]),
    ];
    for (file, text, needles) in cases {
        let p = tmp(file, text);
        let (code, _, err) = idim_cli(&["model", "show", &p]);
        assert_eq!(code, 1, "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        for needle in *needles {
            assert!(err.contains(needle), "{file}: `{needle}` not in {err}");
        }
    }
    let p = tmp("good.toml", GOOD);
    assert_eq!(idim_cli(&["model", "show", &p]).0, 0);
}

#[test]
fn bad_trajectories_give_clear_errors() {
    let model = tmp("one.toml", GOOD);
    let cases: &[(&str, &str, &[&str])] = &[
        ("missing.csv", "t,q1,qd1\n0,0,0\n", &["missing.csv", "missing column `qdd1`"]),
        ("nan.csv", "t,q1,qd1,qdd1\n0,0,0,0\n0.001,NaN,0,0\n", &["nan.csv", "`q1`", "row 2"]),
        ("text.csv", "t,q1,qd1,qdd1\n0,0,zero,0\n", &["text.csv", "line 2", "`qd1`"]),
        ("extra.csv", "t,q1,qd1,qdd1,q2\n0,0,0,0,0\n", &["extra.csv", "q2", "1 joints"]),
        ("ragged.csv", "t,q1,qd1,qdd1\n0,0,0\n", &["ragged.csv"]),
    ];
    for (file, text, needles) in cases {
        let p = tmp(file, text);
        let (code, _, err) = idim_cli(&["predict", &model, &p]);
        assert_eq!(code, 1, "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        for needle in *needles {
            assert!(err.contains(needle), "{file}: `{needle}` not in {err}");
        }
    }
}

/// The console output of the TX40 examples fits 100 columns: tables narrow enough, prose
/// wrapped with a hanging indent, and nothing of it lost.
#[test]
fn the_tx40_examples_console_output_fits_100_columns() {
    let root = env!("CARGO_MANIFEST_DIR");
    let report = std::env::temp_dir().join(format!("idim-width-{}", std::process::id())).display().to_string();
    let runs: [Vec<String>; 4] = [
        vec!["model".into(), "show".into(), format!("{root}/examples/tx40/model.toml")],
        vec!["model".into(), "show".into(), format!("{root}/examples/tx40/tx40.urdf")],
        vec!["identify".into(), format!("{root}/examples/tx40/identify-real.toml"), "--report".into(), report.clone()],
        vec!["identify".into(), format!("{root}/examples/tx40/identify-real-consistent.toml"), "--report".into(), report],
    ];
    for args in &runs {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, out, err) = idim_cli(&a);
        assert_eq!(code, 0, "{args:?}: {err}");
        let widest = out.lines().map(|l| l.chars().count()).max().unwrap();
        assert!(widest <= 100, "{args:?}: a line of {widest} characters:\n{out}");
        if args[0] == "model" {
            assert!(out.contains("min eig") && out.matches(" consistent\n").count() == 6, "{out}");
        } else {
            // The wrapped warning keeps every parameter it names.
            let warning = out.split("warning: ").nth(1).unwrap_or_default();
            assert!(warning.contains("XY2") && warning.contains("XY6"), "{out}");
        }
    }
}
