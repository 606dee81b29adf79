//! Images and selections: `digilap_image`, `digilap_selection`, `digilap_volume_from_image`.

use super::context::{digilap_context, guard_in, run};
use super::enums::{digilap_dtype, digilap_selection_kind};
use super::normals::digilap_normals;
use super::surface::digilap_surface;
use super::volume::digilap_volume;
use super::voxel_dims;
use super::{
    digilap_status, emit, guard, handle, input_slice, input_str, output_slice, read_grid,
    read_options, release, write_defaults, write_grid, write_out, FfiError, SizedOptions,
};
use digilap::image::{Bound, ImageData, NiftiOptions};
use digilap::subvoxel::PositionMode;
use digilap::{Image, ScalarType, Selection};
use std::ffi::{c_char, c_int, c_void};

/// A scalar image (typed voxels, spacing, origin, direction). Immutable; shareable across
/// threads.
pub struct digilap_image {
    pub(crate) inner: Image,
}

/// Which voxels of an image are inside; `digilap_selection_default(&s, sizeof s)` fills
/// "non-zero". NaN voxels are never inside. Grows by appending fields (`struct_size` first; see
/// the header's preamble). The first release's size: 56 bytes on 64-bit platforms (the whole
/// struct of version 0.2).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct digilap_selection {
    /// `sizeof` of this struct as the caller compiled it (set by the `_default` function).
    pub struct_size: usize,
    /// Lower end of a threshold (`-INFINITY`: none).
    pub lo: f64,
    /// Upper end of a threshold (`INFINITY`: none).
    pub hi: f64,
    /// Labels of `DIGILAP_SELECT_LABELS` (may be NULL when `label_count` is 0).
    pub labels: *const i64,
    /// Number of labels.
    pub label_count: usize,
    /// A `digilap_selection_kind` value.
    pub kind: c_int,
    /// Non-zero: `lo` itself is inside (`[lo`); 0: DGtal's `]lo`.
    pub lo_closed: c_int,
    /// Non-zero: `hi` itself is inside (`hi]`, DGtal's); 0: `hi[`.
    pub hi_closed: c_int,
    /// 0 (keeps the struct free of padding; a later field may take its place).
    pub reserved: c_int,
}

// SAFETY: repr(C), `struct_size` first, no padding (5 × 8 + 4 × 4 bytes), plain fields.
unsafe impl SizedOptions for digilap_selection {
    const NAME: &'static str = "digilap_selection";
    const FIRST_RELEASE_SIZE: usize = std::mem::size_of::<digilap_selection>();
    fn defaults() -> Self {
        digilap_selection {
            struct_size: std::mem::size_of::<Self>(),
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            labels: std::ptr::null(),
            label_count: 0,
            kind: digilap_selection_kind::DIGILAP_SELECT_NONZERO as c_int,
            lo_closed: 0,
            hi_closed: 1,
            reserved: 0,
        }
    }
}

/// The library's rule for a C selection, NULL meaning non-zero (the labels are copied).
fn selection_of(ptr: *const digilap_selection) -> super::FfiResult<Selection> {
    if ptr.is_null() {
        return Ok(Selection::NonZero);
    }
    let s = read_options(ptr)?;
    if s.reserved != 0 {
        return Err(FfiError::invalid("digilap_selection: reserved must be 0"));
    }
    let bound = |v: f64, closed: c_int, infinite: f64| -> super::FfiResult<Bound> {
        if v.is_nan() {
            return Err(FfiError::invalid("a threshold end is NaN"));
        }
        Ok(if v == infinite {
            Bound::Unbounded
        } else if closed != 0 {
            Bound::Closed(v)
        } else {
            Bound::Open(v)
        })
    };
    use digilap_selection_kind as K;
    let selection = match K::try_from(s.kind)? {
        K::DIGILAP_SELECT_NONZERO => Selection::NonZero,
        K::DIGILAP_SELECT_THRESHOLD => Selection::Threshold {
            lo: bound(s.lo, s.lo_closed, f64::NEG_INFINITY)?,
            hi: bound(s.hi, s.hi_closed, f64::INFINITY)?,
        },
        K::DIGILAP_SELECT_LABELS => {
            Selection::Labels(input_slice(s.labels, s.label_count, "labels")?.to_vec())
        }
    };
    selection.check()?;
    Ok(selection)
}

/// Fills `*selection`, a struct of `struct_size` bytes (the caller's
/// `sizeof(digilap_selection)`), with the default rule: non-zero voxels are inside; threshold
/// ends `]−∞, +∞[` in DGtal's form (`lo_closed = 0`, `hi_closed = 1`), no labels. A size below
/// the first release's (e.g. 0) or above 64 KiB is `DIGILAP_INVALID_ARGUMENT`; on failure
/// nothing is written.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (`size` below the first release's 56 bytes).
#[no_mangle]
pub extern "C" fn digilap_selection_default(
    selection: *mut digilap_selection,
    struct_size: usize,
) -> digilap_status {
    guard(|| write_defaults(selection, struct_size))
}

