//! Exact Gaussian sums `s_i = Σ_j K_ij q_j` on lattice points by three separable passes.
//!
//! Surfel centroids lie on the lattice `(h/2)Z³`, where the kernel factorises exactly:
//! `K_ij = E_x[|Δx|]·E_y[|Δy|]·E_z[|Δz|]` with `E_a[d] = exp(−(step_a·d)²/4t)` (one step per axis:
//! anisotropic grids keep the factorisation, since `|diag(s)·Δp|²` is a sum over axes). The sum
//! is then three one-dimensional convolutions, each evaluated only where the next one reads it:
//!
//! 1. along z, per occupied `(x, y)` column, onto the occupied z levels within reach of the
//!    column's points (elsewhere the sum has no term);
//! 2. along y, per occupied `(y, z)` row, onto the x levels within reach of the row's points
//!    (the only ones the last pass reads);
//! 3. along x, onto the points themselves.
//!
//! No approximation is made but the cut of per-axis factors below a `cut` (each dropped term is
//! below `cut·|q_j|`, so the sum moves by at most `cut·Σ|q|`); [`factor_cut`] puts that below
//! the rounding error the a-posteriori bound already admits.
//! The work follows the occupied shell, not the bounding box: per point, about the kernel's
//! reach in sums of each pass (e.g. t = 3 voxel² on bunny-64 or bunny-128: 1–2 µs per surfel
//! on one core), where the all-pairs sum is `N²` and a gridded FFT needs a large grid with
//! little locality. The passes run level by level (a row reads only its level's first pass, a
//! point only its row's second pass), so a transform needs O(N) memory besides its plan.

use super::points::sorted_levels;
use super::points::PointGroups;
use rayon::prelude::*;
use std::sync::Arc;

/// The six axis orders of the passes.
const AXIS_ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// The smallest and the largest per-axis factor cut [`factor_cut`] returns (the dropped mass
/// is counted in the bound either way).
pub(crate) const FACTOR_CUT_FLOOR: f64 = 1e-24;
const FACTOR_CUT_CEILING: f64 = 1e-14;

/// The per-axis factor below which the passes drop terms for `data`: where the dropped mass
/// `3·cut·Σw` of the bound equals the smallest rounding term it can have, `2·levels·ε·S_max`
/// (`levels` the fewest distinct levels of an axis, below any order's summation length;
/// `S_max` the largest exact `S[w]_i` of 16 sample points, below `max S[w]`). The cut thus at
/// most doubles the a-posteriori bound of exact-to-rounding passes, and it shortens the reach
/// (`√ln(1/cut)`: at t = 3 voxel² on bunny-128, 42 lattice steps instead of 51 at 1e-24).
/// Clamped to `[1e-24, 1e-14]`. `O(16·N + N log N)`.
pub(crate) fn factor_cut(data: &super::points::KernelData) -> f64 {
    let super::points::Geometry::Lattice { coords, .. } = &data.geometry else {
        return FACTOR_CUT_FLOOR;
    };
    let n = data.len();
    let total = data.total_weight();
    if n == 0 || !(total > 0.0 && total.is_finite()) {
        return FACTOR_CUT_FLOOR;
    }
    let levels = coords
        .iter()
        .map(|c| sorted_levels(c).len())
        .min()
        .unwrap_or(1);
    let samples: Vec<usize> = (0..n).step_by((n / 16).max(1)).collect();
    let s_max = samples
        .par_iter()
        .map(|&i| {
            (0..n)
                .map(|j| data.kernel(i, j) * data.weights[j])
                .sum::<f64>()
        })
        .reduce(|| 0.0, f64::max);
    let cut = 2.0 * levels as f64 * f64::EPSILON * s_max / (3.0 * total);
    if cut.is_nan() {
        return FACTOR_CUT_FLOOR;
    }
    // Separate groups of points: their Laplacians are shifted per group, so the rounding
    // follows each group's oscillation while the dropped mass still follows the whole
    // surface's. The floor keeps that term negligible.
    if separate_groups(data).is_some() {
        return FACTOR_CUT_FLOOR;
    }
    cut.clamp(FACTOR_CUT_FLOOR, FACTOR_CUT_CEILING)
}

/// The cost model's weights, in the planner's unit (one step of a table-driven pass, ≈ 1.5 ns
/// on one core): per multiply-add of a pass, and per stored first and second pass sum (a first
/// pass sum walks its column's points, a second pass sum moves its window). Fitted to the six
/// axis orders of bunny-128 at spacing (1, 1, 2), one thread: 0.3 ns, 17 ns and 20 ns.
const MULTIPLY_ADD_COST: f64 = 0.2;
const FIRST_PASS_ENTRY_COST: f64 = 11.0;
const SECOND_PASS_ENTRY_COST: f64 = 13.0;

/// Mean fill of a second pass window: the share of the `2·reach + 1` lattice steps along the
/// pass axis that hold a first pass sum (0.29–0.38 measured on bunny-128 and torus-knot-256 at
/// t = 3 voxel²; the axis order estimate only needs it to weigh the pass's reach).
const SECOND_PASS_FILL: f64 = 0.33;

/// Largest intermediate array (entries) a transform may allocate.
const MAX_ENTRIES: usize = 1 << 27;

