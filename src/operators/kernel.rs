//! Gaussian-kernel Laplacians: the paper's heat operator `L_h^*` (eqs. 10–11) and Belkin et
//! al.'s mesh Laplacian (eq. 9).
//!
//! Both are `(L u)_i = c Σ_j K_ij w_j (u_j − u_i)` with `K_ij = exp(−|x_i − x_j|²/4t)`,
//! `c = 1/(4πt²)`: for `heat` the points are surfel centroids and `w = μ`; for `mesh` the points
//! are dual-mesh vertices and `w` their barycentric areas (⅓ of the incident triangles, which is
//! eq. 9's face sum regrouped by vertex). Hence `diag(w)·L = c (W K W − diag(…))` is symmetric,
//! `L·1 = 0`, off-diagonals `c K_ij w_j ≥ 0` (POS), and `−diag(w)·L` is a weighted graph
//! Laplacian, positive semi-definite.
//!
//! **Evaluation.** [`KernelEvaluation::Exact`] sums over all pairs (`O(N²)`, parallel): the
//! reference. When the points lie on a lattice (surfel centroids lie on `(h/2)Z³`), the kernel
//! factorises into per-axis tables `K = E[|dx|]·E[|dy|]·E[|dz|]` and no `exp` is evaluated in the
//! loop. [`KernelEvaluation::Fast`] (the default, ε = 1e-9) uses Gaussian gridding: spread with
//! a narrow Gaussian, convolve by FFT, gather (see `gauss_transform`), in about
//! `O(N·21³ + G log G)`; the per-pair error δ is planned from ε and the result is accepted only
//! if the bound `8·c·δ·osc(u)·max_i Σ_j K_ij w_j ≤ ε·(max|Lu| − bound)` holds, else δ is
//! tightened and, as a last resort, the sum is done directly.
//! [`KernelEvaluation::Truncated`] skips pairs farther than a radius `R` chosen from the
//! tolerance and *verified a posteriori*: the skipped terms are bounded by
//! `B = c·e^{−R²/4t}·Σw·osc(u)` per entry, and `R` grows until `B ≤ ε·(max|Lu| − B)`, i.e. until
//! `max |fast − exact| ≤ ε·max |exact|` is guaranteed. In the paper's regime (σ = √(2t) ≈ 0.2 on
//! the unit sphere) `R` covers most of the surface and truncation saves little; smaller `t`
//! (e.g. DGtal's) benefits. Sums take the differences `u_j − u_i` inside, so the O(t)
//! cancellation between the two halves of the Laplacian costs no accuracy.

use super::gauss_transform::GridTransform;
use super::lattice_transform::{LatticeTransform, FACTOR_CUT};
use super::{check_apply, CsrMatrix, LaplaceOperator};
use crate::dual_mesh::DualMesh;
use crate::error::{ensure_positive, Error, Result};
use crate::measures::SurfelMeasures;
use crate::numeric::vec3::{bounding_box, cross, norm, sub, value_range};
use crate::shape::ImplicitShape;
use crate::surface::DigitalSurface;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::sync::Arc;

/// How kernel sums are evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelEvaluation {
    /// All pairs, no approximation (the reference).
    Exact,
    /// Pairs within a tolerance-derived radius, with `max |Lu − L_exact u| ≤ ε·max |L_exact u|`
    /// guaranteed for every applied vector.
    Truncated {
        /// The relative tolerance ε (finite, > 0).
        tolerance: f64,
    },
    /// Gaussian gridding with FFT (near-linear in N), with the same guarantee
    /// `max |Lu − L_exact u| ≤ ε·max |L_exact u|`, verified a posteriori; small problems and
    /// grids too large for memory are summed directly (exactly).
    Fast {
        /// The relative tolerance ε (finite, > 0).
        tolerance: f64,
    },
    /// Like [`Fast`](Self::Fast) but always gridded when the grid fits, even where direct
    /// summation would be cheaper (for tests and benchmarks of the gridding itself).
    Gridded {
        /// The relative tolerance ε (finite, > 0).
        tolerance: f64,
    },
}

