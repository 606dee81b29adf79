//! NIfTI-1 and NIfTI-2 images (`.nii`, `.nii.gz`, `.hdr`/`.img` pairs, gzipped or not).
//!
//! Written here rather than through the `nifti` crate: that crate reads NIfTI-1 only, allocates
//! the voxel buffer from the header's dimensions before checking them against the data present
//! (an absurd header must be an error, not an out-of-memory kill), and brings ten dependencies
//! (a second nalgebra among them) for what is a fixed-layout header.
//!
//! Geometry as the standard says: the sform when `sform_code > 0`, else the qform when
//! `qform_code > 0` (quaternion, `qfac = pixdim[0]`), else `diag(pixdim)` at 0. The 3×4 affine
//! `A` is split into spacing `s_j = |A[:, j]|`, direction `D[:, j] = A[:, j]/s_j` (must be
//! orthonormal: sheared affines are refused) and origin `A[:, 3]`, in NIfTI's RAS world frame.
//! `scl_slope`/`scl_inter` are applied (to an `f32` image, `f64` for 32-bit integers and
//! doubles) only when asked.

use super::{Grid, Image, ImageData, ScalarType};
use crate::error::{Error, Result};
use crate::volume::checked_voxel_count;
use flate2::read::MultiGzDecoder;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Options of [`read_nifti`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NiftiOptions {
    /// Apply `value·scl_slope + scl_inter` (when the slope is non-zero and not the identity),
    /// giving a float image.
    pub apply_scaling: bool,
}

/// The parsed header fields digilap uses.
#[derive(Clone, Debug, PartialEq)]
struct Header {
    big_endian: bool,
    version: u8,
    dims: [usize; 3],
    scalar: ScalarType,
    vox_offset: u64,
    scl_slope: f64,
    scl_inter: f64,
    geometry: Grid,
    /// A header of a `.hdr`/`.img` pair (magic `ni1`/`ni2`).
    pair: bool,
}

fn is_gz(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// Whether the file starts with gzip's magic bytes (whatever its name).
fn starts_gzipped(path: &Path) -> bool {
    let mut magic = [0u8; 2];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok_and(|()| magic == [0x1f, 0x8b])
}

/// Reads a NIfTI file: `.nii`, `.nii.gz`, or either file of a `.hdr`/`.img` pair.
pub fn read_nifti(path: impl AsRef<Path>, options: NiftiOptions) -> Result<Image> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let lower = name.to_ascii_lowercase();
    let stem = lower.trim_end_matches(".gz");
    let (header_path, data_path) = if stem.ends_with(".hdr") || stem.ends_with(".img") {
        let base = &name[..stem.len() - 4];
        let gz = if is_gz(path) { ".gz" } else { "" };
        (
            PathBuf::from(format!("{base}.hdr{gz}")),
            Some(PathBuf::from(format!("{base}.img{gz}"))),
        )
    } else {
        (path.to_path_buf(), None)
    };
    let open = |p: &Path| -> Result<Box<dyn Read>> {
        let f = std::fs::File::open(p).map_err(|e| Error::io(p.display(), e))?;
        let f = std::io::BufReader::new(crate::context::CancellableRead(f));
        Ok(if is_gz(p) || starts_gzipped(p) {
            Box::new(MultiGzDecoder::new(f))
        } else {
            Box::new(f)
        })
    };
    let context = |e: Error| e.in_file(&name);
    let mut reader = open(&header_path)?;
    let mut head = vec![0u8; 540];
    let got = read_up_to(&mut reader, &mut head).map_err(|e| Error::io(&name, e))?;
    let header = parse_header(&head[..got]).map_err(context)?;
    let size = checked_voxel_count(header.dims.map(|d| d as u64)).map_err(context)?;
    let data = match (&data_path, header.pair) {
        (Some(p), _) => {
            let cap = capacity(p);
            let mut r = open(p)?;
            skip(&mut r, header.vox_offset).map_err(|e| Error::io(p.display(), e))?;
            ImageData::read_from(r, header.scalar, size, header.big_endian, cap).map_err(context)?
        }
        (None, true) => {
            return Err(context(Error::Parse(
                "this header belongs to a .hdr/.img pair; open the .hdr or .img file".into(),
            )))
        }
        (None, false) => {
            // The voxels follow the header at vox_offset in the same stream.
            let header_len = if header.version == 2 { 540 } else { 348 };
            if header.vox_offset < header_len as u64 {
                return Err(context(Error::Parse(format!(
                    "vox_offset {} is inside the {header_len}-byte header",
                    header.vox_offset
                ))));
            }
            let already = &head[..got];
            let mut stream = already.chain(reader);
            skip(&mut stream, header.vox_offset).map_err(|e| Error::io(&name, e))?;
            let cap = capacity(&header_path).saturating_sub(header.vox_offset);
            ImageData::read_from(stream, header.scalar, size, header.big_endian, cap)
                .map_err(context)?
        }
    };
    let values = if options.apply_scaling {
        header.scaled(data)
    } else {
        data
    };
    Image::new(header.dims, values, header.geometry).map_err(context)
}

/// What the file at `p` can hold once decompressed (its size, or the deflate bound when gzipped).
fn capacity(p: &Path) -> u64 {
    let size = std::fs::metadata(p).map_or(0, |m| m.len());
    if is_gz(p) || starts_gzipped(p) {
        inflated_bound(size)
    } else {
        size
    }
}

impl Header {
    /// The voxels with `scl_slope`/`scl_inter` applied, unless the scaling is the identity
    /// (slope 0 means "none" in NIfTI).
    fn scaled(&self, values: ImageData) -> ImageData {
        let (slope, inter) = (self.scl_slope, self.scl_inter);
        if slope == 0.0 || (slope == 1.0 && inter == 0.0) {
            values
        } else {
            scale(&values, slope, inter)
        }
    }
}

/// `v·slope + inter` as `f32` (from 8/16-bit integers and `f32`) or `f64`.
fn scale(values: &ImageData, slope: f64, inter: f64) -> ImageData {
    let n = values.len();
    match values.scalar_type() {
        ScalarType::U32 | ScalarType::I32 | ScalarType::F64 => {
            ImageData::F64((0..n).map(|i| values.value(i) * slope + inter).collect())
        }
        _ => ImageData::F32(
            (0..n)
                .map(|i| (values.value(i) * slope + inter) as f32)
                .collect(),
        ),
    }
}

/// Reads until `buf` is full or the stream ends; the count read.
pub(super) fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// Deflate expands at most ~1032:1: what a compressed stream of `n` bytes can hold.
pub(crate) fn inflated_bound(n: u64) -> u64 {
    n.saturating_mul(1032).saturating_add(1024)
}

fn skip(r: &mut dyn Read, count: u64) -> std::io::Result<()> {
    let skipped = std::io::copy(&mut r.take(count), &mut std::io::sink())?;
    if skipped < count {
        return Err(std::io::Error::new(
            std::io::ErrorKind::UnexpectedEof,
            format!("the file ends before vox_offset {count}"),
        ));
    }
    Ok(())
}

fn parse_header(h: &[u8]) -> Result<Header> {
    if h.len() < 348 {
        return Err(Error::Parse(format!(
            "a NIfTI header has 348 or 540 bytes, the file has {}",
            h.len()
        )));
    }
    let size_le = i32::from_le_bytes([h[0], h[1], h[2], h[3]]);
    let size_be = i32::from_be_bytes([h[0], h[1], h[2], h[3]]);
    let (version, big_endian) = match (size_le, size_be) {
        (348, _) => (1, false),
        (_, 348) => (1, true),
        (540, _) => (2, false),
        (_, 540) => (2, true),
        _ => {
            return Err(Error::Parse(format!(
                "sizeof_hdr is {size_le}: not a NIfTI-1 (348) or NIfTI-2 (540) header"
            )))
        }
    };
    if version == 2 && h.len() < 540 {
        return Err(Error::Parse("truncated NIfTI-2 header".into()));
    }
    let i16_at = |o: usize| {
        let b = [h[o], h[o + 1]];
        if big_endian {
            i16::from_be_bytes(b)
        } else {
            i16::from_le_bytes(b)
        }
    };
    let i32_at = |o: usize| {
        let b = [h[o], h[o + 1], h[o + 2], h[o + 3]];
        if big_endian {
            i32::from_be_bytes(b)
        } else {
            i32::from_le_bytes(b)
        }
    };
    let f32_at = |o: usize| f32::from_bits(i32_at(o) as u32) as f64;
    let i64_at = |o: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&h[o..o + 8]);
        if big_endian {
            i64::from_be_bytes(b)
        } else {
            i64::from_le_bytes(b)
        }
    };
    let f64_at = |o: usize| f64::from_bits(i64_at(o) as u64);
    // Field offsets of the two layouts.
    struct L {
        magic: usize,
        datatype: usize,
        dim: usize,
        pixdim: usize,
        vox_offset: usize,
        slope: usize,
        inter: usize,
        qform: usize,
        sform: usize,
        quatern: usize,
        srow: usize,
    }
    let l = if version == 1 {
        L {
            magic: 344,
            datatype: 70,
            dim: 40,
            pixdim: 76,
            vox_offset: 108,
            slope: 112,
            inter: 116,
            qform: 252,
            sform: 254,
            quatern: 256,
            srow: 280,
        }
    } else {
        L {
            magic: 4,
            datatype: 12,
            dim: 16,
            pixdim: 104,
            vox_offset: 168,
            slope: 176,
            inter: 184,
            qform: 344,
            sform: 348,
            quatern: 352,
            srow: 400,
        }
    };
    let magic = &h[l.magic..l.magic + 3];
    let pair = match (version, magic) {
        (1, b"n+1") | (2, b"n+2") => false,
        (1, b"ni1") | (2, b"ni2") => true,
        _ => {
            return Err(Error::Parse(format!(
                "magic {:?} is not a NIfTI-{version} magic",
                String::from_utf8_lossy(magic)
            )))
        }
    };
    let (int, real) = (version == 1, version == 1);
    let dim = |k: usize| -> i64 {
        if int {
            i64::from(i16_at(l.dim + 2 * k))
        } else {
            i64_at(l.dim + 8 * k)
        }
    };
    let pixdim = |k: usize| -> f64 {
        if real {
            f32_at(l.pixdim + 4 * k)
        } else {
            f64_at(l.pixdim + 8 * k)
        }
    };
    let ndim = dim(0);
    if !(1..=7).contains(&ndim) {
        return Err(Error::Parse(format!("dim[0] = {ndim} must be within 1..7")));
    }
    let mut dims = [1usize; 3];
    for k in 1..=ndim as usize {
        let d = dim(k);
        if d < 1 {
            return Err(Error::Parse(format!("dim[{k}] = {d} must be ≥ 1")));
        }
        if k <= 3 {
            dims[k - 1] =
                usize::try_from(d).map_err(|_| Error::TooLarge(format!("dim[{k}] = {d}")))?;
        } else if d != 1 {
            return Err(Error::Parse(format!(
                "dim[{k}] = {d}: only 3-D scalar images are supported (no time series or \
                 vector images)"
            )));
        }
    }
    let code = i16_at(l.datatype);
    let scalar = match code {
        2 => ScalarType::U8,
        4 => ScalarType::I16,
        8 => ScalarType::I32,
        16 => ScalarType::F32,
        64 => ScalarType::F64,
        256 => ScalarType::I8,
        512 => ScalarType::U16,
        768 => ScalarType::U32,
        other => {
            return Err(Error::Parse(format!(
                "datatype {other} is not supported (u8, i8, u16, i16, u32, i32, f32, f64)"
            )))
        }
    };
    let vox_offset = if version == 1 {
        let v = f32_at(l.vox_offset);
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::Parse(format!("vox_offset {v}")));
        }
        v as u64
    } else {
        u64::try_from(i64_at(l.vox_offset))
            .map_err(|_| Error::Parse("negative vox_offset".into()))?
    };
    let get = |o: usize| if version == 1 { f32_at(o) } else { f64_at(o) };
    let step = if version == 1 { 4 } else { 8 };
    let (slope, inter) = (get(l.slope), get(l.inter));
    let (qform, sform) = if version == 1 {
        (i32::from(i16_at(l.qform)), i32::from(i16_at(l.sform)))
    } else {
        (i32_at(l.qform), i32_at(l.sform))
    };
    let spacing = [pixdim(1), pixdim(2), pixdim(3)];
    let affine: [[f64; 4]; 3] = if sform > 0 {
        [0, 1, 2].map(|r| [0, 1, 2, 3].map(|c| get(l.srow + (4 * r + c) * step)))
    } else if qform > 0 {
        let (mut b, mut c, mut d) = (
            get(l.quatern),
            get(l.quatern + step),
            get(l.quatern + 2 * step),
        );
        // As nifti1_io: a = √(1 − b² − c² − d²); when that is not positive (a 180° rotation, or
        // b, c, d too large), (b, c, d) is normalised and a = 0, so R is always a rotation.
        let q2 = b * b + c * c + d * d;
        if !q2.is_finite() {
            return Err(Error::Parse(format!("qform quaternion ({b}, {c}, {d})")));
        }
        let a = if 1.0 - q2 < 1e-7 {
            let norm = q2.sqrt();
            if norm > 0.0 {
                (b, c, d) = (b / norm, c / norm, d / norm);
            }
            0.0
        } else {
            (1.0 - q2).sqrt()
        };
        let r = [
            [
                a * a + b * b - c * c - d * d,
                2.0 * (b * c - a * d),
                2.0 * (b * d + a * c),
            ],
            [
                2.0 * (b * c + a * d),
                a * a + c * c - b * b - d * d,
                2.0 * (c * d - a * b),
            ],
            [
                2.0 * (b * d - a * c),
                2.0 * (c * d + a * b),
                a * a + d * d - c * c - b * b,
            ],
        ];
        let qfac = if pixdim(0) < 0.0 { -1.0 } else { 1.0 };
        let s = [spacing[0], spacing[1], qfac * spacing[2]];
        let offset = [0, 1, 2].map(|k| get(l.quatern + (3 + k) * step));
        [0, 1, 2].map(|row| {
            [
                r[row][0] * s[0],
                r[row][1] * s[1],
                r[row][2] * s[2],
                offset[row],
            ]
        })
    } else {
        [0, 1, 2].map(|row| {
            let mut v = [0.0; 4];
            v[row] = spacing[row];
            v
        })
    };
    let geometry = geometry_of(&affine)?;
    Ok(Header {
        big_endian,
        version,
        dims,
        scalar,
        vox_offset,
        scl_slope: slope,
        scl_inter: inter,
        geometry,
        pair,
    })
}