/// The planned separable transform of a fixed lattice point set.
///
/// Both intermediate arrays are sparse: the first pass is evaluated only where its result is
/// not identically zero (z levels within reach of a column's points), the second only where the
/// last pass reads it (x levels within reach of a row's points). Each stored sum adds the
/// nonzero terms of the dense passes (by [`multiply_add_group`]), so the sparsity only drops
/// zeros; it makes the cost follow the occupied shell rather than the box (a surface in a
/// large box leaves most of the dense arrays zero or unread).
pub(crate) struct LatticeTransform {
    n: usize,
    /// Per pass axis (0: the x pass, 1: y, 2: z, after the axis permutation):
    /// `tables[a][d] = exp(−(step_a·d)²/4t)` for `d ≤ reach[a]`.
    tables: [Vec<f64>; 3],
    reach: [i64; 3],
    /// Factors below this were dropped (see [`factor_cut`]).
    cut: f64,
    z_levels: Vec<i32>,
    x_levels: Vec<i32>,
    /// Columns sorted by `(x, y)`: their point range in `column_points`.
    column_start: Vec<u32>,
    /// `(point, z)` sorted by column.
    column_points: Vec<(u32, i32)>,
    /// First pass output, per z level `zi`: the columns with a point within reach,
    /// `active_start[zi]..active_start[zi + 1]` in `active_column` and `active_y` (column
    /// index and its y, in column order; split because the second pass reads only the y);
    /// `block_start[zi·(nx + 1) + xi]` is where those of x level `xi` begin.
    active_start: Vec<u32>,
    active_column: Vec<u32>,
    active_y: Vec<i32>,
    block_start: Vec<u32>,
    /// Rows `(z level, y)` of the points sorted by level then y: `row_y[r]`, with
    /// `level_rows[zi]..[zi + 1]` the rows of level `zi`; per row the x-level intervals the last
    /// pass reads,
    /// `intervals[row_intervals[r]..row_intervals[r + 1]]` as `(first, end, offset)` with
    /// `offset` the position of `first` in the row's second pass output, and the row's points
    /// `row_order[row_points[r]..row_points[r + 1]]`.
    row_y: Vec<i32>,
    level_rows: Vec<u32>,
    row_intervals: Vec<u32>,
    intervals: Vec<(u32, u32, u32)>,
    row_points: Vec<u32>,
    /// The points in row order, and per position in that order: the point's x coordinate, the
    /// x levels within reach `[a, b)`, and where `a` sits in its row's second pass output.
    row_order: Vec<u32>,
    ordered_x: Vec<i32>,
    ordered_x_range: Vec<(u32, u32)>,
    ordered_offset: Vec<u32>,
    /// The cost model, in the planner's unit (see [`cost`](Self::cost)).
    cost: f64,
}

/// The level-index range `[a, b)` of `levels` (sorted) within `reach` of `v`.
fn within(levels: &[i32], v: i32, reach: i64) -> (u32, u32) {
    let v = i64::from(v);
    let a = levels.partition_point(|&l| i64::from(l) < v - reach);
    let b = levels.partition_point(|&l| i64::from(l) <= v + reach);
    (a as u32, b as u32)
}

