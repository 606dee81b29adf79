//! Scalar images: typed 3-D arrays with their geometry, and the selection that turns them into
//! the binary [`Volume`] the pipeline works on.
//!
//! An [`Image`] keeps its voxels in their own type (`u8` … `f64`, never widened in memory), x
//! fastest, then y, then z, with the geometry read from the file: voxel `(i, j, k)` sits at
//! `origin + D·diag(spacing)·(i, j, k)` (`D` the direction matrix, orthonormal). A
//! [`Selection`] decides which voxels are inside.
//!
//! The pipeline computes on an isotropic index lattice for now: [`Image::to_volume`] accepts
//! images whose spacing is isotropic, whose direction is the identity and whose origin is a
//! lattice point (`origin / spacing` integral), and refuses the others with a message saying so —
//! never a silently wrong surface. Anisotropic and rotated geometry is the next step.

mod dgtal;
mod metaimage;
mod nifti;
mod nrrd;
mod payload;
mod selection;

pub use metaimage::{parse_metaimage, read_metaimage};
pub use nifti::{nifti_bytes, parse_nifti, read_nifti, write_nifti, NiftiOptions};
pub use nrrd::{parse_nrrd, read_nrrd};
pub use selection::{Bound, Selection};

use crate::error::{Error, Result};
pub use crate::grid::Grid;
use crate::names::Named;
use crate::volume::{checked_voxel_count, Volume};

/// The file formats [`Image::read`] recognises by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// DGtal `.vol` (grey values kept).
    Vol,
    /// DGtal `.longvol` (64-bit words, stored as `u32`).
    Longvol,
    /// DGtal `.pgm3d` (3-D PGM, ASCII or binary, 8 or 16 bits).
    Pgm3d,
    /// NIfTI-1/2: `.nii`, `.nii.gz`, `.hdr`/`.img` (optionally gzipped).
    Nifti,
    /// NRRD: `.nrrd`, `.nhdr`.
    Nrrd,
    /// MetaImage: `.mha`, `.mhd`.
    MetaImage,
}

crate::named!(
    ImageFormat,
    "image format",
    [
        (ImageFormat::Vol, "vol", "DGtal .vol"),
        (ImageFormat::Longvol, "longvol", "DGtal .longvol"),
        (ImageFormat::Pgm3d, "pgm3d", "DGtal .pgm3d (3-D PGM)"),
        (
            ImageFormat::Nifti,
            "nifti",
            "NIfTI-1/2: .nii, .nii.gz, .hdr/.img"
        ),
        (ImageFormat::Nrrd, "nrrd", "NRRD: .nrrd, .nhdr"),
        (ImageFormat::MetaImage, "metaimage", "MetaImage: .mha, .mhd"),
    ]
);

impl ImageFormat {
    /// Every format.
    pub const ALL: [ImageFormat; 6] = [
        ImageFormat::Vol,
        ImageFormat::Longvol,
        ImageFormat::Pgm3d,
        ImageFormat::Nifti,
        ImageFormat::Nrrd,
        ImageFormat::MetaImage,
    ];

    /// The format of `path` by its extension (`None`: not recognised).
    pub fn of(path: &std::path::Path) -> Option<ImageFormat> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        if name.ends_with(".vol") {
            Some(ImageFormat::Vol)
        } else if name.ends_with(".longvol") {
            Some(ImageFormat::Longvol)
        } else if name.ends_with(".pgm3d") {
            Some(ImageFormat::Pgm3d)
        } else if [".nii", ".hdr", ".img"].iter().any(|e| name.ends_with(e)) {
            Some(ImageFormat::Nifti)
        } else if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
            Some(ImageFormat::Nrrd)
        } else if name.ends_with(".mha") || name.ends_with(".mhd") {
            Some(ImageFormat::MetaImage)
        } else {
            None
        }
    }
}

/// The scalar type of an image's voxels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalarType {
    /// Unsigned 8-bit.
    U8,
    /// Signed 8-bit.
    I8,
    /// Unsigned 16-bit.
    U16,
    /// Signed 16-bit.
    I16,
    /// Unsigned 32-bit.
    U32,
    /// Signed 32-bit.
    I32,
    /// 32-bit float.
    F32,
    /// 64-bit float.
    F64,
}

