//! Contexts: `digilap_context` (threads, progress, cancellation, memory budget, last error).

use super::{
    copy_message, digilap_status, emit, guard, optional_handle, read_options, release,
    write_defaults, write_out, FfiError, FfiResult, SizedOptions, LAST_ERROR,
};
use digilap::context::Context;
use std::ffi::{c_char, c_int, c_void, CString};
use std::sync::{Mutex, PoisonError};

/// A host's progress callback: `fraction` in [0, 1] (monotone within a call, 1 on success) and
/// `stage`, the phase's name (e.g. `"normals"`, `"eigenpairs: reduction to band"`; valid during
/// the call only). Return 0 to go on, non-zero to cancel the call (it then returns
/// `DIGILAP_CANCELLED` within about 0.1 s of work). Invoked from the thread that made the
/// digilap call only, at its start, about every 40 ms while it works, and at its end; it must
/// not call digilap functions with the same context, nor unwind (throw) into digilap.
pub type digilap_progress_fn =
    Option<unsafe extern "C" fn(user: *mut c_void, fraction: f64, stage: *const c_char) -> c_int>;

/// Context options; `digilap_context_options_default(&o, sizeof o)` fills the defaults.
/// Grows by appending fields (`struct_size` first; see the header's preamble). The first
/// release's size: 40 bytes on 64-bit platforms (the whole struct of version 0.2).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct digilap_context_options {
    /// `sizeof` of this struct as the caller compiled it (set by the `_default` function).
    pub struct_size: usize,
    /// Worker threads of the context's pool (0: one per core; default 0). The calling thread
    /// waits while they work and runs the progress callback.
    pub threads: usize,
    /// Bytes a large allocation may take (0: no budget; default 0): above it a call returns
    /// `DIGILAP_TOO_LARGE`, with the size needed in the message, before allocating.
    pub memory_budget: u64,
    /// Progress callback (NULL: none; default NULL).
    pub progress: digilap_progress_fn,
    /// Passed to `progress` as its first argument.
    pub progress_user: *mut c_void,
}

// SAFETY: repr(C), `struct_size` first, no padding (5 × 8 bytes), plain fields (the callback is
// an `Option` of a function pointer: every bit pattern a C caller writes is NULL or a pointer).
unsafe impl SizedOptions for digilap_context_options {
    const NAME: &'static str = "digilap_context_options";
    const FIRST_RELEASE_SIZE: usize = std::mem::size_of::<digilap_context_options>();
    fn defaults() -> Self {
        digilap_context_options {
            struct_size: std::mem::size_of::<Self>(),
            threads: 0,
            memory_budget: 0,
            progress: None,
            progress_user: std::ptr::null_mut(),
        }
    }
}

/// A context: its own thread pool, a progress callback and a memory budget, and the message of
/// its last call. Every long-running function takes one as its first argument (NULL: the
/// defaults — rayon's global pool, no progress, no budget). One call at a time per context: a
/// call on a context that is running another one returns `DIGILAP_INVALID_ARGUMENT`.
pub struct digilap_context {
    inner: Context,
    progress: digilap_progress_fn,
    user: *mut c_void,
    last_error: Mutex<CString>,
}

impl digilap_context {
    /// The host's answer to `(fraction, stage)`: whether to go on.
    fn report(&self, fraction: f64, stage: &str) -> bool {
        let Some(callback) = self.progress else {
            return true;
        };
        let stage = CString::new(stage).unwrap_or_default();
        // SAFETY: the host's callback with its own user pointer and a NUL-terminated string
        // that outlives the call.
        unsafe { callback(self.user, fraction, stage.as_ptr()) == 0 }
    }
}

/// Fills `*options`, a struct of `struct_size` bytes (the caller's
/// `sizeof(digilap_context_options)`), with the defaults: all cores, no budget, no callback.
/// A size below the first release's or above 64 KiB is `DIGILAP_INVALID_ARGUMENT`. On failure
/// the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`size` below the first release's 40 bytes).
#[no_mangle]
pub extern "C" fn digilap_context_options_default(
    options: *mut digilap_context_options,
    struct_size: usize,
) -> digilap_status {
    guard(|| write_defaults(options, struct_size))
}

/// Creates a context from `options` (NULL: the defaults); its threads start now. At most 4096
/// threads. On failure `*out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// `struct_size` below the first release's 40 bytes (0: an uninitialised struct), unknown non-
/// zero fields, more than 4096 threads).
#[no_mangle]
pub extern "C" fn digilap_context_new(
    options: *const digilap_context_options,
    out: *mut *mut digilap_context,
) -> digilap_status {
    guard(|| {
        let o = if options.is_null() {
            digilap_context_options::defaults()
        } else {
            read_options(options)?
        };
        let inner = Context::with_memory_budget(o.threads, o.memory_budget)?;
        let context = digilap_context {
            inner,
            progress: o.progress,
            user: o.progress_user,
            last_error: Mutex::new(CString::default()),
        };
        emit(out, context, "out")
    })
}

/// Frees a context (NULL allowed) once its threads have exited. Not while a call runs on it.
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_context_free(ctx: *mut digilap_context) {
    release(ctx)
}

/// The number of worker threads of the context's pool (`*threads`).
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_context_threads(
    ctx: *const digilap_context,
    threads: *mut usize,
) -> digilap_status {
    guard(|| {
        let c = super::handle(ctx, "ctx")?;
        write_out(threads, c.inner.threads(), "threads")
    })
}

/// Copies the message of the last call made with `ctx` ("" if it succeeded) to `buf[len]`,
/// NUL-terminated (truncated to `len − 1` bytes if longer; nothing written when `buf` is NULL
/// or `len` is 0), and its length including the NUL to `*needed` (may be NULL). Unlike
/// `digilap_last_error`, any thread may read it, at any later time. Returns `DIGILAP_OK` when
/// the whole message fit, `DIGILAP_BUFFER_TOO_SMALL` when it did not. Leaves the calling
/// thread's message as it is.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_BUFFER_TOO_SMALL`
/// (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_context_last_error(
    ctx: *const digilap_context,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> digilap_status {
    let copy = || {
        let Some(c) = optional_handle(ctx) else {
            return digilap_status::DIGILAP_NULL_POINTER;
        };
        let message = c.last_error.lock().unwrap_or_else(PoisonError::into_inner);
        copy_message(&message, buf, len, needed)
    };
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(copy))
        .unwrap_or(digilap_status::DIGILAP_PANIC)
}

/// [`guard`](super::guard) for a function that takes a context: the outcome's message is also
/// the context's last error (when `ctx` is not NULL).
pub(crate) fn guard_in(
    ctx: *mut digilap_context,
    body: impl FnOnce() -> FfiResult<()>,
) -> digilap_status {
    let status = guard(body);
    if let Some(c) = optional_handle(ctx.cast_const()) {
        let message = LAST_ERROR.with(|e| e.borrow().clone());
        *c.last_error.lock().unwrap_or_else(PoisonError::into_inner) = message;
    }
    status
}

/// Runs `work` (the call, named `stage`) on `ctx`'s pool with its progress callback, or on
/// the calling thread without progress when `ctx` is NULL.
pub(crate) fn run<T: Send>(
    ctx: *mut digilap_context,
    stage: &'static str,
    work: impl FnOnce() -> digilap::Result<T> + Send,
) -> FfiResult<T> {
    let Some(c) = optional_handle(ctx.cast_const()) else {
        return work().map_err(FfiError::from);
    };
    c.inner
        .run(stage, &mut |fraction, name| c.report(fraction, name), work)
        .map_err(FfiError::from)
}
