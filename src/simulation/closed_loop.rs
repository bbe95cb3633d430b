//! The closed loop in which a log was taken, described in an identification config
//! (`[closed_loop]`) and replayed with an estimate: IDIM-IV's instruments and DIDIM's
//! simulated regressor come from the robot's states in this simulation (noise-free, the
//! estimate as the plant, the same reference and controller).

use super::scenario::{ControllerSpec, TrajectorySpec};
use super::{Plant, PlantFriction};
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::{Arc, Mutex};

/// `[closed_loop]`: how the data were taken.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopSpec {
    /// The controller's rate [Hz].
    pub rate: f64,
    /// The reference the controller tracked: a trajectory table as in a scenario (`series`,
    /// `file` from `idim excite`, or `table` of logged `qr*` columns).
    pub trajectory: TrajectorySpec,
    /// The controller: `kind = "pd"` (`kp`, `kd`, `gain`, `saturation`) or `"ctc"` (its
    /// gains, and `initial` the parameters it used).
    pub controller: ControllerSpec,
    /// Integration steps per control period. Default 1.
    #[serde(default = "d_substeps")]
    pub substeps: usize,
    /// `"rk4"` (default: the same integrator as `idim simulate`, so a log it wrote replays
    /// exactly) or `"euler"` (semi-implicit, a quarter of the work, as BIRDy).
    #[serde(default)]
    pub integrator: super::Integrator,
    /// The plant's Coulomb friction in the simulation. Default `{ kind = "sign" }`.
    #[serde(default = "d_friction")]
    pub plant_friction: PlantFriction,
    /// Initial positions (at rest); default the reference at the log's first time stamp.
    #[serde(default)]
    pub q0: Option<Vec<f64>>,
}

fn d_substeps() -> usize {
    1
}
fn d_friction() -> PlantFriction {
    PlantFriction::Sign
}

/// The robot's simulated states at the sample times asked for, per joint.
#[derive(Debug, Clone, Default)]
pub struct SimulatedStates {
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
}

/// A closed-loop description resolved for a model: its reference built.
pub struct ClosedLoop {
    pub spec: ClosedLoopSpec,
    trajectory: Box<dyn Trajectory>,
    /// The model the controller is built on (a CTC's structure and, with `initial = "true"`,
    /// its values).
    controller_model: Model,
    /// The reference at the control ticks of the replays run so far, per start time: every
    /// iteration of IDIM-IV and DIDIM replays the same ticks with another estimate.
    tables: Mutex<Vec<Arc<ReferenceTable>>>,
}

/// The reference `(q, qd, qdd)` at the ticks `t_start + k dt`, `k < ticks`: `3 n` values a
/// tick, each from [`Trajectory::eval`] at the same time the replay's loop computes, so a
/// replay reads the same bits it would evaluate.
struct ReferenceTable {
    t_start: f64,
    dt: f64,
    values: Vec<f64>,
}

/// The largest table kept (a longer replay evaluates the reference as it goes).
const TABLE_BYTES: usize = 64 << 20;

impl ReferenceTable {
    /// The ticks of a replay from `t_start` to `last`, or none when they would not fit in
    /// [`TABLE_BYTES`].
    fn new(trajectory: &dyn Trajectory, t_start: f64, dt: f64, last: f64) -> Option<ReferenceTable> {
        let n = trajectory.dof();
        let ticks = ((last - t_start) / dt).ceil().max(0.0) + 2.0;
        if ticks * (3 * n * 8) as f64 > TABLE_BYTES as f64 {
            return None;
        }
        let ticks = ticks as usize;
        let mut values = vec![0.0; 3 * n * ticks];
        for (k, v) in values.chunks_exact_mut(3 * n).enumerate() {
            let (q, rest) = v.split_at_mut(n);
            let (qd, qdd) = rest.split_at_mut(n);
            trajectory.eval(t_start + k as f64 * dt, q, qd, qdd);
        }
        Some(ReferenceTable { t_start, dt, values })
    }

    /// Tick `k`'s values, if the table holds it.
    fn at(&self, k: usize, n: usize) -> Option<(&[f64], &[f64], &[f64])> {
        let v = self.values.get(3 * n * k..3 * n * (k + 1))?;
        Some((&v[..n], &v[n..2 * n], &v[2 * n..]))
    }
}

