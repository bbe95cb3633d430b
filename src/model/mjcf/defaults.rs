//! `<default>` classes: each class's `<joint>` and `<geom>` attributes, merged over its
//! parent class's, and the lookup an element's missing attribute goes through (its `class`,
//! else the nearest enclosing `childclass`, else `main`).

use super::document::Element;
use super::values::Source;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// The attributes one class gives to the element kinds the dynamics read (borrowed from the
/// document).
#[derive(Debug, Clone, Default)]
pub struct Class<'a> {
    joint: Vec<(&'a str, &'a str)>,
    geom: Vec<(&'a str, &'a str)>,
}

/// Every class of the file by name (`main` for the top-level `<default>`).
#[derive(Debug, Clone)]
pub struct Defaults<'a> {
    classes: HashMap<&'a str, Class<'a>>,
}

/// The element kinds that take defaults here.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    Joint,
    Geom,
}

impl<'a> Defaults<'a> {
    /// The classes of every top-level `<default>` (they all define `main`, a later one
    /// overriding an earlier one's attributes) and their nested classes.
    pub fn read(root: &'a Element<'a>) -> Result<Defaults<'a>> {
        let mut d = Defaults { classes: HashMap::from([("main", Class::default())]) };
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
    fn class_tree(&mut self, el: &'a Element<'a>, name: &'a str, inherited: Class<'a>) -> Result<()> {
        let mut class = inherited;
        for child in &el.children {
            match &*child.tag {
                "joint" => merge(&mut class.joint, &child.attrs),
                "geom" => merge(&mut class.geom, &child.attrs),
                _ => {}
            }
        }
        self.classes.insert(name, class.clone());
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
    pub fn resolve<'b>(&'b self, el: &'b Element<'b>, kind: Kind, active: &'b str) -> Result<WithClass<'b>> {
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

fn merge<'a>(into: &mut Vec<(&'a str, &'a str)>, attrs: &'a [super::document::Attr<'a>]) {
    for a in attrs {
        match into.iter_mut().find(|(key, _)| *key == a.key) {
            Some(slot) => slot.1 = &a.value,
            None => into.push((&a.key, &a.value)),
        }
    }
}

/// An element whose missing attributes come from its class.
pub struct WithClass<'a> {
    pub el: &'a Element<'a>,
    class: &'a [(&'a str, &'a str)],
    class_name: &'a str,
}

impl Source for WithClass<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.el.attr(key).or_else(|| self.class.iter().find(|(k, _)| *k == key).map(|(_, v)| *v))
    }
    fn error(&self, message: String) -> Error {
        if self.el.attr("class").is_some() || self.class_name != "main" {
            self.el.error(format!("{message} (class `{}`)", crate::io::printable(self.class_name)))
        } else {
            self.el.error(message)
        }
    }
}
