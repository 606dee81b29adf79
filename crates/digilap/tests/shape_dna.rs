//! ShapeDNA descriptors of label maps: spectra against the sphere's exact eigenvalues, area and
//! volume against the ball's, the largest-component and cavity rules, failures kept per
//! structure, physical units, and the post-processing (normalization, reweighting, asymmetry).

use digilap::shape_dna::{
    aseg_structures, lateral_pairs, normalized, parse_structures, reweighted, shape_dna,
    spectral_distance, Components, Normalization, ShapeDnaOptions, Structure,
};
use digilap::{Grid, Image, ImageData};

const N: usize = 48;

/// A label map of `N³` voxels: `label(p)` for each voxel index `p` (as i64 coordinates).
fn label_map(spacing: f64, label: impl Fn([i64; 3]) -> i32) -> Image {
    let mut data = Vec::with_capacity(N * N * N);
    for z in 0..N as i64 {
        for y in 0..N as i64 {
            for x in 0..N as i64 {
                data.push(label([x, y, z]));
            }
        }
    }
    Image::new(
        [N; 3],
        ImageData::I32(data),
        Grid::isotropic(spacing).unwrap(),
    )
    .unwrap()
}

fn inside(p: [i64; 3], c: [f64; 3], r: f64) -> bool {
    (0..3).map(|a| (p[a] as f64 - c[a]).powi(2)).sum::<f64>() <= r * r
}

/// Label 1: a ball of radius 9 centred at (13.3, 24.1, 23.7); label 2: a ball of radius 6 at
/// (34.2, 23.6, 24.4) and a small ball of radius 2 at (34, 40, 40); label 3: a ball of radius 6
/// at (34.2, 10.4, 12.1) with a cavity of radius 3 (a shell).
fn phantom(spacing: f64) -> Image {
    label_map(spacing, |p| {
        if inside(p, [13.3, 24.1, 23.7], 9.0) {
            1
        } else if inside(p, [34.2, 23.6, 24.4], 6.0) || inside(p, [34.0, 40.0, 40.0], 2.0) {
            2
        } else if inside(p, [34.2, 10.4, 12.1], 6.0) && !inside(p, [34.2, 10.4, 12.1], 3.0) {
            3
        } else {
            0
        }
    })
}

fn structures() -> Vec<Structure> {
    vec![
        Structure::new("ball", &[1]),
        Structure::new("ball-and-blob", &[2]),
        Structure::new("shell", &[3]),
        Structure::new("absent", &[99]),
        Structure::new("two-balls", &[1, 2]),
    ]
}

fn options(k: usize) -> ShapeDnaOptions {
    ShapeDnaOptions {
        k,
        ..ShapeDnaOptions::default()
    }
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn spectra_area_and_volume_of_balls_are_the_sphere_s() {
    let image = phantom(1.0);
    let rows = shape_dna(&image, &structures(), &options(9)).unwrap();
    assert_eq!(rows.len(), 5);
    let names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        ["ball", "ball-and-blob", "shell", "absent", "two-balls"]
    );
    let ball = &rows[0];
    assert!(ball.error.is_none(), "{:?}", ball.error);
    assert_eq!(ball.components, 1);
    let r = 9.0f64;
    // λ_l = l(l+1)/r² with multiplicity 2l + 1: 0, three of 2/r², five of 6/r².
    assert!(ball.eigenvalues[0].abs() < 1e-8, "{:?}", ball.eigenvalues);
    for (i, l) in ball.eigenvalues.iter().enumerate().skip(1) {
        let exact = if i <= 3 { 2.0 } else { 6.0 } / (r * r);
        assert!(relative(*l, exact) < 0.02, "λ{i} = {l}, exact {exact}");
    }
    let pi = std::f64::consts::PI;
    assert!(
        relative(ball.area, 4.0 * pi * r * r) < 0.02,
        "area {}",
        ball.area
    );
    assert!(
        relative(ball.volume, 4.0 / 3.0 * pi * r.powi(3)) < 0.02,
        "volume {}",
        ball.volume
    );
    assert_eq!(ball.volume, ball.voxels as f64);
}

