//! Inputs: shapes, volume files, images with selections, storage.

use super::*;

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
