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

use crate::context::try_zeroed_f64;
use crate::error::{Error, Result};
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
        crate::context::check()?;
        // The trailing matrix shrinks: panel c0 leaves (1 − c0/n)³ of the work.
        crate::context::report(1.0 - (1.0 - c0 as f64 / n as f64).powi(3));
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
        if i % 64 == 0 {
            crate::context::check()?;
            crate::context::report(i as f64 / n as f64);
        }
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

/// Reflectors per compact-WY block of [`apply_bulge_reflectors`]: `BLOCK` consecutive sweeps'
/// reflectors at one position `k` (rows shifted by one each) form `I − V T Vᵀ` with `V` of
/// `b + BLOCK − 1` rows, so the block costs `(b + BLOCK − 1)/b` (≈ 1.11 for `b = 64`) times the
/// flops of its reflectors one by one, but each row of `Z` is read twice and written once per
/// `BLOCK` reflectors, with all the arithmetic in broadcast FMAs (no horizontal reductions).
const BLOCK: usize = 8;

/// Columns of `Z` per tile of [`apply_bulge_reflectors`] (three AVX-512 registers per row of a
/// block, `BLOCK × 3` accumulators).
const TILE_COLUMNS: usize = 24;

/// Columns of `Z` per parallel task of [`apply_bulge_reflectors`]: a window's rows of them
/// (about `(2·WINDOW + 2)·b` rows, 1.2 MB) stay in the core's L2 cache while the task moves
/// down `Z`. Wider chunks re-read the reflectors (`b` of them per row of `Z` and group, from
/// `b` different columns of `a`) fewer times; narrower ones allow wider windows, which stream
/// `Z` fewer times. On the bunny (n = 13 236, 2 cores): 288 × 3 took 68 s, 384 × 2 72 s
/// (192 × 4: 86 s, before the prefetch of reflectors).
const CHUNK_COLUMNS: usize = 288;

/// Groups of sweeps whose tiles move down `Z` together in [`apply_bulge_reflectors`].
const WINDOW: usize = 3;

/// One compact-WY block: `P = H_a H_{a+1} ⋯ H_{a+BLOCK−1} = I − V T Vᵀ` on rows
/// `row0 … row0 + rows − 1`.
struct WyBlock {
    row0: usize,
    rows: usize,
    /// `V` row-major, `rows × BLOCK` (`V[i][r]` at `i·BLOCK + r`), zero outside each
    /// reflector's support and for identity reflectors.
    v: Vec<f64>,
    /// The upper triangular `T`, row-major `BLOCK × BLOCK`.
    t: [f64; BLOCK * BLOCK],
}

impl WyBlock {
    fn new(b: usize) -> Self {
        WyBlock {
            row0: 0,
            rows: 0,
            v: vec![0.0; (b + BLOCK) * BLOCK],
            t: [0.0; BLOCK * BLOCK],
        }
    }

    /// Packs the reflectors `(i, k)` of sweeps `first … first + count − 1` (`count ≤ BLOCK`;
    /// missing ones are identities) and computes `T` as LAPACK's `dlarft` (forward, columnwise):
    /// `T_qq = σ_q`, `T[0..q, q] = −σ_q T[0..q, 0..q] (Vᵀ v_q)[0..q]`. Returns false when the
    /// block acts on no row.
    #[allow(clippy::too_many_arguments)]
    fn pack(
        &mut self,
        a: &[f64],
        n: usize,
        b: usize,
        scales: &[f64],
        k: usize,
        first: usize,
        count: usize,
        kernel: Kernel,
    ) -> bool {
        let slots = slots_per_sweep(n, b);
        let row0 = first + 1 + k * b;
        if row0 >= n {
            return false;
        }
        let rows = (count - 1 + b).min(n - row0);
        self.row0 = row0;
        self.rows = rows;
        let v = &mut self.v[..rows * BLOCK];
        v.fill(0.0);
        let mut sigma = [0.0; BLOCK];
        for r in 0..count {
            let i = first + r;
            let s = row0 + r;
            if s >= n || scales[i * slots + k] == 0.0 {
                continue;
            }
            sigma[r] = scales[i * slots + k];
            let len = b.min(n - s);
            let at = sweep_offset(n, i) + k * b;
            for (q, &x) in a[at..at + len].iter().enumerate() {
                v[(r + q) * BLOCK + r] = x;
            }
        }
        // Gram matrix VᵀV of the block's reflectors, then T column by column.
        let gram = gram(v, kernel);
        let t = &mut self.t;
        t.fill(0.0);
        for q in 0..BLOCK {
            t[q * BLOCK + q] = sigma[q];
            for p in 0..q {
                let s: f64 = (p..q).map(|m| t[p * BLOCK + m] * gram[m][q]).sum();
                t[p * BLOCK + q] = -sigma[q] * s;
            }
        }
        true
    }
}

