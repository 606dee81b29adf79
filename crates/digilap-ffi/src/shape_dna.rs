//! Shape descriptors of label maps (`digilap_shape_dna_compute`) and kernel signatures of eigenpairs.

use super::context::{digilap_context, guard_in, run};
use super::enums::{
    digilap_components, digilap_mass_matrix, digilap_normalization, digilap_operator_kind,
};
use super::image::digilap_image;
use super::spectral::digilap_eigenpairs;
use super::{
    digilap_status, emit, finite, guard, handle, input_slice, input_str, output_slice,
    read_options, release, write_defaults, write_out, FfiError, FfiResult, SizedOptions,
};
use digilap::mesh::TriangleMesh;
use digilap::shape_dna::{
    aseg_structures, shape_dna, shape_dna_cortical_surfaces, shape_dna_meshes, write_brainprint,
    Descriptor, PostProcessing, ShapeDnaOptions, Structure,
};
use digilap::signatures::{
    default_heat_times, default_wave_energies, heat_kernel_signature, wave_kernel_signature,
};
use digilap::spectral::EigenOptions;
use std::ffi::{c_char, c_int, CString};
use std::sync::LazyLock;

/// Options of `digilap_shape_dna_compute`; `digilap_shape_dna_options_default(&o, sizeof o)` fills
/// BrainPrint's: 50 eigenvalues, the polygonal operator, the largest component, no
/// eigenvectors, tolerance 1e-10, the consistent mass matrix on meshes. Grows by appending
/// fields (`struct_size` first). The first release's size: 40 bytes on 64-bit platforms.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct digilap_shape_dna_options {
    /// `sizeof` of this struct as the caller compiled it (set by the `_default` function).
    pub struct_size: usize,
    /// Eigenvalues per structure (≥ 1; the first ≈ 0).
    pub k: usize,
    /// The Krylov method's relative residual tolerance (finite, > 0).
    pub tolerance: f64,
    /// A `digilap_operator_kind` value.
    pub operator_kind: c_int,
    /// A `digilap_components` value.
    pub components: c_int,
    /// Non-zero: keep each structure's eigenvectors (`digilap_shape_dna_eigenpairs`).
    pub eigenvectors: c_int,
    /// A `digilap_mass_matrix` value: the linear FEM's mass matrix on meshes
    /// (`digilap_shape_dna_compute_meshes`); unused on label maps.
    pub mass: c_int,
}

// SAFETY: repr(C), `struct_size` first, no padding (3 × 8 + 4 × 4 bytes), plain fields.
unsafe impl SizedOptions for digilap_shape_dna_options {
    const NAME: &'static str = "digilap_shape_dna_options";
    const FIRST_RELEASE_SIZE: usize = std::mem::size_of::<digilap_shape_dna_options>();
    fn defaults() -> Self {
        let d = ShapeDnaOptions::default();
        digilap_shape_dna_options {
            struct_size: std::mem::size_of::<Self>(),
            k: d.k,
            tolerance: d.eigen.tolerance,
            operator_kind: digilap_operator_kind::from(d.operator) as c_int,
            components: digilap_components::from(d.components) as c_int,
            eigenvectors: 0,
            mass: digilap_mass_matrix::from(d.mass) as c_int,
        }
    }
}

/// Fills `*options`, a struct of `struct_size` bytes (the caller's
/// `sizeof(digilap_shape_dna_options)`), with the defaults. On failure nothing is written.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`size` below the first release's 40 bytes).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_options_default(
    options: *mut digilap_shape_dna_options,
    struct_size: usize,
) -> digilap_status {
    guard(|| write_defaults(options, struct_size))
}

/// The descriptors of a label map's structures. Immutable; shareable across threads.
pub struct digilap_shape_dna {
    rows: Vec<Descriptor>,
    names: Vec<CString>,
    errors: Vec<Option<CString>>,
    k: usize,
}

/// A C string of `text` (NUL bytes dropped).
fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "")).unwrap_or_default()
}

/// BrainPrint's structures, kept for the C strings and label arrays handed out.
static ASEG: LazyLock<Vec<(CString, Structure)>> = LazyLock::new(|| {
    aseg_structures()
        .into_iter()
        .map(|s| (c_string(&s.name), s))
        .collect()
});

