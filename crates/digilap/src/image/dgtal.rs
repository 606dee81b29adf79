//! DGtal's grey-level formats beyond `.vol`: `.longvol` (64-bit words) and `.pgm3d` (3-D PGM).
//!
//! **`.longvol`** has the `.vol` header (`Key: value` lines ended by `.`; `X`, `Y`, `Z`, `Version`
//! 2 = raw or 3 = zlib; `Center-X/Y/Z` place the box as in `.vol`), then one little-endian 64-bit
//! word per voxel, x fastest. DGtal's `LongvolWriter` writes `Lvoxel-Size: 4` but 8-byte words,
//! and its reader reads 8-byte words whatever the field says: digilap follows the reader (the
//! field must be 4 or 8 when present and is otherwise ignored). Voxels are stored as `u32`; a
//! word above `2³² − 1` is refused with its position (digilap's image types stop at 32-bit
//! integers, which every value converts to `f64` exactly).
//!
//! **`.pgm3d`** is PGM with a third dimension: a magic (`P2-3D` or `P2`: ASCII; `P5-3D`, `P3D` or
//! `P5`: binary), then width, height, depth and maxval as decimal tokens (`#` comments allowed
//! between them), one whitespace byte, then the voxels, x fastest then y then z. `maxval ≤ 255`
//! gives `u8` voxels (one byte each when binary), `256 ≤ maxval ≤ 65535` gives `u16` (two bytes,
//! most significant first, as Netpbm's PGM). ASCII values must not exceed maxval. The format has
//! no geometry: unit spacing, origin 0. Bytes after the last voxel are ignored (as DGtal's and
//! Netpbm's readers do).

use super::KeyValueHeader;
use super::{Grid, Image, ImageData, ScalarType};
use crate::context::try_with_capacity;
use crate::error::{Error, Result};
use crate::volume::{checked_voxel_count, VolVersion};
use flate2::read::ZlibDecoder;
use std::io::Read;
use std::path::Path;

/// Bytes per `.longvol` voxel word.
const LONGVOL_WORD: usize = 8;

/// Deflate's largest compression ratio (a bound on what `n` compressed bytes inflate to).
const DEFLATE_MAX_RATIO: u64 = 1032;

impl Image {
    /// Reads a DGtal `.longvol` file (see the module documentation): `u32` voxels, unit spacing,
    /// origin from `Center-X/Y/Z`.
    pub fn read_longvol(path: impl AsRef<Path>) -> Result<Image> {
        let path = path.as_ref();
        let bytes = crate::context::read_file(path)?;
        Image::parse_longvol(&bytes).map_err(|e| e.in_file(path.display()))
    }