/// Asks for the cache lines of `x` (a hint; no effect off x86-64).
#[inline(always)]
fn prefetch(x: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    for line in x.chunks(8) {
        // SAFETY: prefetching is a hint with no memory access semantics; the address is valid.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T1 }>(
                line.as_ptr() as *const i8
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// `VᵀV` for `V` row-major with [`BLOCK`] columns (the upper triangle is what `T` needs).
fn gram(v: &[f64], kernel: Kernel) -> [[f64; BLOCK]; BLOCK] {
    #[cfg(target_arch = "x86_64")]
    if kernel == Kernel::Avx512 {
        // SAFETY: the CPU has AVX-512F (`Kernel::detect`).
        return unsafe { gram_avx512(v) };
    }
    let _ = kernel;
    let mut g = [[0.0; BLOCK]; BLOCK];
    for row in v.chunks_exact(BLOCK) {
        for p in 0..BLOCK {
            for q in p + 1..BLOCK {
                g[p][q] += row[p] * row[q];
            }
        }
    }
    g
}

/// [`gram`] with one AVX-512 register per row of `VᵀV`.
///
/// # Safety
/// AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn gram_avx512(v: &[f64]) -> [[f64; BLOCK]; BLOCK] {
    use std::arch::x86_64::*;
    const { assert!(BLOCK == 8) };
    let mut acc = [_mm512_setzero_pd(); BLOCK];
    for row in v.chunks_exact(BLOCK) {
        // SAFETY: `row` has BLOCK = 8 entries.
        let x = unsafe { _mm512_loadu_pd(row.as_ptr()) };
        for (p, a) in acc.iter_mut().enumerate() {
            *a = _mm512_fmadd_pd(_mm512_set1_pd(row[p]), x, *a);
        }
    }
    let mut g = [[0.0; BLOCK]; BLOCK];
    for (gp, a) in g.iter_mut().zip(acc) {
        // SAFETY: `gp` has BLOCK = 8 entries.
        unsafe { _mm512_storeu_pd(gp.as_mut_ptr(), a) };
    }
    g
}

/// The instruction set a tile kernel of [`apply_bulge_reflectors`] may use.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kernel {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Kernel {
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Kernel::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Kernel::Avx2;
            }
        }
        Kernel::Portable
    }
}

/// A raw view of a matrix shared by parallel tasks that touch disjoint entries (column ranges
/// in `apply_bulge_reflectors`, tile pairs in `transpose_in_place`).
#[derive(Clone, Copy)]
struct SharedRows(*mut f64);
// SAFETY: the users above give every entry to one task only, so no element is accessed by
// two threads.
unsafe impl Send for SharedRows {}
unsafe impl Sync for SharedRows {}

impl SharedRows {
    // A method, so that closures capture the whole (Sync) wrapper, not its raw field.
    fn ptr(&self) -> *mut f64 {
        self.0
    }
}

