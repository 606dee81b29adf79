//! The planned transform: the cost model, the axis order and the sparse pass layout.

use super::*;

/// The six axis orders of the passes.
pub(super) const AXIS_ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// The cost model's weights, in the planner's unit (one step of a table-driven pass, ≈ 1.5 ns
/// on one core): per multiply-add of a pass, and per stored first and second pass sum (a first
/// pass sum walks its column's points, a second pass sum moves its window). Fitted to the six
/// axis orders of bunny-128 at spacing (1, 1, 2), one thread: 0.3 ns, 17 ns and 20 ns.
pub(super) const MULTIPLY_ADD_COST: f64 = 0.2;
pub(super) const FIRST_PASS_ENTRY_COST: f64 = 11.0;
pub(super) const SECOND_PASS_ENTRY_COST: f64 = 13.0;

/// Mean fill of a second pass window: the share of the `2·reach + 1` lattice steps along the
/// pass axis that hold a first pass sum (0.29–0.38 measured on bunny-128 and torus-knot-256 at
/// t = 3 voxel²; the axis order estimate only needs it to weigh the pass's reach).
pub(super) const SECOND_PASS_FILL: f64 = 0.33;

/// Largest intermediate array (entries) a transform may allocate.
pub(super) const MAX_ENTRIES: usize = 1 << 27;

/// The planned separable transform of a fixed lattice point set.
///
/// Both intermediate arrays are sparse: the first pass is evaluated only where its result is
/// not identically zero (z levels within reach of a column's points), the second only where the
/// last pass reads it (x levels within reach of a row's points). Each stored sum adds the
/// nonzero terms of the dense passes (by [`multiply_add_group`]), so the sparsity only drops
/// zeros; it makes the cost follow the occupied shell rather than the box (a surface in a
/// large box leaves most of the dense arrays zero or unread).
pub(crate) struct LatticeTransform {
    pub(super) n: usize,
    /// Per pass axis (0: the x pass, 1: y, 2: z, after the axis permutation):
    /// `tables[a][d] = exp(−(step_a·d)²/4t)` for `d ≤ reach[a]`.
    pub(super) tables: [Vec<f64>; 3],
    pub(super) reach: [i64; 3],
    /// Factors below this were dropped (see [`factor_cut`]).
    pub(super) cut: f64,
    pub(super) z_levels: Vec<i32>,
    pub(super) x_levels: Vec<i32>,
    /// Columns sorted by `(x, y)`: their point range in `column_points`.
    pub(super) column_start: Vec<u32>,
    /// `(point, z)` sorted by column.
    pub(super) column_points: Vec<(u32, i32)>,
    /// First pass output, per z level `zi`: the columns with a point within reach,
    /// `active_start[zi]..active_start[zi + 1]` in `active_column` and `active_y` (column
    /// index and its y, in column order; split because the second pass reads only the y);
    /// `block_start[zi·(nx + 1) + xi]` is where those of x level `xi` begin.
    pub(super) active_start: Vec<u32>,
    pub(super) active_column: Vec<u32>,
    pub(super) active_y: Vec<i32>,
    pub(super) block_start: Vec<u32>,
    /// Rows `(z level, y)` of the points sorted by level then y: `row_y[r]`, with
    /// `level_rows[zi]..[zi + 1]` the rows of level `zi`; per row the x-level intervals the last
    /// pass reads,
    /// `intervals[row_intervals[r]..row_intervals[r + 1]]` as `(first, end, offset)` with
    /// `offset` the position of `first` in the row's second pass output, and the row's points
    /// `row_order[row_points[r]..row_points[r + 1]]`.
    pub(super) row_y: Vec<i32>,
    pub(super) level_rows: Vec<u32>,
    pub(super) row_intervals: Vec<u32>,
    pub(super) intervals: Vec<(u32, u32, u32)>,
    pub(super) row_points: Vec<u32>,
    /// The points in row order, and per position in that order: the point's x coordinate, the
    /// x levels within reach `[a, b)`, and where `a` sits in its row's second pass output.
    pub(super) row_order: Vec<u32>,
    pub(super) ordered_x: Vec<i32>,
    pub(super) ordered_x_range: Vec<(u32, u32)>,
    pub(super) ordered_offset: Vec<u32>,
    /// The cost model, in the planner's unit (see [`cost`](Self::cost)).
    pub(super) cost: f64,
}