/// Reads an image file by extension: `.vol`, `.longvol`, `.pgm3d`, `.nii`, `.nii.gz`, `.hdr`/`.img`, `.nrrd`,
/// `.nhdr`, `.mha`, `.mhd`, `.mgh`, `.mgz` (FreeSurfer). `apply_scaling != 0` applies NIfTI's `scl_slope`/`scl_inter` (a
/// float image). Malformed files are `DIGILAP_PARSE_ERROR` (the message names the file and
/// the field), absurd sizes `DIGILAP_TOO_LARGE`, before any large allocation.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT`
/// (an unknown extension); `DIGILAP_IO_ERROR` (the file cannot be read); `DIGILAP_PARSE_ERROR`
/// (malformed contents); `DIGILAP_TOO_LARGE` (a header with absurd dimensions (checked before
/// any allocation), or above the context's memory budget); `DIGILAP_CANCELLED` (the context's
/// progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_image_read(
    ctx: *mut digilap_context,
    path: *const c_char,
    apply_scaling: c_int,
    out: *mut *mut digilap_image,
) -> digilap_status {
    guard_in(ctx, || {
        let path = std::path::Path::new(input_str(path, "path")?);
        let inner = run(ctx, "reading", || {
            match digilap::image::ImageFormat::of(path) {
                Some(digilap::image::ImageFormat::Nifti) => digilap::image::read_nifti(
                    path,
                    NiftiOptions {
                        apply_scaling: apply_scaling != 0,
                    },
                ),
                _ => Ok(Image::read(path)?.1),
            }
        })?;
        emit(out, digilap_image { inner }, "out")
    })
}

/// An image from a caller's buffer of `len` voxels of type `dtype` (x fastest), `dims[3]`,
/// `spacing[3]` (NULL: 1), `origin[3]` (NULL: 0) and `direction[9]` (row-major, column `c` the
/// direction of index axis `c`; NULL: identity; must be orthonormal). The voxels are copied.
/// A wrong `len` is `DIGILAP_WRONG_LENGTH`.
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)); `DIGILAP_WRONG_LENGTH` (an input array is not of the stated length);
/// `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the context's memory budget).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn digilap_image_from_buffer(
    dtype: c_int,
    data: *const c_void,
    len: usize,
    dims: *const usize,
    spacing: *const f64,
    origin: *const f64,
    direction: *const f64,
    out: *mut *mut digilap_image,
) -> digilap_status {
    guard(|| {
        let t = ScalarType::from(digilap_dtype::try_from(dtype)?);
        let d = voxel_dims(dims, len, "data")?;
        macro_rules! copy {
            ($ty:ty, $variant:ident) => {
                ImageData::$variant(input_slice(data as *const $ty, len, "data")?.to_vec())
            };
        }
        let voxels = match t {
            ScalarType::U8 => copy!(u8, U8),
            ScalarType::I8 => copy!(i8, I8),
            ScalarType::U16 => copy!(u16, U16),
            ScalarType::I16 => copy!(i16, I16),
            ScalarType::U32 => copy!(u32, U32),
            ScalarType::I32 => copy!(i32, I32),
            ScalarType::F32 => copy!(f32, F32),
            ScalarType::F64 => copy!(f64, F64),
        };
        let geometry = read_grid(spacing, origin, direction)?;
        let inner = Image::new(d, voxels, geometry)?;
        emit(out, digilap_image { inner }, "out")
    })
}

/// Frees an image (NULL allowed).
/// Runs inside the panic boundary.
#[no_mangle]
pub extern "C" fn digilap_image_free(image: *mut digilap_image) {
    release(image)
}

/// The image's `dims[3]`, voxel type (`*dtype`, a `digilap_dtype` value), `spacing[3]`,
/// `origin[3]` and `direction[9]` (row-major). Any output may be NULL.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_image_info(
    image: *const digilap_image,
    dims: *mut usize,
    dtype: *mut c_int,
    spacing: *mut f64,
    origin: *mut f64,
    direction: *mut f64,
) -> digilap_status {
    guard(|| {
        let i = &handle(image, "image")?.inner;
        if !dims.is_null() {
            output_slice(dims, 3, 3, "dims")?.copy_from_slice(&i.dims());
        }
        if !dtype.is_null() {
            write_out(
                dtype,
                digilap_dtype::from(i.scalar_type()) as c_int,
                "dtype",
            )?;
        }
        write_grid(i.geometry(), spacing, origin, direction)
    })
}

