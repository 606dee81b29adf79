//! Shapes and volumes: `digilap_shape`, `digilap_volume`.

use super::context::{digilap_context, guard_in, run};
use super::function::{digilap_points_fn, with_caller_function, CallerFunction};
use super::input_exact;
use super::voxel_dims;
use super::{
    digilap_status, emit, finite, guard, handle, input_slice, input_str, output_slice, read_grid,
    release, write_grid, write_out, FfiError,
};
use digilap::shape::{Aabb, ImplicitShape};
use digilap::voxelize::MeshGrid;
use digilap::{digitize, parse_shape, Digitization, Volume, Voxels};
use std::ffi::{c_char, c_int, c_void};

/// An implicit shape (built-in, by spec). Immutable; shareable across threads.
pub struct digilap_shape {
    // Shared: a recipe (`digilap_surface_from_shape`) holds it while the handle may be freed.
    pub(crate) inner: std::sync::Arc<dyn ImplicitShape>,
}

/// A binary volume with its grid step. Immutable; shareable across threads.
pub struct digilap_volume {
    pub(crate) inner: Volume,
}

/// A caller's implicit function: writes `f(point)` (inside where ≤ 0) to `*value` and returns
/// 0, or non-zero to abort. Called from the calling thread only.
pub type digilap_implicit_fn =
    Option<unsafe extern "C" fn(user: *mut c_void, point: *const f64, value: *mut f64) -> c_int>;

/// A caller's enclosure of its implicit function over a box: writes to `range[0..2]` a lower
/// and an upper bound of `f` over `lo[3]..hi[3]` and returns 0, or non-zero to abort. Bounds
/// that are not certain make the digitization wrong; ±∞ are fine.
pub type digilap_interval_fn = Option<
    unsafe extern "C" fn(
        user: *mut c_void,
        lo: *const f64,
        hi: *const f64,
        range: *mut f64,
    ) -> c_int,
>;

/// Parses a built-in shape spec (`"sphere"`, `"torus:R=1,r=0.4"`, `"poly:x^2+y^2+z^2-1"`, …).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_PARSE_ERROR` (malformed contents).
#[no_mangle]
pub extern "C" fn digilap_shape_from_spec(
    spec: *const c_char,
    out: *mut *mut digilap_shape,
) -> digilap_status {
    guard(|| {
        let inner = parse_shape(input_str(spec, "spec")?)?.into();
        emit(out, digilap_shape { inner }, "out")
    })
}

/// Frees a shape (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_shape_free(shape: *mut digilap_shape) {
    release(shape)
}

