//! MetaImage (ITK) images: `.mha` (data after the header, `ElementDataFile = LOCAL`) and `.mhd`
//! (detached data file). 3-D scalar, `ElementType` of 8/16/32-bit integers or floats, raw or
//! zlib-compressed (`CompressedData`); geometry from `ElementSpacing`, `Offset` and
//! `TransformMatrix` (whose nine numbers list the index axes' directions one after the other).

use super::payload::{decode, numbers, sizes, split_header, Encoding};
use super::{Grid, Image, ScalarType};
use crate::error::{Error, Result};
use crate::volume::checked_voxel_count;
use std::path::Path;

/// Reads `.mha` or `.mhd` (the detached data file relative to the header's folder).
pub fn read_metaimage(path: impl AsRef<Path>) -> Result<Image> {
    let path = path.as_ref();
    let bytes = crate::context::read_file(path)?;
    let folder = path.parent().unwrap_or(Path::new("."));
    parse(&bytes, Some(folder)).map_err(|e| e.in_file(path.display()))
}

/// Parses `.mha` bytes (for fuzzing and tests; no detached files).
pub fn parse_metaimage(bytes: &[u8]) -> Result<Image> {
    parse(bytes, None)
}

fn is_true(v: &str) -> bool {
    v.eq_ignore_ascii_case("true") || v == "1"
}

fn parse(bytes: &[u8], folder: Option<&Path>) -> Result<Image> {
    let (lines, start) = split_header(bytes, "MetaImage", |l| {
        l.trim_start().starts_with("ElementDataFile")
    })?;
    let mut fields: Vec<(&str, &str)> = Vec::new();
    for line in &lines {
        if line.trim().is_empty() {
            continue;
        }
        let (k, v) = line
            .split_once('=')
            .ok_or_else(|| Error::Parse(format!("header line '{line}' is not 'Key = value'")))?;
        fields.push((k.trim(), v.trim()));
    }
    let get = |keys: &[&str]| {
        fields
            .iter()
            .find(|(k, _)| keys.iter().any(|key| k.eq_ignore_ascii_case(key)))
            .map(|(_, v)| *v)
    };
    let need = |key: &str| get(&[key]).ok_or_else(|| Error::Parse(format!("missing {key}")));
    if let Some(o) = get(&["ObjectType"]) {
        if !o.eq_ignore_ascii_case("image") {
            return Err(Error::Parse(format!("ObjectType {o} is not an image")));
        }
    }
    let ndims = need("NDims")?;
    if ndims != "3" {
        return Err(Error::Parse(format!(
            "NDims = {ndims}: only 3-D scalar images are supported"
        )));
    }
    if let Some(c) = get(&["ElementNumberOfChannels"]) {
        if c != "1" {
            return Err(Error::Parse(format!(
                "ElementNumberOfChannels = {c}: vector images are not supported"
            )));
        }
    }
    let dims = sizes(need("DimSize")?, "DimSize", 3)?;
    let dims = [dims[0], dims[1], dims[2]];
    let count = checked_voxel_count(dims.map(|d| d as u64))?;
    let t = match need("ElementType")? {
        "MET_UCHAR" => ScalarType::U8,
        "MET_CHAR" => ScalarType::I8,
        "MET_USHORT" => ScalarType::U16,
        "MET_SHORT" => ScalarType::I16,
        "MET_UINT" => ScalarType::U32,
        "MET_INT" => ScalarType::I32,
        "MET_FLOAT" => ScalarType::F32,
        "MET_DOUBLE" => ScalarType::F64,
        other => {
            return Err(Error::Parse(format!(
                "ElementType {other} is not supported (MET_UCHAR … MET_DOUBLE)"
            )))
        }
    };
    let big_endian = get(&["BinaryDataByteOrderMSB", "ElementByteOrderMSB"]).is_some_and(is_true);
    let binary = get(&["BinaryData"]).is_none_or(is_true);
    let encoding = match (binary, get(&["CompressedData"]).is_some_and(is_true)) {
        (true, false) => Encoding::Raw,
        (true, true) => Encoding::Zlib,
        (false, _) => Encoding::Ascii,
    };
    let three = |keys: &[&str], default: [f64; 3]| -> Result<[f64; 3]> {
        match get(keys) {
            None => Ok(default),
            Some(v) => {
                let n = numbers(v, keys[0])?;
                if n.len() != 3 {
                    return Err(Error::Parse(format!("{}: 3 numbers expected", keys[0])));
                }
                Ok([n[0], n[1], n[2]])
            }
        }
    };
    let spacing = three(&["ElementSpacing", "ElementSize"], [1.0; 3])?;
    let origin = three(&["Offset", "Position", "Origin"], [0.0; 3])?;
    let mut geometry = Grid {
        spacing,
        origin,
        ..Grid::default()
    };
    if let Some(m) = get(&["TransformMatrix", "Rotation", "Orientation"]) {
        let m = numbers(m, "TransformMatrix")?;
        if m.len() != 9 {
            return Err(Error::Parse("TransformMatrix: 9 numbers expected".into()));
        }
        for axis in 0..3 {
            for r in 0..3 {
                geometry.direction[r][axis] = m[3 * axis + r];
            }
        }
    }
    let file = need("ElementDataFile")?;
    let data = if file.eq_ignore_ascii_case("LOCAL") {
        decode(&bytes[start..], encoding, t, count, big_endian)?
    } else {
        let Some(folder) = folder else {
            return Err(Error::Parse("a detached data file needs a path".into()));
        };
        if file.starts_with("LIST") || file.contains('%') {
            return Err(Error::Parse(format!(
                "ElementDataFile {file}: lists and formatted names are not supported"
            )));
        }
        let p = folder.join(file);
        let payload = crate::context::read_file(&p)?;
        decode(&payload, encoding, t, count, big_endian)?
    };
    Image::new(dims, data, geometry)
}
