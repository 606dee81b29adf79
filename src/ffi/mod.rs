//! The C ABI: thin glue over the Rust API (no geometry here). Rules: `docs/design.md`, "C ABI".
//!
//! One file per handle family: `volume` (shapes, volumes), `image` (images, selections),
//! `surface` (surfaces, dual meshes),
//! `normals` (normals, measures), `operator` (parameters, operators, apply, CSR), `geodesic`
//! (diffusion, geodesic distance), `spectral` (eigenpairs); `enums` holds every C enumeration
//! and its one conversion from `int`.
//!
//! * Opaque handles, created through out-parameters by `digilap_*_new` / `_from_*` /
//!   `_extract` / `_compute`, released by `digilap_*_free` (NULL allowed).
//! * Every function returns a [`digilap_status`]; the message of the last failure on the calling
//!   thread is `digilap_last_error()`. Every export runs inside `guard` (private), which catches panics:
//!   none crosses the boundary ([`digilap_status::DIGILAP_PANIC`]).
//! * Arrays cross as pointer + length. Input arrays of the wrong length are
//!   `DIGILAP_WRONG_LENGTH`; caller output buffers must have the exact length
//!   (`DIGILAP_BUFFER_TOO_SMALL` otherwise, with the required length in the message); sizes are
//!   queried first. NULL pointers and NaN/∞ parameters are rejected with a status.
//! * On failure, out-parameters and caller buffers are left untouched (each function's doc says
//!   where it is otherwise). Handles own what they need (a surface keeps its own copy of the
//!   volume, an operator its points and weights): they may be freed in any order.
//! * `*_free` functions accept NULL and run inside the panic boundary too.
//! * **Thread safety.** Every handle is immutable after creation: const handles may be shared
//!   and used from several threads at once (operators parallelise internally with rayon).
//!   Freeing a handle while another thread uses it is undefined, as in any C API.

#![allow(non_camel_case_types)]

mod enums;
mod geodesic;
mod image;
mod normals;
mod operator;
mod spectral;
mod surface;
mod volume;

pub use enums::*;
pub use geodesic::*;
pub use image::*;
pub use normals::*;
pub use operator::*;
pub use spectral::*;
pub use surface::*;
pub use volume::*;

use crate::error::Error;
use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Status codes. Values are fixed and never renumbered.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum digilap_status {
    /// Success.
    DIGILAP_OK = 0,
    /// A parameter is out of its documented domain (NaN, ∞, negative step, wrong kind, …).
    DIGILAP_INVALID_ARGUMENT = 1,
    /// A required pointer is NULL.
    DIGILAP_NULL_POINTER = 2,
    /// A caller's output buffer has the wrong length (the message gives the required one).
    DIGILAP_BUFFER_TOO_SMALL = 3,
    /// Malformed text or file contents.
    DIGILAP_PARSE_ERROR = 4,
    /// An operating-system I/O error.
    DIGILAP_IO_ERROR = 5,
    /// A size beyond the library's limits.
    DIGILAP_TOO_LARGE = 6,
    /// Memory could not be reserved.
    DIGILAP_OUT_OF_MEMORY = 7,
    /// A caller's callback reported a failure.
    DIGILAP_CALLBACK_FAILED = 8,
    /// An input array has the wrong length (the message gives the required one).
    DIGILAP_WRONG_LENGTH = 9,
    /// An iterative solver (conjugate gradient, Krylov eigensolver) did not converge within its
    /// iteration budget.
    DIGILAP_NOT_CONVERGED = 10,
    /// An internal error (a caught panic): a bug, please report it.
    DIGILAP_PANIC = 99,
}

/// An error at the boundary: a status and its message (what `digilap_last_error` returns).
/// Also the error of the C enumerations' `TryFrom<c_int>`.
#[derive(Debug)]
pub struct FfiError {
    pub(crate) status: digilap_status,
    pub(crate) message: String,
}

