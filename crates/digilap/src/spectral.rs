//! Spectral decomposition of the Laplace–Beltrami operators: the generalized symmetric
//! eigenproblem `(−M·L) x = λ M x` (docs/design.md §3) with `M = diag(w)` the operator's weights
//! (surfel measures μ, vertex areas, or 1 for `combi`).
//!
//! **Convention.** Eigenvalues are `λ ≥ 0` in increasing order (`−L x = λ x`, so `λ` is the
//! eigenvalue of `−Δ`, units length⁻²); eigenvectors are **M-orthonormal**:
//! `⟨x_i, x_j⟩_M = Σ_s w_s x_i(s) x_j(s) = δ_ij`. Each vector's sign is fixed so that its entry
//! of largest magnitude is positive (reproducible output). The residual of a pair is
//! `‖L x + λ x‖_M`, which equals `‖S y − λ y‖₂` for the symmetric form
//! `S = M^{1/2}(−L)M^{−1/2}`, `y = M^{1/2} x`.
//!
//! **Methods.** [`dense_eigenpairs`] assembles `S` and diagonalises it with faer
//! (`O(n³)` time, `O(n²)` memory; all pairs). [`smallest_eigenpairs`] is a thick-restart block
//! Lanczos method with full reorthogonalisation: Rayleigh–Ritz on the explicit basis, residual
//! norms read off the projected problem (no Ritz vector is formed until a restart or the end),
//! the Gram–Schmidt pass over the basis done once after the three-term part is removed. The
//! block size bounds the multiplicity it resolves in one sweep — a single-vector Lanczos
//! process sees one direction per eigenspace in exact arithmetic and misses repeated
//! eigenvalues; with `block ≥ multiplicity` every copy is in the starting block. Sparse
//! operators (`combi`, `cotan`) are shift-inverted by default: the solver then runs on
//! `(S + σI)^{−1}` through a sparse Cholesky factorisation of `−M·L + σM` (faer), whose largest
//! eigenvalues are the wanted smallest ones, well separated. Kernel operators are applied
//! matrix-free; their spectrum saturates near `1/t`, which clusters the unwanted end and keeps
//! the unaccelerated Krylov method efficient.

use crate::context::stage;
use crate::error::{ensure_positive, Error, Result};
use crate::numeric::SplitMix;
use crate::operators::LaplaceOperator;
use faer::linalg::solvers::SolveCore;
use faer::sparse::SparseColMat;
use faer::{Mat, MatMut, Side};

mod eigenpairs;
mod generalized;
mod krylov;
mod tall;
pub use eigenpairs::*;
pub use generalized::fem_eigenpairs;
use krylov::*;

/// Largest problem [`dense_eigenpairs`] accepts (three `n × n` matrices of f64: 9.8 GB at the
/// limit).
pub const MAX_DENSE: usize = 20_000;

/// Above this fraction `k/n` of the spectrum, [`prefers_dense`] picks the dense path.
///
/// Measured with the heat operator (t = 3, II r = 6; the Krylov cost at large `k` is its
/// orthogonalisation and Rayleigh–Ritz, about `n·k²`, whatever the operator), 2 cores: at
/// n = 3 496 (bunny-32) the dense path takes 5.8 s, Krylov 13.8 s for k = 500 and 103 s for
/// k = 1000; at n = 13 236 (bunny-64) dense 210–280 s, Krylov 5.9 s for k = 100, 14.4 s for 300,
/// 32 s for 500. Fitting Krylov ≈ 1.5·10⁻⁸·n·k² s (its upper range) against dense
/// ≈ 1.2·10⁻¹⁰·n³ s puts the crossover at `k ≈ 0.09·n`.
pub(crate) const DENSE_FRACTION: f64 = 0.09;

/// Whether the dense path is expected to be faster than the Krylov method for the first `k`
/// of `n` pairs: `k > ``DENSE_FRACTION``·n` and `n ≤ `[`MAX_DENSE`].
pub fn prefers_dense(n: usize, k: usize) -> bool {
    n <= MAX_DENSE && k as f64 > DENSE_FRACTION * n as f64
}

