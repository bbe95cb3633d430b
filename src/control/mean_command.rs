//! The torque a PD applied between two logged samples, from the log's own readings, when the
//! loop runs `per` times faster than the log (BIRDy's PD at 5 kHz logged at 1 kHz).
//!
//! A logged torque sample is the command of one control tick. With a derivative gain on the
//! noisy reading, `K_tau Kd (q_m(i) - q_m(i-1)) / T` swings by `sqrt(2) K_tau Kd sigma / T` from tick to
//! tick (113 N m rms on the TX40's joint 1 at 1e-2 deg), and one tick in `per` sampled is
//! that noise aliased white into the log; what moves the robot is the command over the whole
//! period. Its mean over ticks `i = 1..per` after log sample `k`, held from `t_k + T` to
//! `t_k + (per + 1) T`, is
//!
//! `mean tau = K_tau (Kp mean(q_r(i) - q_m(i)) + Kd (mean qd_r(i) - (q_m(k+1) - q_m(k)) / (per T)))`:
//!
//! the backward differences telescope to the two logged readings the controller itself used,
//! so the derivative term is exact; the proportional term needs the `per - 1` readings the
//! log skipped, taken on the straight line between the logged ones (their own noise, about
//! `Kp sigma` where the derivative's was `Kd sigma / T`, stays). The reference is evaluated at
//! the ticks. Valid only when no tick saturates, and when the log's readings are the
//! controller's own, taken on its ticks.

use super::Pd;
use crate::error::{Error, Result};
use crate::trajectory::Trajectory;

/// The mean command of `pd` (period `T`) over each of the `t.len() - 1` log periods of
/// `per` ticks after the logged readings `q` (per joint) at times `t`, the reference from
/// `reference`; the command is centred `(per / 2 + 1) T` after its sample. An error when a
/// tick's command, with the skipped readings interpolated, reaches the saturation.
pub fn pd_mean_command(pd: &Pd, reference: &dyn Trajectory, t: &[f64], q: &[Vec<f64>], per: usize) -> Result<Vec<Vec<f64>>> {
    let n = q.len();
    let dt = pd.period();
    if per == 0 || t.len() < 2 || q.iter().any(|x| x.len() != t.len()) || n != pd.kp.len() || reference.dof() != n {
        return Err(Error::setting("closed_loop", format!("the mean command needs per-joint readings for the {} joints at every logged time, at least two samples, and ticks per log period >= 1", pd.kp.len())));
    }
    if let Some((j, k)) = (0..n).flat_map(|j| (0..t.len()).map(move |k| (j, k))).find(|&(j, k)| !(q[j][k].is_finite() && t[k].is_finite())) {
        return Err(Error::setting("closed_loop", format!("joint {}'s reading at sample {k} (t = {} s) is {}: the mean command needs finite readings and times", j + 1, t[k], q[j][k])));
    }
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut out = vec![Vec::with_capacity(t.len() - 1); n];
    let (mut error, mut qd_ref) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..t.len() - 1 {
        error.fill(0.0);
        qd_ref.fill(0.0);
        for i in 1..=per {
            reference.eval(t[k] + i as f64 * dt, &mut qr, &mut qdr, &mut qddr);
            for j in 0..n {
                let (reading, previous) = (reading(&q[j], k, i, per), reading(&q[j], k, i - 1, per));
                let tick = pd.gain[j] * (pd.kp[j] * (qr[j] - reading) + pd.kd[j] * (qdr[j] - (reading - previous) / dt));
                if tick.abs() >= pd.saturation[j] {
                    return Err(Error::setting("controller.saturation", format!("joint {}'s command reaches its limit {} near t = {} s: the mean command cannot be rebuilt from the readings where the drive saturates", j + 1, pd.saturation[j], t[k])));
                }
                error[j] += qr[j] - reading;
                qd_ref[j] += qdr[j];
            }
        }
        let span = per as f64;
        for j in 0..n {
            let qd_m = (q[j][k + 1] - q[j][k]) / (span * dt);
            out[j].push(pd.gain[j] * (pd.kp[j] * error[j] / span + pd.kd[j] * (qd_ref[j] / span - qd_m)));
        }
    }
    Ok(out)
}