impl From<Error> for FfiError {
    fn from(e: Error) -> Self {
        let status = match &e {
            Error::InvalidArgument(_) => digilap_status::DIGILAP_INVALID_ARGUMENT,
            Error::Parse(_) => digilap_status::DIGILAP_PARSE_ERROR,
            Error::TooLarge(_) => digilap_status::DIGILAP_TOO_LARGE,
            Error::OutOfMemory(_) => digilap_status::DIGILAP_OUT_OF_MEMORY,
            Error::Io { .. } => digilap_status::DIGILAP_IO_ERROR,
            Error::NotConverged(_) => digilap_status::DIGILAP_NOT_CONVERGED,
        };
        FfiError {
            status,
            message: e.to_string(),
        }
    }
}

impl FfiError {
    pub(crate) fn new(status: digilap_status, message: impl Into<String>) -> FfiError {
        FfiError {
            status,
            message: message.into(),
        }
    }

    pub(crate) fn invalid(message: impl Into<String>) -> FfiError {
        FfiError::new(digilap_status::DIGILAP_INVALID_ARGUMENT, message)
    }
}

/// A result at the boundary.
pub type FfiResult<T> = std::result::Result<T, FfiError>;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    let clean: Vec<u8> = message.bytes().filter(|&b| b != 0).collect();
    let text = CString::new(clean).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
}

/// Runs `body`, converting errors and panics into a status and the thread's last message.
pub(crate) fn guard(body: impl FnOnce() -> FfiResult<()>) -> digilap_status {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => {
            set_last_error("");
            digilap_status::DIGILAP_OK
        }
        Ok(Err(e)) => {
            set_last_error(&e.message);
            e.status
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(&format!("internal error (panic): {what}"));
            digilap_status::DIGILAP_PANIC
        }
    }
}

/// The message of the last failed call on this thread ("" after a success). The pointer stays
/// valid until the next digilap call on the same thread. Never NULL.
#[no_mangle]
pub extern "C" fn digilap_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The library version, e.g. `"0.1.0"` (static storage, never NULL).
#[no_mangle]
pub extern "C" fn digilap_version() -> *const c_char {
    static VERSION: &CStr =
        match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
            Ok(v) => v,
            Err(_) => c"unknown",
        };
    VERSION.as_ptr()
}

/// A `&T` from a handle pointer, or `DIGILAP_NULL_POINTER`.
pub(crate) fn handle<'a, T>(ptr: *const T, name: &str) -> FfiResult<&'a T> {
    // SAFETY: the caller passes a pointer obtained from this library (or NULL, checked here).
    unsafe { ptr.as_ref() }.ok_or_else(|| {
        FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        )
    })
}

/// An optional handle (NULL → `None`).
pub(crate) fn optional_handle<'a, T>(ptr: *const T) -> Option<&'a T> {
    // SAFETY: the caller passes a pointer obtained from this library, or NULL.
    unsafe { ptr.as_ref() }
}

/// An input slice `ptr[0..len]`, or `DIGILAP_NULL_POINTER` (NULL is allowed when `len == 0`).
pub(crate) fn input_slice<'a, T>(ptr: *const T, len: usize, name: &str) -> FfiResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        ));
    }
    if len > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(FfiError::invalid(format!("{name}: length {len} is absurd")));
    }
    // SAFETY: non-NULL, and the caller promises `len` readable elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// An output slice that must have exactly `expected` elements.
pub(crate) fn output_slice<'a, T>(
    ptr: *mut T,
    len: usize,
    expected: usize,
    name: &str,
) -> FfiResult<&'a mut [T]> {
    if len != expected {
        return Err(FfiError::new(
            digilap_status::DIGILAP_BUFFER_TOO_SMALL,
            format!("{name} has length {len}, {expected} required"),
        ));
    }
    if expected == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        ));
    }
    // SAFETY: non-NULL, and the caller promises `len` writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// Copies `rows` (K values each) into the caller buffer `ptr[0..len]`, `len = K·rows.len()`.
pub(crate) fn copy_rows<T: Copy, const K: usize>(
    ptr: *mut T,
    len: usize,
    rows: &[[T; K]],
    name: &str,
) -> FfiResult<()> {
    let out = output_slice(ptr, len, K * rows.len(), name)?;
    for (o, row) in out.chunks_exact_mut(K).zip(rows) {
        o.copy_from_slice(row);
    }
    Ok(())
}

/// Writes `value` through an out-pointer, or `DIGILAP_NULL_POINTER`.
pub(crate) fn write_out<T>(ptr: *mut T, value: T, name: &str) -> FfiResult<()> {
    if ptr.is_null() {
        return Err(FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        ));
    }
    // SAFETY: non-NULL out-pointer from the caller.
    unsafe { ptr.write(value) };
    Ok(())
}

