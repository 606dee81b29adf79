use super::*;
use faer::{Mat, Side};

/// A symmetric test matrix with clustered and repeated eigenvalues (a graph Laplacian of a
/// ring plus a smooth dense part).
fn matrix(n: usize) -> Vec<f64> {
    let mut a = vec![f64::NAN; n * n]; // the strict upper triangle must not be read
    for j in 0..n {
        for i in j..n {
            let d = (i - j).min(n - (i - j)) as f64;
            let ring = if i == j {
                2.0
            } else if d == 1.0 {
                -1.0
            } else {
                0.0
            };
            a[j * n + i] = ring + 0.3 * (-d * d / 50.0).exp() * ((i * j) % 7) as f64 / 7.0;
        }
    }
    a
}

fn full(a: &[f64], n: usize) -> Mat<f64> {
    Mat::from_fn(
        n,
        n,
        |i, j| if i >= j { a[j * n + i] } else { a[i * n + j] },
    )
}

#[test]
fn matches_faer_and_reconstructs() {
    let cases = [1, 2, 3, 5, 33, 64, 97, 300, 700]
        .into_iter()
        .map(|n| (n, Reduction::OneStage))
        .chain(
            [
                (5, 2),
                (9, 4),
                (40, 3),
                (97, 8),
                (130, 16),
                (300, 64),
                (333, 32),
            ]
            .map(|(n, band)| (n, Reduction::TwoStage { band })),
        );
    for (n, band) in cases {
        let a = matrix(n);
        let reference = full(&a, n).self_adjoint_eigen(Side::Lower).unwrap();
        let SymmetricEigen {
            values, vectors, ..
        } = symmetric_eigen_with(a.clone(), n, band).unwrap();
        let scale = values.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let r = reference.S().column_vector()[i];
            assert!(
                (values[i] - r).abs() <= 1e-12 * scale,
                "n {n}, λ_{i}: {} vs {r}",
                values[i]
            );
            if i > 0 {
                assert!(values[i] >= values[i - 1]);
            }
        }
        // A U = U Λ and Uᵀ U = I.
        let u = MatRef::from_column_major_slice(&vectors, n, n);
        let au = full(&a, n) * u;
        let gram = u.transpose() * u;
        for j in 0..n {
            for i in 0..n {
                let res = au[(i, j)] - u[(i, j)] * values[j];
                assert!(res.abs() <= 1e-11 * scale, "n {n}: residual {res}");
                let id = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (gram[(i, j)] - id).abs() <= 1e-11,
                    "n {n}: gram {}",
                    gram[(i, j)]
                );
            }
        }
    }
}

#[test]
fn every_symmetric_product_kernel_matches_the_naive_product() {
    let n = 300;
    let a = matrix(n);
    let dense = full(&a, n);
    let x: Vec<f64> = (0..n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
    let naive: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| dense[(i, j)] * x[j]).sum())
        .collect();
    let check = |y: &[f64], what: &str| {
        for i in 0..n {
            assert!(
                (y[i] - naive[i]).abs() <= 1e-12 * (1.0 + naive[i].abs()),
                "{what}: row {i}"
            );
        }
    };
    let mut y = vec![0.0; n];
    product_block_portable::<false>(&a, n, 0, 0, n, &x, &mut y);
    check(&y, "portable");
    let mut ran = vec!["portable"];
    let mut not_run = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            let mut y = vec![0.0; n];
            // SAFETY: AVX2 and FMA detected just above.
            unsafe { product_block_avx2(&a, n, 0, 0, n, &x, &mut y) };
            check(&y, "avx2+fma");
            ran.push("avx2+fma");
        } else {
            not_run.push("avx2+fma");
        }
    }
    println!("CPU path report (symmetric product): ran {ran:?}, not run on this CPU {not_run:?}");
}

#[test]
fn symmetric_product_matches_the_naive_product() {
    let n = 777;
    let a = matrix(n);
    let dense = full(&a, n);
    for s in [0, 1, 5, 300, 700, 776] {
        let m = n - s;
        let x: Vec<f64> = (0..m).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        for par in [Par::Seq, Par::rayon(2)] {
            let mut y = vec![f64::NAN; m];
            symmetric_product(&a, n, s, &x, &mut y, par);
            for i in 0..m {
                let exact: f64 = (0..m).map(|j| dense[(s + i, s + j)] * x[j]).sum();
                assert!(
                    (y[i] - exact).abs() <= 1e-12 * (1.0 + exact.abs()),
                    "s {s} row {i}"
                );
            }
        }
    }
}
