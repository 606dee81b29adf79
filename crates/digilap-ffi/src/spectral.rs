//! Eigenpairs: `digilap_eigenpairs`.

use super::context::{digilap_context, guard_in, run};
use super::operator::digilap_operator;
use super::{
    digilap_status, emit, finite, guard, handle, output_slice, release, write_out, FfiError,
};
use digilap::spectral::{dense_eigenpairs, smallest_eigenpairs, EigenOptions, Eigenpairs};
use std::ffi::c_int;

/// Eigenpairs of `(−M·L)x = λMx`. Immutable; shareable across threads.
pub struct digilap_eigenpairs {
    pub(crate) inner: Eigenpairs,
}

/// The first `k` eigenpairs of `(−M·L)x = λMx` (block Krylov; `dense != 0`: dense
/// diagonalisation), relative residual `tolerance` (Krylov only; 1e-10 is a good default).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (k
/// = 0 or k > n, a tolerance that is not finite and positive, an operator that is not self-
/// adjoint (mean-value)); `DIGILAP_TOO_LARGE` (`dense` with n above 20000, or a working set
/// above the context's memory budget); `DIGILAP_NOT_CONVERGED` (the Krylov method did not reach
/// `tolerance`); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_compute(
    ctx: *mut digilap_context,
    op: *const digilap_operator,
    k: usize,
    dense: c_int,
    tolerance: f64,
    out: *mut *mut digilap_eigenpairs,
) -> digilap_status {
    guard_in(ctx, || {
        let o = &handle(op, "op")?.inner;
        let inner = if dense != 0 {
            run(ctx, "eigenpairs", || {
                dense_eigenpairs(o.as_ref(), Some(k), 0.0, k.min(512))
            })?
        } else {
            let options = EigenOptions {
                tolerance: finite(tolerance, "tolerance")?,
                ..EigenOptions::default()
            };
            run(ctx, "eigenpairs", || {
                smallest_eigenpairs(o.as_ref(), k, &options)
            })?
        };
        emit(out, digilap_eigenpairs { inner }, "out")
    })
}

/// Frees eigenpairs (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_free(pairs: *mut digilap_eigenpairs) {
    release(pairs)
}

/// Number of pairs `k`, operator size `n` and the largest residual `‖Lx + λx‖_M`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_info(
    pairs: *const digilap_eigenpairs,
    k: *mut usize,
    n: *mut usize,
    residual_max: *mut f64,
) -> digilap_status {
    guard(|| {
        let p = &handle(pairs, "pairs")?.inner;
        write_out(k, p.len(), "k")?;
        write_out(n, p.dimension(), "n")?;
        write_out(residual_max, p.residual_max(), "residual_max")
    })
}

/// Eigenvalues `λ_0 ≤ … ≤ λ_{k−1}` (of `−L`, length⁻²) into `values[k]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_values(
    pairs: *const digilap_eigenpairs,
    values: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let p = &handle(pairs, "pairs")?.inner;
        output_slice(values, len, p.len(), "values")?.copy_from_slice(p.values());
        Ok(())
    })
}

/// Eigenvector `index` (M-orthonormal) into `vector[n]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_vector(
    pairs: *const digilap_eigenpairs,
    index: usize,
    vector: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let p = &handle(pairs, "pairs")?.inner;
        if index >= p.len() {
            return Err(FfiError::invalid(format!(
                "eigenvector {index} of {}",
                p.len()
            )));
        }
        output_slice(vector, len, p.dimension(), "vector")?.copy_from_slice(p.vector(index));
        Ok(())
    })
}
