//! Physically consistent IDIM-LS: each constraint class on a data set built so that least
//! squares violates exactly it; the consistent estimate equal to least squares when that is
//! already consistent; bounds; bad input; the real TX40 log.

use crate::common::*;
use idim::consistency::{ConsistencyMode, LinkBounds};
use idim::dynamics::{rnea, Coulomb, Data};
use idim::identification::{identify_experiments, read_experiments, IdentifyConfig, Identification, Log};
use idim::model::{params::idx, Model, N_STD};
use idim::parameters::ParameterModel;
use idim::spatial::BodyInertia;

/// The 6-joint arm's logged trajectory (exact q, qd, qdd) with torques of `truth`.
fn log_of(truth: &Model) -> Log {
    let cfg = IdentifyConfig::load(example("seed3_dof6/identify-logged.toml")).unwrap();
    let mut log = read_experiments(&cfg, truth, &cfg.data).unwrap().remove(0);
    let n = truth.dof();
    let mut d = Data::new(truth);
    let (qd, qdd) = (log.qd.clone().unwrap(), log.qdd.clone().unwrap());
    let mut tau = vec![0.0; n];
    for k in 0..log.len() {
        let at = |x: &Vec<Vec<f64>>| (0..n).map(|j| x[j][k]).collect::<Vec<_>>();
        rnea(truth, &mut d, &at(&log.q), &at(&qd), &at(&qdd), Coulomb::Sign, &mut tau);
        for j in 0..n {
            log.tau[j][k] = tau[j];
        }
    }
    log
}

fn seed3() -> Model {
    let m = idim::model::load_model(data("pinocchio/seed3_dof6/model.toml")).unwrap();
    // Rotor inertias inside the physical set (the file has none).
    let mut chi = m.standard_parameters();
    for j in 0..6 {
        chi[j * N_STD + idx::IA] = 0.02;
    }
    m.with_standard_parameters(&chi).unwrap()
}

fn with(m: &Model, changes: &[(&str, f64)]) -> Model {
    let mut chi = m.standard_parameters();
    for (name, v) in changes {
        chi[m.standard_index(name).unwrap_or_else(|| panic!("{name}"))] = *v;
    }
    m.with_standard_parameters(&chi).unwrap()
}

/// IDIM-LS (and its consistent estimate) of `log` with `prior` as the model file.
fn identify(prior: &Model, log: &Log, tweak: impl FnOnce(&mut IdentifyConfig)) -> (Identification, ParameterModel) {
    let mut cfg = IdentifyConfig::load(example("seed3_dof6/identify-logged.toml")).unwrap();
    cfg.options.estimation.consistency = ConsistencyMode::Lmi;
    tweak(&mut cfg);
    let pm = ParameterModel::with_spec(prior, &cfg.parameters, &cfg.base).unwrap();
    (identify_experiments(prior, &pm, std::slice::from_ref(log), &cfg.options).unwrap(), pm)
}

fn value(id: &Identification, name: &str) -> (f64, f64) {
    let i = id.names.iter().position(|n| n == name).unwrap_or_else(|| panic!("{name}"));
    (id.solution.values[i], id.consistent.as_ref().unwrap().values[i])
}

/// Every body of the consistent estimate physical, checked on its own standard values.
fn assert_physical(id: &Identification, model: &Model) {
    let c = id.consistent.as_ref().unwrap();
    for j in 0..model.dof() {
        let p = &c.standard[j * N_STD..(j + 1) * N_STD];
        let margin = BodyInertia::from_khalil(&p[..10]).consistency_margin();
        assert!(margin > 0.0, "body {}: min eig {margin:e}", j + 1);
        for k in [idx::IA, idx::FV, idx::FC] {
            assert!(p[k] >= 0.0, "{}{}: {}", idim::model::params::STD_NAMES[k], j + 1, p[k]);
        }
    }
    // K chi_st is the reported base vector.
    let written = model.with_standard_parameters(&c.standard).unwrap();
    let pm = ParameterModel::with_spec(model, &IdentifyConfig::load(example("seed3_dof6/identify-logged.toml")).unwrap().parameters, &Default::default()).unwrap();
    assert!(rel_err(&pm.values_of(&written), &c.values) < 1e-9);
}