/// The range of the non-NaN voxels (`*min`, `*max`; NaN when every voxel is NaN) and the
/// number of NaN voxels. Any output may be NULL. `O(N)`.
/// On failure the outputs are left untouched.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// parameter outside its domain (NaN or ∞, an unknown enumeration value, a bad options
/// struct)).
#[no_mangle]
pub extern "C" fn digilap_image_range(
    image: *const digilap_image,
    min: *mut f64,
    max: *mut f64,
    nan_count: *mut usize,
) -> digilap_status {
    guard(|| {
        let i = &handle(image, "image")?.inner;
        let (lo, hi) = i.value_range().unwrap_or((f64::NAN, f64::NAN));
        for (ptr, v) in [(min, lo), (max, hi)] {
            if !ptr.is_null() {
                write_out(ptr, v, "range")?;
            }
        }
        if !nan_count.is_null() {
            write_out(nan_count, i.nan_count(), "nan_count")?;
        }
        Ok(())
    })
}

/// The binary volume of the voxels `selection` keeps (NULL: non-zero), on the image's grid
/// (spacing, origin and direction: see `digilap_volume_grid`); `*selected` (may be NULL)
/// receives the inside count.
/// On failure `*out` and `*selected` are left untouched. The volume owns its voxels: the
/// image may be freed first.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_INVALID_ARGUMENT` (a
/// bad selection, or `selection->struct_size` below the first release's 56 bytes or with
/// unknown non-zero fields); `DIGILAP_TOO_LARGE` (a size beyond the library's limits or the
/// context's memory budget); `DIGILAP_CANCELLED` (the context's progress callback stopped the
/// call).
#[no_mangle]
pub extern "C" fn digilap_volume_from_image(
    ctx: *mut digilap_context,
    image: *const digilap_image,
    selection: *const digilap_selection,
    out: *mut *mut digilap_volume,
    selected: *mut usize,
) -> digilap_status {
    guard_in(ctx, || {
        let i = &handle(image, "image")?.inner;
        let rule = selection_of(selection)?;
        let (inner, report) = run(ctx, "selection", || i.to_volume(&rule))?;
        if out.is_null() {
            return Err(FfiError::null_pointer("out"));
        }
        if !selected.is_null() {
            write_out(selected, report.inside, "selected")?;
        }
        emit(out, digilap_volume { inner }, "out")
    })
}

/// A copy of `surface` whose surfels sit at the iso-surface crossings of `image`'s grey levels
/// under `selection` (a threshold; NULL or a label/non-zero selection keeps the centroids):
/// surfel `(p, q)` at `p + τ(q − p)`, `τ = (a − θ)/(a − b)` clamped to `[0.01, 0.99]` (`a`, `b`
/// the voxel values, `θ` the threshold crossed). `surface` must come from a volume of `image`
/// (same dimensions). Positions, the dual mesh and the operators built from the new surface use
/// the crossings (measured in docs/guide.md: better for the heat operators, worse for cotan).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_TOO_LARGE` (a size
/// beyond the library's limits or the context's memory budget); `DIGILAP_CANCELLED` (the
/// context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_surface_at_crossings(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    image: *const digilap_image,
    selection: *const digilap_selection,
    out: *mut *mut digilap_surface,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let i = &handle(image, "image")?.inner;
        let rule = selection_of(selection)?;
        let inner = run(ctx, "crossings", || {
            digilap::subvoxel::place(s.clone(), i, &rule, PositionMode::Interpolated)
        })?;
        emit(out, digilap_surface { inner }, "out")
    })
}

/// Normals from `image`'s grey-level gradient (central differences, interpolated at each
/// surfel's position, oriented outward, in the world), for a `surface` extracted from a volume
/// of `image`. Most accurate on float images (see docs/guide.md, sub-voxel positions).
/// On failure `*out` is left untouched. The new handle owns everything it needs: handles may
/// be freed in any order.
/// Statuses: `DIGILAP_NULL_POINTER` (a required pointer is NULL); `DIGILAP_TOO_LARGE` (a size
/// beyond the library's limits or the context's memory budget); `DIGILAP_CANCELLED` (the
/// context's progress callback stopped the call).
#[no_mangle]
pub extern "C" fn digilap_normals_from_image_gradient(
    ctx: *mut digilap_context,
    surface: *const digilap_surface,
    image: *const digilap_image,
    out: *mut *mut digilap_normals,
) -> digilap_status {
    guard_in(ctx, || {
        let s = &handle(surface, "surface")?.inner;
        let i = &handle(image, "image")?.inner;
        let inner = run(ctx, "normals", || digilap::subvoxel::gradient_normals(s, i))?;
        emit(out, digilap_normals { inner }, "out")
    })
}