/// The level-index range `[a, b)` of `levels` (sorted) within `reach` of `v`.
pub(super) fn within(levels: &[i32], v: i32, reach: i64) -> (u32, u32) {
    let v = i64::from(v);
    let a = levels.partition_point(|&l| i64::from(l) < v - reach);
    let b = levels.partition_point(|&l| i64::from(l) <= v + reach);
    (a as u32, b as u32)
}

/// Merges `[a, b)` ranges sorted by `a` into disjoint ones, in place of `out`.
pub(super) fn merge_ranges(ranges: impl Iterator<Item = (u32, u32)>, out: &mut Vec<(u32, u32)>) {
    out.clear();
    for (a, b) in ranges {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
}

/// The reach (lattice steps) of a kernel table: its last factor not below `cut`.
pub(super) fn reach_of(table: &[f64], cut: f64) -> i64 {
    table.iter().rposition(|&v| v >= cut).unwrap_or(0) as i64
}

/// What a pass along one axis costs, whatever the order of the others: over the lines of
/// points along the axis, the merged ranges of levels within reach of a line's points.
///
/// They give the exact entry counts of a plan (`entries` is its first pass output when the
/// axis goes first, and its second pass output when it goes last) and its first and last pass
/// multiply-adds; the second pass's are estimated from its reach (see [`SECOND_PASS_FILL`]).
pub(super) struct AxisCounts {
    /// Σ over lines of the merged range lengths.
    pub(super) entries: f64,
    /// Σ over lines of the merged range lengths times the line's point count (the first pass
    /// walks a column's points for each of its sums).
    pub(super) column_adds: f64,
    /// Σ over points of the levels within reach (the last pass's terms).
    pub(super) window_adds: f64,
}

impl AxisCounts {
    /// The counts of `axis`, O(n log n) (one sort of the points by line).
    pub(super) fn new(coords: &[Vec<i32>; 3], axis: usize, reach: i64) -> AxisCounts {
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
    pub(super) fn order_cost(counts: &[AxisCounts], reach: &[i64; 3], order: [usize; 3]) -> f64 {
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
    pub(super) fn plan_order(
        coords: &[Vec<i32>; 3],
        tables: &[Vec<f64>; 3],
        order: [usize; 3],
        cut: f64,
    ) -> Option<LatticeTransform> {
        let permuted = order.map(|a| coords[a].clone());
        Self::plan_ordered(&permuted, order.map(|a| &tables[a]), cut)
    }

    /// [`plan`](Self::plan) for one axis order: passes along axis 2, then 1, then 0.
    pub(super) fn plan_ordered(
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
    pub(super) fn spans(&self, r: usize) -> &[(u32, u32, u32)] {
        &self.intervals[self.row_intervals[r] as usize..self.row_intervals[r + 1] as usize]
    }

    /// One second pass sum of a block (`acc`, `b` values): the first pass sums `g1` of the
    /// level's active columns `window` (indices into `active_y`, the level's starting at
    /// `first_active`) weighted by the y factors to row `r`.
    #[inline(always)]
    pub(super) fn second_pass_sum(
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
    pub(super) fn level_entries(&self, zi: usize) -> (Vec<usize>, Vec<(u32, u32)>) {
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
    pub(super) fn slide(
        &self,
        (mut l, mut h): (usize, usize),
        end: usize,
        r: usize,
    ) -> (usize, usize) {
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