#[test]
fn the_consistent_estimate_is_the_least_squares_one_when_that_is_already_physical() {
    // Noise-free torques of a physical arm; the prior (the model file) is that arm with every
    // mass and inertia 30 % off, so the regulariser pulls elsewhere than the truth.
    let truth = seed3();
    let log = log_of(&truth);
    let mut chi = truth.standard_parameters();
    for j in 0..6 {
        for k in 0..10 {
            chi[j * N_STD + k] *= 1.3;
        }
    }
    let prior = truth.with_standard_parameters(&chi).unwrap();
    let (id, pm) = identify(&prior, &log, |_| {});
    let c = id.consistent.as_ref().unwrap();
    let exact = pm.values_of(&truth);
    let scale = exact.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (i, name) in id.names.iter().enumerate() {
        let (ls, cons) = (id.solution.values[i], c.values[i]);
        assert!((ls - exact[i]).abs() < 1e-7 * scale, "{name}: LS {ls} vs truth {}", exact[i]);
        assert!((cons - ls).abs() < (1e-4 * ls.abs()).max(1e-6 * scale), "{name}: consistent {cons} vs LS {ls}");
    }
    assert!(rel_norm_err(&c.values, &id.solution.values) < 1e-6, "{:e}", rel_norm_err(&c.values, &id.solution.values));
    assert!(c.relative_error_pct < 1e-5, "{}", c.relative_error_pct);
    assert_physical(&id, &prior);
}

#[test]
fn a_body_that_least_squares_makes_impossible_is_made_physical() {
    // ZZ6 is its own base parameter: a negative one is a body no mass distribution has.
    let truth = with(&seed3(), &[("ZZ6", -0.01)]);
    let (id, _) = identify(&seed3(), &log_of(&truth), |_| {});
    let (ls, cons) = value(&id, "ZZ6");
    assert!((ls + 0.01).abs() < 1e-8, "LS recovers the impossible value: {ls}");
    assert!(cons >= 0.0, "consistent ZZ6 {cons}");
    assert_physical(&id, &seed3());
    let c = id.consistent.as_ref().unwrap();
    assert!(c.relative_error_pct > 0.01 && id.unconstrained_fit.as_ref().unwrap().relative_error_pct < 1e-6, "{} %", c.relative_error_pct);
}

#[test]
fn negative_rotor_inertia_viscous_and_coulomb_friction_are_made_non_negative() {
    for (name, bad) in [("Ia4", -0.02), ("Fv2", -0.5), ("Fc4", -0.3)] {
        let truth = with(&seed3(), &[(name, bad)]);
        let (id, _) = identify(&seed3(), &log_of(&truth), |_| {});
        let (ls, cons) = value(&id, name);
        assert!((ls - bad).abs() < 1e-7, "{name}: LS {ls} vs {bad}");
        assert!((0.0..0.05 * bad.abs()).contains(&cons), "{name}: consistent {cons}");
        assert_physical(&id, &seed3());
        // The other joints' parameters are unaffected by the one violation.
        let (fv6, fv6c) = value(&id, "Fv6");
        assert!((fv6 - fv6c).abs() < 1e-3 * fv6, "{name}: Fv6 {fv6} vs {fv6c}");
    }
}