impl ClosedLoopSpec {
    /// The spec with its trajectory file relative to `dir`, checked.
    pub fn resolved(mut self, dir: &Path) -> Result<ClosedLoopSpec> {
        self.trajectory = self.trajectory.resolved(dir)?;
        if !(self.rate > 0.0 && self.rate <= super::scenario::MAX_RATE) {
            return Err(Error::setting("closed_loop.rate", format!("{}: expected a controller rate in (0, {}] Hz", self.rate, super::scenario::MAX_RATE)));
        }
        if !(1..=1000).contains(&self.substeps) {
            return Err(Error::setting("closed_loop.substeps", format!("{}: expected 1..=1000 RK4 steps per period", self.substeps)));
        }
        Ok(self)
    }
}

impl ClosedLoop {
    /// The closed loop of `spec` for `model` (the identification's model).
    pub fn new(spec: &ClosedLoopSpec, model: &Model) -> Result<ClosedLoop> {
        let trajectory = spec.trajectory.build(model).map_err(|e| e.in_key("closed_loop"))?;
        if trajectory.dof() != model.dof() {
            return Err(Error::setting("closed_loop.trajectory", format!("{} joints, the model has {}", trajectory.dof(), model.dof())));
        }
        if let Some(q) = &spec.q0 {
            if q.len() != model.dof() || q.iter().any(|v| !v.is_finite()) {
                return Err(Error::setting("closed_loop.q0", format!("expected {} finite positions", model.dof())));
            }
        }
        // Refuse a bad controller table now rather than at the first simulation.
        spec.controller.build(model, 1.0 / spec.rate).map_err(|e| e.in_key("closed_loop"))?;
        Ok(ClosedLoop { spec: spec.clone(), trajectory, controller_model: model.clone(), tables: Mutex::new(Vec::new()) })
    }

    /// The reference table of the replays from `t_start` reaching `last` (built on the first).
    fn table(&self, t_start: f64, dt: f64, last: f64) -> Option<Arc<ReferenceTable>> {
        let mut tables = self.tables.lock().unwrap_or_else(|e| e.into_inner());
        let covers = |t: &ReferenceTable| t.t_start.to_bits() == t_start.to_bits() && t.dt.to_bits() == dt.to_bits() && t_start + (t.values.len() / (3 * self.trajectory.dof())) as f64 * dt > last + dt;
        if let Some(t) = tables.iter().find(|t| covers(t)) {
            return Some(t.clone());
        }
        let table = Arc::new(ReferenceTable::new(self.trajectory.as_ref(), t_start, dt, last)?);
        tables.retain(|t| t.t_start.to_bits() != t_start.to_bits());
        tables.push(table.clone());
        Some(table)
    }

    /// The reference at tick `k` of a replay from `t_start` (time `t`), from `table` when it
    /// holds the tick.
    fn reference_at(&self, table: Option<&ReferenceTable>, k: usize, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match table.and_then(|tb| tb.at(k, q.len())) {
            Some((a, b, c)) => {
                q.copy_from_slice(a);
                qd.copy_from_slice(b);
                qdd.copy_from_slice(c);
            }
            None => self.reference(t, q, qd, qdd),
        }
    }

    /// The reference at `t`.
    pub fn reference(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        self.trajectory.eval(t, q, qd, qdd)
    }

    /// The closed loop with `plant` as the robot (noise-free sensors), started at `t_start`
    /// on the reference (or at `q0`, at rest), integrated to the last of `at` (ascending
    /// times): the states there. Within a control period the state is the Taylor expansion
    /// of the period's start with its held torque's acceleration (exact at the period's start,
    /// where a log sampled at a divisor of the control rate falls).
    pub fn states_at(&self, plant: &Model, t_start: f64, at: &[f64]) -> Result<SimulatedStates> {
        let dt = 1.0 / self.spec.rate;
        check_times(t_start, at, dt)?;
        let table = at.last().and_then(|&last| self.table(t_start, dt, last));
        self.replay(plant, t_start, at, table.as_deref())
    }