    /// Parses `.longvol` bytes. Sizes are checked against the limits and against the data present
    /// before the voxel buffer is allocated; zlib data is inflated in chunks, converted as it
    /// comes.
    pub fn parse_longvol(bytes: &[u8]) -> Result<Image> {
        let (header, start) = KeyValueHeader::parse(bytes, ".longvol")?;
        let dims = header.dims()?;
        let n = checked_voxel_count(dims)?;
        if let Some(size) = header.int("Lvoxel-Size")? {
            if size != 4 && size != 8 {
                return Err(Error::Parse(format!(
                    ".longvol header: Lvoxel-Size {size} is not supported (4 or 8; the words are \
                     8 bytes either way, as DGtal writes and reads them)"
                )));
            }
        }
        let version = header.version()?;
        let origin = header.origin(dims)?;
        let dims = dims.map(|d| d as usize);
        let need = (n as u64)
            .checked_mul(LONGVOL_WORD as u64)
            .ok_or_else(|| Error::TooLarge("voxel data size overflows".into()))?;
        let payload = &bytes[start..];
        let push_words = |chunk: &[u8], values: &mut Vec<u32>| -> Result<()> {
            for word in chunk.chunks_exact(LONGVOL_WORD) {
                let w = u64::from_le_bytes(word.try_into().expect("8-byte chunk"));
                let v = u32::try_from(w).map_err(|_| {
                    let i = values.len();
                    Error::Parse(format!(
                        "voxel ({}, {}, {}) holds {w}, beyond the 32-bit range digilap stores",
                        i % dims[0],
                        i / dims[0] % dims[1],
                        i / (dims[0] * dims[1])
                    ))
                })?;
                values.push(v);
            }
            Ok(())
        };
        // What the file can hold is checked before the buffer is reserved.
        let holds = match version {
            VolVersion::Raw2 => payload.len() as u64,
            VolVersion::Zlib3 => (payload.len() as u64).saturating_mul(DEFLATE_MAX_RATIO),
        };
        if need > holds {
            return Err(Error::Parse(format!(
                "truncated .longvol data: {} bytes{} cannot hold {n} voxels of 8 bytes",
                payload.len(),
                if version == VolVersion::Zlib3 {
                    " of zlib data"
                } else {
                    ""
                }
            )));
        }
        let mut values: Vec<u32> = try_with_capacity(n, "the volume's values")?;
        match version {
            VolVersion::Raw2 => push_words(&payload[..need as usize], &mut values)?,
            VolVersion::Zlib3 => {
                let mut decoder = ZlibDecoder::new(payload);
                let mut chunk = vec![0u8; 1 << 16];
                let mut filled = 0;
                loop {
                    let got = decoder
                        .read(&mut chunk[filled..])
                        .map_err(|e| Error::Parse(format!("corrupt zlib data in .longvol: {e}")))?;
                    if got == 0 {
                        break;
                    }
                    filled += got;
                    let whole = filled - filled % LONGVOL_WORD;
                    if values.len() + whole / LONGVOL_WORD > n {
                        return Err(Error::Parse(format!(
                            "oversized .longvol data: more than {n} voxels inflated"
                        )));
                    }
                    push_words(&chunk[..whole], &mut values)?;
                    chunk.copy_within(whole..filled, 0);
                    filled -= whole;
                }
                if values.len() != n || filled != 0 {
                    return Err(Error::Parse(format!(
                        "truncated .longvol data: {} bytes inflated for {n} voxels of 8 bytes",
                        values.len() * LONGVOL_WORD + filled
                    )));
                }
            }
        }
        Image::new(
            dims,
            ImageData::U32(values),
            Grid {
                origin: origin.map(|o| o as f64),
                ..Grid::default()
            },
        )
    }

    /// Reads a DGtal `.pgm3d` file (see the module documentation): `u8` or `u16` voxels by
    /// maxval, unit spacing, origin 0.
    pub fn read_pgm3d(path: impl AsRef<Path>) -> Result<Image> {
        let path = path.as_ref();
        let bytes = crate::context::read_file(path)?;
        Image::parse_pgm3d(&bytes).map_err(|e| e.in_file(path.display()))
    }

    /// Parses `.pgm3d` bytes. The dimensions are checked against the limits and, for binary
    /// data, against the bytes present before the voxel buffer is allocated.
    pub fn parse_pgm3d(bytes: &[u8]) -> Result<Image> {
        let mut cursor = PnmCursor { bytes, pos: 0 };
        let magic = cursor.token("magic")?;
        let ascii = match magic {
            b"P2-3D" | b"P2" => true,
            b"P5-3D" | b"P3D" | b"P5" => false,
            _ => {
                return Err(Error::Parse(format!(
                    "not a .pgm3d file: magic '{}' (P2-3D or P2 for ASCII, P5-3D, P3D or P5 for \
                     binary)",
                    String::from_utf8_lossy(&magic[..magic.len().min(16)])
                )))
            }
        };
        let mut dims = [0u64; 3];
        for (a, name) in ["width", "height", "depth"].iter().enumerate() {
            dims[a] = cursor.number(name)?;
            if dims[a] == 0 {
                return Err(Error::Parse(format!(".pgm3d header: {name} 0 must be ≥ 1")));
            }
        }
        let maxval = cursor.number("maxval")?;
        if !(1..=65535).contains(&maxval) {
            return Err(Error::Parse(format!(
                ".pgm3d header: maxval {maxval} must be in [1, 65535]"
            )));
        }
        let n = checked_voxel_count(dims)?;
        let dims = dims.map(|d| d as usize);
        let t = if maxval <= 255 {
            ScalarType::U8
        } else {
            ScalarType::U16
        };
        let data = if ascii {
            parse_ascii_voxels(&mut cursor, n, t, maxval)?
        } else {
            // Exactly one whitespace byte separates maxval from the data.
            match bytes.get(cursor.pos) {
                Some(b) if b.is_ascii_whitespace() => cursor.pos += 1,
                _ => {
                    return Err(Error::Parse(
                        ".pgm3d header: no whitespace byte between maxval and the data".into(),
                    ))
                }
            }
            let payload = &bytes[cursor.pos..];
            ImageData::read_from(payload, t, n, true, payload.len() as u64)?
        };
        Image::new(dims, data, Grid::default())
    }
}

