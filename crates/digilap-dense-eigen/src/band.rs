//! The two-stage tridiagonalisation `A = Q₁ Q₂ T Q₂ᵀ Q₁ᵀ` (as in LAPACK's `dsytrd_2stage`).
//!
//! **Stage 1** ([`reduce_to_band`]): the dense matrix becomes a band matrix `B = Q₁ᵀ A Q₁` of
//! half-bandwidth `b`, panel by panel: a QR factorisation of the `b` columns below the band
//! (faer's blocked QR) gives a block reflector `I − V T⁻¹ Vᵀ`, applied on both sides of the
//! trailing matrix by two triangular products and one rank-2b update. Everything is BLAS-3,
//! so, unlike the one-stage reduction, whose matrix–vector products read the whole trailing
//! matrix once per column, this phase is compute-bound.
//!
//! **Stage 2** ([`band_to_tridiagonal`]): bulge chasing. Sweep `i` annihilates column `i`
//! below its subdiagonal with a reflector on rows `i+1 … i+b`; the bulge that this creates
//! below the band is chased down by one reflector per `b` rows (each annihilating the first
//! column of the bulge). `O(b·n²)` flops on `2b × n` band storage (cache-resident).
//!
//! **Back-transformation** ([`apply_bulge_reflectors`]): `Q₂ Z` applies the `≈ n²/2b`
//! reflectors of stage 2 (length `b` each, `2n³` flops). Reflector `(i, k)` of sweep `i` acts
//! on rows `i+1+kb … i+(k+1)b`; within a group of `b` consecutive sweeps the product can be
//! reordered as `G_K ⋯ G_1 G_0` with `G_k` the group's `k`-th reflectors (two reflectors of
//! the group overlap only when their positions `k` differ by at most one, see the test), so
//! each group sweeps the rows of `Z` once, tile by tile. Inside `G_k`, 8 consecutive sweeps'
//! reflectors (rows shifted by one each) form one compact-WY block `I − V T Vᵀ`, applied to a
//! **row-major** `Z` (rows contiguous) by broadcast-FMA kernels shaped like a GEMM
//! micro-kernel: no horizontal reductions, each row of `Z` read twice and written once per 8
//! reflectors, for 11 % more flops than one by one. `Q₁` is then applied by faer's blocked
//! Householder sequence.

use crate::error::{Error, Result};
use crate::monitor::try_zeroed_f64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::householder;
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, ColMut, MatMut, MatRef, Par};
use rayon::prelude::*;

mod back;
mod bulge;
mod kernels;
#[cfg(test)]
mod tests;
mod wy;
pub use back::*;
pub use bulge::*;
use kernels::*;
use wy::*;

