//! IDIM-ILIC from C: the control loop's half ([`IdimIlic`], the control thread: `step`
//! allocates nothing, frees nothing, takes no lock) and the update's ([`IdimUpdater`]: a worker
//! thread it starts, or polled by the caller on a thread of its choice).

use crate::robot::IdimScenario;
use crate::{check, fail, give, guard, handle, input, output, release, shared, text, IdimStatus};
use idim_core::ilic::{controller_for, plant_loop_from_toml, IlicController, IlicLoop, UpdateThread, WindowRecord, WindowUpdater};
use idim_core::model::ModelSource;
use idim_core::parameters::ParameterModel;
use std::ffi::{c_char, CString};
use std::path::Path;

/// The control thread's half of an IDIM-ILIC controller.
pub struct IdimIlic {
    control: IlicLoop,
    n: usize,
    names: Vec<CString>,
    pub(crate) pm: ParameterModel,
}

/// The update's half: solves the windows the control half hands over.
pub struct IdimUpdater {
    state: UpdaterState,
    /// The records of the windows solved so far, in order.
    history: Vec<WindowRecord>,
    /// The last message asked for ([`idim_updater_record_message`]).
    message: CString,
}

enum UpdaterState {
    Polled(WindowUpdater),
    Worker(UpdateThread),
    /// Its worker could not start.
    Lost,
}

/// What the exchange between the halves has seen (read on the control thread).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct IdimCounts {
    /// Windows frozen and handed over.
    pub frozen: usize,
    /// Windows that ended while every job was in flight: not solved.
    pub skipped: usize,
    /// Updates put in later than their window's end plus `swap_delay`.
    pub late: usize,
    /// Updates put in.
    pub swapped: usize,
}

/// One solved window.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct IdimWindowRecord {
    /// 1-based window index; samples `[start, end)`.
    pub k: usize,
    pub start: usize,
    pub end: usize,
    /// 1 when the window was solved (else nothing was updated; see the message).
    pub solved: i32,
    /// 1 when the trust region refused the update.
    pub refused: i32,
    /// Parameters updated.
    pub updated: usize,
    /// `||Y - W chi|| / ||Y||` of the window's fit (NaN when not solved).
    pub torque_error_rel: f64,
}

/// The vectors of a record, each of the controller's parameter count.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdimRecordField {
    /// `chi_hat` after the window's update.
    IdimRecordChi = 0,
    /// The window's LS estimate.
    IdimRecordEstimate = 1,
    /// Its `%sigma` (NaN where it cannot be given).
    IdimRecordStdPct = 2,
    /// 1 for a parameter updated, else 0.
    IdimRecordUpdated = 3,
}

fn halves(c: IlicController, control_out: *mut *mut IdimIlic, updater_out: *mut *mut IdimUpdater) -> Result<(), IdimStatus> {
    if control_out.is_null() || updater_out.is_null() {
        return Err(fail(IdimStatus::IdimInvalidArgument, "control_out and updater_out: NULL"));
    }
    let (control, updater) = c.into_halves();
    let pm = updater.parameter_model().clone();
    let names = pm.names.iter().map(|n| CString::new(n.as_str()).unwrap_or_default()).collect();
    give(control_out, IdimIlic { n: control.dof(), control, names, pm }, "control_out")?;
    give(updater_out, IdimUpdater { state: UpdaterState::Polled(updater), history: Vec::new(), message: CString::default() }, "updater_out")
}

/// The ILIC controller a scenario describes (its `[controller]` CTC, `[ilic]` settings with
/// `swap_delay`, its trajectory), as its two halves.
#[no_mangle]
pub extern "C" fn idim_ilic_from_scenario(scenario: *const IdimScenario, control_out: *mut *mut IdimIlic, updater_out: *mut *mut IdimUpdater) -> IdimStatus {
    guard(|| {
        let s = shared(scenario, "scenario")?;
        halves(check(controller_for(&s.scenario, &s.plant, None))?, control_out, updater_out)
    })
}

/// The ILIC controller of a robot idim does not simulate: the controller's `model` (a file or
/// a built-in name; its parameters are `chi_hat^0`) and the loop as TOML text (`rate`,
/// `omega`, `xi`, `alpha`, `torque_limit`, `[ilic]`, `[trajectory]`: a design of `idim
/// excite` with `kind = "file"`, or samples with `kind = "table"`), its files relative to
/// `base_dir` (NULL: the working directory).
#[no_mangle]
pub extern "C" fn idim_ilic_new(model: *const c_char, setup_toml: *const c_char, base_dir: *const c_char, control_out: *mut *mut IdimIlic, updater_out: *mut *mut IdimUpdater) -> IdimStatus {
    guard(|| {
        let dir = if base_dir.is_null() { "." } else { text(base_dir, "base_dir")? };
        let model = check(ModelSource::parse(text(model, "model")?, Path::new(dir)).load())?;
        let (setup, spec) = check(plant_loop_from_toml(text(setup_toml, "setup_toml")?, Path::new(dir)))?;
        let reference = check(spec.build(&model))?;
        halves(check(IlicController::for_plant(&model, reference, &setup))?, control_out, updater_out)
    })
}

