//! Operators: `digilap_operator_params`, `digilap_operator` (build, apply, CSR).

use super::context::{digilap_context, guard_in, run};
use super::enums::{
    digilap_evaluation, digilap_operator_kind, digilap_time, kernel_evaluation, kernel_time,
    operator_name,
};
use super::input_exact;
use super::normals::digilap_measures;
use super::surface::{digilap_mesh, digilap_surface};
use super::volume::digilap_shape;
use super::{
    digilap_status, emit, finite, guard, handle, optional_handle, output_slice, read_options,
    release, write_defaults, write_out, FfiError, SizedOptions,
};
use digilap::operators::{
    build_operator, LaplaceOperator, OperatorInputs, OperatorKind, OperatorOptions, VertexArea,
};
use std::ffi::{c_char, c_int};

/// A Laplace–Beltrami operator. Immutable; `digilap_operator_apply` may be called from several
/// threads at once.
pub struct digilap_operator {
    pub(crate) inner: Box<dyn LaplaceOperator>,
}

/// Operator parameters; `digilap_operator_params_default(&p, sizeof p)` fills the defaults.
/// Grows by appending fields (`struct_size` first; see the header's preamble). The first
/// release's size: 40 bytes on 64-bit platforms (up to `mixed_voronoi`; version 0.2's is 48).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct digilap_operator_params {
    /// `sizeof` of this struct as the caller compiled it (set by the `_default` function).
    pub struct_size: usize,
    /// `t` when `time == DIGILAP_TIME_VALUE` (length², finite, > 0).
    pub time_value: f64,
    /// Relative tolerance ε of fast and truncated sums (0 < ε < 1; default 1e-9).
    pub tolerance: f64,
    /// Which operator (a `digilap_operator_kind` value).
    pub kind: c_int,
    /// Kernel time preset (a `digilap_time` value).
    pub time: c_int,
    /// Kernel-sum evaluation (a `digilap_evaluation` value).
    pub evaluation: c_int,
    /// Cotan vertex areas: 0 barycentric, 1 mixed Voronoi.
    pub mixed_voronoi: c_int,
    /// Regularisation weight λ of `DIGILAP_OP_POLYGONAL` (dimensionless, finite, > 0; default
    /// 1). Appended in the second release: a caller compiled against the first header gets 1.
    pub polygonal_lambda: f64,
}

// SAFETY: repr(C), `struct_size` first, no padding (3 × 8 + 4 × 4 + 8 bytes), plain fields.
unsafe impl SizedOptions for digilap_operator_params {
    const NAME: &'static str = "digilap_operator_params";
    /// The first release's struct ended after `mixed_voronoi`.
    const FIRST_RELEASE_SIZE: usize =
        std::mem::offset_of!(digilap_operator_params, polygonal_lambda);
    fn defaults() -> Self {
        digilap_operator_params {
            struct_size: std::mem::size_of::<Self>(),
            time_value: 0.0,
            tolerance: 1e-9,
            kind: digilap_operator_kind::DIGILAP_OP_HEAT as c_int,
            time: digilap_time::DIGILAP_TIME_AUTO as c_int,
            evaluation: digilap_evaluation::DIGILAP_EVAL_FAST as c_int,
            mixed_voronoi: 0,
            polygonal_lambda: digilap::operators::POLYGONAL_DEFAULT_LAMBDA,
        }
    }
}

/// Fills `*params`, a struct of `struct_size` bytes (the caller's
/// `sizeof(digilap_operator_params)`), with the defaults: heat operator, the scale-aware t
/// (`DIGILAP_TIME_AUTO`), fast
/// evaluation, ε = 1e-9, barycentric areas. A size below the first release's (e.g. 0) or above
/// 64 KiB is `DIGILAP_INVALID_ARGUMENT`. On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`size` below the first release's 40 bytes).
#[no_mangle]
pub extern "C" fn digilap_operator_params_default(
    params: *mut digilap_operator_params,
    struct_size: usize,
) -> digilap_status {
    guard(|| write_defaults(params, struct_size))
}

/// What the operator `kind` (a `digilap_operator_kind` value) needs, as 0/1 flags: surfel
/// measures (`*needs_measures`: the heat kinds, and polygonal, which reads the normals its
/// measures were made from), the implicit shape (`*needs_shape`:
/// mesh-projected), the dual mesh (`*needs_mesh`: built by `digilap_operator_new` when NULL is
/// passed); and `*name`, its command-line name (static storage, e.g. `"heat"`). Any output may
/// be NULL. Hosts ask this instead of repeating the rule. An unknown kind is
/// `DIGILAP_INVALID_ARGUMENT`; on failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_operator_kind_info(
    kind: c_int,
    needs_measures: *mut c_int,
    needs_shape: *mut c_int,
    needs_mesh: *mut c_int,
    name: *mut *const c_char,
) -> digilap_status {
    guard(|| {
        let kind = OperatorKind::from(digilap_operator_kind::try_from(kind)?);
        for (ptr, flag) in [
            (
                needs_measures,
                kind.needs_measures() || kind.needs_normals(),
            ),
            (needs_shape, kind.needs_shape()),
            (needs_mesh, kind.needs_mesh()),
        ] {
            if !ptr.is_null() {
                write_out(ptr, c_int::from(flag), "flag")?;
            }
        }
        if !name.is_null() {
            write_out(name, operator_name(kind).as_ptr(), "name")?;
        }
        Ok(())
    })
}

