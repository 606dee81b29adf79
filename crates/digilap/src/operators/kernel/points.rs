//! The point set of a kernel sum: coordinates (on a lattice or general), weights and time, with
//! the pairwise kernel every strategy evaluates.

use crate::numeric::vec3::value_range;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Point coordinates: integer lattice coordinates (points = step ⊙ coords, one step per axis) or
/// general positions.
#[derive(Clone, Debug)]
pub(crate) enum Geometry {
    /// Points `(step[0]·x, step[1]·y, step[2]·z)` (surfel centroids lie on `diag(s/2)·Z³` in the
    /// grid frame): the kernel factorises into per-axis tables.
    Lattice {
        coords: [Vec<i32>; 3],
        step: [f64; 3],
    },
    /// General positions (length units).
    Points { coords: [Vec<f64>; 3] },
}

/// Points, weights `w ≥ 0` and time `t` of `(L u)_i = c Σ_j K_ij w_j (u_j − u_i)`,
/// `K_ij = exp(−|x_i − x_j|²/4t)`, `c = 1/(4πt²)`.
#[derive(Clone, Debug)]
pub(crate) struct KernelData {
    pub(crate) geometry: Geometry,
    pub(crate) weights: Vec<f64>,
    /// Kernel time (length²).
    pub(crate) t: f64,
    /// `1/(4πt²)`.
    pub(crate) c: f64,
    /// Per-axis kernel tables for lattice geometry: `tables[a][d] = exp(−(step[a]·d)²/4t)`.
    pub(crate) tables: [Vec<f64>; 3],
    /// Bounding-box diagonal of the points (length units).
    pub(crate) diameter: f64,
    /// The lattice points' separate groups, computed on first use
    /// ([`super::lattice::separate_groups`]).
    pub(crate) groups: std::sync::OnceLock<Option<std::sync::Arc<PointGroups>>>,
}