impl ScalarType {
    /// Every type, in order of size.
    pub const ALL: [ScalarType; 8] = [
        ScalarType::U8,
        ScalarType::I8,
        ScalarType::U16,
        ScalarType::I16,
        ScalarType::U32,
        ScalarType::I32,
        ScalarType::F32,
        ScalarType::F64,
    ];

    /// Bytes per voxel.
    pub fn size(self) -> usize {
        match self {
            ScalarType::U8 | ScalarType::I8 => 1,
            ScalarType::U16 | ScalarType::I16 => 2,
            ScalarType::U32 | ScalarType::I32 | ScalarType::F32 => 4,
            ScalarType::F64 => 8,
        }
    }

    /// Whether the type holds integers (label images).
    pub fn is_integer(self) -> bool {
        !matches!(self, ScalarType::F32 | ScalarType::F64)
    }
}

crate::named!(
    ScalarType,
    "data type",
    [
        (ScalarType::U8, "u8", "unsigned 8-bit"),
        (ScalarType::I8, "i8", "signed 8-bit"),
        (ScalarType::U16, "u16", "unsigned 16-bit"),
        (ScalarType::I16, "i16", "signed 16-bit"),
        (ScalarType::U32, "u32", "unsigned 32-bit"),
        (ScalarType::I32, "i32", "signed 32-bit"),
        (ScalarType::F32, "f32", "32-bit float"),
        (ScalarType::F64, "f64", "64-bit float"),
    ]
);

/// The voxels of an image, in their own type.
#[derive(Clone, Debug, PartialEq)]
pub enum ImageData {
    /// Unsigned 8-bit voxels.
    U8(Vec<u8>),
    /// Signed 8-bit voxels.
    I8(Vec<i8>),
    /// Unsigned 16-bit voxels.
    U16(Vec<u16>),
    /// Signed 16-bit voxels.
    I16(Vec<i16>),
    /// Unsigned 32-bit voxels.
    U32(Vec<u32>),
    /// Signed 32-bit voxels.
    I32(Vec<i32>),
    /// 32-bit float voxels.
    F32(Vec<f32>),
    /// 64-bit float voxels.
    F64(Vec<f64>),
}

/// Runs `$body` with `$v` bound to the typed voxel slice of `$data`.
macro_rules! with_voxels {
    ($data:expr, $v:ident => $body:expr) => {
        match $data {
            ImageData::U8($v) => $body,
            ImageData::I8($v) => $body,
            ImageData::U16($v) => $body,
            ImageData::I16($v) => $body,
            ImageData::U32($v) => $body,
            ImageData::I32($v) => $body,
            ImageData::F32($v) => $body,
            ImageData::F64($v) => $body,
        }
    };
}

/// A voxel type: converts to `f64` exactly (every type here does).
trait Voxel: Copy + Send + Sync {
    fn to_f64(self) -> f64;
}

/// `count` zero values of a plain numeric type, from the allocator's zeroed pages (no memset:
/// large blocks come zero-filled from the kernel), or `OutOfMemory` instead of an abort.
fn zeroed_vec<T: Copy>(count: usize) -> Result<Vec<T>> {
    let layout = std::alloc::Layout::array::<T>(count)
        .map_err(|_| Error::TooLarge(format!("{count} voxels")))?;
    if layout.size() == 0 {
        return Ok(Vec::new());
    }
    // SAFETY: a non-zero-sized layout; the pointer, when not NULL, owns `count` zeroed `T`s
    // (all-zero bytes are a valid value of the numeric types this is used with) with the
    // layout `Vec` expects for that capacity.
    unsafe {
        let ptr = std::alloc::alloc_zeroed(layout).cast::<T>();
        if ptr.is_null() {
            return Err(Error::OutOfMemory(layout.size()));
        }
        Ok(Vec::from_raw_parts(ptr, count, count))
    }
}

