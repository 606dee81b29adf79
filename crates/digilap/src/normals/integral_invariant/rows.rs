//! The exact path's machinery: ball shapes on doubled coordinates, their rows, and the
//! volume's x-rows as runs of inside voxels.

use super::*;

/// Which voxels a ball holds, tested on doubled coordinates `e = 2v − C` (`C` the doubled
/// centre).
#[derive(Clone, Copy, Debug)]
pub(super) enum BallShape {
    /// `|e|² ≤ 4R²`, `R` in voxels (isotropic grids): integer norms.
    Isotropic { four_r2: f64, reach: i64 },
    /// `Σ_a (s_a·e_a)² ≤ 4r²`, `r` in length units (per-axis spacing `s`).
    Anisotropic {
        spacing: [f64; 3],
        four_r2: f64,
        reach: [i64; 3],
    },
}

impl BallShape {
    /// Half-extent of the ball's bounding box per axis, in voxels (one voxel of slack).
    pub(super) fn reach(&self) -> [i64; 3] {
        match *self {
            BallShape::Isotropic { reach, .. } => [reach; 3],
            BallShape::Anisotropic { reach, .. } => reach,
        }
    }

    #[inline]
    pub(super) fn contains(&self, e: [i64; 3]) -> bool {
        match *self {
            BallShape::Isotropic { four_r2, .. } => {
                ((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) as f64) <= four_r2
            }
            BallShape::Anisotropic {
                spacing: s,
                four_r2,
                ..
            } => {
                let q = |a: usize| (s[a] * e[a] as f64) * (s[a] * e[a] as f64);
                q(0) + q(1) + q(2) <= four_r2
            }
        }
    }

    /// The largest `t ≥ 0` with `contains([t, ey, ez])` (`None` when not even `t = 0`): the row's
    /// doubled half-width. `contains` is monotone in `|e_x|`, so the row is `|e_x| ≤ t` exactly.
    pub(super) fn half_width(&self, ey: i64, ez: i64) -> Option<i64> {
        match *self {
            BallShape::Isotropic { four_r2, .. } => {
                let rest = four_r2 - (ey * ey + ez * ez) as f64;
                if rest < 0.0 {
                    return None;
                }
                // Largest t with t² ≤ rest, exactly.
                let mut t = rest.sqrt() as i64;
                while ((t + 1) * (t + 1)) as f64 <= rest {
                    t += 1;
                }
                while t > 0 && (t * t) as f64 > rest {
                    t -= 1;
                }
                Some(t)
            }
            BallShape::Anisotropic {
                spacing: s,
                four_r2,
                ..
            } => {
                if !self.contains([0, ey, ez]) {
                    return None;
                }
                let rest = four_r2 - (s[1] * ey as f64).powi(2) - (s[2] * ez as f64).powi(2);
                let mut t = (rest.max(0.0).sqrt() / s[0]) as i64;
                while self.contains([t + 1, ey, ez]) {
                    t += 1;
                }
                while t > 0 && !self.contains([t, ey, ez]) {
                    t -= 1;
                }
                Some(t)
            }
        }
    }
}

/// The rows along x of a ball for one parity of its doubled centre, grouped by plane: offsets
/// `(dy, x_lo, x_hi)` from `floor(centre)`, voxel `x` in `[x_lo, x_hi]`.
#[derive(Clone, Debug)]
pub(super) struct BallRows {
    /// `(dz, first row, end row)` per plane.
    pub(super) planes: Vec<(i32, usize, usize)>,
    pub(super) rows: Vec<[i32; 3]>,
}

impl BallRows {
    /// Rows of the voxels `v` with `shape.contains(2v − C)`, `C = 2·floor(C/2) + parity`.
    pub(super) fn new(shape: &BallShape, parity: [i64; 3]) -> BallRows {
        let reach = shape.reach();
        let mut rows = Vec::new();
        let mut planes = Vec::new();
        for dz in -reach[2]..=reach[2] {
            let ez = 2 * dz - parity[2];
            let first = rows.len();
            for dy in -reach[1]..=reach[1] {
                let ey = 2 * dy - parity[1];
                let Some(t) = shape.half_width(ey, ez) else {
                    continue;
                };
                // 2x − px ∈ [−t, t].
                let lo = (parity[0] - t + 1).div_euclid(2);
                let hi = (parity[0] + t).div_euclid(2);
                if lo <= hi {
                    rows.push([dy as i32, lo as i32, hi as i32]);
                }
            }
            if rows.len() > first {
                planes.push((dz as i32, first, rows.len()));
            }
        }
        BallRows { planes, rows }
    }