/// Gauss digitization of a shape at grid step `h` (> 0).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_volume_from_shape(
    ctx: *mut digilap_context,
    shape: *const digilap_shape,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard_in(ctx, || {
        let shape = handle(shape, "shape")?;
        let h = finite(h, "h")?;
        let inner = run(ctx, "digitization", || {
            digitize(shape.inner.as_ref(), &Digitization::step(h)).and_then(Voxels::into_dense)
        })?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// Voxelizes a caller's triangle mesh by its generalized winding number: a voxel is inside when
/// the winding number at its centre is ≥ ½ (sign taken so that an inward-oriented mesh gives
/// the same solid), so that holes, flipped or duplicated faces and self-intersections still give
/// a sensible solid; a closed, consistently oriented mesh gives its exact inside.
/// `vertices[3·vertex_count]` (x, y, z, length units), `triangles[3·triangle_count]` (indices).
/// The voxel size is `h` when `h > 0`; with `h == 0` it is the bounding box's longest side over
/// `resolution` (0: 256). Voxel `p` is centred at `h·p`; the box is the mesh's bounding box
/// plus 2 voxels. Negative or non-finite `h`, a mesh without triangles, or one enclosing no
/// voxel centre is `DIGILAP_INVALID_ARGUMENT`. On failure `*out` is left untouched. The new
/// handle owns everything it needs: handles may be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_volume_from_mesh(
    ctx: *mut digilap_context,
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    resolution: usize,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard_in(ctx, || {
        let mesh = super::caller_mesh(vertices, vertex_count, triangles, triangle_count)?;
        let h = finite(h, "h")?;
        let grid = if h > 0.0 {
            MeshGrid::Step(h)
        } else if h == 0.0 {
            MeshGrid::Resolution(if resolution == 0 { 256 } else { resolution })
        } else {
            return Err(FfiError::invalid(format!("h = {h} must be ≥ 0")));
        };
        let inner = run(ctx, "voxelization", || Volume::from_mesh(&mesh, grid))?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// Gauss digitization of a caller's function over the box `lo[3]..hi[3]` (padded by 2 voxels).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CALLBACK_FAILED` (the caller's callback returned non-zero).
#[no_mangle]
pub extern "C" fn digilap_volume_from_function(
    function: digilap_implicit_fn,
    user: *mut c_void,
    lo: *const f64,
    hi: *const f64,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    // No context: the digitization runs on the calling thread, as the header says.
    volume_of_function(
        std::ptr::null_mut(),
        CallerFunction::Point(function),
        user,
        [lo, hi],
        h,
        out,
    )
}

/// [`digilap_volume_from_function`] with a vectorized function, in a context: `function` is
/// given one row of the box per call (`count` = its x extent, `points[3·count]`, x, y, z each,
/// rows in storage order), one call at a time from one thread (the calling thread when `ctx` is
/// NULL, else one of the context's workers), and writes their values. The same voxels as the
/// one-point form for the same values.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CALLBACK_FAILED` (the caller's callback returned non-zero);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_volume_from_points_function(
    ctx: *mut digilap_context,
    function: digilap_points_fn,
    user: *mut c_void,
    lo: *const f64,
    hi: *const f64,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    volume_of_function(
        ctx,
        CallerFunction::Points(function),
        user,
        [lo, hi],
        h,
        out,
    )
}

/// The dense digitization of a caller's function, in the context (NULL: the calling thread).
fn volume_of_function(
    ctx: *mut digilap_context,
    function: CallerFunction,
    user: *mut c_void,
    [lo, hi]: [*const f64; 2],
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard_in(ctx, || {
        let bounds = caller_bounds(lo, hi)?;
        let how = Digitization::step(finite(h, "h")?);
        let inner = with_caller_function(function, None, user, |f, _| {
            run(ctx, "digitization", || {
                digilap::digitize_points_function(f, None, bounds, &how)
                    .and_then(Voxels::into_dense)
            })
        })?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// The box `lo[3]..hi[3]` a caller's function is digitized over (checked by the digitizer).
pub(crate) fn caller_bounds(lo: *const f64, hi: *const f64) -> super::FfiResult<Aabb> {
    let lo = input_slice(lo, 3, "lo")?;
    let hi = input_slice(hi, 3, "hi")?;
    Ok(Aabb {
        min: [lo[0], lo[1], lo[2]],
        max: [hi[0], hi[1], hi[2]],
    })
}

/// A volume from a mask of `nx·ny·nz` bytes (x fastest; non-zero = inside), grid step `h`,
/// lattice origin 0.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_WRONG_LENGTH` (`len` ≠ nx·ny·nz); `DIGILAP_TOO_LARGE` (more than 2³²
/// voxels).
#[no_mangle]
pub extern "C" fn digilap_volume_from_mask(
    mask: *const u8,
    len: usize,
    nx: usize,
    ny: usize,
    nz: usize,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard(|| {
        let count = digilap::volume::checked_voxel_count([nx as u64, ny as u64, nz as u64])?;
        let mask = input_exact(mask, len, count, "mask", &format!("{nx}·{ny}·{nz} = "))?;
        let inner = Volume::from_mask([nx, ny, nz], [0; 3], finite(h, "h")?, mask)?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// A volume from a mask of `nx·ny·nz` bytes (x fastest; non-zero = inside) on a physical grid:
/// voxel `(i, j, k)` sits at `origin + D·diag(spacing)·(i, j, k)` (length units), with
/// `spacing[3]` (NULL: 1), `origin[3]` (NULL: 0) and the orthonormal direction `D` as
/// `direction[9]` (row-major, column `c` the direction of index axis `c`; NULL: identity;
/// reflections allowed). Operators are computed with physical distances and do not depend on
/// the origin and direction; positions and normals are reported in the world.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_WRONG_LENGTH` (an input array is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget).
#[no_mangle]
pub extern "C" fn digilap_volume_from_mask_on_grid(
    mask: *const u8,
    len: usize,
    dims: *const usize,
    spacing: *const f64,
    origin: *const f64,
    direction: *const f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard(|| {
        let d = voxel_dims(dims, len, "mask")?;
        let grid = read_grid(spacing, origin, direction)?;
        let mask = input_slice(mask, len, "mask")?;
        let inner = Volume::from_mask(d, [0; 3], grid.h_max(), mask)?.with_grid(grid)?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// The volume's grid: `spacing[3]`, `origin[3]` (the world position of lattice point 0) and
/// `direction[9]` (row-major). Any output may be NULL.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_volume_grid(
    volume: *const digilap_volume,
    spacing: *mut f64,
    origin: *mut f64,
    direction: *mut f64,
) -> digilap_status {
    guard(|| {
        write_grid(
            handle(volume, "volume")?.inner.grid(),
            spacing,
            origin,
            direction,
        )
    })
}

/// Reads a DGtal `.vol` file (Version 2 or 3); the grid step is 1 (see
/// `digilap_volume_from_mask` for others).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_IO_ERROR` (the file cannot be read); `DIGILAP_PARSE_ERROR` (malformed
/// contents); `DIGILAP_TOO_LARGE` (a header with absurd dimensions (checked before any
/// allocation), or above the context's memory budget); `DIGILAP_CANCELLED` (the context's
/// progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_volume_read_vol(
    ctx: *mut digilap_context,
    path: *const c_char,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard_in(ctx, || {
        let path = input_str(path, "path")?;
        let inner = run(ctx, "reading", || Volume::read_vol(path))?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// Frees a volume (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_volume_free(volume: *mut digilap_volume) {
    release(volume)
}

/// The volume's dimensions (`dims[3]`) and inside-voxel count.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_volume_info(
    volume: *const digilap_volume,
    dims: *mut usize,
    inside: *mut usize,
) -> digilap_status {
    guard(|| {
        let v = &handle(volume, "volume")?.inner;
        output_slice(dims, 3, 3, "dims")?.copy_from_slice(&v.dims());
        write_out(inside, v.inside_count(), "inside")
    })
}

/// The voxels as bytes, 1 inside and 0 outside, x fastest (`mask[nx·ny·nz]`, dims from
/// `digilap_volume_info`): e.g. the solid `digilap_volume_from_mesh` made of a caller's mesh.
/// Local voxel `(i, j, k)` is the lattice point `origin + (i, j, k)` (`digilap_volume_grid`).
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_BUFFER_TOO_SMALL`
/// (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_volume_mask(
    volume: *const digilap_volume,
    mask: *mut u8,
    len: usize,
) -> digilap_status {
    guard(|| {
        let v = &handle(volume, "volume")?.inner;
        output_slice(mask, len, v.len(), "mask")?.copy_from_slice(v.data());
        Ok(())
    })
}
