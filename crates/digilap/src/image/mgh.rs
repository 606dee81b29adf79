//! FreeSurfer MGH images (`.mgh`) and their gzipped form (`.mgz`, e.g. `aseg.mgz`).
//!
//! Layout (big-endian): a 284-byte header — `version` (1), `width`, `height`, `depth`,
//! `nframes`, `type` (0 `u8`, 1 `i32`, 3 `f32`, 4 `i16`), `dof` (all `i32`), `goodRASflag`
//! (`i16`), then, when that flag is > 0, the voxel sizes (3 × `f32`, mm), the direction cosines
//! of the three index axes in RAS (`x_r x_a x_s`, `y_…`, `z_…`: 9 × `f32`) and the RAS position
//! of the volume's centre (`c_r c_a c_s`) — followed by the voxels (x fastest) and optional tags,
//! which are ignored. Without a valid RAS flag FreeSurfer's defaults hold: 1 mm voxels, coronal
//! directions (LIA: x → −R, y → −S, z → +A) and the centre at 0.
//!
//! The world frame is FreeSurfer's scanner RAS (as NIfTI's sform): voxel `(i, j, k)` sits at
//! `M·(i, j, k) + P₀` with `M = Mdc·diag(sizes)` and `P₀ = c_ras − M·(width, height, depth)/2`
//! (halves not rounded), the vox2ras matrix FreeSurfer and nibabel compute.

use super::nifti::read_up_to;
use super::{Grid, Image, ImageData, ScalarType};
use crate::error::{Error, Result};
use crate::volume::checked_voxel_count;
use flate2::read::MultiGzDecoder;
use std::io::Read;
use std::path::Path;

/// Bytes before the voxels.
const HEADER_BYTES: usize = 284;

/// Reads a `.mgh` or `.mgz` file (gzip recognised by its magic bytes, whatever the name).
/// Multi-frame images are refused (3-D scalar images only). `O(N)` in the voxel count.
pub fn read_mgh(path: impl AsRef<Path>) -> Result<Image> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| Error::io(&name, e))?;
    let size = file.metadata().map_or(0, |m| m.len());
    let mut reader = std::io::BufReader::new(crate::context::CancellableRead(file));
    let mut magic = [0u8; 2];
    let got = read_up_to(&mut reader, &mut magic).map_err(|e| Error::io(&name, e))?;
    let stream = (&magic[..got]).chain(reader);
    let (stream, capacity): (Box<dyn Read>, u64) = if got == 2 && magic == [0x1f, 0x8b] {
        let bound = super::nifti::inflated_bound(size);
        (Box::new(MultiGzDecoder::new(stream)), bound)
    } else {
        (Box::new(stream), size)
    };
    parse(stream, capacity).map_err(|e| e.in_file(&name))
}

/// Parses in-memory `.mgh` bytes (not gzipped): for fuzzing and tests.
pub fn parse_mgh(bytes: &[u8]) -> Result<Image> {
    parse(bytes, bytes.len() as u64)
}

/// The header fields the voxels need.
struct Header {
    dims: [usize; 3],
    scalar: ScalarType,
    geometry: Grid,
}

fn parse(mut stream: impl Read, capacity: u64) -> Result<Image> {
    let mut head = [0u8; HEADER_BYTES];
    let got = read_up_to(&mut stream, &mut head).map_err(|e| Error::io("MGH header", e))?;
    if got < HEADER_BYTES {
        return Err(Error::Parse(format!(
            "an MGH header has {HEADER_BYTES} bytes, the file has {got}"
        )));
    }
    let header = parse_header(&head)?;
    let count = checked_voxel_count(header.dims.map(|d| d as u64))?;
    let available = capacity.saturating_sub(HEADER_BYTES as u64);
    let data = ImageData::read_from(stream, header.scalar, count, true, available)?;
    Image::new(header.dims, data, header.geometry)
}