/// Merges `[a, b)` ranges sorted by `a` into disjoint ones, in place of `out`.
fn merge_ranges(ranges: impl Iterator<Item = (u32, u32)>, out: &mut Vec<(u32, u32)>) {
    out.clear();
    for (a, b) in ranges {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
}

/// The reach (lattice steps) of a kernel table: its last factor not below `cut`.
fn reach_of(table: &[f64], cut: f64) -> i64 {
    table.iter().rposition(|&v| v >= cut).unwrap_or(0) as i64
}

/// What a pass along one axis costs, whatever the order of the others: over the lines of
/// points along the axis, the merged ranges of levels within reach of a line's points.
///
/// They give the exact entry counts of a plan (`entries` is its first pass output when the
/// axis goes first, and its second pass output when it goes last) and its first and last pass
/// multiply-adds; the second pass's are estimated from its reach (see [`SECOND_PASS_FILL`]).
struct AxisCounts {
    /// Σ over lines of the merged range lengths.
    entries: f64,
    /// Σ over lines of the merged range lengths times the line's point count (the first pass
    /// walks a column's points for each of its sums).
    column_adds: f64,
    /// Σ over points of the levels within reach (the last pass's terms).
    window_adds: f64,
}

impl AxisCounts {
    /// The counts of `axis`, O(n log n) (one sort of the points by line).
    fn new(coords: &[Vec<i32>; 3], axis: usize, reach: i64) -> AxisCounts {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        let levels = sorted_levels(&coords[axis]);
        let mut lines: Vec<(i32, i32, i32)> = (0..coords[axis].len())
            .map(|p| (coords[b][p], coords[c][p], coords[axis][p]))
            .collect();
        lines.sort_unstable();
        let (mut entries, mut column_adds, mut window_adds) = (0usize, 0usize, 0usize);
        let (mut windows, mut ranges) = (Vec::new(), Vec::new());
        let mut start = 0;
        while start < lines.len() {
            let key = (lines[start].0, lines[start].1);
            let end = start + lines[start..].partition_point(|l| (l.0, l.1) == key);
            windows.clear();
            windows.extend(
                lines[start..end]
                    .iter()
                    .map(|l| within(&levels, l.2, reach)),
            );
            window_adds += windows
                .iter()
                .map(|&(a, e)| (e - a) as usize)
                .sum::<usize>();
            merge_ranges(windows.iter().copied(), &mut ranges);
            let merged: usize = ranges.iter().map(|&(a, e)| (e - a) as usize).sum();
            entries += merged;
            column_adds += merged * (end - start);
            start = end;
        }
        AxisCounts {
            entries: entries as f64,
            column_adds: column_adds as f64,
            window_adds: window_adds as f64,
        }
    }

    /// The estimated cost of the passes along `order[2]`, `order[1]`, then `order[0]`, in the
    /// cost model's unit (see [`MULTIPLY_ADD_COST`]).
    fn order_cost(counts: &[AxisCounts], reach: &[i64; 3], order: [usize; 3]) -> f64 {
        let [x, y, z] = order;
        let second_adds = SECOND_PASS_FILL * counts[x].entries * (2 * reach[y] + 1) as f64;
        MULTIPLY_ADD_COST * (counts[z].column_adds + second_adds + counts[x].window_adds)
            + FIRST_PASS_ENTRY_COST * counts[z].entries
            + SECOND_PASS_ENTRY_COST * counts[x].entries
    }
}

impl LatticeTransform {
    /// Plans the transform for lattice `coords` (per axis), `tables` the full per-axis kernel
    /// tables, in the axis order of least estimated cost (every order gives the same sums up to
    /// rounding). `None` when an intermediate array would exceed the memory cap.
    ///
    /// Only the chosen order is planned: a plan costs about half a transform, and the orders'
    /// costs are estimated from per-axis counts (see [`AxisCounts`]) at the price of three
    /// sorts of the points.
    pub(crate) fn plan(
        coords: &[Vec<i32>; 3],
        tables: &[Vec<f64>; 3],
        cut: f64,
    ) -> Option<LatticeTransform> {
        let reach = tables.each_ref().map(|t| reach_of(t, cut));
        let counts: Vec<AxisCounts> = (0..3)
            .into_par_iter()
            .map(|axis| AxisCounts::new(coords, axis, reach[axis]))
            .collect();
        if crate::context::cancelled() {
            return None;
        }
        let cost = |o: &[usize; 3]| AxisCounts::order_cost(&counts, &reach, *o);
        let order = AXIS_ORDERS
            .into_iter()
            .min_by(|a, b| cost(a).total_cmp(&cost(b)))
            .unwrap_or(AXIS_ORDERS[0]);
        // The first pass output of that order, known before planning it.
        if counts[order[2]].entries > MAX_ENTRIES as f64 {
            return None;
        }
        Self::plan_order(coords, tables, order, cut)
    }

    /// The plan whose passes run along axes `order[2]`, then `order[1]`, then `order[0]`.
    fn plan_order(
        coords: &[Vec<i32>; 3],
        tables: &[Vec<f64>; 3],
        order: [usize; 3],
        cut: f64,
    ) -> Option<LatticeTransform> {
        let permuted = order.map(|a| coords[a].clone());
        Self::plan_ordered(&permuted, order.map(|a| &tables[a]), cut)
    }

    /// [`plan`](Self::plan) for one axis order: passes along axis 2, then 1, then 0.
    fn plan_ordered(
        coords: &[Vec<i32>; 3],
        tables: [&Vec<f64>; 3],
        cut: f64,
    ) -> Option<LatticeTransform> {
        let n = coords[0].len();
        let reach = tables.map(|t| reach_of(t, cut));
        let tables: [Vec<f64>; 3] = [0, 1, 2].map(|a| tables[a][..=reach[a] as usize].to_vec());
        let levels = |axis: usize| sorted_levels(&coords[axis]);
        let z_levels = levels(2);
        let x_levels = levels(0);
        let (nz, nx) = (z_levels.len(), x_levels.len());
        let z_index = |p: usize| z_levels.binary_search(&coords[2][p]).unwrap_or(0) as u32;
        let x_index = |p: usize| x_levels.binary_search(&coords[0][p]).unwrap_or(0) as u32;
        if nz.checked_mul(nx + 1)? > MAX_ENTRIES {
            return None;
        }
        // Columns: points sorted by (x, y).
        let mut by_column: Vec<(i32, i32, u32)> = (0..n)
            .map(|p| (coords[0][p], coords[1][p], p as u32))
            .collect();
        by_column.par_sort_unstable();
        if crate::context::cancelled() {
            return None;
        }
        let mut column_xi = Vec::new();
        let mut column_y = Vec::new();
        let mut column_start = Vec::new();
        let mut column_points = Vec::with_capacity(n);
        for (k, &(_, y, p)) in by_column.iter().enumerate() {
            let (x0, y0, _) = by_column[k.saturating_sub(1)];
            if k == 0 || (x0, y0) != (by_column[k].0, y) {
                column_xi.push(x_index(p as usize));
                column_y.push(y);
                column_start.push(column_points.len() as u32);
            }
            column_points.push((p, coords[2][p as usize]));
        }
        column_start.push(column_points.len() as u32);
        drop(by_column);
        let columns = column_y.len();
        // First pass support: per column, the merged z-level ranges within reach of its points
        // (exactly the levels where its dense sum has a term), then per level by counting sort.
        let column_ranges: Vec<Vec<(u32, u32)>> = (0..columns)
            .into_par_iter()
            .map(|c| {
                let mut zs: Vec<i32> = column_points
                    [column_start[c] as usize..column_start[c + 1] as usize]
                    .iter()
                    .map(|&(_, z)| z)
                    .collect();
                zs.sort_unstable();
                let mut merged = Vec::new();
                merge_ranges(
                    zs.iter().map(|&z| within(&z_levels, z, reach[2])),
                    &mut merged,
                );
                merged
            })
            .collect();
        let mut active_start = vec![0u32; nz + 1];
        let mut first_pass_adds = 0usize;
        for (c, ranges) in column_ranges.iter().enumerate() {
            let size = (column_start[c + 1] - column_start[c]) as usize;
            for &(a, b) in ranges {
                for zi in a..b {
                    active_start[zi as usize + 1] += 1;
                }
                first_pass_adds += (b - a) as usize * size;
            }
        }
        for zi in 0..nz {
            active_start[zi + 1] += active_start[zi];
        }
        let active_len = active_start[nz] as usize;
        if active_len > MAX_ENTRIES {
            return None;
        }
        let mut fill = active_start[..nz].to_vec();
        let mut active_column = vec![0u32; active_len];
        for (c, ranges) in column_ranges.iter().enumerate() {
            for &(a, b) in ranges {
                for zi in a as usize..b as usize {
                    active_column[fill[zi] as usize] = c as u32;
                    fill[zi] += 1;
                }
            }
        }
        drop(column_ranges);
        if crate::context::cancelled() {
            return None;
        }
        let column_xi = &column_xi;
        let block_start: Vec<u32> = (0..nz)
            .into_par_iter()
            .flat_map_iter(|zi| {
                let (lo, hi) = (active_start[zi] as usize, active_start[zi + 1] as usize);
                let level = &active_column[lo..hi];
                (0..=nx).map(move |xi| {
                    let before = level.partition_point(|&c| (column_xi[c as usize] as usize) < xi);
                    (lo + before) as u32
                })
            })
            .collect();
        // Rows (level, y), and the x levels the last pass reads of each.
        let mut by_row: Vec<(u32, i32, i32, u32)> = (0..n)
            .map(|p| (z_index(p), coords[1][p], coords[0][p], p as u32))
            .collect();
        by_row.par_sort_unstable();
        if crate::context::cancelled() {
            return None;
        }
        let mut row_y = Vec::new();
        let mut level_rows = vec![0u32; nz + 1];
        let mut row_intervals = vec![0u32];
        let mut intervals = Vec::new();
        let mut row_points = vec![0u32];
        let mut ordered_x_range = Vec::with_capacity(n);
        let mut ordered_offset = Vec::with_capacity(n);
        let mut merged = Vec::new();
        let mut k = 0;
        while k < n {
            let (zi, y, _, _) = by_row[k];
            let end = k + by_row[k..].partition_point(|r| (r.0, r.1) == (zi, y));
            let windows: Vec<(u32, u32)> = by_row[k..end]
                .iter()
                .map(|&(_, _, x, _)| within(&x_levels, x, reach[0]))
                .collect();
            merge_ranges(windows.iter().copied(), &mut merged);
            let first_interval = intervals.len();
            let mut entries = 0u32;
            for &(a, b) in &merged {
                intervals.push((a, b, entries));
                entries += b - a;
            }
            let mine = &intervals[first_interval..];
            for &(a, b) in &windows {
                let j = mine.partition_point(|iv| iv.1 <= a);
                ordered_x_range.push((a, b));
                ordered_offset.push(mine[j].2 + (a - mine[j].0));
            }
            row_y.push(y);
            row_points.push(end as u32);
            level_rows[zi as usize + 1] += 1;
            row_intervals.push(intervals.len() as u32);
            k = end;
        }
        for zi in 0..nz {
            level_rows[zi + 1] += level_rows[zi];
        }
        if crate::context::cancelled() {
            return None;
        }
        let row_order: Vec<u32> = by_row.iter().map(|r| r.3).collect();
        let ordered_x: Vec<i32> = by_row.iter().map(|r| r.2).collect();
        drop(by_row);
        let mut plan = LatticeTransform {
            n,
            tables,
            reach,
            cut,
            z_levels,
            x_levels,
            column_start,
            column_points,
            active_start,
            active_y: active_column
                .iter()
                .map(|&c| column_y[c as usize])
                .collect(),
            active_column,
            block_start,
            row_y,
            level_rows,
            row_intervals,
            intervals,
            row_points,
            row_order,
            ordered_x,
            ordered_x_range,
            ordered_offset,
            cost: 0.0,
        };
        if crate::context::cancelled() {
            return None;
        }
        let second_pass_adds: usize = (0..nz)
            .into_par_iter()
            .map(|zi| {
                let (starts, entries) = plan.level_entries(zi);
                let nx = plan.x_levels.len();
                let blocks = &plan.block_start[zi * (nx + 1)..(zi + 1) * (nx + 1)];
                let mut adds = 0usize;
                for xi in 0..nx {
                    let mut window = (blocks[xi] as usize, blocks[xi] as usize);
                    for &(_, r) in &entries[starts[xi]..starts[xi + 1]] {
                        window = plan.slide(window, blocks[xi + 1] as usize, r as usize);
                        adds += window.1 - window.0;
                    }
                }
                adds
            })
            .sum();
        let last_pass_adds: usize = plan
            .ordered_x_range
            .iter()
            .map(|&(a, b)| (b - a) as usize)
            .sum();
        let entries: usize = plan
            .intervals
            .iter()
            .map(|&(a, b, _)| (b - a) as usize)
            .sum();
        let multiply_adds = first_pass_adds + second_pass_adds + last_pass_adds;
        plan.cost = MULTIPLY_ADD_COST * multiply_adds as f64
            + FIRST_PASS_ENTRY_COST * plan.active_y.len() as f64
            + SECOND_PASS_ENTRY_COST * entries as f64;
        Some(plan)
    }

    /// The x-level intervals `(first, end, offset)` of row `r` (see the struct's fields).
    #[inline(always)]
    fn spans(&self, r: usize) -> &[(u32, u32, u32)] {
        &self.intervals[self.row_intervals[r] as usize..self.row_intervals[r + 1] as usize]
    }

    /// One second pass sum of a block (`acc`, `b` values): the first pass sums `g1` of the
    /// level's active columns `window` (indices into `active_y`, the level's starting at
    /// `first_active`) weighted by the y factors to row `r`.
    #[inline(always)]
    fn second_pass_sum(
        &self,
        acc: &mut [f64],
        g1: &[f64],
        first_active: usize,
        (l, h): (usize, usize),
        r: usize,
        factors: &mut Vec<f64>,
    ) {
        let b = acc.len();
        let ty = &self.tables[1];
        let row_y = self.row_y[r];
        let first = l - first_active;
        multiply_add_terms(
            acc,
            &g1[first * b..(first + h - l) * b],
            self.active_y[l..h]
                .iter()
                .map(|&cy| ty[(cy - row_y).unsigned_abs() as usize]),
            factors,
        );
    }

    /// The second pass entries of level `zi` bucketed by x level: `entries[starts[xi]..
    /// starts[xi + 1]]` holds, for each row of the level that needs x level `xi` (increasing
    /// y), the entry's position in the level's row-major second pass output and the row.
    /// `O(rows' entries + nx)`.
    #[inline(always)]
    fn level_entries(&self, zi: usize) -> (Vec<usize>, Vec<(u32, u32)>) {
        let nx = self.x_levels.len();
        let rows = self.level_rows[zi] as usize..self.level_rows[zi + 1] as usize;
        // Rows covering each x level (a difference array), then the buckets' offsets.
        let mut covering = vec![0i64; nx + 1];
        for r in rows.clone() {
            for &(a, e, _) in self.spans(r) {
                covering[a as usize] += 1;
                covering[e as usize] -= 1;
            }
        }
        let mut starts = Vec::with_capacity(nx + 1);
        let (mut count, mut offset) = (0i64, 0usize);
        for d in covering {
            starts.push(offset);
            count += d;
            offset += count as usize;
        }
        let mut fill = starts.clone();
        let mut entries = vec![(0u32, 0u32); offset];
        let mut position = 0u32;
        for r in rows {
            for &(a, e, _) in self.spans(r) {
                for xi in a as usize..e as usize {
                    entries[fill[xi]] = (position, r as u32);
                    fill[xi] += 1;
                    position += 1;
                }
            }
        }
        (starts, entries)
    }

    /// Moves the window `[l, h)` over an x level's active columns (those before `end`, sorted by
    /// y) to the columns within reach of row `r`'s y. Rows come in increasing y, so the window
    /// only moves forward: an x level's walk costs O(its entries + its columns).
    #[inline(always)]
    fn slide(&self, (mut l, mut h): (usize, usize), end: usize, r: usize) -> (usize, usize) {
        let y = i64::from(self.row_y[r]);
        let reach = self.reach[1];
        while l < end && i64::from(self.active_y[l]) < y - reach {
            l += 1;
        }
        h = h.max(l);
        while h < end && i64::from(self.active_y[h]) <= y + reach {
            h += 1;
        }
        (l, h)
    }

    /// The cost model of one transform in the planner's unit (see [`MULTIPLY_ADD_COST`]): the
    /// multiply-adds of the three passes plus an overhead per first and second pass sum, which
    /// dominates on narrow kernels and decides between axis orders of similar arithmetic.
    pub(crate) fn cost(&self) -> f64 {
        self.cost
    }

    /// Points in the widest pass (for the rounding bound `γ_L`).
    pub(crate) fn summation_length(&self) -> usize {
        self.z_levels.len() + (2 * self.reach[1] as usize + 1) + (2 * self.reach[0] as usize + 1)
    }

    /// Kernel half-width in lattice steps (the largest over the axes).
    pub(crate) fn reach(&self) -> i64 {
        self.reach[0].max(self.reach[1]).max(self.reach[2])
    }

    /// `s_i = Σ_j K_ij q_j` for all points: [`transform_block`](Self::transform_block) of one
    /// vector.
    pub(crate) fn transform(&self, q: &[f64]) -> Vec<f64> {
        self.transform_block(q, 1)
    }
}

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
    fn level_block_dispatched(&self, zi: usize, q: &[f64], b: usize) -> Vec<f64> {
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
    fn level_block(&self, zi: usize, q: &[f64], b: usize) -> Vec<f64> {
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

/// `acc[j] += Σ f·data[e·b + j]` over the terms `(f, e)` of `terms()`, in their order, for
/// each of the `b = acc.len()` interleaved vectors. The vectors go by groups of 8, 4, then 1
/// held in registers across the terms (the terms are walked once per group): accumulating in
/// memory would chain every multiply-add through a store and a load.
#[inline(always)]
fn multiply_add_block<I: Iterator<Item = (f64, usize)>>(
    acc: &mut [f64],
    data: &[f64],
    terms: impl Fn() -> I,
) {
    let b = acc.len();
    let mut j = 0;
    while j + 8 <= b {
        multiply_add_group::<8, I>(acc, j, b, data, terms());
        j += 8;
    }
    while j + 4 <= b {
        multiply_add_group::<4, I>(acc, j, b, data, terms());
        j += 4;
    }
    while j + 2 <= b {
        multiply_add_group::<2, I>(acc, j, b, data, terms());
        j += 2;
    }
    while j < b {
        multiply_add_group::<1, I>(acc, j, b, data, terms());
        j += 1;
    }
}

/// [`multiply_add_rows`] with the factors given by an iterator: gathered into `buffer` once
/// when the vectors go in several groups, summed straight from the iterator for a single
/// vector (the same terms in the same order either way).
#[inline(always)]
fn multiply_add_terms(
    acc: &mut [f64],
    rows: &[f64],
    factors: impl Iterator<Item = f64>,
    buffer: &mut Vec<f64>,
) {
    if let [single] = acc {
        let (mut even, mut odd) = (*single, -0.0f64);
        let mut terms = factors.zip(rows);
        while let Some((f, v)) = terms.next() {
            even += f * v;
            let Some((f, v)) = terms.next() else { break };
            odd += f * v;
        }
        *single = even + odd;
        return;
    }
    buffer.clear();
    buffer.extend(factors);
    multiply_add_rows(acc, rows, buffer);
}

/// `acc[j] += Σ_k factors[k]·rows[k·b + j]` for each of the `b = acc.len()` interleaved
/// vectors, the terms in order and split by parity as [`multiply_add_group`] does: what
/// [`multiply_add_block`] computes for consecutive rows, with the factors gathered once for
/// all the groups of vectors and the rows read as one contiguous stream.
#[inline(always)]
fn multiply_add_rows(acc: &mut [f64], rows: &[f64], factors: &[f64]) {
    let b = acc.len();
    debug_assert_eq!(rows.len(), factors.len() * b);
    let mut j = 0;
    while j + 8 <= b {
        multiply_add_rows_group::<8>(acc, j, rows, factors);
        j += 8;
    }
    while j + 4 <= b {
        multiply_add_rows_group::<4>(acc, j, rows, factors);
        j += 4;
    }
    while j + 2 <= b {
        multiply_add_rows_group::<2>(acc, j, rows, factors);
        j += 2;
    }
    while j < b {
        multiply_add_rows_group::<1>(acc, j, rows, factors);
        j += 1;
    }
}

/// [`multiply_add_rows`] for the vectors `j..j + W`.
#[inline(always)]
fn multiply_add_rows_group<const W: usize>(
    acc: &mut [f64],
    j: usize,
    rows: &[f64],
    factors: &[f64],
) {
    let b = acc.len();
    let mut even = [0.0f64; W];
    even.copy_from_slice(&acc[j..j + W]);
    let mut odd = [-0.0f64; W];
    let pairs = factors.len() / 2;
    for (f, v) in factors
        .chunks_exact(2)
        .zip(rows.chunks_exact(2 * b))
        .take(pairs)
    {
        let (v0, v1) = (&v[j..j + W], &v[b + j..b + j + W]);
        for l in 0..W {
            even[l] += f[0] * v0[l];
        }
        for l in 0..W {
            odd[l] += f[1] * v1[l];
        }
    }
    if factors.len() % 2 == 1 {
        let f = factors[factors.len() - 1];
        let v = &rows[(factors.len() - 1) * b + j..][..W];
        for l in 0..W {
            even[l] += f * v[l];
        }
    }
    for l in 0..W {
        acc[j + l] = even[l] + odd[l];
    }
}

/// [`multiply_add_block`] for the vectors `j..j + W`. Each vector's sum is split by parity
/// into two, `(acc + t₀ + t₂ + …) + (−0.0 + t₁ + t₃ + …)`: two independent chains of
/// additions, so that a sum waits half as long on the latency of each addition (a sum of ~40
/// terms is latency-bound). −0.0 is the additive identity: sums of one term, and signed zeros,
/// come out as recursive summation's, and the rounding bound is that of recursive summation
/// over the same length. The split depends on the terms only, not on the group width, so a
/// vector's sum is the same bits in any block.
#[inline(always)]
fn multiply_add_group<const W: usize, I: Iterator<Item = (f64, usize)>>(
    acc: &mut [f64],
    j: usize,
    b: usize,
    data: &[f64],
    mut terms: I,
) {
    let mut even = [0.0f64; W];
    even.copy_from_slice(&acc[j..j + W]);
    let mut odd = [-0.0f64; W];
    #[inline(always)]
    fn add<const W: usize>(r: &mut [f64; W], f: f64, v: &[f64]) {
        let v = &v[..W];
        for l in 0..W {
            r[l] += f * v[l];
        }
    }
    while let Some((f, e)) = terms.next() {
        add(&mut even, f, &data[e * b + j..]);
        let Some((f, e)) = terms.next() else { break };
        add(&mut odd, f, &data[e * b + j..]);
    }
    for l in 0..W {
        acc[j + l] = even[l] + odd[l];
    }
}

/// The separable lattice passes as a kernel-sum strategy, with the degrees `S[w]`.
pub(crate) struct LatticeSum {
    transform: LatticeTransform,
    degree: Vec<f64>,
    /// The groups of points no plan of the data couples ([`separate_groups`]), when several.
    groups: Option<Arc<PointGroups>>,
    /// Per group (one entry without groups), the largest `|S[w]_i|` of its points.
    degree_max: Vec<f64>,
}

/// The groups of `coords` for per-axis `reach` (lattice steps): two points closer than the
/// reach on every axis are in the same group (occupied cells of side `reach + 1`, joined with
/// their 26 neighbours), so passes of that reach never couple two groups. Groups are numbered
/// in the order of their first cell. `O(N log N)`, 20 bytes per point of working memory.
pub(crate) fn point_groups(coords: &[Vec<i32>; 3], reach: [i64; 3]) -> PointGroups {
    let n = coords[0].len();
    // Cells of side reach + 1 (fits i32: the coordinates do).
    let side = reach.map(|r| r.clamp(0, i64::from(i32::MAX) - 1) as i32 + 1);
    let mut keyed: Vec<([i32; 3], u32)> = (0..n)
        .into_par_iter()
        .map(|i| {
            (
                [0, 1, 2].map(|a| coords[a][i].div_euclid(side[a])),
                i as u32,
            )
        })
        .collect();
    keyed.par_sort_unstable();
    // The occupied cells in order, and each point's cell (reused as its label below).
    let mut occupied: Vec<[i32; 3]> = Vec::new();
    let mut label = vec![0u32; n];
    for &(cell, i) in &keyed {
        if occupied.last() != Some(&cell) {
            occupied.push(cell);
        }
        label[i as usize] = (occupied.len() - 1) as u32;
    }
    drop(keyed);
    let mut parent: Vec<u32> = (0..occupied.len() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for (c, cell) in occupied.iter().enumerate() {
        // The 13 neighbours after this cell in the sorted order (the others see this one).
        for d in 0..27i32 {
            let offset = [d / 9, (d / 3) % 3, d % 3].map(|v| v - 1);
            let other = [0, 1, 2].map(|a| cell[a].saturating_add(offset[a]));
            if other <= *cell {
                continue;
            }
            if let Ok(o) = occupied.binary_search(&other) {
                let (a, b) = (root(&mut parent, c as u32), root(&mut parent, o as u32));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    let mut compact = vec![u32::MAX; occupied.len()];
    let mut count = 0u32;
    let mut cell_label = vec![0u32; occupied.len()];
    for c in 0..occupied.len() {
        let r = root(&mut parent, c as u32) as usize;
        if compact[r] == u32::MAX {
            compact[r] = count;
            count += 1;
        }
        cell_label[c] = compact[r];
    }
    label
        .par_iter_mut()
        .for_each(|l| *l = cell_label[*l as usize]);
    PointGroups {
        label,
        count: count as usize,
    }
}

/// The widest per-axis reach of any plan of `data`: that of the factor cut's floor.
fn widest_reach(data: &super::points::KernelData) -> [i64; 3] {
    data.tables
        .each_ref()
        .map(|t| reach_of(t, FACTOR_CUT_FLOOR))
}

/// The groups of `data`'s lattice points at the widest reach, when there are several: no plan
/// of the data couples two of them. Computed once per data (the first call), then shared.
pub(crate) fn separate_groups(data: &super::points::KernelData) -> Option<Arc<PointGroups>> {
    data.groups
        .get_or_init(|| {
            let super::points::Geometry::Lattice { coords, .. } = &data.geometry else {
                return None;
            };
            let groups = point_groups(coords, widest_reach(data));
            (groups.count > 1).then(|| Arc::new(groups))
        })
        .clone()
}

impl LatticeSum {
    /// The strategy of `transform` for `data` (computes the degrees: one transform).
    pub(crate) fn new(data: &super::points::KernelData, transform: LatticeTransform) -> LatticeSum {
        let degree = transform.transform(&data.weights);
        LatticeSum::with_degree(data, transform, degree)
    }

    /// The strategy of `transform` whose degrees `S[w]` are `degree`, with the data's groups
    /// (valid for any reach up to the widest).
    fn with_degree(
        data: &super::points::KernelData,
        transform: LatticeTransform,
        degree: Vec<f64>,
    ) -> LatticeSum {
        let widest = widest_reach(data);
        let groups =
            separate_groups(data).filter(|_| (0..3).all(|a| transform.reach[a] <= widest[a]));
        let mut degree_max = vec![0.0f64; groups.as_ref().map_or(1, |g| g.count)];
        for (i, d) in degree.iter().enumerate() {
            let g = groups.as_ref().map_or(0, |g| g.label[i] as usize);
            degree_max[g] = degree_max[g].max(d.abs());
        }
        LatticeSum {
            transform,
            degree,
            groups,
            degree_max,
        }
    }
}

/// Plans [`LatticeSum::relaxed_plan`] tries before it gives up.
const RELAXED_ATTEMPTS: usize = 4;

impl LatticeSum {
    /// A plan with a larger factor cut whose Laplacian `L̃` is within `accuracy·‖S‖₂` of this
    /// one's on the symmetric form, with the verified bound `β` (`‖S̃ − S‖₂ ≤ β·‖S‖₂`, `β ≤
    /// accuracy`); `None` when no plan within [`RELAXED_ATTEMPTS`] both verifies and drops
    /// more than this plan does. The first cut is the accuracy itself; a plan that fails
    /// scales the next cut by half the ratio of the accuracy to its bound (the bound is close
    /// to proportional to the cut: on bunny-128 at t = 3 voxel², about 9·cut near 1e-13).
    ///
    /// Both plans keep the pairs whose three axis factors pass their cut and balance their
    /// diagonal, so `S̃ − S` is the symmetric form of the weighted graph Laplacian of the pairs
    /// `D` the relaxed plan drops: off the diagonal `c·K_ij·√(w_i w_j)`, on it
    /// `−c·Σ_{j∈D} K_ij w_j`. Gershgorin bounds its norm by
    /// `max_i c·[(S[w] − S̃[w])_i + √w_i·(S[√w] − S̃[√w])_i]`: two transforms of each plan
    /// (the degrees `S[w]` are known; the relaxed plan's two in one block), plus this plan's own dropped mass (`2·cut·Σw` per
    /// vector) and the rounding of both (`2·len·ε_mach` of each sum). `‖S‖₂` is bounded below
    /// by the largest diagonal entry `c·(S[w]_i − w_i)`.
    pub(crate) fn relaxed_plan(
        &self,
        data: &super::points::KernelData,
        accuracy: f64,
    ) -> Option<(LatticeSum, f64)> {
        let super::points::Geometry::Lattice { coords, .. } = &data.geometry else {
            return None;
        };
        if !(accuracy.is_finite() && accuracy > 0.0) || data.len() == 0 {
            return None;
        }
        let w = &data.weights;
        let sqrt_w: Vec<f64> = w.iter().map(|v| v.sqrt()).collect();
        let norm_lower = (0..data.len())
            .map(|i| data.c * (self.degree[i] - w[i]))
            .fold(0.0f64, f64::max);
        if !(norm_lower > 0.0 && norm_lower.is_finite()) {
            return None;
        }
        let tight_sqrt = self.transform.transform(&sqrt_w);
        let interleaved: Vec<f64> = w.iter().zip(&sqrt_w).flat_map(|(a, r)| [*a, *r]).collect();
        let sqrt_w_max = sqrt_w.iter().copied().fold(0.0f64, f64::max);
        let total = data.total_weight();
        let total_sqrt: f64 = sqrt_w.iter().sum();
        let mut cut = accuracy;
        for _ in 0..RELAXED_ATTEMPTS {
            let candidate = LatticeTransform::plan(coords, &data.tables, cut)?;
            if candidate.reach() >= self.transform.reach() {
                return None;
            }
            // Both sums in one block transform (the same bits as two single ones).
            let both = candidate.transform_block(&interleaved, 2);
            let degree: Vec<f64> = both.iter().step_by(2).copied().collect();
            let relaxed_sqrt: Vec<f64> = both.iter().skip(1).step_by(2).copied().collect();
            let gamma = 2.0
                * (self.transform.summation_length() + candidate.summation_length()) as f64
                * f64::EPSILON;
            let dropped = (0..data.len())
                .map(|i| {
                    (self.degree[i] - degree[i]).abs()
                        + sqrt_w[i] * (tight_sqrt[i] - relaxed_sqrt[i]).abs()
                        + gamma * (self.degree[i] + sqrt_w[i] * tight_sqrt[i])
                })
                .fold(0.0f64, f64::max);
            let own = 2.0 * self.transform.cut * (total + sqrt_w_max * total_sqrt);
            let bound = data.c * (dropped + own) / norm_lower;
            if bound <= accuracy {
                return Some((LatticeSum::with_degree(data, candidate, degree), bound));
            }
            cut *= 0.5 * accuracy / bound;
        }
        None
    }
}

impl super::sum::KernelSum for LatticeSum {
    fn sums(&self, _data: &super::points::KernelData, q: &[f64]) -> Vec<f64> {
        self.transform.transform(q)
    }

    /// [`laplacian_block`](Self::laplacian_block) of one vector (the same bits).
    fn laplacian(&self, data: &super::points::KernelData, u: &[f64], out: &mut [f64]) -> f64 {
        self.laplacian_block(data, u, out, 1)[0]
    }

    /// Through one block transform, each vector shifted per group of points. The bound per
    /// vector: dropped factors (< the plan's cut on some axis) over the whole oscillation and
    /// recursive-summation rounding over each group's,
    /// `c·(3·cut·Σw·osc(u) + 2·len·ε_mach·max_G osc_G(u)·max_G |S[w]|)`.
    fn laplacian_block(
        &self,
        data: &super::points::KernelData,
        u: &[f64],
        out: &mut [f64],
        count: usize,
    ) -> Vec<f64> {
        let ranges = super::sum::shifted_laplacian_block(
            data,
            |q, count| self.transform.transform_block(q, count),
            &self.degree,
            u,
            out,
            count,
            self.groups.as_deref(),
        );
        let dropped = 3.0 * self.transform.cut * data.total_weight();
        let gamma = 2.0 * self.transform.summation_length() as f64 * f64::EPSILON;
        ranges
            .chunks_exact(self.degree_max.len())
            .map(|per_group| {
                let lo = per_group.iter().fold(f64::INFINITY, |m, r| m.min(r.0));
                let hi = per_group.iter().fold(f64::NEG_INFINITY, |m, r| m.max(r.1));
                let rounding = per_group
                    .iter()
                    .zip(&self.degree_max)
                    .map(|(r, d)| (r.1 - r.0) * d)
                    .fold(0.0f64, f64::max);
                data.c * (dropped * (hi - lo) + gamma * rounding)
            })
            .collect()
    }

    fn diagonal(&self, data: &super::points::KernelData) -> Vec<f64> {
        super::sum::diagonal_from_degrees(data, &self.degree)
    }

    fn describe(&self) -> String {
        format!("fast,separable-lattice,reach={}", self.transform.reach())
    }

    fn relaxed(
        &self,
        data: &super::points::KernelData,
        accuracy: f64,
    ) -> Option<(Box<dyn super::sum::KernelSum>, f64)> {
        self.relaxed_plan(data, accuracy)
            .map(|(plan, bound)| (Box::new(plan) as Box<dyn super::sum::KernelSum>, bound))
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
        let coords = super::super::points::random_lattice(
            0x1234_5678,
            count,
            [extent, extent, extent / 3 + 1],
        );
        let span = extent as usize + 2;
        let tables: [Vec<f64>; 3] = step.map(|h| {
            (0..=span)
                .map(|d| (-(d as f64 * h).powi(2) / (4.0 * t)).exp())
                .collect()
        });
        let q: Vec<f64> = (0..count).map(|i| ((i * 7 % 13) as f64) - 6.0).collect();
        let scale: f64 = q.iter().map(|v| v.abs()).sum();
        let direct: Vec<f64> = (0..count)
            .map(|i| {
                (0..count)
                    .map(|j| {
                        let d = |a: usize| (coords[a][i] - coords[a][j]).unsigned_abs() as usize;
                        tables[0][d(0)] * tables[1][d(1)] * tables[2][d(2)] * q[j]
                    })
                    .sum()
            })
            .collect();
        // The per-axis counts are the exact entry counts of every order's plan.
        let reach = tables.each_ref().map(|t| reach_of(t, FACTOR_CUT_FLOOR));
        for order in AXIS_ORDERS {
            let plan =
                LatticeTransform::plan_order(&coords, &tables, order, FACTOR_CUT_FLOOR).unwrap();
            let first = AxisCounts::new(&coords, order[2], reach[order[2]]);
            let last = AxisCounts::new(&coords, order[0], reach[order[0]]);
            assert_eq!(first.entries as usize, plan.active_y.len(), "{order:?}");
            let second: usize = plan
                .intervals
                .iter()
                .map(|&(a, b, _)| (b - a) as usize)
                .sum();
            assert_eq!(last.entries as usize, second, "{order:?}");
            let last_adds: usize = plan
                .ordered_x_range
                .iter()
                .map(|&(a, b)| (b - a) as usize)
                .sum();
            assert_eq!(last.window_adds as usize, last_adds, "{order:?}");
        }
        // Every axis order (each has its own sparse supports), and the planned one.
        let best = LatticeTransform::plan(&coords, &tables, FACTOR_CUT_FLOOR).unwrap();
        for plan in AXIS_ORDERS
            .iter()
            .map(|&o| LatticeTransform::plan_order(&coords, &tables, o, FACTOR_CUT_FLOOR).unwrap())
            .chain([best])
        {
            let fast = plan.transform(&q);
            let worst = (0..count).fold(0.0f64, |m, i| m.max((fast[i] - direct[i]).abs() / scale));
            assert!(worst < 1e-14, "t = {t}, reach {:?}: {worst:e}", plan.reach);
            // A block of 15 vectors (groups of 8, 4, 2 and 1 lanes: q, its reverse, q², …) is
            // 15 single transforms, bit for bit.
            let vectors: Vec<Vec<f64>> = (0..15)
                .map(|j| {
                    (0..count)
                        .map(|i| match j % 3 {
                            0 => q[i] * (j + 1) as f64,
                            1 => q[count - 1 - i] - j as f64,
                            _ => q[i] * q[(i + j) % count],
                        })
                        .collect()
                })
                .collect();
            let width = vectors.len();
            let mut interleaved = vec![0.0; width * count];
            for (j, v) in vectors.iter().enumerate() {
                for (i, x) in v.iter().enumerate() {
                    interleaved[width * i + j] = *x;
                }
            }
            let block = plan.transform_block(&interleaved, width);
            for (j, v) in vectors.iter().enumerate() {
                let single = plan.transform(v);
                for (i, x) in single.iter().enumerate() {
                    assert_eq!(
                        block[width * i + j].to_bits(),
                        x.to_bits(),
                        "vector {j}, point {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn separable_sums_equal_direct_sums() {
        // Wide kernel (no cut) and a narrow one (the cut at FACTOR_CUT_FLOOR is active).
        check(0.5, [0.1; 3], 700, 40);
        check(0.002, [0.1; 3], 700, 40);
        // Anisotropic steps: each pass uses its own axis' table (whatever the axis order).
        check(0.5, [0.05, 0.1, 0.2], 700, 40);
        check(0.004, [0.1, 0.03, 0.07], 700, 40);
        // A sparse shell: a narrow kernel in a wide box, where most columns are inactive at a
        // level and rows need several disjoint x intervals.
        check(0.01, [0.1; 3], 1500, 240);
        check(0.01, [0.1, 0.2, 0.05], 1500, 240);
        let table: Vec<f64> = (0..=60).map(|d| (-(d as f64).powi(2)).exp()).collect();
        let narrow = LatticeTransform::plan(
            &[vec![0, 50], vec![0, 0], vec![0, 0]],
            &[table.clone(), table.clone(), table],
            FACTOR_CUT_FLOOR,
        )
        .unwrap();
        assert_eq!(narrow.reach(), 7, "exp(−49) ≥ 1e-24 > exp(−64)");
        assert_eq!(narrow.transform(&[1.0, 2.0]), vec![1.0, 2.0]);
    }
}
