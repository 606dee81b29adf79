//! Gaussian-kernel Laplacians ([`KernelOperator`]: the paper's heat operator `L_h^*` and
//! Belkin et al.'s mesh Laplacian) and the strategies that evaluate their kernel sums.
//!
//! Layout: `points` (the point set and its pairwise kernel), `sum` (the [`KernelSum`]
//! interface and the one truncation-radius formula), one file per strategy — `all_pairs`
//! (the reference), `cells` (tolerance-derived truncation), `grid` (Gaussian gridding + FFT),
//! `lattice` (separable passes on the centroid lattice) — and `planner`, which picks one.

mod all_pairs;
mod cells;
mod grid;
mod lattice;
mod planner;
#[cfg(feature = "internals")]
pub use planner::StrategyTiming;
mod points;
mod sum;

use super::{check_apply, CsrMatrix, LaplaceOperator};
use crate::dual_mesh::DualMesh;
use crate::error::{ensure_positive, Error, Result};
use crate::measures::SurfelMeasures;
use crate::shape::ImplicitShape;
use crate::surface::DigitalSurface;
use all_pairs::AllPairs;
use points::{Geometry, KernelData};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use sum::KernelSum;

mod apply;
mod evaluation;
#[cfg(test)]
mod tests;
pub use evaluation::*;

/// A Gaussian-kernel Laplacian: the paper's heat operator `L_h^*` (eqs. 10–11, `heat`) and
/// Belkin et al.'s mesh Laplacian (eq. 9, `mesh`, `mesh-projected`), or any weighted points.
///
/// **Formula.** `(L u)_i = c Σ_j K_ij w_j (u_j − u_i)` with `K_ij = exp(−|x_i − x_j|²/4t)` and
/// `c = 1/(4πt²)`. For `heat` the points `x_i` are the surfel centroids and `w = μ` (surfel
/// measures, area units); for `mesh` the points are the dual-mesh vertices (= centroids) and
/// `w` their barycentric areas (⅓ of the incident triangles: eq. 9's face sum regrouped by
/// vertex); `mesh-projected` projects the vertices on the shape first.
///
/// **Properties.** Size `N × N` (points), dense. Units: `t` in length², `L` in length⁻².
/// Sign `Δ = div ∇`: `L·1 = 0`, off-diagonals `c K_ij w_j ≥ 0` (POS), diagonal ≤ 0.
/// `diag(w)·L = c (W K W − diag(W K w))` is symmetric (`L` is self-adjoint for
/// `⟨u, v⟩_w = Σ w_i u_i v_i`), and `−diag(w)·L` is a weighted graph Laplacian with weights
/// `c·w_i K_ij w_j`: positive semi-definite, eigenvalues of `−L` in about `[0, 1/t]`.
/// Weak form: `−⟨v, L u⟩_w = ½ c Σ_ij w_i w_j K_ij (u_i − u_j)(v_i − v_j)`.
///
/// **Evaluation.** [`KernelEvaluation`] selects how the sums are done, with the accuracy
/// contract `max |L u − L_exact u| ≤ ε·max |L_exact u|` for every applied vector (verified a
/// posteriori): all pairs (`O(N²)`, the reference), truncation at a tolerance-derived radius
/// (grown until the skipped terms' bound meets ε), Gaussian gridding with FFT
/// (`O(N·m³ + G log G)`), or separable passes over the centroid lattice (exact to rounding, no
/// `exp` in the loop). A planner picks the cheapest by a cost model measured on 2 cores.
/// Sums take the differences `u_j − u_i` inside (direct strategies) or shift `u` by its
/// mid-range (transforms), so the O(t) cancellation between the two halves of the Laplacian
/// costs no accuracy.
///
/// Cloning is cheap where it matters: clones share the planned strategy (transform, cells).
#[derive(Clone)]
pub struct KernelOperator {
    name: String,
    evaluation: KernelEvaluation,
    data: Arc<KernelData>,
    /// The planned strategy (shared by clones; the points never change).
    plan: Arc<dyn KernelSum>,
    /// For an operator from [`LaplaceOperator::approximation`]: its verified bound
    /// `‖S̃ − S‖₂ / ‖S‖₂`, which replaces the per-application tolerance check.
    approximation: Option<f64>,
}

