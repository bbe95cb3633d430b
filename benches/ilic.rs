//! IDIM-ILIC costs on the TX40: one control step (CTC plus feeding the identifier with the
//! hold-averaged regressor), the same with windows ending and the update on a worker thread
//! (freezes, block copies, swaps), and one window solve (10 s window). Baseline in the same
//! run: the plain CTC step without the identifier.

use criterion::{criterion_group, criterion_main, Criterion};
use idim::control::{Controller, Ctc, EdotMode};
use idim::identification::Estimation;
use idim::parameters::{FrictionModel, ParameterModel};
use idim::ilic::{CoulombColumn, Formulation, Identifier, IlicController, IlicOptions};
use idim::model::example_model;
use idim::trajectory::{Fourier, Trajectory};

/// The window solve's defaults (`[ilic]`): unbiased sigma, rank tolerance 1e-6.
fn ilic_estimation() -> Estimation {
    idim::ilic::IlicSettings::default().estimation()
}

fn bench(c: &mut Criterion) {
    let model = example_model("tx40").unwrap().unwrap();
    let n = model.dof();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, false).unwrap();
    let chi = pm.values_of(&model);
    let traj = Fourier::exciting(&model, 0.628, 5, 3, 0.5).unwrap();
    let mk_ctc = || Ctc::new(&model, pm.clone(), chi.clone(), 125.0, 0.7, 1000.0, EdotMode::ErrorDifference, 1e-3).unwrap();
    // A 20 s window; at most 15000 steps are timed per sample, so no solve runs inside.
    let mk_ilic = || IlicController::new(mk_ctc(), &model, Box::new(traj.clone()), &IlicOptions { formulation: Formulation::Improved, column: CoulombColumn::Atan, alpha: 1000.0, sigma_max: 15.0, dt: 1e-3, window: 20_000, update_every: 20_000, lowpass: 5.0, keep: 50, rest_mask: true, estimation: ilic_estimation(), torque_limit: Vec::new(), settle_samples: 0, trust: 0.5, swap_delay: 0 }).unwrap();
    let mut ctc = mk_ctc();
    let (mut qr, mut qdr, mut qddr, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut g = c.benchmark_group("ilic_tx40");
    let mut k = 0usize;
    g.bench_function("control_step_ctc_plus_identifier", |b| b.iter_custom(|iters| {
        let steps = iters.clamp(1, 15_000);
        let mut ilic = mk_ilic();
        let start = std::time::Instant::now();
        for s in 0..steps {
            traj.eval(s as f64 * 1e-3, &mut qr, &mut qdr, &mut qddr);
            ilic.command(&qr, &qr, &qdr, &qddr, &mut tau);
        }
        std::time::Duration::from_secs_f64(start.elapsed().as_secs_f64() * iters as f64 / steps as f64)
    }));
    // The control half with the update on its worker: windows of 2 s every 0.5 s, so that
    // windows end, are frozen and copied, and updates are swapped in within the timed steps.
    let mk_threaded = || {
        let o = IlicOptions { formulation: Formulation::Improved, column: CoulombColumn::Atan, alpha: 1000.0, sigma_max: 15.0, dt: 1e-3, window: 2_000, update_every: 500, lowpass: 5.0, keep: 10, rest_mask: true, estimation: ilic_estimation(), torque_limit: Vec::new(), settle_samples: 0, trust: 0.5, swap_delay: 20 };
        let (control, updater) = IlicController::new(mk_ctc(), &model, Box::new(traj.clone()), &o).unwrap().into_halves();
        (control, idim::ilic::UpdateThread::spawn(updater).unwrap())
    };
    g.bench_function("control_step_with_the_update_on_a_worker", |b| b.iter_custom(|iters| {
        let steps = iters.clamp(1, 20_000);
        let (mut control, _worker) = mk_threaded();
        let start = std::time::Instant::now();
        for s in 0..steps {
            traj.eval(s as f64 * 1e-3, &mut qr, &mut qdr, &mut qddr);
            control.step_with_reference(&qr, &qr, &qdr, &qddr, &mut tau);
        }
        std::time::Duration::from_secs_f64(start.elapsed().as_secs_f64() * iters as f64 / steps as f64)
    }));
    g.bench_function("control_step_ctc_baseline", |b| b.iter(|| {
        k += 1;
        traj.eval((k % 10000) as f64 * 1e-3, &mut qr, &mut qdr, &mut qddr);
        ctc.command(&qr, &qr, &qdr, &qddr, &mut tau);
    }));
    // A full 10 s window of samples, then the solve.
    let mut ident = Identifier::new(&pm, n, 10_000, 1e-3, 5.0, 50, ilic_estimation()).unwrap();
    let mut ws = pm.workspace(&model);
    let mut rows = vec![0.0; n * pm.len()];
    let mut y = vec![0.0; n];
    for s in 0..10_500 {
        traj.eval(s as f64 * 1e-3, &mut qr, &mut qdr, &mut qddr);
        pm.rows_into(&model, &mut ws, &qr, &qdr, &qddr, idim::dynamics::Coulomb::Smooth { alpha: 1000.0 }, &mut rows);
        for i in 0..n {
            y[i] = (0..pm.len()).map(|c| rows[i * pm.len() + c] * chi[c]).sum();
        }
        ident.push(&y, &rows);
    }
    ident.end_window();
    g.sample_size(20);
    g.bench_function("window_solve_10s", |b| b.iter(|| ident.solve().unwrap().values.len()));
    // The consistent update of that window ([ilic] consistency = "lmi"), from chi_hat^0 = 0
    // but the rotor inertias (the TX40 scenario's start): two consistent solves, the window's
    // and its essential mix's.
    let sol = ident.solve().unwrap();
    let chi0: Vec<f64> = pm.names.iter().zip(&chi).map(|(name, v)| if name.starts_with("Ia") { *v } else { 0.0 }).collect();
    let essential: Vec<bool> = sol.std_pct.iter().map(|s| s.is_some_and(|s| s < 15.0)).collect();
    g.bench_function("consistent_window_update_10s", |b| {
        b.iter(|| idim::ilic::ConsistentUpdate::new(&model, &pm, &chi0).unwrap().solve(&model, &pm, &sol, &chi0, &essential).unwrap().len())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
