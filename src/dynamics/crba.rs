//! The joint-space inertia matrix `M(q)` ([GJJ] eq. 1) by the composite rigid body
//! algorithm ([KD] ch. 9), with composite bodies kept in Khalil's 10-parameter form.

use super::{kinematics, Data};
use crate::model::{params::idx, JointType, Model};
use crate::spatial::{BodyInertia, Wrench};
use nalgebra::Vector3;

/// Fill `data.mass` with `M(q)` (rotor inertias `Ia` on the diagonal) and return it.
/// Allocates nothing.
///
/// # Panics
/// When `q` is not of the model's joint count.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d nalgebra::DMatrix<f64> {
    assert_eq!(q.len(), model.dof());
    data.check(model);
    kinematics::placements(model, data, q);
    mass_matrix_at_placements(model, data);
    &data.mass
}

/// The torque on a joint of a wrench at its origin: the moment or force along its `z`.
#[inline(always)]
fn along_axis(kind: JointType, w: &Wrench) -> f64 {
    match kind {
        JointType::Revolute => w.moment.z,
        JointType::Prismatic => w.force.z,
    }
}

/// CRBA on the placements already in `data` (shared with forward dynamics).
pub(crate) fn mass_matrix_at_placements(model: &Model, data: &mut Data) {
    let n = model.dof();
    if !model.is_chain() {
        // Entries between joints of different branches stay zero.
        data.mass.fill(0.0);
    }
    for (j, joint) in model.joints().iter().enumerate() {
        data.composite[j] = BodyInertia::from_khalil(&joint.params.0[..10]);
    }
    let Data { placement, composite, mass, .. } = data;
    let mass = mass.as_mut_slice();
    let z = Vector3::z();
    // `composite[j]` gathers the body of j and its children's composite bodies, except that of
    // j + 1 when j is its antecedent (every joint of a chain, most of a tree listed depth
    // first): that one is carried to the next step in registers. Read back from memory just
    // after its scattered stores, it stalled the loop on store forwarding (a third of the
    // time). It is added last, as it was when it went through memory.
    let mut carried: Option<BodyInertia> = None;
    for j in (0..n).rev() {
        let joint = model.joint(j);
        let mut body = composite[j];
        if let Some(c) = carried.take() {
            body += c;
        }
        // Fold the composite body of j into its antecedent, first: the next joint's column
        // waits on it, this column's wrench only on `body`, so the two chains overlap.
        if let Some(a) = joint.parent {
            let x = &placement[j];
            let moved = match model.twist_rotation(j) {
                Some(twist) => x.act_body_mdh(twist, &body),
                None => x.act_body(&body),
            };
            if a + 1 == j {
                carried = Some(moved);
            } else {
                composite[a] += moved;
            }
        }
        // Column j: the wrench needed at origin j for a unit acceleration of joint j.
        let mut w = match joint.kind {
            JointType::Revolute => Wrench { force: z.cross(&body.first_moment), moment: body.inertia.column(2).into_owned() },
            JointType::Prismatic => Wrench { force: z * body.mass, moment: body.first_moment.cross(&z) },
        };
        mass[j * n + j] = along_axis(joint.kind, &w) + joint.params.0[idx::IA];
        let mut child = j;
        while let Some(a) = model.joint(child).parent {
            let x = &placement[child];
            let v = if model.joint(a).parent.is_some() {
                w = x.act_wrench(&w);
                along_axis(model.joint(a).kind, &w)
            } else {
                // The root of the branch: only the component along its axis is needed.
                x.act_wrench_along_z(&w, model.joint(a).kind == JointType::Prismatic)
            };
            mass[j * n + a] = v;
            mass[a * n + j] = v;
            child = a;
        }
    }
    // Coupled motors' rotor inertias: Iam c c'.
    for m in model.coupled_motors() {
        for (i, ci) in &m.coefficients {
            for (j, cj) in &m.coefficients {
                mass[i * n + j] += m.drive.ia * ci * cj;
            }
        }
    }
}
