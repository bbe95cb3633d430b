//! URDF models in and out, parsed by urdf-rs (the maintained URDF reader of the openrr
//! project).
//!
//! In: revolute, continuous (as revolute) and prismatic joints with any `origin` and any
//! `axis`; fixed joints merge their child link's inertia into the parent body; a tree is a
//! tree. Movable joints are numbered in the order they appear in the file. Each movable
//! joint's frame is its child link's frame rotated so that `z` is the axis (the minimal
//! rotation taking `z` to the axis, the identity for `z`-axis joints), and each body's
//! `<inertial>` (mass, origin, rotated inertia) becomes its 10 standard parameters in that
//! frame ([`UrdfJoint::axis_rotation`] maps them back to link axes). `<dynamics damping
//! friction>` become `Fv`, `Fc`; `<limit>` the joint limits. Mimic, floating, planar and
//! spherical joints and closed loops are refused with an error naming the joint.
//!
//! Out: the input URDF with each moved body's `<inertial>` and each joint's `<dynamics>`
//! replaced. What URDF has no element for (rotor inertia `Ia`, offset `OFF`, the
//! transmission and its coupled motors' drive terms) is written in `<idim_drive>`,
//! `<idim_motor>` and `<idim_transmission>` elements, which other URDF readers ignore and
//! idim reads back.

use super::{Joint, JointType, Limits, Model, MotorDrive, StandardParams, Transmission, UrdfJoint};
use crate::error::{Error, Result};
use crate::model::params::idx;
use crate::spatial::{BodyInertia, Placement};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Load a URDF file; errors name the file.
pub fn load_urdf(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
    model_from_urdf_str(&text).map_err(|e| match e {
        Error::File { message, .. } => Error::File { path: path.to_path_buf(), message },
        other => other.in_file(path),
    })
}

/// The rotation of URDF `rpy` (fixed axes: `Rz(yaw) Ry(pitch) Rx(roll)`).
pub fn rpy_rotation(rpy: &[f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

/// `rpy` of a rotation (the inverse of [`rpy_rotation`]).
pub fn rotation_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(*r).euler_angles();
    [roll, pitch, yaw]
}

fn pose(p: &urdf_rs::Pose) -> Placement {
    Placement { rot: rpy_rotation(&p.rpy), pos: Vector3::from(*p.xyz) }
}

/// The minimal rotation taking `z` to the unit axis `a` (about `z x a`; half a turn about `x`
/// for `-z`).
pub(crate) fn axis_rotation(a: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    let c = z.dot(a);
    if c > 1.0 - 1e-15 {
        return Matrix3::identity();
    }
    if c < -1.0 + 1e-15 {
        return Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI).into_inner();
    }
    let k = Unit::new_normalize(z.cross(a));
    Rotation3::from_axis_angle(&k, c.clamp(-1.0, 1.0).acos()).into_inner()
}

