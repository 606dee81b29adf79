//! Mesh files. Writers: PLY (binary little-endian or ASCII, with per-vertex normals, colours
//! and named scalar properties that MeshLab and ParaView display), legacy VTK (the same as
//! point data, for VTK, ParaView and pyvista), OBJ and OFF. Readers
//! ([`read_mesh`]): PLY, OBJ, OFF, STL and FreeSurfer surfaces, into a
//! [`TriangleMesh`](crate::mesh::TriangleMesh).

mod read;

pub use read::{parse_mesh, read_mesh};

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Optional per-vertex data written alongside positions.
#[derive(Clone, Debug, Default)]
pub struct VertexAttributes<'a> {
    /// Unit normals (`nx ny nz` in PLY, `vn` in OBJ).
    pub normals: Option<&'a [[f64; 3]]>,
    /// RGB colours (`red green blue` as `uchar` in PLY).
    pub colors: Option<&'a [[u8; 3]]>,
    /// Named scalar properties (`float` in PLY); MeshLab shows a property named `quality` as
    /// per-vertex quality.
    pub scalars: Vec<(&'a str, &'a [f64])>,
    /// The PLY header's comment line (default: the dual mesh's).
    pub comment: Option<&'a str>,
}

/// PLY encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `binary_little_endian 1.0` (compact, exact doubles for positions).
    Binary,
    /// `ascii 1.0` (positions printed with round-trip precision).
    Ascii,
}

/// Mesh file formats, chosen by extension in [`write_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Stanford PLY.
    Ply(PlyEncoding),
    /// Wavefront OBJ.
    Obj,
    /// Object File Format.
    Off,
    /// STL, ASCII or binary (read only: it carries no per-vertex values).
    Stl,
    /// FreeSurfer's binary triangle surface (`lh.white`, `rh.pial`, …; read only), recognised
    /// by its magic bytes rather than a name; coordinates in millimetres (surface RAS).
    FreeSurfer,
    /// Legacy VTK polydata, ASCII (write only): normals, colours and scalars as point data.
    Vtk,
}

impl MeshFormat {
    /// The format named by a path's extension (`.ply`, `.obj`, `.off`, `.stl`, `.vtk`; PLY is
    /// written binary).
    pub fn from_path(path: &Path) -> Result<MeshFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("ply") => Ok(MeshFormat::Ply(PlyEncoding::Binary)),
            Some("obj") => Ok(MeshFormat::Obj),
            Some("off") => Ok(MeshFormat::Off),
            Some("stl") => Ok(MeshFormat::Stl),
            Some("vtk") => Ok(MeshFormat::Vtk),
            _ => Err(Error::InvalidArgument(format!(
                "unknown mesh format for '{}' (use .ply, .obj, .off, .stl or .vtk)",
                path.display()
            ))),
        }
    }
}

fn check_attributes(n: usize, attrs: &VertexAttributes) -> Result<()> {
    let bad = |what: &str, len: usize| {
        Err(Error::InvalidArgument(format!(
            "{what} has {len} entries for {n} vertices"
        )))
    };
    if let Some(v) = attrs.normals.filter(|v| v.len() != n) {
        return bad("normals", v.len());
    }
    if let Some(v) = attrs.colors.filter(|v| v.len() != n) {
        return bad("colors", v.len());
    }
    for (name, v) in &attrs.scalars {
        if v.len() != n {
            return bad(name, v.len());
        }
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(Error::InvalidArgument(format!(
                "scalar name '{name}' must be non-empty ASCII letters, digits or '_'"
            )));
        }
    }
    Ok(())
}

fn check_triangles(n: usize, triangles: &[[u32; 3]]) -> Result<()> {
    match triangles.iter().flatten().find(|&&v| v as usize >= n) {
        Some(v) => Err(Error::InvalidArgument(format!(
            "triangle index {v} out of range for {n} vertices"
        ))),
        None => Ok(()),
    }
}

