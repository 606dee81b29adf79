//! Truncated kernel sums over cells: every pair closer than a tolerance-derived radius, with the
//! skipped far field bounded a posteriori and the radius grown until the bound meets ε.

use super::all_pairs::AllPairs;
use super::points::KernelData;
use super::sum::{laplacian_exponent, radius, tail_exponent, KernelSum};
use crate::numeric::vec3::{bounding_box, value_range};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// Points sorted into cubic cells of side ≥ a truncation radius, with the worst far-field
/// weight `max_C Σ_{far C'} w(C')·exp(−d_min(C, C')²/4t)` used by the truncation bound.
#[derive(Debug)]
pub(crate) struct CellIndex {
    radius: f64,
    /// Cell side (≥ radius).
    cell: f64,
    dims: [usize; 3],
    reach: i64,
    /// Point ids sorted by cell.
    order: Vec<u32>,
    /// `start[c]..start[c + 1]` are the points of cell `c` in `order`.
    start: Vec<u32>,
    cell_of: Vec<[i64; 3]>,
    worst_tail: f64,
}

impl CellIndex {
    /// The cells of side ≥ `radius` holding `points`, without the far-field bound (for
    /// neighbour queries only, e.g. a truncated sparse matrix).
    pub(crate) fn neighbours(points: &[[f64; 3]], radius: f64) -> CellIndex {
        let n = points.len();
        let (lo, hi) = bounding_box(points);
        // Bound the cell array by ~8 cells per point: larger cells stay correct, just slower.
        let volume_cells = (0..3)
            .map(|a| (hi[a] - lo[a]) / radius + 1.0)
            .product::<f64>();
        let cell = if volume_cells > 8.0 * n as f64 + 1e6 {
            radius * (volume_cells / (8.0 * n as f64 + 1e6)).cbrt()
        } else {
            radius
        };
        let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / cell).floor() as usize + 1);
        let cell_of: Vec<[i64; 3]> = points
            .iter()
            .map(|p| {
                [0, 1, 2].map(|a| (((p[a] - lo[a]) / cell).floor() as i64).min(dims[a] as i64 - 1))
            })
            .collect();
        let index =
            |c: [i64; 3]| c[0] as usize + dims[0] * (c[1] as usize + dims[1] * c[2] as usize);
        let mut keyed: Vec<(usize, u32)> = (0..n).map(|i| (index(cell_of[i]), i as u32)).collect();
        keyed.par_sort_unstable();
        let ncells = dims[0] * dims[1] * dims[2];
        let mut start = vec![0u32; ncells + 1];
        for &(c, _) in &keyed {
            start[c + 1] += 1;
        }
        for c in 0..ncells {
            start[c + 1] += start[c];
        }
        let order: Vec<u32> = keyed.iter().map(|&(_, j)| j).collect();
        CellIndex {
            radius,
            cell,
            dims,
            reach: (radius / cell).ceil() as i64,
            order,
            start,
            cell_of,
            worst_tail: 0.0,
        }
    }

    /// The index with its far-field bound for `weights` at time `t`.
    fn new(points: &[[f64; 3]], weights: &[f64], radius: f64, t: f64) -> CellIndex {
        let mut index = CellIndex::neighbours(points, radius);
        index.worst_tail = index.far_field_bound(weights, t);
        index
    }

    /// `max_C Σ_{far C'} w(C')·exp(−d_min(C, C')²/4t)`, with per-axis factors
    /// `E[k] = exp(−(cell·max(0, k − 1))²/4t)`.
    fn far_field_bound(&self, weights: &[f64], t: f64) -> f64 {
        let (dims, cell, reach) = (self.dims, self.cell, self.reach);
        let mut occupied: Vec<([i64; 3], f64)> = Vec::new();
        for c in 0..dims[0] * dims[1] * dims[2] {
            let (a, b) = (self.start[c] as usize, self.start[c + 1] as usize);
            if a < b {
                let w: f64 = self.order[a..b].iter().map(|&j| weights[j as usize]).sum();
                let ci = [
                    c % dims[0],
                    (c / dims[0]) % dims[1],
                    c / (dims[0] * dims[1]),
                ];
                occupied.push((ci.map(|v| v as i64), w));
            }
        }
        let span = dims.iter().copied().max().unwrap_or(1);
        let e: Vec<f64> = (0..=span)
            .map(|k| (-(cell * (k.max(1) - 1) as f64).powi(2) / (4.0 * t)).exp())
            .collect();
        if occupied.len() > 20000 {
            // Too many cells to pair up: the crude bound with all the weight at distance R.
            weights.iter().sum::<f64>() * (-self.radius * self.radius / (4.0 * t)).exp()
        } else {
            occupied
                .par_iter()
                .map(|(ci, _)| {
                    occupied
                        .iter()
                        .filter(|(cj, _)| (0..3).any(|a| (ci[a] - cj[a]).abs() > reach))
                        .map(|(cj, w)| {
                            let f = |a: usize| e[(ci[a] - cj[a]).unsigned_abs() as usize];
                            w * f(0) * f(1) * f(2)
                        })
                        .sum::<f64>()
                })
                .fold(|| 0.0f64, f64::max)
                .reduce(|| 0.0, f64::max)
        }
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Calls `f(j)` for every point `j` in the cells neighbouring point `i`'s (within `reach`):
    /// every point closer to `i` than the radius, and some farther ones.
    pub(crate) fn for_each_neighbour(&self, i: usize, mut f: impl FnMut(usize)) {
        let (c, dims, reach) = (self.cell_of[i], self.dims, self.reach);
        for z in (c[2] - reach).max(0)..=(c[2] + reach).min(dims[2] as i64 - 1) {
            for y in (c[1] - reach).max(0)..=(c[1] + reach).min(dims[1] as i64 - 1) {
                let x0 = (c[0] - reach).max(0) as usize;
                let x1 = ((c[0] + reach) as usize).min(dims[0] - 1);
                let a = self.index([x0, y as usize, z as usize]);
                let b = self.index([x1, y as usize, z as usize]);
                // Cells x0..=x1 of this row are contiguous in the sorted order.
                for &j in &self.order[self.start[a] as usize..self.start[b + 1] as usize] {
                    f(j as usize);
                }
            }
        }
    }
}

