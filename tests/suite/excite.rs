//! Optimal exciting trajectories (`idim excite`) and the regressor's tangent they rely on.

use crate::common;

use crate::common::{random_model, random_state};
use idim::dynamics::{prepare_tangent, regressor_adjoint_prepared, regressor_into, regressor_tangent_into, AdjointData, Coulomb, Data, TangentData};
use idim::model::{ModelSource, Transmission};

/// Central differences of the regressor along a direction, step `h`.
fn central(model: &idim::model::Model, s: [&[f64]; 3], d: [&[f64]; 3], coulomb: Coulomb, h: f64) -> Vec<f64> {
    let n = model.dof();
    let mut data = Data::new(model);
    let shift = |x: &[f64], dx: &[f64], e: f64| x.iter().zip(dx).map(|(a, b)| a + e * b).collect::<Vec<_>>();
    let (mut p, mut m) = (vec![0.0; n * model.n_std()], vec![0.0; n * model.n_std()]);
    regressor_into(model, &mut data, &shift(s[0], d[0], h), &shift(s[1], d[1], h), &shift(s[2], d[2], h), coulomb, &mut p);
    regressor_into(model, &mut data, &shift(s[0], d[0], -h), &shift(s[1], d[1], -h), &shift(s[2], d[2], -h), coulomb, &mut m);
    p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

fn check_tangent(model: &idim::model::Model, seed: u64) {
    let n = model.dof();
    let (q, qd, qdd) = random_state(seed, n);
    let (dq, dqd, dqdd) = random_state(seed + 1000, n);
    let coulomb = Coulomb::Smooth { alpha: 3.0 };
    let mut data = Data::new(model);
    let mut tan = TangentData::new(model);
    let mut out = vec![0.0; n * model.n_std()];
    regressor_tangent_into(model, &mut data, &mut tan, [&q, &qd, &qdd], [&dq, &dqd, &dqdd], coulomb, &mut out);
    let fd = central(model, [&q, &qd, &qdd], [&dq, &dqd, &dqdd], coulomb, 1e-5);
    let scale = fd.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = out.iter().zip(&fd).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
    assert!(err < 1e-7, "model {} seed {seed}: tangent off by {err:.2e} (relative)", model.name);
}

#[test]
fn regressor_tangent_matches_central_differences_on_random_robots() {
    for seed in 0..60 {
        check_tangent(&random_model(seed, true), seed);
    }
}

#[test]
fn regressor_tangent_along_one_joint_matches_central_differences_on_trees() {
    // Unit directions: the tangent skips the links the joint does not move.
    for seed in 100..130 {
        let model = random_model(seed, true);
        let n = model.dof();
        let (q, qd, qdd) = random_state(seed, n);
        let mut data = Data::new(&model);
        let mut tan = TangentData::new(&model);
        let mut out = vec![0.0; n * model.n_std()];
        let zero = vec![0.0; n];
        for order in 0..3 {
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                let mut dir = [&zero[..], &zero[..], &zero[..]];
                dir[order] = &e;
                let coulomb = Coulomb::Smooth { alpha: 2.0 };
                regressor_tangent_into(&model, &mut data, &mut tan, [&q, &qd, &qdd], dir, coulomb, &mut out);
                let fd = central(&model, [&q, &qd, &qdd], dir, coulomb, 1e-5);
                let scale = fd.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                let err = out.iter().zip(&fd).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale;
                assert!(err < 1e-7, "seed {seed}, order {order}, joint {j}: {err:.2e}");
            }
        }
    }
}

#[test]
fn regressor_tangent_matches_central_differences_with_a_coupled_wrist() {
    let tx40 = ModelSource::Example("tx40".into()).load().unwrap();
    let t = Transmission::new(&[32.0, 32.0, 45.0, -48.0, 45.0, 32.0], &[[6.0, 5.0, 32.0]], None, "transmission").unwrap();
    let coupled = tx40.with_transmission(Some(t)).unwrap();
    assert!(!coupled.coupled_motors().is_empty());
    for seed in 0..10 {
        check_tangent(&coupled, seed);
    }
}