/// Number of BrainPrint's `aseg` structures (25) into `*count`.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_aseg_count(count: *mut usize) -> digilap_status {
    guard(|| write_out(count, ASEG.len(), "count"))
}

/// BrainPrint's `aseg` structure `index`: its name and label ids (static storage, valid for the
/// library's lifetime). On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`index` ≥ the count).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_aseg(
    index: usize,
    name: *mut *const c_char,
    labels: *mut *const i64,
    label_count: *mut usize,
) -> digilap_status {
    guard(|| {
        let (c_name, structure) = ASEG.get(index).ok_or_else(|| {
            FfiError::invalid(format!("aseg structure {index} of {}", ASEG.len()))
        })?;
        if name.is_null() || labels.is_null() || label_count.is_null() {
            return Err(FfiError::null_pointer("name, labels or label_count"));
        }
        write_out(name, c_name.as_ptr(), "name")?;
        write_out(labels, structure.labels.as_ptr(), "labels")?;
        write_out(label_count, structure.labels.len(), "label_count")
    })
}

/// The descriptors of `count` structures of the label image `image`: structure `i` is named
/// `names[i]` (UTF-8) and merges the `label_counts[i]` label ids that follow the previous
/// structures' in `labels` (so `labels` has `Σ label_counts` entries). Each structure's surface
/// (its largest component by default), area `Σμ` (length²), enclosed volume (length³) and first
/// `k` eigenvalues (length⁻²) are computed in parallel on `ctx`'s threads. A structure that fails
/// (absent labels, too small, no convergence) is kept with NaN values and its message
/// (`digilap_shape_dna_error`); only the statuses below fail the call. `options` NULL: the
/// defaults. On failure `*out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (count 0, a structure without labels, a repeated or non-UTF-8 name, k = 0, a bad options
/// struct or enumeration value); `DIGILAP_TOO_LARGE` (above the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn digilap_shape_dna_compute(
    ctx: *mut digilap_context,
    image: *const digilap_image,
    count: usize,
    names: *const *const c_char,
    labels: *const i64,
    label_counts: *const usize,
    options: *const digilap_shape_dna_options,
    out: *mut *mut digilap_shape_dna,
) -> digilap_status {
    guard_in(ctx, || {
        let image = &handle(image, "image")?.inner;
        let structures = structures_of(count, names, labels, label_counts)?;
        let options = options_of(options)?;
        let rows = run(ctx, "shape-dna", || shape_dna(image, &structures, &options))?;
        emit(out, digilap_shape_dna::new(rows, options.k), "out")
    })
}

impl digilap_shape_dna {
    fn new(rows: Vec<Descriptor>, k: usize) -> digilap_shape_dna {
        let names = rows.iter().map(|d| c_string(&d.name)).collect();
        let errors = rows
            .iter()
            .map(|d| d.error.as_deref().map(c_string))
            .collect();
        digilap_shape_dna {
            rows,
            names,
            errors,
            k,
        }
    }
}

