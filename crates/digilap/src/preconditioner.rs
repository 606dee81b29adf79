//! Sparse Cholesky preconditioners for the SPD systems `α·M + β·S` of a kernel operator
//! (`S = −M·L` its stiffness, `M = diag(μ)`): the implicit heat step (`α = 1`, `β = τ`) and the
//! Poisson equation (`α → 0`, `β = 1`) of the heat method.
//!
//! Why: with Jacobi, CG needs about `√κ` kernel transforms, and `κ ≈ 1 + τ/t` for a heat step and
//! `≈ (ℓ²/t)` for the Poisson equation (ℓ the object's size): on a sphere of radius 160 voxels at
//! t = 3 voxel², thousands of transforms of 500 000 points. The near field of the kernel — the
//! pairs closer than `NEAR_FIELD_RADIUS` typical spacings, a weighted graph Laplacian with a
//! dozen neighbours per point — has the same low-frequency energy once scaled (matched on the
//! coordinate functions, whose Dirichlet energy the kernel reproduces), so `α·M + β·c·S_near`,
//! factored once per `(α, β)` by faer's sparse Cholesky on one shared symbolic analysis, bounds
//! the preconditioned condition number by about `t/spacing²`, whatever τ and ℓ. The far field
//! that the near field lacks is a high-frequency difference: the kernel's symbol saturates at
//! `1/t` where the graph's keeps growing, which costs iterations but never accuracy (CG still
//! solves the exact kernel system).

use crate::error::{Error, Result};
use crate::operators::{KernelOperator, LaplaceOperator};
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::SparseColMat;
use faer::{MatMut, Side};

/// Near-field radius, in typical point spacings `√(Σμ/n)`: on a digital surface it keeps each
/// surfel's edge neighbours (coplanar at 1 voxel, perpendicular at √2/2) and its coplanar
/// diagonal ones (√2), 8–12 per surfel — enough for a connected graph, few enough for a sparse
/// factor.
pub(crate) const NEAR_FIELD_RADIUS: f64 = 2.0;

/// The scaled near-field stiffness `c·S_near` of a kernel operator, with the symbolic Cholesky
/// analysis of its pattern (shared by every [`NearField::factor`]).
pub(crate) struct NearField {
    /// Lower triangle (with the diagonal) of `c·S_near`; each column's diagonal entry is its
    /// first.
    stiffness: SparseColMat<usize, f64>,
    weights: Vec<f64>,
    symbolic: SymbolicLlt<usize>,
    /// Gershgorin bound on the largest eigenvalue of `M⁻¹·c·S_near` (1/length²).
    largest_eigenvalue: f64,
}

impl NearField {
    /// The near field of `op` within `NEAR_FIELD_RADIUS` spacings. `O(n·k)` for `k`
    /// neighbours, plus three applications of `op` (for the scale) and the symbolic analysis
    /// (AMD ordering). Errors when the operator has no positive energy on the coordinates
    /// (degenerate point sets).
    pub(crate) fn new(op: &KernelOperator) -> Result<NearField> {
        let n = op.len();
        let w = op.weights().to_vec();
        let total: f64 = w.iter().sum();
        let spacing = (total / n.max(1) as f64).sqrt();
        let radius = NEAR_FIELD_RADIUS * spacing;
        // `to_csr` keeps the pairs whose kernel factor exp(−d²/4t) is ≥ drop, i.e. d ≤ radius.
        let drop_below = (-radius * radius / (4.0 * op.t())).exp();
        let csr = op.to_csr(drop_below)?;
        // Energies of the coordinate functions: xᵀ S x with S = −M·L, for both operators.
        let points = op.points();
        let (mut kernel_energy, mut near_energy) = (0.0, 0.0);
        let mut lx = vec![0.0; n];
        for a in 0..3 {
            let x: Vec<f64> = points.iter().map(|p| p[a]).collect();
            op.apply(&x, &mut lx)?;
            kernel_energy -= (0..n).map(|i| w[i] * x[i] * lx[i]).sum::<f64>();
            csr.mul_vec(&x, &mut lx)?;
            near_energy -= (0..n).map(|i| w[i] * x[i] * lx[i]).sum::<f64>();
        }
        if !(kernel_energy > 0.0 && near_energy > 0.0 && kernel_energy.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "no near-field preconditioner: coordinate energies {kernel_energy:e} (kernel), \
                 {near_energy:e} (near field)"
            )));
        }
        let scale = kernel_energy / near_energy;
        let mut triplets = csr.stiffness_lower_triplets(&w);
        // Freed before the factorisations, which need the memory.
        drop(csr);
        triplets.iter_mut().for_each(|e| e.val *= scale);
        let stiffness = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
            .map_err(|e| Error::InvalidArgument(format!("near-field matrix: {e:?}")))?;
        drop(triplets);
        // `to_csr` keeps every diagonal, and a sorted lower column starts with it.
        let col_ptr = stiffness.col_ptr();
        let row_idx = stiffness.row_idx();
        if (0..n).any(|c| col_ptr[c] == col_ptr[c + 1] || row_idx[col_ptr[c]] != c) {
            return Err(Error::InvalidArgument(
                "no near-field preconditioner: a row without its diagonal".into(),
            ));
        }
        // A graph Laplacian's absolute row sum is twice its diagonal.
        let values = stiffness.val();
        let largest_eigenvalue = (0..n)
            .map(|c| 2.0 * values[col_ptr[c]] / w[c])
            .fold(0.0, f64::max);
        let symbolic = SymbolicLlt::try_new(stiffness.symbolic(), Side::Lower).map_err(|e| {
            Error::InvalidArgument(format!("near-field Cholesky analysis failed: {e:?}"))
        })?;
        Ok(NearField {
            stiffness,
            weights: w,
            symbolic,
            largest_eigenvalue,
        })
    }

    /// The expected condition number of `α·M + β·S` preconditioned by
    /// `α·M + β·c·S_near`: 1 at low frequencies (where the scale matches), and at the highest
    /// ones the ratio of the near field's largest eigenvalue `λ_N` to the kernel's `1/t`:
    /// `max(1, (α + β·λ_N)/(α + β/t))`.
    pub(crate) fn expected_condition(&self, mass: f64, stiffness: f64, t: f64) -> f64 {
        ((mass + stiffness * self.largest_eigenvalue) / (mass + stiffness / t)).max(1.0)
    }

    /// The Cholesky factor of `mass·M + stiffness·c·S_near` (both ≥ 0, `mass > 0` for a
    /// definite matrix). Errors when the factor does not fit in memory or the matrix is not
    /// positive definite.
    pub(crate) fn factor(&self, mass: f64, stiffness: f64) -> Result<NearFieldFactor> {
        let mut matrix = self.stiffness.clone();
        let col_ptr = self.stiffness.col_ptr();
        let values = matrix.val_mut();
        values.iter_mut().for_each(|v| *v *= stiffness);
        for (c, &w) in self.weights.iter().enumerate() {
            values[col_ptr[c]] += mass * w;
        }
        let llt = Llt::try_new_with_symbolic(self.symbolic.clone(), matrix.as_ref(), Side::Lower)
            .map_err(|e| {
            Error::InvalidArgument(format!("near-field Cholesky factorisation failed: {e:?}"))
        })?;
        Ok(NearFieldFactor {
            n: self.weights.len(),
            llt,
        })
    }
}

