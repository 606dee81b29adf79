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
//! each group sweeps the rows of `Z` once, tile by tile, with each `(2b × 64)` tile and its
//! reflectors in cache. `Q₁` is then applied by faer's blocked Householder sequence.

use crate::error::{try_zeroed_f64, Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::householder;
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, ColMut, MatMut, MatRef, Par};
use rayon::prelude::*;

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

/// Number of stage-2 reflector slots per sweep (`⌈(n − 1)/b⌉`).
pub fn slots_per_sweep(n: usize, b: usize) -> usize {
    (n.saturating_sub(1)).div_ceil(b)
}

/// Where sweep `i`'s reflectors live: the strict upper triangle of column `n − 1 − i`
/// (`n − 1 − i` entries, exactly the rows `i+1 … n−1` the sweep's reflectors tile).
fn sweep_offset(n: usize, i: usize) -> usize {
    (n - 1 - i) * n
}

/// Band storage: `B[r, c]` for `0 ≤ r − c < 2b` at `r + c·(2b − 1)`.
struct Band {
    data: Vec<f64>,
    ld: usize,
}

impl Band {
    #[inline(always)]
    fn at(&self, r: usize, c: usize) -> usize {
        r + c * self.ld
    }
}

/// Stage 2: reduces the band matrix left in `a` by [`reduce_to_band`] (half-bandwidth `b`) to
/// the tridiagonal `T = Q₂ᵀ B Q₂` (`diag`, length `n`; `sub`, length `n`, last entry 0).
///
/// The reflectors of `Q₂` go to the strict upper triangle of `a` (sweep `i` in column
/// `n − 1 − i`, reflector `(i, k)` at offset `k·b`, unit first entry stored), their
/// `1/τ` (0 for an identity) to `scales[i·slots + k]` with `slots` = [`slots_per_sweep`]; the
/// band part of `a` is left unchanged. `Q₂ = ∏ᵢ ∏ₖ H_(i,k)` in sweep order.
/// Cost: `≈ 6b·n²` flops, single-threaded, on `2b·n` doubles of band storage.
pub fn band_to_tridiagonal(
    a: &mut [f64],
    n: usize,
    b: usize,
    diag: &mut [f64],
    sub: &mut [f64],
    scales: &mut [f64],
) -> Result<()> {
    assert!(b >= 1 && b < n, "bandwidth {b} for n = {n}");
    let slots = slots_per_sweep(n, b);
    assert_eq!(scales.len(), n * slots, "scale buffer");
    assert!(diag.len() == n && sub.len() == n, "tridiagonal buffers");
    let ld = 2 * b - 1;
    let mut band = Band {
        data: try_zeroed_f64(n * 2 * b)?,
        ld,
    };
    for c in 0..n {
        let end = (c + b + 1).min(n);
        let at = band.at(c, c);
        band.data[at..at + end - c].copy_from_slice(&a[c * n + c..c * n + end]);
    }
    scales.fill(0.0);
    let mut w = vec![0.0; b];
    let mut yv = vec![0.0; b];
    let mut v = vec![0.0; b];
    let mut vnext = vec![0.0; b];
    for i in 0..n.saturating_sub(2) {
        let mut s = i + 1;
        let mut e = (i + b).min(n - 1);
        let seg = sweep_offset(n, i);
        // The reflector that annihilates column i below its subdiagonal.
        let mut len = e - s + 1;
        let at = band.at(s, i);
        let mut scale = reflector(&mut band.data, at, len, &mut v);
        let mut k = 0;
        loop {
            scales[i * slots + k] = scale;
            a[seg + k * b..seg + k * b + len].copy_from_slice(&v[..len]);
            if scale != 0.0 {
                two_sided(&mut band, s, len, &v[..len], scale, &mut w);
            }
            let o0 = e + 1;
            if o0 >= n {
                break;
            }
            let o1 = (e + b).min(n - 1);
            let rows = o1 - o0 + 1;
            // O = B[o0..=o1, s..=e] ← O H.
            if scale != 0.0 {
                let y = &mut yv[..rows];
                y.fill(0.0);
                for (q, &vq) in v[..len].iter().enumerate() {
                    let at = band.at(o0, s + q);
                    axpy(vq, &band.data[at..at + rows], y);
                }
                for (q, &vq) in v[..len].iter().enumerate() {
                    let at = band.at(o0, s + q);
                    axpy(-vq * scale, y, &mut band.data[at..at + rows]);
                }
            }
            // The next reflector annihilates the bulge's first column, then acts on the rest
            // of the bulge from the left.
            let at = band.at(o0, s);
            let next = reflector(&mut band.data, at, rows, &mut vnext);
            if next != 0.0 {
                for c in s + 1..=e {
                    let at = band.at(o0, c);
                    let col = &mut band.data[at..at + rows];
                    let d = dot(&vnext[..rows], col) * next;
                    axpy(-d, &vnext[..rows], col);
                }
            }
            std::mem::swap(&mut v, &mut vnext);
            scale = next;
            s = o0;
            e = o1;
            len = rows;
            k += 1;
        }
    }
    for c in 0..n {
        diag[c] = band.data[band.at(c, c)];
        sub[c] = if c + 1 < n {
            band.data[band.at(c + 1, c)]
        } else {
            0.0
        };
    }
    Ok(())
}

