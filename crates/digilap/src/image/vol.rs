//! DGtal `.vol` files: the `Key: value` header (shared with `.longvol`) and the voxel bytes
//! (Version 2 raw, Version 3 zlib), the one `.vol` reader of the crate; and the binary
//! volumes the image readers give ([`Volume::read_vol`], [`Volume::read_raw`]: their non-zero
//! selection).
//!
//! A `.vol` file is an ASCII header of `Key: value` lines ended by a line `.`, then one byte per
//! voxel (x fastest). Required keys: `X`, `Y`, `Z`, `Version` (2 or 3). `Voxel-Size`, when
//! present, must be 1. When `Center-X/Y/Z` are present the box starts at
//! `center − (dim − 1)/2` (integer division, as DGtal's reader), otherwise at 0.

use super::{Image, ImageData, ScalarType, Selection};
use crate::error::{Error, Result};
use crate::volume::{checked_voxel_count, VolVersion, Volume};
use flate2::read::ZlibDecoder;
use std::io::Read;
use std::path::Path;

/// Largest accepted `.vol` header, in bytes.
pub const MAX_HEADER_BYTES: usize = 8192;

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

    /// Parses `.vol` bytes: [`Image::parse_vol`] (which keeps the grey values) with every
    /// non-zero voxel inside, its buffer reused. Sizes are checked against the limits and against the data
    /// actually present before any voxel buffer is allocated; compressed data is inflated
    /// incrementally, so a truncated stream fails after allocating at most what it really
    /// contains.
    pub fn parse_vol(bytes: &[u8]) -> Result<Volume> {
        Image::parse_vol(bytes)?.into_non_zero()
    }

    /// Reads a headerless `.raw` file of `nx·ny·nz` bytes (x fastest, non-zero = inside) at
    /// lattice origin `origin` and grid step `h`: [`Image::read_raw`] of `u8` voxels, its
    /// buffer reused. The file size must match exactly (checked before reading).
    pub fn read_raw(
        path: impl AsRef<Path>,
        dims: [usize; 3],
        origin: [i64; 3],
        h: f64,
    ) -> Result<Volume> {
        match Image::read_raw(path, dims, ScalarType::U8, false)?.data {
            ImageData::U8(bytes) => Volume::from_bytes(dims, origin, h, bytes),
            // Not reached (a u8 read gives u8 voxels); an error rather than a panic regardless.
            other => Err(Error::InvalidArgument(format!(
                "a u8 .raw read gave {:?} voxels",
                other.scalar_type()
            ))),
        }
    }
}

impl Image {
    /// The non-zero voxels as a volume on this image's lattice; a `u8` image's buffer becomes
    /// the volume's (no second buffer). `O(voxels)`.
    pub(crate) fn into_non_zero(self) -> Result<Volume> {
        let (grid, origin) = self.lattice();
        match self.data {
            ImageData::U8(bytes) => {
                Volume::from_bytes(self.dims, origin, grid.h_max(), bytes)?.with_grid(grid)
            }
            data => Ok(Image { data, ..self }.to_volume(&Selection::NonZero)?.0),
        }
    }
}

/// The dimensions, lattice origin (from `Center-X/Y/Z`) and voxel bytes (grey values as stored)
/// of `.vol` bytes; checked against the limits and against the data actually
/// present before any voxel buffer is allocated; compressed data is inflated incrementally, so
/// a truncated stream fails after allocating at most what it really contains.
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
