//! The settings that change how an MJCF's numbers are read: `<compiler>` (angle unit, Euler
//! sequence, automatic limits, where inertias come from, their bounds) and `<option>`
//! (gravity). Every default is MuJoCo's.

use super::document::Element;
use super::values::{bool_attr, numbers};
use crate::error::Result;

/// Where a body's inertia comes from (`<compiler inertiafromgeom>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FromGeom {
    /// From the geoms when the body has no `<inertial>` (MuJoCo's default).
    Auto,
    /// Always from the geoms, an `<inertial>` ignored.
    Always,
    /// Never: a body without `<inertial>` has no mass.
    Never,
}

/// `<compiler>` as it bears on the dynamics.
#[derive(Debug, Clone, PartialEq)]
pub struct Compiler {
    /// Angles (Euler angles, axis-angle, hinge ranges and references) in degrees.
    pub degree: bool,
    /// The Euler sequence: lower case about the moving axes, upper case about the fixed ones.
    pub eulerseq: [u8; 3],
    /// A joint with a `range` is limited unless it says `limited="false"`.
    pub autolimits: bool,
    pub inertia_from_geom: FromGeom,
    /// The geom groups whose geoms count for a body's inertia.
    pub group_range: (i64, i64),
    /// Lower bounds on every moving body's mass and principal inertias.
    pub bound_mass: f64,
    pub bound_inertia: f64,
    /// A body whose principal inertias break the triangle inequality gets their mean.
    pub balance_inertia: bool,
}

impl Default for Compiler {
    fn default() -> Compiler {
        Compiler { degree: true, eulerseq: *b"xyz", autolimits: true, inertia_from_geom: FromGeom::Auto, group_range: (0, 5), bound_mass: 0.0, bound_inertia: 0.0, balance_inertia: false }
    }
}

impl Compiler {
    /// Every `<compiler>` child of `<mujoco>`, read in file order (a later one overrides).
    pub fn read(root: &Element) -> Result<Compiler> {
        let mut c = Compiler::default();
        for el in root.children_named("compiler") {
            c.apply(el)?;
        }
        Ok(c)
    }

    fn apply(&mut self, el: &Element) -> Result<()> {
        if let Some(a) = el.attr("angle") {
            self.degree = match a {
                "degree" => true,
                "radian" => false,
                _ => return Err(el.error(format!("angle=\"{a}\": expected `degree` or `radian`"))),
            };
        }
        if let Some(s) = el.attr("eulerseq") {
            let b = s.as_bytes();
            if b.len() != 3 || !b.iter().all(|c| b"xyzXYZ".contains(c)) {
                return Err(el.error(format!("eulerseq=\"{}\": expected three of x, y, z, X, Y, Z", crate::io::printable(s))));
            }
            self.eulerseq = [b[0], b[1], b[2]];
        }
        if let Some(v) = bool_attr(el, "autolimits")? {
            self.autolimits = v;
        }
        if let Some(a) = el.attr("inertiafromgeom") {
            self.inertia_from_geom = match a {
                "auto" => FromGeom::Auto,
                "true" => FromGeom::Always,
                "false" => FromGeom::Never,
                _ => return Err(el.error(format!("inertiafromgeom=\"{a}\": expected `auto`, `true` or `false`"))),
            };
        }
        if let Some(r) = numbers::<2>(el, "inertiagrouprange")? {
            self.group_range = (r[0] as i64, r[1] as i64);
        }
        if let Some([m]) = numbers::<1>(el, "boundmass")? {
            self.bound_mass = m;
        }
        if let Some([i]) = numbers::<1>(el, "boundinertia")? {
            self.bound_inertia = i;
        }
        if let Some(v) = bool_attr(el, "balanceinertia")? {
            self.balance_inertia = v;
        }
        if el.attr("coordinate").is_some_and(|c| c != "local") {
            return Err(el.error("coordinate=\"global\" is not supported (MuJoCo itself dropped it in 2.3.3); give local coordinates"));
        }
        if let Some([m]) = numbers::<1>(el, "settotalmass")? {
            if m > 0.0 {
                return Err(el.error("settotalmass rescales every body's mass: it is not supported; give the masses"));
            }
        }
        Ok(())
    }
}

/// The gravity of `<option gravity=..>` (MuJoCo's default `0 0 -9.81`), zero when
/// `<option><flag gravity="disable"/>`.
pub fn gravity(root: &Element) -> Result<[f64; 3]> {
    let (mut g, mut disabled) = ([0.0, 0.0, -9.81], false);
    for el in root.children_named("option") {
        if let Some(v) = numbers::<3>(el, "gravity")? {
            g = v;
        }
        for flag in el.children_named("flag") {
            match flag.attr("gravity") {
                Some("disable") => disabled = true,
                Some("enable") | None => {}
                Some(other) => return Err(flag.error(format!("gravity=\"{}\": expected `enable` or `disable`", crate::io::printable(other)))),
            }
        }
    }
    Ok(if disabled { [0.0; 3] } else { g })
}
