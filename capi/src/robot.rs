//! A scenario and its simulated robot, stepped from C: the plant of the examples, driven
//! through the same calls as a real robot's loop.

use crate::ilic::IdimIlic;
use crate::{check, fail, give, guard, handle, input, output, release, shared, text, IdimStatus};
use crate::model::IdimModel;
use idim_core::dynamics::Data;
use idim_core::model::Model;
use idim_core::simulation::{Scenario, SimulatedRobot};
use idim_core::trajectory::Trajectory;
use std::ffi::c_char;

/// A simulation scenario (its true robot loaded).
pub struct IdimScenario {
    pub(crate) scenario: Scenario,
    pub(crate) plant: Model,
    reference: Box<dyn Trajectory>,
}

/// Load a scenario file; `rate` [Hz] and `duration` [s] replace the file's when positive.
#[no_mangle]
pub extern "C" fn idim_scenario_load(path: *const c_char, rate: f64, duration: f64, out: *mut *mut IdimScenario) -> IdimStatus {
    guard(|| {
        let path = text(path, "path")?;
        let mut scenario = check(Scenario::load(path))?;
        for (key, v) in [("rate", rate), ("duration", duration)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(fail(IdimStatus::IdimSetting, format!("{path}: {key} = {v}: must be positive (0: the file's)")));
            }
        }
        if rate > 0.0 {
            scenario.rate = rate;
        }
        if duration > 0.0 {
            scenario.duration = Some(duration);
        }
        let plant = check(scenario.plant.load())?;
        let reference = check(scenario.trajectory(&plant))?;
        give(out, IdimScenario { scenario, plant, reference }, "out")
    })
}

/// The scenario's control rate [Hz] (0 for NULL).
#[no_mangle]
pub extern "C" fn idim_scenario_rate(scenario: *const IdimScenario) -> f64 {
    // SAFETY: NULL or a live handle.
    unsafe { scenario.as_ref() }.map_or(0.0, |s| s.scenario.rate)
}

/// The scenario's duration [s]: its own, or one trajectory period (0 for NULL or none).
#[no_mangle]
pub extern "C" fn idim_scenario_duration(scenario: *const IdimScenario) -> f64 {
    // SAFETY: NULL or a live handle.
    let Some(s) = (unsafe { scenario.as_ref() }) else { return 0.0 };
    s.scenario.duration.or_else(|| s.scenario.trajectory(&s.plant).ok().and_then(|t| t.period())).unwrap_or(0.0)
}

/// The scenario's reference at `t` into `qr`, `qdr`, `qddr` (`dof` each).
#[no_mangle]
pub extern "C" fn idim_scenario_reference(scenario: *const IdimScenario, t: f64, qr: *mut f64, qdr: *mut f64, qddr: *mut f64) -> IdimStatus {
    guard(|| {
        let s = shared(scenario, "scenario")?;
        let n = s.plant.dof();
        s.reference.eval(t, output(qr, n, "qr")?, output(qdr, n, "qdr")?, output(qddr, n, "qddr")?);
        Ok(())
    })
}

/// The scenario's true robot (before its payload events) as a model handle.
#[no_mangle]
pub extern "C" fn idim_scenario_model(scenario: *const IdimScenario, out: *mut *mut IdimModel) -> IdimStatus {
    guard(|| {
        let s = shared(scenario, "scenario")?;
        give(out, IdimModel { data: Data::new(&s.plant), model: s.plant.clone() }, "out")
    })
}

#[no_mangle]
pub extern "C" fn idim_scenario_free(scenario: *mut IdimScenario) {
    release(scenario)
}

/// The scenario's simulated robot: true model, payload events, sensors, drive, integrator.
pub struct IdimRobot {
    robot: SimulatedRobot,
    tau: Vec<f64>,
    u: Vec<f64>,
}

/// The robot of `scenario`, started on its reference (or at its `q0`).
#[no_mangle]
pub extern "C" fn idim_robot_new(scenario: *const IdimScenario, out: *mut *mut IdimRobot) -> IdimStatus {
    guard(|| {
        let s = shared(scenario, "scenario")?;
        let trajectory = check(s.scenario.trajectory(&s.plant))?;
        let robot = check(SimulatedRobot::new(&s.scenario, &s.plant, trajectory.as_ref()))?;
        let n = robot.dof();
        give(out, IdimRobot { robot, tau: vec![0.0; n], u: vec![0.0; n] }, "out")
    })
}

/// The start of a period: payload events due attached, the encoders' positions into `q`.
#[no_mangle]
pub extern "C" fn idim_robot_measure(robot: *mut IdimRobot, q: *mut f64) -> IdimStatus {
    guard(|| {
        let r = handle(robot, "robot")?;
        let n = r.robot.dof();
        check(r.robot.measure(output(q, n, "q")?))
    })
}

/// The command `tau` through the drive (saturation) and the torque noise, held over the
/// period while the plant is integrated.
#[no_mangle]
pub extern "C" fn idim_robot_apply(robot: *mut IdimRobot, tau: *const f64) -> IdimStatus {
    guard(|| {
        let r = handle(robot, "robot")?;
        let n = r.robot.dof();
        r.tau.copy_from_slice(input(tau, n, "tau")?);
        check(r.robot.drive(&mut r.tau, &mut r.u))?;
        check(r.robot.advance(&mut r.tau))
    })
}

/// The time of the next period's start [s] (0 for NULL).
#[no_mangle]
pub extern "C" fn idim_robot_time(robot: *const IdimRobot) -> f64 {
    // SAFETY: NULL or a live handle.
    unsafe { robot.as_ref() }.map_or(0.0, |r| r.robot.time())
}

/// The robot's true parameters now (payloads attached so far) in the parameterisation of
/// the controller `ilic`: `len` must be its parameter count.
#[no_mangle]
pub extern "C" fn idim_robot_parameters(robot: *const IdimRobot, ilic: *const IdimIlic, out: *mut f64, len: usize) -> IdimStatus {
    guard(|| {
        let (r, c) = (shared(robot, "robot")?, shared(ilic, "ilic")?);
        let truth = c.pm.values_of(&r.robot.plant_model);
        if len != truth.len() {
            return Err(fail(IdimStatus::IdimInvalidArgument, format!("len: {len} for {} parameters", truth.len())));
        }
        output(out, len, "out")?.copy_from_slice(&truth);
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn idim_robot_free(robot: *mut IdimRobot) {
    release(robot)
}
