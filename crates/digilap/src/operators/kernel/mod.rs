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

/// The method of a [`KernelEvaluation`] without its tolerance: what a front end names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EvaluationMethod {
    /// [`KernelEvaluation::Fast`].
    #[default]
    Fast,
    /// [`KernelEvaluation::Truncated`].
    Truncated,
    /// [`KernelEvaluation::Exact`].
    Exact,
}

crate::named!(
    EvaluationMethod,
    "kernel evaluation",
    [
        (
            EvaluationMethod::Fast,
            "fast",
            "fast transforms (gridding + FFT, separable lattice passes), tolerance verified"
        ),
        (
            EvaluationMethod::Truncated,
            "truncated",
            "cut-off radius from the tolerance, verified"
        ),
        (
            EvaluationMethod::Exact,
            "exact",
            "all pairs (the reference)"
        ),
    ]
);

impl EvaluationMethod {
    /// The evaluation by this method at relative tolerance `tolerance` (ignored by `Exact`;
    /// checked when an operator is built).
    pub fn with_tolerance(self, tolerance: f64) -> KernelEvaluation {
        match self {
            EvaluationMethod::Fast => KernelEvaluation::Fast { tolerance },
            EvaluationMethod::Truncated => KernelEvaluation::Truncated { tolerance },
            EvaluationMethod::Exact => KernelEvaluation::Exact,
        }
    }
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

impl LaplaceOperator for KernelOperator {
    fn name(&self) -> &str {
        &self.name
    }

    fn parameters(&self) -> String {
        let t = self.data.t;
        if let Some(bound) = self.approximation {
            return format!(
                "t={t},evaluation={},approximation={bound:.1e}",
                self.plan.describe()
            );
        }
        match self.evaluation {
            KernelEvaluation::Exact => format!("t={t},evaluation=exact"),
            KernelEvaluation::Truncated { tolerance } => {
                format!("t={t},evaluation=truncated,tolerance={tolerance}")
            }
            KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance } => {
                if self.plan.is_transform() {
                    format!(
                        "t={t},evaluation={},tolerance={tolerance}",
                        self.plan.describe()
                    )
                } else {
                    format!("t={t},evaluation=fast(direct),tolerance={tolerance}")
                }
            }
        }
    }