/// The tree of a URDF: links by name, the joint each link hangs from.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    link: HashMap<&'a str, usize>,
    /// For each link, the joint whose child it is.
    parent_joint: Vec<Option<usize>>,
    /// For each URDF joint, its index among the movable joints.
    movable: Vec<Option<usize>>,
    /// The links from the root, each after its parent (breadth first).
    order: Vec<usize>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Tree<'a>> {
        let mut link = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link.insert(l.name.as_str(), i).is_some() {
                return Err(Error::model(format!("the URDF names link `{}` twice", l.name)));
            }
        }
        let mut names = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut movable: Vec<Option<usize>> = vec![None; robot.joints.len()];
        let mut n = 0;
        for (k, j) in robot.joints.iter().enumerate() {
            if names.insert(j.name.as_str(), k).is_some() {
                return Err(Error::model(format!("the URDF names joint `{}` twice", j.name)));
            }
            let find = |name: &str, role: &str| link.get(name).copied().ok_or_else(|| Error::model(format!("joint `{}`: its {role} link `{name}` is not in the URDF", j.name)));
            let parent = find(&j.parent.link, "parent")?;
            let child = find(&j.child.link, "child")?;
            if parent == child {
                return Err(Error::model(format!("joint `{}`: its parent and child are the same link `{}`: a joint joins two links", j.name, j.child.link)));
            }
            if let Some(other) = parent_joint[child] {
                return Err(Error::model(format!(
                    "joint `{}`: link `{}` is already the child of joint `{}`; closed loops are not supported",
                    j.name, j.child.link, robot.joints[other].name.as_str()
                )));
            }
            parent_joint[child] = Some(k);
            match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous | urdf_rs::JointType::Prismatic => {
                    movable[k] = Some(n);
                    n += 1;
                }
                urdf_rs::JointType::Fixed => {}
                ref other => return Err(Error::model(format!("joint `{}`: {other:?} joints are not supported (revolute, continuous, prismatic and fixed are)", j.name))),
            }
            if j.mimic.is_some() {
                return Err(Error::model(format!("joint `{}`: mimic joints are not supported", j.name)));
            }
        }
        let roots: Vec<&str> = (0..robot.links.len()).filter(|&l| parent_joint[l].is_none()).map(|l| robot.links[l].name.as_str()).collect();
        if roots.len() != 1 {
            return Err(Error::model(format!("the URDF has {} root links ({}): a robot is one tree", roots.len(), roots.join(", "))));
        }
        if n == 0 {
            return Err(Error::model("the URDF has no revolute, continuous or prismatic joint"));
        }
        let order = from_root(robot, &link, &parent_joint)?;
        Ok(Tree { robot, link, parent_joint, movable, order })
    }

    /// For every link, the movable joint its body belongs to (`None`: the base) and the link's
    /// frame in that joint's frame, each from its parent's in one pass from the root (a chain
    /// of fixed links costs its length, not its square). `axes[k]` is the axis rotation of
    /// movable joint `k`.
    fn owners(&self, axes: &[Matrix3<f64>]) -> Vec<(Option<usize>, Placement)> {
        let mut out = vec![(None, Placement::identity()); self.parent_joint.len()];
        for &l in &self.order {
            let Some(k) = self.parent_joint[l] else { continue };
            let j = &self.robot.joints[k];
            out[l] = match self.movable[k] {
                Some(m) => (Some(m), Placement { rot: axes[m].transpose(), pos: Vector3::zeros() }),
                None => {
                    let (owner, x) = &out[self.link[j.parent.link.as_str()]];
                    (*owner, x.compose(&pose(&j.origin)))
                }
            };
        }
        out
    }
}

/// The links in breadth-first order from the one root; links it does not reach (joined in a
/// cycle apart from the tree) are refused by name.
fn from_root(robot: &urdf_rs::Robot, link: &HashMap<&str, usize>, parent_joint: &[Option<usize>]) -> Result<Vec<usize>> {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); parent_joint.len()];
    for (l, k) in parent_joint.iter().enumerate() {
        if let Some(k) = k {
            children[link[robot.joints[*k].parent.link.as_str()]].push(l);
        }
    }
    let mut order: Vec<usize> = (0..parent_joint.len()).filter(|&l| parent_joint[l].is_none()).collect();
    let mut next = 0;
    while next < order.len() {
        order.extend_from_slice(&children[order[next]]);
        next += 1;
    }
    if order.len() < parent_joint.len() {
        let mut reached = vec![false; parent_joint.len()];
        order.iter().for_each(|&l| reached[l] = true);
        let lost: Vec<&str> = (0..parent_joint.len()).filter(|&l| !reached[l]).map(|l| robot.links[l].name.as_str()).take(10).collect();
        return Err(Error::model(format!("links {} are joined in a cycle apart from the tree of the root link `{}`: a robot is one tree", lost.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", "), robot.links[order[0]].name)));
    }
    Ok(order)
}

