//! NRRD images (`.nrrd` with attached data, `.nhdr` with a detached data file): 3-D scalar,
//! encodings raw, gzip and ASCII, either endianness; geometry from `space directions` and
//! `space origin` (in the file's own `space`, e.g. LPS), else `spacings`.

use super::payload::{decode, numbers, sizes, split_header, Encoding};
use super::{Grid, Image, ScalarType};
use crate::error::{Error, Result};
use crate::volume::checked_voxel_count;
use std::path::Path;

/// The scalar type of an NRRD `type` field.
fn scalar_type(text: &str) -> Result<ScalarType> {
    Ok(match text {
        "signed char" | "int8" | "int8_t" => ScalarType::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => ScalarType::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            ScalarType::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => {
            ScalarType::U16
        }
        "int" | "signed int" | "int32" | "int32_t" => ScalarType::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => ScalarType::U32,
        "float" => ScalarType::F32,
        "double" => ScalarType::F64,
        other => {
            return Err(Error::Parse(format!(
                "type '{other}' is not supported (8-, 16-, 32-bit integers, float, double)"
            )))
        }
    })
}

/// Reads `.nrrd` or `.nhdr` (the detached data file relative to the header's folder).
pub fn read_nrrd(path: impl AsRef<Path>) -> Result<Image> {
    let path = path.as_ref();
    let bytes = crate::context::read_file(path)?;
    let name = path.display().to_string();
    let folder = path.parent().unwrap_or(Path::new("."));
    parse(&bytes, Some(folder)).map_err(|e| e.in_file(name))
}

/// Parses NRRD bytes with attached data (for fuzzing and tests; no detached files).
pub fn parse_nrrd(bytes: &[u8]) -> Result<Image> {
    parse(bytes, None)
}

fn parse(bytes: &[u8], folder: Option<&Path>) -> Result<Image> {
    if !bytes.starts_with(b"NRRD000") {
        return Err(Error::Parse("not an NRRD file (no NRRD000x magic)".into()));
    }
    let (lines, start) = split_header(bytes, "NRRD", |l| l.is_empty())?;
    let mut fields: Vec<(String, &str)> = Vec::new();
    for line in lines.iter().skip(1) {
        if line.is_empty() || line.starts_with('#') || line.contains(":=") {
            continue; // end, comments, key/value pairs
        }
        let (k, v) = line
            .split_once(": ")
            .ok_or_else(|| Error::Parse(format!("header line '{line}' is not 'field: value'")))?;
        fields.push((k.trim().to_ascii_lowercase(), v.trim()));
    }
    let get = |key: &str| fields.iter().find(|(k, _)| k == key).map(|(_, v)| *v);
    let need = |key: &str| get(key).ok_or_else(|| Error::Parse(format!("missing field '{key}'")));
    let t = scalar_type(need("type")?)?;
    let dimension = need("dimension")?;
    if dimension != "3" {
        return Err(Error::Parse(format!(
            "dimension {dimension}: only 3-D scalar images are supported"
        )));
    }
    let dims = sizes(need("sizes")?, "sizes", 3)?;
    let dims = [dims[0], dims[1], dims[2]];
    let count = checked_voxel_count(dims.map(|d| d as u64))?;
    let encoding = match need("encoding")? {
        "raw" => Encoding::Raw,
        "gzip" | "gz" => Encoding::Gzip,
        "ascii" | "txt" | "text" => Encoding::Ascii,
        other => {
            return Err(Error::Parse(format!(
                "encoding '{other}' is not supported (raw, gzip, ascii)"
            )))
        }
    };
    let big_endian = match get("endian") {
        Some("big") => true,
        Some("little") => false,
        None if t.size() == 1 || encoding == Encoding::Ascii => false,
        None => return Err(Error::Parse("missing field 'endian'".into())),
        Some(other) => return Err(Error::Parse(format!("endian '{other}'"))),
    };
    for skip in ["byte skip", "line skip"] {
        if get(skip).is_some_and(|v| v != "0") {
            return Err(Error::Parse(format!("'{skip}' is not supported")));
        }
    }
    let mut geometry = Grid::default();
    if let Some(d) = get("space directions") {
        if d.contains("none") {
            return Err(Error::Parse(
                "space directions with 'none' axes: only 3-D scalar images are supported".into(),
            ));
        }
        let v = numbers(d, "space directions")?;
        if v.len() != 9 {
            return Err(Error::Parse(format!(
                "space directions: {} numbers, 9 expected (3-D space)",
                v.len()
            )));
        }
        let mut affine = [[0.0; 4]; 3];
        for axis in 0..3 {
            for r in 0..3 {
                affine[r][axis] = v[3 * axis + r];
            }
        }
        if let Some(o) = get("space origin") {
            let o = numbers(o, "space origin")?;
            if o.len() != 3 {
                return Err(Error::Parse("space origin: 3 numbers expected".into()));
            }
            for r in 0..3 {
                affine[r][3] = o[r];
            }
        }
        geometry = super::nifti::geometry_of(&affine)?;
    } else if let Some(s) = get("spacings") {
        let s = numbers(s, "spacings")?;
        if s.len() != 3 {
            return Err(Error::Parse("spacings: 3 numbers expected".into()));
        }
        geometry.spacing = [s[0], s[1], s[2]];
    }
    let data = match (get("data file").or(get("datafile")), folder) {
        (None, _) => decode(&bytes[start..], encoding, t, count, big_endian)?,
        (Some(file), Some(folder)) => {
            if file.starts_with("LIST") || file.contains('%') {
                return Err(Error::Parse(format!(
                    "data file '{file}': lists and formatted names are not supported"
                )));
            }
            let p = folder.join(file);
            let payload = crate::context::read_file(&p)?;
            decode(&payload, encoding, t, count, big_endian)?
        }
        (Some(_), None) => return Err(Error::Parse("a detached data file needs a path".into())),
    };
    Image::new(dims, data, geometry)
}
