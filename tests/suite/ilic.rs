//! IDIM-ILIC on the paper's study (smooth-friction plant): convergence per window, tracking
//! improvement, the payload change, and the paper formulation's bias beside it.

use crate::common::*;
use idim::ilic::*;
use idim::simulation::Scenario;

fn study(f: Formulation) -> IlicRun {
    run_ilic(&Scenario::load(example("emps/ilic.toml")).unwrap(), Some(f)).unwrap()
}

fn rel(w: &WindowReport, i: usize) -> f64 {
    ((w.chi[i] - w.truth[i]) / w.truth[i]).abs()
}

#[test]
fn improved_formulation_converges_in_two_windows_and_follows_the_payload() {
    let r = study(Formulation::Improved);
    assert_eq!(r.names, ["M1R", "Fv1", "Fc1"]);
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    assert_eq!(r.windows.len(), 17);
    let w = &r.windows;
    for (k, e) in [(0, [0.01, 0.05, 0.05]), (1, [0.005, 0.005, 0.005])] {
        for i in 0..3 {
            assert!(rel(&w[k], i) < e[i], "window {}: {} off by {:.2e}", k + 1, r.names[i], rel(&w[k], i));
        }
    }
    // Window 3: M within 1e-4, all within 1e-3 (measured 1.6e-5, 5.4e-5, 9.0e-5).
    assert!(rel(&w[2], 0) < 1e-4, "M at window 3: {:.2e}", rel(&w[2], 0));
    for i in 0..3 {
        assert!(rel(&w[2], i) < 1e-3, "window 3: {} off by {:.2e}", r.names[i], rel(&w[2], i));
    }
    // Tracking under chi^2 (window 3) at least 10 times better than under chi^0 (window 1).
    assert!(w[0].tracking_error_rel > 10.0 * w[2].tracking_error_rel, "{} vs {}", w[0].tracking_error_rel, w[2].tracking_error_rel);
    // Payload at 60 s (inside window 10); window 12 is the second complete one after it.
    assert!((w[11].truth[0] - 105.0).abs() < 1e-9);
    assert!(rel(&w[11], 0) < 0.005 && rel(&w[11], 1) < 0.01 && rel(&w[11], 2) < 0.01, "{:?}", w[11].chi);
    for k in 11..17 {
        assert!(w[k].updated.iter().all(|u| *u), "window {} updated everything", k + 1);
    }
}

#[test]
fn paper_formulation_converges_with_a_larger_bias() {
    let paper = study(Formulation::Paper);
    let improved = study(Formulation::Improved);
    let w = &paper.windows;
    // M_hat^1 near the paper's 94.4, within 1 % of the truth.
    assert!(rel(&w[0], 0) < 0.01, "{}", w[0].chi[0]);
    for i in 0..3 {
        assert!(rel(&w[8], i) > rel(&improved.windows[8], i), "{}: the paper's reading is more biased", paper.names[i]);
    }
    // Its settled tracking error is larger: the T/2 velocity lag.
    assert!(w[8].tracking_error_rel > 5.0 * improved.windows[8].tracking_error_rel);
}