#[test]
fn the_largest_component_is_described_cavities_filled_and_failures_stay_in_their_row() {
    let image = phantom(1.0);
    let rows = shape_dna(&image, &structures(), &options(6)).unwrap();
    // The ball of radius 6 alone, in its own map: the same surface, the same spectrum.
    let alone = label_map(1.0, |p| inside(p, [34.2, 23.6, 24.4], 6.0) as i32);
    let reference = &shape_dna(&alone, &[Structure::new("ball", &[1])], &options(6)).unwrap()[0];
    let blob = &rows[1];
    assert_eq!(blob.components, 2, "ball and blob");
    assert_eq!(blob.surfels, reference.surfels);
    assert!(blob.voxels > reference.voxels);
    assert_eq!(blob.volume, reference.volume);
    for (a, b) in blob.eigenvalues.iter().zip(&reference.eigenvalues).skip(1) {
        assert!(relative(*a, *b) < 1e-7, "{a} vs {b}");
    }
    // The shell: its cavity filled, the solid ball of radius 6 at that place.
    let solid = label_map(1.0, |p| inside(p, [34.2, 10.4, 12.1], 6.0) as i32);
    let solid = &shape_dna(&solid, &[Structure::new("solid", &[1])], &options(6)).unwrap()[0];
    let shell = &rows[2];
    assert_eq!(shell.components, 1);
    assert!(shell.voxels < solid.voxels);
    assert_eq!((shell.surfels, shell.volume), (solid.surfels, solid.volume));
    // The absent label: NaN and a message naming the structure and the cause.
    let absent = &rows[3];
    assert_eq!(absent.error.as_deref(), Some("absent: label 99 absent"));
    assert!(absent.eigenvalues.iter().all(|l| l.is_nan()) && absent.eigenvalues.len() == 6);
    assert!(absent.area.is_nan() && absent.volume.is_nan());
    // Two labels merged: three components (two balls and the blob); the largest is label 1's.
    let two = &rows[4];
    assert_eq!(two.components, 3);
    assert_eq!(two.surfels, rows[0].surfels);
}

#[test]
fn every_component_on_request_gives_one_zero_eigenvalue_each() {
    let image = phantom(1.0);
    let all = ShapeDnaOptions {
        components: Components::All,
        ..options(4)
    };
    let rows = shape_dna(&image, &[Structure::new("ball-and-blob", &[2])], &all).unwrap();
    let l = &rows[0].eigenvalues;
    assert!(l[0].abs() < 1e-8 && l[1].abs() < 1e-8, "{l:?}");
    assert!(l[2] > 1e-3, "{l:?}");
}

#[test]
fn too_small_a_structure_fails_alone_with_its_cause() {
    let image = label_map(1.0, |p| {
        if p == [5, 5, 5] {
            7
        } else {
            inside(p, [24.0, 24.0, 24.0], 5.0) as i32
        }
    });
    let rows = shape_dna(
        &image,
        &[Structure::new("dot", &[7]), Structure::new("ball", &[1])],
        &options(50),
    )
    .unwrap();
    let e = rows[0].error.as_deref().unwrap();
    assert!(
        e.starts_with("dot: 50 eigenvalues asked of a surface of "),
        "{e}"
    );
    assert!(e.contains("too small"), "{e}");
    assert!(rows[1].error.is_none(), "{:?}", rows[1].error);
}

/// Spacing s: lengths scale by s, so eigenvalues by 1/s², areas by s², volumes by s³.
#[test]
fn physical_units_scale_with_the_spacing() {
    let structures = [Structure::new("ball", &[1])];
    let unit = &shape_dna(&phantom(1.0), &structures, &options(5)).unwrap()[0];
    let s = 0.8;
    let scaled = &shape_dna(&phantom(s), &structures, &options(5)).unwrap()[0];
    assert!(relative(scaled.area, unit.area * s * s) < 1e-9);
    assert!(relative(scaled.volume, unit.volume * s * s * s) < 1e-12);
    for (a, b) in scaled.eigenvalues.iter().zip(&unit.eigenvalues).skip(1) {
        assert!(relative(*a, b / (s * s)) < 1e-7, "{a} vs {}", b / (s * s));
    }
}

