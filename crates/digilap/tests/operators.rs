//! Laplace–Beltrami operators: properties, independent re-implementations, ground truth.

use digilap::expr::Expr;
use digilap::ground_truth::GroundTruth;
use digilap::operators::{
    apply_to_vec, build_operator, Combinatorial, Cotan, KernelEvaluation, KernelOperator,
    KernelTime, LaplaceOperator, OperatorInputs, OperatorKind, OperatorOptions, VertexArea,
};
use digilap::shape::{ImplicitShape, Sphere};
use digilap::{
    digitize, parse_shape, Adjacency, DigitalSurface, DualMesh, IntegralInvariant, NormalField,
    SurfelMeasures, Volume,
};

fn surface(shape: &dyn ImplicitShape, h: f64) -> DigitalSurface {
    DigitalSurface::extract(
        digitize(shape, &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap()
}

fn exact_measures(s: &DigitalSurface, shape: &dyn ImplicitShape) -> SurfelMeasures {
    SurfelMeasures::new(s, &NormalField::exact(s, shape)).unwrap()
}

fn all_operators(
    s: &DigitalSurface,
    shape: &dyn ImplicitShape,
    mu: &SurfelMeasures,
) -> Vec<Box<dyn LaplaceOperator>> {
    let mesh = DualMesh::from_surface(s).unwrap();
    let normals = NormalField::exact(s, shape);
    let inputs = OperatorInputs {
        surface: s,
        mesh: Some(&mesh),
        measures: Some(mu),
        shape: Some(shape),
        normals: Some(&normals),
    };
    OperatorKind::ALL
        .iter()
        .map(|&k| build_operator(k, &inputs, &OperatorOptions::default()).unwrap())
        .collect()
}

/// L·1 = 0, diag(w)·L symmetric, diagonal consistent with the CSR, POS where promised.
#[test]
fn property_table_on_the_sphere() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mu = exact_measures(&s, &sphere);
    for op in all_operators(&s, &sphere, &mu) {
        let name = op.name().to_string();
        let n = op.len();
        match op.points() {
            None => assert_eq!(n, s.len(), "{name}"),
            // The pointels of a sphere's quads: V − E + F = 2 with E = 2F.
            Some(p) => assert_eq!((n, p.len()), (s.len() + 2, s.len() + 2), "{name}"),
        }
        let ones = vec![1.0; n];
        let l1 = apply_to_vec(op.as_ref(), &ones).unwrap();
        let scale = op.diagonal().iter().fold(0.0f64, |m, d| m.max(d.abs()));
        assert!(
            l1.iter().all(|v| v.abs() < 1e-12 * scale),
            "{name}: L·1 ≠ 0"
        );
        let csr = op.to_csr(0.0).unwrap();
        let w = op.weights();
        let diag = op.diagonal();
        let mut max_asym = 0.0f64;
        let mut negative_offdiag = 0;
        for i in 0..n {
            assert!(
                (csr.get(i, i) - diag[i]).abs() <= 1e-12 * scale,
                "{name}: diagonal"
            );
            for k in csr.row_ptr[i]..csr.row_ptr[i + 1] {
                let j = csr.cols[k] as usize;
                if j != i && csr.vals[k] < 0.0 {
                    negative_offdiag += 1;
                }
                let a = w[i] * csr.vals[k];
                let b = w[j] * csr.get(j, i);
                max_asym = max_asym.max((a - b).abs());
            }
        }
        let wscale = w.iter().fold(0.0f64, |m, v| m.max(*v)) * scale;
        if op.is_self_adjoint() {
            assert!(
                max_asym <= 1e-12 * wscale,
                "{name}: diag(w)·L not symmetric ({max_asym})"
            );
        } else {
            assert!(max_asym > 1e-3 * wscale, "{name} claims no symmetry");
        }
        // CSR and apply agree on a non-trivial vector.
        let points = op
            .points()
            .map(|p| p.to_vec())
            .unwrap_or_else(|| s.centroids());
        let u: Vec<f64> = (0..n)
            .map(|i| points[i][2].cos() + 0.1 * i as f64 / n as f64)
            .collect();
        let mut a = vec![0.0; n];
        csr.mul_vec(&u, &mut a).unwrap();
        let b = apply_to_vec(op.as_ref(), &u).unwrap();
        let d = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(d <= 1e-11 * scale, "{name}: CSR ≠ apply ({d})");
        match name.as_str() {
            "combi" | "mesh" | "mesh-projected" | "heat" | "mean-value" | "intrinsic-delaunay" => {
                assert_eq!(negative_offdiag, 0, "{name}: POS")
            }
            "heat-extrapolated" | "polygonal" => {
                assert!(negative_offdiag > 0, "{name} is not POS")
            }
            "cotan" => {}
            other => panic!("{other}: no POS expectation"),
        }
    }
}

/// The row-gathering cotan assembly reproduces the triplet-sort reference bit for bit (both sum
/// each vertex's corners in triangle order; an edge's two halves commute), on meshes with and
/// without obtuse triangles, for both area kinds.
#[test]
fn fast_cotan_assembly_equals_the_reference_exactly() {
    let bunny = format!("{}/../../data/bunny-32.vol", env!("CARGO_MANIFEST_DIR"));
    let surfaces = [
        surface(&Sphere::unit(), 0.07),
        DigitalSurface::extract(Volume::read_vol(bunny).unwrap(), Adjacency::Interior).unwrap(),
    ];
    type Soup = (Vec<[f64; 3]>, Vec<[u32; 3]>);
    let mut meshes: Vec<Soup> = surfaces
        .iter()
        .map(|s| {
            let m = DualMesh::from_surface(s).unwrap();
            (m.positions().to_vec(), m.triangles().to_vec())
        })
        .collect();
    // An open mesh (a spherical cap: border vertices have one more neighbour than triangles),
    // which takes the general path.
    let (p, t) = &meshes[0];
    let cap: Vec<[u32; 3]> = t
        .iter()
        .filter(|t| t.iter().all(|&v| p[v as usize][2] > 0.3))
        .copied()
        .collect();
    let mut index = vec![u32::MAX; p.len()];
    let mut cap_positions = Vec::new();
    for &v in cap.iter().flatten() {
        if index[v as usize] == u32::MAX {
            index[v as usize] = cap_positions.len() as u32;
            cap_positions.push(p[v as usize]);
        }
    }
    let cap = cap.iter().map(|t| t.map(|v| index[v as usize])).collect();
    meshes.push((cap_positions, cap));
    for (m, (positions, triangles)) in meshes.iter().enumerate() {
        for area in [VertexArea::Barycentric, VertexArea::MixedVoronoi] {
            let fast = Cotan::new(positions, triangles, area).unwrap();
            // Closed meshes have exactly 3F entries (the in-place path); the cap has more.
            let closed = m < surfaces.len();
            assert_eq!(fast.stiffness().nnz() == 3 * triangles.len(), closed);
            let reference = Cotan::new_reference(positions, triangles, area).unwrap();
            assert_eq!(fast.stiffness(), reference.stiffness());
            assert_eq!(fast.weights(), reference.weights());
        }
    }
    // A soup with a vertex in no triangle, and one with a repeated vertex, are errors.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [5.0, 5.0, 5.0],
    ];
    assert!(Cotan::new(&p, &[[0, 1, 2]], VertexArea::Barycentric).is_err());
    assert!(Cotan::new(&p[..3], &[[0, 1, 1]], VertexArea::Barycentric).is_err());
    assert!(Cotan::new(&p[..3], &[[0, 1, 3]], VertexArea::Barycentric).is_err());
}

