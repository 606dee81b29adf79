//! Spectral decomposition: dense against Krylov, multiplicities on the sphere, the continuous
//! spectrum of the heat operator, M-orthonormality, reconstruction.

use digilap::operators::{
    Combinatorial, Cotan, KernelEvaluation, KernelOperator, LaplaceOperator, VertexArea,
};
use digilap::shape::{ImplicitShape, Sphere};
use digilap::spectral::{
    dense_eigenpairs, smallest_eigenpairs, EigenOptions, Eigenpairs, SpectralTransform,
};
use digilap::{digitize, Adjacency, DigitalSurface, DualMesh, NormalField, SurfelMeasures};

fn sphere_surface(h: f64) -> (DigitalSurface, SurfelMeasures) {
    let sphere = Sphere::unit();
    let s = DigitalSurface::extract(
        digitize(&sphere, &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let mu = SurfelMeasures::new(&s, &NormalField::exact(&s, &sphere)).unwrap();
    (s, mu)
}

/// The first `k` eigenvalues of `a` and `b` agree within `tolerance`.
fn assert_same_values(a: &Eigenpairs, b: &Eigenpairs, k: usize, tolerance: f64) {
    for i in 0..k {
        let (x, y) = (a.values()[i], b.values()[i]);
        assert!((x - y).abs() < tolerance, "λ_{i}: {} against {}", x, y);
    }
}

/// `max |⟨x_i, x_j⟩_M − δ_ij|` over the first `k` pairs.
fn orthonormality_defect(p: &Eigenpairs, k: usize) -> f64 {
    let vectors: Vec<&[f64]> = (0..k).map(|i| p.vector(i)).collect();
    digilap::spectral::orthonormality_defect(&vectors, p.weights()).unwrap()
}

/// Legendre polynomial `P_l(s)`.
fn legendre(l: usize, s: f64) -> f64 {
    let (mut p0, mut p1) = (1.0, s);
    if l == 0 {
        return 1.0;
    }
    for k in 1..l {
        let p2 = ((2 * k + 1) as f64 * s * p1 - k as f64 * p0) / (k + 1) as f64;
        p0 = p1;
        p1 = p2;
    }
    p1
}

/// Eigenvalue of degree `l` of the continuous heat operator on the unit sphere (Funk–Hecke):
/// `λ_l(t) = (1/4πt²)·2π ∫_{−1}^{1} e^{−(1−s)/2t} (1 − P_l(s)) ds` (|x − y|² = 2 − 2s).
fn continuous_heat_eigenvalue(l: usize, t: f64) -> f64 {
    let m = 200_000;
    let f = |s: f64| (-(1.0 - s) / (2.0 * t)).exp() * (1.0 - legendre(l, s));
    let hstep = 2.0 / m as f64;
    let mut sum = f(-1.0) + f(1.0);
    for i in 1..m {
        let s = -1.0 + i as f64 * hstep;
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(s);
    }
    let integral = sum * hstep / 3.0;
    2.0 * std::f64::consts::PI * integral / (4.0 * std::f64::consts::PI * t * t)
}

#[test]
fn continuous_spectrum_quadrature_matches_the_design_values() {
    // docs/design.md §3: t = 0.0215 gives 5.74 for l = 2 and 39.8 for l = 9.
    assert!((continuous_heat_eigenvalue(2, 0.0215) - 5.74).abs() < 0.01);
    assert!((continuous_heat_eigenvalue(9, 0.0215) - 39.8).abs() < 0.1);
    assert!(continuous_heat_eigenvalue(0, 0.0215).abs() < 1e-12);
}

#[test]
fn krylov_matches_dense_and_resolves_the_sphere_multiplicities() {
    let (s, mu) = sphere_surface(0.1);
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::DEFAULT).unwrap();
    let k = 16; // l = 0, 1, 2, 3: 1 + 3 + 5 + 7
    let dense = dense_eigenpairs(&op, Some(40), 0.0, 40).unwrap();
    let krylov = smallest_eigenpairs(&op, k, &EigenOptions::default()).unwrap();
    let lmax = dense.values()[39];
    assert_same_values(&dense, &krylov, k, 1e-9 * lmax);
    assert!(dense.residual_max() < 1e-11 && krylov.residual_max() < 1e-8);
    assert!(orthonormality_defect(&krylov, k) < 1e-10);
    assert!(orthonormality_defect(&dense, 40) < 1e-10);
    // λ_0 = 0 with a constant eigenvector x_0 = 1/√(Σμ).
    let c = 1.0 / mu.values().iter().sum::<f64>().sqrt();
    assert!(krylov.values()[0].abs() < 1e-10);
    assert!(krylov.vector(0).iter().all(|v| (v - c).abs() < 1e-8 * c));
    // Clusters of sizes 1, 3, 5, 7: the spread inside a cluster is far below the gaps.
    let v = krylov.values();
    let clusters = [(1usize, 4usize), (4, 9), (9, 16)];
    for &(a, b) in &clusters {
        let spread = (v[b - 1] - v[a]) / v[a];
        assert!(spread < 0.05, "cluster {a}..{b} spread {spread}");
        if b < 16 {
            assert!((v[b] - v[b - 1]) / v[b - 1] > 0.3, "gap after {b}");
        }
    }
    // The cube's symmetry keeps the l = 1 triple exactly degenerate (to rounding).
    assert!((v[3] - v[1]).abs() < 1e-10 * v[1], "{:?}", &v[1..4]);
    // A single-vector Krylov process would have to rely on rounding for the other copies;
    // a block of 3 already holds them.
    let block3 = smallest_eigenpairs(
        &op,
        k,
        &EigenOptions {
            block: Some(3),
            ..EigenOptions::default()
        },
    )
    .unwrap();
    for i in 0..k {
        assert!((block3.values()[i] - dense.values()[i]).abs() < 1e-9 * lmax);
    }
}

#[test]
fn heat_eigenvalues_approach_the_continuous_operator() {
    let (s, mu) = sphere_surface(0.05);
    let t = 0.04;
    let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
    let pairs = smallest_eigenpairs(&op, 16, &EigenOptions::default()).unwrap();
    let v = pairs.values();
    for (l, range) in [(1usize, 1..4), (2, 4..9), (3, 9..16)] {
        let mean = v[range.clone()].iter().sum::<f64>() / range.len() as f64;
        let exact = continuous_heat_eigenvalue(l, t);
        let rel = (mean - exact).abs() / exact;
        assert!(
            rel < 0.02,
            "l = {l}: {mean} vs continuous {exact} ({rel:.4})"
        );
        // And the Laplace–Beltrami eigenvalue l(l + 1) is approached from below (O(t) bias).
        assert!(exact < (l * (l + 1)) as f64);
    }
}

/// The heat operator's expected bias (the plane's model) against the continuous operator on
/// the unit sphere: within 0.04 of the true relative error 1 − λ_l(t)/l(l+1) from degree 3 on
/// (where the warning matters; degree 1 is exact on the sphere, which the plane cannot know).
#[test]
fn the_heat_bias_model_predicts_the_sphere_s_underestimation() {
    use digilap::spectral::heat_eigenvalue_bias;
    for t in [0.01, 0.04] {
        for l in 3..=9 {
            let computed = continuous_heat_eigenvalue(l, t);
            let truth = 1.0 - computed / (l * (l + 1)) as f64;
            let model = heat_eigenvalue_bias(computed, t);
            assert!(
                (model - truth).abs() < 0.04,
                "t = {t}, l = {l}: {model} vs {truth}"
            );
        }
    }
    assert_eq!(heat_eigenvalue_bias(0.0, 0.1), 0.0);
    assert_eq!(heat_eigenvalue_bias(20.0, 0.1), 1.0);
    assert!(
        (heat_eigenvalue_bias(1e-4, 1.0) - 0.5e-4).abs() < 1e-8,
        "λt/2 for small λt"
    );
}

#[test]
fn shift_invert_and_plain_krylov_agree_on_sparse_operators() {
    let (s, _) = sphere_surface(0.15);
    let combi = Combinatorial::new(&s);
    let dense = dense_eigenpairs(&combi, Some(30), 0.0, 30).unwrap();
    let inverted = smallest_eigenpairs(&combi, 20, &EigenOptions::default()).unwrap();
    assert_eq!(inverted.method(), "krylov-shift-invert");
    let plain = smallest_eigenpairs(
        &combi,
        20,
        &EigenOptions {
            transform: SpectralTransform::None,
            ..EigenOptions::default()
        },
    )
    .unwrap();
    assert_eq!(plain.method(), "krylov");
    let lmax = dense.values()[29];
    for i in 0..20 {
        assert!((inverted.values()[i] - dense.values()[i]).abs() < 1e-9 * lmax);
        assert!((plain.values()[i] - dense.values()[i]).abs() < 1e-9 * lmax);
    }
    assert!(inverted.applications() < plain.applications());
    // Cotan with vertex areas as M.
    let mesh = DualMesh::from_surface(&s).unwrap();
    let cotan = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
    let dense = dense_eigenpairs(&cotan, Some(12), 0.0, 12).unwrap();
    let krylov = smallest_eigenpairs(&cotan, 12, &EigenOptions::default()).unwrap();
    for i in 0..12 {
        assert!(
            (krylov.values()[i] - dense.values()[i]).abs() < 1e-8 * dense.values()[11],
            "{i}"
        );
    }
    assert!(orthonormality_defect(&krylov, 12) < 1e-9);
    // A near-degenerate l = 1 triple (the triangulation's diagonal choices break the cube
    // symmetry slightly), below the sphere's 2: cotan on a staircase mesh does not converge
    // to the smooth surface.
    let v = krylov.values();
    assert!(
        (v[3] - v[1]).abs() < 0.01 * v[1] && v[1] < 2.0 && v[4] > 1.5 * v[3],
        "{:?}",
        &v[..6]
    );
}

#[test]
fn full_reconstruction_is_exact_and_errors_decrease_with_k() {
    let (s, mu) = sphere_surface(0.25);
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::Exact).unwrap();
    let n = op.len();
    let all = dense_eigenpairs(&op, None, 0.0, n).unwrap();
    assert_eq!(all.len(), n);
    let f: Vec<f64> = (0..n)
        .map(|i| {
            let c = s.centroid(i);
            (3.0 * c[0]).sin() + c[1] * c[2]
        })
        .collect();
    let full = all.reconstruct(&f, n).unwrap();
    assert!(f.iter().zip(&full).all(|(a, b)| (a - b).abs() < 1e-10));
    let norm_m = |g: &[f64]| -> f64 {
        g.iter()
            .zip(mu.values())
            .map(|(v, w)| w * v * v)
            .sum::<f64>()
            .sqrt()
    };
    // Parseval: ‖f − f^(k)‖²_M = ‖f‖²_M − Σ_{i<k} c_i², decreasing in k.
    let c = all.coefficients(&f, n).unwrap();
    let mut previous = f64::INFINITY;
    for k in [1, 4, 9, 16, 50, n / 2] {
        let rec = all.reconstruct(&f, k).unwrap();
        let diff: Vec<f64> = f.iter().zip(&rec).map(|(a, b)| a - b).collect();
        let err = norm_m(&diff);
        let parseval = (norm_m(&f).powi(2) - c[..k].iter().map(|v| v * v).sum::<f64>())
            .max(0.0)
            .sqrt();
        assert!(
            (err - parseval).abs() < 1e-9,
            "k = {k}: {err} vs {parseval}"
        );
        assert!(err <= previous + 1e-12);
        previous = err;
    }
    // k = 1 reconstructs the M-weighted mean.
    let mean = f.iter().zip(mu.values()).map(|(v, w)| v * w).sum::<f64>() / mu.total_area();
    let rec1 = all.reconstruct(&f, 1).unwrap();
    assert!(rec1.iter().all(|v| (v - mean).abs() < 1e-10));
}

