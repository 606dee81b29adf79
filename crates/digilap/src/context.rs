//! Living inside a host: a thread pool of its own, progress, cancellation and a memory budget.
//!
//! A [`Context`] owns a rayon pool of a fixed number of threads. [`Context::run`] executes a
//! piece of work on that pool while the *calling* thread waits: every `TICK` (40 ms) it reads
//! the work's progress and invokes the host's callback with `(fraction, stage)`, and when the
//! callback asks to stop it raises the work's cancellation flag. The library's long loops
//! (volume reading and digitization, surface extraction, normals, operator construction and
//! application, CSR export, eigensolvers, linear solvers) poll that flag at checkpoints spaced
//! well under 0.1 s of work apart and return [`Error::Cancelled`]; nothing partial escapes.
//!
//! The work finds its context through a thread-local set on the pool's worker threads, so the
//! numerics need no extra parameter: outside a context (the plain Rust API, the global pool)
//! every checkpoint is a no-op that costs one thread-local read.
//!
//! Progress is one number per [`Context::run`]: `fraction` rises monotonically from 0 to 1 (it
//! reaches 1 on success); the library divides it into nested stages ([`stage`]) whose names the
//! host sees ("normals", "operator", "eigenpairs: reduction", …).

use crate::error::{Error, Result};
use std::borrow::Cow;
use std::cell::RefCell;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError, TryLockError};
use std::time::Duration;

/// How often the calling thread reports progress (and so the callback's period) while work runs.
pub(crate) const TICK: Duration = Duration::from_millis(40);

/// A host's context: a thread pool, a memory budget, and the state of the call running on it.
///
/// One call at a time: [`Context::run`] on a context that is already running a call (from
/// another thread, or from inside its own progress callback) is refused, not queued.
pub struct Context {
    // Dropped by hand in `Drop`, which then waits for the threads to leave.
    pool: ManuallyDrop<rayon::ThreadPool>,
    shared: Arc<Shared>,
    busy: Mutex<()>,
    exits: Arc<(Mutex<usize>, Condvar)>,
}

/// The state a running call shares between the work (any pool thread) and the reporting thread.
struct Shared {
    cancelled: AtomicBool,
    /// The overall fraction done, as f64 bits (non-negative f64 bits order like the values, so
    /// `fetch_max` keeps it monotone).
    fraction: AtomicU64,
    frame: Mutex<Frame>,
    /// Bytes a single large allocation may take (0: no budget).
    memory_budget: u64,
}

/// The innermost stage: its name and the part `[lo, hi]` of the overall fraction it covers.
#[derive(Clone)]
struct Frame {
    name: Cow<'static, str>,
    lo: f64,
    hi: f64,
}

