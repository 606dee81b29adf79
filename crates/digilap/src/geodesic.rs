//! Geodesic distance by the heat method (Crane, Weischedel, Wardetzky 2013) on digital
//! surfaces, with the heat operator's kernel for every differential quantity.
//!
//! 1. Heat flow: one implicit step `(I − τL) u = δ_sources` (CG on `M − τML`, see
//!    [`crate::diffusion`]), with `L` the heat operator of kernel time `t` and `τ = t` by
//!    default: `L` resolves details down to `σ = √(2t)` only, so a shorter flow would not move.
//!    The heat decays like `e^{−d/√τ}`: beyond about `27.6·√τ` it is below
//!    `RESOLVED_FRACTION` of its maximum, where the CG residual and the kernel sums' tolerance
//!    leave its gradient to noise (on a sphere of radius 40 voxels at t = 3 the far half came
//!    out 8–30 % off, some distances shorter than the chord). So the flow is repeated with
//!    `4τ, 16τ, …` (`FLOW_GROWTH`, at most `MAX_FLOWS`) until every point is resolved, and
//!    each point takes the direction of the shortest flow that resolves it (near the source the
//!    sharpest; far away the only accurate one). Measured at t = 3 voxel²: spheres of radius 20,
//!    40, 80, 160 voxels within 1.0 %, 0.3 %, 0.1 %, 0.04 % in every quarter of the distance
//!    range (tested). The long flows and the Poisson equation are preconditioned by the
//!    kernel's factored near field where that beats Jacobi ([`crate::preconditioner`]; radius
//!    80: Poisson 136 → 44 CG iterations), and each flow starts from the previous solution.
//! 2. Normalised gradient `X = −∇u/|∇u|`, with the kernel gradient
//!    `(∇u)_i = (1/2t) Σ_j G_ij μ_j (u_j − u_i) P_i(x_j − x_i)`, `G_ij = e^{−|x_i−x_j|²/4t}/(4πt)`
//!    and `P_i` the projection on the tangent plane of the surfel normal `n_i`
//!    (`∫ G(y) y yᵀ dy = 2t·I` on a plane, hence the `1/2t`).
//! 3. Poisson `L φ = div X` with the divergence that is minus the μ-adjoint of that gradient,
//!    `(div X)_i = (1/2t) Σ_j G_ij μ_j (X_i + X_j)·(x_j − x_i)`, solved as
//!    `(−M L) φ = −M div X` by CG (a consistent singular PSD system: `Σ_i μ_i (div X)_i = 0`
//!    exactly).
//! 4. The constant of integration. With kernel operators the solution is not the distance `d`
//!    but a smoothed one: on a plane, `L_t` has the symbol `(e^{−t|k|²} − 1)/t` and `div_t` the
//!    symbol `i k·e^{−t|k|²}`, so `φ̂ = d̂·s(t|k|²)` with `s(x) = x/(eˣ − 1)`. The cone tip at the
//!    source is rounded: `φ(source) − d(source) = ∫(s − 1)·FT(|x|) = C·√t` with
//!    `C = ∫_0^∞ (1/s² − 1/(e^{s²} − 1)) ds = −(√π/2)·ζ(1/2) ≈ 1.2942`, while far from the
//!    source `φ − d = O(t)`. Fixing `φ(source) = C√t` (rather than 0, Crane's choice for
//!    resolving operators) removes the `O(√t)` offset everywhere else.
//!
//! Every sum is a Gaussian sum of the operator ([`KernelOperator::gaussian_sums`]), so the
//! cost is about a dozen kernel transforms plus the two CG solves. Distances are in length
//! units. The error is dominated by the kernel width: `O(t)` away from the source, `O(σ)` in a
//! disc of radius ~σ around it (where `∇u` is smoothed out).

use crate::diffusion::{conjugate_gradient, implicit_step_with, CgReport, Preconditioner};
use crate::error::{ensure_positive, Error, Result};
use crate::operators::{KernelOperator, LaplaceOperator};
use crate::preconditioner::NearField;
use std::f64::consts::PI;