/// The descriptors of `count` caller's triangle meshes (e.g. FreeSurfer's `lh.white`, read by
/// the caller), after the rows of `base` (NULL: none; else its `k`
/// must be `options->k`), so that a label map's structures and a subject's surfaces make one
/// table. Mesh `i` is named `names[i]` (UTF-8), has `vertex_counts[i]` vertices
/// `vertices[i][3·vertex_counts[i]]` (x, y, z, length units) and `triangle_counts[i]`
/// triangles `triangles[i][3·triangle_counts[i]]` (vertex indices). Each mesh's area
/// (length²), enclosed volume (length³; NaN unless the mesh is closed) and first `k`
/// eigenvalues of the linear FEM `K x = λ B x` (length⁻², `B` the mass matrix
/// `options->mass`, consistent by default as LaPy's) are computed in parallel on `ctx`'s
/// threads; `options->operator_kind` and `options->components` do not apply. A mesh that
/// fails (degenerate triangles, fewer vertices than `k`, no convergence) is kept with NaN values
/// and its message; only the statuses below fail the call. On failure `*out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (count 0, a repeated or non-UTF-8 name, an index out of range or a non-finite vertex, k = 0
/// or not `base`'s, a bad options struct or enumeration value); `DIGILAP_TOO_LARGE` (a size
/// beyond the library's limits or the context's memory budget); `DIGILAP_CANCELLED` (the
/// context's progress callback stopped the call).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn digilap_shape_dna_compute_meshes(
    ctx: *mut digilap_context,
    base: *const digilap_shape_dna,
    count: usize,
    names: *const *const c_char,
    vertices: *const *const f64,
    vertex_counts: *const usize,
    triangles: *const *const u32,
    triangle_counts: *const usize,
    options: *const digilap_shape_dna_options,
    out: *mut *mut digilap_shape_dna,
) -> digilap_status {
    guard_in(ctx, || {
        let options = options_of(options)?;
        let base = base_of(base, &options)?;
        if count == 0 {
            return Err(FfiError::invalid("count is 0: no mesh"));
        }
        let names = input_slice(names, count, "names")?;
        let vertices = input_slice(vertices, count, "vertices")?;
        let vertex_counts = input_slice(vertex_counts, count, "vertex_counts")?;
        let triangles = input_slice(triangles, count, "triangles")?;
        let triangle_counts = input_slice(triangle_counts, count, "triangle_counts")?;
        let mut meshes = Vec::with_capacity(count);
        for i in 0..count {
            let name = input_str(names[i], &format!("names[{i}]"))?;
            let mesh = super::caller_mesh(
                vertices[i],
                vertex_counts[i],
                triangles[i],
                triangle_counts[i],
            )
            .map_err(|e| FfiError::new(e.status, format!("mesh {name}: {}", e.message)))?;
            meshes.push((name, mesh));
        }
        let named: Vec<(&str, &TriangleMesh)> = meshes.iter().map(|(n, m)| (*n, m)).collect();
        let described = run(ctx, "shape-dna", || shape_dna_meshes(&named, &options))?;
        emit(out, appended(base, described, options.k)?, "out")
    })
}

/// The base's options check: `Some(base)` when given, its `k` that of `options`.
fn base_of<'a>(
    base: *const digilap_shape_dna,
    options: &ShapeDnaOptions,
) -> FfiResult<Option<&'a digilap_shape_dna>> {
    if base.is_null() {
        return Ok(None);
    }
    let b = handle(base, "base")?;
    if b.k != options.k {
        return Err(FfiError::invalid(format!(
            "options->k is {} but base has {} eigenvalues per structure",
            options.k, b.k
        )));
    }
    Ok(Some(b))
}

/// `base`'s rows followed by `described` (names must not repeat).
fn appended(
    base: Option<&digilap_shape_dna>,
    described: Vec<Descriptor>,
    k: usize,
) -> FfiResult<digilap_shape_dna> {
    let mut rows: Vec<Descriptor> = base.map(|b| b.rows.clone()).unwrap_or_default();
    if let Some(d) = described
        .iter()
        .find(|d| rows.iter().any(|r| r.name == d.name))
    {
        return Err(FfiError::invalid(format!(
            "structure {} is in base already",
            d.name
        )));
    }
    rows.extend(described);
    Ok(digilap_shape_dna::new(rows, k))
}

/// The descriptors of a FreeSurfer subject's cortical surfaces under BrainPrint's names
/// (`lh-white-2d`, `rh-white-2d`, `lh-pial-2d`, `rh-pial-2d`), read from `dir/surf/lh.white` …
/// when `dir` has a `surf` folder (a subject directory), else from `dir/lh.white` …, after the
/// rows of `base` (NULL: none; else its `k` must be `options->k`), as
/// `digilap_shape_dna_compute_meshes` describes them. A missing or malformed file gives that
/// surface's row of NaN and its message. On failure `*out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`dir` holds none of the four files, a non-UTF-8 path, k = 0 or not `base`'s, a bad options
/// struct or enumeration value); `DIGILAP_TOO_LARGE` (above the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_compute_surfaces(
    ctx: *mut digilap_context,
    base: *const digilap_shape_dna,
    dir: *const c_char,
    options: *const digilap_shape_dna_options,
    out: *mut *mut digilap_shape_dna,
) -> digilap_status {
    guard_in(ctx, || {
        let options = options_of(options)?;
        let base = base_of(base, &options)?;
        let dir = std::path::Path::new(input_str(dir, "dir")?);
        let described = run(ctx, "shape-dna", || {
            shape_dna_cortical_surfaces(dir, &options)
        })?;
        emit(out, appended(base, described, options.k)?, "out")
    })
}