thread_local! {
    /// The context whose pool this thread belongs to (set once when the worker starts).
    static CURRENT: RefCell<Option<Arc<Shared>>> = const { RefCell::new(None) };
    /// Inside [`quietly`]: stages, reports and counters leave the progress alone.
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with its stages, reports and counters silent (cancellation still observed): for
/// work items of a parallel loop, whose own stages would otherwise interleave in the one
/// progress frame. The loop reports its items itself (a [`Counter`] made outside).
pub(crate) fn quietly<R>(f: impl FnOnce() -> R) -> R {
    let before = QUIET.with(|q| q.replace(true));
    let result = f();
    QUIET.with(|q| q.set(before));
    result
}

fn quiet() -> bool {
    QUIET.with(|q| q.get())
}

fn current() -> Option<Arc<Shared>> {
    CURRENT.with(|c| c.borrow().clone())
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic while holding these locks leaves plain data behind: keep going.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Shared {
    fn advance_to(&self, fraction: f64) {
        if fraction.is_finite() {
            let f = fraction.clamp(0.0, 1.0);
            self.fraction.fetch_max(f.to_bits(), Ordering::Relaxed);
        }
    }

    fn fraction(&self) -> f64 {
        f64::from_bits(self.fraction.load(Ordering::Relaxed))
    }
}

impl Context {
    /// A context with its own pool of `threads` worker threads (0: one per core), and no memory
    /// budget. The threads start now and live as long as the context. Cost: one thread spawn
    /// per worker.
    pub fn new(threads: usize) -> Result<Context> {
        Context::with_memory_budget(threads, 0)
    }

    /// As [`Context::new`], with a memory budget in bytes (0: none): a large allocation
    /// estimated above it is refused with [`Error::TooLarge`] before anything is allocated.
    pub fn with_memory_budget(threads: usize, memory_budget: u64) -> Result<Context> {
        if threads > 4096 {
            return Err(Error::InvalidArgument(format!(
                "threads = {threads}: at most 4096 (0 means one per core)"
            )));
        }
        let shared = Arc::new(Shared {
            cancelled: AtomicBool::new(false),
            fraction: AtomicU64::new(0),
            frame: Mutex::new(Frame {
                name: Cow::Borrowed(""),
                lo: 0.0,
                hi: 1.0,
            }),
            memory_budget,
        });
        let exits = Arc::new((Mutex::new(0usize), Condvar::new()));
        let for_workers = shared.clone();
        let exited = exits.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("digilap-{i}"))
            .start_handler(move |_| {
                CURRENT.with(|c| *c.borrow_mut() = Some(for_workers.clone()));
            })
            .exit_handler(move |_| {
                CURRENT.with(|c| *c.borrow_mut() = None);
                let (count, changed) = &*exited;
                *lock(count) += 1;
                changed.notify_all();
            })
            .build()
            .map_err(|e| Error::InvalidArgument(format!("thread pool of {threads}: {e}")))?;
        Ok(Context {
            pool: ManuallyDrop::new(pool),
            shared,
            busy: Mutex::new(()),
            exits,
        })
    }

    /// Number of worker threads of the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The memory budget in bytes (0: none).
    pub fn memory_budget(&self) -> u64 {
        self.shared.memory_budget
    }

    /// Runs `work`, a call named `stage` (its inner stages have their own names), on the
    /// context's pool and returns its result. Meanwhile the calling thread invokes
    /// `progress(fraction, stage)` — only from the calling thread: at the start (0), at least
    /// every `TICK` while the work runs, and with 1 on success. When `progress` returns
    /// `false`, the work stops at its next checkpoint and the call returns
    /// [`Error::Cancelled`] (also when the work finished meanwhile: its result is dropped).
    ///
    /// A panic in `work` is resumed on the calling thread after the pool has let go of it.
    pub fn run<T, E>(
        &self,
        stage: &str,
        progress: &mut dyn FnMut(f64, &str) -> bool,
        work: impl FnOnce() -> std::result::Result<T, E> + Send,
    ) -> std::result::Result<T, E>
    where
        T: Send,
        E: From<Error> + Send,
    {
        let _busy = match self.busy.try_lock() {
            Ok(guard) => guard,
            // A panic in an earlier call left nothing half-done that this call reads.
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => {
                return Err(Error::InvalidArgument(
                    "the context is running another call (one call at a time per context: use \
                     one context per thread, and no digilap calls on it from its progress \
                     callback)"
                        .into(),
                )
                .into())
            }
        };
        let shared = &self.shared;
        shared.cancelled.store(false, Ordering::SeqCst);
        shared.fraction.store(0f64.to_bits(), Ordering::SeqCst);
        *lock(&shared.frame) = Frame {
            name: Cow::Owned(stage.to_string()),
            lo: 0.0,
            hi: 1.0,
        };
        if !progress(0.0, stage) {
            return Err(Error::Cancelled.into());
        }
        let done = (Mutex::new(false), Condvar::new());
        let mut result = None;
        self.pool.in_place_scope(|scope| {
            let slot = &mut result;
            let done = &done;
            scope.spawn(move |_| {
                // Marks the work done even when it unwinds, so the reporting loop ends.
                struct Done<'a>(&'a (Mutex<bool>, Condvar));
                impl Drop for Done<'_> {
                    fn drop(&mut self) {
                        *lock(&self.0 .0) = true;
                        self.0 .1.notify_all();
                    }
                }
                let _done = Done(done);
                *slot = Some(work());
            });
            let mut finished = lock(&done.0);
            loop {
                let (guard, _) = done
                    .1
                    .wait_timeout(finished, TICK)
                    .unwrap_or_else(PoisonError::into_inner);
                finished = guard;
                if *finished {
                    break;
                }
                drop(finished);
                let name = lock(&shared.frame).name.clone();
                if !progress(shared.fraction(), &name) {
                    shared.cancelled.store(true, Ordering::SeqCst);
                }
                finished = lock(&done.0);
            }
        });
        let cancelled = shared.cancelled.load(Ordering::SeqCst);
        match result {
            Some(Ok(_)) | Some(Err(_)) if cancelled => Err(Error::Cancelled.into()),
            Some(Ok(value)) => {
                // The work is done: a request to stop now has nothing left to stop.
                let _ = progress(1.0, stage);
                Ok(value)
            }
            Some(Err(e)) => Err(e),
            None => Err(Error::InvalidArgument("the work did not run".into()).into()),
        }
    }
}

