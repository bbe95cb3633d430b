//! `idim._idim`: the Python bindings. Thin by design: every function converts arrays, releases
//! the GIL and calls the Rust crate; shapes, dtypes and NaN are checked in `idim/__init__.py`
//! (which raises `ValueError` with the shape expected) and again here, so that a direct call
//! cannot reach a kernel's length assertion.

use idim::dynamics::{self, Coulomb};
use idim::model::{Model as RsModel, ModelSource};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// idim's errors as Python exceptions with idim's message: a missing file is
/// `FileNotFoundError`, bad settings, files and data are `ValueError`; a numerical failure is
/// `RuntimeError`.
fn err(e: idim::error::Error) -> PyErr {
    match &e {
        idim::error::Error::Numerical(_) => PyRuntimeError::new_err(e.to_string()),
        idim::error::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => pyo3::exceptions::PyFileNotFoundError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn coulomb(kind: &str, alpha: f64) -> PyResult<Coulomb> {
    match kind {
        "sign" => Ok(Coulomb::Sign),
        "smooth" if alpha > 0.0 && alpha.is_finite() => Ok(Coulomb::Smooth { alpha }),
        "smooth" => Err(PyValueError::new_err(format!("alpha = {alpha}: must be positive"))),
        other => Err(PyValueError::new_err(format!("coulomb = {other:?}: expected \"sign\" or \"smooth\""))),
    }
}

/// A C-contiguous `N x n` float64 array as a slice, checked.
fn states<'a>(a: &'a PyReadonlyArray2<'_, f64>, n: usize, name: &str) -> PyResult<&'a [f64]> {
    let shape = a.shape();
    if shape[1] != n {
        return Err(PyValueError::new_err(format!("{name}: expected shape (N, {n}), got {shape:?}")));
    }
    let s = a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: expected a C-contiguous array")))?;
    if s.iter().any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!("{name}: contains NaN or infinite values")));
    }
    Ok(s)
}

fn same_rows(a: &[&PyReadonlyArray2<'_, f64>], names: &[&str]) -> PyResult<()> {
    let rows = a[0].shape()[0];
    for (x, name) in a.iter().zip(names).skip(1) {
        if x.shape()[0] != rows {
            return Err(PyValueError::new_err(format!("{name}: expected {rows} rows like {}, got {}", names[0], x.shape()[0])));
        }
    }
    Ok(())
}

/// Three `N x n` state arrays with as many rows, checked, and `N`.
fn three_states<'a>(x: [&'a PyReadonlyArray2<'_, f64>; 3], n: usize, names: [&str; 3]) -> PyResult<([&'a [f64]; 3], usize)> {
    same_rows(&x, &names)?;
    Ok(([states(x[0], n, names[0])?, states(x[1], n, names[1])?, states(x[2], n, names[2])?], x[0].shape()[0]))
}

/// A robot model: TOML, URDF or a built-in example (`tx40`, `planar2`, `emps`).
#[pyclass(module = "idim._idim", frozen)]
struct Model {
    inner: RsModel,
}

