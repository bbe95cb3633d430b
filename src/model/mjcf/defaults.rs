//! `<default>` classes: each class's `<joint>` and `<geom>` attributes, merged over its
//! parent class's, and the lookup an element's missing attribute goes through (its `class`,
//! else the nearest enclosing `childclass`, else `main`).

use super::document::Element;
use super::values::Source;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// The attributes one class gives to the element kinds the dynamics read.
#[derive(Debug, Clone, Default)]
pub struct Class {
    joint: Vec<(String, String)>,
    geom: Vec<(String, String)>,
}

/// Every class of the file by name (`main` for the top-level `<default>`).
#[derive(Debug, Clone)]
pub struct Defaults {
    classes: HashMap<String, Class>,
}

/// The element kinds that take defaults here.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    Joint,
    Geom,
}

impl Defaults {
    /// The classes of every top-level `<default>` (they all define `main`, a later one
    /// overriding an earlier one's attributes) and their nested classes.
    pub fn read(root: &Element) -> Result<Defaults> {
        let mut d = Defaults { classes: HashMap::from([("main".to_string(), Class::default())]) };
        for el in root.children_named("default") {
            if let Some(c) = el.attr("class").filter(|c| *c != "main") {
                return Err(el.error(format!("the top-level <default> is class `main`, not `{}`", crate::io::printable(c))));
            }
            let main = d.classes["main"].clone();
            d.class_tree(el, "main", main)?;
        }
        Ok(d)
    }

    /// Class `name` from `el` over `inherited`, then its nested classes.
    fn class_tree(&mut self, el: &Element, name: &str, inherited: Class) -> Result<()> {
        let mut class = inherited;
        for child in &el.children {
            match child.tag.as_str() {
                "joint" => merge(&mut class.joint, &child.attrs),
                "geom" => merge(&mut class.geom, &child.attrs),
                _ => {}
            }
        }
        self.classes.insert(name.to_string(), class.clone());
        for sub in el.children_named("default") {
            let sub_name = sub.attr("class").ok_or_else(|| sub.error("a nested <default> needs `class`"))?;
            if self.classes.contains_key(sub_name) {
                return Err(sub.error(format!("class `{}` is defined twice", crate::io::printable(sub_name))));
            }
            self.class_tree(sub, sub_name, class.clone())?;
        }
        Ok(())
    }

    /// `el` with the attributes of its class: its own `class`, else `active` (the nearest
    /// enclosing `childclass`, `main` at the top).
    pub fn resolve<'a>(&'a self, el: &'a Element, kind: Kind, active: &'a str) -> Result<WithClass<'a>> {
        let name = el.attr("class").unwrap_or(active);
        let class = self.classes.get(name).ok_or_else(|| el.error(format!("class `{}` is not defined by any <default>", crate::io::printable(name))))?;
        let attrs = match kind {
            Kind::Joint => &class.joint,
            Kind::Geom => &class.geom,
        };
        Ok(WithClass { el, class: attrs, class_name: name })
    }

    /// Whether class `name` exists (for a `childclass`).
    pub fn check_class(&self, el: &Element, name: &str) -> Result<()> {
        if self.classes.contains_key(name) {
            Ok(())
        } else {
            Err(el.error(format!("childclass `{}` is not defined by any <default>", crate::io::printable(name))))
        }
    }
}

fn merge(into: &mut Vec<(String, String)>, attrs: &[(String, String)]) {
    for (k, v) in attrs {
        match into.iter_mut().find(|(key, _)| key == k) {
            Some(slot) => slot.1 = v.clone(),
            None => into.push((k.clone(), v.clone())),
        }
    }
}

/// An element whose missing attributes come from its class.
pub struct WithClass<'a> {
    pub el: &'a Element,
    class: &'a [(String, String)],
    class_name: &'a str,
}

impl Source for WithClass<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.el.attr(key).or_else(|| self.class.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str()))
    }
    fn error(&self, message: String) -> Error {
        if self.el.attr("class").is_some() || self.class_name != "main" {
            self.el.error(format!("{message} (class `{}`)", crate::io::printable(self.class_name)))
        } else {
            self.el.error(message)
        }
    }
}