/// Cotan weights recomputed independently: angles by acos, edges found by brute force.
#[test]
fn cotan_matches_an_independent_implementation() {
    for spec in ["sphere", "torus:R=1,r=0.4"] {
        let shape = parse_shape(spec).unwrap();
        let s = surface(shape.as_ref(), 0.2);
        let mesh = DualMesh::from_surface(&s).unwrap();
        let cot = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
        let csr = cot.to_csr(0.0).unwrap();
        let p = mesh.positions();
        let mut w = std::collections::HashMap::<(u32, u32), f64>::new();
        let mut area = vec![0.0; p.len()];
        for t in mesh.triangles() {
            for k in 0..3 {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let u: Vec<f64> = (0..3)
                    .map(|d| p[b as usize][d] - p[a as usize][d])
                    .collect();
                let v: Vec<f64> = (0..3)
                    .map(|d| p[c as usize][d] - p[a as usize][d])
                    .collect();
                let nu = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                let angle = ((u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (nu * nv)).acos();
                *w.entry((b.min(c), b.max(c))).or_default() += 0.5 / angle.tan();
                if k == 0 {
                    let ar = 0.5 * nu * nv * angle.sin();
                    for &x in t {
                        area[x as usize] += ar / 3.0;
                    }
                }
            }
        }
        for (&(i, j), &wij) in &w {
            let (i, j) = (i as usize, j as usize);
            assert!(
                (csr.get(i, j) - wij / area[i]).abs() < 1e-12 * (1.0 + csr.get(i, j).abs()),
                "{spec}"
            );
            assert!(
                (csr.get(j, i) - wij / area[j]).abs() < 1e-12 * (1.0 + csr.get(j, i).abs()),
                "{spec}"
            );
        }
        for (i, (a, b)) in cot.weights().iter().zip(&area).enumerate() {
            assert!((a - b).abs() < 1e-14, "{spec}: area {i}");
        }
        // Every off-diagonal entry corresponds to a mesh edge.
        let offdiag: usize = (0..p.len())
            .map(|i| {
                (csr.row_ptr[i]..csr.row_ptr[i + 1])
                    .filter(|&k| csr.cols[k] as usize != i)
                    .count()
            })
            .sum();
        assert_eq!(offdiag, 2 * w.len(), "{spec}");
    }
}

/// Eq. 10 evaluated straight from the definition (exp per pair) matches the lattice-table path.
#[test]
fn heat_operator_matches_the_papers_formula() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.15);
    let mu = exact_measures(&s, &sphere);
    let t = 0.1 * 0.15f64.cbrt();
    let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::Exact).unwrap();
    let u: Vec<f64> = (0..s.len())
        .map(|i| sphere.project(s.centroid(i))[0].exp())
        .collect();
    let got = apply_to_vec(&op, &u).unwrap();
    let c: Vec<[f64; 3]> = (0..s.len()).map(|i| s.centroid(i)).collect();
    let m = mu.values();
    for i in (0..s.len()).step_by(7) {
        let mut acc = 0.0;
        for j in 0..s.len() {
            let d2: f64 = (0..3).map(|a| (c[i][a] - c[j][a]).powi(2)).sum();
            acc += (-d2 / (4.0 * t)).exp() * m[j] * (u[j] - u[i]);
        }
        let want = acc / (4.0 * std::f64::consts::PI * t * t);
        assert!(
            (got[i] - want).abs() < 1e-12 * (1.0 + want.abs()),
            "{i}: {} vs {want}",
            got[i]
        );
    }
    // The mesh operator of eq. 9, face by face.
    let mesh = DualMesh::from_surface(&s).unwrap();
    let op = KernelOperator::mesh(&s, &mesh, t, KernelEvaluation::Exact).unwrap();
    let got = apply_to_vec(&op, &u).unwrap();
    let p = mesh.positions();
    for i in (0..s.len()).step_by(11) {
        let mut acc = 0.0;
        for tri in mesh.triangles() {
            let [a, b, cc] = tri.map(|v| p[v as usize]);
            let e1: Vec<f64> = (0..3).map(|d| b[d] - a[d]).collect();
            let e2: Vec<f64> = (0..3).map(|d| cc[d] - a[d]).collect();
            let cr = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let af = 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
            for &v in tri {
                let d2: f64 = (0..3).map(|d| (p[v as usize][d] - p[i][d]).powi(2)).sum();
                acc += af / 3.0 * (-d2 / (4.0 * t)).exp() * (u[v as usize] - u[i]);
            }
        }
        let want = acc / (4.0 * std::f64::consts::PI * t * t);
        assert!(
            (got[i] - want).abs() < 1e-11 * (1.0 + want.abs()),
            "mesh {i}: {} vs {want}",
            got[i]
        );
    }
}