#[cfg(test)]
pub(crate) mod tests;

/// `−(√π/2)·ζ(1/2)`: the value at the source of the kernel-smoothed planar distance, in units
/// of `√t` (see [`heat_method`]).
pub const SOURCE_VALUE_FACTOR: f64 = 1.294_205_5;

/// A point's heat counts as resolved when it is at least this fraction of the flow's maximum:
/// far below it, the implicit step's CG residual (relative 1e-10) and the kernel sums' tolerance
/// (relative to their maximum) leave the gradient's direction to rounding noise. Measured: one
/// flow's directions stay right down to about 1e-15 of the maximum (sphere of radius 40 voxels,
/// t = 3). It is not larger because a longer flow, though resolved farther, is smoothed over a
/// larger width: on a thin torus (tube radius 0.4, t = 0.034) a fraction of 1e-5 handed the far
/// side to flows of 4τ–16τ, whose heat crosses the tube, and moved the distances 13 % from
/// CGAL's heat method (7.5 % with this value, as with one flow).
pub(crate) const RESOLVED_FRACTION: f64 = 1e-12;

/// Each further heat flow is this many times longer than the previous one: the heat of a flow of
/// time τ decays like `e^{−d/√τ}`, so each flow reaches twice as far.
pub(crate) const FLOW_GROWTH: f64 = 4.0;

/// At most this many heat flows (τ to 4⁹τ: distances up to about `27.6·2⁹·√τ`).
pub(crate) const MAX_FLOWS: usize = 10;

/// Options of [`heat_method`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeodesicOptions {
    /// Heat-flow time τ (length²); `None`: the operator's kernel time `t`.
    pub tau: Option<f64>,
    /// Relative residual of both CG solves.
    pub tolerance: f64,
    /// Iteration cap of each CG solve.
    pub max_iterations: usize,
    /// Precondition the CG solves with the kernel's factored near field
    /// ([`crate::preconditioner`]) rather than Jacobi: the same solutions to the same
    /// tolerance in far fewer kernel transforms on large surfaces. Falls back to Jacobi when the
    /// factor cannot be built (memory, degenerate points).
    pub near_field_preconditioner: bool,
}

impl Default for GeodesicOptions {
    fn default() -> Self {
        GeodesicOptions {
            tau: None,
            tolerance: 1e-10,
            max_iterations: 20_000,
            near_field_preconditioner: true,
        }
    }
}

/// The result of [`heat_method`].
#[derive(Clone, Debug, PartialEq)]
pub struct GeodesicDistance {
    /// Distance to the sources per surfel (length units; `C√t` at the sources, see the module
    /// documentation).
    pub distance: Vec<f64>,
    /// The first heat-flow time τ.
    pub tau: f64,
    /// Every heat-flow time used (τ, 4τ, 16τ, …; see [`heat_method`]).
    pub flow_times: Vec<f64>,
    /// Points whose heat stayed below `RESOLVED_FRACTION` of the maximum even at the longest
    /// flow (their direction is that flow's, less accurate); 0 on connected surfaces of moderate
    /// size.
    pub unresolved: usize,
    /// CG report of the first heat flow.
    pub heat: CgReport,
    /// CG report of the Poisson solve.
    pub poisson: CgReport,
}

