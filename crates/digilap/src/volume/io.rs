//! Volume files: DGtal `.vol` (Version 2 raw, Version 3 zlib) and headerless `.raw` bytes.
//!
//! A `.vol` file is an ASCII header of `Key: value` lines ended by a line `.`, then one byte per
//! voxel (x fastest). Required keys: `X`, `Y`, `Z`, `Version` (2 or 3). `Voxel-Size`, when
//! present, must be 1. When `Center-X/Y/Z` are present the box starts at
//! `center − (dim − 1)/2` (integer division, as DGtal's reader), otherwise at 0.

use super::{checked_voxel_count, Volume};
use crate::error::{Error, Result};
use flate2::read::ZlibDecoder;
use flate2::write::ZlibEncoder;
use flate2::Compression;
use std::io::{Read, Write};
use std::path::Path;

/// Largest accepted `.vol` header, in bytes.
pub const MAX_HEADER_BYTES: usize = 8192;

/// Encoding of `.vol` voxel data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolVersion {
    /// `Version: 2`: raw bytes.
    Raw2,
    /// `Version: 3`: zlib-compressed bytes.
    Zlib3,
}

struct VolHeader {
    dims: [u64; 3],
    /// Index of voxel 0.
    origin: [i64; 3],
    version: VolVersion,
}

/// The `Key: value` header shared by DGtal's `.vol` and `.longvol` files, ended by a line `.`.
pub(crate) struct KeyValueHeader {
    fields: Vec<(String, String)>,
    /// `.vol` or `.longvol`, for messages.
    format: &'static str,
}

impl KeyValueHeader {
    /// Splits the header off `bytes`; returns it and the offset of the voxel data.
    pub(crate) fn parse(bytes: &[u8], format: &'static str) -> Result<(KeyValueHeader, usize)> {
        let mut pos = 0;
        let mut fields: Vec<(String, String)> = Vec::new();
        loop {
            let rest = &bytes[pos..];
            let nl = rest
                .iter()
                .take(MAX_HEADER_BYTES.saturating_sub(pos) + 1)
                .position(|&b| b == b'\n')
                .ok_or_else(|| {
                    if pos + rest.len() <= MAX_HEADER_BYTES {
                        Error::Parse(format!("truncated {format} header (no line '.')"))
                    } else {
                        Error::Parse(format!(
                            "{format} header longer than {MAX_HEADER_BYTES} bytes"
                        ))
                    }
                })?;
            let line = std::str::from_utf8(&rest[..nl])
                .map_err(|_| {
                    Error::Parse(format!(
                        "{format} header line {} is not text",
                        fields.len() + 1
                    ))
                })?
                .trim_end_matches('\r');
            pos += nl + 1;
            if line == "." {
                break;
            }
            let (k, v) = line.split_once(':').ok_or_else(|| {
                Error::Parse(format!(
                    "invalid {format} header line {}: '{line}' (expected 'Key: value')",
                    fields.len() + 1
                ))
            })?;
            fields.push((k.trim().to_string(), v.trim().to_string()));
        }
        Ok((KeyValueHeader { fields, format }, pos))
    }

    /// The value of `key`, if present.
    pub(crate) fn get(&self, key: &str) -> Option<&str> {
        self.fields
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The integer value of `key`, if present.
    pub(crate) fn int(&self, key: &str) -> Result<Option<i64>> {
        self.get(key)
            .map(|v| {
                v.parse::<i64>().map_err(|_| {
                    Error::Parse(format!(
                        "{} header: {key} = '{v}' is not an integer",
                        self.format
                    ))
                })
            })
            .transpose()
    }

    /// `X`, `Y`, `Z` (each ≥ 1, required).
    pub(crate) fn dims(&self) -> Result<[u64; 3]> {
        let mut dims = [0u64; 3];
        for (a, key) in ["X", "Y", "Z"].iter().enumerate() {
            let d = self
                .int(key)?
                .ok_or_else(|| Error::Parse(format!("{} header: missing {key}", self.format)))?;
            if d <= 0 {
                return Err(Error::Parse(format!(
                    "{} header: {key} = {d} must be ≥ 1",
                    self.format
                )));
            }
            dims[a] = d as u64;
        }
        Ok(dims)
    }

    /// `Version` (2: raw, 3: zlib; required).
    pub(crate) fn version(&self) -> Result<VolVersion> {
        match self.get("Version") {
            Some("2") => Ok(VolVersion::Raw2),
            Some("3") => Ok(VolVersion::Zlib3),
            Some(v) => Err(Error::Parse(format!(
                "{} header: Version {v} is not supported (2 or 3)",
                self.format
            ))),
            None => Err(Error::Parse(format!(
                "{} header: missing Version",
                self.format
            ))),
        }
    }

    /// The index of voxel 0: `Center − (dim − 1)/2` (integer division, as DGtal's readers)
    /// when `Center-X` is present, else 0.
    pub(crate) fn origin(&self, dims: [u64; 3]) -> Result<[i64; 3]> {
        Ok(match self.int("Center-X")? {
            None => [0; 3],
            Some(cx) => {
                let c = [
                    cx,
                    self.int("Center-Y")?.unwrap_or(0),
                    self.int("Center-Z")?.unwrap_or(0),
                ];
                [0, 1, 2].map(|a| c[a].saturating_sub((dims[a] as i64 - 1) / 2))
            }
        })
    }
}

fn parse_header(bytes: &[u8]) -> Result<(VolHeader, usize)> {
    let (header, pos) = KeyValueHeader::parse(bytes, ".vol")?;
    let dims = header.dims()?;
    if let Some(vs) = header.int("Voxel-Size")? {
        if vs != 1 {
            return Err(Error::Parse(format!(
                ".vol header: Voxel-Size {vs} is not supported (only 1 byte per voxel)"
            )));
        }
    }
    let version = header.version()?;
    Ok((
        VolHeader {
            dims,
            origin: header.origin(dims)?,
            version,
        },
        pos,
    ))
}

impl Volume {
    /// Reads a DGtal `.vol` file (grid step 1; see [`Volume::set_h`]).
    pub fn read_vol(path: impl AsRef<Path>) -> Result<Volume> {
        let path = path.as_ref();
        let bytes = crate::context::read_file(path)?;
        Volume::parse_vol(&bytes).map_err(|e| e.in_file(path.display()))
    }

