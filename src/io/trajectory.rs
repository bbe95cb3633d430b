//! Joint trajectories `t, q1..qn, qd1..qdn, qdd1..qddn` (optionally `tau1..taun`).

use super::Table;
use crate::error::{Error, Result};

/// Sampled positions, velocities, accelerations and, where logged, torques.
#[derive(Debug, Clone)]
pub struct JointTrajectory {
    pub t: Vec<f64>,
    /// `q[j][k]`: joint j at sample k (and likewise below).
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    pub tau: Option<Vec<Vec<f64>>>,
}

impl JointTrajectory {
    /// Columns `t, q1..qn, qd1..qdn, qdd1..qddn` of a table, for a model of `n` joints.
    /// `tau1..taun` are read when all are present.
    pub fn from_table(table: &Table, n: usize) -> Result<JointTrajectory> {
        let get = |name: String| -> Result<Vec<f64>> {
            table.check_finite(&name)?;
            Ok(table.column(&name)?.to_vec())
        };
        let t = get("t".into())?;
        let q = (1..=n).map(|j| get(format!("q{j}"))).collect::<Result<Vec<_>>>()?;
        let qd = (1..=n).map(|j| get(format!("qd{j}"))).collect::<Result<Vec<_>>>()?;
        let qdd = (1..=n).map(|j| get(format!("qdd{j}"))).collect::<Result<Vec<_>>>()?;
        let has_tau = (1..=n).all(|j| table.has(&format!("tau{j}")));
        let tau = if has_tau {
            Some((1..=n).map(|j| get(format!("tau{j}"))).collect::<Result<Vec<_>>>()?)
        } else {
            None
        };
        // More joint columns than the model has is a mismatch too.
        if table.has(&format!("q{}", n + 1)) {
            return Err(Error::data(
                &table.source,
                format!("column `q{}` present but the model has {} joints", n + 1, n),
            ));
        }
        Ok(JointTrajectory { t, q, qd, qdd, tau })
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Copy sample `k` into the three state vectors.
    pub fn state(&self, k: usize, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        for j in 0..q.len() {
            q[j] = self.q[j][k];
            qd[j] = self.qd[j][k];
            qdd[j] = self.qdd[j][k];
        }
    }
}