/// Geodesic distance from `sources` on the points of the heat operator `op` (surfel
/// centroids), with `normals` (unit, one per point) for the tangent projections.
pub fn heat_method(
    op: &KernelOperator,
    normals: &[[f64; 3]],
    sources: &[usize],
    options: &GeodesicOptions,
) -> Result<GeodesicDistance> {
    let n = op.len();
    if normals.len() != n {
        return Err(Error::InvalidArgument(format!(
            "{} normals for {n} points",
            normals.len()
        )));
    }
    if normals.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::InvalidArgument("normals must be finite".into()));
    }
    if sources.is_empty() {
        return Err(Error::InvalidArgument("no source point".into()));
    }
    if let Some(&s) = sources.iter().find(|&&s| s >= n) {
        return Err(Error::InvalidArgument(format!(
            "source {s} out of range (n = {n})"
        )));
    }
    let t = op.t();
    let tau = match options.tau {
        Some(tau) => ensure_positive("heat-method time τ", tau)?,
        None => t,
    };
    let w = op.weights().to_vec();
    if w.iter().any(|v| v.is_nan() || *v <= 0.0) {
        return Err(Error::InvalidArgument(
            "the heat method needs positive measures μ".into(),
        ));
    }
    // 1–2. Heat flows and their normalised gradients, at τ, 4τ, 16τ, … until every point has
    // heat well above the solver's accuracy (see RESOLVED_FRACTION); each point takes the
    // direction of the shortest flow that resolves it.
    let mut g0 = vec![0.0; n];
    for &s in sources {
        g0[s] += 1.0 / (w[s] * sources.len() as f64);
    }
    let x = op.points();
    let sums = |q: &[f64]| op.gaussian_sums(q);
    let scale = 1.0 / (2.0 * t * 4.0 * PI * t);
    let mu_x: [Vec<f64>; 3] = [0, 1, 2].map(|a| (0..n).map(|i| w[i] * x[i][a]).collect());
    let s_mu = sums(&w)?;
    let s_mu_x: Vec<Vec<f64>> = mu_x.iter().map(|q| sums(q)).collect::<Result<_>>()?;
    let mut preconditioners = PreconditionerChoice::new(op, options.near_field_preconditioner);
    let mut field = vec![[0.0; 3]; n];
    let mut resolved = vec![false; n];
    let mut taus = Vec::new();
    let mut heat = None;
    let mut level_tau = tau;
    // Each longer flow starts from the previous one's solution.
    let mut previous: Option<Vec<f64>> = None;
    for level in 0..MAX_FLOWS {
        let share = 0.4 * level as f64 / MAX_FLOWS as f64;
        let (u, report) =
            crate::context::stage("geodesic: heat flow", share, share + 0.05, || {
                let near = preconditioners.factor(1.0, level_tau, 1.0 + level_tau / t)?;
                implicit_step_with(
                    op,
                    &g0,
                    level_tau,
                    options.tolerance,
                    options.max_iterations,
                    near.as_ref(),
                    previous.as_deref(),
                )
            })?;
        taus.push(level_tau);
        heat.get_or_insert(report);
        let top = u.iter().fold(0.0f64, |m, v| m.max(*v));
        let threshold = RESOLVED_FRACTION * top;
        // ∇u_i ∝ Σ_j K_ij μ_j (u_j − u_i)(x_j − x_i)
        //      = S[μux] − x_i S[μu] − u_i S[μx] + u_i x_i S[μ].
        let mu_u: Vec<f64> = (0..n).map(|i| w[i] * u[i]).collect();
        let s_mu_u = sums(&mu_u)?;
        let mut gradient = vec![[0.0; 3]; n];
        for a in 0..3 {
            let q: Vec<f64> = (0..n).map(|i| mu_u[i] * x[i][a]).collect();
            let s_mu_u_x = sums(&q)?;
            for i in 0..n {
                gradient[i][a] = scale
                    * (s_mu_u_x[i] - x[i][a] * s_mu_u[i] - u[i] * s_mu_x[a][i]
                        + u[i] * x[i][a] * s_mu[i]);
            }
        }
        let last = level + 1 == MAX_FLOWS;
        for i in 0..n {
            if resolved[i] || !(u[i] >= threshold || last) {
                continue;
            }
            // X = −P∇u / |P∇u| (zero where the gradient vanishes).
            let nrm = normals[i];
            let g = gradient[i];
            let dn = g[0] * nrm[0] + g[1] * nrm[1] + g[2] * nrm[2];
            let tangent = [0, 1, 2].map(|a| g[a] - dn * nrm[a]);
            let len = tangent.iter().map(|v| v * v).sum::<f64>().sqrt();
            field[i] = if len > 0.0 {
                tangent.map(|v| -v / len)
            } else {
                [0.0; 3]
            };
            resolved[i] = u[i] >= threshold;
        }
        if resolved.iter().all(|&r| r) {
            break;
        }
        previous = Some(u);
        level_tau *= FLOW_GROWTH;
    }
    let heat = heat.ok_or_else(|| Error::InvalidArgument("no heat flow".into()))?;
    let unresolved = resolved.iter().filter(|&&r| !r).count();
    // 3. div X_i ∝ Σ_j K_ij μ_j (X_i + X_j)·(x_j − x_i)
    //          = S[μ X·x] − x_i·S[μX] + X_i·S[μx] − (X_i·x_i) S[μ].
    let q: Vec<f64> = (0..n)
        .map(|i| w[i] * (0..3).map(|a| field[i][a] * x[i][a]).sum::<f64>())
        .collect();
    let s_mu_xx = sums(&q)?;
    let mut div: Vec<f64> = (0..n).map(|i| s_mu_xx[i]).collect();
    for a in 0..3 {
        let q: Vec<f64> = (0..n).map(|i| w[i] * field[i][a]).collect();
        let s_mu_field = sums(&q)?;
        for i in 0..n {
            div[i] += -x[i][a] * s_mu_field[i] + field[i][a] * s_mu_x[a][i]
                - field[i][a] * x[i][a] * s_mu[i];
        }
    }
    div.iter_mut().for_each(|d| *d *= scale);
    // (−ML) φ = −M div X, with a zero-sum right-hand side (projected to remove rounding).
    let mut b: Vec<f64> = (0..n).map(|i| -w[i] * div[i]).collect();
    let mean = b.iter().sum::<f64>() / n as f64;
    b.iter_mut().for_each(|v| *v -= mean);
    let diag = op.diagonal();
    let jacobi: Vec<f64> = (0..n)
        .map(|i| 1.0 / (-w[i] * diag[i]).max(1e-300))
        .collect();
    // The near field of the singular S, shifted by M/area: about a 25th of the sphere's first
    // eigenvalue (8π/area), enough for a definite factor, small enough to leave the low
    // frequencies to the near field. Jacobi's κ is about λ_max/λ_1 = (1/t)/(8π/area).
    let area: f64 = w.iter().sum();
    let near = preconditioners.factor(1.0 / area, 1.0, area / (8.0 * PI * t))?;
    let precond = match &near {
        Some(f) => Preconditioner::NearField(f),
        None => Preconditioner::Jacobi(&jacobi),
    };
    let mut lx = vec![0.0; n];
    let mut apply = |v: &[f64], out: &mut [f64]| -> Result<()> {
        op.apply(v, &mut lx)?;
        for i in 0..n {
            out[i] = -w[i] * lx[i];
        }
        Ok(())
    };
    let (mut phi, poisson) = crate::context::stage("geodesic: Poisson equation", 0.5, 1.0, || {
        conjugate_gradient(
            &mut apply,
            &b,
            &precond,
            vec![0.0; n],
            options.tolerance,
            options.max_iterations,
        )
    })?;
    let at_sources = sources.iter().map(|&s| phi[s]).sum::<f64>() / sources.len() as f64;
    let tip = SOURCE_VALUE_FACTOR * t.sqrt();
    phi.iter_mut().for_each(|v| *v += tip - at_sources);
    Ok(GeodesicDistance {
        distance: phi,
        tau,
        flow_times: taus,
        unresolved,
        heat,
        poisson,
    })
}