/// Netpbm-style tokens: whitespace-separated, `#` comments to the end of the line.
struct PnmCursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> PnmCursor<'a> {
    /// The next token (`None` at the end of the input).
    fn next(&mut self, comments: bool) -> Option<&'a [u8]> {
        loop {
            while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if comments && self.bytes.get(self.pos) == Some(&b'#') {
                while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.bytes[start..self.pos])
    }

    /// The next header token, or an error naming the field.
    fn token(&mut self, field: &str) -> Result<&'a [u8]> {
        self.next(true)
            .ok_or_else(|| Error::Parse(format!("truncated .pgm3d header: no {field}")))
    }

    /// The next header token as a decimal number.
    fn number(&mut self, field: &str) -> Result<u64> {
        let t = self.token(field)?;
        decimal(t).ok_or_else(|| {
            Error::Parse(format!(
                ".pgm3d header: {field} '{}' is not a non-negative integer",
                String::from_utf8_lossy(&t[..t.len().min(24)])
            ))
        })
    }
}

/// A decimal token (digits only) that fits in `u64`.
fn decimal(t: &[u8]) -> Option<u64> {
    if t.is_empty() || !t.iter().all(u8::is_ascii_digit) {
        return None;
    }
    std::str::from_utf8(t).ok()?.parse().ok()
}