/// The caller's structures (names and concatenated labels).
fn structures_of(
    count: usize,
    names: *const *const c_char,
    labels: *const i64,
    label_counts: *const usize,
) -> FfiResult<Vec<Structure>> {
    if count == 0 {
        return Err(FfiError::invalid("count is 0: no structure"));
    }
    let names = input_slice(names, count, "names")?;
    let counts = input_slice(label_counts, count, "label_counts")?;
    let total = counts
        .iter()
        .try_fold(0usize, |a, &c| a.checked_add(c))
        .ok_or_else(|| FfiError::invalid("label_counts overflow"))?;
    let labels = input_slice(labels, total, "labels")?;
    let mut structures = Vec::with_capacity(count);
    let mut at = 0;
    for (i, (&name, &n)) in names.iter().zip(counts).enumerate() {
        let name = input_str(name, &format!("names[{i}]"))?;
        if n == 0 {
            return Err(FfiError::invalid(format!(
                "structure {name} has no label ids"
            )));
        }
        structures.push(Structure::new(name, &labels[at..at + n]));
        at += n;
    }
    Ok(structures)
}

/// The library's options for a C options struct (NULL: the defaults).
fn options_of(ptr: *const digilap_shape_dna_options) -> FfiResult<ShapeDnaOptions> {
    let o = if ptr.is_null() {
        digilap_shape_dna_options::defaults()
    } else {
        read_options(ptr)?
    };
    let tolerance = finite(o.tolerance, "tolerance")?;
    Ok(ShapeDnaOptions {
        k: o.k,
        operator: digilap_operator_kind::try_from(o.operator_kind)?.into(),
        components: digilap_components::try_from(o.components)?.into(),
        mass: digilap_mass_matrix::try_from(o.mass)?.into(),
        eigenvectors: o.eigenvectors != 0,
        eigen: EigenOptions {
            tolerance,
            ..EigenOptions::default()
        },
    })
}

/// Frees descriptors (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_shape_dna_free(dna: *mut digilap_shape_dna) {
    release(dna)
}

/// The row of structure `index`, or `DIGILAP_INVALID_ARGUMENT`.
fn row(dna: &digilap_shape_dna, index: usize) -> FfiResult<&Descriptor> {
    dna.rows
        .get(index)
        .ok_or_else(|| FfiError::invalid(format!("structure {index} of {}", dna.rows.len())))
}

/// Number of structures and eigenvalues per structure. On failure the outputs are left
/// untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_info(
    dna: *const digilap_shape_dna,
    count: *mut usize,
    k: *mut usize,
) -> digilap_status {
    guard(|| {
        let d = handle(dna, "dna")?;
        if count.is_null() || k.is_null() {
            return Err(FfiError::null_pointer("count or k"));
        }
        write_out(count, d.rows.len(), "count")?;
        write_out(k, d.k, "k")
    })
}

/// Structure `index`'s name (valid while `dna` lives) and, when it failed, its message naming
/// the structure and the cause (`*error` NULL when it succeeded). On failure the outputs are
/// left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`index` ≥ the count).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_name(
    dna: *const digilap_shape_dna,
    index: usize,
    name: *mut *const c_char,
    error: *mut *const c_char,
) -> digilap_status {
    guard(|| {
        let d = handle(dna, "dna")?;
        row(d, index)?;
        if name.is_null() || error.is_null() {
            return Err(FfiError::null_pointer("name or error"));
        }
        write_out(name, d.names[index].as_ptr(), "name")?;
        let message = d.errors[index]
            .as_ref()
            .map_or(std::ptr::null(), |e| e.as_ptr());
        write_out(error, message, "error")
    })
}

