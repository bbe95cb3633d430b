//! Where the identified values go in the MJCF text a model was read from: each body's
//! `<inertial>` (or the place for one), each joint's drive attributes, and the compiler
//! settings that would override a written `<inertial>`.

use super::document::{Element, Location};
use std::collections::HashMap;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::Arc;

/// The MJCF file a model was read from and the places its identified values go.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfSource {
    pub file: PathBuf,
    pub text: Arc<str>,
    pub(super) root: Location,
    pub(super) bodies: HashMap<String, BodyAnchor>,
    pub(super) joints: HashMap<String, JointAnchor>,
    /// The values of `<compiler inertiafromgeom="true">` (which ignores every `<inertial>`).
    pub(super) from_geom_always: Vec<Location>,
}

/// A body: the element, and its `<inertial>` when it has one.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct BodyAnchor {
    pub at: Location,
    pub inertial: Option<Range<usize>>,
}

/// A joint: the element, and the value ranges of its drive attributes where written.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct JointAnchor {
    pub at: Location,
    pub values: Vec<(&'static str, Range<usize>)>,
}

/// The drive attributes written back.
pub(super) const DRIVE_KEYS: [&str; 3] = ["armature", "damping", "frictionloss"];

impl MjcfSource {
    pub(super) fn new(file: PathBuf, root: &Element) -> MjcfSource {
        let from_geom_always = root.children_named("compiler").filter(|c| c.attr("inertiafromgeom") == Some("true")).map(|c| Location { range: c.value_range("inertiafromgeom").expect("present"), ..c.at.clone() }).collect();
        MjcfSource { file, text: root.at.text.clone(), root: root.at.clone(), bodies: HashMap::new(), joints: HashMap::new(), from_geom_always }
    }

    pub(super) fn add_body(&mut self, name: &str, el: &Element) {
        let inertial = el.children_named("inertial").next().map(|i| i.at.range.clone());
        self.bodies.insert(name.to_string(), BodyAnchor { at: el.at.clone(), inertial });
    }

    pub(super) fn add_joint(&mut self, name: &str, el: &Element) {
        let values = DRIVE_KEYS.iter().filter_map(|k| el.value_range(k).map(|r| (*k, r))).collect();
        self.joints.insert(name.to_string(), JointAnchor { at: el.at.clone(), values });
    }
}
