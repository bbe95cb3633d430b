//! The closed loop, one controller period at a time: reference, sensors, controller, drive,
//! plant, divergence checks, events.

use super::scenario::{ControllerSpec, Initial, Scenario, TrajectorySpec};
use super::Plant;
use crate::control::{Cascade, Controller, Ctc};
use crate::error::{Error, Result};
use crate::identification::{FrictionModel, ParameterModel};
use crate::io::{MatFile, Table};
use crate::model::{params::idx, Model, N_STD};
use crate::trajectory::{Fourier, HoldAfter, Sampled, Trajectory, Trapezoidal};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// What a simulation records at every controller sample.
#[derive(Debug, Clone, Default)]
pub struct SimLog {
    pub t: Vec<f64>,
    /// Reference `q_r, qd_r, qdd_r` per joint.
    pub qr: Vec<Vec<f64>>,
    pub qdr: Vec<Vec<f64>>,
    pub qddr: Vec<Vec<f64>>,
    /// Measured positions (after quantization and noise).
    pub q: Vec<Vec<f64>>,
    /// True positions and velocities of the plant.
    pub q_true: Vec<Vec<f64>>,
    pub qd_true: Vec<Vec<f64>>,
    /// Applied torque `g_tau u` (eq. 32), as the drive reports it.
    pub tau: Vec<Vec<f64>>,
    /// Command in drive units after saturation.
    pub u: Vec<Vec<f64>>,
}

impl SimLog {
    fn new(n: usize) -> SimLog {
        let v = || vec![Vec::new(); n];
        SimLog { t: Vec::new(), qr: v(), qdr: v(), qddr: v(), q: v(), q_true: v(), qd_true: v(), tau: v(), u: v() }
    }
    pub fn dof(&self) -> usize {
        self.q.len()
    }
    /// Columns `t, qr*, qdr*, qddr*, q*, tau*, u*` (readable by `idim identify`).
    pub fn to_table(&self, source: &str) -> Table {
        let mut t = Table::new(source);
        t.push("t", self.t.clone());
        for (prefix, data) in [("qr", &self.qr), ("qdr", &self.qdr), ("qddr", &self.qddr), ("q", &self.q), ("tau", &self.tau), ("u", &self.u)] {
            for (j, c) in data.iter().enumerate() {
                t.push(format!("{prefix}{}", j + 1), c.clone());
            }
        }
        t
    }
}

fn per_joint(v: &[f64], n: usize, default: f64, key: &str) -> Result<Vec<f64>> {
    match v.len() {
        0 => Ok(vec![default; n]),
        1 => Ok(vec![v[0]; n]),
        l if l == n => Ok(v.to_vec()),
        l => Err(Error::setting(format!("sensors.{key}"), format!("{l} values for {n} joints"))),
    }
}

/// Build the reference trajectory of a scenario.
pub fn build_trajectory(s: &Scenario, plant: &Model) -> Result<Box<dyn Trajectory>> {
    let traj: Box<dyn Trajectory> = match &s.trajectory {
        TrajectorySpec::Emps => Box::new(Trapezoidal::emps_cycle()),
        TrajectorySpec::Trapezoidal { start, moves, cycle } => Box::new(Trapezoidal::new(*start, moves, *cycle)?),
        TrajectorySpec::Fourier { period, harmonics, seed, fraction } => {
            Box::new(Fourier::exciting(plant, 2.0 * std::f64::consts::PI / period, *harmonics, *seed, *fraction)?)
        }
        TrajectorySpec::Table { file, columns, t } => {
            let is_mat = file.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat"));
            let table = if is_mat { MatFile::read(file)?.to_table() } else { Table::read_csv(file)? };
            let tn = t.as_deref().unwrap_or("t");
            let tv = table.column(tn)?;
            let dt = crate::identification::check_time(tv, &table.source)?;
            let q = columns.iter().map(|c| table.column(c).map(|v| v.to_vec())).collect::<Result<Vec<_>>>()?;
            Box::new(Sampled::new(tv[0], dt, q))
        }
    };
    if traj.dof() != plant.dof() {
        return Err(Error::setting("trajectory", format!("{} joints, the plant has {}", traj.dof(), plant.dof())));
    }
    Ok(match s.hold_after {
        Some(t_stop) => Box::new(HoldAfter { inner: traj, t_stop }),
        None => traj,
    })
}

