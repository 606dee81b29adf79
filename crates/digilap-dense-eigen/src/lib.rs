//! Dense symmetric eigendecomposition `A = U Λ Uᵀ` (all pairs), for digilap's spectral solver.
//!
//! Phases: a reduction to tridiagonal form `A = Q T Qᵀ` written here, faer's divide and
//! conquer on `T`, and the back-transformation `U = Q Z` (faer's blocked Householder
//! sequence, plus [`band::apply_bulge_reflectors`] for the two-stage reduction).
//!
//! Why not faer's `self_adjoint_eigen` as a whole: its tridiagonalisation is unblocked (each
//! column applies its rank-2 update to the whole trailing matrix, fused with the next
//! matrix-vector product), so every column reads *and writes* the trailing triangle. Once the
//! matrix outgrows the cache that is memory-bound: on the 13 236-surfel bunny it took 383 s of
//! 464 s (`examples/dense_eigen_phases`). Two reductions replace it:
//!
//! - [`tridiagonalize`] (one stage, below [`TWO_STAGE_MIN`]): as in LAPACK's
//!   `dsytrd`/`dlatrd`, the trailing matrix is read-only inside a panel of [`PANEL`] columns
//!   (the panel's earlier reflectors enter each product as two thin corrections) and is
//!   updated once per panel by one rank-2·[`PANEL`] product (BLAS-3, faer's triangular
//!   `matmul`), which halves the memory traffic; the symmetric products run on two threads
//!   with an AVX2+FMA kernel. Still, half of its `4n³/3` flops are matrix–vector products that
//!   stream the trailing matrix from memory once per column: 205 s on the bunny.
//! - [`band`] (two stages, from [`TWO_STAGE_MIN`] on): dense → band of half-bandwidth
//!   [`BAND`] in BLAS-3 panels, then bulge chasing to tridiagonal, as in LAPACK's
//!   `dsytrd_2stage`; its price is a second back-transformation (`2n³` more flops, but
//!   compute-bound). On the bunny (n = 13 236, 2 cores): reduction 53–57 + 11–15 s, divide
//!   and conquer 49 s, back-transformations 68–88 + 41–51 s. At n = 8000: 70 s against 79 s in
//!   one stage; at n = 4000 they tie (8 s).
//!
//! Cost: `4n³/3` flops for the reduction, `2n³` (one stage) or `4n³` (two stages) for the
//! back-transformation, `O(n³)` at most for divide and conquer (less with deflation); memory
//! `2n²` doubles (the matrix, whose free upper triangle holds the bulge-chasing reflectors,
//! and the eigenvectors) plus `O(n·BAND)`.

// Index loops over small fixed blocks read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod monitor;
pub mod timing;

pub use error::{Error, Result};
pub use monitor::{set_monitor, Monitor};

use crate::monitor::stage;
use crate::monitor::try_zeroed_f64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
use faer::linalg::householder;
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, Auto, ColMut, ColRef, Conj, MatMut, MatRef, Par};

/// Columns per panel of the blocked reduction (the rank of each trailing update).
pub const PANEL: usize = 32;

/// Half-bandwidth of the two-stage reduction's intermediate band matrix.
pub const BAND: usize = 64;

/// From this size on [`symmetric_eigen`] reduces in two stages (dense → band → tridiagonal,
/// see [`band`]); below it the one-stage [`tridiagonalize`], whose trailing matrix then
/// mostly fits in cache (they tie at n = 4000 on 2 cores).
pub const TWO_STAGE_MIN: usize = 4000;

pub mod band;

