//! All eigenpairs of a dense symmetric matrix: the one-stage blocked tridiagonalisation and the
//! two-stage band reduction against faer's self-adjoint eigendecomposition (the reference
//! measured in the same run), on a Laplacian-like matrix (a 1-D chain with random long-range
//! couplings, diagonally dominant, eigenvalues spread like a surface Laplacian's).

use criterion::{criterion_group, criterion_main, Criterion};
use digilap_dense_eigen::{symmetric_eigen_with, Reduction, BAND};
use std::time::Duration;

/// The lower triangle (column-major) of a symmetric `n × n` test matrix.
fn laplacian_like(n: usize) -> Vec<f64> {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut a = vec![0.0; n * n];
    for j in 0..n {
        for i in j + 1..n {
            let d = (i - j) as f64;
            a[j * n + i] = -(-d * d / 50.0).exp() - 0.01 * next();
        }
    }
    for i in 0..n {
        let row: f64 = (0..n)
            .filter(|&j| j != i)
            .map(|j| a[i.min(j) * n + i.max(j)].abs())
            .sum();
        a[i * n + i] = row + 1e-3;
    }
    a
}

fn dense(c: &mut Criterion) {
    for n in [800, 2000] {
        let lower = laplacian_like(n);
        let full = faer::Mat::<f64>::from_fn(n, n, |i, j| lower[i.min(j) * n + i.max(j)]);
        let mut g = c.benchmark_group(format!("all_pairs_n{n}"));
        g.sample_size(10).measurement_time(Duration::from_secs(30));
        g.bench_function("one_stage_blocked_tridiagonalisation", |b| {
            b.iter(|| symmetric_eigen_with(lower.clone(), n, Reduction::OneStage).unwrap())
        });
        g.bench_function("two_stage_band_reduction", |b| {
            b.iter(|| {
                symmetric_eigen_with(lower.clone(), n, Reduction::TwoStage { band: BAND }).unwrap()
            })
        });
        g.bench_function("faer_self_adjoint_eigen", |b| {
            b.iter(|| full.self_adjoint_eigen(faer::Side::Lower).unwrap())
        });
        g.finish();
    }
}

criterion_group!(benches, dense);
criterion_main!(benches);