/// The default shift of [`SpectralTransform::ShiftInvert`] as a fraction of an estimate of
/// the `k`-th eigenvalue: `σ = 0.01·λ̂_k` with `λ̂_k = π·k·trace(S)/n²` (length⁻²).
///
/// The estimate is Weyl's law `λ_k ≈ 4πk/area` with the area written through the operator
/// itself: the mean diagonal `trace(S)/n` is about `4/h²` for a surface of `n ≈ area/h²`
/// elements, so it holds whatever the units of the weights and of `L` (`combi` has unit
/// weights and lattice units). On cotan bunny-128 it gives `λ̂_100 = 0.035` against
/// `λ_100 = 0.030`, on `combi` of the unit sphere at h = 0.05 0.168 against 0.147.
///
/// Why a hundredth: the transformed eigenvalues `1/(λ + σ)` separate the wanted ones best when
/// `σ` is small against `λ_k`, but rounding in each solve is of order `ε/σ` along the null
/// space (the constants), which pollutes a pair at `λ` to about `ε·λ/σ`; a hundredth of `λ_k`
/// keeps both near their best. Measured on cotan bunny-128, k = 100: σ = 0.062 (the first
/// default, 0.01·trace(S)/n) took 760 solves, σ from 6e-4 down to 6e-8 all 520; at
/// `tolerance = 1e-14` the residuals reach 3e-14 with σ = 3.1e-4 and only 2e-12 with σ = 6e-6.
pub(crate) const DEFAULT_SHIFT_FRACTION: f64 = 0.01;

/// The share of the residual target that [`smallest_eigenpairs`] grants an operator's
/// [`approximation`](LaplaceOperator::approximation) (matrix-free kernel operators): the Krylov
/// method runs on `S̃` with `‖S̃ − S‖₂ ≤ share·tolerance·‖S‖₂`, so a pair it converges
/// (residual ≤ `tolerance·‖S̃‖` on `S̃`) has a residual on `S` within `(1 + 2·share)` of the
/// target, and its eigenvalue moves by at most `share·tolerance·‖S‖₂` (Weyl). The final
/// Rayleigh quotients and residuals are those of `S`. On bunny-128 (heat, t = 3 voxel²,
/// tolerance 1e-10) the lattice passes' reach drops from 42 to 35 lattice steps.
pub(crate) const APPROXIMATION_SHARE: f64 = 0.1;

/// The default block size of [`smallest_eigenpairs`] for `k` pairs: `clamp(k/8, 4, 32)`,
/// rounded down to a multiple of 8 from 8 on. The kernel operators' lattice passes run the
/// vectors of a block in SIMD groups of 8 (a block of 12 is a group of 8 and one of 4, and walks
/// the plan twice), while a smaller block needs fewer applications in all. Measured on bunny-128,
/// heat t = 3 voxel², k = 100, 2 cores: block 4: 1092 applications, 36.7 s; 8: 1260, 25.8 s;
/// 12: 1384, 28.5 s; 16: 1540, 30.3 s (the shift-inverted cotan operator: 3.3 s with 8 or 12).
pub fn default_block(k: usize) -> usize {
    let block = (k / 8).clamp(4, 32);
    if block >= 8 {
        block / 8 * 8
    } else {
        block
    }
}

/// Spectral transformation of [`smallest_eigenpairs`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpectralTransform {
    /// Shift-invert for sparse operators (`combi`, `cotan`), none for kernel operators.
    Auto,
    /// The Krylov method on `S` itself, matrix-free.
    None,
    /// The Krylov method on `(S + σI)^{−1}` (sparse Cholesky of `−ML + σM`). `σ > 0`
    /// (length⁻²); `None` picks a hundredth of an estimate of `λ_k`
    /// (`DEFAULT_SHIFT_FRACTION`).
    ShiftInvert {
        /// The shift σ.
        shift: Option<f64>,
    },
}