    /// Parses `.vol` bytes (any non-zero voxel is inside; [`crate::image::Image::parse_vol`]
    /// keeps the grey values). Sizes are checked against the limits and against the data
    /// actually present before any voxel buffer is allocated; compressed data is inflated
    /// incrementally, so a truncated stream fails after allocating at most what it really
    /// contains.
    pub fn parse_vol(bytes: &[u8]) -> Result<Volume> {
        let (dims, origin, data) = parse_vol_voxels(bytes)?;
        Volume::from_bytes(dims, origin, 1.0, data)
    }

    /// Encodes the volume as `.vol` bytes with `Center-X/Y/Z` chosen so that reading it back
    /// restores the same origin (inside voxels are written as 1).
    pub fn to_vol_bytes(&self, version: VolVersion) -> Result<Vec<u8>> {
        let d = self.dims();
        let c = [0, 1, 2].map(|a| self.origin()[a] + (d[a] as i64 - 1) / 2);
        let mut out = format!(
            "Center-X: {}\nCenter-Y: {}\nCenter-Z: {}\nX: {}\nY: {}\nZ: {}\nVoxel-Size: 1\n\
             Alpha-Color: 0\nVoxel-Endian: 0\nInt-Endian: 0123\nVersion: {}\n.\n",
            c[0],
            c[1],
            c[2],
            d[0],
            d[1],
            d[2],
            if version == VolVersion::Raw2 { 2 } else { 3 }
        )
        .into_bytes();
        match version {
            VolVersion::Raw2 => out.extend_from_slice(self.data()),
            VolVersion::Zlib3 => {
                let mut enc = ZlibEncoder::new(out, Compression::default());
                enc.write_all(self.data())
                    .map_err(|e| Error::io("zlib encoding", e))?;
                out = enc.finish().map_err(|e| Error::io("zlib encoding", e))?;
            }
        }
        Ok(out)
    }

    /// Writes a `.vol` file.
    pub fn write_vol(&self, path: impl AsRef<Path>, version: VolVersion) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.to_vol_bytes(version)?;
        std::fs::write(path, bytes).map_err(|e| Error::io(path.display(), e))
    }

    /// Reads a headerless `.raw` file of `nx·ny·nz` bytes (x fastest, non-zero = inside). The file
    /// size must match exactly.
    pub fn read_raw(
        path: impl AsRef<Path>,
        dims: [usize; 3],
        origin: [i64; 3],
        h: f64,
    ) -> Result<Volume> {
        let path = path.as_ref();
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        let len = std::fs::metadata(path)
            .map_err(|e| Error::io(path.display(), e))?
            .len();
        if len != n as u64 {
            return Err(Error::Parse(format!(
                "{}: {len} bytes, dimensions {dims:?} need {n}",
                path.display()
            )));
        }
        let bytes = crate::context::read_file(path)?;
        Volume::from_bytes(dims, origin, h, bytes)
    }
}