#[test]
fn mass_and_centre_of_mass_bounds_hold_and_are_reported_when_reached() {
    let truth = seed3();
    let log = log_of(&truth);
    // Link 6 weighs 1.33 kg: bound it to [0.2, 0.8]; link 5's centre of mass (-0.028, 0.090,
    // 0.082) kept in a box that excludes it in y; the total (20.4 kg) within [10, 19]. (The
    // data see these only in combinations: the bounds choose among the unseen directions.)
    let (id, _) = identify(&truth, &log, |cfg| {
        cfg.options.consistency.links = vec![
            LinkBounds { joint: 6, mass: Some([0.2, 0.8]), com_min: None, com_max: None },
            LinkBounds { joint: 5, mass: None, com_min: Some([-0.2, -0.2, -0.2]), com_max: Some([0.2, 0.05, 0.2]) },
        ];
        cfg.options.consistency.total_mass = Some([10.0, 19.0]);
    });
    let c = id.consistent.as_ref().unwrap();
    let m6 = c.bodies[5].mass;
    assert!((0.2..=0.8).contains(&m6), "M6 {m6}");
    assert!(c.bodies[4].com[1] <= 0.05, "link 5 y {}", c.bodies[4].com[1]);
    let total: f64 = c.bodies.iter().map(|b| b.mass).sum();
    assert!((10.0..=19.0).contains(&total), "total {total}");
    // The true centre of mass is outside the box: the solution presses against its face.
    assert!(c.active_bounds.iter().any(|b| b.contains("centre of mass of body 5") && b.contains("y <= 0.05")), "{:?}", c.active_bounds);
    assert_physical(&id, &truth);
}

#[test]
fn infeasible_bounds_and_an_inconsistent_prior_are_named() {
    let truth = seed3();
    let log = log_of(&truth);
    let mut cfg = IdentifyConfig::load(example("seed3_dof6/identify-logged.toml")).unwrap();
    cfg.options.estimation.consistency = ConsistencyMode::Lmi;
    cfg.options.consistency.links = vec![LinkBounds { joint: 1, mass: Some([3.0, 4.0]), com_min: None, com_max: None }, LinkBounds { joint: 2, mass: Some([2.0, 3.0]), com_min: None, com_max: None }];
    cfg.options.consistency.total_mass = Some([1.0, 4.5]);
    let pm = ParameterModel::with_spec(&truth, &cfg.parameters, &cfg.base).unwrap();
    let e = identify_experiments(&truth, &pm, std::slice::from_ref(&log), &cfg.options).unwrap_err().to_string();
    assert!(e.contains("consistency.total_mass") && e.contains("minimum masses already sum to 5"), "{e}");
    cfg.options.consistency.total_mass = None;
    cfg.options.consistency.links = vec![LinkBounds { joint: 7, mass: Some([1.0, 2.0]), com_min: None, com_max: None }];
    let e = identify_experiments(&truth, &pm, std::slice::from_ref(&log), &cfg.options).unwrap_err().to_string();
    assert!(e.contains("joint 7 out of range"), "{e}");
    cfg.options.consistency.links = vec![LinkBounds { joint: 2, mass: Some([3.0, 1.0]), com_min: None, com_max: None }];
    let e = identify_experiments(&truth, &pm, std::slice::from_ref(&log), &cfg.options).unwrap_err().to_string();
    assert!(e.contains("consistency.link.mass (joint 2)"), "{e}");

    // A prior whose body 3 breaks the triangle inequality: a warning names it, and the
    // answer is still physical.
    let bad_prior = with(&truth, &[("XX3", 0.01), ("YY3", 0.01), ("ZZ3", 0.9)]);
    let (id, _) = identify(&bad_prior, &log, |_| {});
    assert!(id.warnings.iter().any(|w| w.contains("prior of body 3 (`j3`) is not physically consistent")), "{:?}", id.warnings);
    assert_physical(&id, &bad_prior);
}