impl Drop for Context {
    /// Stops the pool and waits until its threads have left (so a host that frees a context
    /// and unloads the library leaves no thread running its code).
    fn drop(&mut self) {
        let threads = self.pool.current_num_threads();
        // SAFETY: `drop` runs once and nothing uses the pool after it. Dropping the pool tells
        // its threads to exit; they finish their current job first.
        unsafe { ManuallyDrop::drop(&mut self.pool) };
        let (count, changed) = &*self.exits;
        let mut exited = lock(count);
        while *exited < threads {
            exited = changed.wait(exited).unwrap_or_else(PoisonError::into_inner);
        }
    }
}

/// Runs `f` as the stage `name`, covering `[lo, hi]` (fractions of the enclosing stage, or of
/// the whole call) of the progress; at its end the progress is at `hi`. Call it from the
/// work's sequential flow, not from inside parallel loops. Outside a context it just runs `f`.
pub fn stage<R>(name: impl Into<Cow<'static, str>>, lo: f64, hi: f64, f: impl FnOnce() -> R) -> R {
    let Some(shared) = current().filter(|_| !quiet()) else {
        return f();
    };
    let outer = {
        let mut frame = lock(&shared.frame);
        let outer = frame.clone();
        let width = outer.hi - outer.lo;
        *frame = Frame {
            name: name.into(),
            lo: outer.lo + width * lo.clamp(0.0, 1.0),
            hi: outer.lo + width * hi.clamp(lo.clamp(0.0, 1.0), 1.0),
        };
        outer
    };
    let result = f();
    let mut frame = lock(&shared.frame);
    shared.advance_to(frame.hi);
    *frame = outer;
    result
}

/// Reports that the innermost stage is `fraction` (0..1) done.
pub fn report(fraction: f64) {
    if let Some(shared) = current().filter(|_| !quiet()) {
        let frame = lock(&shared.frame);
        shared.advance_to(frame.lo + (frame.hi - frame.lo) * fraction.clamp(0.0, 1.0));
    }
}

/// Whether the host asked the current call to stop (false outside a context). Parallel loops
/// test it to skip their remaining items, and then [`check`] turns it into the error.
pub fn cancelled() -> bool {
    CURRENT.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|s| s.cancelled.load(Ordering::Relaxed))
    })
}

/// [`Error::Cancelled`] when the host asked the current call to stop.
pub fn check() -> Result<()> {
    if cancelled() {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}

/// Refuses, before anything is allocated, a working set of `bytes` (what it is for: `what`)
/// above the current context's memory budget ([`Error::TooLarge`] with both sizes).
pub(crate) fn reserve(bytes: u64, what: &str) -> Result<()> {
    match current() {
        Some(s) if s.memory_budget > 0 && bytes > s.memory_budget => Err(Error::TooLarge(format!(
            "{what} needs {bytes} bytes, above the context's memory budget of {} bytes",
            s.memory_budget
        ))),
        _ => Ok(()),
    }
}

/// faer's parallelism for dense kernels: the running context's pool size (one thread:
/// sequential), or faer's global setting outside a context.
pub(crate) fn faer_parallelism() -> faer::Par {
    if current().is_none() {
        return faer::get_global_parallelism();
    }
    match rayon::current_num_threads() {
        0 | 1 => faer::Par::Seq,
        threads => faer::Par::rayon(threads),
    }
}

/// The running context's memory budget in bytes (0: none, also outside a context), for loops
/// that size their output as they go.
pub(crate) fn memory_budget() -> u64 {
    current().map_or(0, |s| s.memory_budget)
}

/// The bytes of the file at `path`, read in chunks of 8 MiB with progress and cancellation
/// (the file's size is checked against the memory budget first). Errors name the path.
pub(crate) fn read_file(path: impl AsRef<std::path::Path>) -> Result<Vec<u8>> {
    use std::io::Read;
    let path = path.as_ref();
    let io = |e| Error::io(path.display(), e);
    let mut file = std::fs::File::open(path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    let mut bytes = try_with_capacity(
        size.min(usize::MAX as u64) as usize,
        &format!("reading {}", path.display()),
    )?;
    let progress = Counter::new(size.div_ceil(CHUNK as u64) as usize);
    const CHUNK: usize = 8 << 20;
    loop {
        let before = bytes.len();
        let got = (&mut file)
            .take(CHUNK as u64)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if got == 0 {
            break;
        }
        debug_assert!(bytes.len() > before);
        if !progress.add(1) {
            return Err(Error::Cancelled);
        }
    }
    Ok(bytes)
}

/// A reader that stops with an error once the running call is cancelled (checked every read
/// of at most 8 MiB), for streams decoded on the fly.
pub(crate) struct CancellableRead<R>(pub(crate) R);

impl<R: std::io::Read> std::io::Read for CancellableRead<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if cancelled() {
            return Err(std::io::Error::other("cancelled by the caller"));
        }
        let len = buf.len().min(8 << 20);
        self.0.read(&mut buf[..len])
    }
}