/// Reduces the symmetric `n × n` matrix whose lower triangle is stored column-major in `a` to
/// a band matrix of half-bandwidth `b` (`B_ij = 0` for `|i − j| > b`), `B = Q₁ᵀ A Q₁`.
///
/// On return `a[i + j·n]` for `j ≤ i ≤ j + b` holds the band, and below it (rows `> j + b`)
/// the essential parts of `Q₁`'s Householder vectors: `Q₁ = H_0 ⋯ H_{n−b−1}` with
/// `H_c = I − v_c v_cᵀ / taus[c]` (faer's convention) and `v_c` = column `c` of the unit lower
/// trapezoidal basis `a[b.., 0..n−b]` (stride `n`).
/// The strict upper triangle is neither read nor written. Needs `1 ≤ b < n`.
///
/// Cost: `4n³/3` flops in BLAS-3 products, `O(n·b)` extra memory.
pub fn reduce_to_band(a: &mut [f64], n: usize, b: usize, taus: &mut [f64], par: Par) -> Result<()> {
    assert!(b >= 1 && b < n, "bandwidth {b} for n = {n}");
    assert_eq!(a.len(), n * n, "matrix buffer");
    assert_eq!(taus.len(), n - b, "tau buffer");
    let cap = n - b;
    let mut v = try_zeroed_f64(cap * b)?;
    let mut w = try_zeroed_f64(cap * b)?;
    let mut x = try_zeroed_f64(cap * 2 * b)?;
    let mut y = try_zeroed_f64(cap * 2 * b)?;
    let mut small = vec![0.0; b * b];
    let mut factor = vec![0.0; b * b];
    let qr_params = Default::default();
    let qr_scratch = faer::linalg::qr::no_pivoting::factor::qr_in_place_scratch::<f64>(
        cap, b, b, par, qr_params,
    );
    let mut mem = MemBuffer::try_new(qr_scratch)
        .map_err(|_| Error::TooLarge(format!("QR workspace for n = {n}")))?;
    let mut c0 = 0;
    while c0 + b < n {
        crate::monitor::check()?;
        // The trailing matrix shrinks: panel c0 leaves (1 − c0/n)³ of the work.
        crate::monitor::report(1.0 - (1.0 - c0 as f64 / n as f64).powi(3));
        let r0 = c0 + b;
        let m = n - r0;
        let kb = b.min(m);
        // QR of the panel below the band: panel = Q R, R stays in place (it is band).
        {
            let panel =
                MatMut::from_column_major_slice_with_stride_mut(&mut a[c0 * n + r0..], m, b, n);
            let t = MatMut::from_column_major_slice_mut(&mut factor[..kb * kb], kb, kb);
            faer::linalg::qr::no_pivoting::factor::qr_in_place(
                panel,
                t,
                par,
                MemStack::new(&mut mem),
                qr_params,
            );
        }
        // V explicitly (unit lower trapezoidal, m × kb).
        for q in 0..kb {
            let col = &mut v[q * m..(q + 1) * m];
            col[..q].fill(0.0);
            col[q] = 1.0;
            col[q + 1..].copy_from_slice(&a[(c0 + q) * n + r0 + q + 1..(c0 + q + 1) * n]);
        }
        let vm = MatRef::from_column_major_slice(&v[..m * kb], m, kb);
        let t = MatRef::from_column_major_slice(&factor[..kb * kb], kb, kb);
        for q in 0..kb {
            taus[c0 + q] = t[(q, q)];
        }
        // X = A22 V T⁻¹ (in w): A22 V = tril(A22) V + stril(A22)ᵀ V.
        {
            let a22 = MatRef::from_column_major_slice_with_stride(&a[r0 * n + r0..], m, m, n);
            let mut xm = MatMut::from_column_major_slice_mut(&mut w[..m * kb], m, kb);
            matmul(
                xm.rb_mut(),
                BlockStructure::Rectangular,
                Accum::Replace,
                a22,
                BlockStructure::TriangularLower,
                vm,
                BlockStructure::Rectangular,
                1.0,
                par,
            );
            matmul(
                xm.rb_mut(),
                BlockStructure::Rectangular,
                Accum::Add,
                a22.transpose(),
                BlockStructure::StrictTriangularUpper,
                vm,
                BlockStructure::Rectangular,
                1.0,
                par,
            );
            // X T = P  ⇔  Tᵀ Xᵀ = Pᵀ.
            solve_lower_triangular_in_place(t.transpose(), xm.rb_mut().transpose_mut(), par);
            // W = X − ½ V Y with Y = T⁻ᵀ (Vᵀ X).
            let mut ym = MatMut::from_column_major_slice_mut(&mut small[..kb * kb], kb, kb);
            faer::linalg::matmul::matmul(
                ym.rb_mut(),
                Accum::Replace,
                vm.transpose(),
                xm.rb(),
                1.0,
                Par::Seq,
            );
            solve_lower_triangular_in_place(t.transpose(), ym.rb_mut(), Par::Seq);
            faer::linalg::matmul::matmul(xm.rb_mut(), Accum::Add, vm, ym.rb(), -0.5, par);
        }
        // A22 −= V Wᵀ + W Vᵀ = [V W]·[W V]ᵀ (lower triangle).
        x[..m * kb].copy_from_slice(&v[..m * kb]);
        x[m * kb..2 * m * kb].copy_from_slice(&w[..m * kb]);
        y[..m * kb].copy_from_slice(&w[..m * kb]);
        y[m * kb..2 * m * kb].copy_from_slice(&v[..m * kb]);
        let dst = MatMut::from_column_major_slice_with_stride_mut(&mut a[r0 * n + r0..], m, m, n);
        matmul(
            dst,
            BlockStructure::TriangularLower,
            Accum::Add,
            MatRef::from_column_major_slice(&x[..2 * kb * m], m, 2 * kb),
            BlockStructure::Rectangular,
            MatRef::from_column_major_slice(&y[..2 * kb * m], m, 2 * kb).transpose(),
            BlockStructure::Rectangular,
            -1.0,
            par,
        );
        c0 += b;
    }
    Ok(())
}
