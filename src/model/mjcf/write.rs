//! MJCF out: the identified robot for MuJoCo. From a model read from MJCF, that file's text
//! with each moved body's `<inertial>` and each joint's `armature`, `damping` and
//! `frictionloss` replaced, every other element kept as written; from any other model, a
//! self-contained MJCF of its tree (one body per joint, in the joint's frame).

use super::anchors::MjcfSource;
use crate::error::{Error, Result};
use crate::model::params::idx;
use crate::model::{Joint, JointType, Model};
use crate::spatial::{BodyInertia, Placement};
use nalgebra::{Rotation3, UnitQuaternion};
use std::fmt::Write;

/// The identified model as MJCF text, `notes` in a comment at the top.
pub fn mjcf_with_parameters(model: &Model, notes: &[String]) -> Result<String> {
    if model.transmission().is_some() {
        return Err(Error::setting("--write-model", "a model with a transmission (coupled motors) cannot be written as MJCF: MuJoCo's joints have no motor coupling; write a .toml model"));
    }
    match model.mjcf_source() {
        Some(source) => edited(model, source, notes),
        None => self_contained(model, notes),
    }
}

/// One text edit: replace `range` of the source by `text`.
struct Edit {
    range: std::ops::Range<usize>,
    text: String,
}

/// The source text with the identified values put in.
fn edited(model: &Model, source: &MjcfSource, notes: &[String]) -> Result<String> {
    let text = &*source.text;
    let mut edits = Vec::new();
    let mut notes = notes.to_vec();
    for joint in model.joints() {
        let m = joint.mjcf.as_ref().ok_or_else(|| Error::model(format!("joint `{}` was not read from the MJCF", joint.name)))?;
        let anchor = source.joints.get(&joint.name).ok_or_else(|| Error::model(format!("joint `{}` is not in {}", joint.name, source.file.display())))?;
        in_main(source, &anchor.at, &joint.name)?;
        let p = &joint.params.0;
        for (key, k) in [("armature", idx::IA), ("damping", idx::FV), ("frictionloss", idx::FC)] {
            edits.push(match anchor.values.iter().find(|(name, _)| *name == key) {
                Some((_, r)) => Edit { range: r.clone(), text: number(p[k]) },
                None => {
                    let at = anchor.at.range.start + 1 + "joint".len();
                    Edit { range: at..at, text: format!(" {key}=\"{}\"", number(p[k])) }
                }
            });
        }
        if p[idx::OFF] != 0.0 {
            notes.push(format!("{}: the torque offset OFF = {} has no MJCF element and is not written", joint.name, number(p[idx::OFF])));
        }
        let Some(body_in_joint) = m.body_in_joint else {
            if p[..10].iter().any(|v| *v != 0.0) {
                return Err(Error::setting("--write-model", format!("joint `{}` is not the last joint of body `{}`: idim gave it a massless body of its own, and the data moved inertia into it, which an MJCF body with several joints cannot hold; write a .toml model, or give each joint its own body", joint.name, m.body)));
            }
            continue;
        };
        let body = body_in_joint.inverse().act_body(&BodyInertia::from_khalil(&p[..10]));
        loadable(&body, joint, &m.body)?;
        edits.extend(inertial_edit(source, &m.body, &inertial(&body))?);
        for w in &m.welded {
            edits.extend(inertial_edit(source, w, "<inertial pos=\"0 0 0\" mass=\"0\" diaginertia=\"0 0 0\"/>")?);
        }
    }
    for at in &source.from_geom_always {
        in_main(source, at, "<compiler>")?;
        edits.push(Edit { range: at.range.clone(), text: "auto".into() });
        notes.push("<compiler inertiafromgeom=\"true\"> set to \"auto\": the bodies' <inertial> elements below hold the identified inertias".into());
    }
    let root_end = start_tag_end(text, source.root.range.start);
    edits.push(Edit { range: root_end..root_end, text: format!("\n{}", comment(&notes, "  ")) });
    edits.sort_by_key(|e| std::cmp::Reverse(e.range.start));
    let mut out = text.to_string();
    for e in edits {
        out.replace_range(e.range, &e.text);
    }
    Ok(out)
}

/// A body's `<inertial>` replaced, or inserted after the body's start tag (none for an empty
/// `<body/>`, which holds no mass to replace).
fn inertial_edit(source: &MjcfSource, body: &str, element: &str) -> Result<Option<Edit>> {
    let anchor = source.bodies.get(body).ok_or_else(|| Error::model(format!("body `{body}` is not in {}", source.file.display())))?;
    in_main(source, &anchor.at, body)?;
    let text = &*source.text;
    Ok(match &anchor.inertial {
        Some(r) => Some(Edit { range: r.clone(), text: element.to_string() }),
        None => {
            let end = start_tag_end(text, anchor.at.range.start);
            if text[..end].ends_with("/>") {
                return Ok(None);
            }
            let indent: String = text[..anchor.at.range.start].rsplit('\n').next().unwrap_or("").chars().take_while(|c| c.is_whitespace()).collect();
            Some(Edit { range: end..end, text: format!("\n{indent}  {element}") })
        }
    })
}

/// The written values go into the main file only: an element from an `<include>`d file is
/// refused by name.
fn in_main(source: &MjcfSource, at: &super::document::Location, what: &str) -> Result<()> {
    if *at.file == source.file {
        Ok(())
    } else {
        Err(Error::setting("--write-model", format!("`{what}` is written in {} (line {}), an <include>d file: identify with that file as the model so that its values can be written", at.file.display(), at.line())))
    }
}

