//! Digital surfaces and their dual meshes: `digilap_surface`, `digilap_mesh`.

use super::context::{digilap_context, guard_in, run};
use super::enums::digilap_adjacency;
use super::function::{digilap_points_fn, with_caller_function, CallerFunction};
use super::volume::{
    caller_bounds, digilap_implicit_fn, digilap_interval_fn, digilap_shape, digilap_volume,
};
use super::{
    copy_rows, digilap_status, emit, finite, guard, handle, output_slice, release, write_out,
    FfiError,
};
use digilap::pipeline::{Input, Recipe, Storage};
use digilap::{DigitalSurface, DualMesh};
use digilap::{Digitization, Grid};
use std::ffi::{c_int, c_void};

/// A digital surface (surfels, centroids, adjacency). Immutable; shareable across threads.
pub struct digilap_surface {
    pub(crate) inner: DigitalSurface,
}

/// The dual (marching-cubes) mesh: vertex i = surfel i. Immutable; shareable across threads.
pub struct digilap_mesh {
    pub(crate) inner: DualMesh,
}

/// Extracts the digital surface (boundary surfels) of a volume.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_surface_extract(
    ctx: *mut digilap_context,
    volume: *const digilap_volume,
    adjacency: c_int,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    guard_in(ctx, || {
        let v = &handle(volume, "volume")?.inner;
        let adjacency = digilap_adjacency::try_from(adjacency)?.into();
        let inner = run(ctx, "surface", || {
            DigitalSurface::extract(v.clone(), adjacency)
        })?;
        emit(out, digilap_surface { inner }, "out")
    })
}

/// Gauss digitization of a shape at grid step `h` (> 0) straight into its digital surface, by
/// bricks of 16³ voxels: no byte per voxel of the box is ever allocated, so boxes beyond the
/// 4 GiB voxel limit of `digilap_volume_from_shape` work when the surface fits (e.g.
/// `"spheres:n=1000,r=0.01"` at h = 1/1024, a 2048³ box). The surface, its ids and adjacency
/// are those of `digilap_surface_extract` on `digilap_volume_from_shape`'s volume.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_surface_from_shape(
    ctx: *mut digilap_context,
    shape: *const digilap_shape,
    h: f64,
    adjacency: c_int,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    guard_in(ctx, || {
        let shape = handle(shape, "shape")?;
        let h = finite(h, "h")?;
        let adjacency = digilap_adjacency::try_from(adjacency)?.into();
        let recipe = Recipe {
            adjacency,
            storage: Storage::Sparse,
            ..Recipe::new(Input::Shape {
                shape: Box::new(shape.inner.clone()),
                grid: Grid::isotropic(h)?,
            })
        };
        let inner = run(ctx, "surface", || Ok(recipe.prepare(&[])?.surface))?;
        emit(out, digilap_surface { inner }, "out")
    })
}

/// Gauss digitization of a caller's function over the box `lo[3]..hi[3]` (padded by 2 voxels)
/// straight into its digital surface, by bricks of 16³ voxels (no byte per voxel of the box):
/// inside where `function(h·p) ≤ 0`. `interval` (may be NULL) encloses the function over a
/// box; with it, boxes it proves inside or outside are decided whole and the calls follow the
/// surface, without it every voxel of the box is evaluated. The callbacks are called one at a
/// time (serialised by a lock), possibly from the context's worker threads, with `user`. A
/// callback's non-zero return is `DIGILAP_CALLBACK_FAILED`; a NaN value or an inverted
/// enclosure `DIGILAP_INVALID_ARGUMENT`.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CALLBACK_FAILED` (the caller's callback returned non-zero);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_surface_from_function(
    ctx: *mut digilap_context,
    function: digilap_implicit_fn,
    interval: digilap_interval_fn,
    user: *mut c_void,
    lo: *const f64,
    hi: *const f64,
    h: f64,
    adjacency: c_int,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    surface_of_function(
        ctx,
        CallerFunction::Point(function),
        interval,
        user,
        [lo, hi],
        h,
        adjacency,
        out,
    )
}

