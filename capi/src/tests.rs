//! The C ABI called as C would: error codes and messages for bad input, no panic across the
//! boundary, and the two halves on two threads giving the inline controller's parameters.

use crate::*;
use std::ffi::{CStr, CString};
use std::ptr::null_mut;

fn last_error() -> String {
    // SAFETY: a NUL-terminated string owned by this thread.
    unsafe { CStr::from_ptr(idim_last_error()) }.to_string_lossy().into_owned()
}

fn c(s: &str) -> CString {
    CString::new(s).unwrap()
}

fn scenario_path() -> CString {
    c(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/c/tx40_ilic.toml"))
}

#[test]
fn bad_input_gets_a_status_and_a_message_naming_it() {
    let mut m: *mut IdimModel = null_mut();
    assert_eq!(idim_model_load(c("no/such/model.toml").as_ptr(), &mut m), IdimStatus::IdimFile);
    assert!(m.is_null());
    assert!(last_error().contains("no/such/model.toml"), "{}", last_error());
    assert_eq!(idim_model_load(std::ptr::null(), &mut m), IdimStatus::IdimInvalidArgument);
    assert!(last_error().contains("path"), "{}", last_error());
    assert_eq!(idim_model_load(c("tx40").as_ptr(), &mut m), IdimStatus::IdimOk);
    assert_eq!((idim_model_dof(m), idim_model_standard_count(m)), (6, 84));
    let q = [0.1; 6];
    assert_eq!(idim_model_idm(m, q.as_ptr(), q.as_ptr(), std::ptr::null(), null_mut()), IdimStatus::IdimInvalidArgument);
    assert!(last_error().contains("qdd"), "{}", last_error());
    let mut ctc: *mut IdimCtc = null_mut();
    assert_eq!(idim_ctc_new(m, 10.0, 1.0, 100.0, -1.0, &mut ctc), IdimStatus::IdimSetting);
    assert!(last_error().contains("rate"), "{}", last_error());
    assert_eq!(idim_ctc_new(m, -10.0, 1.0, 100.0, 1000.0, &mut ctc), IdimStatus::IdimSetting);
    idim_model_free(m);
    idim_model_free(null_mut());
    let mut s: *mut IdimScenario = null_mut();
    assert_eq!(idim_scenario_load(scenario_path().as_ptr(), f64::NAN, 0.0, &mut s), IdimStatus::IdimSetting);
    assert!(last_error().contains("rate"), "{}", last_error());
    assert_eq!(idim_ilic_step(null_mut(), 0.0, q.as_ptr(), null_mut()), IdimStatus::IdimInvalidArgument);
}

#[test]
fn the_dynamics_match_the_library() {
    use idim_core::dynamics::{mass_matrix, rnea, Coulomb, Data};
    let mut m: *mut IdimModel = null_mut();
    assert_eq!(idim_model_load(c("tx40").as_ptr(), &mut m), IdimStatus::IdimOk);
    let model = idim_core::model::example_model("tx40").unwrap().unwrap();
    let mut data = Data::new(&model);
    let (q, qd, qdd) = ([0.3, -0.2, 0.5, 0.1, -0.4, 0.2], [0.5, 0.1, -0.3, 0.2, 0.4, -0.1], [1.0, -0.5, 0.2, 0.3, -0.2, 0.6]);
    let (mut tau, mut expected) = ([0.0; 6], [0.0; 6]);
    assert_eq!(idim_model_idm(m, q.as_ptr(), qd.as_ptr(), qdd.as_ptr(), tau.as_mut_ptr()), IdimStatus::IdimOk);
    rnea(&model, &mut data, &q, &qd, &qdd, Coulomb::Sign, &mut expected);
    assert_eq!(tau, expected);
    // W chi = IDM.
    let p = idim_model_standard_count(m);
    let mut w = vec![0.0; 6 * p];
    assert_eq!(idim_model_regressor(m, q.as_ptr(), qd.as_ptr(), qdd.as_ptr(), w.as_mut_ptr()), IdimStatus::IdimOk);
    let chi = model.standard_parameters();
    for j in 0..6 {
        let wc: f64 = (0..p).map(|c| w[j * p + c] * chi[c]).sum();
        assert!((wc - tau[j]).abs() < 1e-10 * (1.0 + tau[j].abs()), "joint {j}: {wc} against {}", tau[j]);
    }
    let mut mm = [0.0; 36];
    assert_eq!(idim_model_inertia(m, q.as_ptr(), mm.as_mut_ptr()), IdimStatus::IdimOk);
    let reference = mass_matrix(&model, &mut data, &q);
    for r in 0..6 {
        for col in 0..6 {
            assert_eq!(mm[r * 6 + col], reference[(r, col)]);
            assert_eq!(mm[r * 6 + col], mm[col * 6 + r], "M is symmetric");
        }
    }
    idim_model_free(m);
}

/// 12 s of the C examples' scenario: the loop of `examples/c/ilic_loop.c` (the worker solving,
/// the loop waiting where an update is overdue) against the library's own run of the scenario.
#[test]
fn the_c_loop_with_its_worker_gives_the_parameters_of_the_scenarios_own_run() {
    let mut s: *mut IdimScenario = null_mut();
    assert_eq!(idim_scenario_load(scenario_path().as_ptr(), 0.0, 12.0, &mut s), IdimStatus::IdimOk, "{}", last_error());
    let (mut robot, mut ilic, mut updater): (*mut IdimRobot, *mut IdimIlic, *mut IdimUpdater) = (null_mut(), null_mut(), null_mut());
    assert_eq!(idim_robot_new(s, &mut robot), IdimStatus::IdimOk);
    assert_eq!(idim_ilic_from_scenario(s, &mut ilic, &mut updater), IdimStatus::IdimOk, "{}", last_error());
    assert_eq!(idim_updater_start(updater), IdimStatus::IdimOk);
    assert_eq!(idim_updater_start(updater), IdimStatus::IdimState, "started twice");
    let mut solved = 0;
    assert_eq!(idim_updater_poll(updater, &mut solved), IdimStatus::IdimState, "polled while its worker runs");
    let rate = idim_scenario_rate(s);
    let steps = (idim_scenario_duration(s) * rate).round() as usize;
    let (mut q, mut tau) = ([0.0; 6], [0.0; 6]);
    for k in 0..steps {
        assert_eq!(idim_robot_measure(robot, q.as_mut_ptr()), IdimStatus::IdimOk);
        while idim_ilic_update_overdue(ilic) == 1 {
            std::thread::yield_now();
        }
        assert_eq!(idim_ilic_step(ilic, k as f64 * (1.0 / rate), q.as_ptr(), tau.as_mut_ptr()), IdimStatus::IdimOk);
        assert_eq!(idim_robot_apply(robot, tau.as_ptr()), IdimStatus::IdimOk);
    }
    let p = idim_ilic_parameter_count(ilic);
    let mut chi = vec![0.0; p];
    assert_eq!(idim_ilic_parameters(ilic, chi.as_mut_ptr(), p), IdimStatus::IdimOk);
    assert_eq!(idim_ilic_parameters(ilic, chi.as_mut_ptr(), p + 1), IdimStatus::IdimInvalidArgument);
    let mut counts = IdimCounts::default();
    assert_eq!(idim_ilic_counts(ilic, &mut counts), IdimStatus::IdimOk);
    // Windows of 5 s every second: they end at 5, 6, ..., 12 s; the one at 12 s is not due.
    assert_eq!((counts.frozen, counts.swapped, counts.skipped, counts.late), (8, 7, 0, 0));
    // The library's own loop over the same scenario.
    // SAFETY: a live handle.
    let scenario = unsafe { &(*s).scenario };
    let run = idim_core::ilic::run_ilic(scenario, None).unwrap();
    assert_eq!(run.windows.len(), 8);
    assert_eq!(chi, run.windows[6].chi, "the C loop's parameters against idim's own run");
    let mut record = IdimWindowRecord::default();
    // The last window was still being copied when the loop stopped: 7 were handed over.
    while idim_updater_solved(updater) < 7 {
        std::thread::yield_now();
    }
    assert_eq!(idim_updater_record(updater, 6, &mut record), IdimStatus::IdimOk);
    assert_eq!((record.k, record.end, record.solved), (7, 11_000, 1));
    let mut values = vec![0.0; p];
    assert_eq!(idim_updater_record_values(updater, 6, IdimRecordField::IdimRecordChi, values.as_mut_ptr(), p), IdimStatus::IdimOk);
    assert_eq!(values, chi);
    assert_eq!(idim_updater_record(updater, 99, &mut record), IdimStatus::IdimInvalidArgument);
    // SAFETY: a NUL-terminated name owned by the handle.
    assert_eq!(unsafe { CStr::from_ptr(idim_ilic_parameter_name(ilic, 0)) }.to_str().unwrap(), run.names[0]);
    assert!(idim_ilic_parameter_name(ilic, p).is_null());
    idim_updater_free(updater);
    idim_ilic_free(ilic);
    idim_robot_free(robot);
    idim_scenario_free(s);
}