/// The reading of tick `i` of `0..=per` after log sample `k`: the logged ones at both ends,
/// the skipped ones on the straight line between them.
fn reading(q: &[f64], k: usize, i: usize, per: usize) -> f64 {
    match i {
        0 => q[k],
        i if i == per => q[k + 1],
        i => {
            let a = i as f64 / per as f64;
            (1.0 - a) * q[k] + a * q[k + 1]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::{simulate, Scenario};

    /// BIRDy's loop for 1 s, every tick logged (readings and commands), at `noise` rad.
    fn every_tick(noise: f64) -> (Scenario, crate::simulation::SimLog) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/birdy");
        let text = std::fs::read_to_string(dir.join("scenario.toml")).unwrap().replace("log_rate = 1000", "log_rate = 5000").replace("duration = 10", "duration = 1");
        let mut s = Scenario::parse(&text, &dir).unwrap();
        s.sensors.position_noise = vec![noise];
        let log = simulate(&s).unwrap();
        (s, log)
    }

    fn rms(x: impl Iterator<Item = f64>) -> f64 {
        let v: Vec<f64> = x.collect();
        (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
    }

    /// From the readings of every fifth tick, the mean of the five commands that follow each:
    /// at 1e-2 deg of encoder noise within 3 % of what the one logged command per period
    /// misses (the aliased derivative noise), and within 1e-3 of the torque without noise.
    #[test]
    fn the_mean_command_is_rebuilt_from_every_fifth_reading() {
        for noise in [1e-2f64.to_radians(), 0.0] {
            let (s, log) = every_tick(noise);
            let plant = s.plant.load().unwrap();
            let pd = s.controller.pd(plant.dof(), 1.0 / s.rate).unwrap();
            let reference = s.trajectory(&plant).unwrap();
            let keep: Vec<usize> = (0..log.t.len()).step_by(5).collect();
            let t: Vec<f64> = keep.iter().map(|&i| log.t[i]).collect();
            let q: Vec<Vec<f64>> = log.q.iter().map(|x| keep.iter().map(|&i| x[i]).collect()).collect();
            let mean = pd_mean_command(&pd, reference.as_ref(), &t, &q, 5).unwrap();
            for j in 0..3 {
                let truth: Vec<f64> = (0..t.len() - 1).map(|k| (1..=5).map(|i| log.tau[j][5 * k + i]).sum::<f64>() / 5.0).collect();
                let rebuilt = rms(mean[j].iter().zip(&truth).map(|(a, b)| a - b));
                let sampled = rms((0..truth.len()).map(|k| log.tau[j][5 * k] - truth[k]));
                let size = rms(truth.iter().copied());
                if noise > 0.0 {
                    assert!(rebuilt < 0.03 * sampled, "joint {}: rebuilt {rebuilt} N m rms off, the sampled command {sampled}", j + 1);
                } else {
                    assert!(rebuilt < 1e-3 * size, "joint {}: rebuilt {rebuilt} N m rms off without noise, torque {size}", j + 1);
                }
            }
        }
    }

    #[test]
    fn a_saturating_tick_is_refused_by_name() {
        let (s, log) = every_tick(0.0);
        let plant = s.plant.load().unwrap();
        let mut pd = s.controller.pd(plant.dof(), 1.0 / s.rate).unwrap();
        pd.saturation = vec![1.0; plant.dof()];
        let reference = s.trajectory(&plant).unwrap();
        let e = pd_mean_command(&pd, reference.as_ref(), &log.t[2500..2511], &log.q.iter().map(|x| x[2500..2511].to_vec()).collect::<Vec<_>>(), 5).unwrap_err().to_string();
        assert!(e.contains("controller.saturation"), "{e}");
    }

    #[test]
    fn a_reading_that_is_no_number_is_refused_by_name() {
        let (s, log) = every_tick(0.0);
        let plant = s.plant.load().unwrap();
        let pd = s.controller.pd(plant.dof(), 1.0 / s.rate).unwrap();
        let reference = s.trajectory(&plant).unwrap();
        let mut q: Vec<Vec<f64>> = log.q.iter().map(|x| x[..11].to_vec()).collect();
        q[2][4] = f64::NAN;
        let e = pd_mean_command(&pd, reference.as_ref(), &log.t[..11], &q, 5).unwrap_err().to_string();
        assert!(e.contains("closed_loop") && e.contains("joint 3") && e.contains("sample 4"), "{e}");
        let e = pd_mean_command(&pd, reference.as_ref(), &log.t[..11], &q[..2], 5).unwrap_err().to_string();
        assert!(e.contains("closed_loop"), "{e}");
    }
}
