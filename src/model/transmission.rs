//! The drive chain between motors and joints: `q_m = R q`, `tau = R' tau_m` ([KD] ch. 9,
//! Khalil and Gautier's TX40 wrist), with joint zero offsets, and the drive terms of motors
//! that turn with several joints.
//!
//! A joint's own `Ia, Fv, Fc` (joint side, one set per joint) stay in its standard
//! parameters. A motor whose row of `R` couples several joints adds its own rotor inertia,
//! viscous and Coulomb friction acting on its velocity. On the joint-side scale of its own
//! ratio `r_m = R[m][m]`, with `c_j = R[m][j] / r_m` and the motor velocity `v_m = sum c_j qd_j`
//! in joint units, joint `j` sees `c_j (Iam vd_m + Fvm v_m + Fcm c(v_m))`: for the TX40, motor
//! 6 turns with `q5 + q6`, and `Iam6, Fvm6, Fcm6` act on joints 5 and 6 alike.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// The drive terms of a coupled motor, joint-side scale.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorDrive {
    pub ia: f64,
    pub fv: f64,
    pub fc: f64,
}

/// Names of a coupled motor's drive terms, with the 1-based motor number appended.
pub const MOTOR_NAMES: [&str; 3] = ["Iam", "Fvm", "Fcm"];

/// `q_m = R q`, `q = R^-1 q_m + offset`, `tau = R' tau_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct Transmission {
    r: DMatrix<f64>,
    r_inv: DMatrix<f64>,
    q_offset: Vec<f64>,
    /// Motors (0-based rows of `R`) that turn with several joints, with their coefficients
    /// `c_j = R[m][j] / R[m][m]` and drive terms.
    coupled: Vec<CoupledMotor>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CoupledMotor {
    pub motor: usize,
    /// `(joint, c_j)` for every joint the motor turns with.
    pub coefficients: Vec<(usize, f64)>,
    pub drive: MotorDrive,
}

impl Transmission {
    /// From the diagonal `ratio`, off-diagonal `coupling` entries `[motor row, joint column,
    /// value]` (1-based) and the joint zero offsets (`None`: zero). `key` names the table in
    /// errors.
    pub fn new(ratio: &[f64], coupling: &[[f64; 3]], q_offset: Option<&[f64]>, key: &str) -> Result<Transmission> {
        let n = ratio.len();
        if n == 0 {
            return Err(Error::setting(format!("{key}.ratio"), "no gear ratios given"));
        }
        let mut r = DMatrix::zeros(n, n);
        for (j, &g) in ratio.iter().enumerate() {
            if !(g.is_finite() && g != 0.0) {
                return Err(Error::setting(format!("{key}.ratio"), format!("joint {}: {g} must be finite and non-zero", j + 1)));
            }
            r[(j, j)] = g;
        }
        for (i, c) in coupling.iter().enumerate() {
            let ok = |v: f64| v.fract() == 0.0 && v >= 1.0 && v <= n as f64;
            if !ok(c[0]) || !ok(c[1]) || c[0] == c[1] || !c[2].is_finite() {
                return Err(Error::setting(
                    format!("{key}.coupling[{i}]"),
                    format!("{:?}: expected [motor row, joint column, value] with rows and columns in 1..={n}, off the diagonal, and a finite value", c),
                ));
            }
            if let Some(k) = coupling[..i].iter().position(|d| d[0] == c[0] && d[1] == c[1]) {
                return Err(Error::setting(format!("{key}.coupling[{i}]"), format!("motor row {} and joint column {} are already given by coupling[{k}]: one entry each", c[0], c[1])));
            }
            r[(c[0] as usize - 1, c[1] as usize - 1)] = c[2];
        }
        let r_inv = r.clone().try_inverse().filter(|m| m.iter().all(|v| v.is_finite())).ok_or_else(|| Error::setting(format!("{key}.coupling"), "the transmission matrix R is singular"))?;
        let cond = r.clone().singular_values();
        if cond.min() <= 1e-12 * cond.max() {
            return Err(Error::setting(format!("{key}.coupling"), "the transmission matrix R is singular"));
        }
        let q_offset = match q_offset {
            None => vec![0.0; n],
            Some(o) if o.len() != n => return Err(Error::setting(format!("{key}.q_offset"), format!("{} offsets for {n} joints", o.len()))),
            Some(o) if o.iter().any(|v| !v.is_finite()) => return Err(Error::setting(format!("{key}.q_offset"), "NaN or infinite offset")),
            Some(o) => o.to_vec(),
        };
        let coupled = (0..n)
            .filter(|&m| (0..n).filter(|&j| r[(m, j)] != 0.0).count() > 1)
            .map(|m| CoupledMotor {
                motor: m,
                coefficients: (0..n).filter(|&j| r[(m, j)] != 0.0).map(|j| (j, r[(m, j)] / r[(m, m)])).collect(),
                drive: MotorDrive::default(),
            })
            .collect();
        Ok(Transmission { r, r_inv, q_offset, coupled })
    }

