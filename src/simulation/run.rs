//! The closed loop, one controller period at a time: reference, sensors, controller, drive,
//! plant, divergence checks, events.

use super::scenario::{Event, Scenario};
use super::sensors::SensorModel;
use super::Plant;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::io::Table;
use crate::model::Model;
use crate::trajectory::Trajectory;
use rand::SeedableRng;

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

/// A running closed loop with the controller `C`, handed back by [`into_parts`](Self::into_parts).
pub struct Simulation<C: Controller> {
    /// The true robot, events applied so far.
    pub plant_model: Model,
    pub plant: Plant,
    pub controller: C,
    pub trajectory: Box<dyn Trajectory>,
    pub dt: f64,
    pub steps: usize,
    sensors: SensorModel,
    rng: rand_chacha::ChaCha8Rng,
    /// Payload events still to come, in time order.
    events: Vec<Event>,
    /// Position bounds beyond which the run is declared diverged.
    limits: Vec<(f64, f64)>,
    pub log: SimLog,
    k: usize,
    buf: [Vec<f64>; 6],
}

impl<C: Controller> Simulation<C> {
    /// The scenario's closed loop on `plant` with `controller`.
    pub fn new(s: &Scenario, plant: &Model, controller: C) -> Result<Simulation<C>> {
        let n = plant.dof();
        let dt = 1.0 / s.rate;
        let trajectory = s.trajectory(plant)?;
        let duration = s.duration.or(trajectory.period()).ok_or_else(|| Error::setting("duration", "needed for a trajectory without a period"))?;
        s.check_work(duration)?;
        check_plant(plant)?;
        let steps = (duration / dt).round() as usize;
        let plant_state = initial_plant(s, plant, trajectory.as_ref())?;
        let mut events = s.events.clone();
        events.sort_by(|a, b| a.t.total_cmp(&b.t));
        if let Some(e) = events.iter().find(|e| e.joint > n) {
            return Err(Error::setting("event.joint", format!("joint {} but the plant has {n}", e.joint)));
        }
        Ok(Simulation {
            plant: plant_state,
            controller,
            trajectory,
            dt,
            steps,
            sensors: s.sensors.resolve(plant)?,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(s.seed),
            events,
            limits: divergence_bounds(plant, s.limit_margin),
            log: SimLog::new(n),
            k: 0,
            buf: std::array::from_fn(|_| vec![0.0; n]),
            plant_model: plant.clone(),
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
            e.apply(&mut self.plant_model);
            self.plant.set_model(&self.plant_model)?;
        }
        let [qr, qdr, qddr, qm, tau, u] = &mut self.buf;
        self.trajectory.eval(t, qr, qdr, qddr);
        for j in 0..n {
            qm[j] = self.sensors.measure_position(j, self.plant.q[j], &mut self.rng);
        }
        self.controller.command(qm, qr, qdr, qddr, tau);
        for j in 0..n {
            if !tau[j].is_finite() {
                return Err(Error::numerical(format!("t = {t:.4} s, joint {}: the controller's torque is not finite", j + 1)));
            }
            (u[j], tau[j]) = self.sensors.drive(j, tau[j]);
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
            tau[j] = self.sensors.disturb_torque(j, tau[j], &mut self.rng);
        }
        self.plant.step(tau, self.dt).map_err(|e| Error::numerical(format!("t = {t:.4} s: {e}")))?;
        self.check_divergence(t + self.dt)?;
        self.k += 1;
        Ok(())
    }

    fn check_divergence(&self, t: f64) -> Result<()> {
        for (j, &(lo, hi)) in self.limits.iter().enumerate() {
            let q = self.plant.q[j];
            if !(q >= lo && q <= hi) {
                return Err(Error::numerical(format!(
                    "t = {t:.4} s, joint {}: the robot diverged (q = {q:.4}, far outside its limits); check the gains and parameters",
                    j + 1
                )));
            }
        }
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

    /// The controller and the log, after a run.
    pub fn into_parts(self) -> (C, SimLog) {
        (self.controller, self.log)
    }
}

/// A simulated plant must be a physical robot: every body realisable by a mass distribution
/// (pseudo-inertia positive semi-definite: mass >= 0, the triangle inequalities) and no
/// negative rotor inertia or friction.
fn check_plant(plant: &Model) -> Result<()> {
    for (j, joint) in plant.joints().iter().enumerate() {
        let p = &joint.params.0;
        let body = crate::spatial::BodyInertia::from_khalil(&p[..10]);
        let scale = p[..10].iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let margin = body.consistency_margin();
        if margin < -1e-9 * scale {
            return Err(Error::model(format!(
                "joint {} (`{}`): its body is not physically consistent (smallest eigenvalue of the pseudo-inertia {margin:.3e}: a negative mass, or principal inertias breaking the triangle inequality); a simulated plant must be a real robot",
                j + 1,
                joint.name
            )));
        }
        for (k, name) in [(crate::model::params::idx::IA, "Ia"), (crate::model::params::idx::FV, "Fv"), (crate::model::params::idx::FC, "Fc")] {
            if p[k] < 0.0 {
                return Err(Error::model(format!("joint {} (`{}`): {name} = {} is negative; a simulated plant must be a real robot", j + 1, joint.name, p[k])));
            }
        }
    }
    Ok(())
}

/// The plant at the start: on the reference (its position and velocity), or at `q0` at rest.
fn initial_plant(s: &Scenario, plant: &Model, trajectory: &dyn Trajectory) -> Result<Plant> {
    let n = plant.dof();
    let (mut q0, mut qd0, mut qdd0) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    trajectory.eval(0.0, &mut q0, &mut qd0, &mut qdd0);
    if let Some(q) = &s.q0 {
        if q.len() != n {
            return Err(Error::setting("q0", format!("{} values for {n} joints", q.len())));
        }
        q0 = q.clone();
    }
    let mut p = Plant::new(plant, s.plant_friction, s.substeps, &q0)?;
    if s.q0.is_none() {
        p.qd.copy_from_slice(&qd0);
    }
    Ok(p)
}

/// Each joint's limits widened by `margin` of its range (no bound for unlimited joints).
fn divergence_bounds(plant: &Model, margin: f64) -> Vec<(f64, f64)> {
    plant
        .joints()
        .iter()
        .map(|j| {
            let l = j.limits;
            let r = (l.q_max - l.q_min) * margin;
            if r.is_finite() { (l.q_min - r, l.q_max + r) } else { (f64::NEG_INFINITY, f64::INFINITY) }
        })
        .collect()
}

/// Run a scenario to the end with the controller of its `[controller]` table.
pub fn simulate(s: &Scenario) -> Result<SimLog> {
    let plant = s.plant.load()?;
    let controller = s.controller.build(&plant, 1.0 / s.rate)?;
    let mut sim = Simulation::new(s, &plant, controller)?;
    sim.run(|_, _| {})?;
    Ok(sim.log)
}
