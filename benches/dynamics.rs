//! Dynamics kernels on the TX40. Baseline measured in the same run: the regressor built
//! column by column from `14 n` inverse-dynamics calls with unit parameter vectors (the
//! naive numerical regressor), against which the one-pass regressor is reported as a ratio.

use criterion::{criterion_group, criterion_main, Criterion};
use idim::dynamics::*;
use idim::model::{example_model, Model};
use std::hint::black_box;

fn states(n: usize, count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|s| (0..3 * n).map(|k| ((s * 31 + k * 17) as f64 * 0.618).sin() * 2.0).collect())
        .collect()
}

fn naive_regressor(unit_models: &[Model], data: &mut [Data], q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
    let n = q.len();
    let ncol = unit_models.len();
    let mut tau = vec![0.0; n];
    for (c, (m, d)) in unit_models.iter().zip(data.iter_mut()).enumerate() {
        rnea(m, d, q, qd, qdd, Coulomb::Sign, &mut tau);
        for i in 0..n {
            out[i * ncol + c] = tau[i];
        }
    }
}

fn bench(c: &mut Criterion) {
    kernels(c, &example_model("tx40").unwrap().unwrap(), "tx40");
    // The URDF that benches/pinocchio/run.sh gives Pinocchio's C++ kernels, for the ratios.
    let urdf = idim::model::load_model(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tx40/tx40.urdf")).unwrap();
    kernels(c, &urdf, "tx40_urdf_kernels");
}

fn kernels(c: &mut Criterion, model: &Model, group: &str) {
    let model = model.clone();
    let n = model.dof();
    let xs = states(n, 64);
    let mut d = Data::new(&model);
    let mut tau = vec![0.0; n];
    let mut reg = vec![0.0; n * model.n_std()];
    let mut acc = vec![0.0; n];
    let mut g = c.benchmark_group(group);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % xs.len();
        &xs[k]
    };
    g.bench_function("idm", |b| b.iter(|| {
        let x = next();
        rnea(&model, &mut d, &x[..n], &x[n..2 * n], &x[2 * n..], Coulomb::Sign, &mut tau);
        black_box(&tau);
    }));
    g.bench_function("regressor", |b| b.iter(|| {
        let x = next();
        regressor_into(&model, &mut d, &x[..n], &x[n..2 * n], &x[2 * n..], Coulomb::Sign, &mut reg);
        black_box(&reg);
    }));
    g.bench_function("mass_matrix", |b| b.iter(|| {
        let x = next();
        black_box(mass_matrix(&model, &mut d, &x[..n]));
    }));
    // The URDF's last link has no inertia (M singular): forward dynamics refuses it.
    let x0 = &xs[0];
    let fd_defined = forward_dynamics(&model, &mut d, &x0[..n], &x0[n..2 * n], &x0[2 * n..], Coulomb::Sign, &mut acc).is_ok();
    if fd_defined { g.bench_function("forward_dynamics", |b| b.iter(|| {
        let x = next();
        forward_dynamics(&model, &mut d, &x[..n], &x[n..2 * n], &x[2 * n..], Coulomb::Sign, &mut acc).unwrap();
        black_box(&acc);
    })); }
    // Baseline: 84 unit-parameter models, one IDM call each.
    let unit_models: Vec<Model> = (0..model.n_std())
        .map(|c| {
            let mut chi = vec![0.0; model.n_std()];
            chi[c] = 1.0;
            model.with_standard_parameters(&chi).unwrap()
        })
        .collect();
    let mut unit_data: Vec<Data> = unit_models.iter().map(Data::new).collect();
    g.bench_function("regressor_baseline_column_by_column", |b| b.iter(|| {
        let x = next();
        naive_regressor(&unit_models, &mut unit_data, &x[..n], &x[n..2 * n], &x[2 * n..], &mut reg);
        black_box(&reg);
    }));
    g.finish();
}

