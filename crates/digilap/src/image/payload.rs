//! Voxel payloads shared by the text-header formats (NRRD, MetaImage): raw, gzip, zlib or ASCII
//! bytes decoded into typed voxels, with the size checked against the data present before the
//! buffer grows past it.

use super::{ImageData, ScalarType};
use crate::error::{Error, Result};
use crate::names::Named;
use std::io::Read;

/// Largest text header accepted (bytes).
pub(crate) const MAX_HEADER: usize = 1 << 16;

/// How the voxel bytes are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// Raw bytes.
    Raw,
    /// A gzip stream.
    Gzip,
    /// A zlib stream (MetaImage's `CompressedData`).
    Zlib,
    /// Whitespace-separated decimal numbers.
    Ascii,
}

/// `count` voxels of type `t` from `bytes` in `encoding`.
pub(crate) fn decode(
    bytes: &[u8],
    encoding: Encoding,
    t: ScalarType,
    count: usize,
    big_endian: bool,
) -> Result<ImageData> {
    match encoding {
        Encoding::Raw => ImageData::read_from(bytes, t, count, big_endian, bytes.len() as u64),
        Encoding::Gzip => inflate(
            flate2::read::MultiGzDecoder::new(bytes),
            "gzip",
            bytes.len(),
            t,
            count,
            big_endian,
        ),
        Encoding::Zlib => inflate(
            flate2::read::ZlibDecoder::new(bytes),
            "zlib",
            bytes.len(),
            t,
            count,
            big_endian,
        ),
        Encoding::Ascii => ascii(bytes, t, count),
    }
}

/// `count` voxels from a compressed stream of `compressed` bytes: exactly that many (a
/// stream that holds more is an error too).
fn inflate(
    mut reader: impl Read,
    what: &str,
    compressed: usize,
    t: ScalarType,
    count: usize,
    big_endian: bool,
) -> Result<ImageData> {
    let available = super::nifti::inflated_bound(compressed as u64);
    let data = ImageData::read_from(&mut reader, t, count, big_endian, available)
        .map_err(|e| Error::Parse(format!("{what} data: {e}")))?;
    let mut extra = [0u8; 1];
    if reader
        .read(&mut extra)
        .map_err(|e| Error::Parse(format!("corrupt {what} data: {e}")))?
        > 0
    {
        return Err(Error::Parse(format!(
            "{what} data inflate to more than the {count} voxels expected"
        )));
    }
    Ok(data)
}

/// Whitespace-separated numbers, each in the range of `t` (integers exactly).
fn ascii(bytes: &[u8], t: ScalarType, count: usize) -> Result<ImageData> {
    let text = std::str::from_utf8(bytes)
        .map_err(|_| Error::Parse("ASCII voxel data is not text".into()))?;
    let mut values = Vec::new();
    for word in text.split_ascii_whitespace() {
        if values.len() == count {
            break;
        }
        let v: f64 = word.parse().map_err(|_| {
            Error::Parse(format!("voxel {}: '{word}' is not a number", values.len()))
        })?;
        values.push(v);
    }
    if values.len() < count {
        return Err(Error::Parse(format!(
            "ASCII voxel data has {} values, {count} expected",
            values.len()
        )));
    }
    macro_rules! ints {
        ($ty:ty, $variant:ident) => {{
            let mut out: Vec<$ty> = Vec::with_capacity(count);
            for (i, &v) in values.iter().enumerate() {
                if v.fract() != 0.0 || v < <$ty>::MIN as f64 || v > <$ty>::MAX as f64 {
                    return Err(Error::Parse(format!(
                        "voxel {i}: {v} is not a {} value",
                        t.name()
                    )));
                }
                out.push(v as $ty);
            }
            ImageData::$variant(out)
        }};
    }
    Ok(match t {
        ScalarType::U8 => ints!(u8, U8),
        ScalarType::I8 => ints!(i8, I8),
        ScalarType::U16 => ints!(u16, U16),
        ScalarType::I16 => ints!(i16, I16),
        ScalarType::U32 => ints!(u32, U32),
        ScalarType::I32 => ints!(i32, I32),
        ScalarType::F32 => ImageData::F32(values.iter().map(|&v| v as f32).collect()),
        ScalarType::F64 => ImageData::F64(values),
    })
}

/// Splits a text header from its payload at the first line equal to `end` (`None`: at the
/// first empty line), within [`MAX_HEADER`] bytes. Returns the header lines and the offset of
/// the payload.
pub(crate) fn split_header<'a>(
    bytes: &'a [u8],
    format: &str,
    end: impl Fn(&str) -> bool,
) -> Result<(Vec<&'a str>, usize)> {
    let mut lines = Vec::new();
    let mut pos = 0;
    loop {
        if pos >= bytes.len() {
            // A header without payload (a detached .nhdr / .mhd) ends at the end of the file.
            return Ok((lines, bytes.len()));
        }
        let rest = &bytes[pos..];
        let nl = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        if pos + nl > MAX_HEADER {
            return Err(Error::Parse(format!(
                "{format} header longer than {MAX_HEADER} bytes"
            )));
        }
        let line = std::str::from_utf8(&rest[..nl])
            .map_err(|_| {
                Error::Parse(format!(
                    "{format} header line {} is not text",
                    lines.len() + 1
                ))
            })?
            .trim_end_matches('\r');
        pos += (nl + 1).min(rest.len());
        if end(line) {
            lines.push(line);
            return Ok((lines, pos));
        }
        lines.push(line);
    }
}

/// Numbers separated by spaces, commas or parentheses, e.g. `(0,0.5,0)` or `0.5 0.75 1.25`.
pub(crate) fn numbers(text: &str, field: &str) -> Result<Vec<f64>> {
    text.split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')')
        .filter(|w| !w.is_empty())
        .map(|w| {
            w.parse::<f64>()
                .map_err(|_| Error::Parse(format!("{field}: '{w}' is not a number")))
        })
        .collect()
}

/// Exactly `n` positive integers (dimensions).
pub(crate) fn sizes(text: &str, field: &str, n: usize) -> Result<Vec<usize>> {
    let v: Vec<usize> = text
        .split_whitespace()
        .map(|w| {
            w.parse::<usize>()
                .ok()
                .filter(|&d| d >= 1)
                .ok_or_else(|| Error::Parse(format!("{field}: '{w}' is not a size ≥ 1")))
        })
        .collect::<Result<_>>()?;
    if v.len() != n {
        return Err(Error::Parse(format!(
            "{field}: {} values, {n} expected",
            v.len()
        )));
    }
    Ok(v)
}
