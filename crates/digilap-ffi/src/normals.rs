//! Normals and measures: `digilap_normals`, `digilap_measures`.

use super::context::{digilap_context, guard_in, run};
use super::enums::digilap_estimator;
use super::input_exact;
use super::surface::digilap_surface;
use super::volume::digilap_shape;
use super::{
    copy_rows, digilap_status, emit, finite, guard, handle, optional_handle, output_slice, release,
    FfiError,
};
use digilap::pipeline::IiRule;
use digilap::{NormalField, SurfelMeasures};
use std::ffi::c_int;

/// A unit normal per surfel. Immutable; shareable across threads.
pub struct digilap_normals {
    pub(crate) inner: NormalField,
}

/// Surfel measures μ, with the normals they were made from (the polygonal operator's corrected
/// normals). Immutable; shareable across threads.
pub struct digilap_measures {
    pub(crate) inner: SurfelMeasures,
    pub(crate) normals: NormalField,
}

/// Estimates surfel normals. `shape` is needed (non-NULL) for `DIGILAP_NORMALS_EXACT` only;
/// `radius` is the II ball radius in length units (≤ 0: the scale-aware default `ℓ·(h/ℓ)^0.33`,
/// ℓ = `digilap_surface_length_scale`, h the largest grid spacing; DGtal's `3·h^0.33` assumes an
/// object of size 5–10).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_normals_estimate(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    estimator: c_int,
    radius: f64,
    shape: *const digilap_shape,
    out: *mut *mut digilap_normals,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        use digilap_estimator as E;
        let inner = match E::try_from(estimator)? {
            E::DIGILAP_NORMALS_TRIVIAL => NormalField::trivial(s),
            E::DIGILAP_NORMALS_EXACT => {
                let shape = handle(shape, "shape")?.inner.as_ref();
                run(ctx, "normals", || Ok(NormalField::exact(s, shape)))?
            }
            E::DIGILAP_NORMALS_II => {
                // The library's rule (the command line's too); a radius ≤ 0 asks for it.
                let rule = IiRule {
                    radius: (finite(radius, "radius")? > 0.0).then_some(radius),
                    ..IiRule::default()
                };
                let ii = rule.estimator(rule.radius_on(s)?);
                run(ctx, "normals", || NormalField::integral_invariant(s, &ii))?
            }
        };
        emit(out, digilap_normals { inner }, "out")
    })
}

/// Caller-supplied normals `xyz[3n]` (normalised; each must be finite and non-zero), one per
/// surfel of `surface`; or, with `surface` NULL, one per vertex of a caller's mesh (`n =
/// len/3`, for `digilap_geodesic_distance` on an operator from `digilap_operator_from_mesh`).
/// A `len` other than `3n` is `DIGILAP_WRONG_LENGTH`. On failure `*out` is left untouched. The
/// new handle owns everything it needs: handles may be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_WRONG_LENGTH` (an
/// input array is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_normals_from_array(
    surface: *const digilap_surface,
    xyz: *const f64,
    len: usize,
    out: *mut *mut digilap_normals,
) -> digilap_status {
    guard(|| {
        let surface = optional_handle(surface).map(|s| &s.inner);
        if surface.is_none() && xyz.is_null() {
            return Err(FfiError::null_pointer("xyz"));
        }
        if surface.is_none() && len == 0 {
            return Err(FfiError::invalid(
                "no normal (and no surface to say how many)",
            ));
        }
        let required = match surface {
            Some(s) => 3 * s.len(),
            None => len - len % 3,
        };
        let v = input_exact(xyz, len, required, "xyz", "")?;
        let normals = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let inner = match surface {
            Some(s) => NormalField::from_vectors(s, normals)?,
            None => NormalField::from_point_vectors(normals)?,
        };
        emit(out, digilap_normals { inner }, "out")
    })
}

/// Frees normals (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_normals_free(normals: *mut digilap_normals) {
    release(normals)
}

/// The normals into `xyz[3n]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_normals_copy(
    normals: *const digilap_normals,
    xyz: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        copy_rows(
            xyz,
            len,
            handle(normals, "normals")?.inner.as_slice(),
            "xyz",
        )
    })
}

/// Surfel measures `μ = h²·|n·n_trivial|` from normals. The handle keeps a copy of the normals:
/// `DIGILAP_OP_POLYGONAL` takes them from it.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_TOO_LARGE` (a size
/// beyond the library's limits or the context's memory budget); `DIGILAP_CANCELLED` (the
/// context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_measures_new(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    normals: *const digilap_normals,
    out: *mut *mut digilap_measures,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let normals = &handle(normals, "normals")?.inner;
        let inner = run(ctx, "measures", || SurfelMeasures::new(s, normals))?;
        let normals = normals.clone();
        emit(out, digilap_measures { inner, normals }, "out")
    })
}

/// Frees measures (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_measures_free(measures: *mut digilap_measures) {
    release(measures)
}

/// The measures into `mu[n]` (area units).
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_measures_copy(
    measures: *const digilap_measures,
    mu: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let m = &handle(measures, "measures")?.inner;
        output_slice(mu, len, m.values().len(), "mu")?.copy_from_slice(m.values());
        Ok(())
    })
}
