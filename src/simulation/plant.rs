//! The simulated robot: a true model integrated with a fixed step finer than the controller
//! period, torque held constant over each period (zero-order hold).
//!
//! Integration: classical RK4 with `substeps` steps per control period. With a true
//! (`sign`) Coulomb friction the friction sign is frozen over each sub-step (the right-hand
//! side is then smooth, so RK4 keeps its order inside the sub-step), and a joint whose velocity
//! changes sign during a sub-step is stopped there: it then *sticks* while the force needed to
//! hold it stays within `Fc`, and breaks away in the direction of that force otherwise. For
//! one joint this holding force is exact (`tau - OFF - g`); for several joints it is
//! approximated joint by joint from the free accelerations (`M_jj qdd_j`), which is exact for
//! the stuck joint when the others are at rest. Stop times are resolved to a sub-step.

use crate::dynamics::{forward_dynamics, Coulomb, Data};
use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_STD};

/// How the plant is integrated over a sub-step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Classical RK4 (four accelerations per sub-step; the default).
    #[default]
    Rk4,
    /// Semi-implicit Euler (one acceleration per sub-step: `qd += h qdd`, then `q += h qd`),
    /// as BIRDy simulates its closed loop inside IDIM-IV and DIDIM.
    Euler,
}

/// The plant's Coulomb friction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum PlantFriction {
    /// `Fc sign(qd)` with sticking at rest.
    Sign,
    /// `Fc (2/pi) atan(alpha qd)`, as the controller models it.
    Smooth { alpha: f64 },
}

/// State and workspace of the simulated robot.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The true model with its Coulomb parameters moved out (handled here).
    rigid: Model,
    fc: Vec<f64>,
    data: Data,
    pub friction: PlantFriction,
    pub substeps: usize,
    pub integrator: Integrator,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    stuck: Vec<bool>,
    // RK4 scratch.
    k: [Vec<f64>; 8],
    tmp_q: Vec<f64>,
    tmp_qd: Vec<f64>,
    tau_eff: Vec<f64>,
    sign: Vec<f64>,
    /// The free accelerations (no joint held) of the last [`Plant::accel`] with a joint stuck:
    /// the stiction decision's holding forces come from them.
    free_qdd: Vec<f64>,
    /// The `(q, qd, tau)` at which [`Plant::acceleration`] left `k[0]` (and the stiction
    /// state), when nothing has moved since: the next step starts from them instead of
    /// computing them again (a replay asks for the acceleration at every logged sample).
    started: Vec<f64>,
    /// Whether `started` holds such a key.
    has_started: bool,
}

impl Plant {
    pub fn new(model: &Model, friction: PlantFriction, substeps: usize, q0: &[f64]) -> Result<Plant> {
        if substeps == 0 {
            return Err(Error::setting("plant.substeps", "must be at least 1"));
        }
        if let PlantFriction::Smooth { alpha } = friction {
            if !(alpha > 0.0 && alpha.is_finite()) {
                return Err(Error::setting("plant.alpha", "must be positive"));
            }
        }
        let n = model.dof();
        let mut p = Plant {
            rigid: model.clone(),
            fc: vec![0.0; n],
            data: Data::new(model),
            friction,
            substeps,
            integrator: Integrator::Rk4,
            q: q0.to_vec(),
            qd: vec![0.0; n],
            stuck: vec![false; n],
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp_q: vec![0.0; n],
            tmp_qd: vec![0.0; n],
            tau_eff: vec![0.0; n],
            sign: vec![0.0; n],
            free_qdd: vec![0.0; n],
            started: Vec::with_capacity(3 * n),
            has_started: false,
        };
        p.set_model(model)?;
        Ok(p)
    }