#[pymethods]
impl Model {
    /// Load a model file (TOML or URDF) or a built-in example by name.
    #[staticmethod]
    fn load(source: &str) -> PyResult<Model> {
        let inner = ModelSource::parse(source, Path::new(".")).load().map_err(err)?;
        Ok(Model { inner })
    }
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    /// Joint names.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.joints().iter().map(|j| j.name.clone()).collect()
    }
    /// Names of the standard parameters (the regressor's columns).
    #[getter]
    fn standard_names(&self) -> Vec<String> {
        self.inner.standard_names()
    }
    /// The model's standard parameter values.
    fn standard_parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from(self.inner.standard_parameters()).into_pyarray(py)
    }

    /// Inverse dynamics of `N` states: `(N, n)` arrays in, `(N, n)` out.
    #[pyo3(signature = (q, qd, qdd, coulomb="sign", alpha=1000.0, threads=0))]
    fn _rnea<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, qd: PyReadonlyArray2<'py, f64>, qdd: PyReadonlyArray2<'py, f64>, coulomb: &str, alpha: f64, threads: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = self::coulomb(coulomb, alpha)?;
        let n = self.inner.dof();
        let ([a, b, d], rows) = three_states([&q, &qd, &qdd], n, ["q", "qd", "qdd"])?;
        let mut out = vec![0.0; rows * n];
        py.detach(|| dynamics::rnea_batch(&self.inner, a, b, d, c, &mut out, threads));
        Ok(Array2::from_shape_vec((rows, n), out).expect("shape").into_pyarray(py))
    }

    /// Standard regressors of `N` states: `(N n, Ns)`, the rows of state `s` at `s n ..`.
    #[pyo3(signature = (q, qd, qdd, coulomb="sign", alpha=1000.0, threads=0))]
    fn _regressor<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, qd: PyReadonlyArray2<'py, f64>, qdd: PyReadonlyArray2<'py, f64>, coulomb: &str, alpha: f64, threads: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = self::coulomb(coulomb, alpha)?;
        let n = self.inner.dof();
        let ([a, b, d], rows) = three_states([&q, &qd, &qdd], n, ["q", "qd", "qdd"])?;
        let p = self.inner.n_std();
        // Hundreds of megabytes for a long batch: huge pages fault in 512 times fewer times.
        let mut out = idim::parallel::large_zeroed(rows * n * p);
        py.detach(|| dynamics::regressor_batch(&self.inner, a, b, d, c, &mut out, threads));
        Ok(Array2::from_shape_vec((rows * n, p), out).expect("shape").into_pyarray(py))
    }

    /// [`_regressor`] into a caller's `(N n, Ns)` float64 array (no allocation: a loop over
    /// many batches reuses one buffer, as the Rust batch does).
    #[pyo3(signature = (q, qd, qdd, out, coulomb="sign", alpha=1000.0, threads=0))]
    #[allow(clippy::too_many_arguments)]
    fn _regressor_into<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, qd: PyReadonlyArray2<'py, f64>, qdd: PyReadonlyArray2<'py, f64>, mut out: PyReadwriteArray2<'py, f64>, coulomb: &str, alpha: f64, threads: usize) -> PyResult<()> {
        let c = self::coulomb(coulomb, alpha)?;
        let n = self.inner.dof();
        let ([a, b, d], rows) = three_states([&q, &qd, &qdd], n, ["q", "qd", "qdd"])?;
        let p = self.inner.n_std();
        if out.shape() != [rows * n, p] {
            return Err(PyValueError::new_err(format!("out: expected shape ({}, {p}), got {:?}", rows * n, out.shape())));
        }
        let o = out.as_slice_mut().map_err(|_| PyValueError::new_err("out: expected a C-contiguous float64 array"))?;
        py.detach(|| dynamics::regressor_batch(&self.inner, a, b, d, c, o, threads));
        Ok(())
    }

    /// Inertia matrices of `N` configurations: `(N, n, n)`.
    #[pyo3(signature = (q, threads=0))]
    fn _mass_matrix<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, threads: usize) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let n = self.inner.dof();
        let a = states(&q, n, "q")?;
        let rows = q.shape()[0];
        let mut out = vec![0.0; rows * n * n];
        py.detach(|| dynamics::mass_matrix_batch(&self.inner, a, &mut out, threads));
        Ok(Array3::from_shape_vec((rows, n, n), out).expect("shape").into_pyarray(py))
    }

    /// Forward dynamics of `N` states: `(N, n)` accelerations.
    #[pyo3(signature = (q, qd, tau, coulomb="sign", alpha=1000.0, threads=0))]
    fn _forward_dynamics<'py>(&self, py: Python<'py>, q: PyReadonlyArray2<'py, f64>, qd: PyReadonlyArray2<'py, f64>, tau: PyReadonlyArray2<'py, f64>, coulomb: &str, alpha: f64, threads: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = self::coulomb(coulomb, alpha)?;
        let n = self.inner.dof();
        let ([a, b, d], rows) = three_states([&q, &qd, &tau], n, ["q", "qd", "tau"])?;
        let mut out = vec![0.0; rows * n];
        py.detach(|| dynamics::forward_dynamics_batch(&self.inner, a, b, d, c, &mut out, threads)).map_err(err)?;
        Ok(Array2::from_shape_vec((rows, n), out).expect("shape").into_pyarray(py))
    }

    /// The base parameters (numerical QR over random states, as `idim model show`).
    fn base_parameters(&self) -> PyResult<BaseParameters> {
        let inner = idim::base::BaseParameters::compute(&self.inner, &idim::base::BaseOptions::default()).map_err(err)?;
        let values = inner.base_values(&self.inner.standard_parameters());
        Ok(BaseParameters { inner, values })
    }
}

