use super::*;
use crate::mesh_io::{write_obj, write_off, write_ply, PlyEncoding, VertexAttributes};

fn square() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    (
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.5],
            [0.0, 1.0, -0.25],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
}

#[test]
fn writers_and_readers_round_trip_exactly() {
    let (p, t) = square();
    let q = [1.0, 2.0, 3.0, 4.0];
    let attrs = VertexAttributes {
        scalars: vec![("quality", &q)],
        ..Default::default()
    };
    for enc in [PlyEncoding::Binary, PlyEncoding::Ascii] {
        let mut out = Vec::new();
        write_ply(&mut out, &p, &t, &attrs, enc).unwrap();
        let m = parse_ply(&out).unwrap();
        assert_eq!((m.positions(), m.triangles()), (&p[..], &t[..]));
    }
    let mut out = Vec::new();
    write_obj(&mut out, &p, &t, Some(&[[0.0, 0.0, 1.0]; 4])).unwrap();
    let m = parse_obj(&out).unwrap();
    assert_eq!((m.positions(), m.triangles()), (&p[..], &t[..]));
    let mut out = Vec::new();
    write_off(&mut out, &p, &t).unwrap();
    let m = parse_off(&out).unwrap();
    assert_eq!((m.positions(), m.triangles()), (&p[..], &t[..]));
}

#[test]
fn big_endian_ply_with_extra_properties_and_quads() {
    let mut f = b"ply\nformat binary_big_endian 1.0\ncomment x\nelement vertex 4\n\
        property float x\nproperty uchar red\nproperty float y\nproperty float z\n\
        element face 1\nproperty uchar flags\nproperty list uchar uint vertex_indices\n\
        element edge 1\nproperty int a\nend_header\n"
        .to_vec();
    for (x, y, z) in [
        (0.0f32, 0.0f32, 0.0f32),
        (1.0, 0.0, 0.0),
        (1.0, 1.0, 0.0),
        (0.0, 1.0, 0.0),
    ] {
        f.extend(x.to_be_bytes());
        f.push(200);
        f.extend(y.to_be_bytes());
        f.extend(z.to_be_bytes());
    }
    f.push(7);
    f.push(4);
    for i in 0u32..4 {
        f.extend(i.to_be_bytes());
    }
    f.extend(5i32.to_be_bytes());
    let m = parse_ply(&f).unwrap();
    assert_eq!(m.positions()[2], [1.0, 1.0, 0.0]);
    assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    // Truncated, absurd counts, bad indices: errors, not panics or huge allocations.
    assert!(parse_ply(&f[..f.len() - 3]).is_err());
    let huge = String::from_utf8_lossy(&f).replace("vertex 4", "vertex 4000000000");
    assert!(parse_ply(huge.as_bytes()).is_err());
    let mut bad = f.clone();
    let n = bad.len();
    bad[n - 8] = 9; // an index far out of range
    assert!(parse_ply(&bad).is_err());
}

#[test]
fn obj_and_off_variants() {
    let obj =
        b"# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\ng a\nf 1/1/1 2//1 3\nv 0 1 0\nf -4 -2 -1\n";
    let m = parse_obj(obj).unwrap();
    assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    assert!(parse_obj(b"v 0 0 0\nf 1 2 3\n").is_err());
    assert!(parse_obj(b"v 0 0\n").is_err());
    let off = b"COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2 9 9 9\n";
    assert_eq!(parse_off(off).unwrap().triangle_count(), 1);
    assert!(parse_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n").is_err());
    assert!(parse_off(b"OFF\n99999999 1 0\n").is_err());
    assert!(parse_off(b"4OFF\n").is_err());
}

#[test]
fn stl_ascii_and_binary_weld_corners() {
    let ascii =
        b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
        endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\n\
        vertex -0 1 0\nendloop\nendfacet\nendsolid s\n";
    let m = parse_stl(ascii).unwrap();
    assert_eq!(m.vertex_count(), 4);
    assert_eq!(m.triangles(), &[[0, 1, 2], [1, 3, 2]]);
    let mut bin = vec![0u8; 80];
    bin.extend(2u32.to_le_bytes());
    for tri in [
        [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ] {
        bin.extend([0u8; 12]);
        for v in tri {
            for c in v {
                bin.extend(c.to_le_bytes());
            }
        }
        bin.extend([0u8; 2]);
    }
    let b = parse_stl(&bin).unwrap();
    assert_eq!(
        (b.positions(), b.triangles()),
        (m.positions(), m.triangles())
    );
    assert!(parse_stl(&bin[..bin.len() - 1]).is_err());
}

/// A FreeSurfer triangle surface as `mris_convert` writes it (big-endian, two header lines).
fn freesurfer_bytes(p: &[[f64; 3]], t: &[[u32; 3]]) -> Vec<u8> {
    let mut b = vec![0xFF, 0xFF, 0xFE];
    b.extend_from_slice(b"created by digilap on today\n\n");
    b.extend_from_slice(&(p.len() as i32).to_be_bytes());
    b.extend_from_slice(&(t.len() as i32).to_be_bytes());
    for c in p.iter().flatten() {
        b.extend_from_slice(&(*c as f32).to_be_bytes());
    }
    for v in t.iter().flatten() {
        b.extend_from_slice(&(*v as i32).to_be_bytes());
    }
    // A trailing tag, as recon-all writes (volume geometry): ignored.
    b.extend_from_slice(&[0, 0, 0, 20, 0, 0, 0, 1]);
    b
}

#[test]
fn freesurfer_surfaces_are_read_by_their_magic_and_bad_ones_refused() {
    let (p, t) = square();
    let bytes = freesurfer_bytes(&p, &t);
    let m = parse_mesh(&bytes, MeshFormat::FreeSurfer).unwrap();
    assert_eq!((m.positions(), m.triangles()), (&p[..], &t[..]));
    // No extension: recognised by the magic, whatever the name.
    let dir = std::env::temp_dir().join(format!("digilap-fs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("lh.white");
    std::fs::write(&path, &bytes).unwrap();
    let m = read_mesh(&path).unwrap();
    assert_eq!(m.triangles(), &t[..]);
    std::fs::remove_dir_all(&dir).unwrap();

    let fails = |b: &[u8], needle: &str| {
        let e = parse_mesh(b, MeshFormat::FreeSurfer)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    };
    // Every truncation is an error, never a panic.
    let body = bytes.len() - 8;
    for cut in 0..body {
        assert!(
            parse_mesh(&bytes[..cut], MeshFormat::FreeSurfer).is_err(),
            "{cut}"
        );
    }
    let mut quad = bytes.clone();
    quad[2] = 0xFF;
    fails(&quad, "quad");
    let mut other = bytes.clone();
    other[0] = b'p';
    fails(&other, "magic");
    // Index out of range: the last triangle's last corner set to 4 (of 4 vertices).
    let mut bad = bytes.clone();
    bad[body - 4..body].copy_from_slice(&4i32.to_be_bytes());
    fails(&bad, "out of range");
    // Counts larger than the file: refused before any allocation.
    let mut huge = bytes.clone();
    let at = 3 + b"created by digilap on today\n\n".len();
    huge[at..at + 4].copy_from_slice(&i32::MAX.to_be_bytes());
    fails(&huge, "need");
    let mut negative = bytes;
    negative[at + 4..at + 8].copy_from_slice(&(-1i32).to_be_bytes());
    fails(&negative, "triangles");
}