    /// [`states_at`](Self::states_at) reading the reference from `table` where it holds the tick.
    fn replay(&self, plant: &Model, t_start: f64, at: &[f64], table: Option<&ReferenceTable>) -> Result<SimulatedStates> {
        let n = plant.dof();
        let dt = 1.0 / self.spec.rate;
        let mut controller = self.spec.controller.build(&self.controller_model, dt)?;
        let (mut qr, mut qdr, mut qddr, mut tau, mut qdd, mut qm) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.reference(t_start, &mut qr, &mut qdr, &mut qddr);
        let mut robot = Plant::new(plant, self.spec.plant_friction, self.spec.substeps, self.spec.q0.as_deref().unwrap_or(&qr))?;
        robot.integrator = self.spec.integrator;
        if self.spec.q0.is_none() {
            robot.qd.copy_from_slice(&qdr);
        }
        let mut out = SimulatedStates { q: vec![Vec::with_capacity(at.len()); n], qd: vec![Vec::with_capacity(at.len()); n], qdd: vec![Vec::with_capacity(at.len()); n] };
        let mut next = 0;
        let mut k = 0usize;
        while next < at.len() {
            let t = t_start + k as f64 * dt;
            self.reference_at(table, k, t, &mut qr, &mut qdr, &mut qddr);
            qm.copy_from_slice(&robot.q);
            controller.command(&qm, &qr, &qdr, &qddr, &mut tau);
            if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
                return Err(Error::numerical(format!("t = {t:.4} s, joint {}: the simulated controller's torque is not finite", j + 1)));
            }
            let ends = t + dt;
            if at[next] < ends - 1e-9 * dt {
                robot.acceleration(&tau, &mut qdd)?;
                while next < at.len() && at[next] < ends - 1e-9 * dt {
                    let d = (at[next] - t).max(0.0);
                    for j in 0..n {
                        out.q[j].push(robot.q[j] + d * robot.qd[j] + 0.5 * d * d * qdd[j]);
                        out.qd[j].push(robot.qd[j] + d * qdd[j]);
                        out.qdd[j].push(qdd[j]);
                    }
                    next += 1;
                }
            }
            robot.step(&tau, dt).map_err(|e| Error::numerical(format!("the closed loop simulated with the estimate, t = {t:.4} s: {e}")))?;
            k += 1;
        }
        Ok(out)
    }
}

/// The sample times a replay can reach: finite, ascending, from `t_start`, within 1e8 control
/// periods (a replay that would not finish is refused, not run).
fn check_times(t_start: f64, at: &[f64], dt: f64) -> Result<()> {
    if !t_start.is_finite() || at.iter().any(|t| !t.is_finite()) || at.windows(2).any(|w| w[1] < w[0]) {
        return Err(Error::numerical("the closed loop's sample times must be finite and ascending"));
    }
    if let Some(last) = at.last() {
        if (last - t_start) / dt > 1e8 {
            return Err(Error::setting("closed_loop.rate", format!("{:.3e} control periods to the last sample at {last} s: more than 1e8", (last - t_start) / dt)));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Scenario;

    fn birdy() -> (ClosedLoop, Model) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/birdy");
        let s = Scenario::load(dir.join("scenario.toml")).unwrap();
        let model = s.plant.load().unwrap();
        let spec = ClosedLoopSpec { rate: s.rate, trajectory: s.trajectory.clone(), controller: s.controller.clone(), substeps: 1, integrator: Default::default(), plant_friction: s.plant_friction, q0: None };
        (ClosedLoop::new(&spec, &model).unwrap(), model)
    }

    fn bits(s: &SimulatedStates) -> Vec<u64> {
        s.q.iter().chain(&s.qd).chain(&s.qdd).flatten().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn replays_from_the_reference_table_are_the_evaluated_replay_bit_for_bit() {
        let (cl, model) = birdy();
        for t_start in [0.0, 0.0137] {
            let at: Vec<f64> = (0..300).map(|k| t_start + k as f64 * 1e-3).collect();
            let evaluated = cl.replay(&model, t_start, &at, None).unwrap();
            let first = cl.states_at(&model, t_start, &at).unwrap();
            let again = cl.states_at(&model, t_start, &at).unwrap();
            assert_eq!(bits(&evaluated), bits(&first));
            assert_eq!(bits(&evaluated), bits(&again));
            // A later replay reaching past the table builds a longer one; a shorter reads it.
            let longer: Vec<f64> = (0..400).map(|k| t_start + k as f64 * 1e-3).collect();
            assert_eq!(bits(&cl.replay(&model, t_start, &longer, None).unwrap()), bits(&cl.states_at(&model, t_start, &longer).unwrap()));
            let shorter = &at[..100];
            assert_eq!(bits(&cl.replay(&model, t_start, shorter, None).unwrap()), bits(&cl.states_at(&model, t_start, shorter).unwrap()));
        }
        assert_eq!(cl.tables.lock().unwrap().len(), 2, "one table per start time");
        // A table past the size limit is not built: the replay evaluates as it goes.
        assert!(ReferenceTable::new(cl.trajectory.as_ref(), 0.0, 1e-6, 1e4).is_none());
    }
}