/// The base parameters of a model: names, regrouping expressions, the standard columns kept.
#[pyclass(module = "idim._idim", frozen)]
struct BaseParameters {
    inner: idim::base::BaseParameters,
    values: Vec<f64>,
}

#[pymethods]
impl BaseParameters {
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names.clone()
    }
    /// `ZZ1R = ZZ1 + Ia1 + YY2 + ...`
    #[getter]
    fn expressions(&self) -> Vec<String> {
        self.inner.expressions.clone()
    }
    /// Standard columns kept as base columns (0-based).
    #[getter]
    fn independent(&self) -> Vec<usize> {
        self.inner.independent.clone()
    }
    #[getter]
    fn rank(&self) -> usize {
        self.inner.rank()
    }
    /// The model's base values `chi_b = chi_1 + beta chi_2`.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from(self.values.clone()).into_pyarray(py)
    }
    /// Base values of standard values `chi_st`.
    fn base_values<'py>(&self, py: Python<'py>, chi_st: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = chi_st.as_slice().map_err(|_| PyValueError::new_err("chi_st: expected a contiguous array"))?;
        if s.len() != self.inner.n_std() {
            return Err(PyValueError::new_err(format!("chi_st: expected shape ({},), got ({},)", self.inner.n_std(), s.len())));
        }
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!("chi_st: contains NaN or infinite values (entry {i}: {})", s[i])));
        }
        Ok(Array1::from(self.inner.base_values(s)).into_pyarray(py))
    }
    /// The base regressor from a standard one: the columns `independent` of `W` (`(R, Ns)`).
    fn select<'py>(&self, py: Python<'py>, w: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ns = self.inner.n_std();
        let shape = w.shape().to_vec();
        if shape[1] != ns {
            return Err(PyValueError::new_err(format!("W: expected shape (R, {ns}), got {shape:?}")));
        }
        let s = w.as_slice().map_err(|_| PyValueError::new_err("W: expected a C-contiguous array"))?;
        let rows = shape[0];
        let mut out = vec![0.0; rows * self.inner.rank()];
        self.inner.select_columns(s, rows, &mut out);
        Ok(Array2::from_shape_vec((rows, self.inner.rank()), out).expect("shape").into_pyarray(py))
    }
}

/// IDIM-LS on a config file: the JSON of `idim identify --json`, as text; with `write_model`,
/// the identified model written as `idim identify --write-model` writes it.
#[pyfunction]
#[pyo3(signature = (config, write_model=None))]
fn _identify(py: Python<'_>, config: &str, write_model: Option<&str>) -> PyResult<String> {
    use idim::identification::model_out;
    let cfg = idim::identification::IdentifyConfig::load(config).map_err(err)?;
    if let Some(path) = write_model {
        model_out::check_target(Path::new(path), &cfg).map_err(err)?;
    }
    let run = py.detach(|| idim::identification::run(&cfg)).map_err(err)?;
    if let Some(path) = write_model {
        model_out::write_model(Path::new(path), &model_out::identified_model(&run).map_err(err)?).map_err(err)?;
    }
    Ok(idim::identification::run_json(&run).to_string())
}

