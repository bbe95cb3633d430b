//! The kinematic tree of `<worldbody>`: every hinge and slide joint becomes an idim joint,
//! every body's inertia is added to the joint that moves it, and bodies welded to a moving
//! body (no joint of their own) are merged into it.
//!
//! MuJoCo moves a body by its joints in order, each about (or along) its `axis` through its
//! `pos`, both in the body's frame as the previous joints left it (`mj_kinematics1`): the
//! body frame is `F T(p) R(a, q - ref) T(-p)` for a hinge, `F T((q - ref) a)` for a slide.
//! idim's joint frame is `F T(p) R_a` with `R_a` the minimal rotation taking `z` to `a`,
//! turned by `-ref` about `z` (or moved by `-ref` along it); the body then sits at
//! `R_a' T(-p)` in the joint's frame.

use super::compiler::Compiler;
use super::defaults::{Defaults, Kind, WithClass};
use super::document::Element;
use super::inertia;
use super::orientation::frame;
use super::values::{limited, number, numbers, Source};
use super::anchors::MjcfSource;
use super::MjcfJoint;
use crate::error::Result;
use crate::model::params::idx;
use crate::model::{Joint, JointType, Limits, StandardParams};
use crate::spatial::{BodyInertia, Placement};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashSet;

/// The joints of the tree, in file order, with their bodies' inertias.
pub struct Tree<'a> {
    compiler: &'a Compiler,
    defaults: &'a Defaults<'a>,
    pub joints: Vec<Joint>,
    bodies: Vec<BodyInertia>,
    names: HashSet<String>,
    /// Bodies seen so far (the world is body 0, as in MuJoCo).
    body_count: usize,
    /// Where each body and joint was written.
    pub source: MjcfSource,
}

/// A body still to read: its element, the joint carrying its parent, and the parent's frame in
/// that joint's frame.
type Pending<'e> = (Item<'e>, Option<usize>, Placement);

/// An element of a body with the frame offset and default class it is read in (`<frame>`
/// elements moved their contents by their own frame and may change the class).
struct Item<'e> {
    el: &'e Element<'e>,
    offset: Placement,
    class: &'e str,
}

impl<'a> Tree<'a> {
    pub fn new(compiler: &'a Compiler, defaults: &'a Defaults<'a>, source: MjcfSource) -> Tree<'a> {
        Tree { compiler, defaults, joints: Vec::new(), bodies: Vec::new(), names: HashSet::new(), body_count: 1, source }
    }

    /// The bodies of one `<worldbody>` (those without a joint are fixed to the world), depth
    /// first in file order (MuJoCo's numbering) from a list of the bodies still to read, not by
    /// recursion: a chain of a thousand bodies nests a thousand deep.
    pub fn world<'e>(&mut self, world: &'e Element<'e>) -> Result<()> {
        let class = world.attr("childclass").unwrap_or("main");
        let mut pending: Vec<Pending<'e>> = self.items(world, Placement::identity(), class)?.into_iter().filter(|i| i.el.tag == "body").rev().map(|i| (i, None, Placement::identity())).collect();
        while let Some((item, owner, parent)) = pending.pop() {
            self.body(&item, owner, parent, &mut pending)?;
        }
        Ok(())
    }