/// Voxels per parallel task of a selection.
const SELECT_CHUNK: usize = 1 << 16;

/// Counts (and, with `mask`, marks 1/0) the voxels `s` keeps. The rule is matched once, outside
/// the loop: a threshold is two comparisons per voxel (NaN fails both), labels a lookup.
fn select<T: Voxel>(v: &[T], s: &Selection, mask: Option<&mut [u8]>) -> SelectionReport {
    use rayon::prelude::*;
    let labels: Vec<f64> = match s {
        Selection::Labels(l) => l.iter().map(|&x| x as f64).collect(),
        _ => Vec::new(),
    };
    let bound = |b: &Bound, low: bool| match *b {
        Bound::Unbounded => (
            if low {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            },
            true,
        ),
        Bound::Closed(x) => (x, true),
        Bound::Open(x) => (x, false),
    };
    let ((lo, lo_in), (hi, hi_in)) = match s {
        Selection::Threshold { lo, hi } => (bound(lo, true), bound(hi, false)),
        _ => ((0.0, true), (0.0, true)),
    };
    let kind = match s {
        Selection::NonZero => 0u8,
        Selection::Threshold { .. } => 1,
        Selection::Labels(_) => 2,
    };
    // One monomorphised loop per rule kind: the predicate is a plain comparison in the loop.
    fn run<T: Voxel>(
        chunk: &[T],
        out: Option<&mut [u8]>,
        inside: impl Fn(f64) -> bool,
    ) -> SelectionReport {
        let mut r = SelectionReport { inside: 0, nan: 0 };
        match out {
            Some(out) => {
                for (m, x) in out.iter_mut().zip(chunk) {
                    let x = x.to_f64();
                    let keep = inside(x);
                    r.nan += usize::from(x.is_nan());
                    r.inside += usize::from(keep);
                    *m = u8::from(keep);
                }
            }
            None => {
                for x in chunk {
                    let x = x.to_f64();
                    r.nan += usize::from(x.is_nan());
                    r.inside += usize::from(inside(x));
                }
            }
        }
        r
    }
    let run = |chunk: &[T], out: Option<&mut [u8]>| -> SelectionReport {
        match (kind, lo_in, hi_in) {
            (0, _, _) => run(chunk, out, |x| x != 0.0 && !x.is_nan()),
            (1, true, true) => run(chunk, out, |x| x >= lo && x <= hi),
            (1, true, false) => run(chunk, out, |x| x >= lo && x < hi),
            (1, false, true) => run(chunk, out, |x| x > lo && x <= hi),
            (1, false, false) => run(chunk, out, |x| x > lo && x < hi),
            _ => run(chunk, out, |x| labels.contains(&x)),
        }
    };
    let add = |a: SelectionReport, b: SelectionReport| SelectionReport {
        inside: a.inside + b.inside,
        nan: a.nan + b.nan,
    };
    let zero = || SelectionReport { inside: 0, nan: 0 };
    match mask {
        Some(mask) => v
            .par_chunks(SELECT_CHUNK)
            .zip(mask.par_chunks_mut(SELECT_CHUNK))
            .map(|(c, m)| run(c, Some(m)))
            .reduce(zero, add),
        None => v
            .par_chunks(SELECT_CHUNK)
            .map(|c| run(c, None))
            .reduce(zero, add),
    }
}

macro_rules! voxel {
    ($($t:ty),*) => {$(
        impl Voxel for $t {
            #[inline]
            fn to_f64(self) -> f64 {
                f64::from(self)
            }
        }
    )*};
}
voxel!(u8, i8, u16, i16, u32, i32, f32, f64);

/// Byte order reversal of a voxel value (for files of the other endianness).
trait SwapBytes: Sized {
    fn byte_swapped(self) -> Self;
}

macro_rules! swap_int {
    ($($t:ty),*) => {$(
        impl SwapBytes for $t {
            #[inline]
            fn byte_swapped(self) -> Self {
                self.swap_bytes()
            }
        }
    )*};
}
swap_int!(u8, i8, u16, i16, u32, i32);

