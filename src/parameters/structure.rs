//! Which entries of the observation rows can be non-zero at all: a joint's torque depends
//! only on the parameters of its own link, motor and subtree ([GJJ] eq. 2; [KD] ch. 9).

/// An entry of the `n x p` rows at one state: the torque of joint `row` and the parameter
/// `col`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Entry {
    pub row: usize,
    pub col: usize,
}

impl Entry {
    /// Its index in the row-major `rows x cols` buffer the rows are written into.
    #[inline(always)]
    pub fn offset(self, cols: usize) -> usize {
        self.row * cols + self.col
    }
}

/// Row-major rows of an observation at one state (`rows x cols`), read by entry.
#[derive(Debug, Clone, Copy)]
pub struct RowsView<'a> {
    pub values: &'a [f64],
    pub cols: usize,
}

impl<'a> RowsView<'a> {
    pub fn new(values: &'a [f64], cols: usize) -> RowsView<'a> {
        debug_assert_eq!(values.len() % cols.max(1), 0);
        RowsView { values, cols }
    }
    #[inline(always)]
    pub fn get(&self, e: Entry) -> f64 {
        self.values[e.offset(self.cols)]
    }
    pub fn row(&self, i: usize) -> &'a [f64] {
        &self.values[i * self.cols..(i + 1) * self.cols]
    }
}