/// Spacing, direction and origin of a 3×4 affine (columns: index axes, then the origin).
pub(crate) fn geometry_of(a: &[[f64; 4]; 3]) -> Result<Grid> {
    let mut g = Grid::default();
    for c in 0..3 {
        let s = (0..3).map(|r| a[r][c] * a[r][c]).sum::<f64>().sqrt();
        if !(s.is_finite() && s > 0.0) {
            return Err(Error::Parse(format!(
                "affine column {c} has length {s}: voxel spacing must be > 0"
            )));
        }
        g.spacing[c] = s;
        for r in 0..3 {
            g.direction[r][c] = a[r][c] / s;
        }
    }
    g.origin = [a[0][3], a[1][3], a[2][3]];
    g.check().map_err(|e| {
        Error::Parse(format!(
            "the orientation is not a rotation with spacing (sheared affines are not supported): {e}"
        ))
    })?;
    Ok(g)
}

/// The NIfTI-1 bytes (`.nii`, little-endian, sform and qform code 0/1: the sform holds the
/// geometry) of `image`.
pub fn nifti_bytes(image: &Image) -> Result<Vec<u8>> {
    let d = image.dims();
    if d.iter().any(|&v| v > i16::MAX as usize) {
        return Err(Error::TooLarge(format!(
            "dimensions {d:?} exceed NIfTI-1's 32767 per axis"
        )));
    }
    let g = image.geometry();
    // The sform in float32 must still be a valid geometry (finite, positive spacing,
    // orthonormal direction), or the file would not read back.
    let affine: [[f64; 4]; 3] = [0, 1, 2].map(|r| {
        let mut row = [0.0; 4];
        for c in 0..3 {
            row[c] = f64::from((g.direction[r][c] * g.spacing[c]) as f32);
        }
        row[3] = f64::from(g.origin[r] as f32);
        row
    });
    if affine.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::TooLarge(
            "the geometry does not fit NIfTI-1's float32 header".into(),
        ));
    }
    geometry_of(&affine).map_err(|e| {
        Error::InvalidArgument(format!(
            "the geometry does not survive NIfTI-1's float32 header: {e}"
        ))
    })?;
    let t = image.scalar_type();
    let mut h = vec![0u8; 352];
    let put_i16 = |h: &mut Vec<u8>, o: usize, v: i16| h[o..o + 2].copy_from_slice(&v.to_le_bytes());
    let put_f32 =
        |h: &mut Vec<u8>, o: usize, v: f64| h[o..o + 4].copy_from_slice(&(v as f32).to_le_bytes());
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    put_i16(&mut h, 40, 3);
    for (k, &v) in d.iter().enumerate() {
        put_i16(&mut h, 42 + 2 * k, v as i16);
    }
    for k in 4..8 {
        put_i16(&mut h, 40 + 2 * k, 1);
    }
    let code: i16 = match t {
        ScalarType::U8 => 2,
        ScalarType::I16 => 4,
        ScalarType::I32 => 8,
        ScalarType::F32 => 16,
        ScalarType::F64 => 64,
        ScalarType::I8 => 256,
        ScalarType::U16 => 512,
        ScalarType::U32 => 768,
    };
    put_i16(&mut h, 70, code);
    put_i16(&mut h, 72, (8 * t.size()) as i16);
    put_f32(&mut h, 76, 1.0);
    for k in 0..3 {
        put_f32(&mut h, 80 + 4 * k, g.spacing[k]);
    }
    put_f32(&mut h, 108, 352.0);
    put_f32(&mut h, 112, 1.0);
    h[123] = 2; // xyzt_units: millimetres
    put_i16(&mut h, 254, 1); // sform_code: scanner
    for r in 0..3 {
        for c in 0..3 {
            put_f32(
                &mut h,
                280 + 16 * r + 4 * c,
                g.direction[r][c] * g.spacing[c],
            );
        }
        put_f32(&mut h, 280 + 16 * r + 12, g.origin[r]);
    }
    h[344..348].copy_from_slice(b"n+1\0");
    let mut out = h;
    out.reserve(image.data().len() * t.size());
    macro_rules! push {
        ($v:expr) => {
            for x in $v {
                out.extend_from_slice(&x.to_le_bytes());
            }
        };
    }
    match image.data() {
        ImageData::U8(v) => out.extend_from_slice(v),
        ImageData::I8(v) => push!(v),
        ImageData::U16(v) => push!(v),
        ImageData::I16(v) => push!(v),
        ImageData::U32(v) => push!(v),
        ImageData::I32(v) => push!(v),
        ImageData::F32(v) => push!(v),
        ImageData::F64(v) => push!(v),
    }
    Ok(out)
}