    fn len(&self) -> usize {
        self.data.len()
    }

    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        let data = &*self.data;
        let bound = self.plan.laplacian(data, u, out);
        crate::context::check()?;
        let Some(tolerance) = self.checked_tolerance() else {
            return Ok(());
        };
        let accept = |bound: f64, out: &[f64]| meets_tolerance(bound, out, tolerance);
        if accept(bound, out) {
            return Ok(());
        }
        // Rare (a near-zero Lu): tighten a grid twice, then sum directly.
        if let Some(mut delta) = self.plan.grid_delta() {
            let gridded_only = matches!(self.evaluation, KernelEvaluation::Gridded { .. });
            for _ in 0..2 {
                delta = (delta * 1e-3).max(1e-15);
                if let Some(tight) = planner::plan_transform(data, gridded_only, delta)? {
                    let bound = tight.laplacian(data, u, out);
                    if accept(bound, out) {
                        return Ok(());
                    }
                }
            }
        }
        AllPairs.laplacian(data, u, out);
        Ok(())
    }

    /// The lattice passes share their work across the block (the other strategies go vector by
    /// vector); a vector whose result misses the tolerance (rare: a near-zero `Lu`) is redone by
    /// [`apply`](Self::apply), which tightens or falls back to direct sums.
    fn apply_block(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.len();
        super::check_block(n, u, out)?;
        if u.is_empty() {
            return Ok(());
        }
        let count = u.len() / n;
        let data = &*self.data;
        let bounds = self.plan.laplacian_block(data, u, out, count);
        crate::context::check()?;
        let Some(tolerance) = self.checked_tolerance() else {
            return Ok(());
        };
        for ((u, out), bound) in u.chunks_exact(n).zip(out.chunks_exact_mut(n)).zip(bounds) {
            if !meets_tolerance(bound, out, tolerance) {
                self.apply(u, out)?;
            }
        }
        Ok(())
    }

    fn diagonal(&self) -> Vec<f64> {
        self.plan.diagonal(&self.data)
    }

    fn heat_kernel(&self) -> Option<&KernelOperator> {
        (self.name == "heat").then_some(self)
    }

    /// The separable lattice passes with a larger factor cut, verified against this
    /// operator's (see the lattice strategy's `relaxed_plan`): on bunny-128 at t = 3 voxel²
    /// and accuracy 1e-11, reach 42 → 35 lattice steps (bound 2.9e-12). Other strategies have none.
    fn approximation(&self, accuracy: f64) -> Result<Option<Box<dyn LaplaceOperator>>> {
        let accuracy = ensure_positive("approximation accuracy", accuracy)?;
        if self.approximation.is_some() || !self.plan.is_transform() {
            return Ok(None);
        }
        let relaxed = self.plan.relaxed(&self.data, accuracy);
        crate::context::check()?;
        Ok(relaxed.map(|(plan, bound)| {
            Box::new(KernelOperator {
                name: self.name.clone(),
                evaluation: self.evaluation,
                data: Arc::clone(&self.data),
                plan: Arc::from(plan),
                approximation: Some(bound),
            }) as Box<dyn LaplaceOperator>
        }))
    }

    fn weights(&self) -> &[f64] {
        &self.data.weights
    }

    /// Direct fill, no CSR: `S_ij = −c·K_ij·√(w_i w_j)` (exactly symmetric), `S_ii` = the kept
    /// off-diagonal row sum `c·Σ_j K_ij w_j`. Two parallel passes over the pairs.
    fn symmetric_dense_lower(&self, drop_tolerance: f64) -> Result<Vec<f64>> {
        let drop = crate::error::ensure_finite("drop tolerance", drop_tolerance)?.max(0.0);
        let data = &*self.data;
        let n = self.len();
        let sqrt_w = super::positive_sqrt_weights(&data.weights)?;
        let kept = |i: usize, j: usize| {
            let k = data.kernel(i, j);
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
                    .map(|j| kept(i, j) * data.weights[j])
                    .sum();
                data.c * s
            })
            .collect();
        let mut s = crate::context::try_zeroed_f64(n * n)?;
        if n == 0 {
            return Ok(s);
        }
        s.par_chunks_mut(n).enumerate().for_each(|(c, column)| {
            column[c] = diagonal[c];
            for (r, o) in column.iter_mut().enumerate().skip(c + 1) {
                *o = -data.c * kept(r, c) * sqrt_w[r] * sqrt_w[c];
            }
        });
        Ok(s)
    }

    /// The pairs within the drop tolerance's radius `√(−4t·ln drop)` of each point, found by a
    /// cell index (`O(N·neighbours)`); all pairs when nothing is dropped or the radius covers
    /// the points (`O(N²)`). Each kept kernel entry is evaluated once. Rows are built in
    /// parallel; a shared count stops every row as soon as the total would pass the limit.
    fn to_csr(&self, drop_tolerance: f64) -> Result<CsrMatrix> {
        self.truncated_csr(drop_tolerance, true)
    }
}

