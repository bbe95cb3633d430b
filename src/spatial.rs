//! Rigid-body algebra in 3-vectors: placements of a frame in its parent, twists and wrenches
//! at a frame's origin, and the 10 inertial parameters of a body ([KD] ch. 9, with Khalil's
//! first-moment form of the inertia). The frame transports of the Newton-Euler recursions are
//! written once here, as Pinocchio's `SE3::act` / `actInv` are.

use nalgebra::{Matrix3, Vector3};

/// Frame `j` in its parent frame `a`: `x_a = rot x_j + pos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub rot: Matrix3<f64>,
    pub pos: Vector3<f64>,
}

/// A twist at a frame's origin, in its axes: angular velocity `ang`, linear velocity of the
/// origin `lin` (or a unit joint twist, or the angular and linear parts of an acceleration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

/// A wrench at a frame's origin, in its axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
}

/// The 10 inertial parameters of a body at a frame's origin, in its axes: the inertia tensor
/// about the origin `J`, the first moment `MS = M c` and the mass `M` ([GJJ] eq. 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    pub inertia: Matrix3<f64>,
    pub first_moment: Vector3<f64>,
    pub mass: f64,
}

impl Placement {
    pub fn identity() -> Placement {
        Placement { rot: Matrix3::identity(), pos: Vector3::zeros() }
    }

    /// `self * child`: the child's placement in this placement's parent.
    #[inline]
    pub fn compose(&self, child: &Placement) -> Placement {
        Placement { rot: self.rot * child.rot, pos: self.pos + self.rot * child.pos }
    }

    /// The inverse placement: the parent in the child's frame.
    pub fn inverse(&self) -> Placement {
        let rt = self.rot.transpose();
        Placement { rot: rt, pos: -(rt * self.pos) }
    }

    /// A wrench at the child's origin moved to the parent's: `(R f, R m + p x R f)`.
    #[inline(always)]
    pub fn act_wrench(&self, w: &Wrench) -> Wrench {
        let force = self.rot * w.force;
        if self.pos == Vector3::zeros() {
            // A common origin: the moment is only rotated (the same value as `p x f = 0`).
            return Wrench { force, moment: self.rot * w.moment };
        }
        Wrench { force, moment: self.rot * w.moment + self.pos.cross(&force) }
    }

    /// The `z` component of [`act_wrench`](Self::act_wrench)'s force (`force_z`) or moment,
    /// alone: the same operations as the full transform for that component.
    #[inline(always)]
    pub fn act_wrench_along_z(&self, w: &Wrench, force_z: bool) -> f64 {
        let r = &self.rot;
        let row = |i: usize, v: &Vector3<f64>| r[(i, 0)] * v.x + r[(i, 1)] * v.y + r[(i, 2)] * v.z;
        if force_z {
            return row(2, &w.force);
        }
        if self.pos.x == 0.0 && self.pos.y == 0.0 {
            return row(2, &w.moment);
        }
        let (fx, fy) = (row(0, &w.force), row(1, &w.force));
        row(2, &w.moment) + (self.pos.x * fy - self.pos.y * fx)
    }

    /// A twist at the parent's origin seen at the child's: `(R' u, R' (v + u x p))`.
    #[inline(always)]
    pub fn inv_act_twist(&self, t: &Twist) -> Twist {
        Twist { ang: self.rot.tr_mul(&t.ang), lin: self.rot.tr_mul(&(t.lin + t.ang.cross(&self.pos))) }
    }

    /// A body given in the child's frame, expressed in the parent's (parallel-axis theorem in
    /// first-moment form): `J' = R J R' + (2 p.ms + M |p|^2) I - (ms p' + p ms' + M p p')` with
    /// `ms = R MS`, `MS' = ms + M p`, `M' = M`.
    #[inline(always)]
    pub fn act_body(&self, b: &BodyInertia) -> BodyInertia {
        let r = &self.rot;
        let p = self.pos;
        let ms = r * b.first_moment;
        let rj = r * b.inertia;
        if p == Vector3::zeros() {
            // Frames with a common origin (a spherical wrist's): `R J R'` alone, the same
            // values (up to the sign of a zero) as the general formula with `p = 0`.
            return BodyInertia { inertia: rotate_symmetric(&rj, r), first_moment: ms, mass: b.mass };
        }
        let s = 2.0 * p.dot(&ms) + b.mass * p.norm_squared();
        let h = ms + p * (0.5 * b.mass);
        let mut inertia = Matrix3::zeros();
        // Symmetric: the upper triangle of R J R' - (h p' + p h') + s I, mirrored.
        for c in 0..3 {
            for rr in 0..=c {
                let mut v = rj[(rr, 0)] * r[(c, 0)] + rj[(rr, 1)] * r[(c, 1)] + rj[(rr, 2)] * r[(c, 2)] - (h[rr] * p[c] + p[rr] * h[c]);
                if rr == c {
                    v += s;
                }
                inertia[(rr, c)] = v;
                inertia[(c, rr)] = v;
            }
        }
        BodyInertia { inertia, first_moment: ms + p * b.mass, mass: b.mass }
    }
}

/// The symmetric `R J R'` from `rj = R J`: its upper triangle, mirrored.
#[inline(always)]
fn rotate_symmetric(rj: &Matrix3<f64>, r: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    for c in 0..3 {
        for rr in 0..=c {
            let v = rj[(rr, 0)] * r[(c, 0)] + rj[(rr, 1)] * r[(c, 1)] + rj[(rr, 2)] * r[(c, 2)];
            out[(rr, c)] = v;
            out[(c, rr)] = v;
        }
    }
    out
}

