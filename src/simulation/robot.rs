//! The scenario's robot on its own: its true model and payload events, the sensors, the drive
//! and the integrator, stepped by a controller outside it ([`Simulation`](super::Simulation)'s
//! loop, or a loop in C through the C API). One period: [`measure`](SimulatedRobot::measure),
//! the controller's command, [`drive`](SimulatedRobot::drive), [`advance`](SimulatedRobot::advance).

use super::scenario::{Event, Scenario};
use super::sensors::SensorModel;
use super::Plant;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::trajectory::Trajectory;
use rand::SeedableRng;

pub struct SimulatedRobot {
    /// The true robot, events applied so far.
    pub plant_model: Model,
    pub plant: Plant,
    sensors: SensorModel,
    rng: rand_chacha::ChaCha8Rng,
    /// Payload events still to come, in time order.
    events: Vec<Event>,
    /// Position bounds beyond which the run is declared diverged.
    limits: Vec<(f64, f64)>,
    dt: f64,
    k: usize,
}

impl SimulatedRobot {
    /// The scenario's robot `plant`, started on `trajectory` (or at the scenario's `q0`).
    pub fn new(s: &Scenario, plant: &Model, trajectory: &dyn Trajectory) -> Result<SimulatedRobot> {
        let n = plant.dof();
        check_plant(plant)?;
        let mut events = s.events.clone();
        events.sort_by(|a, b| a.t.total_cmp(&b.t));
        if let Some(e) = events.iter().find(|e| e.joint > n) {
            return Err(Error::setting("event.joint", format!("joint {} but the plant has {n}", e.joint)));
        }
        Ok(SimulatedRobot {
            plant: initial_plant(s, plant, trajectory)?,
            sensors: s.sensors.resolve(plant)?,
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(s.seed),
            events,
            limits: divergence_bounds(plant, s.limit_margin),
            dt: 1.0 / s.rate,
            k: 0,
            plant_model: plant.clone(),
        })
    }

    /// The time of the current period's start, `k T`.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }
    /// Periods simulated.
    pub fn steps(&self) -> usize {
        self.k
    }
    pub fn dof(&self) -> usize {
        self.plant.dof()
    }

    /// The period's start: the payload events due attached, the measured positions (the
    /// encoders' quantisation and noise) into `qm`.
    pub fn measure(&mut self, qm: &mut [f64]) -> Result<()> {
        let t = self.time();
        while self.events.first().is_some_and(|e| e.t <= t) {
            let e = self.events.remove(0);
            e.apply(&mut self.plant_model);
            self.plant.set_model(&self.plant_model)?;
        }
        for (j, q) in qm.iter_mut().enumerate() {
            *q = self.sensors.measure_position(j, self.plant.q[j], &mut self.rng);
        }
        Ok(())
    }

    /// The controller's command `tau` through the drive: `u` its command in drive units after
    /// saturation, `tau` the torque it applies (eq. 32). An error for a command not finite.
    pub fn drive(&self, tau: &mut [f64], u: &mut [f64]) -> Result<()> {
        for j in 0..tau.len() {
            if !tau[j].is_finite() {
                return Err(Error::numerical(format!("t = {:.4} s, joint {}: the controller's torque is not finite", self.time(), j + 1)));
            }
            (u[j], tau[j]) = self.sensors.drive(j, tau[j]);
        }
        Ok(())
    }

    /// The drive's torque `tau` with the torque disturbance held over the period, the plant
    /// integrated, its divergence checked.
    pub fn advance(&mut self, tau: &mut [f64]) -> Result<()> {
        let t = self.time();
        for (j, v) in tau.iter_mut().enumerate() {
            *v = self.sensors.disturb_torque(j, *v, &mut self.rng);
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

