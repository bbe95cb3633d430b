//! The real-time kernels allocate nothing once the workspace exists (a counting allocator).

use idim::dynamics::*;
use idim::model::example_model;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::Ordering;

struct Counting;

// Counted per thread, so that tests running in parallel do not see each other's allocations.
thread_local! {
    static COUNT: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

struct PerThread;
impl PerThread {
    fn load(&self, _: Ordering) -> usize {
        COUNT.with(|c| c.get())
    }
    fn fetch_add(&self, n: usize, _: Ordering) {
        let _ = COUNT.try_with(|c| c.set(c.get() + n));
    }
}
static ALLOCS: PerThread = PerThread;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, s: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, s) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn dynamics_kernels_do_not_allocate() {
    let model = example_model("tx40").unwrap().unwrap();
    let n = model.dof();
    let mut d = Data::new(&model);
    let (q, qd, qdd) = (vec![0.3; n], vec![-0.2; n], vec![0.5; n]);
    let mut tau = vec![0.0; n];
    let mut reg = vec![0.0; n * model.n_std()];
    let mut acc = vec![0.0; n];
    let tau_in = vec![1.0; n];
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..10 {
        rnea(&model, &mut d, &q, &qd, &qdd, Coulomb::Smooth { alpha: 100.0 }, &mut tau);
        regressor_into(&model, &mut d, &q, &qd, &qdd, Coulomb::Sign, &mut reg);
        mass_matrix(&model, &mut d, &q);
        gravity_torque(&model, &mut d, &q, &mut tau);
        nonlinear_effects(&model, &mut d, &q, &qd, Coulomb::Sign, &mut tau);
        forward_dynamics(&model, &mut d, &q, &qd, &tau_in, Coulomb::Sign, &mut acc).unwrap();
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "{} allocations in the kernels", after - before);
}


#[test]
fn ilic_steps_do_not_allocate_even_at_a_window_end() {
    use idim::control::{Ctc, EdotMode};
    use idim::parameters::{FrictionModel, ParameterModel};
    use idim::ilic::{CoulombColumn, Formulation, IlicController, IlicOptions};
    use idim::trajectory::Fourier;
    let model = example_model("tx40").unwrap().unwrap();
    let n = model.dof();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, false).unwrap();
    let chi = pm.values_of(&model);
    let traj = Fourier::exciting(&model, 0.6, 5, 3, 0.5).unwrap();
    // Two controllers on the same (open-loop, q = q_r) data: one updates at the window end,
    // the other 20 steps later, as a lower-priority task would.
    let mk = || {
        let ctc = Ctc::new(&model, pm.clone(), chi.clone(), 125.0, 0.7, 1000.0, EdotMode::ErrorDifference, 1e-3).unwrap();
        IlicController::new(ctc, &model, Box::new(traj.clone()), &IlicOptions { formulation: Formulation::Improved, column: CoulombColumn::Atan, alpha: 1000.0, sigma_max: 15.0, dt: 1e-3, window: 4_000, update_every: 4_000, lowpass: 5.0, keep: 50, rest_mask: true, estimation: idim::ilic::IlicSettings::default().estimation(), torque_limit: Vec::new(), settle_samples: 0, trust: 0.5, swap_delay: 0 }).unwrap()
    };
    let (mut now, mut late) = (mk(), mk());
    let (mut q, mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    use idim::trajectory::Trajectory;
    let mut allocs = 0;
    let mut due_at = None;
    let (mut now_windows, mut late_windows) = (Vec::new(), Vec::new());
    for k in 0..4_100 {
        let t = k as f64 * 1e-3;
        traj.eval(t, &mut q, &mut qd, &mut qdd);
        let before = ALLOCS.load(Ordering::SeqCst);
        let due = now.step(t, &q, &mut tau);
        late.step(t, &q, &mut tau);
        allocs += ALLOCS.load(Ordering::SeqCst) - before;
        if due {
            due_at = Some(k);
            now_windows.extend(now.update());
        }
        if due_at.is_some_and(|d| k == d + 20) {
            assert!(late.update_pending());
            late_windows.extend(late.update());
        }
    }
    assert_eq!(allocs, 0, "{allocs} allocations in 2 x 4100 ILIC steps across a window end");
    assert_eq!(due_at, Some(3_999));
    assert_eq!(now_windows.len(), 1);
    assert_eq!(now_windows[0].estimate, late_windows[0].estimate, "the deferred update solves the same window");
    assert!(now.std_pct().is_some());
}

