//! Meshes in: voxelization of intact and broken meshes against the digitized shape and the
//! brute-force winding number, spectra through the voxelization route, values carried back to
//! the mesh's vertices, and the operators on a caller's own mesh.

use digilap::mesh::TriangleMesh;
use digilap::operators::{
    build_mesh_operator, build_operator, KernelEvaluation, KernelTime, OperatorInputs,
    OperatorKind, OperatorOptions, VertexArea,
};
use digilap::shape::Sphere;
use digilap::spectral::{orthonormality_defect, smallest_eigenpairs, EigenOptions, Eigenpairs};
use digilap::transfer::Transfer;
use digilap::voxelize::{voxelize, voxelize_brute_force, MeshGrid};
use digilap::{
    digitize, Adjacency, DigitalSurface, DualMesh, IntegralInvariant, NormalField, SurfelMeasures,
    Volume,
};

/// A deterministic pseudo-random sequence in [0, 1).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The icosphere with 10 % of its faces removed, 5 % flipped, 2 % duplicated and a
/// non-manifold fin (three triangles on one edge, sticking out by 0.3).
fn damaged(mesh: &TriangleMesh) -> TriangleMesh {
    let mut rnd = uniform(7);
    let mut positions = mesh.positions().to_vec();
    let mut triangles = Vec::new();
    for t in mesh.triangles() {
        let r = rnd();
        if r < 0.10 {
            continue;
        }
        if r < 0.15 {
            triangles.push([t[0], t[2], t[1]]);
        } else {
            triangles.push(*t);
        }
        if rnd() < 0.02 {
            triangles.push(*t);
        }
    }
    let [a, b, _] = triangles[0];
    let (pa, pb) = (positions[a as usize], positions[b as usize]);
    let tip = [0, 1, 2].map(|k| 0.5 * (pa[k] + pb[k]) * 1.3);
    positions.push(tip);
    let tip = positions.len() as u32 - 1;
    triangles.push([a, b, tip]);
    TriangleMesh::new(positions, triangles).unwrap()
}

fn surface_of(volume: Volume) -> (DigitalSurface, SurfelMeasures) {
    let h = volume.h();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let ii = IntegralInvariant::dgtal(h).unwrap();
    let normals = NormalField::integral_invariant(&surface, &ii).unwrap();
    let mu = SurfelMeasures::new(&surface, &normals).unwrap();
    (surface, mu)
}

/// The first 25 eigenpairs (l ≤ 4 on a sphere) of the heat-extrapolated operator at t = 0.02.
fn spectrum(surface: &DigitalSurface, mu: &SurfelMeasures) -> Eigenpairs {
    let options = OperatorOptions {
        t: KernelTime::Value(0.02),
        ..Default::default()
    };
    let inputs = OperatorInputs {
        surface,
        mesh: None,
        measures: Some(mu),
        shape: None,
        normals: None,
    };
    let op = build_operator(OperatorKind::HeatExtrapolated, &inputs, &options).unwrap();
    smallest_eigenpairs(op.as_ref(), 25, &EigenOptions::default()).unwrap()
}

fn sphere_eigenvalue(i: usize) -> f64 {
    let l = (i as f64).sqrt().floor();
    l * (l + 1.0)
}