/// Writes a PLY mesh to `out`.
pub fn write_ply(
    out: &mut impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    attrs: &VertexAttributes,
    encoding: PlyEncoding,
) -> Result<()> {
    let n = positions.len();
    check_attributes(n, attrs)?;
    check_triangles(n, triangles)?;
    let io = |e| Error::io("writing PLY", e);
    let mut header = String::from("ply\n");
    header += match encoding {
        PlyEncoding::Binary => "format binary_little_endian 1.0\n",
        PlyEncoding::Ascii => "format ascii 1.0\n",
    };
    let comment = attrs
        .comment
        .unwrap_or("digilap dual mesh: vertices are surfel centroids");
    if comment.contains(['\n', '\r']) {
        return Err(Error::InvalidArgument("a PLY comment is one line".into()));
    }
    header += &format!("comment {comment}\n");
    header +=
        &format!("element vertex {n}\nproperty double x\nproperty double y\nproperty double z\n");
    if attrs.normals.is_some() {
        header += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if attrs.colors.is_some() {
        header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    for (name, _) in &attrs.scalars {
        header += &format!("property float {name}\n");
    }
    header += &format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        triangles.len()
    );
    out.write_all(header.as_bytes()).map_err(io)?;
    match encoding {
        PlyEncoding::Binary => {
            let mut buf = Vec::with_capacity(64);
            for i in 0..n {
                buf.clear();
                for c in positions[i] {
                    buf.extend_from_slice(&c.to_le_bytes());
                }
                if let Some(nr) = attrs.normals {
                    for c in nr[i] {
                        buf.extend_from_slice(&(c as f32).to_le_bytes());
                    }
                }
                if let Some(col) = attrs.colors {
                    buf.extend_from_slice(&col[i]);
                }
                for (_, s) in &attrs.scalars {
                    buf.extend_from_slice(&(s[i] as f32).to_le_bytes());
                }
                out.write_all(&buf).map_err(io)?;
            }
            for t in triangles {
                buf.clear();
                buf.push(3u8);
                for v in t {
                    buf.extend_from_slice(&(*v as i32).to_le_bytes());
                }
                out.write_all(&buf).map_err(io)?;
            }
        }
        PlyEncoding::Ascii => {
            for i in 0..n {
                let p = positions[i];
                let mut line = format!("{:?} {:?} {:?}", p[0], p[1], p[2]);
                if let Some(nr) = attrs.normals {
                    let v = nr[i];
                    line += &format!(" {} {} {}", v[0] as f32, v[1] as f32, v[2] as f32);
                }
                if let Some(col) = attrs.colors {
                    let c = col[i];
                    line += &format!(" {} {} {}", c[0], c[1], c[2]);
                }
                for (_, s) in &attrs.scalars {
                    line += &format!(" {}", s[i] as f32);
                }
                writeln!(out, "{line}").map_err(io)?;
            }
            for t in triangles {
                writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).map_err(io)?;
            }
        }
    }
    Ok(())
}

/// Writes a Wavefront OBJ mesh (1-based indices; normals as `vn`, referenced per corner).
pub fn write_obj(
    out: &mut impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    normals: Option<&[[f64; 3]]>,
) -> Result<()> {
    let n = positions.len();
    check_attributes(
        n,
        &VertexAttributes {
            normals,
            ..Default::default()
        },
    )?;
    check_triangles(n, triangles)?;
    let io = |e| Error::io("writing OBJ", e);
    writeln!(out, "# digilap dual mesh: vertices are surfel centroids").map_err(io)?;
    for p in positions {
        writeln!(out, "v {:?} {:?} {:?}", p[0], p[1], p[2]).map_err(io)?;
    }
    if let Some(nr) = normals {
        for v in nr {
            writeln!(out, "vn {} {} {}", v[0], v[1], v[2]).map_err(io)?;
        }
    }
    for t in triangles {
        let [a, b, c] = t.map(|v| v + 1);
        if normals.is_some() {
            writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}").map_err(io)?;
        } else {
            writeln!(out, "f {a} {b} {c}").map_err(io)?;
        }
    }
    Ok(())
}

/// Writes an OFF mesh.
pub fn write_off(
    out: &mut impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> Result<()> {
    check_triangles(positions.len(), triangles)?;
    let io = |e| Error::io("writing OFF", e);
    writeln!(out, "OFF\n{} {} 0", positions.len(), triangles.len()).map_err(io)?;
    for p in positions {
        writeln!(out, "{:?} {:?} {:?}", p[0], p[1], p[2]).map_err(io)?;
    }
    for t in triangles {
        writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).map_err(io)?;
    }
    Ok(())
}

