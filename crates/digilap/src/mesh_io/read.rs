//! Mesh readers: PLY (ASCII, binary little- and big-endian, any extra elements and properties
//! skipped), OBJ, OFF, STL (ASCII and binary, through `stl_io`) and FreeSurfer's binary
//! triangle surfaces (recognised by their magic, whatever the file's name).
//!
//! Every reader keeps the file's vertex order (vertex `i` of the result is the file's `i`-th
//! vertex), so that values computed on the mesh go back to the caller's own vertices; polygons
//! are split into fans of triangles. STL has no shared vertices: corners with bit-identical
//! coordinates (−0 and +0 alike) are welded, in order of first appearance.
//!
//! Malformed files give [`Error::Parse`] naming what is wrong; counts in headers never size an
//! allocation beyond what the remaining bytes can hold.

use super::MeshFormat;
use crate::error::{Error, Result};
use crate::mesh::TriangleMesh;
use std::collections::HashMap;
use std::path::Path;

/// Largest PLY/OFF header accepted.
const MAX_HEADER: usize = 1 << 20;
/// Largest polygon accepted (vertices per face).
const MAX_POLYGON: usize = 1 << 16;

/// Reads a mesh file: a FreeSurfer surface (`lh.white`, …) by its magic bytes, any other by
/// its extension (`.ply`, `.obj`, `.off`, `.stl`). Cancellable: the bytes are read through the
/// running context.
pub fn read_mesh(path: &Path) -> Result<TriangleMesh> {
    let bytes = crate::context::read_file(path)?;
    let format = if freesurfer::looks_like_freesurfer(&bytes) {
        MeshFormat::FreeSurfer
    } else {
        MeshFormat::from_path(path)?
    };
    parse_mesh(&bytes, format).map_err(|e| match e {
        Error::Parse(m) => Error::Parse(format!("{}: {m}", path.display())),
        e => e,
    })
}

/// Parses mesh bytes in `format` (the PLY encoding is read from the header, whatever the
/// variant's).
pub fn parse_mesh(bytes: &[u8], format: MeshFormat) -> Result<TriangleMesh> {
    match format {
        MeshFormat::Ply(_) => parse_ply(bytes),
        MeshFormat::Obj => parse_obj(bytes),
        MeshFormat::Off => parse_off(bytes),
        MeshFormat::Stl => parse_stl(bytes),
        MeshFormat::FreeSurfer => freesurfer::parse_freesurfer(bytes),
        MeshFormat::Vtk => Err(Error::InvalidArgument(
            "VTK files are written, not read: give a .ply, .obj, .off or .stl mesh".into(),
        )),
    }
}

fn parse_error(what: impl Into<String>) -> Error {
    Error::Parse(what.into())
}

/// Appends the fan triangulation of `polygon` (≥ 3 vertices; smaller ones are skipped).
fn push_fan(triangles: &mut Vec<[u32; 3]>, polygon: &[u32]) {
    for k in 2..polygon.len() {
        triangles.push([polygon[0], polygon[k - 1], polygon[k]]);
    }
}

// ---------------------------------------------------------------------------------------------
// PLY

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlyScalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl PlyScalar {
    fn parse(name: &str) -> Result<PlyScalar> {
        Ok(match name {
            "char" | "int8" => PlyScalar::I8,
            "uchar" | "uint8" => PlyScalar::U8,
            "short" | "int16" => PlyScalar::I16,
            "ushort" | "uint16" => PlyScalar::U16,
            "int" | "int32" => PlyScalar::I32,
            "uint" | "uint32" => PlyScalar::U32,
            "float" | "float32" => PlyScalar::F32,
            "double" | "float64" => PlyScalar::F64,
            _ => return Err(parse_error(format!("unknown PLY type '{name}'"))),
        })
    }

    fn size(self) -> usize {
        match self {
            PlyScalar::I8 | PlyScalar::U8 => 1,
            PlyScalar::I16 | PlyScalar::U16 => 2,
            PlyScalar::I32 | PlyScalar::U32 | PlyScalar::F32 => 4,
            PlyScalar::F64 => 8,
        }
    }

    /// Decodes one value from exactly `size()` bytes.
    fn decode(self, b: &[u8], big_endian: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if big_endian {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            PlyScalar::I8 => b[0] as i8 as f64,
            PlyScalar::U8 => b[0] as f64,
            PlyScalar::I16 => get!(i16, 2),
            PlyScalar::U16 => get!(u16, 2),
            PlyScalar::I32 => get!(i32, 4),
            PlyScalar::U32 => get!(u32, 4),
            PlyScalar::F32 => get!(f32, 4),
            PlyScalar::F64 => get!(f64, 8),
        }
    }
}

