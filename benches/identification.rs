//! IDIM-LS end to end: the EMPS benchmark (read the MAT-file, filter, decimate, solve,
//! cross-validate) and a 6-joint, 60 s, 1 kHz log. Baseline measured in the same run: the
//! same EMPS identification without decimation (LS on all 24792 rows), which shows what the
//! parallel decimation costs and saves.

use criterion::{criterion_group, criterion_main, Criterion};
use idim::identification::*;
use idim::parameters::ParameterModel;
use idim::model::load_model;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn emps_once(cfg: &IdentifyConfig) -> f64 {
    let model = cfg.model.load().unwrap();
    let pm = ParameterModel::with_spec(&model, &cfg.parameters, &cfg.base).unwrap();
    let log = Log::read(&cfg.data[0].positions, &cfg.columns, &cfg.gains, 1, false).unwrap();
    let id = identify(&model, &pm, &log, &cfg.options).unwrap();
    let vlog = Log::read(&cfg.validate[0].positions, &cfg.columns, &cfg.gains, 1, false).unwrap();
    cross_validate(&model, &pm, &id.solution.values, &vlog, &cfg.options.processing).unwrap().relative_error_pct
}

/// A 60 s, 1 kHz log of the seed3 arm: its 10 s trajectory repeated six times.
fn six_joint_log() -> (idim::model::Model, Log) {
    let dir = root().join("tests/data/pinocchio/seed3_dof6");
    let model = load_model(dir.join("model.toml")).unwrap();
    let cfg = IdentifyConfig::load(root().join("examples/seed3_dof6/identify.toml")).unwrap();
    let base = Log::read(&dir.join("trajectory.csv"), &cfg.columns, &cfg.gains, 6, false).unwrap();
    let m = base.len() - 1;
    let mut log = base.clone();
    log.t.clear();
    log.q.iter_mut().for_each(|v| v.clear());
    log.tau.iter_mut().for_each(|v| v.clear());
    for rep in 0..6 {
        for k in 0..m {
            log.t.push((rep * m + k) as f64 * base.dt);
            for j in 0..6 {
                log.q[j].push(base.q[j][k]);
                log.tau[j].push(base.tau[j][k]);
            }
        }
    }
    (model, log)
}

fn bench(c: &mut Criterion) {
    let cfg = IdentifyConfig::load(root().join("examples/emps/identify.toml")).unwrap();
    let mut g = c.benchmark_group("idim_ls");
    g.sample_size(20);
    g.bench_function("emps_end_to_end", |b| b.iter(|| emps_once(&cfg)));
    let mut nodec = cfg.clone();
    nodec.options.processing.decimate = Some(1);
    g.bench_function("emps_baseline_without_decimation", |b| b.iter(|| emps_once(&nodec)));
    let (model, log) = six_joint_log();
    let cfg6 = IdentifyConfig::load(root().join("examples/seed3_dof6/identify.toml")).unwrap();
    let pm = ParameterModel::with_spec(&model, &cfg6.parameters, &cfg6.base).unwrap();
    g.sample_size(10);
    g.bench_function("six_joint_60s", |b| b.iter(|| identify(&model, &pm, &log, &cfg6.options).unwrap().fit.relative_error_pct));
    let mut one = cfg6.options.clone();
    one.processing.threads = 1;
    g.bench_function("six_joint_60s_one_thread", |b| b.iter(|| identify(&model, &pm, &log, &one).unwrap().fit.relative_error_pct));
    g.finish();
}

/// The real TX40 log (45 000 rows, two files, motor side, coupled wrist) end to end, against
/// reading its two CSV files alone in the same run (the I/O floor).
fn tx40_real(c: &mut Criterion) {
    let cfg = IdentifyConfig::load(root().join("examples/tx40/identify-real.toml")).unwrap();
    let mut g = c.benchmark_group("idim_ls_tx40_real");
    g.sample_size(10);
    g.bench_function("end_to_end", |b| b.iter(|| run(&cfg).unwrap().identification.fit.relative_error_pct));
    g.bench_function("read_csv_only_baseline", |b| {
        b.iter(|| {
            let p = idim::io::Table::read_csv(&cfg.data[0].positions).unwrap();
            let t = idim::io::Table::read_csv(&cfg.data[0].torques).unwrap();
            p.rows() + t.rows()
        })
    });
    g.finish();
}

/// Physically consistent IDIM-LS on the real TX40 log: the consistent solve from the
/// triangular factor of `[W | Y]` (the anchor: cvxpy + Clarabel from the reduced form,
/// 43-77 ms on 84-91 standard parameters) against the unconstrained LS from the same factor,
/// and the whole consistent identification against the unconstrained one, in the same run.
fn tx40_consistent(c: &mut Criterion) {
    let plain = IdentifyConfig::load(root().join("examples/tx40/identify-real.toml")).unwrap();
    let mut cons = plain.clone();
    cons.options.estimation.consistency = idim::consistency::ConsistencyMode::Lmi;
    let r = run(&plain).unwrap();
    let (model, pm, id) = (&r.model, &r.parameters, &r.identification);
    let obs = &id.observation;
    let w = obs.w.dense().expect("the TX40 log's W is held whole");
    let mut aug = nalgebra::DMatrix::zeros(w.nrows(), w.ncols() + 1);
    aug.columns_mut(0, w.ncols()).copy_from(w);
    aug.set_column(w.ncols(), &obs.y);
    let factor = idim::linalg::triangular_factor(aug);
    let prior = idim::consistency::prior_of(model, pm);
    let settings = idim::consistency::Consistency::default();
    let mut g = c.benchmark_group("consistency_tx40_real");
    g.sample_size(10);
    g.bench_function("consistent_solve_from_factor", |b| b.iter(|| idim::consistency::solve(model, pm, &factor, &id.solution.values, &prior, &settings).unwrap().relative_error_pct));
    g.bench_function("ls_from_factor_baseline", |b| b.iter(|| solve_reduced(&factor, w, &obs.y, plain.options.estimation.sigma, plain.options.estimation.rank_tol).unwrap().rank));
    g.bench_function("consistent_identification", |b| b.iter(|| run(&cons).unwrap().identification.fit.relative_error_pct));
    g.bench_function("unconstrained_identification_baseline", |b| b.iter(|| run(&plain).unwrap().identification.fit.relative_error_pct));
    g.finish();
}

/// The defaults on the real TX40 log (every processing key left out): the settings chosen by
/// validation among the candidates, against the rules' settings alone (`select = false`, one
/// observation) in the same run: the selection's cost is the ratio. The log is read once,
/// outside the timing.
fn tx40_defaults(c: &mut Criterion) {
    let mut cfg = IdentifyConfig::load(root().join("examples/tx40/identify-real.toml")).unwrap();
    cfg.options.processing = Processing::default();
    let model = cfg.load_model().unwrap();
    let pm = ParameterModel::with_spec(&model, &cfg.parameters, &cfg.base).unwrap();
    let logs = read_experiments(&cfg, &model, &cfg.data).unwrap();
    let mut rules = cfg.options.clone();
    rules.processing.select = false;
    let mut g = c.benchmark_group("defaults_tx40_real");
    g.sample_size(10);
    g.bench_function("selected_by_validation", |b| b.iter(|| identify_experiments(&model, &pm, &logs, &cfg.options).unwrap().fit.relative_error_pct));
    g.bench_function("rules_only_baseline", |b| b.iter(|| identify_experiments(&model, &pm, &logs, &rules).unwrap().fit.relative_error_pct));
    g.finish();
}

criterion_group!(benches, bench, tx40_real, tx40_consistent, tx40_defaults);
criterion_main!(benches);
