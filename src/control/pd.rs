//! A joint PD controller without feed-forward, as BIRDy's benchmark drives its TX40
//! (`../shared/notes/birdy-protocol.md`):
//! `tau = sat(K_tau (Kp (q_r - q_m) + Kd (qd_r - qd_m)))`, `qd_m(k) = (q_m(k) - q_m(k-1)) / T`
//! (a backward difference of the measured, noisy position).

use super::Controller;
use crate::error::{Error, Result};

pub struct Pd {
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    /// The torque gain `K_tau` (torque per unit of PD output).
    pub gain: Vec<f64>,
    /// `|tau| <=` this, per joint (infinite: none).
    pub saturation: Vec<f64>,
    dt: f64,
    prev_q: Vec<f64>,
    started: bool,
}

impl Pd {
    /// A PD at period `dt` with per-joint gains (each slice one value per joint).
    pub fn new(kp: &[f64], kd: &[f64], gain: &[f64], saturation: &[f64], dt: f64) -> Result<Pd> {
        let n = kp.len();
        if [kd.len(), gain.len(), saturation.len()].iter().any(|l| *l != n) {
            return Err(Error::setting("controller", format!("kp, kd, gain and saturation need one value per joint ({n})")));
        }
        for (key, v) in [("kp", kp), ("kd", kd), ("gain", gain)] {
            if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                return Err(Error::setting(format!("controller.{key}"), format!("{x}: must be finite and >= 0")));
            }
        }
        if let Some(s) = saturation.iter().find(|s| !(**s > 0.0)) {
            return Err(Error::setting("controller.saturation", format!("{s}: the torque limit must be positive")));
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::setting("rate", "the control period must be positive"));
        }
        Ok(Pd { kp: kp.to_vec(), kd: kd.to_vec(), gain: gain.to_vec(), saturation: saturation.to_vec(), dt, prev_q: vec![0.0; n], started: false })
    }

    /// The control period `T`.
    pub fn period(&self) -> f64 {
        self.dt
    }
}

impl Controller for Pd {
    fn command(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], _qddr: &[f64], tau: &mut [f64]) {
        if !self.started {
            // The first sample has no previous one: a zero velocity estimate.
            self.prev_q.copy_from_slice(q);
            self.started = true;
        }
        for j in 0..q.len() {
            let qd_m = (q[j] - self.prev_q[j]) / self.dt;
            let u = self.kp[j] * (qr[j] - q[j]) + self.kd[j] * (qdr[j] - qd_m);
            tau[j] = (self.gain[j] * u).clamp(-self.saturation[j], self.saturation[j]);
            self.prev_q[j] = q[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_law_on_two_samples() {
        let mut pd = Pd::new(&[2.0], &[0.5], &[3.0], &[100.0], 0.1).unwrap();
        let mut tau = [0.0];
        pd.command(&[1.0], &[1.5], &[0.2], &[0.0], &mut tau);
        // qd_m = 0 on the first sample: 3 (2 * 0.5 + 0.5 * 0.2).
        assert!((tau[0] - 3.0 * (1.0 + 0.1)).abs() < 1e-12);
        pd.command(&[1.1], &[1.5], &[0.2], &[0.0], &mut tau);
        // qd_m = 1: 3 (2 * 0.4 + 0.5 (0.2 - 1)).
        assert!((tau[0] - 3.0 * (0.8 - 0.4)).abs() < 1e-12);
        pd.command(&[-100.0], &[1.5], &[0.2], &[0.0], &mut tau);
        assert_eq!(tau[0], 100.0, "saturated");
    }

    #[test]
    fn bad_gains_are_refused_by_name() {
        let e = Pd::new(&[1.0, f64::NAN], &[0.0; 2], &[1.0; 2], &[1.0; 2], 1e-3).err().unwrap().to_string();
        assert!(e.contains("controller.kp"), "{e}");
        assert!(Pd::new(&[1.0], &[0.0, 1.0], &[1.0], &[1.0], 1e-3).is_err());
    }
}