impl SwapBytes for f32 {
    #[inline]
    fn byte_swapped(self) -> Self {
        f32::from_bits(self.to_bits().swap_bytes())
    }
}

impl SwapBytes for f64 {
    #[inline]
    fn byte_swapped(self) -> Self {
        f64::from_bits(self.to_bits().swap_bytes())
    }
}

impl ImageData {
    /// The scalar type.
    pub fn scalar_type(&self) -> ScalarType {
        match self {
            ImageData::U8(_) => ScalarType::U8,
            ImageData::I8(_) => ScalarType::I8,
            ImageData::U16(_) => ScalarType::U16,
            ImageData::I16(_) => ScalarType::I16,
            ImageData::U32(_) => ScalarType::U32,
            ImageData::I32(_) => ScalarType::I32,
            ImageData::F32(_) => ScalarType::F32,
            ImageData::F64(_) => ScalarType::F64,
        }
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        with_voxels!(self, v => v.len())
    }

    /// Whether there are no voxels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Voxel `i` as `f64` (exact for every type).
    pub fn value(&self, i: usize) -> f64 {
        with_voxels!(self, v => v[i].to_f64())
    }

    /// Reads exactly `count` voxels of type `t` from `r` in one pass, straight into the typed
    /// buffer (byte-swapped in place when the file's endianness is not the machine's).
    /// `available` bounds what the source can hold: more voxels than that are an error before
    /// any allocation. A short stream is a parse error.
    pub(crate) fn read_from(
        mut r: impl std::io::Read,
        t: ScalarType,
        count: usize,
        big_endian: bool,
        available: u64,
    ) -> Result<ImageData> {
        let len = (count as u64)
            .checked_mul(t.size() as u64)
            .ok_or_else(|| Error::TooLarge("voxel data size overflows".into()))?;
        if len > available {
            return Err(Error::Parse(format!(
                "truncated voxel data: {len} bytes needed, the file holds at most {available}"
            )));
        }
        macro_rules! typed {
            ($ty:ty, $variant:ident) => {{
                let mut v: Vec<$ty> = zeroed_vec(count)?;
                // SAFETY: a plain numeric slice viewed as its bytes (no padding; every bit
                // pattern is a valid value of these types).
                let bytes = unsafe {
                    std::slice::from_raw_parts_mut(
                        v.as_mut_ptr().cast::<u8>(),
                        count * std::mem::size_of::<$ty>(),
                    )
                };
                r.read_exact(bytes).map_err(|e| {
                    Error::Parse(format!("truncated voxel data ({len} bytes expected): {e}"))
                })?;
                if big_endian != cfg!(target_endian = "big") {
                    for x in v.iter_mut() {
                        *x = <$ty>::byte_swapped(*x);
                    }
                }
                ImageData::$variant(v)
            }};
        }
        Ok(match t {
            ScalarType::U8 => typed!(u8, U8),
            ScalarType::I8 => typed!(i8, I8),
            ScalarType::U16 => typed!(u16, U16),
            ScalarType::I16 => typed!(i16, I16),
            ScalarType::U32 => typed!(u32, U32),
            ScalarType::I32 => typed!(i32, I32),
            ScalarType::F32 => typed!(f32, F32),
            ScalarType::F64 => typed!(f64, F64),
        })
    }

    /// Decodes `bytes` (a whole number of voxels of type `t`), little- or big-endian, through
    /// [`ImageData::read_from`].
    pub fn from_bytes(t: ScalarType, bytes: &[u8], big_endian: bool) -> Result<ImageData> {
        if !bytes.len().is_multiple_of(t.size()) {
            return Err(Error::Parse(format!(
                "{} bytes are not a whole number of {} voxels",
                bytes.len(),
                t.name()
            )));
        }
        ImageData::read_from(
            bytes,
            t,
            bytes.len() / t.size(),
            big_endian,
            bytes.len() as u64,
        )
    }
}

/// What a selection kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SelectionReport {
    /// Voxels inside.
    pub inside: usize,
    /// NaN voxels (never inside).
    pub nan: usize,
}

/// A 3-D scalar image with its geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    dims: [usize; 3],
    data: ImageData,
    geometry: Grid,
}

