//! A body's inertia as MuJoCo's compiler gives it: from its `<inertial>` (`pos`, an
//! orientation, `mass`, `diaginertia` or `fullinertia`), or from its primitive geoms (box,
//! sphere, capsule, cylinder, ellipsoid: solid, of `mass` or of `density` times the volume,
//! as `mjCGeom::SetInertia` and `mjCBody::InertiaFromGeom` in its `user_objects.cc`), then
//! bounded by `<compiler boundmass boundinertia balanceinertia>`.

use super::compiler::Compiler;
use super::defaults::WithClass;
use super::document::Element;
use super::orientation::{frame, z_to};
use super::values::{number, numbers, vector, Source};
use crate::error::Result;
use crate::spatial::{BodyInertia, Placement};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// MuJoCo's `mjEPS`: geoms of smaller mass count for nothing.
const EPS: f64 = 1e-14;

/// The body an `<inertial>` describes, in the body's frame, and its principal inertias when
/// the element gives them (`diaginertia`).
pub fn explicit(el: &Element, compiler: &Compiler) -> Result<(BodyInertia, Option<[f64; 3]>)> {
    let mass = numbers::<1>(el, "mass")?.ok_or_else(|| el.error("an <inertial> needs `mass`"))?[0];
    if numbers::<3>(el, "pos")?.is_none() {
        return Err(el.error("an <inertial> needs `pos`"));
    }
    let at = frame(el, compiler)?;
    let full = numbers::<6>(el, "fullinertia")?;
    let diag = numbers::<3>(el, "diaginertia")?;
    let i_c = match (full, diag) {
        (Some(_), Some(_)) => return Err(el.error("give one of diaginertia and fullinertia")),
        (Some(f), None) => {
            if at.rot != Matrix3::identity() {
                return Err(el.error("fullinertia is in the body's axes: it takes no orientation"));
            }
            Matrix3::new(f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2])
        }
        (None, Some(d)) => Matrix3::from_diagonal(&Vector3::from(d)),
        (None, None) => return Err(el.error("an <inertial> needs diaginertia or fullinertia")),
    };
    if mass < 0.0 || i_c.diagonal().iter().any(|v| *v < 0.0) {
        return Err(el.error("mass and inertia cannot be negative"));
    }
    Ok((at.act_body(&BodyInertia::from_centre_of_mass(mass, Vector3::zeros(), i_c)), diag))
}

/// Whether principal inertias break `A + B >= C` (MuJoCo's check) by more than `slack`.
pub(super) fn breaks_triangle(p: &[f64; 3], slack: f64) -> bool {
    (0..3).any(|k| p[(k + 1) % 3] + p[(k + 2) % 3] < p[k] - slack)
}

/// Whether an inertia about the centre of mass is clearly that of a rigid body, without its
/// eigenvalues: positive definite, and so is `tr(I)/2 - I` (the second moments of the mass,
/// whose eigenvalues are `(B + C - A) / 2`: the triangle inequality), each by its leading
/// minors with a margin. A body near the edge goes through the eigenvalues.
fn clearly_inside(i: &Matrix3<f64>) -> bool {
    let scale = i.trace();
    let sigma = Matrix3::identity() * (scale / 2.0) - i;
    let positive = |m: &Matrix3<f64>| {
        let tol = 1e-9 * scale;
        m[(0, 0)] > tol && m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)] > tol * tol && m.determinant() > tol * tol * tol
    };
    scale > 0.0 && positive(i) && positive(&sigma)
}

