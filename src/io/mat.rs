//! A reader for MATLAB 5.0 MAT-files (level 5; compressed or not): numeric arrays and
//! scalars, as written by MATLAB's `save`.
//!
//! Hand-written (over flate2) because the MAT crates measured here either fail on int32 or
//! char arrays (`matfile`, `mat5`) or are at an early 0.1 release; this reader covers what
//! idim needs (real numeric matrices of any class, skipping everything else) with errors that
//! name the file and the variable. Version 7.3 files (HDF5) are refused with a message.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// A real numeric variable, converted to `f64`, with its MATLAB dimensions (column-major).
#[derive(Debug, Clone)]
pub struct MatVar {
    pub name: String,
    pub dims: Vec<usize>,
    pub data: Vec<f64>,
}

/// The numeric variables of a MAT-file.
#[derive(Debug, Clone)]
pub struct MatFile {
    pub source: String,
    pub vars: Vec<MatVar>,
}

/// The most a MAT-file's compressed elements may inflate to, together (1 GiB): a real log of
/// 45 000 rows and 12 channels holds 4 MB; a crafted 1 MB file reached 1.1 GB.
pub const MAX_INFLATED: usize = 1 << 30;

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    swap: bool,
}

impl<'a> Cursor<'a> {
    fn u32(&mut self) -> Option<u32> {
        let b: [u8; 4] = self.buf.get(self.pos..self.pos + 4)?.try_into().ok()?;
        self.pos += 4;
        Some(if self.swap { u32::from_be_bytes(b) } else { u32::from_le_bytes(b) })
    }
    /// A data element tag: (type, size, small-element payload if packed in the tag).
    fn tag(&mut self) -> Option<(u32, usize, bool)> {
        let first = self.u32()?;
        if first >> 16 != 0 {
            // Small data element: type in the low 16 bits, size in the high 16 bits.
            Some((first & 0xffff, (first >> 16) as usize, true))
        } else {
            let size = self.u32()? as usize;
            Some((first, size, false))
        }
    }
    fn take(&mut self, size: usize, small: bool) -> Option<&'a [u8]> {
        let s = self.buf.get(self.pos..self.pos + size)?;
        let padded = if small { 4 } else { size.div_ceil(8) * 8 };
        self.pos += padded;
        Some(s)
    }
    /// Compressed elements are not padded to 8 bytes.
    fn take_unpadded(&mut self, size: usize) -> Option<&'a [u8]> {
        let s = self.buf.get(self.pos..self.pos + size)?;
        self.pos += size;
        Some(s)
    }
}

fn numbers(kind: u32, bytes: &[u8], swap: bool) -> Option<Vec<f64>> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            bytes
                .chunks_exact($n)
                .map(|c| {
                    let a: [u8; $n] = c.try_into().unwrap();
                    (if swap { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
                })
                .collect()
        };
    }
    Some(match kind {
        MI_INT8 => bytes.iter().map(|&b| b as i8 as f64).collect(),
        MI_UINT8 => bytes.iter().map(|&b| b as f64).collect(),
        MI_INT16 => conv!(i16, 2),
        MI_UINT16 => conv!(u16, 2),
        MI_INT32 => conv!(i32, 4),
        MI_UINT32 => conv!(u32, 4),
        MI_SINGLE => conv!(f32, 4),
        MI_DOUBLE => conv!(f64, 8),
        MI_INT64 => conv!(i64, 8),
        MI_UINT64 => conv!(u64, 8),
        _ => return None,
    })
}

/// Parse one miMATRIX element body; `None` for classes we skip (struct, cell, char...).
fn matrix(body: &[u8], swap: bool) -> std::result::Result<Option<MatVar>, String> {
    let mut c = Cursor { buf: body, pos: 0, swap };
    let bad = || "truncated matrix element".to_string();
    let (_, fsize, fsmall) = c.tag().ok_or_else(bad)?;
    let flags = c.take(fsize, fsmall).ok_or_else(bad)?;
    let flags0 = u32::from_le_bytes(flags.get(0..4).ok_or_else(bad)?.try_into().unwrap());
    let flags0 = if swap { flags0.swap_bytes() } else { flags0 };
    let class = flags0 & 0xff;
    let complex = flags0 & 0x0800 != 0;
    let (dk, dsize, dsmall) = c.tag().ok_or_else(bad)?;
    let dims: Vec<usize> = numbers(dk, c.take(dsize, dsmall).ok_or_else(bad)?, swap)
        .ok_or_else(bad)?
        .into_iter()
        .map(|d| d as usize)
        .collect();
    let (_, nsize, nsmall) = c.tag().ok_or_else(bad)?;
    let name = String::from_utf8_lossy(c.take(nsize, nsmall).ok_or_else(bad)?).into_owned();
    // Numeric classes: 6 double, 7 single, 8..15 integers. Others are skipped.
    if !(6..=15).contains(&class) {
        return Ok(None);
    }
    let (rk, rsize, rsmall) = c.tag().ok_or_else(bad)?;
    let data = numbers(rk, c.take(rsize, rsmall).ok_or_else(bad)?, swap)
        .ok_or_else(|| format!("variable `{name}`: unsupported storage type {rk}"))?;
    if complex {
        return Err(format!("variable `{name}` is complex; only real data is supported"));
    }
    if data.len() != dims.iter().product::<usize>() {
        return Err(format!("variable `{name}`: {} values for dimensions {:?}", data.len(), dims));
    }
    Ok(Some(MatVar { name, dims, data }))
}

