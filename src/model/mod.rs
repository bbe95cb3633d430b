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
pub mod mjcf;
pub mod params;
mod source;
mod transmission;
pub mod urdf;

pub use examples::example_model;
pub use file::{is_urdf_path, load_model, model_from_toml_str, model_to_toml_string, MotorFile, TransmissionFile};
pub use params::{StandardParams, N_INERTIAL, N_STD, STD_NAMES};
pub use source::ModelSource;
pub use transmission::{CoupledMotor, MotorDrive, Transmission, MOTOR_NAMES};

use crate::error::{Error, Result};
use crate::spatial::{Placement, TwistRotation};
use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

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
    /// Torque (force) limit, e.g. a URDF `effort`.
    pub tau_max: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            q_min: f64::NEG_INFINITY,
            q_max: f64::INFINITY,
            qd_max: f64::INFINITY,
            qdd_max: f64::INFINITY,
            tau_max: f64::INFINITY,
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
    /// Where the joint came from in a URDF file.
    pub urdf: Option<UrdfJoint>,
    /// Where the joint came from in an MJCF file.
    pub mjcf: Option<mjcf::MjcfJoint>,
}

/// A joint read from a URDF file: its child link, and the rotation from this joint's frame
/// (whose `z` is the URDF axis) to the URDF child link's frame. The standard parameters are
/// expressed in the joint's frame; a body in link axes is `Placement { rot, 0 }` applied to it.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    pub link: String,
    pub axis_rotation: Matrix3<f64>,
    /// Links attached to this joint's child by fixed joints, whose inertia is merged here.
    pub merged_links: Vec<String>,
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
            urdf: None,
            mjcf: None,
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

/// The largest model accepted (its tree's bookkeeping grows as `n^2`; the base parameters
/// refuse above about 180 joints by their own estimate).
pub const MAX_JOINTS: usize = 1000;

/// An immutable robot model: a tree of joints in topological order (`a(j) < j`).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    /// Gravity acceleration in frame 0 (e.g. `(0, 0, -9.81)` with `z0` up).
    pub gravity: Vector3<f64>,
    joints: Vec<Joint>,
    /// For every joint `i`, the joints of its subtree after `i`, in order.
    descendants: Vec<Vec<usize>>,
    /// For every joint whose fixed rotation has the MDH form `Rx(alpha) Rz(theta)`, its
    /// `Rx(alpha)` (the CRBA turns bodies through such frames by plane rotations).
    twists: Vec<Option<TwistRotation>>,
    chain: bool,
    transmission: Option<Transmission>,
    /// The URDF text the model was read from (for writing identified values back into it).
    urdf: Option<Arc<str>>,
    /// The MJCF file the model was read from, and where its values are written.
    mjcf: Option<Arc<mjcf::MjcfSource>>,
}