/// The adjoint's gradient of `L = sum G_ic W_ic` against central differences of `L` along
/// every coordinate of `q`, `qd`, `qdd`, with random weights `G` on every entry.
fn check_adjoint(model: &idim::model::Model, seed: u64) {
    let n = model.dof();
    let ncol = model.n_std();
    let (q, qd, qdd) = random_state(seed, n);
    let (g, _, _) = random_state(seed + 500, n * ncol);
    let coulomb = Coulomb::Smooth { alpha: 3.0 };
    let mut data = Data::new(model);
    let mut adj = AdjointData::new(model);
    let (mut bq, mut bqd, mut bqdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    prepare_tangent(model, &mut data, [&q, &qd, &qdd]);
    regressor_adjoint_prepared(model, &data, &mut adj, &qd, &g, coulomb, [&mut bq, &mut bqd, &mut bqdd]);
    let zero = vec![0.0; n];
    let mut tan = TangentData::new(model);
    let mut dw = vec![0.0; n * ncol];
    for (order, got) in [&bq, &bqd, &bqdd].into_iter().enumerate() {
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let mut dir = [&zero[..], &zero[..], &zero[..]];
            dir[order] = &e;
            let fd: f64 = central(model, [&q, &qd, &qdd], dir, coulomb, 1e-5).iter().zip(&g).map(|(a, b)| a * b).sum();
            regressor_tangent_into(model, &mut data, &mut tan, [&q, &qd, &qdd], dir, coulomb, &mut dw);
            let by_tangent: f64 = dw.iter().zip(&g).map(|(a, b)| a * b).sum();
            let scale = fd.abs().max(1.0);
            assert!((got[j] - fd).abs() < 1e-6 * scale, "model {} seed {seed} order {order} joint {j}: adjoint {} against differences {fd}", model.name, got[j]);
            assert!((got[j] - by_tangent).abs() < 1e-10 * scale, "model {} seed {seed} order {order} joint {j}: adjoint {} against the tangent {by_tangent}", model.name, got[j]);
        }
    }
}

#[test]
fn regressor_adjoint_matches_central_differences_and_the_tangent_on_random_robots() {
    for seed in 0..60 {
        check_adjoint(&random_model(seed, true), seed);
    }
    let tx40 = ModelSource::Example("tx40".into()).load().unwrap();
    let t = Transmission::new(&[32.0, 32.0, 45.0, -48.0, 45.0, 32.0], &[[6.0, 5.0, 32.0]], None, "transmission").unwrap();
    let coupled = tx40.with_transmission(Some(t)).unwrap();
    for seed in 0..10 {
        check_adjoint(&coupled, seed);
    }
}

/// The design problem's gradient and `JF1' d` (torque limits and a floor on): the adjoint and
/// the tangent way agree, and both match central differences of the objective and of `d . F1`.
#[test]
fn design_gradient_and_constraint_jacobian_match_central_differences_both_ways() {
    use idim::excite::{Cartesian, Gradient, Problem, RestSeries};
    let text = std::fs::read_to_string(common::example("planar2/model.toml")).unwrap();
    let text = text.replacen("qd_max = 3.0", "qd_max = 3.0\ntau_max = 12.0", 1).replacen("qd_max = 4.0", "qd_max = 4.0\ntau_max = 3.5", 1);
    let planar = idim::model::model_from_toml_str(&text).unwrap();
    let tx40 = ModelSource::Example("tx40".into()).load().unwrap();
    let coupled = tx40.with_transmission(Some(Transmission::new(&[32.0, 32.0, 45.0, -48.0, 45.0, 32.0], &[[6.0, 5.0, 32.0]], None, "transmission").unwrap())).unwrap();
    for (model, torque, criterion) in [(&planar, true, Criterion::Cond), (&coupled, false, Criterion::Cond), (&planar, true, Criterion::Birdy), (&coupled, false, Criterion::Logdet)] {
        let n = model.dof();
        let base = BaseParameters::compute(model, &BaseOptions::default()).unwrap();
        let series = RestSeries::new(10.0, vec![0.1; n], 4).unwrap();
        let floor = Cartesian { floor: Some(-5.0), bounds: None };
        let x: Vec<f64> = (0..series.n_free()).map(|k| 0.2 * ((k as f64) * 1.7).sin()).collect();
        let make = |mode| {
            let mut p = Problem::new(model, series.clone(), 37, criterion, base.independent.clone(), Coulomb::Smooth { alpha: 20.0 }, torque, &floor, 0.003);
            p.gradient = mode;
            p.softness.set(16.0);
            p
        };
        let (pa, pt) = (make(Gradient::Adjoint), make(Gradient::Tangent));
        let (mut ga, mut gt) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        pa.gradient(&x, &mut ga);
        pt.gradient(&x, &mut gt);
        let nc = pa.n_constraints();
        let d: Vec<f64> = (0..nc).map(|r| ((r as f64) * 0.61).cos()).collect();
        let (mut ja, mut jt) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        pa.constraints_jacobian_t(&x, &d, &mut ja);
        pt.constraints_jacobian_t(&x, &d, &mut jt);
        let scale = |v: &[f64]| v.iter().fold(1e-12f64, |m, a| m.max(a.abs()));
        for (a, t, what) in [(&ga, &gt, "gradient"), (&ja, &jt, "JF1' d")] {
            let err = a.iter().zip(t).fold(0.0f64, |m, (p, q)| m.max((p - q).abs())) / scale(t);
            assert!(err < 1e-10, "{} {criterion:?}: {what} adjoint against tangent {err:.2e}", model.name);
        }
        let fresh = make(Gradient::Adjoint);
        let mut f1 = vec![0.0; nc];
        let mut dotf1 = |x: &[f64]| {
            fresh.constraints(x, &mut f1);
            f1.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>()
        };
        for k in 0..x.len() {
            let fd_obj = richardson(|x| fresh.objective(x), &x, k);
            assert!((fd_obj - ga[k]).abs() < 1e-6 * scale(&ga), "{} {criterion:?}: d objective / dx{k}: {} against {fd_obj}", model.name, ga[k]);
            let fd = richardson(&mut dotf1, &x, k);
            assert!((fd - ja[k]).abs() < 1e-6 * scale(&ja), "{}: d(d.F1)/dx{k}: {} against {fd}", model.name, ja[k]);
        }
    }
}

