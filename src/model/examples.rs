//! Example models compiled into the binary, so that the tool runs without any file.

use super::{model_from_toml_str, Model};
use crate::error::Result;

/// `(name, TOML text)` of the shipped examples.
pub const EXAMPLES: [(&str, &str); 4] = [
    ("tx40", include_str!("../../examples/tx40/model.toml")),
    ("planar2", include_str!("../../examples/planar2/model.toml")),
    ("emps", include_str!("../../examples/emps/model.toml")),
    ("emps-paper", include_str!("../../examples/emps/paper-plant.toml")),
];

/// A built-in example model by name (`tx40`, `planar2`, `emps`, `emps-paper`).
pub fn example_model(name: &str) -> Option<Result<Model>> {
    EXAMPLES.iter().find(|(n, _)| *n == name).map(|(_, text)| model_from_toml_str(text))
}

/// Whether `name` is a built-in example.
pub fn is_example(name: &str) -> bool {
    EXAMPLES.iter().any(|(n, _)| *n == name)
}

/// The names of the built-in examples.
pub fn names() -> Vec<&'static str> {
    EXAMPLES.iter().map(|(n, _)| *n).collect()
}
