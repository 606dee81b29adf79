//! Linear finite elements with the consistent mass matrix: the matrices' properties, the
//! generalized eigensolver against a dense reference, and the sphere's exact spectrum.

use digilap::mesh::TriangleMesh;
use digilap::operators::{LaplaceOperator, LinearFem, MassMatrix};
use digilap::spectral::{fem_eigenpairs, first_eigenpairs, EigenOptions};
use nalgebra::DMatrix;

fn dense(n: usize, apply: impl Fn(&[f64], &mut [f64])) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(n, n);
    let mut e = vec![0.0; n];
    let mut col = vec![0.0; n];
    for j in 0..n {
        e.iter_mut().for_each(|v| *v = 0.0);
        e[j] = 1.0;
        apply(&e, &mut col);
        for i in 0..n {
            m[(i, j)] = col[i];
        }
    }
    m
}

#[test]
fn consistent_mass_is_symmetric_with_the_area_and_barycentric_row_sums() {
    let mesh = TriangleMesh::torus(1.0, 0.4, 24, 12).unwrap();
    let fem = LinearFem::new(&mesh).unwrap();
    let n = fem.len();
    let b = dense(n, |x, y| fem.apply_mass(x, y).unwrap());
    assert!((&b - b.transpose()).amax() == 0.0);
    let total: f64 = b.iter().sum();
    assert!((total - mesh.area()).abs() <= 1e-12 * mesh.area());
    let bary = mesh.vertex_areas(digilap::operators::VertexArea::Barycentric);
    for (i, w) in bary.iter().enumerate() {
        assert!((b.row(i).sum() - w).abs() <= 1e-14 * w.max(1.0));
        assert!((fem.lumped_mass()[i] - w).abs() <= 1e-14 * w.max(1.0));
    }
    // Positive definite: the Gram matrix of independent hat functions.
    assert!(b.clone().cholesky().is_some());
    // Stiffness: symmetric, K·1 = 0, PSD.
    let k = dense(n, |x, y| fem.apply_stiffness(x, y).unwrap());
    assert!((&k - k.transpose()).amax() <= 1e-12 * k.amax());
    assert!(k.row_sum().amax() <= 1e-12 * k.amax());
    let scale = k.amax();
    let smallest = k.symmetric_eigen().eigenvalues.min();
    assert!(smallest >= -1e-12 * scale, "{smallest}");
}

#[test]
fn generalized_pairs_match_the_dense_reference_and_are_mass_orthonormal() {
    let mesh = TriangleMesh::icosphere(1.5, 2).unwrap();
    let fem = LinearFem::new(&mesh).unwrap();
    let n = fem.len();
    let b = dense(n, |x, y| fem.apply_mass(x, y).unwrap());
    let k = dense(n, |x, y| fem.apply_stiffness(x, y).unwrap());
    // Naive reference: B = CCᵀ, eigenvalues of C⁻¹ K C⁻ᵀ.
    let c = b.clone().cholesky().unwrap().l();
    let ci = c.clone().try_inverse().unwrap();
    let s = &ci * &k * ci.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let mut reference: Vec<f64> = s.symmetric_eigen().eigenvalues.iter().copied().collect();
    reference.sort_by(f64::total_cmp);
    let wanted = 30;
    let pairs = fem_eigenpairs(
        &fem,
        MassMatrix::Consistent,
        wanted,
        &EigenOptions::default(),
    )
    .unwrap();
    assert_eq!(pairs.len(), wanted);
    let top = reference[wanted - 1];
    for (i, (got, want)) in pairs.values().iter().zip(&reference).enumerate() {
        assert!((got - want).abs() <= 1e-9 * top, "λ{i}: {got} vs {want}");
    }
    for i in 0..wanted {
        let xi = nalgebra::DVector::from_column_slice(pairs.vector(i));
        for j in 0..=i {
            let xj = nalgebra::DVector::from_column_slice(pairs.vector(j));
            let d = (xi.transpose() * &b * &xj)[(0, 0)];
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((d - want).abs() <= 1e-9, "x{i}ᵀBx{j} = {d}");
        }
        // K x = λ B x.
        let r = &k * &xi - pairs.values()[i] * (&b * &xi);
        assert!(r.amax() <= 1e-8 * top, "residual {i}: {}", r.amax());
        // Largest entry positive.
        let big = xi
            .iter()
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
        assert!(big > 0.0);
    }
    assert_eq!(pairs.residuals().len(), wanted);
    assert!(pairs.residuals().iter().all(|r| *r <= 1e-7 * top));
}

#[test]
fn sphere_spectrum_converges_and_consistent_mass_is_above_lumped() {
    // Icosphere of radius 2 (2562 vertices): λ = l(l+1)/r² with multiplicity 2l + 1.
    let r = 2.0;
    let mesh = TriangleMesh::icosphere(r, 4).unwrap();
    let fem = LinearFem::new(&mesh).unwrap();
    let options = EigenOptions::default();
    let consistent = fem_eigenpairs(&fem, MassMatrix::Consistent, 16, &options).unwrap();
    let lumped = fem_eigenpairs(&fem, MassMatrix::Lumped, 16, &options).unwrap();
    let cotan = first_eigenpairs(fem.lumped_operator(), 16, &options).unwrap();
    assert!(consistent.values()[0].abs() < 1e-9);
    let mut i = 1;
    for l in 1..=3usize {
        let exact = (l * (l + 1)) as f64 / (r * r);
        for _ in 0..2 * l + 1 {
            let c = consistent.values()[i];
            assert!(
                (c - exact).abs() <= 0.01 * exact,
                "λ{i} = {c}, exact {exact}"
            );
            // The consistent mass is larger in the Rayleigh quotient's denominator for smooth
            // modes' oscillating part: its eigenvalues lie above the lumped ones here.
            assert!(c > lumped.values()[i], "λ{i}: {c} ≤ {}", lumped.values()[i]);
            i += 1;
        }
    }
    // Lumped is the cotan operator with barycentric areas, the same solver.
    assert_eq!(lumped.values(), cotan.values());
    assert_eq!(fem.lumped_operator().len(), mesh.vertex_count());
}

#[test]
fn bad_requests_are_errors() {
    let mesh = TriangleMesh::icosphere(1.0, 1).unwrap();
    let fem = LinearFem::new(&mesh).unwrap();
    let options = EigenOptions::default();
    assert!(fem_eigenpairs(&fem, MassMatrix::Consistent, fem.len() + 1, &options).is_err());
    let bad = EigenOptions {
        tolerance: f64::NAN,
        ..options
    };
    assert!(fem_eigenpairs(&fem, MassMatrix::Consistent, 4, &bad).is_err());
    assert_eq!(
        fem_eigenpairs(&fem, MassMatrix::Consistent, 0, &options)
            .unwrap()
            .len(),
        0
    );
    // A degenerate triangle is refused at assembly.
    let flat = TriangleMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    assert!(LinearFem::new(&flat).is_err());
}