/// `df/dx_k` by central differences at `h` and `h/2` with Richardson's extrapolation: the
/// criterion is curved enough (TX40: `h^2` error 1e-3 at `h = 1e-5`) and its eigenvalues'
/// rounding noisy enough below `1e-6` that one step cannot resolve 1e-6.
fn richardson(mut f: impl FnMut(&[f64]) -> f64, x: &[f64], k: usize) -> f64 {
    let mut d = |h: f64| {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[k] += h;
        xm[k] -= h;
        (f(&xp) - f(&xm)) / (2.0 * h)
    };
    let (d1, d2) = (d(2e-5), d(1e-5));
    (4.0 * d2 - d1) / 3.0
}

// ---------------------------------------------------------------------------------------
// Designs.

use idim::base::{BaseOptions, BaseParameters};
use idim::excite::{design, output, Criterion, ExciteOptions};
use idim::trajectory::{Fourier, Trajectory};

fn tx40() -> idim::model::Model {
    ModelSource::Example("tx40".into()).load().unwrap()
}

/// `cond` of the column-normalised base regressor along `traj` at `rate`, with `sign`, by SVD
/// (independent of the design's eigen-decomposition of the Gram matrix).
fn cond_by_svd(model: &idim::model::Model, traj: &Fourier, period: f64, rate: f64) -> f64 {
    let base = BaseParameters::compute(model, &BaseOptions::default()).unwrap();
    let n = model.dof();
    let samples = (period * rate).round() as usize;
    let mut w = nalgebra::DMatrix::zeros(samples * n, base.rank());
    let mut data = Data::new(model);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut row = vec![0.0; n * model.n_std()];
    for s in 0..samples {
        traj.eval(s as f64 / rate, &mut q, &mut qd, &mut qdd);
        // At rest (t = 0) the analytic series gives |qd| ~ 1e-17 of rounding: sign(qd) = 0 there.
        qd.iter_mut().filter(|v| v.abs() < 1e-12).for_each(|v| *v = 0.0);
        regressor_into(model, &mut data, &q, &qd, &qdd, Coulomb::Sign, &mut row);
        for i in 0..n {
            for (b, &c) in base.independent.iter().enumerate() {
                w[(s * n + i, b)] = row[i * model.n_std() + c];
            }
        }
    }
    for mut c in w.column_iter_mut() {
        let norm = c.norm();
        c /= norm;
    }
    let sv = w.singular_values();
    sv.max() / sv.min()
}

/// Every limit at 1 kHz, evaluating the analytic series (not the optimiser's samples), and
/// rest at `q0` at the start and end of the period.
fn assert_limits_hold(model: &idim::model::Model, traj: &Fourier, q0: &[f64], period: f64) {
    let n = model.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let samples = (period * 1000.0) as usize;
    for s in 0..=samples {
        let t = period * s as f64 / samples as f64;
        traj.eval(t, &mut q, &mut qd, &mut qdd);
        for (j, joint) in model.joints().iter().enumerate() {
            let l = joint.limits;
            assert!(q[j] >= l.q_min && q[j] <= l.q_max, "joint {j} at t = {t}: q = {} outside [{}, {}]", q[j], l.q_min, l.q_max);
            assert!(qd[j].abs() <= l.qd_max, "joint {j} at t = {t}: qd = {} (limit {})", qd[j], l.qd_max);
            assert!(qdd[j].abs() <= l.qdd_max, "joint {j} at t = {t}: qdd = {} (limit {})", qdd[j], l.qdd_max);
        }
        if s == 0 || s == samples {
            for j in 0..n {
                assert!((q[j] - q0[j]).abs() < 1e-9 && qd[j].abs() < 1e-9 && qdd[j].abs() < 1e-9, "not at rest at q0 at t = {t}");
            }
        }
    }
}