/// Householder reflector of the `len` band entries starting at `at` (one column): on return
/// the column is `(β, 0, …, 0)`, `v = (1, essential…)` and the result is `1/τ` (0 when the
/// reflector is the identity, including `len = 1`).
fn reflector(data: &mut [f64], at: usize, len: usize, v: &mut [f64]) -> f64 {
    v[0] = 1.0;
    if len < 2 {
        return 0.0;
    }
    let (head, tail) = data[at..at + len].split_first_mut().unwrap();
    let info = householder::make_householder_in_place(head, ColMut::from_slice_mut(tail));
    v[1..len].copy_from_slice(tail);
    tail.fill(0.0);
    if info.tau.is_finite() {
        1.0 / info.tau
    } else {
        0.0
    }
}

/// `D ← H D H` for the symmetric diagonal block `D = B[s..s+l, s..s+l]` (lower triangle in
/// band storage) and `H = I − σ v vᵀ`.
fn two_sided(band: &mut Band, s: usize, l: usize, v: &[f64], sigma: f64, w: &mut [f64]) {
    let w = &mut w[..l];
    w.fill(0.0);
    for c in 0..l {
        let at = band.at(s + c, s + c);
        let col = &band.data[at..at + l - c];
        w[c] += col[0] * v[c] + dot(&col[1..], &v[c + 1..]);
        axpy(v[c], &col[1..], &mut w[c + 1..]);
    }
    // w ← σ w − ½ σ² (wᵀv) v, then D −= v wᵀ + w vᵀ.
    w.iter_mut().for_each(|x| *x *= sigma);
    let alpha = -0.5 * sigma * dot(w, v);
    axpy(alpha, v, w);
    for c in 0..l {
        let at = band.at(s + c, s + c);
        let col = &mut band.data[at..at + l - c];
        let (wc, vc) = (w[c], v[c]);
        for ((o, &vr), &wr) in col.iter_mut().zip(&v[c..]).zip(&w[c..]) {
            *o -= vr * wc + wr * vc;
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    super::dot(a, b)
}

#[inline]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (o, &xi) in y.iter_mut().zip(x) {
        *o += alpha * xi;
    }
}

/// Columns of `Z` per tile of [`apply_bulge_reflectors`].
const TILE_COLUMNS: usize = 32;

/// Columns of `Z` per parallel task of [`apply_bulge_reflectors`]: each `G_k` touches about
/// `2b` rows of them, which stay in the core's L2 cache while the task moves down the rows.
const CHUNK_COLUMNS: usize = 256;

/// Groups of sweeps whose tiles move down `Z` together in [`apply_bulge_reflectors`]
/// (about `2·WINDOW·b` rows × [`CHUNK_COLUMNS`] in L2: 1 MB).
const WINDOW: usize = 4;