impl KernelData {
    /// The data of `geometry` with `weights` (one per point) at time `t > 0` (checked by the
    /// caller). `O(N + span)`.
    pub(crate) fn new(geometry: Geometry, weights: Vec<f64>, t: f64) -> KernelData {
        let (tables, diameter) = match &geometry {
            Geometry::Lattice { coords, step } => {
                let mut diag2 = 0.0;
                let mut tables: [Vec<f64>; 3] = Default::default();
                for (a, c) in coords.iter().enumerate() {
                    let (lo, hi) = c
                        .iter()
                        .fold((i32::MAX, i32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
                    let span = if c.is_empty() {
                        0
                    } else {
                        i64::from(hi) - i64::from(lo)
                    };
                    diag2 += (span as f64 * step[a]).powi(2);
                    tables[a] = (0..=span)
                        .map(|d| (-(d as f64 * step[a]).powi(2) / (4.0 * t)).exp())
                        .collect();
                }
                (tables, diag2.sqrt())
            }
            Geometry::Points { coords } => {
                let mut diag2 = 0.0;
                for c in coords {
                    let (lo, hi) = value_range(c);
                    if lo <= hi {
                        diag2 += (hi - lo).powi(2);
                    }
                }
                (Default::default(), diag2.sqrt())
            }
        };
        KernelData {
            geometry,
            weights,
            t,
            c: 1.0 / (4.0 * PI * t * t),
            tables,
            diameter,
            groups: std::sync::OnceLock::new(),
        }
    }

    /// Number of points.
    pub(crate) fn len(&self) -> usize {
        self.weights.len()
    }

    /// `Σ_j w_j`.
    pub(crate) fn total_weight(&self) -> f64 {
        self.weights.iter().sum()
    }

    /// The points as coordinates (length units).
    pub(crate) fn points(&self) -> Vec<[f64; 3]> {
        (0..self.len())
            .map(|i| match &self.geometry {
                Geometry::Lattice { coords, step } => {
                    [0, 1, 2].map(|a| f64::from(coords[a][i]) * step[a])
                }
                Geometry::Points { coords } => [0, 1, 2].map(|a| coords[a][i]),
            })
            .collect()
    }

    /// `K(i, j)` for the pair (no `exp` on a lattice).
    #[inline]
    pub(crate) fn kernel(&self, i: usize, j: usize) -> f64 {
        match &self.geometry {
            Geometry::Lattice { coords, .. } => {
                let d = |a: usize| (coords[a][i] - coords[a][j]).unsigned_abs() as usize;
                self.tables[0][d(0)] * self.tables[1][d(1)] * self.tables[2][d(2)]
            }
            Geometry::Points { coords } => {
                let d2: f64 = (0..3).map(|a| (coords[a][i] - coords[a][j]).powi(2)).sum();
                (-d2 / (4.0 * self.t)).exp()
            }
        }
    }

    /// Squared distance of the pair (length units²).
    #[inline]
    pub(crate) fn dist2(&self, i: usize, j: usize) -> f64 {
        match &self.geometry {
            Geometry::Lattice { coords, step } => {
                if step[0] == step[1] && step[1] == step[2] {
                    let d2: i64 = (0..3)
                        .map(|a| i64::from(coords[a][i] - coords[a][j]).pow(2))
                        .sum();
                    d2 as f64 * step[0] * step[0]
                } else {
                    (0..3)
                        .map(|a| (f64::from(coords[a][i] - coords[a][j]) * step[a]).powi(2))
                        .sum()
                }
            }
            Geometry::Points { coords } => {
                (0..3).map(|a| (coords[a][i] - coords[a][j]).powi(2)).sum()
            }
        }
    }

    /// `Σ_j K_ij w_j (u_j − u_i)` over all `j` (the differences inside: the O(t) cancellation
    /// between the two halves of the Laplacian costs no accuracy). `O(N)`.
    pub(crate) fn row_sum(&self, i: usize, u: &[f64]) -> f64 {
        let n = self.len();
        let ui = u[i];
        let mut acc = 0.0;
        if let Geometry::Lattice { coords, .. } = &self.geometry {
            let (xi, yi, zi) = (coords[0][i], coords[1][i], coords[2][i]);
            let [tx, ty, tz] = &self.tables;
            for j in 0..n {
                let k = tx[(coords[0][j] - xi).unsigned_abs() as usize]
                    * ty[(coords[1][j] - yi).unsigned_abs() as usize]
                    * tz[(coords[2][j] - zi).unsigned_abs() as usize];
                acc += k * self.weights[j] * (u[j] - ui);
            }
        } else {
            for j in 0..n {
                acc += self.kernel(i, j) * self.weights[j] * (u[j] - ui);
            }
        }
        acc
    }
}

/// The distinct values of `coords` (one axis' lattice coordinates), sorted: the axis' levels.
/// `O(N log N)`.
pub(crate) fn sorted_levels(coords: &[i32]) -> Vec<i32> {
    let mut levels = coords.to_vec();
    levels.par_sort_unstable();
    levels.dedup();
    levels
}

/// Points in groups that a transform's sums never couple (no sum of a point reads a point of
/// another group), so that a Laplacian may be shifted by a constant per group, exactly.
#[derive(Clone, Debug)]
pub(crate) struct PointGroups {
    /// The group of each point.
    pub(crate) label: Vec<u32>,
    /// Number of groups.
    pub(crate) count: usize,
}

/// `count` pseudo-random lattice points (per axis coordinates in `−e/2..e/2` for the axis'
/// extent `e`), reproducible from `seed`: repeated columns and rows for the transforms' tests.
#[cfg(test)]
pub(crate) fn random_lattice(seed: u64, count: usize, extent: [i32; 3]) -> [Vec<i32>; 3] {
    let mut state = seed;
    let mut next = |m: i32| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) % m as u64) as i32 - m / 2
    };
    let pts: Vec<[i32; 3]> = (0..count).map(|_| extent.map(&mut next)).collect();
    [0, 1, 2].map(|a| pts.iter().map(|p| p[a]).collect())
}