/// Truncated and gridded (FFT) sums stay within the tolerance of the exact ones (sphere, torus,
/// bunny), for the paper's t, DGtal's t and a small t.
#[test]
fn truncated_kernel_sums_meet_the_tolerance() {
    let tol = 1e-9;
    let check = |s: &DigitalSurface, mu: &SurfelMeasures, t: f64, u: &[f64], what: &str| {
        let exact = KernelOperator::heat(s, mu, t, KernelEvaluation::Exact).unwrap();
        let a = apply_to_vec(&exact, u).unwrap();
        let max = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for evaluation in [
            KernelEvaluation::Truncated { tolerance: tol },
            KernelEvaluation::Gridded { tolerance: tol },
            KernelEvaluation::Fast { tolerance: tol },
        ] {
            let fast = KernelOperator::heat(s, mu, t, evaluation).unwrap();
            let b = apply_to_vec(&fast, u).unwrap();
            let err = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                err <= tol * max,
                "{what} {evaluation:?}: {err} > {tol}·{max}"
            );
            // The diagonal is consistent with L·1 = 0 to the same accuracy.
            let d = fast.diagonal();
            let de = exact.diagonal();
            let dmax = de.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let derr = d
                .iter()
                .zip(&de)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                derr <= 1e-8 * dmax,
                "{what} {evaluation:?}: diagonal {derr}"
            );
        }
    };
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.1);
    let mu = exact_measures(&s, &sphere);
    let u: Vec<f64> = (0..s.len()).map(|i| s.centroid(i)[2].cos()).collect();
    for t in [
        KernelTime::Paper,
        KernelTime::Dgtal,
        KernelTime::Value(0.002),
    ] {
        check(&s, &mu, t.at(0.1, 1.0).unwrap(), &u, "sphere");
    }
    let torus = parse_shape("torus:R=1,r=0.4").unwrap();
    let s = surface(torus.as_ref(), 0.08);
    let mu = exact_measures(&s, torus.as_ref());
    let u: Vec<f64> = (0..s.len())
        .map(|i| s.centroid(i)[0] * s.centroid(i)[1])
        .collect();
    check(&s, &mu, 0.005, &u, "torus");
    let path = format!("{}/../../data/bunny-32.vol", env!("CARGO_MANIFEST_DIR"));
    let s = DigitalSurface::extract(Volume::read_vol(path).unwrap(), Adjacency::Interior).unwrap();
    let mu = SurfelMeasures::new(
        &s,
        &NormalField::integral_invariant(&s, &IntegralInvariant::new(3.0, 0.0, 1.0).unwrap())
            .unwrap(),
    )
    .unwrap();
    let u: Vec<f64> = (0..s.len())
        .map(|i| (0.2 * s.centroid(i)[1]).sin())
        .collect();
    check(&s, &mu, 3.0, &u, "bunny-32");
}

