//! BIRDy's starts: each standard parameter of the truth drawn as `chi* (1 + s N(0, 1))`,
//! kept only if the robot is still physical (every body's pseudo-inertia positive definite,
//! rotor inertias and friction non-negative).

use crate::error::{Error, Result};
use crate::model::{params::idx, Model, N_STD};
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// A physical model near `truth`: its standard parameters perturbed by the relative
/// standard deviation `s`, each body (its 10 inertial parameters) redrawn until it is
/// realisable, at most 10 000 times.
pub fn perturbed<R: Rng>(truth: &Model, s: f64, rng: &mut R) -> Result<Model> {
    let normal = Normal::new(0.0, s).map_err(|e| Error::setting("start_noise", e.to_string()))?;
    let mut chi = truth.standard_parameters();
    for j in 0..truth.dof() {
        let body = j * N_STD..(j + 1) * N_STD;
        let drawn = (0..10_000).find_map(|_| {
            let draw: Vec<f64> = chi[body.clone()].iter().map(|v| v * (1.0 + normal.sample(rng))).collect();
            is_physical(&draw).then_some(draw)
        });
        let draw = drawn.ok_or_else(|| Error::setting("start_noise", format!("{s}: 10 000 draws of body {} gave no physical one (the noise is too large for it)", j + 1)))?;
        chi[body].copy_from_slice(&draw);
    }
    truth.with_standard_parameters(&chi)
}

/// A body's inertial parameters realisable (pseudo-inertia positive definite), its rotor
/// inertia and friction non-negative.
fn is_physical(p: &[f64]) -> bool {
    crate::spatial::BodyInertia::from_khalil(&p[..10]).consistency_margin() > 0.0 && [idx::IA, idx::FV, idx::FC].iter().all(|k| p[*k] >= 0.0)
}