/// The deepest nesting of elements a URDF may have: a robot's is 5 or 6 (`robot`, `link`,
/// `visual`, `geometry`, `mesh`), vendors' extensions a few more.
pub const MAX_URDF_DEPTH: usize = 100;

/// Refuse text whose elements nest deeper than [`MAX_URDF_DEPTH`] before urdf-rs reads it:
/// its reader recurses per level (20 000 levels overflow the stack and abort) and costs
/// quadratically in the depth. quick-xml's pull reader scans it in one linear pass; a text it
/// cannot read is left to urdf-rs's message.
fn check_depth(text: &str) -> Result<()> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) => {
                depth += 1;
                if depth > MAX_URDF_DEPTH {
                    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                    return Err(Error::File { path: "<urdf>".into(), message: format!("elements nest deeper than {MAX_URDF_DEPTH} levels (`<{}>` at byte {}): not a URDF", crate::io::printable(&name), reader.buffer_position()) });
                }
            }
            Ok(quick_xml::events::Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(quick_xml::events::Event::Eof) | Err(_) => return Ok(()),
            Ok(_) => {}
        }
    }
}

/// Parse a model from URDF text.
pub fn model_from_urdf_str(text: &str) -> Result<Model> {
    check_depth(text)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| Error::File { path: "<urdf>".into(), message: format!("the URDF does not parse: {e}") })?;
    let tree = Tree::new(&robot)?;
    let movable: Vec<&urdf_rs::Joint> = robot.joints.iter().filter(|j| j.joint_type != urdf_rs::JointType::Fixed).collect();
    let axes = movable
        .iter()
        .map(|j| {
            let a = Vector3::from(*j.axis.xyz);
            if a.iter().any(|v| !v.is_finite()) {
                return Err(Error::model(format!("joint `{}`: its axis {:?} is not finite", j.name, *j.axis.xyz)));
            }
            // Scaled by its largest component first: the norm of `0 1e200 0` overflows.
            let big = a.amax();
            if !(big > 1e-9) {
                return Err(Error::model(format!("joint `{}`: its axis {:?} has zero length", j.name, *j.axis.xyz)));
            }
            Ok(axis_rotation(&(a / big).normalize()))
        })
        .collect::<Result<Vec<_>>>()?;
    let owners = tree.owners(&axes);
    let mut joints = Vec::with_capacity(movable.len());
    for (m, j) in movable.iter().enumerate() {
        let (parent, x_parent) = owners[tree.link[j.parent.link.as_str()]].clone();
        if parent.is_some_and(|p| p >= m) {
            return Err(Error::model(format!("joint `{}` comes before its parent joint in the file; list the joints from the base to the tips", j.name)));
        }
        let placement = x_parent.compose(&pose(&j.origin)).compose(&Placement { rot: axes[m], pos: Vector3::zeros() });
        joints.push(movable_joint(j, parent, placement, axes[m])?);
    }
    add_inertials(&tree, &owners, &mut joints)?;
    let mut model = Model::new(robot.name.clone(), [0.0, 0.0, -9.81], joints)?;
    if text.contains("<idim_") {
        model = read_idim_elements(text, model)?;
    }
    model.set_urdf_source(text);
    Ok(model)
}

/// A movable joint without its inertia (added by [`add_inertials`]).
fn movable_joint(j: &urdf_rs::Joint, parent: Option<usize>, placement: Placement, axis_rotation: Matrix3<f64>) -> Result<Joint> {
    let kind = if j.joint_type == urdf_rs::JointType::Prismatic { JointType::Prismatic } else { JointType::Revolute };
    let finite = placement.rot.iter().chain(placement.pos.iter()).all(|v| v.is_finite());
    if !finite {
        return Err(Error::model(format!("joint `{}`: NaN or infinite origin", j.name)));
    }
    let mut params = StandardParams::default();
    if let Some(d) = &j.dynamics {
        if !(d.damping.is_finite() && d.friction.is_finite()) {
            return Err(Error::model(format!("joint `{}`: NaN or infinite <dynamics>", j.name)));
        }
        params.0[idx::FV] = d.damping;
        params.0[idx::FC] = d.friction;
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        placement,
        mdh: None,
        params,
        limits: limits(j)?,
        drive_gain: None,
        urdf: Some(UrdfJoint { link: j.child.link.clone(), axis_rotation, merged_links: Vec::new() }),
        mjcf: None,
    })
}

