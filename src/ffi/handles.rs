//! The exported handles and functions, one group per pipeline stage.

use super::{
    copy_rows, digilap_status, emit, finite, guard, handle, input_slice, input_str,
    optional_handle, output_slice, release, write_out, FfiError,
};
use crate::diffusion::implicit_step;
use crate::geodesic::{heat_method, GeodesicOptions};
use crate::operators::{
    build_operator, KernelEvaluation, KernelOperator, KernelTime, LaplaceOperator, OperatorInputs,
    OperatorKind, OperatorOptions, VertexArea,
};
use crate::shape::{Aabb, ImplicitShape};
use crate::spectral::{dense_eigenpairs, smallest_eigenpairs, EigenOptions, Eigenpairs};
use crate::{
    digitize, digitize_function, parse_shape, Adjacency, DigitalSurface, DualMesh, Error,
    IntegralInvariant, NormalField, SurfelMeasures, Volume,
};
use std::ffi::{c_char, c_int, c_void};

/// An implicit shape (built-in, by spec). Immutable; shareable across threads.
pub struct digilap_shape {
    inner: Box<dyn ImplicitShape>,
}

/// A binary volume with its grid step. Immutable; shareable across threads.
pub struct digilap_volume {
    inner: Volume,
}

/// A digital surface (surfels, centroids, adjacency). Immutable; shareable across threads.
pub struct digilap_surface {
    inner: DigitalSurface,
}

/// A unit normal per surfel. Immutable; shareable across threads.
pub struct digilap_normals {
    inner: NormalField,
}

/// Surfel measures μ. Immutable; shareable across threads.
pub struct digilap_measures {
    inner: SurfelMeasures,
}

/// The dual (marching-cubes) mesh: vertex i = surfel i. Immutable; shareable across threads.
pub struct digilap_mesh {
    inner: DualMesh,
}

/// A Laplace–Beltrami operator. Immutable; `digilap_operator_apply` may be called from several
/// threads at once.
pub struct digilap_operator {
    inner: Box<dyn LaplaceOperator>,
    /// The heat operator itself, for the heat method.
    kernel: Option<KernelOperator>,
    /// The kernel time `t` (length²) of the heat kinds.
    time: Option<f64>,
}

/// Eigenpairs of `(−M·L)x = λMx`. Immutable; shareable across threads.
pub struct digilap_eigenpairs {
    inner: Eigenpairs,
}

/// Surfel adjacency where two inside voxels share only an edge.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum digilap_adjacency {
    /// Surfaces stay apart (DGtal's interior adjacency; the default).
    DIGILAP_ADJACENCY_INTERIOR = 0,
    /// Surfaces join.
    DIGILAP_ADJACENCY_EXTERIOR = 1,
}

/// Normal estimators.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum digilap_estimator {
    /// The surfel's own axis direction.
    DIGILAP_NORMALS_TRIVIAL = 0,
    /// The shape's exact normal at the projected centroid (needs a shape).
    DIGILAP_NORMALS_EXACT = 1,
    /// Integral-invariant covariance normals (radius given, or DGtal's 3·h^0.33 when ≤ 0).
    DIGILAP_NORMALS_II = 2,
}

/// Operators (DESIGN.md §3).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum digilap_operator_kind {
    /// Combinatorial graph Laplacian of the surfel adjacency.
    DIGILAP_OP_COMBI = 0,
    /// Cotan Laplacian of the dual mesh.
    DIGILAP_OP_COTAN = 1,
    /// Belkin et al.'s mesh Laplacian on the dual mesh.
    DIGILAP_OP_MESH = 2,
    /// The mesh Laplacian with the vertices projected on the shape (needs a shape).
    DIGILAP_OP_MESH_PROJECTED = 3,
    /// The paper's heat operator `L_h^*` (needs measures).
    DIGILAP_OP_HEAT = 4,
    /// Richardson-extrapolated heat operator `2L_{t/2} − L_t` (needs measures).
    DIGILAP_OP_HEAT_EXTRAPOLATED = 5,
}

/// How the kernel time `t` is chosen.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum digilap_time {
    /// `t = 0.1·h^{1/3}` (the paper).
    DIGILAP_TIME_PAPER = 0,
    /// `t = 0.1·h^{2/3}` (DGtal's code).
    DIGILAP_TIME_DGTAL = 1,
    /// `t = time_value`.
    DIGILAP_TIME_VALUE = 2,
}