/// A factored near-field matrix: `solve` applies its inverse (one forward and one backward
/// substitution, `O(nnz(L))`).
pub(crate) struct NearFieldFactor {
    n: usize,
    llt: Llt<usize, f64>,
}

impl NearFieldFactor {
    /// `z = P⁻¹ r`.
    pub(crate) fn solve(&self, r: &[f64], z: &mut [f64]) {
        z.copy_from_slice(r);
        let rhs = MatMut::from_column_major_slice_mut(z, self.n, 1);
        self.llt.solve_in_place_with_conj(faer::Conj::No, rhs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diffusion::implicit_step_with;

    /// A long heat step (τ = 100t, Jacobi's κ ≈ 101) on a voxel sphere: the near-field
    /// preconditioner gives the same solution as Jacobi (the reference), in a number of
    /// iterations bounded independently of τ, and its expected condition number is below
    /// Jacobi's there but not for a short step.
    #[test]
    fn near_field_solves_long_steps_like_jacobi() {
        let t = 3.0;
        let (_, _, _, op) = crate::geodesic::tests::voxel_sphere_heat(14.0, t);
        let near = NearField::new(&op).unwrap();
        let tau = 100.0 * t;
        assert!(near.expected_condition(1.0, tau, t) < 1.0 + tau / t);
        assert!(near.expected_condition(1.0, t, t) > 1.0 + t / t);
        assert!(near.expected_condition(1.0, 0.0, t) == 1.0);
        let mut g0 = vec![0.0; op.len()];
        g0[0] = 1.0 / op.weights()[0];
        let (jacobi, jacobi_report) =
            implicit_step_with(&op, &g0, tau, 1e-12, 5000, None, None).unwrap();
        let factor = near.factor(1.0, tau).unwrap();
        let (fast, report) =
            implicit_step_with(&op, &g0, tau, 1e-12, 5000, Some(&factor), None).unwrap();
        // Jacobi needs ~36 here only because this small sphere's spectrum is a few clusters; the
        // near field's count depends on t/spacing², not on τ or the size (radius 80 voxels, τ =
        // 64t: 48 against Jacobi's 80).
        assert!(
            report.iterations <= 60,
            "{} (Jacobi {})",
            report.iterations,
            jacobi_report.iterations
        );
        let scale = jacobi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in fast.iter().zip(&jacobi) {
            assert!((a - b).abs() <= 1e-9 * scale, "{a} vs {b}");
        }
        // Heat is conserved (Σ μ g = 1) by both.
        let mass: f64 = fast.iter().zip(op.weights()).map(|(g, w)| g * w).sum();
        assert!((mass - 1.0).abs() < 1e-9, "{mass}");
    }
}