/// `Z ← Q₂ Z` for the reflectors that [`band_to_tridiagonal`] left in `a` and `scales`;
/// `z` holds `ncols = z.len() / ld` columns of `n` entries at stride `ld ≥ n`. Parallel over
/// column chunks; `2n²·ncols` flops. Fastest (aligned AVX-512 accesses) when `ld` is a
/// multiple of 8 and `z` starts on a 64-byte boundary.
pub fn apply_bulge_reflectors(
    a: &[f64],
    n: usize,
    b: usize,
    scales: &[f64],
    z: &mut [f64],
    ld: usize,
    par: Par,
) {
    assert!(ld >= n && z.len().is_multiple_of(ld), "eigenvector buffer");
    if n < 3 || z.is_empty() {
        return;
    }
    let slots = slots_per_sweep(n, b);
    let aligned = ld.is_multiple_of(8) && (z.as_ptr() as usize).is_multiple_of(64);
    let chunk_job = |zc: &mut [f64]| {
        let cols = zc.len() / ld;
        // Groups of b sweeps, last group first; inside a group G_0 first (top rows), and
        // inside G_k the group's last sweep first; each G_k over tiles of TILE_COLUMNS.
        //
        // Tile (g, k) covers rows of about [(g+k)·b, (g+k+2)·b): tiles of different groups
        // overlap only when g + k differ by at most one, so for a window of WINDOW groups the
        // order by κ = k + (g_hi − g) (ties in any order) respects every overlap of the
        // group-by-group order, and the window's tiles move down Z together: each row of Z
        // is loaded from memory once per window instead of once per group.
        let sweeps = n - 2;
        let groups = sweeps.div_ceil(b);
        let mut g_hi = groups;
        while g_hi > 0 {
            let g_lo = g_hi.saturating_sub(WINDOW);
            let width = g_hi - g_lo;
            for kappa in 0..slots + width {
                for g in (g_lo..g_hi).rev() {
                    let Some(k) = (kappa + g + 1).checked_sub(g_hi) else {
                        continue;
                    };
                    let j0 = g * b;
                    let j1 = (j0 + b).min(sweeps);
                    if k >= slots || j0 + 1 + k * b >= n {
                        continue;
                    }
                    for t0 in (0..cols).step_by(TILE_COLUMNS) {
                        let tc = TILE_COLUMNS.min(cols - t0);
                        let tile = &mut zc[t0 * ld..(t0 + tc) * ld];
                        // The reflector of sweep i, if any: (v, σ, first row).
                        let reflector = |i: usize| {
                            let s = i + 1 + k * b;
                            let sigma = if s < n { scales[i * slots + k] } else { 0.0 };
                            (sigma != 0.0).then(|| {
                                let at = sweep_offset(n, i) + k * b;
                                (&a[at..at + b.min(n - s)], sigma, s)
                            })
                        };
                        let mut i = j1;
                        while i > j0 {
                            let first = reflector(i - 1);
                            let second = if i - 1 > j0 { reflector(i - 2) } else { None };
                            // Two consecutive sweeps' reflectors (rows shifted by one) in one pass.
                            if let (Some(f), Some(g)) = (first, second) {
                                if aligned && apply_pair(f, g, tile, ld, tc) {
                                    i -= 2;
                                    continue;
                                }
                            }
                            if let Some((v, sigma, s)) = first {
                                apply_reflector(v, sigma, tile, ld, s, tc, aligned);
                            }
                            i -= 1;
                        }
                    }
                }
            }
            g_hi = g_lo;
        }
    };
    match par {
        Par::Seq => chunk_job(z),
        Par::Rayon(threads) => {
            // A few chunks per thread (balance), each many tiles wide (reuse of each G_k).
            let _ = threads;
            z.par_chunks_mut(CHUNK_COLUMNS * ld).for_each(chunk_job);
        }
    }
}

/// `Z ← H_f H_g Z`... in application order: first `f = (v, σ, s)`, then `g` with rows starting
/// one above (`s − 1`), for the `cols` columns of an aligned tile (stride `ld % 8 == 0`).
/// Each column is loaded once into registers for both reflectors. Returns false (nothing
/// done) when the pair does not fit the fused kernel (no AVX-512, or near the last rows).
fn apply_pair(
    f: (&[f64], f64, usize),
    g: (&[f64], f64, usize),
    z: &mut [f64],
    ld: usize,
    cols: usize,
) -> bool {
    let ((vf, sf, rf), (vg, sg, rg)) = (f, g);
    if rg + 1 != rf || vf.len() > 64 || vg.len() > 64 {
        return false;
    }
    let w0 = rg - rg % 8;
    let end = (rf + vf.len()).max(rg + vg.len());
    if end.div_ceil(8) * 8 - w0 != 72 || end > ld {
        return false;
    }
    assert!(z.len() >= (cols.max(1) - 1) * ld + w0 + 72, "tile bounds");
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F; the window [w0, w0 + 72) of every column is in
            // bounds (checked above) and 64-byte aligned (the caller's `aligned`).
            unsafe {
                pair_avx512(
                    vf,
                    sf,
                    rf - w0,
                    vg,
                    sg,
                    rg - w0,
                    z.as_mut_ptr().add(w0),
                    ld,
                    cols,
                )
            };
            return true;
        }
    }
    false
}