impl Image {
    /// An image of `dims` voxels (x fastest). Fails on a wrong voxel count, absurd dimensions or
    /// an invalid geometry.
    pub fn new(dims: [usize; 3], data: ImageData, geometry: Grid) -> Result<Image> {
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        if data.len() != n {
            return Err(Error::InvalidArgument(format!(
                "{} voxels for dimensions {dims:?} ({n} needed)",
                data.len()
            )));
        }
        geometry.check()?;
        Ok(Image {
            dims,
            data,
            geometry,
        })
    }

    /// Dimensions `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The voxels.
    pub fn data(&self) -> &ImageData {
        &self.data
    }

    /// The scalar type.
    pub fn scalar_type(&self) -> ScalarType {
        self.data.scalar_type()
    }

    /// Spacing, origin and direction.
    pub fn geometry(&self) -> &Grid {
        &self.geometry
    }

    /// `(min, max)` over the non-NaN voxels (`None` when every voxel is NaN). `O(N)`.
    pub fn value_range(&self) -> Option<(f64, f64)> {
        fn range<T: Voxel>(v: &[T]) -> Option<(f64, f64)> {
            v.iter()
                .map(|x| x.to_f64())
                .filter(|x| !x.is_nan())
                .fold(None, |acc, x| {
                    Some(match acc {
                        None => (x, x),
                        Some((lo, hi)) => (lo.min(x), hi.max(x)),
                    })
                })
        }
        with_voxels!(&self.data, v => range(v))
    }

    /// Number of NaN voxels (0 for integer images).
    pub fn nan_count(&self) -> usize {
        match &self.data {
            ImageData::F32(v) => v.iter().filter(|x| x.is_nan()).count(),
            ImageData::F64(v) => v.iter().filter(|x| x.is_nan()).count(),
            _ => 0,
        }
    }

    /// The distinct values of an integer image with their voxel counts, increasing, or `None`
    /// for float images and for more than `max_labels` distinct values. `O(N log N)` at most.
    pub fn labels(&self, max_labels: usize) -> Option<Vec<(i64, usize)>> {
        fn histogram<T: Voxel>(v: &[T], max: usize) -> Option<Vec<(i64, usize)>> {
            let mut counts = std::collections::BTreeMap::<i64, usize>::new();
            for x in v {
                *counts.entry(x.to_f64() as i64).or_insert(0) += 1;
                if counts.len() > max {
                    return None;
                }
            }
            Some(counts.into_iter().collect())
        }
        if !self.scalar_type().is_integer() {
            return None;
        }
        with_voxels!(&self.data, v => histogram(v, max_labels))
    }

    /// How many voxels `selection` keeps (and how many are NaN), without building a volume.
    /// `O(N)`, parallel.
    pub fn count_selected(&self, selection: &Selection) -> Result<SelectionReport> {
        selection.check()?;
        Ok(with_voxels!(&self.data, v => select(v, selection, None)))
    }

    /// The binary volume of the voxels `selection` keeps, on the image's grid (spacing, origin
    /// and direction as read). When the direction is the identity and the origin is a whole
    /// number of voxels along each axis, the volume's lattice starts at `origin / spacing` on a
    /// grid at the world origin (as `.vol` files place their boxes); otherwise the lattice starts
    /// at 0 and the grid carries the origin. `O(N)`, parallel.
    pub fn to_volume(&self, selection: &Selection) -> Result<(Volume, SelectionReport)> {
        selection.check()?;
        let (grid, origin) = self.lattice();
        let mut mask: Vec<u8> = zeroed_vec(self.data.len())?;
        let report = with_voxels!(&self.data, v => select(v, selection, Some(&mut mask)));
        let volume = Volume::from_binary(self.dims, origin, grid.h_max(), mask)?.with_grid(grid)?;
        Ok((volume, report))
    }