/// The heat operator converges on the sphere, and extrapolation reduces its bias.
#[test]
fn heat_operators_converge_on_the_sphere() {
    let sphere = Sphere::unit();
    let f = Expr::parse("cos(z)").unwrap();
    let mut heat = Vec::new();
    let mut extra = Vec::new();
    for h in [0.1, 0.05] {
        let s = surface(&sphere, h);
        let mu = exact_measures(&s, &sphere);
        let g = GroundTruth::new(&s, &sphere, &f).unwrap();
        let t = KernelTime::Paper.at(h, 1.0).unwrap();
        let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::Exact).unwrap();
        heat.push(g.errors(&apply_to_vec(&op, &g.values).unwrap()).unwrap().0);
        let ex = digilap::operators::Extrapolated::new(op).unwrap();
        extra.push(g.errors(&apply_to_vec(&ex, &g.values).unwrap()).unwrap().0);
    }
    assert!(heat[1] < heat[0], "{heat:?}");
    assert!(
        extra[1] < 0.6 * heat[1],
        "extrapolated {extra:?} vs heat {heat:?}"
    );
    assert!(heat[1] < 0.08, "{heat:?}");
}

#[test]
fn combinatorial_counts_neighbours() {
    let s = surface(&Sphere::unit(), 0.2);
    let op = Combinatorial::new(&s);
    let mut e = vec![0.0; s.len()];
    e[5] = 1.0;
    let out = apply_to_vec(&op, &e).unwrap();
    assert_eq!(out[5], -4.0);
    for j in s.neighbors(5) {
        assert_eq!(out[j as usize], 1.0);
    }
    assert_eq!(out.iter().filter(|v| **v != 0.0).count(), 5);
}

