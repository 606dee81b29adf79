//! The thick-restart block Krylov method: shift-invert by sparse Cholesky, block
//! orthogonalisation, restarts.

use super::*;

/// `T = (S + σI)^{−1} = M^{1/2}(A + σM)^{−1}M^{1/2}` with `A = −M·L`, by sparse Cholesky.
pub(super) struct ShiftedInverse {
    pub(super) n: usize,
    pub(super) shift: f64,
    pub(super) sqrt_w: Vec<f64>,
    pub(super) factor: faer::sparse::linalg::solvers::Llt<usize, f64>,
}

impl ShiftedInverse {
    /// `shift`: σ, or `None` for the default of `DEFAULT_SHIFT_FRACTION` for `k` pairs.
    pub(super) fn new(
        op: &dyn LaplaceOperator,
        sqrt_w: &[f64],
        shift: Option<f64>,
        k: usize,
    ) -> Result<Self> {
        let n = op.len();
        let csr = op.to_csr(0.0)?;
        let w = op.weights();
        let shift = match shift {
            Some(s) => ensure_positive("shift", s)?,
            None => {
                let trace_s: f64 = (0..n).map(|i| -csr.get(i, i)).sum();
                let estimate =
                    std::f64::consts::PI * k.max(1) as f64 * trace_s / (n as f64).powi(2);
                (DEFAULT_SHIFT_FRACTION * estimate).max(f64::MIN_POSITIVE)
            }
        };
        // A = −M·L + σM, lower triangle only.
        let mut triplets = csr.stiffness_lower_triplets(w);
        for e in &mut triplets {
            if e.row == e.col {
                e.val += shift * w[e.row];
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

    pub(super) fn apply(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.n;
        let b = x.len() / n;
        out.copy_from_slice(x);
        scale_columns(out, &self.sqrt_w, |v, r| v * r);
        let mat = MatMut::from_column_major_slice_mut(out, n, b);
        self.factor.solve_in_place_with_conj(faer::Conj::No, mat);
        scale_columns(out, &self.sqrt_w, |v, r| v * r);
        Ok(())
    }
}

/// A symmetric operator applied to a column-major block: `out = B·x`.
pub(super) type BlockApply<'a> = dyn FnMut(&[f64], &mut [f64]) -> Result<()> + 'a;

/// Projects the columns of `z` (`n × cols`) out of the span of the `m` orthonormal columns of
/// `v` (block classical Gram–Schmidt, repeated once when a column lost much of its norm) and
/// returns the coefficients `C = Vᵀ z` (`m × cols`, both passes summed), so that
/// `z_before = V·C + z_after`. `O(n·m·cols)` per pass.
pub(super) fn project_out(n: usize, v: &[f64], z: &mut [f64]) -> Mat<f64> {
    let m = v.len() / n;
    let cols = z.len() / n;
    if m == 0 {
        return Mat::zeros(0, cols);
    }
    let norms = |z: &[f64]| -> Vec<f64> { z.chunks_exact(n).map(norm2).collect() };
    let one_pass = |z: &mut [f64]| -> Mat<f64> {
        let coef = tall::gram(v, z, n);
        tall::add_product(z, v, coef.as_ref(), -1.0, n);
        coef
    };
    let before = norms(z);
    let mut coef = one_pass(z);
    // "Twice is enough" (Kahan–Parlett, DGKS): a second pass only when a column lost more than
    // 1 − 1/√2 of its norm to the first one; otherwise the first pass has already made it
    // orthogonal to working precision.
    let kept = norms(z)
        .iter()
        .zip(&before)
        .all(|(a, b)| *a > std::f64::consts::FRAC_1_SQRT_2 * b);
    if !kept {
        coef += one_pass(z);
    }
    coef
}

/// Orthonormalises the columns of `z` (`n × b`), already orthogonal to the `m` columns of `v`,
/// among themselves (modified Gram–Schmidt with reorthogonalisation). Columns that vanish are
/// replaced by random ones, projected out of `v` and the previous columns.
pub(super) fn orthonormalize_within(n: usize, v: &[f64], z: &mut [f64], rng: &mut SplitMix) {
    let b = z.len() / n;
    for c in 0..b {
        let mut attempts = 0;
        loop {
            let before = norm2(&z[c * n..(c + 1) * n]);
            // Classical Gram–Schmidt against the previous columns, twice.
            let (previous, tail) = z.split_at_mut(c * n);
            for _ in 0..2 {
                let coef = tall::gram(previous, &tail[..n], n);
                tall::add_product(&mut tail[..n], previous, coef.as_ref(), -1.0, n);
            }
            let after = norm2(&z[c * n..(c + 1) * n]);
            if after > 1e-10 * before && after > 0.0 && attempts < 8 {
                z[c * n..(c + 1) * n].iter_mut().for_each(|x| *x /= after);
                break;
            }
            // Linearly dependent (or zero): a fresh random direction, projected again.
            attempts += 1;
            let col = &mut z[c * n..(c + 1) * n];
            col.iter_mut().for_each(|x| *x = rng.next_f64() - 0.5);
            project_out(n, v, col);
            if attempts >= 8 {
                let nrm = norm2(col);
                col.iter_mut().for_each(|x| *x /= nrm);
                break;
            }
        }
    }
}

pub(super) fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// What [`largest_eigenpairs`] found.
pub(super) struct KrylovResult {
    /// Ritz vectors, column-major `n × k`, orthonormal.
    pub(super) vectors: Vec<f64>,
    /// Their Ritz values, decreasing.
    pub(super) values: Vec<f64>,
    /// Single-vector applications.
    pub(super) applications: usize,
    /// Seconds per phase (with the `timing` feature).
    pub(super) phases: Vec<(&'static str, f64)>,
}

/// The Krylov basis size for `k` pairs in blocks of `block` on an operator of size `n`.
pub(super) fn max_basis(n: usize, k: usize, block: usize) -> usize {
    (2 * (k + block))
        .max((4 * (k + block)).min(600))
        .max(k + 5 * block)
        .min(n)
}

/// Lanczos steps per Rayleigh–Ritz step for a basis of `m` vectors in blocks of `b` on an
/// operator of size `n`: the dense `m × m` eigenproblem (about `RITZ_FLOPS·m³` flops) against a
/// step's orthogonalisation (about `4·n·m·b`), clamped to `1..=MAX_RITZ_STRIDE`. At most
/// `MAX_RITZ_STRIDE − 1` steps are taken after the wanted pairs converged.
///
/// Measured on a synthetic aseg (25 structures of 400–20 000 surfels, k = 50, m up to 224):
/// the Rayleigh–Ritz steps took a fifth of the whole table's time when run at every step.
pub(super) fn ritz_stride(n: usize, m: usize, b: usize) -> usize {
    let ritz = RITZ_FLOPS * (m as f64).powi(3);
    let step = 4.0 * n as f64 * m as f64 * b.max(1) as f64;
    ((ritz / step).round() as usize).clamp(1, MAX_RITZ_STRIDE)
}

/// Flops of a dense symmetric eigendecomposition with vectors, per `m³`.
const RITZ_FLOPS: f64 = 9.0;

/// The most Lanczos steps between two Rayleigh–Ritz steps.
const MAX_RITZ_STRIDE: usize = 4;

/// Vectors a thick restart keeps out of a full basis of `max_basis`, leaving room for a block.
pub(super) fn restart_keep(tracked: usize, block: usize, max_basis: usize) -> usize {
    (tracked + block)
        .max(max_basis / 2)
        .min(max_basis.saturating_sub(block))
}

/// The `k` largest eigenpairs of the symmetric operator `apply` (on column-major blocks) by
/// thick-restart block Lanczos with full reorthogonalisation. Returns the Ritz vectors
/// (`n × k`, orthonormal), their Ritz values (decreasing) and the number of single-vector
/// applications.
///
/// The process keeps `A·V = V·H + Q·B·E_lastᵀ`: `V` the orthonormal basis (`n × m`),
/// `H = Vᵀ A V` its projection, `Q` the next block and `B` its coupling to the last block of
/// `V`. A Ritz pair `(θ, V·y)` therefore has the residual norm `‖B·y_last‖` (the last block's
/// rows of `y`), which costs `O(b²·m)` instead of forming `V·y` and `A·V·y`; the Ritz vectors
/// are formed only at a thick restart (the leading ones become the new basis, `H` their Ritz
/// values) and at the end. The image `A·V` is never stored.
pub(super) fn largest_eigenpairs(
    n: usize,
    k: usize,
    block: usize,
    tolerance: f64,
    options: &EigenOptions,
    per_value: bool,
    apply: &mut BlockApply,
) -> Result<KrylovResult> {
    let mut clock = crate::numeric::timing::PhaseClock::start();
    let mut rng = SplitMix(options.seed);
    // Tracked pairs: the wanted ones and a guard block, whose convergence speeds up theirs.
    let tracked = (k + block).min(n);
    // A larger basis means fewer restarts and applications (bunny-64, k = 100: 1372
    // applications with 2(k + block), 1096 with 4(k + block)); the Rayleigh–Ritz step grows
    // like m³, so the extra room stops at 600 vectors.
    let max_basis = max_basis(n, k, block);
    let mut v: Vec<f64> = Vec::with_capacity(n * max_basis);
    let mut h = Mat::<f64>::zeros(0, 0);
    let mut applications = 0;
    let mut norm_estimate = 0.0f64;
    let mut q: Vec<f64> = (0..n * block.min(n))
        .map(|_| rng.next_f64() - 0.5)
        .collect();
    project_out(n, &v, &mut q);
    orthonormalize_within(n, &v, &mut q, &mut rng);
    // The known part of the next step's coefficients: `Vᵀ A Q` is `known` on the columns
    // `start..start + known.nrows()` of V (up to rounding) and is otherwise found by the
    // orthogonalisation.
    let mut known: (usize, Mat<f64>) = (0, Mat::zeros(0, block.min(n)));
    let mut steps_since_ritz = 0;
    loop {
        crate::context::check()?;
        // One Lanczos step: Z = A·Q, appended Q, Z orthogonalised against the basis.
        let b = q.len() / n;
        let mut z = vec![0.0; n * b];
        apply(&q, &mut z)?;
        applications += b;
        clock.accumulate("eigenpairs: applications");
        if z.iter().any(|x| !x.is_finite()) {
            return Err(Error::InvalidArgument(
                "the operator produced non-finite values".into(),
            ));
        }
        let m_old = v.len() / n;
        v.extend_from_slice(&q);
        let m = m_old + b;
        // H's new columns C = Vᵀ A Q. The coupling to the previous block (or, after a restart,
        // to the kept Ritz vectors) is known, `known`, and so is most of Z's norm once the
        // three-term part is removed: the full pass over the basis then only meets rounding
        // errors and one pass (two reads of V) suffices, not two.
        let mut coef = Mat::<f64>::zeros(m, b);
        let (start, known_coef) = (known.0, &known.1);
        let rows = known_coef.nrows();
        if rows > 0 {
            let vk = &v[start * n..(start + rows) * n];
            tall::add_product(&mut z, vk, known_coef.as_ref(), -1.0, n);
            coef.as_mut()
                .submatrix_mut(start, 0, rows, b)
                .copy_from(known_coef.as_ref());
        }
        let diagonal = tall::gram(&q, &z, n);
        tall::add_product(&mut z, &q, diagonal.as_ref(), -1.0, n);
        coef += project_out(n, &v, &mut z);
        for c in 0..b {
            for r in 0..b {
                coef[(m_old + r, c)] += diagonal[(r, c)];
            }
        }
        let mut h_new = Mat::<f64>::zeros(m, m);
        h_new
            .as_mut()
            .submatrix_mut(0, 0, m_old, m_old)
            .copy_from(h.as_ref());
        for c in 0..b {
            let cc = m_old + c;
            for r in 0..m {
                let val = if r >= m_old {
                    0.5 * (coef[(r, c)] + coef[(cc, r - m_old)])
                } else {
                    coef[(r, c)]
                };
                h_new[(r, cc)] = val;
                h_new[(cc, r)] = val;
            }
        }
        h = h_new;
        // The next block and its coupling B = Q_nextᵀ Z. Near the end of a small problem the
        // block shrinks to what is left of the space; the residual estimate then no longer
        // holds, and the next (final, exact) step decides.
        let b_next = block.min(n - m);
        let exact_relation = b_next == b;
        let mut q_next = z[..n * b_next].to_vec();
        orthonormalize_within(n, &v, &mut q_next, &mut rng);
        let coupling = tall::gram(&q_next, &z, n);
        clock.accumulate("eigenpairs: orthogonalisation");
        // Rayleigh–Ritz only every few steps when it costs more than a step (small n, large
        // basis); always before a restart, at the end of the space, and near max_applications.
        steps_since_ritz += 1;
        let ritz_due = m + b_next > max_basis
            || m == n
            || !exact_relation
            || applications + b * ritz_stride(n, m, b) >= options.max_applications
            || steps_since_ritz >= ritz_stride(n, m, b);
        if !ritz_due {
            known = (m_old, coupling.transpose().to_owned());
            q = q_next;
            continue;
        }
        steps_since_ritz = 0;
        // Rayleigh–Ritz: eigenpairs of H in decreasing order.
        let eig = h
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::InvalidArgument(format!("Rayleigh–Ritz failed: {e:?}")))?;
        let theta: Vec<f64> = (0..m).rev().map(|i| eig.S().column_vector()[i]).collect();
        let y = Mat::<f64>::from_fn(m, m, |r, c| eig.U()[(r, m - 1 - c)]);
        norm_estimate = theta.iter().fold(norm_estimate, |acc, t| acc.max(t.abs()));
        // Residual norms ‖B·y_last‖ of the wanted pairs.
        let want = k.min(m);
        let last_rows = y.as_ref().submatrix(m_old, 0, b, want);
        let residual_rows: Mat<f64> = &coupling * last_rows;
        let converged = (0..want)
            .take_while(|&c| {
                let rn = (0..b_next)
                    .map(|r| residual_rows[(r, c)].powi(2))
                    .sum::<f64>()
                    .sqrt();
                rn <= tolerance
                    * if per_value {
                        theta[c].abs()
                    } else {
                        norm_estimate
                    }
            })
            .count();
        crate::context::report(converged as f64 / k as f64);
        clock.accumulate("eigenpairs: Rayleigh–Ritz");
        if (converged >= k && exact_relation) || m == n {
            let mut vectors = vec![0.0; n * k];
            tall::add_product(&mut vectors, &v, y.as_ref().submatrix(0, 0, m, k), 1.0, n);
            clock.accumulate("eigenpairs: restarts and Ritz vectors");
            return Ok(KrylovResult {
                vectors,
                values: theta[..k].to_vec(),
                applications,
                phases: clock.into_phases(),
            });
        }
        if applications >= options.max_applications {
            return Err(Error::NotConverged(format!(
                "eigensolver did not converge in {applications} applications \
                 ({converged} of {k} pairs converged)"
            )));
        }
        // Thick restart: the leading Ritz vectors become the basis when it is full; their
        // projection is diagonal and the next block's coupling is B·y_last.
        if m + b_next > max_basis {
            let keep = restart_keep(tracked, block, max_basis).min(m);
            let mut kept = vec![0.0; n * keep];
            tall::add_product(&mut kept, &v, y.as_ref().submatrix(0, 0, m, keep), 1.0, n);
            v.clear();
            v.extend_from_slice(&kept);
            h = Mat::<f64>::from_fn(keep, keep, |r, c| if r == c { theta[r] } else { 0.0 });
            // Qᵀ_next A V_keep = B·y_last.
            let b_y: Mat<f64> = &coupling * y.as_ref().submatrix(m_old, 0, b, keep);
            known = (0, b_y.transpose().to_owned());
            clock.accumulate("eigenpairs: restarts and Ritz vectors");
        } else {
            // Q_nextᵀ A Q = B.
            known = (m_old, coupling.transpose().to_owned());
        }
        q = q_next;
    }
}
