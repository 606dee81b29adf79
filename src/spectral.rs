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
//! Krylov method (block Davidson without preconditioner, Rayleigh–Ritz on an explicit basis
//! with two-pass block Gram–Schmidt). The block size bounds the multiplicity it resolves in
//! one sweep — a single-vector Lanczos process sees one direction per eigenspace in exact
//! arithmetic and misses repeated eigenvalues; with `block ≥ multiplicity` every copy is in
//! the starting block. Sparse operators (`combi`, `cotan`) are shift-inverted by default:
//! the solver then runs on `(S + σI)^{−1}` through a sparse Cholesky factorisation of
//! `−M·L + σM` (faer), whose largest eigenvalues are the wanted smallest ones, well separated.
//! Kernel operators are applied matrix-free; their spectrum saturates near `1/t`, which
//! clusters the unwanted end and keeps the unaccelerated Krylov method efficient.

use crate::context::stage;
use crate::error::{ensure_positive, Error, Result};
use crate::operators::LaplaceOperator;
use faer::linalg::solvers::SolveCore;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatMut, MatRef, Side};

/// Largest problem [`dense_eigenpairs`] accepts (three `n × n` matrices of f64: 9.8 GB at the
/// limit).
pub const MAX_DENSE: usize = 20_000;

/// Eigenpairs of `(−M·L) x = λ M x`: increasing `λ ≥ 0`, M-orthonormal vectors.
#[derive(Clone, Debug)]
pub struct Eigenpairs {
    n: usize,
    values: Vec<f64>,
    /// Column-major `n × k`.
    vectors: Vec<f64>,
    weights: Vec<f64>,
    residuals: Vec<f64>,
    applications: usize,
    method: &'static str,
    phases: Vec<(&'static str, f64)>,
}

impl Eigenpairs {
    /// Wall-clock seconds of each phase of the computation, in order (for the dense method:
    /// assembly, the eigensolver's reduction, divide and conquer and back-transformation
    /// phases, then the normalisation and residual checks).
    pub fn phases(&self) -> &[(&'static str, f64)] {
        &self.phases
    }

    /// Number of pairs `k`.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether no pair was computed.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Size `n` of the operator.
    pub fn dimension(&self) -> usize {
        self.n
    }

    /// Eigenvalues `λ_0 ≤ λ_1 ≤ …` of `−L` (length⁻²).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Eigenvector `i` (M-orthonormal, length `n`).
    pub fn vector(&self, i: usize) -> &[f64] {
        &self.vectors[i * self.n..(i + 1) * self.n]
    }

    /// The weights `w` of the inner product `⟨u, v⟩_M = Σ w u v`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Residuals `‖L x_i + λ_i x_i‖_M`, computed from fresh operator applications.
    pub fn residuals(&self) -> &[f64] {
        &self.residuals
    }

    /// The largest residual (0 when empty).
    pub fn residual_max(&self) -> f64 {
        self.residuals.iter().fold(0.0, |m, &r| m.max(r))
    }

    /// Operator applications (or sparse solves) the method used, the final residual check
    /// included.
    pub fn applications(&self) -> usize {
        self.applications
    }

    /// `dense`, `krylov` or `krylov-shift-invert`.
    pub fn method(&self) -> &'static str {
        self.method
    }

    /// Spectral coefficients `c_i = ⟨x_i, f⟩_M` for the first `k` pairs. `O(n·k)`.
    pub fn coefficients(&self, f: &[f64], k: usize) -> Result<Vec<f64>> {
        self.check_function(f, k)?;
        Ok((0..k)
            .map(|i| {
                self.vector(i)
                    .iter()
                    .zip(f)
                    .zip(&self.weights)
                    .map(|((x, f), w)| x * f * w)
                    .sum()
            })
            .collect())
    }

    /// The reconstruction `f^(k) = E_k E_kᵀ M f = Σ_{i<k} ⟨x_i, f⟩_M x_i`: the M-orthogonal
    /// projection of `f` on the first `k` eigenvectors. `O(n·k)`.
    pub fn reconstruct(&self, f: &[f64], k: usize) -> Result<Vec<f64>> {
        let c = self.coefficients(f, k)?;
        let mut out = vec![0.0; self.n];
        for (i, ci) in c.iter().enumerate() {
            for (o, x) in out.iter_mut().zip(self.vector(i)) {
                *o += ci * x;
            }
        }
        Ok(out)
    }