impl Model {
    /// Build a model, checking that it is a well-formed tree with finite values.
    pub fn new(name: impl Into<String>, gravity: [f64; 3], joints: Vec<Joint>) -> Result<Model> {
        if joints.is_empty() {
            return Err(Error::model("the model has zero joints; at least one is needed"));
        }
        if joints.len() > MAX_JOINTS {
            return Err(Error::model(format!("{} joints: idim supports models of up to {MAX_JOINTS} joints", joints.len())));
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
        let twists = joints.iter().map(|j| TwistRotation::of(&j.placement.rot)).collect();
        Ok(Model {
            name: name.into(),
            gravity: Vector3::from(gravity),
            joints,
            descendants,
            twists,
            chain,
            transmission: None,
            urdf: None,
            mjcf: None,
        })
    }

    /// The transmission between motors and joints, if any.
    pub fn transmission(&self) -> Option<&Transmission> {
        self.transmission.as_ref()
    }

    /// A copy with this transmission (its joint count must match).
    pub fn with_transmission(&self, t: Option<Transmission>) -> Result<Model> {
        if let Some(t) = &t {
            if t.dof() != self.dof() {
                return Err(Error::setting("transmission", format!("{} joints in the transmission, the model has {}", t.dof(), self.dof())));
            }
        }
        let mut m = self.clone();
        m.transmission = t;
        Ok(m)
    }

    /// A copy with these joint limits (one per joint).
    pub fn with_limits(&self, limits: &[Limits]) -> Result<Model> {
        if limits.len() != self.dof() {
            return Err(Error::setting("limits", format!("{} joints' limits, the model has {}", limits.len(), self.dof())));
        }
        let mut m = self.clone();
        m.joints.iter_mut().zip(limits).for_each(|(j, l)| j.limits = *l);
        Ok(m)
    }

    /// The URDF text this model was read from.
    pub fn urdf_source(&self) -> Option<&str> {
        self.urdf.as_deref()
    }
    pub(crate) fn set_urdf_source(&mut self, text: &str) {
        self.urdf = Some(Arc::from(text));
    }

    /// The MJCF file this model was read from.
    pub fn mjcf_source(&self) -> Option<&mjcf::MjcfSource> {
        self.mjcf.as_deref()
    }
    pub(crate) fn set_mjcf_source(&mut self, source: mjcf::MjcfSource) {
        self.mjcf = Some(Arc::new(source));
    }

    /// Coupled motors (each adds `Iam, Fvm, Fcm` after the joints' standard parameters).
    pub fn coupled_motors(&self) -> &[CoupledMotor] {
        self.transmission.as_ref().map_or(&[], |t| t.coupled())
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
    /// The `Rx(alpha)` of joint `j`'s fixed rotation when it has the MDH form
    /// `Rx(alpha) Rz(theta)`.
    pub fn twist_rotation(&self, j: usize) -> Option<&TwistRotation> {
        self.twists[j].as_ref()
    }
    /// True when every joint's antecedent is the joint before it (a serial chain).
    pub fn is_chain(&self) -> bool {
        self.chain
    }
    /// Number of standard parameters `Ns = 14 n + 3 m` (`m` coupled motors).
    pub fn n_std(&self) -> usize {
        N_STD * self.dof() + 3 * self.coupled_motors().len()
    }

    /// The standard parameter vector `chi_st` (paper eq. 2), joint-major, then each coupled
    /// motor's `Iam, Fvm, Fcm`.
    pub fn standard_parameters(&self) -> Vec<f64> {
        let mut chi: Vec<f64> = self.joints.iter().flat_map(|j| j.params.0).collect();
        for c in self.coupled_motors() {
            chi.extend([c.drive.ia, c.drive.fv, c.drive.fc]);
        }
        chi
    }

    /// A copy with new standard parameters (length [`n_std`](Self::n_std)).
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
                self.standard_name(i)
            )));
        }
        let mut m = self.clone();
        for (j, joint) in m.joints.iter_mut().enumerate() {
            joint.params.0.copy_from_slice(&chi[N_STD * j..N_STD * (j + 1)]);
        }
        let base = N_STD * self.dof();
        if let Some(t) = &mut m.transmission {
            for (k, c) in t.coupled_mut().iter_mut().enumerate() {
                let v = &chi[base + 3 * k..base + 3 * k + 3];
                c.drive = MotorDrive { ia: v[0], fv: v[1], fc: v[2] };
            }
        }
        Ok(m)
    }

    /// Name of standard parameter `c`: `XX1 .. OFFn`, then `Iam6, Fvm6, Fcm6` for motor 6.
    pub fn standard_name(&self, c: usize) -> String {
        let base = N_STD * self.dof();
        if c < base {
            return params::std_column_name(c);
        }
        let (k, kind) = ((c - base) / 3, (c - base) % 3);
        format!("{}{}", MOTOR_NAMES[kind], self.coupled_motors()[k].motor + 1)
    }

    /// Mutable access to one joint's parameters (builders and payload events).
    pub fn params_mut(&mut self, j: usize) -> &mut StandardParams {
        &mut self.joints[j].params
    }

    /// Names of the standard parameters (`XX1 .. OFFn`, then the coupled motors').
    pub fn standard_names(&self) -> Vec<String> {
        (0..self.n_std()).map(|c| self.standard_name(c)).collect()
    }

    /// The index of a standard parameter by name (`ZZ2`, `Iam6`).
    pub fn standard_index(&self, name: &str) -> Option<usize> {
        (0..self.n_std()).find(|&c| self.standard_name(c) == name)
    }
}