/// `v` placed at row offset `off` of a 72-row window (nine zero-padded registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn padded9(v: &[f64], off: usize) -> [std::arch::x86_64::__m512d; 9] {
    use std::arch::x86_64::*;
    std::array::from_fn(|q| {
        let mut mask: u8 = 0;
        for l in 0..8 {
            let idx = (8 * q + l) as isize - off as isize;
            if idx >= 0 && (idx as usize) < v.len() {
                mask |= 1 << l;
            }
        }
        _mm512_maskz_loadu_pd(mask, v.as_ptr().wrapping_add(8 * q).wrapping_sub(off))
    })
}

/// The fused kernel of [`apply_pair`]: per column, 9 aligned loads, two reflections in
/// registers, 9 aligned stores.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn pair_avx512(
    vf: &[f64],
    sf: f64,
    of: usize,
    vg: &[f64],
    sg: f64,
    og: usize,
    base: *mut f64,
    ld: usize,
    cols: usize,
) {
    use std::arch::x86_64::*;
    let pf = padded9(vf, of);
    let pg = padded9(vg, og);
    let dot = |v: &[__m512d; 9], z: &[__m512d; 9]| {
        let mut lo = _mm512_mul_pd(v[0], z[0]);
        let mut hi = _mm512_mul_pd(v[1], z[1]);
        for q in (2..8).step_by(2) {
            lo = _mm512_fmadd_pd(v[q], z[q], lo);
            hi = _mm512_fmadd_pd(v[q + 1], z[q + 1], hi);
        }
        lo = _mm512_fmadd_pd(v[8], z[8], lo);
        _mm512_reduce_add_pd(_mm512_add_pd(lo, hi))
    };
    for c in 0..cols {
        let p = base.add(c * ld);
        let mut z: [__m512d; 9] = std::array::from_fn(|q| _mm512_load_pd(p.add(8 * q)));
        let d = _mm512_set1_pd(-sf * dot(&pf, &z));
        for q in 0..9 {
            z[q] = _mm512_fmadd_pd(d, pf[q], z[q]);
        }
        let d = _mm512_set1_pd(-sg * dot(&pg, &z));
        for q in 0..9 {
            _mm512_store_pd(p.add(8 * q), _mm512_fmadd_pd(d, pg[q], z[q]));
        }
    }
}

/// `Z[s..s+len, 0..cols] ← (I − σ v vᵀ) Z[s..s+len, 0..cols]`, column stride `n`; `aligned`:
/// `z` starts on a 64-byte boundary and `n` is a multiple of 8.
fn apply_reflector(
    v: &[f64],
    sigma: f64,
    z: &mut [f64],
    n: usize,
    s: usize,
    cols: usize,
    aligned: bool,
) {
    assert!(
        z.len() >= (cols.max(1) - 1) * n + s + v.len(),
        "tile bounds"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if aligned && v.len() <= 64 && std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F; alignment and bounds are checked above.
            unsafe { apply_aligned_avx512(v, sigma, z.as_mut_ptr(), n, s, cols) };
            return;
        }
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked just above).
            unsafe { apply_reflector_avx512(v, sigma, z, n, s, cols) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            unsafe { apply_reflector_avx2(v, sigma, z, n, s, cols) };
            return;
        }
    }
    apply_reflector_portable(v, sigma, z, n, s, cols)
}