    /// Replace the true model (a payload event), keeping the state.
    pub fn set_model(&mut self, model: &Model) -> Result<()> {
        let mut chi = model.standard_parameters();
        for j in 0..model.dof() {
            self.fc[j] = chi[j * N_STD + idx::FC];
            chi[j * N_STD + idx::FC] = 0.0;
        }
        self.rigid = model.with_standard_parameters(&chi)?;
        self.data = Data::new(&self.rigid);
        self.has_started = false;
        Ok(())
    }

    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Accelerations at (q, qd) (or the RK4 stage state) for held torque `tau`, Coulomb per
    /// the frozen signs; stuck joints do not accelerate and the others move with them held
    /// (the reduced system `M_FF qdd_F = (tau - h)_F`). Allocates nothing while no joint is
    /// stuck.
    fn accel(&mut self, which: usize, use_tmp: bool, tau: &[f64]) -> Result<()> {
        let Plant { rigid, fc, data, friction, q, qd, stuck, k, tmp_q, tmp_qd, tau_eff, sign, free_qdd, .. } = self;
        let (q, qd) = if use_tmp { (&*tmp_q, &*tmp_qd) } else { (&*q, &*qd) };
        for j in 0..q.len() {
            let c = match *friction {
                PlantFriction::Sign => sign[j],
                PlantFriction::Smooth { alpha } => Coulomb::Smooth { alpha }.eval(qd[j]),
            };
            tau_eff[j] = tau[j] - fc[j] * c;
        }
        forward_dynamics(rigid, data, q, qd, tau_eff, Coulomb::Sign, &mut k[which])?;
        if stuck.iter().any(|s| *s) {
            free_qdd.copy_from_slice(&k[which]);
            held_accelerations(&data.mass, stuck, &mut k[which])?;
        }
        Ok(())
    }

    /// Integrate over `dt` with the torque `tau` held constant.
    pub fn step(&mut self, tau: &[f64], dt: f64) -> Result<()> {
        let n = self.dof();
        let h = dt / self.substeps as f64;
        let mut started = std::mem::take(&mut self.has_started) && self.is_at(&self.started, tau);
        for _ in 0..self.substeps {
            if self.friction == PlantFriction::Sign && !started {
                // With a joint stuck the decision left the accelerations of its outcome in k[0].
                started = self.update_stiction(tau)?;
            }
            match self.integrator {
                Integrator::Rk4 => self.rk4(tau, h, started)?,
                Integrator::Euler => {
                    if !started {
                        self.accel(0, false, tau)?;
                    }
                    for j in 0..n {
                        self.qd[j] += h * self.k[0][j];
                        self.q[j] += h * self.qd[j];
                    }
                }
            }
            for j in 0..n {
                if self.friction == PlantFriction::Sign && self.sign[j] != 0.0 && self.qd[j] * self.sign[j] < 0.0 {
                    // Velocity reversed inside the sub-step: the joint stops here.
                    self.qd[j] = 0.0;
                }
            }
            if let Some(j) = (0..n).find(|&j| !self.q[j].is_finite() || !self.qd[j].is_finite()) {
                return Err(Error::numerical(format!("the plant state of joint {} became non-finite", j + 1)));
            }
            started = false;
        }
        Ok(())
    }

    /// Whether the state and the torque are `key`'s (`q`, `qd`, `tau`), bit for bit.
    fn is_at(&self, key: &[f64], tau: &[f64]) -> bool {
        let n = self.dof();
        key.len() == 3 * n && key[..n] == self.q[..] && key[n..2 * n] == self.qd[..] && key[2 * n..] == *tau
    }

    /// The accelerations at the current state under the held torque `tau` (stuck joints at
    /// zero), as the next [`step`](Self::step) starts with them.
    pub fn acceleration(&mut self, tau: &[f64], qdd: &mut [f64]) -> Result<()> {
        let decided = self.friction == PlantFriction::Sign && self.update_stiction(tau)?;
        if !decided {
            self.accel(0, false, tau)?;
        }
        qdd.copy_from_slice(&self.k[0]);
        self.started.clear();
        self.started.extend(self.q.iter().chain(&self.qd).chain(tau));
        self.has_started = true;
        Ok(())
    }

