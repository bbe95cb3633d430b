//! The EMPS benchmark's cascade controller ([JGB]):
//! `v = kp kv (q_r - q) - kv qd_m`, `qd_m(k) = (qf(k) - qf(k-1)) / T`,
//! `qf(k) = (q(k) + q(k-1)) / 2`; the torque is `g_tau v` (the drive applies saturation).

use super::Controller;

pub struct Cascade {
    pub kp: f64,
    pub kv: f64,
    pub gain: f64,
    dt: f64,
    prev_q: f64,
    prev_qf: f64,
    started: bool,
}

impl Cascade {
    pub fn new(kp: f64, kv: f64, gain: f64, dt: f64) -> Cascade {
        Cascade { kp, kv, gain, dt, prev_q: 0.0, prev_qf: 0.0, started: false }
    }
}

impl Controller for Cascade {
    fn command(&mut self, q: &[f64], qr: &[f64], _qdr: &[f64], _qddr: &[f64], tau: &mut [f64]) {
        if !self.started {
            self.prev_q = q[0];
            self.prev_qf = q[0];
            self.started = true;
        }
        let qf = 0.5 * q[0] + 0.5 * self.prev_q;
        let qd_m = (qf - self.prev_qf) / self.dt;
        self.prev_q = q[0];
        self.prev_qf = qf;
        tau[0] = self.gain * (self.kp * self.kv * (qr[0] - q[0]) - self.kv * qd_m);
    }
}