    fn check_function(&self, f: &[f64], k: usize) -> Result<()> {
        if f.len() != self.n {
            return Err(Error::InvalidArgument(format!(
                "function of length {} for an operator of size {}",
                f.len(),
                self.n
            )));
        }
        if k > self.len() {
            return Err(Error::InvalidArgument(format!(
                "{k} eigenvectors asked, {} computed",
                self.len()
            )));
        }
        if f.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(
                "function values must be finite".into(),
            ));
        }
        Ok(())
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
    /// (length⁻²); `None` picks `σ = 0.01·trace(S)/n`.
    ShiftInvert {
        /// The shift σ.
        shift: Option<f64>,
    },
}

/// Options of [`smallest_eigenpairs`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EigenOptions {
    /// Vectors added per iteration; also the largest multiplicity resolved in one sweep.
    /// `None`: `clamp(k/8, 4, 32)`.
    pub block: Option<usize>,
    /// A pair is converged when its residual on the transformed operator is ≤
    /// `tolerance · ‖operator‖` (estimated by the extreme Ritz value).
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

/// `out = S y = −M^{1/2} L M^{−1/2} y`.
fn apply_symmetric(
    op: &dyn LaplaceOperator,
    sqrt_w: &[f64],
    y: &[f64],
    scratch: &mut [f64],
    out: &mut [f64],
) -> Result<()> {
    for ((s, y), r) in scratch.iter_mut().zip(y).zip(sqrt_w) {
        *s = y / r;
    }
    op.apply(scratch, out)?;
    for (o, r) in out.iter_mut().zip(sqrt_w) {
        *o *= -r;
    }
    Ok(())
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

/// All eigenpairs (or the first `k`) by dense diagonalisation of `S` ([`crate::dense_eigen`]:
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
        crate::dense_eigen::symmetric_eigen(s, n)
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
    let mut scratch = vec![0.0; n];
    let mut sy = vec![0.0; n];
    let mut pairs = Vec::with_capacity(k);
    for i in 0..k {
        if i < check {
            let col = &y[i * n..(i + 1) * n];
            apply_symmetric(op, sqrt_w, col, &mut scratch, &mut sy)?;
            let lambda: f64 = col.iter().zip(&sy).map(|(a, b)| a * b).sum();
            let residual = col
                .iter()
                .zip(&sy)
                .map(|(a, b)| (b - lambda * a).powi(2))
                .sum::<f64>()
                .sqrt();
            pairs.push((lambda, Some(residual), i));
        } else {
            pairs.push((values[i], None, i));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    // x = W^{-1/2} y, then the columns into sorted order (cycle by cycle, one spare column).
    if n > 0 {
        y[..n * k].par_chunks_mut(n).for_each(|col| {
            for (v, r) in col.iter_mut().zip(sqrt_w) {
                *v /= r;
            }
        });
    }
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
    })
}

/// The first `k` eigenpairs (smallest `λ`) by the block Krylov method (see the module doc).
///
/// Cost per iteration: `block` applications (or sparse solves) plus `O(n·m·block)` for the
/// orthogonalisation and a dense `m × m` eigenproblem, with the basis size
/// `m ≤ max(2(k + block), min(4(k + block), 600), k + 5·block)`. Memory `2·8·n·m` bytes.
/// Errors when the weights are not positive, `k > n`, or it does not converge within
/// `max_applications`.
pub fn smallest_eigenpairs(
    op: &dyn LaplaceOperator,
    k: usize,
    options: &EigenOptions,
) -> Result<Eigenpairs> {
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
    let block = options.block.unwrap_or((k / 8).clamp(4, 32)).clamp(1, n);
    let shift_invert = match options.transform {
        SpectralTransform::None => None,
        SpectralTransform::ShiftInvert { shift } => Some(shift),
        SpectralTransform::Auto => op.is_sparse().then_some(None),
    };
    crate::context::reserve(
        2 * 8 * n as u64 * max_basis(n, k, block) as u64,
        "the Krylov basis and its image",
    )?;
    let (y, values, applications, method) =
        stage("eigenpairs", 0.0, 0.95, || match shift_invert {
            None => {
                let mut scratch = vec![0.0; n];
                let mut apply = |x: &[f64], out: &mut [f64]| -> Result<()> {
                    for (xc, oc) in x.chunks_exact(n).zip(out.chunks_exact_mut(n)) {
                        apply_symmetric(op, &sqrt_w, xc, &mut scratch, oc)?;
                        oc.iter_mut().for_each(|v| *v = -*v);
                    }
                    Ok(())
                };
                let (y, theta, apps) =
                    largest_eigenpairs(n, k, block, tolerance, options, &mut apply)?;
                let values: Vec<f64> = theta.iter().map(|t| -t).collect();
                Ok((y, values, apps, "krylov"))
            }
            Some(shift) => {
                let inverse = stage("eigenpairs: factorisation", 0.0, 0.1, || {
                    ShiftedInverse::new(op, &sqrt_w, shift)
                })?;
                let mut apply = |x: &[f64], out: &mut [f64]| inverse.apply(x, out);
                let (y, theta, apps) =
                    largest_eigenpairs(n, k, block, tolerance, options, &mut apply)?;
                let values: Vec<f64> = theta.iter().map(|t| 1.0 / t - inverse.shift).collect();
                Ok((y, values, apps, "krylov-shift-invert"))
            }
        })?;
    finish(op, &sqrt_w, y, &values, k, applications, method)
}