/// IDIM-LS on arrays: `config` is the TOML of a config without data (`model`, `[processing]`,
/// `[estimation]`, ...); `t (N,)`, `q`, `tau` (and optionally `qd`, `qdd`) `(N, n)`.
#[pyfunction]
#[pyo3(signature = (config, t, q, tau, qd=None, qdd=None))]
fn _identify_arrays<'py>(
    py: Python<'py>,
    config: &str,
    t: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    tau: PyReadonlyArray2<'py, f64>,
    qd: Option<PyReadonlyArray2<'py, f64>>,
    qdd: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<String> {
    use idim::identification::{check_time, identify_experiments, Experiment, IdentifyConfig, IdentifyRun, Log};
    use idim::parameters::ParameterModel;
    let cfg = IdentifyConfig::parse(config, Path::new(".")).map_err(err)?;
    let model = cfg.load_model().map_err(err)?;
    let n = model.dof();
    let rows = q.shape()[0];
    let t = t.as_slice().map_err(|_| PyValueError::new_err("t: expected a contiguous array"))?.to_vec();
    if t.len() != rows {
        return Err(PyValueError::new_err(format!("t: expected shape ({rows},) like q, got ({},)", t.len())));
    }
    let cols = |a: &PyReadonlyArray2<'py, f64>, name: &str| -> PyResult<Vec<Vec<f64>>> {
        if a.shape()[0] != rows {
            return Err(PyValueError::new_err(format!("{name}: expected shape ({rows}, {n}), got {:?}", a.shape())));
        }
        let s = states(a, n, name)?;
        Ok((0..n).map(|j| (0..rows).map(|k| s[k * n + j]).collect()).collect())
    };
    let source = "arrays".to_string();
    let dt = check_time(&t, &source).map_err(err)?;
    let log = Log {
        source: source.clone(),
        dt,
        q: cols(&q, "q")?,
        qd: qd.as_ref().map(|a| cols(a, "qd")).transpose()?,
        qdd: qdd.as_ref().map(|a| cols(a, "qdd")).transpose()?,
        tau: cols(&tau, "tau")?,
        t,
        jitter: None,
    };
    let pm = ParameterModel::with_spec(&model, &cfg.parameters, &cfg.base).map_err(err)?;
    let id = py.detach(|| identify_experiments(&model, &pm, std::slice::from_ref(&log), &cfg.options)).map_err(err)?;
    let run = IdentifyRun { model, parameters: pm, experiments: vec![Experiment::file(&source)], identification: id, validation: None };
    Ok(idim::identification::run_json(&run).to_string())
}

fn columns<'py>(py: Python<'py>, v: &[Vec<f64>]) -> Bound<'py, PyArray2<f64>> {
    let (n, rows) = (v.len(), v.first().map_or(0, |c| c.len()));
    Array2::from_shape_fn((rows, n), |(k, j)| v[j][k]).into_pyarray(py)
}

/// A closed-loop simulation of a scenario file: a dict of arrays (`t (N,)`; `qr`, `qdr`,
/// `qddr`, `q`, `q_true`, `qd_true`, `tau`, `u` as `(N, n)`).
#[pyfunction]
fn _simulate<'py>(py: Python<'py>, scenario: &str) -> PyResult<Bound<'py, PyDict>> {
    use idim::simulation::{Scenario, Simulation};
    let s = Scenario::load(scenario).map_err(err)?;
    let plant = s.plant.load().map_err(err)?;
    let log = py
        .detach(|| -> idim::error::Result<_> {
            let ctrl = s.controller.build(&plant, 1.0 / s.rate)?;
            let mut sim = Simulation::new(&s, &plant, ctrl)?;
            sim.run(|_, _| {})?;
            Ok(sim.log)
        })
        .map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("t", Array1::from(log.t.clone()).into_pyarray(py))?;
    for (name, v) in [("qr", &log.qr), ("qdr", &log.qdr), ("qddr", &log.qddr), ("q", &log.q), ("q_true", &log.q_true), ("qd_true", &log.qd_true), ("tau", &log.tau), ("u", &log.u)] {
        d.set_item(name, columns(py, v))?;
    }
    Ok(d)
}