/// Transposes the `n × n` matrix stored at stride `ld` in `u` in place (entry `(i, j)` at
/// `i + j·ld` swaps with `j + i·ld`; entries `i ≥ n` of each column are left alone): a
/// column-major eigenvector matrix becomes the row-major one [`apply_bulge_reflectors`]
/// wants, and back. 64 × 64 tiles, parallel over tile rows; `O(n²)`.
pub fn transpose_in_place(u: &mut [f64], n: usize, ld: usize) {
    const TILE: usize = 64;
    assert!(
        ld >= n && u.len() >= (n.max(1) - 1) * ld + n,
        "transpose buffer"
    );
    let shared = SharedRows(u.as_mut_ptr());
    let tiles = n.div_ceil(TILE);
    // The task of tile row I swaps tiles (I, J) and (J, I) for J ≥ I only, so every entry is
    // touched by exactly one task.
    (0..tiles).into_par_iter().for_each(|ti| {
        let (i0, i1) = (ti * TILE, (ti * TILE + TILE).min(n));
        for tj in ti..tiles {
            let (j0, j1) = (tj * TILE, (tj * TILE + TILE).min(n));
            for j in j0..j1 {
                for i in i0..i1.min(if ti == tj { j } else { i1 }) {
                    // SAFETY: i, j < n, so both offsets are inside `u`; one task per entry.
                    unsafe {
                        std::ptr::swap(shared.ptr().add(i + j * ld), shared.ptr().add(j + i * ld))
                    };
                }
            }
        }
    });
}

/// `Z ← Q₂ Z` for the reflectors that [`band_to_tridiagonal`] left in `a` and `scales`.
///
/// `z` is **row-major**: `n` rows at stride `ld`, of which the first `ncols ≤ ld` columns are
/// transformed (an eigenvector matrix `U` stored this way is `Uᵀ` column-major). Row-major so
/// that a reflector's dot products run across columns in vector lanes: the tile kernels are
/// broadcast FMAs on whole rows, like a GEMM micro-kernel, with no horizontal reductions.
/// Reflectors go in compact-WY blocks of 8 consecutive sweeps; parallel over column
/// chunks. `2n²·ncols·(b + 7)/b` flops.
#[allow(clippy::too_many_arguments)]
pub fn apply_bulge_reflectors(
    a: &[f64],
    n: usize,
    b: usize,
    scales: &[f64],
    z: &mut [f64],
    ld: usize,
    ncols: usize,
    par: Par,
) {
    apply_bulge_reflectors_with(a, n, b, scales, z, ld, ncols, par, Kernel::detect())
}

