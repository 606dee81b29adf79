//! The command line: JSON contract and error handling.

use std::process::Command;

/// The repository root: the command runs there, as a user following the README does (the
/// default inputs are paths under `data/`).
fn repository_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn digilap(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_digilap"))
        .current_dir(repository_root())
        .args(args)
        .output()
        .expect("run digilap")
}

/// Width and height of a PNG file (from its IHDR chunk), after checking the signature.
fn png_size(path: impl AsRef<std::path::Path>) -> (u32, u32) {
    let bytes = std::fs::read(path.as_ref()).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{:?}", path.as_ref());
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = digilap(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.trim().lines().count(),
        1,
        "exactly one JSON object: {text}"
    );
    serde_json::from_str(&text).unwrap()
}

#[test]
fn surface_json_has_the_documented_keys() {
    let v = json(&["surface", "--shape", "sphere", "--h", "0.1", "--json"]);
    assert_eq!(v["surfels"], 1854);
    assert_eq!(v["euler"], 2);
    assert_eq!(v["components"], 1);
    assert_eq!(v["dual_vertices"], 1854);
    for key in ["linels", "pointels", "dual_faces"] {
        assert!(v[key].as_u64().unwrap() > 0, "{key}");
    }
    let t = json(&[
        "surface",
        "--shape",
        "torus:R=1,r=0.4",
        "--h",
        "0.05",
        "--json",
    ]);
    assert_eq!(t["euler"], 0);
    let vol = format!("{}/../../data/bunny-64.vol", env!("CARGO_MANIFEST_DIR"));
    let b = json(&[
        "surface",
        "--vol",
        &vol,
        "--json",
        "--adjacency",
        "exterior",
    ]);
    assert_eq!(b["surfels"], 13236);
}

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
fn bad_input_is_a_message_and_a_nonzero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("bad.vol");
    std::fs::write(&garbage, b"X: 10\nY: 10\nZ: 10\nVersion: 3\n.\nnot zlib").unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["surface".into(), "--shape".into(), "blob".into()],
        vec![
            "surface".into(),
            "--shape".into(),
            "sphere".into(),
            "--h".into(),
            "nan".into(),
        ],
        vec![
            "surface".into(),
            "--shape".into(),
            "sphere".into(),
            "--h".into(),
            "1e-7".into(),
        ],
        vec![
            "surface".into(),
            "--vol".into(),
            garbage.display().to_string(),
        ],
        vec!["surface".into(), "--vol".into(), "/nonexistent.vol".into()],
        vec![
            "export".into(),
            "--shape".into(),
            "sphere".into(),
            "--out".into(),
            "x.stl".into(),
        ],
        vec!["surface".into()],
    ];
    for args in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = digilap(&a);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(out.stdout.is_empty(), "{args:?} printed on stdout");
        assert!(!out.stderr.is_empty(), "{args:?} gave no message");
    }
}

