//! Stage 1, stage 2 and the back-transformation against dense references.

use super::*;

/// A symmetric matrix of half-bandwidth `b` in the lower triangle of a dense buffer.
fn band_matrix(n: usize, b: usize) -> Vec<f64> {
    let mut a = vec![f64::NAN; n * n];
    for j in 0..n {
        for i in j..n {
            a[j * n + i] = if i - j <= b {
                ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.4 + if i == j { 2.0 } else { 0.0 }
            } else {
                0.0
            };
        }
    }
    a
}

fn full(a: &[f64], n: usize) -> Vec<f64> {
    let mut f = vec![0.0; n * n];
    for j in 0..n {
        for i in j..n {
            f[j * n + i] = a[j * n + i];
            f[i * n + j] = a[j * n + i];
        }
    }
    f
}

#[test]
fn transpose_in_place_swaps_every_entry_and_leaves_the_padding() {
    for (n, ld) in [(0, 0), (1, 1), (5, 8), (64, 64), (130, 136), (200, 203)] {
        let mut u: Vec<f64> = (0..n * ld).map(|k| k as f64).collect();
        transpose_in_place(&mut u, n, ld);
        for j in 0..n {
            for i in 0..ld {
                let expected = if i < n { j + i * ld } else { i + j * ld };
                assert_eq!(u[i + j * ld], expected as f64, "n {n} ld {ld}: ({i}, {j})");
            }
        }
    }
}

/// `Q₂ Z` the naive way: every reflector in reverse generation order (sweep by sweep).
fn naive_q2(a: &[f64], n: usize, b: usize, scales: &[f64], z: &mut [f64], cols: usize) {
    let slots = slots_per_sweep(n, b);
    for i in (0..n - 2).rev() {
        for k in (0..slots).rev() {
            let s = i + 1 + k * b;
            if s >= n || scales[i * slots + k] == 0.0 {
                continue;
            }
            let len = b.min(n - s);
            let v = &a[sweep_offset(n, i) + k * b..][..len];
            for c in 0..cols {
                let col = &mut z[c * n + s..c * n + s + len];
                let d: f64 = v.iter().zip(col.iter()).map(|(x, y)| x * y).sum();
                let d = d * scales[i * slots + k];
                for (y, x) in col.iter_mut().zip(v) {
                    *y -= d * x;
                }
            }
        }
    }
}

#[test]
fn bulge_chasing_is_an_orthogonal_similarity_and_the_fast_q2_matches_the_naive_one() {
    for (n, b) in [(3, 2), (10, 3), (70, 8), (150, 64), (203, 64), (97, 16)] {
        let a0 = band_matrix(n, b);
        let mut a = a0.clone();
        let mut diag = vec![0.0; n];
        let mut sub = vec![0.0; n];
        let mut scales = vec![0.0; n * slots_per_sweep(n, b)];
        band_to_tridiagonal(&mut a, n, b, &mut diag, &mut sub, &mut scales).unwrap();
        // The band part is left as it was.
        for j in 0..n {
            for i in j..(j + b + 1).min(n) {
                assert_eq!(a[j * n + i].to_bits(), a0[j * n + i].to_bits());
            }
        }
        // Q₂ from the identity, naive order.
        let mut q = vec![0.0; n * n];
        for i in 0..n {
            q[i * n + i] = 1.0;
        }
        naive_q2(&a, n, b, &scales, &mut q, n);
        // Q₂ᵀ B Q₂ = T and Q₂ᵀ Q₂ = I.
        let bf = full(&a0, n);
        let bq: Vec<f64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                (0..n).map(|l| bf[l * n + i] * q[j * n + l]).sum()
            })
            .collect();
        for j in 0..n {
            for i in 0..n {
                let t: f64 = (0..n).map(|l| q[i * n + l] * bq[j * n + l]).sum();
                let expected = match i.abs_diff(j) {
                    0 => diag[i],
                    1 => sub[i.min(j)],
                    _ => 0.0,
                };
                assert!(
                    (t - expected).abs() < 1e-12,
                    "n {n} b {b}: T[{i},{j}] {t} vs {expected}"
                );
                let g: f64 = (0..n).map(|l| q[i * n + l] * q[j * n + l]).sum();
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((g - id).abs() < 1e-13, "n {n} b {b}: gram {g}");
            }
        }
        // The grouped, blocked, tiled application on row-major Z (odd and padded strides,
        // column counts that leave AVX-512 and portable remainders, every kernel).
        let cols = 270;
        let z0: Vec<f64> = (0..n * cols)
            .map(|k| ((k * 13) % 17) as f64 - 8.0)
            .collect();
        let mut reference = z0.clone();
        naive_q2(&a, n, b, &scales, &mut reference, cols);
        let mut kernels = vec![Kernel::Portable];
        let mut not_run: Vec<&str> = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                kernels.push(Kernel::Avx2);
            } else {
                not_run.push("avx2+fma");
            }
            if std::is_x86_feature_detected!("avx512f") {
                kernels.push(Kernel::Avx512);
            } else {
                not_run.push("avx512f");
            }
        }
        if n == 3 {
            println!(
                "CPU path report (bulge back-transformation): ran {kernels:?}, not run on this CPU {not_run:?}"
            );
        }
        for kernel in kernels {
            // 270 = 11·24 + 6, 257 = 10·24 + 17, 250 = 10·24 + 10: every AVX-512 width and
            // portable remainders.
            for (ncols, ld, par) in [
                (cols, cols, Par::Seq),
                (257, 272, Par::rayon(2)),
                (250, cols + 3, Par::rayon(2)),
            ] {
                let mut z = vec![0.0; n * ld];
                for c in 0..cols {
                    for r in 0..n {
                        z[r * ld + c] = z0[c * n + r];
                    }
                }
                apply_bulge_reflectors_with(&a, n, b, &scales, &mut z, ld, ncols, par, kernel);
                for r in 0..n {
                    for c in 0..ld {
                        let x = z[r * ld + c];
                        let y = if c < ncols {
                            reference[c * n + r]
                        } else if c < cols {
                            z0[c * n + r] // beyond ncols: untouched
                        } else {
                            0.0
                        };
                        assert!(
                            (x - y).abs() < 1e-11 * (1.0 + y.abs()),
                            "n {n} b {b} ld {ld} {kernel:?}: Z[{r},{c}] {x} vs {y}"
                        );
                    }
                }
            }
        }
    }
}