/// Options of [`smallest_eigenpairs`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EigenOptions {
    /// Vectors added per iteration; also the largest multiplicity resolved in one sweep.
    /// `None`: [`default_block`]`(k)`.
    pub block: Option<usize>,
    /// A pair is converged when its residual on the transformed operator is ≤
    /// `tolerance · ‖operator‖` (estimated by the extreme Ritz value) without a transform, or
    /// ≤ `tolerance · θ` with shift-invert (θ its Ritz value, as ARPACK; both bound the
    /// residual of `S` by about `tolerance · ‖S‖`).
    pub tolerance: f64,
    /// Give up (with an error) after this many operator applications.
    pub max_applications: usize,
    /// Spectral transformation.
    pub transform: SpectralTransform,
    /// Seed of the random starting block (the result is deterministic for a seed).
    pub seed: u64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            block: None,
            tolerance: 1e-10,
            max_applications: 200_000,
            transform: SpectralTransform::Auto,
            seed: 0x5eed_d161_1a90,
        }
    }
}

/// Square roots of the weights, checked positive (M must be positive definite).
fn sqrt_weights(op: &dyn LaplaceOperator) -> Result<Vec<f64>> {
    let w = op.weights();
    if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(Error::InvalidArgument(format!(
            "weight {i} is {}: the eigenproblem needs positive weights (M positive definite); \
             with integral-invariant measures a surfel whose normal is perpendicular to it has \
             μ = 0 — use a larger II radius or exact/trivial measures",
            w[i]
        )));
    }
    Ok(w.iter().map(|v| v.sqrt()).collect())
}

/// `out = −S y = M^{1/2} L M^{−1/2} y` for a column-major block `y` (one block application).
fn apply_negated_symmetric(
    op: &dyn LaplaceOperator,
    sqrt_w: &[f64],
    y: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let mut scratch = y.to_vec();
    scale_columns(&mut scratch, sqrt_w, |v, r| v / r);
    op.apply_block(&scratch, out)?;
    scale_columns(out, sqrt_w, |v, r| v * r);
    Ok(())
}

/// Columns per block application in the final residual checks.
const CHECK_BLOCK: usize = 16;

/// `x[j·n + i] = f(x[j·n + i], r[i])` for every column `j` of a column-major block.
fn scale_columns(x: &mut [f64], r: &[f64], f: impl Fn(f64, f64) -> f64 + Sync) {
    use rayon::prelude::*;
    if r.is_empty() {
        return;
    }
    x.par_chunks_mut(r.len()).for_each(|col| {
        for (v, r) in col.iter_mut().zip(r) {
            *v = f(*v, *r);
        }
    });
}

