//! Applying a planned transform to one vector or a block of vectors, level by level.

use super::*;

impl LatticeTransform {
    /// `s_i = Σ_j K_ij q_j` for `count` vectors at once, point-major: `q[p·count + j]` is
    /// vector `j` at point `p`, and so is the result. A vector's sums add the same terms in the
    /// same order whatever the block it comes in (the result is the same bits as a transform
    /// of it alone); the plan's walk, index loads and table lookups are shared by the vectors,
    /// and the multiply-adds run across them (SIMD), so a vector costs a fraction of a
    /// transform of one. Parallel over z levels; `O(n·count)` memory besides the plan.
    pub(crate) fn transform_block(&self, q: &[f64], count: usize) -> Vec<f64> {
        debug_assert_eq!(q.len(), self.n * count);
        let b = count;
        let nz = self.z_levels.len();
        // The vectors in column order, so that the first pass reads them in sequence.
        let mut by_column = vec![0.0; self.n * b];
        by_column
            .par_chunks_mut(b.max(1) * 1024)
            .enumerate()
            .for_each(|(chunk, out)| {
                let first = chunk * 1024;
                for (k, o) in out.chunks_exact_mut(b.max(1)).enumerate() {
                    let p = self.column_points[first + k].0 as usize;
                    o.copy_from_slice(&q[p * b..][..b]);
                }
            });
        let ordered: Vec<f64> = (0..nz)
            .into_par_iter()
            .flat_map_iter(|zi| self.level_block_dispatched(zi, &by_column, b))
            .collect();
        let mut sums = vec![0.0; self.n * b];
        for (&p, v) in self.row_order.iter().zip(ordered.chunks_exact(b.max(1))) {
            sums[p as usize * b..][..b].copy_from_slice(v);
        }
        sums
    }

    /// [`level_block`](Self::level_block) compiled for AVX2 when the processor has it (the
    /// multiply-adds then run four lanes wide instead of two). The arithmetic is the same
    /// sequence of separate multiplications and additions either way (Rust never contracts
    /// them into fused multiply-adds), so the sums are the same bits on every x86-64 machine.
    pub(super) fn level_block_dispatched(&self, zi: usize, q: &[f64], b: usize) -> Vec<f64> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            return unsafe { self.level_block_avx2(zi, q, b) };
        }
        self.level_block(zi, q, b)
    }

    /// [`level_block`](Self::level_block) with AVX2 enabled.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn level_block_avx2(&self, zi: usize, q: &[f64], b: usize) -> Vec<f64> {
        self.level_block(zi, q, b)
    }

    /// The three passes of level `zi` for a block of `b` vectors given point-major in column
    /// order (`q[k·b + j]`: vector `j` at the point `column_points[k]`): the sums of the level's
    /// points in row order (`points × b`).
    ///
    /// The second pass is the bulk of the work (on bunny-128 at t = 3 voxel², 57 of the 69
    /// million multiply-adds per vector). Its sums are laid out row by row, as the last pass
    /// reads them, but computed x level by x level: the entries of one x level slide their
    /// window along y over that level's first pass sums, which then stay in cache (row by row,
    /// consecutive entries jump between x levels and sweep the whole level's first pass, about
    /// 4 MB for a block of 12 there). Each entry still adds the same terms in the same order.
    #[inline(always)]
    pub(super) fn level_block(&self, zi: usize, q: &[f64], b: usize) -> Vec<f64> {
        let [tx, _, tz] = &self.tables;
        let (row_lo, row_hi) = (
            self.level_rows[zi] as usize,
            self.level_rows[zi + 1] as usize,
        );
        let points = (self.row_points[row_hi] - self.row_points[row_lo]) as usize;
        if crate::context::cancelled() {
            // The remaining levels are skipped (the caller then returns the error).
            return vec![0.0; points * b];
        }
        // Pass 1 (z): the level's active columns.
        let z = i64::from(self.z_levels[zi]);
        let first_active = self.active_start[zi] as usize;
        let level = &self.active_column[first_active..self.active_start[zi + 1] as usize];
        let mut g1 = vec![0.0; level.len() * b];
        for (acc, &c) in g1.chunks_exact_mut(b.max(1)).zip(level) {
            let (lo, hi) = (
                self.column_start[c as usize] as usize,
                self.column_start[c as usize + 1] as usize,
            );
            let column = &self.column_points[lo..hi];
            multiply_add_block(acc, q, || {
                column.iter().enumerate().filter_map(move |(i, &(_, zp))| {
                    let d = (i64::from(zp) - z).abs();
                    (d <= self.reach[2]).then(|| (tz[d as usize], lo + i))
                })
            });
        }
        // Pass 2 (y): x level by x level for a block; in output order for one vector, whose
        // first pass sums stay in cache anyway (bucketing would only add work).
        let nx = self.x_levels.len();
        let blocks = &self.block_start[zi * (nx + 1)..(zi + 1) * (nx + 1)];
        let mut factors: Vec<f64> = Vec::with_capacity(2 * self.reach[1] as usize + 1);
        let mut g2;
        if b == 1 {
            let mut windows: Vec<(usize, usize)> = blocks[..nx]
                .iter()
                .map(|&s| (s as usize, s as usize))
                .collect();
            g2 = Vec::new();
            for r in row_lo..row_hi {
                for &(a, e, _) in self.spans(r) {
                    for xi in a as usize..e as usize {
                        windows[xi] = self.slide(windows[xi], blocks[xi + 1] as usize, r);
                        g2.push(0.0);
                        let position = g2.len() - 1;
                        self.second_pass_sum(
                            &mut g2[position..],
                            &g1,
                            first_active,
                            windows[xi],
                            r,
                            &mut factors,
                        );
                    }
                }
            }
        } else {
            let (starts, entries) = self.level_entries(zi);
            g2 = vec![0.0; entries.len() * b];
            for xi in 0..nx {
                let mut window = (blocks[xi] as usize, blocks[xi] as usize);
                for &(position, r) in &entries[starts[xi]..starts[xi + 1]] {
                    window = self.slide(window, blocks[xi + 1] as usize, r as usize);
                    self.second_pass_sum(
                        &mut g2[position as usize * b..][..b],
                        &g1,
                        first_active,
                        window,
                        r as usize,
                        &mut factors,
                    );
                }
            }
        }
        // Pass 3 (x) for each row's points, from the row's second pass sums.
        let mut out = vec![-0.0; points * b];
        let mut row_base = 0usize;
        let mut slot = 0usize;
        for r in row_lo..row_hi {
            let row = &g2[row_base * b..];
            for k in self.row_points[r] as usize..self.row_points[r + 1] as usize {
                let x = self.ordered_x[k];
                let (a, e) = self.ordered_x_range[k];
                let offset = self.ordered_offset[k] as usize;
                // −0.0 as `Iterator::sum` starts (the same bits, signed zeros too).
                multiply_add_terms(
                    &mut out[slot * b..][..b],
                    &row[offset * b..(offset + (e - a) as usize) * b],
                    self.x_levels[a as usize..e as usize]
                        .iter()
                        .map(|&cx| tx[(cx - x).unsigned_abs() as usize]),
                    &mut factors,
                );
                slot += 1;
            }
            row_base += self
                .spans(r)
                .iter()
                .map(|&(a, e, _)| (e - a) as usize)
                .sum::<usize>();
        }
        out
    }
}