    #[cfg(test)]
    pub(super) fn voxel_count(&self) -> i64 {
        self.rows.iter().map(|t| i64::from(t[2] - t[1] + 1)).sum()
    }
}

/// `Σ_{x=a}^{b} x` and `Σ_{x=a}^{b} x²` for integers `a ≤ b + 1` (polynomial identities, exact).
#[inline]
pub(super) fn power_sums(a: i64, b: i64) -> (i64, i64) {
    let h1 = |n: i64| n * (n + 1) / 2;
    let h2 = |n: i64| n * (n + 1) * (2 * n + 1) / 6;
    (h1(b) - h1(a - 1), h2(b) - h2(a - 1))
}

/// The inside voxels of each x-row of the volume as runs `[start, end)` (local x). Smooth shapes
/// have one or two runs per row, so this takes a few bytes per row and stays in cache.
pub(super) struct RowRuns {
    pub(super) dims: [usize; 3],
    pub(super) row_start: Vec<u32>,
    pub(super) runs: Vec<[u32; 2]>,
}

impl RowRuns {
    pub(super) fn new(voxels: &Voxels) -> Result<RowRuns> {
        match voxels {
            Voxels::Dense(v) => RowRuns::dense(v),
            Voxels::Sparse(v) => RowRuns::sparse(v),
        }
    }

    /// The runs of a sparse volume: per row, its occupied bricks' bits, runs joined across
    /// bricks. Empty brick rows are skipped as a whole.
    pub(super) fn sparse(volume: &SparseVolume) -> Result<RowRuns> {
        let [nx, ny, nz] = volume.dims();
        let bricks = volume.brick_dims();
        let layers: Vec<(Vec<u32>, Vec<[u32; 2]>)> = (0..nz)
            .into_par_iter()
            .map(|z| {
                let mut counts = vec![0u32; ny];
                let mut runs = Vec::new();
                for by in 0..bricks[1] {
                    if volume.brick_row_is_empty(by, z / BRICK) {
                        continue;
                    }
                    for y in by * BRICK..((by + 1) * BRICK).min(ny) {
                        let before = runs.len();
                        // The run being extended: its start, while its last voxel is inside.
                        let mut open: Option<u32> = None;
                        for bx in 0..bricks[0] {
                            let bits = volume.row_bits(bx, y as i64, z as i64);
                            let x0 = (bx * BRICK) as u32;
                            if bits == 0 {
                                if let Some(start) = open.take() {
                                    runs.push([start, x0]);
                                }
                                continue;
                            }
                            let mut i = 0u32;
                            while i < BRICK as u32 {
                                let rest = u32::from(bits) >> i;
                                if rest & 1 == 0 {
                                    if let Some(start) = open.take() {
                                        runs.push([start, x0 + i]);
                                    }
                                    if rest == 0 {
                                        break;
                                    }
                                    i += rest.trailing_zeros();
                                } else {
                                    open.get_or_insert(x0 + i);
                                    i += (!rest).trailing_zeros();
                                }
                            }
                        }
                        if let Some(start) = open {
                            runs.push([start, nx as u32]);
                        }
                        counts[y] = (runs.len() - before) as u32;
                    }
                }
                (counts, runs)
            })
            .collect();
        RowRuns::assemble([nx, ny, nz], layers)
    }

