//! Exact Gaussian sums `s_i = Σ_j K_ij q_j` on lattice points by three separable passes.
//!
//! Surfel centroids lie on the lattice `(h/2)Z³`, where the kernel factorises exactly:
//! `K_ij = E_x[|Δx|]·E_y[|Δy|]·E_z[|Δz|]` with `E_a[d] = exp(−(step_a·d)²/4t)` (one step per axis:
//! anisotropic grids keep the factorisation, since `|diag(s)·Δp|²` is a sum over axes). The sum
//! is then three
//! one-dimensional convolutions restricted to the occupied part of the lattice:
//!
//! 1. along z, per occupied `(x, y)` column, onto every occupied z level;
//! 2. along y, per x level, onto every occupied `(y, z)` row;
//! 3. along x, onto the points themselves.
//!
//! No approximation is made but the cut of factors below [`FACTOR_CUT`] (each dropped term is
//! below `FACTOR_CUT·q_j`, so the sum moves by at most `FACTOR_CUT·Σ|q|`, far below rounding).
//! The cost is `N·|Z| + Σ_rows Σ_x (columns within reach) + N·|X|` multiply-adds: for a
//! narrow kernel (e.g. t = 3 voxel² on a 64³ or 128³ volume) it is tens of millions where the
//! all-pairs sum is `N²` and a gridded FFT needs a large grid with little locality.

use rayon::prelude::*;

/// Per-axis kernel factors below this are dropped (the dropped mass is counted in the bound).
pub(crate) const FACTOR_CUT: f64 = 1e-24;

/// Largest intermediate array (entries) a transform may allocate.
const MAX_ENTRIES: usize = 1 << 27;

/// The planned separable transform of a fixed lattice point set.
pub(crate) struct LatticeTransform {
    n: usize,
    /// Per pass axis (0: the x pass, 1: y, 2: z, after the axis permutation):
    /// `tables[a][d] = exp(−(step_a·d)²/4t)` for `d ≤ reach[a]`.
    tables: [Vec<f64>; 3],
    reach: [i64; 3],
    z_levels: Vec<i32>,
    x_levels: Vec<i32>,
    /// Columns sorted by `(x, y)`: their y coordinate and point range in `column_points`.
    column_y: Vec<i32>,
    column_start: Vec<u32>,
    /// `(point, z level index)` sorted by column.
    column_points: Vec<(u32, u32)>,
    /// Rows `(y, z level index)` of the points, and each point's row.
    rows: Vec<(i32, u32)>,
    row_of_point: Vec<u32>,
    /// Per distinct row y, per x level: the column range within reach.
    ranges: Vec<Vec<(u32, u32, u32)>>,
    /// Index into `row_y_levels` of each row.
    row_y_index: Vec<u32>,
    /// The x levels within reach of each point: `x_level_range[p]`.
    x_level_range: Vec<(u32, u32)>,
    point_x: Vec<i32>,
    multiply_adds: f64,
}

impl LatticeTransform {
    /// Plans the transform for lattice `coords` (per axis), `tables` the full per-axis kernel
    /// tables, with the cheapest of the six axis orders (every order gives the same sums up to
    /// rounding). `None` when an intermediate array would exceed the memory cap.
    pub(crate) fn plan(coords: &[Vec<i32>; 3], tables: &[Vec<f64>; 3]) -> Option<LatticeTransform> {
        const ORDERS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        ORDERS
            .iter()
            .filter_map(|o| {
                let permuted = [
                    coords[o[0]].clone(),
                    coords[o[1]].clone(),
                    coords[o[2]].clone(),
                ];
                let permuted_tables = [&tables[o[0]], &tables[o[1]], &tables[o[2]]];
                Self::plan_ordered(&permuted, permuted_tables)
            })
            .min_by(|a, b| a.multiply_adds.total_cmp(&b.multiply_adds))
    }

