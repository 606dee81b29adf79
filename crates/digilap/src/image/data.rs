//! Voxel values in their own type (`ScalarType`, `ImageData`) and the selection of the inside
//! voxels from them.

use super::*;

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
pub(super) trait Voxel: Copy + Send + Sync {
    fn to_f64(self) -> f64;
}

/// `count` zero values of a plain numeric type, from the allocator's zeroed pages (no memset:
/// large blocks come zero-filled from the kernel), or `OutOfMemory` instead of an abort.
pub(super) fn zeroed_vec<T: Copy>(count: usize) -> Result<Vec<T>> {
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
pub(super) const SELECT_CHUNK: usize = 1 << 16;

/// Counts (and, with `mask`, marks 1/0) the voxels `s` keeps. The rule is matched once, outside
/// the loop: a threshold is two comparisons per voxel (NaN fails both), labels a lookup.
pub(super) fn select<T: Voxel>(v: &[T], s: &Selection, mask: Option<&mut [u8]>) -> SelectionReport {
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
    pub(super) fn run<T: Voxel>(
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
pub(super) trait SwapBytes: Sized {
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