    /// One RK4 sub-step of length `h`.
    fn rk4(&mut self, tau: &[f64], h: f64, started: bool) -> Result<()> {
        let n = self.dof();
        // k[0..4]: accelerations, k[4..8]: velocities at the RK4 stages.
        self.k[4].copy_from_slice(&self.qd);
        if !started {
            self.accel(0, false, tau)?;
        }
        for stage in 1..4 {
            let c = if stage == 3 { h } else { 0.5 * h };
            for j in 0..n {
                self.tmp_q[j] = self.q[j] + c * self.k[3 + stage][j];
                self.tmp_qd[j] = self.qd[j] + c * self.k[stage - 1][j];
            }
            self.k[4 + stage].copy_from_slice(&self.tmp_qd);
            self.accel(stage, true, tau)?;
        }
        for j in 0..n {
            let k = &self.k;
            self.q[j] += h / 6.0 * (k[4][j] + 2.0 * k[5][j] + 2.0 * k[6][j] + k[7][j]);
            self.qd[j] += h / 6.0 * (k[0][j] + 2.0 * k[1][j] + 2.0 * k[2][j] + k[3][j]);
        }
        Ok(())
    }

    /// Stick/slip decision for joints at rest, and frozen signs for the moving ones: the
    /// resting joints start stuck; the one whose holding force (the Coulomb force that keeps
    /// it at rest while the others move with it held) most exceeds its `Fc` breaks away in
    /// that force's direction, and the rest are decided again, until every stuck joint's
    /// holding force is within its `Fc`. True when a joint was at rest: `k[0]` then holds the
    /// accelerations of the outcome at the current state (the step need not compute them).
    fn update_stiction(&mut self, tau: &[f64]) -> Result<bool> {
        let n = self.dof();
        for j in 0..n {
            self.sign[j] = Coulomb::Sign.eval(self.qd[j]);
            self.stuck[j] = self.qd[j] == 0.0;
        }
        let resting = self.stuck.iter().any(|s| *s);
        while self.stuck.iter().any(|s| *s) {
            self.accel(0, false, tau)?;
            // forward_dynamics left M(q) of the current state in the workspace; k[0] holds
            // the held accelerations, so M qdd - (tau - Fc sign - h) is the holding force.
            let free = self.free_rhs();
            let mut worst: Option<(usize, f64, f64)> = None;
            for j in (0..n).filter(|&j| self.stuck[j]) {
                let hold = free[j] - (0..n).map(|i| self.data.mass[(j, i)] * self.k[0][i]).sum::<f64>();
                let excess = hold.abs() - self.fc[j];
                if excess > 0.0 && worst.is_none_or(|(_, e, _)| excess > e) {
                    worst = Some((j, excess, hold));
                }
            }
            match worst {
                Some((j, _, hold)) => {
                    self.stuck[j] = false;
                    self.sign[j] = hold.signum();
                    if !self.stuck.iter().any(|s| *s) {
                        // The last stuck joint broke away: the free motion under the new signs.
                        self.accel(0, false, tau)?;
                    }
                }
                None => break,
            }
        }
        Ok(resting)
    }

    /// `tau - Fc sign - h(q, qd)` at the current state: the force each joint's acceleration
    /// answers to, `M` times the free accelerations `M^-1 (tau - Fc sign - h)` that the last
    /// [`accel`](Self::accel) there computed before holding the stuck joints.
    fn free_rhs(&self) -> Vec<f64> {
        let n = self.dof();
        (0..n).map(|j| (0..n).map(|i| self.data.mass[(j, i)] * self.free_qdd[i]).sum()).collect()
    }
}

/// The accelerations with the `stuck` joints held at rest: from the free ones `qdd = M^-1 f`,
/// `f = M qdd`, then `M_FF qdd_F = f_F` on the free joints and zero on the stuck ones.
fn held_accelerations(mass: &nalgebra::DMatrix<f64>, stuck: &[bool], qdd: &mut [f64]) -> Result<()> {
    let n = qdd.len();
    let f: Vec<f64> = (0..n).map(|j| (0..n).map(|i| mass[(j, i)] * qdd[i]).sum()).collect();
    let free: Vec<usize> = (0..n).filter(|&j| !stuck[j]).collect();
    qdd.fill(0.0);
    if free.is_empty() {
        return Ok(());
    }
    let m = nalgebra::DMatrix::from_fn(free.len(), free.len(), |a, b| mass[(free[a], free[b])]);
    let rhs = nalgebra::DVector::from_iterator(free.len(), free.iter().map(|&j| f[j]));
    let x = m.cholesky().ok_or_else(|| Error::numerical("the inertia matrix of the moving joints is not positive definite"))?.solve(&rhs);
    for (a, &j) in free.iter().enumerate() {
        qdd[j] = x[a];
    }
    Ok(())
}
