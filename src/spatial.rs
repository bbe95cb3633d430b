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
        let rj = r * b.inertia;
        let turned = BodyInertia { inertia: rotate_symmetric(&rj, r), first_moment: r * b.first_moment, mass: b.mass };
        turned.shifted_by(&self.pos)
    }

    /// [`act_body`](Self::act_body) for a placement whose rotation is `Rx(alpha) Rz(phi)`
    /// (the MDH form, `twist` its `Rx(alpha)`): the tensor turned in the `xy` plane, then in
    /// the `yz` plane, about half the products of the full `R J R'`.
    #[inline(always)]
    pub fn act_body_mdh(&self, twist: &TwistRotation, b: &BodyInertia) -> BodyInertia {
        // Row 0 of Rx(alpha) Rz(phi) is (cos phi, -sin phi, 0).
        let (c, s) = (self.rot[(0, 0)], -self.rot[(0, 1)]);
        b.turned_about_z(c, s).turned_about_x(twist).shifted_by(&self.pos)
    }
}

/// The fixed rotation `Rx(alpha)` of a joint frame of MDH form `Rx(alpha) Rz(phi)` ([KD]
/// ch. 3): the cosine and sine of the twist angle `alpha`, their squares and product.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistRotation {
    pub cos: f64,
    pub sin: f64,
    pub cos_sq: f64,
    pub sin_sq: f64,
    pub cos_sin: f64,
}

impl TwistRotation {
    /// The `Rx(alpha)` of `rot` when it is a rotation `Rx(alpha) Rz(theta)`: its `(0, 2)`
    /// entry exactly zero (MDH frames, URDF origins turned about `x` only). `None` for any
    /// other rotation, and for a matrix that is not a rotation to 1e-12.
    pub fn of(rot: &Matrix3<f64>) -> Option<TwistRotation> {
        let orthonormal = (rot.transpose() * rot - Matrix3::identity()).abs().max() <= 1e-12 && rot.determinant() > 0.0;
        if rot[(0, 2)] != 0.0 || !orthonormal {
            return None;
        }
        // Column 2 of Rx(alpha) Rz(theta) is (0, -sin alpha, cos alpha).
        let (cos, sin) = (rot[(2, 2)], -rot[(1, 2)]);
        Some(TwistRotation { cos, sin, cos_sq: cos * cos, sin_sq: sin * sin, cos_sin: cos * sin })
    }
}