#[test]
fn an_icosphere_voxelizes_like_the_digitized_sphere_and_has_its_spectrum() {
    let h = 0.05;
    let mesh = TriangleMesh::icosphere(1.0, 6).unwrap();
    assert!(mesh.triangle_count() >= 40_000);
    let volume = voxelize(&mesh, MeshGrid::Step(h)).unwrap();
    let gauss = digitize(&Sphere::unit(), &digilap::Digitization::step(h)).unwrap();
    // Same lattice h·Z³: compare voxel by voxel away from the surface.
    let mut near_differences = 0;
    let o = volume.origin();
    let [nx, ny, nz] = volume.dims();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = [o[0] + i as i64, o[1] + j as i64, o[2] + k as i64];
                let r = p
                    .iter()
                    .map(|&c| (h * c as f64).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let (a, b) = (volume.is_inside(p), gauss.is_inside(p));
                if (r - 1.0).abs() > h {
                    assert_eq!(a, b, "voxel {p:?} at radius {r}");
                } else if a != b {
                    near_differences += 1;
                }
            }
        }
    }
    println!(
        "icosphere (81920 faces) at h = {h}: {} voxels inside, {near_differences} differ from \
         the Gauss digitization within one voxel of the sphere",
        volume.inside_count()
    );

    let (surface, mu) = surface_of(volume);
    let pairs = spectrum(&surface, &mu);
    for i in 1..25 {
        let rel = (pairs.values()[i] - sphere_eigenvalue(i)).abs() / sphere_eigenvalue(i);
        assert!(rel < 0.02, "eigenvalue {i}: {} ({rel})", pairs.values()[i]);
    }

    // Eigenvectors carried back to the icosphere's vertices stay orthonormal under the mesh's
    // own lumped mass.
    let transfer = Transfer::new(&surface, Some(&mu), mesh.positions(), None).unwrap();
    let mass = mesh.vertex_areas(VertexArea::Barycentric);
    let on_mesh: Vec<Vec<f64>> = (0..25)
        .map(|i| transfer.apply(pairs.vector(i)).unwrap())
        .collect();
    // The same with the mesh's mass rescaled to the digital area (Σμ): what the transfer
    // itself adds.
    let vectors: Vec<&[f64]> = on_mesh.iter().map(Vec::as_slice).collect();
    let defect = orthonormality_defect(&vectors, &mass).unwrap();
    let area_ratio = mu.total_area() / mesh.area();
    let scaled: Vec<f64> = mass.iter().map(|m| m * area_ratio).collect();
    let rescaled = orthonormality_defect(&vectors, &scaled).unwrap();
    // The digital measures' own area error bounds what any transfer can reach (the constant
    // mode's norm is the area ratio); the transfer may add at most 2e-3 to it.
    let area_error = (mu.total_area() / mesh.area() - 1.0).abs();
    println!(
        "M-orthonormality defect of 25 transferred eigenvectors: {defect:.2e} (area error of \
         the digital measures {area_error:.2e}; {rescaled:.2e} with the mesh's mass rescaled to \
         the digital area)"
    );
    assert!(defect < area_error + 2e-3, "{defect}");
    assert!(rescaled < 2e-3, "{rescaled}");

    // The damaged icosphere: the same solid, hence the same spectrum.
    let broken = damaged(&mesh);
    let top = broken.topology();
    assert!(top.boundary_edges > 0 && top.non_manifold_edges > 0 && top.inconsistent_edges > 0);
    let err = build_mesh_operator(OperatorKind::Cotan, &broken, &OperatorOptions::default())
        .err()
        .expect("cotan on a broken mesh")
        .to_string();
    assert!(err.contains("voxelize"), "{err}");
    let (damaged_surface, damaged_mu) = surface_of(voxelize(&broken, MeshGrid::Step(h)).unwrap());
    let damaged_pairs = spectrum(&damaged_surface, &damaged_mu);
    let mut worst = 0.0f64;
    for i in 1..25 {
        let (a, b) = (damaged_pairs.values()[i], pairs.values()[i]);
        worst = worst.max((a - b).abs() / b);
    }
    println!("damaged icosphere: eigenvalues within {worst:.2e} of the intact one's");
    assert!(worst < 0.02, "{worst}");
}