#[test]
fn bad_consistency_settings_are_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("idim-consistency-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(example("seed3_dof6/identify-logged.toml")).unwrap().replace("../../", &format!("{}/", repo().display()));
    for (extra, expect) in [
        ("[consistency]\nprior_weight = -1.0\n", "consistency.prior_weight"),
        ("[consistency]\nprior_weight = \"big\"\n", "prior_weight = \"big\""),
        ("[consistency]\nmax_error_rise = 0.0\n", "consistency.max_error_rise"),
        ("[consistency]\nwhatever = 1\n", "whatever"),
    ] {
        let p = dir.join("c.toml");
        std::fs::write(&p, format!("{base}consistency = \"lmi\"\n{extra}")).unwrap();
        let (code, _, err) = idim_cli(&["identify", p.to_str().unwrap()]);
        assert_eq!(code, 1, "{extra}");
        assert!(err.contains(expect), "{extra}: {err}");
    }
}

#[test]
fn the_real_tx40_log_gives_a_physical_and_plausible_robot_with_the_fit_kept() {
    let cfg = IdentifyConfig::load(example("tx40/identify-real-consistent.toml")).unwrap();
    let run = idim::identification::run(&cfg).unwrap();
    let mut plain = cfg.clone();
    plain.options.estimation.consistency = ConsistencyMode::None;
    let ls = idim::identification::run(&plain).unwrap();
    let (e_c, e_ls) = (run.identification.fit.relative_error_pct, ls.identification.fit.relative_error_pct);
    let (v_c, v_ls) = (run.validation.as_ref().unwrap().relative_error_pct, ls.validation.as_ref().unwrap().relative_error_pct);
    eprintln!("TX40 real: estimation {e_c:.3} % (LS {e_ls:.3} %), validation {v_c:.3} % (LS {v_ls:.3} %)");
    assert!(e_c <= 1.1 * e_ls && v_c <= 1.1 * v_ls, "estimation {e_c} vs {e_ls}, validation {v_c} vs {v_ls}");
    // Every link passes `model show`'s check, on the written model.
    let m = idim::identification::model_out::identified_model(&run).unwrap();
    let broken: Vec<&String> = m.notes.iter().filter(|n| n.starts_with("NOT PHYSICALLY")).collect();
    assert!(broken.is_empty(), "{broken:?}");
    // Plausible masses: the sum within 30 % of the URDF's, no link heavier than its total.
    let c = run.identification.consistent.as_ref().unwrap();
    let urdf: f64 = (0..6).map(|j| run.model.joint(j).params.0[idx::M]).sum();
    let total: f64 = c.bodies.iter().map(|b| b.mass).sum();
    eprintln!("masses {:?} (sum {total:.3}, URDF {urdf:.3})", c.bodies.iter().map(|b| (b.mass * 1e3).round() / 1e3).collect::<Vec<_>>());
    assert!((total - urdf).abs() <= 0.3 * urdf, "total {total} vs URDF {urdf}");
    assert!(c.bodies.iter().all(|b| b.mass > 0.0 && b.mass <= urdf), "{:?}", c.bodies);
    // The written URDF, read back, reproduces the consistent torques; it is the one
    // committed in tests/data/urdf (whose dynamics tests/urdf_reference.rs checks against
    // Pinocchio).
    let pm = &run.parameters;
    let path = std::env::temp_dir().join(format!("idim-tx40-consistent-{}.urdf", std::process::id()));
    idim::identification::model_out::write_model(&path, &m).unwrap();
    let cfg_model = |p: &std::path::Path| {
        let mut c = cfg.clone();
        c.model = idim::model::ModelSource::File(p.to_path_buf());
        c.transmission = None;
        c.load_model().unwrap()
    };
    let back = cfg_model(&path);
    assert!(rel_err(&pm.values_of(&back), &c.values) < 1e-8, "{:e}", rel_err(&pm.values_of(&back), &c.values));
    let committed = cfg_model(&data("urdf/tx40_consistent.urdf"));
    assert!(rel_norm_err(&committed.standard_parameters(), &back.standard_parameters()) < 1e-5, "{:e}", rel_norm_err(&committed.standard_parameters(), &back.standard_parameters()));
}