#[derive(Clone, Debug)]
enum PlyProperty {
    Scalar(PlyScalar, String),
    List(PlyScalar, PlyScalar, String),
}

#[derive(Clone, Debug)]
struct PlyElement {
    name: String,
    count: usize,
    properties: Vec<PlyProperty>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PlyEncoding {
    Ascii,
    Binary { big_endian: bool },
}

/// A cursor over a PLY body: whitespace tokens (ASCII) or fixed-size values (binary).
struct PlyBody<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: PlyEncoding,
}

impl PlyBody<'_> {
    fn value(&mut self, ty: PlyScalar) -> Result<f64> {
        match self.encoding {
            PlyEncoding::Binary { big_endian } => {
                let n = ty.size();
                let b = self
                    .bytes
                    .get(self.pos..self.pos + n)
                    .ok_or_else(|| parse_error("PLY body ends early"))?;
                self.pos += n;
                Ok(ty.decode(b, big_endian))
            }
            PlyEncoding::Ascii => {
                let b = self.bytes;
                while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
                    self.pos += 1;
                }
                let start = self.pos;
                while self.pos < b.len() && !b[self.pos].is_ascii_whitespace() {
                    self.pos += 1;
                }
                if start == self.pos {
                    return Err(parse_error("PLY body ends early"));
                }
                let token = std::str::from_utf8(&b[start..self.pos])
                    .map_err(|_| parse_error("PLY body is not ASCII"))?;
                let v: f64 = token
                    .parse()
                    .map_err(|_| parse_error(format!("PLY value '{token}' is not a number")))?;
                let integral = !matches!(ty, PlyScalar::F32 | PlyScalar::F64);
                if integral && v.fract() != 0.0 {
                    return Err(parse_error(format!("PLY integer '{token}' has a fraction")));
                }
                Ok(v)
            }
        }
    }

    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }
}

/// A list length or index read as a float: must be a non-negative integer below `limit`.
fn as_index(v: f64, limit: usize, what: &str) -> Result<usize> {
    if v >= 0.0 && v < limit as f64 && v.fract() == 0.0 {
        Ok(v as usize)
    } else {
        Err(parse_error(format!("{what} {v} out of range (< {limit})")))
    }
}