/// Cell indices keyed by radius: threads applying with different radii (the truncation loop
/// grows the radius per vector) each find theirs instead of evicting each other's.
#[derive(Default)]
struct CellCache {
    built: Mutex<Vec<Arc<CellIndex>>>,
}

impl CellCache {
    /// Indices kept at once; the oldest goes first.
    const CAPACITY: usize = 4;

    fn get(&self, data: &KernelData, radius: f64) -> Arc<CellIndex> {
        let mut built = self.built.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(c) = built.iter().find(|c| c.radius == radius) {
            return c.clone();
        }
        let index = Arc::new(CellIndex::new(
            &data.points(),
            &data.weights,
            radius,
            data.t,
        ));
        if built.len() == Self::CAPACITY {
            built.remove(0);
        }
        built.push(index.clone());
        index
    }
}

/// Truncated sums at relative tolerance ε (the strategy of [`super::KernelEvaluation::Truncated`],
/// and of `Fast` where no transform pays off): `max |Lu − L_exact u| ≤ ε·max |L_exact u|` for
/// every applied vector, by radii grown until the a-posteriori far-field bound meets ε; all
/// pairs once the radius covers the point set. `O(N·neighbours)`.
pub(crate) struct Truncated {
    tolerance: f64,
    cache: CellCache,
}

impl Truncated {
    pub(crate) fn new(tolerance: f64) -> Truncated {
        Truncated {
            tolerance,
            cache: CellCache::default(),
        }
    }

    /// The cell index of `radius` (built once per radius, shared by threads).
    pub(crate) fn cells(&self, data: &KernelData, radius: f64) -> Arc<CellIndex> {
        self.cache.get(data, radius)
    }

    /// `out = L u` over the pairs in neighbouring cells of side ≥ `radius` (every pair closer
    /// than `radius` is included). Returns a bound on `max |out − L_exact u|`: per target cell,
    /// `c·osc(u)·Σ_{far cells} w(cell)·exp(−d_min²/4t)` with `d_min` the cell-to-cell distance.
    fn apply_cells(&self, data: &KernelData, u: &[f64], out: &mut [f64], radius: f64) -> f64 {
        let cc = self.cells(data, radius);
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            // Cancelled: the remaining rows are skipped (the caller then returns the error).
            if crate::context::cancelled() {
                return;
            }
            let mut acc = 0.0;
            cc.for_each_neighbour(i, |j| {
                acc += data.kernel(i, j) * data.weights[j] * (u[j] - u[i])
            });
            *o = data.c * acc;
        });
        let (ulo, uhi) = value_range(u);
        data.c * (uhi - ulo) * cc.worst_tail
    }
}

impl KernelSum for Truncated {
    /// Sums within the radius where a unit Gaussian falls to `ε·10⁻³`.
    fn sums(&self, data: &KernelData, q: &[f64]) -> Vec<f64> {
        let r = radius(data.t, tail_exponent(1.0, self.tolerance * 1e-3));
        if r >= data.diameter {
            return AllPairs.sums(data, q);
        }
        let cc = self.cells(data, r);
        (0..data.len())
            .into_par_iter()
            .map(|i| {
                let mut acc = 0.0;
                if crate::context::cancelled() {
                    return acc;
                }
                cc.for_each_neighbour(i, |j| acc += data.kernel(i, j) * q[j]);
                acc
            })
            .collect()
    }

    fn laplacian(&self, data: &KernelData, u: &[f64], out: &mut [f64]) -> f64 {
        let tolerance = self.tolerance;
        // First radius from the crude bound, then grow the exponent by 7 (a factor e^{−7}).
        let mut exponent = laplacian_exponent(data, tolerance);
        loop {
            let r = radius(data.t, exponent);
            if r >= data.diameter {
                return AllPairs.laplacian(data, u, out);
            }
            let bound = self.apply_cells(data, u, out, r);
            let max_out = out.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if bound * (1.0 + tolerance) <= tolerance * max_out
                || bound == 0.0
                || crate::context::cancelled()
            {
                return bound;
            }
            exponent += 7.0;
        }
    }

    /// Degrees over the cells of the first truncation radius (within ε of the exact ones).
    fn diagonal(&self, data: &KernelData) -> Vec<f64> {
        let r = radius(data.t, laplacian_exponent(data, self.tolerance));
        if r >= data.diameter {
            return AllPairs.diagonal(data);
        }
        let cc = self.cells(data, r);
        (0..data.len())
            .into_par_iter()
            .map(|i| {
                let mut acc = 0.0;
                if crate::context::cancelled() {
                    return acc;
                }
                cc.for_each_neighbour(i, |j| {
                    if j != i {
                        acc += data.kernel(i, j) * data.weights[j];
                    }
                });
                -data.c * acc
            })
            .collect()
    }

    fn describe(&self) -> String {
        "truncated".into()
    }
}
