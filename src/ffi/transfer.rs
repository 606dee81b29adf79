//! Values from surfels to a caller's points: `digilap_transfer_to_points`.

use super::context::{digilap_context, guard_in, run};
use super::normals::digilap_measures;
use super::surface::digilap_surface;
use super::{digilap_status, finite, handle, input_slice, optional_handle, output_slice, FfiError};
use crate::transfer::Transfer;

/// Carries `field_count` per-surfel fields to `point_count` points (a caller's mesh vertices,
/// world coordinates): `values[field_count · n]` holds the fields one after the other (`n` =
/// surfels; eigenvectors come this way), `out[field_count · point_count]` receives them in the
/// same layout. The interpolation is the normalized Gaussian average of width `width` (length
/// units; ≤ 0: `h/√2`) over nearby surfels weighted by `measures` (NULL: face areas), with one
/// Richardson step against its smoothing bias (docs/design.md, "Meshes in"); constants are
/// reproduced exactly. `out_len` other than `field_count · point_count` is
/// `DIGILAP_BUFFER_TOO_SMALL`; non-finite points or values, or an empty surface, are
/// `DIGILAP_INVALID_ARGUMENT`. On failure `out` is left untouched.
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
        let coordinates = input_slice(
            points,
            point_count.checked_mul(3).ok_or_else(absurd)?,
            "points",
        )?;
        let values_len = field_count.checked_mul(s.len()).ok_or_else(absurd)?;
        let values = input_slice(values, values_len, "values")?;
        let expected = field_count.checked_mul(point_count).ok_or_else(absurd)?;
        let out = output_slice(out, out_len, expected, "out")?;
        let width = finite(width, "width")?;
        let width = (width > 0.0).then_some(width);
        let points: Vec<[f64; 3]> = coordinates
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let moved = run(ctx, "transfer", || {
            let transfer = Transfer::new(s, measures, &points, width)?;
            if field_count == 0 {
                return Ok(Vec::new());
            }
            transfer.apply_many(values)
        })?;
        out.copy_from_slice(&moved);
        Ok(())
    })
}