impl KernelOperator {
    /// [`LaplaceOperator::to_csr`], with the cell index (`cells`) or over all pairs (the
    /// reference it must equal bit for bit).
    fn truncated_csr(&self, drop_tolerance: f64, cells: bool) -> Result<CsrMatrix> {
        let drop = crate::error::ensure_finite("drop tolerance", drop_tolerance)?.max(0.0);
        let data = &*self.data;
        let n = self.len();
        let total = AtomicUsize::new(0);
        // Entries (a column and a value, 12 bytes) the context's memory budget allows.
        let limit = match crate::context::memory_budget() {
            0 => MAX_NNZ,
            bytes => MAX_NNZ.min((bytes / 12).min(usize::MAX as u64) as usize),
        };
        // K ≥ drop ⇔ d ≤ √(−4t ln drop); a relative margin covers rounding in K.
        let index = (cells && drop > 0.0)
            .then(|| (-4.0 * data.t * drop.ln()).max(0.0).sqrt() * (1.0 + 1e-9))
            .filter(|&r| r < data.diameter)
            .map(|r| cells::CellIndex::neighbours(&data.points(), r.max(f64::MIN_POSITIVE)));
        let progress = crate::context::Counter::new(n);
        let rows: Option<Vec<(Vec<u32>, Vec<f64>)>> = (0..n)
            .into_par_iter()
            .map(|i| {
                if total.load(Ordering::Relaxed) > limit || !progress.add(1) {
                    return None;
                }
                let mut cols = Vec::new();
                let mut vals = Vec::new();
                let mut kept_sum = 0.0;
                let mut diagonal = 0;
                let mut consider = |j: usize| {
                    if j == i {
                        diagonal = cols.len();
                        cols.push(j as u32);
                        vals.push(0.0);
                        return;
                    }
                    let k = data.kernel(i, j);
                    if k >= drop {
                        let v = data.c * k * data.weights[j];
                        cols.push(j as u32);
                        vals.push(v);
                        kept_sum += v;
                    }
                };
                match &index {
                    Some(index) => {
                        let mut candidates = Vec::new();
                        index.for_each_neighbour(i, |j| candidates.push(j as u32));
                        // Ascending columns: the same entries and sums as over all pairs.
                        candidates.sort_unstable();
                        candidates.into_iter().for_each(|j| consider(j as usize));
                    }
                    None => (0..n).for_each(&mut consider),
                }
                // The diagonal balances the kept entries: rows sum to zero.
                vals[diagonal] = -kept_sum;
                let before = total.fetch_add(cols.len(), Ordering::Relaxed);
                (before + cols.len() <= limit).then_some((cols, vals))
            })
            .collect();
        crate::context::check()?;
        let Some(rows) = rows else {
            return Err(Error::TooLarge(format!(
                "more than {limit} entries at drop tolerance {drop_tolerance} (the limit, or the \
                 context's memory budget at 12 bytes per entry); raise the tolerance"
            )));
        };
        let kept = rows.iter().map(|(c, _)| c.len()).sum();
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

#[cfg(test)]
mod tests {
    use super::cells::Truncated;
    use super::grid::{GridSum, GridTransform};
    use super::lattice::{LatticeSum, LatticeTransform};
    use super::*;
    use crate::numeric::vec3::bounding_box;
    use crate::{parse_shape, Adjacency, NormalField};

    /// The heat operator's data on the unit sphere at h = 0.1 with exact measures.
    fn sphere_data(t: f64) -> (KernelData, Vec<f64>) {
        sphere_data_on(t, crate::Grid::isotropic(0.1).unwrap())
    }

    /// The same on any grid.
    fn sphere_data_on(t: f64, grid: crate::Grid) -> (KernelData, Vec<f64>) {
        let shape = parse_shape("sphere").unwrap();
        let surface = DigitalSurface::extract(
            crate::digitize_on(shape.as_ref(), &grid, None).unwrap(),
            Adjacency::Interior,
        )
        .unwrap();
        let mu =
            SurfelMeasures::new(&surface, &NormalField::exact(&surface, shape.as_ref())).unwrap();
        let data = KernelData::new(centroid_lattice(&surface), mu.values().to_vec(), t);
        let u = surface
            .centroids()
            .iter()
            .map(|p| (p[2]).cos() + p[0] * p[0])
            .collect();
        (data, u)
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    }

    #[test]
    fn separate_surfaces_are_shifted_per_group_and_meet_the_tolerance() {
        // 12 small balls far apart: u = x oscillates over [−1, 1] while each ball sees 0.1, so
        // a global shift would put the passes' rounding bound above ε·max|Lu|.
        let shape = parse_shape("spheres:n=12,r=0.05,seed=3").unwrap();
        let h = 0.01;
        let surface = DigitalSurface::extract(
            crate::digitize_sparse(shape.as_ref(), h, None).unwrap(),
            Adjacency::Interior,
        )
        .unwrap();
        assert_eq!(surface.components().0, 12);
        let mu =
            SurfelMeasures::new(&surface, &NormalField::exact(&surface, shape.as_ref())).unwrap();
        let t = 3.0 * h * h;
        let data = KernelData::new(centroid_lattice(&surface), mu.values().to_vec(), t);
        let Geometry::Lattice { coords, .. } = &data.geometry else {
            unreachable!()
        };
        // Separate groups put the cut at its floor; the groups are the balls.
        assert_eq!(lattice::factor_cut(&data), lattice::FACTOR_CUT_FLOOR);
        let plan = LatticeTransform::plan(coords, &data.tables, lattice::FACTOR_CUT_FLOOR).unwrap();
        let groups = lattice::point_groups(coords, [plan.reach(); 3]);
        let (label, count) = (groups.label, groups.count);
        // Balls closer than the reach share a group; each ball is in one group.
        assert!((2..=12).contains(&count), "{count}");
        let (_, components) = surface.components();
        let mut group_of = [u32::MAX; 12];
        for (c, l) in components.iter().zip(&label) {
            let g = &mut group_of[*c as usize];
            assert!(*g == u32::MAX || *g == *l);
            *g = *l;
        }
        // Groups are separated by more than the reach on some axis.
        for i in (0..surface.len()).step_by(97) {
            for j in (0..surface.len()).step_by(89) {
                if label[i] != label[j] {
                    let far =
                        (0..3).any(|a| (coords[a][i] - coords[a][j]).abs() > plan.reach() as i32);
                    assert!(far, "{i} {j}");
                }
            }
        }
        let strategy = LatticeSum::new(&data, plan);
        let u: Vec<f64> = surface.centroids().iter().map(|p| p[0]).collect();
        let mut fast = vec![0.0; data.len()];
        let bound = strategy.laplacian(&data, &u, &mut fast);
        let mut exact = vec![0.0; data.len()];
        AllPairs.laplacian(&data, &u, &mut exact);
        let error = max_diff(&fast, &exact);
        let tolerance = 1e-9;
        assert!(error <= bound, "{error:e} > bound {bound:e}");
        assert!(meets_tolerance(bound, &fast, tolerance), "{bound:e}");
        // The same vector in a block of three (the others scaled) gives the same bound.
        let block: Vec<f64> = [1.0, -2.0, 0.5]
            .iter()
            .flat_map(|s| u.iter().map(move |x| s * x))
            .collect();
        let mut out = vec![0.0; 3 * data.len()];
        let bounds = strategy.laplacian_block(&data, &block, &mut out, 3);
        assert_eq!(bounds[0], bound);
        assert!((bounds[1] - 2.0 * bound).abs() <= 1e-12 * bound);
        assert!(max_diff(&out[..data.len()], &fast) == 0.0);
    }

    #[test]
    fn every_strategy_matches_all_pairs_within_its_bound() {
        // A narrow kernel (truncation skips most pairs) and the paper's width.
        let anisotropic = crate::Grid::with_spacing([0.08, 0.1, 0.13]).unwrap();
        for (t, grid) in [
            (0.004, crate::Grid::isotropic(0.1).unwrap()),
            (0.1 * 0.1f64.cbrt(), crate::Grid::isotropic(0.1).unwrap()),
            (0.004, anisotropic),
            (0.1 * 0.13f64.cbrt(), anisotropic),
        ] {
            let (data, u) = sphere_data_on(t, grid);
            let n = data.len();
            let mut exact = vec![0.0; n];
            assert_eq!(AllPairs.laplacian(&data, &u, &mut exact), 0.0);
            let scale = sum::max_abs(&exact);
            let exact_sums = AllPairs.sums(&data, &data.weights);
            let exact_diagonal = AllPairs.diagonal(&data);
            let (lo, hi) = bounding_box(&data.points());
            let grid = GridTransform::plan(n, lo, hi, t, 1e-13, true)
                .unwrap()
                .unwrap();
            let Geometry::Lattice { coords, .. } = &data.geometry else {
                unreachable!()
            };
            let lattice =
                LatticeTransform::plan(coords, &data.tables, lattice::factor_cut(&data)).unwrap();
            let strategies: Vec<(&str, Box<dyn KernelSum>)> = vec![
                ("truncated", Box::new(Truncated::new(1e-10))),
                ("grid", Box::new(GridSum::new(&data, grid))),
                ("lattice", Box::new(LatticeSum::new(&data, lattice))),
            ];
            for (name, s) in strategies {
                let mut out = vec![0.0; n];
                let bound = s.laplacian(&data, &u, &mut out);
                let err = max_diff(&out, &exact);
                assert!(
                    err <= bound.max(1e-12 * scale),
                    "{name} t {t}: {err} > {bound}"
                );
                assert!(err <= 1e-9 * scale, "{name} t {t}: {err} vs {scale}");
                let sums = s.sums(&data, &data.weights);
                assert!(
                    max_diff(&sums, &exact_sums) <= 1e-9 * sum::max_abs(&exact_sums),
                    "{name} t {t}: sums"
                );
                let diagonal = s.diagonal(&data);
                assert!(
                    max_diff(&diagonal, &exact_diagonal) <= 1e-9 * sum::max_abs(&exact_diagonal),
                    "{name} t {t}: diagonal"
                );
            }
        }
    }

    /// The tolerance-free factor cut of the lattice passes shortens their reach and at most
    /// doubles their a-posteriori bound; both results agree within the bounds.
    #[test]
    fn the_factor_cut_at_most_doubles_the_lattice_bound() {
        for t in [0.005, 0.02] {
            let (data, u) = sphere_data(t);
            let Geometry::Lattice { coords, .. } = &data.geometry else {
                unreachable!("centroids are on the lattice")
            };
            let cut = lattice::factor_cut(&data);
            assert!(
                cut > lattice::FACTOR_CUT_FLOOR && cut <= 1e-14,
                "cut {cut:e}"
            );
            let plan = |cut| LatticeTransform::plan(coords, &data.tables, cut).unwrap();
            let (floor, derived) = (plan(lattice::FACTOR_CUT_FLOOR), plan(cut));
            assert!(derived.reach() < floor.reach(), "t = {t}");
            let (floor, derived) = (
                LatticeSum::new(&data, floor),
                LatticeSum::new(&data, derived),
            );
            let n = data.len();
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            let bound_floor = floor.laplacian(&data, &u, &mut a);
            let bound_derived = derived.laplacian(&data, &u, &mut b);
            assert!(
                bound_derived <= 2.0 * bound_floor,
                "{bound_derived:e} vs {bound_floor:e}"
            );
            assert!(max_diff(&a, &b) <= bound_floor + bound_derived, "t = {t}");
        }
    }

    #[test]
    fn truncation_keeps_one_cell_index_per_radius() {
        let (data, u) = sphere_data(0.004);
        let truncated = Truncated::new(1e-10);
        let r1 = sum::radius(data.t, sum::laplacian_exponent(&data, 1e-10));
        let r2 = sum::radius(data.t, sum::laplacian_exponent(&data, 1e-10) + 7.0);
        assert!(r2 < data.diameter, "the test needs truncating radii");
        let (a, b) = (truncated.cells(&data, r1), truncated.cells(&data, r2));
        assert!(!Arc::ptr_eq(&a, &b));
        // Alternating radii (threads applying different vectors) find their own index again.
        assert!(Arc::ptr_eq(&a, &truncated.cells(&data, r1)));
        assert!(Arc::ptr_eq(&b, &truncated.cells(&data, r2)));
        // Applications from two threads at once agree with a sequential one.
        let mut seq = vec![0.0; data.len()];
        truncated.laplacian(&data, &u, &mut seq);
        let (x, y) = rayon::join(
            || {
                let mut o = vec![0.0; data.len()];
                truncated.laplacian(&data, &u, &mut o);
                o
            },
            || {
                let mut o = vec![0.0; data.len()];
                truncated.laplacian(&data, &u, &mut o);
                o
            },
        );
        assert_eq!(x, seq);
        assert_eq!(y, seq);
    }

    #[test]
    fn one_truncation_formula() {
        // R² = 4t·max(1, ln(mass/target)): e^{−R²/4t}·mass = target when the log exceeds 1.
        let (t, mass, target) = (0.02, 3.0e4, 1e-9);
        let r = sum::radius(t, sum::tail_exponent(mass, target));
        assert!((mass * (-r * r / (4.0 * t)).exp() / target - 1.0).abs() < 1e-12);
        assert_eq!(sum::tail_exponent(1.0, 0.9), 1.0);
    }

    #[test]
    fn csr_rows_sum_to_zero_and_match_apply() {
        let (data, u) = sphere_data(0.01);
        let op = KernelOperator {
            name: "heat".into(),
            evaluation: KernelEvaluation::Exact,
            plan: Arc::new(AllPairs),
            data: Arc::new(data),
            approximation: None,
        };
        let csr = op.to_csr(0.0).unwrap();
        assert_eq!(csr.nnz(), op.len() * op.len());
        let mut by_csr = vec![0.0; op.len()];
        csr.mul_vec(&u, &mut by_csr).unwrap();
        let mut by_apply = vec![0.0; op.len()];
        op.apply(&u, &mut by_apply).unwrap();
        assert!(max_diff(&by_csr, &by_apply) <= 1e-10 * sum::max_abs(&by_apply));
        let ones = vec![1.0; op.len()];
        csr.mul_vec(&ones, &mut by_csr).unwrap();
        assert!(sum::max_abs(&by_csr) < 1e-9);
        // Dropping small kernel factors keeps the rows at zero and fewer entries.
        let dropped = op.to_csr(1e-3).unwrap();
        assert!(dropped.nnz() < csr.nnz());
        dropped.mul_vec(&ones, &mut by_csr).unwrap();
        assert!(sum::max_abs(&by_csr) < 1e-9);
    }

    #[test]
    fn the_cell_indexed_csr_equals_the_all_pairs_one_bit_for_bit() {
        // Lattice and general points, drop tolerances from keeping most pairs to keeping none
        // (drop > 1 leaves the zero diagonal alone).
        for geometry in ["lattice", "points"] {
            let (mut data, _) = sphere_data(0.01);
            if geometry == "points" {
                let p = data.points();
                data.geometry = Geometry::Points {
                    coords: [0, 1, 2].map(|a| p.iter().map(|x| x[a]).collect()),
                };
            }
            let op = KernelOperator {
                name: "heat".into(),
                evaluation: KernelEvaluation::Exact,
                plan: Arc::new(AllPairs),
                data: Arc::new(data),
                approximation: None,
            };
            for drop in [1e-300, 1e-12, 1e-3, 0.5, 2.0] {
                let fast = op.truncated_csr(drop, true).unwrap();
                let reference = op.truncated_csr(drop, false).unwrap();
                assert_eq!(fast.row_ptr, reference.row_ptr, "{geometry} {drop}");
                assert_eq!(fast.cols, reference.cols, "{geometry} {drop}");
                assert_eq!(
                    fast.vals.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    reference
                        .vals
                        .iter()
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>(),
                    "{geometry} {drop}"
                );
                if drop == 2.0 {
                    assert_eq!(fast.nnz(), op.len());
                }
            }
        }
    }
}
