//! Robot models (paper section II): an immutable tree of joints, each a fixed placement
//! from its antecedent followed by a motion about or along its local `z` axis.
//!
//! Khalil's Modified Denavit-Hartenberg frames (`Rx(alpha) Tx(d) Rz(theta) Tz(r)`) are one
//! way to give the placement; because `Rz` and `Tz` commute with the joint motion, the
//! placement is `Rx(alpha) Tx(d) Rz(theta) Tz(r)` at `q = 0` and the joint moves along `z`.
//! A URDF joint with any origin and any axis fits the same representation once its child
//! frame is rotated so that `z` is the axis.

pub mod examples;
mod file;
pub mod params;
mod source;

pub use examples::example_model;
pub use file::{load_model, model_from_toml_str, model_to_toml_string};
pub use params::{StandardParams, N_INERTIAL, N_STD, STD_NAMES};
pub use source::ModelSource;

use crate::error::{Error, Result};
use crate::spatial::Placement;
use nalgebra::{Matrix3, Vector3};

/// Revolute (rotation about `z`) or prismatic (translation along `z`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointType {
    Revolute,
    Prismatic,
}

/// Khalil MDH geometric parameters of a joint (for display and writing back).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mdh {
    pub alpha: f64,
    pub d: f64,
    pub theta: f64,
    pub r: f64,
}

/// Optional joint limits (used by trajectory generators and divergence checks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub q_min: f64,
    pub q_max: f64,
    pub qd_max: f64,
    pub qdd_max: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            q_min: f64::NEG_INFINITY,
            q_max: f64::INFINITY,
            qd_max: f64::INFINITY,
            qdd_max: f64::INFINITY,
        }
    }
}

/// One joint and the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointType,
    /// Antecedent `a(j)` as a 0-based joint index, `None` for the base.
    pub parent: Option<usize>,
    /// This joint's frame at `q = 0` in its antecedent's frame.
    pub placement: Placement,
    /// The MDH values this placement came from, if any.
    pub mdh: Option<Mdh>,
    pub params: StandardParams,
    pub limits: Limits,
    /// Drive gain from the command (current or voltage reference) to the joint torque.
    pub drive_gain: Option<f64>,
}

impl Joint {
    /// A joint placed by Khalil's MDH parameters.
    pub fn from_mdh(name: impl Into<String>, kind: JointType, mdh: Mdh) -> Joint {
        Joint {
            name: name.into(),
            kind,
            parent: None,
            placement: mdh_placement(&mdh),
            mdh: Some(mdh),
            params: StandardParams::default(),
            limits: Limits::default(),
            drive_gain: None,
        }
    }
    pub fn is_revolute(&self) -> bool {
        self.kind == JointType::Revolute
    }
}

/// Placement `Rx(alpha) Tx(d) Rz(theta) Tz(r)` ([KD] eq. 3.2).
pub fn mdh_placement(m: &Mdh) -> Placement {
    let (sa, ca) = m.alpha.sin_cos();
    let (st, ct) = m.theta.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
    let rz = Matrix3::new(ct, -st, 0.0, st, ct, 0.0, 0.0, 0.0, 1.0);
    let rot = rx * rz;
    // Rx(alpha) Tx(d) Rz(theta) Tz(r): origin = (d, 0, 0) + r * (Rx(alpha) z).
    let pos = Vector3::new(m.d, -m.r * sa, m.r * ca);
    Placement { rot, pos }
}

/// An immutable robot model: a tree of joints in topological order (`a(j) < j`).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    /// Gravity acceleration in frame 0 (e.g. `(0, 0, -9.81)` with `z0` up).
    pub gravity: Vector3<f64>,
    joints: Vec<Joint>,
    /// For every joint `i`, the joints of its subtree after `i`, in order.
    descendants: Vec<Vec<usize>>,
    chain: bool,
}

impl Model {
    /// Build a model, checking that it is a well-formed tree with finite values.
    pub fn new(name: impl Into<String>, gravity: [f64; 3], joints: Vec<Joint>) -> Result<Model> {
        if joints.is_empty() {
            return Err(Error::model("the model has zero joints; at least one is needed"));
        }
        if gravity.iter().any(|g| !g.is_finite()) {
            return Err(Error::model("`gravity` has a non-finite component"));
        }
        for (j, joint) in joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                if p >= j {
                    return Err(Error::model(format!(
                        "joint {} (`{}`): parent {} out of range: the antecedent must be 0 \
                         (the base) or a joint listed before it (1..{})",
                        j + 1,
                        joint.name,
                        p + 1,
                        j
                    )));
                }
            }
            let finite = joint.placement.rot.iter().chain(joint.placement.pos.iter()).all(|v| v.is_finite())
                && joint.params.0.iter().all(|v| v.is_finite());
            if !finite {
                return Err(Error::model(format!(
                    "joint {} (`{}`): a geometric or dynamic parameter is NaN or infinite",
                    j + 1,
                    joint.name
                )));
            }
        }
        let n = joints.len();
        let mut descendants = vec![Vec::new(); n];
        for j in 0..n {
            let mut a = joints[j].parent;
            while let Some(i) = a {
                descendants[i].push(j);
                a = joints[i].parent;
            }
        }
        let chain = joints.iter().enumerate().all(|(j, joint)| joint.parent == j.checked_sub(1));
        Ok(Model {
            name: name.into(),
            gravity: Vector3::from(gravity),
            joints,
            descendants,
            chain,
        })
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    pub fn joint(&self, j: usize) -> &Joint {
        &self.joints[j]
    }
    /// Joints of the subtree below `i` (excluding `i`), in increasing order.
    pub fn descendants(&self, i: usize) -> &[usize] {
        &self.descendants[i]
    }
    /// True when every joint's antecedent is the joint before it (a serial chain).
    pub fn is_chain(&self) -> bool {
        self.chain
    }
    /// Number of standard parameters `Ns = 14 n`.
    pub fn n_std(&self) -> usize {
        N_STD * self.dof()
    }

    /// The standard parameter vector `chi_st` (paper eq. 2), joint-major.
    pub fn standard_parameters(&self) -> Vec<f64> {
        self.joints.iter().flat_map(|j| j.params.0).collect()
    }

    /// A copy with new standard parameters (length `14 n`).
    pub fn with_standard_parameters(&self, chi: &[f64]) -> Result<Model> {
        if chi.len() != self.n_std() {
            return Err(Error::model(format!(
                "expected {} standard parameters, got {}",
                self.n_std(),
                chi.len()
            )));
        }
        if let Some(i) = chi.iter().position(|v| !v.is_finite()) {
            return Err(Error::model(format!(
                "standard parameter {} is not finite",
                params::std_column_name(i)
            )));
        }
        let mut m = self.clone();
        for (j, joint) in m.joints.iter_mut().enumerate() {
            joint.params.0.copy_from_slice(&chi[N_STD * j..N_STD * (j + 1)]);
        }
        Ok(m)
    }

    /// Mutable access to one joint's parameters (builders and payload events).
    pub fn params_mut(&mut self, j: usize) -> &mut StandardParams {
        &mut self.joints[j].params
    }

    /// Names of the 14 n standard parameters (`XX1 .. OFFn`).
    pub fn standard_names(&self) -> Vec<String> {
        (0..self.n_std()).map(params::std_column_name).collect()
    }
}
