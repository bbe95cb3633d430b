//! IDIM-IV and DIDIM on BIRDy's closed loop (a PD without feed-forward on the TX40), the
//! PD and the plant's sticking they need, and the Monte-Carlo study's figures.

use crate::common::*;
use idim::identification::refine::Method;
use idim::identification::{identify, IdentifyConfig, IdentifyOptions, Log, TorqueDelay, Weighting};
use idim::model::Model;
use idim::parameters::{FrictionModel, ParameterModel, ParameterSpec};
use idim::simulation::*;

/// BIRDy's scenario without noise, `duration` seconds.
fn birdy(duration: f64) -> Scenario {
    let text = std::fs::read_to_string(example("birdy/scenario.toml")).unwrap();
    let text = text.replace("position_noise = [1.7453292519943296e-4]", "position_noise = [0.0]").replace("duration = 10", &format!("duration = {duration}"));
    Scenario::parse(&text, &example("birdy")).unwrap()
}

fn log_of(s: &Scenario) -> Log {
    let l = simulate(s).unwrap();
    Log { source: "birdy".into(), dt: 1e-3, t: l.t, q: l.q, qd: None, qdd: None, tau: l.tau, jitter: None }
}

fn options(s: &Scenario, method: Method) -> IdentifyOptions {
    let mut o = IdentifyOptions::default();
    o.processing.lowpass_cutoff = Some(450.0);
    o.processing.decimate = Some(1);
    o.processing.select = false;
    o.estimation.weighting = Weighting::Wls;
    o.refinement.method = method;
    o.refinement.tolerance = 1e-9;
    o.refinement.iterations = 12;
    if method != Method::Didim {
        o.processing.torque_delay = Some(TorqueDelay::Seconds(-0.5 / s.rate));
    }
    o.closed_loop = Some(ClosedLoopSpec { rate: s.rate, trajectory: s.trajectory.clone(), controller: s.controller.clone(), substeps: 1, integrator: Integrator::Rk4, plant_friction: PlantFriction::Sign, q0: None });
    o
}

/// `||S (b - b*)|| / ||S b*||` with `S` the columns' norms in the observation.
fn scaled_error(values: &[f64], truth: &[f64], scale: &[f64]) -> f64 {
    let e: f64 = values.iter().zip(truth).zip(scale).map(|((v, t), s)| (s * (v - t)).powi(2)).sum();
    let n: f64 = truth.iter().zip(scale).map(|(t, s)| (s * t).powi(2)).sum();
    (e / n).sqrt()
}