impl MatFile {
    pub fn read(path: impl AsRef<Path>) -> Result<MatFile> {
        let path = path.as_ref();
        let bytes = super::bounded::read_bytes(path, super::bounded::MAT_LIMIT)?;
        Self::parse(&bytes, &path.display().to_string())
    }

    pub fn parse(bytes: &[u8], source: &str) -> Result<MatFile> {
        let err = |m: String| Error::data(source, m);
        if bytes.len() < 128 {
            return Err(err("not a MAT-file: shorter than the 128-byte header".into()));
        }
        let text = String::from_utf8_lossy(&bytes[..116]);
        if bytes.starts_with(b"\x89HDF") || text.contains("MATLAB 7.3") {
            return Err(err("MATLAB v7.3 (HDF5) files are not supported; save with `-v7` or `-v6`".into()));
        }
        if !text.starts_with("MATLAB 5.0 MAT-file") {
            return Err(err("not a MATLAB 5.0 MAT-file (header text missing)".into()));
        }
        let swap = match &bytes[126..128] {
            b"IM" => false,
            b"MI" => true,
            _ => return Err(err("bad endian indicator in the MAT-file header".into())),
        };
        let mut vars: Vec<MatVar> = Vec::new();
        let mut total_inflated = 0usize;
        let mut c = Cursor { buf: bytes, pos: 128, swap };
        while c.pos + 8 <= bytes.len() {
            let (kind, size, small) = c.tag().ok_or_else(|| err("truncated data element".into()))?;
            let body = if kind == MI_COMPRESSED { c.take_unpadded(size) } else { c.take(size, small) }
                .ok_or_else(|| err("truncated data element".into()))?;
            let inflated;
            let (kind, body) = if kind == MI_COMPRESSED {
                let mut out = Vec::new();
                let room = MAX_INFLATED.saturating_sub(total_inflated);
                flate2::read::ZlibDecoder::new(body)
                    .take(room as u64 + 1)
                    .read_to_end(&mut out)
                    .map_err(|e| err(format!("corrupt compressed element: {e}")))?;
                if out.len() > room {
                    return Err(err(format!("compressed data inflates past {} MB: refused (a bound against files built to exhaust memory)", MAX_INFLATED >> 20)));
                }
                total_inflated += out.len();
                inflated = out;
                let mut inner = Cursor { buf: &inflated, pos: 0, swap };
                let (k, s, sm) = inner.tag().ok_or_else(|| err("empty compressed element".into()))?;
                (k, inner.take(s, sm).ok_or_else(|| err("truncated compressed element".into()))?)
            } else {
                (kind, body)
            };
            if kind == MI_MATRIX {
                if let Some(v) = matrix(body, swap).map_err(err)? {
                    if vars.iter().any(|x| x.name == v.name) {
                        return Err(err(format!("two variables are named `{}`", super::printable(&v.name))));
                    }
                    vars.push(v);
                }
            }
        }
        Ok(MatFile { source: source.to_string(), vars })
    }

    /// A variable by name, or an error listing the variables present.
    pub fn var(&self, name: &str) -> Result<&MatVar> {
        self.vars.iter().find(|v| v.name == name).ok_or_else(|| {
            let names: Vec<String> = self.vars.iter().map(|v| super::printable(&v.name)).collect();
            Error::data(&self.source, format!("missing variable `{}` (variables present: {})", super::printable(name), names.join(", ")))
        })
    }

    /// Why variable `name` is not a column of [`to_table`](Self::to_table) (wrong shape or
    /// length), or `None` when it is absent.
    pub fn shape_problem(&self, name: &str) -> Option<String> {
        let v = self.vars.iter().find(|v| v.name == name)?;
        let t = self.to_table();
        let dims: Vec<String> = v.dims.iter().map(|d| d.to_string()).collect();
        Some(format!("variable `{}` is {}, expected a vector of {} samples like the other signals", super::printable(name), dims.join("x"), t.rows()))
    }

    /// A scalar variable.
    pub fn scalar(&self, name: &str) -> Result<f64> {
        let v = self.var(name)?;
        if v.data.len() != 1 {
            return Err(Error::data(&self.source, format!("variable `{name}` is {:?}, expected a scalar", v.dims)));
        }
        Ok(v.data[0])
    }

    /// All vectors (N x 1 or 1 x N) of the most common length as a table of columns.
    pub fn to_table(&self) -> super::Table {
        let mut t = super::Table::new(&self.source);
        let is_vec = |v: &MatVar| v.dims.len() == 2 && (v.dims[0] == 1 || v.dims[1] == 1) && v.data.len() > 1;
        let len = self.vars.iter().filter(|v| is_vec(v)).map(|v| v.data.len()).max().unwrap_or(0);
        for v in self.vars.iter().filter(|v| is_vec(v) && v.data.len() == len) {
            t.push(v.name.clone(), v.data.clone());
        }
        t
    }
}
