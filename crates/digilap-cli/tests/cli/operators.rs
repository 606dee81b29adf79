//! Normals, operators, their properties and matrices.

use super::*;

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