/// The mass and solid inertia of one geom, in the body's frame; `None` when it carries no
/// mass (zero `mass` or `density`, or a group outside `inertiagrouprange`).
pub fn geom(g: &WithClass, compiler: &Compiler) -> Result<Option<BodyInertia>> {
    let group = number(g, "group", 0.0)? as i64;
    if group < compiler.group_range.0 || group > compiler.group_range.1 {
        return Ok(None);
    }
    let kind = g.get("type").unwrap_or("sphere");
    let (explicit_mass, density) = (numbers::<1>(g, "mass")?.map(|[m]| m), number(g, "density", 1000.0)?);
    if explicit_mass == Some(0.0) || (explicit_mass.is_none() && density == 0.0) {
        return Ok(None);
    }
    if !matches!(kind, "sphere" | "capsule" | "cylinder" | "ellipsoid" | "box") {
        return Err(g.error(format!("the body's inertia would come from a `{}` geom, which idim does not compute (only box, sphere, capsule, cylinder and ellipsoid): give the body an <inertial>, or this geom mass=\"0\"", crate::io::printable(kind))));
    }
    if g.get("mesh").is_some() {
        return Err(g.error("a primitive geom fitted to a mesh: idim does not read meshes; give the body an <inertial>, or the geom its own size".into()));
    }
    if super::values::bool_attr(g, "shellinertia")? == Some(true) {
        return Err(g.error("shellinertia=\"true\" is not supported (solid geoms only): give the body an <inertial>".into()));
    }
    let (size, at) = shape(g, kind, compiler)?;
    let v = volume(kind, &size);
    let mass = match explicit_mass {
        Some(m) if v > EPS => m,
        Some(_) => return Ok(None),
        None => density * v,
    };
    if mass < 0.0 {
        return Err(g.error("mass and density cannot be negative".into()));
    }
    if mass <= EPS {
        return Ok(None);
    }
    let i_c = Matrix3::from_diagonal(&Vector3::from(diagonal(kind, &size, mass)));
    Ok(Some(at.act_body(&BodyInertia::from_centre_of_mass(mass, Vector3::zeros(), i_c))))
}

/// The geom's sizes and frame: `size`, `pos` and orientation, or `fromto` (a capsule or
/// cylinder between two points; a box or ellipsoid too, with its `z` half-size from them).
fn shape(g: &WithClass, kind: &str, compiler: &Compiler) -> Result<([f64; 3], Placement)> {
    let mut size = [0.0; 3];
    let given = vector(g, "size")?.unwrap_or_default();
    if given.len() > 3 {
        return Err(g.error(format!("size: {} numbers, at most 3", given.len())));
    }
    size[..given.len()].copy_from_slice(&given);
    let at = match numbers::<6>(g, "fromto")? {
        Some(ft) => {
            if numbers::<3>(g, "pos")?.is_some_and(|p| p != [0.0; 3]) {
                return Err(g.error("both pos and fromto are given".into()));
            }
            let (from, to) = (Vector3::new(ft[0], ft[1], ft[2]), Vector3::new(ft[3], ft[4], ft[5]));
            let d = from - to;
            size[1] = d.norm() / 2.0;
            if size[1] < EPS {
                return Err(g.error("fromto: the two points coincide".into()));
            }
            if matches!(kind, "ellipsoid" | "box") {
                size[2] = size[1];
                size[1] = size[0];
            }
            Placement { rot: z_to(&(d / d.norm())).to_rotation_matrix().into_inner(), pos: (from + to) / 2.0 }
        }
        None => frame(g, compiler)?,
    };
    let needed = match kind {
        "sphere" => 1,
        "capsule" | "cylinder" => 2,
        _ => 3,
    };
    if let Some(k) = (0..needed).find(|&k| !(size[k] > 0.0)) {
        return Err(g.error(format!("size {k} must be positive for a {kind}")));
    }
    Ok((size, at))
}

/// A solid's volume (`size` MuJoCo's: radius and half-length, half-sizes, semi-axes).
fn volume(kind: &str, s: &[f64; 3]) -> f64 {
    match kind {
        "sphere" => 4.0 * PI * s[0].powi(3) / 3.0,
        "capsule" => PI * (s[0] * s[0] * 2.0 * s[1] + 4.0 * s[0].powi(3) / 3.0),
        "cylinder" => PI * s[0] * s[0] * 2.0 * s[1],
        "ellipsoid" => 4.0 * PI * s[0] * s[1] * s[2] / 3.0,
        _ => 8.0 * s[0] * s[1] * s[2],
    }
}

