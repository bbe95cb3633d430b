//! The MJCF document: its elements read by roxmltree into a tree that borrows the file's text
//! (names and values are slices of it; an `<include>`d file's elements own theirs), every
//! `<include file=..>` replaced by the children of the included file's `<mujoco>`, and every
//! element remembering its file, line and byte range (for messages, and for writing the
//! identified values back into the text).

use crate::error::{Error, Result};
use std::borrow::Cow;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The deepest nesting of elements read: a chain of [`MAX_JOINTS`](crate::model::MAX_JOINTS)
/// bodies, each one level, plus the few levels around them (`mujoco`, `worldbody`, frames).
pub const MAX_MJCF_DEPTH: usize = crate::model::MAX_JOINTS + 24;

/// Sections of `<mujoco>` whose contents the dynamics never read: kept as empty elements
/// (their text is kept as written when the model is written back).
const UNREAD_SECTIONS: [&str; 11] = ["asset", "actuator", "sensor", "contact", "keyframe", "visual", "statistic", "extension", "custom", "size", "deformable"];

/// Elements of a body the dynamics never read: left out of the tree.
const UNREAD_ELEMENTS: [&str; 3] = ["site", "camera", "light"];

/// How deep `<include>` may nest (a cycle is refused at once; this bounds a long chain).
const MAX_INCLUDE_DEPTH: usize = 16;

/// One element: its tag, attributes in file order, children, and where it was written.
#[derive(Debug, Clone)]
pub struct Element<'t> {
    pub tag: Cow<'t, str>,
    pub attrs: Vec<Attr<'t>>,
    pub children: Vec<Element<'t>>,
    pub at: Location,
}

/// One attribute: its name, its value (entities decoded), and the byte range of the value
/// as written (inside its quotes).
#[derive(Debug, Clone)]
pub struct Attr<'t> {
    pub key: Cow<'t, str>,
    pub value: Cow<'t, str>,
    pub range: Range<usize>,
}

/// Where an element was written: its file, that file's text, and its byte range in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    pub file: Arc<PathBuf>,
    pub text: Arc<str>,
    pub range: Range<usize>,
}

impl Location {
    /// The line the element starts on (counted when a message needs it: counting for every
    /// element as it is read costs the square of the file's length).
    pub fn line(&self) -> usize {
        1 + self.text.as_bytes()[..self.range.start].iter().filter(|b| **b == b'\n').count()
    }
}

impl<'t> Element<'t> {
    /// The attribute `key` as written on this element.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|a| a.key == key).map(|a| &*a.value)
    }

    /// The byte range of attribute `key`'s value.
    pub fn value_range(&self, key: &str) -> Option<Range<usize>> {
        self.attrs.iter().find(|a| a.key == key).map(|a| a.range.clone())
    }

    /// The element's children of tag `tag`.
    pub fn children_named<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Element<'t>> + 'a {
        self.children.iter().filter(move |c| c.tag == tag)
    }

    /// The element with every name and value owned (for an included file's text, which does
    /// not outlive its reading).
    fn into_owned(self) -> Element<'static> {
        let own = |c: Cow<'t, str>| Cow::Owned(c.into_owned());
        Element {
            tag: own(self.tag),
            attrs: self.attrs.into_iter().map(|a| Attr { key: own(a.key), value: own(a.value), range: a.range }).collect(),
            children: self.children.into_iter().map(Element::into_owned).collect(),
            at: self.at,
        }
    }

    /// An error about this element: its file, line, tag and name, then `message`.
    pub fn error(&self, message: impl std::fmt::Display) -> Error {
        let name = self.attr("name").map(|n| format!(" name=\"{}\"", crate::io::printable(n))).unwrap_or_default();
        Error::File { path: self.at.file.as_ref().clone(), message: format!("line {}: <{}{name}>: {message}", self.at.line(), crate::io::printable(&self.tag)) }
    }
}

/// Read the MJCF file `path` with its includes.
pub fn read(path: &Path) -> Result<String> {
    crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)
}

/// The file `path` itself, as the include stack starts from it (its includes are paths
/// joined to its folder).
pub fn stack_of(path: &Path) -> Vec<PathBuf> {
    vec![path.components().collect()]
}