/// A UTF-8 string from a C string.
pub(crate) fn input_str<'a>(ptr: *const c_char, name: &str) -> FfiResult<&'a str> {
    if ptr.is_null() {
        return Err(FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        ));
    }
    // SAFETY: the caller passes a NUL-terminated string.
    unsafe { CStr::from_ptr(ptr) }
        .to_str()
        .map_err(|_| FfiError::invalid(format!("{name} is not UTF-8")))
}

/// A finite parameter.
pub(crate) fn finite(value: f64, name: &str) -> FfiResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(FfiError::invalid(format!(
            "{name} must be finite, got {value}"
        )))
    }
}

/// Boxes a handle into an out-pointer (after checking it is not NULL).
pub(crate) fn emit<T>(out: *mut *mut T, value: T, name: &str) -> FfiResult<()> {
    if out.is_null() {
        return Err(FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        ));
    }
    // SAFETY: non-NULL out-pointer from the caller.
    unsafe { out.write(Box::into_raw(Box::new(value))) };
    Ok(())
}

/// Frees a handle created by [`emit`] (NULL allowed), inside the panic boundary: a panic in a
/// destructor is caught (and reported through `digilap_last_error`), never unwound into C.
pub(crate) fn release<T>(ptr: *mut T) {
    let _ = guard(|| {
        if !ptr.is_null() {
            // SAFETY: created by `Box::into_raw` in `emit`, freed once by contract.
            drop(unsafe { Box::from_raw(ptr) });
        }
        Ok(())
    });
}

/// A grid from optional C arrays: `spacing[3]` (NULL: 1), `origin[3]` (NULL: 0) and
/// `direction[9]` (row-major; NULL: identity), checked (positive spacing, orthonormal direction).
pub(crate) fn read_grid(
    spacing: *const f64,
    origin: *const f64,
    direction: *const f64,
) -> FfiResult<crate::grid::Grid> {
    let mut grid = crate::grid::Grid::default();
    if !spacing.is_null() {
        let s = input_slice(spacing, 3, "spacing")?;
        grid.spacing = [s[0], s[1], s[2]];
    }
    if !origin.is_null() {
        let o = input_slice(origin, 3, "origin")?;
        grid.origin = [o[0], o[1], o[2]];
    }
    if !direction.is_null() {
        let m = input_slice(direction, 9, "direction")?;
        for r in 0..3 {
            for c in 0..3 {
                grid.direction[r][c] = m[3 * r + c];
            }
        }
    }
    grid.check()?;
    Ok(grid)
}

/// Copies a grid to optional C arrays `spacing[3]`, `origin[3]`, `direction[9]` (row-major).
pub(crate) fn write_grid(
    grid: &crate::grid::Grid,
    spacing: *mut f64,
    origin: *mut f64,
    direction: *mut f64,
) -> FfiResult<()> {
    if !spacing.is_null() {
        output_slice(spacing, 3, 3, "spacing")?.copy_from_slice(&grid.spacing);
    }
    if !origin.is_null() {
        output_slice(origin, 3, 3, "origin")?.copy_from_slice(&grid.origin);
    }
    if !direction.is_null() {
        output_slice(direction, 9, 9, "direction")?.copy_from_slice(&grid.direction.concat());
    }
    Ok(())
}

/// `dims[3]` of a voxel buffer of `len` elements named `what`: the dimensions are checked
/// against the volume limits and `len` against their product (`DIGILAP_WRONG_LENGTH`).
pub(crate) fn voxel_dims(dims: *const usize, len: usize, what: &str) -> FfiResult<[usize; 3]> {
    let d = input_slice(dims, 3, "dims")?;
    let d = [d[0], d[1], d[2]];
    let count = crate::volume::checked_voxel_count(d.map(|v| v as u64))?;
    if len != count {
        return Err(FfiError::new(
            digilap_status::DIGILAP_WRONG_LENGTH,
            format!(
                "{what} has {len} voxels, {}·{}·{} = {count} required",
                d[0], d[1], d[2]
            ),
        ));
    }
    Ok(d)
}
