//! Meshes out (PLY, OBJ, OFF with MeshLab's quality, colours and normals) and in.

use super::*;

#[test]
fn export_writes_each_format() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["ply", "obj", "off"] {
        let path = dir.path().join(format!("sphere.{ext}"));
        let p = path.to_str().unwrap();
        let v = json(&[
            "export", "--shape", "sphere", "--h", "0.2", "--out", p, "--json",
        ]);
        assert_eq!(
            v["vertices"],
            json(&["surface", "--shape", "sphere", "--h", "0.2", "--json"])["surfels"]
        );
        // The file holds the sphere's 438 vertices and 872 triangles in its own format.
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        match ext {
            "ply" => assert!(
                text.contains("element vertex 438\n") && text.contains("element face 872\n"),
                "{ext}"
            ),
            "obj" => {
                assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 438);
                assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 872);
            }
            _ => assert!(text.starts_with("OFF\n438 872 "), "{ext}"),
        }
    }
    let path = dir.path().join("a.ply");
    json(&[
        "export",
        "--shape",
        "sphere",
        "--out",
        path.to_str().unwrap(),
        "--ascii",
        "--json",
    ]);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("ply\nformat ascii 1.0\n"));
    assert!(text.contains("property float component\n"));
}

/// An ASCII PLY's vertex properties (names) and rows.
fn read_ascii_ply(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (header, body) = text.split_once("end_header\n").unwrap();
    let mut names = Vec::new();
    let mut count = 0;
    let mut in_vertex = false;
    for line in header.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["element", "vertex", n] => {
                in_vertex = true;
                count = n.parse().unwrap();
            }
            ["element", ..] => in_vertex = false,
            ["property", _, name] if in_vertex => names.push(name.to_string()),
            _ => {}
        }
    }
    let rows = body
        .lines()
        .take(count)
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect();
    (names, rows)
}

#[test]
fn export_writes_meshlab_quality_colours_and_normals() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.ply");
    let p = path.to_str().unwrap();
    let v = json(&[
        "export",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--out",
        p,
        "--ascii",
        "--normals",
        "exact",
        "--measure",
        "exact",
        "--scalar",
        "laplacian:z",
        "--scalar",
        "geodesic",
        "--scalar",
        "mu",
        "--quality",
        "laplacian",
        "--colormap",
        "blue-white-red",
        "--json",
    ]);
    assert_eq!(v["vertices"], 1854);
    assert_eq!(v["quality"], "laplacian");
    assert_eq!(v["colormap"], "blue-white-red");
    let (names, rows) = read_ascii_ply(&path);
    let col = |n: &str| {
        names
            .iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    for n in [
        "nx",
        "ny",
        "nz",
        "red",
        "green",
        "blue",
        "laplacian",
        "geodesic",
        "mu",
    ] {
        col(n);
    }
    assert_eq!(rows.len(), 1854);
    let (x, nx, red, blue) = (col("x"), col("nx"), col("red"), col("blue"));
    let (q, lap, geo, mu) = (col("quality"), col("laplacian"), col("geodesic"), col("mu"));
    let mut area = 0.0;
    let mut err2 = 0.0;
    let mut ref2 = 0.0;
    for r in &rows {
        // Exact normals are the radial direction (float precision in the file).
        let p = [r[x], r[x + 1], r[x + 2]];
        let len = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let dot: f64 = (0..3).map(|a| r[nx + a] * p[a] / len).sum();
        assert!(dot > 0.999, "normal {dot}");
        assert_eq!(r[q], r[lap]);
        // Δz = −2z on the unit sphere; blue-white-red is symmetric about 0: L z < 0 (bottom
        // half… top half) is blue, > 0 red.
        err2 += (r[lap] + 2.0 * p[2] / len).powi(2);
        ref2 += (2.0 * p[2] / len).powi(2);
        if r[lap] < -1.0 {
            assert!(r[blue] > r[red], "{r:?}");
        } else if r[lap] > 1.0 {
            assert!(r[red] > r[blue], "{r:?}");
        }
        assert!(r[geo] >= 0.0 && r[geo] < 3.6);
        area += r[mu];
    }
    assert!((err2 / ref2).sqrt() < 0.25, "{}", (err2 / ref2).sqrt());
    assert!((area - 4.0 * std::f64::consts::PI).abs() < 0.02 * 4.0 * std::f64::consts::PI);
    // The source (default: the surfel of largest z) is the closest point of the geodesic field.
    let top = rows
        .iter()
        .max_by(|a, b| a[x + 2].total_cmp(&b[x + 2]))
        .unwrap();
    let nearest = rows
        .iter()
        .min_by(|a, b| a[geo].total_cmp(&b[geo]))
        .unwrap();
    assert_eq!(top[x + 2], nearest[x + 2]);

    // Heat diffusion conserves μ-mass; colours span the requested range.
    let v = json(&[
        "export",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--out",
        p,
        "--ascii",
        "--measure",
        "exact",
        "--scalar",
        "heat",
        "--scalar",
        "mu",
        "--tau",
        "0.05",
        "--range",
        "0,10",
        "--json",
    ]);
    assert_eq!(v["quality"], "heat");
    assert_eq!(v["color_range"], serde_json::json!([0.0, 10.0]));
    let (names, rows) = read_ascii_ply(&path);
    let heat = names.iter().position(|n| n == "heat").unwrap();
    let mu = names.iter().position(|n| n == "mu").unwrap();
    let mass: f64 = rows.iter().map(|r| r[heat] * r[mu]).sum();
    assert!((mass - 1.0).abs() < 1e-6, "{mass}");

    // Bad specs are errors.
    for bad in [
        vec!["--scalar", "nope"],
        vec!["--scalar", "mu", "--scalar", "mu"],
        vec!["--scalar", "mu", "--quality", "heat"],
        vec!["--scalar", "mu", "--range", "1,0"],
        vec!["--scalar", "laplacian"],
        vec!["--scalar", "geodesic", "--source", "1,2"],
    ] {
        let mut args = vec!["export", "--shape", "sphere", "--h", "0.2", "--out", p];
        args.extend(bad.iter());
        let out = digilap(&args);
        assert!(!out.status.success(), "{bad:?}");
        assert!(!out.stderr.is_empty());
    }
}

