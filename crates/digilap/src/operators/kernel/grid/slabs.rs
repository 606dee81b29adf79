//! Spreading and gathering on lattice points by z slabs, with each point's stencil footprint.

use super::*;

/// Lattice points laid out for [`GridTransform::transform_lattice`]: grouped by z level, with
/// each lattice level's stencil (first grid index and `2m+1` weights) computed once per axis
/// instead of once per point, and per level the part of the grid plane its points touch.
pub(crate) struct LatticeSlabs {
    pub(super) stencil: usize,
    /// The grid's x dimension.
    pub(super) width: usize,
    /// Per axis: per lattice level, the first grid index of its stencil; `weights[a]` holds the
    /// stencil weights, level-major.
    pub(super) first: [Vec<usize>; 3],
    pub(super) weights: [Vec<f64>; 3],
    /// Per point: its x, y and z level.
    pub(super) level_of: [Vec<u32>; 3],
    /// Point ids sorted by z level; `level_start[l]..level_start[l + 1]` are level `l`'s.
    pub(super) order: Vec<u32>,
    pub(super) level_start: Vec<u32>,
    /// Per z level, the touched rows of its plane: `rows[l]` = `(y, x_first, x_end)` sorted by
    /// y (grid indices).
    pub(super) rows: Vec<Vec<(u32, u32, u32)>>,
}

impl LatticeSlabs {
    /// The layout of lattice `coords` (steps `step`) on the grid of `plan`. `O(N·(2m+1))`.
    pub(crate) fn new(plan: &GridTransform, coords: &[Vec<i32>; 3], step: [f64; 3]) -> Self {
        let m = plan.stencil();
        let mut first: [Vec<usize>; 3] = Default::default();
        let mut weights: [Vec<f64>; 3] = Default::default();
        let mut level_of: [Vec<u32>; 3] = Default::default();
        for a in 0..3 {
            let levels = crate::operators::kernel::points::sorted_levels(&coords[a]);
            let mut w = vec![0.0; levels.len() * m];
            first[a] = levels
                .iter()
                .zip(w.chunks_exact_mut(m))
                .map(|(&l, out)| plan.weights(f64::from(l) * step[a], a, out))
                .collect();
            weights[a] = w;
            level_of[a] = coords[a]
                .par_iter()
                .map(|c| levels.binary_search(c).unwrap_or(0) as u32)
                .collect();
        }
        let n = coords[0].len();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.par_sort_unstable_by_key(|&p| (level_of[2][p as usize], level_of[1][p as usize]));
        let levels = first[2].len();
        let mut level_start = vec![0u32; levels + 1];
        for &p in &order {
            level_start[level_of[2][p as usize] as usize + 1] += 1;
        }
        for l in 0..levels {
            level_start[l + 1] += level_start[l];
        }
        let mut slabs = LatticeSlabs {
            stencil: m,
            width: plan.dims[0],
            first,
            weights,
            level_of,
            order,
            level_start,
            rows: Vec::new(),
        };
        slabs.rows = (0..levels)
            .into_par_iter()
            .map(|l| {
                // Per grid row of the level: the first and last touched x.
                let points = slabs.points(l);
                let stencil_of = |a: usize, p: u32| slabs.stencil(a, p).0 as u32;
                let y_lo = points.iter().map(|&p| stencil_of(1, p)).min().unwrap_or(0);
                let y_hi = points.iter().map(|&p| stencil_of(1, p)).max().unwrap_or(0);
                let mut spans = vec![(u32::MAX, 0u32); (y_hi - y_lo) as usize + m];
                for &p in points {
                    let (x0, y0) = (stencil_of(0, p), stencil_of(1, p));
                    for span in &mut spans[(y0 - y_lo) as usize..][..m] {
                        *span = (span.0.min(x0), span.1.max(x0 + m as u32));
                    }
                }
                let rows: Vec<(u32, u32, u32)> = spans
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| s.0 < s.1)
                    .map(|(i, s)| (y_lo + i as u32, s.0, s.1))
                    .collect();
                rows
            })
            .collect();
        slabs
    }

    /// Number of points.
    pub(super) fn len(&self) -> usize {
        self.order.len()
    }

    /// Number of z levels.
    pub(super) fn levels(&self) -> usize {
        self.level_start.len() - 1
    }

    /// The points of z level `l`.
    pub(super) fn points(&self, l: usize) -> &[u32] {
        &self.order[self.level_start[l] as usize..self.level_start[l + 1] as usize]
    }

    /// The stencil of level `l` of axis `a`: first grid index and weights.
    #[inline]
    pub(super) fn axis_stencil(&self, a: usize, l: usize) -> (usize, &[f64]) {
        let m = self.stencil;
        (self.first[a][l], &self.weights[a][l * m..(l + 1) * m])
    }

    /// The stencil of point `p` along axis `a` (x or y).
    #[inline]
    pub(super) fn stencil(&self, a: usize, p: u32) -> (usize, &[f64]) {
        self.axis_stencil(a, self.level_of[a][p as usize] as usize)
    }

    /// The z stencil of z level `l`.
    pub(super) fn level_stencil(&self, l: usize) -> (usize, &[f64]) {
        self.axis_stencil(2, l)
    }

    /// The touched part of level `l`'s plane.
    pub(super) fn footprint(&self, l: usize) -> Footprint<'_> {
        Footprint::new(&self.rows[l], self.width)
    }

    /// `count` contiguous runs of z levels with about equal point counts.
    pub(super) fn runs(&self, count: usize) -> Vec<std::ops::Range<usize>> {
        let levels = self.levels();
        let per_run = self.len().div_ceil(count.max(1)).max(1);
        let mut runs = Vec::new();
        let mut start = 0;
        for l in 0..levels {
            let done = (self.level_start[l + 1] - self.level_start[start]) as usize;
            if done >= per_run || l + 1 == levels {
                runs.push(start..l + 1);
                start = l + 1;
            }
        }
        runs
    }
}