/// Builds an operator. `mesh`, `measures` and `shape` may be NULL unless the kind needs them
/// (`cotan`/`mesh` build the dual mesh themselves when `mesh` is NULL).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (bad parameters, or `params->struct_size` below the first release's 40 bytes (0: an
/// uninitialised struct) or with unknown non-zero fields; an operator kind that needs a missing
/// input); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_operator_new(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    mesh: *const digilap_mesh,
    measures: *const digilap_measures,
    shape: *const digilap_shape,
    params: *const digilap_operator_params,
    out: *mut *mut digilap_operator,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let (kind, options) = operator_options(params)?;
        let mesh = optional_handle(mesh).map(|m| &m.inner);
        let measures_handle = optional_handle(measures);
        let shape = optional_handle(shape).map(|s| s.inner.as_ref());
        let inputs = OperatorInputs {
            surface: s,
            mesh,
            measures: measures_handle.map(|m| &m.inner),
            shape,
            normals: measures_handle.map(|m| &m.normals),
        };
        let inner = run(ctx, "operator", || build_operator(kind, &inputs, &options))?;
        emit(out, digilap_operator { inner }, "out")
    })
}

/// The kind and options a caller's params (NULL: the defaults) ask for.
fn operator_options(
    params: *const digilap_operator_params,
) -> Result<(OperatorKind, OperatorOptions), FfiError> {
    let p = read_options(params)?;
    let tolerance = finite(p.tolerance, "tolerance")?;
    let t = kernel_time(digilap_time::try_from(p.time)?, p.time_value)?;
    let evaluation = kernel_evaluation(digilap_evaluation::try_from(p.evaluation)?, tolerance);
    let options = OperatorOptions {
        polygonal_lambda: digilap::error::ensure_positive(
            "polygonal_lambda",
            finite(p.polygonal_lambda, "polygonal_lambda")?,
        )?,
        t,
        evaluation,
        vertex_area: if p.mixed_voronoi != 0 {
            VertexArea::MixedVoronoi
        } else {
            VertexArea::Barycentric
        },
    };
    let kind = OperatorKind::from(digilap_operator_kind::try_from(p.kind)?);
    Ok((kind, options))
}

/// Builds an operator on a caller's triangle mesh: `vertices[3·vertex_count]` (x, y, z per
/// vertex, length units) and `triangles[3·triangle_count]` (vertex indices). Kinds:
/// `DIGILAP_OP_COTAN` (refused with `DIGILAP_INVALID_ARGUMENT` unless the mesh is an oriented
/// manifold, boundaries allowed: broken meshes go through `digilap_volume_from_mesh`),
/// `DIGILAP_OP_MESH` (Belkin, barycentric areas), `DIGILAP_OP_HEAT` and
/// `DIGILAP_OP_HEAT_EXTRAPOLATED` (vertex areas as measures, `params->mixed_voronoi` choosing
/// them); the kernel-time presets use `h` = the mean edge length. The operator's vertex `i` is
/// the caller's vertex `i`. On failure `*out` is left untouched. The new handle owns
/// everything it needs: handles may be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory
/// budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_operator_from_mesh(
    ctx: *mut digilap_context,
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    params: *const digilap_operator_params,
    out: *mut *mut digilap_operator,
) -> digilap_status {
    guard_in(ctx, || {
        let mesh = super::caller_mesh(vertices, vertex_count, triangles, triangle_count)?;
        let (kind, options) = operator_options(params)?;
        let inner = run(ctx, "operator", || {
            digilap::operators::build_mesh_operator(kind, &mesh, &options)
        })?;
        emit(out, digilap_operator { inner }, "out")
    })
}

/// Frees an operator (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_operator_free(op: *mut digilap_operator) {
    release(op)
}

/// Size `n` of the operator.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_operator_size(
    op: *const digilap_operator,
    n: *mut usize,
) -> digilap_status {
    guard(|| write_out(n, handle(op, "op")?.inner.len(), "n"))
}

/// The kernel time `t` (length²) of a heat or heat-extrapolated operator (the extrapolated
/// one combines `t` and `t/2`); `DIGILAP_INVALID_ARGUMENT` for the other kinds.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_operator_time(
    op: *const digilap_operator,
    t: *mut f64,
) -> digilap_status {
    guard(|| {
        let time = handle(op, "op")?
            .inner
            .heat_kernel()
            .map(|k| k.t())
            .ok_or_else(|| FfiError::invalid("only heat operators have a kernel time"))?;
        write_out(t, time, "t")
    })
}