#[test]
fn bad_arguments_are_errors() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mu = exact_measures(&s, &sphere);
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::Exact).unwrap();
    let mut out = vec![0.0; s.len()];
    assert!(op.apply(&vec![0.0; s.len() - 1], &mut out).is_err());
    let mut bad = vec![0.0; s.len()];
    bad[3] = f64::NAN;
    assert!(op.apply(&bad, &mut out).is_err());
    assert!(KernelOperator::heat(&s, &mu, f64::NAN, KernelEvaluation::Exact).is_err());
    assert!(KernelOperator::heat(&s, &mu, -1.0, KernelEvaluation::Exact).is_err());
    assert!(KernelOperator::heat(
        &s,
        &mu,
        0.05,
        KernelEvaluation::Truncated { tolerance: 0.0 }
    )
    .is_err());
    assert!("heat-x".parse::<OperatorKind>().is_err());
    assert!("-3".parse::<KernelTime>().is_err());
    let inputs = OperatorInputs {
        surface: &s,
        mesh: None,
        measures: None,
        shape: None,
        normals: None,
    };
    assert!(build_operator(OperatorKind::Heat, &inputs, &OperatorOptions::default()).is_err());
    assert!(build_operator(
        OperatorKind::MeshProjected,
        &inputs,
        &OperatorOptions::default()
    )
    .is_err());
}

/// The gridded sums of the projected mesh operator (points off the lattice) and of the
/// extrapolated operator also meet the tolerance.
#[test]
fn gridded_mesh_projected_and_extrapolated_meet_the_tolerance() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.1);
    let mesh = DualMesh::from_surface(&s).unwrap();
    let t = KernelTime::Paper.at(0.1, 1.0).unwrap();
    let u: Vec<f64> = (0..s.len()).map(|i| s.centroid(i)[0].exp()).collect();
    let tol = 1e-9;
    let max_err = |a: &[f64], b: &[f64]| {
        let max = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        err / max
    };
    let exact = KernelOperator::mesh_projected(&mesh, &sphere, t, KernelEvaluation::Exact).unwrap();
    let gridded = KernelEvaluation::Gridded { tolerance: tol };
    let fast = KernelOperator::mesh_projected(&mesh, &sphere, t, gridded).unwrap();
    assert!(fast.parameters().contains("grid="), "{}", fast.parameters());
    let rel = max_err(
        &apply_to_vec(&exact, &u).unwrap(),
        &apply_to_vec(&fast, &u).unwrap(),
    );
    assert!(rel <= tol, "mesh-projected: {rel}");
    let mu = exact_measures(&s, &sphere);
    let heat = |e| KernelOperator::heat(&s, &mu, t, e).unwrap();
    let ex = digilap::operators::Extrapolated::new(heat(KernelEvaluation::Exact)).unwrap();
    let fx = digilap::operators::Extrapolated::new(heat(gridded)).unwrap();
    let rel = max_err(
        &apply_to_vec(&ex, &u).unwrap(),
        &apply_to_vec(&fx, &u).unwrap(),
    );
    // Each half meets ε relative to its own maximum; the combination stays within a few ε.
    assert!(rel <= 4.0 * tol, "extrapolated: {rel}");
    // Exact rows agree with the full exact product.
    let rows = [0, 17, s.len() - 1];
    let reference = heat(KernelEvaluation::Exact);
    let full = apply_to_vec(&reference, &u).unwrap();
    let some = reference.apply_rows_exact(&u, &rows).unwrap();
    for (k, &r) in rows.iter().enumerate() {
        assert_eq!(some[k], full[r]);
    }
}

