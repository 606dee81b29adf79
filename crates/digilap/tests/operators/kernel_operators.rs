//! The heat-kernel operators: the paper's formula, kernel-sum tolerances, convergence on the
//! sphere and other shapes.

use super::*;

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