#[test]
fn normals_json_reports_area_and_angles() {
    let v = json(&[
        "normals",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--estimator",
        "ii",
        "--json",
    ]);
    assert_eq!(v["n"], 1854);
    let area = v["area"].as_f64().unwrap();
    assert!((area - 4.0 * std::f64::consts::PI).abs() < 0.2);
    assert!((v["area_exact"].as_f64().unwrap() - 4.0 * std::f64::consts::PI).abs() < 1e-12);
    assert!(v["area_error"].as_f64().unwrap().abs() < 0.02);
    assert!(v["angle_mean_deg"].as_f64().unwrap() < 1.0);
    assert!(v["angle_max_deg"].as_f64().unwrap() < 2.0);
    assert_eq!(v["estimator"], "ii");
    // Both II paths give the same normals; `auto` names the one it took.
    assert!(["exact", "fft"].contains(&v["ii_method"].as_str().unwrap()));
    for method in ["exact", "fft"] {
        let m = json(&[
            "normals",
            "--shape",
            "sphere",
            "--h",
            "0.1",
            "--estimator",
            "ii",
            "--ii-method",
            method,
            "--json",
        ]);
        assert_eq!(m["ii_method"], method);
        // Same normals; the means are parallel sums (last-bit differences allowed).
        assert_eq!(m["angle_max_deg"], v["angle_max_deg"], "{method}");
        for key in ["area", "angle_mean_deg"] {
            let (a, b) = (m[key].as_f64().unwrap(), v[key].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{method}: {key} {a} {b}");
        }
    }
    // The scale-aware default radius ℓ^0.67·h^0.33 (DGtal's 3·h^0.33 is for shapes of size 5–10).
    let (r, ell) = (
        v["ii_radius"].as_f64().unwrap(),
        v["length_scale"].as_f64().unwrap(),
    );
    assert!(
        (r - ell * (0.1 / ell).powf(0.33)).abs() < 1e-12,
        "default radius {r} for ℓ = {ell}"
    );
    let t = json(&[
        "normals",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--estimator",
        "trivial",
        "--json",
    ]);
    assert!(t["area"].as_f64().unwrap() / (4.0 * std::f64::consts::PI) > 1.4);
    // Volumes have no exact geometry: only n, area, seconds.
    let vol = format!("{}/../../data/cat10.vol", env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cat.ply");
    let c = json(&[
        "normals",
        "--vol",
        &vol,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(c["n"], 3966);
    assert!(c.get("angle_mean_deg").is_none());
    let header = std::fs::read(&out).unwrap();
    let header = String::from_utf8_lossy(&header[..600]);
    assert!(header.contains("property float mu\n") && header.contains("property float nx\n"));
    // Exact normals need a shape.
    assert!(
        !digilap(&["normals", "--vol", &vol, "--estimator", "exact"])
            .status
            .success()
    );
    assert!(!digilap(&["normals", "--shape", "sphere", "--ii-k", "nan"])
        .status
        .success());
}

#[test]
fn eval_reports_errors_against_the_exact_laplacian() {
    let v = json(&[
        "eval",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--operator",
        "heat",
        "--measure",
        "exact",
        "--function",
        "cos(z)",
        "--json",
    ]);
    assert_eq!(v["n"], 1854);
    for key in ["l2", "linf", "t", "seconds"] {
        assert!(v[key].as_f64().is_some(), "{key}");
    }
    let l2 = v["l2"].as_f64().unwrap();
    assert!(l2 > 0.0 && l2 < 0.15, "{l2}");
    // The default t is the paper's made dimensionless: 0.1·ℓ²·(h/ℓ)^(1/3), ℓ ≈ 1 here.
    let ell = v["scales"]["length_scale"].as_f64().unwrap();
    assert!((ell - 1.0).abs() < 0.01, "{ell}");
    let t = v["t"].as_f64().unwrap();
    assert!(
        (t - 0.1 * ell * ell * (0.1 / ell).cbrt()).abs() < 1e-15,
        "{t}"
    );
    assert_eq!(v["scales"]["t"], v["t"]);
    assert!(v["scales"]["ii_radius"].as_f64().unwrap() > 0.0);
    // A volume read with h = 1 gets a kernel of its own size, not 0.1 voxel².
    let vol = json(&[
        "eval",
        "--vol",
        "data/bunny-32.vol",
        "--operator",
        "cotan",
        "--function",
        "x",
        "--json",
    ]);
    let (ell, t, r) = (
        vol["scales"]["length_scale"].as_f64().unwrap(),
        vol["scales"]["t"].as_f64().unwrap(),
        vol["scales"]["ii_radius"].as_f64().unwrap(),
    );
    assert!(
        ell > 8.0 && (t - 0.1 * ell * ell * ell.recip().cbrt()).abs() < 1e-12 * t,
        "{ell} {t}"
    );
    assert!((r - ell.powf(0.67)).abs() < 1e-12 * r, "{r}");
    let c = json(&[
        "eval",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--operator",
        "combi",
        "--function",
        "x^2",
        "--json",
    ]);
    assert!(c["l2"].as_f64().unwrap() > l2, "combi does not converge");
    let d = json(&[
        "eval",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--operator",
        "heat",
        "--t",
        "dgtal",
        "--function",
        "exp(x)",
        "--evaluation",
        "exact",
        "--json",
    ]);
    assert!((d["t"].as_f64().unwrap() - 0.1 * 0.1f64.powf(2.0 / 3.0)).abs() < 1e-15);
    for bad in [
        vec![
            "eval",
            "--shape",
            "sphere",
            "--operator",
            "heat",
            "--function",
            "cos(",
        ],
        vec![
            "eval",
            "--shape",
            "sphere",
            "--operator",
            "nope",
            "--function",
            "x",
        ],
        vec![
            "eval",
            "--shape",
            "sphere",
            "--operator",
            "heat",
            "--function",
            "x",
            "--t",
            "-1",
        ],
        vec![
            "eval",
            "--shape",
            "sphere",
            "--operator",
            "heat",
            "--function",
            "x",
            "--tolerance",
            "nan",
        ],
        vec![
            "eval",
            "--shape",
            "sphere",
            "--operator",
            "heat",
            "--function",
            "log(x - 5)",
        ],
    ] {
        assert!(!digilap(&bad).status.success(), "{bad:?}");
    }
}

#[test]
fn properties_and_matrix_commands() {
    let v = json(&["properties", "--shape", "sphere", "--json"]);
    let ops = v["operators"].as_array().unwrap();
    assert_eq!(ops.len(), 9);
    for op in ops {
        assert!(op["row_sum"].as_f64().unwrap() < 1e-12, "{op}");
        let name = op["operator"].as_str().unwrap();
        // Every operator but mean-value is self-adjoint for its weights.
        assert_eq!(op["psd_weighted"], name != "mean-value", "{op}");
        if name == "intrinsic-delaunay" {
            // Intrinsic edges may join vertices that are not mesh neighbours: still sparse.
            assert!(op["nonzeros_per_row"].as_f64().unwrap() < 8.0, "{op}");
        } else {
            let local = matches!(name, "combi" | "cotan" | "mean-value" | "polygonal");
            assert_eq!(op["loc"], local, "{name}");
        }
        let pos = matches!(
            name,
            "combi" | "mesh" | "mesh-projected" | "heat" | "mean-value" | "intrinsic-delaunay"
        );
        assert_eq!(op["pos"], pos, "{name}");
        assert_eq!(op["sym"], name == "combi", "{name}");
        // Exact normals: the polygonal operator is linear-precise on the digital plane.
        assert_eq!(op["lin"], name == "polygonal", "{name}");
    }
    let dir = tempfile::tempdir().unwrap();
    let mtx = dir.path().join("l.mtx");
    let ply = dir.path().join("l.ply");
    let mass = dir.path().join("m.mtx");
    let m = json(&[
        "matrix",
        "--shape",
        "sphere",
        "--h",
        "0.2",
        "--operator",
        "combi",
        "--out",
        mtx.to_str().unwrap(),
        "--dual-mesh",
        ply.to_str().unwrap(),
        "--mass",
        mass.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(m["n"], 438);
    // combi's M is the identity: n diagonal ones.
    let text = std::fs::read_to_string(&mass).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('%'));
    assert_eq!(lines.next().unwrap(), "438 438 438");
    assert_eq!(lines.next().unwrap(), "1 1 1e0");
    assert_eq!(lines.next_back().unwrap(), "438 438 1e0");
    assert_eq!(m["nnz"], 438 * 5);
    let text = std::fs::read_to_string(&mtx).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('%'));
    assert_eq!(lines.next().unwrap(), "438 438 2190");
    assert_eq!(lines.next().unwrap(), "1 1 -4e0");
    // The mesh whose vertex order the matrix uses: one vertex per row.
    let header = String::from_utf8_lossy(&std::fs::read(&ply).unwrap()[..200]).to_string();
    assert!(header.contains("element vertex 438\n"), "{header}");
}

#[test]
fn convergence_writes_csv_markdown_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let v = json(&[
        "convergence",
        "--steps",
        "0.2,0.15",
        "--functions",
        "cos(z);x^2",
        "--spectral-steps",
        "0.2,0.15",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["records"], 2 * 10 * 2);
    // The spectral fidelity table: every variant at both steps, mean-value without eigenpairs.
    let spectral = v["spectral"].as_array().unwrap();
    assert_eq!(spectral.len(), 2 * 10);
    for r in spectral {
        let name = r["operator"].as_str().unwrap();
        assert_eq!(
            r["mean_relative_error"].is_null(),
            name == "mean-value",
            "{r}"
        );
    }
    assert!(std::fs::read_to_string(out.join("convergence.md"))
        .unwrap()
        .contains("## Spectral fidelity"));
    assert!(out.join("spectral.csv").exists());
    let csv = std::fs::read_to_string(out.join("convergence.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "operator,measure,function,h,n,t,l2,linf,seconds"
    );
    assert_eq!(lines.count(), 40);
    assert!(std::fs::read_to_string(out.join("convergence.md"))
        .unwrap()
        .contains("| heat (ii) |"));
    for f in ["convergence-cos_z.png", "convergence-x_2.png"] {
        assert_eq!(png_size(out.join(f)), (1000, 600), "{f}");
    }
    // The SVG plot has one legend entry per variant.
    let svg = std::fs::read_to_string(out.join("convergence-cos_z.svg")).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
    for label in [
        "combi",
        "cotan",
        "heat (ii)",
        "heat (exact)",
        "heat-extrapolated (ii)",
        "mean-value",
        "intrinsic-delaunay",
        "polygonal (ii)",
    ] {
        assert!(svg.contains(&format!(">{label}<")), "{label}");
    }
    assert_eq!(v["rates"].as_array().unwrap().len(), 20);
    assert!(!digilap(&[
        "convergence",
        "--steps",
        "0.2,-1",
        "--out",
        out.to_str().unwrap()
    ])
    .status
    .success());
}

#[test]
fn render_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.png");
    let v = json(&[
        "render",
        "--shape",
        "sphere",
        "--h",
        "0.2",
        "--scalar",
        "z",
        "--iso-lines",
        "5",
        "--size",
        "128",
        "--azimuth",
        "-30",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["vertices"], 438);
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(!digilap(&[
        "render",
        "--shape",
        "sphere",
        "--size",
        "0",
        "--out",
        out.to_str().unwrap()
    ])
    .status
    .success());
}

#[test]
fn diffusion_reports_isotropy_and_renders() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&[
        "diffusion",
        "--h",
        "0.1",
        "--tau",
        "0.02",
        "--ring",
        "0.2,0.4",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    let iso = &v["isotropy"];
    let (combi, heat, kernel) = (
        iso["combi"].as_f64().unwrap(),
        iso["heat"].as_f64().unwrap(),
        iso["heat-kernel"].as_f64().unwrap(),
    );
    // The heat operator diffuses isotropically on the rotated face; COMBI does not.
    assert!(kernel < 1e-9, "{kernel}");
    assert!(heat < 0.5 * combi, "heat {heat} vs combi {combi}");
    assert!(v["cg_iterations"]["heat"][0].as_u64().unwrap() < 100);
    let renders = v["renders"].as_array().unwrap();
    assert_eq!(renders.len(), 3);
    for r in renders {
        assert_eq!(png_size(r.as_str().unwrap()), (512, 512), "{r}");
    }
}

#[test]
fn raw_volumes_with_dims() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("v.raw");
    // A 2×2×2 block of inside voxels: 24 surfels.
    std::fs::write(&raw, [7u8; 8]).unwrap();
    let v = json(&[
        "surface",
        "--raw",
        raw.to_str().unwrap(),
        "--dims",
        "2,2,2",
        "--json",
    ]);
    assert_eq!(v["surfels"], 24);
    assert_eq!(v["euler"], 2);
    let r = raw.to_str().unwrap();
    assert!(!digilap(&["surface", "--raw", r, "--dims", "2,2"])
        .status
        .success());
    assert!(!digilap(&["surface", "--raw", r, "--dims", "3,2,2"])
        .status
        .success());
}

#[test]
fn spectral_reports_eigenvalues_residuals_and_writes_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let v = json(&[
        "spectral",
        "--shape",
        "sphere",
        "--h",
        "0.2",
        "--measure",
        "exact",
        "--t",
        "0.05",
        "--operator",
        "heat,combi",
        "--k",
        "12",
        "--reconstruct",
        "1,4,12",
        "--modes",
        "4",
        "--size",
        "64",
        "--out",
        out,
        "--json",
    ]);
    let values = v["eigenvalues"].as_array().unwrap();
    assert_eq!(values.len(), 12);
    assert!(values[0].as_f64().unwrap().abs() < 1e-9);
    // The l = 1 triple of the unit sphere (the heat operator's bias makes it a bit off 2).
    let l1 = values[1].as_f64().unwrap();
    assert!((l1 - 2.0).abs() < 0.3, "{l1}");
    assert!(v["residual_max"].as_f64().unwrap() < 1e-7);
    let ops = v["operators"].as_array().unwrap();
    assert_eq!(ops[0]["method"], "krylov");
    assert_eq!(ops[1]["method"], "krylov-shift-invert");
    // Reconstruction errors decrease with k; k = 4 holds the sphere's l ≤ 1 modes.
    let rec = ops[0]["reconstruction"].as_array().unwrap();
    let rms: Vec<f64> = rec.iter().map(|r| r["rms"].as_f64().unwrap()).collect();
    assert!(
        rms[0] > rms[1] && rms[1] > rms[2] && rms[1] < 0.05,
        "{rms:?}"
    );
    // Four 64-px modes in a mosaic; one CSV row per operator and reconstruction k.
    let (w, h) = png_size(dir.path().join("modes-heat.png"));
    assert!(w >= 64 && h >= 64 && w * h >= 4 * 64 * 64, "{w}x{h}");
    let csv = std::fs::read_to_string(dir.path().join("reconstruction-errors.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("operator,k,rms,max"));
    assert_eq!(csv.lines().count(), 1 + 2 * 3);
    // Dense, all pairs, and a bad request.
    let all = json(&[
        "spectral",
        "--shape",
        "sphere",
        "--h",
        "0.3",
        "--measure",
        "exact",
        "--all",
        "--out",
        out,
        "--json",
    ]);
    assert_eq!(
        all["eigenvalues"].as_array().unwrap().len() as u64,
        all["n"].as_u64().unwrap()
    );
    // `--method auto` (the default) is dense above 9 % of the spectrum, Krylov below; both
    // give the dense run's eigenvalues.
    let n = all["n"].as_u64().unwrap();
    let all_values = all["eigenvalues"].as_array().unwrap();
    let lmax = all_values.last().unwrap().as_f64().unwrap();
    for (k, method) in [(n / 2, "dense"), (n / 20, "krylov")] {
        let k_text = k.to_string();
        let run = json(&[
            "spectral",
            "--shape",
            "sphere",
            "--h",
            "0.3",
            "--measure",
            "exact",
            "--k",
            &k_text,
            "--out",
            out,
            "--json",
        ]);
        assert_eq!(run["operators"][0]["method"], method, "k = {k} of {n}");
        for (a, b) in run["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .zip(all_values)
        {
            assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-9 * lmax);
        }
    }
    let bad = digilap(&[
        "spectral", "--shape", "sphere", "--h", "0.3", "--k", "100000",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--k"));
}

#[test]
fn geodesic_error_table_on_the_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&[
        "geodesic",
        "--shape",
        "sphere",
        "--h-list",
        "0.2,0.1",
        "--measure",
        "exact",
        "--t",
        "dgtal",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let rel: Vec<f64> = runs
        .iter()
        .map(|r| r["relative_error"].as_f64().unwrap())
        .collect();
    // Measured 2.4 % at h = 0.1 (DGtal's t); the error falls with h.
    assert!(rel[1] < 0.035 && rel[1] < rel[0], "{rel:?}");
    // The accuracy by distance quarter (beyond 2√t): each a fraction of the mean relative
    // error's order, and no distance below the straight line by more than a few percent.
    let quarters: Vec<f64> = runs[1]["quarter_errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .collect();
    assert_eq!(quarters.len(), 4);
    assert!(
        quarters.iter().all(|e| *e > 0.0 && *e < 0.06),
        "{quarters:?}"
    );
    let chord = runs[1]["min_chord_ratio"].as_f64().unwrap();
    assert!(chord > 0.95 && chord < 1.1, "{chord}");
    // The antipode is at distance π.
    let far = runs[1]["max_distance"].as_f64().unwrap();
    assert!((far - std::f64::consts::PI).abs() < 0.3, "{far}");
    assert_eq!(png_size(dir.path().join("geodesic.png")), (512, 512));
    // The error table: header, separator, one row per grid step.
    let table = std::fs::read_to_string(dir.path().join("geodesic-errors.md")).unwrap();
    assert_eq!(table.lines().count(), 2 + 2);
    assert!(
        table
            .lines()
            .nth(3)
            .unwrap()
            .starts_with("| 0.1000 | 1854 |"),
        "{table}"
    );
    let bad = digilap(&["geodesic", "--shape", "sphere", "--source", "1,2"]);
    assert!(!bad.status.success());
}

#[test]
fn info_reports_grey_levels_and_selections() {
    let vol = format!("{}/../../data/bunny-32.vol", env!("CARGO_MANIFEST_DIR"));
    let v = json(&["info", &vol, "--json"]);
    assert_eq!(v["format"], "vol");
    assert_eq!(v["datatype"], "u8");
    assert_eq!(v["dims"], serde_json::json!([35, 35, 35]));
    assert_eq!(v["spacing"], serde_json::json!([1.0, 1.0, 1.0]));
    assert_eq!(v["direction"].as_array().unwrap().len(), 9);
    assert_eq!(v["non_zero"], 6808);
    assert_eq!(v["nan_count"], 0);
    let labels: Vec<(i64, u64)> = v["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| (l[0].as_i64().unwrap(), l[1].as_u64().unwrap()))
        .collect();
    assert_eq!(labels.iter().map(|l| l.1).sum::<u64>(), 35 * 35 * 35);
    assert!(labels.len() > 2, "several grey levels: {labels:?}");
    // DGtal's ]128, 255]: exactly the voxels of the levels above 128.
    let above: u64 = labels.iter().filter(|l| l.0 > 128).map(|l| l.1).sum();
    let t = json(&["info", &vol, "--threshold", "128,255", "--json"]);
    assert_eq!(t["selected"], above);
    assert_eq!(t["selection"], "]128, 255]");
    // A label selection keeps that level's voxels.
    let (label, count) = labels[labels.len() - 1];
    let l = json(&["info", &vol, "--label", &label.to_string(), "--json"]);
    assert_eq!(l["selected"], count);
    // ]0, 255] is the default "non-zero" for bytes: the published surfel count.
    let s = json(&["surface", "--vol", &vol, "--threshold", "0,255", "--json"]);
    assert_eq!(s["surfels"], 3496);
    assert_eq!(s["selection"], "]0, 255]");
    // Selections are for volume files; unknown formats are errors.
    for bad in [
        vec!["surface", "--shape", "sphere", "--threshold", "0,1"],
        vec!["info", "/nonexistent.nii"],
        vec!["info", &vol, "--threshold", "5,1"],
        vec!["info", &vol, "--threshold", "1,2", "--label", "3"],
    ] {
        let out = digilap(&bad);
        assert!(!out.status.success(), "{bad:?}");
        assert!(!out.stderr.is_empty(), "{bad:?}");
    }
}

#[test]
fn raw_float_images_count_nan_voxels() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("f.raw");
    // A 3×3×3 float block: the centre is 2.0, one corner NaN, the rest 0.5.
    let mut values = [0.5f32; 27];
    values[13] = 2.0;
    values[0] = f32::NAN;
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&raw, bytes).unwrap();
    let r = raw.to_str().unwrap();
    let info = json(&["info", r, "--dims", "3,3,3", "--dtype", "f32", "--json"]);
    assert_eq!(info["nan_count"], 1);
    assert_eq!(info["min"], 0.5);
    assert_eq!(info["max"], 2.0);
    assert!(info["labels"].is_null());
    // ]1, ∞[ keeps the centre voxel only: one cube, 6 surfels; NaN is never inside.
    let v = json(&[
        "surface",
        "--raw",
        r,
        "--dims",
        "3,3,3",
        "--dtype",
        "f32",
        "--threshold",
        "1,",
        "--json",
    ]);
    assert_eq!(v["surfels"], 6);
    assert_eq!(v["nan_voxels"], 1);
    // The file must hold exactly 27 floats.
    assert!(!digilap(&["info", r, "--dims", "3,3,3", "--dtype", "f64"])
        .status
        .success());
}

#[test]
fn nifti_label_maps_through_the_input_flag() {
    let nii = format!(
        "{}/../../data/images/spheres-u8.nii.gz",
        env!("CARGO_MANIFEST_DIR")
    );
    let info = json(&["info", &nii, "--json"]);
    assert_eq!(info["format"], "nifti");
    assert_eq!(info["origin"], serde_json::json!([-12.0, -12.0, -12.0]));
    // Label 1 is the Gauss digitization of a sphere of radius 5 at (−6, 0, 0), h = 1.
    let one = json(&["surface", "--input", &nii, "--label", "1", "--json"]);
    let shape = json(&[
        "surface",
        "--shape",
        "sphere:radius=5,cx=-6",
        "--h",
        "1",
        "--json",
    ]);
    assert_eq!(one["surfels"], shape["surfels"]);
    let both = json(&["surface", "--input", &nii, "--label", "1,2", "--json"]);
    assert_eq!(both["components"], 2);
    // Anisotropic, rotated images are computed with their geometry: the 6 × 5 × 4 ramp without
    // its zero voxel has the box's 148 faces, of total area 2·(3·3.75 + 3·5 + 3.75·5) (the dual
    // mesh is smaller, its vertices being the face centres); --h replaces the spacing only.
    let ramp = format!(
        "{}/../../data/images/ramp-u16.nii",
        env!("CARGO_MANIFEST_DIR")
    );
    assert_eq!(
        json(&["info", &ramp, "--json"])["spacing"],
        serde_json::json!([0.5, 0.75, 1.25])
    );
    let placed = json(&["surface", "--input", &ramp, "--json"]);
    assert_eq!(placed["surfels"], 148);
    assert_eq!(placed["spacing"], serde_json::json!([0.5, 0.75, 1.25]));
    assert_eq!(placed["origin"], serde_json::json!([-10.0, 20.5, 3.0]));
    assert_eq!(placed["direction"][1], -1.0);
    let unit = json(&["surface", "--input", &ramp, "--h", "1", "--json"]);
    assert_eq!(unit["spacing"], serde_json::json!([1.0, 1.0, 1.0]));
    assert_eq!(unit["direction"], placed["direction"]);
    let scaled = json(&[
        "surface",
        "--input",
        &ramp,
        "--h",
        "0.5,0.75,1.25",
        "--json",
    ]);
    assert_eq!(scaled["area"], placed["area"]);
    let a = placed["area"].as_f64().unwrap();
    assert!(a > 0.0 && a < 2.0 * (3.0 * 3.75 + 3.0 * 5.0 + 3.75 * 5.0));
    // --format overrides the extension.
    let dir = tempfile::tempdir().unwrap();
    let renamed = dir.path().join("labels.data");
    std::fs::copy(&nii, &renamed).unwrap();
    let r = renamed.to_str().unwrap();
    assert!(!digilap(&["info", r]).status.success());
    let v = json(&["info", r, "--format", "nifti", "--json"]);
    assert_eq!(v["format"], "nifti");
    assert_eq!(v["non_zero"], info["non_zero"]);
}

#[test]
fn shapes_digitize_on_anisotropic_rotated_grids() {
    let exact = json(&[
        "normals",
        "--shape",
        "sphere",
        "--h",
        "0.05,0.05,0.1",
        "--rotate",
        "10,-20,30",
        "--estimator",
        "exact",
        "--json",
    ]);
    assert_eq!(exact["h"], 0.1);
    assert!(
        exact["area_error"].as_f64().unwrap().abs() < 0.01,
        "{exact}"
    );
    let surface = json(&[
        "surface",
        "--shape",
        "sphere",
        "--h",
        "0.05,0.05,0.1",
        "--rotate",
        "0,0,90",
        "--json",
    ]);
    assert_eq!(surface["spacing"], serde_json::json!([0.05, 0.05, 0.1]));
    assert_eq!(surface["components"], 1);
    for bad in [
        &["surface", "--shape", "sphere", "--h", "0.1,0.2"][..],
        &["surface", "--shape", "sphere", "--h", "0.1,-0.2,0.1"],
        &["surface", "--shape", "sphere", "--rotate", "10,20"],
        &["surface", "--vol", "data/cat10.vol", "--rotate", "10,20,30"],
        &["convergence", "--rotate", "1,2,3", "--h", "0.2"],
        &["convergence", "--h", "0.1,0.1,0.2"],
        &["convergence", "--positions", "interpolated", "--h", "0.2"],
    ] {
        let out = digilap(bad);
        assert!(!out.status.success(), "{bad:?}");
        assert!(!out.stderr.is_empty(), "{bad:?}");
    }
}

#[test]
fn grey_images_place_surfels_at_crossings_for_the_heat_operators() {
    let ramp = format!(
        "{}/../../data/images/ramp-f32.nii",
        env!("CARGO_MANIFEST_DIR")
    );
    let run = |operator: &str, extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--input",
            &ramp,
            "--threshold",
            "50,",
            "--operator",
            operator,
            "--t",
            "1",
            "--function",
            "x",
            "--json",
        ];
        args.extend_from_slice(extra);
        json(&args)
    };
    assert_eq!(run("heat", &[])["positions"], "interpolated");
    assert_eq!(run("heat-extrapolated", &[])["positions"], "interpolated");
    assert_eq!(run("cotan", &[])["positions"], "centroid");
    assert_eq!(
        run("heat", &["--positions", "centroid"])["positions"],
        "centroid"
    );
    assert_eq!(
        run("cotan", &["--positions", "interpolated"])["positions"],
        "interpolated"
    );
    // Labels and shapes have no iso-level to interpolate.
    let out = digilap(&[
        "eval",
        "--input",
        &ramp,
        "--label",
        "60",
        "--operator",
        "heat",
        "--function",
        "x",
        "--positions",
        "interpolated",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--threshold"));
    let out = digilap(&[
        "eval",
        "--shape",
        "sphere",
        "--operator",
        "heat",
        "--function",
        "x",
        "--positions",
        "interpolated",
    ]);
    assert!(!out.status.success());
}

#[test]
fn gradient_normals_from_the_command_line_are_the_library_ones() {
    use digilap::{Adjacency, DigitalSurface, Image, Selection, SurfelMeasures};
    let ramp = format!(
        "{}/../../data/images/ramp-f32.nii",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = json(&[
        "normals",
        "--input",
        &ramp,
        "--threshold",
        "50,",
        "--estimator",
        "gradient",
        "--json",
    ]);
    assert_eq!(out["estimator"], "gradient");
    // The same surface and estimator through the library.
    let (_, image) = Image::read(&ramp).unwrap();
    let selection = Selection::parse_threshold("50,").unwrap();
    let (volume, _) = image.to_volume(&selection).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let field = digilap::subvoxel::gradient_normals(&surface, &image).unwrap();
    let area = SurfelMeasures::new(&surface, &field).unwrap().total_area();
    assert_eq!(out["n"], surface.len());
    let cli_area = out["area"].as_f64().unwrap();
    assert!(
        (cli_area - area).abs() <= 1e-12 * area,
        "{cli_area} vs {area}"
    );
    // The ramp i + 6j + 30k is linear: every gradient normal is the same, so μ differs from
    // the trivial measure (which is the full face area).
    let trivial = json(&["normals", "--input", &ramp, "--threshold", "50,", "--json"]);
    assert!(cli_area < trivial["area"].as_f64().unwrap());
    // As the heat operators' measure, on eval.
    let eval = json(&[
        "eval",
        "--input",
        &ramp,
        "--threshold",
        "50,",
        "--operator",
        "heat",
        "--t",
        "1",
        "--function",
        "x",
        "--measure",
        "gradient",
        "--json",
    ]);
    assert_eq!(eval["measure"], "gradient");
    // Without a grey image there is no gradient.
    for bad in [
        &["normals", "--shape", "sphere", "--estimator", "gradient"][..],
        &[
            "normals",
            "--input",
            &ramp,
            "--label",
            "60",
            "--estimator",
            "gradient",
        ],
        &[
            "eval",
            "--shape",
            "sphere",
            "--operator",
            "heat",
            "--function",
            "x",
            "--measure",
            "gradient",
        ],
        &["convergence", "--measure", "gradient", "--steps", "0.2"],
    ] {
        let out = digilap(bad);
        assert!(!out.status.success(), "{bad:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("grey"),
            "{bad:?}"
        );
    }
}

#[test]
fn threads_sizes_the_pool_the_work_runs_in() {
    let run = |threads: &str| {
        json(&[
            "--threads",
            threads,
            "eval",
            "--shape",
            "sphere",
            "--h",
            "0.2",
            "--operator",
            "heat",
            "--function",
            "z",
            "--json",
        ])
    };
    assert_eq!(run("1")["threads"], 1);
    assert_eq!(run("3")["threads"], 3);
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(run("0")["threads"], all);
    // The same operator whatever the thread count (up to the order of parallel sums).
    let (one, three) = (
        run("1")["l2"].as_f64().unwrap(),
        run("3")["l2"].as_f64().unwrap(),
    );
    assert!((one - three).abs() <= 1e-12 * one, "{one} vs {three}");
    let out = digilap(&["--threads", "x", "surface", "--shape", "sphere"]);
    assert!(!out.status.success());
}

#[test]
fn ctrl_c_cancels_a_long_command_cleanly_with_exit_code_130() {
    // 100 eigenpairs of bunny-64 take about 17 s: interrupted 1.5 s in.
    let vol = format!("{}/../../data/bunny-64.vol", env!("CARGO_MANIFEST_DIR"));
    let child = Command::new(env!("CARGO_BIN_EXE_digilap"))
        .args(["spectral", "--vol", &vol, "--k", "100", "--json"])
        .args([
            "--out",
            std::env::temp_dir()
                .join("digilap-ctrl-c")
                .to_str()
                .unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let sent = std::time::Instant::now();
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let latency = sent.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!(
        "exit {:?} {latency:?} after SIGINT: {stderr}",
        out.status.code()
    );
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(out.stdout.is_empty(), "no JSON for a cancelled command");
    assert!(latency < std::time::Duration::from_secs(2), "{latency:?}");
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

#[test]
fn storage_sparse_gives_the_same_surface_and_a_box_beyond_the_dense_limit_works() {
    let args = [
        "surface",
        "--shape",
        "spheres:n=5,r=0.1,seed=2",
        "--h",
        "0.02",
    ];
    let dense = json(&[&args[..], &["--storage", "dense", "--json"]].concat());
    let sparse = json(&[&args[..], &["--storage", "sparse", "--json"]].concat());
    assert_eq!(dense["storage"]["kind"], "dense");
    assert_eq!(sparse["storage"]["kind"], "sparse");
    assert!(sparse["storage"]["bytes"].as_u64() < dense["storage"]["bytes"].as_u64());
    for key in [
        "surfels",
        "linels",
        "pointels",
        "components",
        "euler",
        "inside_voxels",
    ] {
        assert_eq!(dense[key], sparse[key], "{key}");
    }
    assert_eq!(dense["components"], 5);
    assert_eq!(dense["area"], sparse["area"]);
    // 2^33 voxels: refused as bytes, automatic bricks under the default storage.
    let big = [
        "surface",
        "--shape",
        "spheres:n=40,r=0.004,seed=1",
        "--h",
        "0.0009765625",
    ];
    let out = digilap(&[&big[..], &["--storage", "dense", "--json"]].concat());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("exceeds the limit"));
    let auto = json(&[&big[..], &["--json"]].concat());
    assert_eq!(auto["storage"]["kind"], "sparse");
    assert!(auto["dims"][0].as_u64() > Some(1800), "{}", auto["dims"]);
    assert_eq!(auto["components"], 40);
    assert_eq!(auto["euler"], 80);
}