/// Eq. 10 and the ground truth recomputed from scratch on several shapes and functions: the
/// operator's fast default path against a direct evaluation of the formula with `exp`.
#[test]
fn heat_operator_on_several_shapes_and_functions() {
    for (spec, h) in [
        ("torus:R=1,r=0.4", 0.1),
        ("ellipsoid:a=1,b=0.8,c=0.6", 0.1),
        ("goursat", 1.0),
    ] {
        let shape = parse_shape(spec).unwrap();
        let s = surface(shape.as_ref(), h);
        let mu = exact_measures(&s, shape.as_ref());
        let t = KernelTime::Paper.at(h, 1.0).unwrap();
        let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
        let c: Vec<[f64; 3]> = (0..s.len()).map(|i| s.centroid(i)).collect();
        for text in ["x*y+z", "cos(z)", "exp(0.1*x)"] {
            let f = Expr::parse(text).unwrap();
            let xi: Vec<[f64; 3]> = c.iter().map(|&p| shape.project(p)).collect();
            let u: Vec<f64> = xi.iter().map(|&p| f.value(p)).collect();
            let got = apply_to_vec(&op, &u).unwrap();
            let mut max = 0.0f64;
            let mut err = 0.0f64;
            for i in (0..s.len()).step_by(13) {
                let mut acc = 0.0;
                for j in 0..s.len() {
                    let d2: f64 = (0..3).map(|a| (c[i][a] - c[j][a]).powi(2)).sum();
                    acc += (-d2 / (4.0 * t)).exp() * mu.values()[j] * (u[j] - u[i]);
                }
                let want = acc / (4.0 * std::f64::consts::PI * t * t);
                max = max.max(want.abs());
                err = err.max((got[i] - want).abs());
            }
            assert!(err <= 1e-9 * max, "{spec} {text}: {err} vs {max}");
            // The ground truth is defined (finite) on every surfel of each shape.
            let g = GroundTruth::new(&s, shape.as_ref(), &f).unwrap();
            assert!(g.laplacian.iter().all(|v| v.is_finite()), "{spec} {text}");
        }
    }
}

/// The cotan matrix written as Matrix Market with its OFF mesh, read back, checked against an
/// independent cotan computed on the mesh read from the file.
#[test]
fn cotan_matrix_market_matches_the_exported_mesh() {
    let s = surface(&Sphere::unit(), 0.25);
    let mesh = DualMesh::from_surface(&s).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let off = dir.path().join("m.off");
    digilap::mesh_io::write_mesh(
        &off,
        digilap::mesh_io::MeshFormat::Off,
        mesh.positions(),
        mesh.triangles(),
        &Default::default(),
    )
    .unwrap();
    let cot = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
    let mut mtx = Vec::new();
    cot.to_csr(0.0)
        .unwrap()
        .write_matrix_market(&mut mtx)
        .unwrap();
    // Read both files back.
    let text = std::fs::read_to_string(&off).unwrap();
    let mut lines = text.lines().skip(1);
    let counts: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let p: Vec<[f64; 3]> = (0..counts[0])
        .map(|_| {
            let v: Vec<f64> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let tris: Vec<[usize; 3]> = (0..counts[1])
        .map(|_| {
            let v: Vec<usize> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .skip(1)
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let mut entries = std::collections::HashMap::<(usize, usize), f64>::new();
    for line in String::from_utf8(mtx)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('%'))
        .skip(1)
    {
        let v: Vec<&str> = line.split_whitespace().collect();
        entries.insert(
            (
                v[0].parse::<usize>().unwrap() - 1,
                v[1].parse::<usize>().unwrap() - 1,
            ),
            v[2].parse().unwrap(),
        );
    }
    // Independent cotan: L_ij = (cot α + cot β) / (2 A_i), A_i = ⅓ incident area.
    let n = p.len();
    let mut area = vec![0.0; n];
    let mut w = std::collections::HashMap::<(usize, usize), f64>::new();
    for t in &tris {
        let e = |a: usize, b: usize| [p[b][0] - p[a][0], p[b][1] - p[a][1], p[b][2] - p[a][2]];
        let (u, v) = (e(t[0], t[1]), e(t[0], t[2]));
        let cr = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let a = 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
        for k in 0..3 {
            area[t[k]] += a / 3.0;
            let (o, i, j) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let (x, y) = (e(o, i), e(o, j));
            let dot = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
            let cot = dot / (2.0 * a);
            *w.entry((i, j)).or_default() += cot;
            *w.entry((j, i)).or_default() += cot;
        }
    }
    let mut checked = 0;
    for (&(i, j), &wij) in &w {
        let want = wij / (2.0 * area[i]);
        let got = entries[&(i, j)];
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "({i}, {j}): {got} vs {want}"
        );
        checked += 1;
    }
    for i in 0..n {
        let row: f64 = w
            .iter()
            .filter(|((a, _), _)| *a == i)
            .map(|(_, v)| v)
            .sum::<f64>()
            / (2.0 * area[i]);
        assert!(
            (entries[&(i, i)] + row).abs() <= 1e-12 * row.abs(),
            "diagonal {i}"
        );
    }
    assert_eq!(entries.len(), checked + n);
}

/// The symmetric dense form `S = −W^{1/2} L W^{−1/2}` (lower triangle) of every operator equals
/// the one built from its CSR, for the kernel operators' direct fill too, with and without a
/// drop tolerance; `S` is symmetric PSD-consistent (`S·√w = 0`).
#[test]
fn symmetric_dense_form_matches_the_csr() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.25);
    let mu = exact_measures(&s, &sphere);
    for op in all_operators(&s, &sphere, &mu) {
        if !op.is_self_adjoint() {
            let e = op.symmetric_dense_lower(0.0).unwrap_err().to_string();
            assert!(e.contains("not self-adjoint"), "{e}");
            continue;
        }
        for drop in [0.0, 1e-3] {
            let n = op.len();
            let dense = op.symmetric_dense_lower(drop).unwrap();
            let csr = op.to_csr(drop).unwrap();
            let w = op.weights();
            let mut reference = vec![0.0; n * n];
            for i in 0..n {
                for p in csr.row_ptr[i]..csr.row_ptr[i + 1] {
                    let j = csr.cols[p] as usize;
                    if j <= i {
                        reference[j * n + i] = -(w[i] / w[j]).sqrt() * csr.vals[p];
                    }
                }
            }
            let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (k, (a, b)) in dense.iter().zip(&reference).enumerate() {
                let (r, c) = (k % n, k / n);
                assert!(
                    (a - b).abs() <= 1e-12 * scale,
                    "{} drop {drop}: S[{r},{c}] = {a} vs {b}",
                    op.name()
                );
                if r < c {
                    assert_eq!(*a, 0.0);
                }
            }
            // S·√w = 0 (L·1 = 0).
            let sw: Vec<f64> = w.iter().map(|v| v.sqrt()).collect();
            for r in 0..n {
                let row: f64 = (0..n).map(|c| dense[r.min(c) * n + r.max(c)] * sw[c]).sum();
                assert!(
                    row.abs() <= 1e-10 * scale,
                    "{}: (S√w)_{r} = {row}",
                    op.name()
                );
            }
        }
    }
}