    /// [`plan`](Self::plan) for one axis order: passes along axis 2, then 1, then 0.
    fn plan_ordered(coords: &[Vec<i32>; 3], tables: [&Vec<f64>; 3]) -> Option<LatticeTransform> {
        let n = coords[0].len();
        let reach = tables.map(|t| t.iter().rposition(|&v| v >= FACTOR_CUT).unwrap_or(0) as i64);
        let tables: [Vec<f64>; 3] = [0, 1, 2].map(|a| tables[a][..=reach[a] as usize].to_vec());
        let mut z_levels = coords[2].clone();
        z_levels.sort_unstable();
        z_levels.dedup();
        let mut x_levels = coords[0].clone();
        x_levels.sort_unstable();
        x_levels.dedup();
        let z_index = |z: i32| z_levels.binary_search(&z).unwrap_or(0) as u32;
        // Columns: points sorted by (x, y).
        let mut by_column: Vec<(i32, i32, u32)> = (0..n)
            .map(|p| (coords[0][p], coords[1][p], p as u32))
            .collect();
        by_column.par_sort_unstable();
        let mut column_x = Vec::new();
        let mut column_y = Vec::new();
        let mut column_start = Vec::new();
        let mut column_points = Vec::with_capacity(n);
        for (k, &(x, y, p)) in by_column.iter().enumerate() {
            if k == 0 || (x, y) != (by_column[k - 1].0, by_column[k - 1].1) {
                column_x.push(x);
                column_y.push(y);
                column_start.push(column_points.len() as u32);
            }
            column_points.push((p, z_index(coords[2][p as usize])));
        }
        column_start.push(column_points.len() as u32);
        let columns = column_y.len();
        // Column range of each x level.
        let mut x_columns = Vec::with_capacity(x_levels.len());
        let mut c = 0;
        for &x in &x_levels {
            let a = c;
            while c < columns && column_x[c] == x {
                c += 1;
            }
            x_columns.push((a, c));
        }
        // Rows (y, z) of the points.
        let mut row_keys: Vec<(i32, u32)> = (0..n)
            .map(|p| (coords[1][p], z_index(coords[2][p])))
            .collect();
        row_keys.par_sort_unstable();
        row_keys.dedup();
        let rows = row_keys;
        let row_of_point: Vec<u32> = (0..n)
            .map(|p| {
                let key = (coords[1][p], z_index(coords[2][p]));
                rows.binary_search(&key).unwrap_or(0) as u32
            })
            .collect();
        let mut row_y_levels: Vec<i32> = rows.iter().map(|r| r.0).collect();
        row_y_levels.dedup();
        let row_y_index: Vec<u32> = rows
            .iter()
            .map(|r| row_y_levels.binary_search(&r.0).unwrap_or(0) as u32)
            .collect();
        let ranges: Vec<Vec<(u32, u32, u32)>> = row_y_levels
            .iter()
            .map(|&y| {
                x_columns
                    .iter()
                    .enumerate()
                    .filter_map(|(xi, &(a, b))| {
                        let ys = &column_y[a..b];
                        let lo =
                            a + ys.partition_point(|&v| i64::from(v) < i64::from(y) - reach[1]);
                        let hi =
                            a + ys.partition_point(|&v| i64::from(v) <= i64::from(y) + reach[1]);
                        (lo < hi).then_some((xi as u32, lo as u32, hi as u32))
                    })
                    .collect()
            })
            .collect();
        let x_level_range: Vec<(u32, u32)> = (0..n)
            .map(|p| {
                let x = i64::from(coords[0][p]);
                let a = x_levels.partition_point(|&v| i64::from(v) < x - reach[0]);
                let b = x_levels.partition_point(|&v| i64::from(v) <= x + reach[0]);
                (a as u32, b as u32)
            })
            .collect();
        let g1 = z_levels.len().checked_mul(columns)?;
        let g2 = rows.len().checked_mul(x_levels.len())?;
        if g1 > MAX_ENTRIES || g2 > MAX_ENTRIES {
            return None;
        }
        let stage2: usize = row_y_index
            .iter()
            .map(|&yi| {
                ranges[yi as usize]
                    .iter()
                    .map(|&(_, a, b)| (b - a) as usize)
                    .sum::<usize>()
            })
            .sum();
        let stage3: usize = x_level_range.iter().map(|&(a, b)| (b - a) as usize).sum();
        let multiply_adds = (n * z_levels.len() + stage2 + stage3) as f64;
        Some(LatticeTransform {
            n,
            tables,
            reach,
            z_levels,
            x_levels,
            column_y,
            column_start,
            column_points,
            rows,
            row_of_point,
            ranges,
            row_y_index,
            x_level_range,
            point_x: coords[0].clone(),
            multiply_adds,
        })
    }

