//! Sensors and drive of a simulated robot ([GJJ] section VI): encoder quantization, position
//! and torque noise, drive gain and command saturation, as a scenario's `[sensors]` table and
//! resolved per joint.

use crate::error::{Error, Result};
use crate::model::Model;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Sensors and drive, one value per joint (a single value applies to all).
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// Encoder resolution on the joint side (m or rad per count); 0 = none.
    #[serde(default)]
    pub position_step: Vec<f64>,
    /// Encoder counts per motor revolution (alternative to `position_step`, with
    /// `transmission`): step = 2 pi / (counts transmission) rad for a revolute joint,
    /// 1 / (counts transmission) m for a prismatic one (EMPS: 50000 counts, 400 rev/m).
    #[serde(default)]
    pub counts_per_revolution: Vec<f64>,
    /// Motor revolutions per joint unit: the gear ratio (revolute) or revolutions per metre
    /// (prismatic). Default 1.
    #[serde(default)]
    pub transmission: Vec<f64>,
    /// White position noise, 1 sigma.
    #[serde(default)]
    pub position_noise: Vec<f64>,
    /// White torque noise added to the applied torque, 1 sigma.
    #[serde(default)]
    pub torque_noise: Vec<f64>,
    /// Command saturation in drive units (e.g. 10 V); default none.
    #[serde(default)]
    pub saturation: Vec<f64>,
}

/// `v` per joint: none given (the default), one for all, or one per joint.
pub(crate) fn per_joint(v: &[f64], n: usize, default: f64, key: &str) -> Result<Vec<f64>> {
    match v.len() {
        0 => Ok(vec![default; n]),
        1 => Ok(vec![v[0]; n]),
        l if l == n => Ok(v.to_vec()),
        l => Err(Error::setting(format!("sensors.{key}"), format!("{l} values for {n} joints"))),
    }
}

/// The sensors and drive of every joint, resolved against the plant.
#[derive(Debug, Clone)]
pub struct SensorModel {
    /// Encoder step (0: none).
    pub step: Vec<f64>,
    /// Noise generators; `None` where the standard deviation is zero (no draw at all).
    position_noise: Vec<Option<Normal<f64>>>,
    torque_noise: Vec<Option<Normal<f64>>>,
    /// Drive gain (torque per unit of command) and command limit.
    pub gain: Vec<f64>,
    pub saturation: Vec<f64>,
}

impl Sensors {
    /// Per-joint values for `plant`, every setting checked.
    pub fn resolve(&self, plant: &Model) -> Result<SensorModel> {
        let n = plant.dof();
        let normal = |key: &str, sd: f64| -> Result<Option<Normal<f64>>> {
            if !(sd >= 0.0 && sd.is_finite()) {
                return Err(Error::setting(format!("sensors.{key}"), format!("noise standard deviation {sd} must be finite and non-negative")));
            }
            Ok((sd > 0.0).then(|| Normal::new(0.0, sd).expect("a finite, positive standard deviation")))
        };
        let saturation = per_joint(&self.saturation, n, f64::INFINITY, "saturation")?;
        if let Some(s) = saturation.iter().find(|s| !(**s > 0.0)) {
            return Err(Error::setting("sensors.saturation", format!("{s}: the command limit must be positive")));
        }
        let position_noise = per_joint(&self.position_noise, n, 0.0, "position_noise")?.into_iter().map(|sd| normal("position_noise", sd)).collect::<Result<_>>()?;
        let torque_noise = per_joint(&self.torque_noise, n, 0.0, "torque_noise")?.into_iter().map(|sd| normal("torque_noise", sd)).collect::<Result<_>>()?;
        Ok(SensorModel {
            step: self.encoder_steps(plant)?,
            position_noise,
            torque_noise,
            gain: plant.joints().iter().map(|j| j.drive_gain.unwrap_or(1.0)).collect(),
            saturation,
        })
    }

    /// The encoder step of each joint, from `position_step` or from counts per revolution
    /// and transmission.
    fn encoder_steps(&self, plant: &Model) -> Result<Vec<f64>> {
        let n = plant.dof();
        let mut step = per_joint(&self.position_step, n, 0.0, "position_step")?;
        if let Some(s) = step.iter().find(|s| !(**s >= 0.0 && s.is_finite())) {
            return Err(Error::setting("sensors.position_step", format!("{s}: the encoder step must be finite and >= 0")));
        }
        if !self.counts_per_revolution.is_empty() {
            let counts = per_joint(&self.counts_per_revolution, n, 0.0, "counts_per_revolution")?;
            let ratio = per_joint(&self.transmission, n, 1.0, "transmission")?;
            for (j, joint) in plant.joints().iter().enumerate() {
                let unit = if joint.is_revolute() { 2.0 * std::f64::consts::PI } else { 1.0 };
                if !(counts[j] > 0.0 && ratio[j] > 0.0 && counts[j].is_finite() && ratio[j].is_finite()) {
                    return Err(Error::setting("sensors.counts_per_revolution", "counts and transmission must be positive"));
                }
                step[j] = unit / (counts[j] * ratio[j]);
            }
        }
        Ok(step)
    }
}

impl SensorModel {
    /// The measured position of joint `j` at true position `q`.
    pub fn measure_position<R: Rng>(&self, j: usize, q: f64, rng: &mut R) -> f64 {
        let mut q = q;
        if let Some(noise) = &self.position_noise[j] {
            q += noise.sample(rng);
        }
        if self.step[j] > 0.0 {
            q = (q / self.step[j]).round() * self.step[j];
        }
        q
    }

    /// The drive's command for a torque request: `(u, applied torque)` after saturation.
    pub fn drive(&self, j: usize, tau: f64) -> (f64, f64) {
        let u = (tau / self.gain[j]).clamp(-self.saturation[j], self.saturation[j]);
        (u, self.gain[j] * u)
    }

    /// The torque acting on the plant: the applied one plus the torque noise.
    pub fn disturb_torque<R: Rng>(&self, j: usize, tau: f64, rng: &mut R) -> f64 {
        match &self.torque_noise[j] {
            Some(noise) => tau + noise.sample(rng),
            None => tau,
        }
    }
}