/// Kernel-sum evaluation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum digilap_evaluation {
    /// Fast transforms with `max|fast − exact| ≤ ε·max|exact|` verified per application.
    DIGILAP_EVAL_FAST = 0,
    /// Tolerance-derived truncation, same guarantee.
    DIGILAP_EVAL_TRUNCATED = 1,
    /// All pairs (the reference).
    DIGILAP_EVAL_EXACT = 2,
}

/// Operator parameters; `digilap_operator_params_default` fills the defaults.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct digilap_operator_params {
    /// Which operator (a `digilap_operator_kind` value).
    pub kind: c_int,
    /// Kernel time preset (a `digilap_time` value).
    pub time: c_int,
    /// `t` when `time == DIGILAP_TIME_VALUE` (length², finite, > 0).
    pub time_value: f64,
    /// Kernel-sum evaluation (a `digilap_evaluation` value).
    pub evaluation: c_int,
    /// Relative tolerance ε of fast and truncated sums (0 < ε < 1; default 1e-9).
    pub tolerance: f64,
    /// Cotan vertex areas: 0 barycentric, 1 mixed Voronoi.
    pub mixed_voronoi: c_int,
}

/// Enumerations cross the boundary as `int` (a C caller may pass any value; a Rust enum with
/// an undefined discriminant would be undefined behaviour): unknown values are an error.
fn unknown(what: &str, value: c_int) -> FfiError {
    FfiError::invalid(format!("unknown {what} value {value}"))
}

/// A caller's implicit function: writes `f(point)` (inside where ≤ 0) to `*value` and returns
/// 0, or non-zero to abort. Called from the calling thread only.
pub type digilap_implicit_fn =
    Option<unsafe extern "C" fn(user: *mut c_void, point: *const f64, value: *mut f64) -> c_int>;

// ---------------------------------------------------------------------------------------------
// Shapes and volumes

/// Parses a built-in shape spec (`"sphere"`, `"torus:R=1,r=0.4"`, `"poly:x^2+y^2+z^2-1"`, …).
#[no_mangle]
pub extern "C" fn digilap_shape_from_spec(
    spec: *const c_char,
    out: *mut *mut digilap_shape,
) -> digilap_status {
    guard(|| {
        let inner = parse_shape(input_str(spec, "spec")?)?;
        emit(out, digilap_shape { inner }, "out")
    })
}

/// Frees a shape (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_shape_free(shape: *mut digilap_shape) {
    release(shape)
}