#[allow(clippy::too_many_arguments)]
fn apply_bulge_reflectors_with(
    a: &[f64],
    n: usize,
    b: usize,
    scales: &[f64],
    z: &mut [f64],
    ld: usize,
    ncols: usize,
    par: Par,
    kernel: Kernel,
) {
    assert!(ncols <= ld, "columns {ncols} at stride {ld}");
    assert!(z.len() >= n * ld, "eigenvector buffer");
    assert_eq!(a.len(), n * n, "matrix buffer");
    assert_eq!(scales.len(), n * slots_per_sweep(n, b), "scale buffer");
    if n < 3 || ncols == 0 {
        return;
    }
    let slots = slots_per_sweep(n, b);
    let shared = SharedRows(z.as_mut_ptr());
    let chunk_job = |c0: usize| {
        // Cancelled: the remaining chunks are skipped (the caller then returns the error).
        if crate::context::cancelled() {
            return;
        }
        let width = CHUNK_COLUMNS.min(ncols - c0);
        let blocks_per_group = b.div_ceil(BLOCK);
        let mut blocks: Vec<WyBlock> = (0..blocks_per_group).map(|_| WyBlock::new(b)).collect();
        // Groups of b sweeps, last group first; inside a group G_0 first (top rows), and
        // inside G_k the group's last block of sweeps first.
        //
        // Tile (g, k) covers rows of about [(g+k)·b, (g+k+2)·b): tiles of different groups
        // overlap only when g + k differ by at most one, so for a window of WINDOW groups the
        // order by κ = k + (g_hi − g) (ties in any order) respects every overlap of the
        // group-by-group order, and the window's tiles move down Z together: each row of Z
        // is loaded from memory once per window instead of once per group.
        let sweeps = n - 2;
        let groups = sweeps.div_ceil(b);
        let mut order = Vec::new();
        let mut g_hi = groups;
        while g_hi > 0 {
            let g_lo = g_hi.saturating_sub(WINDOW);
            let width_g = g_hi - g_lo;
            order.clear();
            for kappa in 0..slots + width_g {
                for g in (g_lo..g_hi).rev() {
                    let Some(k) = (kappa + g + 1).checked_sub(g_hi) else {
                        continue;
                    };
                    if k < slots && g * b + 1 + k * b < n {
                        order.push((g, k));
                    }
                }
            }
            for (step, &(g, k)) in order.iter().enumerate() {
                let j0 = g * b;
                let j1 = (j0 + b).min(sweeps);
                let mut used = 0;
                for (m, block) in blocks.iter_mut().enumerate() {
                    let first = j0 + m * BLOCK;
                    if first >= j1 {
                        break;
                    }
                    let count = BLOCK.min(j1 - first);
                    if !block.pack(a, n, b, scales, k, first, count, kernel) {
                        break;
                    }
                    used = m + 1;
                }
                // The next position's reflectors (two per block application, spread over the
                // tiles) are fetched while this one computes: they live in b different
                // columns of `a`, and packing them from memory is otherwise latency-bound.
                let next = order.get(step + 1).map(|&(g, k)| {
                    let j0 = g * b;
                    (j0, (j0 + b).min(sweeps), k)
                });
                let mut fetch = 0;
                for t0 in (0..width).step_by(TILE_COLUMNS) {
                    let tc = TILE_COLUMNS.min(width - t0);
                    for block in blocks[..used].iter().rev() {
                        if let Some((j0, j1, k)) = next {
                            let mut i = j0 + fetch;
                            while i < j1 && i < j0 + fetch + 2 {
                                let s = i + 1 + k * b;
                                if s < n {
                                    prefetch(&a[sweep_offset(n, i) + k * b..][..b.min(n - s)]);
                                }
                                i += 1;
                            }
                            fetch += 2;
                        }
                        // SAFETY: rows row0 … row0 + rows − 1 < n and columns
                        // c0 + t0 … + tc ≤ ncols ≤ ld are inside `z` (n·ld entries), and
                        // this task alone touches its columns.
                        unsafe {
                            let p = shared.ptr().add(block.row0 * ld + c0 + t0);
                            apply_block(block, p, ld, tc, kernel);
                        }
                    }
                }
            }
            g_hi = g_lo;
        }
    };
    let starts = (0..ncols).step_by(CHUNK_COLUMNS);
    match par {
        Par::Seq => starts.for_each(chunk_job),
        Par::Rayon(_) => starts
            .collect::<Vec<_>>()
            .into_par_iter()
            .for_each(chunk_job),
    }
}

/// `Z ← (I − V T Vᵀ) Z` for the `block.rows × cols` tile of `Z` at `z` (row stride `ld`).
///
/// # Safety
/// `z` must be valid for reads and writes of `cols` entries at each of `block.rows` rows
/// `z + i·ld`, not accessed concurrently.
unsafe fn apply_block(block: &WyBlock, z: *mut f64, ld: usize, cols: usize, kernel: Kernel) {
    let mut c = 0;
    #[cfg(target_arch = "x86_64")]
    if kernel == Kernel::Avx512 {
        // SAFETY: the CPU has AVX-512F (`Kernel::detect`); bounds as the caller's.
        unsafe {
            while c + 24 <= cols {
                block_avx512::<3>(block, z.add(c), ld);
                c += 24;
            }
            match cols - c {
                16..=23 => {
                    block_avx512::<2>(block, z.add(c), ld);
                    c += 16;
                }
                8..=15 => {
                    block_avx512::<1>(block, z.add(c), ld);
                    c += 8;
                }
                _ => {}
            }
        }
    }
    if c < cols {
        #[cfg(target_arch = "x86_64")]
        if kernel == Kernel::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (`Kernel::detect`); bounds as the caller's.
            unsafe { block_avx2(block, z.add(c), ld, cols - c) };
            return;
        }
        // SAFETY: bounds as the caller's.
        unsafe { block_portable(block, z.add(c), ld, cols - c) };
    }
}