/// A joint's `<limit>`: position bounds (none for a continuous joint, or when both are 0 as
/// urdf-rs reads an absent element), velocity, acceleration and effort where positive.
fn limits(j: &urdf_rs::Joint) -> Result<Limits> {
    let l = &j.limit;
    let mut out = Limits::default();
    let positive = |v: f64| (v > 0.0 && v.is_finite()).then_some(v);
    if j.joint_type != urdf_rs::JointType::Continuous && !(l.lower == 0.0 && l.upper == 0.0) {
        if !(l.lower < l.upper) || !l.lower.is_finite() || !l.upper.is_finite() {
            return Err(Error::model(format!("joint `{}`: <limit> needs lower < upper (got {} and {})", j.name, l.lower, l.upper)));
        }
        out.q_min = l.lower;
        out.q_max = l.upper;
    }
    if let Some(v) = positive(l.velocity) {
        out.qd_max = v;
    }
    if let Some(a) = positive(l.acceleration) {
        out.qdd_max = a;
    }
    if let Some(e) = positive(l.effort) {
        out.tau_max = e;
    }
    Ok(out)
}

/// Every link's `<inertial>` added to the body of the movable joint it moves with (links on
/// the base are dropped). Fails for a joint whose subtree carries no inertia at all (its
/// column of the inertia matrix would be zero).
fn add_inertials(tree: &Tree, owners: &[(Option<usize>, Placement)], joints: &mut [Joint]) -> Result<()> {
    let n = joints.len();
    let mut body = vec![BodyInertia::zero(); n];
    let mut has = vec![false; n];
    for (l, link) in tree.robot.links.iter().enumerate() {
        let (owner, x) = &owners[l];
        let Some(m) = *owner else { continue };
        let i = &link.inertial;
        let t = &i.inertia;
        let values = [i.mass.value, t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(Error::model(format!("link `{}`: NaN or infinite <inertial>", link.name)));
        }
        if values.iter().all(|v| *v == 0.0) {
            continue;
        }
        let i_c = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
        let at_com = BodyInertia::from_centre_of_mass(i.mass.value, Vector3::zeros(), i_c);
        body[m] += x.compose(&pose(&i.origin)).act_body(&at_com);
        has[m] = true;
        let u = joints[m].urdf.as_mut().expect("URDF joints carry their link");
        if link.name != u.link {
            u.merged_links.push(link.name.clone());
        }
    }
    for m in (0..n).rev() {
        if !has[m] {
            let subtree_has = (m + 1..n).any(|k| has[k] && is_descendant(joints, k, m));
            if !subtree_has {
                return Err(Error::model(format!(
                    "link `{}` (moved by joint `{}`) has no <inertial>, nor does anything it carries: its joint would move no mass",
                    joints[m].urdf.as_ref().map_or("?", |u| u.link.as_str()),
                    joints[m].name
                )));
            }
        }
        joints[m].params.0[..10].copy_from_slice(&body[m].to_khalil());
    }
    Ok(())
}

fn is_descendant(joints: &[Joint], k: usize, m: usize) -> bool {
    let mut a = joints[k].parent;
    while let Some(p) = a {
        if p == m {
            return true;
        }
        a = joints[p].parent;
    }
    false
}