fn parse_ply_header(bytes: &[u8]) -> Result<(PlyEncoding, Vec<PlyElement>, usize)> {
    let search = &bytes[..bytes.len().min(MAX_HEADER)];
    let marker = b"end_header";
    let end = search
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or_else(|| parse_error("PLY header has no end_header (within 1 MiB)"))?;
    // The body starts after the line end following end_header (\n or \r\n).
    let mut body = end + marker.len();
    if bytes.get(body) == Some(&b'\r') {
        body += 1;
    }
    if bytes.get(body) == Some(&b'\n') {
        body += 1;
    }
    let header =
        std::str::from_utf8(&bytes[..end]).map_err(|_| parse_error("PLY header is not text"))?;
    let mut lines = header.lines().map(str::trim);
    if lines.next() != Some("ply") {
        return Err(parse_error("not a PLY file (no 'ply' magic)"));
    }
    let mut encoding = None;
    let mut elements: Vec<PlyElement> = Vec::new();
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => PlyEncoding::Ascii,
                    "binary_little_endian" => PlyEncoding::Binary { big_endian: false },
                    "binary_big_endian" => PlyEncoding::Binary { big_endian: true },
                    _ => return Err(parse_error(format!("unknown PLY format '{f}'"))),
                })
            }
            ["element", name, count] => {
                let count: usize = count
                    .parse()
                    .map_err(|_| parse_error(format!("PLY element count '{count}'")))?;
                elements.push(PlyElement {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", count_ty, item_ty, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| parse_error("PLY property before any element"))?;
                e.properties.push(PlyProperty::List(
                    PlyScalar::parse(count_ty)?,
                    PlyScalar::parse(item_ty)?,
                    name.to_string(),
                ));
            }
            ["property", ty, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| parse_error("PLY property before any element"))?;
                e.properties
                    .push(PlyProperty::Scalar(PlyScalar::parse(ty)?, name.to_string()));
            }
            _ => return Err(parse_error(format!("PLY header line '{line}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| parse_error("PLY header has no format line"))?;
    Ok((encoding, elements, body))
}

fn parse_ply(bytes: &[u8]) -> Result<TriangleMesh> {
    let (encoding, elements, body_start) = parse_ply_header(bytes)?;
    let mut body = PlyBody {
        bytes,
        pos: body_start,
        encoding,
    };
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut have_vertices = false;
    let mut polygon: Vec<u32> = Vec::new();
    for e in &elements {
        // Every element takes at least one byte per property (binary) or two (ASCII): a count
        // the remaining bytes cannot hold is refused before anything is reserved.
        let min_bytes = e.properties.len().max(1);
        if e.count.saturating_mul(min_bytes) > body.remaining() {
            return Err(parse_error(format!(
                "PLY element '{}' claims {} entries, more than the file holds",
                e.name, e.count
            )));
        }
        let is_vertex = e.name == "vertex";
        let is_face = e.name == "face";
        let axis = |name: &str| match name {
            "x" => Some(0),
            "y" => Some(1),
            "z" => Some(2),
            _ => None,
        };
        if is_vertex {
            if have_vertices {
                return Err(parse_error("PLY file has two vertex elements"));
            }
            have_vertices = true;
            let found: Vec<usize> = e
                .properties
                .iter()
                .filter_map(|p| match p {
                    PlyProperty::Scalar(_, n) => axis(n),
                    PlyProperty::List(..) => None,
                })
                .collect();
            if !(0..3).all(|a| found.contains(&a)) {
                return Err(parse_error("PLY vertex element lacks x, y or z"));
            }
            positions.reserve(e.count);
        }
        let face_list = is_face
            && e.properties.iter().any(|p| {
                matches!(p, PlyProperty::List(_, _, n) if n == "vertex_indices" || n == "vertex_index")
            });
        if is_face && !face_list {
            return Err(parse_error("PLY face element lacks a vertex_indices list"));
        }
        for _ in 0..e.count {
            let mut p = [0.0; 3];
            for prop in &e.properties {
                match prop {
                    PlyProperty::Scalar(ty, name) => {
                        let v = body.value(*ty)?;
                        if is_vertex {
                            if let Some(a) = axis(name) {
                                p[a] = v;
                            }
                        }
                    }
                    PlyProperty::List(count_ty, item_ty, name) => {
                        let len = as_index(body.value(*count_ty)?, MAX_POLYGON, "PLY list length")?;
                        let indices =
                            is_face && (name == "vertex_indices" || name == "vertex_index");
                        polygon.clear();
                        for _ in 0..len {
                            let v = body.value(*item_ty)?;
                            if indices {
                                polygon.push(
                                    as_index(v, u32::MAX as usize, "PLY vertex index")? as u32
                                );
                            }
                        }
                        if indices {
                            push_fan(&mut triangles, &polygon);
                        }
                    }
                }
            }
            if is_vertex {
                positions.push(p);
            }
        }
        crate::context::check()?;
    }
    if !have_vertices {
        return Err(parse_error("PLY file has no vertex element"));
    }
    TriangleMesh::new(positions, triangles).map_err(|e| parse_error(format!("PLY: {e}")))
}

// ---------------------------------------------------------------------------------------------
// OBJ

/// OBJ: `v x y z [w]` lines and `f` lines (`i`, `i/t`, `i//n`, `i/t/n`; negative indices count
/// back from the last vertex read); everything else (normals, texture coordinates, groups,
/// materials, lines, points) is ignored. Vertex order is the file's.
fn parse_obj(bytes: &[u8]) -> Result<TriangleMesh> {
    let text = std::str::from_utf8(bytes).map_err(|_| parse_error("OBJ file is not UTF-8"))?;
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<(usize, Vec<i64>)> = Vec::new();
    let mut polygon: Vec<u32> = Vec::new();
    let mut triangles = Vec::new();
    let number = |w: &str, line: usize| -> Result<f64> {
        w.parse()
            .map_err(|_| parse_error(format!("OBJ line {line}: '{w}' is not a number")))
    };
    let mut pending: Vec<i64> = Vec::new();
    for (l, raw) in text.lines().enumerate() {
        let line = l + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<&str> = words.collect();
                if c.len() < 3 {
                    return Err(parse_error(format!(
                        "OBJ line {line}: a vertex needs x y z"
                    )));
                }
                positions.push([
                    number(c[0], line)?,
                    number(c[1], line)?,
                    number(c[2], line)?,
                ]);
            }
            Some("f") => {
                pending.clear();
                for w in words {
                    let first = w.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| parse_error(format!("OBJ line {line}: face corner '{w}'")))?;
                    // Resolve relative indices against the vertices read so far.
                    let n = positions.len() as i64;
                    let index = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        n + i
                    } else {
                        return Err(parse_error(format!("OBJ line {line}: index 0")));
                    };
                    if index < 0 || (i < 0 && index >= n) {
                        return Err(parse_error(format!(
                            "OBJ line {line}: index {i} out of range"
                        )));
                    }
                    pending.push(index);
                }
                if pending.len() > MAX_POLYGON {
                    return Err(parse_error(format!("OBJ line {line}: polygon too large")));
                }
                faces.push((line, pending.clone()));
            }
            _ => {}
        }
    }
    let n = positions.len();
    for (line, face) in &faces {
        polygon.clear();
        for &i in face {
            if i as usize >= n || i > u32::MAX as i64 {
                return Err(parse_error(format!(
                    "OBJ line {line}: vertex {} out of range ({n} vertices)",
                    i + 1
                )));
            }
            polygon.push(i as u32);
        }
        push_fan(&mut triangles, &polygon);
    }
    TriangleMesh::new(positions, triangles).map_err(|e| parse_error(format!("OBJ: {e}")))
}