#[test]
fn on_noise_free_closed_loop_data_didim_returns_the_true_base_parameters() {
    // The closed loop replayed with the truth is the log's own (same integrator, same PD,
    // noise-free): DIDIM's simulated regressor is exact and it converges to the truth. IDIM-LS
    // and IDIM-IV use W from central differences of the 1 kHz log, whose error (the
    // acceleration averaged over two periods, the held torque's steps inside) bounds them
    // (measured 1.0e-4 and 1.1e-4 on 10 s; DIDIM 3e-9).
    let s = birdy(6.0);
    let truth: Model = s.plant.load().unwrap();
    let pm = ParameterModel::with_spec(&truth, &ParameterSpec::new(FrictionModel::Symmetric, false), &Default::default()).unwrap();
    let beta = pm.values_of(&truth);
    let log = log_of(&s);
    // Start away from the truth: the model's values are the prior and the start.
    let start_model = {
        let chi: Vec<f64> = truth.standard_parameters().iter().map(|v| v * 1.1).collect();
        truth.with_standard_parameters(&chi).unwrap()
    };
    let mut errors = Vec::new();
    for method in [Method::Ls, Method::Iv, Method::Didim] {
        let mut o = options(&s, method);
        o.refinement.start = idim::identification::refine::Start::Model;
        let id = identify(&start_model, &pm, &log, &o).unwrap();
        let w = id.observation.w.dense().unwrap();
        let scale: Vec<f64> = (0..w.ncols()).map(|c| w.column(c).norm()).collect();
        let e = scaled_error(id.values(), &beta, &scale);
        eprintln!("{method:?}: scaled parameter error {e:.3e}, refinement {:?}", id.refined.as_ref().map(|r| (r.steps.len(), r.converged)));
        errors.push(e);
        if method != Method::Ls {
            let r = id.refined.as_ref().unwrap();
            assert!(r.simulations >= r.steps.len() && !r.steps.is_empty());
        }
    }
    assert!(errors[0] < 5e-4 && errors[1] < 5e-4, "{errors:?}");
    assert!(errors[2] < 1e-6, "DIDIM {:e}", errors[2]);
    // IDIM-IV on the derived filtering and decimation: the simulated regressor goes through
    // the same decimation filter as W (without it the instruments' rows would be raw samples
    // beside filtered ones).
    let mut o = options(&s, Method::Iv);
    o.processing.lowpass_cutoff = None;
    o.processing.decimate = None;
    o.refinement.start = idim::identification::refine::Start::Model;
    let id = identify(&start_model, &pm, &log, &o).unwrap();
    assert!(id.observation.experiments[0].settled.decimate > 1, "the derived settings decimate");
    let ls = identify(&start_model, &pm, &log, &IdentifyOptions { refinement: Default::default(), ..o.clone() }).unwrap();
    let w = id.observation.w.dense().unwrap();
    let scale: Vec<f64> = (0..w.ncols()).map(|c| w.column(c).norm()).collect();
    let (e_iv, e_ls) = (scaled_error(id.values(), &beta, &scale), scaled_error(ls.values(), &beta, &scale));
    eprintln!("decimated: IV {e_iv:.3e}, LS {e_ls:.3e}");
    assert!(e_iv < 2.0 * e_ls.max(1e-5), "IV {e_iv:e} against LS {e_ls:e}");
    // DIDIM on the derived filtering: the dead band zeroes the measured rest samples before
    // the decimation in Y and W, and in W_s too, so Y = W_s chi holds on the decimated rows
    // and DIDIM stays exact (4e-11; without W_s's zeros 5.5e-3).
    let mut o = options(&s, Method::Didim);
    o.processing.lowpass_cutoff = None;
    o.processing.decimate = None;
    o.refinement.start = idim::identification::refine::Start::Model;
    let id = identify(&start_model, &pm, &log, &o).unwrap();
    let st = &id.observation.experiments[0].settled;
    assert!(st.decimate > 1 && st.masks_before_decimation(&o.processing), "decimated, the dead band before the filter");
    let e = scaled_error(id.values(), &beta, &scale);
    eprintln!("decimated: DIDIM {e:.3e}");
    assert!(e < 1e-6, "DIDIM on the derived filtering {e:e}");
}

#[test]
fn a_stuck_joint_holds_and_the_others_move_with_it_held() {
    // planar2 at rest, joint 2 stuck (its Coulomb force holds it), joint 1 driven past its
    // own Coulomb force: joint 1's acceleration is that of the reduced system,
    // (tau_1 - Fc_1 - h_1) / M_11, not the free one.
    let mut m = idim::model::example_model("planar2").unwrap().unwrap();
    let mut chi = m.standard_parameters();
    let fc2 = idim::model::N_STD + idim::model::params::idx::FC;
    chi[fc2] = 50.0;
    m = m.with_standard_parameters(&chi).unwrap();
    let q = [0.3, 0.7];
    let mut plant = Plant::new(&m, PlantFriction::Sign, 1, &q).unwrap();
    let tau = [20.0, 0.0];
    let mut qdd = [0.0; 2];
    plant.acceleration(&tau, &mut qdd).unwrap();
    let mut data = idim::dynamics::Data::new(&m);
    let mass = idim::dynamics::mass_matrix(&m, &mut data, &q).clone();
    let mut h = [0.0; 2];
    idim::dynamics::rnea(&m, &mut data, &q, &[0.0; 2], &[0.0; 2], idim::dynamics::Coulomb::Sign, &mut h);
    assert_eq!(qdd[1], 0.0, "joint 2 is held");
    let fc1 = m.standard_parameters()[idim::model::params::idx::FC];
    let expected = (tau[0] - fc1 - h[0]) / mass[(0, 0)];
    assert!((qdd[0] - expected).abs() < 1e-9 * expected.abs(), "{} against {expected}", qdd[0]);
    // The free system's acceleration of joint 1 differs (the coupling M_12 != 0).
    let free = mass.clone().cholesky().unwrap().solve(&nalgebra::DVector::from_column_slice(&[tau[0] - fc1 - h[0], -h[1]]));
    assert!((free[0] - expected).abs() > 1e-3 * expected.abs());
}

