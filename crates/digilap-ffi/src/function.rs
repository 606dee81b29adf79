//! A caller's implicit function (one point per call, or a batch of points per call) and its
//! optional enclosure as the digitizer's callbacks: the glue the four `*_from_*function` entry
//! points share.

use super::volume::{digilap_implicit_fn, digilap_interval_fn};
use super::{digilap_status, FfiError, FfiResult};
use digilap::digitize::{BoxEnclosure, PointsFunction};
use digilap::numeric::Interval;
use digilap::Error;
use std::ffi::{c_int, c_void};
use std::sync::atomic::{AtomicBool, Ordering};

/// A caller's vectorized implicit function: writes `f(points[i])` (inside where ≤ 0) to
/// `values[i]` for the `count` points `points[3·count]` (x, y, z each) and returns 0, or
/// non-zero to abort. Called one call at a time (serialised by a lock), possibly from the
/// context's worker threads, with at most 64 points per call by bricks and one row of the box
/// (its x extent) per call dense.
pub type digilap_points_fn = Option<
    unsafe extern "C" fn(
        user: *mut c_void,
        points: *const f64,
        count: usize,
        values: *mut f64,
    ) -> c_int,
>;

/// The caller's function, in either form.
#[derive(Clone, Copy)]
pub(crate) enum CallerFunction {
    /// One point per call.
    Point(digilap_implicit_fn),
    /// A batch of points per call.
    Points(digilap_points_fn),
}

/// Runs `work` with the caller's function and enclosure as the digitizer's callbacks. A
/// callback's non-zero return stops the work and is `DIGILAP_CALLBACK_FAILED`; a NaN value or
/// an inverted enclosure `DIGILAP_INVALID_ARGUMENT` (from the digitizer).
pub(crate) fn with_caller_function<T>(
    function: CallerFunction,
    interval: digilap_interval_fn,
    user: *mut c_void,
    work: impl FnOnce(&mut PointsFunction<'_>, Option<&mut BoxEnclosure<'_>>) -> FfiResult<T>,
) -> FfiResult<T> {
    let user = CallerPointer(user);
    let failed = AtomicBool::new(false);
    let callback_error = |code: c_int, what: &str| {
        failed.store(true, Ordering::Relaxed);
        Error::InvalidArgument(format!("the {what} callback returned {code}"))
    };
    let result = {
        let user = &user;
        let callback_error = &callback_error;
        let mut values = match function {
            CallerFunction::Point(f) => {
                let f = f.ok_or_else(|| FfiError::null_pointer("function"))?;
                Box::new(move |xs: &[[f64; 3]], out: &mut [f64]| {
                    for (x, v) in xs.iter().zip(out.iter_mut()) {
                        // SAFETY: the caller's callback, given valid pointers to 3
                        // coordinates and 1 value; serialised by the digitizer's lock.
                        let code = unsafe { f(user.0, x.as_ptr(), v) };
                        if code != 0 {
                            return Err(callback_error(code, "implicit function"));
                        }
                    }
                    Ok(())
                }) as Box<PointsFunction<'_>>
            }
            CallerFunction::Points(f) => {
                let f = f.ok_or_else(|| FfiError::null_pointer("function"))?;
                Box::new(move |xs: &[[f64; 3]], out: &mut [f64]| {
                    // SAFETY: the caller's callback, given `xs.len()` points as 3·len
                    // contiguous coordinates ([f64; 3] has no padding) and as many values;
                    // serialised by the digitizer's lock.
                    let code = unsafe { f(user.0, xs.as_ptr().cast(), xs.len(), out.as_mut_ptr()) };
                    if code != 0 {
                        return Err(callback_error(code, "implicit function"));
                    }
                    Ok(())
                })
            }
        };
        let mut enclosure = interval.map(|g| {
            move |a: [f64; 3], b: [f64; 3]| -> digilap::Result<Interval> {
                let mut range = [f64::NAN; 2];
                // SAFETY: the caller's callback, given valid pointers to 3 + 3 bounds and 2
                // outputs; serialised by the digitizer's lock.
                let code = unsafe { g(user.0, a.as_ptr(), b.as_ptr(), range.as_mut_ptr()) };
                if code != 0 {
                    return Err(callback_error(code, "interval"));
                }
                if range.iter().any(|v| v.is_nan()) {
                    return Err(Error::InvalidArgument(format!(
                        "the interval callback gave NaN over {a:?}..{b:?}"
                    )));
                }
                Ok(Interval {
                    lo: range[0],
                    hi: range[1],
                })
            }
        });
        let bound = enclosure.as_mut().map(|e| e as &mut BoxEnclosure<'_>);
        work(values.as_mut(), bound)
    };
    match result {
        Err(e) if failed.load(Ordering::Relaxed) => Err(FfiError::new(
            digilap_status::DIGILAP_CALLBACK_FAILED,
            e.message,
        )),
        r => r,
    }
}

/// The caller's `user` pointer, sent to the worker thread that runs a serialised callback (the
/// caller vouches for that by using the function; the dense digitization calls it from the
/// calling thread only).
pub(crate) struct CallerPointer(pub(crate) *mut c_void);
// SAFETY: only dereferenced by the caller's own callbacks, one call at a time.
unsafe impl Send for CallerPointer {}
unsafe impl Sync for CallerPointer {}