#[test]
fn meshes_go_in_and_values_come_back_on_their_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    // A caller's mesh: the dual mesh of the unit sphere, as OBJ and binary PLY.
    for name in ["input.obj", "input.ply"] {
        json(&[
            "export",
            "--shape",
            "sphere",
            "--h",
            "0.1",
            "--out",
            &path(name),
            "--json",
        ]);
    }
    let surface = json(&[
        "surface",
        "--mesh",
        &path("input.obj"),
        "--resolution",
        "20",
        "--json",
    ]);
    assert_eq!(surface["euler"], 2);
    assert_eq!(surface["components"], 1);
    // --h gives the voxel size instead; both files hold the same mesh.
    let [by_h, obj_h] = ["input.ply", "input.obj"]
        .map(|f| json(&["surface", "--mesh", &path(f), "--h", "0.1", "--json"]));
    assert_eq!(by_h["surfels"], obj_h["surfels"]);
    assert_eq!(by_h["euler"], 2);
    let v = json(&[
        "export",
        "--mesh",
        &path("input.ply"),
        "--resolution",
        "24",
        "--scalar",
        "f:z",
        "--on-input",
        &path("back.ply"),
        "--out",
        &path("digital.ply"),
        "--json",
    ]);
    assert_eq!(v["on_input"]["vertices"], 1854);
    let back = digilap::mesh_io::read_mesh(std::path::Path::new(&path("back.ply"))).unwrap();
    let input = digilap::mesh_io::read_mesh(std::path::Path::new(&path("input.ply"))).unwrap();
    assert_eq!(back, input);
    let header = std::fs::read(path("back.ply")).unwrap();
    let text = String::from_utf8_lossy(&header[..600.min(header.len())]);
    assert!(text.contains("property float quality"), "{text}");
    // Errors: --on-input without a mesh, a malformed mesh, --resolution without a mesh.
    std::fs::write(path("bad.off"), "OFF\n3 1 0\n0 0 0\n").unwrap();
    for args in [
        vec![
            "export",
            "--shape",
            "sphere",
            "--on-input",
            "x.ply",
            "--out",
            "y.ply",
        ],
        vec!["surface", "--mesh", &path("bad.off")],
        vec!["surface", "--shape", "sphere", "--resolution", "8"],
    ] {
        let out = digilap(&args);
        assert!(!out.status.success(), "{args:?}");
        assert!(!out.stderr.is_empty());
    }
}
