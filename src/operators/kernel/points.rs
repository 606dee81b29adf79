//! The point set of a kernel sum: coordinates (on a lattice or general), weights and time, with
//! the pairwise kernel every strategy evaluates.

use crate::numeric::vec3::value_range;
use std::f64::consts::PI;

/// Point coordinates: integer lattice coordinates (points = step·coords) or general positions.
#[derive(Clone, Debug)]
pub(crate) enum Geometry {
    /// Points `step·coords` (surfel centroids lie on `(h/2)Z³`): the kernel factorises into
    /// per-axis tables.
    Lattice { coords: [Vec<i32>; 3], step: f64 },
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
    /// Per-axis kernel table for lattice geometry: `table[d] = exp(−(step·d)²/4t)`.
    pub(crate) table: Vec<f64>,
    /// Bounding-box diagonal of the points (length units).
    pub(crate) diameter: f64,
}

impl KernelData {
    /// The data of `geometry` with `weights` (one per point) at time `t > 0` (checked by the
    /// caller). `O(N + span)`.
    pub(crate) fn new(geometry: Geometry, weights: Vec<f64>, t: f64) -> KernelData {
        let (table, diameter) = match &geometry {
            Geometry::Lattice { coords, step } => {
                let mut span = 0i64;
                let mut diag2 = 0.0;
                for c in coords {
                    let (lo, hi) = c
                        .iter()
                        .fold((i32::MAX, i32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
                    let s = if c.is_empty() {
                        0
                    } else {
                        i64::from(hi) - i64::from(lo)
                    };
                    span = span.max(s);
                    diag2 += (s as f64 * step).powi(2);
                }
                let table = (0..=span)
                    .map(|d| (-(d as f64 * step).powi(2) / (4.0 * t)).exp())
                    .collect();
                (table, diag2.sqrt())
            }
            Geometry::Points { coords } => {
                let mut diag2 = 0.0;
                for c in coords {
                    let (lo, hi) = value_range(c);
                    if lo <= hi {
                        diag2 += (hi - lo).powi(2);
                    }
                }
                (Vec::new(), diag2.sqrt())
            }
        };
        KernelData {
            geometry,
            weights,
            t,
            c: 1.0 / (4.0 * PI * t * t),
            table,
            diameter,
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
                    [0, 1, 2].map(|a| f64::from(coords[a][i]) * step)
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
                self.table[d(0)] * self.table[d(1)] * self.table[d(2)]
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
                let d2: i64 = (0..3)
                    .map(|a| i64::from(coords[a][i] - coords[a][j]).pow(2))
                    .sum();
                d2 as f64 * step * step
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
            let t = &self.table;
            for j in 0..n {
                let k = t[(coords[0][j] - xi).unsigned_abs() as usize]
                    * t[(coords[1][j] - yi).unsigned_abs() as usize]
                    * t[(coords[2][j] - zi).unsigned_abs() as usize];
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