/// idim's extension elements: `<idim_drive joint="j" Ia=".." OFF=".."/>`,
/// `<idim_transmission ratio=".." coupling="m j v; .." q_offset=".."/>`,
/// `<idim_motor motor="6" Iam=".." Fvm=".." Fcm=".."/>`.
fn read_idim_elements(text: &str, model: Model) -> Result<Model> {
    use xml::reader::{EventReader, XmlEvent};
    let mut model = model;
    let mut motors = Vec::new();
    for event in EventReader::from_str(text) {
        let Ok(XmlEvent::StartElement { name, attributes, .. }) = event else { continue };
        let attr = |key: &str| attributes.iter().find(|a| a.name.local_name == key).map(|a| a.value.clone());
        let number = |key: &str| -> Result<Option<f64>> {
            attr(key).map(|v| v.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| Error::model(format!("<{}> {key}=\"{v}\" is not a finite number", name.local_name)))).transpose()
        };
        let numbers = |key: &str| -> Result<Vec<f64>> {
            attr(key).map_or(Ok(Vec::new()), |v| v.split([' ', ';', ',']).filter(|s| !s.is_empty()).map(|s| s.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| Error::model(format!("<{}> {key}: `{s}` is not a finite number", name.local_name)))).collect())
        };
        match name.local_name.as_str() {
            "idim_drive" => {
                let joint = attr("joint").unwrap_or_default();
                let j = model.joints().iter().position(|x| x.name == joint).ok_or_else(|| Error::model(format!("<idim_drive joint=\"{joint}\">: no such movable joint")))?;
                let p = &mut model.params_mut(j).0;
                for (key, k) in [("Ia", idx::IA), ("OFF", idx::OFF)] {
                    if let Some(v) = number(key)? {
                        p[k] = v;
                    }
                }
            }
            "idim_transmission" => {
                let coupling: Vec<[f64; 3]> = numbers("coupling")?.chunks(3).map(|c| [c[0], c.get(1).copied().unwrap_or(f64::NAN), c.get(2).copied().unwrap_or(f64::NAN)]).collect();
                let offset = numbers("q_offset")?;
                let t = Transmission::new(&numbers("ratio")?, &coupling, (!offset.is_empty()).then_some(&offset[..]), "idim_transmission")?;
                model = model.with_transmission(Some(t))?;
            }
            "idim_motor" => {
                let motor = number("motor")?.unwrap_or(0.0);
                motors.push((motor, MotorDrive { ia: number("Iam")?.unwrap_or(0.0), fv: number("Fvm")?.unwrap_or(0.0), fc: number("Fcm")?.unwrap_or(0.0) }));
            }
            _ => {}
        }
    }
    if !motors.is_empty() {
        let mut chi = model.standard_parameters();
        for (motor, drive) in motors {
            let name = format!("Iam{motor}");
            let c = model.standard_index(&name).ok_or_else(|| Error::model(format!("<idim_motor motor=\"{motor}\">: no coupled motor of that number in the transmission")))?;
            chi[c..c + 3].copy_from_slice(&[drive.ia, drive.fv, drive.fc]);
        }
        model = model.with_standard_parameters(&chi)?;
    }
    Ok(model)
}