    pub(super) fn dense(volume: &Volume) -> Result<RowRuns> {
        let [nx, ny, nz] = volume.dims();
        let voxels = volume.data();
        let layers: Vec<(Vec<u32>, Vec<[u32; 2]>)> = (0..nz)
            .into_par_iter()
            .map(|z| {
                let mut counts = Vec::with_capacity(ny);
                let mut runs = Vec::new();
                for y in 0..ny {
                    let row = &voxels[nx * (y + ny * z)..nx * (y + ny * z) + nx];
                    let before = runs.len();
                    let mut x = 0;
                    while x < nx {
                        if row[x] == 0 {
                            x += 1;
                            continue;
                        }
                        let start = x;
                        while x < nx && row[x] != 0 {
                            x += 1;
                        }
                        runs.push([start as u32, x as u32]);
                    }
                    counts.push((runs.len() - before) as u32);
                }
                (counts, runs)
            })
            .collect();
        RowRuns::assemble([nx, ny, nz], layers)
    }

    /// The index of the runs of every z layer (row counts and runs, in y order).
    pub(super) fn assemble(
        [nx, ny, nz]: [usize; 3],
        layers: Vec<(Vec<u32>, Vec<[u32; 2]>)>,
    ) -> Result<RowRuns> {
        let total: usize = layers.iter().map(|l| l.1.len()).sum();
        if total >= u32::MAX as usize {
            return Err(Error::TooLarge(format!("{total} voxel runs")));
        }
        let mut row_start = try_with_capacity(ny * nz + 1, "the II row index")?;
        let mut runs = try_with_capacity(total, "the II voxel runs")?;
        row_start.push(0u32);
        for (counts, r) in layers {
            for c in counts {
                let last = *row_start.last().unwrap_or(&0);
                row_start.push(last + c);
            }
            runs.extend_from_slice(&r);
        }
        Ok(RowRuns {
            dims: [nx, ny, nz],
            row_start,
            runs,
        })
    }

    /// Moments of the inside voxels of a ball with rows `rows` around local origin `o`.
    pub(super) fn ball(&self, ball: &BallRows, o: [i64; 3]) -> Moments {
        let [_, ny, nz] = self.dims.map(|d| d as i64);
        let (mut sx, mut sxx, mut sy, mut syy, mut sz, mut szz) = (0i64, 0, 0, 0, 0, 0);
        let (mut sxy, mut sxz, mut syz, mut n) = (0i64, 0, 0, 0);
        for &(dz, first, end) in &ball.planes {
            let z = o[2] + i64::from(dz);
            if z < 0 || z >= nz {
                continue;
            }
            // Per-plane partial sums; the dz factors are applied once per plane.
            let (mut pc, mut p1, mut p2, mut py, mut pyy, mut pxy) = (0i64, 0, 0, 0, 0, 0);
            for &[dy, lo, hi] in &ball.rows[first..end] {
                let y = o[1] + i64::from(dy);
                if y < 0 || y >= ny {
                    continue;
                }
                let r = (y + ny * z) as usize;
                let runs = &self.runs[self.row_start[r] as usize..self.row_start[r + 1] as usize];
                let (a, b) = (o[0] + i64::from(lo), o[0] + i64::from(hi));
                let (mut c, mut s1, mut s2) = (0i64, 0i64, 0i64);
                for run in runs {
                    let s = a.max(i64::from(run[0]));
                    let e = b.min(i64::from(run[1]) - 1);
                    if s <= e {
                        // Offsets from the origin keep the sums small.
                        let (q1, q2) = power_sums(s - o[0], e - o[0]);
                        c += e - s + 1;
                        s1 += q1;
                        s2 += q2;
                    }
                }
                if c != 0 {
                    let dy = i64::from(dy);
                    pc += c;
                    p1 += s1;
                    p2 += s2;
                    py += dy * c;
                    pyy += dy * dy * c;
                    pxy += dy * s1;
                }
            }
            let dz = i64::from(dz);
            n += pc;
            sx += p1;
            sxx += p2;
            sy += py;
            syy += pyy;
            sxy += pxy;
            sz += dz * pc;
            szz += dz * dz * pc;
            sxz += dz * p1;
            syz += dz * py;
        }
        Moments {
            count: n,
            first: [sx, sy, sz],
            second: [[sxx, sxy, sxz], [sxy, syy, syz], [sxz, syz, szz]],
        }
    }
}
