//! A reference given as samples (for instance the measured `qg` of a real run), with
//! velocity and acceleration by central differences; held between samples.

use super::Trajectory;
use crate::signal::central_difference;

#[derive(Debug, Clone)]
pub struct Sampled {
    pub t0: f64,
    pub dt: f64,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
}

impl Sampled {
    pub fn new(t0: f64, dt: f64, q: Vec<Vec<f64>>) -> Sampled {
        let qd: Vec<Vec<f64>> = q.iter().map(|x| central_difference(x, dt)).collect();
        let qdd = qd.iter().map(|x| central_difference(x, dt)).collect();
        Sampled { t0, dt, q, qd, qdd }
    }
    pub fn duration(&self) -> f64 {
        self.dt * (self.q[0].len() - 1) as f64
    }
}

impl Trajectory for Sampled {
    fn dof(&self) -> usize {
        self.q.len()
    }
    fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let last = self.q[0].len() - 1;
        let k = (((t - self.t0) / self.dt).round().max(0.0) as usize).min(last);
        for j in 0..self.q.len() {
            q[j] = self.q[j][k];
            qd[j] = self.qd[j][k];
            qdd[j] = self.qdd[j][k];
        }
    }
}