    /// The grid and integer lattice origin of the volume of this image (see
    /// [`to_volume`](Self::to_volume)).
    fn lattice(&self) -> (Grid, [i64; 3]) {
        let g = self.geometry;
        if g.direction == crate::grid::IDENTITY {
            let p = [0, 1, 2].map(|a| g.origin[a] / g.spacing[a]);
            if p.iter()
                .all(|v| (v - v.round()).abs() <= 1e-6 && v.abs() <= 1e12)
            {
                let grid = Grid {
                    origin: [0.0; 3],
                    ..g
                };
                return (grid, p.map(|v| v.round() as i64));
            }
        }
        (g, [0; 3])
    }

    /// An image from a binary volume (`u8`, 1 inside, 0 outside) with its grid: the image's
    /// origin is the world position of the volume's first voxel.
    pub fn from_volume(volume: &Volume) -> Image {
        let grid = *volume.grid();
        let first = crate::digitize::grid_point(&grid, volume.origin());
        Image {
            dims: volume.dims(),
            data: ImageData::U8(volume.data().to_vec()),
            geometry: Grid {
                origin: first,
                ..grid
            },
        }
    }

    /// Reads an image file, its format chosen by extension ([`ImageFormat::of`]; headerless
    /// `.raw` files need [`Image::read_raw`]).
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<(ImageFormat, Image)> {
        let path = path.as_ref();
        let format = ImageFormat::of(path).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "{}: unknown image format (.vol, .longvol, .pgm3d, .nii, .nii.gz, .hdr/.img, .nrrd, .nhdr, .mha, .mhd; \
                 .raw with its layout)",
                path.display()
            ))
        })?;
        Ok((format, Image::read_as(path, format)?))
    }

    /// Reads an image file in the given format, whatever its extension.
    pub fn read_as(path: impl AsRef<std::path::Path>, format: ImageFormat) -> Result<Image> {
        let path = path.as_ref();
        match format {
            ImageFormat::Vol => Image::read_vol(path),
            ImageFormat::Longvol => Image::read_longvol(path),
            ImageFormat::Pgm3d => Image::read_pgm3d(path),
            ImageFormat::Nifti => read_nifti(path, NiftiOptions::default()),
            ImageFormat::Nrrd => read_nrrd(path),
            ImageFormat::MetaImage => read_metaimage(path),
        }
    }

    /// Reads a DGtal `.vol` file keeping its grey values (`u8`), unit spacing, origin from
    /// `Center-X/Y/Z` as [`Volume::read_vol`] places it.
    pub fn read_vol(path: impl AsRef<std::path::Path>) -> Result<Image> {
        let path = path.as_ref();
        let bytes = crate::context::read_file(path)?;
        Image::parse_vol(&bytes).map_err(|e| e.in_file(path.display()))
    }

    /// Parses `.vol` bytes keeping the grey values (see [`Image::read_vol`]).
    pub fn parse_vol(bytes: &[u8]) -> Result<Image> {
        let (dims, origin, data) = crate::volume::parse_vol_voxels(bytes)?;
        Image::new(
            dims,
            ImageData::U8(data),
            Grid {
                origin: origin.map(|o| o as f64),
                ..Grid::default()
            },
        )
    }

    /// A headerless `.raw` file of `nx·ny·nz` voxels of type `t` (x fastest), little- or
    /// big-endian, unit geometry. The file size must match exactly (checked before reading).
    pub fn read_raw(
        path: impl AsRef<std::path::Path>,
        dims: [usize; 3],
        t: ScalarType,
        big_endian: bool,
    ) -> Result<Image> {
        let path = path.as_ref();
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        let need = (n as u64).checked_mul(t.size() as u64);
        let len = std::fs::metadata(path)
            .map_err(|e| Error::io(path.display(), e))?
            .len();
        if need != Some(len) {
            return Err(Error::Parse(format!(
                "{}: {len} bytes, {dims:?} voxels of {} need {}",
                path.display(),
                t.name(),
                need.map_or("more than 2^64".to_string(), |b| b.to_string())
            )));
        }
        let bytes = crate::context::read_file(path)?;
        Image::new(
            dims,
            ImageData::from_bytes(t, &bytes, big_endian)?,
            Grid::default(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grey ramp: voxel `(i, j, k)` holds `i + 10·j + 100·k` in type `t`.
    fn ramp(t: ScalarType) -> Image {
        let dims = [10, 10, 3];
        let values: Vec<f64> = (0..300).map(f64::from).collect();
        let data = match t {
            ScalarType::U8 => ImageData::U8(values.iter().map(|&v| v as u8).collect()),
            ScalarType::I8 => ImageData::I8(values.iter().map(|&v| (v - 128.0) as i8).collect()),
            ScalarType::U16 => ImageData::U16(values.iter().map(|&v| v as u16).collect()),
            ScalarType::I16 => ImageData::I16(values.iter().map(|&v| v as i16).collect()),
            ScalarType::U32 => ImageData::U32(values.iter().map(|&v| v as u32).collect()),
            ScalarType::I32 => ImageData::I32(values.iter().map(|&v| v as i32).collect()),
            ScalarType::F32 => ImageData::F32(values.iter().map(|&v| v as f32).collect()),
            ScalarType::F64 => ImageData::F64(values.clone()),
        };
        Image::new(dims, data, Grid::default()).unwrap()
    }

    #[test]
    fn dgtal_thresholds_count_like_a_direct_count() {
        for t in [
            ScalarType::U16,
            ScalarType::I32,
            ScalarType::F32,
            ScalarType::F64,
        ] {
            let image = ramp(t);
            for (lo, hi) in [
                (0.0, 299.0),
                (-1.0, 0.0),
                (128.0, 255.0),
                (17.0, 17.0),
                (17.5, 18.0),
            ] {
                let direct = (0..300)
                    .filter(|&v| f64::from(v) > lo && f64::from(v) <= hi)
                    .count();
                let s = Selection::dgtal(lo, hi);
                assert_eq!(
                    image.count_selected(&s).unwrap().inside,
                    direct,
                    "{t:?} ]{lo},{hi}]"
                );
                let (volume, report) = image.to_volume(&s).unwrap();
                assert_eq!(volume.inside_count(), direct);
                assert_eq!(report.inside, direct);
            }
        }
    }

    #[test]
    fn nan_is_never_inside_and_is_counted() {
        let mut v = vec![1.0f32; 8];
        v[3] = f32::NAN;
        v[5] = f32::NAN;
        let image = Image::new([2, 2, 2], ImageData::F32(v), Grid::default()).unwrap();
        assert_eq!(image.nan_count(), 2);
        assert_eq!(image.value_range(), Some((1.0, 1.0)));
        let (volume, report) = image.to_volume(&Selection::at_least(-1e30)).unwrap();
        assert_eq!((report.inside, report.nan), (6, 2));
        assert_eq!(volume.inside_count(), 6);
        assert!(image.labels(100).is_none());
    }

    #[test]
    fn labels_are_counted_and_selected() {
        let v: Vec<u16> = (0..27).map(|i| [0, 3, 7][i % 3]).collect();
        let image = Image::new([3, 3, 3], ImageData::U16(v), Grid::default()).unwrap();
        assert_eq!(image.labels(10), Some(vec![(0, 9), (3, 9), (7, 9)]));
        assert_eq!(image.labels(2), None);
        let (one, _) = image.to_volume(&Selection::Labels(vec![7])).unwrap();
        let (both, _) = image.to_volume(&Selection::Labels(vec![3, 7])).unwrap();
        assert_eq!((one.inside_count(), both.inside_count()), (9, 18));
        // The union is the voxels of either label.
        let (three, _) = image.to_volume(&Selection::Labels(vec![3])).unwrap();
        for i in 0..27 {
            let d = |v: &Volume| v.data()[i] != 0;
            assert_eq!(d(&both), d(&one) || d(&three));
        }
    }

    #[test]
    fn every_geometry_is_carried_to_the_volume() {
        let base = ramp(ScalarType::U8);
        let with = |g: Grid| Image::new(base.dims(), base.data().clone(), g).unwrap();
        // Anisotropic, rotated and off-lattice images keep their grid (lattice origin 0, the
        // grid carries the origin) and round-trip through `from_volume`.
        for g in [
            Grid {
                spacing: [0.5, 0.5, 1.25],
                ..Grid::default()
            },
            Grid {
                direction: [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                origin: [1.0, 2.0, 3.0],
                ..Grid::default()
            },
            Grid {
                spacing: [0.5; 3],
                origin: [0.25, 0.0, 0.0],
                ..Grid::default()
            },
        ] {
            let (v, report) = with(g).to_volume(&Selection::NonZero).unwrap();
            assert_eq!((v.grid(), v.origin()), (&g, [0; 3]));
            assert_eq!(report.inside, 299);
            assert_eq!(Image::from_volume(&v).geometry(), &g);
        }
        // On the lattice: h = spacing, lattice origin = origin / spacing.
        let on = with(Grid {
            spacing: [0.5; 3],
            origin: [-1.0, 2.0, 0.5],
            ..Grid::default()
        });
        let (v, _) = on.to_volume(&Selection::NonZero).unwrap();
        assert_eq!((v.h(), v.origin()), (0.5, [-2, 4, 1]));
        assert_eq!(Image::from_volume(&v).geometry().origin, [-1.0, 2.0, 0.5]);
        // Invalid geometries do not make an image.
        let bad = Grid {
            spacing: [1.0, f64::NAN, 1.0],
            ..Grid::default()
        };
        assert!(Image::new(base.dims(), base.data().clone(), bad).is_err());
        let skew = Grid {
            direction: [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            ..Grid::default()
        };
        assert!(Image::new(base.dims(), base.data().clone(), skew).is_err());
    }

    #[test]
    fn vol_files_keep_their_grey_values_and_select_like_volumes() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/bunny-32.vol");
        let image = Image::read_vol(path).unwrap();
        let volume = Volume::read_vol(path).unwrap();
        // Several grey levels; "non-zero" is exactly the volume's inside.
        let labels = image.labels(256).unwrap();
        assert!(labels.len() > 2, "{labels:?}");
        let (selected, report) = image.to_volume(&Selection::NonZero).unwrap();
        assert_eq!(selected, volume);
        assert_eq!(report.inside, 6808);
        let zero = labels.iter().find(|l| l.0 == 0).map_or(0, |l| l.1);
        assert_eq!(zero + report.inside, 35 * 35 * 35);
        // DGtal's default threshold ]128, 255] keeps the voxels above 128 only.
        let above: usize = labels.iter().filter(|l| l.0 > 128).map(|l| l.1).sum();
        assert_eq!(
            image
                .count_selected(&Selection::dgtal(128.0, 255.0))
                .unwrap()
                .inside,
            above
        );
    }

    #[test]
    fn raw_files_in_every_type_and_endianness() {
        let dir = tempfile::tempdir().unwrap();
        for t in ScalarType::ALL {
            let image = ramp(t);
            for big in [false, true] {
                let mut bytes = Vec::new();
                for i in 0..image.data().len() {
                    macro_rules! put {
                        ($v:expr) => {
                            bytes.extend(if big {
                                $v.to_be_bytes().to_vec()
                            } else {
                                $v.to_le_bytes().to_vec()
                            })
                        };
                    }
                    match image.data() {
                        ImageData::U8(v) => put!(v[i]),
                        ImageData::I8(v) => put!(v[i]),
                        ImageData::U16(v) => put!(v[i]),
                        ImageData::I16(v) => put!(v[i]),
                        ImageData::U32(v) => put!(v[i]),
                        ImageData::I32(v) => put!(v[i]),
                        ImageData::F32(v) => put!(v[i]),
                        ImageData::F64(v) => put!(v[i]),
                    }
                }
                let path = dir.path().join(format!("{}-{big}.raw", t.name()));
                std::fs::write(&path, &bytes).unwrap();
                let back = Image::read_raw(&path, image.dims(), t, big).unwrap();
                assert_eq!(back, image, "{t:?} big-endian {big}");
                assert!(Image::read_raw(&path, [10, 10, 4], t, big).is_err());
            }
            assert_eq!(t.name().parse::<ScalarType>().unwrap(), t);
        }
    }
}