impl KernelEvaluation {
    /// The default of the library and the command line: fast, ε = 1e-9.
    pub const DEFAULT: KernelEvaluation = KernelEvaluation::Fast { tolerance: 1e-9 };

    fn check(self) -> Result<()> {
        match self {
            KernelEvaluation::Exact => Ok(()),
            KernelEvaluation::Truncated { tolerance }
            | KernelEvaluation::Fast { tolerance }
            | KernelEvaluation::Gridded { tolerance } => {
                ensure_positive("kernel tolerance", tolerance)?;
                if tolerance >= 1.0 {
                    return Err(Error::InvalidArgument(format!(
                        "kernel tolerance must be < 1, got {tolerance}"
                    )));
                }
                Ok(())
            }
        }
    }
}

/// Points sorted into cubic cells of side ≥ a truncation radius, with the worst far-field
/// weight `max_C Σ_{far C'} w(C')·exp(−d_min(C, C')²/4t)` used by the truncation bound.
#[derive(Debug)]
struct CellCache {
    radius: f64,
    dims: [usize; 3],
    reach: i64,
    /// Point ids sorted by cell.
    order: Vec<u32>,
    /// `start[c]..start[c + 1]` are the points of cell `c` in `order`.
    start: Vec<u32>,
    cell_of: Vec<[i64; 3]>,
    worst_tail: f64,
}

