//! `digilap signatures`: the heat and wave kernel signatures' files (CSV, samples, PLY with one
//! property per signature), their standard samplings, and the usage errors.

use super::{digilap, json};

#[test]
fn signatures_of_a_sphere_in_csv_and_ply() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let report = json(&[
        "signatures",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--k",
        "16",
        "--hks",
        "4",
        "--wks",
        "3",
        "--out",
        out,
        "--json",
    ]);
    let n = report["degrees_of_freedom"].as_u64().unwrap() as usize;
    let values: Vec<f64> = report["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(values.len(), 16);
    // The unit sphere: λ1 ≈ 2, λ15 ≈ 12; HKS times from 4 ln10/λ_max to 4 ln10/λ_1.
    let times: Vec<f64> = report["hks_times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let c = 4.0 * std::f64::consts::LN_10;
    assert!(
        (times[0] - c / values[15]).abs() < 1e-12 * times[0],
        "{times:?}"
    );
    assert!(
        (times[3] - c / values[1]).abs() < 1e-12 * times[3],
        "{times:?}"
    );
    assert_eq!(report["wks_energies"].as_array().unwrap().len(), 3);
    let csv = std::fs::read_to_string(dir.path().join("signatures.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,z,hks_000,hks_001,hks_002,hks_003,wks_000,wks_001,wks_002"
    );
    assert_eq!(lines.count(), n);
    let ply = std::fs::read(dir.path().join("signatures.ply")).unwrap();
    let header = String::from_utf8_lossy(&ply[..ply.len().min(1000)]).to_string();
    assert!(
        header.contains(&format!("element vertex {n}\n")),
        "{header}"
    );
    assert!(
        header.contains("property float hks_000\n") && header.contains("property float wks_002\n")
    );
    let samples = std::fs::read_to_string(dir.path().join("samples.csv")).unwrap();
    assert_eq!(samples.lines().count(), 1 + 4 + 3);
}

#[test]
fn signatures_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (args, needle) in [
        (vec!["--hks", "0", "--wks", "0"], "nothing to compute"),
        (vec!["--k", "1"], "--k 1 must be within 2.."),
    ] {
        let full = [
            &[
                "signatures",
                "--shape",
                "sphere",
                "--h",
                "0.2",
                "--out",
                out,
            ][..],
            &args,
        ]
        .concat();
        let result = digilap(&full);
        assert!(!result.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

/// The `SCALARS name` point data of a legacy VTK file written by digilap, and its point count.
fn vtk_scalars(path: &std::path::Path, name: &str) -> (usize, Vec<f64>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let points = lines
        .by_ref()
        .find_map(|l| l.strip_prefix("POINTS "))
        .and_then(|l| l.split(' ').next()?.parse().ok())
        .unwrap();
    let header = format!("SCALARS {name} double 1");
    lines.by_ref().find(|l| *l == header).unwrap();
    assert_eq!(lines.next(), Some("LOOKUP_TABLE default"));
    let values = lines.take(points).map(|l| l.parse().unwrap()).collect();
    (points, values)
}

#[test]
fn signatures_as_vtk_point_data_and_on_the_caller_s_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let input = path("input.obj");
    json(&[
        "export",
        "--shape",
        "sphere",
        "--h",
        "0.1",
        "--out",
        input.to_str().unwrap(),
        "--json",
    ]);
    let back = path("back.vtk");
    let report = json(&[
        "signatures",
        "--mesh",
        input.to_str().unwrap(),
        "--resolution",
        "24",
        "--k",
        "16",
        "--hks",
        "3",
        "--wks",
        "2",
        "--on-input",
        back.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    let files: Vec<&str> = report["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files.len(), 5, "{files:?}");
    let n = report["degrees_of_freedom"].as_u64().unwrap() as usize;
    let (points, on_dofs) = vtk_scalars(&path("signatures.vtk"), "hks_001");
    assert_eq!((points, on_dofs.len()), (n, n));
    // The caller's mesh: the unit sphere's dual mesh at h = 0.1 (1854 vertices).
    let (vertices, moved) = vtk_scalars(&back, "hks_001");
    assert_eq!((vertices, moved.len()), (1854, 1854));
    let (_, wks) = vtk_scalars(&back, "wks_001");
    assert!(wks.iter().all(|v| v.is_finite()));
    // On a sphere the HKS is constant: the transferred values stay within a few percent of
    // the values on the operator's degrees of freedom.
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (m_dofs, m_moved) = (mean(&on_dofs), mean(&moved));
    assert!(
        (m_moved - m_dofs).abs() < 0.05 * m_dofs,
        "{m_moved} {m_dofs}"
    );
    let spread = moved.iter().fold(0.0f64, |a, v| a.max((v - m_moved).abs())) / m_moved;
    assert!(spread < 0.25, "{spread}");
    // --on-input needs a --mesh input.
    let result = digilap(&[
        "signatures",
        "--shape",
        "sphere",
        "--h",
        "0.2",
        "--on-input",
        back.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(!result.status.success());
    assert!(String::from_utf8_lossy(&result.stderr).contains("give --mesh"));
}