#[test]
fn post_processing_is_lapy_s() {
    let l = [0.0, 2.0, 2.0, 6.0];
    assert_eq!(normalized(&l, 10.0, 8.0, Normalization::None), l);
    assert_eq!(
        normalized(&l, 10.0, 8.0, Normalization::Surface),
        [0.0, 20.0, 20.0, 60.0]
    );
    assert_eq!(
        normalized(&l, 10.0, 8.0, Normalization::Geometry),
        normalized(&l, 10.0, 8.0, Normalization::Surface)
    );
    let v = normalized(&l, 10.0, 8.0, Normalization::Volume);
    assert!((v[3] - 24.0).abs() < 1e-12, "{v:?}"); // 8^(2/3) = 4
    assert_eq!(reweighted(&l), [0.0, 1.0, 2.0 / 3.0, 1.5]);
    assert_eq!(spectral_distance(&[0.0, 3.0], &[4.0, 0.0]).unwrap(), 5.0);
    assert!(spectral_distance(&[0.0], &[0.0, 1.0]).is_err());
    let names = [
        "Left-Caudate",
        "Right-Caudate",
        "lh-white-2d",
        "rh-white-2d",
        "Left-Lonely",
    ];
    assert_eq!(
        lateral_pairs(&names),
        [
            ("Left-Caudate", "Right-Caudate"),
            ("lh-white-2d", "rh-white-2d")
        ]
    );
    assert_eq!(
        "volume".parse::<Normalization>().unwrap(),
        Normalization::Volume
    );
    assert_eq!("all".parse::<Components>().unwrap(), Components::All);
}