/// Gauss digitization of a shape at grid step `h` (> 0).
#[no_mangle]
pub extern "C" fn digilap_volume_from_shape(
    shape: *const digilap_shape,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard(|| {
        let shape = handle(shape, "shape")?;
        let inner = digitize(shape.inner.as_ref(), finite(h, "h")?, None)?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// Gauss digitization of a caller's function over the box `lo[3]..hi[3]` (padded by 2 voxels).
#[no_mangle]
pub extern "C" fn digilap_volume_from_function(
    function: digilap_implicit_fn,
    user: *mut c_void,
    lo: *const f64,
    hi: *const f64,
    h: f64,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard(|| {
        let f = function.ok_or_else(|| {
            FfiError::new(digilap_status::DIGILAP_NULL_POINTER, "function is NULL")
        })?;
        let lo = input_slice(lo, 3, "lo")?;
        let hi = input_slice(hi, 3, "hi")?;
        let bounds = Aabb {
            min: [lo[0], lo[1], lo[2]],
            max: [hi[0], hi[1], hi[2]],
        };
        let mut failed = false;
        let mut call = |p: [f64; 3]| -> crate::Result<f64> {
            let (code, value) = call_implicit(f, user, p);
            if code != 0 {
                failed = true;
                return Err(Error::InvalidArgument(format!(
                    "the implicit function returned {code} at {p:?}"
                )));
            }
            Ok(value)
        };
        let result = digitize_function(&mut call, bounds, finite(h, "h")?);
        match result {
            Err(e) if failed => Err(FfiError::new(
                digilap_status::DIGILAP_CALLBACK_FAILED,
                e.to_string(),
            )),
            r => emit(out, digilap_volume { inner: r? }, "out"),
        }
    })
}

/// Calls a caller's implicit function at `p`: `(return code, value)`.
fn call_implicit(
    f: unsafe extern "C" fn(*mut c_void, *const f64, *mut f64) -> c_int,
    user: *mut c_void,
    p: [f64; 3],
) -> (c_int, f64) {
    let mut value = f64::NAN;
    // SAFETY: the caller's callback, given valid pointers to 3 coordinates and 1 value.
    let code = unsafe { f(user, p.as_ptr(), &mut value) };
    (code, value)
}

/// A volume from a mask of `nx·ny·nz` bytes (x fastest; non-zero = inside), grid step `h`,
/// lattice origin 0.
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
        let count = crate::volume::checked_voxel_count([nx as u64, ny as u64, nz as u64])?;
        if len != count {
            return Err(FfiError::new(
                digilap_status::DIGILAP_BUFFER_TOO_SMALL,
                format!("mask has length {len}, {nx}·{ny}·{nz} = {count} required"),
            ));
        }
        let mask = input_slice(mask, len, "mask")?;
        let inner = Volume::from_mask([nx, ny, nz], [0; 3], finite(h, "h")?, mask)?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// Reads a DGtal `.vol` file (Version 2 or 3); the grid step is 1 (see
/// `digilap_volume_from_mask` for others).
#[no_mangle]
pub extern "C" fn digilap_volume_read_vol(
    path: *const c_char,
    out: *mut *mut digilap_volume,
) -> digilap_status {
    guard(|| {
        let inner = Volume::read_vol(input_str(path, "path")?)?;
        emit(out, digilap_volume { inner }, "out")
    })
}

/// Frees a volume (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_volume_free(volume: *mut digilap_volume) {
    release(volume)
}

/// The volume's dimensions (`dims[3]`) and inside-voxel count.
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

// ---------------------------------------------------------------------------------------------
// Surfaces

/// Extracts the digital surface (boundary surfels) of a volume.
#[no_mangle]
pub extern "C" fn digilap_surface_extract(
    volume: *const digilap_volume,
    adjacency: c_int,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    guard(|| {
        let v = &handle(volume, "volume")?.inner;
        let adjacency = match adjacency {
            x if x == digilap_adjacency::DIGILAP_ADJACENCY_INTERIOR as c_int => Adjacency::Interior,
            x if x == digilap_adjacency::DIGILAP_ADJACENCY_EXTERIOR as c_int => Adjacency::Exterior,
            x => return Err(unknown("adjacency", x)),
        };
        let inner = DigitalSurface::extract(v.clone(), adjacency)?;
        emit(out, digilap_surface { inner }, "out")
    })
}

/// Frees a surface (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_surface_free(surface: *mut digilap_surface) {
    release(surface)
}

/// Number of surfels `n`.
#[no_mangle]
pub extern "C" fn digilap_surface_size(
    surface: *const digilap_surface,
    n: *mut usize,
) -> digilap_status {
    guard(|| write_out(n, handle(surface, "surface")?.inner.len(), "n"))
}

/// Surfel centroids into `xyz[3n]` (length units).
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

/// Trivial (axis) normals into `xyz[3n]`, pointing outside.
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

/// The 4 neighbours of each surfel, counter-clockwise seen from outside, into `ids[4n]`.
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

// ---------------------------------------------------------------------------------------------
// Dual mesh

/// The dual mesh of a surface (vertex i = centroid of surfel i).
#[no_mangle]
pub extern "C" fn digilap_mesh_from_surface(
    surface: *const digilap_surface,
    out: *mut *mut digilap_mesh,
) -> digilap_status {
    guard(|| {
        let inner = DualMesh::from_surface(&handle(surface, "surface")?.inner)?;
        emit(out, digilap_mesh { inner }, "out")
    })
}

/// Frees a mesh (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_mesh_free(mesh: *mut digilap_mesh) {
    release(mesh)
}

/// Vertex and triangle counts.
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
#[no_mangle]
pub extern "C" fn digilap_mesh_vertices(
    mesh: *const digilap_mesh,
    xyz: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| copy_rows(xyz, len, handle(mesh, "mesh")?.inner.positions(), "xyz"))
}

/// Triangles (vertex ids, counter-clockwise from outside) into `ids[3·triangles]`.
#[no_mangle]
pub extern "C" fn digilap_mesh_triangles(
    mesh: *const digilap_mesh,
    ids: *mut u32,
    len: usize,
) -> digilap_status {
    guard(|| copy_rows(ids, len, handle(mesh, "mesh")?.inner.triangles(), "ids"))
}

// ---------------------------------------------------------------------------------------------
// Normals and measures