    /// Multiply-adds per transform (the cost model).
    pub(crate) fn multiply_adds(&self) -> f64 {
        self.multiply_adds
    }

    /// Points in the widest pass (for the rounding bound `γ_L`).
    pub(crate) fn summation_length(&self) -> usize {
        self.z_levels.len() + (2 * self.reach[1] as usize + 1) + (2 * self.reach[0] as usize + 1)
    }

    /// Kernel half-width in lattice steps (the largest over the axes).
    pub(crate) fn reach(&self) -> i64 {
        self.reach[0].max(self.reach[1]).max(self.reach[2])
    }

    /// `s_i = Σ_j K_ij q_j` for all points (parallel).
    pub(crate) fn transform(&self, q: &[f64]) -> Vec<f64> {
        debug_assert_eq!(q.len(), self.n);
        let columns = self.column_y.len();
        let nz = self.z_levels.len();
        let [tx, ty, tz] = &self.tables;
        let reach = self.reach[2];
        // Stage 1 (z): g1[zi][c].
        let mut g1 = vec![0.0; nz * columns];
        g1.par_chunks_mut(columns.max(1))
            .enumerate()
            .for_each(|(zi, row)| {
                let z = i64::from(self.z_levels[zi]);
                for (c, slot) in row.iter_mut().enumerate() {
                    let (a, b) = (self.column_start[c], self.column_start[c + 1]);
                    let mut acc = 0.0;
                    for &(p, zp) in &self.column_points[a as usize..b as usize] {
                        let d = (i64::from(self.z_levels[zp as usize]) - z).abs();
                        if d <= reach {
                            acc += tz[d as usize] * q[p as usize];
                        }
                    }
                    *slot = acc;
                }
            });
        // Stage 2 (y): g2[row][xi].
        let nx = self.x_levels.len();
        let mut g2 = vec![0.0; self.rows.len() * nx];
        g2.par_chunks_mut(nx.max(1))
            .enumerate()
            .for_each(|(r, out)| {
                let (y, zi) = self.rows[r];
                let src = &g1[zi as usize * columns..(zi as usize + 1) * columns];
                for &(xi, a, b) in &self.ranges[self.row_y_index[r] as usize] {
                    let mut acc = 0.0;
                    for c in a as usize..b as usize {
                        acc += ty[(self.column_y[c] - y).unsigned_abs() as usize] * src[c];
                    }
                    out[xi as usize] = acc;
                }
            });
        drop(g1);
        // Stage 3 (x): the points.
        (0..self.n)
            .into_par_iter()
            .map(|p| {
                let x = self.point_x[p];
                let row = &g2[self.row_of_point[p] as usize * nx..][..nx];
                let (a, b) = self.x_level_range[p];
                (a as usize..b as usize)
                    .map(|xi| tx[(self.x_levels[xi] - x).unsigned_abs() as usize] * row[xi])
                    .sum()
            })
            .collect()
    }
}

/// The separable lattice passes as a kernel-sum strategy, with the degrees `S[w]`.
pub(crate) struct LatticeSum {
    transform: LatticeTransform,
    degree: Vec<f64>,
}

impl LatticeSum {
    /// The strategy of `transform` for `data` (computes the degrees: one transform).
    pub(crate) fn new(data: &super::points::KernelData, transform: LatticeTransform) -> LatticeSum {
        let degree = transform.transform(&data.weights);
        LatticeSum { transform, degree }
    }
}