#[test]
fn tx40_cond_design_beats_random_series_and_respects_every_limit_at_1khz() {
    let model = tx40();
    // The defaults: the design stops on counts, so a loaded machine gives the same one.
    let o = ExciteOptions::default();
    let d = design(&model, &o).unwrap();
    assert!(d.figures.cond <= 0.4 * d.random_best.cond, "designed cond {} against random best {}", d.figures.cond, d.random_best.cond);
    // The figures, recomputed independently from the written trajectory.
    let svd = cond_by_svd(&model, &d.trajectory, o.period, o.rate);
    assert!((svd - d.figures.cond).abs() < 1e-6 * svd, "cond by SVD {svd} against the design's {}", d.figures.cond);
    let random = idim::excite::RestSeries::new(o.period, d.series.q0.clone(), o.harmonics).unwrap().trajectory(&d.random_best_x);
    let svd_r = cond_by_svd(&model, &random, o.period, o.rate);
    assert!((svd_r - d.random_best.cond).abs() < 1e-6 * svd_r);
    assert_limits_hold(&model, &d.trajectory, &d.series.q0, o.period);
    assert_limits_hold(&model, &random, &d.series.q0, o.period);
    // The criterion's 10 Hz sampling is representative of the 1 kHz one.
    assert!((d.cond_dense - d.figures.cond).abs() < 0.03 * d.figures.cond, "{} at 1 kHz, {} at 10 Hz", d.cond_dense, d.figures.cond);
    assert!(d.starts.iter().all(|s| s.stopped_by != "safety time limit") && !d.stopped_by_time_limit);
}

#[test]
fn tx40_twenty_harmonic_design_is_within_0_4_of_the_random_best_in_the_default_budget() {
    // BIRDy's designs have 20 harmonics: 38 coefficients per joint, 228 in all.
    let model = tx40();
    let o = ExciteOptions { harmonics: 20, rate: 40.0, seed: 3, ..ExciteOptions::default() };
    let d = design(&model, &o).unwrap();
    assert!(d.figures.cond <= 0.4 * d.random_best.cond, "designed cond {} against random best {}", d.figures.cond, d.random_best.cond);
    let svd = cond_by_svd(&model, &d.trajectory, o.period, 1000.0);
    assert!((svd - d.cond_dense).abs() < 1e-6 * svd, "cond at 1 kHz by SVD {svd} against the design's {}", d.cond_dense);
    assert!(d.starts.iter().all(|s| s.evaluations <= o.evaluations + 1), "a start overran the evaluation budget");
    assert_limits_hold(&model, &d.trajectory, &d.series.q0, o.period);
}

#[test]
fn planar_arm_and_emps_designs_separate_their_parameters() {
    for (name, names) in [("planar2", vec!["ZZ1R", "Fv1", "Fc1"]), ("emps", vec!["M1R", "Fv1", "Fc1", "OFF1"])] {
        let model = ModelSource::Example(name.into()).load().unwrap();
        let o = ExciteOptions::default();
        let d = design(&model, &o).unwrap();
        assert!(d.figures.cond < d.random_best.cond, "{name}: {} against {}", d.figures.cond, d.random_best.cond);
        assert!(d.figures.cond < 5.0, "{name}: cond {}", d.figures.cond);
        for n in names {
            let i = d.names.iter().position(|x| x.starts_with(n)).unwrap_or_else(|| panic!("{name}: no {n} in {:?}", d.names));
            if let Some(p) = d.figures.percent_sigma[i] {
                assert!(p.is_finite() && p < 100.0, "{name}: {n} %sigma {p}");
            }
        }
        assert_limits_hold(&model, &d.trajectory, &d.series.q0, o.period);
    }
}