/// Estimates surfel normals. `shape` is needed (non-NULL) for `DIGILAP_NORMALS_EXACT` only;
/// `radius` is the II ball radius in length units (≤ 0: DGtal's `3·h^0.33`).
#[no_mangle]
pub extern "C" fn digilap_normals_estimate(
    surface: *const digilap_surface,
    estimator: c_int,
    radius: f64,
    shape: *const digilap_shape,
    out: *mut *mut digilap_normals,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        use digilap_estimator as E;
        let inner = match estimator {
            x if x == E::DIGILAP_NORMALS_TRIVIAL as c_int => NormalField::trivial(s),
            x if x == E::DIGILAP_NORMALS_EXACT as c_int => {
                NormalField::exact(s, handle(shape, "shape")?.inner.as_ref())
            }
            x if x == E::DIGILAP_NORMALS_II as c_int => {
                let mut ii = IntegralInvariant::dgtal(s.h())?;
                if finite(radius, "radius")? > 0.0 {
                    ii.radius = radius;
                }
                NormalField::integral_invariant(s, &ii)?
            }
            x => return Err(unknown("estimator", x)),
        };
        emit(out, digilap_normals { inner }, "out")
    })
}

/// Caller-supplied normals `xyz[3n]` (normalised; each must be finite and non-zero).
#[no_mangle]
pub extern "C" fn digilap_normals_from_array(
    surface: *const digilap_surface,
    xyz: *const f64,
    len: usize,
    out: *mut *mut digilap_normals,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        if len != 3 * s.len() {
            return Err(FfiError::new(
                digilap_status::DIGILAP_BUFFER_TOO_SMALL,
                format!("xyz has length {len}, {} required", 3 * s.len()),
            ));
        }
        let v = input_slice(xyz, len, "xyz")?;
        let normals = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let inner = NormalField::from_vectors(s, normals)?;
        emit(out, digilap_normals { inner }, "out")
    })
}

/// Frees normals (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_normals_free(normals: *mut digilap_normals) {
    release(normals)
}

/// The normals into `xyz[3n]`.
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

/// Surfel measures `μ = h²·|n·n_trivial|` from normals.
#[no_mangle]
pub extern "C" fn digilap_measures_new(
    surface: *const digilap_surface,
    normals: *const digilap_normals,
    out: *mut *mut digilap_measures,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        let inner = SurfelMeasures::new(s, &handle(normals, "normals")?.inner)?;
        emit(out, digilap_measures { inner }, "out")
    })
}

/// Frees measures (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_measures_free(measures: *mut digilap_measures) {
    release(measures)
}

/// The measures into `mu[n]` (area units).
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

// ---------------------------------------------------------------------------------------------
// Operators

/// The defaults: heat operator, paper's t, fast evaluation, ε = 1e-9, barycentric areas.
#[no_mangle]
pub extern "C" fn digilap_operator_params_default(
    params: *mut digilap_operator_params,
) -> digilap_status {
    guard(|| {
        write_out(
            params,
            digilap_operator_params {
                kind: digilap_operator_kind::DIGILAP_OP_HEAT as c_int,
                time: digilap_time::DIGILAP_TIME_PAPER as c_int,
                time_value: 0.0,
                evaluation: digilap_evaluation::DIGILAP_EVAL_FAST as c_int,
                tolerance: 1e-9,
                mixed_voronoi: 0,
            },
            "params",
        )
    })
}