    pub fn dof(&self) -> usize {
        self.q_offset.len()
    }
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.r
    }
    pub fn q_offset(&self) -> &[f64] {
        &self.q_offset
    }
    /// The motors that turn with several joints.
    pub fn coupled(&self) -> &[CoupledMotor] {
        &self.coupled
    }
    pub fn coupled_mut(&mut self) -> &mut [CoupledMotor] {
        &mut self.coupled
    }

    /// Joint positions from motor positions: `q = R^-1 q_m + offset` (one sample).
    pub fn joint_positions(&self, q_m: &[f64], q: &mut [f64]) {
        self.joint_rates(q_m, q);
        for (v, o) in q.iter_mut().zip(&self.q_offset) {
            *v += o;
        }
    }
    /// Joint velocities (or accelerations) from motor ones: `qd = R^-1 qd_m`.
    pub fn joint_rates(&self, qd_m: &[f64], qd: &mut [f64]) {
        let n = self.dof();
        for i in 0..n {
            qd[i] = (0..n).map(|k| self.r_inv[(i, k)] * qd_m[k]).sum();
        }
    }
    /// Joint torques from motor torques: `tau = R' tau_m`.
    pub fn joint_torques(&self, tau_m: &[f64], tau: &mut [f64]) {
        let n = self.dof();
        for j in 0..n {
            tau[j] = (0..n).map(|m| self.r[(m, j)] * tau_m[m]).sum();
        }
    }
}

impl CoupledMotor {
    /// The motor's velocity in joint units, `v_m = sum c_j qd_j`.
    #[inline]
    pub fn velocity(&self, qd: &[f64]) -> f64 {
        self.coefficients.iter().map(|(j, c)| c * qd[*j]).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tx40() -> Transmission {
        Transmission::new(&[32.0, 32.0, 45.0, -48.0, 45.0, 32.0], &[[6.0, 5.0, 32.0]], Some(&[0.0, -1.0, 1.0, 0.0, 0.0, 0.0]), "transmission").unwrap()
    }

    #[test]
    fn motor_and_joint_sides_convert_both_ways() {
        let t = tx40();
        let q = [0.1, 0.2, -0.3, 0.4, 0.5, -0.6];
        // q_m = R (q - offset).
        let rel: Vec<f64> = q.iter().zip(t.q_offset()).map(|(a, b)| a - b).collect();
        let qm: Vec<f64> = (0..6).map(|i| (0..6).map(|k| t.matrix()[(i, k)] * rel[k]).sum()).collect();
        assert!((qm[5] - 32.0 * (rel[4] + rel[5])).abs() < 1e-12);
        let mut back = [0.0; 6];
        t.joint_positions(&qm, &mut back);
        assert!(back.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-14), "{back:?}");
        let mut tau = [0.0; 6];
        t.joint_torques(&[1.0, 1.0, 1.0, 1.0, 1.0, 2.0], &mut tau);
        assert_eq!(tau[4], 45.0 + 64.0);
        assert_eq!(tau[3], -48.0);
        let c = &t.coupled()[0];
        assert_eq!((c.motor, c.coefficients.clone()), (5, vec![(4, 1.0), (5, 1.0)]));
    }

    #[test]
    fn bad_transmissions_are_refused_by_name() {
        for (ratio, coupling, word) in [
            (vec![1.0, 0.0], vec![], "ratio"),
            (vec![1.0, 2.0], vec![[3.0, 1.0, 1.0]], "coupling[0]"),
            (vec![1.0, 2.0], vec![[1.0, 1.0, 1.0]], "coupling[0]"),
            (vec![1.0, 1.0], vec![[1.0, 2.0, 1.0], [2.0, 1.0, 1.0]], "singular"),
            (vec![1.0, 1.0, 1.0], vec![[3.0, 2.0, 0.5], [3.0, 2.0, 0.7]], "already given by coupling[0]"),
        ] {
            let e = Transmission::new(&ratio, &coupling, None, "transmission").unwrap_err().to_string();
            assert!(e.contains(word), "{e}");
        }
        let e = Transmission::new(&[1.0, 2.0], &[], Some(&[0.0]), "transmission").unwrap_err().to_string();
        assert!(e.contains("q_offset"), "{e}");
    }
}
