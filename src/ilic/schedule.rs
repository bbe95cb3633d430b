//! When windows end ([GJJ] section V-C): a window of `T_obs` samples, updated at the rate
//! `f_i` (every `update_every` samples once the first window is full).

/// Counts samples and says when a window ends.
#[derive(Debug, Clone, Copy)]
pub struct WindowSchedule {
    /// Window length and update interval, in samples.
    pub window: usize,
    pub update_every: usize,
    /// Samples recorded so far.
    k: usize,
}

impl WindowSchedule {
    pub fn new(window: usize, update_every: usize) -> WindowSchedule {
        WindowSchedule { window, update_every: update_every.max(1), k: 0 }
    }
    /// The index of the next sample (the current hold starts at `k T`).
    pub fn sample(&self) -> usize {
        self.k
    }
    /// One sample recorded; true when a window ends with it (at sample count `k`, covering
    /// `[k - window, k)`).
    pub fn advance(&mut self) -> bool {
        self.k += 1;
        self.k >= self.window && (self.k - self.window) % self.update_every == 0
    }
}

#[cfg(test)]
mod tests {
    use super::WindowSchedule;

    #[test]
    fn windows_end_after_a_full_window_then_at_the_update_rate() {
        let mut s = WindowSchedule::new(10, 4);
        let ends: Vec<usize> = (1..=30).filter(|_| s.advance()).collect();
        assert_eq!(ends, [10, 14, 18, 22, 26, 30]);
        let mut s = WindowSchedule::new(5, 0);
        assert_eq!((1..=8).filter(|_| s.advance()).count(), 4, "update_every 0 means every sample");
    }
}
