//! Frames as MJCF writes them: `pos` and one of `quat` (`w x y z`), `axisangle`, `euler`
//! (in `<compiler eulerseq>`), `xyaxes` and `zaxis`, each turned into a rotation the way
//! MuJoCo's compiler does (`ResolveOrientation` in its `user_objects.cc`).

use super::compiler::Compiler;
use super::values::{numbers, Source};
use crate::error::Result;
use crate::spatial::Placement;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// The frame of `pos` and the element's orientation (identity and origin when absent).
pub fn frame(src: &dyn Source, compiler: &Compiler) -> Result<Placement> {
    let pos = numbers::<3>(src, "pos")?.map_or(Vector3::zeros(), Vector3::from);
    Ok(Placement { rot: rotation(src, compiler)?.to_rotation_matrix().into_inner(), pos })
}

/// The element's orientation: at most one of the five forms, the identity when none.
pub fn rotation(src: &dyn Source, compiler: &Compiler) -> Result<UnitQuaternion<f64>> {
    let given: Vec<&str> = ["quat", "axisangle", "euler", "xyaxes", "zaxis"].into_iter().filter(|k| src.get(k).is_some()).collect();
    if given.len() > 1 {
        return Err(src.error(format!("{} all give the orientation: give one", given.join(", "))));
    }
    let angle = |a: f64| if compiler.degree { a / 180.0 * std::f64::consts::PI } else { a };
    if let Some([w, x, y, z]) = numbers::<4>(src, "quat")? {
        let q = Quaternion::new(w, x, y, z);
        if !(q.norm() > 1e-14) {
            return Err(src.error("quat has zero length".into()));
        }
        return Ok(UnitQuaternion::from_quaternion(q));
    }
    if let Some([x, y, z, a]) = numbers::<4>(src, "axisangle")? {
        let axis = Vector3::new(x, y, z);
        if !(axis.norm() >= 1e-14) {
            return Err(src.error("axisangle: the axis has zero length".into()));
        }
        return Ok(UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle(a)));
    }
    if let Some(e) = numbers::<3>(src, "euler")? {
        return Ok(euler(e.map(angle), &compiler.eulerseq));
    }
    if let Some(v) = numbers::<6>(src, "xyaxes")? {
        return xyaxes(src, v);
    }
    if let Some(z) = numbers::<3>(src, "zaxis")? {
        let z = Vector3::from(z);
        if !(z.norm() >= 1e-14) {
            return Err(src.error("zaxis has zero length".into()));
        }
        return Ok(z_to(&z.normalize()));
    }
    Ok(UnitQuaternion::identity())
}

/// Euler angles in `seq`: a lower-case axis turns about the moving frame (post-multiplied),
/// an upper-case one about the fixed frame (pre-multiplied).
fn euler(angles: [f64; 3], seq: &[u8; 3]) -> UnitQuaternion<f64> {
    let mut q = UnitQuaternion::identity();
    for (a, c) in angles.into_iter().zip(seq) {
        let axis = match c.to_ascii_lowercase() {
            b'x' => Vector3::x_axis(),
            b'y' => Vector3::y_axis(),
            _ => Vector3::z_axis(),
        };
        let r = UnitQuaternion::from_axis_angle(&axis, a);
        q = if c.is_ascii_lowercase() { q * r } else { r * q };
    }
    q
}

/// `xyaxes`: `x` normalised, `y` made orthogonal to it and normalised, `z = x × y`.
fn xyaxes(src: &dyn Source, v: [f64; 6]) -> Result<UnitQuaternion<f64>> {
    let x = Vector3::new(v[0], v[1], v[2]);
    if !(x.norm() >= 1e-14) {
        return Err(src.error("xyaxes: the x axis has zero length".into()));
    }
    let x = x.normalize();
    let y = Vector3::new(v[3], v[4], v[5]);
    let y = y - x * x.dot(&y);
    if !(y.norm() >= 1e-14) {
        return Err(src.error("xyaxes: the y axis is parallel to the x axis".into()));
    }
    let y = y.normalize();
    let m = Matrix3::from_columns(&[x, y, x.cross(&y)]);
    Ok(UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m)))
}

/// The minimal rotation taking `z` to the unit vector `v` (MuJoCo's `mjuu_z2quat`: about
/// `z × v`, about `x` when `v` is along `±z`).
pub fn z_to(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    let c = Vector3::z().cross(v);
    let s = c.norm();
    let axis = if s < 1e-10 { Vector3::x_axis() } else { nalgebra::Unit::new_unchecked(c / s) };
    UnitQuaternion::from_axis_angle(&axis, s.atan2(v.z))
}
