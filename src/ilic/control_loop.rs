//! The control thread's half of IDIM-ILIC ([GJJ] Fig. 1): CTC with `chi_hat^k`, the identifier
//! fed every period with the applied torque and the reference's hold rows, each ended window
//! frozen and handed to the update, and the update's parameters swapped in at a step boundary.
//! A step allocates nothing, frees nothing and never waits.

use super::control_law::ControlLaw;
use super::handoff::{LoopEnd, SwapCounts, BLOCKS_PER_STEP, CHECKS};
use super::{Formulation, HoldAverager, Identifier, LeaveOut, WindowSchedule};

/// The real-time half of an [`IlicController`](super::IlicController) (see
/// [`into_halves`](super::IlicController::into_halves)): `step` on the control thread, the
/// [`WindowUpdater`](super::WindowUpdater) anywhere else.
///
/// The parameters in force during a window's solve are the previous ones; the new ones act
/// from the step `swap_delay` samples after the window's end (or the first step after their
/// solve, when it takes longer: counted in [`counts`](Self::counts)`.late`).
pub struct IlicLoop {
    pub(crate) law: ControlLaw,
    pub(crate) hold: HoldAverager,
    pub(crate) ident: Identifier,
    schedule: WindowSchedule,
    leave_out: LeaveOut,
    formulation: Formulation,
    rest_mask: bool,
    /// The torque fed to the identifier, the reference.
    y: Vec<f64>,
    reference: [Vec<f64>; 3],
    /// Reference positions of the last window's samples (ring by sample), for the update's
    /// check of the inertia matrix.
    positions: Vec<f64>,
    pub(crate) exchange: LoopEnd,
    /// Blocks of a frozen window copied per step: the copy ends within half the swap delay.
    copy_rate: usize,
}

impl IlicLoop {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(law: ControlLaw, hold: HoldAverager, ident: Identifier, schedule: WindowSchedule, leave_out: LeaveOut, formulation: Formulation, rest_mask: bool, exchange: (LoopEnd, usize), n: usize) -> IlicLoop {
        let positions = vec![0.0; schedule.window * n];
        let (exchange, swap_delay) = exchange;
        let copy_rate = BLOCKS_PER_STEP.max(ident.blocks_per_window().div_ceil((swap_delay / 2).max(1)));
        IlicLoop { law, hold, ident, schedule, leave_out, formulation, rest_mask, y: vec![0.0; n], reference: std::array::from_fn(|_| vec![0.0; n]), positions, exchange, copy_rate }
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.y.len()
    }

    /// Current `chi_hat` (the parameters in force).
    pub fn parameters(&self) -> &[f64] {
        self.law.parameters()
    }

    /// Whether the update due at the next step has not come back yet, its window copied and
    /// handed over: a loop that runs faster than real time (a simulation) waits for it here to
    /// keep the real-time timing.
    pub fn update_overdue(&self) -> bool {
        self.exchange.overdue(self.schedule.sample())
    }

    /// Windows frozen and skipped, updates put in late, updates put in.
    pub fn counts(&self) -> SwapCounts {
        self.exchange.counts
    }

    /// One period of a real robot's loop: the reference at `t` (which should be `k T`), the
    /// CTC command for the measured positions `q` into `tau`. Returns true when a window has
    /// just ended (its solve is the update's).
    pub fn step(&mut self, t: f64, q: &[f64], tau: &mut [f64]) -> bool {
        let mut r = std::mem::take(&mut self.reference);
        let [qr, qdr, qddr] = &mut r;
        self.hold.trajectory().eval(t, qr, qdr, qddr);
        let ended = self.control(q, qr, qdr, qddr, tau);
        self.reference = r;
        ended
    }

    /// [`step`](Self::step) with the reference at `t_k` given by the caller (pushed each cycle,
    /// or sampled by a simulation).
    pub fn step_with_reference(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) -> bool {
        self.control(q, qr, qdr, qddr, tau)
    }

    /// Put in the updates due now (done at every step; an inline update calls it at once).
    pub(crate) fn apply_due(&mut self) {
        let law = &mut self.law;
        self.exchange.apply_due(self.schedule.sample(), |u| law.swap_in(u));
    }

    /// Copy what is left of the window being frozen at once (an inline update's).
    pub(crate) fn finish_copy(&mut self) {
        let ident = &self.ident;
        self.exchange.copy(usize::MAX, |w, max| ident.copy_blocks(w, max));
    }

    /// One step given the reference samples: due updates in, CTC command, the identifier fed
    /// with the applied torque and the reference's hold rows; at the end of a window, the
    /// window frozen for the update. True when a window ended.
    fn control(&mut self, q: &[f64], qr: &[f64], qdr: &[f64], qddr: &[f64], tau: &mut [f64]) -> bool {
        self.apply_due();
        let k = self.schedule.sample();
        self.law.command(self.formulation, &mut self.hold, k, q, [qr, qdr, qddr], tau);
        self.y.copy_from_slice(tau);
        if self.rest_mask {
            self.mask_rest();
        }
        if self.leave_out.leave_out(k, tau) {
            // A clipped command (or the settling after one): the torque applied is not the
            // one the reference's regressor explains.
            self.y.fill(0.0);
            self.hold.entries_mut().fill(0.0);
        }
        self.ident.push_entries(&self.y, self.hold.entries());
        let n = qr.len();
        let slot = k % self.schedule.window;
        self.positions[slot * n..(slot + 1) * n].copy_from_slice(qr);
        let ident = &self.ident;
        self.exchange.copy(self.copy_rate, |w, max| ident.copy_blocks(w, max));
        if !self.schedule.advance() {
            return false;
        }
        let (window, positions) = (self.schedule.window, &self.positions);
        let ident = &self.ident;
        self.exchange.window_ended(|job| {
            ident.freeze(&mut job.window);
            // Samples spread over the window `[k + 1 - window, k]`.
            for s in 0..CHECKS {
                let i = (k + 1 - window + window * (2 * s + 1) / (2 * CHECKS)) % window;
                job.positions[s * n..(s + 1) * n].copy_from_slice(&positions[i * n..(i + 1) * n]);
            }
        });
        true
    }

    /// A joint whose reference velocity is zero at the start of the hold (at rest, or leaving
    /// rest: a stuck plant breaks away only within the hold): on a sticking plant its torque
    /// is then a static holding force, anywhere within +-Fc, which no parameter explains. Its
    /// sample is zeroed in Y and in W alike (Y = W chi still holds, 0 = 0), so that the
    /// low-pass cannot smear that force into the moving samples.
    fn mask_rest(&mut self) {
        for j in 0..self.y.len() {
            if self.hold.at_rest()[j] {
                self.y[j] = 0.0;
                self.hold.entries_mut()[self.law.row(j)].fill(0.0);
            }
        }
    }
}