/// The first window from which every updated parameter stays within 1 % of the truth.
fn windows_to_one_percent(r: &idim::ilic::IlicRun) -> usize {
    let ok = |w: &idim::ilic::WindowReport| (0..w.chi.len()).filter(|&i| w.updated[i]).all(|i| ((w.chi[i] - w.truth[i]) / w.truth[i]).abs() < 0.01);
    let last_bad = r.windows.iter().rposition(|w| !ok(w)).map_or(0, |i| i + 1);
    r.windows[last_bad.min(r.windows.len() - 1)].k
}

#[test]
fn consistent_ilic_on_the_tx40_converges_as_fast_and_every_update_is_a_physical_robot() {
    use idim::dynamics::mass_matrix;
    use idim::simulation::Scenario;
    let text = std::fs::read_to_string(example("tx40/ilic.toml")).unwrap();
    assert!(text.trim_end().lines().any(|l| l.starts_with("[ilic]")));
    let plain = idim::ilic::run_ilic(&Scenario::parse(&text, &example("tx40")).unwrap(), None).unwrap();
    let s = Scenario::parse(&format!("{text}\nconsistency = \"lmi\"\n"), &example("tx40")).unwrap();
    let cons = idim::ilic::run_ilic(&s, None).unwrap();
    assert!(cons.failures.is_empty(), "{:?}", cons.failures);
    let (kp, kc) = (windows_to_one_percent(&plain), windows_to_one_percent(&cons));
    eprintln!("TX40 ILIC: every updated parameter within 1 % from window {kp} (plain) and {kc} (consistent)");
    assert!(kc <= kp && kc < cons.windows.len(), "{kc} vs {kp}");
    // chi_hat^k's mass matrix positive definite at 200 random configurations, every window.
    let model = s.plant.load().unwrap();
    let pm = ParameterModel::new(&model, idim::parameters::FrictionModel::Symmetric, false).unwrap();
    assert_eq!(pm.names, cons.names);
    for w in &cons.windows {
        let m = pm.to_model(&model, &w.chi).unwrap();
        let mut d = Data::new(&m);
        for seed in 0..200 {
            let (q, _, _) = random_state(seed, 6);
            let mass = mass_matrix(&m, &mut d, &q).clone();
            assert!(mass.cholesky().is_some(), "window {}: M(q) not positive definite at {q:?}", w.k);
        }
    }
}

#[test]
fn where_the_unconstrained_update_is_not_physical_the_consistent_one_keeps_the_arm_on_its_path() {
    use idim::dynamics::mass_matrix;
    use idim::simulation::Scenario;
    let text = std::fs::read_to_string(example("planar2/ilic-noisy.toml")).unwrap();
    let plain = text.replace("consistency = \"lmi\"", "");
    // Unconstrained: the second window's update has a negative viscous friction, and the
    // closed loop diverges right after it.
    let e = idim::ilic::run_ilic(&Scenario::parse(&plain, &example("planar2")).unwrap(), None).err().expect("the unconstrained run diverges").to_string();
    assert!(e.contains("diverged"), "{e}");
    let short = Scenario::parse(&plain.replace("duration = 60.0", "duration = 4.0"), &example("planar2")).unwrap();
    let r = idim::ilic::run_ilic(&short, None).unwrap();
    let fv1 = r.names.iter().position(|n| n == "Fv1").unwrap();
    assert!(r.windows.iter().any(|w| w.chi[fv1] < 0.0), "{:?}", r.windows.iter().map(|w| w.chi[fv1]).collect::<Vec<_>>());
    // Consistent: the whole run, every update physical, the tracking error small.
    let s = Scenario::parse(&text, &example("planar2")).unwrap();
    let c = idim::ilic::run_ilic(&s, None).unwrap();
    assert!(c.failures.is_empty(), "{:?}", c.failures);
    assert_eq!(c.windows.last().unwrap().t_end, 60.0);
    let model = s.plant.load().unwrap();
    let pm = ParameterModel::new(&model, idim::parameters::FrictionModel::Symmetric, false).unwrap();
    assert_eq!(pm.names, c.names);
    for w in &c.windows {
        for (n, v) in c.names.iter().zip(&w.chi) {
            if n.starts_with("Fv") || n.starts_with("Fc") || n.starts_with("Ia") {
                assert!(*v >= 0.0, "window {}: {n} = {v}", w.k);
            }
        }
        if w.k >= 3 {
            assert!(w.tracking_error_rel < 1e-2, "window {}: tracking {}", w.k, w.tracking_error_rel);
        }
        let m = pm.to_model(&model, &w.chi).unwrap();
        let mut d = Data::new(&m);
        for seed in 0..200 {
            let (q, _, _) = random_state(seed, 2);
            assert!(mass_matrix(&m, &mut d, &q).clone().cholesky().is_some(), "window {}", w.k);
        }
    }
}