impl std::ops::AddAssign for Wrench {
    #[inline(always)]
    fn add_assign(&mut self, o: Wrench) {
        self.force += o.force;
        self.moment += o.moment;
    }
}

impl std::ops::AddAssign for BodyInertia {
    #[inline(always)]
    fn add_assign(&mut self, o: BodyInertia) {
        self.inertia += o.inertia;
        self.first_moment += o.first_moment;
        self.mass += o.mass;
    }
}

impl BodyInertia {
    pub fn zero() -> BodyInertia {
        BodyInertia { inertia: Matrix3::zeros(), first_moment: Vector3::zeros(), mass: 0.0 }
    }

    /// A body of mass `m` whose inertia about its centre of mass `c` is `i_c`, all in the
    /// frame's axes: `J = I_c + M (|c|^2 I - c c')`, `MS = M c`.
    pub fn from_centre_of_mass(mass: f64, c: Vector3<f64>, i_c: Matrix3<f64>) -> BodyInertia {
        let j = i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass;
        BodyInertia { inertia: j, first_moment: c * mass, mass }
    }

    /// Khalil's order `[XX XY XZ YY YZ ZZ MX MY MZ M]`, with `XY = J[0][1]` the entry of the
    /// tensor (minus the product of inertia).
    pub fn to_khalil(&self) -> [f64; 10] {
        let j = &self.inertia;
        let ms = &self.first_moment;
        [j[(0, 0)], j[(0, 1)], j[(0, 2)], j[(1, 1)], j[(1, 2)], j[(2, 2)], ms.x, ms.y, ms.z, self.mass]
    }

    /// From Khalil's order `[XX XY XZ YY YZ ZZ MX MY MZ M]`.
    pub fn from_khalil(p: &[f64]) -> BodyInertia {
        BodyInertia {
            inertia: Matrix3::new(p[0], p[1], p[2], p[1], p[3], p[4], p[2], p[4], p[5]),
            first_moment: Vector3::new(p[6], p[7], p[8]),
            mass: p[9],
        }
    }

    /// The 4x4 pseudo-inertia `[[tr(J)/2 I - J, MS], [MS', M]]` (Wensing, Kim and Slotine
    /// 2017): the body is realisable by a non-negative mass density exactly when it is
    /// positive semi-definite. Row-major.
    pub fn pseudo_inertia(&self) -> nalgebra::Matrix4<f64> {
        let j = &self.inertia;
        let half = 0.5 * j.trace();
        let sigma = Matrix3::identity() * half - j;
        let ms = &self.first_moment;
        let mut p = nalgebra::Matrix4::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
        p.fixed_view_mut::<3, 1>(0, 3).copy_from(ms);
        p.fixed_view_mut::<1, 3>(3, 0).copy_from(&ms.transpose());
        p[(3, 3)] = self.mass;
        p
    }

    /// The smallest eigenvalue of the pseudo-inertia: `>= 0` for a physically consistent body
    /// (then also `M >= 0` and the triangle inequalities of the principal moments about the
    /// centre of mass hold).
    pub fn consistency_margin(&self) -> f64 {
        self.pseudo_inertia().symmetric_eigenvalues().min()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placement() -> Placement {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        Placement { rot, pos: Vector3::new(0.2, -0.4, 0.9) }
    }

    #[test]
    fn wrench_and_twist_transports_keep_the_power() {
        // The power of a twist against a wrench does not depend on the frame.
        let x = placement();
        let t = Twist { ang: Vector3::new(0.1, 0.5, -0.3), lin: Vector3::new(1.0, -2.0, 0.4) };
        let w = Wrench { force: Vector3::new(-0.7, 0.2, 1.5), moment: Vector3::new(0.3, 0.8, -0.1) };
        let tc = x.inv_act_twist(&t);
        let wp = x.act_wrench(&w);
        let p_parent = t.ang.dot(&wp.moment) + t.lin.dot(&wp.force);
        let p_child = tc.ang.dot(&w.moment) + tc.lin.dot(&w.force);
        assert!((p_parent - p_child).abs() < 1e-14, "{p_parent} vs {p_child}");
    }

    #[test]
    fn a_body_moved_and_moved_back_is_unchanged() {
        let x = placement();
        let b = BodyInertia::from_centre_of_mass(2.5, Vector3::new(0.1, 0.02, -0.3), Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.2, 0.02, 0.0, 0.02, 0.1));
        let back = x.inverse().act_body(&x.act_body(&b));
        assert!((back.inertia - b.inertia).norm() < 1e-13 && (back.first_moment - b.first_moment).norm() < 1e-14);
        let c = x.compose(&x.inverse());
        assert!((c.rot - Matrix3::identity()).norm() < 1e-14 && c.pos.norm() < 1e-14);
    }

    #[test]
    fn pseudo_inertia_detects_impossible_bodies() {
        let good = BodyInertia::from_centre_of_mass(1.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.04)));
        assert!(good.consistency_margin() > 0.0);
        // Principal moments 0.01, 0.01, 0.05 break the triangle inequality (0.05 > 0.02).
        let bad = BodyInertia::from_centre_of_mass(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.05)));
        assert!(bad.consistency_margin() < 0.0);
        let negative = BodyInertia { mass: -1.0, ..good };
        assert!(negative.consistency_margin() < 0.0);
        assert_eq!(BodyInertia::from_khalil(&good.to_khalil()), good);
    }
}
