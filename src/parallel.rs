//! How many threads a parallel stage uses: the kernels over many states, and the rows and
//! columns of an observation. Each stage splits its work into contiguous parts, one scoped
//! thread each, so that its result does not depend on the count.

/// Threads to use: `requested`, or the machine's parallelism when 0, never more than the
/// `work` items there are.
pub fn thread_count(requested: usize, work: usize) -> usize {
    let t = if requested == 0 { machine_parallelism() } else { requested };
    t.clamp(1, work.max(1))
}

/// `std::thread::available_parallelism`, asked once: on Linux it reads the cgroup's CPU
/// quota files at every call (about 20 µs, more than a one-state kernel call from Python).
fn machine_parallelism() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// A zeroed buffer of `len` values for a large working set (the observation's full-rate
/// series, hundreds of megabytes for a long log): on Linux its pages are asked to be huge
/// pages (`madvise(MADV_HUGEPAGE)`, a hint the kernel may ignore), so that it is faulted in
/// 2 MiB at a time instead of 4 KiB.
pub fn large_zeroed(len: usize) -> Vec<f64> {
    let v = vec![0.0; len];
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = len * std::mem::size_of::<f64>();
        if bytes >= 4 * HUGE {
            // The whole huge pages inside the allocation.
            let start = (v.as_ptr() as usize).div_ceil(HUGE) * HUGE;
            let end = (v.as_ptr() as usize + bytes) / HUGE * HUGE;
            if end > start {
                // SAFETY: [start, end) lies inside the allocation `v` owns; MADV_HUGEPAGE
                // changes no contents, and a failure (EINVAL without THP) only leaves the hint
                // unapplied.
                unsafe {
                    libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
                }
            }
        }
    }
    v
}

/// `f(0), ..., f(count - 1)` on `threads` scoped threads, in index order: each thread takes
/// the next item left (for items of uneven cost), so only the time, not the result, depends
/// on the count.
pub fn map_indexed<T: Send>(count: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = thread_count(threads, count);
    if threads <= 1 {
        return (0..count).map(f).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (f, next) = (&f, &next);
    let parts: Vec<Vec<(usize, T)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(move || {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if i >= count {
                            return done;
                        }
                        done.push((i, f(i)));
                    }
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
    });
    let mut out: Vec<(usize, T)> = parts.into_iter().flatten().collect();
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, v)| v).collect()
}
