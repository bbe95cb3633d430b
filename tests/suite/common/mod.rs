#![allow(dead_code)]
use std::path::PathBuf;

/// Run the `idim` binary: (exit code, stdout, stderr).
pub fn idim_cli(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_idim")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn data(rel: &str) -> PathBuf {
    repo().join("tests/data").join(rel)
}

pub fn example(rel: &str) -> PathBuf {
    repo().join("examples").join(rel)
}

pub fn json(path: PathBuf) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

pub fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

pub fn mat_of(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vec_of).collect()
}

/// max |a - b| / max |b| (relative to the reference's scale).
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    diff / scale.max(1e-300)
}

pub fn rel_norm_err(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    num / den
}

use idim::model::{Joint, JointType, Mdh, Model, StandardParams};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};

/// A random, physically valid robot: 1..=7 joints, revolute or prismatic, MDH geometry
/// with common and arbitrary twist angles, sometimes a tree, optional friction.
pub fn random_model(seed: u64, friction: bool) -> Model {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(1..=7);
    let tree = rng.random_bool(0.25);
    let mut joints = Vec::new();
    for j in 0..n {
        let kind = if rng.random_bool(0.2) { JointType::Prismatic } else { JointType::Revolute };
        let alphas = [0.0, std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2, rng.random_range(-3.0..3.0)];
        let mdh = Mdh {
            alpha: alphas[rng.random_range(0..4)],
            d: if rng.random_bool(0.5) { 0.0 } else { rng.random_range(-0.5..0.5) },
            theta: rng.random_range(-3.0..3.0),
            r: if rng.random_bool(0.5) { 0.0 } else { rng.random_range(-0.5..0.5) },
        };
        let mut joint = Joint::from_mdh(format!("j{}", j + 1), kind, mdh);
        joint.parent = if j == 0 { None } else if tree { Some(rng.random_range(0..j)) } else { Some(j - 1) };
        let m: f64 = rng.random_range(0.5..5.0);
        let c = Vector3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3));
        let b = Matrix3::from_fn(|_, _| rng.random_range(-0.3..0.3));
        let sigma = b * b.transpose() * m + Matrix3::identity() * 1e-3;
        let ic = Matrix3::identity() * sigma.trace() - sigma;
        let jo = ic + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        let ms = c * m;
        let mut p = [0.0; 14];
        p[..10].copy_from_slice(&[jo[(0, 0)], jo[(0, 1)], jo[(0, 2)], jo[(1, 1)], jo[(1, 2)], jo[(2, 2)], ms.x, ms.y, ms.z, m]);
        p[10] = if rng.random_bool(0.5) { rng.random_range(0.0..0.5) } else { 0.0 };
        if friction {
            p[11] = rng.random_range(0.0..3.0);
            p[12] = rng.random_range(0.0..3.0);
            p[13] = rng.random_range(-1.0..1.0);
        }
        joint.params = StandardParams(p);
        joints.push(joint);
    }
    let g = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), -9.81];
    Model::new(format!("random{seed}"), g, joints).unwrap()
}

pub fn random_state(seed: u64, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut v = || (0..n).map(|_| rng.random_range(-2.0..2.0)).collect::<Vec<f64>>();
    (v(), v(), v())
}
