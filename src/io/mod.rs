//! Data files: tables of named columns (CSV) and joint trajectories.

pub mod bounded;
pub mod mat;
mod table;
mod trajectory;

pub use mat::{MatFile, MatVar};
pub use table::Table;
pub use trajectory::JointTrajectory;

/// Text as XML and HTML hold it, in elements and in quoted attributes: `&`, `<`, `>`, `"`
/// escaped.
pub fn escape_markup(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A name read from a file as it may be printed: control characters and escape sequences
/// shown escaped (`\u{1b}`), not sent to the terminal.
pub fn printable(name: &str) -> String {
    if name.chars().any(|c| c.is_control()) {
        name.chars().flat_map(|c| if c.is_control() { c.escape_default().collect::<Vec<_>>() } else { vec![c] }).collect()
    } else {
        name.to_string()
    }
}