/// The IDIM-ILIC controller of a scenario, for a loop in Python against a robot or a
/// simulator: `step(t, q)` every period, `update()` when `step` returned True.
///
/// Usable from any thread (under the GIL, one call at a time: pyo3 borrows it per call); it
/// was `unsendable`, and a call from a second thread raised pyo3's `PanicException`, which
/// `except Exception` does not catch.
#[pyclass(module = "idim._idim")]
struct IlicController {
    /// In a mutex for pyo3 (a class must be `Sync`; the rings between the halves are only
    /// `Send`): every call holds the GIL, so it is never contended.
    inner: std::sync::Mutex<Halves>,
    tau: Vec<f64>,
    /// The previous step's time: time must not run backwards.
    last_t: Option<f64>,
}

/// Both halves on the caller's thread, or the control half here and the update on idim's
/// worker thread (`start_worker`): the window solves then never hold up `step`.
enum Halves {
    Inline(idim::ilic::IlicController),
    Worker { control: idim::ilic::IlicLoop, worker: idim::ilic::UpdateThread, names: Vec<String>, ready: std::collections::VecDeque<idim::ilic::WindowRecord> },
    /// Only while `start_worker` moves the controller.
    Moving,
}

impl Halves {
    fn step(&mut self, t: f64, q: &[f64], tau: &mut [f64]) {
        match self {
            Halves::Inline(c) => {
                c.step(t, q, tau);
            }
            Halves::Worker { control, .. } => {
                control.step(t, q, tau);
            }
            Halves::Moving => unreachable!("the controller is only moving inside start_worker"),
        }
    }
    fn update_pending(&mut self) -> bool {
        match self {
            Halves::Inline(c) => c.update_pending(),
            Halves::Worker { worker, ready, .. } => {
                ready.extend(worker.take_records());
                !ready.is_empty()
            }
            Halves::Moving => false,
        }
    }
    fn update(&mut self) -> Option<idim::ilic::WindowRecord> {
        match self {
            Halves::Inline(c) => c.update(),
            Halves::Worker { worker, ready, .. } => {
                ready.extend(worker.take_records());
                ready.pop_front()
            }
            Halves::Moving => None,
        }
    }
    fn estimates(&self) -> (&[String], &[f64]) {
        match self {
            Halves::Inline(c) => c.estimates(),
            Halves::Worker { control, names, .. } => (names, control.parameters()),
            Halves::Moving => (&[], &[]),
        }
    }
}

impl IlicController {
    fn halves(&self) -> PyResult<std::sync::MutexGuard<'_, Halves>> {
        self.inner.lock().map_err(|_| PyRuntimeError::new_err("the controller was left broken by an earlier panic"))
    }
}