/// Progress of a loop over `total` items, shared by the threads of a parallel loop: each
/// [`Counter::add`] moves the innermost stage's fraction to `done/total` and says whether to go
/// on (false once the host asked to stop).
pub(crate) struct Counter {
    shared: Option<Arc<Shared>>,
    /// Made inside [`quietly`]: counts for cancellation only.
    quiet: bool,
    total: f64,
    done: AtomicU64,
    lo: f64,
    hi: f64,
}

impl Counter {
    /// A counter over `total` items in the current stage.
    pub(crate) fn new(total: usize) -> Counter {
        let shared = current();
        let (lo, hi) = shared
            .as_ref()
            .map(|s| {
                let f = lock(&s.frame);
                (f.lo, f.hi)
            })
            .unwrap_or((0.0, 1.0));
        Counter {
            shared,
            quiet: quiet(),
            total: total.max(1) as f64,
            done: AtomicU64::new(0),
            lo,
            hi,
        }
    }

    /// Records `items` more done; false when the work should stop.
    pub(crate) fn add(&self, items: usize) -> bool {
        let Some(s) = &self.shared else {
            return true;
        };
        let done = self.done.fetch_add(items as u64, Ordering::Relaxed) + items as u64;
        if self.quiet {
            return !self.cancelled();
        }
        s.advance_to(self.lo + (self.hi - self.lo) * (done as f64 / self.total).min(1.0));
        !self.cancelled()
    }

    /// Whether the host asked the work to stop (without recording progress).
    pub(crate) fn cancelled(&self) -> bool {
        self.shared
            .as_ref()
            .is_some_and(|s| s.cancelled.load(Ordering::Relaxed))
    }
}

/// An empty vector with room for `len` values: the one checked path of large allocations.
/// Refuses, before allocating, a size above the running context's memory budget
/// ([`Error::TooLarge`] naming `what`, the size needed and the budget), and reports
/// [`Error::OutOfMemory`] instead of an allocation abort.
pub(crate) fn try_with_capacity<T>(len: usize, what: &str) -> Result<Vec<T>> {
    let bytes = len.saturating_mul(std::mem::size_of::<T>());
    reserve(bytes as u64, what)?;
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| Error::OutOfMemory(bytes))?;
    Ok(v)
}

/// `len` copies of `value` through [`try_with_capacity`], filled in parallel: first touching
/// a large buffer (its page faults) costs as much as writing it.
pub(crate) fn try_filled<T: Clone + Send + Sync>(
    len: usize,
    value: T,
    what: &str,
) -> Result<Vec<T>> {
    use rayon::prelude::*;
    let mut v = try_with_capacity(len, what)?;
    v.par_extend(rayon::iter::repeat_n(value, len));
    Ok(v)
}

/// The running context as the dense eigensolver's host: its cancellation, progress, phases,
/// memory budget and thread count (`digilap_dense_eigen` knows nothing of contexts).
struct DenseMonitor;

impl digilap_dense_eigen::Monitor for DenseMonitor {
    fn cancelled(&self) -> bool {
        cancelled()
    }
    fn report(&self, fraction: f64) {
        report(fraction)
    }
    fn stage(&self, name: &'static str, lo: f64, hi: f64, f: &mut dyn FnMut()) {
        stage(name, lo, hi, f)
    }
    fn reserve(&self, bytes: u64, what: &str) -> digilap_dense_eigen::Result<()> {
        reserve(bytes, what).map_err(|e| match e {
            Error::TooLarge(m) => digilap_dense_eigen::Error::TooLarge(m),
            other => digilap_dense_eigen::Error::InvalidArgument(other.to_string()),
        })
    }
    fn parallelism(&self) -> faer::Par {
        faer_parallelism()
    }
}

/// Makes the running context the dense eigensolver's host (once per process; the monitor
/// reads whichever context is current on the calling thread).
pub(crate) fn install_dense_monitor() {
    digilap_dense_eigen::set_monitor(&DenseMonitor);
}

/// A zeroed f64 buffer through [`try_filled`].
pub(crate) fn try_zeroed_f64(len: usize) -> Result<Vec<f64>> {
    try_filled(len, 0.0, "an array")
}

/// A zero-filled byte vector through [`try_filled`].
pub(crate) fn try_zeroed_bytes(len: usize) -> Result<Vec<u8>> {
    try_filled(len, 0, "a byte array")
}

#[cfg(test)]
mod tests;
