//! The paper's experiments and figures: convergence, diffusion, spectra, geodesics, renders.

use super::*;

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
        // (the default polygonal operator is sparse: Krylov with shift-invert)
        let used = run["operators"][0]["method"].as_str().unwrap();
        assert!(used.starts_with(method), "k = {k} of {n}: {used}");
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

/// The default spectral operator is polygonal; a heat operator whose time is too large for the
/// eigenvalues asked says so (stderr and the operator's `warning`), with the expected error.
#[test]
fn spectral_defaults_to_polygonal_and_warns_of_heat_bias() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let base = [
        "spectral", "--shape", "sphere", "--h", "0.2", "--k", "16", "--out", out,
    ];
    let default = json(&[&base[..], &["--json"]].concat());
    assert_eq!(default["operators"][0]["operator"], "polygonal");
    assert!(default["operators"][0]["warning"].is_null());
    let heat = digilap(&[&base[..], &["--operator", "heat", "--json"]].concat());
    assert!(heat.status.success());
    let stderr = String::from_utf8_lossy(&heat.stderr);
    assert!(
        stderr.contains("warning: heat at t = 0.0550: λ15 = "),
        "{stderr}"
    );
    assert!(stderr.contains("% too low"), "{stderr}");
    let report: serde_json::Value = serde_json::from_slice(&heat.stdout).unwrap();
    let warning = report["operators"][0]["warning"].as_str().unwrap();
    assert!(stderr.contains(warning));
}

/// Disconnected surfaces: the spectral command says how many components (and so how many zero
/// eigenvalues) there are.
#[test]
fn spectral_warns_of_several_components() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let run = digilap(&[
        "spectral",
        "--input",
        "data/images/spheres-u8.nii.gz",
        "--k",
        "4",
        "--out",
        out,
        "--json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("warning: the surface has 2 connected components"),
        "{stderr}"
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(report["components"], 2);
    let values = report["eigenvalues"].as_array().unwrap();
    assert!(values[0].as_f64().unwrap().abs() < 1e-8 && values[1].as_f64().unwrap().abs() < 1e-8);
    let one = json(&[
        "spectral", "--shape", "sphere", "--h", "0.3", "--k", "4", "--out", out, "--json",
    ]);
    assert_eq!(one["components"], 1);
}
