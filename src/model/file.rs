//! The TOML model file format (documented in the README).

use super::urdf::{rotation_rpy, rpy_rotation};
use super::{params::STD_NAMES, Joint, JointType, Limits, Mdh, Model, StandardParams, Transmission};
use crate::error::{Error, Result};
use crate::spatial::Placement;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    name: String,
    #[serde(default = "default_gravity")]
    gravity: Vec<f64>,
    #[serde(default)]
    joint: Vec<JointFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    transmission: Option<TransmissionFile>,
}

/// `q_m = R q` with `R` from `ratio` (diagonal) and `coupling` (`[motor row, joint column,
/// value]`, 1-based), `q = R^-1 q_m + q_offset`, and the coupled motors' drive terms.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TransmissionFile {
    pub ratio: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coupling: Vec<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_offset: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motor: Vec<MotorFile>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct MotorFile {
    motor: usize,
    #[serde(default)]
    Iam: f64,
    #[serde(default)]
    Fvm: f64,
    #[serde(default)]
    Fcm: f64,
}

impl TransmissionFile {
    /// The transmission, `key` naming its table in errors; motor drive terms are applied to
    /// the model by [`apply_motors`](Self::apply_motors).
    pub fn resolve(&self, key: &str) -> Result<Transmission> {
        Transmission::new(&self.ratio, &self.coupling, self.q_offset.as_deref(), key)
    }
    /// `model` with this transmission and its coupled motors' drive terms.
    pub fn apply(&self, model: &Model, key: &str) -> Result<Model> {
        let m = model.with_transmission(Some(self.resolve(key)?))?;
        let mut chi = m.standard_parameters();
        for (i, mf) in self.motor.iter().enumerate() {
            let c = m.standard_index(&format!("Iam{}", mf.motor)).ok_or_else(|| {
                Error::setting(format!("{key}.motor[{i}]"), format!("motor {} does not turn with several joints (no coupling entry in its row)", mf.motor))
            })?;
            for (k, v) in [mf.Iam, mf.Fvm, mf.Fcm].into_iter().enumerate() {
                if !v.is_finite() {
                    return Err(Error::setting(format!("{key}.motor[{i}]"), "NaN or infinite drive term"));
                }
                chi[c + k] = v;
            }
        }
        m.with_standard_parameters(&chi)
    }
    fn of(t: &Transmission) -> TransmissionFile {
        let n = t.dof();
        let r = t.matrix();
        TransmissionFile {
            ratio: (0..n).map(|j| r[(j, j)]).collect(),
            coupling: (0..n).flat_map(|m| (0..n).filter(move |&j| j != m && r[(m, j)] != 0.0).map(move |j| [(m + 1) as f64, (j + 1) as f64, r[(m, j)]])).collect(),
            q_offset: t.q_offset().iter().any(|v| *v != 0.0).then(|| t.q_offset().to_vec()),
            motor: t.coupled().iter().map(|c| MotorFile { motor: c.motor + 1, Iam: c.drive.ia, Fvm: c.drive.fv, Fcm: c.drive.fc }).collect(),
        }
    }
}

fn default_gravity() -> Vec<f64> {
    vec![0.0, 0.0, -9.81]
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(rename = "type")]
    kind: JointType,
    /// Khalil MDH (any absent one is 0), or a general placement `xyz`, `rpy` (URDF's
    /// convention), not both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    alpha: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    d: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    theta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    r: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    xyz: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rpy: Option<[f64; 3]>,
    /// Antecedent: 0 = base, k = joint k (1-based). Default: the previous joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    parent: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    drive_gain: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    limits: Option<LimitsFile>,
    #[serde(default)]
    params: ParamsFile,
}

#[derive(Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    q_min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    q_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    qd_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    qdd_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tau_max: Option<f64>,
}