/// The AVX-512 kernel for a 64-byte aligned `z` with `ld % 8 == 0`: `v` (≤ 64 entries) is
/// placed on the cache-line grid of rows (`v'`, zero-padded, up to 9 registers), so that every
/// access to `z` is an aligned full line: rows `⌊s/8⌋·8 …` of each column, which stay inside
/// the column because `ld` is a multiple of 8 (the padding rows get `+0`). Eight columns at a
/// time: the eight dot products (independent chains, one transposing reduction), then the
/// eight updates.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn apply_aligned_avx512(
    v: &[f64],
    sigma: f64,
    base: *mut f64,
    ld: usize,
    s: usize,
    cols: usize,
) {
    use std::arch::x86_64::*;
    let len = v.len();
    let off = s % 8;
    let w0 = s - off;
    let chunks = (off + len).div_ceil(8);
    let mut vr = [_mm512_setzero_pd(); 9];
    for (q, r) in vr.iter_mut().enumerate().take(chunks) {
        // Lane l of chunk q is v[8q + l − off] when that index is in 0..len.
        let mut mask: u8 = 0;
        for l in 0..8 {
            let idx = (8 * q + l) as isize - off as isize;
            if idx >= 0 && (idx as usize) < len {
                mask |= 1 << l;
            }
        }
        let p = v.as_ptr().wrapping_add(8 * q).wrapping_sub(off);
        *r = _mm512_maskz_loadu_pd(mask, p);
    }
    match chunks {
        8 => aligned_columns::<8>(std::array::from_fn(|q| vr[q]), sigma, base, ld, w0, cols),
        9 => aligned_columns::<9>(vr, sigma, base, ld, w0, cols),
        _ => {
            // Short reflectors (the last rows): the padded registers, at most 8 lines.
            let mut v8 = [_mm512_setzero_pd(); 8];
            v8[..chunks].copy_from_slice(&vr[..chunks]);
            for c in 0..cols {
                let p = base.add(c * ld + w0);
                let mut acc = _mm512_setzero_pd();
                for (q, &vq) in v8.iter().enumerate().take(chunks) {
                    acc = _mm512_fmadd_pd(vq, _mm512_load_pd(p.add(8 * q)), acc);
                }
                let d = _mm512_set1_pd(-sigma * _mm512_reduce_add_pd(acc));
                for (q, &vq) in v8.iter().enumerate().take(chunks) {
                    let at = p.add(8 * q);
                    _mm512_store_pd(at, _mm512_fmadd_pd(d, vq, _mm512_load_pd(at)));
                }
            }
        }
    }
}

/// The column loop of [`apply_aligned_avx512`] for `C` cache lines per column (unrolled, `v'`
/// in registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn aligned_columns<const C: usize>(
    vr: [std::arch::x86_64::__m512d; C],
    sigma: f64,
    base: *mut f64,
    ld: usize,
    w0: usize,
    cols: usize,
) {
    use std::arch::x86_64::*;
    let scale = _mm512_set1_pd(-sigma);
    let pair =
        |a: __m512d, b: __m512d| _mm512_add_pd(_mm512_unpacklo_pd(a, b), _mm512_unpackhi_pd(a, b));
    let merge = |x: __m512d, y: __m512d| {
        _mm512_add_pd(
            _mm512_shuffle_f64x2::<0b10_00_10_00>(x, y),
            _mm512_shuffle_f64x2::<0b11_01_11_01>(x, y),
        )
    };
    let dot = |p: *const f64| {
        let mut lo = _mm512_mul_pd(vr[0], _mm512_load_pd(p));
        let mut hi = _mm512_mul_pd(vr[1], _mm512_load_pd(p.add(8)));
        for q in 2..C {
            if q % 2 == 0 {
                lo = _mm512_fmadd_pd(vr[q], _mm512_load_pd(p.add(8 * q)), lo);
            } else {
                hi = _mm512_fmadd_pd(vr[q], _mm512_load_pd(p.add(8 * q)), hi);
            }
        }
        _mm512_add_pd(lo, hi)
    };
    let update = |p: *mut f64, d: f64| {
        let d = _mm512_set1_pd(d);
        for (q, &vq) in vr.iter().enumerate() {
            let at = p.add(8 * q);
            _mm512_store_pd(at, _mm512_fmadd_pd(d, vq, _mm512_load_pd(at)));
        }
    };
    let dots = |c: usize| -> __m512d {
        let acc: [__m512d; 8] = std::array::from_fn(|j| dot(base.add((c + j) * ld + w0)));
        let x0123 = merge(pair(acc[0], acc[1]), pair(acc[2], acc[3]));
        let x4567 = merge(pair(acc[4], acc[5]), pair(acc[6], acc[7]));
        _mm512_mul_pd(merge(x0123, x4567), scale)
    };
    // Software pipelined: the next group's dot products are issued before this group's
    // updates, so the reduction latency overlaps with useful work.
    let groups = cols / 8;
    let mut d = [0.0f64; 8];
    let mut c = 0;
    if groups > 0 {
        let mut next = dots(0);
        for g in 0..groups {
            _mm512_storeu_pd(d.as_mut_ptr(), next);
            if g + 1 < groups {
                next = dots(8 * (g + 1));
            }
            for (j, &dj) in d.iter().enumerate() {
                update(base.add((8 * g + j) * ld + w0), dj);
            }
        }
        c = 8 * groups;
    }
    while c < cols {
        let p = base.add(c * ld + w0);
        update(p, -sigma * _mm512_reduce_add_pd(dot(p)));
        c += 1;
    }
}