/// Writes `image` as NIfTI-1 (`.nii`, or gzipped when the path ends in `.gz`). The geometry is
/// stored in 32-bit floats (NIfTI-1's precision).
pub fn write_nifti(image: &Image, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let bytes = nifti_bytes(image)?;
    let bytes = if is_gz(path) {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(&bytes)
            .map_err(|e| Error::io("gzip encoding", e))?;
        enc.finish().map_err(|e| Error::io("gzip encoding", e))?
    } else {
        bytes
    };
    std::fs::write(path, bytes).map_err(|e| Error::io(path.display(), e))
}

/// Parses in-memory NIfTI bytes (`.nii`, not gzipped): for fuzzing and tests.
pub fn parse_nifti(bytes: &[u8], options: NiftiOptions) -> Result<Image> {
    let header = parse_header(bytes)?;
    if header.pair {
        return Err(Error::Parse(
            "a .hdr/.img pair header without its data".into(),
        ));
    }
    let size = checked_voxel_count(header.dims.map(|d| d as u64))?;
    let len = (size as u64)
        .checked_mul(header.scalar.size() as u64)
        .ok_or_else(|| Error::TooLarge("voxel data size overflows".into()))?;
    let start = header.vox_offset;
    let header_len = if header.version == 2 { 540 } else { 348 };
    if start < header_len {
        return Err(Error::Parse(format!(
            "vox_offset {start} is inside the {header_len}-byte header"
        )));
    }
    let end = start.checked_add(len).filter(|&e| e <= bytes.len() as u64);
    let Some(end) = end else {
        return Err(Error::Parse(format!(
            "truncated voxel data: {} bytes after vox_offset {start}, {len} needed",
            (bytes.len() as u64).saturating_sub(start)
        )));
    };
    let data = ImageData::from_bytes(
        header.scalar,
        &bytes[start as usize..end as usize],
        header.big_endian,
    )?;
    let values = if options.apply_scaling {
        header.scaled(data)
    } else {
        data
    };
    Image::new(header.dims, values, header.geometry)
}

#[cfg(test)]
mod tests;
