//! The broadcast-FMA kernels that apply one compact-WY block to a tile of rows (AVX-512,
//! AVX2, portable).

use super::*;

/// `Z ← (I − V T Vᵀ) Z` for the `block.rows × cols` tile of `Z` at `z` (row stride `ld`).
///
/// # Safety
/// `z` must be valid for reads and writes of `cols` entries at each of `block.rows` rows
/// `z + i·ld`, not accessed concurrently.
pub(super) unsafe fn apply_block(
    block: &WyBlock,
    z: *mut f64,
    ld: usize,
    cols: usize,
    kernel: Kernel,
) {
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
pub(super) unsafe fn block_avx512<const R: usize>(block: &WyBlock, z: *mut f64, ld: usize) {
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
pub(super) unsafe fn block_avx2(block: &WyBlock, z: *mut f64, ld: usize, cols: usize) {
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
pub(super) unsafe fn block_portable(block: &WyBlock, z: *mut f64, ld: usize, cols: usize) {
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
