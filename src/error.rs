//! One error type for the library: every message names the file, field, column or
//! quantity at fault, so that a user can fix the input without reading the source.

use std::path::PathBuf;

/// Errors raised by idim. Each variant carries enough context to act on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model, config or scenario file could not be read or parsed.
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },

    /// A model (or config) is structurally invalid.
    #[error("invalid model{}: {message}", context_suffix(.path))]
    Model {
        path: Option<PathBuf>,
        message: String,
    },

    /// Tabular data (CSV, MAT) is missing a column or holds bad values.
    #[error("{source_name}: {message}")]
    Data {
        source_name: String,
        message: String,
    },

    /// A numerical problem: rank deficiency, singular matrix, divergence.
    #[error("{0}")]
    Numerical(String),

    /// A setting has an invalid value.
    #[error("invalid setting `{key}`: {message}")]
    Setting { key: String, message: String },

    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

fn context_suffix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!(" in {}", p.display()),
        None => String::new(),
    }
}

impl Error {
    pub fn model(message: impl Into<String>) -> Self {
        Error::Model {
            path: None,
            message: message.into(),
        }
    }
    pub fn data(source_name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Data {
            source_name: source_name.into(),
            message: message.into(),
        }
    }
    pub fn numerical(message: impl Into<String>) -> Self {
        Error::Numerical(message.into())
    }
    pub fn setting(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Setting {
            key: key.into(),
            message: message.into(),
        }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
    /// Name the config (or scenario) file an error was found in: its parse errors and
    /// invalid settings then say which file they are about.
    pub fn in_config(self, file: &std::path::Path) -> Self {
        match self {
            Error::File { path, message } if path.as_os_str().to_string_lossy().starts_with('<') => Error::File { path: file.to_path_buf(), message },
            Error::Setting { key, message } => Error::File { path: file.to_path_buf(), message: format!("invalid setting `{key}`: {message}") },
            other => other.in_file(file),
        }
    }
    /// Put a setting's key under the table `prefix` (`trajectory` read in `[closed_loop]`
    /// becomes `closed_loop.trajectory`).
    pub fn in_key(self, prefix: &str) -> Self {
        match self {
            Error::Setting { key, message } if !key.starts_with(prefix) => Error::Setting { key: format!("{prefix}.{key}"), message },
            other => other,
        }
    }
    /// Attach a file path to a model error that has none.
    pub fn in_file(self, file: impl Into<PathBuf>) -> Self {
        match self {
            Error::Model { path: None, message } => Error::Model {
                path: Some(file.into()),
                message,
            },
            other => other,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