/// The touched rows of one level's plane, stored packed: row `r` of `rows` (grid row `y`,
/// columns `x_first..x_end`) at `offset[r]` in the level's buffer.
pub(super) struct Footprint<'a> {
    pub(super) rows: &'a [(u32, u32, u32)],
    pub(super) offset: Vec<usize>,
    /// The grid's row length (x dimension).
    pub(super) width: usize,
}

impl<'a> Footprint<'a> {
    pub(super) fn new(rows: &'a [(u32, u32, u32)], width: usize) -> Self {
        let mut offset = Vec::with_capacity(rows.len() + 1);
        let mut total = 0;
        for &(_, a, b) in rows {
            offset.push(total);
            total += (b - a) as usize;
        }
        offset.push(total);
        Footprint {
            rows,
            offset,
            width,
        }
    }

    /// Values in the level's buffer.
    pub(super) fn len(&self) -> usize {
        self.offset[self.rows.len()]
    }

    /// The buffer ranges of a point's stencil rows `y0..y0 + m`, columns `x0..x0 + m`: the
    /// point touched all of them, so they are consecutive rows of the footprint.
    #[inline]
    pub(super) fn stencil_rows(
        &self,
        y0: usize,
        x0: usize,
        m: usize,
    ) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let r0 = self.rows.partition_point(|row| (row.0 as usize) < y0);
        (r0..r0 + m).map(move |r| {
            let start = self.offset[r] + (x0 - self.rows[r].1 as usize);
            start..start + m
        })
    }

    /// Calls `visit(offset in the grid plane, buffer range)` for each touched row.
    pub(super) fn for_each_span(&self, mut visit: impl FnMut(usize, std::ops::Range<usize>)) {
        for (r, &(y, a, _)) in self.rows.iter().enumerate() {
            visit(
                y as usize * self.width + a as usize,
                self.offset[r]..self.offset[r + 1],
            );
        }
    }
}