fn finite(v: &[f64], name: &str) -> Result<(), IdimStatus> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(j) => Err(fail(IdimStatus::IdimInvalidArgument, format!("{name}[{j}] = {}: not finite", v[j]))),
        None => Ok(()),
    }
}

/// One control period: the reference at `t` (`k / rate`), the command for the measured `q`
/// into `tau`, the identifier fed. Real-time: allocates nothing, frees nothing, takes no
/// lock; an update due at this step (its window's end plus `swap_delay`) is put in first.
#[no_mangle]
pub extern "C" fn idim_ilic_step(ilic: *mut IdimIlic, t: f64, q: *const f64, tau: *mut f64) -> IdimStatus {
    guard(|| {
        let c = handle(ilic, "ilic")?;
        let q = input(q, c.n, "q")?;
        finite(q, "q")?;
        c.control.step(t, q, output(tau, c.n, "tau")?);
        Ok(())
    })
}

/// [`idim_ilic_step`] with the reference samples at this period given by the caller.
#[no_mangle]
pub extern "C" fn idim_ilic_step_with_reference(ilic: *mut IdimIlic, q: *const f64, qr: *const f64, qdr: *const f64, qddr: *const f64, tau: *mut f64) -> IdimStatus {
    guard(|| {
        let c = handle(ilic, "ilic")?;
        let n = c.n;
        let (q, qr, qdr, qddr) = (input(q, n, "q")?, input(qr, n, "qr")?, input(qdr, n, "qdr")?, input(qddr, n, "qddr")?);
        finite(q, "q")?;
        c.control.step_with_reference(q, qr, qdr, qddr, output(tau, n, "tau")?);
        Ok(())
    })
}

/// 1 when the update due at the next step has not come back yet (a loop faster than real
/// time, a simulation, may wait for it to keep the real-time timing), else 0.
#[no_mangle]
pub extern "C" fn idim_ilic_update_overdue(ilic: *const IdimIlic) -> i32 {
    // SAFETY: NULL or a live handle.
    unsafe { ilic.as_ref() }.map_or(0, |c| i32::from(c.control.update_overdue()))
}

/// The controller's parameter count (0 for NULL).
#[no_mangle]
pub extern "C" fn idim_ilic_parameter_count(ilic: *const IdimIlic) -> usize {
    // SAFETY: NULL or a live handle.
    unsafe { ilic.as_ref() }.map_or(0, |c| c.names.len())
}

/// The name of parameter `i` (owned by the handle; NULL out of range).
#[no_mangle]
pub extern "C" fn idim_ilic_parameter_name(ilic: *const IdimIlic, i: usize) -> *const c_char {
    // SAFETY: NULL or a live handle.
    unsafe { ilic.as_ref() }.and_then(|c| c.names.get(i)).map_or(std::ptr::null(), |n| n.as_ptr())
}

/// `chi_hat` in force into `chi` (`len`: the parameter count). On the control thread.
#[no_mangle]
pub extern "C" fn idim_ilic_parameters(ilic: *const IdimIlic, chi: *mut f64, len: usize) -> IdimStatus {
    guard(|| {
        let c = shared(ilic, "ilic")?;
        let p = c.control.parameters();
        if len != p.len() {
            return Err(fail(IdimStatus::IdimInvalidArgument, format!("len: {len} for {} parameters", p.len())));
        }
        output(chi, len, "chi")?.copy_from_slice(p);
        Ok(())
    })
}