/// Structure `index`'s counts and measures: selected voxels (all components), its components,
/// surfels of the described surface, area (length²) and enclosed volume (length³); NaN area and
/// volume (and zero counts) for a failed structure. On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`index` ≥ the count).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_measures(
    dna: *const digilap_shape_dna,
    index: usize,
    voxels: *mut usize,
    components: *mut usize,
    surfels: *mut usize,
    area: *mut f64,
    volume: *mut f64,
) -> digilap_status {
    guard(|| {
        let r = row(handle(dna, "dna")?, index)?;
        if [voxels, components, surfels].iter().any(|p| p.is_null())
            || area.is_null()
            || volume.is_null()
        {
            return Err(FfiError::null_pointer("an output"));
        }
        write_out(voxels, r.voxels, "voxels")?;
        write_out(components, r.components, "components")?;
        write_out(surfels, r.surfels, "surfels")?;
        write_out(area, r.area, "area")?;
        write_out(volume, r.volume, "volume")
    })
}

/// Structure `index`'s first `k` eigenvalues of `−Δ` (length⁻², ascending; NaN when it failed)
/// into `values[k]`. On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`index` ≥ the count); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated
/// length).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_eigenvalues(
    dna: *const digilap_shape_dna,
    index: usize,
    values: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let d = handle(dna, "dna")?;
        let r = row(d, index)?;
        output_slice(values, len, d.k, "values")?.copy_from_slice(&r.eigenvalues);
        Ok(())
    })
}

/// Structure `index`'s eigenpairs as a new handle (its own copy: free it with
/// `digilap_eigenpairs_free`), when the options asked for eigenvectors and the structure
/// succeeded. On failure `*out` is left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`index` ≥ the count, eigenvectors not kept, or the structure failed).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_eigenpairs(
    dna: *const digilap_shape_dna,
    index: usize,
    out: *mut *mut digilap_eigenpairs,
) -> digilap_status {
    guard(|| {
        let r = row(handle(dna, "dna")?, index)?;
        let pairs = r.eigenpairs.clone().ok_or_else(|| {
            FfiError::invalid(format!(
                "{}: no eigenvectors (eigenvectors = 0 in the options, or the structure failed)",
                r.name
            ))
        })?;
        emit(out, digilap_eigenpairs { inner: pairs }, "out")
    })
}

/// Writes BrainPrint's files of the subject `subject` into `folder` (created):
/// `<subject>.brainprint.csv`, `<subject>.brainprint.asymmetry.csv` when a Left/Right pair is
/// present, and `eigenvectors/<subject>.brainprint.evecs-<name>.csv` for kept eigenvectors;
/// eigenvalues normalized (a `digilap_normalization` value) and, when `reweight != 0`, divided
/// by their 1-based index. Each file is written under a temporary name and renamed.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (an unknown normalization, a subject or structure name that cannot be a file name, a
/// non-UTF-8 string); `DIGILAP_IO_ERROR` (a file or folder cannot be written).
#[no_mangle]
pub extern "C" fn digilap_shape_dna_write_brainprint(
    dna: *const digilap_shape_dna,
    folder: *const c_char,
    subject: *const c_char,
    normalization: c_int,
    reweight: c_int,
) -> digilap_status {
    guard(|| {
        let d = handle(dna, "dna")?;
        let folder = input_str(folder, "folder")?;
        let subject = input_str(subject, "subject")?;
        let post = PostProcessing {
            normalization: digilap_normalization::try_from(normalization)?.into(),
            reweight: reweight != 0,
        };
        write_brainprint(&d.rows, std::path::Path::new(folder), subject, &post)?;
        Ok(())
    })
}

/// `count` heat-kernel times (length²) into `times[count]`: geometric from `4·ln 10/λ_max` to
/// `4·ln 10/λ_1` (λ_1 the smallest positive eigenvalue). On failure the outputs are left
/// untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (fewer than two distinct positive eigenvalues); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer
/// is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_heat_times_default(
    pairs: *const digilap_eigenpairs,
    count: usize,
    times: *mut f64,
    len: usize,
) -> digilap_status {
    guard(|| {
        let p = &handle(pairs, "pairs")?.inner;
        let values = default_heat_times(p, count)?;
        output_slice(times, len, count, "times")?.copy_from_slice(&values);
        Ok(())
    })
}