    /// One body: `owner` is the joint carrying its parent (`None`: the world), `parent` the
    /// parent body's frame in that joint's frame. Its child bodies go onto `pending`, each with
    /// the joint that carries this body and this body's frame in that joint's frame, the first
    /// child last (read next).
    fn body<'e>(&mut self, item: &Item<'e>, mut owner: Option<usize>, parent: Placement, pending: &mut Vec<Pending<'e>>) -> Result<()> {
        let el = item.el;
        refuse_body_features(el)?;
        let name = el.attr("name").map_or_else(|| format!("body{}", self.body_count), str::to_string);
        self.body_count += 1;
        self.source.add_body(&name, el);
        let class: &'e str = el.attr("childclass").unwrap_or(item.class);
        self.defaults.check_class(el, class)?;
        let mut x = parent.compose(&item.offset).compose(&frame(el, self.compiler)?);
        let items = self.items(el, Placement::identity(), class)?;
        let first_joint = self.joints.len();
        for j in items.iter().filter(|i| i.el.tag == "joint") {
            let joint = self.defaults.resolve(j.el, Kind::Joint, j.class)?;
            let (placed, body_in_joint) = self.joint(&joint, &j.offset, owner, &x, &name)?;
            owner = Some(self.joints.len());
            self.joints.push(placed);
            self.bodies.push(BodyInertia::zero());
            x = body_in_joint;
        }
        if let Some(last) = (self.joints.len() > first_joint).then(|| self.joints.len() - 1) {
            self.joints[last].mjcf.as_mut().expect("MJCF joints carry their body").body_in_joint = Some(x);
        }
        let body = self.inertia(el, &items)?;
        if let Some(o) = owner {
            self.bodies[o] += x.act_body(&body);
            if self.joints.len() == first_joint {
                self.joints[o].mjcf.as_mut().expect("MJCF joints carry their body").welded.push(name.clone());
            }
        }
        pending.extend(items.into_iter().rev().filter(|i| i.el.tag == "body").map(|i| (i, owner, x)));
        Ok(())
    }

    /// A joint read from `j` (offset by its `<frame>`s) in the body whose frame is `x` in
    /// `owner`'s frame; and the body's frame in the new joint's frame.
    fn joint(&mut self, j: &WithClass, offset: &Placement, owner: Option<usize>, x: &Placement, body: &str) -> Result<(Joint, Placement)> {
        let kind = match j.get("type").unwrap_or("hinge") {
            "hinge" => JointType::Revolute,
            "slide" => JointType::Prismatic,
            other => return Err(j.error(format!("{} joints are not supported (hinge and slide are): idim models trees of one-degree-of-freedom joints", crate::io::printable(other)))),
        };
        let axis = offset.rot * Vector3::from(numbers::<3>(j, "axis")?.unwrap_or([0.0, 0.0, 1.0]));
        let big = axis.amax();
        if !(big > 1e-14) {
            return Err(j.error("the axis has zero length".into()));
        }
        let r_a = crate::model::urdf::axis_rotation(&(axis / big).normalize());
        let p = offset.rot * Vector3::from(numbers::<3>(j, "pos")?.unwrap_or([0.0; 3])) + offset.pos;
        let angular = kind == JointType::Revolute && self.compiler.degree;
        let to_si = |v: f64| if angular { v.to_radians() } else { v };
        let reference = to_si(number(j, "ref", 0.0)?);
        for key in ["stiffness", "springdamper"] {
            if super::values::vector(j, key)?.is_some_and(|v| v.iter().any(|x| *x != 0.0)) {
                return Err(j.error(format!("{key} makes the joint a spring, which idim does not model: remove it, or identify the spring torque apart")));
            }
        }
        let mut params = StandardParams::default();
        for (key, k) in [("armature", idx::IA), ("damping", idx::FV), ("frictionloss", idx::FC)] {
            let v = number(j, key, 0.0)?;
            if v < 0.0 {
                return Err(j.error(format!("{key}=\"{v}\" is negative")));
            }
            params.0[k] = v;
        }
        let turn = match kind {
            JointType::Revolute => Placement { rot: nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -reference).into_inner(), pos: Vector3::zeros() },
            JointType::Prismatic => Placement { rot: Matrix3::identity(), pos: Vector3::new(0.0, 0.0, -reference) },
        };
        let placement = x.compose(&Placement { rot: r_a, pos: p }).compose(&turn);
        let name = self.joint_name(j, body)?;
        self.source.add_joint(&name, j.el);
        let joint = Joint {
            name,
            kind,
            parent: owner,
            placement,
            mdh: None,
            params,
            limits: self.limits(j, &to_si)?,
            drive_gain: None,
            urdf: None,
            mjcf: Some(MjcfJoint { body: body.to_string(), body_in_joint: None, welded: Vec::new() }),
        };
        let rt = r_a.transpose();
        Ok((joint, Placement { rot: rt, pos: -(rt * p) }))
    }

    /// The joint's name, or one made from its body's (`body`, `body_2` for a second joint).
    fn joint_name(&mut self, j: &WithClass, body: &str) -> Result<String> {
        let name = match j.el.attr("name") {
            Some(n) => n.to_string(),
            None => (1..).map(|k| if k == 1 { body.to_string() } else { format!("{body}_{k}") }).find(|n| !self.names.contains(n)).expect("an unused name"),
        };
        if !self.names.insert(name.clone()) {
            return Err(j.error(format!("joint `{}` is named twice", crate::io::printable(&name))));
        }
        Ok(name)
    }

    /// `range` (when limited: `limited="true"`, or a range under `autolimits`) and
    /// `actuatorfrcrange` (the torque limit, the larger magnitude of its bounds).
    fn limits(&self, j: &WithClass, to_si: &dyn Fn(f64) -> f64) -> Result<Limits> {
        let mut out = Limits::default();
        if let Some([lo, hi]) = self.bounds(j, "range", "limited")? {
            out.q_min = to_si(lo);
            out.q_max = to_si(hi);
        }
        if let Some([lo, hi]) = self.bounds(j, "actuatorfrcrange", "actuatorfrclimited")? {
            out.tau_max = lo.abs().max(hi.abs());
        }
        Ok(out)
    }

    /// A range attribute when its `limited` attribute (or `autolimits`) makes it apply.
    fn bounds(&self, j: &WithClass, key: &str, flag: &str) -> Result<Option<[f64; 2]>> {
        let range = numbers::<2>(j, key)?.filter(|r| *r != [0.0, 0.0]);
        let on = match limited(j, flag)? {
            Some(v) => v,
            None if self.compiler.autolimits => range.is_some(),
            None if range.is_some() => return Err(j.error(format!("{key} is given but {flag} is not, and <compiler autolimits=\"false\">: say {flag}=\"true\" or \"false\""))),
            None => false,
        };
        if !on {
            return Ok(None);
        }
        let r = range.ok_or_else(|| j.error(format!("{flag}=\"true\" needs {key}")))?;
        if !(r[0] < r[1]) {
            return Err(j.error(format!("{key}: {} is not below {}", r[0], r[1])));
        }
        Ok(Some(r))
    }

    /// The body's inertia in its frame: its `<inertial>`, or its geoms' (by
    /// `<compiler inertiafromgeom>`), bounded as the compiler bounds it.
    fn inertia(&self, el: &Element, items: &[Item]) -> Result<BodyInertia> {
        let inertials: Vec<&Element> = el.children_named("inertial").collect();
        if inertials.len() > 1 {
            return Err(inertials[1].error("a body has at most one <inertial>"));
        }
        use super::compiler::FromGeom;
        let from_geoms = match self.compiler.inertia_from_geom {
            FromGeom::Always => true,
            FromGeom::Auto => inertials.is_empty(),
            FromGeom::Never => false,
        };
        let (mut body, mut principal) = (BodyInertia::zero(), Some([0.0; 3]));
        if from_geoms {
            for g in items.iter().filter(|i| i.el.tag == "geom") {
                let resolved = self.defaults.resolve(g.el, Kind::Geom, &g.class)?;
                if let Some(b) = inertia::geom(&resolved, self.compiler)? {
                    body += g.offset.act_body(&b);
                    principal = None;
                }
            }
        } else if let Some(i) = inertials.first() {
            (body, principal) = inertia::explicit(i, self.compiler)?;
        }
        inertia::bounded(body, principal, self.compiler, el)
    }

    /// The body's elements with `<frame>`s opened: each element with the frame it is read in
    /// (relative to the body) and its default class.
    fn items<'e>(&self, el: &'e Element<'e>, offset: Placement, class: &'e str) -> Result<Vec<Item<'e>>> {
        let mut out = Vec::new();
        for child in &el.children {
            match &*child.tag {
                "frame" => {
                    let class = child.attr("childclass").unwrap_or(class);
                    self.defaults.check_class(child, class)?;
                    out.extend(self.items(child, offset.compose(&frame(child, self.compiler)?), class)?);
                }
                "body" | "joint" | "geom" => out.push(Item { el: child, offset, class }),
                "freejoint" => return Err(child.error("free joints are not supported: idim models a robot on a fixed base (a floating base needs a free joint)")),
                tag @ ("composite" | "flexcomp" | "replicate" | "attach" | "plugin") => return Err(child.error(format!("<{tag}> is not supported: expand it into bodies and joints"))),
                _ => {}
            }
        }
        Ok(out)
    }

    /// The joints with their bodies' inertias; a joint that moves no mass and has no
    /// armature is refused (its column of the inertia matrix would be zero).
    pub fn finish(mut self) -> Result<(Vec<Joint>, MjcfSource)> {
        let n = self.joints.len();
        let mut carries = vec![false; n];
        for k in (0..n).rev() {
            carries[k] |= self.bodies[k].mass > 0.0 || self.bodies[k].inertia != Matrix3::zeros() || self.joints[k].params.0[idx::IA] > 0.0;
            if let Some(p) = self.joints[k].parent {
                carries[p] |= carries[k];
            }
            self.joints[k].params.0[..10].copy_from_slice(&self.bodies[k].to_khalil());
        }
        if let Some(k) = (0..n).find(|&k| !carries[k]) {
            let j = &self.joints[k];
            return Err(crate::error::Error::model(format!("joint `{}` (body `{}`) moves no mass and has no armature: its body and everything it carries are massless", j.name, j.mjcf.as_ref().map_or("?", |m| m.body.as_str()))));
        }
        Ok((self.joints, self.source))
    }
}

/// Body attributes that change the dynamics in ways idim does not model.
fn refuse_body_features(el: &Element) -> Result<()> {
    if number(el, "gravcomp", 0.0)? != 0.0 {
        return Err(el.error("gravcomp (gravity compensation by MuJoCo) is not supported: the identified torques would not be the robot's"));
    }
    Ok(())
}