/// The exchange's counts into `out`. On the control thread.
#[no_mangle]
pub extern "C" fn idim_ilic_counts(ilic: *const IdimIlic, out: *mut IdimCounts) -> IdimStatus {
    guard(|| {
        // SAFETY: NULL or a live handle; `out` NULL or writable.
        let (c, out) = unsafe { (ilic.as_ref(), out.as_mut()) };
        let (Some(c), Some(out)) = (c, out) else { return Err(fail(IdimStatus::IdimInvalidArgument, "ilic or out: NULL")) };
        let k = c.control.counts();
        *out = IdimCounts { frozen: k.frozen, skipped: k.skipped, late: k.late, swapped: k.swapped };
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn idim_ilic_free(ilic: *mut IdimIlic) {
    release(ilic)
}

/// Start the worker thread that solves the windows (the updater is then not polled).
#[no_mangle]
pub extern "C" fn idim_updater_start(updater: *mut IdimUpdater) -> IdimStatus {
    guard(|| {
        let u = handle(updater, "updater")?;
        match std::mem::replace(&mut u.state, UpdaterState::Lost) {
            UpdaterState::Polled(w) => {
                u.state = UpdaterState::Worker(check(UpdateThread::spawn(w))?);
                Ok(())
            }
            other => {
                u.state = other;
                Err(fail(IdimStatus::IdimState, "updater: its worker already runs (or could not start)"))
            }
        }
    })
}

/// Solve the next window waiting, on the calling thread: `*solved` 1 if one was, else 0.
#[no_mangle]
pub extern "C" fn idim_updater_poll(updater: *mut IdimUpdater, solved: *mut i32) -> IdimStatus {
    guard(|| {
        let u = handle(updater, "updater")?;
        let UpdaterState::Polled(w) = &mut u.state else { return Err(fail(IdimStatus::IdimState, "updater: its worker runs, or could not start (poll only an updater not started)")) };
        let record = w.poll();
        let one = i32::from(record.is_some());
        u.history.extend(record);
        if !solved.is_null() {
            // SAFETY: writable when not NULL.
            unsafe { *solved = one };
        }
        Ok(())
    })
}

/// Windows solved so far (the records available).
#[no_mangle]
pub extern "C" fn idim_updater_solved(updater: *mut IdimUpdater) -> usize {
    // SAFETY: NULL or a live handle.
    let Some(u) = (unsafe { updater.as_mut() }) else { return 0 };
    u.collect();
    u.history.len()
}

/// Record `i` (0-based, in order) into `out`.
#[no_mangle]
pub extern "C" fn idim_updater_record(updater: *mut IdimUpdater, i: usize, out: *mut IdimWindowRecord) -> IdimStatus {
    guard(|| {
        let u = handle(updater, "updater")?;
        let r = u.record(i)?;
        // SAFETY: writable when not NULL.
        let out = unsafe { out.as_mut() }.ok_or_else(|| fail(IdimStatus::IdimInvalidArgument, "out: NULL"))?;
        *out = IdimWindowRecord {
            k: r.k,
            start: r.start,
            end: r.end,
            solved: i32::from(r.torque_error_rel.is_some()),
            refused: i32::from(r.refused.is_some()),
            updated: r.updated.iter().filter(|u| **u).count(),
            torque_error_rel: r.torque_error_rel.unwrap_or(f64::NAN),
        };
        Ok(())
    })
}

/// One vector of record `i` into `out` (`len`: the parameter count).
#[no_mangle]
pub extern "C" fn idim_updater_record_values(updater: *mut IdimUpdater, i: usize, field: IdimRecordField, out: *mut f64, len: usize) -> IdimStatus {
    guard(|| {
        let u = handle(updater, "updater")?;
        let r = u.record(i)?;
        let values: Vec<f64> = match field {
            IdimRecordField::IdimRecordChi => r.chi.clone(),
            IdimRecordField::IdimRecordEstimate => r.estimate.clone(),
            IdimRecordField::IdimRecordStdPct => r.std_pct.iter().map(|s| s.unwrap_or(f64::NAN)).collect(),
            IdimRecordField::IdimRecordUpdated => r.updated.iter().map(|u| f64::from(u8::from(*u))).collect(),
        };
        if len != values.len() {
            return Err(fail(IdimStatus::IdimInvalidArgument, format!("len: {len} for {} parameters", values.len())));
        }
        output(out, len, "out")?.copy_from_slice(&values);
        Ok(())
    })
}

/// The message of record `i` when its window was not solved or its update refused ("" when
/// neither; NULL out of range); valid until the next call of this function on the updater.
#[no_mangle]
pub extern "C" fn idim_updater_record_message(updater: *mut IdimUpdater, i: usize) -> *const c_char {
    // SAFETY: NULL or a live handle.
    let Some(u) = (unsafe { updater.as_mut() }) else { return std::ptr::null() };
    u.collect();
    match u.history.get(i) {
        Some(r) => {
            let text = r.error.clone().or_else(|| r.refused.clone()).unwrap_or_default();
            u.message = CString::new(text.replace('\0', " ")).unwrap_or_default();
            u.message.as_ptr()
        }
        None => std::ptr::null(),
    }
}

/// Stop the worker (after the window it solves) and release the updater.
#[no_mangle]
pub extern "C" fn idim_updater_free(updater: *mut IdimUpdater) {
    release(updater)
}

impl IdimUpdater {
    /// The worker's records into the history.
    fn collect(&mut self) {
        if let UpdaterState::Worker(t) = &self.state {
            self.history.extend(t.take_records());
        }
    }

    fn record(&mut self, i: usize) -> Result<&WindowRecord, IdimStatus> {
        self.collect();
        let n = self.history.len();
        self.history.get(i).ok_or_else(|| fail(IdimStatus::IdimInvalidArgument, format!("i: record {i} of {n}")))
    }
}