impl CellCache {
    fn new(points: &[[f64; 3]], weights: &[f64], radius: f64, t: f64) -> CellCache {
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
        let reach = (radius / cell).ceil() as i64;
        // Far-field weight: per-axis factors E[k] = exp(−(cell·max(0, k − 1))²/4t).
        let mut occupied: Vec<([i64; 3], f64)> = Vec::new();
        for c in 0..ncells {
            let (a, b) = (start[c] as usize, start[c + 1] as usize);
            if a < b {
                let w: f64 = order[a..b].iter().map(|&j| weights[j as usize]).sum();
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
        let worst_tail = if occupied.len() > 20000 {
            // Too many cells to pair up: the crude bound with all the weight at distance R.
            weights.iter().sum::<f64>() * (-radius * radius / (4.0 * t)).exp()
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
        };
        CellCache {
            radius,
            dims,
            reach,
            order,
            start,
            cell_of,
            worst_tail,
        }
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Calls `f(j)` for every point `j` in the cells neighbouring point `i`'s (within `reach`).
    fn for_each_neighbour(&self, i: usize, mut f: impl FnMut(usize)) {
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

/// The fast transform of a [`KernelEvaluation::Fast`] operator.
enum FastTransform {
    /// Gaussian gridding with FFT (approximate, per-pair error δ).
    Grid(GridTransform),
    /// Separable passes over the occupied lattice (exact up to rounding).
    Lattice(LatticeTransform),
}

/// The planned fast transform and the degrees `S[w]_i = Σ_j K_ij w_j` it computes.
struct FastState {
    transform: FastTransform,
    degree: Vec<f64>,
    /// The points as coordinates (spread and gathered at every grid application).
    points: Vec<[f64; 3]>,
}

impl FastState {
    /// `s_i = Σ_j K_ij q_j`.
    fn sums(&self, q: &[f64]) -> Vec<f64> {
        match &self.transform {
            FastTransform::Grid(plan) => plan.transform(&self.points, &[q]).remove(0),
            FastTransform::Lattice(lattice) => lattice.transform(q),
        }
    }

    /// Bound on `max |S[q] − S_exact[q]|` for `|q_j| ≤ w_j·osc/2`, over `c·(S[wv] − v·S[w])`
    /// with both sums: `2·(per-sum bound)`, times `c`.
    fn bound(&self, c: f64, osc: f64, total_weight: f64) -> f64 {
        let max_degree = self.degree.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        match &self.transform {
            // Each of the two sums is within 4δ of the Gaussian mass (times |v| ≤ osc/2).
            FastTransform::Grid(plan) => 8.0 * c * plan.delta * osc * max_degree,
            // Dropped factors (< FACTOR_CUT on some axis) and recursive-summation rounding.
            FastTransform::Lattice(lattice) => {
                let gamma = 2.0 * lattice.summation_length() as f64 * f64::EPSILON;
                c * osc * (3.0 * FACTOR_CUT * total_weight + gamma * max_degree)
            }
        }
    }

    fn describe(&self) -> String {
        match &self.transform {
            FastTransform::Grid(plan) => format!(
                "fast,grid={},stencil={}",
                plan.grid_points(),
                plan.stencil()
            ),
            FastTransform::Lattice(lattice) => {
                format!("fast,separable-lattice,reach={}", lattice.reach())
            }
        }
    }
}

impl std::fmt::Debug for FastState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FastState {{ {} }}", self.describe())
    }
}

/// Point coordinates: integer lattice coordinates (points = step·coords) or general positions.
#[derive(Clone, Debug)]
enum Geometry {
    Lattice { coords: [Vec<i32>; 3], step: f64 },
    Points { coords: [Vec<f64>; 3] },
}

/// A Gaussian-kernel Laplacian (`heat`, `mesh`, `mesh-projected`).
#[derive(Clone, Debug)]
pub struct KernelOperator {
    name: String,
    t: f64,
    c: f64,
    weights: Vec<f64>,
    geometry: Geometry,
    evaluation: KernelEvaluation,
    /// Per-axis kernel table for lattice geometry: `table[d] = exp(−(step·d)²/4t)`.
    table: Vec<f64>,
    /// Bounding-box diagonal of the points.
    diameter: f64,
    /// The grid transform, for [`KernelEvaluation::Fast`] when it beats direct summation.
    fast: Option<Arc<FastState>>,
    /// Cell index of the truncated sums (shared by clones; the points never change).
    cells: Arc<std::sync::Mutex<Option<Arc<CellCache>>>>,
}

impl KernelOperator {
    /// The paper's `L_h^*`: surfel centroids with measures μ, time `t`.
    pub fn heat(
        surface: &DigitalSurface,
        measures: &SurfelMeasures,
        t: f64,
        evaluation: KernelEvaluation,
    ) -> Result<KernelOperator> {
        if measures.values().len() != surface.len() {
            return Err(Error::InvalidArgument(format!(
                "{} measures for {} surfels",
                measures.values().len(),
                surface.len()
            )));
        }
        let geometry = centroid_lattice(surface);
        KernelOperator::build("heat", geometry, measures.values().to_vec(), t, evaluation)
    }

    /// Belkin et al.'s `L_MESH` on the dual mesh (vertices = surfel centroids), barycentric
    /// vertex areas.
    pub fn mesh(
        surface: &DigitalSurface,
        mesh: &DualMesh,
        t: f64,
        evaluation: KernelEvaluation,
    ) -> Result<KernelOperator> {
        if mesh.vertex_count() != surface.len() {
            return Err(Error::InvalidArgument("mesh and surface differ".into()));
        }
        let areas = barycentric_areas(mesh.positions(), mesh.triangles());
        KernelOperator::build("mesh", centroid_lattice(surface), areas, t, evaluation)
    }

    /// `L_MESH^P`: the dual mesh with its vertices projected onto `shape` (areas of the
    /// projected triangles).
    pub fn mesh_projected(
        mesh: &DualMesh,
        shape: &dyn ImplicitShape,
        t: f64,
        evaluation: KernelEvaluation,
    ) -> Result<KernelOperator> {
        let projected: Vec<[f64; 3]> = mesh
            .positions()
            .par_iter()
            .map(|&p| shape.project(p))
            .collect();
        let areas = barycentric_areas(&projected, mesh.triangles());
        let coords = [0, 1, 2].map(|a| projected.iter().map(|p| p[a]).collect());
        KernelOperator::build(
            "mesh-projected",
            Geometry::Points { coords },
            areas,
            t,
            evaluation,
        )
    }

    /// A kernel Laplacian on arbitrary points with weights (areas), e.g. a caller's mesh.
    pub fn from_points(
        points: &[[f64; 3]],
        weights: Vec<f64>,
        t: f64,
        evaluation: KernelEvaluation,
    ) -> Result<KernelOperator> {
        if weights.len() != points.len() {
            return Err(Error::InvalidArgument(format!(
                "{} weights for {} points",
                weights.len(),
                points.len()
            )));
        }
        if points.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument("points must be finite".into()));
        }
        let coords = [0, 1, 2].map(|a| points.iter().map(|p| p[a]).collect());
        KernelOperator::build(
            "kernel",
            Geometry::Points { coords },
            weights,
            t,
            evaluation,
        )
    }

    fn build(
        name: &str,
        geometry: Geometry,
        weights: Vec<f64>,
        t: f64,
        evaluation: KernelEvaluation,
    ) -> Result<KernelOperator> {
        let t = ensure_positive("kernel time t", t)?;
        evaluation.check()?;
        if let Some(i) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::InvalidArgument(format!(
                "weight {i} = {} must be finite and ≥ 0",
                weights[i]
            )));
        }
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
        let mut op = KernelOperator {
            name: name.to_string(),
            t,
            c: 1.0 / (4.0 * PI * t * t),
            weights,
            geometry,
            evaluation,
            table,
            diameter,
            fast: None,
            cells: Arc::default(),
        };
        match evaluation {
            KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance } => {
                op.fast = op
                    .plan_fast(Self::initial_delta(tolerance, t))?
                    .map(Arc::new);
            }
            _ => {}
        }
        Ok(op)
    }

    /// First per-pair error target: the Laplacian is ~t times smaller than its two halves, and
    /// the a-posteriori bound is ~8δ·osc(u)/t; ε·t/20 passes it for smooth functions.
    fn initial_delta(tolerance: f64, t: f64) -> f64 {
        (tolerance * t.min(1.0) / 20.0).max(1e-15)
    }

    /// The points (surfel centroids or mesh vertices), length units.
    pub fn points(&self) -> Vec<[f64; 3]> {
        (0..self.len_points())
            .map(|i| match &self.geometry {
                Geometry::Lattice { coords, step } => {
                    [0, 1, 2].map(|a| f64::from(coords[a][i]) * step)
                }
                Geometry::Points { coords } => [0, 1, 2].map(|a| coords[a][i]),
            })
            .collect()
    }

    /// Plans the fast transform for per-pair error `delta`: the cheapest of the gridded FFT,
    /// the separable lattice passes (lattice points only), and — `None` — direct or truncated
    /// summation (small N, narrow kernels on scattered points, or grids that do not fit).
    /// [`KernelEvaluation::Gridded`] always takes the grid when it fits.
    fn plan_fast(&self, delta: f64) -> Result<Option<FastState>> {
        let n = self.len_points();
        let points = self.points();
        let (lo, hi) = bounding_box(&points);
        if n == 0 {
            return Ok(None);
        }
        let gridded_only = matches!(self.evaluation, KernelEvaluation::Gridded { .. });
        let grid = GridTransform::plan(n, lo, hi, self.t, delta)?;
        // Cost model in units of one grid-stencil multiply-add: a direct pair ≈ 2, a truncated
        // candidate pair ≈ 4 (distance test, cell traversal). Measured on the unit sphere
        // (h = 0.025 … 0.01, 2 cores): a lattice pass step (gathers through the table) costs
        // about 6 such units against the grid, and about the same as a direct pair.
        let gridded = grid.as_ref().map_or(f64::INFINITY, |plan| {
            let stencil = plan.stencil().pow(3) as f64;
            let cells = plan.grid_points() as f64;
            2.0 * n as f64 * stencil + 40.0 * cells * cells.log2()
        });
        let lattice = match (&self.geometry, gridded_only) {
            (Geometry::Lattice { coords, .. }, false) => {
                LatticeTransform::plan(coords, &self.table)
            }
            _ => None,
        };
        let separable = lattice
            .as_ref()
            .map_or(f64::INFINITY, |l| l.multiply_adds());
        let transform = if gridded_only {
            grid.map(FastTransform::Grid)
        } else {
            let direct = 2.0 * (n as f64) * (n as f64);
            let truncated = 4.0 * n as f64 * self.estimated_neighbours(delta);
            let summed = direct.min(truncated);
            if 6.0 * separable <= gridded && 1.2 * separable < summed {
                lattice.map(FastTransform::Lattice)
            } else if gridded < summed {
                grid.map(FastTransform::Grid)
            } else {
                None
            }
        };
        let Some(transform) = transform else {
            return Ok(None);
        };
        let mut state = FastState {
            transform,
            degree: Vec::new(),
            points,
        };
        state.degree = state.sums(&self.weights);
        Ok(Some(state))
    }

    /// Average number of points within the initial truncation radius for per-pair error
    /// `delta` (sampled on up to 64 points).
    fn estimated_neighbours(&self, delta: f64) -> f64 {
        let n = self.len_points();
        let total_w: f64 = self.weights.iter().sum();
        // The truncation radius of `apply_truncated` for ε ≈ 20δ/t (its first try).
        let tolerance = 20.0 * delta / self.t.min(1.0);
        let exponent = (self.c * total_w / (tolerance * self.t)).ln().max(1.0);
        let r2 = 4.0 * self.t * exponent;
        let step = (n / 64).max(1);
        let samples: Vec<usize> = (0..n).step_by(step).collect();
        let count: usize = samples
            .par_iter()
            .map(|&i| (0..n).filter(|&j| self.dist2(i, j) <= r2).count())
            .sum();
        count as f64 / samples.len().max(1) as f64
    }

    /// `out = L u` with the fast transform: `c(S[w(u − m)] − (u − m)·S[w])`, `m` the mid-range
    /// of `u` (L annihilates constants, and the shift halves the error bound). Returns the
    /// a-posteriori bound on `max |out − L_exact u|`.
    fn apply_fast(&self, state: &FastState, u: &[f64], out: &mut [f64]) -> f64 {
        let (lo, hi) = value_range(u);
        let mid = 0.5 * (lo + hi);
        let v: Vec<f64> = u.iter().map(|x| x - mid).collect();
        let q: Vec<f64> = v.iter().zip(&self.weights).map(|(a, w)| a * w).collect();
        let s = state.sums(&q);
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            *o = self.c * (s[i] - v[i] * state.degree[i]);
        });
        state.bound(self.c, hi - lo, self.weights.iter().sum())
    }

    /// Unnormalised Gaussian sums `s_i = Σ_j K_ij q_j`, `K_ij = exp(−|x_i − x_j|²/4t)` (the
    /// building block of kernel gradients and divergences). Uses the operator's fast transform
    /// when it has one (the separable lattice passes are exact to rounding; the grid is within
    /// `4δ·max|q|` per pair mass), else direct sums over the cells of the tolerance-derived
    /// radius (all pairs for [`KernelEvaluation::Exact`]). `O(N)`–`O(N²)` by evaluation.
    pub fn gaussian_sums(&self, q: &[f64]) -> Result<Vec<f64>> {
        check_apply(self.len(), q, q)?;
        if let Some(state) = &self.fast {
            return Ok(state.sums(q));
        }
        let n = self.len();
        let radius = match self.evaluation {
            KernelEvaluation::Exact => f64::INFINITY,
            KernelEvaluation::Truncated { tolerance }
            | KernelEvaluation::Fast { tolerance }
            | KernelEvaluation::Gridded { tolerance } => {
                (4.0 * self.t * (1.0 / (tolerance * 1e-3)).ln()).sqrt()
            }
        };
        if radius >= self.diameter {
            return Ok((0..n)
                .into_par_iter()
                .map(|i| (0..n).map(|j| self.kernel(i, j) * q[j]).sum())
                .collect());
        }
        let cc = self.cells(radius);
        Ok((0..n)
            .into_par_iter()
            .map(|i| {
                let mut acc = 0.0;
                cc.for_each_neighbour(i, |j| acc += self.kernel(i, j) * q[j]);
                acc
            })
            .collect())
    }

    /// The kernel time `t`.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// How sums are evaluated.
    pub fn evaluation(&self) -> KernelEvaluation {
        self.evaluation
    }

    /// The same operator with another evaluation strategy.
    pub fn with_evaluation(self, evaluation: KernelEvaluation) -> Result<KernelOperator> {
        KernelOperator::build(&self.name, self.geometry, self.weights, self.t, evaluation)
    }

    /// The same points and weights at another time `t` (used by [`super::Extrapolated`]).
    pub fn with_time(&self, t: f64) -> Result<KernelOperator> {
        KernelOperator::build(
            &self.name,
            self.geometry.clone(),
            self.weights.clone(),
            t,
            self.evaluation,
        )
    }

    fn len_points(&self) -> usize {
        self.weights.len()
    }

    /// `K(i, j)` for the pair.
    #[inline]
    fn kernel(&self, i: usize, j: usize) -> f64 {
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
    fn dist2(&self, i: usize, j: usize) -> f64 {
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

    /// `Σ_j K_ij w_j (u_j − u_i)` over all `j` (lattice tables when the points are on a lattice).
    fn row_sum(&self, i: usize, u: &[f64]) -> f64 {
        let n = self.len_points();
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

    /// Rows `rows` of `L u` by exact all-pairs sums (the reference, `O(N)` per row), e.g. to
    /// check a fast evaluation where the full naive product is too slow.
    pub fn apply_rows_exact(&self, u: &[f64], rows: &[usize]) -> Result<Vec<f64>> {
        check_apply(self.len(), u, u)?;
        if let Some(&r) = rows.iter().find(|&&r| r >= self.len()) {
            return Err(Error::InvalidArgument(format!("row {r} out of range")));
        }
        Ok(rows
            .par_iter()
            .map(|&i| self.c * self.row_sum(i, u))
            .collect())
    }

    /// Truncated sums with the radius grown until the a-posteriori bound meets `tolerance`.
    fn apply_truncated(&self, u: &[f64], out: &mut [f64], tolerance: f64) {
        let total_w: f64 = self.weights.iter().sum();
        // First radius: where the crude bound c·Σw·e^{−R²/4t} is ε·t; then grow by e^{−7}.
        let mut exponent = (self.c * total_w / (tolerance * self.t)).ln().max(1.0);
        loop {
            let r2 = 4.0 * self.t * exponent;
            if r2.sqrt() >= self.diameter {
                self.apply_all_pairs(u, out);
                return;
            }
            let bound = self.apply_cells(u, out, r2.sqrt());
            let max_out = out.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if bound * (1.0 + tolerance) <= tolerance * max_out || bound == 0.0 {
                return;
            }
            exponent += 7.0;
        }
    }

    /// The cell index for `radius`, built once and cached (the operator's points never change).
    fn cells(&self, radius: f64) -> Arc<CellCache> {
        let mut guard = self.cells.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(c) = guard.as_ref().filter(|c| c.radius == radius) {
            return c.clone();
        }
        let built = Arc::new(CellCache::new(
            &self.points(),
            &self.weights,
            radius,
            self.t,
        ));
        *guard = Some(built.clone());
        built
    }

    /// `out = L u` over the pairs in neighbouring cells of side ≥ `radius` (every pair closer
    /// than `radius` is included). Returns a bound on `max |out − L_exact u|`: per target cell,
    /// `c·osc(u)·Σ_{far cells} w(cell)·exp(−d_min²/4t)` with `d_min` the cell-to-cell distance.
    fn apply_cells(&self, u: &[f64], out: &mut [f64], radius: f64) -> f64 {
        let cc = self.cells(radius);
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let mut acc = 0.0;
            cc.for_each_neighbour(i, |j| {
                acc += self.kernel(i, j) * self.weights[j] * (u[j] - u[i])
            });
            *o = self.c * acc;
        });
        let (ulo, uhi) = value_range(u);
        self.c * (uhi - ulo) * cc.worst_tail
    }

    /// `out = L u` by exact all-pairs sums (parallel over rows).
    fn apply_all_pairs(&self, u: &[f64], out: &mut [f64]) {
        out.par_iter_mut()
            .enumerate()
            .for_each(|(i, o)| *o = self.c * self.row_sum(i, u));
    }
}