#[test]
fn fast_voxelization_equals_the_brute_force_winding_number() {
    let mesh = TriangleMesh::icosphere(1.0, 3).unwrap();
    let grid = MeshGrid::Resolution(24);
    assert_eq!(
        voxelize(&mesh, grid).unwrap(),
        voxelize_brute_force(&mesh, grid).unwrap()
    );
    let broken = damaged(&mesh);
    let (fast, slow) = (
        voxelize(&broken, grid).unwrap(),
        voxelize_brute_force(&broken, grid).unwrap(),
    );
    let differ = fast
        .data()
        .iter()
        .zip(slow.data())
        .filter(|(a, b)| a != b)
        .count();
    // A damaged mesh has winding numbers near ½ at its holes; the fast evaluation (within
    // 2.6e-2) may decide those few voxels differently.
    assert!(
        differ <= fast.inside_count() / 200,
        "{differ} voxels differ"
    );
}

#[test]
fn a_torus_mesh_voxelizes_to_a_genus_one_surface() {
    let mesh = TriangleMesh::torus(1.0, 0.4, 96, 48).unwrap();
    let top = mesh.check_manifold().unwrap();
    assert!(top.is_closed_manifold());
    assert_eq!(top.euler_characteristic, 0);
    assert!(mesh.signed_volume() > 0.0);
    let surface = DigitalSurface::extract(
        voxelize(&mesh, MeshGrid::Resolution(64)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    assert_eq!(surface.euler_characteristic(), 0);
    assert_eq!(surface.components().0, 1);
}

#[test]
fn operators_on_a_callers_mesh_equal_the_dual_mesh_operators() {
    let volume = digitize(&Sphere::unit(), &digilap::Digitization::step(0.1)).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let dual = DualMesh::from_surface(&surface).unwrap();
    let mesh = TriangleMesh::new(dual.positions().to_vec(), dual.triangles().to_vec()).unwrap();
    let options = OperatorOptions {
        t: KernelTime::Value(0.05),
        evaluation: KernelEvaluation::Exact,
        ..Default::default()
    };
    let inputs = OperatorInputs {
        surface: &surface,
        mesh: Some(&dual),
        measures: None,
        shape: None,
        normals: None,
    };
    let u: Vec<f64> = dual
        .positions()
        .iter()
        .map(|p| p[0] * p[2] + p[1])
        .collect();
    for area in [VertexArea::Barycentric, VertexArea::MixedVoronoi] {
        let options = OperatorOptions {
            vertex_area: area,
            ..options
        };
        let ours = build_mesh_operator(OperatorKind::Cotan, &mesh, &options).unwrap();
        let theirs = build_operator(OperatorKind::Cotan, &inputs, &options).unwrap();
        assert_eq!(ours.weights(), theirs.weights());
        let (a, b) = (ours.to_csr(0.0).unwrap(), theirs.to_csr(0.0).unwrap());
        assert_eq!((a.row_ptr, a.cols, a.vals), (b.row_ptr, b.cols, b.vals));
    }
    let ours = build_mesh_operator(OperatorKind::Mesh, &mesh, &options).unwrap();
    let theirs = build_operator(OperatorKind::Mesh, &inputs, &options).unwrap();
    assert_eq!(ours.name(), "mesh");
    let (mut x, mut y) = (vec![0.0; u.len()], vec![0.0; u.len()]);
    ours.apply(&u, &mut x).unwrap();
    theirs.apply(&u, &mut y).unwrap();
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = x
        .iter()
        .zip(&y)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff <= 1e-12 * scale, "{diff} vs {scale}");
    // heat on the mesh with barycentric areas is Belkin's mesh operator.
    let heat = build_mesh_operator(OperatorKind::Heat, &mesh, &options).unwrap();
    let mut z = vec![0.0; u.len()];
    heat.apply(&u, &mut z).unwrap();
    assert_eq!(heat.weights(), ours.weights());
    assert!(z
        .iter()
        .zip(&x)
        .all(|(a, b)| (a - b).abs() <= 1e-12 * scale));
    for kind in [OperatorKind::Combi, OperatorKind::MeshProjected] {
        assert!(build_mesh_operator(kind, &mesh, &options).is_err());
    }
}