/// Builds an operator. `mesh`, `measures` and `shape` may be NULL unless the kind needs them
/// (`cotan`/`mesh` build the dual mesh themselves when `mesh` is NULL).
#[no_mangle]
pub extern "C" fn digilap_operator_new(
    surface: *const digilap_surface,
    mesh: *const digilap_mesh,
    measures: *const digilap_measures,
    shape: *const digilap_shape,
    params: *const digilap_operator_params,
    out: *mut *mut digilap_operator,
) -> digilap_status {
    guard(|| {
        let s = &handle(surface, "surface")?.inner;
        let p = *handle(params, "params")?;
        let tolerance = finite(p.tolerance, "tolerance")?;
        use digilap_evaluation as V;
        use digilap_time as T;
        let t = match p.time {
            x if x == T::DIGILAP_TIME_PAPER as c_int => KernelTime::Paper,
            x if x == T::DIGILAP_TIME_DGTAL as c_int => KernelTime::Dgtal,
            x if x == T::DIGILAP_TIME_VALUE as c_int => {
                KernelTime::Value(finite(p.time_value, "time_value")?)
            }
            x => return Err(unknown("time", x)),
        };
        let evaluation = match p.evaluation {
            x if x == V::DIGILAP_EVAL_FAST as c_int => KernelEvaluation::Fast { tolerance },
            x if x == V::DIGILAP_EVAL_TRUNCATED as c_int => {
                KernelEvaluation::Truncated { tolerance }
            }
            x if x == V::DIGILAP_EVAL_EXACT as c_int => KernelEvaluation::Exact,
            x => return Err(unknown("evaluation", x)),
        };
        let options = OperatorOptions {
            t,
            evaluation,
            vertex_area: if p.mixed_voronoi != 0 {
                VertexArea::MixedVoronoi
            } else {
                VertexArea::Barycentric
            },
        };
        use digilap_operator_kind as K;
        let kind = match p.kind {
            x if x == K::DIGILAP_OP_COMBI as c_int => OperatorKind::Combi,
            x if x == K::DIGILAP_OP_COTAN as c_int => OperatorKind::Cotan,
            x if x == K::DIGILAP_OP_MESH as c_int => OperatorKind::Mesh,
            x if x == K::DIGILAP_OP_MESH_PROJECTED as c_int => OperatorKind::MeshProjected,
            x if x == K::DIGILAP_OP_HEAT as c_int => OperatorKind::Heat,
            x if x == K::DIGILAP_OP_HEAT_EXTRAPOLATED as c_int => OperatorKind::HeatExtrapolated,
            x => return Err(unknown("operator kind", x)),
        };
        let mesh = optional_handle(mesh).map(|m| &m.inner);
        let measures = optional_handle(measures).map(|m| &m.inner);
        let shape = optional_handle(shape).map(|s| s.inner.as_ref());
        let inputs = OperatorInputs {
            surface: s,
            mesh,
            measures,
            shape,
        };
        // The heat operator is built once and kept as such for the heat method (clones share
        // its planned fast transform); the other kinds go through the generic builder.
        let (inner, kernel): (Box<dyn LaplaceOperator>, _) = match (kind, measures) {
            (OperatorKind::Heat, Some(mu)) => {
                let heat = KernelOperator::heat(s, mu, t.at(s.h())?, evaluation)?;
                (Box::new(heat.clone()), Some(heat))
            }
            _ => (build_operator(kind, &inputs, &options)?, None),
        };
        let time = match kind {
            OperatorKind::Heat | OperatorKind::HeatExtrapolated => Some(t.at(s.h())?),
            _ => None,
        };
        emit(
            out,
            digilap_operator {
                inner,
                kernel,
                time,
            },
            "out",
        )
    })
}

/// Frees an operator (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_operator_free(op: *mut digilap_operator) {
    release(op)
}

/// Size `n` of the operator.
#[no_mangle]
pub extern "C" fn digilap_operator_size(
    op: *const digilap_operator,
    n: *mut usize,
) -> digilap_status {
    guard(|| write_out(n, handle(op, "op")?.inner.len(), "n"))
}

/// The kernel time `t` (length²) of a heat or heat-extrapolated operator (the extrapolated
/// one combines `t` and `t/2`); `DIGILAP_INVALID_ARGUMENT` for the other kinds.
#[no_mangle]
pub extern "C" fn digilap_operator_time(
    op: *const digilap_operator,
    t: *mut f64,
) -> digilap_status {
    guard(|| {
        let time = handle(op, "op")?
            .time
            .ok_or_else(|| FfiError::invalid("only heat operators have a kernel time"))?;
        write_out(t, time, "t")
    })
}

/// The weights `w` (`M = diag(w)`: μ, vertex areas, or 1) into `w[n]`.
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
#[no_mangle]
pub extern "C" fn digilap_operator_apply(
    op: *const digilap_operator,
    u: *const f64,
    u_len: usize,
    out: *mut f64,
    out_len: usize,
) -> digilap_status {
    guard(|| {
        let o = &handle(op, "op")?.inner;
        let n = o.len();
        if u_len != n {
            return Err(FfiError::new(
                digilap_status::DIGILAP_BUFFER_TOO_SMALL,
                format!("u has length {u_len}, {n} required"),
            ));
        }
        let u = input_slice(u, u_len, "u")?;
        let out = output_slice(out, out_len, n, "out")?;
        o.apply(u, out)?;
        Ok(())
    })
}

