//! The update on a worker thread: a [`WindowUpdater`] polled in a loop beside the control
//! thread, its records kept for the caller. The control thread never waits for it: the worker
//! sleeps [`POLL`] between polls, and nothing of the control side is locked.

use super::{WindowRecord, WindowUpdater};
use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// The worker's sleep between polls when no window waits: a window's solve starts within it.
pub const POLL: Duration = Duration::from_micros(200);

/// A worker thread running a [`WindowUpdater`].
pub struct UpdateThread {
    handle: Option<JoinHandle<WindowUpdater>>,
    stop: Arc<AtomicBool>,
    shared: Arc<Shared>,
}

/// What the worker and its owner share (never the control thread).
struct Shared {
    records: Mutex<Vec<WindowRecord>>,
    solved: AtomicUsize,
}

impl UpdateThread {
    /// Start the worker.
    pub fn spawn(mut updater: WindowUpdater) -> Result<UpdateThread> {
        let stop = Arc::new(AtomicBool::new(false));
        let shared = Arc::new(Shared { records: Mutex::new(Vec::new()), solved: AtomicUsize::new(0) });
        let (s, sh) = (stop.clone(), shared.clone());
        let handle = std::thread::Builder::new()
            .name("idim-ilic-update".into())
            .spawn(move || {
                loop {
                    let stopping = s.load(Ordering::Acquire);
                    let mut solved = false;
                    while let Some(r) = updater.poll() {
                        sh.records.lock().unwrap_or_else(|p| p.into_inner()).push(r);
                        sh.solved.fetch_add(1, Ordering::Release);
                        solved = true;
                    }
                    if stopping {
                        return updater;
                    }
                    if !solved {
                        std::thread::park_timeout(POLL);
                    }
                }
            })
            .map_err(|e| Error::numerical(format!("cannot start the update thread: {e}")))?;
        Ok(UpdateThread { handle: Some(handle), stop, shared })
    }

    /// Windows solved so far.
    pub fn solved(&self) -> usize {
        self.shared.solved.load(Ordering::Acquire)
    }

    /// The records of the windows solved since the last call.
    pub fn take_records(&self) -> Vec<WindowRecord> {
        std::mem::take(&mut *self.shared.records.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Stop the worker once it has solved what waits; the updater and the records not taken.
    pub fn stop(mut self) -> Result<(WindowUpdater, Vec<WindowRecord>)> {
        self.stop.store(true, Ordering::Release);
        let handle = self.handle.take().expect("joined once");
        handle.thread().unpark();
        let updater = handle.join().map_err(|_| Error::numerical("the update thread panicked"))?;
        Ok((updater, self.take_records()))
    }
}

impl Drop for UpdateThread {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            self.stop.store(true, Ordering::Release);
            h.thread().unpark();
            let _ = h.join();
        }
    }
}