#[test]
fn krylov_finds_every_pair_when_the_basis_fills_the_space() {
    // n = 30 with blocks of 4: the basis reaches the whole space with a shrunken last block
    // (the residuals read off the projected problem do not hold there; the final step is exact).
    let pts: Vec<[f64; 3]> = (0..30)
        .map(|i| {
            let a = i as f64 * 0.7;
            [a.cos(), a.sin(), 0.1 * i as f64]
        })
        .collect();
    let w: Vec<f64> = (0..30).map(|i| 1.0 + 0.01 * i as f64).collect();
    let op = KernelOperator::from_points(&pts, w, 0.3, KernelEvaluation::Exact).unwrap();
    let n = op.len();
    let dense = dense_eigenpairs(&op, None, 0.0, n).unwrap();
    let lmax = dense.values()[n - 1];
    for k in [n - 3, n] {
        let krylov = smallest_eigenpairs(
            &op,
            k,
            &EigenOptions {
                block: Some(4),
                ..EigenOptions::default()
            },
        )
        .unwrap();
        for i in 0..k {
            assert!(
                (krylov.values()[i] - dense.values()[i]).abs() < 1e-10 * lmax,
                "k = {k}, λ_{i}: {} against {}",
                krylov.values()[i],
                dense.values()[i]
            );
        }
        assert!(krylov.residual_max() < 1e-9 * lmax, "k = {k}");
        assert!(orthonormality_defect(&krylov, k) < 1e-10);
    }
}

