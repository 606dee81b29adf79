//! What the solver asks of its host while it works: whether to stop, how far it is, how many
//! threads it may use and whether a working set fits the host's memory budget.
//!
//! A host (digilap's `Context`) installs its [`Monitor`] once with [`set_monitor`]; without one
//! the solver never stops early, reports nothing, uses faer's global parallelism and has no
//! budget. The calls are cheap and made from any thread the solver runs on.

use crate::error::{Error, Result};
use std::sync::OnceLock;

/// The host's side of a long computation. Every method may be called from any worker thread.
pub trait Monitor: Sync + Send {
    /// Whether the host asked the running call to stop.
    fn cancelled(&self) -> bool;
    /// The call is `fraction` (0…1) of the way through the current phase.
    fn report(&self, fraction: f64);
    /// Runs `f` as the phase `name`, spanning `[lo, hi]` of the current phase's progress.
    fn stage(&self, name: &'static str, lo: f64, hi: f64, f: &mut dyn FnMut());
    /// Refuses a working set of `bytes` (for `what`) above the host's budget.
    fn reserve(&self, bytes: u64, what: &str) -> Result<()>;
    /// The parallelism faer's kernels may use.
    fn parallelism(&self) -> faer::Par;
}

static MONITOR: OnceLock<&'static dyn Monitor> = OnceLock::new();

/// Installs the host's monitor (the first call wins; later calls are ignored).
pub fn set_monitor(monitor: &'static dyn Monitor) {
    let _ = MONITOR.set(monitor);
}

/// Whether the host asked to stop (false without a monitor).
pub(crate) fn cancelled() -> bool {
    MONITOR.get().is_some_and(|m| m.cancelled())
}

/// [`Error::Cancelled`] when the host asked to stop.
pub(crate) fn check() -> Result<()> {
    if cancelled() {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}

/// Reports progress through the current phase.
pub(crate) fn report(fraction: f64) {
    if let Some(m) = MONITOR.get() {
        m.report(fraction);
    }
}

/// Runs `f` as the phase `name` over `[lo, hi]` of the current phase's progress.
pub(crate) fn stage<R>(name: &'static str, lo: f64, hi: f64, f: impl FnOnce() -> R) -> R {
    match MONITOR.get() {
        None => f(),
        Some(m) => {
            let mut f = Some(f);
            let mut out = None;
            m.stage(name, lo, hi, &mut || out = f.take().map(|f| f()));
            // A host that did not run the phase runs it here: the work is never skipped.
            out.unwrap_or_else(|| (f.take().expect("the phase ran or is still here"))())
        }
    }
}

/// The parallelism faer's kernels may use.
pub(crate) fn parallelism() -> faer::Par {
    MONITOR
        .get()
        .map_or_else(faer::get_global_parallelism, |m| m.parallelism())
}

/// A zeroed buffer of `len` values, refused (not aborted) when over the host's budget
/// ([`Error::TooLarge`]) or beyond the allocator ([`Error::OutOfMemory`]).
pub(crate) fn try_zeroed_f64(len: usize) -> Result<Vec<f64>> {
    let bytes = len.saturating_mul(std::mem::size_of::<f64>());
    if let Some(m) = MONITOR.get() {
        m.reserve(bytes as u64, "an array")?;
    }
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| Error::OutOfMemory(bytes))?;
    v.resize(len, 0.0);
    Ok(v)
}