/// Parse MJCF text named `file`, its includes resolved against `dir` (MuJoCo's rule: relative
/// to the main file's folder). `stack` holds the files being included, to refuse a cycle.
pub fn parse<'t>(text: &'t str, file: &Path, dir: &Path, stack: &mut Vec<PathBuf>) -> Result<Element<'t>> {
    let opts = roxmltree::ParsingOptions { allow_dtd: false, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| Error::File { path: file.to_path_buf(), message: format!("the MJCF does not parse as XML: {e}") })?;
    let root = doc.root_element();
    let file_arc = Arc::new(file.to_path_buf());
    if root.tag_name().name() != "mujoco" {
        return Err(Error::File { path: file.to_path_buf(), message: format!("the root element is <{}>, an MJCF file's is <mujoco>", crate::io::printable(root.tag_name().name())) });
    }
    let mut ctx = Context { file: file_arc, text: Arc::from(text), dir, stack };
    element(root, &mut ctx)
}

/// What every element of one file shares while it is read.
struct Context<'a> {
    file: Arc<PathBuf>,
    text: Arc<str>,
    dir: &'a Path,
    stack: &'a mut Vec<PathBuf>,
}

/// One element and its children (includes spliced in); text and comments are dropped. Built
/// from a stack of the elements still open, not by recursion: bodies nest as deep as the
/// robot's chain is long.
fn element<'t>(root: roxmltree::Node<'_, 't>, ctx: &mut Context) -> Result<Element<'t>> {
    let mut open = vec![(shallow(root, 0, ctx)?, root.children())];
    loop {
        let depth = open.len();
        let (parent, children) = open.last_mut().expect("the root stays open until the end");
        match children.next() {
            Some(child) if !child.is_element() || UNREAD_ELEMENTS.contains(&child.tag_name().name()) => {}
            Some(child) if child.tag_name().name() == "include" => {
                let inc = shallow(child, depth, ctx)?;
                parent.children.extend(include(&inc, ctx)?.children);
            }
            Some(child) => {
                let el = shallow(child, depth, ctx)?;
                if depth == 1 && UNREAD_SECTIONS.contains(&&*el.tag) {
                    parent.children.push(el);
                } else {
                    open.push((el, child.children()));
                }
            }
            None => {
                let (done, _) = open.pop().expect("an open element");
                match open.last_mut() {
                    Some((parent, _)) => parent.children.push(done),
                    None => return Ok(done),
                }
            }
        }
    }
}

/// One element's tag, attributes and place, without its children; refused deeper than
/// [`MAX_MJCF_DEPTH`].
fn shallow<'t>(node: roxmltree::Node<'_, 't>, depth: usize, ctx: &Context) -> Result<Element<'t>> {
    let range = node.range();
    let at = Location { file: ctx.file.clone(), text: ctx.text.clone(), range };
    let tag = Cow::Borrowed(node.tag_name().name());
    if depth > MAX_MJCF_DEPTH {
        return Err(Error::File { path: ctx.file.as_ref().clone(), message: format!("line {}: <{}>: elements nest deeper than {MAX_MJCF_DEPTH} levels", at.line(), crate::io::printable(&tag)) });
    }
    let attrs = node
        .attributes()
        .map(|a| {
            let value = match a.value_storage() {
                roxmltree::StringStorage::Borrowed(v) => Cow::Borrowed(*v),
                roxmltree::StringStorage::Owned(v) => Cow::Owned(v.to_string()),
            };
            Attr { key: Cow::Borrowed(a.name()), value, range: a.range_value() }
        })
        .collect();
    Ok(Element { tag, attrs, children: Vec::new(), at })
}

/// The root of the file an `<include file=..>` names, read with its own includes.
fn include(inc: &Element, ctx: &mut Context) -> Result<Element<'static>> {
    let name = inc.attr("file").ok_or_else(|| inc.error("an <include> needs `file`"))?;
    let path = ctx.dir.join(name);
    // Compared as written (`a/../b.xml` and `b.xml` differ): canonicalising costs a system call
    // per path component, and a cycle written two ways still ends at MAX_INCLUDE_DEPTH.
    let key: PathBuf = path.components().collect();
    if ctx.stack.contains(&key) {
        return Err(inc.error(format!("`{}` includes itself (through {})", crate::io::printable(name), ctx.stack.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" -> "))));
    }
    if ctx.stack.len() >= MAX_INCLUDE_DEPTH {
        return Err(inc.error(format!("includes nest deeper than {MAX_INCLUDE_DEPTH} files")));
    }
    let text = crate::io::bounded::read_text(&path, crate::io::bounded::TEXT_LIMIT).map_err(|e| inc.error(format!("cannot read the included file: {e}")))?;
    ctx.stack.push(key);
    let root = parse(&text, &path, ctx.dir, ctx.stack).map(Element::into_owned);
    ctx.stack.pop();
    root
}