#[test]
fn bad_requests_are_errors() {
    let (s, mu) = sphere_surface(0.3);
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::Exact).unwrap();
    let n = op.len();
    assert!(smallest_eigenpairs(&op, n + 1, &EigenOptions::default()).is_err());
    assert!(dense_eigenpairs(&op, Some(n + 1), 0.0, 1).is_err());
    let nan = EigenOptions {
        tolerance: f64::NAN,
        ..EigenOptions::default()
    };
    assert!(smallest_eigenpairs(&op, 3, &nan).is_err());
    let starved = EigenOptions {
        max_applications: 5,
        ..EigenOptions::default()
    };
    assert!(smallest_eigenpairs(&op, 10, &starved).is_err());
    // A zero weight makes M singular.
    let pts: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 0.0, 0.0]).collect();
    let mut w = vec![1.0; 10];
    w[3] = 0.0;
    let singular = KernelOperator::from_points(&pts, w, 1.0, KernelEvaluation::Exact).unwrap();
    assert!(smallest_eigenpairs(&singular, 2, &EigenOptions::default()).is_err());
    assert!(dense_eigenpairs(&singular, None, 0.0, 0).is_err());
    let pairs = smallest_eigenpairs(&op, 3, &EigenOptions::default()).unwrap();
    assert!(pairs.reconstruct(&[1.0], 2).is_err());
    assert!(pairs.reconstruct(&vec![1.0; n], 4).is_err());
    assert!(pairs.reconstruct(&vec![f64::NAN; n], 2).is_err());
    assert!(smallest_eigenpairs(&op, 0, &EigenOptions::default())
        .unwrap()
        .is_empty());
}