/// The operator as CSR (`row_ptr[row_ptr_len = n+1]`, `cols[nnz]`, `vals[nnz]`). Call with NULL
/// arrays and lengths 0 to get `*nnz`; kernel operators keep entries whose kernel factor is ≥
/// `drop_tolerance` (0 keeps all). Returns `DIGILAP_BUFFER_TOO_SMALL` when
/// `row_ptr_len != n + 1` or `capacity < nnz`.
#[no_mangle]
pub extern "C" fn digilap_operator_csr(
    op: *const digilap_operator,
    drop_tolerance: f64,
    nnz: *mut usize,
    row_ptr: *mut usize,
    row_ptr_len: usize,
    cols: *mut u32,
    vals: *mut f64,
    capacity: usize,
) -> digilap_status {
    guard(|| {
        let o = &handle(op, "op")?.inner;
        let csr = o.to_csr(finite(drop_tolerance, "drop_tolerance")?)?;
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

/// One implicit diffusion step `(I − τL) g = g0` by CG on `(M − τML)` to relative residual
/// `tolerance`; `g[n]` receives the result, `*iterations` the CG iterations (may be NULL).
#[no_mangle]
pub extern "C" fn digilap_diffusion_step(
    op: *const digilap_operator,
    g0: *const f64,
    g0_len: usize,
    tau: f64,
    tolerance: f64,
    max_iterations: usize,
    g: *mut f64,
    g_len: usize,
    iterations: *mut usize,
) -> digilap_status {
    guard(|| {
        let o = &handle(op, "op")?.inner;
        let n = o.len();
        if g0_len != n {
            return Err(FfiError::new(
                digilap_status::DIGILAP_BUFFER_TOO_SMALL,
                format!("g0 has length {g0_len}, {n} required"),
            ));
        }
        let g0 = input_slice(g0, g0_len, "g0")?;
        if g0.iter().any(|v| !v.is_finite()) {
            return Err(FfiError::invalid("g0 must be finite"));
        }
        let out = output_slice(g, g_len, n, "g")?;
        let (result, report) = implicit_step(o.as_ref(), g0, tau, tolerance, max_iterations)?;
        out.copy_from_slice(&result);
        if !iterations.is_null() {
            write_out(iterations, report.iterations, "iterations")?;
        }
        Ok(())
    })
}

/// Geodesic distance from the surfels `sources[count]` by the heat method (heat operators
/// built with measures only); `normals` for the tangent projections; `tau ≤ 0` picks `t`.
#[no_mangle]
pub extern "C" fn digilap_geodesic_distance(
    op: *const digilap_operator,
    normals: *const digilap_normals,
    sources: *const u32,
    count: usize,
    tau: f64,
    distance: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let o = handle(op, "op")?;
        let kernel = o.kernel.as_ref().ok_or_else(|| {
            FfiError::invalid("the heat method needs a heat operator (DIGILAP_OP_HEAT)")
        })?;
        let normals = &handle(normals, "normals")?.inner;
        let sources: Vec<usize> = input_slice(sources, count, "sources")?
            .iter()
            .map(|&s| s as usize)
            .collect();
        let out = output_slice(distance, len, kernel.len(), "distance")?;
        let options = GeodesicOptions {
            tau: (finite(tau, "tau")? > 0.0).then_some(tau),
            ..GeodesicOptions::default()
        };
        let result = heat_method(kernel, normals.as_slice(), &sources, &options)?;
        out.copy_from_slice(&result.distance);
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Eigenpairs

/// The first `k` eigenpairs of `(−M·L)x = λMx` (block Krylov; `dense != 0`: dense
/// diagonalisation), relative residual `tolerance` (Krylov only; 1e-10 is a good default).
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_compute(
    op: *const digilap_operator,
    k: usize,
    dense: c_int,
    tolerance: f64,
    out: *mut *mut digilap_eigenpairs,
) -> digilap_status {
    guard(|| {
        let o = &handle(op, "op")?.inner;
        let inner = if dense != 0 {
            dense_eigenpairs(o.as_ref(), Some(k), 0.0, k.min(512))?
        } else {
            let options = EigenOptions {
                tolerance: finite(tolerance, "tolerance")?,
                ..EigenOptions::default()
            };
            smallest_eigenpairs(o.as_ref(), k, &options)?
        };
        emit(out, digilap_eigenpairs { inner }, "out")
    })
}

/// Frees eigenpairs (NULL allowed).
#[no_mangle]
pub extern "C" fn digilap_eigenpairs_free(pairs: *mut digilap_eigenpairs) {
    release(pairs)
}

/// Number of pairs `k`, operator size `n` and the largest residual `‖Lx + λx‖_M`.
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