impl std::fmt::Debug for KernelOperator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "KernelOperator {{ {}, n = {}, {} }}",
            self.name,
            self.data.len(),
            self.parameters()
        )
    }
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
        KernelOperator::named_points("kernel", points, weights, t, evaluation)
    }

    /// [`from_points`](Self::from_points) under another operator name (`mesh`, `heat` on a
    /// caller's mesh).
    pub(crate) fn named_points(
        name: &str,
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
        KernelOperator::build(name, Geometry::Points { coords }, weights, t, evaluation)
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
        let data = KernelData::new(geometry, weights, t);
        let plan = planner::plan(&data, evaluation)?;
        // A cancelled plan may have fallen back to another strategy: drop it.
        crate::context::check()?;
        Ok(KernelOperator {
            name: name.to_string(),
            evaluation,
            data: Arc::new(data),
            plan,
            approximation: None,
        })
    }

    /// The points (surfel centroids or mesh vertices), length units.
    pub fn points(&self) -> Vec<[f64; 3]> {
        self.data.points()
    }

    /// Unnormalised Gaussian sums `s_i = Σ_j K_ij q_j`, `K_ij = exp(−|x_i − x_j|²/4t)` (the
    /// building block of kernel gradients and divergences). Uses the operator's fast transform
    /// when it has one (the separable lattice passes are exact to rounding; the grid is within
    /// `4δ·max|q|` per pair mass), else direct sums over the cells of the radius where a unit
    /// Gaussian falls below `ε·10⁻³` (all pairs for [`KernelEvaluation::Exact`]).
    /// `O(N)`–`O(N²)` by evaluation.
    pub fn gaussian_sums(&self, q: &[f64]) -> Result<Vec<f64>> {
        check_apply(self.len(), q, q)?;
        let sums = self.plan.sums(&self.data, q);
        crate::context::check()?;
        Ok(sums)
    }

    /// The kernel time `t` (length²).
    pub fn t(&self) -> f64 {
        self.data.t
    }

    /// How sums are evaluated.
    pub fn evaluation(&self) -> KernelEvaluation {
        self.evaluation
    }

    /// The same operator with another evaluation strategy (re-planned).
    pub fn with_evaluation(self, evaluation: KernelEvaluation) -> Result<KernelOperator> {
        let data = Arc::unwrap_or_clone(self.data);
        KernelOperator::build(&self.name, data.geometry, data.weights, data.t, evaluation)
    }

    /// The same points and weights at another time `t` (used by [`super::Extrapolated`]).
    pub fn with_time(&self, t: f64) -> Result<KernelOperator> {
        KernelOperator::build(
            &self.name,
            self.data.geometry.clone(),
            self.data.weights.clone(),
            t,
            self.evaluation,
        )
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
            .map(|&i| self.data.c * self.data.row_sum(i, u))
            .collect())
    }

    /// (`internals`) Every fast strategy for this operator's points at its tolerance (ε = 1e-9
    /// for exact and truncated evaluations), built and applied to `u` once, with the planner's
    /// estimates and its choice (`describe()` text).
    #[cfg(feature = "internals")]
    #[doc(hidden)]
    pub fn strategy_timings(&self, u: &[f64]) -> Result<(Vec<StrategyTiming>, String)> {
        check_apply(self.len(), u, u)?;
        let tolerance = match self.evaluation {
            KernelEvaluation::Fast { tolerance }
            | KernelEvaluation::Gridded { tolerance }
            | KernelEvaluation::Truncated { tolerance } => tolerance,
            KernelEvaluation::Exact => 1e-9,
        };
        planner::strategy_timings(&self.data, tolerance, u)
    }
}

fn centroid_lattice(surface: &DigitalSurface) -> Geometry {
    if surface.crossings().is_some() {
        // Sub-voxel positions are off the lattice: general points (grid frame).
        let p = surface.frame_positions();
        return Geometry::Points {
            coords: [0, 1, 2].map(|a| p.iter().map(|x| x[a]).collect()),
        };
    }
    // Grid-frame centroid = (s_a/2)·(K_a − 1) with K the Khalimsky coordinates.
    let mut coords = [Vec::new(), Vec::new(), Vec::new()];
    for id in 0..surface.len() {
        let k = surface.surfel(id).khalimsky();
        for a in 0..3 {
            coords[a].push((k[a] - 1) as i32);
        }
    }
    Geometry::Lattice {
        coords,
        step: surface.grid().spacing.map(|s| 0.5 * s),
    }
}

/// One third of the incident triangle areas per vertex.
pub(crate) fn barycentric_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    super::vertex_areas(positions, triangles, super::VertexArea::Barycentric)
}

/// Largest number of CSR entries `to_csr` builds.
const MAX_NNZ: usize = 1 << 28;

impl KernelOperator {
    /// The tolerance an application's result must be checked against: that of a fast or
    /// gridded evaluation planned as a transform. Direct strategies meet it by construction
    /// (`None`).
    fn checked_tolerance(&self) -> Option<f64> {
        if self.approximation.is_some() {
            return None;
        }
        match self.evaluation {
            KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance }
                if self.plan.is_transform() =>
            {
                Some(tolerance)
            }
            _ => None,
        }
    }
}

/// Whether a transform's result `out`, with the a-posteriori error `bound`, meets the relative
/// tolerance `max |out − L_exact u| ≤ tolerance·max |L_exact u|` (the bound also covers the
/// difference between `max |out|` and `max |L_exact u|`).
fn meets_tolerance(bound: f64, out: &[f64], tolerance: f64) -> bool {
    let max_out = out.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    bound * (1.0 + tolerance) <= tolerance * max_out
}