/// `max_{i ≥ j} |Σ_s w_s x_i[s] x_j[s] − δ_ij|`: how far `vectors` are from orthonormal under
/// the lumped mass `weights` (e.g. eigenvectors carried to another discretisation and checked
/// under its own mass). `O(k²·n)` for `k` vectors of length `n`; every vector must have
/// `weights.len()` entries.
pub fn orthonormality_defect(vectors: &[&[f64]], weights: &[f64]) -> Result<f64> {
    if let Some(v) = vectors.iter().find(|v| v.len() != weights.len()) {
        return Err(Error::InvalidArgument(format!(
            "a vector of length {} for {} weights",
            v.len(),
            weights.len()
        )));
    }
    let mut worst = 0.0f64;
    for (i, x) in vectors.iter().enumerate() {
        for (j, y) in vectors[..=i].iter().enumerate() {
            let d: f64 = weights
                .iter()
                .zip(x.iter().zip(y.iter()))
                .map(|(w, (a, b))| w * a * b)
                .sum();
            worst = worst.max((d - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    Ok(worst)
}

/// All eigenpairs (or the first `k`) by dense diagonalisation of `S` (`digilap_dense_eigen`:
/// blocked tridiagonalisation, faer's divide and conquer and back-transformation).
///
/// `S` comes from [`LaplaceOperator::symmetric_dense_lower`] with `drop_tolerance` (kernel
/// operators: entries with kernel factor below it are dropped and the diagonal rebalanced; 0
/// keeps all).
/// `O(n³)` time, `2·8·n²` bytes; errors with [`Error::TooLarge`] above [`MAX_DENSE`].
/// Residuals are measured for the first `check` pairs (one application each; the dense solver
/// is backward stable, so the rest are at rounding level too).
pub fn dense_eigenpairs(
    op: &dyn LaplaceOperator,
    k: Option<usize>,
    drop_tolerance: f64,
    check: usize,
) -> Result<Eigenpairs> {
    crate::operators::ensure_self_adjoint(op)?;
    let n = op.len();
    if n > MAX_DENSE {
        return Err(Error::TooLarge(format!(
            "dense eigenproblem of size {n} (limit {MAX_DENSE}); use the iterative method"
        )));
    }
    let k = k.unwrap_or(n);
    if k > n {
        return Err(Error::InvalidArgument(format!(
            "{k} eigenpairs asked of an operator of size {n}"
        )));
    }
    let mut clock = crate::numeric::timing::PhaseClock::start();
    let sqrt_w = sqrt_weights(op)?;
    crate::context::reserve(
        2 * 8 * (n as u64).pow(2),
        "the dense eigenproblem (two n × n matrices)",
    )?;
    let s = stage("eigenpairs: assembly", 0.0, 0.1, || {
        op.symmetric_dense_lower(drop_tolerance)
    })?;
    crate::context::check()?;
    clock.lap("dense assembly");
    let eig = stage("eigenpairs", 0.1, 0.95, || {
        crate::context::install_dense_monitor();
        digilap_dense_eigen::symmetric_eigen(s, n)
    })?;
    clock.extend(&eig.phases);
    let values = eig.values[..k].to_vec();
    let mut vectors = eig.vectors;
    vectors.truncate(n * k);
    let mut pairs = finish(op, &sqrt_w, vectors, &values, check, 0, "dense")?;
    clock.lap("normalisation and checks");
    pairs.phases = clock.into_phases();
    Ok(pairs)
}

/// Back-transforms symmetric-form vectors `y` (columns, orthonormal) into M-orthonormal `x`
/// and sorts by `λ`. The first `check` pairs get their Rayleigh quotient and residual from
/// fresh operator applications; the others keep the solver's `values`. In place (no second
/// `n × k` buffer), columns in parallel.
fn finish(
    op: &dyn LaplaceOperator,
    sqrt_w: &[f64],
    mut y: Vec<f64>,
    values: &[f64],
    check: usize,
    applications: usize,
    method: &'static str,
) -> Result<Eigenpairs> {
    use rayon::prelude::*;
    let n = sqrt_w.len();
    let k = values.len();
    let check = check.min(k);
    // Unit norm, largest entry positive (a deterministic sign).
    if n > 0 {
        y[..n * k].par_chunks_mut(n).for_each(|col| {
            let norm = norm2(col);
            let big = col
                .iter()
                .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
            let scale = if big < 0.0 { -1.0 / norm } else { 1.0 / norm };
            col.iter_mut().for_each(|v| *v *= scale);
        });
    }
    // Rayleigh quotients and residuals of the checked pairs, by blocks of applications.
    let mut pairs = Vec::with_capacity(k);
    let mut image = vec![0.0; n * CHECK_BLOCK.min(check.max(1))];
    for first in (0..check).step_by(CHECK_BLOCK) {
        let cols = CHECK_BLOCK.min(check - first);
        let block = &y[first * n..(first + cols) * n];
        let image = &mut image[..cols * n];
        apply_negated_symmetric(op, sqrt_w, block, image)?;
        for (c, (col, minus_sy)) in block.chunks_exact(n).zip(image.chunks_exact(n)).enumerate() {
            let lambda: f64 = -col.iter().zip(minus_sy).map(|(a, b)| a * b).sum::<f64>();
            let residual = col
                .iter()
                .zip(minus_sy)
                .map(|(a, b)| (b + lambda * a).powi(2))
                .sum::<f64>()
                .sqrt();
            pairs.push((lambda, Some(residual), first + c));
        }
    }
    pairs.extend((check..k).map(|i| (values[i], None, i)));
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    // x = W^{-1/2} y, then the columns into sorted order (cycle by cycle, one spare column).
    if n > 0 {
        y[..n * k].par_chunks_mut(n).for_each(|col| {
            for (v, r) in col.iter_mut().zip(sqrt_w) {
                *v /= r;
            }
        });
    }
    let mut scratch = vec![0.0; n];
    let mut placed = vec![false; k];
    for start in 0..k {
        if placed[start] || pairs[start].2 == start {
            placed[start] = true;
            continue;
        }
        // Slot `slot` receives the column `pairs[slot].2`.
        scratch.copy_from_slice(&y[start * n..(start + 1) * n]);
        let mut slot = start;
        loop {
            placed[slot] = true;
            let from = pairs[slot].2;
            if from == start {
                y[slot * n..(slot + 1) * n].copy_from_slice(&scratch);
                break;
            }
            y.copy_within(from * n..(from + 1) * n, slot * n);
            slot = from;
        }
    }
    y.truncate(n * k);
    Ok(Eigenpairs {
        n,
        values: pairs.iter().map(|p| p.0).collect(),
        residuals: pairs.iter().filter_map(|p| p.1).collect(),
        vectors: y,
        weights: op.weights().to_vec(),
        applications: applications + check,
        method,
        phases: Vec::new(),
        approximation: None,
    })
}

/// Pairs already normalised, with their residuals, sorted by increasing `λ` (vectors
/// column-major `n × k`, permuted along).
fn finish_order(
    n: usize,
    values: Vec<f64>,
    vectors: Vec<f64>,
    residuals: Vec<f64>,
    weights: &[f64],
    applications: usize,
    method: &'static str,
) -> Eigenpairs {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut sorted = Vec::with_capacity(vectors.len());
    for &i in &order {
        sorted.extend_from_slice(&vectors[i * n..(i + 1) * n]);
    }
    Eigenpairs {
        n,
        values: order.iter().map(|&i| values[i]).collect(),
        residuals: order.iter().map(|&i| residuals[i]).collect(),
        vectors: sorted,
        weights: weights.to_vec(),
        applications,
        method,
        phases: Vec::new(),
        approximation: None,
    }
}

/// How much the heat operator at time `t` (length²) underestimates an eigenvalue it computed
/// as `computed` (length⁻²), as a fraction of the true eigenvalue: on a plane the heat
/// operator maps the mode of eigenvalue λ to `(1 − e^(−λt))/t`, so the true value is
/// `λ = −ln(1 − computed·t)/t` and the relative error `1 − computed/λ` (about `λt/2` for small
/// `λt`). 1 when `computed·t ≥ 1` (no true eigenvalue gives it: the mode is beyond what the
/// kernel resolves); 0 for `computed ≤ 0`.
pub fn heat_eigenvalue_bias(computed: f64, t: f64) -> f64 {
    let x = computed * t;
    if x.is_nan() || x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        1.0
    } else {
        1.0 - x / -(1.0 - x).ln()
    }
}

/// The first `k` eigenpairs by the method expected to be faster ([`prefers_dense`]): the
/// dense path (residuals checked for the first 512 pairs) or [`smallest_eigenpairs`] with
/// `options`. The front ends' default.
pub fn first_eigenpairs(
    op: &dyn LaplaceOperator,
    k: usize,
    options: &EigenOptions,
) -> Result<Eigenpairs> {
    if prefers_dense(op.len(), k) {
        dense_eigenpairs(op, Some(k), 0.0, k.min(512))
    } else {
        smallest_eigenpairs(op, k, options)
    }
}

/// The first `k` eigenpairs (smallest `λ`) by the block Krylov method (see the module doc).
///
/// Cost per iteration: `block` applications (or sparse solves) plus `O(n·m·block)` for the
/// orthogonalisation (one pass over the basis, the three-term part known) and a dense
/// `m × m` eigenproblem, with the basis size
/// `m ≤ max(2(k + block), min(4(k + block), 600), k + 5·block)`; each thick restart forms
/// `keep ≈ m/2` Ritz vectors (`O(n·m·keep)`). Memory `8·n·(m + keep)` bytes.
/// Errors when the weights are not positive, `k > n`, or it does not converge within
/// `max_applications`.
pub fn smallest_eigenpairs(
    op: &dyn LaplaceOperator,
    k: usize,
    options: &EigenOptions,
) -> Result<Eigenpairs> {
    crate::operators::ensure_self_adjoint(op)?;
    let n = op.len();
    if k > n {
        return Err(Error::InvalidArgument(format!(
            "{k} eigenpairs asked of an operator of size {n}"
        )));
    }
    let tolerance = ensure_positive("eigensolver tolerance", options.tolerance)?;
    let sqrt_w = sqrt_weights(op)?;
    if k == 0 {
        return finish(op, &sqrt_w, Vec::new(), &[], 0, 0, "krylov");
    }
    let block = options.block.unwrap_or(default_block(k)).clamp(1, n);
    let shift_invert = match options.transform {
        SpectralTransform::None => None,
        SpectralTransform::ShiftInvert { shift } => Some(shift),
        SpectralTransform::Auto => op.is_sparse().then_some(None),
    };
    let tracked = (k + block).min(n);
    let basis = max_basis(n, k, block);
    crate::context::reserve(
        8 * n as u64 * (basis + restart_keep(tracked, block, basis)) as u64,
        "the Krylov basis and its thick restart",
    )?;
    let mut clock = crate::numeric::timing::PhaseClock::start();
    let (found, values, method, used) = stage("eigenpairs", 0.0, 0.95, || match shift_invert {
        None => {
            // A cheaper operator within a tenth of the residual target (see
            // APPROXIMATION_SHARE); the residuals and Rayleigh quotients are then measured on
            // the operator itself.
            let approximation = op.approximation(APPROXIMATION_SHARE * tolerance)?;
            clock.lap("eigenpairs: approximation");
            let inner = approximation.as_deref().unwrap_or(op);
            let mut apply =
                |x: &[f64], out: &mut [f64]| apply_negated_symmetric(inner, &sqrt_w, x, out);
            let found = largest_eigenpairs(n, k, block, tolerance, options, false, &mut apply)?;
            let values: Vec<f64> = found.values.iter().map(|t| -t).collect();
            let used = approximation.map(|a| a.parameters());
            Ok::<_, Error>((found, values, "krylov", used))
        }
        Some(shift) => {
            let inverse = stage("eigenpairs: factorisation", 0.0, 0.1, || {
                ShiftedInverse::new(op, &sqrt_w, shift, k)
            })?;
            clock.lap("eigenpairs: factorisation");
            let mut apply = |x: &[f64], out: &mut [f64]| inverse.apply(x, out);
            let found = largest_eigenpairs(n, k, block, tolerance, options, true, &mut apply)?;
            let values: Vec<f64> = found
                .values
                .iter()
                .map(|t| 1.0 / t - inverse.shift)
                .collect();
            Ok((found, values, "krylov-shift-invert", None))
        }
    })?;
    clock.extend(&found.phases);
    let mut pairs = finish(
        op,
        &sqrt_w,
        found.vectors,
        &values,
        k,
        found.applications,
        method,
    )?;
    clock.lap("normalisation and checks");
    pairs.phases = clock.into_phases();
    pairs.approximation = used;
    Ok(pairs)
}
