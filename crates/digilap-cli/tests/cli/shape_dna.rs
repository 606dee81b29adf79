//! `digilap shape-dna`: BrainPrint's table, asymmetry and eigenvector files, failures as NaN
//! columns with the command still succeeding, and the usage errors.

use super::{digilap, json};

const IMAGE: &str = "data/images/spheres-i32.mgz";

fn read_csv(path: &std::path::Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn a_subject_table_in_brainprint_s_layout_with_failures_as_nan() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("structures.tsv");
    std::fs::write(&table, "Right-A\t2\nLeft-A 1\nMissing,99\n").unwrap();
    let out = dir.path().join("out");
    let (table, out_s) = (table.to_str().unwrap(), out.to_str().unwrap());
    let report = json(&[
        "shape-dna",
        IMAGE,
        "--structures",
        table,
        "--k",
        "8",
        "--out",
        out_s,
        "--subject",
        "sub-01",
        "--eigenvectors",
        "--json",
    ]);
    assert_eq!(report["failed"], serde_json::json!(["Missing"]));
    let rows = report["structures"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[2]["error"], "Missing: label 99 absent");
    let spectrum = |i: usize| -> Vec<f64> {
        rows[i]["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (right, left) = (spectrum(0), spectrum(1));
    assert_eq!(left.len(), 8);
    // Label 1 is a ball of radius 5: λ1 ≈ 2/25.
    assert!((left[1] - 0.08).abs() < 0.08 * 0.05, "{left:?}");
    // The table: columns sorted by name, rows area, volume, ev0…ev7; NaN for the failure.
    let csv = read_csv(&out.join("sub-01.brainprint.csv"));
    assert_eq!(csv[0], ["", "Left-A", "Missing", "Right-A"]);
    let row_names: Vec<&str> = csv.iter().skip(1).map(|r| r[0].as_str()).collect();
    assert_eq!(
        row_names,
        ["area", "volume", "ev0", "ev1", "ev2", "ev3", "ev4", "ev5", "ev6", "ev7"]
    );
    // (serde_json's default float parsing is within an ulp, not exact.)
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * a.abs().max(1e-300);
    assert!(close(
        csv[1][1].parse().unwrap(),
        rows[1]["area"].as_f64().unwrap()
    ));
    assert!(close(
        csv[2][3].parse().unwrap(),
        rows[0]["volume"].as_f64().unwrap()
    ));
    for i in 0..8 {
        assert!(close(csv[3 + i][1].parse().unwrap(), left[i]), "ev{i}");
        assert_eq!(csv[3 + i][2], "NaN");
    }
    // Asymmetry: the Euclidean distance between the pair's spectra.
    let distance = left
        .iter()
        .zip(&right)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    let asymmetry = read_csv(&out.join("sub-01.brainprint.asymmetry.csv"));
    assert_eq!(asymmetry[0], ["Left-A_Right-A"]);
    let written: f64 = asymmetry[1][0].parse().unwrap();
    assert!(
        (written - distance).abs() <= 1e-15 * distance.max(1.0),
        "{written} vs {distance}"
    );
    assert_eq!(
        report["asymmetry"]["Left-A_Right-A"].as_f64().unwrap(),
        written
    );
    // Eigenvectors: a row per degree of freedom, a column per pair; none for the failure.
    let vectors = read_csv(&out.join("eigenvectors/sub-01.brainprint.evecs-Left-A.csv"));
    assert_eq!(vectors[0].len(), 9);
    assert!(vectors.len() > 100);
    assert!(!out
        .join("eigenvectors/sub-01.brainprint.evecs-Missing.csv")
        .exists());
}

#[test]
fn json_structures_normalization_and_reweighting() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("structures.json");
    std::fs::write(&table, r#"{"ball": [1], "other": 2}"#).unwrap();
    let out = dir.path().join("out");
    let (table, out) = (table.to_str().unwrap(), out.to_str().unwrap());
    let base = [
        "shape-dna",
        IMAGE,
        "--structures",
        table,
        "--k",
        "5",
        "--out",
        out,
        "--json",
    ];
    let plain = json(&base);
    let processed = json(&[&base[..], &["--normalize", "surface", "--reweight"]].concat());
    let csv = read_csv(&std::path::Path::new(out).join("spheres-i32.brainprint.csv"));
    assert_eq!(csv[0], ["", "ball", "other"]);
    let ball = &plain["structures"][0];
    let area = ball["area"].as_f64().unwrap();
    for i in 0..5 {
        let l = ball["eigenvalues"][i].as_f64().unwrap();
        let written: f64 = csv[3 + i][1].parse().unwrap();
        assert!((written - l * area / (i + 1) as f64).abs() <= 1e-12 * (l * area).max(1e-12));
    }
    // The JSON keeps the eigenvalues as computed; the table has the processed ones.
    assert_eq!(
        processed["structures"][0]["eigenvalues"],
        ball["eigenvalues"]
    );
    assert_eq!(processed["normalize"], "surface");
}

#[test]
fn absent_structures_still_write_the_table_and_usage_errors_fail() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    // The aseg preset on a map with labels 1 and 2 only: every structure absent, exit 0.
    let report = json(&[
        "shape-dna",
        IMAGE,
        "--preset",
        "aseg",
        "--k",
        "5",
        "--out",
        out,
        "--json",
    ]);
    assert_eq!(report["failed"].as_array().unwrap().len(), 25);
    assert_eq!(
        report["structures"][0]["error"],
        "CorpusCallosum: labels 251, 252, 253, 254, 255 absent"
    );
    assert!(dir.path().join("spheres-i32.brainprint.csv").exists());
    assert!(dir
        .path()
        .join("spheres-i32.brainprint.asymmetry.csv")
        .exists());
    for (args, needle) in [
        (
            vec!["shape-dna", IMAGE, "--out", out],
            "--preset aseg or --structures",
        ),
        (
            vec!["shape-dna", "missing.mgz", "--preset", "aseg", "--out", out],
            "missing.mgz",
        ),
        (
            vec![
                "shape-dna",
                IMAGE,
                "--preset",
                "aseg",
                "--k",
                "0",
                "--out",
                out,
            ],
            "k must be",
        ),
        (
            vec!["shape-dna", IMAGE, "--structures", "none.tsv", "--out", out],
            "none.tsv",
        ),
    ] {
        let result = digilap(&args);
        assert!(!result.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

/// An octahedron of radius `r` in FreeSurfer's binary triangle surface format (big-endian).
fn write_freesurfer_octahedron(path: &std::path::Path, r: f32) {
    let mut bytes = b"\xff\xff\xfecreated by the CLI test\n\n".to_vec();
    bytes.extend(6u32.to_be_bytes());
    bytes.extend(8u32.to_be_bytes());
    let v = [
        [r, 0., 0.],
        [-r, 0., 0.],
        [0., r, 0.],
        [0., -r, 0.],
        [0., 0., r],
        [0., 0., -r],
    ];
    for c in v.iter().flatten() {
        bytes.extend(c.to_be_bytes());
    }
    let t = [
        0u32, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5,
    ];
    for i in t {
        bytes.extend(i.to_be_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_subject_s_cortical_surfaces_join_the_table_and_their_usage_errors_fail() {
    let dir = tempfile::tempdir().unwrap();
    let surf = dir.path().join("bert").join("surf");
    std::fs::create_dir_all(&surf).unwrap();
    write_freesurfer_octahedron(&surf.join("lh.white"), 10.0);
    let subject = dir.path().join("bert");
    let out = dir.path().join("out");
    let (subject_s, out_s) = (subject.to_str().unwrap(), out.to_str().unwrap());
    // The surfaces alone: the subject named by its directory, three files missing as NaN rows.
    let report = json(&[
        "shape-dna",
        "--surfaces",
        subject_s,
        "--k",
        "5",
        "--out",
        out_s,
        "--json",
    ]);
    assert_eq!(report["subject"], "bert");
    assert_eq!(report["mass"], "consistent");
    assert_eq!(
        report["failed"],
        serde_json::json!(["rh-white-2d", "lh-pial-2d", "rh-pial-2d"])
    );
    let lh = &report["structures"][0];
    assert_eq!(lh["name"], "lh-white-2d");
    let area = lh["area"].as_f64().unwrap();
    let volume = lh["volume"].as_f64().unwrap();
    assert!(
        (area - 4.0 * 3f64.sqrt() * 100.0).abs() < 1e-9 * area,
        "{area}"
    );
    assert!((volume - 4000.0 / 3.0).abs() < 1e-9 * volume, "{volume}");
    assert!(report["structures"][1]["error"]
        .as_str()
        .unwrap()
        .contains("rh.white not found"));
    let csv = read_csv(&out.join("bert.brainprint.csv"));
    assert_eq!(
        csv[0],
        ["", "lh-pial-2d", "lh-white-2d", "rh-pial-2d", "rh-white-2d"]
    );
    // The label map's structures and the surfaces in one table; lumped mass lowers λ.
    let table = dir.path().join("structures.tsv");
    std::fs::write(&table, "Left-A\t1\n").unwrap();
    let lumped = json(&[
        "shape-dna",
        IMAGE,
        "--structures",
        table.to_str().unwrap(),
        "--surfaces",
        surf.to_str().unwrap(),
        "--mass",
        "lumped",
        "--k",
        "5",
        "--out",
        out_s,
        "--json",
    ]);
    let names: Vec<&str> = lumped["structures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "Left-A",
            "lh-white-2d",
            "rh-white-2d",
            "lh-pial-2d",
            "rh-pial-2d"
        ]
    );
    let ev = |r: &serde_json::Value, i: usize| r["eigenvalues"][i].as_f64().unwrap();
    assert!(ev(&lumped["structures"][1], 1) < ev(lh, 1));

    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    for (args, needle) in [
        (
            vec![
                "shape-dna",
                "--surfaces",
                empty.to_str().unwrap(),
                "--out",
                out_s,
            ],
            "holds none of lh.white",
        ),
        (
            vec![
                "shape-dna",
                "--surfaces",
                subject_s,
                "--mass",
                "diagonal",
                "--out",
                out_s,
            ],
            "consistent",
        ),
        (vec!["shape-dna", "--out", out_s], "--surfaces"),
    ] {
        let result = digilap(&args);
        assert!(!result.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}