/// Median `%sigma` of an IDIM-LS on a closed-loop simulation of `traj` with 0.5 N m of torque
/// noise (reference derivatives, as in the paper's simulations).
fn simulated_median_percent_sigma(dir: &std::path::Path, tag: &str, traj_toml: &str, nonzero: &[String]) -> f64 {
    let n = 6;
    let scenario = dir.join(format!("{tag}.toml"));
    let model = common::example("tx40/model.toml").display().to_string();
    std::fs::write(
        &scenario,
        format!(
            "plant = \"{model}\"\nduration = 10.0\nrate = 1000.0\nsubsteps = 2\nplant_friction = {{ kind = \"smooth\", alpha = 1000.0 }}\nseed = 7\n\
             [controller]\nkind = \"ctc\"\ninitial = \"true\"\nedot = \"error-difference\"\n[sensors]\ntorque_noise = [0.5]\n{traj_toml}"
        ),
    )
    .unwrap();
    let log = dir.join(format!("{tag}.csv"));
    let (code, _, err) = common::idim_cli(&["simulate", &scenario.display().to_string(), "-o", &log.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let cfg = dir.join(format!("{tag}-id.toml"));
    let cols = |p: &str| format!("[{}]", (1..=n).map(|j| format!("\"{p}{j}\"")).collect::<Vec<_>>().join(", "));
    std::fs::write(
        &cfg,
        format!(
            "model = \"{model}\"\ndata = \"{}\"\n[columns]\nq = {}\nqd = {}\nqdd = {}\n[processing]\nderivatives = \"logged\"\ndrop_start = 0\ndecimate = 1\n",
            log.display(),
            cols("qr"),
            cols("qdr"),
            cols("qddr")
        ),
    )
    .unwrap();
    let json = dir.join(format!("{tag}-id.json"));
    let (code, _, err) = common::idim_cli(&["identify", &cfg.display().to_string(), "--json", &json.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let v = common::json(json);
    let mut p: Vec<f64> = v["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| nonzero.iter().any(|n| e["name"] == n.as_str()))
        .map(|e| e["std_pct"].as_f64().unwrap_or(f64::INFINITY))
        .collect();
    assert!(p.len() > 20, "{v}");
    p.sort_by(f64::total_cmp);
    p[p.len() / 2]
}

#[test]
fn tx40_logdet_design_halves_the_median_sigma_predicted_and_in_a_simulated_identification() {
    let model = tx40();
    let o = ExciteOptions { criterion: Criterion::Logdet, ..ExciteOptions::default() };
    let d = design(&model, &o).unwrap();
    let (ours, random) = (d.figures.median_percent_sigma, d.random_best.median_percent_sigma);
    assert!(2.0 * ours <= random, "predicted median %sigma {ours} against {random} for the best random series");
    assert!(d.figures.logdet > d.random_best.logdet);
    assert_limits_hold(&model, &d.trajectory, &d.series.q0, o.period);
    let dir = std::env::temp_dir().join(format!("idim-excite-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Over the base parameters whose true value is not zero, as the prediction.
    let nonzero: Vec<String> = d.names.iter().zip(&d.base_values).filter(|(_, v)| **v != 0.0).map(|(n, _)| n.clone()).collect();
    let sim_ours = simulated_median_percent_sigma(&dir, "designed", &output::series_toml(&d.series, &d.x), &nonzero);
    let sim_random = simulated_median_percent_sigma(&dir, "random", &output::series_toml(&d.series, &d.random_best_x), &nonzero);
    eprintln!("simulated identification: median %sigma {sim_ours} designed, {sim_random} best random");
    assert!(2.0 * sim_ours <= sim_random, "simulated median %sigma {sim_ours} against {sim_random}");
}

// ---------------------------------------------------------------------------------------
// The command line: outputs that the rest of idim reads, and refusals.

fn tmp(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("idim-excite-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn excite_writes_json_csv_and_a_trajectory_that_simulate_reads() {
    let dir = tmp("cli");
    let (json, toml, csv) = (dir.join("x.json"), dir.join("traj.toml"), dir.join("traj.csv"));
    let s = |p: &std::path::Path| p.display().to_string();
    let (code, out, err) = common::idim_cli(&["excite", "planar2", "--json", &s(&json), "-o", &s(&toml), "--report", &s(&dir)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("cond") && out.contains("random"), "{out}");
    let v = common::json(json);
    for k in ["criterion", "cond", "random_best_cond", "evaluations", "timing"] {
        assert!(!v[k].is_null(), "{k} missing in {v}");
    }
    assert!(v["cond"].as_f64().unwrap() < v["random_best_cond"].as_f64().unwrap());
    assert!(std::fs::read_to_string(dir.join("index.html")).unwrap().contains("Predicted %σ"));
    let (code, _, err) = common::idim_cli(&["excite", "planar2", "--output-rate", "50", "-o", &s(&csv)]);
    assert_eq!(code, 0, "{err}");
    let t = idim::io::Table::read_csv(&csv).unwrap();
    assert_eq!(t.names, ["t", "q1", "q2", "qd1", "qd2", "qdd1", "qdd2"]);
    assert_eq!(t.rows(), 500);
    assert!((t.column("t").unwrap()[1] - 0.02).abs() < 1e-12);
    // A scenario reads the designed series from the TOML file.
    let sc = dir.join("scenario.toml");
    std::fs::write(
        &sc,
        format!(
            "plant = \"{}\"\n[trajectory]\nkind = \"file\"\nfile = \"traj.toml\"\n[controller]\nkind = \"ctc\"\ninitial = \"true\"\n",
            common::example("planar2/model.toml").display()
        ),
    )
    .unwrap();
    let (code, out, err) = common::idim_cli(&["simulate", &s(&sc)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("10 s simulated"), "{out}");
}

#[test]
fn infeasible_designs_are_refused_by_name() {
    let dir = tmp("bad");
    let model = std::fs::read_to_string(common::example("planar2/model.toml")).unwrap();
    let slow = dir.join("slow.toml");
    std::fs::write(&slow, model.replacen("qd_max = 3.0", "qd_max = 1e-12", 1)).unwrap();
    let zero = dir.join("zero.toml");
    std::fs::write(&zero, model.replacen("qd_max = 3.0", "qd_max = 0.0", 1)).unwrap();
    let nolimit = dir.join("nolimit.toml");
    std::fs::write(&nolimit, model.lines().filter(|l| !l.trim_start().starts_with("tau_max")).collect::<Vec<_>>().join("\n")).unwrap();
    let (slow, zero, nolimit) = (slow.display().to_string(), zero.display().to_string(), nolimit.display().to_string());
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["excite", "planar2", "--q0", "0.0,3.5"], "q0[2] = 3.5 is outside"),
        (vec!["excite", "planar2", "--q0", "0.0"], "1 values for a 2-joint model"),
        (vec!["excite", &slow, "--evaluations", "200"], "no exciting trajectory within the limits"),
        (vec!["excite", "planar2", "--range-fraction", "0"], "expected a fraction in (0, 1]"),
        (vec!["excite", "planar2", "--range-fraction", "1.5"], "expected a fraction in (0, 1]"),
        (vec!["excite", "planar2", "--range-fraction", "0.5", "--q0", "0.0,2.0"], "left by --range-fraction 0.5"),
        (vec!["excite", "planar2", "--output-rate", "0"], "output-rate"),
        (vec!["excite", "planar2", "--evaluations", "0"], "criterion evaluations per start"),
        (vec!["excite", "planar2", "--iterations", "0"], "inner iterations"),
        (vec!["excite", &zero], "qd_max, qdd_max and tau_max must be positive"),
        (vec!["excite", "planar2", "--harmonics", "1"], "at least 2 harmonics"),
        (vec!["excite", "planar2", "--criterion", "trace"], "expected `cond`, `logdet` or `birdy`"),
        (vec!["excite", "planar2", "--period=-1"], "period"),
        (vec!["excite", "planar2", "--rate", "0"], "rate"),
        (vec!["excite", "planar2", "--floor", "0.5"], "outside [0.5, inf]"),
        (vec!["excite", "planar2", "--box", "1,2,3"], "xmin,ymin,zmin,xmax,ymax,zmax"),
        // Checked before the design: an output it cannot write, a limit the model lacks.
        (vec!["excite", "planar2", "-o", "x.json"], "use a .toml (a scenario's [trajectory]) or .csv"),
        (vec!["excite", "planar2", "-o", "/nonexistent-idim-dir/x.csv"], "the folder /nonexistent-idim-dir does not exist"),
        (vec!["excite", "planar2", "--json", "/nonexistent-idim-dir/x.json"], "the folder /nonexistent-idim-dir does not exist"),
        (vec!["excite", &nolimit, "--torque-limits"], "has no torque limit on any joint"),
        (vec!["bench", "planar2", "--states", "0"], "--states"),
        (vec!["bench", "planar2", "--repeats", "0"], "--repeats"),
    ];
    for (args, needle) in cases {
        let (code, out, err) = common::idim_cli(&args);
        assert_eq!(code, 1, "{args:?} should fail: {out}");
        assert!(err.contains(needle), "{args:?}: `{err}` does not say `{needle}`");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn torque_limits_and_a_floor_hold_on_the_dense_grid() {
    use idim::dynamics::rnea;
    let text = std::fs::read_to_string(common::example("planar2/model.toml")).unwrap();
    let text = text.replacen("qd_max = 3.0", "qd_max = 3.0\ntau_max = 12.0", 1).replacen("qd_max = 4.0", "qd_max = 4.0\ntau_max = 3.5", 1);
    let model = idim::model::model_from_toml_str(&text).unwrap();
    // Hanging down: little gravity torque to hold at rest.
    let q0 = Some(vec![-1.5, 0.0]);
    let free = design(&model, &ExciteOptions { q0: q0.clone(), ..ExciteOptions::default() }).unwrap();
    assert!(free.limit_use.iter().any(|u| u[3].unwrap() > 1.0), "the limits must bind for the test to mean something: {:?}", free.limit_use);
    let floor = -0.6;
    let o = ExciteOptions { q0, torque_limits: true, cartesian: idim::excite::Cartesian { floor: Some(floor), bounds: None }, ..ExciteOptions::default() };
    let d = design(&model, &o).unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for s in 0..10_000 {
        d.trajectory.eval(s as f64 * 1e-3, &mut q, &mut qd, &mut qdd);
        rnea(&model, &mut data, &q, &qd, &qdd, Coulomb::Sign, &mut tau);
        for j in 0..n {
            assert!(tau[j].abs() <= model.joint(j).limits.tau_max * (1.0 + 1e-9), "joint {j} at {s} ms: {} N m", tau[j]);
        }
        for p in idim::dynamics::frame_poses(&model, &mut data, &q) {
            assert!(p.pos.z >= floor - 1e-9, "an origin at z = {} below the floor", p.pos.z);
        }
    }
    assert!(d.figures.cond.is_finite() && d.figures.cond < 20.0, "{}", d.figures.cond);
}

#[test]
fn a_joint_that_cannot_move_is_refused_and_a_budget_cut_design_says_so() {
    let dir = tmp("degenerate");
    let model = std::fs::read_to_string(common::example("planar2/model.toml")).unwrap();
    // Joint 1 may move 2e-6 rad: the column-scaled cond stays small (every column has unit
    // norm), the design cannot identify the joint's inertia at any realistic noise.
    let pinned = dir.join("pinned.toml");
    std::fs::write(&pinned, model.replacen("q_min = -3.14159", "q_min = -1e-6", 1).replacen("q_max = 3.14159", "q_max = 1e-6", 1)).unwrap();
    let (code, out, err) = common::idim_cli(&["excite", &pinned.display().to_string(), "--evaluations", "300"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("no exciting trajectory within the limits identifies") && err.contains("joint shoulder's position range allows a motion of about 1.000e-6 rad"), "{err}");
    // A safety time limit far too short: the design is written, and both the screen and the
    // JSON say that the limit, not convergence, ended it (and that it depends on the machine).
    let json = dir.join("cut.json");
    let (code, out, err) = common::idim_cli(&["excite", "planar2", "--max-seconds", "0.01", "--json", &json.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("ended before converging") && out.contains("by the safety time limit of 0.01 s"), "{out}");
    let v = common::json(json);
    assert_eq!(v["converged"], false);
    assert_eq!(v["stopped_by_time_limit"], true);
    assert!(v["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains("depends on this machine")), "{v}");
    // On a fast machine a start may still converge inside the limit; every other one says
    // the limit ended it.
    let starts = v["starts"].as_array().unwrap();
    assert!(starts.iter().all(|s| s["converged"] == true || s["stopped_by"] == "safety time limit"), "{v}");
    assert!(starts.iter().any(|s| s["stopped_by"] == "safety time limit"), "{v}");
    // An evaluation budget far too small: a count, so reproducible, and said.
    let json = dir.join("budget.json");
    let (code, out, err) = common::idim_cli(&["excite", "planar2", "--evaluations", "20", "--json", &json.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("by the evaluation budget (20 per start"), "{out}");
    let v = common::json(json);
    assert_eq!(v["stopped_by_time_limit"], false);
    assert!(v["starts"].as_array().unwrap().iter().all(|s| s["stopped_by"] == "evaluation budget" && s["evaluations"].as_u64().unwrap() <= 21), "{v}");
}

/// The JSON of a design without its wall-clock figures.
fn without_timing(path: &std::path::Path) -> serde_json::Value {
    let mut v = common::json(path.to_path_buf());
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn one_seed_writes_identical_files_on_any_thread_count_and_the_output_rate_leaves_the_design_alone() {
    let dir = tmp("repro");
    let s = |p: std::path::PathBuf| p.display().to_string();
    let run = |tag: &str, extra: &[&str]| {
        let (toml, csv, json) = (dir.join(format!("{tag}.toml")), dir.join(format!("{tag}.csv")), dir.join(format!("{tag}.json")));
        let mut args = vec!["excite", "planar2", "--json"];
        let (t, c, j) = (s(toml.clone()), s(csv.clone()), s(json.clone()));
        args.push(&j);
        args.extend_from_slice(extra);
        let (code, out, err) = common::idim_cli(&[args.clone(), vec!["-o", &t]].concat());
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = common::idim_cli(&[args, vec!["-o", &c]].concat());
        assert_eq!(code, 0, "{err}");
        (std::fs::read_to_string(toml).unwrap(), std::fs::read_to_string(csv).unwrap(), without_timing(&json), out)
    };
    let one = run("one", &["--threads", "1"]);
    let two = run("two", &["--threads", "2"]);
    let rated = run("rated", &["--rate", "10", "--output-rate", "1000"]);
    assert_eq!(one.0, two.0, "the TOML depends on the thread count");
    assert_eq!(one.1, two.1, "the CSV depends on the thread count");
    assert_eq!(one.2, two.2, "the JSON (timing aside) depends on the thread count");
    assert_eq!(one.0, rated.0, "--rate 10 --output-rate 1000 is the default design");
    assert_eq!(one.1, rated.1);
    let t = idim::io::Table::read_csv(&dir.join("one.csv")).unwrap();
    assert_eq!(t.rows(), 10_000, "the CSV is at 1 kHz by default");
    assert!(one.3.contains("cond at the output rate 1000 Hz"), "{}", one.3);
    assert!(one.2["cond_at_output_rate"].as_f64().unwrap() > 0.0 && one.2["output_rate"] == 1000.0);
}

#[test]
fn a_range_fraction_holds_at_every_output_sample_with_rest_at_both_ends() {
    let dir = tmp("fraction");
    let (csv, json) = (dir.join("t.csv"), dir.join("t.json"));
    let f = 0.8;
    let (code, out, err) = common::idim_cli(&["excite", "planar2", "--range-fraction", "0.8", "--output-rate", "2000", "-o", &csv.display().to_string(), "--json", &json.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("no torque limit") && !out.contains("0.0 % of torque"), "{out}");
    let model = ModelSource::Example("planar2".into()).load().unwrap();
    let t = idim::io::Table::read_csv(&csv).unwrap();
    assert_eq!(t.rows(), 20_000);
    let v = common::json(json);
    let q0 = common::vec_of(&v["q0"]);
    for (j, joint) in model.joints().iter().enumerate() {
        let l = joint.limits;
        let (c, h) = (0.5 * (l.q_min + l.q_max), 0.5 * (l.q_max - l.q_min));
        let name = |p: &str| format!("{p}{}", j + 1);
        let (q, qd, qdd) = (t.column(&name("q")).unwrap(), t.column(&name("qd")).unwrap(), t.column(&name("qdd")).unwrap());
        for s in 0..t.rows() {
            assert!((q[s] - c).abs() <= f * h, "joint {j} sample {s}: q = {} outside the middle {f} of its range", q[s]);
            assert!(qd[s].abs() <= f * l.qd_max && qdd[s].abs() <= f * l.qdd_max, "joint {j} sample {s}: qd {} qdd {}", qd[s], qdd[s]);
        }
        assert!((q[0] - q0[j]).abs() < 1e-12 && qd[0].abs() < 1e-12 && qdd[0].abs() < 1e-12, "not at rest at t = 0");
        let used = &v["limit_use"][j];
        assert!(used["velocity"].as_f64().unwrap() <= f + 1e-9 && used["position"].as_f64().unwrap() <= 1.0, "{used}");
        assert!(used["torque"].is_null(), "no torque limit is `null`, not 0: {used}");
    }
    // Rest at the end of the period too, from the written coefficients.
    let period = v["period"].as_f64().unwrap();
    let traj = Fourier::at_rest(2.0 * std::f64::consts::PI / period, &q0, common::mat_of(&v["a"]), common::mat_of(&v["b"])).unwrap();
    let n = model.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    traj.eval(period, &mut q, &mut qd, &mut qdd);
    for j in 0..n {
        assert!((q[j] - q0[j]).abs() < 1e-9 && qd[j].abs() < 1e-9 && qdd[j].abs() < 1e-9, "not at rest at the end of the period");
    }
}

#[test]
fn every_criterion_rate_beats_the_random_series_or_says_so_and_birdy_is_an_option() {
    let model = ModelSource::Example("planar2".into()).load().unwrap();
    for rate in [10.0, 100.0, 1000.0] {
        let d = design(&model, &ExciteOptions { rate, ..ExciteOptions::default() }).unwrap();
        let ratio = d.figures.cond / d.random_best.cond;
        let said = d.warnings.iter().any(|w| w.contains("not within 0.4") || w.contains("not clearly better"));
        assert!(ratio <= 0.4 || said, "rate {rate}: ratio {ratio} and no warning: {:?}", d.warnings);
        assert_eq!(d.refine.is_some(), rate > 10.0, "rate {rate}: the starts run at 10 Hz, the best is refined at the rate");
        assert!(d.starts.iter().all(|s| s.rate == 10.0));
    }
    let o = ExciteOptions { criterion: Criterion::Birdy, ..ExciteOptions::default() };
    let d = design(&model, &o).unwrap();
    assert!(d.figures.birdy < 0.95 * d.random_best.birdy, "BIRDy's criterion {} against {} for the best random series", d.figures.birdy, d.random_best.birdy);
    assert_limits_hold(&model, &d.trajectory, &d.series.q0, o.period);
}