/// [`digilap_surface_from_function`] with a vectorized function: `function` is given up to 64
/// points per call (`points[3·count]`, x, y, z each) and writes their values, so that a caller
/// whose function is cheaper per point in batches (numpy, a GPU) pays its call overhead once
/// per batch. The same surfels as the one-point form for the same values.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CALLBACK_FAILED` (the caller's callback returned non-zero);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_surface_from_points_function(
    ctx: *mut digilap_context,
    function: digilap_points_fn,
    interval: digilap_interval_fn,
    user: *mut c_void,
    lo: *const f64,
    hi: *const f64,
    h: f64,
    adjacency: c_int,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    surface_of_function(
        ctx,
        CallerFunction::Points(function),
        interval,
        user,
        [lo, hi],
        h,
        adjacency,
        out,
    )
}

/// The brick digitization of a caller's function into its surface, in the context.
#[allow(clippy::too_many_arguments)]
fn surface_of_function(
    ctx: *mut digilap_context,
    function: CallerFunction,
    interval: digilap_interval_fn,
    user: *mut c_void,
    [lo, hi]: [*const f64; 2],
    h: f64,
    adjacency: c_int,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    guard_in(ctx, || {
        let bounds = caller_bounds(lo, hi)?;
        let h = finite(h, "h")?;
        let adjacency = digilap_adjacency::try_from(adjacency)?.into();
        let inner = with_caller_function(function, interval, user, |values, bound| {
            run(ctx, "surface", || {
                let voxels = digilap::digitize_points_function(
                    values,
                    bound,
                    bounds,
                    &Digitization::step(h).by_bricks(),
                )?;
                DigitalSurface::extract(voxels, adjacency)
            })
        })?;
        emit(out, digilap_surface { inner }, "out")
    })
}

/// The object's length scale ℓ (length units) in `*length`: `sqrt(A/4π)` with the area `A`
/// estimated from the surfel faces (their area / 1.5), the scale the defaults are derived from
/// (`DIGILAP_TIME_AUTO`, the II radius `ℓ·(h/ℓ)^0.33`). About 1 for the unit sphere.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_surface_length_scale(
    surface: *const digilap_surface,
    length: *mut f64,
) -> digilap_status {
    guard(|| {
        write_out(
            length,
            handle(surface, "surface")?.inner.length_scale(),
            "length",
        )
    })
}

/// Frees a surface (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_surface_free(surface: *mut digilap_surface) {
    release(surface)
}

/// Number of surfels `n`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_surface_size(
    surface: *const digilap_surface,
    n: *mut usize,
) -> digilap_status {
    guard(|| write_out(n, handle(surface, "surface")?.inner.len(), "n"))
}

/// Surfel centroids into `xyz[3n]` (length units, world positions: the volume's grid applied).
/// These are the faces' centres even for a surface at sub-voxel crossings
/// (`digilap_surface_at_crossings`), whose positions are its dual mesh's vertices.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_surface_centroids(
    surface: *const digilap_surface,
    xyz: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        copy_rows(xyz, len, &s.centroids(), "xyz")
    })
}

/// Carries `field_count` fields given on the surface's pointels (the degrees of freedom of
/// `DIGILAP_OP_POLYGONAL`, in `digilap_operator_points` order; eigenvectors come this way) to
/// its surfels, so that `digilap_transfer_to_points` can take them to a caller's mesh: each
/// surfel gets the mean of its four corners (exact for functions linear on the face).
/// `values[values_len]` holds the fields one after the other, `values_len = field_count · p`
/// with `p` the pointel count (one per pointel ring, as the operator counts them);
/// `out[field_count · n]` (`n` = surfels) receives them in the same layout. `O(n)`. On failure
/// `out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain: `field_count` 0, or `values_len` not `field_count` times the
/// pointel count); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits).
#[no_mangle]
pub extern "C" fn digilap_surface_pointel_values_at_surfels(
    surface: *const digilap_surface,
    values: *const f64,
    values_len: usize,
    field_count: usize,
    out: *mut f64,
    out_len: usize,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        if field_count == 0 {
            return Err(FfiError::invalid("field_count is 0"));
        }
        let mesh = DualMesh::from_surface(s)?;
        let p = mesh.polygon_count();
        if p == 0 {
            return Err(FfiError::invalid("the surface has no pointel"));
        }
        if values_len / field_count != p || !values_len.is_multiple_of(field_count) {
            return Err(FfiError::invalid(format!(
                "values_len {values_len} is not field_count {field_count} times the surface's \
                 {p} pointels"
            )));
        }
        let values = super::input_slice(values, values_len, "values")?;
        let expected = field_count
            .checked_mul(s.len())
            .ok_or_else(|| FfiError::invalid("field_count is absurd"))?;
        let out = output_slice(out, out_len, expected, "out")?;
        let mut at_surfels = Vec::with_capacity(expected);
        for field in values.chunks_exact(p) {
            at_surfels.extend(mesh.pointel_values_at_surfels(s, field)?);
        }
        out.copy_from_slice(&at_surfels);
        Ok(())
    })
}

