//! The exchange between IDIM-ILIC's two halves: the control loop ([`IlicLoop`](super::IlicLoop))
//! freezes each window into a [`Job`] and the update ([`WindowUpdater`](super::WindowUpdater))
//! returns it with the new parameters, through wait-free single-producer single-consumer rings
//! (`rtrb`: no lock the control thread could wait on, no allocation in a push or a pop).
//!
//! Everything the control thread touches circulates: the jobs (preallocated, [`JOBS`] of
//! them) go to the update and come back; the parameters an update replaces go back to the
//! update side to be freed there. The control thread allocates and frees nothing.

use super::control_law::LawUpdate;
use super::identifier::FrozenWindow;
use rtrb::{Consumer, Producer, RingBuffer};

/// Windows in flight: one being copied on the control side while one is solved.
pub(crate) const JOBS: usize = 2;

/// Reference positions per window at which an update checks the inertia matrix.
pub(crate) const CHECKS: usize = 16;

/// Blocks of a frozen window copied per control step, at least (one keeps pace with the
/// stream; more when the swap delay is short).
pub(crate) const BLOCKS_PER_STEP: usize = 2;

/// One window on its way to the update: frozen, with the reference positions of its checks.
pub(crate) struct Job {
    pub(crate) window: FrozenWindow,
    /// `CHECKS x n`, row by row.
    pub(crate) positions: Vec<f64>,
}

/// A solved job coming back, with the parameters to put in (none: the controller keeps its
/// own).
pub(crate) struct Outcome {
    pub(crate) job: Job,
    pub(crate) law: Option<LawUpdate>,
}

/// The control loop's end.
pub(crate) struct LoopEnd {
    free: Vec<Job>,
    filling: Option<Job>,
    jobs: Producer<Job>,
    outcomes: Consumer<Outcome>,
    recycle: Producer<LawUpdate>,
    /// A replaced parameter set the recycle ring had no room for yet (never freed here).
    returning: Option<LawUpdate>,
    /// Samples between a window's end and the step its parameters act from.
    swap_delay: usize,
    /// The ends of the windows frozen, by their sequence number (`counts.frozen`) modulo
    /// [`JOBS`]: they come back in that order.
    ends: [usize; JOBS],
    pub(crate) counts: SwapCounts,
}

/// What the exchange has seen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SwapCounts {
    /// Windows frozen and handed over for their solve.
    pub frozen: usize,
    /// Windows that ended while every job was still in flight: not solved.
    pub skipped: usize,
    /// Updates put in later than their window's end plus the swap delay (the solve took
    /// longer).
    pub late: usize,
    /// Updates put in (parameters changed, or a window that changed nothing).
    pub swapped: usize,
}

/// The update's end.
pub(crate) struct UpdateEnd {
    jobs: Consumer<Job>,
    outcomes: Producer<Outcome>,
    recycle: Consumer<LawUpdate>,
}

/// The two ends, with `jobs` as the circulating jobs.
pub(crate) fn exchange(jobs: Vec<Job>, swap_delay: usize) -> (LoopEnd, UpdateEnd) {
    let (jp, jc) = RingBuffer::new(JOBS);
    let (op, oc) = RingBuffer::new(JOBS);
    let (rp, rc) = RingBuffer::new(2 * JOBS);
    let mut free = Vec::with_capacity(JOBS);
    free.extend(jobs);
    let lp = LoopEnd { free, filling: None, jobs: jp, outcomes: oc, recycle: rp, returning: None, swap_delay, ends: [0; JOBS], counts: SwapCounts::default() };
    (lp, UpdateEnd { jobs: jc, outcomes: op, recycle: rc })
}

impl LoopEnd {
    /// A window ended: a free job, filled by `fill`, starts its copy (none free: skipped).
    pub(crate) fn window_ended(&mut self, fill: impl FnOnce(&mut Job)) {
        if self.filling.is_some() {
            self.counts.skipped += 1;
            return;
        }
        match self.free.pop() {
            Some(mut job) => {
                fill(&mut job);
                self.ends[self.counts.frozen % JOBS] = job.window.end();
                self.counts.frozen += 1;
                self.filling = Some(job);
            }
            None => self.counts.skipped += 1,
        }
    }

    /// Copy up to `max` blocks of the job being filled with `copy`; a complete job goes to the
    /// update.
    pub(crate) fn copy(&mut self, max: usize, copy: impl FnOnce(&mut FrozenWindow, usize) -> bool) {
        let Some(job) = self.filling.as_mut() else { return };
        if copy(&mut job.window, max) {
            let job = self.filling.take().expect("a job is being filled");
            // The ring holds every job: it has room.
            if let Err(rtrb::PushError::Full(job)) = self.jobs.push(job) {
                self.filling = Some(job);
            }
        }
    }

    /// Put in every update due at sample `k` (its window's end plus the swap delay), through
    /// `swap`; the replaced parameters go back to the update side.
    pub(crate) fn apply_due(&mut self, k: usize, mut swap: impl FnMut(&mut LawUpdate)) {
        if let Some(u) = self.returning.take() {
            self.send_back(u);
        }
        while let Ok(o) = self.outcomes.peek() {
            let due = o.job.window.end() + self.swap_delay;
            if due > k {
                break;
            }
            let Outcome { job, law } = self.outcomes.pop().expect("peeked");
            self.counts.late += usize::from(k > due);
            self.counts.swapped += 1;
            if let Some(mut u) = law {
                swap(&mut u);
                self.send_back(u);
            }
            self.free.push(job);
        }
    }

    fn send_back(&mut self, u: LawUpdate) {
        if let Err(rtrb::PushError::Full(u)) = self.recycle.push(u) {
            self.returning = Some(u);
        }
    }

    /// Whether an update is due at sample `k` and has not come back yet (its solve is late).
    pub(crate) fn overdue(&self, k: usize) -> bool {
        let handed_over = self.counts.frozen - usize::from(self.filling.is_some());
        handed_over > self.counts.swapped && self.ends[self.counts.swapped % JOBS] + self.swap_delay <= k && self.outcomes.is_empty()
    }

    /// Whether a copy is under way.
    pub(crate) fn filling(&self) -> bool {
        self.filling.is_some()
    }
}

impl UpdateEnd {
    /// The next job to solve, once there is room to send its outcome back; replaced
    /// parameters are freed here.
    pub(crate) fn next_job(&mut self) -> Option<Job> {
        while self.recycle.pop().is_ok() {}
        if self.outcomes.slots() == 0 {
            return None;
        }
        self.jobs.pop().ok()
    }

    pub(crate) fn has_job(&self) -> bool {
        !self.jobs.is_empty()
    }

    pub(crate) fn send(&mut self, outcome: Outcome) {
        // Jobs and outcomes are as many as the ring's room.
        if self.outcomes.push(outcome).is_err() {
            unreachable!("the outcome ring holds every job");
        }
    }
}