#[test]
fn eigenvectors_of_a_surface_are_smooth_modes() {
    // The l = 1 eigenspace of the sphere is spanned by the coordinate functions: each
    // coordinate is reconstructed almost exactly by the first four eigenvectors.
    let (s, mu) = sphere_surface(0.1);
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::DEFAULT).unwrap();
    let pairs = smallest_eigenpairs(&op, 4, &EigenOptions::default()).unwrap();
    let sphere = Sphere::unit();
    for a in 0..3 {
        let f: Vec<f64> = (0..s.len())
            .map(|i| sphere.project(s.centroid(i))[a])
            .collect();
        let rec = pairs.reconstruct(&f, 4).unwrap();
        let err: f64 = f
            .iter()
            .zip(&rec)
            .zip(mu.values())
            .map(|((x, y), w)| w * (x - y).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(err < 0.05, "axis {a}: {err}");
    }
}

/// The value of `key=` in an operator's parameter text.
fn parameter(text: &str, key: &str) -> f64 {
    text.split(',')
        .find_map(|p| p.strip_prefix(key))
        .and_then(|v| v.strip_prefix('='))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {key} in {text}"))
}

#[test]
fn the_eigensolver_runs_on_a_verified_approximation_of_a_kernel_operator() {
    let (s, mu) = sphere_surface(0.1);
    let op = KernelOperator::heat(&s, &mu, 0.01, KernelEvaluation::DEFAULT).unwrap();
    assert!(
        op.parameters().contains("separable-lattice"),
        "{}",
        op.parameters()
    );
    let accuracy = 1e-8;
    let approx = op
        .approximation(accuracy)
        .unwrap()
        .expect("the lattice passes have a cheaper plan");
    let bound = parameter(&approx.parameters(), "approximation");
    assert!(bound > 0.0 && bound <= accuracy, "{bound}");
    assert!(
        parameter(&approx.parameters(), "reach") < parameter(&op.parameters(), "reach"),
        "{} against {}",
        approx.parameters(),
        op.parameters()
    );
    assert_eq!(approx.weights(), op.weights());
    assert!(approx.approximation(accuracy).unwrap().is_none());
    assert!(op.approximation(f64::NAN).is_err() && op.approximation(-1.0).is_err());
    // ‖(S̃ − S)y‖₂ ≤ β·max S_ii·‖y‖₂ (max S_ii ≤ ‖S‖₂) for any y, and S̃ ≠ S.
    let n = op.len();
    let sqrt_w: Vec<f64> = op.weights().iter().map(|w| w.sqrt()).collect();
    let s_max = op.diagonal().iter().fold(0.0f64, |m, d| m.max(-d));
    let mut largest_ratio = 0.0f64;
    for seed in 1..=4u64 {
        let y: Vec<f64> = (0..n)
            .map(|i| (((i as u64 + 1) * seed * 2_654_435_761) % 1000) as f64 / 500.0 - 1.0)
            .collect();
        let u: Vec<f64> = y.iter().zip(&sqrt_w).map(|(a, r)| a / r).collect();
        let (mut exact, mut cheap) = (vec![0.0; n], vec![0.0; n]);
        op.apply(&u, &mut exact).unwrap();
        approx.apply(&u, &mut cheap).unwrap();
        let difference = exact
            .iter()
            .zip(&cheap)
            .zip(&sqrt_w)
            .map(|((a, b), r)| ((a - b) * r).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        let ratio = difference / (s_max * norm);
        assert!(ratio <= bound, "seed {seed}: {ratio:e} > {bound:e}");
        largest_ratio = largest_ratio.max(ratio);
    }
    assert!(largest_ratio > 0.0, "the approximation drops pairs");
    // The default solver uses it and still matches the dense eigenpairs of the operator.
    let k = 16;
    let dense = dense_eigenpairs(&op, Some(k + 4), 0.0, k).unwrap();
    let krylov = smallest_eigenpairs(&op, k, &EigenOptions::default()).unwrap();
    let used = krylov.approximation().expect("the Krylov method ran on it");
    assert!(used.contains("approximation="), "{used}");
    let lmax = dense.values()[k + 3];
    assert_same_values(&dense, &krylov, k, 1e-9 * lmax);
    assert!(krylov.residual_max() < 1e-8, "{}", krylov.residual_max());
    assert!(orthonormality_defect(&krylov, k) < 1e-10);
    // Sparse operators have none: they are shift-inverted, exactly.
    let combi = Combinatorial::new(&s);
    assert!(combi.approximation(accuracy).unwrap().is_none());
}