#[pymethods]
impl IlicController {
    /// For an external plant (a robot, MuJoCo): the controller's `model` (its parameters are
    /// `chi_hat^0`) and the loop and reference as TOML text (`rate`, `omega`, `xi`, `alpha`,
    /// `torque_limit`, `[ilic]`, `[trajectory]`), its files relative to the working directory.
    /// `idim.ilic_controller` builds the text from keywords.
    #[staticmethod]
    fn from_toml(model: &str, setup: &str) -> PyResult<IlicController> {
        let model = ModelSource::parse(model, Path::new(".")).load().map_err(err)?;
        let (plant_loop, spec) = idim::ilic::plant_loop_from_toml(setup, Path::new(".")).map_err(err)?;
        let reference = spec.build(&model).map_err(err)?;
        let n = model.dof();
        let inner = idim::ilic::IlicController::for_plant(&model, reference, &plant_loop).map_err(err)?;
        Ok(IlicController { inner: std::sync::Mutex::new(Halves::Inline(inner)), tau: vec![0.0; n], last_t: None })
    }
    /// From a scenario file (`[controller] kind = "ctc"`, `[ilic]`, the trajectory); the
    /// scenario's plant gives the model structure.
    #[staticmethod]
    fn from_scenario(path: &str) -> PyResult<IlicController> {
        let s = idim::simulation::Scenario::load(path).map_err(err)?;
        let plant = s.plant.load().map_err(err)?;
        let n = plant.dof();
        let inner = idim::ilic::controller_for(&s, &plant, None).map_err(err)?;
        Ok(IlicController { inner: std::sync::Mutex::new(Halves::Inline(inner)), tau: vec![0.0; n], last_t: None })
    }
    /// The command for the measured positions `q` at time `t` (the reference is evaluated at
    /// `t`). When a window has just ended, `update_pending()` is True and `update()` is due.
    fn step<'py>(&mut self, py: Python<'py>, t: f64, q: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = q.as_slice().map_err(|_| PyValueError::new_err("q: expected a contiguous array"))?;
        if q.len() != self.tau.len() || q.iter().any(|v| !v.is_finite()) || !t.is_finite() {
            return Err(PyValueError::new_err(format!("q: expected shape ({},) of finite values, and a finite t", self.tau.len())));
        }
        if let Some(last) = self.last_t.filter(|last| t < *last) {
            return Err(PyValueError::new_err(format!("t = {t}: before the previous step's t = {last} (time must not run backwards)")));
        }
        self.last_t = Some(t);
        let halves = self.inner.get_mut().map_err(|_| PyRuntimeError::new_err("the controller was left broken by an earlier panic"))?;
        halves.step(t, q, &mut self.tau);
        Ok(Array1::from(self.tau.clone()).into_pyarray(py))
    }
    /// Whether a window has ended and `update()` should run.
    fn update_pending(&mut self) -> PyResult<bool> {
        Ok(self.halves()?.update_pending())
    }
    /// Solve the window that ended: a dict (`k`, `chi`, `estimate`, `std_pct`, `updated`,
    /// `updated_names`, `torque_error_rel`, `error`, `refused`), or None when no window is
    /// pending.
    fn update<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let mut halves = self.halves()?;
        let Some(w) = halves.update() else { return Ok(None) };
        let names = halves.estimates().0;
        let updated_names: Vec<&str> = names.iter().zip(&w.updated).filter(|(_, u)| **u).map(|(n, _)| n.as_str()).collect();
        let d = PyDict::new(py);
        d.set_item("updated_names", updated_names)?;
        d.set_item("refused", w.refused.clone())?;
        d.set_item("k", w.k)?;
        d.set_item("chi", w.chi)?;
        d.set_item("estimate", w.estimate)?;
        d.set_item("std_pct", w.std_pct)?;
        d.set_item("updated", w.updated)?;
        d.set_item("torque_error_rel", w.torque_error_rel)?;
        d.set_item("error", w.error)?;
        Ok(Some(d))
    }
    /// `(names, chi_hat)`: the controller's current parameters.
    fn estimates(&self) -> PyResult<(Vec<String>, Vec<f64>)> {
        let halves = self.halves()?;
        let (n, v) = halves.estimates();
        Ok((n.to_vec(), v.to_vec()))
    }
    /// Solve the windows on idim's worker thread from now on: `step` only records and hands
    /// each window over; `update()` returns the records the worker has finished (None while
    /// it solves), and the new parameters act from the step `[ilic] swap_delay` after their
    /// window's end (or when their solve comes back, if later).
    fn start_worker(&mut self) -> PyResult<()> {
        let mut halves = self.halves()?;
        match std::mem::replace(&mut *halves, Halves::Moving) {
            Halves::Inline(c) => {
                let names = c.estimates().0.to_vec();
                let (control, updater) = c.into_halves();
                let worker = idim::ilic::UpdateThread::spawn(updater).map_err(err)?;
                *halves = Halves::Worker { control, worker, names, ready: Default::default() };
                Ok(())
            }
            other => {
                *halves = other;
                Err(PyRuntimeError::new_err("start_worker: the worker already runs"))
            }
        }
    }
    /// Windows skipped (every job in flight), updates put in late, updates put in: a dict.
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let k = match &*self.halves()? {
            Halves::Inline(c) => c.counts(),
            Halves::Worker { control, .. } => control.counts(),
            Halves::Moving => Default::default(),
        };
        d.set_item("frozen", k.frozen)?;
        d.set_item("skipped", k.skipped)?;
        d.set_item("late", k.late)?;
        d.set_item("swapped", k.swapped)?;
        Ok(d)
    }
}

#[pymodule]
fn _idim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<BaseParameters>()?;
    m.add_class::<IlicController>()?;
    m.add_function(wrap_pyfunction!(_identify, m)?)?;
    m.add_function(wrap_pyfunction!(_identify_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    Ok(())
}