/// Chooses each CG solve's preconditioner by its expected condition number κ (CG needs about
/// `√κ` kernel transforms): Jacobi's is about `1 + τ/t` for a heat step and `area/(8πt)` for
/// the Poisson equation (`λ_max/λ_1` on a sphere), the near field's is
/// [`NearField::expected_condition`]. Measured on a sphere of radius 80 voxels at t = 3: heat
/// steps of τ = 3, 12, 48, 192 took 12, 22, 43, 80 iterations with Jacobi and 28, 38, 44, 48 with
/// the near field; the Poisson equation 136 and 44. The near field is built on the first solve
/// whose Jacobi κ exceeds [`NEAR_FIELD_MIN_CONDITION`], and only when enabled.
struct PreconditionerChoice<'a> {
    op: &'a KernelOperator,
    enabled: bool,
    near_field: Option<NearField>,
}

/// Below this expected Jacobi condition number (about 50 CG iterations to 1e-10) building the
/// near field costs more than it can save.
const NEAR_FIELD_MIN_CONDITION: f64 = 16.0;

impl<'a> PreconditionerChoice<'a> {
    fn new(op: &'a KernelOperator, enabled: bool) -> Self {
        PreconditionerChoice {
            op,
            enabled,
            near_field: None,
        }
    }

