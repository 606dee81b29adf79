//! Compact-WY blocks of the stage-2 reflectors and the kernels' shared pieces (Gram matrices,
//! kernel choice, rows shared across threads).

use super::*;

/// Reflectors per compact-WY block of [`apply_bulge_reflectors`]: `BLOCK` consecutive sweeps'
/// reflectors at one position `k` (rows shifted by one each) form `I − V T Vᵀ` with `V` of
/// `b + BLOCK − 1` rows, so the block costs `(b + BLOCK − 1)/b` (≈ 1.11 for `b = 64`) times the
/// flops of its reflectors one by one, but each row of `Z` is read twice and written once per
/// `BLOCK` reflectors, with all the arithmetic in broadcast FMAs (no horizontal reductions).
pub(super) const BLOCK: usize = 8;

/// Columns of `Z` per tile of [`apply_bulge_reflectors`] (three AVX-512 registers per row of a
/// block, `BLOCK × 3` accumulators).
pub(super) const TILE_COLUMNS: usize = 24;

/// Columns of `Z` per parallel task of [`apply_bulge_reflectors`]: a window's rows of them
/// (about `(2·WINDOW + 2)·b` rows, 1.2 MB) stay in the core's L2 cache while the task moves
/// down `Z`. Wider chunks re-read the reflectors (`b` of them per row of `Z` and group, from
/// `b` different columns of `a`) fewer times; narrower ones allow wider windows, which stream
/// `Z` fewer times. On the bunny (n = 13 236, 2 cores): 288 × 3 took 68 s, 384 × 2 72 s
/// (192 × 4: 86 s, before the prefetch of reflectors).
pub(super) const CHUNK_COLUMNS: usize = 288;

/// Groups of sweeps whose tiles move down `Z` together in [`apply_bulge_reflectors`].
pub(super) const WINDOW: usize = 3;

/// One compact-WY block: `P = H_a H_{a+1} ⋯ H_{a+BLOCK−1} = I − V T Vᵀ` on rows
/// `row0 … row0 + rows − 1`.
pub(super) struct WyBlock {
    pub(super) row0: usize,
    pub(super) rows: usize,
    /// `V` row-major, `rows × BLOCK` (`V[i][r]` at `i·BLOCK + r`), zero outside each
    /// reflector's support and for identity reflectors.
    pub(super) v: Vec<f64>,
    /// The upper triangular `T`, row-major `BLOCK × BLOCK`.
    pub(super) t: [f64; BLOCK * BLOCK],
}

impl WyBlock {
    pub(super) fn new(b: usize) -> Self {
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
    pub(super) fn pack(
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
pub(super) fn prefetch(x: &[f64]) {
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
pub(super) fn gram(v: &[f64], kernel: Kernel) -> [[f64; BLOCK]; BLOCK] {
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
pub(super) unsafe fn gram_avx512(v: &[f64]) -> [[f64; BLOCK]; BLOCK] {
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
pub(super) enum Kernel {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Kernel {
    pub(super) fn detect() -> Self {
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
pub(super) struct SharedRows(pub(super) *mut f64);
// SAFETY: the users above give every entry to one task only, so no element is accessed by
// two threads.
unsafe impl Send for SharedRows {}
unsafe impl Sync for SharedRows {}

impl SharedRows {
    // A method, so that closures capture the whole (Sync) wrapper, not its raw field.
    pub(super) fn ptr(&self) -> *mut f64 {
        self.0
    }
}