// ---------------------------------------------------------------------------------------------
// OFF

/// OFF (and its `C`, `N`, `ST`, `4`-less variants `COFF`, `NOFF`, `STOFF`…): a header keyword,
/// `V F E`, `V` vertex lines (first three numbers used, colours and normals ignored), `F`
/// face lines `n i₁ … iₙ [colour]`. `#` starts a comment. Binary OFF is refused.
fn parse_off(bytes: &[u8]) -> Result<TriangleMesh> {
    let text = std::str::from_utf8(bytes).map_err(|_| parse_error("OFF file is not UTF-8"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty());
    let (_, first) = lines.next().ok_or_else(|| parse_error("empty OFF file"))?;
    let mut words = first.split_whitespace();
    let keyword = words.next().unwrap_or("");
    let prefix = keyword
        .strip_suffix("OFF")
        .ok_or_else(|| parse_error(format!("not an OFF file (header '{keyword}')")))?;
    if !prefix.chars().all(|c| matches!(c, 'S' | 'T' | 'C' | 'N')) {
        return Err(parse_error(format!(
            "OFF variant '{keyword}' is not supported (3-D ST/C/N variants only)"
        )));
    }
    let rest: Vec<&str> = words.collect();
    if rest.first() == Some(&"BINARY") {
        return Err(parse_error("binary OFF is not supported"));
    }
    // The counts may follow the keyword on the same line.
    let counts: Vec<&str> = if rest.is_empty() {
        let (_, l) = lines
            .next()
            .ok_or_else(|| parse_error("OFF file has no counts"))?;
        l.split_whitespace().collect()
    } else {
        rest
    };
    let count = |w: Option<&&str>| -> Result<usize> {
        w.and_then(|w| w.parse().ok())
            .ok_or_else(|| parse_error("OFF counts line must be 'V F E'"))
    };
    let (nv, nf) = (count(counts.first())?, count(counts.get(1))?);
    // Each vertex or face takes at least a few bytes: refuse counts the file cannot hold.
    if nv.saturating_add(nf).saturating_mul(4) > bytes.len() {
        return Err(parse_error(format!(
            "OFF counts {nv} vertices and {nf} faces exceed the file's size"
        )));
    }
    let mut positions = Vec::with_capacity(nv);
    for _ in 0..nv {
        let (line, l) = lines
            .next()
            .ok_or_else(|| parse_error("OFF file ends in its vertices"))?;
        let c: Vec<f64> = l
            .split_whitespace()
            .take(3)
            .map(|w| w.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| parse_error(format!("OFF line {line}: bad vertex")))?;
        if c.len() < 3 {
            return Err(parse_error(format!(
                "OFF line {line}: a vertex needs x y z"
            )));
        }
        positions.push([c[0], c[1], c[2]]);
    }
    let mut triangles = Vec::with_capacity(nf.min(bytes.len() / 8));
    let mut polygon: Vec<u32> = Vec::new();
    for _ in 0..nf {
        let (line, l) = lines
            .next()
            .ok_or_else(|| parse_error("OFF file ends in its faces"))?;
        let mut w = l.split_whitespace();
        let bad = || parse_error(format!("OFF line {line}: bad face"));
        let k: usize = w.next().and_then(|v| v.parse().ok()).ok_or_else(bad)?;
        if k > MAX_POLYGON {
            return Err(bad());
        }
        polygon.clear();
        for _ in 0..k {
            let i: usize = w.next().and_then(|v| v.parse().ok()).ok_or_else(bad)?;
            if i >= nv {
                return Err(parse_error(format!(
                    "OFF line {line}: vertex {i} out of range ({nv} vertices)"
                )));
            }
            polygon.push(i as u32);
        }
        push_fan(&mut triangles, &polygon);
    }
    TriangleMesh::new(positions, triangles).map_err(|e| parse_error(format!("OFF: {e}")))
}

// ---------------------------------------------------------------------------------------------
// STL

/// STL through `stl_io` (ASCII or binary, detected by content), corners welded by exact
/// coordinates (f32 values, widened exactly to f64).
fn parse_stl(bytes: &[u8]) -> Result<TriangleMesh> {
    let mut cursor = std::io::Cursor::new(bytes);
    let reader =
        stl_io::create_stl_reader(&mut cursor).map_err(|e| parse_error(format!("STL: {e}")))?;
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    for triangle in reader {
        let triangle = triangle.map_err(|e| parse_error(format!("STL: {e}")))?;
        let mut t = [0u32; 3];
        for (k, v) in triangle.vertices.iter().enumerate() {
            // +0 and −0 are the same point.
            let key = v.0.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
            let next = positions.len() as u32;
            t[k] = *index.entry(key).or_insert_with(|| {
                positions.push(v.0.map(f64::from));
                next
            });
        }
        triangles.push(t);
        if triangles.len().is_multiple_of(1 << 16) {
            crate::context::check()?;
        }
    }
    TriangleMesh::new(positions, triangles).map_err(|e| parse_error(format!("STL: {e}")))
}

mod freesurfer;
#[cfg(test)]
mod tests;