    /// The near-field factor of `mass·M + stiffness·c·S_near` when it should beat Jacobi
    /// (whose expected condition number is `jacobi`); `None`: use Jacobi. A near field that
    /// cannot be built or factored (memory, degenerate points) disables it; cancellation is an
    /// error.
    fn factor(
        &mut self,
        mass: f64,
        stiffness: f64,
        jacobi: f64,
    ) -> Result<Option<crate::preconditioner::NearFieldFactor>> {
        if !self.enabled || jacobi < NEAR_FIELD_MIN_CONDITION {
            return Ok(None);
        }
        if self.near_field.is_none() {
            match NearField::new(self.op) {
                Ok(near) => self.near_field = Some(near),
                Err(Error::Cancelled) => return Err(Error::Cancelled),
                Err(_) => {
                    self.enabled = false;
                    return Ok(None);
                }
            }
        }
        let Some(near) = &self.near_field else {
            return Ok(None);
        };
        if near.expected_condition(mass, stiffness, self.op.t()) >= jacobi {
            return Ok(None);
        }
        match near.factor(mass, stiffness) {
            Ok(f) => Ok(Some(f)),
            Err(_) => {
                self.enabled = false;
                Ok(None)
            }
        }
    }
}

/// The heat method of any operator that has one: Richardson-extrapolated
/// ([`extrapolated_heat_method`]) for `heat-extrapolated`, [`heat_method`] for `heat`; other kinds
/// are an error.
pub fn distance(
    op: &dyn LaplaceOperator,
    normals: &[[f64; 3]],
    sources: &[usize],
    options: &GeodesicOptions,
) -> Result<GeodesicDistance> {
    let full = op.heat_kernel().ok_or_else(|| {
        Error::InvalidArgument(format!(
            "the heat method needs a heat operator (heat or heat-extrapolated), not '{}'",
            op.name()
        ))
    })?;
    match op.half_time_kernel() {
        Some(half) => extrapolated_heat_method(full, half, normals, sources, options),
        None => heat_method(full, normals, sources, options),
    }
}

/// The heat method with its `O(t)` bias removed: `d = 2·d_{t/2} − d_t` from the heat method on
/// `half` (time `t/2`) and `full` (time `t`), blended into `d_{t/2}` near the sources, where the
/// rounded cone (an `O(√t)` profile, which extrapolation does not cancel) dominates: weight of
/// the extrapolated value `w = smoothstep((d_{t/2}/√t − 2)/2)`, 0 within `2√t`, 1 beyond `4√t`.
/// Unit sphere, default t, II normals: per-quarter mean relative error 0.44, 0.24, 0.21, 0.18 %
/// at h = 0.05 (2.1–4.5 % with `heat_method` alone) and 0.25–0.08 % at h = 0.025. Twice the cost
/// of one heat method. The reports (τ, flows, CG) are the `t/2` run's.
pub fn extrapolated_heat_method(
    full: &KernelOperator,
    half: &KernelOperator,
    normals: &[[f64; 3]],
    sources: &[usize],
    options: &GeodesicOptions,
) -> Result<GeodesicDistance> {
    if full.len() != half.len() {
        return Err(Error::InvalidArgument(
            "the two heat operators have different sizes".into(),
        ));
    }
    let half_options = GeodesicOptions {
        tau: options.tau.map(|tau| 0.5 * tau),
        ..*options
    };
    let fine = crate::context::stage("geodesic at t/2", 0.0, 0.5, || {
        heat_method(half, normals, sources, &half_options)
    })?;
    let coarse = crate::context::stage("geodesic at t", 0.5, 1.0, || {
        heat_method(full, normals, sources, options)
    })?;
    let root_t = full.t().sqrt();
    let distance = fine
        .distance
        .iter()
        .zip(&coarse.distance)
        .map(|(&f, &c)| {
            let s = ((f / root_t - 2.0) / 2.0).clamp(0.0, 1.0);
            let w = s * s * (3.0 - 2.0 * s);
            (1.0 - w) * f + w * (2.0 * f - c)
        })
        .collect();
    Ok(GeodesicDistance { distance, ..fine })
}