/// `T = (S + σI)^{−1} = M^{1/2}(A + σM)^{−1}M^{1/2}` with `A = −M·L`, by sparse Cholesky.
struct ShiftedInverse {
    n: usize,
    shift: f64,
    sqrt_w: Vec<f64>,
    factor: faer::sparse::linalg::solvers::Llt<usize, f64>,
}

impl ShiftedInverse {
    fn new(op: &dyn LaplaceOperator, sqrt_w: &[f64], shift: Option<f64>) -> Result<Self> {
        let n = op.len();
        let csr = op.to_csr(0.0)?;
        let w = op.weights();
        let trace_s: f64 = (0..n).map(|i| -csr.get(i, i)).sum();
        let shift = match shift {
            Some(s) => ensure_positive("shift", s)?,
            None => (0.01 * trace_s / n as f64).max(f64::MIN_POSITIVE),
        };
        let mut triplets = Vec::with_capacity(csr.nnz());
        for i in 0..n {
            for p in csr.row_ptr[i]..csr.row_ptr[i + 1] {
                let j = csr.cols[p] as usize;
                // A_ij = −w_i L_ij (symmetric); lower triangle only, symmetrised.
                if j <= i {
                    let a = if j == i {
                        -w[i] * csr.vals[p] + shift * w[i]
                    } else {
                        -0.5 * (w[i] * csr.vals[p] + w[j] * csr.get(j, i))
                    };
                    triplets.push(Triplet::new(i, j, a));
                }
            }
        }
        drop(csr);
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
            .map_err(|e| Error::InvalidArgument(format!("sparse matrix: {e:?}")))?;
        let factor = a.sp_cholesky(Side::Lower).map_err(|e| {
            Error::InvalidArgument(format!(
                "sparse Cholesky of −ML + σM failed ({e:?}): −M·L is not positive semi-definite"
            ))
        })?;
        Ok(ShiftedInverse {
            n,
            shift,
            sqrt_w: sqrt_w.to_vec(),
            factor,
        })
    }

    fn apply(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.n;
        let b = x.len() / n;
        for (o, (v, r)) in out.iter_mut().zip(x.iter().zip(self.sqrt_w.iter().cycle())) {
            *o = v * r;
        }
        let mat = MatMut::from_column_major_slice_mut(out, n, b);
        self.factor.solve_in_place_with_conj(faer::Conj::No, mat);
        for (o, r) in out.iter_mut().zip(self.sqrt_w.iter().cycle()) {
            *o *= r;
        }
        Ok(())
    }
}

/// A symmetric operator applied to a column-major block: `out = B·x`.
type BlockApply<'a> = dyn FnMut(&[f64], &mut [f64]) -> Result<()> + 'a;

