//! Text tables with a label column and many data columns (parameters as rows, windows or
//! experiments as columns), printed as Markdown in blocks of columns that fit a line width:
//! a 60-parameter robot over many windows stays readable in a 100-column terminal.

/// A table: `rows` of a label and one cell per column.
#[derive(Debug, Clone, Default)]
pub struct Folded {
    /// Header of the label column.
    pub corner: String,
    pub columns: Vec<String>,
    pub rows: Vec<(String, Vec<String>)>,
}

impl Folded {
    pub fn new(corner: impl Into<String>, columns: Vec<String>) -> Folded {
        Folded { corner: corner.into(), columns, rows: Vec::new() }
    }

    pub fn row(&mut self, label: impl Into<String>, cells: Vec<String>) {
        debug_assert_eq!(cells.len(), self.columns.len());
        self.rows.push((label.into(), cells));
    }

    /// The table as Markdown blocks of whole columns, each line at most `width` characters
    /// (a column wider than that alone gets a block of its own), the columns aligned.
    pub fn render(&self, width: usize) -> String {
        let len = |s: &str| s.chars().count();
        let label_w = self.rows.iter().map(|(l, _)| len(l)).chain([len(&self.corner)]).max().unwrap_or(0);
        let col_w: Vec<usize> = (0..self.columns.len()).map(|c| self.rows.iter().map(|(_, r)| len(&r[c])).chain([len(&self.columns[c])]).max().unwrap_or(0)).collect();
        let mut out = String::new();
        let mut start = 0;
        while start < self.columns.len() || (start == 0 && self.columns.is_empty()) {
            let mut end = start;
            let mut line = label_w + 4;
            while end < self.columns.len() && (end == start || line + col_w[end] + 3 <= width) {
                line += col_w[end] + 3;
                end += 1;
            }
            if !out.is_empty() {
                out.push('\n');
            }
            self.block(&mut out, start..end, label_w, &col_w);
            if end == start {
                break;
            }
            start = end;
        }
        out
    }

    fn block(&self, out: &mut String, cols: std::ops::Range<usize>, label_w: usize, col_w: &[usize]) {
        let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(s.chars().count())));
        let line = |out: &mut String, label: &str, cells: &mut dyn Iterator<Item = (usize, &str)>| {
            out.push_str(&format!("| {} |", pad(label, label_w)));
            for (c, cell) in cells {
                out.push_str(&format!(" {} |", pad(cell, col_w[c])));
            }
            out.push('\n');
        };
        line(out, &self.corner, &mut cols.clone().map(|c| (c, self.columns[c].as_str())));
        out.push_str(&format!("|{}|", "-".repeat(label_w + 2)));
        for c in cols.clone() {
            out.push_str(&format!("{}|", "-".repeat(col_w[c] + 2)));
        }
        out.push('\n');
        for (label, cells) in &self.rows {
            line(out, label, &mut cols.clone().map(|c| (c, cells[c].as_str())));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Folded;

    #[test]
    fn columns_fold_into_blocks_that_fit_the_width_and_keep_every_cell() {
        let columns: Vec<String> = (1..=9).map(|k| format!("k={k}")).collect();
        let mut t = Folded::new("parameter", columns);
        for p in ["ZZ1R", "Fv1", "a_much_longer_name"] {
            t.row(p, (1..=9).map(|k| format!("{:.4} ({k})", 1.0 / k as f64)).collect());
        }
        let text = t.render(60);
        assert!(text.lines().all(|l| l.chars().count() <= 60), "{text}");
        let blocks = text.split("\n\n").count();
        assert!(blocks >= 3, "{blocks} blocks:\n{text}");
        for k in 1..=9 {
            assert_eq!(text.matches(&format!("| k={k} ")).count(), 1, "column k={k} once:\n{text}");
            assert_eq!(text.matches(&format!("{:.4} ({k})", 1.0 / k as f64)).count(), 3);
        }
        // Every block has every row.
        assert_eq!(text.matches("| a_much_longer_name |").count(), blocks);
        assert_eq!(t.render(usize::MAX).split("\n\n").count(), 1);
    }
}
