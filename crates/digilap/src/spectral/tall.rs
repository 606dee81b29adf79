//! Products of tall column-major blocks (`n` rows, a few hundred columns at most), split by
//! rows over the running rayon pool.
//!
//! Why not faer's own parallel `matmul`: for `Vᵀ·Z` with `V` of `n × m` and `Z` of `n × b`
//! (`n` ≈ 10⁵, `m` ≈ 200, `b` ≈ 6) the output is tiny and the shared dimension huge, and its
//! parallel kernel then synchronises its threads once per slab of the shared dimension: on a
//! 146 k-surfel ellipsoid with k = 50 the Krylov orthogonalisation took 44 s, most of it in
//! barrier waits. Split by rows instead, each thread runs one sequential BLAS-3 product on its
//! rows (`V_rᵀ Z_r`, summed afterwards, or `Z_r −= V_r C`): two synchronisations per product, and
//! the threads are the context's.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Rows per task: a slab of `V` (`ROWS × m` doubles, 7 MB at m = 224) is read once per product.
const ROWS: usize = 4096;

/// Row ranges `[start, end)` covering `0..n`, at least one per thread when `n` allows.
fn row_slabs(n: usize) -> Vec<(usize, usize)> {
    let threads = rayon::current_num_threads().max(1);
    let rows = ROWS.min(n.div_ceil(threads)).max(1);
    (0..n)
        .step_by(rows)
        .map(|s| (s, (s + rows).min(n)))
        .collect()
}

/// `Aᵀ·B` for column-major `A` (`n × p`, slice of `n·p`) and `B` (`n × q`): `p × q`.
/// `O(n·p·q)` flops, one read of each input.
pub(super) fn gram(a: &[f64], b: &[f64], n: usize) -> Mat<f64> {
    let p = a.len().checked_div(n).unwrap_or(0);
    let q = b.len().checked_div(n).unwrap_or(0);
    if n == 0 || p == 0 || q == 0 {
        return Mat::zeros(p, q);
    }
    let am = MatRef::from_column_major_slice(a, n, p);
    let bm = MatRef::from_column_major_slice(b, n, q);
    row_slabs(n)
        .into_par_iter()
        .map(|(s, e)| {
            let mut part = Mat::<f64>::zeros(p, q);
            matmul(
                part.as_mut(),
                Accum::Replace,
                am.subrows(s, e - s).transpose(),
                bm.subrows(s, e - s),
                1.0,
                Par::Seq,
            );
            part
        })
        .reduce(|| Mat::zeros(p, q), |x, y| x + y)
}

/// `Z += α·A·C` for column-major `Z` (`n × q`, slice of `n·q`) and `A` (`n × p`), `C` of
/// `p × q`. `O(n·p·q)` flops.
pub(super) fn add_product(z: &mut [f64], a: &[f64], c: MatRef<'_, f64>, alpha: f64, n: usize) {
    let (p, q) = (c.nrows(), c.ncols());
    if n == 0 || p == 0 || q == 0 {
        return;
    }
    let am = MatRef::from_column_major_slice(a, n, p);
    // Each task writes its own rows of every column: gather the row slabs of Z as separate
    // mutable views through raw column stride (the columns are disjoint slices of `z`).
    let slabs = row_slabs(n);
    let zm = MatMut::from_column_major_slice_mut(z, n, q);
    let pieces = split_rows(zm, &slabs);
    pieces
        .into_par_iter()
        .zip(slabs.par_iter())
        .for_each(|(zs, &(s, e))| {
            matmul(zs, Accum::Add, am.subrows(s, e - s), c, alpha, Par::Seq);
        });
}

/// The row slabs of `m` as disjoint mutable views.
fn split_rows<'a>(mut m: MatMut<'a, f64>, slabs: &[(usize, usize)]) -> Vec<MatMut<'a, f64>> {
    let mut out = Vec::with_capacity(slabs.len());
    let mut offset = 0;
    for &(s, e) in slabs {
        debug_assert_eq!(s, offset);
        let (top, rest) = m.split_at_row_mut(e - offset);
        out.push(top);
        m = rest;
        offset = e;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(n: usize, cols: usize, seed: u64) -> Vec<f64> {
        let mut rng = crate::numeric::SplitMix(seed);
        (0..n * cols).map(|_| rng.next_f64() - 0.5).collect()
    }

    #[test]
    fn gram_and_add_product_match_faer_on_uneven_slabs() {
        // n not a multiple of the slab height, and smaller than one slab per thread.
        for n in [1, 7, 4097, 9000] {
            let (p, q) = (5, 3);
            let a = block(n, p, 1);
            let b = block(n, q, 2);
            let am = MatRef::from_column_major_slice(&a, n, p);
            let bm = MatRef::from_column_major_slice(&b, n, q);
            let expected: Mat<f64> = am.transpose() * bm;
            let got = gram(&a, &b, n);
            assert!((&got - &expected).norm_max() <= 1e-12 * n as f64, "n = {n}");
            let c = Mat::<f64>::from_fn(p, q, |i, j| (i as f64) - 0.5 * j as f64);
            let mut z = b.clone();
            add_product(&mut z, &a, c.as_ref(), -2.0, n);
            let want: Mat<f64> = bm.to_owned() - 2.0 * (am * &c);
            let zm = MatRef::from_column_major_slice(&z, n, q);
            assert!((zm - &want).norm_max() <= 1e-12, "n = {n}");
        }
    }
}