/// Writes a legacy VTK (`# vtk DataFile Version 3.0`, ASCII) polydata: the triangles as
/// `POLYGONS`, the normals as `NORMALS`, the colours as `COLOR_SCALARS` (in 0…1) and each
/// scalar as `SCALARS name double` point data. Values print with round-trip precision.
pub fn write_vtk(
    out: &mut impl Write,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    attrs: &VertexAttributes,
) -> Result<()> {
    let n = positions.len();
    check_attributes(n, attrs)?;
    check_triangles(n, triangles)?;
    let io = |e| Error::io("writing VTK", e);
    let title = attrs.comment.unwrap_or("digilap mesh");
    if title.contains(['\n', '\r']) {
        return Err(Error::InvalidArgument("a VTK title is one line".into()));
    }
    writeln!(
        out,
        "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA"
    )
    .map_err(io)?;
    writeln!(out, "POINTS {n} double").map_err(io)?;
    for p in positions {
        writeln!(out, "{:?} {:?} {:?}", p[0], p[1], p[2]).map_err(io)?;
    }
    let m = triangles.len();
    writeln!(out, "POLYGONS {m} {}", 4 * m).map_err(io)?;
    for t in triangles {
        writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).map_err(io)?;
    }
    if attrs.normals.is_none() && attrs.colors.is_none() && attrs.scalars.is_empty() {
        return Ok(());
    }
    writeln!(out, "POINT_DATA {n}").map_err(io)?;
    if let Some(normals) = attrs.normals {
        writeln!(out, "NORMALS normals double").map_err(io)?;
        for v in normals {
            writeln!(out, "{:?} {:?} {:?}", v[0], v[1], v[2]).map_err(io)?;
        }
    }
    if let Some(colors) = attrs.colors {
        writeln!(out, "COLOR_SCALARS colors 3").map_err(io)?;
        for c in colors {
            let [r, g, b] = c.map(|v| f64::from(v) / 255.0);
            writeln!(out, "{r:?} {g:?} {b:?}").map_err(io)?;
        }
    }
    for (name, values) in &attrs.scalars {
        writeln!(out, "SCALARS {name} double 1\nLOOKUP_TABLE default").map_err(io)?;
        for v in values.iter() {
            writeln!(out, "{v:?}").map_err(io)?;
        }
    }
    Ok(())
}