/// The 14 standard parameters; absent ones are 0.
#[derive(Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct ParamsFile {
    #[serde(default, skip_serializing_if = "is_zero")]
    XX: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    XY: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    XZ: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    YY: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    YZ: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    ZZ: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    MX: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    MY: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    MZ: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    M: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    Ia: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    Fv: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    Fc: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    OFF: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl ParamsFile {
    fn to_array(&self) -> [f64; 14] {
        [
            self.XX, self.XY, self.XZ, self.YY, self.YZ, self.ZZ, self.MX, self.MY, self.MZ,
            self.M, self.Ia, self.Fv, self.Fc, self.OFF,
        ]
    }
    fn from_array(p: &[f64; 14]) -> Self {
        ParamsFile {
            XX: p[0],
            XY: p[1],
            XZ: p[2],
            YY: p[3],
            YZ: p[4],
            ZZ: p[5],
            MX: p[6],
            MY: p[7],
            MZ: p[8],
            M: p[9],
            Ia: p[10],
            Fv: p[11],
            Fc: p[12],
            OFF: p[13],
        }
    }
}

/// Whether `path` names a URDF (by its `.urdf` extension, any case): how every reader and
/// writer of models tells the two formats apart.
pub fn is_urdf_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

/// Load a model file, TOML, URDF (by its `.urdf` extension) or MJCF (`.xml`, `.mjcf`); every
/// error names the file (and the line, where the format gives one).
pub fn load_model(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    if is_urdf_path(path) {
        return super::urdf::load_urdf(path);
    }
    if super::mjcf::is_mjcf_path(path) {
        return super::mjcf::load_mjcf(path);
    }
    let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
    model_from_toml_str(&text).map_err(|e| match e {
        Error::File { message, .. } => Error::File {
            path: path.to_path_buf(),
            message,
        },
        other => other.in_file(path),
    })
}

/// Parse a model from TOML text.
pub fn model_from_toml_str(text: &str) -> Result<Model> {
    let file: ModelFile = toml::from_str(text).map_err(|e| Error::File {
        path: "<model>".into(),
        message: e.to_string(),
    })?;
    if file.gravity.len() != 3 {
        return Err(Error::model(format!("field `gravity`: {} components, expected 3 (x, y, z in frame 0)", file.gravity.len())));
    }
    if !file.gravity.iter().all(|g| g.is_finite()) {
        return Err(Error::model("field `gravity`: NaN or infinite component"));
    }
    let joints = file.joint.iter().enumerate().map(|(j, jf)| joint_from_file(j, jf)).collect::<Result<Vec<_>>>()?;
    let model = Model::new(file.name, [file.gravity[0], file.gravity[1], file.gravity[2]], joints)?;
    match &file.transmission {
        Some(t) => t.apply(&model, "transmission"),
        None => Ok(model),
    }
}

/// Joint `j` (0-based) of a model file, every field checked.
fn joint_from_file(j: usize, jf: &JointFile) -> Result<Joint> {
    let label = jf.name.clone().unwrap_or_else(|| format!("joint{}", j + 1));
    let ctx = |field: &str| format!("joint {} (`{}`), field `{}`", j + 1, label, field);
    let mdh_given = jf.alpha.is_some() || jf.d.is_some() || jf.theta.is_some() || jf.r.is_some();
    if mdh_given && (jf.xyz.is_some() || jf.rpy.is_some()) {
        return Err(Error::model(format!("{}: give MDH (alpha, d, theta, r) or a placement (xyz, rpy), not both", ctx("xyz"))));
    }
    let mdh = Mdh { alpha: jf.alpha.unwrap_or(0.0), d: jf.d.unwrap_or(0.0), theta: jf.theta.unwrap_or(0.0), r: jf.r.unwrap_or(0.0) };
    for (field, v) in [("alpha", mdh.alpha), ("d", mdh.d), ("theta", mdh.theta), ("r", mdh.r)] {
        if !v.is_finite() {
            return Err(Error::model(format!("{}: NaN or infinite value", ctx(field))));
        }
    }
    let (xyz, rpy) = (jf.xyz.unwrap_or([0.0; 3]), jf.rpy.unwrap_or([0.0; 3]));
    if xyz.iter().chain(&rpy).any(|v| !v.is_finite()) {
        return Err(Error::model(format!("{}: NaN or infinite value", ctx("xyz/rpy"))));
    }
    let p = jf.params.to_array();
    if let Some(k) = p.iter().position(|v| !v.is_finite()) {
        return Err(Error::model(format!("{}: NaN or infinite value", ctx(&format!("params.{}", STD_NAMES[k])))));
    }
    let parent = match jf.parent {
        None => j.checked_sub(1),
        Some(0) => None,
        Some(k) if k >= 1 && (k as usize) <= j => Some(k as usize - 1),
        Some(k) => {
            return Err(Error::model(format!("{}: parent {} out of range (0 = base, or 1..{} for a joint listed before)", ctx("parent"), k, j)))
        }
    };
    let mut joint = Joint::from_mdh(label.clone(), jf.kind, mdh);
    if jf.xyz.is_some() || jf.rpy.is_some() {
        joint.mdh = None;
        joint.placement = Placement { rot: rpy_rotation(&rpy), pos: Vector3::from(xyz) };
    }
    joint.parent = parent;
    joint.params = StandardParams(p);
    if let Some(g) = jf.drive_gain {
        if !g.is_finite() || g == 0.0 {
            return Err(Error::model(format!("{}: must be finite and non-zero", ctx("drive_gain"))));
        }
        joint.drive_gain = Some(g);
    }
    if let Some(l) = &jf.limits {
        joint.limits = limits_from_file(l).map_err(|m| Error::model(format!("{}: {m}", ctx("limits"))))?;
    }
    Ok(joint)
}