/// A solid's principal inertias about its centre, in the geom's axes (a capsule: its
/// cylinder and two hemispheres, their mass shared by volume).
fn diagonal(kind: &str, s: &[f64; 3], m: f64) -> [f64; 3] {
    let sq = s.map(|v| v * v);
    match kind {
        "sphere" => [2.0 * m * sq[0] / 5.0; 3],
        "capsule" => {
            let (r, h) = (s[0], 2.0 * s[1]);
            let m_sphere = m * 4.0 * r / (4.0 * r + 3.0 * h);
            let m_cyl = m - m_sphere;
            let i_sphere = 2.0 * m_sphere * r * r / 5.0;
            let side = m_cyl * (3.0 * r * r + h * h) / 12.0 + i_sphere + m_sphere * h * (3.0 * r + 2.0 * h) / 8.0;
            [side, side, m_cyl * r * r / 2.0 + i_sphere]
        }
        "cylinder" => {
            let h = 2.0 * s[1];
            let side = m * (3.0 * sq[0] + h * h) / 12.0;
            [side, side, m * sq[0] / 2.0]
        }
        "ellipsoid" => [m * (sq[1] + sq[2]) / 5.0, m * (sq[0] + sq[2]) / 5.0, m * (sq[0] + sq[1]) / 5.0],
        _ => [m * (sq[1] + sq[2]) / 3.0, m * (sq[0] + sq[2]) / 3.0, m * (sq[0] + sq[1]) / 3.0],
    }
}

/// `<compiler boundmass boundinertia balanceinertia>` applied to a body (in its frame): the
/// mass raised to `boundmass`, each principal inertia about the centre of mass to
/// `boundinertia`; principal inertias that break `A + B >= C` replaced by their mean when
/// `balanceinertia`, refused otherwise.
/// `principal` are the body's principal inertias when known (they save the eigenvalues).
pub fn bounded(body: BodyInertia, principal: Option<[f64; 3]>, compiler: &Compiler, el: &Element) -> Result<BodyInertia> {
    let unbounded = compiler.bound_mass <= body.mass && compiler.bound_inertia == 0.0;
    if let Some(p) = principal.filter(|_| unbounded) {
        if !breaks_triangle(&p, 1e-12 * p.iter().fold(0.0f64, |m, v| m.max(v.abs()))) {
            return Ok(body);
        }
    }
    let (c, i_c) = body.at_centre_of_mass();
    if unbounded && clearly_inside(&i_c) {
        return Ok(body);
    }
    let eig = nalgebra::SymmetricEigen::new(i_c);
    let mut p = eig.eigenvalues;
    let mass = body.mass.max(compiler.bound_mass);
    let raised = p.iter().any(|v| *v < compiler.bound_inertia);
    p.iter_mut().for_each(|v| *v = v.max(compiler.bound_inertia));
    let tolerance = 1e-12 * p.amax();
    let broken = breaks_triangle(&[p[0], p[1], p[2]], tolerance);
    if broken && !compiler.balance_inertia {
        return Err(el.error(format!("the principal inertias {:?} break A + B >= C: no rigid body has them (MuJoCo refuses them too; <compiler balanceinertia=\"true\"> replaces them by their mean)", p.as_slice())));
    }
    if broken {
        p.fill(p.sum() / 3.0);
    }
    if !raised && !broken && mass == body.mass {
        return Ok(body);
    }
    let i_c = eig.eigenvectors * Matrix3::from_diagonal(&p) * eig.eigenvectors.transpose();
    Ok(BodyInertia::from_centre_of_mass(mass, c, i_c))
}