/// `log` with Gaussian torque noise of `pct` % of each joint's rms torque.
fn noisy(log: &Log, pct: f64, seed: u64) -> Log {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = log.clone();
    for tau in &mut out.tau {
        let rms = (tau.iter().map(|t| t * t).sum::<f64>() / tau.len() as f64).sqrt();
        let n = Normal::new(0.0, pct / 100.0 * rms).unwrap();
        tau.iter_mut().for_each(|t| *t += n.sample(&mut rng));
    }
    out
}

#[test]
fn the_consistent_estimates_sigma_is_least_squares_at_a_vanishing_weight_and_matches_its_spread() {
    use idim::consistency::PriorWeight;
    let truth = seed3();
    let clean = log_of(&truth);
    let mut chi = truth.standard_parameters();
    chi.iter_mut().enumerate().filter(|(i, _)| i % N_STD < 10).for_each(|(_, v)| *v *= 1.3);
    let prior = truth.with_standard_parameters(&chi).unwrap();
    // Interior solution, the prior's weight tiny: the regularised problem's local covariance is
    // the least squares' (paper eq. 9), from a different formula (H^-1 H_data H^-1 mapped by K).
    let (id, _) = identify(&prior, &noisy(&clean, 1.0, 1), |c| c.options.consistency.prior_weight = PriorWeight::Fixed(1e-13));
    let (ls, cons) = (&id.solution.std, id.std());
    for (i, name) in id.names.iter().enumerate() {
        assert!(cons[i] > 0.0 && (cons[i] / ls[i] - 1.0).abs() < 1e-3, "{name}: consistent sigma {} vs LS {}", cons[i], ls[i]);
    }
    // A real weight: the prior lends confidence (sigma no larger than LS's), and the predicted
    // sigma is the spread of the estimates over noise draws in the median (40 draws: a sample
    // std is within about 25 % of the true one). Parameter by parameter the first-order figure
    // is rougher where the prior dominates (spread / sigma 0.1-2.7 here, measured).
    let weight = PriorWeight::Fixed(1e-3);
    let draws: Vec<Identification> = (0..40).map(|s| identify(&prior, &noisy(&clean, 1.0, 100 + s), |c| c.options.consistency.prior_weight = weight).0).collect();
    let predicted = draws[0].std();
    let mut ratios = Vec::new();
    for i in 0..id.names.len() {
        assert!(predicted[i] <= 1.001 * draws[0].solution.std[i], "{}: {} above LS {}", id.names[i], predicted[i], draws[0].solution.std[i]);
        let v: Vec<f64> = draws.iter().map(|d| d.values()[i]).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let spread = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        ratios.push(spread / predicted[i]);
    }
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    assert!((0.8..1.25).contains(&median), "spread / predicted sigma: median {median}, all {ratios:?}");
}
