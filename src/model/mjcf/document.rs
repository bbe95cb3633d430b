//! The MJCF document: its elements read by roxmltree into an owned tree, every
//! `<include file=..>` replaced by the children of the included file's `<mujoco>`, and every
//! element remembering its file, line and byte range (for messages, and for writing the
//! identified values back into the text).

use crate::error::{Error, Result};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The deepest nesting of elements read: a chain of [`MAX_JOINTS`](crate::model::MAX_JOINTS)
/// bodies, each one level, plus the few levels around them (`mujoco`, `worldbody`, frames).
pub const MAX_MJCF_DEPTH: usize = crate::model::MAX_JOINTS + 24;

/// How deep `<include>` may nest (a cycle is refused at once; this bounds a long chain).
const MAX_INCLUDE_DEPTH: usize = 16;

/// One element: its tag, attributes in file order, children, and where it was written.
#[derive(Debug, Clone)]
pub struct Element {
    pub tag: String,
    pub attrs: Vec<(String, String)>,
    /// The byte range of each attribute's value (inside its quotes), as `attrs`.
    pub values: Vec<Range<usize>>,
    pub children: Vec<Element>,
    pub at: Location,
}

/// Where an element was written: its file, line, and byte range in that file's text.
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    pub file: Arc<PathBuf>,
    pub line: u32,
    pub range: Range<usize>,
}

impl Element {
    /// The attribute `key` as written on this element.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// The byte range of attribute `key`'s value.
    pub fn value_range(&self, key: &str) -> Option<Range<usize>> {
        self.attrs.iter().position(|(k, _)| k == key).map(|i| self.values[i].clone())
    }

    /// The element's children of tag `tag`.
    pub fn children_named<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.tag == tag)
    }

    /// An error about this element: its file, line, tag and name, then `message`.
    pub fn error(&self, message: impl std::fmt::Display) -> Error {
        let name = self.attr("name").map(|n| format!(" name=\"{}\"", crate::io::printable(n))).unwrap_or_default();
        Error::File { path: self.at.file.as_ref().clone(), message: format!("line {}: <{}{name}>: {message}", self.at.line, crate::io::printable(&self.tag)) }
    }
}

/// Read the MJCF file `path` with its includes.
pub fn read(path: &Path) -> Result<(Element, String)> {
    let text = crate::io::bounded::read_text(path, crate::io::bounded::TEXT_LIMIT)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let root = parse(&text, path, &dir, &mut vec![key])?;
    Ok((root, text))
}

/// Parse MJCF text named `file`, its includes resolved against `dir` (MuJoCo's rule: relative
/// to the main file's folder). `stack` holds the files being included, to refuse a cycle.
pub fn parse(text: &str, file: &Path, dir: &Path, stack: &mut Vec<PathBuf>) -> Result<Element> {
    let opts = roxmltree::ParsingOptions { allow_dtd: false, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| Error::File { path: file.to_path_buf(), message: format!("the MJCF does not parse as XML: {e}") })?;
    let root = doc.root_element();
    let file_arc = Arc::new(file.to_path_buf());
    if root.tag_name().name() != "mujoco" {
        return Err(Error::File { path: file.to_path_buf(), message: format!("the root element is <{}>, an MJCF file's is <mujoco>", crate::io::printable(root.tag_name().name())) });
    }
    let mut ctx = Context { file: file_arc, dir, stack };
    element(&doc, root, 0, &mut ctx)
}

/// What every element of one file shares while it is read.
struct Context<'a> {
    file: Arc<PathBuf>,
    dir: &'a Path,
    stack: &'a mut Vec<PathBuf>,
}

/// One element and its children (includes spliced in); text and comments are dropped.
fn element(doc: &roxmltree::Document, node: roxmltree::Node, depth: usize, ctx: &mut Context) -> Result<Element> {
    let range = node.range();
    let at = Location { file: ctx.file.clone(), line: doc.text_pos_at(range.start).row, range };
    let tag = node.tag_name().name().to_string();
    if depth > MAX_MJCF_DEPTH {
        return Err(Error::File { path: ctx.file.as_ref().clone(), message: format!("line {}: <{}>: elements nest deeper than {MAX_MJCF_DEPTH} levels", at.line, crate::io::printable(&tag)) });
    }
    let attrs = node.attributes().map(|a| (a.name().to_string(), a.value().to_string())).collect();
    let values = node.attributes().map(|a| a.range_value()).collect();
    let mut out = Element { tag, attrs, values, children: Vec::new(), at };
    for child in node.children().filter(|c| c.is_element()) {
        if child.tag_name().name() == "include" {
            let inc = element(doc, child, depth + 1, ctx)?;
            out.children.extend(include(&inc, ctx)?.children);
        } else {
            out.children.push(element(doc, child, depth + 1, ctx)?);
        }
    }
    Ok(out)
}

/// The root of the file an `<include file=..>` names, read with its own includes.
fn include(inc: &Element, ctx: &mut Context) -> Result<Element> {
    let name = inc.attr("file").ok_or_else(|| inc.error("an <include> needs `file`"))?;
    let path = ctx.dir.join(name);
    let key = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
    if ctx.stack.contains(&key) {
        return Err(inc.error(format!("`{}` includes itself (through {})", crate::io::printable(name), ctx.stack.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" -> "))));
    }
    if ctx.stack.len() >= MAX_INCLUDE_DEPTH {
        return Err(inc.error(format!("includes nest deeper than {MAX_INCLUDE_DEPTH} files")));
    }
    let text = crate::io::bounded::read_text(&path, crate::io::bounded::TEXT_LIMIT).map_err(|e| inc.error(format!("cannot read the included file: {e}")))?;
    ctx.stack.push(key);
    let root = parse(&text, &path, ctx.dir, ctx.stack);
    ctx.stack.pop();
    root
}