/// The AVX-512 tile kernel, `8·R` columns: `W = Vᵀ Z` (`BLOCK × R` accumulators), `W ← T W`,
/// `Z −= V W`; every product is a broadcast of `V` or `T` times a row of `Z` or `W`.
///
/// # Safety
/// AVX-512F; `z` as in [`apply_block`] with `cols = 8·R`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn block_avx512<const R: usize>(block: &WyBlock, z: *mut f64, ld: usize) {
    use std::arch::x86_64::*;
    let v = block.v.as_ptr();
    let t = block.t.as_ptr();
    let mut w = [[_mm512_setzero_pd(); R]; BLOCK];
    for i in 0..block.rows {
        let zr = z.add(i * ld);
        let vr = v.add(i * BLOCK);
        let mut x = [_mm512_setzero_pd(); R];
        for (j, x) in x.iter_mut().enumerate() {
            *x = _mm512_loadu_pd(zr.add(8 * j));
        }
        for (r, wr) in w.iter_mut().enumerate() {
            let s = _mm512_set1_pd(*vr.add(r));
            for j in 0..R {
                wr[j] = _mm512_fmadd_pd(s, x[j], wr[j]);
            }
        }
    }
    // W ← T W through memory: `w` stays in registers only if every index into it is a
    // constant after unrolling (the triangular loop is not unrolled, so it works on copies).
    let mut wm = [[_mm512_setzero_pd(); R]; BLOCK];
    for r in 0..BLOCK {
        for j in 0..R {
            wm[r][j] = w[r][j];
        }
    }
    let mut ym = [[_mm512_setzero_pd(); R]; BLOCK];
    for p in 0..BLOCK {
        for j in 0..R {
            let mut acc = _mm512_mul_pd(_mm512_set1_pd(*t.add(p * BLOCK + p)), wm[p][j]);
            for q in p + 1..BLOCK {
                acc = _mm512_fmadd_pd(_mm512_set1_pd(*t.add(p * BLOCK + q)), wm[q][j], acc);
            }
            ym[p][j] = acc;
        }
    }
    for r in 0..BLOCK {
        for j in 0..R {
            w[r][j] = ym[r][j];
        }
    }
    for i in 0..block.rows {
        let zr = z.add(i * ld);
        let vr = v.add(i * BLOCK);
        for j in 0..R {
            // Two partial sums halve the dependency chain.
            let mut lo = _mm512_loadu_pd(zr.add(8 * j));
            let mut hi = _mm512_setzero_pd();
            for r in 0..BLOCK / 2 {
                lo = _mm512_fnmadd_pd(_mm512_set1_pd(*vr.add(r)), w[r][j], lo);
                let h = r + BLOCK / 2;
                hi = _mm512_fnmadd_pd(_mm512_set1_pd(*vr.add(h)), w[h][j], hi);
            }
            _mm512_storeu_pd(zr.add(8 * j), _mm512_add_pd(lo, hi));
        }
    }
}

