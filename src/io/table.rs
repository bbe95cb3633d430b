//! Named numeric columns read from CSV files (a header row, then numbers).

use crate::error::{Error, Result};
use std::path::Path;

/// A table of named `f64` columns of equal length.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Where the table came from (file name), for error messages.
    pub source: String,
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    pub fn new(source: impl Into<String>) -> Table {
        Table {
            source: source.into(),
            ..Default::default()
        }
    }

    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.len())
    }

    pub fn push(&mut self, name: impl Into<String>, values: Vec<f64>) {
        self.names.push(name.into());
        self.columns.push(values);
    }

    pub fn has(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// A column by name, or an error naming the missing column and the ones present.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        match self.names.iter().position(|n| n == name) {
            Some(i) => Ok(&self.columns[i]),
            None => Err(Error::data(
                &self.source,
                format!(
                    "missing column `{}` (columns present: {})",
                    super::printable(name),
                    self.names.iter().map(|n| super::printable(n)).collect::<Vec<_>>().join(", ")
                ),
            )),
        }
    }

    /// Check that a column holds only finite values (error names column and row).
    pub fn check_finite(&self, name: &str) -> Result<()> {
        let col = self.column(name)?;
        if let Some(r) = col.iter().position(|v| !v.is_finite()) {
            return Err(Error::data(
                &self.source,
                format!(
                    "column `{}`, row {} (data row, 1-based): value {} is not finite",
                    name,
                    r + 1,
                    col[r]
                ),
            ));
        }
        Ok(())
    }

    /// Read a CSV file with a header row; every cell must be a number.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Table> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        Self::from_reader(file, &path.display().to_string())
    }

    pub fn from_reader(reader: impl std::io::Read, source: &str) -> Result<Table> {
        // Headers trimmed by the reader; fields trimmed here, from one reused byte record
        // (a `StringRecord` per row, trimmed by the reader, cost 75 ns a field).
        let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::Headers).from_reader(reader);
        let err = |m: String| Error::data(source, m);
        let headers = rdr.headers().map_err(|e| err(format!("cannot read the header: {e}")))?;
        let names: Vec<String> = headers.iter().map(|s| s.to_string()).collect();
        if names.is_empty() || names.iter().all(|n| n.is_empty()) {
            return Err(err("no header row".into()));
        }
        let mut seen = std::collections::HashSet::with_capacity(names.len());
        for n in &names {
            if !seen.insert(n.as_str()) {
                return Err(err(format!("column `{}` appears twice in the header", super::printable(n))));
            }
        }
        let mut columns = vec![Vec::new(); names.len()];
        let mut rec = csv::ByteRecord::new();
        let mut r = 0u64;
        while rdr.read_byte_record(&mut rec).map_err(|e| err(format!("{e}")))? {
            let line = rec.position().map_or(r + 2, |p| p.line());
            r += 1;
            if rec.len() != names.len() {
                return Err(err(format!(
                    "line {line}: {} fields, the header has {}",
                    rec.len(),
                    names.len()
                )));
            }
            for (c, field) in rec.iter().enumerate() {
                let text = std::str::from_utf8(field.trim_ascii()).map_err(|_| err(format!("line {line}, column `{}`: not UTF-8 text", names[c])))?;
                let v: f64 = text.parse().map_err(|_| {
                    err(format!("line {line}, column `{}`: `{text}` is not a number", names[c]))
                })?;
                columns[c].push(v);
            }
        }
        Ok(Table {
            source: source.to_string(),
            names,
            columns,
        })
    }

    /// Write as CSV with 17 significant digits (round-trips `f64`).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let mut w = csv::Writer::from_path(path).map_err(|e| Error::data(path.display().to_string(), e.to_string()))?;
        let werr = |e: csv::Error| Error::data(path.display().to_string(), e.to_string());
        w.write_record(&self.names).map_err(werr)?;
        let mut rec = Vec::with_capacity(self.names.len());
        for r in 0..self.rows() {
            rec.clear();
            rec.extend(self.columns.iter().map(|c| format!("{:e}", c[r])));
            w.write_record(&rec).map_err(werr)?;
        }
        w.flush().map_err(|e| Error::io(path, e))?;
        Ok(())
    }
}