/// Reduces the symmetric `n × n` matrix whose **lower triangle** is stored column-major in `a`
/// to tridiagonal form `A = Q T Qᵀ`, in faer's layout: on return `a[k + k·n]` is `T_kk`,
/// `a[k+1 + k·n]` is `T_{k+1,k}`, and `a[k+2.. + k·n]` holds the essential part of the
/// Householder vector `v_k = (1, …)` of `H_k = I − v_k v_kᵀ / taus[k]` (faer's convention,
/// `τ = 1/τ_LAPACK`), `Q = H_0 H_1 ⋯ H_{n−2}`. The strict upper triangle is not read.
/// `taus` has length `n − 1` (empty for `n ≤ 1`).
pub fn tridiagonalize(a: &mut [f64], n: usize, taus: &mut [f64], par: Par) {
    assert_eq!(a.len(), n * n, "matrix buffer");
    assert_eq!(taus.len(), n.saturating_sub(1), "tau buffer");
    if n < 2 {
        return;
    }
    let mut v = vec![0.0; n * PANEL];
    let mut w = vec![0.0; n * PANEL];
    // [V W] and [W V] of the trailing rows, contiguous for the rank-2nb update.
    let mut x = vec![0.0; n * 2 * PANEL];
    let mut y = vec![0.0; n * 2 * PANEL];
    let mut coef = [0.0; 2 * PANEL];
    let mut k0 = 0;
    while k0 + 1 < n {
        // Cancelled: the rest is skipped (the caller then returns the error).
        if crate::monitor::cancelled() {
            return;
        }
        crate::monitor::report(1.0 - (1.0 - k0 as f64 / n as f64).powi(3));
        let nb = PANEL.min(n - 1 - k0);
        for i in 0..nb {
            let j = k0 + i;
            // The column, brought up to date with the panel's earlier reflectors.
            {
                let col = &mut a[j * n + j..(j + 1) * n];
                for p in 0..i {
                    let (vp, wp) = (&v[p * n + j..(p + 1) * n], &w[p * n + j..(p + 1) * n]);
                    let (vj, wj) = (vp[0], wp[0]);
                    for ((c, &x), &y) in col.iter_mut().zip(vp).zip(wp) {
                        *c -= x * wj + y * vj;
                    }
                }
            }
            // Its reflector, from rows j+1…n−1.
            let tau = {
                let (head, tail) = a[j * n + j + 1..(j + 1) * n].split_first_mut().unwrap();
                let info =
                    householder::make_householder_in_place(head, ColMut::from_slice_mut(tail));
                info.tau
            };
            taus[j] = tau;
            let (vi, wi) = (&mut v[i * n..(i + 1) * n], &mut w[i * n..(i + 1) * n]);
            vi[..=j].fill(0.0);
            vi[j + 1] = 1.0;
            vi[j + 2..].copy_from_slice(&a[j * n + j + 2..(j + 1) * n]);
            // w = A22·v with A22 = a[j+1.., j+1..] (not yet updated by this panel) …
            wi[..=j].fill(0.0);
            symmetric_product(a, n, j + 1, &vi[j + 1..], &mut wi[j + 1..], par);
            // … minus the panel's earlier rank-2 terms: (V Wᵀ + W Vᵀ) v.
            let m = j + 1;
            for p in 0..i {
                let (vp, wp) = (&v[p * n + m..(p + 1) * n], &w[p * n + m..(p + 1) * n]);
                let vi = &v[i * n + m..(i + 1) * n];
                coef[2 * p] = dot(wp, vi);
                coef[2 * p + 1] = dot(vp, vi);
            }
            for p in 0..i {
                let (cw, cv) = (coef[2 * p], coef[2 * p + 1]);
                let (vw, rest) = w.split_at_mut(i * n);
                let wi = &mut rest[m..n];
                let (vp, wp) = (&v[p * n + m..(p + 1) * n], &vw[p * n + m..(p + 1) * n]);
                for ((o, &x), &y) in wi.iter_mut().zip(vp).zip(wp) {
                    *o -= x * cw + y * cv;
                }
            }
            // w ← w/τ − ½ (wᵀv)/τ² · v (LAPACK's w = τw − ½τ²(wᵀv)v with τ_LAPACK = 1/τ).
            let (vi, wi) = (&v[i * n + m..(i + 1) * n], &mut w[i * n + m..(i + 1) * n]);
            let inv = 1.0 / tau;
            wi.iter_mut().for_each(|x| *x *= inv);
            let alpha = -0.5 * inv * dot(wi, vi);
            for (o, &x) in wi.iter_mut().zip(vi) {
                *o += alpha * x;
            }
        }
        // The trailing matrix: A22 −= V Wᵀ + W Vᵀ = [V W]·[W V]ᵀ (lower triangle), one rank-2nb
        // pass.
        let k1 = k0 + nb;
        let m = n - k1;
        if m > 0 {
            for q in 0..nb {
                let (vq, wq) = (&v[q * n + k1..(q + 1) * n], &w[q * n + k1..(q + 1) * n]);
                x[q * m..(q + 1) * m].copy_from_slice(vq);
                x[(nb + q) * m..(nb + q + 1) * m].copy_from_slice(wq);
                y[q * m..(q + 1) * m].copy_from_slice(wq);
                y[(nb + q) * m..(nb + q + 1) * m].copy_from_slice(vq);
            }
            let dst =
                MatMut::from_column_major_slice_with_stride_mut(&mut a[k1 * n + k1..], m, m, n);
            matmul(
                dst,
                BlockStructure::TriangularLower,
                Accum::Add,
                MatRef::from_column_major_slice(&x[..2 * nb * m], m, 2 * nb),
                BlockStructure::Rectangular,
                MatRef::from_column_major_slice(&y[..2 * nb * m], m, 2 * nb).transpose(),
                BlockStructure::Rectangular,
                -1.0,
                par,
            );
        }
        k0 = k1;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// `y = A22 · x` for the symmetric trailing block `A22 = a[s.., s..]` (lower triangle, column
/// stride `n`), `x`, `y` of length `n − s`. Two threads take the two column ranges that split
/// the triangle's work in half, each with its own accumulator.
fn symmetric_product(a: &[f64], n: usize, s: usize, x: &[f64], y: &mut [f64], par: Par) {
    let m = n - s;
    const BLOCK: usize = 64;
    let threads = match par {
        Par::Seq => 1,
        Par::Rayon(t) => t.get().min(2),
    };
    if threads < 2 || m < 512 {
        y.fill(0.0);
        product_block(a, n, s, 0, m, x, y);
        return;
    }
    // Columns [0, split) and [split, m) hold equal halves of the triangle's work:
    // m·c − c²/2 = m²/4 at c = m(1 − 1/√2).
    let split = ((m as f64 * (1.0 - std::f64::consts::FRAC_1_SQRT_2)) as usize / BLOCK * BLOCK)
        .clamp(BLOCK, m);
    let mut other = vec![0.0; m];
    let part = |lo: usize, hi: usize, out: &mut [f64]| {
        out.fill(0.0);
        let mut c = lo;
        while c < hi {
            product_block(a, n, s, c, (c + BLOCK).min(hi), x, out);
            c += BLOCK;
        }
    };
    rayon::join(|| part(0, split, y), || part(split, m, &mut other));
    for (o, t) in y.iter_mut().zip(&other) {
        *o += t;
    }
}

/// Adds the contribution of columns `c0..c1` (relative to `s`) of the symmetric block to `y`:
/// the lower part of each column times `x_c` and, by symmetry, its dot with `x` into `y_c`.
fn product_block(a: &[f64], n: usize, s: usize, c0: usize, c1: usize, x: &[f64], y: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            unsafe { product_block_avx2(a, n, s, c0, c1, x, y) };
            return;
        }
    }
    product_block_portable::<false>(a, n, s, c0, c1, x, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn product_block_avx2(
    a: &[f64],
    n: usize,
    s: usize,
    c0: usize,
    c1: usize,
    x: &[f64],
    y: &mut [f64],
) {
    product_block_portable::<true>(a, n, s, c0, c1, x, y)
}

/// `a·b + c`, fused (one rounding) when `FUSED` (only with FMA enabled: otherwise `mul_add`
/// is a slow library call).
#[inline(always)]
fn madd<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Four columns at a time: each row of the four is read once, updates `y_r` once and feeds
/// four dot products (written so that LLVM vectorises it for the enabled target features).
#[inline(always)]
fn product_block_portable<const FUSED: bool>(
    a: &[f64],
    n: usize,
    s: usize,
    c0: usize,
    c1: usize,
    x: &[f64],
    y: &mut [f64],
) {
    let m = n - s;
    let col = |c: usize| &a[(s + c) * n + s..(s + c + 1) * n];
    let mut c = c0;
    while c + 4 <= c1 {
        let (k0, k1, k2, k3) = (col(c), col(c + 1), col(c + 2), col(c + 3));
        let (x0, x1, x2, x3) = (x[c], x[c + 1], x[c + 2], x[c + 3]);
        // The 4×4 diagonal block (lower triangle).
        let mut d = [0.0; 4];
        for r in c..c + 4 {
            let row = [k0[r], k1[r], k2[r], k3[r]];
            for (q, &arq) in row.iter().enumerate().take(r - c + 1) {
                let cq = c + q;
                if r == cq {
                    y[r] += arq * x[r];
                } else {
                    y[r] += arq * x[cq];
                    d[q] += arq * x[r];
                }
            }
        }
        // Rows below, four columns at once.
        let start = c + 4;
        let (k0, k1, k2, k3) = (&k0[start..m], &k1[start..m], &k2[start..m], &k3[start..m]);
        let (xs, ys) = (&x[start..m], &mut y[start..m]);
        let rows = ys.len();
        let (k0, k1, k2, k3, xs) = (
            &k0[..rows],
            &k1[..rows],
            &k2[..rows],
            &k3[..rows],
            &xs[..rows],
        );
        let mut acc = [[0.0f64; 4]; 4];
        let body = rows / 4 * 4;
        for (((((yc, c0), c1), c2), c3), xc) in ys[..body]
            .chunks_exact_mut(4)
            .zip(k0[..body].chunks_exact(4))
            .zip(k1[..body].chunks_exact(4))
            .zip(k2[..body].chunks_exact(4))
            .zip(k3[..body].chunks_exact(4))
            .zip(xs[..body].chunks_exact(4))
        {
            for l in 0..4 {
                let (a0, a1, a2, a3) = (c0[l], c1[l], c2[l], c3[l]);
                let m = madd::<FUSED>;
                yc[l] = m(a3, x3, m(a2, x2, m(a1, x1, m(a0, x0, yc[l]))));
                let xi = xc[l];
                acc[0][l] = m(a0, xi, acc[0][l]);
                acc[1][l] = m(a1, xi, acc[1][l]);
                acc[2][l] = m(a2, xi, acc[2][l]);
                acc[3][l] = m(a3, xi, acc[3][l]);
            }
        }
        for i in body..rows {
            let (a0, a1, a2, a3) = (k0[i], k1[i], k2[i], k3[i]);
            ys[i] += a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3;
            let xi = xs[i];
            d[0] += a0 * xi;
            d[1] += a1 * xi;
            d[2] += a2 * xi;
            d[3] += a3 * xi;
        }
        for q in 0..4 {
            y[c + q] += d[q] + acc[q].iter().sum::<f64>();
        }
        c += 4;
    }
    while c < c1 {
        let k = col(c);
        let xc = x[c];
        y[c] += k[c] * xc;
        let (ks, xs) = (&k[c + 1..m], &x[c + 1..m]);
        let ys = &mut y[c + 1..m];
        let mut d = 0.0;
        for ((o, &akc), &xi) in ys.iter_mut().zip(ks).zip(xs) {
            *o += akc * xc;
            d += akc * xi;
        }
        y[c] += d;
        c += 1;
    }
}

/// All eigenpairs of a dense symmetric matrix, with the time of each phase.
#[derive(Clone, Debug)]
pub struct SymmetricEigen {
    /// Eigenvalues in increasing order.
    pub values: Vec<f64>,
    /// Orthonormal eigenvectors, column-major `n × n` (column `i` for `values[i]`).
    pub vectors: Vec<f64>,
    /// Seconds spent in each phase, in order (reduction stage(s), divide and conquer,
    /// back-transformation(s)); empty unless built with the `timing` feature.
    pub phases: Vec<(&'static str, f64)>,
}

/// All eigenpairs of the symmetric `n × n` matrix whose lower triangle is stored column-major in
/// `a` (consumed: overwritten by the reduction); the strict upper triangle is not read.
pub fn symmetric_eigen(a: Vec<f64>, n: usize) -> Result<SymmetricEigen> {
    let reduction = if n >= TWO_STAGE_MIN {
        Reduction::TwoStage { band: BAND }
    } else {
        Reduction::OneStage
    };
    symmetric_eigen_with(a, n, reduction)
}

/// Columns of the eigenvector matrix `Q` is applied to at a time (between checkpoints).
const Q_COLUMNS: usize = 512;

/// How [`symmetric_eigen_with`] reaches tridiagonal form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduction {
    /// [`tridiagonalize`]: blocked Householder, half the flops in memory-bound products.
    OneStage,
    /// [`band`]: dense → band of half-bandwidth `band` → tridiagonal (one-stage when
    /// `band < 2` or `band ≥ n`).
    TwoStage {
        /// Half-bandwidth of the intermediate band matrix.
        band: usize,
    },
}

/// [`symmetric_eigen`] with the reduction chosen (same results to rounding; for tests and
/// benchmarks).
pub fn symmetric_eigen_with(
    mut a: Vec<f64>,
    n: usize,
    reduction: Reduction,
) -> Result<SymmetricEigen> {
    let band = match reduction {
        Reduction::OneStage => None,
        Reduction::TwoStage { band } => Some(band),
    };
    if a.len() != n * n {
        return Err(Error::InvalidArgument(format!(
            "matrix buffer of {} entries for n = {n}",
            a.len()
        )));
    }
    let par = crate::monitor::parallelism();
    let band = band.filter(|&b| b >= 2 && b < n);
    let mut clock = crate::timing::PhaseClock::start();
    // Q's reflectors: basis a[offset.., 0..n−offset], one τ each.
    let (offset, taus, diag, sub, scales) = if let Some(b) = band {
        let mut taus = vec![0.0; n - b];
        stage("eigenpairs: reduction to band", 0.0, 0.45, || {
            band::reduce_to_band(&mut a, n, b, &mut taus, par)
        })?;
        clock.lap("dense to band");
        let mut diag = vec![0.0; n];
        let mut sub = vec![0.0; n];
        let mut scales = try_zeroed_f64(n * band::slots_per_sweep(n, b))?;
        stage("eigenpairs: band to tridiagonal", 0.45, 0.6, || {
            band::band_to_tridiagonal(&mut a, n, b, &mut diag, &mut sub, &mut scales)
        })?;
        clock.lap("band to tridiagonal");
        (b, taus, diag, sub, scales)
    } else {
        let mut taus = vec![0.0; n.saturating_sub(1)];
        stage("eigenpairs: tridiagonalisation", 0.0, 0.6, || {
            tridiagonalize(&mut a, n, &mut taus, par)
        });
        crate::monitor::check()?;
        let diag: Vec<f64> = (0..n).map(|k| a[k * n + k]).collect();
        let sub: Vec<f64> = (0..n)
            .map(|k| if k + 1 < n { a[k * n + k + 1] } else { 0.0 })
            .collect();
        clock.lap("tridiagonalisation");
        (1, taus, diag, sub, Vec::new())
    };
    let mut values = vec![0.0; n];
    // Two stages: the eigenvectors at a stride that is a multiple of 8 from a 64-byte boundary
    // (whole cache lines for the bulge back-transformation's kernels), compacted to stride n
    // at the end.
    let ld = if band.is_some() { n.div_ceil(8) * 8 } else { n };
    let mut buffer = try_zeroed_f64(ld * n + 8)?;
    let lead = buffer.as_ptr().align_offset(64).min(7);
    let u = &mut buffer[lead..lead + ld * n];
    let params: SelfAdjointEvdParams = Auto::<f64>::auto();
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n, n).max(1);
    let scratch =
        evd::self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, par, params.into()).or(
            householder::apply_block_householder_sequence_on_the_left_in_place_scratch::<f64>(
                n, bs, n,
            ),
        );
    let mut mem = MemBuffer::try_new(scratch)
        .map_err(|_| Error::TooLarge(format!("eigensolver workspace for n = {n}")))?;
    // faer's divide and conquer has no checkpoint: one stage, checked at both ends.
    crate::monitor::check()?;
    stage("eigenpairs: divide and conquer", 0.6, 0.75, || {
        evd::tridiagonal_self_adjoint_evd(
            ColRef::from_slice(&diag).as_diagonal(),
            ColRef::from_slice(&sub).as_diagonal(),
            ColMut::from_slice_mut(&mut values).as_diagonal_mut(),
            Some(MatMut::from_column_major_slice_with_stride_mut(u, n, n, ld)),
            par,
            MemStack::new(&mut mem),
            params.into(),
        )
        .map_err(|e| Error::InvalidArgument(format!("tridiagonal eigensolver failed: {e:?}")))
    })?;
    clock.lap("divide and conquer");
    crate::monitor::check()?;
    if let Some(b) = band {
        // Q₂'s kernels want rows of Z contiguous (Zᵀ), faer wants columns: transpose there
        // and back (0.3 s each at n = 13 236). faer 0.24.4's tridiagonal solver, given a
        // row-major view, wrote Uᵀ into it (seen at n = 5), so it cannot produce Zᵀ directly.
        band::transpose_in_place(u, n, ld);
        stage("eigenpairs: back-transformation", 0.75, 0.9, || {
            band::apply_bulge_reflectors(&a, n, b, &scales, u, ld, n, par)
        });
        crate::monitor::check()?;
        band::transpose_in_place(u, n, ld);
        clock.lap("band back-transformation");
    }
    if n > offset {
        // Q's blocked (compact WY) factors from the taus, as faer's own reduction leaves them.
        let m = n - offset;
        let reflectors = MatRef::from_column_major_slice_with_stride(&a[offset..], m, m, n);
        let mut factor = try_zeroed_f64(bs * m)?;
        let mut factor = MatMut::from_column_major_slice_mut(&mut factor, bs, m);
        let mut j = 0;
        while j < m {
            let b = bs.min(m - j);
            let mut block = factor.rb_mut().submatrix_mut(0, j, b, b);
            for k in 0..b {
                block[(k, k)] = taus[j + k];
            }
            householder::upgrade_householder_factor(
                block,
                reflectors.submatrix(j, j, m - j, b),
                b,
                1,
                par,
            );
            j += b;
        }
        let mut uu = MatMut::from_column_major_slice_with_stride_mut(&mut *u, n, n, ld);
        // Q on blocks of columns (each one an independent product), with a checkpoint between
        // them: the largest uninterruptible piece is 2·n²·512 flops.
        stage("eigenpairs: back-transformation", 0.9, 1.0, || {
            let mut c0 = 0;
            while c0 < n {
                crate::monitor::check()?;
                crate::monitor::report(c0 as f64 / n as f64);
                let width = Q_COLUMNS.min(n - c0);
                householder::apply_block_householder_sequence_on_the_left_in_place_with_conj(
                    reflectors,
                    factor.rb(),
                    Conj::No,
                    uu.rb_mut().subrows_mut(offset, m).subcols_mut(c0, width),
                    par,
                    MemStack::new(&mut mem),
                );
                c0 += width;
            }
            Ok(())
        })?;
    }
    // Stride ld → n in place (each column moves towards the front, so in increasing order).
    for c in 0..n {
        let from = lead + c * ld;
        buffer.copy_within(from..from + n, c * n);
    }
    buffer.truncate(n * n);
    Ok(SymmetricEigen {
        values,
        vectors: buffer,
        phases: {
            clock.lap("back-transformation");
            clock.into_phases()
        },
    })
}

#[cfg(test)]
mod tests;
