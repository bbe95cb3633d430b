//! The joint-space inertia matrix `M(q)` (paper eq. 1) by the composite rigid body
//! algorithm, with composite parameters kept in Khalil's 10-parameter form.

use super::{kinematics, rnea::inertia_tensor, Data};
use crate::model::{params::idx, JointType, Model};
use nalgebra::{Matrix3, Vector3};

#[inline(always)]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Fill `data.mass` with `M(q)` (rotor inertias `Ia` on the diagonal) and return it.
/// Allocates nothing.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d nalgebra::DMatrix<f64> {
    let n = model.dof();
    assert_eq!(q.len(), n);
    kinematics::placements(model, data, q);
    if !model.is_chain() {
        // Entries between joints of different branches stay zero.
        data.mass.fill(0.0);
    }
    for (j, joint) in model.joints().iter().enumerate() {
        let p = &joint.params.0;
        data.comp_j[j] = inertia_tensor(p);
        data.comp_ms[j] = Vector3::new(p[idx::MX], p[idx::MY], p[idx::MZ]);
        data.comp_m[j] = p[idx::M];
    }
    for j in (0..n).rev() {
        let joint = model.joint(j);
        // Column j: the wrench needed at origin j for a unit acceleration of joint j.
        let (mut f, mut m) = match joint.kind {
            JointType::Revolute => (
                Vector3::z().cross(&data.comp_ms[j]),
                data.comp_j[j].column(2).into_owned(),
            ),
            JointType::Prismatic => (
                Vector3::z() * data.comp_m[j],
                data.comp_ms[j].cross(&Vector3::z()),
            ),
        };
        let diag = match joint.kind {
            JointType::Revolute => m.z,
            JointType::Prismatic => f.z,
        };
        data.mass[(j, j)] = diag + joint.params.0[idx::IA];
        let mut child = j;
        while let Some(a) = model.joint(child).parent {
            let rf = data.rot[child] * f;
            m = data.rot[child] * m + data.pos[child].cross(&rf);
            f = rf;
            let v = match model.joint(a).kind {
                JointType::Revolute => m.z,
                JointType::Prismatic => f.z,
            };
            data.mass[(a, j)] = v;
            data.mass[(j, a)] = v;
            child = a;
        }
        // Fold the composite body of j into its antecedent (parallel-axis theorem with
        // first moments): J' = R J R' - ([P][RMS] + [RMS][P]) - M [P][P].
        if let Some(a) = joint.parent {
            let r = data.rot[j];
            let pj = data.pos[j];
            let ms = r * data.comp_ms[j];
            let mj = data.comp_m[j];
            let sp = skew(&pj);
            let sms = skew(&ms);
            let jr = r * data.comp_j[j] * r.transpose() - (sp * sms + sms * sp) - sp * sp * mj;
            data.comp_j[a] += jr;
            data.comp_ms[a] += ms + pj * mj;
            data.comp_m[a] += mj;
        }
    }
    &data.mass
}