impl super::sum::KernelSum for LatticeSum {
    fn sums(&self, _data: &super::points::KernelData, q: &[f64]) -> Vec<f64> {
        self.transform.transform(q)
    }

    /// Dropped factors (< [`FACTOR_CUT`] on some axis) and recursive-summation rounding:
    /// `c·osc·(3·FACTOR_CUT·Σw + 2·len·ε_mach·max S[w])`.
    fn laplacian(&self, data: &super::points::KernelData, u: &[f64], out: &mut [f64]) -> f64 {
        let osc = super::sum::shifted_laplacian(data, |q| self.sums(data, q), &self.degree, u, out);
        let gamma = 2.0 * self.transform.summation_length() as f64 * f64::EPSILON;
        data.c
            * osc
            * (3.0 * FACTOR_CUT * data.total_weight() + gamma * super::sum::max_abs(&self.degree))
    }

    fn diagonal(&self, data: &super::points::KernelData) -> Vec<f64> {
        super::sum::diagonal_from_degrees(data, &self.degree)
    }

    fn describe(&self) -> String {
        format!("fast,separable-lattice,reach={}", self.transform.reach())
    }

    fn is_transform(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pseudo-random lattice points (with repeated columns and rows) against direct sums.
    fn check(t: f64, step: [f64; 3], count: usize, extent: i32) {
        let mut state = 0x1234_5678_u64;
        let mut next = |m: i32| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) % m as u64) as i32 - m / 2
        };
        let coords: [Vec<i32>; 3] = {
            let pts: Vec<[i32; 3]> = (0..count)
                .map(|_| [next(extent), next(extent), next(extent / 3 + 1)])
                .collect();
            [0, 1, 2].map(|a| pts.iter().map(|p| p[a]).collect())
        };
        let span = extent as usize + 2;
        let tables: [Vec<f64>; 3] = step.map(|h| {
            (0..=span)
                .map(|d| (-(d as f64 * h).powi(2) / (4.0 * t)).exp())
                .collect()
        });
        let plan = LatticeTransform::plan(&coords, &tables).unwrap();
        let q: Vec<f64> = (0..count).map(|i| ((i * 7 % 13) as f64) - 6.0).collect();
        let fast = plan.transform(&q);
        let mut worst = 0.0f64;
        for i in 0..count {
            let direct: f64 = (0..count)
                .map(|j| {
                    let d = |a: usize| (coords[a][i] - coords[a][j]).unsigned_abs() as usize;
                    tables[0][d(0)] * tables[1][d(1)] * tables[2][d(2)] * q[j]
                })
                .sum();
            let scale: f64 = q.iter().map(|v| v.abs()).sum();
            worst = worst.max((fast[i] - direct).abs() / scale);
        }
        assert!(worst < 1e-14, "t = {t}: {worst:e}");
    }

    #[test]
    fn separable_sums_equal_direct_sums() {
        // Wide kernel (no cut) and a narrow one (the cut at FACTOR_CUT is active).
        check(0.5, [0.1; 3], 700, 40);
        check(0.002, [0.1; 3], 700, 40);
        // Anisotropic steps: each pass uses its own axis' table (whatever the axis order).
        check(0.5, [0.05, 0.1, 0.2], 700, 40);
        check(0.004, [0.1, 0.03, 0.07], 700, 40);
        let table: Vec<f64> = (0..=60).map(|d| (-(d as f64).powi(2)).exp()).collect();
        let narrow = LatticeTransform::plan(
            &[vec![0, 50], vec![0, 0], vec![0, 0]],
            &[table.clone(), table.clone(), table],
        )
        .unwrap();
        assert_eq!(narrow.reach(), 7, "exp(−49) ≥ 1e-24 > exp(−64)");
        assert_eq!(narrow.transform(&[1.0, 2.0]), vec![1.0, 2.0]);
    }
}