#[test]
fn the_iterative_methods_need_a_closed_loop_and_say_so() {
    let dir = std::env::temp_dir();
    let bad = |text: &str, key: &str| {
        let e = IdentifyConfig::parse(text, &dir).err().unwrap().to_string();
        assert!(e.contains(key), "{key}: {e}");
    };
    bad("model = \"tx40\"\n[estimation]\nmethod = \"iv\"\n", "estimation.method");
    bad("model = \"tx40\"\n[estimation]\nmethod = \"didim\"\niterations = 0\n", "estimation.iterations");
    let loop_table = "[closed_loop]\nrate = -1\n[closed_loop.trajectory]\nkind = \"emps\"\n[closed_loop.controller]\nkind = \"pd\"\nkp = [1.0]\nkd = [1.0]\n";
    bad(&format!("model = \"tx40\"\n[estimation]\nmethod = \"iv\"\n{loop_table}"), "closed_loop.rate");
    let s = birdy(1.0);
    let text = std::fs::read_to_string(example("birdy/scenario.toml")).unwrap().replace("kd = [2.5361, 4.1174, 1.1793, 0.5462, 0.5714, 0.1954]", "kd = [1.0, 2.0]");
    let e = Scenario::parse(&text, &example("birdy")).and_then(|sc| sc.controller.build(&s.plant.load().unwrap(), 2e-4).map(|_| ())).err().unwrap().to_string();
    assert!(e.contains("controller.kd"), "{e}");
    // A study file's settings, refused by name before any run.
    let study = std::fs::read_to_string(example("birdy/study.toml")).unwrap();
    for (from, to, key) in [("iterations = 10", "iterations = 0", "iterations"), ("tolerance = 0.025", "tolerance = nan", "tolerance"), ("runs = 100", "runs = 0", "runs"), ("start_noise = 0.15", "start_noise = -1.0", "start_noise")] {
        let path = dir.join(format!("idim-study-{}-{key}.toml", std::process::id()));
        std::fs::write(&path, study.replace(from, to).replace("\"scenario.toml\"", &format!("\"{}\"", example("birdy/scenario.toml").display()))).unwrap();
        let e = idim::study::Study::load(&path).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains(&format!("`{key}`")), "{key}: {e}");
        std::fs::remove_file(&path).ok();
    }
}

#[test]
fn the_montecarlo_study_reports_every_method_and_the_consistent_iv_beats_ols_at_high_noise() {
    let study = idim::study::Study::load(&example("birdy/study.toml")).unwrap();
    let levels = idim::study::run(&study, Some(2), &[3], |_, _| {}).unwrap();
    assert_eq!(levels.len(), 1);
    let l = &levels[0];
    assert_eq!(l.position_noise_deg, 1e-2);
    let names: Vec<&str> = l.methods.iter().map(|m| m.method.as_str()).collect();
    assert_eq!(names, ["ols", "ols-filtered", "wls", "iv", "didim", "iv-lmi", "didim-lmi", "ilic"]);
    let get = |n: &str| l.methods.iter().find(|m| m.method == n).unwrap();
    for m in &l.methods {
        eprintln!("{}: converged {} %, e_beta {:.3} %, d_beta {:.2} %, {:.3} s", m.method, m.converged_pct, m.e_beta_pct, m.d_beta_pct, m.seconds_per_estimate);
        assert!(m.seconds_per_estimate > 0.0);
        // d_q is a number, or absent with the reason (a mean estimate that is no robot).
        assert!(m.d_q_pct.is_finite() != m.d_q_unavailable.is_some(), "{}: d_q {} ({:?})", m.method, m.d_q_pct, m.d_q_unavailable);
    }
    // Measured on 100 datasets: OLS 49.0 %, IV-LMI 17.2 %, DIDIM-LMI 17.0 % (README).
    let (ols, iv_lmi) = (get("ols"), get("iv-lmi"));
    assert_eq!(iv_lmi.converged_pct, 100.0);
    assert!(iv_lmi.e_beta_pct < 0.5 * ols.e_beta_pct, "{} against {}", iv_lmi.e_beta_pct, ols.e_beta_pct);
    assert!(iv_lmi.iterations >= 1.0 && iv_lmi.simulations >= iv_lmi.iterations);
}

