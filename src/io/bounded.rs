//! Reading files whose size the user does not control: a model or config the size of a disk,
//! `/dev/zero`, a sparse file of NUL bytes. Whole-file reads stop at a stated limit, and
//! streamed CSV text refuses a NUL byte or a line no log has, before memory runs out (an
//! allocation failure aborts the process; Rust cannot report it as an error).

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The most a model, config or scenario file may hold (a 20 000-link URDF is 5 MB).
pub const TEXT_LIMIT: u64 = 256 << 20;
/// The most a MAT file may hold: its variables are read into memory whole.
pub const MAT_LIMIT: u64 = 4 << 30;
/// The most a CSV log may hold: its numbers are held in memory as `f64`, up to four times the
/// text's size (an hour at 1 kHz of 7 joints' positions and torques is about 1 GB of text).
pub const CSV_LIMIT: u64 = 4 << 30;
/// The longest line a CSV log may have (a header of 10 000 columns is 100 kB).
pub const LINE_LIMIT: usize = 4 << 20;

/// The bytes of `path`, refused by name when there are more than `limit`.
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>> {
    read_limited(path, limit, |f| Box::new(f))
}

/// The text of `path` (UTF-8), refused by name beyond `limit` bytes or at a NUL byte (which
/// no text file holds: `/dev/zero`, a sparse file's holes, binary data).
pub fn read_text(path: &Path, limit: u64) -> Result<String> {
    let bytes = read_limited(path, limit, |f| Box::new(TextGuard::text(f)))?;
    String::from_utf8(bytes).map_err(|e| Error::data(path.display().to_string(), format!("not UTF-8 text (byte {} of the file)", e.utf8_error().valid_up_to())))
}

/// `path` opened, refused by name when it is a regular file of more than `limit` bytes (a
/// device or a pipe does not say its size: its reader counts); `what` says what the limit is
/// ("of this kind of file").
pub fn open_within(path: &Path, limit: u64, what: &str) -> Result<std::fs::File> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    match file.metadata() {
        Ok(m) if m.is_file() && m.len() > limit => Err(too_big(path, limit, what)),
        _ => Ok(file),
    }
}

fn too_big(path: &Path, limit: u64, what: &str) -> Error {
    Error::data(path.display().to_string(), format!("the file holds more than {} MiB, the most idim reads {what}", limit >> 20))
}

fn read_limited(path: &Path, limit: u64, wrap: impl FnOnce(std::fs::File) -> Box<dyn Read>) -> Result<Vec<u8>> {
    let file = open_within(path, limit, "of this kind of file")?;
    let mut bytes = Vec::new();
    wrap(file).take(limit + 1).read_to_end(&mut bytes).map_err(|e| match e.kind() {
        std::io::ErrorKind::InvalidData => Error::data(path.display().to_string(), e.to_string()),
        _ => Error::io(path, e),
    })?;
    if bytes.len() as u64 > limit {
        return Err(too_big(path, limit, "of this kind of file"));
    }
    Ok(bytes)
}

/// A reader of text that fails, instead of letting a parser buffer without end, on a
/// NUL byte (binary data, or a sparse file's holes), and for CSV logs on a line longer than
/// [`LINE_LIMIT`] or text beyond [`CSV_LIMIT`].
pub struct TextGuard<R> {
    inner: R,
    line: usize,
    line_limit: usize,
    total: u64,
    total_limit: u64,
}

impl<R: Read> TextGuard<R> {
    /// A guard for CSV logs: NUL bytes, lines beyond [`LINE_LIMIT`] and text beyond
    /// [`CSV_LIMIT`] refused.
    pub fn new(inner: R) -> TextGuard<R> {
        TextGuard { inner, line: 0, line_limit: LINE_LIMIT, total: 0, total_limit: CSV_LIMIT }
    }

    /// A guard for whole text files (their size bounded by the caller): NUL bytes refused.
    fn text(inner: R) -> TextGuard<R> {
        TextGuard { inner, line: 0, line_limit: usize::MAX, total: 0, total_limit: u64::MAX }
    }
}

impl<R: Read> Read for TextGuard<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let chunk = &buf[..n];
        if chunk.contains(&0) {
            return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, "a NUL byte: binary data, not text"));
        }
        self.line = match chunk.iter().rposition(|&b| b == b'\n') {
            Some(i) => n - i - 1,
            None => self.line + n,
        };
        self.total += n as u64;
        if self.total > self.total_limit {
            return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("more than {} GiB of text, the most idim reads as a log", self.total_limit >> 30)));
        }
        if self.line > self.line_limit {
            return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("a line longer than {} MiB: not a CSV log", self.line_limit >> 20)));
        }
        Ok(n)
    }
}
