//! Attribute values: numbers, vectors and booleans as MJCF writes them, read from an element
//! or from the default class it takes its missing attributes from.

use super::document::Element;
use crate::error::{Error, Result};

/// Where an element's attributes are looked up: the element, then its default class.
pub trait Source {
    fn get(&self, key: &str) -> Option<&str>;
    fn error(&self, message: String) -> Error;
}

impl Source for Element<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.attr(key)
    }
    fn error(&self, message: String) -> Error {
        Element::error(self, message)
    }
}

/// The finite numbers of attribute `key`, or `None` when it is absent.
pub fn vector(src: &dyn Source, key: &str) -> Result<Option<Vec<f64>>> {
    let Some(text) = src.get(key) else { return Ok(None) };
    text.split_ascii_whitespace().map(|w| finite(src, key, text, w)).collect::<Result<Vec<_>>>().map(Some)
}

/// Attribute `key` as exactly `N` finite numbers, or `None` when it is absent (read without
/// an allocation: a model's reading is mostly this).
pub fn numbers<const N: usize>(src: &dyn Source, key: &str) -> Result<Option<[f64; N]>> {
    let Some(text) = src.get(key) else { return Ok(None) };
    let mut out = [0.0; N];
    let mut count = 0;
    for w in text.split_ascii_whitespace() {
        if count < N {
            out[count] = finite(src, key, text, w)?;
        }
        count += 1;
    }
    if count != N {
        return Err(src.error(format!("{key}: {count} numbers, expected {N}")));
    }
    Ok(Some(out))
}

fn finite(src: &dyn Source, key: &str, text: &str, word: &str) -> Result<f64> {
    word.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| src.error(format!("{key}=\"{}\": `{}` is not a finite number", crate::io::printable(text), crate::io::printable(word))))
}

/// Attribute `key` as one finite number, `default` when absent.
pub fn number(src: &dyn Source, key: &str, default: f64) -> Result<f64> {
    Ok(numbers::<1>(src, key)?.map_or(default, |[v]| v))
}

/// Attribute `key` as `true`/`false`, or `None` when absent.
pub fn bool_attr(src: &dyn Source, key: &str) -> Result<Option<bool>> {
    match src.get(key) {
        None => Ok(None),
        Some("true") => Ok(Some(true)),
        Some("false") => Ok(Some(false)),
        Some(v) => Err(src.error(format!("{key}=\"{}\": expected `true` or `false`", crate::io::printable(v)))),
    }
}

/// A `limited` / `actuatorfrclimited` attribute: `true`, `false` or `auto` (`None`).
pub fn limited(src: &dyn Source, key: &str) -> Result<Option<bool>> {
    match src.get(key) {
        None | Some("auto") => Ok(None),
        Some("true") => Ok(Some(true)),
        Some("false") => Ok(Some(false)),
        Some(v) => Err(src.error(format!("{key}=\"{}\": expected `true`, `false` or `auto`", crate::io::printable(v)))),
    }
}