/// AVX-512 kernel: `v` (up to 64 entries) lives in registers; columns go in pairs so that
/// one column's reduction overlaps the other's loads.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn apply_reflector_avx512(
    v: &[f64],
    sigma: f64,
    z: &mut [f64],
    n: usize,
    s: usize,
    cols: usize,
) {
    use std::arch::x86_64::*;
    let len = v.len();
    if len > 64 {
        return apply_reflector_portable(v, sigma, z, n, s, cols);
    }
    assert!(z.len() >= (cols.max(1) - 1) * n + s + len, "tile bounds");
    let chunks = len.div_ceil(8);
    let mask = |q: usize| -> __mmask8 {
        let rest = len - 8 * q;
        if rest >= 8 {
            0xff
        } else {
            ((1u16 << rest) - 1) as __mmask8
        }
    };
    let mut vr = [_mm512_setzero_pd(); 8];
    for (q, r) in vr.iter_mut().enumerate().take(chunks) {
        *r = _mm512_maskz_loadu_pd(mask(q), v.as_ptr().add(8 * q));
    }
    let base = z.as_mut_ptr();
    let mut c = 0;
    while c + 2 <= cols {
        let p0 = base.add(c * n + s);
        let p1 = base.add((c + 1) * n + s);
        let (mut a0, mut a1, mut b0, mut b1) = (
            _mm512_setzero_pd(),
            _mm512_setzero_pd(),
            _mm512_setzero_pd(),
            _mm512_setzero_pd(),
        );
        let mut q = 0;
        while q + 2 <= chunks {
            let (m0, m1) = (mask(q), mask(q + 1));
            a0 = _mm512_fmadd_pd(vr[q], _mm512_maskz_loadu_pd(m0, p0.add(8 * q)), a0);
            b0 = _mm512_fmadd_pd(vr[q], _mm512_maskz_loadu_pd(m0, p1.add(8 * q)), b0);
            a1 = _mm512_fmadd_pd(vr[q + 1], _mm512_maskz_loadu_pd(m1, p0.add(8 * q + 8)), a1);
            b1 = _mm512_fmadd_pd(vr[q + 1], _mm512_maskz_loadu_pd(m1, p1.add(8 * q + 8)), b1);
            q += 2;
        }
        if q < chunks {
            let m0 = mask(q);
            a0 = _mm512_fmadd_pd(vr[q], _mm512_maskz_loadu_pd(m0, p0.add(8 * q)), a0);
            b0 = _mm512_fmadd_pd(vr[q], _mm512_maskz_loadu_pd(m0, p1.add(8 * q)), b0);
        }
        let d0 = _mm512_set1_pd(-sigma * _mm512_reduce_add_pd(_mm512_add_pd(a0, a1)));
        let d1 = _mm512_set1_pd(-sigma * _mm512_reduce_add_pd(_mm512_add_pd(b0, b1)));
        for (q, &vq) in vr.iter().enumerate().take(chunks) {
            let m = mask(q);
            let z0 = _mm512_maskz_loadu_pd(m, p0.add(8 * q));
            let z1 = _mm512_maskz_loadu_pd(m, p1.add(8 * q));
            _mm512_mask_storeu_pd(p0.add(8 * q), m, _mm512_fmadd_pd(d0, vq, z0));
            _mm512_mask_storeu_pd(p1.add(8 * q), m, _mm512_fmadd_pd(d1, vq, z1));
        }
        c += 2;
    }
    if c < cols {
        let p0 = base.add(c * n + s);
        let mut a0 = _mm512_setzero_pd();
        for (q, &vq) in vr.iter().enumerate().take(chunks) {
            a0 = _mm512_fmadd_pd(vq, _mm512_maskz_loadu_pd(mask(q), p0.add(8 * q)), a0);
        }
        let d0 = _mm512_set1_pd(-sigma * _mm512_reduce_add_pd(a0));
        for (q, &vq) in vr.iter().enumerate().take(chunks) {
            let m = mask(q);
            let z0 = _mm512_maskz_loadu_pd(m, p0.add(8 * q));
            _mm512_mask_storeu_pd(p0.add(8 * q), m, _mm512_fmadd_pd(d0, vq, z0));
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn apply_reflector_avx2(
    v: &[f64],
    sigma: f64,
    z: &mut [f64],
    n: usize,
    s: usize,
    cols: usize,
) {
    apply_reflector_portable(v, sigma, z, n, s, cols)
}

/// Two columns at a time, eight-lane accumulators (vectorised for the enabled features).
#[inline(always)]
fn apply_reflector_portable(v: &[f64], sigma: f64, z: &mut [f64], n: usize, s: usize, cols: usize) {
    let len = v.len();
    let mut c = 0;
    while c + 2 <= cols {
        let (first, second) = z[c * n..(c + 2) * n].split_at_mut(n);
        let (z0, z1) = (&mut first[s..s + len], &mut second[s..s + len]);
        let mut acc0 = [0.0f64; 8];
        let mut acc1 = [0.0f64; 8];
        let body = len / 8 * 8;
        for ((vc, a), b) in v[..body]
            .chunks_exact(8)
            .zip(z0[..body].chunks_exact(8))
            .zip(z1[..body].chunks_exact(8))
        {
            for l in 0..8 {
                acc0[l] += vc[l] * a[l];
                acc1[l] += vc[l] * b[l];
            }
        }
        let mut d0: f64 = acc0.iter().sum();
        let mut d1: f64 = acc1.iter().sum();
        for r in body..len {
            d0 += v[r] * z0[r];
            d1 += v[r] * z1[r];
        }
        let (d0, d1) = (d0 * sigma, d1 * sigma);
        for ((&vr, a), b) in v.iter().zip(z0.iter_mut()).zip(z1.iter_mut()) {
            *a -= d0 * vr;
            *b -= d1 * vr;
        }
        c += 2;
    }
    if c < cols {
        let z0 = &mut z[c * n + s..c * n + s + len];
        let d = dot(v, z0) * sigma;
        axpy(-d, v, z0);
    }
}

#[cfg(test)]
mod tests {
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
            // The grouped, tiled (aligned and unaligned, parallel and sequential) application.
            let cols = 270;
            let z0: Vec<f64> = (0..n * cols)
                .map(|k| ((k * 13) % 17) as f64 - 8.0)
                .collect();
            let mut reference = z0.clone();
            naive_q2(&a, n, b, &scales, &mut reference, cols);
            for (ld, par) in [
                (n, Par::Seq),
                (n.div_ceil(8) * 8, Par::rayon(2)),
                (n + 3, Par::rayon(2)),
            ] {
                let mut buffer = vec![0.0; ld * cols + 8];
                let lead = buffer.as_ptr().align_offset(64).min(7);
                let z = &mut buffer[lead..lead + ld * cols];
                for c in 0..cols {
                    z[c * ld..c * ld + n].copy_from_slice(&z0[c * n..(c + 1) * n]);
                }
                apply_bulge_reflectors(&a, n, b, &scales, z, ld, par);
                for c in 0..cols {
                    for r in 0..n {
                        let (x, y) = (z[c * ld + r], reference[c * n + r]);
                        assert!(
                            (x - y).abs() < 1e-11 * (1.0 + y.abs()),
                            "n {n} b {b} ld {ld}: {x} vs {y}"
                        );
                    }
                    for r in n..ld {
                        assert_eq!(z[c * ld + r], 0.0, "padding row");
                    }
                }
            }
        }
    }
}