fn parse_header(h: &[u8; HEADER_BYTES]) -> Result<Header> {
    let int = |at: usize| i32::from_be_bytes([h[at], h[at + 1], h[at + 2], h[at + 3]]);
    let float = |at: usize| f32::from_be_bytes([h[at], h[at + 1], h[at + 2], h[at + 3]]) as f64;
    let version = int(0);
    if version != 1 {
        return Err(Error::Parse(format!(
            "MGH version {version} (1 expected): not an MGH file"
        )));
    }
    let mut dims = [0usize; 3];
    for (axis, name) in ["width", "height", "depth"].iter().enumerate() {
        let d = int(4 + 4 * axis);
        if d < 1 {
            return Err(Error::Parse(format!("{name} {d} must be ≥ 1")));
        }
        dims[axis] = d as usize;
    }
    let frames = int(16);
    if frames != 1 {
        return Err(Error::Parse(format!(
            "{frames} frames: only single-frame (3-D scalar) images are supported"
        )));
    }
    let scalar = match int(20) {
        0 => ScalarType::U8,
        1 => ScalarType::I32,
        3 => ScalarType::F32,
        4 => ScalarType::I16,
        t => {
            return Err(Error::Parse(format!(
                "voxel type {t} is not supported (0 uchar, 1 int, 3 float, 4 short)"
            )))
        }
    };
    let good_ras = i16::from_be_bytes([h[28], h[29]]) > 0;
    let (sizes, mdc, centre) = if good_ras {
        let sizes = [0, 1, 2].map(|a| float(30 + 4 * a));
        // Column `axis` of Mdc: index axis `axis`'s direction in RAS.
        let mdc = [0, 1, 2].map(|axis| [0, 1, 2].map(|r| float(42 + 12 * axis + 4 * r)));
        let centre = [0, 1, 2].map(|r| float(78 + 4 * r));
        (sizes, mdc, centre)
    } else {
        (
            [1.0; 3],
            [[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
            [0.0; 3],
        )
    };
    let mut geometry = Grid {
        spacing: sizes,
        ..Grid::default()
    };
    for (axis, column) in mdc.iter().enumerate() {
        for r in 0..3 {
            geometry.direction[r][axis] = column[r];
        }
    }
    // P0 = c_ras − Mdc·diag(sizes)·dims/2.
    for r in 0..3 {
        geometry.origin[r] = centre[r]
            - (0..3)
                .map(|a| mdc[a][r] * sizes[a] * dims[a] as f64 / 2.0)
                .sum::<f64>();
    }
    geometry.check().map_err(|e| {
        Error::Parse(format!(
            "the MGH geometry is not voxel sizes with a rotation: {e}"
        ))
    })?;
    Ok(Header {
        dims,
        scalar,
        geometry,
    })
}

/// The `.mgh` bytes of `image` (not gzipped; gzip them for `.mgz`): its geometry as RAS,
/// `u8`, `i16`, `i32` and `f32` voxels kept, other types refused (MGH has no others).
pub fn mgh_bytes(image: &Image) -> Result<Vec<u8>> {
    let code: i32 = match image.scalar_type() {
        ScalarType::U8 => 0,
        ScalarType::I32 => 1,
        ScalarType::F32 => 3,
        ScalarType::I16 => 4,
        other => {
            return Err(Error::InvalidArgument(format!(
                "MGH stores uchar, short, int and float voxels, not {}",
                crate::names::Named::name(other)
            )))
        }
    };
    let dims = image.dims();
    let g = image.geometry();
    let mut out = Vec::with_capacity(HEADER_BYTES + image.data().len() * 4);
    let int = |out: &mut Vec<u8>, v: i64| -> Result<()> {
        let v = i32::try_from(v)
            .map_err(|_| Error::TooLarge(format!("{v} does not fit MGH's 32-bit header")))?;
        out.extend_from_slice(&v.to_be_bytes());
        Ok(())
    };
    int(&mut out, 1)?;
    for d in dims {
        int(&mut out, d as i64)?;
    }
    int(&mut out, 1)?; // frames
    int(&mut out, code as i64)?;
    int(&mut out, 0)?; // dof
    out.extend_from_slice(&1i16.to_be_bytes());
    let float = |out: &mut Vec<u8>, v: f64| out.extend_from_slice(&(v as f32).to_be_bytes());
    for s in g.spacing {
        float(&mut out, s);
    }
    for axis in 0..3 {
        for r in 0..3 {
            float(&mut out, g.direction[r][axis]);
        }
    }
    for r in 0..3 {
        let centre = g.origin[r]
            + (0..3)
                .map(|a| g.direction[r][a] * g.spacing[a] * dims[a] as f64 / 2.0)
                .sum::<f64>();
        float(&mut out, centre);
    }
    out.resize(HEADER_BYTES, 0);
    let data = image.data();
    for i in 0..data.len() {
        let v = data.value(i);
        match code {
            0 => out.push(v as u8),
            1 => out.extend_from_slice(&(v as i32).to_be_bytes()),
            3 => out.extend_from_slice(&(v as f32).to_be_bytes()),
            _ => out.extend_from_slice(&(v as i16).to_be_bytes()),
        }
    }
    Ok(out)
}