/// The dimensions, lattice origin (from `Center-X/Y/Z`) and voxel bytes (grey values as stored)
/// of `.vol` bytes; see [`Volume::parse_vol`] for the checks.
pub(crate) fn parse_vol_voxels(bytes: &[u8]) -> Result<([usize; 3], [i64; 3], Vec<u8>)> {
    let (header, start) = parse_header(bytes)?;
    let n = checked_voxel_count(header.dims)?;
    let dims = header.dims.map(|d| d as usize);
    let origin = header.origin;
    let payload = &bytes[start..];
    let data = match header.version {
        VolVersion::Raw2 => {
            if payload.len() < n {
                return Err(Error::Parse(format!(
                    "truncated .vol data: {} bytes for {n} voxels",
                    payload.len()
                )));
            }
            payload[..n].to_vec()
        }
        VolVersion::Zlib3 => {
            let mut out = Vec::new();
            ZlibDecoder::new(payload)
                .take(n as u64 + 1)
                .read_to_end(&mut out)
                .map_err(|e| Error::Parse(format!("corrupt zlib data in .vol: {e}")))?;
            if out.len() != n {
                return Err(Error::Parse(format!(
                    "{} .vol data: {} bytes inflated for {n} voxels",
                    if out.len() < n {
                        "truncated"
                    } else {
                        "oversized"
                    },
                    out.len()
                )));
            }
            out
        }
    };
    Ok((dims, origin, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Volume {
        let mut mask = vec![0u8; 5 * 4 * 3];
        for (i, m) in mask.iter_mut().enumerate() {
            *m = u8::from(i % 3 == 0);
        }
        Volume::from_mask([5, 4, 3], [-2, 7, 0], 1.0, &mask).unwrap()
    }

    #[test]
    fn vol_round_trip_in_both_versions() {
        let v = sample();
        for version in [VolVersion::Raw2, VolVersion::Zlib3] {
            let bytes = v.to_vol_bytes(version).unwrap();
            let w = Volume::parse_vol(&bytes).unwrap();
            assert_eq!(v, w);
        }
    }

    #[test]
    fn center_follows_dgtal_convention() {
        let hdr = "Center-X: 30\nCenter-Y: 30\nCenter-Z: 30\nX: 64\nY: 3\nZ: 2\nVersion: 2\n.\n";
        let mut bytes = hdr.as_bytes().to_vec();
        bytes.extend(std::iter::repeat_n(0u8, 64 * 3 * 2));
        let v = Volume::parse_vol(&bytes).unwrap();
        assert_eq!(v.origin(), [30 - 31, 30 - 1, 30]);
    }

    #[test]
    fn malformed_and_truncated_files_are_errors() {
        let v = sample();
        let good = v.to_vol_bytes(VolVersion::Zlib3).unwrap();
        let good2 = v.to_vol_bytes(VolVersion::Raw2).unwrap();
        let cases: Vec<Vec<u8>> = vec![
            Vec::new(),
            b"X: 2\nY: 2\nZ: 2\n".to_vec(),
            b"X: 2\nY: 2\nVersion: 2\n.\n\0\0\0\0".to_vec(),
            b"X: 2\nY: 2\nZ: 2\nVersion: 7\n.\n\0\0\0\0\0\0\0\0".to_vec(),
            b"X: 2\nY: -2\nZ: 2\nVersion: 2\n.\n".to_vec(),
            b"X: two\nY: 2\nZ: 2\nVersion: 2\n.\n".to_vec(),
            b"X: 2\nY: 2\nZ: 2\nVoxel-Size: 4\nVersion: 2\n.\n".to_vec(),
            b"garbage line\n.\n".to_vec(),
            b"X: 1000000\nY: 1000000\nZ: 1000000\nVersion: 3\n.\n".to_vec(),
            b"X: 99999999999999999999\nY: 1\nZ: 1\nVersion: 2\n.\n".to_vec(),
            good[..good.len() - 5].to_vec(),
            good2[..good2.len() - 1].to_vec(),
            [&good[..good.len() - 20], &[0xde, 0xad, 0xbe, 0xef][..]].concat(),
            vec![b'a'; MAX_HEADER_BYTES * 2],
        ];
        for (i, c) in cases.iter().enumerate() {
            assert!(Volume::parse_vol(c).is_err(), "case {i} should fail");
        }
        let absurd = Volume::parse_vol(&cases[8]).unwrap_err();
        assert!(matches!(absurd, Error::TooLarge(_)), "{absurd}");
    }

    #[test]
    fn raw_files_must_match_dims() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.raw");
        std::fs::write(&p, [0u8, 3, 0, 0, 1, 0, 0, 0]).unwrap();
        let v = Volume::read_raw(&p, [2, 2, 2], [0; 3], 0.5).unwrap();
        assert_eq!(v.inside_count(), 2);
        assert!(v.is_inside([1, 0, 0]));
        assert!(Volume::read_raw(&p, [3, 2, 2], [0; 3], 0.5).is_err());
    }
}