/// Errors of a distance field against a reference, over the points where `reference` is
/// finite: `(mean |d − d*|, max |d − d*|, mean |d − d*| / mean d*)`.
pub fn distance_errors(distance: &[f64], reference: &[f64]) -> Result<(f64, f64, f64)> {
    if distance.len() != reference.len() || distance.is_empty() {
        return Err(Error::InvalidArgument(
            "distance and reference lengths differ (or are empty)".into(),
        ));
    }
    let (mut sum, mut max, mut ref_sum) = (0.0, 0.0f64, 0.0);
    for (d, r) in distance.iter().zip(reference) {
        let e = (d - r).abs();
        sum += e;
        max = max.max(e);
        ref_sum += r.abs();
    }
    let m = distance.len() as f64;
    Ok((sum / m, max, sum / ref_sum.max(f64::MIN_POSITIVE)))
}

/// Accuracy of a distance field as a function of distance (see [`far_field_accuracy`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FarFieldAccuracy {
    /// Mean relative error `|d − d*|/d*` in each quarter of the reference distance range (by
    /// quantiles of `d*`), over the points farther than `far` only (NaN for an empty quarter).
    pub quarters: [f64; 4],
    /// The smallest `d / |x − x_source|` beyond `far`: below 1, a distance shorter than the
    /// straight line.
    pub min_chord_ratio: f64,
}

/// The accuracy of `distance` against `reference` (both per point, `points` their positions) as
/// a function of distance from the single `source`, beyond `far` (length units; e.g. `2√t`, where
/// the rounded cone at the source ends). `O(n log n)`.
pub fn far_field_accuracy(
    distance: &[f64],
    reference: &[f64],
    points: &[[f64; 3]],
    source: usize,
    far: f64,
) -> Result<FarFieldAccuracy> {
    let n = reference.len();
    if distance.len() != n || points.len() != n || n == 0 || source >= n {
        return Err(Error::InvalidArgument(
            "distance, reference and points must have the same non-zero length, with the source \
             among them"
                .into(),
        ));
    }
    if reference.iter().any(|r| !r.is_finite()) {
        return Err(Error::InvalidArgument(
            "reference distances must be finite".into(),
        ));
    }
    let mut sorted = reference.to_vec();
    sorted.sort_by(f64::total_cmp);
    let bound = |k: usize| sorted[(k * (n - 1)) / 4];
    let quarters = [0, 1, 2, 3].map(|k| {
        let (sum, count) = (0..n)
            .filter(|&i| reference[i] >= bound(k) && reference[i] <= bound(k + 1))
            .filter(|&i| reference[i] > far)
            .fold((0.0, 0usize), |(s, c), i| {
                (s + (distance[i] - reference[i]).abs() / reference[i], c + 1)
            });
        sum / count as f64
    });
    let min_chord_ratio = (0..n)
        .filter(|&i| reference[i] > far)
        .map(|i| {
            let chord = (0..3)
                .map(|a| (points[i][a] - points[source][a]).powi(2))
                .sum::<f64>()
                .sqrt();
            distance[i] / chord
        })
        .fold(f64::INFINITY, f64::min);
    Ok(FarFieldAccuracy {
        quarters,
        min_chord_ratio,
    })
}
