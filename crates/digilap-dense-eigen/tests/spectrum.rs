//! Exact spectra: the path graph's Laplacian (tridiagonal 2, −1) has eigenvalues
//! `2 − 2cos(kπ/(n+1))`; a dense orthogonal similarity of it keeps them. Both reductions give
//! them to rounding, with orthonormal vectors that satisfy `A u = λ u`.

use digilap_dense_eigen::{symmetric_eigen, symmetric_eigen_with, Reduction, BAND};

/// The lower triangle (column-major) of `Q·T·Qᵀ`, `T` the path Laplacian and `Q` a product of
/// Householder reflections: dense, with `T`'s eigenvalues.
fn rotated_path_laplacian(n: usize) -> Vec<f64> {
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        a[i * n + i] = 2.0;
        if i + 1 < n {
            a[i * n + i + 1] = -1.0;
            a[(i + 1) * n + i] = -1.0;
        }
    }
    for r in 0..3 {
        let v: Vec<f64> = (0..n)
            .map(|i| ((i * (r + 3) + 1) as f64 * 0.37).sin())
            .collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        // A ← H A H with H = I − 2 v vᵀ / vᵀv.
        let mut av = vec![0.0; n];
        for j in 0..n {
            for i in 0..n {
                av[i] += a[j * n + i] * v[j];
            }
        }
        let vav: f64 = (0..n).map(|i| v[i] * av[i]).sum();
        for j in 0..n {
            for i in 0..n {
                a[j * n + i] +=
                    -2.0 * (v[i] * av[j] + av[i] * v[j]) / vv + 4.0 * vav * v[i] * v[j] / (vv * vv);
            }
        }
    }
    a
}

fn exact(n: usize) -> Vec<f64> {
    let mut e: Vec<f64> = (1..=n)
        .map(|k| 2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos())
        .collect();
    e.sort_by(f64::total_cmp);
    e
}

fn check(n: usize, reduction: Option<Reduction>) {
    let a = rotated_path_laplacian(n);
    let eig = match reduction {
        Some(r) => symmetric_eigen_with(a.clone(), n, r),
        None => symmetric_eigen(a.clone(), n),
    }
    .unwrap();
    for (got, want) in eig.values.iter().zip(exact(n)) {
        assert!((got - want).abs() < 1e-12, "{reduction:?}: {got} vs {want}");
    }
    // A u = λ u and UᵀU = I on a few columns.
    let u = &eig.vectors;
    for c in [0, n / 3, n - 1] {
        let col = &u[c * n..(c + 1) * n];
        let mut residual = 0.0f64;
        for i in 0..n {
            let au: f64 = (0..n).map(|j| a[i.min(j) * n + i.max(j)] * col[j]).sum();
            residual = residual.max((au - eig.values[c] * col[i]).abs());
        }
        assert!(
            residual < 1e-12,
            "{reduction:?}: column {c} residual {residual}"
        );
        for d in [0, n - 1] {
            let dot: f64 = (0..n).map(|i| col[i] * u[d * n + i]).sum();
            let want = if c == d { 1.0 } else { 0.0 };
            assert!(
                (dot - want).abs() < 1e-12,
                "{reduction:?}: uᵀu {c},{d} = {dot}"
            );
        }
    }
}

#[test]
fn both_reductions_give_the_exact_spectrum_and_orthonormal_vectors() {
    check(300, None);
    check(300, Some(Reduction::OneStage));
    check(300, Some(Reduction::TwoStage { band: BAND }));
    check(257, Some(Reduction::TwoStage { band: 16 }));
}

#[test]
fn wrong_buffer_sizes_are_errors() {
    assert!(symmetric_eigen(vec![0.0; 10], 4).is_err());
}