#[test]
fn ilic_cli_default_writes_the_report() {
    let dir = std::env::temp_dir().join(format!("idim-ilic-{}", std::process::id()));
    let json = dir.join("out.json");
    let (code, out, err) = idim_cli(&["ilic", "--report", &dir.display().to_string(), "--json", &json.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Improved formulation") && out.contains("Paper formulation"), "{out}");
    for f in ["table.md", "windows.json", "position.png", "mass.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let w1 = &v["windows"][0];
    assert_eq!(w1["k"], 1);
    assert_eq!(w1["parameters"][0]["name"], "M1R");
    assert!(w1["parameters"][0]["updated"].as_bool().unwrap());
    assert!(w1["tracking_error_rel"].as_f64().unwrap() > 0.0 && w1["idim_ls"].as_array().unwrap().len() == 3);
    assert!(v["paper"]["windows"].as_array().unwrap().len() == 17);
    let (code, _, err) = idim_cli(&["ilic", "--formulation", "fast"]);
    assert!(code == 1 && err.contains("fast"), "{err}");
}

#[test]
fn the_tx40_ilic_tables_fit_100_columns_with_every_parameter_as_a_row() {
    let dir = std::env::temp_dir().join(format!("idim-ilic-tx40-{}", std::process::id()));
    let scenario = example("tx40/ilic.toml").display().to_string();
    let (code, out, err) = idim_cli(&["ilic", &scenario, "--report", &dir.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let widest = out.lines().map(|l| l.chars().count()).max().unwrap();
    assert!(widest <= 100, "a line of {widest} characters:\n{out}");
    let model = idim::model::load_model(example("tx40/model.toml")).unwrap();
    let pm = idim::parameters::ParameterModel::new(&model, idim::parameters::FrictionModel::Symmetric, false).unwrap();
    // Two tables (the controller's parameters, IDIM-LS), each folded into blocks of windows,
    // every block with every parameter as a row; every window appears in each table.
    let blocks = out.matches("| parameter ").count();
    assert!(blocks >= 4 && blocks % 2 == 0, "{blocks} blocks");
    for name in &pm.names {
        assert_eq!(out.matches(&format!("| {name} ")).count(), blocks, "{name}");
    }
    for k in 1..=6 {
        assert_eq!(out.matches(&format!(" k={k} ")).count(), 2, "window {k}");
    }
    let (code, wide, err) = idim_cli(&["ilic", &scenario, "--report", &dir.display().to_string(), "--wide"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(wide.matches("| parameter ").count(), 2, "--wide: one block a table");
    assert!(wide.lines().any(|l| l.chars().count() > 100));
}

#[test]
fn ilic_cli_sweep_writes_its_table_and_refuses_bad_requests() {
    let dir = std::env::temp_dir().join(format!("idim-sweep-{}", std::process::id()));
    let d = dir.display().to_string();
    let (code, out, err) = idim_cli(&["ilic", "--sweep", "t_obs=3.1,6.2", "--formulation", "improved", "--tolerance", "1e-3", "--report", &d]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Sweep of `t_obs`") && out.contains("| 3.1 | Improved |") && out.contains("| 6.2 | Improved |"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    let rows = v["sweeps"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for r in rows {
        // Every window size converges, to within 1e-3 of the truth on every parameter.
        assert!(r["converged_at"].as_u64().is_some() && r["max_bias"].as_f64().unwrap() < 1e-3, "{r}");
    }
    assert!(dir.join("sweep.md").exists());
    for (args, word) in [(vec!["ilic", "--sweep", "window=1"], "window"), (vec!["ilic", "--sweep", "t_obs=0"], "positive"), (vec!["ilic", "--sweep", "t_obs=6.2", "--tolerance", "0"], "tolerance")] {
        let (code, _, err) = idim_cli(&args);
        assert!(code == 1 && err.contains(word), "{args:?}: {err}");
    }
}

#[test]
fn loss_of_excitation_updates_nothing_and_keeps_tracking() {
    // The reference stops at 18.6 s (end of window 3) and holds: windows 4 and 5 excite
    // nothing; on noise-free data %sigma alone would accept their (meaningless) estimates.
    let text = std::fs::read_to_string(example("emps/ilic.toml"))
        .unwrap()
        .replace("\"paper-plant.toml\"", &format!("\"{}\"", example("emps/paper-plant.toml").display()))
        .replace("duration = 105.4", "duration = 31.0\nhold_after = 18.6")
        .replace("[[event]]\nt = 60.0\njoint = 1\nmass = 10.0\n", "");
    let r = run_ilic(&Scenario::from_toml_str(&text).unwrap(), None).unwrap();
    let w = &r.windows;
    assert_eq!(w.len(), 5);
    for k in 3..5 {
        assert!(w[k].updated.iter().all(|u| !u), "window {}: nothing updated", k + 1);
        assert_eq!(w[k].chi, w[2].chi, "the controller keeps chi_hat^3");
        assert!(w[k].torque_error_rel.is_none());
    }
    let max_err = |a: usize, b: usize| (a..b).map(|i| (r.log.qr[0][i] - r.log.q[0][i]).abs()).fold(0.0, f64::max);
    let (before, after) = (max_err(12400, 18600), max_err(18600, 31000));
    eprintln!("max |e| in window 3 {before:.2e} m, during the hold {after:.2e} m");
    assert!(after <= before, "the tracking error does not grow: {after} vs {before}");
}

#[test]
fn two_joint_arm_converges_from_rotor_inertias_only() {
    // Beyond the paper: chi_hat^0 = 0 but Ia (eq. 28), Fourier excitation, noise-free.
    let r = run_ilic(&Scenario::load(example("planar2/ilic.toml")).unwrap(), None).unwrap();
    let w = &r.windows[3];
    for i in 0..r.names.len() {
        let ok = w.std_pct[i].is_some_and(|s| s < 15.0);
        if ok && w.truth[i] != 0.0 {
            let e = ((w.chi[i] - w.truth[i]) / w.truth[i]).abs();
            assert!(e < 0.01, "window 4: {} = {} vs {} ({e:.2e})", r.names[i], w.chi[i], w.truth[i]);
        }
    }
    let track: Vec<f64> = r.windows.iter().map(|w| w.tracking_error_rel).collect();
    eprintln!("planar2 tracking error per window: {track:?}");
    assert!(track[4] < track[0] / 1000.0, "{track:?}");
}

#[test]
fn sticking_plant_improved_settles_within_1e3_and_the_paper_reading_is_biased() {
    let s = Scenario::load(example("emps/ilic-stiction.toml")).unwrap();
    let improved = run_ilic(&s, None).unwrap();
    let paper = run_ilic(&s, Some(Formulation::Paper)).unwrap();
    assert_eq!(improved.formulation, Formulation::Improved);
    let w = &improved.windows;
    // From window 5 to the last one before the payload (window 9), every parameter within 1e-3.
    for k in 4..9 {
        for i in 0..3 {
            assert!(rel(&w[k], i) < 1e-3, "window {}: {} off by {:.2e}", k + 1, improved.names[i], rel(&w[k], i));
        }
    }
    // The payload from the second complete window after 60 s on.
    for k in 11..17 {
        assert!(rel(&w[k], 0) < 0.005 && rel(&w[k], 1) < 0.01 && rel(&w[k], 2) < 0.01, "window {}: {:?}", k + 1, w[k].chi);
    }
    // The literal reading stays biased by more than 0.5 % on every parameter (its T/2 velocity
    // lag leaves a holding force at each stop), and more than 10x the improved bias.
    for i in 0..3 {
        let (b, g) = (rel(&paper.windows[8], i), rel(&w[8], i));
        assert!(b > 0.005 && b > 10.0 * g, "{}: paper {b:.2e} vs improved {g:.2e}", paper.names[i]);
    }
}

#[test]
fn realistic_emps_settles_and_agrees_with_idim_ls() {
    // Benchmark plant with offset and sticking, encoder step, 1 N force noise, saturation, gain.
    let r = run_ilic(&Scenario::load(example("emps/ilic-twin.toml")).unwrap(), None).unwrap();
    assert_eq!(r.names, ["M1R", "Fv1", "Fc1", "OFF1"]);
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    let w = &r.windows;
    assert!((w[0].truth[0] - 95.1089).abs() < 1e-9 && (w[16].truth[0] - 105.1089).abs() < 1e-9);
    // Settled: from window 3 before the payload, and from the second complete window after it.
    for k in (2..9).chain(11..17) {
        for (i, bound) in [(0, 0.005), (1, 0.01), (2, 0.01)] {
            assert!(rel(&w[k], i) < bound, "window {}: {} off by {:.2e}", k + 1, r.names[i], rel(&w[k], i));
        }
        // IDIM-LS from the measured (quantized) positions on the same window agrees within 1.5 %.
        let ls = w[k].idim_ls.as_ref().expect("IDIM-LS solved the window");
        for i in 0..4 {
            let d = ((ls[i].0 - w[k].estimate[i]) / w[k].estimate[i]).abs();
            assert!(d < 0.015, "window {}: {} ILIC {} vs IDIM-LS {}", k + 1, r.names[i], w[k].estimate[i], ls[i].0);
        }
    }
}

#[test]
fn controller_rate_sweep_bias_falls_with_the_rate() {
    // Paper section V-B: the settled bias against f_e, both formulations (smooth plant).
    let s = Scenario::load(example("emps/ilic.toml")).unwrap();
    let sweep: Sweep = "rate=250,500,1000,2000".parse().unwrap();
    let r = run_sweep(&s, &sweep, &[Formulation::Improved, Formulation::Paper], 1e-3).unwrap();
    assert_eq!(r.rows.len(), 8);
    let row = |rate: f64, f: Formulation| r.rows.iter().find(|x| x.value == rate && x.formulation == f).unwrap();
    // Improved: every parameter within 1e-4 from 1 kHz up (measured 2e-5 at 1 kHz, 6e-6 at
    // 2 kHz); at 250 and 500 Hz the EMPS cycle's acceleration switches (on whole
    // milliseconds) fall inside holds, and the bias is larger.
    for rate in [1000.0, 2000.0] {
        assert!(row(rate, Formulation::Improved).max_bias < 1e-4, "{rate} Hz: {:?}", row(rate, Formulation::Improved));
    }
    assert!(row(250.0, Formulation::Improved).max_bias > 10.0 * row(1000.0, Formulation::Improved).max_bias);
    assert!(row(500.0, Formulation::Improved).max_bias < 1e-3);
    for rate in [250.0, 500.0, 1000.0, 2000.0] {
        let (p, i) = (row(rate, Formulation::Paper), row(rate, Formulation::Improved));
        assert!(p.max_bias > 3.0 * i.max_bias, "{rate} Hz: paper {} vs improved {}", p.max_bias, i.max_bias);
        assert!(p.converged_at.is_none(), "the paper reading is not within 1e-3 at {rate} Hz");
    }
    assert_eq!(row(1000.0, Formulation::Improved).converged_at, Some(3));
    assert!(r.table().contains("| 2000 | Improved | 9 | 3 |"));
}

#[test]
fn sweep_requests_are_checked() {
    for bad in ["t_obs", "window=1,2", "t_obs=1,x", "t_obs=-1", "rate="] {
        assert!(bad.parse::<Sweep>().is_err(), "{bad}");
    }
    let ok: Sweep = "f_i=0.5, 1".parse().unwrap();
    assert_eq!((ok.key, ok.values), (SweepKey::UpdateRate, vec![0.5, 1.0]));
}

#[test]
fn tx40_converges_from_rotor_inertias_only_within_four_windows() {
    // Six joints, Fourier excitation, chi^0 = the Ia only (eq. 28), noise-free, smooth friction.
    let r = run_ilic(&Scenario::load(example("tx40/ilic.toml")).unwrap(), None).unwrap();
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    assert_eq!(r.windows.len(), 6);
    let sigma_max = 15.0;
    for w in &r.windows[3..] {
        let mut essential = 0;
        for i in 0..r.names.len() {
            if w.std_pct[i].is_some_and(|s| s < sigma_max) {
                essential += 1;
                assert!(w.truth[i] != 0.0, "window {}: {} is zero in the plant but has %sigma < 15", w.k, r.names[i]);
                assert!(rel(w, i) < 0.01, "window {}: {} = {} against {} (%sigma {:?})", w.k, r.names[i], w.chi[i], w.truth[i], w.std_pct[i]);
            }
        }
        assert!(essential >= 40, "window {}: {essential} essential parameters", w.k);
    }
    // The tracking error falls by more than 1e4 from chi^0 to chi^4.
    assert!(r.windows[0].tracking_error_rel > 1e4 * r.windows[4].tracking_error_rel, "{:?}", r.windows.iter().map(|w| w.tracking_error_rel).collect::<Vec<_>>());
}

#[test]
fn drive_saturation_leaves_clipped_samples_out_and_no_wild_update_reaches_the_controller() {
    // The realistic EMPS with its drive limited to 3 V (105 N): every acceleration of the
    // cycle is clipped. Before, Fv went to 1.6e5, then 1.2e6 (truth 203) at %σ 7 to 10, and
    // the tracking error grew a thousand times.
    let text = std::fs::read_to_string(example("emps/ilic-twin.toml")).unwrap().replace("saturation = [10.0]", "saturation = [3.0]");
    let s = Scenario::parse(&text, &example("emps")).unwrap();
    let r = run_ilic(&s, None).unwrap();
    let w = &r.windows;
    for win in w {
        for (i, (c, t)) in win.chi.iter().zip(&win.truth).enumerate().take(3) {
            // Either never updated (the initial value) or near the truth.
            let off = ((c - t) / t).abs();
            assert!(off < 0.06 || (i == 0 && *c == 100.0) || *c == r.chi0[i], "window {}: {} = {c} against {t}", win.k, r.names[i]);
        }
    }
    let (first, last) = (w[0].tracking_error_rel, w[w.len() - 1].tracking_error_rel);
    eprintln!("tracking {first:.3e} -> {last:.3e}; refused: {:?}", r.refused);
    assert!(last < 2.0 * first, "the loop does not get worse: {first} -> {last}");
}
