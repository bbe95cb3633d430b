//! Closed-loop simulation speed (trajectory, controller, sensors, plant) against real time.
//! - TX40, CTC, 1 kHz, RK4 at 0.5 ms (2 sub-steps; halving the step changes the run by less
//!   than 1e-9 rad), smooth friction, 60 s simulated.
//! - EMPS, CTC, 1 kHz, smooth friction, RK4 at 1 ms (1 sub-step: 2.6e-9 m from a 40-sub-step
//!   run over 10 s), 62 s simulated; and with sticking friction at 10 sub-steps (3e-7 m).
//! Baseline in the same run: the EMPS loop at 10 sub-steps (the scenario default).
//! - BIRDy's TX40 loop replayed as IDIM-IV and DIDIM replay it (PD at 5 kHz, RK4, 1 s: 5000
//!   control steps, sampled at 1 kHz), beside 5000 x 4 forward dynamics of the TX40 alone (the
//!   RK4 stages' work): the replay's overhead over its dynamics.

use criterion::{criterion_group, criterion_main, Criterion};
use idim::simulation::{simulate, Scenario};
use std::path::PathBuf;

fn scenario(rel: &str, edits: &[(&str, &str)]) -> Scenario {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples");
    let path = root.join(rel);
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let dir = path.parent().unwrap().display().to_string();
    text = text.replace("plant = \"", &format!("plant = \"{dir}/"));
    Scenario::from_toml_str(&text).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10);
    let tx40 = scenario("tx40/scenario.toml", &[("duration = 20.0", "duration = 60.0"), ("torque_noise = [0.05]", "torque_noise = [0.0]")]);
    g.bench_function("tx40_60s_1khz", |b| b.iter(|| simulate(&tx40).unwrap().t.len()));
    let emps1 = scenario("emps/scenario.toml", &[("substeps = 10", "substeps = 1")]);
    g.bench_function("emps_62s_smooth_1_substep", |b| b.iter(|| simulate(&emps1).unwrap().t.len()));
    let emps10 = scenario("emps/scenario.toml", &[]);
    g.bench_function("emps_62s_smooth_baseline_10_substeps", |b| b.iter(|| simulate(&emps10).unwrap().t.len()));
    let sticky = scenario("emps/scenario.toml", &[("plant_friction = { kind = \"smooth\", alpha = 1000.0 }", "plant_friction = { kind = \"sign\" }")]);
    g.bench_function("emps_62s_sticking_10_substeps", |b| b.iter(|| simulate(&sticky).unwrap().t.len()));
    g.finish();
    replay(c);
}

fn replay(c: &mut Criterion) {
    use idim::dynamics::{forward_dynamics, Coulomb, Data};
    use idim::simulation::{ClosedLoop, ClosedLoopSpec, Integrator, PlantFriction};
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/birdy");
    let text = std::fs::read_to_string(root.join("scenario.toml")).unwrap();
    let s = Scenario::parse(&text, &root).unwrap();
    let model = s.plant.load().unwrap();
    let spec = ClosedLoopSpec { rate: s.rate, trajectory: s.trajectory.clone(), controller: s.controller.clone(), substeps: 1, integrator: Integrator::Rk4, plant_friction: PlantFriction::Sign, q0: None };
    let cl = ClosedLoop::new(&spec, &model).unwrap();
    let at: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-3).collect();
    let mut g = c.benchmark_group("closed_loop_replay");
    g.sample_size(10);
    g.bench_function("birdy_tx40_1s_5khz_rk4", |b| b.iter(|| cl.states_at(&model, 0.0, &at).unwrap().q[0].len()));
    // BIRDy's integrator inside IDIM-IV and DIDIM (the study's default): one forward dynamics
    // a control period instead of four.
    let euler = ClosedLoop::new(&ClosedLoopSpec { integrator: Integrator::Euler, ..spec.clone() }, &model).unwrap();
    g.bench_function("birdy_tx40_1s_5khz_euler", |b| b.iter(|| euler.states_at(&model, 0.0, &at).unwrap().q[0].len()));
    let mut d = Data::new(&model);
    let (q, qd, tau) = ([0.1, -0.4, 0.5, 0.2, 0.3, -0.1], [0.2, 0.1, -0.3, 0.5, 0.1, 0.2], [1.0, 20.0, 5.0, 0.5, 0.3, 0.1]);
    let mut qdd = [0.0; 6];
    g.bench_function("forward_dynamics_x20000_baseline", |b| b.iter(|| {
        for _ in 0..20_000 {
            forward_dynamics(&model, &mut d, &q, &qd, &tau, Coulomb::Sign, &mut qdd).unwrap();
        }
        qdd[0]
    }));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