/// `n` ASCII voxel values of type `t` (`u8` or `u16`), each at most `maxval`.
fn parse_ascii_voxels(
    cursor: &mut PnmCursor,
    n: usize,
    t: ScalarType,
    maxval: u64,
) -> Result<ImageData> {
    // Each value takes at least two bytes (a digit and a separator) but the last one: this caps
    // the buffer by what the file can hold.
    let room = (cursor.bytes.len() - cursor.pos) / 2 + 1;
    if n > room {
        return Err(Error::Parse(format!(
            "truncated .pgm3d data: {} bytes cannot hold {n} ASCII values",
            cursor.bytes.len() - cursor.pos
        )));
    }
    let mut values: Vec<u16> = try_with_capacity(n, "the image's values")?;
    for i in 0..n {
        let token = cursor.next(false).ok_or_else(|| {
            Error::Parse(format!("truncated .pgm3d data: {i} values for {n} voxels"))
        })?;
        let v = decimal(token).filter(|&v| v <= maxval).ok_or_else(|| {
            Error::Parse(format!(
                ".pgm3d voxel {i}: '{}' is not an integer in [0, maxval = {maxval}]",
                String::from_utf8_lossy(&token[..token.len().min(24)])
            ))
        })?;
        values.push(v as u16);
    }
    Ok(match t {
        ScalarType::U8 => ImageData::U8(values.into_iter().map(|v| v as u8).collect()),
        _ => ImageData::U16(values),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `.longvol` file as DGtal's `LongvolWriter` writes it.
    fn longvol(dims: [usize; 3], center: [i64; 3], words: &[u64], zlib: bool) -> Vec<u8> {
        let mut out = format!(
            "Center-X: {}\nCenter-Y: {}\nCenter-Z: {}\nX: {}\nY: {}\nZ: {}\nLvoxel-Size: 4\n\
             Alpha-Color: 0\nLvoxel-Endian: 0\nInt-Endian: 0123\nVersion: {}\n.\n",
            center[0],
            center[1],
            center[2],
            dims[0],
            dims[1],
            dims[2],
            if zlib { 3 } else { 2 }
        )
        .into_bytes();
        let raw: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        if zlib {
            use std::io::Write;
            let mut enc =
                flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            enc.write_all(&raw).unwrap();
            out.extend(enc.finish().unwrap());
        } else {
            out.extend(raw);
        }
        out
    }

    #[test]
    fn longvol_words_read_in_both_versions_with_the_center() {
        let words: Vec<u64> = (0..60).map(|i| i * 70_000_001 % 4_000_000_000).collect();
        for zlib in [false, true] {
            let image = Image::parse_longvol(&longvol([5, 4, 3], [2, 1, 1], &words, zlib)).unwrap();
            assert_eq!(image.dims(), [5, 4, 3]);
            assert_eq!(
                image.data(),
                &ImageData::U32(words.iter().map(|&w| w as u32).collect())
            );
            // Center − (dim − 1)/2: (2 − 2, 1 − 1, 1 − 1).
            assert_eq!(image.geometry().origin, [0.0, 0.0, 0.0]);
        }
        let image = Image::parse_longvol(&longvol([5, 4, 3], [0, 0, 0], &words, false)).unwrap();
        assert_eq!(image.geometry().origin, [-2.0, -1.0, -1.0]);
    }

    #[test]
    fn longvol_refuses_wide_words_truncation_and_excess() {
        let mut words = vec![0u64; 24];
        words[7] = 0x8899_AABB_CCDD_EEFF;
        for zlib in [false, true] {
            let e = Image::parse_longvol(&longvol([2, 3, 4], [0; 3], &words, zlib))
                .unwrap_err()
                .to_string();
            assert!(e.contains("voxel (1, 0, 1)") && e.contains("32-bit"), "{e}");
        }
        let good = longvol([2, 3, 4], [0; 3], &[5; 24], false);
        let e = Image::parse_longvol(&good[..good.len() - 1])
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
        let e = Image::parse_longvol(&longvol([2, 3, 4], [0; 3], &[5; 25], true))
            .unwrap_err()
            .to_string();
        assert!(e.contains("oversized"), "{e}");
        let e = Image::parse_longvol(&longvol([2, 3, 4], [0; 3], &[5; 23], true))
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
        let absurd = String::from("X: 100000\nY: 100000\nZ: 100000\nVersion: 2\n.\n");
        assert!(Image::parse_longvol(absurd.as_bytes()).is_err());
        let bad_size = String::from("X: 1\nY: 1\nZ: 1\nLvoxel-Size: 2\nVersion: 2\n.\n");
        let e = Image::parse_longvol(bad_size.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("Lvoxel-Size"), "{e}");
    }

    #[test]
    fn pgm3d_ascii_and_binary_in_8_and_16_bits() {
        let ascii = b"P2-3D\n#origin 4 4 4\n2 2 2\n255\n0 1 2 3\n4 5 6 255 \n";
        let image = Image::parse_pgm3d(ascii).unwrap();
        assert_eq!(image.dims(), [2, 2, 2]);
        assert_eq!(image.data(), &ImageData::U8(vec![0, 1, 2, 3, 4, 5, 6, 255]));
        let mut binary = b"P5-3D\n# c\n2 1 2\n65535\n".to_vec();
        for v in [1u16, 258, 40_000, 65_535] {
            binary.extend(v.to_be_bytes());
        }
        let image = Image::parse_pgm3d(&binary).unwrap();
        assert_eq!(image.data(), &ImageData::U16(vec![1, 258, 40_000, 65_535]));
        let mut p3d = b"P3D\n2 1 1 \n1\n".to_vec();
        p3d.extend([0u8, 1, b'\n']);
        assert_eq!(
            Image::parse_pgm3d(&p3d).unwrap().data(),
            &ImageData::U8(vec![0, 1])
        );
    }

    #[test]
    fn pgm3d_refuses_malformed_headers_and_data() {
        for (bytes, want) in [
            (&b"P6\n1 1 1\n255\n\0"[..], "magic"),
            (b"P5-3D\n1 1\n", "no depth"),
            (b"P5-3D\n1 0 1 255\n", "height 0"),
            (b"P5-3D\n1 1 1 70000\n\0", "maxval"),
            (b"P5-3D\n1 x 1 255\n\0", "height 'x'"),
            (b"P5-3D\n2 2 2 255\n\0\0\0", "truncated"),
            (b"P5-3D\n1 1 2 300\n\0\0\0", "truncated"),
            (b"P2-3D\n2 1 1 255\n7", "truncated"),
            (b"P2-3D\n2 1 1 255\n7 256", "maxval = 255"),
            (b"P2-3D\n2 1 1 255\n7 -1", "'-1'"),
            (b"P5-3D\n100000 100000 100000 255\n", "exceed"),
        ] {
            let e = Image::parse_pgm3d(bytes).unwrap_err().to_string();
            assert!(e.contains(want), "{e} (wanted '{want}')");
        }
    }
}