/// Where the operator's degrees of freedom are: `*count = n` and, when `points` is not NULL,
/// their world positions into `points[3·n]` (x, y, z, length units) for an operator whose
/// entries are not the surfels (`DIGILAP_OP_POLYGONAL`: the pointels, one per dual-mesh polygon,
/// in polygon order); `*count = 0` (nothing written) when entry `i` is surfel `i` (or the
/// caller's vertex `i`). Sample functions at these points and read results there. A `len` other
/// than `3·n` with non-NULL `points` is `DIGILAP_BUFFER_TOO_SMALL`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_operator_points(
    op: *const digilap_operator,
    points: *mut f64,
    len: usize,
    count: *mut usize,
) -> digilap_status {
    guard(|| {
        let o = &handle(op, "op")?.inner;
        let own = o.points().unwrap_or(&[]);
        if !points.is_null() {
            super::copy_rows(points, len, own, "points")?;
        }
        write_out(count, own.len(), "count")
    })
}

/// The weights `w` (`M = diag(w)`: μ, vertex areas, or 1) into `w[n]`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_operator_weights(
    op: *const digilap_operator,
    w: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let o = &handle(op, "op")?.inner;
        output_slice(w, len, o.len(), "w")?.copy_from_slice(o.weights());
        Ok(())
    })
}

/// `out[n] = L·u[n]` (sign `Δ = div ∇`; `u` finite). Thread-safe.
/// On failure the contents of `out` are unspecified (a kernel operator may have written a
/// first, rejected approximation); `u` is never modified.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// non-finite entry of `u`); `DIGILAP_WRONG_LENGTH` (`u_len` ≠ n); `DIGILAP_BUFFER_TOO_SMALL`
/// (`out_len` ≠ n); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's
/// memory budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_operator_apply(
    ctx: *mut digilap_context,
    op: *const digilap_operator,
    u: *const f64,
    u_len: usize,
    out: *mut f64,
    out_len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let o = &handle(op, "op")?.inner;
        let n = o.len();
        let u = input_exact(u, u_len, n, "u", "")?;
        let out = output_slice(out, out_len, n, "out")?;
        run(ctx, "apply", || o.apply(u, out))
    })
}

/// `out = L·u` for `count` vectors at once, column-major (vector `j` at `u[j·n .. (j+1)·n]`,
/// `u_len = out_len = n·count`; `u` finite). Each result equals its single
/// `digilap_operator_apply`; the kernel operators' lattice passes share their work across the
/// block (on bunny-128 at t = 3, a block of 12 costs 22 ms a vector against 83 ms one at a
/// time). Thread-safe. On failure the contents of `out` are unspecified; `u` is never modified.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_WRONG_LENGTH` (an input array is not of the stated length);
/// `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_operator_apply_block(
    ctx: *mut digilap_context,
    op: *const digilap_operator,
    count: usize,
    u: *const f64,
    u_len: usize,
    out: *mut f64,
    out_len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let o = &handle(op, "op")?.inner;
        let n = o.len();
        // An n × count that overflows is no length `u` can have: a wrong length too.
        let total = n.saturating_mul(count);
        let u = input_exact(u, u_len, total, "u", &format!("{n} × {count} = "))?;
        let out = output_slice(out, out_len, total, "out")?;
        run(ctx, "apply", || o.apply_block(u, out))
    })
}

/// The operator as CSR (`row_ptr[row_ptr_len = n+1]`, `cols[nnz]`, `vals[nnz]`). Call with NULL
/// arrays and lengths 0 to get `*nnz`; kernel operators keep entries whose kernel factor is ≥
/// `drop_tolerance` (0 keeps all). Returns `DIGILAP_BUFFER_TOO_SMALL` when
/// `row_ptr_len != n + 1` or `capacity < nnz`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_operator_csr(
    ctx: *mut digilap_context,
    op: *const digilap_operator,
    drop_tolerance: f64,
    nnz: *mut usize,
    row_ptr: *mut usize,
    row_ptr_len: usize,
    cols: *mut u32,
    vals: *mut f64,
    capacity: usize,
) -> digilap_status {
    guard_in(ctx, || {
        let o = &handle(op, "op")?.inner;
        let drop_tolerance = finite(drop_tolerance, "drop_tolerance")?;
        let csr = run(ctx, "matrix", || o.to_csr(drop_tolerance))?;
        write_out(nnz, csr.nnz(), "nnz")?;
        if row_ptr.is_null()
            && cols.is_null()
            && vals.is_null()
            && row_ptr_len == 0
            && capacity == 0
        {
            return Ok(());
        }
        if row_ptr_len != csr.n + 1 {
            return Err(FfiError::new(
                digilap_status::DIGILAP_BUFFER_TOO_SMALL,
                format!("row_ptr has length {row_ptr_len}, {} required", csr.n + 1),
            ));
        }
        if capacity < csr.nnz() {
            return Err(FfiError::new(
                digilap_status::DIGILAP_BUFFER_TOO_SMALL,
                format!("capacity {capacity} < nnz {}", csr.nnz()),
            ));
        }
        output_slice(row_ptr, row_ptr_len, csr.n + 1, "row_ptr")?.copy_from_slice(&csr.row_ptr);
        output_slice(cols, csr.nnz(), csr.nnz(), "cols")?.copy_from_slice(&csr.cols);
        output_slice(vals, csr.nnz(), csr.nnz(), "vals")?.copy_from_slice(&csr.vals);
        Ok(())
    })
}