/// Limits with absent ones unbounded; `q_min < q_max`, positive speed and acceleration bounds.
fn limits_from_file(l: &LimitsFile) -> std::result::Result<Limits, &'static str> {
    let d = Limits::default();
    let lim = Limits {
        q_min: l.q_min.unwrap_or(d.q_min),
        q_max: l.q_max.unwrap_or(d.q_max),
        qd_max: l.qd_max.unwrap_or(d.qd_max),
        qdd_max: l.qdd_max.unwrap_or(d.qdd_max),
        tau_max: l.tau_max.unwrap_or(d.tau_max),
    };
    if lim.q_min.is_nan() || lim.q_max.is_nan() || lim.q_min >= lim.q_max {
        return Err("need q_min < q_max");
    }
    if !(lim.qd_max > 0.0) || !(lim.qdd_max > 0.0) || !(lim.tau_max > 0.0) {
        return Err("qd_max, qdd_max and tau_max must be positive");
    }
    Ok(lim)
}

/// Write a model back to the TOML format (e.g. with identified parameters).
pub fn model_to_toml_string(model: &Model) -> Result<String> {
    let mut joints = Vec::new();
    for (j, joint) in model.joints().iter().enumerate() {
        let default_parent = j.checked_sub(1);
        let lim = joint.limits;
        let limits = (lim != Limits::default()).then(|| LimitsFile {
            q_min: lim.q_min.is_finite().then_some(lim.q_min),
            q_max: lim.q_max.is_finite().then_some(lim.q_max),
            qd_max: lim.qd_max.is_finite().then_some(lim.qd_max),
            qdd_max: lim.qdd_max.is_finite().then_some(lim.qdd_max),
            tau_max: lim.tau_max.is_finite().then_some(lim.tau_max),
        });
        let (mdh, xyz, rpy) = match joint.mdh {
            Some(m) => (Some(m), None, None),
            None => (None, Some(joint.placement.pos.into()), Some(rotation_rpy(&joint.placement.rot))),
        };
        joints.push(JointFile {
            name: Some(joint.name.clone()),
            kind: joint.kind,
            alpha: mdh.map(|m| m.alpha),
            d: mdh.map(|m| m.d),
            theta: mdh.map(|m| m.theta),
            r: mdh.map(|m| m.r),
            xyz,
            rpy,
            parent: (joint.parent != default_parent)
                .then(|| joint.parent.map_or(0, |p| p as i64 + 1)),
            drive_gain: joint.drive_gain,
            limits,
            params: ParamsFile::from_array(&joint.params.0),
        });
    }
    let file = ModelFile {
        name: model.name.clone(),
        gravity: model.gravity.iter().copied().collect(),
        joint: joints,
        transmission: model.transmission().map(TransmissionFile::of),
    };
    toml::to_string(&file).map_err(|e| Error::model(format!("cannot write TOML: {e}")))
}