/// The AVX2 + FMA tile kernel: four columns per pass (`BLOCK` accumulators of one register
/// each, as many as sixteen registers allow), the rest by the portable kernel.
///
/// # Safety
/// AVX2 and FMA; `z` as in [`apply_block`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn block_avx2(block: &WyBlock, z: *mut f64, ld: usize, cols: usize) {
    use std::arch::x86_64::*;
    let v = block.v.as_ptr();
    let t = &block.t;
    let mut c = 0;
    while c + 4 <= cols {
        let zc = z.add(c);
        let mut w = [_mm256_setzero_pd(); BLOCK];
        for i in 0..block.rows {
            let x = _mm256_loadu_pd(zc.add(i * ld));
            let vr = v.add(i * BLOCK);
            for (r, wr) in w.iter_mut().enumerate() {
                *wr = _mm256_fmadd_pd(_mm256_broadcast_sd(&*vr.add(r)), x, *wr);
            }
        }
        // W ← T W through memory (see `block_avx512`).
        let mut wm = [[0.0f64; 4]; BLOCK];
        for (m, &r) in wm.iter_mut().zip(&w) {
            _mm256_storeu_pd(m.as_mut_ptr(), r);
        }
        let mut ym = [[0.0f64; 4]; BLOCK];
        for p in 0..BLOCK {
            for q in p..BLOCK {
                let s = t[p * BLOCK + q];
                for l in 0..4 {
                    ym[p][l] += s * wm[q][l];
                }
            }
        }
        for (r, m) in w.iter_mut().zip(&ym) {
            *r = _mm256_loadu_pd(m.as_ptr());
        }
        for i in 0..block.rows {
            let zr = zc.add(i * ld);
            let vr = v.add(i * BLOCK);
            let mut lo = _mm256_loadu_pd(zr);
            let mut hi = _mm256_setzero_pd();
            for r in 0..BLOCK / 2 {
                lo = _mm256_fnmadd_pd(_mm256_broadcast_sd(&*vr.add(r)), w[r], lo);
                let h = r + BLOCK / 2;
                hi = _mm256_fnmadd_pd(_mm256_broadcast_sd(&*vr.add(h)), w[h], hi);
            }
            _mm256_storeu_pd(zr, _mm256_add_pd(lo, hi));
        }
        c += 4;
    }
    if c < cols {
        // SAFETY: forwarded from the caller.
        unsafe { block_portable(block, z.add(c), ld, cols - c) }
    }
}

/// The tile kernel in plain Rust, any number of columns ([`TILE_COLUMNS`] at a time).
///
/// # Safety
/// `z` as in [`apply_block`].
#[inline(always)]
unsafe fn block_portable(block: &WyBlock, z: *mut f64, ld: usize, cols: usize) {
    let mut c0 = 0;
    while c0 < cols {
        let width = TILE_COLUMNS.min(cols - c0);
        let mut w = [[0.0f64; TILE_COLUMNS]; BLOCK];
        for i in 0..block.rows {
            // SAFETY: row i of the tile is in bounds and not aliased (the caller's contract).
            let zr = unsafe { std::slice::from_raw_parts(z.add(i * ld + c0), width) };
            let vr = &block.v[i * BLOCK..(i + 1) * BLOCK];
            for (wr, &s) in w.iter_mut().zip(vr) {
                for (o, &x) in wr.iter_mut().zip(zr) {
                    *o += s * x;
                }
            }
        }
        let t = &block.t;
        for p in 0..BLOCK {
            let mut row = [0.0f64; TILE_COLUMNS];
            for q in p..BLOCK {
                let s = t[p * BLOCK + q];
                for (o, &x) in row.iter_mut().zip(&w[q]) {
                    *o += s * x;
                }
            }
            w[p] = row;
        }
        for i in 0..block.rows {
            // SAFETY: as above.
            let zr = unsafe { std::slice::from_raw_parts_mut(z.add(i * ld + c0), width) };
            let vr = &block.v[i * BLOCK..(i + 1) * BLOCK];
            for (wr, &s) in w.iter().zip(vr) {
                for (o, &x) in zr.iter_mut().zip(wr) {
                    *o -= s * x;
                }
            }
        }
        c0 += width;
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
}