/// Loading a URDF (parse, tree, frames, merged inertias) against parsing it alone with
/// urdf-rs, in the same run.
fn urdf(c: &mut Criterion) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tx40/tx40.urdf")).unwrap();
    let mut g = c.benchmark_group("urdf_tx40");
    g.bench_function("load_model", |b| b.iter(|| black_box(idim::model::urdf::model_from_urdf_str(&text).unwrap().dof())));
    g.bench_function("parse_only_baseline", |b| b.iter(|| black_box(urdf_rs::read_from_string(&text).unwrap().joints.len())));
    g.finish();
}

/// The batch regressor over 100 000 TX40 states (the Python package's batch call without
/// Python), on one thread and on every core, against the one-state loop in the same run.
fn batch(c: &mut Criterion) {
    let model = example_model("tx40").unwrap().unwrap();
    let n = model.dof();
    let count = 100_000;
    let xs = states(n, count);
    let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
    for x in &xs {
        q.extend_from_slice(&x[..n]);
        qd.extend_from_slice(&x[n..2 * n]);
        qdd.extend_from_slice(&x[2 * n..]);
    }
    let mut out = vec![0.0; count * n * model.n_std()];
    let mut g = c.benchmark_group("tx40_100k_states");
    g.sample_size(10);
    g.bench_function("regressor_one_state_loop_baseline", |b| b.iter(|| {
        let mut d = Data::new(&model);
        let p = n * model.n_std();
        for s in 0..count {
            regressor_into(&model, &mut d, &q[s * n..(s + 1) * n], &qd[s * n..(s + 1) * n], &qdd[s * n..(s + 1) * n], Coulomb::Sign, &mut out[s * p..(s + 1) * p]);
        }
        black_box(&out);
    }));
    g.bench_function("regressor_batch_1_thread", |b| b.iter(|| {
        regressor_batch(&model, &q, &qd, &qdd, Coulomb::Sign, &mut out, 1);
        black_box(&out);
    }));
    g.bench_function("regressor_batch_all_threads", |b| b.iter(|| {
        regressor_batch(&model, &q, &qd, &qdd, Coulomb::Sign, &mut out, 0);
        black_box(&out);
    }));
    // The output on a 64-byte boundary, and 16 bytes past one (as a large NumPy array is).
    let mut wide = vec![0.0; out.len() + 8];
    let aligned = (8 - (wide.as_ptr() as usize % 64) / 8) % 8;
    for (name, start) in [("regressor_batch_all_threads_output_line_aligned", aligned), ("regressor_batch_all_threads_output_16_bytes_past", aligned + 2)] {
        g.bench_function(name, |b| b.iter(|| {
            let len = out.len();
            regressor_batch(&model, &q, &qd, &qdd, Coulomb::Sign, &mut wide[start..start + len], 0);
            black_box(&wide);
        }));
    }
    g.finish();
    // The kernels' arithmetic without the memory traffic: 64 states (256 KB of output, in L2).
    let small = 64;
    let p = n * model.n_std();
    let mut g = c.benchmark_group("tx40_64_states_in_cache");
    g.bench_function("regressor_one_state_loop_baseline", |b| b.iter(|| {
        let mut d = Data::new(&model);
        for s in 0..small {
            regressor_into(&model, &mut d, &q[s * n..(s + 1) * n], &qd[s * n..(s + 1) * n], &qdd[s * n..(s + 1) * n], Coulomb::Sign, &mut out[s * p..(s + 1) * p]);
        }
        black_box(&out);
    }));
    g.bench_function("regressor_batch_lanes_1_thread", |b| b.iter(|| {
        regressor_batch(&model, &q[..small * n], &qd[..small * n], &qdd[..small * n], Coulomb::Sign, &mut out[..small * p], 1);
        black_box(&out);
    }));
    g.finish();
}

criterion_group!(benches, bench, urdf, batch);
criterion_main!(benches);