/// SplitMix64: the deterministic random starting vectors.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Orthonormalises the columns of `z` (`n × b`) against the `m` columns of `v` and among
/// themselves (block classical Gram–Schmidt, repeated once when a column lost much of its norm,
/// then modified Gram–Schmidt with reorthogonalisation). Columns that vanish are replaced by
/// random ones.
fn orthonormalize(n: usize, v: &[f64], z: &mut [f64], rng: &mut SplitMix) {
    let m = v.len() / n;
    let b = z.len() / n;
    let project_out_basis = |z: &mut [f64]| {
        if m == 0 {
            return;
        }
        let vm = MatRef::from_column_major_slice(v, n, m);
        let cols = z.len() / n;
        let norms = |z: &[f64]| -> Vec<f64> { z.chunks_exact(n).map(norm2).collect() };
        let one_pass = |z: &mut [f64]| {
            let coef: Mat<f64> = vm.transpose() * MatRef::from_column_major_slice(z, n, cols);
            let correction: Mat<f64> = vm * &coef;
            for c in 0..cols {
                for r in 0..n {
                    z[c * n + r] -= correction[(r, c)];
                }
            }
        };
        let before = norms(z);
        one_pass(z);
        // "Twice is enough" (Kahan–Parlett, DGKS): a second pass only when a column lost more
        // than 1 − 1/√2 of its norm to the first one; otherwise the first pass has already made
        // it orthogonal to working precision.
        let kept = norms(z)
            .iter()
            .zip(&before)
            .all(|(a, b)| *a > std::f64::consts::FRAC_1_SQRT_2 * b);
        if !kept {
            one_pass(z);
        }
    };
    project_out_basis(z);
    for c in 0..b {
        let mut attempts = 0;
        loop {
            let before = norm2(&z[c * n..(c + 1) * n]);
            for _ in 0..2 {
                for p in 0..c {
                    let (head, tail) = z.split_at_mut(c * n);
                    let zp = &head[p * n..(p + 1) * n];
                    let zc = &mut tail[..n];
                    let d: f64 = zp.iter().zip(zc.iter()).map(|(a, b)| a * b).sum();
                    zc.iter_mut().zip(zp).for_each(|(x, y)| *x -= d * y);
                }
            }
            let after = norm2(&z[c * n..(c + 1) * n]);
            if after > 1e-10 * before && after > 0.0 && attempts < 8 {
                z[c * n..(c + 1) * n].iter_mut().for_each(|x| *x /= after);
                break;
            }
            // Linearly dependent (or zero): a fresh random direction, projected again.
            attempts += 1;
            let col = &mut z[c * n..(c + 1) * n];
            col.iter_mut().for_each(|x| *x = rng.next_f64());
            project_out_basis(col);
            if attempts >= 8 {
                let nrm = norm2(col);
                col.iter_mut().for_each(|x| *x /= nrm);
                break;
            }
        }
    }
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The Krylov basis size for `k` pairs in blocks of `block` on an operator of size `n`.
fn max_basis(n: usize, k: usize, block: usize) -> usize {
    (2 * (k + block))
        .max((4 * (k + block)).min(600))
        .max(k + 5 * block)
        .min(n)
}

/// The `k` largest eigenpairs of the symmetric operator `apply` (on column-major blocks) by
/// thick-restart block Davidson / block Krylov. Returns the Ritz vectors (`n × k`,
/// orthonormal), their Ritz values (decreasing) and the number of single-vector applications.
fn largest_eigenpairs(
    n: usize,
    k: usize,
    block: usize,
    tolerance: f64,
    options: &EigenOptions,
    apply: &mut BlockApply,
) -> Result<(Vec<f64>, Vec<f64>, usize)> {
    let mut rng = SplitMix(options.seed);
    // Tracked pairs: the wanted ones and a guard block, whose convergence speeds up theirs.
    let tracked = (k + block).min(n);
    // A larger basis means fewer restarts and applications (bunny-64, k = 100: 1372
    // applications with 2(k + block), 1096 with 4(k + block)); the Rayleigh–Ritz step grows
    // like m³, so the extra room stops at 600 vectors.
    let max_basis = max_basis(n, k, block);
    let mut v: Vec<f64> = Vec::with_capacity(n * max_basis);
    let mut w: Vec<f64> = Vec::with_capacity(n * max_basis);
    let mut h = Mat::<f64>::zeros(0, 0);
    let mut applications = 0;
    let mut norm_estimate = 0.0f64;
    // Leading pairs known converged.
    let mut converged = 0usize;
    let mut expansion: Vec<f64> = (0..n * block.min(n)).map(|_| rng.next_f64()).collect();
    loop {
        crate::context::check()?;
        crate::context::report(converged as f64 / k as f64);
        // Expand the basis with the new (orthonormalised) block and its image.
        orthonormalize(n, &v, &mut expansion, &mut rng);
        let b = expansion.len() / n;
        let mut image = vec![0.0; n * b];
        apply(&expansion, &mut image)?;
        applications += b;
        if image.iter().any(|x| !x.is_finite()) {
            return Err(Error::InvalidArgument(
                "the operator produced non-finite values".into(),
            ));
        }
        let m_old = v.len() / n;
        v.extend_from_slice(&expansion);
        w.extend_from_slice(&image);
        let m = m_old + b;
        // H = Vᵀ W, new columns only (the old block is unchanged); symmetrised.
        let vm = MatRef::from_column_major_slice(&v, n, m);
        let new_cols: Mat<f64> = vm.transpose() * MatRef::from_column_major_slice(&image, n, b);
        let mut h_new = Mat::<f64>::zeros(m, m);
        for c in 0..m_old {
            for r in 0..m_old {
                h_new[(r, c)] = h[(r, c)];
            }
        }
        for c in 0..b {
            for r in 0..m {
                let cc = m_old + c;
                let val = if r >= m_old {
                    0.5 * (new_cols[(r, c)] + new_cols[(cc, r - m_old)])
                } else {
                    new_cols[(r, c)]
                };
                h_new[(r, cc)] = val;
                h_new[(cc, r)] = val;
            }
        }
        h = h_new;
        // Rayleigh–Ritz: eigenpairs of H in decreasing order.
        let eig = h
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::InvalidArgument(format!("Rayleigh–Ritz failed: {e:?}")))?;
        let theta: Vec<f64> = (0..m).rev().map(|i| eig.S().column_vector()[i]).collect();
        let y = Mat::<f64>::from_fn(m, m, |r, c| eig.U()[(r, m - 1 - c)]);
        norm_estimate = theta.iter().fold(norm_estimate, |acc, t| acc.max(t.abs()));
        let want = tracked.min(m);
        // Residuals of a window of unconverged pairs: R = W y − θ V y.
        let window_start = converged.min(want);
        let window = (window_start..(window_start + block).min(want)).collect::<Vec<_>>();
        let yw = Mat::<f64>::from_fn(m, window.len(), |r, c| y[(r, window[c])]);
        let x: Mat<f64> = vm * &yw;
        let wy: Mat<f64> = MatRef::from_column_major_slice(&w, n, m) * &yw;
        let mut residual_block = Vec::with_capacity(n * window.len());
        let mut all_converged_so_far = true;
        for (c, &idx) in window.iter().enumerate() {
            let mut col: Vec<f64> = (0..n)
                .map(|r| wy[(r, c)] - theta[idx] * x[(r, c)])
                .collect();
            let rn = norm2(&col);
            let ok = rn <= tolerance * norm_estimate;
            if ok && all_converged_so_far && idx < k {
                converged = idx + 1;
            } else {
                all_converged_so_far = false;
            }
            if !ok {
                residual_block.append(&mut col);
            }
        }
        if converged >= k || m == n {
            // Final Ritz vectors of the wanted pairs, all residuals re-checked: a pair whose
            // Ritz value moved (a newly found copy of a repeated eigenvalue) resumes the loop.
            let yk = Mat::<f64>::from_fn(m, k, |r, c| y[(r, c)]);
            let xk: Mat<f64> = vm * &yk;
            let wk: Mat<f64> = MatRef::from_column_major_slice(&w, n, m) * &yk;
            let first_bad = (0..k).find(|&c| {
                let rn = (0..n)
                    .map(|r| (wk[(r, c)] - theta[c] * xk[(r, c)]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                rn > tolerance * norm_estimate
            });
            match first_bad {
                Some(c) if m < n => {
                    converged = c;
                    residual_block.clear();
                    for col in c..(c + block).min(k) {
                        residual_block
                            .extend((0..n).map(|r| wk[(r, col)] - theta[col] * xk[(r, col)]));
                    }
                }
                _ => {
                    let mut out = Vec::with_capacity(n * k);
                    for c in 0..k {
                        out.extend((0..n).map(|r| xk[(r, c)]));
                    }
                    return Ok((out, theta[..k].to_vec(), applications));
                }
            }
        }
        if applications >= options.max_applications {
            return Err(Error::NotConverged(format!(
                "eigensolver did not converge in {applications} applications \
                 ({converged} of {k} pairs converged)"
            )));
        }
        // The next block: residuals of the unconverged window, topped up with random vectors.
        let b_next = block.min(n - m.min(n)).max(1);
        residual_block.truncate(n * b_next);
        while residual_block.len() < n * b_next {
            residual_block.extend((0..n).map(|_| rng.next_f64()));
        }
        // Thick restart: keep the leading Ritz vectors when the basis is full.
        if m + b_next > max_basis {
            let keep = (tracked + block).max(max_basis / 2).min(m - b_next.min(m));
            let yk = Mat::<f64>::from_fn(m, keep, |r, c| y[(r, c)]);
            let vk: Mat<f64> = vm * &yk;
            let wk: Mat<f64> = MatRef::from_column_major_slice(&w, n, m) * &yk;
            v.clear();
            w.clear();
            for c in 0..keep {
                v.extend((0..n).map(|r| vk[(r, c)]));
                w.extend((0..n).map(|r| wk[(r, c)]));
            }
            h = Mat::<f64>::from_fn(keep, keep, |r, c| if r == c { theta[r] } else { 0.0 });
        }
        expansion = residual_block;
    }
}
