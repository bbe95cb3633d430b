//! Naming a robot: a model file (TOML) or a built-in example, resolved in one place for the
//! command line, identification configs and simulation scenarios alike.

use super::{examples, load_model, Model};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Where a model comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelSource {
    /// A model file.
    File(PathBuf),
    /// A built-in example by name (`tx40`, `planar2`, `emps`, `emps-paper`).
    Example(String),
}

impl ModelSource {
    /// The model named by `text` as written in a file or on the command line: a path
    /// relative to `base_dir` (the config file's folder, or the working directory) when such
    /// a file exists, else a built-in example of that name, else that path (whose loading
    /// then fails with a message naming both possibilities).
    pub fn parse(text: &str, base_dir: &Path) -> ModelSource {
        let p = Path::new(text);
        let joined = if p.is_relative() { base_dir.join(p) } else { p.to_path_buf() };
        if !joined.exists() && p.components().count() == 1 && examples::is_example(text) {
            return ModelSource::Example(text.to_string());
        }
        ModelSource::File(joined)
    }

    /// Load the model.
    pub fn load(&self) -> Result<Model> {
        match self {
            ModelSource::Example(name) => examples::example_model(name).unwrap_or_else(|| Err(unknown(Path::new(name)))),
            ModelSource::File(p) if !p.exists() => Err(unknown(p)),
            ModelSource::File(p) => load_model(p),
        }
    }

    /// As shown to a user: the path or the example's name.
    pub fn display(&self) -> String {
        match self {
            ModelSource::File(p) => p.display().to_string(),
            ModelSource::Example(n) => format!("{n} (built-in)"),
        }
    }
}

/// A missing file (an I/O error of kind `NotFound`, which Python raises as
/// `FileNotFoundError`) that is not a built-in name either.
fn unknown(p: &Path) -> Error {
    Error::io(p, std::io::Error::new(std::io::ErrorKind::NotFound, format!("no such file (and not a built-in example: {})", examples::names().join(", "))))
}

/// A model name as written in a TOML file; configs resolve it with [`ModelSource::parse`]
/// against their own folder once loaded.
impl<'de> serde::Deserialize<'de> for ModelSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<ModelSource, D::Error> {
        let s = String::deserialize(d)?;
        Ok(ModelSource::File(PathBuf::from(s)))
    }
}

impl serde::Serialize for ModelSource {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            ModelSource::File(p) => s.serialize_str(&p.display().to_string()),
            ModelSource::Example(n) => s.serialize_str(n),
        }
    }
}

impl ModelSource {
    /// A name read from a file (see the `Deserialize` impl), resolved against `base_dir`.
    pub fn resolved(&self, base_dir: &Path) -> ModelSource {
        match self {
            ModelSource::File(p) => ModelSource::parse(&p.display().to_string(), base_dir),
            other => other.clone(),
        }
    }
}
