//! The joint-space inertia matrix `M(q)` (paper eq. 1) by the composite rigid body
//! algorithm, with composite parameters kept in Khalil's 10-parameter form.

use super::{kinematics, Data};
use crate::model::{params::idx, JointType, Model};
use nalgebra::Vector3;

/// Fill `data.mass` with `M(q)` (rotor inertias `Ia` on the diagonal) and return it.
/// Allocates nothing.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d nalgebra::DMatrix<f64> {
    assert_eq!(q.len(), model.dof());
    kinematics::placements(model, data, q);
    mass_matrix_at_placements(model, data);
    &data.mass
}

/// CRBA on the placements already in `data` (shared with forward dynamics).
pub(crate) fn mass_matrix_at_placements(model: &Model, data: &mut Data) {
    let n = model.dof();
    if !model.is_chain() {
        // Entries between joints of different branches stay zero.
        data.mass.fill(0.0);
    }
    for (j, joint) in model.joints().iter().enumerate() {
        let p = &joint.params.0;
        data.comp_j[j] = super::rnea::inertia_tensor(p);
        data.comp_ms[j] = Vector3::new(p[idx::MX], p[idx::MY], p[idx::MZ]);
        data.comp_m[j] = p[idx::M];
    }
    let z = Vector3::z();
    let mass = data.mass.as_mut_slice();
    for j in (0..n).rev() {
        let joint = model.joint(j);
        // Column j: the wrench needed at origin j for a unit acceleration of joint j.
        let (mut f, mut m) = match joint.kind {
            JointType::Revolute => (z.cross(&data.comp_ms[j]), data.comp_j[j].column(2).into_owned()),
            JointType::Prismatic => (z * data.comp_m[j], data.comp_ms[j].cross(&z)),
        };
        let diag = match joint.kind {
            JointType::Revolute => m.z,
            JointType::Prismatic => f.z,
        };
        mass[j * n + j] = diag + joint.params.0[idx::IA];
        let mut child = j;
        while let Some(a) = model.joint(child).parent {
            let rf = data.rot[child] * f;
            m = data.rot[child] * m + data.pos[child].cross(&rf);
            f = rf;
            let v = match model.joint(a).kind {
                JointType::Revolute => m.z,
                JointType::Prismatic => f.z,
            };
            mass[j * n + a] = v;
            mass[a * n + j] = v;
            child = a;
        }
        // Fold the composite body of j into its antecedent (parallel-axis theorem with first
        // moments): J' = R J R' + (2 P.ms + M |P|^2) I - (ms P' + P ms' + M P P'), ms = R MS.
        if let Some(a) = joint.parent {
            let r = &data.rot[j];
            let pj = data.pos[j];
            let ms = r * data.comp_ms[j];
            let mj = data.comp_m[j];
            let rj = r * data.comp_j[j];
            let s = 2.0 * pj.dot(&ms) + mj * pj.norm_squared();
            let h = ms + pj * (0.5 * mj);
            // Symmetric: compute the upper triangle of R J R' - (h P' + P h') + s I once.
            let comp = &mut data.comp_j[a];
            for c in 0..3 {
                for rr in 0..=c {
                    let mut v = rj[(rr, 0)] * r[(c, 0)] + rj[(rr, 1)] * r[(c, 1)] + rj[(rr, 2)] * r[(c, 2)]
                        - (h[rr] * pj[c] + pj[rr] * h[c]);
                    if rr == c {
                        v += s;
                        comp[(c, c)] += v;
                    } else {
                        comp[(rr, c)] += v;
                        comp[(c, rr)] += v;
                    }
                }
            }
            data.comp_ms[a] += ms + pj * mj;
            data.comp_m[a] += mj;
        }
    }
}