/// The heat kernel signature `HKS(x, t) = Σᵢ e^(−λᵢt) φᵢ(x)²` (length⁻²) at each of
/// `times[count]` (length², finite, > 0), time-major into `out[count·n]` (`n` the eigenpairs'
/// dimension); `scaled != 0` divides each time's values by `Σᵢ e^(−λᵢt)`. On failure the outputs
/// are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// time that is not finite and positive); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not
/// of the stated length); `DIGILAP_TOO_LARGE` (above the context's memory budget);
/// `DIGILAP_CANCELLED` (the context's progress callback stopped the call).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn digilap_heat_kernel_signature(
    ctx: *mut digilap_context,
    pairs: *const digilap_eigenpairs,
    times: *const f64,
    count: usize,
    scaled: c_int,
    out: *mut f64,
    len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        signature_into(ctx, pairs, times, count, "times", out, len, |p, t| {
            heat_kernel_signature(p, t, scaled != 0)
        })
    })
}

/// `count` wave-kernel energies (log λ) into `energies[count]` and the band width into
/// `*sigma`: σ = 7·(log λ_max − log λ_1)/count, energies linear from `log λ_1 + 2σ` to
/// `log λ_max − 2σ` (the shrink capped at a quarter of the range). On failure the outputs are
/// left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (count 0, fewer than two distinct positive eigenvalues); `DIGILAP_BUFFER_TOO_SMALL` (an
/// output buffer is not of the stated length).
#[no_mangle]
pub extern "C" fn digilap_wave_energies_default(
    pairs: *const digilap_eigenpairs,
    count: usize,
    energies: *mut f64,
    len: usize,
    sigma: *mut f64,
) -> digilap_status {
    guard(|| {
        let p = &handle(pairs, "pairs")?.inner;
        if sigma.is_null() {
            return Err(FfiError::null_pointer("sigma"));
        }
        let (values, s) = default_wave_energies(p, count)?;
        output_slice(energies, len, count, "energies")?.copy_from_slice(&values);
        write_out(sigma, s, "sigma")
    })
}

/// The wave kernel signature `WKS(x, e) = Σᵢ φᵢ(x)² g(e − log λᵢ)/Σᵢ g(e − log λᵢ)` (`g` a
/// Gaussian of width `sigma`; over the positive eigenvalues; `Σₓ Mₓ·WKS(x, e) = 1`) at each of
/// `energies[count]`, energy-major into `out[count·n]`. On failure the outputs are left
/// untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (σ not finite and positive, an energy not finite or too far from every log-eigenvalue, no
/// positive eigenvalue); `DIGILAP_BUFFER_TOO_SMALL` (an output buffer is not of the stated
/// length); `DIGILAP_TOO_LARGE` (above the context's memory budget); `DIGILAP_CANCELLED` (the
/// context's progress callback stopped the call).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn digilap_wave_kernel_signature(
    ctx: *mut digilap_context,
    pairs: *const digilap_eigenpairs,
    energies: *const f64,
    count: usize,
    sigma: f64,
    out: *mut f64,
    len: usize,
) -> digilap_status {
    guard_in(ctx, || {
        signature_into(ctx, pairs, energies, count, "energies", out, len, |p, e| {
            wave_kernel_signature(p, e, sigma)
        })
    })
}

/// A signature of `pairs` at the caller's `count` parameters (times or energies), computed on
/// `ctx` and copied parameter-major into `out[count·n]` (checked before the work).
#[allow(clippy::too_many_arguments)]
fn signature_into(
    ctx: *mut digilap_context,
    pairs: *const digilap_eigenpairs,
    parameters: *const f64,
    count: usize,
    name: &str,
    out: *mut f64,
    len: usize,
    compute: impl FnOnce(&digilap::spectral::Eigenpairs, &[f64]) -> digilap::Result<Vec<Vec<f64>>>
        + Send,
) -> FfiResult<()> {
    let p = &handle(pairs, "pairs")?.inner;
    let parameters = input_slice(parameters, count, name)?.to_vec();
    let expected = count
        .checked_mul(p.dimension())
        .ok_or_else(|| FfiError::invalid("count·n overflows"))?;
    let buffer = output_slice(out, len, expected, "out")?;
    let values = run(ctx, "kernel signature", || compute(p, &parameters))?;
    for (o, v) in buffer.chunks_exact_mut(p.dimension().max(1)).zip(&values) {
        o.copy_from_slice(v);
    }
    Ok(())
}