fn centroid_lattice(surface: &DigitalSurface) -> Geometry {
    // Centroid = (h/2)·(K − 1) with K the Khalimsky coordinates.
    let mut coords = [Vec::new(), Vec::new(), Vec::new()];
    for id in 0..surface.len() {
        let k = surface.surfel(id).khalimsky();
        for a in 0..3 {
            coords[a].push((k[a] - 1) as i32);
        }
    }
    Geometry::Lattice {
        coords,
        step: 0.5 * surface.h(),
    }
}

/// One third of the incident triangle areas per vertex.
pub(crate) fn barycentric_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut areas = vec![0.0; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let area = 0.5 * norm(cross(sub(b, a), sub(c, a)));
        for &v in t {
            areas[v as usize] += area / 3.0;
        }
    }
    areas
}

impl LaplaceOperator for KernelOperator {
    fn name(&self) -> &str {
        &self.name
    }

    fn parameters(&self) -> String {
        match self.evaluation {
            KernelEvaluation::Exact => format!("t={},evaluation=exact", self.t),
            KernelEvaluation::Truncated { tolerance } => {
                format!("t={},evaluation=truncated,tolerance={tolerance}", self.t)
            }
            KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance } => {
                match &self.fast {
                    Some(f) => format!(
                        "t={},evaluation={},tolerance={tolerance}",
                        self.t,
                        f.describe()
                    ),
                    None => format!("t={},evaluation=fast(direct),tolerance={tolerance}", self.t),
                }
            }
        }
    }

    fn len(&self) -> usize {
        self.len_points()
    }

    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        let tolerance = match self.evaluation {
            KernelEvaluation::Exact => {
                self.apply_all_pairs(u, out);
                return Ok(());
            }
            KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance } => {
                let Some(state) = &self.fast else {
                    // No grid (small N, or a grid too large for memory): tolerance-derived
                    // truncation with cells, which is all pairs when the radius covers the set.
                    self.apply_truncated(u, out, tolerance);
                    return Ok(());
                };
                let accept = |bound: f64, out: &[f64]| {
                    let max_out = out.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    bound * (1.0 + tolerance) <= tolerance * max_out
                };
                let bound = self.apply_fast(state, u, out);
                if accept(bound, out) {
                    return Ok(());
                }
                // Rare (a near-zero Lu): tighten a grid twice, then sum directly.
                if let FastTransform::Grid(plan) = &state.transform {
                    let mut delta = plan.delta;
                    for _ in 0..2 {
                        delta = (delta * 1e-3).max(1e-15);
                        if let Some(tight) = self.plan_fast(delta)? {
                            let bound = self.apply_fast(&tight, u, out);
                            if accept(bound, out) {
                                return Ok(());
                            }
                        }
                    }
                }
                self.apply_all_pairs(u, out);
                return Ok(());
            }
            KernelEvaluation::Truncated { tolerance } => tolerance,
        };
        self.apply_truncated(u, out, tolerance);
        Ok(())
    }

    fn diagonal(&self) -> Vec<f64> {
        if let Some(f) = &self.fast {
            return (0..self.len())
                .map(|i| -self.c * (f.degree[i] - self.weights[i]))
                .collect();
        }
        if let KernelEvaluation::Truncated { tolerance } | KernelEvaluation::Fast { tolerance } =
            self.evaluation
        {
            // Degrees over the cells of the first truncation radius (within ε of the exact ones).
            let total_w: f64 = self.weights.iter().sum();
            let exponent = (self.c * total_w / (tolerance * self.t)).ln().max(1.0);
            let radius = (4.0 * self.t * exponent).sqrt();
            if radius < self.diameter {
                let cc = self.cells(radius);
                return (0..self.len())
                    .into_par_iter()
                    .map(|i| {
                        let mut acc = 0.0;
                        cc.for_each_neighbour(i, |j| {
                            if j != i {
                                acc += self.kernel(i, j) * self.weights[j];
                            }
                        });
                        -self.c * acc
                    })
                    .collect();
            }
        }
        let n = self.len();
        (0..n)
            .into_par_iter()
            .map(|i| {
                let s: f64 = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| self.kernel(i, j) * self.weights[j])
                    .sum();
                -self.c * s
            })
            .collect()
    }

    fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Direct fill, no CSR: `S_ij = −c·K_ij·√(w_i w_j)` (exactly symmetric), `S_ii` = the kept
    /// off-diagonal row sum `c·Σ_j K_ij w_j`. Two parallel passes over the pairs.
    fn symmetric_dense_lower(&self, drop_tolerance: f64) -> Result<Vec<f64>> {
        let drop = crate::error::ensure_finite("drop tolerance", drop_tolerance)?.max(0.0);
        let n = self.len();
        let sqrt_w = super::positive_sqrt_weights(&self.weights)?;
        let kept = |i: usize, j: usize| {
            let k = self.kernel(i, j);
            if k >= drop {
                k
            } else {
                0.0
            }
        };
        let diagonal: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let s: f64 = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| kept(i, j) * self.weights[j])
                    .sum();
                self.c * s
            })
            .collect();
        let mut s = crate::error::try_zeroed_f64(n * n)?;
        if n == 0 {
            return Ok(s);
        }
        s.par_chunks_mut(n).enumerate().for_each(|(c, column)| {
            column[c] = diagonal[c];
            for (r, o) in column.iter_mut().enumerate().skip(c + 1) {
                *o = -self.c * kept(r, c) * sqrt_w[r] * sqrt_w[c];
            }
        });
        Ok(s)
    }

    fn to_csr(&self, drop_tolerance: f64) -> Result<CsrMatrix> {
        let drop = crate::error::ensure_finite("drop tolerance", drop_tolerance)?.max(0.0);
        let n = self.len();
        let kept: usize = (0..n)
            .into_par_iter()
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i && self.kernel(i, j) >= drop)
                    .count()
                    + 1
            })
            .sum();
        const MAX_NNZ: usize = 1 << 28;
        if kept > MAX_NNZ {
            return Err(Error::TooLarge(format!(
                "{kept} entries at drop tolerance {drop_tolerance} (limit {MAX_NNZ}); raise the tolerance"
            )));
        }
        let rows: Vec<(Vec<u32>, Vec<f64>)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut cols = Vec::new();
                let mut vals = Vec::new();
                let mut kept_sum = 0.0;
                for j in 0..n {
                    if j == i {
                        cols.push(j as u32);
                        vals.push(0.0);
                        continue;
                    }
                    let v = self.c * self.kernel(i, j) * self.weights[j];
                    if self.kernel(i, j) >= drop {
                        cols.push(j as u32);
                        vals.push(v);
                        kept_sum += v;
                    }
                }
                // The diagonal balances the kept entries: rows sum to zero.
                let d = cols.iter().position(|&c| c as usize == i).unwrap_or(0);
                vals[d] = -kept_sum;
                (cols, vals)
            })
            .collect();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut cols = Vec::with_capacity(kept);
        let mut vals = Vec::with_capacity(kept);
        for (c, v) in rows {
            cols.extend(c);
            vals.extend(v);
            row_ptr.push(cols.len());
        }
        Ok(CsrMatrix {
            n,
            row_ptr,
            cols,
            vals,
        })
    }
}