/// The symmetric 2x2 block `[[a, h], [h, b]]` turned by an angle of cosine `c` and sine
/// `s`, given `c^2, s^2, c s`: `R [[a, h], [h, b]] R'` as `(a', h', b')`. Written as sums of
/// products of the block's entries (not through the double angle): the composite bodies of
/// the CRBA pass through one such turn per joint in sequence, so the latency counts.
#[inline(always)]
fn turn_plane(a: f64, h: f64, b: f64, cc: f64, ss: f64, cs: f64) -> (f64, f64, f64) {
    let cs2h = (cs + cs) * h;
    ((cc * a + ss * b) - cs2h, cs * (a - b) + (cc - ss) * h, (ss * a + cc * b) + cs2h)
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
    /// This body turned by `Rz(phi)`, given `cos phi`, `sin phi`: `Rz J Rz'`, `Rz MS`.
    #[inline(always)]
    pub fn turned_about_z(&self, c: f64, s: f64) -> BodyInertia {
        let j = &self.inertia;
        let (xx, xy, yy) = turn_plane(j[(0, 0)], j[(0, 1)], j[(1, 1)], c * c, s * s, c * s);
        let (xz, yz) = (c * j[(0, 2)] - s * j[(1, 2)], s * j[(0, 2)] + c * j[(1, 2)]);
        let ms = &self.first_moment;
        BodyInertia {
            inertia: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, j[(2, 2)]),
            first_moment: Vector3::new(c * ms.x - s * ms.y, s * ms.x + c * ms.y, ms.z),
            mass: self.mass,
        }
    }

    /// This body turned by `Rx(alpha)`: `Rx J Rx'`, `Rx MS`.
    #[inline(always)]
    pub fn turned_about_x(&self, t: &TwistRotation) -> BodyInertia {
        let j = &self.inertia;
        let (c, s) = (t.cos, t.sin);
        let (yy, yz, zz) = turn_plane(j[(1, 1)], j[(1, 2)], j[(2, 2)], t.cos_sq, t.sin_sq, t.cos_sin);
        let (xy, xz) = (c * j[(0, 1)] - s * j[(0, 2)], s * j[(0, 1)] + c * j[(0, 2)]);
        let ms = &self.first_moment;
        BodyInertia {
            inertia: Matrix3::new(j[(0, 0)], xy, xz, xy, yy, yz, xz, yz, zz),
            first_moment: Vector3::new(ms.x, c * ms.y - s * ms.z, s * ms.y + c * ms.z),
            mass: self.mass,
        }
    }

    /// This body, given about an origin at `p` (in the same axes), about the origin instead
    /// (the parallel-axis theorem in first-moment form):
    /// `J' = J + M (|p|^2 I - p p') + 2 (p.MS) I - (MS p' + p MS')`, `MS' = MS + M p`.
    /// The mass term is summed first: it does not wait for `J` or `MS`, which in the CRBA
    /// arrive one joint after another.
    #[inline(always)]
    pub fn shifted_by(&self, p: &Vector3<f64>) -> BodyInertia {
        if *p == Vector3::zeros() {
            // Frames with a common origin (a spherical wrist's): the formula with `p = 0`.
            return *self;
        }
        let (ms, m) = (self.first_moment, self.mass);
        let mut inertia = self.inertia;
        for c in 0..3 {
            for r in 0..=c {
                let v = if r == c {
                    // 2 (p.MS - p_r MS_r) = 2 (p_a MS_a + p_b MS_b) over the other two axes.
                    let (a, b) = ((r + 1) % 3, (r + 2) % 3);
                    let mass_term = m * (p[a] * p[a] + p[b] * p[b]);
                    (self.inertia[(r, r)] + mass_term) + 2.0 * (p[a] * ms[a] + p[b] * ms[b])
                } else {
                    (self.inertia[(r, c)] - m * (p[r] * p[c])) - (ms[r] * p[c] + p[r] * ms[c])
                };
                inertia[(r, c)] = v;
                inertia[(c, r)] = v;
            }
        }
        BodyInertia { inertia, first_moment: ms + p * m, mass: m }
    }

    pub fn zero() -> BodyInertia {
        BodyInertia { inertia: Matrix3::zeros(), first_moment: Vector3::zeros(), mass: 0.0 }
    }

    /// A body of mass `m` whose inertia about its centre of mass `c` is `i_c`, all in the
    /// frame's axes: `J = I_c + M (|c|^2 I - c c')`, `MS = M c`.
    pub fn from_centre_of_mass(mass: f64, c: Vector3<f64>, i_c: Matrix3<f64>) -> BodyInertia {
        let j = i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass;
        BodyInertia { inertia: j, first_moment: c * mass, mass }
    }

    /// The inverse of [`from_centre_of_mass`](Self::from_centre_of_mass): the centre of mass
    /// (the frame's origin for a massless body) and the inertia about it, in the frame's axes.
    pub fn at_centre_of_mass(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let c = if self.mass != 0.0 { self.first_moment / self.mass } else { Vector3::zeros() };
        (c, self.inertia - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass)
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
    use nalgebra::Rotation3;
    use std::f64::consts::FRAC_PI_2;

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

    /// A body of centre `c`, central inertia `I_c`, seen through `x`: by the parallel-axis
    /// theorem from its centre, `R I_c R' + M (|c'|^2 I - c' c'')` with `c' = R c + p`.
    fn moved_from_centre(x: &Placement, mass: f64, c: Vector3<f64>, i_c: Matrix3<f64>) -> BodyInertia {
        BodyInertia::from_centre_of_mass(mass, x.rot * c + x.pos, x.rot * i_c * x.rot.transpose())
    }

    fn assert_close(a: &BodyInertia, b: &BodyInertia, what: &str) {
        let scale = b.inertia.abs().max().max(b.first_moment.abs().max());
        assert!((a.inertia - b.inertia).abs().max() <= 1e-14 * scale, "{what}: {} vs {}", a.inertia, b.inertia);
        assert!((a.first_moment - b.first_moment).abs().max() <= 1e-14 * scale, "{what}: first moment");
        assert_eq!(a.mass, b.mass);
    }

    #[test]
    fn bodies_move_as_the_parallel_axis_theorem_from_their_centre_says() {
        let (mass, c) = (2.5, Vector3::new(0.1, 0.02, -0.3));
        let i_c = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.02, -0.02, 0.02, 0.1);
        let body = BodyInertia::from_centre_of_mass(mass, c, i_c);
        let general = placement();
        assert_close(&general.act_body(&body), &moved_from_centre(&general, mass, c, i_c), "general");
        assert!(TwistRotation::of(&general.rot).is_none());
        // MDH frames Rx(alpha) Rz(theta + q), with and without an offset, alpha 0 included.
        for (alpha, phi, pos) in [(0.7, -2.1, Vector3::new(0.3, -0.1, 0.2)), (-FRAC_PI_2, 0.4, Vector3::zeros()), (0.0, 1.3, Vector3::new(0.0, 0.0, 0.32)), (3.0, 0.0, Vector3::new(-0.2, 0.0, 0.0))] {
            let rot = (Rotation3::from_axis_angle(&Vector3::x_axis(), alpha) * Rotation3::from_axis_angle(&Vector3::z_axis(), phi)).into_inner();
            let mut rot = rot;
            rot[(0, 2)] = 0.0; // exact, as an MDH placement builds it
            let x = Placement { rot, pos };
            let twist = TwistRotation::of(&x.rot).expect("an Rx Rz rotation");
            assert!((twist.cos - alpha.cos()).abs() < 1e-15 && (twist.sin - alpha.sin()).abs() < 1e-15);
            let want = moved_from_centre(&x, mass, c, i_c);
            assert_close(&x.act_body_mdh(&twist, &body), &want, "mdh");
            assert_close(&x.act_body(&body), &want, "general formula on an mdh frame");
        }
        // A matrix with a zero (0, 2) entry that is not a rotation takes the general path.
        assert!(TwistRotation::of(&(Matrix3::identity() * 1.1)).is_none());
        assert!(TwistRotation::of(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))).is_none());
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
