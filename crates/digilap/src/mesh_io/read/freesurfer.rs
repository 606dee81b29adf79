//! FreeSurfer's binary triangle surface (`lh.white`, `rh.pial`, `lh.sphere`, …): the files
//! `recon-all` and FastSurfer write, with no extension to name them, recognised by their magic.
//!
//! Layout (all big-endian): the 3-byte magic `FF FF FE`, a "created by …" line and an empty
//! line (each ending in `\n`), `vnum` and `fnum` (`i32`), `vnum` vertices as `x y z` (`f32`,
//! millimetres in FreeSurfer's surface RAS, i.e. tkregister space), `fnum` triangles as three
//! `i32` vertex indices. Tags that may follow (volume geometry, command lines) are ignored.
//! The older quad formats (magic `FF FF FF` and `FF FF FD`) are refused with a message.

use super::parse_error;
use crate::error::Result;
use crate::mesh::TriangleMesh;

/// Magic of a triangle surface.
pub(super) const TRIANGLE_MAGIC: [u8; 3] = [0xFF, 0xFF, 0xFE];
/// Magics of the quad surfaces (old and new).
const QUAD_MAGICS: [[u8; 3]; 2] = [[0xFF, 0xFF, 0xFF], [0xFF, 0xFF, 0xFD]];
/// Longest "created by" line accepted.
const MAX_STAMP: usize = 1 << 16;

/// Whether `bytes` start like a FreeSurfer surface (triangle or quad).
pub(super) fn looks_like_freesurfer(bytes: &[u8]) -> bool {
    bytes.len() >= 3
        && (bytes[..3] == TRIANGLE_MAGIC || QUAD_MAGICS.iter().any(|m| bytes[..3] == *m))
}

fn be_i32(b: &[u8]) -> i32 {
    i32::from_be_bytes([b[0], b[1], b[2], b[3]])
}

/// Parses a FreeSurfer triangle surface; vertex `i` is the file's `i`-th vertex.
pub(super) fn parse_freesurfer(bytes: &[u8]) -> Result<TriangleMesh> {
    if bytes.len() < 3 {
        return Err(parse_error(
            "FreeSurfer surface: file shorter than its magic",
        ));
    }
    if QUAD_MAGICS.iter().any(|m| bytes[..3] == *m) {
        return Err(parse_error(
            "FreeSurfer quad surface (an old format): convert it with `mris_convert` to a \
             triangle surface",
        ));
    }
    if bytes[..3] != TRIANGLE_MAGIC {
        return Err(parse_error(
            "not a FreeSurfer surface (magic is not FF FF FE)",
        ));
    }
    // Two '\n'-terminated lines: the creation stamp and an empty one.
    let mut at = 3;
    for which in ["creation line", "blank line after the creation line"] {
        let line_end = bytes[at..]
            .iter()
            .take(MAX_STAMP)
            .position(|&b| b == b'\n')
            .ok_or_else(|| parse_error(format!("FreeSurfer surface: no end to its {which}")))?;
        at += line_end + 1;
    }
    let counts = bytes
        .get(at..at + 8)
        .ok_or_else(|| parse_error("FreeSurfer surface: file ends before its counts"))?;
    let (vnum, fnum) = (be_i32(counts), be_i32(&counts[4..]));
    at += 8;
    if vnum < 3 || fnum < 1 {
        return Err(parse_error(format!(
            "FreeSurfer surface: {vnum} vertices and {fnum} triangles (need at least 3 and 1)"
        )));
    }
    let (nv, nf) = (vnum as usize, fnum as usize);
    // Sizes from the header never allocate beyond what the file holds.
    let need = (nv as u64) * 12 + (nf as u64) * 12;
    if need > (bytes.len() - at) as u64 {
        return Err(parse_error(format!(
            "FreeSurfer surface: {nv} vertices and {nf} triangles need {need} bytes, the file \
             has {} after its header",
            bytes.len() - at
        )));
    }
    let vertex_bytes = &bytes[at..at + nv * 12];
    let positions: Vec<[f64; 3]> = vertex_bytes
        .chunks_exact(12)
        .map(|c| {
            let f = |k: usize| f32::from_be_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]) as f64;
            [f(0), f(4), f(8)]
        })
        .collect();
    at += nv * 12;
    let mut triangles = Vec::with_capacity(nf);
    for (t, c) in bytes[at..at + nf * 12].chunks_exact(12).enumerate() {
        let mut tri = [0u32; 3];
        for (k, corner) in tri.iter_mut().enumerate() {
            let v = be_i32(&c[4 * k..]);
            if v < 0 || v >= vnum {
                return Err(parse_error(format!(
                    "FreeSurfer surface: triangle {t} has vertex {v}, out of range ({nv} vertices)"
                )));
            }
            *corner = v as u32;
        }
        triangles.push(tri);
    }
    TriangleMesh::new(positions, triangles)
        .map_err(|e| parse_error(format!("FreeSurfer surface: {e}")))
}
