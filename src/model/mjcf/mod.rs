//! MJCF (MuJoCo's XML) models in: the kinematic tree of `<body>` elements, read with
//! roxmltree the way MuJoCo's compiler reads it, so that idim's torques, inertia matrix and
//! regressor are MuJoCo's (`mj_inverse`, `mj_fullM`, checked to 1e-10 in the tests).
//!
//! Read: `<compiler angle eulerseq autolimits inertiafromgeom inertiagrouprange boundmass
//! boundinertia balanceinertia>`, `<option gravity>` and its gravity flag, `<default>`
//! classes with `class` and `childclass`, `<include>`, `<frame>`; bodies with `pos` and any
//! orientation (`quat`, `axisangle`, `euler`, `xyaxes`, `zaxis`); hinge and slide joints
//! with `axis`, `pos`, `ref`, `range`, `actuatorfrcrange`, and the drive terms `armature`
//! (idim's `Ia`), `damping` (`Fv`) and `frictionloss` (`Fc`); `<inertial>` with `pos`, an
//! orientation, `mass`, `diaginertia` or `fullinertia`, or else the body's primitive geoms
//! (solid box, sphere, capsule, cylinder, ellipsoid, by `mass` or `density`, `fromto` too).
//! Joints are numbered in file order (MuJoCo's); a body with several joints gets a massless
//! idim body for each but the last. Bodies without joints are welded to their parent.
//!
//! Refused, naming the element and its line: ball and free joints, springs (`stiffness`),
//! `gravcomp`, inertia from meshes, shell inertias, equality constraints, tendons (both
//! couple or load joints in ways idim does not model), composites, `attach`, `replicate`.
//!
//! Friction: MuJoCo's `frictionloss` is a constraint (a dry friction of at most `Fc` that
//! holds a joint still below the solver's tolerance), idim's `Fc sign(qd)` a torque. The two
//! agree while the joint moves; near zero velocity MuJoCo's force goes smoothly through zero
//! over a velocity set by the constraint's softness (`solreffriction`, `solimpfriction`)
//! while `sign` jumps. Samples within that band of `qd = 0` fit `Fc` worst.
//!
//! Ignored (kept when the model is written back): geoms' collision and visual properties,
//! sites, cameras, lights, assets, actuators, sensors, contacts, keyframes, visual settings.
//! An actuator's `gear` is not read as a drive gain: idim's torques are the joint's.

mod anchors;
mod bodies;
mod compiler;
mod defaults;
mod document;
mod inertia;
mod orientation;
mod values;
mod write;

pub use anchors::MjcfSource;
pub use document::MAX_MJCF_DEPTH;
pub use write::mjcf_with_parameters;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::spatial::Placement;
use document::Element;
use std::path::Path;

/// A joint read from an MJCF file: the body it moves, and (for the last joint of that body,
/// which carries its inertia) the body's frame in the joint's frame at `q = 0`; the bodies
/// welded to it, whose inertia is merged into its own.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfJoint {
    pub body: String,
    pub body_in_joint: Option<Placement>,
    pub welded: Vec<String>,
}

/// Whether `path` names an MJCF file (by its `.xml` or `.mjcf` extension, any case).
pub fn is_mjcf_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml") || e.eq_ignore_ascii_case("mjcf"))
}

/// Load an MJCF file and its includes; errors name the file and line.
pub fn load_mjcf(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let text = document::read(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let root = document::parse(&text, path, &dir, &mut document::stack_of(path))?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    model_from_root(&root, &stem, MjcfSource::new(path.to_path_buf(), &root)).map_err(|e| e.in_file(path))
}

/// Parse a model from MJCF text; includes are read relative to `dir`.
pub fn model_from_mjcf_str(text: &str, dir: &Path) -> Result<Model> {
    let file = Path::new("<mjcf>");
    let root = document::parse(text, file, dir, &mut Vec::new())?;
    model_from_root(&root, "mjcf", MjcfSource::new(file.to_path_buf(), &root))
}

/// The model of a read document.
fn model_from_root(root: &Element, fallback_name: &str, source: MjcfSource) -> Result<Model> {
    refuse_couplings(root)?;
    let compiler = compiler::Compiler::read(root)?;
    let gravity = compiler::gravity(root)?;
    let defaults = defaults::Defaults::read(root)?;
    let mut tree = bodies::Tree::new(&compiler, &defaults, source);
    for world in root.children_named("worldbody") {
        tree.world(world)?;
    }
    let (joints, source) = tree.finish()?;
    if joints.is_empty() {
        return Err(Error::model("the MJCF has no hinge or slide joint"));
    }
    let name = root.attr("model").unwrap_or(fallback_name);
    let mut model = Model::new(name, gravity, joints)?;
    model.set_mjcf_source(source);
    Ok(model)
}

/// Equality constraints and tendons: both tie joints together (or load them) beyond a tree
/// of independent joints.
fn refuse_couplings(root: &Element) -> Result<()> {
    for section in ["equality", "tendon"] {
        if let Some(c) = root.children_named(section).flat_map(|s| s.children.iter()).next() {
            return Err(c.error(format!("<{section}> elements couple joints, which idim does not model: remove the <{section}> section to identify the joints as independent")));
        }
    }
    Ok(())
}
