//! Values between surfels and a caller's points: `digilap_transfer_to_points`,
//! `digilap_transfer_to_surface`, `digilap_surface_nearest`.

use super::context::{digilap_context, guard_in, run};
use super::normals::digilap_measures;
use super::surface::digilap_surface;
use super::{digilap_status, finite, handle, input_slice, optional_handle, output_slice, FfiError};
use digilap::transfer::{nearest_points, Transfer};

/// Carries `field_count` per-surfel fields to `point_count` points (a caller's mesh vertices,
/// world coordinates): `values[field_count · n]` holds the fields one after the other (`n` =
/// surfels; eigenvectors come this way), `out[field_count · point_count]` receives them in the
/// same layout. The interpolation is the normalized Gaussian average of width `width` (length
/// units; ≤ 0: `h/√2`) over nearby surfels weighted by `measures` (NULL: face areas), with one
/// Richardson step against its smoothing bias (docs/design.md, "Meshes in"); constants are
/// reproduced exactly. `out_len` other than `field_count · point_count` is
/// `DIGILAP_BUFFER_TOO_SMALL`; non-finite points or values, or an empty surface, are
/// `DIGILAP_INVALID_ARGUMENT`. On failure `out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_transfer_to_points(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    measures: *const digilap_measures,
    points: *const f64,
    point_count: usize,
    width: f64,
    values: *const f64,
    field_count: usize,
    out: *mut f64,
    out_len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let measures = optional_handle(measures).map(|m| &m.inner);
        let absurd = || FfiError::invalid("point or field count is absurd");
        let points = point_array(points, point_count)?;
        let values_len = field_count.checked_mul(s.len()).ok_or_else(absurd)?;
        let values = input_slice(values, values_len, "values")?;
        let expected = field_count.checked_mul(point_count).ok_or_else(absurd)?;
        let out = output_slice(out, out_len, expected, "out")?;
        let width = finite(width, "width")?;
        let width = (width > 0.0).then_some(width);
        carry(ctx, values, field_count, out, || {
            Transfer::new(s, measures, &points, width)
        })
    })
}

/// Carries `field_count` fields given at `point_count` points (a caller's mesh vertices,
/// world coordinates, `points[3·point_count]`) to the surface's surfels: `values[field_count ·
/// point_count]` holds the fields one after the other, `out[field_count · n]` (`n` = surfels)
/// receives them in the same layout. The same bias-corrected normalized Gaussian average as
/// `digilap_transfer_to_points`, with the points (of equal weight) in the surfels' place;
/// width `width` (length units; ≤ 0: `max(h/√2, √2·d)`, `d` the root mean square distance
/// from a surfel to its nearest point, so that a mesh coarser than the voxels is still
/// averaged over several vertices). Constants are reproduced exactly. `out_len` other than
/// `field_count · n` is `DIGILAP_BUFFER_TOO_SMALL`; no point, non-finite points or values, or
/// an empty surface, are `DIGILAP_INVALID_ARGUMENT`. `O((n + point_count)·k)` for `k` points
/// within reach. On failure `out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_transfer_to_surface(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    points: *const f64,
    point_count: usize,
    width: f64,
    values: *const f64,
    field_count: usize,
    out: *mut f64,
    out_len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let absurd = || FfiError::invalid("point or field count is absurd");
        let points = point_array(points, point_count)?;
        let values_len = field_count.checked_mul(point_count).ok_or_else(absurd)?;
        let values = input_slice(values, values_len, "values")?;
        let expected = field_count.checked_mul(s.len()).ok_or_else(absurd)?;
        let out = output_slice(out, out_len, expected, "out")?;
        let width = finite(width, "width")?;
        let width = (width > 0.0).then_some(width);
        carry(ctx, values, field_count, out, || {
            Transfer::to_surface(&points, s, width)
        })
    })
}

/// The surfel nearest to each of `point_count` points (`points[3·point_count]`, world
/// coordinates) into `ids[point_count]` (the lowest index among equally near surfels), e.g. the
/// source surfels of a geodesic from a caller's selected vertices. A `len` other than
/// `point_count` is `DIGILAP_BUFFER_TOO_SMALL`; non-finite points or an empty surface are
/// `DIGILAP_INVALID_ARGUMENT`. `O(point_count·k)` after an `O(n)` bucket grid. On failure `ids`
/// is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_surface_nearest(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    points: *const f64,
    point_count: usize,
    ids: *mut u32,
    len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let points = point_array(points, point_count)?;
        let out = output_slice(ids, len, point_count, "ids")?;
        if s.is_empty() {
            return Err(FfiError::invalid("the surface has no surfel"));
        }
        let near = run(ctx, "nearest surfels", || {
            nearest_points(&s.positions(), &points)
        })?;
        for (o, (i, _)) in out.iter_mut().zip(near) {
            // Surfel counts fit u32 (the surface's own limit).
            *o = i as u32;
        }
        Ok(())
    })
}

/// Builds a transfer in the context and carries `field_count` fields of `values` through it
/// into `out` (checked by the caller to hold them); `out` is untouched on failure.
fn carry(
    ctx: *mut digilap_context,
    values: &[f64],
    field_count: usize,
    out: &mut [f64],
    build: impl FnOnce() -> digilap::Result<Transfer> + Send,
) -> Result<(), FfiError> {
    let moved = run(ctx, "transfer", || {
        let transfer = build()?;
        if field_count == 0 {
            return Ok(Vec::new());
        }
        transfer.apply_many(values)
    })?;
    out.copy_from_slice(&moved);
    Ok(())
}

/// `points[3·count]` as points, with the length checked against overflow.
fn point_array(points: *const f64, count: usize) -> Result<Vec<[f64; 3]>, FfiError> {
    let len = count
        .checked_mul(3)
        .ok_or_else(|| FfiError::invalid("point count is absurd"))?;
    Ok(input_slice(points, len, "points")?
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}