/// The TX40's ILIC controller, windows of 2 s updated every 0.5 s, its updates acting
/// `swap_delay` samples after their window's end.
fn tx40_ilic(swap_delay: usize) -> (idim::ilic::IlicController, idim::trajectory::Fourier, usize) {
    use idim::control::{Ctc, EdotMode};
    use idim::ilic::{CoulombColumn, Formulation, IlicController, IlicOptions};
    use idim::parameters::{FrictionModel, ParameterModel};
    use idim::trajectory::Fourier;
    let model = example_model("tx40").unwrap().unwrap();
    let pm = ParameterModel::new(&model, FrictionModel::Symmetric, false).unwrap();
    // chi_hat^0 20 % off the plant's, so that the updates change the command.
    let chi: Vec<f64> = pm.values_of(&model).iter().map(|v| 0.8 * v).collect();
    let traj = Fourier::exciting(&model, 0.5, 5, 3, 0.5).unwrap();
    let ctc = Ctc::new(&model, pm.clone(), chi, 125.0, 0.7, 1000.0, EdotMode::ErrorDifference, 1e-3).unwrap();
    let options = IlicOptions { formulation: Formulation::Improved, column: CoulombColumn::Atan, alpha: 1000.0, sigma_max: 15.0, dt: 1e-3, window: 2_000, update_every: 500, lowpass: 5.0, keep: 10, rest_mask: false, estimation: idim::ilic::IlicSettings::default().estimation(), torque_limit: Vec::new(), settle_samples: 0, trust: 0.5, swap_delay };
    (IlicController::new(ctc, &model, Box::new(traj.clone()), &options).unwrap(), traj, model.dof())
}

/// The measured positions fed to both controllers: the reference plus a small deterministic
/// tracking error (the loop is open: both see the same positions).
fn measured(traj: &idim::trajectory::Fourier, k: usize, q: &mut [f64], scratch: &mut [Vec<f64>; 2]) {
    use idim::trajectory::Trajectory;
    let t = k as f64 * 1e-3;
    let [qd, qdd] = scratch;
    traj.eval(t, q, qd, qdd);
    for (j, v) in q.iter_mut().enumerate() {
        *v += 1e-3 * (7.0 * t + j as f64).sin();
    }
}

#[test]
fn the_control_thread_allocates_nothing_while_a_worker_solves_and_the_results_equal_the_inline_update() {
    use idim::ilic::UpdateThread;
    const DELAY: usize = 400;
    const STEPS: usize = 20_000;
    let (mut inline, traj, n) = tx40_ilic(DELAY);
    let (threaded, _, _) = tx40_ilic(DELAY);
    let (mut control, updater) = threaded.into_halves();
    let worker = UpdateThread::spawn(updater).unwrap();
    let (mut q, mut scratch) = (vec![0.0; n], [vec![0.0; n], vec![0.0; n]]);
    let (mut tau_inline, mut tau_threaded) = (vec![0.0; n], vec![0.0; n]);
    let (mut records, mut allocs, mut max_diff) = (Vec::new(), 0, 0.0f64);
    let mut ends = Vec::new();
    for k in 0..STEPS {
        measured(&traj, k, &mut q, &mut scratch);
        let t = k as f64 * 1e-3;
        // This loop runs far faster than 1 kHz: where an update is due, wait (off the timed
        // step) until the worker has solved it, as real time would have let it.
        let due = ends.iter().filter(|e| *e + DELAY <= k).count();
        let start = std::time::Instant::now();
        while worker.solved() < due {
            assert!(start.elapsed().as_secs() < 20, "the worker solved {} of {due} windows", worker.solved());
            std::thread::yield_now();
        }
        let before = ALLOCS.load(Ordering::SeqCst);
        let ended = control.step(t, &q, &mut tau_threaded);
        allocs += ALLOCS.load(Ordering::SeqCst) - before;
        if ended {
            ends.push(k + 1);
        }
        if inline.step(t, &q, &mut tau_inline) {
            records.extend(inline.update());
        }
        max_diff = tau_inline.iter().zip(&tau_threaded).map(|(a, b)| (a - b).abs()).fold(max_diff, f64::max);
    }
    let counts = control.counts();
    let (_, worker_records) = worker.stop().unwrap();
    assert_eq!(allocs, 0, "{allocs} allocations on the control thread in {STEPS} steps with the worker solving");
    assert_eq!((counts.skipped, counts.late), (0, 0), "{counts:?}: the worker fell behind a {DELAY}-sample delay");
    assert_eq!(records.len(), 37, "windows of 2 s every 0.5 s in 20 s");
    assert_eq!(counts.swapped, 36, "the last window's update is not due before the run ends");
    assert_eq!(ends.len(), 37);
    assert!(records.iter().any(|r| r.updated.iter().any(|u| *u)), "the updates changed parameters");
    assert_eq!(max_diff, 0.0, "the threaded command differs from the inline one");
    assert_eq!(worker_records.len(), 36, "the last window was still being copied when the run ended");
    for (a, b) in records.iter().zip(&worker_records) {
        assert_eq!((a.k, a.end, &a.estimate, &a.chi, &a.updated), (b.k, b.end, &b.estimate, &b.chi, &b.updated));
    }
    assert_eq!(control.parameters(), inline.estimates().1);
}
