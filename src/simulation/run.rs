//! The closed loop, one controller period at a time: reference, sensors, controller, drive,
//! plant, divergence checks, events.

use super::scenario::Scenario;
use super::SimulatedRobot;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::io::Table;
use crate::model::Model;
use crate::trajectory::Trajectory;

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
    /// The simulated robot (its true model, events applied so far).
    pub robot: SimulatedRobot,
    pub controller: C,
    pub trajectory: Box<dyn Trajectory>,
    pub dt: f64,
    pub steps: usize,
    /// Controller samples per logged sample.
    pub log_every: usize,
    pub log: SimLog,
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
        let steps = (duration / dt).round() as usize;
        Ok(Simulation {
            robot: SimulatedRobot::new(s, plant, trajectory.as_ref())?,
            controller,
            trajectory,
            dt,
            steps,
            log_every: s.log_every()?,
            log: SimLog::new(n),
            buf: std::array::from_fn(|_| vec![0.0; n]),
        })
    }

    pub fn time(&self) -> f64 {
        self.robot.time()
    }

    /// One controller period: sample, command, hold, integrate.
    pub fn step(&mut self) -> Result<()> {
        let n = self.robot.dof();
        let t = self.time();
        let [qr, qdr, qddr, qm, tau, u] = &mut self.buf;
        self.robot.measure(qm)?;
        self.trajectory.eval(t, qr, qdr, qddr);
        self.controller.command(qm, qr, qdr, qddr, tau);
        self.robot.drive(tau, u)?;
        if self.robot.steps() % self.log_every != 0 {
            return self.robot.advance(tau);
        }
        let log = &mut self.log;
        log.t.push(t);
        for j in 0..n {
            log.qr[j].push(qr[j]);
            log.qdr[j].push(qdr[j]);
            log.qddr[j].push(qddr[j]);
            log.q[j].push(qm[j]);
            log.q_true[j].push(self.robot.plant.q[j]);
            log.qd_true[j].push(self.robot.plant.qd[j]);
            log.tau[j].push(tau[j]);
            log.u[j].push(u[j]);
        }
        self.robot.advance(tau)
    }

    pub fn run(&mut self, mut progress: impl FnMut(usize, usize)) -> Result<()> {
        while self.robot.steps() < self.steps {
            self.step()?;
            if self.robot.steps() % 1000 == 0 {
                progress(self.robot.steps(), self.steps);
            }
        }
        Ok(())
    }

    /// The controller and the log, after a run.
    pub fn into_parts(self) -> (C, SimLog) {
        (self.controller, self.log)
    }
}

/// Run a scenario to the end with the controller of its `[controller]` table.
pub fn simulate(s: &Scenario) -> Result<SimLog> {
    let plant = s.plant.load()?;
    let controller = s.controller.build(&plant, 1.0 / s.rate)?;
    let mut sim = Simulation::new(s, &plant, controller)?;
    sim.run(|_, _| {})?;
    Ok(sim.log)
}
