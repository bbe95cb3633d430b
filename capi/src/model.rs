//! A robot model and its dynamics: the inverse dynamics, the regressor, the inertia matrix,
//! and a computed-torque controller on it.

use crate::{check, fail, give, guard, handle, input, output, release, shared, text, IdimStatus};
use idim_core::control::{Controller, Ctc, EdotMode};
use idim_core::dynamics::{mass_matrix, regressor_into, rnea, Coulomb, Data};
use idim_core::model::{Model, ModelSource};
use idim_core::parameters::{FrictionModel, ParameterModel};
use std::ffi::c_char;
use std::path::Path;

/// A model (its structure and parameters) with its workspace.
pub struct IdimModel {
    pub(crate) model: Model,
    pub(crate) data: Data,
}

/// Load a model: a TOML, URDF (`.urdf`) or MJCF (`.xml`, `.mjcf`) file, or a built-in example
/// (`tx40`, `planar2`, `emps`, `emps-paper`).
#[no_mangle]
pub extern "C" fn idim_model_load(path: *const c_char, out: *mut *mut IdimModel) -> IdimStatus {
    guard(|| {
        let path = text(path, "path")?;
        let model = check(ModelSource::parse(path, Path::new(".")).load())?;
        give(out, IdimModel { data: Data::new(&model), model }, "out")
    })
}

#[no_mangle]
pub extern "C" fn idim_model_free(model: *mut IdimModel) {
    release(model)
}

/// Degrees of freedom (0 for NULL).
#[no_mangle]
pub extern "C" fn idim_model_dof(model: *const IdimModel) -> usize {
    // SAFETY: NULL or a live handle.
    unsafe { model.as_ref() }.map_or(0, |m| m.model.dof())
}

/// Standard parameters (columns of the regressor; 0 for NULL).
#[no_mangle]
pub extern "C" fn idim_model_standard_count(model: *const IdimModel) -> usize {
    // SAFETY: NULL or a live handle.
    unsafe { model.as_ref() }.map_or(0, |m| m.model.n_std())
}

/// The inverse dynamics `tau = IDM(q, qd, qdd)` (Coulomb friction `Fc sign(qd)`), `dof` each.
#[no_mangle]
pub extern "C" fn idim_model_idm(model: *mut IdimModel, q: *const f64, qd: *const f64, qdd: *const f64, tau: *mut f64) -> IdimStatus {
    guard(|| {
        let m = handle(model, "model")?;
        let n = m.model.dof();
        let (q, qd, qdd) = (input(q, n, "q")?, input(qd, n, "qd")?, input(qdd, n, "qdd")?);
        rnea(&m.model, &mut m.data, q, qd, qdd, Coulomb::Sign, output(tau, n, "tau")?);
        Ok(())
    })
}

/// The regressor `W(q, qd, qdd)` with `IDM = W chi`: `dof x standard_count`, row by row.
#[no_mangle]
pub extern "C" fn idim_model_regressor(model: *mut IdimModel, q: *const f64, qd: *const f64, qdd: *const f64, w: *mut f64) -> IdimStatus {
    guard(|| {
        let m = handle(model, "model")?;
        let (n, p) = (m.model.dof(), m.model.n_std());
        let (q, qd, qdd) = (input(q, n, "q")?, input(qd, n, "qd")?, input(qdd, n, "qdd")?);
        regressor_into(&m.model, &mut m.data, q, qd, qdd, Coulomb::Sign, output(w, n * p, "w")?);
        Ok(())
    })
}

/// The inertia matrix `M(q)`: `dof x dof`, row by row.
#[no_mangle]
pub extern "C" fn idim_model_inertia(model: *mut IdimModel, q: *const f64, mass: *mut f64) -> IdimStatus {
    guard(|| {
        let m = handle(model, "model")?;
        let n = m.model.dof();
        let q = input(q, n, "q")?;
        let out = output(mass, n * n, "mass")?;
        let mm = mass_matrix(&m.model, &mut m.data, q);
        for r in 0..n {
            for c in 0..n {
                out[r * n + c] = mm[(r, c)];
            }
        }
        Ok(())
    })
}

/// A computed-torque controller (paper eq. 11-16) with the model's own parameters.
pub struct IdimCtc {
    ctc: Ctc,
    n: usize,
}

/// CTC on `model` at `rate` Hz: `Kp = omega^2`, `Kv = 2 xi omega`, the `atan` Coulomb
/// compensation with `alpha` [s/rad], `e_dot` by the error difference.
#[no_mangle]
pub extern "C" fn idim_ctc_new(model: *const IdimModel, omega: f64, xi: f64, alpha: f64, rate: f64, out: *mut *mut IdimCtc) -> IdimStatus {
    guard(|| {
        let m = shared(model, "model")?;
        if !(rate > 0.0 && rate.is_finite()) {
            return Err(fail(IdimStatus::IdimSetting, format!("rate: {rate} Hz must be positive and finite")));
        }
        let pm = check(ParameterModel::new(&m.model, FrictionModel::Symmetric, false))?;
        let chi = pm.values_of(&m.model);
        let ctc = check(Ctc::new(&m.model, pm, chi, omega, xi, alpha, EdotMode::ErrorDifference, 1.0 / rate))?;
        give(out, IdimCtc { ctc, n: m.model.dof() }, "out")
    })
}

/// One period of the CTC: the command for the measured `q` and the reference into `tau`.
#[no_mangle]
pub extern "C" fn idim_ctc_step(ctc: *mut IdimCtc, q: *const f64, qr: *const f64, qdr: *const f64, qddr: *const f64, tau: *mut f64) -> IdimStatus {
    guard(|| {
        let c = handle(ctc, "ctc")?;
        let n = c.n;
        let (q, qr, qdr, qddr) = (input(q, n, "q")?, input(qr, n, "qr")?, input(qdr, n, "qdr")?, input(qddr, n, "qddr")?);
        c.ctc.command(q, qr, qdr, qddr, output(tau, n, "tau")?);
        Ok(())
    })
}

#[no_mangle]
pub extern "C" fn idim_ctc_free(ctc: *mut IdimCtc) {
    release(ctc)
}