/// The controller's initial parameters (eq. 28 by default: zero except the rotor inertias).
pub fn initial_parameters(pm: &ParameterModel, plant: &Model, initial: &Option<Initial>) -> Result<Vec<f64>> {
    match initial {
        Some(Initial::Named(s)) if s == "true" => Ok(pm.values_of(plant)),
        Some(Initial::Named(s)) => Err(Error::setting("controller.initial", format!("`{s}`: expected \"true\" or a table of base values"))),
        Some(Initial::Values(map)) => {
            let mut v = vec![0.0; pm.len()];
            for (name, value) in map {
                let i = pm.names.iter().position(|n| n == name).ok_or_else(|| {
                    Error::setting("controller.initial", format!("unknown parameter `{name}` (parameters: {})", pm.names.join(", ")))
                })?;
                v[i] = *value;
            }
            Ok(v)
        }
        None => {
            let mut chi = vec![0.0; plant.n_std()];
            for j in 0..plant.dof() {
                chi[j * N_STD + idx::IA] = plant.joint(j).params.0[idx::IA];
            }
            pm.values_of(&plant.with_standard_parameters(&chi)?).into_iter().map(Ok).collect()
        }
    }
}

/// A running closed loop.
pub struct Simulation {
    pub plant_model: Model,
    pub plant: Plant,
    pub controller: Box<dyn Controller>,
    pub trajectory: Box<dyn Trajectory>,
    pub dt: f64,
    pub steps: usize,
    gain: Vec<f64>,
    saturation: Vec<f64>,
    step_size: Vec<f64>,
    /// Noise generators; `None` where the standard deviation is zero (no draw at all).
    pos_noise: Vec<Option<Normal<f64>>>,
    tau_noise: Vec<Option<Normal<f64>>>,
    rng: rand_chacha::ChaCha8Rng,
    events: Vec<super::scenario::Event>,
    limits: Vec<(f64, f64)>,
    pub log: SimLog,
    k: usize,
    buf: [Vec<f64>; 6],
}

