//! What keeps IDIM-ILIC from learning from samples the model cannot explain, and from
//! updates that would make the closed loop worse.
//!
//! - A command beyond the drive's torque limit is clipped by the drive: the torque applied is
//!   then not the one the regressor of the reference explains, and the plant falls behind the
//!   reference until the loop recovers. Such samples, and those of the following settling time
//!   `4 / (xi omega)` of the CTC's closed loop, are left out of the window (zeroed in `Y` and
//!   `W` alike).
//! - Trust region: an update is refused when the parameters it would put into the controller
//!   predict the previous window's torque with a relative error above `trust` (and above twice
//!   the current parameters' error there). A window of corrupted data can fit itself with
//!   `Fv = 1.6e5`; such values explain nothing of the window before. A real change of the
//!   plant (a payload of 10 % of the mass) moves that error by about 10 %, far below the
//!   default `trust = 0.5`.

use nalgebra::{DMatrix, DVector};

/// The drive limits and the samples left out (the control thread's half).
#[derive(Debug, Clone)]
pub struct LeaveOut {
    /// Torque limit per joint (infinite: none).
    limit: Vec<f64>,
    /// Samples left out after a clipped one, and the first sample used again.
    hold: usize,
    masked_until: usize,
    /// Samples left out so far.
    pub masked: usize,
}

impl LeaveOut {
    pub fn new(limit: Vec<f64>, hold: usize) -> LeaveOut {
        LeaveOut { limit, hold, masked_until: 0, masked: 0 }
    }

    /// Whether sample `k` with the command `tau` is to be left out (clipped, or settling
    /// after a clip).
    #[inline]
    pub fn leave_out(&mut self, k: usize, tau: &[f64]) -> bool {
        if tau.iter().zip(&self.limit).any(|(t, l)| t.abs() > *l) {
            self.masked_until = k + 1 + self.hold;
        }
        let out = k < self.masked_until;
        self.masked += usize::from(out);
        out
    }
}

/// The trust region and the previous window's factor (the update's half).
#[derive(Debug, Clone)]
pub struct TrustRegion {
    trust: f64,
    previous: Option<DMatrix<f64>>,
}

impl TrustRegion {
    pub fn new(trust: f64) -> TrustRegion {
        TrustRegion { trust, previous: None }
    }

    /// `||R [chi; -1]|| / ||R [0; -1]||` on the previous window (None before one).
    fn error_on_previous(&self, chi: &[f64]) -> Option<f64> {
        let r = self.previous.as_ref()?;
        let p = chi.len();
        let x = DVector::from_column_slice(chi).resize_vertically(p + 1, -1.0);
        let y = r.column(p).norm();
        (y > 0.0).then(|| (r * x).norm() / y)
    }

    /// `None` when `new` may replace `current`, else why not.
    pub fn refuse(&self, current: &[f64], new: &[f64]) -> Option<String> {
        let (e_new, e_old) = (self.error_on_previous(new)?, self.error_on_previous(current)?);
        (e_new > self.trust && e_new > 2.0 * e_old).then(|| {
            format!("update refused: its parameters predict the previous window's torque with a {:.1} % error (the current ones {:.1} %; trust {:.0} %)", 100.0 * e_new, 100.0 * e_old, 100.0 * self.trust)
        })
    }

    /// The factor of the window just solved, for the next check.
    pub fn remember(&mut self, factor: DMatrix<f64>) {
        if factor.nrows() > 0 {
            self.previous = Some(factor);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_samples_and_their_settling_are_left_out() {
        let mut g = LeaveOut::new(vec![1.0, 2.0], 3);
        let out: Vec<bool> = (0..8).map(|k| g.leave_out(k, if k == 2 { &[0.5, 2.5] } else { &[0.5, 1.5] })).collect();
        assert_eq!(out, [false, false, true, true, true, true, false, false]);
        assert_eq!(g.masked, 4);
    }

    #[test]
    fn an_update_that_cannot_explain_the_previous_window_is_refused() {
        // Previous window: y = 2 x (one parameter), factor of [x | y] with x = (1, 1).
        let w = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 1.0, 2.0]);
        let mut g = TrustRegion::new(0.5);
        assert!(g.refuse(&[2.0], &[1000.0]).is_none(), "nothing to compare with before a window");
        g.remember(w.qr().r());
        assert!(g.refuse(&[2.0], &[2.1]).is_none());
        assert!(g.refuse(&[2.0], &[1000.0]).unwrap().contains("refused"));
    }
}