/// Refuse a body or drive term MuJoCo's compiler refuses (negative mass or principal inertia,
/// principal inertias that break `A + B >= C`, negative armature, damping or frictionloss):
/// the file would not load.
fn loadable(b: &BodyInertia, joint: &Joint, body: &str) -> Result<()> {
    let p = nalgebra::SymmetricEigen::new(b.at_centre_of_mass().1).eigenvalues;
    let broken = super::inertia::breaks_triangle(&[p[0], p[1], p[2]], 0.0);
    let negative_drive = [idx::IA, idx::FV, idx::FC].into_iter().any(|k| joint.params.0[k] < 0.0);
    if b.mass < 0.0 || p.min() < 0.0 || broken || negative_drive {
        return Err(Error::setting(
            "--write-model",
            format!(
                "body `{body}` (joint `{}`): mass {}, principal inertias {}, armature {}, damping {}, frictionloss {}: MuJoCo refuses a negative mass, inertia or drive term and inertias that break A + B >= C, so the file would not load. A least-squares estimate is free to leave the physical set: identify with `[estimation] consistency = \"lmi\"`, or write a .toml or .urdf model",
                joint.name,
                number(b.mass),
                numbers(p.as_slice()),
                number(joint.params.0[idx::IA]),
                number(joint.params.0[idx::FV]),
                number(joint.params.0[idx::FC])
            ),
        ));
    }
    Ok(())
}

/// The byte after the `>` of the start tag that begins at `start`.
fn start_tag_end(text: &str, start: usize) -> usize {
    let mut quote = None;
    for (i, c) in text[start..].char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return start + i + 1,
            _ => {}
        }
    }
    text.len()
}

/// `<inertial>` of a body given at its frame's origin: the centre of mass, the mass and the
/// full inertia about the centre of mass, in the body's axes.
fn inertial(b: &BodyInertia) -> String {
    let (c, i) = b.at_centre_of_mass();
    format!(
        "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
        numbers(c.as_slice()),
        number(b.mass),
        numbers(&[i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]])
    )
}

/// A number at full precision (the shortest text that reads back to the same `f64`).
fn number(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn numbers(v: &[f64]) -> String {
    v.iter().map(|x| number(*x)).collect::<Vec<_>>().join(" ")
}

/// The notes as one XML comment (a comment cannot hold `--`).
fn comment(notes: &[String], indent: &str) -> String {
    let mut out = format!("{indent}<!--\n");
    for n in notes {
        let _ = writeln!(out, "{indent}  {}", n.replace("--", "- -"));
    }
    out + &format!("{indent}-->")
}

/// A self-contained MJCF of a model read from TOML or URDF: one body per joint, whose frame
/// is the joint's (the motion about or along its `z`), its inertia at the joint's origin as
/// idim holds it, a torque motor per joint.
fn self_contained(model: &Model, notes: &[String]) -> Result<String> {
    let mut notes = notes.to_vec();
    for joint in model.joints() {
        loadable(&BodyInertia::from_khalil(&joint.params.0[..10]), joint, &joint.name)?;
        if joint.params.0[idx::OFF] != 0.0 {
            notes.push(format!("{}: the torque offset OFF = {} has no MJCF element and is not written", joint.name, number(joint.params.0[idx::OFF])));
        }
    }
    let g = model.gravity;
    let mut out = format!("<mujoco model=\"{}\">\n{}\n", crate::io::escape_markup(&model.name), comment(&notes, "  "));
    out += "  <compiler angle=\"radian\" autolimits=\"true\"/>\n";
    let _ = writeln!(out, "  <option gravity=\"{}\"/>", numbers(g.as_slice()));
    out += "  <worldbody>\n";
    let roots: Vec<usize> = (0..model.dof()).filter(|&j| model.joint(j).parent.is_none()).collect();
    for j in roots {
        write_body(model, j, 2, &mut out);
    }
    out += "  </worldbody>\n  <actuator>\n";
    for joint in model.joints() {
        let _ = writeln!(out, "    <motor name=\"{0}\" joint=\"{0}\"/>", crate::io::escape_markup(&joint.name));
    }
    Ok(out + "  </actuator>\n</mujoco>\n")
}

/// Body `j` and its subtree, indented `depth` levels.
fn write_body(model: &Model, j: usize, depth: usize, out: &mut String) {
    let joint = model.joint(j);
    let pad = "  ".repeat(depth);
    let x: &Placement = &joint.placement;
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x.rot));
    let _ = writeln!(out, "{pad}<body name=\"{}\" pos=\"{}\" quat=\"{}\">", crate::io::escape_markup(&joint.name), numbers(x.pos.as_slice()), numbers(&[q.w, q.i, q.j, q.k]));
    let _ = writeln!(out, "{pad}  {}", inertial(&BodyInertia::from_khalil(&joint.params.0[..10])));
    let _ = writeln!(out, "{pad}  {}", joint_element(joint));
    for k in j + 1..model.dof() {
        if model.joint(k).parent == Some(j) {
            write_body(model, k, depth + 1, out);
        }
    }
    let _ = writeln!(out, "{pad}</body>");
}

fn joint_element(joint: &Joint) -> String {
    let p = &joint.params.0;
    let kind = if joint.kind == JointType::Revolute { "hinge" } else { "slide" };
    let mut s = format!("<joint name=\"{}\" type=\"{kind}\" axis=\"0 0 1\" armature=\"{}\" damping=\"{}\" frictionloss=\"{}\"", crate::io::escape_markup(&joint.name), number(p[idx::IA]), number(p[idx::FV]), number(p[idx::FC]));
    let l = &joint.limits;
    if l.q_min.is_finite() && l.q_max.is_finite() {
        let _ = write!(s, " range=\"{} {}\"", number(l.q_min), number(l.q_max));
    }
    if l.tau_max.is_finite() {
        let _ = write!(s, " actuatorfrcrange=\"{} {}\"", number(-l.tau_max), number(l.tau_max));
    }
    s + "/>"
}