impl Simulation {
    pub fn new(s: &Scenario, controller: Option<Box<dyn Controller>>) -> Result<Simulation> {
        let plant_model = crate::cli::model_arg(Some(&s.plant), "emps")?;
        let n = plant_model.dof();
        let dt = 1.0 / s.rate;
        let trajectory = build_trajectory(s, &plant_model)?;
        let duration = s
            .duration
            .or(trajectory.period())
            .or(match &s.trajectory {
                TrajectorySpec::Table { .. } => None,
                _ => None,
            })
            .ok_or_else(|| Error::setting("duration", "needed for a trajectory without a period"))?;
        let steps = (duration / dt).round() as usize;
        let gain: Vec<f64> = plant_model.joints().iter().map(|j| j.drive_gain.unwrap_or(1.0)).collect();
        let controller = match controller {
            Some(c) => c,
            None => match &s.controller {
                ControllerSpec::Ctc { omega, xi, alpha, edot, initial } => {
                    let pm = ParameterModel::new(&plant_model, FrictionModel::Symmetric, true)?;
                    let chi0 = initial_parameters(&pm, &plant_model, initial)?;
                    Box::new(Ctc::new(&plant_model, pm, chi0, *omega, *xi, *alpha, *edot, dt)?) as Box<dyn Controller>
                }
                ControllerSpec::Cascade { kp, kv } => {
                    if n != 1 {
                        return Err(Error::setting("controller", "the cascade controller is for one joint"));
                    }
                    Box::new(Cascade::new(*kp, *kv, gain[0], dt))
                }
            },
        };
        let mut q0 = vec![0.0; n];
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        trajectory.eval(0.0, &mut q0, &mut a, &mut b);
        if let Some(q) = &s.q0 {
            if q.len() != n {
                return Err(Error::setting("q0", format!("{} values for {n} joints", q.len())));
            }
            q0 = q.clone();
        }
        let mut plant = Plant::new(&plant_model, s.plant_friction, s.substeps, &q0)?;
        if s.q0.is_none() {
            // Start on the reference: its position and velocity.
            plant.qd.copy_from_slice(&a);
        }
        let normal = |sd: f64| -> Result<Option<Normal<f64>>> {
            if !(sd >= 0.0 && sd.is_finite()) {
                return Err(Error::setting("sensors", format!("noise standard deviation {sd} must be finite and non-negative")));
            }
            Ok((sd > 0.0).then(|| Normal::new(0.0, sd).expect("valid")))
        };
        let sens = &s.sensors;
        let limits = plant_model
            .joints()
            .iter()
            .map(|j| {
                let l = j.limits;
                let r = (l.q_max - l.q_min) * s.limit_margin;
                if r.is_finite() { (l.q_min - r, l.q_max + r) } else { (f64::NEG_INFINITY, f64::INFINITY) }
            })
            .collect();
        let mut events = s.events.clone();
        events.sort_by(|a, b| a.t.total_cmp(&b.t));
        if let Some(e) = events.iter().find(|e| e.joint > n) {
            return Err(Error::setting("event.joint", format!("joint {} but the plant has {n}", e.joint)));
        }
        Ok(Simulation {
            plant,
            controller,
            trajectory,
            dt,
            steps,
            saturation: per_joint(&sens.saturation, n, f64::INFINITY, "saturation")?,
            step_size: {
                let mut step = per_joint(&sens.position_step, n, 0.0, "position_step")?;
                if !sens.counts_per_revolution.is_empty() {
                    let counts = per_joint(&sens.counts_per_revolution, n, 0.0, "counts_per_revolution")?;
                    let ratio = per_joint(&sens.transmission, n, 1.0, "transmission")?;
                    for (j, joint) in plant_model.joints().iter().enumerate() {
                        let unit = if joint.is_revolute() { 2.0 * std::f64::consts::PI } else { 1.0 };
                        if !(counts[j] > 0.0 && ratio[j] > 0.0) {
                            return Err(Error::setting("sensors.counts_per_revolution", "counts and transmission must be positive"));
                        }
                        step[j] = unit / (counts[j] * ratio[j]);
                    }
                }
                step
            },
            pos_noise: per_joint(&sens.position_noise, n, 0.0, "position_noise")?.into_iter().map(normal).collect::<Result<_>>()?,
            tau_noise: per_joint(&sens.torque_noise, n, 0.0, "torque_noise")?.into_iter().map(normal).collect::<Result<_>>()?,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(s.seed),
            gain,
            events,
            limits,
            log: SimLog::new(n),
            k: 0,
            buf: std::array::from_fn(|_| vec![0.0; n]),
            plant_model,
        })
    }

    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// One controller period: sample, command, hold, integrate.
    pub fn step(&mut self) -> Result<()> {
        let n = self.plant.dof();
        let t = self.time();
        while self.events.first().is_some_and(|e| e.t <= t) {
            let e = self.events.remove(0);
            let j = e.joint - 1;
            let mut m = self.plant_model.clone();
            let p = &mut m.params_mut(j).0;
            p[idx::M] += e.mass;
            for (k, c) in [idx::MX, idx::MY, idx::MZ].iter().enumerate() {
                p[*c] += e.first_moment[k];
            }
            for (k, c) in [idx::XX, idx::XY, idx::XZ, idx::YY, idx::YZ, idx::ZZ].iter().enumerate() {
                p[*c] += e.inertia[k];
            }
            self.plant.set_model(&m)?;
            self.plant_model = m;
        }
        let [qr, qdr, qddr, qm, tau, u] = &mut self.buf;
        self.trajectory.eval(t, qr, qdr, qddr);
        for j in 0..n {
            let mut q = self.plant.q[j];
            if let Some(noise) = &self.pos_noise[j] {
                q += noise.sample(&mut self.rng);
            }
            if self.step_size[j] > 0.0 {
                q = (q / self.step_size[j]).round() * self.step_size[j];
            }
            qm[j] = q;
        }
        self.controller.command(qm, qr, qdr, qddr, tau);
        for j in 0..n {
            if !tau[j].is_finite() {
                return Err(Error::numerical(format!("t = {t:.4} s, joint {}: the controller's torque is not finite", j + 1)));
            }
            u[j] = (tau[j] / self.gain[j]).clamp(-self.saturation[j], self.saturation[j]);
            tau[j] = self.gain[j] * u[j];
        }
        let log = &mut self.log;
        log.t.push(t);
        for j in 0..n {
            log.qr[j].push(qr[j]);
            log.qdr[j].push(qdr[j]);
            log.qddr[j].push(qddr[j]);
            log.q[j].push(qm[j]);
            log.q_true[j].push(self.plant.q[j]);
            log.qd_true[j].push(self.plant.qd[j]);
            log.tau[j].push(tau[j]);
            log.u[j].push(u[j]);
            if let Some(noise) = &self.tau_noise[j] {
                tau[j] += noise.sample(&mut self.rng);
            }
        }
        self.plant.step(tau, self.dt).map_err(|e| Error::numerical(format!("t = {t:.4} s: {e}")))?;
        for j in 0..n {
            let q = self.plant.q[j];
            let (lo, hi) = self.limits[j];
            if !(q >= lo && q <= hi) {
                return Err(Error::numerical(format!(
                    "t = {:.4} s, joint {}: the robot diverged (q = {q:.4}, far outside its limits); check the gains and parameters",
                    t + self.dt,
                    j + 1
                )));
            }
        }
        self.k += 1;
        Ok(())
    }

    pub fn run(&mut self, mut progress: impl FnMut(usize, usize)) -> Result<()> {
        while self.k < self.steps {
            self.step()?;
            if self.k % 1000 == 0 {
                progress(self.k, self.steps);
            }
        }
        Ok(())
    }
}

/// Run a scenario to the end.
pub fn simulate(s: &Scenario) -> Result<SimLog> {
    let mut sim = Simulation::new(s, None)?;
    sim.run(|_, _| {})?;
    Ok(sim.log)
}