#[test]
fn structure_tables_and_the_aseg_preset() {
    let table = "# name, labels\nLeft-Hippocampus\t17\n\nVentricles 4,5 31\n";
    assert_eq!(
        parse_structures(table).unwrap(),
        [
            Structure::new("Left-Hippocampus", &[17]),
            Structure::new("Ventricles", &[4, 5, 31])
        ]
    );
    for (bad, needle) in [
        ("A\t1\nA\t2\n", "line 2: A is listed twice"),
        ("A\n", "line 1: A has no label ids"),
        ("A\tx\n", "label 'x' of A is not an integer"),
        ("# nothing\n", "no structure"),
    ] {
        let e = parse_structures(bad).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
    let aseg = aseg_structures();
    assert_eq!(aseg.len(), 25);
    let find = |n: &str| aseg.iter().find(|s| s.name == n).unwrap().labels.clone();
    assert_eq!(find("CorpusCallosum"), [251, 252, 253, 254, 255]);
    assert_eq!(find("Cerebellum"), [7, 8, 16, 46, 47]);
    assert_eq!(find("Left-Lateral-Ventricle"), [4, 5, 31]);
    assert_eq!(find("Right-VentralDC"), [60]);
    let names: Vec<&str> = aseg.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(lateral_pairs(&names).len(), 10);
    // Refusals of the whole call.
    let image = phantom(1.0);
    assert!(shape_dna(&image, &[], &options(5)).is_err());
    assert!(shape_dna(&image, &structures(), &options(0)).is_err());
    let twice = [Structure::new("a", &[1]), Structure::new("a", &[2])];
    assert!(shape_dna(&image, &twice, &options(5))
        .unwrap_err()
        .to_string()
        .contains("a is listed twice"));
}

/// In a context: the structures share its threads, progress reaches 1, a cancel stops the call.
#[test]
fn a_context_runs_the_structures_reports_progress_and_cancels() {
    let image = phantom(1.0);
    let context = digilap::Context::new(2).unwrap();
    let mut last = 0.0;
    let rows = context
        .run(
            "shape-dna",
            &mut |fraction, _| {
                assert!(fraction >= last, "progress went back: {last} → {fraction}");
                last = fraction;
                true
            },
            || shape_dna(&image, &structures(), &options(5)),
        )
        .unwrap();
    assert_eq!(rows.len(), 5);
    assert_eq!(last, 1.0);
    let cancelled = context.run("shape-dna", &mut |_, _| false, || {
        shape_dna(&image, &structures(), &options(5))
    });
    assert!(
        matches!(cancelled, Err(digilap::Error::Cancelled)),
        "{:?}",
        cancelled.err()
    );
}

/// BrainPrint's files: the sorted table with NaN for a failure, the asymmetry of the
/// Left/Right pair on the processed eigenvalues, and names that cannot be file names refused.
#[test]
fn brainprint_files_are_written_whole_in_its_layout() {
    use digilap::shape_dna::{asymmetry, processed, write_brainprint, PostProcessing};
    let image = phantom(1.0);
    let structures = [
        Structure::new("Right-x", &[2]),
        Structure::new("Left-x", &[1]),
        Structure::new("Gone", &[99]),
    ];
    let rows = shape_dna(&image, &structures, &options(4)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let post = PostProcessing {
        normalization: Normalization::Volume,
        reweight: true,
    };
    let files = write_brainprint(&rows, dir.path(), "sub", &post).unwrap();
    let table = std::fs::read_to_string(&files.table).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines[0], ",Gone,Left-x,Right-x");
    assert_eq!(lines.len(), 1 + 2 + 4);
    assert!(lines[1].starts_with("area,NaN,"));
    let left = processed(&rows[1], &post);
    let scale = rows[1].volume.powf(2.0 / 3.0);
    assert!((left[3] - rows[1].eigenvalues[3] * scale / 4.0).abs() <= 1e-12 * left[3]);
    assert_eq!(
        lines[6],
        format!("ev3,NaN,{:?},{:?}", left[3], processed(&rows[0], &post)[3])
    );
    let pairs = asymmetry(&rows, &post).unwrap();
    assert_eq!(pairs.len(), 1);
    assert_eq!(pairs[0].0, "Left-x_Right-x");
    let written = std::fs::read_to_string(files.asymmetry.as_ref().unwrap()).unwrap();
    assert_eq!(written, format!("Left-x_Right-x\n{:?}\n", pairs[0].1));
    assert!(files.eigenvectors.is_empty());
    assert!(!dir.path().join("sub.brainprint.csv.partial").exists());
    for bad in ["", "a/b", ".."] {
        assert!(
            write_brainprint(&rows, dir.path(), bad, &post).is_err(),
            "{bad:?}"
        );
    }
}

/// FreeSurfer's binary triangle surface of `mesh` (big-endian, as `mris_convert` writes it).
fn freesurfer_surface(mesh: &digilap::mesh::TriangleMesh) -> Vec<u8> {
    let mut b = vec![0xFF, 0xFF, 0xFE];
    b.extend_from_slice(b"created by test\n\n");
    b.extend_from_slice(&(mesh.vertex_count() as i32).to_be_bytes());
    b.extend_from_slice(&(mesh.triangles().len() as i32).to_be_bytes());
    for c in mesh.positions().iter().flatten() {
        b.extend_from_slice(&(*c as f32).to_be_bytes());
    }
    for v in mesh.triangles().iter().flatten() {
        b.extend_from_slice(&(*v as i32).to_be_bytes());
    }
    b
}

#[test]
fn cortical_surfaces_are_described_by_linear_fem_under_brainprint_names() {
    use digilap::mesh::TriangleMesh;
    use digilap::operators::{LinearFem, MassMatrix};
    use digilap::shape_dna::{shape_dna_cortical_surfaces, shape_dna_meshes};
    use digilap::spectral::{fem_eigenpairs, EigenOptions};
    // A subject directory with surf/lh.white (sphere r = 30 mm), rh.white (r = 31 mm) and a
    // malformed lh.pial; rh.pial missing.
    let dir = std::env::temp_dir().join(format!("digilap-subject-{}", std::process::id()));
    let surf = dir.join("surf");
    std::fs::create_dir_all(&surf).unwrap();
    let left = TriangleMesh::icosphere(30.0, 3).unwrap();
    let right = TriangleMesh::icosphere(31.0, 3).unwrap();
    std::fs::write(surf.join("lh.white"), freesurfer_surface(&left)).unwrap();
    std::fs::write(surf.join("rh.white"), freesurfer_surface(&right)).unwrap();
    std::fs::write(surf.join("lh.pial"), [0xFF, 0xFF, 0xFE, b'x']).unwrap();
    let options = options(10);
    let rows = shape_dna_cortical_surfaces(&dir, &options).unwrap();
    let names: Vec<&str> = rows.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        ["lh-white-2d", "rh-white-2d", "lh-pial-2d", "rh-pial-2d"]
    );
    // The file's f32 coordinates: the same mesh rounded to f32.
    let rounded = |m: &TriangleMesh| {
        let p = m
            .positions()
            .iter()
            .map(|p| p.map(|c| c as f32 as f64))
            .collect();
        TriangleMesh::new(p, m.triangles().to_vec()).unwrap()
    };
    let (left32, right32) = (rounded(&left), rounded(&right));
    let expected = fem_eigenpairs(
        &LinearFem::new(&left32).unwrap(),
        MassMatrix::Consistent,
        10,
        &EigenOptions::default(),
    )
    .unwrap();
    for (a, b) in rows[0].eigenvalues.iter().zip(expected.values()) {
        assert!((a - b).abs() <= 1e-10 * b.abs().max(1e-3), "{a} vs {b}");
    }
    // Sphere r = 30 mm: area 4πr², volume 4πr³/3 (within the icosphere's chord error), λ₁
    // within 2 % of 2/r², the first ≈ 0.
    let r = 30.0;
    assert!(relative(rows[0].area, 4.0 * std::f64::consts::PI * r * r) < 0.01);
    assert!(relative(rows[0].volume, 4.0 * std::f64::consts::PI * r * r * r / 3.0) < 0.02);
    assert!(rows[0].eigenvalues[0].abs() < 1e-9);
    assert!(relative(rows[0].eigenvalues[1], 2.0 / (r * r)) < 0.02);
    assert_eq!(
        (rows[0].surfels, rows[0].components),
        (left.vertex_count(), 1)
    );
    assert!(rows[1].error.is_none() && rows[1].eigenvalues[1] < rows[0].eigenvalues[1]);
    // The malformed and the missing file: NaN rows naming the surface and the cause.
    let pial = rows[2].error.as_deref().unwrap();
    assert!(
        pial.starts_with("lh-pial-2d:") && pial.contains("lh.pial"),
        "{pial}"
    );
    assert!(rows[2].eigenvalues.iter().all(|l| l.is_nan()) && rows[2].area.is_nan());
    let missing = rows[3].error.as_deref().unwrap();
    assert!(
        missing.starts_with("rh-pial-2d:") && missing.contains("not found"),
        "{missing}"
    );
    // The surf/ folder itself works too; a folder without any surface is an error.
    assert_eq!(
        shape_dna_cortical_surfaces(&surf, &options).unwrap()[1].eigenvalues,
        rows[1].eigenvalues
    );
    assert!(shape_dna_cortical_surfaces(&dir.join("nowhere"), &options).is_err());
    // Meshes given directly: the same values; lumped mass below consistent (sphere modes).
    let direct = shape_dna_meshes(&[("rh", &right32)], &options).unwrap();
    assert_eq!(direct[0].eigenvalues, rows[1].eigenvalues);
    let lumped = ShapeDnaOptions {
        mass: MassMatrix::Lumped,
        ..options
    };
    let l = shape_dna_meshes(&[("rh", &right32)], &lumped).unwrap();
    assert!(l[0].eigenvalues[1] < direct[0].eigenvalues[1]);
    // Too few vertices for k: that mesh's row fails, named.
    let tiny = TriangleMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    let rows = shape_dna_meshes(&[("tiny", &tiny), ("rh", &right32)], &options).unwrap();
    assert!(rows[0].error.as_deref().unwrap().starts_with("tiny:"));
    assert!(rows[1].error.is_none());
    assert!(shape_dna_meshes(&[("a", &tiny), ("a", &tiny)], &options).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}
