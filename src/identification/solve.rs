//! The solve stage: IDIM-LS by the blocked QR of the rows in use (paper eq. 4-9), and
//! IDIM-WLS, the same with each joint's rows weighted by `1 / sigma_j` of a first pass.

use super::config::{Estimation, Weighting};
use super::factored::{self, FactoredBlock};
use super::ls::{solve_blocks_factored, solve_from_factor, LsSolution};
use super::{Observation, ObservationMatrix};
use crate::error::Result;
use nalgebra::DMatrix;

/// The solve's result: the estimate, the triangular factor of `[W | Y]` (the consistent
/// projection starts from it), and the IDIM-WLS weights when they were applied.
pub(super) struct Solved {
    pub solution: LsSolution,
    pub factor: DMatrix<f64>,
    pub weights: Option<Vec<f64>>,
}

/// IDIM-LS on the observation, then IDIM-WLS when asked for on a robot of several joints.
pub(super) fn solve(obs: &Observation, joints: usize, est: &Estimation) -> Result<Solved> {
    let (solution, factor) = solve_used(obs, None, est)?;
    if est.weighting == Weighting::Wls && joints > 1 {
        let g = wls_weights(obs, &solution, joints);
        let (solution, factor) = solve_used(obs, Some(&g), est)?;
        return Ok(Solved { solution, factor, weights: Some(g) });
    }
    Ok(Solved { solution, factor, weights: None })
}

/// LS on the rows in use (rows in a velocity dead band are zero and not counted), factored
/// by blocks of rows, each joint's rows scaled by `weights` (IDIM-WLS); with the triangular
/// factor of `[W | Y]`.
pub(super) fn solve_used(obs: &Observation, weights: Option<&[f64]>, est: &Estimation) -> Result<(LsSolution, DMatrix<f64>)> {
    match (&obs.w, weights) {
        (ObservationMatrix::Dense(w), None) => solve_blocks_factored(w, &obs.y, &obs.row_blocks(), &obs.used, est.sigma, est.rank_tol),
        (ObservationMatrix::Dense(w), Some(weights)) => {
            let mut ww = w.clone();
            let mut yw = obs.y.clone();
            for r in 0..obs.y.len() {
                let g = weights[obs.joint[r]];
                ww.row_mut(r).scale_mut(g);
                yw[r] *= g;
            }
            solve_blocks_factored(&ww, &yw, &obs.row_blocks(), &obs.used, est.sigma, est.rank_tol)
        }
        (ObservationMatrix::Factored { cols, blocks }, weights) => {
            let scaled: Vec<FactoredBlock> = match weights {
                Some(g) => blocks.iter().map(|b| b.scaled(g[obs.joint[b.rows.start]])).collect(),
                None => blocks.clone(),
            };
            let (r_aug, sums) = factored::stacked(&scaled, *cols);
            let s = solve_from_factor(&r_aug, &sums, obs.used_rows(), est.sigma, est.rank_tol)?;
            Ok((s, r_aug))
        }
    }
}


/// IDIM-WLS weights: `1 / sigma_j` per joint from a first pass's residual, with
/// `sigma_j^2 = ||e_j||^2 / (r_j - b r_j / r)` (the degrees of freedom shared by rows).
pub(super) fn wls_weights(obs: &Observation, first: &LsSolution, n: usize) -> Vec<f64> {
    let rows = obs.used_rows() as f64;
    let b = first.rank as f64;
    (0..n)
        .map(|j| {
            let rj = obs.joint_rows(j).filter(|r| obs.used[*r]).count() as f64;
            let ss: f64 = match &obs.w {
                ObservationMatrix::Dense(_) => obs.joint_rows(j).map(|r| first.residual[r].powi(2)).sum(),
                ObservationMatrix::Factored { blocks, .. } => blocks.iter().filter(|x| obs.joint[x.rows.start] == j).map(|x| x.residual_sq(&first.values)).sum(),
            };
            let sj = (ss / (rj - b * rj / rows).max(1.0)).sqrt();
            if sj > 0.0 { 1.0 / sj } else { 1.0 }
        })
        .collect()
}