/// At 1e-2 deg the logged torque, one tick's command in five, carries the PD's derivative
/// noise aliased white; regressing the PD's mean command over each log period instead takes
/// filtered IDIM-LS and DIDIM from above 20 % to below 10 % (measured on 100 datasets: 56.2 ->
/// 2.45 % and 38.5 -> 4.49 %, README).
#[test]
fn the_mean_command_removes_the_aliased_derivative_noise_at_high_noise() {
    let mut e_beta = Vec::new();
    for file in ["birdy/study.toml", "birdy/study-mean-command.toml"] {
        let mut study = idim::study::Study::load(&example(file)).unwrap();
        study.methods = vec![idim::study::StudyMethod::OlsFiltered, idim::study::StudyMethod::Didim];
        let levels = idim::study::run(&study, Some(2), &[3], |_, _| {}).unwrap();
        assert_eq!(levels[0].position_noise_deg, 1e-2);
        e_beta.push(levels[0].methods.iter().map(|m| (m.method.clone(), m.e_beta_pct)).collect::<Vec<_>>());
    }
    eprintln!("logged {:?}, mean command {:?}", e_beta[0], e_beta[1]);
    for ((name, logged), (_, mean)) in e_beta[0].iter().zip(&e_beta[1]) {
        assert!(*logged > 20.0 && *mean < 10.0, "{name}: e_beta {logged} % on the logged torque, {mean} % on the mean command");
    }
}

#[test]
fn identify_with_didim_says_what_it_ran_in_the_console_and_the_json() {
    let dir = std::env::temp_dir().join(format!("idim-didim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let birdy = example("birdy");
    let scenario = std::fs::read_to_string(birdy.join("scenario.toml")).unwrap().replace("duration = 10", "duration = 3").replace("\"trajectory.toml\"", &format!("\"{}\"", birdy.join("trajectory.toml").display()));
    std::fs::write(dir.join("scenario.toml"), scenario).unwrap();
    let log = dir.join("log.csv");
    let (code, _, err) = idim_cli(&["simulate", dir.join("scenario.toml").to_str().unwrap(), "-o", log.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let config = format!(
        "model = \"tx40\"\ndata = \"{}\"\n[estimation]\noffset = false\nmethod = \"didim\"\nweighting = \"wls\"\n[processing]\nlowpass_cutoff = 450\ndecimate = 1\nselect = false\n[closed_loop]\nrate = 5000\n[closed_loop.trajectory]\nkind = \"file\"\nfile = \"{}\"\n[closed_loop.controller]\nkind = \"pd\"\nkp = [341.86905, 375.0, 190.343925, 150.16365, 183.24195, 358.858725]\nkd = [2.5361, 4.1174, 1.1793, 0.5462, 0.5714, 0.1954]\ngain = [35.24, 32.04, 23.94, 9.05, 15.5, 6.56]\n",
        log.display(),
        birdy.join("trajectory.toml").display()
    );
    std::fs::write(dir.join("identify.toml"), config).unwrap();
    let out = dir.join("out.json");
    let (code, stdout, err) = idim_cli(&["identify", dir.join("identify.toml").to_str().unwrap(), "--json", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.starts_with("DIDIM on "), "{stdout}");
    assert!(stdout.contains("closed-loop simulations"), "{stdout}");
    let j = json(out);
    assert_eq!(j["estimate"], "didim");
    let r = &j["refinement"];
    assert_eq!(r["method"], "didim");
    assert!(r["iterations"].as_u64().unwrap() >= 1 && r["simulations"].as_u64().unwrap() >= r["iterations"].as_u64().unwrap());
    assert!(r["converged"].as_bool().unwrap(), "{r}");
    std::fs::remove_dir_all(&dir).ok();
}