/// Writes a mesh to `path` in `format` (buffered). PLY and VTK keep every attribute; OBJ keeps
/// normals; OFF keeps geometry only.
pub fn write_mesh(
    path: &Path,
    format: MeshFormat,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    attrs: &VertexAttributes,
) -> Result<()> {
    if matches!(format, MeshFormat::Stl | MeshFormat::FreeSurfer) {
        return Err(Error::InvalidArgument(format!(
            "'{}': {format:?} is read only (write .ply, .vtk, .obj or .off)",
            path.display()
        )));
    }
    let file = std::fs::File::create(path).map_err(|e| Error::io(path.display(), e))?;
    let mut w = std::io::BufWriter::new(file);
    match format {
        MeshFormat::Ply(enc) => write_ply(&mut w, positions, triangles, attrs, enc)?,
        MeshFormat::Obj => write_obj(&mut w, positions, triangles, attrs.normals)?,
        MeshFormat::Off => write_off(&mut w, positions, triangles)?,
        MeshFormat::Vtk => write_vtk(&mut w, positions, triangles, attrs)?,
        MeshFormat::Stl | MeshFormat::FreeSurfer => {} // refused above, before creating the file
    }
    w.flush().map_err(|e| Error::io(path.display(), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.5, 0.25]];

    #[test]
    fn binary_ply_layout_is_exact() {
        let mut out = Vec::new();
        let q = [1.0, 2.0, 3.0];
        let colors = [[255u8, 0, 0]; 3];
        let attrs = VertexAttributes {
            normals: None,
            colors: Some(&colors),
            scalars: vec![("quality", &q)],
            comment: None,
        };
        write_ply(&mut out, &TRI, &[[0, 1, 2]], &attrs, PlyEncoding::Binary).unwrap();
        let end = b"end_header\n";
        let pos = out.windows(end.len()).position(|w| w == end).unwrap() + end.len();
        let body = &out[pos..];
        assert_eq!(body.len(), 3 * (24 + 3 + 4) + 1 + 12);
        let y2 = f64::from_le_bytes(body[2 * 31 + 8..2 * 31 + 16].try_into().unwrap());
        assert_eq!(y2, 0.5);
        let q1 = f32::from_le_bytes(body[31 + 27..31 + 31].try_into().unwrap());
        assert_eq!(q1, 2.0);
        let header = std::str::from_utf8(&out[..pos]).unwrap();
        assert!(header.contains("property float quality\n"));
        assert!(header.contains("element face 1\n"));
    }

    #[test]
    fn ascii_formats_round_trip_positions() {
        let mut ply = Vec::new();
        write_ply(
            &mut ply,
            &TRI,
            &[[0, 1, 2]],
            &VertexAttributes::default(),
            PlyEncoding::Ascii,
        )
        .unwrap();
        let text = String::from_utf8(ply).unwrap();
        assert!(text.ends_with("0.0 0.5 0.25\n3 0 1 2\n"));
        let mut off = Vec::new();
        write_off(&mut off, &TRI, &[[0, 1, 2]]).unwrap();
        assert!(String::from_utf8(off).unwrap().starts_with("OFF\n3 1 0\n"));
        let mut obj = Vec::new();
        write_obj(&mut obj, &TRI, &[[0, 1, 2]], None).unwrap();
        assert!(String::from_utf8(obj).unwrap().contains("\nf 1 2 3\n"));
    }

    #[test]
    fn vtk_point_data_holds_every_attribute() {
        let normals = [[0.0, 0.0, 1.0]; 3];
        let colors = [[255u8, 0, 51]; 3];
        let hks = [0.5, 1.0 / 3.0, 2.0];
        let attrs = VertexAttributes {
            normals: Some(&normals),
            colors: Some(&colors),
            scalars: vec![("hks_000", &hks)],
            comment: Some("a triangle"),
        };
        let mut out = Vec::new();
        write_vtk(&mut out, &TRI, &[[0, 1, 2]], &attrs).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[..5],
            [
                "# vtk DataFile Version 3.0",
                "a triangle",
                "ASCII",
                "DATASET POLYDATA",
                "POINTS 3 double"
            ]
        );
        assert_eq!(lines[7], "0.0 0.5 0.25");
        assert_eq!(lines[8..10], ["POLYGONS 1 4", "3 0 1 2"]);
        assert_eq!(lines[10], "POINT_DATA 3");
        assert_eq!(lines[11], "NORMALS normals double");
        assert_eq!(lines[15], "COLOR_SCALARS colors 3");
        assert_eq!(lines[16], "1.0 0.0 0.2");
        assert_eq!(
            lines[19..21],
            ["SCALARS hks_000 double 1", "LOOKUP_TABLE default"]
        );
        // Round-trip precision.
        assert_eq!(lines[22].parse::<f64>().unwrap(), 1.0 / 3.0);
        assert_eq!(lines.len(), 24);
        // Geometry only: no POINT_DATA section.
        let mut bare = Vec::new();
        write_vtk(&mut bare, &TRI, &[[0, 1, 2]], &VertexAttributes::default()).unwrap();
        assert!(!String::from_utf8(bare).unwrap().contains("POINT_DATA"));
        let bad = VertexAttributes {
            scalars: vec![("hks", &hks[..2])],
            ..VertexAttributes::default()
        };
        assert!(write_vtk(&mut Vec::new(), &TRI, &[[0, 1, 2]], &bad).is_err());
    }

    #[test]
    fn wrong_lengths_and_indices_are_rejected() {
        let short = [1.0];
        let attrs = VertexAttributes {
            scalars: vec![("q", &short)],
            ..Default::default()
        };
        let mut out = Vec::new();
        assert!(write_ply(&mut out, &TRI, &[[0, 1, 2]], &attrs, PlyEncoding::Binary).is_err());
        assert!(write_off(&mut out, &TRI, &[[0, 1, 3]]).is_err());
    }
}