/// Trivial normals into `xyz[3n]`, pointing outside (world: `D·(q − p)`, an axis vector on an
/// axis-aligned grid).
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_surface_trivial_normals(
    surface: *const digilap_surface,
    xyz: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        copy_rows(xyz, len, &s.trivial_normals(), "xyz")
    })
}

/// The voxels of each surfel as local indices of the volume's box (`0 ≤ i < nx` …, x fastest as
/// the mask): the inside voxel `p` into `inner[3n]` and the outside voxel `q` into `outer[3n]`
/// (`q` may lie one step outside the box: −1 or the dimension). Either output may be NULL; a
/// non-NULL one needs `len ≥ 3n`. To read a caller's voxel values at a surfel.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_BUFFER_TOO_SMALL`
/// (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_surface_voxels(
    surface: *const digilap_surface,
    inner: *mut i64,
    outer: *mut i64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        let o = s.voxels().origin();
        let local = |p: [i64; 3]| [0, 1, 2].map(|a| p[a] - o[a]);
        if inner.is_null() && outer.is_null() {
            return Err(FfiError::new(
                digilap_status::DIGILAP_NULL_POINTER,
                "inner and outer are both NULL",
            ));
        }
        // Lengths are checked for both outputs before either is written.
        for (ptr, name) in [(inner, "inner"), (outer, "outer")] {
            if !ptr.is_null() {
                output_slice(ptr, len, 3 * s.len(), name)?;
            }
        }
        if !inner.is_null() {
            let rows: Vec<[i64; 3]> = (0..s.len()).map(|i| local(s.surfel(i).inner)).collect();
            copy_rows(inner, len, &rows, "inner")?;
        }
        if !outer.is_null() {
            let rows: Vec<[i64; 3]> = (0..s.len()).map(|i| local(s.surfel(i).outer())).collect();
            copy_rows(outer, len, &rows, "outer")?;
        }
        Ok(())
    })
}

/// The 4 neighbours of each surfel, counter-clockwise seen from outside, into `ids[4n]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_BUFFER_TOO_SMALL`
/// (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_surface_adjacency(
    surface: *const digilap_surface,
    ids: *mut u32,
    len: usize,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        let rows: Vec<[u32; 4]> = (0..s.len()).map(|i| s.neighbors(i)).collect();
        copy_rows(ids, len, &rows, "ids")
    })
}

/// The dual mesh of a surface (vertex i = centroid of surfel i).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_TOO_LARGE` (a size
/// beyond the library's limits or the context's memory budget); `DIGILAP_CANCELLED` (the
/// context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_mesh_from_surface(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    out: *mut *mut digilap_mesh,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let inner = run(ctx, "dual mesh", || DualMesh::from_surface(s))?;
        emit(out, digilap_mesh { inner }, "out")
    })
}

/// Frees a mesh (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_mesh_free(mesh: *mut digilap_mesh) {
    release(mesh)
}

/// Vertex and triangle counts.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_mesh_size(
    mesh: *const digilap_mesh,
    vertices: *mut usize,
    triangles: *mut usize,
) -> digilap_status {
    guard(|| {
        let m = &handle(mesh, "mesh")?.inner;
        write_out(vertices, m.vertex_count(), "vertices")?;
        write_out(triangles, m.triangles().len(), "triangles")
    })
}

/// Vertex positions into `xyz[3·vertices]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_mesh_vertices(
    mesh: *const digilap_mesh,
    xyz: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| copy_rows(xyz, len, handle(mesh, "mesh")?.inner.positions(), "xyz"))
}

/// Triangles (vertex ids, counter-clockwise from outside) into `ids[3·triangles]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_BUFFER_TOO_SMALL`
/// (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_mesh_triangles(
    mesh: *const digilap_mesh,
    ids: *mut u32,
    len: usize,
) -> digilap_status {
    guard(|| copy_rows(ids, len, handle(mesh, "mesh")?.inner.triangles(), "ids"))
}
