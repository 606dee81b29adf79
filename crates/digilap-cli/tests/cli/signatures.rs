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
