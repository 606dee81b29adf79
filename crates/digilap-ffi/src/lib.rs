//! The C ABI: thin glue over the Rust API (no geometry here). Rules: `docs/design.md`, "C ABI".
//!
//! One file per handle family: `volume` (shapes, volumes), `image` (images, selections),
//! `surface` (surfaces, dual meshes),
//! `normals` (normals, measures), `operator` (parameters, operators, apply, CSR), `geodesic`
//! (diffusion, geodesic distance), `spectral` (eigenpairs), `transfer` (values to a caller's
//! points); meshes come in through `volume` (voxelization) and `operator` (operators on a
//! caller's mesh); `enums` holds every C enumeration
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

mod context;
mod enums;
mod function;
mod geodesic;
mod image;
mod normals;
mod operator;
mod shape_dna;
mod spectral;
mod surface;
mod transfer;
mod volume;

pub use context::*;
pub use enums::*;
pub use function::digilap_points_fn;
pub use geodesic::*;
pub use image::*;
pub use normals::*;
pub use operator::*;
pub use shape_dna::*;
pub use spectral::*;
pub use surface::*;
pub use transfer::*;
pub use volume::*;

use digilap::error::Error;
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
    /// The context's progress callback asked to stop: the call returned early, leaving its
    /// outputs untouched (see each function for caller buffers).
    DIGILAP_CANCELLED = 11,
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
            Error::Cancelled => digilap_status::DIGILAP_CANCELLED,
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

    /// `DIGILAP_NULL_POINTER`: "`name` is NULL".
    pub(crate) fn null_pointer(name: &str) -> FfiError {
        FfiError::new(
            digilap_status::DIGILAP_NULL_POINTER,
            format!("{name} is NULL"),
        )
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

/// Copies the message of the last failed call on this thread to `buf[len]`, NUL-terminated
/// (truncated to `len − 1` bytes if longer; nothing is written when `buf` is NULL or `len` is 0),
/// and its length including the NUL to `*needed` (may be NULL). A host that reads errors later,
/// from another thread, copies them right after the failed call. Returns `DIGILAP_OK` when the
/// whole message fit, `DIGILAP_BUFFER_TOO_SMALL` when it did not (query with `len = 0` first).
/// Leaves the thread's message as it is (unlike every other call).
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_BUFFER_TOO_SMALL`
/// (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_last_error_copy(
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> digilap_status {
    let copy = || LAST_ERROR.with(|e| copy_message(&e.borrow(), buf, len, needed));
    catch_unwind(copy).unwrap_or(digilap_status::DIGILAP_PANIC)
}

/// The body of the `_last_error` copies: `message` to `buf[len]` (truncated, NUL-terminated),
/// its length with the NUL to `*needed` (may be NULL); whether it all fit, as a status.
fn copy_message(
    message: &CStr,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> digilap_status {
    let bytes = message.to_bytes_with_nul();
    if !needed.is_null() {
        let _ = write_out(needed, bytes.len(), "needed");
    }
    if copy_truncated(bytes, buf, len) {
        digilap_status::DIGILAP_OK
    } else {
        digilap_status::DIGILAP_BUFFER_TOO_SMALL
    }
}

/// Copies the NUL-terminated `bytes` to `buf[len]`, truncated to `len − 1` bytes and
/// NUL-terminated (nothing when `buf` is NULL or `len` is 0). Whether all of it fit.
fn copy_truncated(bytes: &[u8], buf: *mut c_char, len: usize) -> bool {
    if buf.is_null() || len == 0 {
        return bytes.len() <= len;
    }
    let kept = (bytes.len() - 1).min(len - 1);
    // SAFETY: the caller's buffer has `len > kept` bytes.
    unsafe {
        std::ptr::copy_nonoverlapping(bytes.as_ptr().cast::<c_char>(), buf, kept);
        buf.add(kept).write(0);
    }
    kept + 1 == bytes.len()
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
    unsafe { ptr.as_ref() }.ok_or_else(|| FfiError::null_pointer(name))
}

/// An optional handle (NULL → `None`).
pub(crate) fn optional_handle<'a, T>(ptr: *const T) -> Option<&'a T> {
    // SAFETY: the caller passes a pointer obtained from this library, or NULL.
    unsafe { ptr.as_ref() }
}

/// The caller's input array of exactly `expected` elements: `DIGILAP_WRONG_LENGTH` (naming the
/// array, both lengths and, in `rule`, how the required one follows from the inputs) when `len`
/// differs, then [`input_slice`]'s checks.
pub(crate) fn input_exact<'a, T>(
    ptr: *const T,
    len: usize,
    expected: usize,
    name: &str,
    rule: &str,
) -> FfiResult<&'a [T]> {
    if len != expected {
        return Err(FfiError::new(
            digilap_status::DIGILAP_WRONG_LENGTH,
            format!("{name} has length {len}, {rule}{expected} required"),
        ));
    }
    input_slice(ptr, len, name)
}

/// An input slice `ptr[0..len]`, or `DIGILAP_NULL_POINTER` (NULL is allowed when `len == 0`).
pub(crate) fn input_slice<'a, T>(ptr: *const T, len: usize, name: &str) -> FfiResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(FfiError::null_pointer(name));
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
        return Err(FfiError::null_pointer(name));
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
        return Err(FfiError::null_pointer(name));
    }
    // SAFETY: non-NULL out-pointer from the caller.
    unsafe { ptr.write(value) };
    Ok(())
}

/// An options struct that can grow (the ABI rule of `docs/design.md`, "C ABI"): its first field
/// is `struct_size`, the caller's `sizeof` of it, and the library reads only the bytes that size
/// covers. Fields are only ever appended, at offsets at or past every earlier release's size,
/// and no struct has padding (a test checks it), so every byte is a field.
///
/// # Safety
/// Implementors are `#[repr(C)]`, start with `struct_size: usize`, have no padding, and every
/// byte pattern a caller may write is a valid value (integers, floats, raw pointers).
pub(crate) unsafe trait SizedOptions: Copy {
    /// Name in messages, e.g. `"digilap_operator_params"`.
    const NAME: &'static str;
    /// Bytes of the first release (the smallest `struct_size` accepted).
    const FIRST_RELEASE_SIZE: usize;
    /// The library's defaults, `struct_size = size_of::<Self>()`.
    fn defaults() -> Self;
}

/// Fills a caller's options struct of `size` bytes (its `sizeof`) with the defaults: the fields
/// the size covers, `struct_size = size`, and zeros in a larger caller's fields this library does
/// not know. On failure nothing is written.
pub(crate) fn write_defaults<T: SizedOptions>(ptr: *mut T, size: usize) -> FfiResult<()> {
    if ptr.is_null() {
        return Err(FfiError::null_pointer(T::NAME));
    }
    check_options_size::<T>(size)?;
    let mut defaults = T::defaults();
    let known = size.min(std::mem::size_of::<T>());
    // SAFETY: the caller's struct has `size` bytes (its own sizeof); `T` starts with a usize.
    unsafe {
        (&mut defaults as *mut T).cast::<usize>().write(size);
        std::ptr::copy_nonoverlapping((&defaults as *const T).cast::<u8>(), ptr.cast(), known);
        std::ptr::write_bytes(ptr.cast::<u8>().add(known), 0, size - known);
    }
    Ok(())
}

/// Reads a caller's options struct: fields past its `struct_size` (an older header) take the
/// defaults; a larger struct (a newer header) is accepted when every field this library does not
/// know is zero, refused otherwise (the caller asks for something this library cannot do).
pub(crate) fn read_options<T: SizedOptions>(ptr: *const T) -> FfiResult<T> {
    if ptr.is_null() {
        return Err(FfiError::null_pointer(T::NAME));
    }
    // SAFETY: non-NULL; every version of the struct starts with its usize size.
    let size = unsafe { ptr.cast::<usize>().read_unaligned() };
    check_options_size::<T>(size)?;
    let mut value = T::defaults();
    let known = size.min(std::mem::size_of::<T>());
    // SAFETY: the caller's struct has `size` bytes; `T` accepts any bytes in its fields.
    let unknown = unsafe {
        std::ptr::copy_nonoverlapping(ptr.cast::<u8>(), (&mut value as *mut T).cast(), known);
        std::slice::from_raw_parts(ptr.cast::<u8>().add(known), size - known)
    };
    if let Some(at) = unknown.iter().position(|&b| b != 0) {
        return Err(FfiError::invalid(format!(
            "{}: byte {} is set, past the {} bytes this library knows (a newer header asks for \
             an option this library does not have)",
            T::NAME,
            known + at,
            known
        )));
    }
    Ok(value)
}

/// `size` is a plausible `struct_size` of `T`: at least its first release's, at most 64 KiB.
fn check_options_size<T: SizedOptions>(size: usize) -> FfiResult<()> {
    if size < T::FIRST_RELEASE_SIZE || size > 1 << 16 {
        return Err(FfiError::invalid(format!(
            "{}: struct_size {size} is below the first release's {} bytes or above 64 KiB (this \
             library's is {}); initialise it with its _default function and sizeof",
            T::NAME,
            T::FIRST_RELEASE_SIZE,
            std::mem::size_of::<T>()
        )));
    }
    Ok(())
}

/// A UTF-8 string from a C string.
pub(crate) fn input_str<'a>(ptr: *const c_char, name: &str) -> FfiResult<&'a str> {
    if ptr.is_null() {
        return Err(FfiError::null_pointer(name));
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
        return Err(FfiError::null_pointer(name));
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
) -> FfiResult<digilap::grid::Grid> {
    let mut grid = digilap::grid::Grid::default();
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
    grid: &digilap::grid::Grid,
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
/// A caller's mesh from flat arrays: `vertices[3·vertex_count]`, `triangles[3·triangle_count]`.
pub(crate) fn caller_mesh(
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
) -> FfiResult<digilap::mesh::TriangleMesh> {
    let three = |n: usize, what: &str| {
        n.checked_mul(3)
            .ok_or_else(|| FfiError::invalid(format!("{what}: count {n} is absurd")))
    };
    let v = input_slice(vertices, three(vertex_count, "vertices")?, "vertices")?;
    let t = input_slice(triangles, three(triangle_count, "triangles")?, "triangles")?;
    Ok(digilap::mesh::TriangleMesh::from_flat(v, t)?)
}

pub(crate) fn voxel_dims(dims: *const usize, len: usize, what: &str) -> FfiResult<[usize; 3]> {
    let d = input_slice(dims, 3, "dims")?;
    let d = [d[0], d[1], d[2]];
    let count = digilap::volume::checked_voxel_count(d.map(|v| v as u64))?;
    if len != count {
        return Err(FfiError::new(
            digilap_status::DIGILAP_WRONG_LENGTH,
            format!(
                "{what} has length {len}, {}·{}·{} = {count} required",
                d[0], d[1], d[2]
            ),
        ));
    }
    Ok(d)
}

#[cfg(test)]
mod tests;