#[test]
fn block_application_equals_single_applications() {
    // Every operator kind (the kernel ones on their lattice passes or grid, the sparse ones by
    // the default loop): a block of three vectors gives each vector's single application.
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mu = exact_measures(&s, &sphere);
    let n = s.len();
    let columns: Vec<Vec<f64>> = (0..3)
        .map(|j| {
            (0..n)
                .map(|i| {
                    let p = s.position(i);
                    (p[0] * (j + 1) as f64).sin() + p[1] * p[2] - 0.1 * j as f64
                })
                .collect()
        })
        .collect();
    let block: Vec<f64> = columns.concat();
    let operators = all_operators(&s, &sphere, &mu);
    assert!(
        operators
            .iter()
            .any(|op| op.parameters().contains("separable-lattice")),
        "the lattice passes' block path is exercised"
    );
    // The surfel operators (polygonal's pointels are another size).
    for op in operators.into_iter().filter(|op| op.points().is_none()) {
        let mut out = vec![0.0; 3 * n];
        op.apply_block(&block, &mut out).unwrap();
        for (j, u) in columns.iter().enumerate() {
            let single = apply_to_vec(op.as_ref(), u).unwrap();
            let got = &out[j * n..(j + 1) * n];
            assert!(
                single
                    .iter()
                    .zip(got)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{}: vector {j} differs from its single application",
                op.name()
            );
        }
        // An empty block is nothing to do; a length that is not a multiple of n, mismatched
        // outputs and NaN are errors.
        op.apply_block(&[], &mut []).unwrap();
        assert!(op
            .apply_block(&block[..3 * n - 1], &mut out[..3 * n - 1])
            .is_err());
        assert!(op.apply_block(&block, &mut out[..2 * n]).is_err());
        let mut bad = block.clone();
        bad[n + 5] = f64::NAN;
        let err = op.apply_block(&bad, &mut out).unwrap_err().to_string();
        assert!(err.contains("vector 1"), "{err}");
    }
}
