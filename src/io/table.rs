//! Named numeric columns read from CSV files (a header row, then numbers).

use crate::error::{Error, Result};
use std::path::Path;
use std::io::{BufRead, Read};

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

    /// Read a CSV file with a header row; every cell must be a number. Fields are separated
    /// by commas, or by semicolons or tabs when the header has no comma (then a decimal comma
    /// is read as a decimal point).
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Table> {
        let path = path.as_ref();
        let file = super::bounded::open_within(path, super::bounded::CSV_LIMIT, "as a log (its numbers are held in memory)")?;
        Self::from_reader(file, &path.display().to_string())
    }

    pub fn from_reader(reader: impl std::io::Read, source: &str) -> Result<Table> {
        // Headers trimmed by the reader; fields trimmed here, from one reused byte record
        // (a `StringRecord` per row, trimmed by the reader, cost 75 ns a field).
        let err = |m: String| Error::data(source, m);
        let mut reader = std::io::BufReader::new(super::bounded::TextGuard::new(reader));
        let mut head = Vec::new();
        reader.read_until(b'\n', &mut head).map_err(|e| err(format!("cannot read the header: {e}")))?;
        let delimiter = delimiter_of(&head);
        let mut rdr = csv::ReaderBuilder::new().delimiter(delimiter).flexible(true).trim(csv::Trim::Headers).from_reader(std::io::Cursor::new(head).chain(reader));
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
                let v: f64 = match text.parse::<f64>() {
                    Ok(v) => Ok(v),
                    // `;`- or tab-separated files write decimal commas (`1,5`).
                    Err(_) if delimiter != b',' && text.contains(',') => text.replace(',', ".").parse(),
                    Err(e) => Err(e),
                }
                .map_err(|_| err(format!("line {line}, column `{}`: `{text}` is not a number", names[c])))?;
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

/// The field separator of a CSV file, told by its header line: a comma where the header has
/// one, else a semicolon (spreadsheets' CSV where the decimal mark is a comma), else a tab.
fn delimiter_of(header: &[u8]) -> u8 {
    [b',', b';', b'\t'].into_iter().find(|d| header.contains(d)).unwrap_or(b',')
}

#[cfg(test)]
mod tests {
    use super::Table;

    fn read(text: &str) -> crate::error::Result<Table> {
        Table::from_reader(text.as_bytes(), "test.csv")
    }

    #[test]
    fn semicolons_with_decimal_commas_and_tabs_read_as_commas_do() {
        let comma = read("t,q1,tau1\n0,1.5,-2e-3\n0.001,1.25,3\n").unwrap();
        for text in ["t;q1;tau1\n0;1,5;-2e-3\n0,001;1,25;3\n", "t\tq1\ttau1\n0\t1.5\t-2e-3\n0.001\t1.25\t3\n", "t;q1;tau1\r\n0;1.5;-2e-3\r\n0.001;1.25;3\r\n"] {
            let t = read(text).unwrap();
            assert_eq!(t.names, comma.names, "{text:?}");
            assert_eq!(t.columns, comma.columns, "{text:?}");
        }
        // Decimal commas are not read in a comma-separated file: there they are separators.
        let err = read("t,q1\n0,1,5\n").unwrap_err().to_string();
        assert!(err.contains("line 2: 3 fields, the header has 2"), "{err}");
    }
}
