//! Back-transformation: the stage-2 reflectors applied to a row-major eigenvector matrix.

use super::*;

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
pub(super) fn apply_bulge_reflectors_with(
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
        if crate::monitor::cancelled() {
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