/// The model's URDF source with every moved body's `<inertial>` and every joint's
/// `<dynamics>` replaced by the model's values, and idim's elements for the rest; `notes`
/// go into a comment at the top.
pub fn urdf_with_parameters(model: &Model, notes: &[String]) -> Result<String> {
    let text = model.urdf_source().ok_or_else(|| Error::model("only a model read from a URDF can be written as URDF; write a .toml model instead"))?;
    let mut robot = urdf_rs::read_from_string(text).map_err(|e| Error::model(format!("the source URDF does not parse: {e}")))?;
    let mut extra = String::new();
    for joint in model.joints() {
        let u = joint.urdf.as_ref().ok_or_else(|| Error::model(format!("joint `{}` did not come from the URDF", joint.name)))?;
        let p = &joint.params.0;
        // The body in link axes, then as URDF's mass, centre of mass and inertia about it.
        let body = Placement { rot: u.axis_rotation, pos: Vector3::zeros() }.act_body(&BodyInertia::from_khalil(&p[..10]));
        for link in robot.links.iter_mut() {
            if link.name == u.link {
                link.inertial = urdf_inertial(&body);
            } else if u.merged_links.contains(&link.name) {
                link.inertial = urdf_rs::Inertial::default();
            }
        }
        if let Some(j) = robot.joints.iter_mut().find(|j| j.name == joint.name) {
            j.dynamics = Some(urdf_rs::Dynamics { damping: p[idx::FV], friction: p[idx::FC] });
        }
        extra.push_str(&format!("  <idim_drive joint=\"{}\" Ia=\"{:e}\" OFF=\"{:e}\"/>\n", joint.name, p[idx::IA], p[idx::OFF]));
    }
    if let Some(t) = model.transmission() {
        let n = t.dof();
        let r = t.matrix();
        let ratio: Vec<String> = (0..n).map(|j| format!("{:e}", r[(j, j)])).collect();
        let coupling: Vec<String> = (0..n).flat_map(|m| (0..n).filter(move |&j| j != m && r[(m, j)] != 0.0).map(move |j| format!("{} {} {:e}", m + 1, j + 1, r[(m, j)]))).collect();
        let offset: Vec<String> = t.q_offset().iter().map(|v| format!("{v:e}")).collect();
        extra.push_str(&format!("  <idim_transmission ratio=\"{}\" coupling=\"{}\" q_offset=\"{}\"/>\n", ratio.join(" "), coupling.join("; "), offset.join(" ")));
        for c in t.coupled() {
            extra.push_str(&format!("  <idim_motor motor=\"{}\" Iam=\"{:e}\" Fvm=\"{:e}\" Fcm=\"{:e}\"/>\n", c.motor + 1, c.drive.ia, c.drive.fv, c.drive.fc));
        }
    }
    let xml = urdf_rs::write_to_string(&robot).map_err(|e| Error::model(format!("cannot write the URDF: {e}")))?;
    let close = xml.rfind("</robot>").ok_or_else(|| Error::model("cannot write the URDF: no </robot>"))?;
    let comment: String = notes.iter().map(|n| format!("<!-- {} -->\n", n.replace("--", "- -"))).collect();
    Ok(format!("<?xml version=\"1.0\"?>\n{comment}{}{extra}{}", &xml[..close], &xml[close..]))
}

/// URDF's `<inertial>` of a body: mass, centre of mass as origin (no rotation), inertia about
/// the centre of mass. A body of zero mass is written at its frame origin.
fn urdf_inertial(b: &BodyInertia) -> urdf_rs::Inertial {
    let (c, i_c) = b.at_centre_of_mass();
    urdf_rs::Inertial {
        origin: urdf_rs::Pose { xyz: urdf_rs::Vec3([c.x, c.y, c.z]), rpy: urdf_rs::Vec3([0.0; 3]) },
        mass: urdf_rs::Mass { value: b.mass },
        inertia: urdf_rs::Inertia { ixx: i_c[(0, 0)], ixy: i_c[(0, 1)], ixz: i_c[(0, 2)], iyy: i_c[(1, 1)], iyz: i_c[(1, 2)], izz: i_c[(2, 2)] },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_rotations_take_z_to_the_axis() {
        for a in [Vector3::z(), -Vector3::z(), Vector3::y(), -Vector3::y(), Vector3::x(), Vector3::new(0.3, 0.4, 0.866_025_403_784_438_6)] {
            let r = axis_rotation(&a);
            assert!((r * Vector3::z() - a).norm() < 1e-12, "{a:?}");
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12);
        }
        assert_eq!(axis_rotation(&Vector3::z()), Matrix3::identity());
        let rpy = [0.3, -0.4, 1.2];
        let back = rotation_rpy(&rpy_rotation(&rpy));
        assert!(back.iter().zip(&rpy).all(|(a, b)| (a - b).abs() < 1e-12), "{back:?}");
    }
}
